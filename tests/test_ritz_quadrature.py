"""The DOF layout, System and the reference assembler by quadrature (SPEC §10, issue 8 item 3).

References: today's 4×4 kernels (the paper layout must equal them), the extensible and
inextensible ring closed forms (derived here by hand from SPEC §10's energies, in the Fourier
amplitudes of u and v — not in the assembler's modal coordinates), SPEC §10's 6th-order arc
values for the shoe alone, the mirror symmetry of the brake, and relabelling/permutation
identities of the layout.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.optimize import linear_sum_assignment

from brakegen import assembly, params, shoe
from brakegen.errors import InputError
from brakegen.layout import Dof, DofLayout
from brakegen.ritz_quadrature import assemble


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


@pytest.fixture(scope="module")
def reference():
    return params.reference()


@pytest.fixture(scope="module")
def unequal():
    """A brake whose shoes differ (arc, start, stiffness), so that leading ≠ trailing."""
    b = params.reference()
    b = b.with_value("leading.start", 10.0).with_value("leading.arc", 120.0)
    b = b.with_value("trailing.start", 195.0).with_value("trailing.arc", 105.0)
    return b.with_value("trailing.inertia", 2.9e-8).with_value("trailing.radius", 0.0862)


# --------------------------------------------------------------------------- 1. reduction


@pytest.mark.parametrize("field", ["radial", "paper"])
@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
def test_paper_layout_equals_todays_kernels(reference, field, family):
    """{one inextensible order, one flexural mode per shoe, no rigid, no supports, neutral
    friction} is today's 4×4 model (generated kernels) to round-off, S = 2…5, both fields."""
    brake = reference.with_value("model.field", field).with_value("model.family", family)
    for S in range(2, 6):
        old = assembly.assemble(brake, orders=[S])[0]
        new = assemble(brake, DofLayout.paper(S, family=family, shoe_field=field), friction_at="neutral")
        for m in "MKAB":
            assert _rel(getattr(new, m), getattr(old, m)) <= 1e-13, (field, family, S, m)
        assert not new.K_sup.any()
        assert new.L == brake.lining.stiffness
        np.testing.assert_allclose(new.K0, old.lining_stiffness, rtol=0, atol=1e-13 * np.abs(old.K).max())


def test_surface_friction_differs_from_neutral(reference):
    """The contact offset changes B only (and does change it): A, M, K are friction-free."""
    lay = DofLayout.paper(3)
    a = assemble(reference, lay, friction_at="neutral")
    b = assemble(reference, lay, friction_at="surface")
    for m in "MKA":
        np.testing.assert_array_equal(getattr(a, m), getattr(b, m))
    assert _rel(a.B, b.B) > 1e-3


# --------------------------------------------------------------------------- 2. bare components


def _ring_fourier_frequencies(ring, S):
    """ω² of the bare extensible ring, order S, from SPEC §10's energies by hand.

    u = a cos Sφ, v = c sin Sφ (one phase): u + v' = (a + S c) cos Sφ, v' − u'' = S(c + S a) cos Sφ,
    ∫cos² Sφ = π (2π for S = 0, where v ≡ 0 and only a remains). T = ½ρAR·π(ȧ² + ċ²),
    U = ½π[(EA/R)(a + Sc)² + (EI/R³)S²(Sa + c)²].
    """
    EA, EI, R, m = ring.E * ring.area, ring.E * ring.inertia, ring.radius, ring.rho * ring.area * ring.radius
    if S == 0:
        return np.array([EA / R / m])  # breathing: E/(ρR²)
    K = EA / R * np.array([[1, S], [S, S * S]]) + EI / R**3 * S * S * np.array([[S * S, S], [S, 1]])
    return np.linalg.eigvalsh(K / m)


def test_bare_extensible_ring(reference):
    ring = reference.drum
    orders = range(0, 9)
    lay = DofLayout.ritz(drum_orders=orders, shoe_modes={"symmetric": 2, "antisymmetric": 2, "rigid": True})
    sys = assemble(reference, lay)
    d = lay.indices(component="drum")
    s = lay.indices(component=("leading", "trailing"))
    # L = 0: the components do not touch through M or K.
    assert not sys.M[np.ix_(d, s)].any() and not sys.K[np.ix_(d, s)].any()
    got = np.sort(sl.eigh(sys.K[np.ix_(d, d)], sys.M[np.ix_(d, d)], eigvals_only=True))
    want = []
    for S in orders:
        w2 = _ring_fourier_frequencies(ring, S)
        if S == 1:
            w2 = w2[1:]  # the flexural S = 1 root is the rigid translation (0), removed by the hub
            assert abs(_ring_fourier_frequencies(ring, 1)[0]) < 1e-12 * w2[0]
        want += list(w2) * (1 if S == 0 else 2)  # S ≥ 1: the two phases, a doublet
    want = np.sort(want)
    np.testing.assert_allclose(got, want, rtol=1e-10)
    # The drum coordinates are the ring's own modes: the drum block is diagonal.
    Md, Kd = sys.M[np.ix_(d, d)], sys.K[np.ix_(d, d)]
    assert np.abs(Md - np.diag(np.diag(Md))).max() <= 1e-13 * np.abs(Md).max()
    assert np.abs(Kd - np.diag(np.diag(Kd))).max() <= 1e-13 * np.abs(Kd).max()


def test_bare_inextensible_ring(reference):
    ring = reference.drum
    lay = DofLayout.ritz(drum_orders=range(0, 10), drum="inextensible", shoe_modes={"rigid": False})
    sys = assemble(reference, lay)
    for S in range(2, 10):
        i = lay.indices(component="drum", order=S)
        assert i.size == 2
        w2 = sl.eigh(sys.K[np.ix_(i, i)], sys.M[np.ix_(i, i)], eigvals_only=True)
        want = ring.E * ring.inertia / (ring.rho * ring.area * ring.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)
        np.testing.assert_allclose(w2, [want, want], rtol=1e-12)
    assert lay.indices(component="drum", order=(0, 1)).size == 0


#: SPEC §10: Ω = ω/K of the 6th-order inextensional arc at 132.000° (sym 1, anti 1, sym 2, anti 2).
_ARC_132 = np.array([3.657702, 10.603575, 21.603327, 36.397161])


def test_bare_shoe_converges_to_the_sixth_order_arc(reference):
    part = reference.leading
    assert part.arc == 132.0
    Kc = shoe.stiffness_constant(part.E, part.rho, part.area, part.inertia, part.radius)
    errors = []
    for n in (1, 2, 4, 8):
        lay = DofLayout.ritz(drum_orders=[], shoe_modes={"symmetric": n, "antisymmetric": n, "rigid": True},
                             shoes=("leading",))
        sys = assemble(reference, lay)
        w2 = sl.eigh(sys.K, sys.M, eigvals_only=True)
        # Free shoe: the three rigid motions have zero stiffness (K's rigid rows vanish).
        r = lay.indices(kind="rigid")
        assert np.abs(sys.K[r]).max() <= 1e-14 * np.abs(sys.K).max()
        assert np.abs(w2[:3]).max() <= 1e-12 * w2[3]
        omega = np.sqrt(w2[3:]) / Kc
        k = min(omega.size, 4)
        errors.append(np.abs(omega[:k] / _ARC_132[:k] - 1))
    # Ritz bounds from above and improves with the basis ...
    assert errors[0][0] > errors[1][0] > errors[2][0] >= errors[3][0] - 1e-9
    assert errors[1][2] > errors[2][2] and errors[1][3] > errors[2][3]
    # ... down to the printed digits (7 significant: 1.4e-7 relative rounding of 3.657702).
    assert errors[3].max() < 5e-8
    # Not to eq. 12's (tangential inertia neglected) 3.7548…: the full kinetic energy matters.
    assert abs(omega[0] - 3.7548) > 0.09


def test_quadrature_converged(reference):
    lay = DofLayout.ritz(drum_orders=range(0, 13), shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True})
    a = assemble(reference, lay, nodes=128)
    b = assemble(reference, lay, nodes=200)
    for m in ("M", "K", "A", "B"):
        assert _rel(getattr(a, m), getattr(b, m)) <= 1e-13, m


# --------------------------------------------------------------------------- 3. layout bookkeeping


def test_any_order_of_the_layout_gives_the_permuted_system(unequal):
    supports = {"leading": {"start": {"radial": 3e7, "tangential": 2e7}}, "trailing": {"end": {"tangential": 5e6}}}
    lay = DofLayout.ritz(drum_orders=range(0, 5), shoe_modes={"symmetric": 2, "antisymmetric": 2, "rigid": True})
    base = assemble(unequal, lay, supports=supports)
    order = np.random.default_rng(8).permutation(lay.size)
    other = lay.reordered(order)
    got = assemble(unequal, other, supports=supports)
    want = base.permuted(lay.permutation_to(other))
    assert want.layout == other
    for m in ("M", "K", "K_sup", "A", "B"):
        np.testing.assert_allclose(getattr(got, m), getattr(want, m), rtol=0,
                                   atol=1e-14 * np.abs(getattr(base, m)).max(), err_msg=m)
    # Relabelling only (leading ↔ trailing, same positions) is a different system on this brake.
    swapped = assemble(unequal, lay.shoes_swapped(), supports=supports)
    assert _rel(swapped.M, base.M) > 1e-3 and _rel(swapped.A, base.A) > 1e-3


def test_swapping_shoes_in_brake_and_layout_is_the_same_system(unequal):
    """Leading and trailing data exchanged in the brake and the labels exchanged in the layout
    (supports too): every entry is the same — the assembler reads each coordinate's shoe by name."""
    supports = {"leading": {"end": {"radial": 1e7}}, "trailing": {"start": {"tangential": 4e7}}}
    lay = DofLayout.ritz(drum_orders=range(0, 4), shoe_modes={"symmetric": 2, "antisymmetric": 1, "rigid": True})
    base = assemble(unequal, lay, supports=supports)
    swapped_brake = dataclasses.replace(unequal, leading=unequal.trailing, trailing=unequal.leading)
    swapped_supports = {"trailing": supports["leading"], "leading": supports["trailing"]}
    got = assemble(swapped_brake, lay.shoes_swapped(), supports=swapped_supports)
    for m in ("M", "K", "K_sup", "A", "B"):
        np.testing.assert_allclose(getattr(got, m), getattr(base, m), rtol=0,
                                   atol=1e-14 * np.abs(getattr(base, m)).max(), err_msg=m)


def test_layout_lookups_and_checks():
    lay = DofLayout.paper(3)
    assert lay.indices(component="trailing").tolist() == [0]
    assert lay.indices(component="leading").tolist() == [1]
    assert lay.index(Dof("drum", "flexural", order=3, phase="cos")) == 3
    assert lay.labels()[2] == "drum flexural S=3 sin"
    r = DofLayout.ritz(drum_orders=range(0, 3))
    assert [d.kind for d in r if d.component == "drum"] == ["breathing"] + ["extensional"] * 2 + \
        ["flexural", "flexural", "extensional", "extensional"]
    assert r.indices(component="leading", kind="rigid").size == 3
    with pytest.raises(InputError):
        Dof("drum", "flexural", order=1, phase="sin")
    with pytest.raises(InputError):
        DofLayout((Dof("drum", "breathing", order=0, phase="cos"),), drum="inextensible")
    with pytest.raises(InputError):
        DofLayout(lay.dofs + lay.dofs[:1])
    with pytest.raises(InputError):
        assemble(params.reference(), lay, friction_at="rim")


# --------------------------------------------------------------------------- 4. mirror


def _mirrored(brake):
    """φ → −φ: the old trailing shoe becomes the leading one on [−end, −start], and vice versa."""
    lead = dataclasses.replace(brake.trailing, start=-brake.trailing.end)
    trail = dataclasses.replace(brake.leading, start=-brake.leading.end)
    return dataclasses.replace(brake, leading=lead, trailing=trail)


def _eig(system, mu):
    return sl.eigvals(system.stiffness(mu), system.M)


def _same_set(a, b):
    cost = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(cost)
    # Relative to each eigenvalue (the unstable ones are the small, low-frequency ones).
    return (cost[i, j] / np.abs(a[i])).max()


@pytest.mark.parametrize("friction_at", ["surface", "neutral"])
def test_mirrored_brake_with_reversed_friction_has_the_same_eigenvalues(unequal, friction_at):
    supports = {"leading": {"start": {"radial": 3e7, "tangential": 2e7}}, "trailing": {"end": {"tangential": 5e6}}}
    mirror_supports = {"trailing": {"end": supports["leading"]["start"]}, "leading": {"start": supports["trailing"]["end"]}}
    lay = DofLayout.ritz(drum_orders=range(0, 7), shoe_modes={"symmetric": 3, "antisymmetric": 3, "rigid": True})
    a = assemble(unequal, lay, friction_at=friction_at, supports=supports)
    b = assemble(_mirrored(unequal), lay, friction_at=friction_at, supports=mirror_supports)
    mu = 0.6
    la, lb = _eig(a, mu), _eig(b, -mu)
    assert np.abs(la.imag).max() > 1e-6 * np.abs(la).max()  # friction made some pair complex
    assert _same_set(la, lb) <= 1e-9  # measured 4e-11 (eig round-off of a non-normal pencil)
    # Not a vacuous identity: without reversing μ the mirrored brake is a different brake.
    assert _same_set(la, _eig(b, mu)) > 1e-2


def test_system_stiffness_and_onset_inputs(reference):
    sys = assemble(reference, DofLayout.paper(2))
    mu = 0.37
    np.testing.assert_allclose(sys.stiffness(mu), sys.K + sys.K_sup - sys.L * sys.A - mu * sys.L * sys.B, rtol=1e-15)
    np.testing.assert_allclose(sys.K0 + mu * sys.K1, sys.stiffness(mu), rtol=1e-15)
