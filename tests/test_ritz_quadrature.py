"""The DOF layout, System and the reference assembler by quadrature (SPEC §10, issue 8 item 3).

References: today's 4×4 kernels (the paper layout must equal them), the extensible and
inextensible ring closed forms (derived here by hand from SPEC §10's energies, in the Fourier
amplitudes of u and v — not in the assembler's modal coordinates), SPEC §10's 6th-order arc
values for the shoe alone, the mirror symmetry of the brake, and relabelling/permutation
identities of the layout.
"""

from __future__ import annotations

import dataclasses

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
    return params.reference("paper")


@pytest.fixture(scope="module")
def unequal():
    """A brake whose shoes differ (arc, start, stiffness), so that leading ≠ trailing."""
    b = params.reference("paper")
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


@pytest.mark.parametrize("orders, modes", [(12, 6), (24, 12)])
def test_quadrature_converged(reference, orders, modes):
    """The automatic node count against a 256-node rule (measured ≤ 6e-14, round-off of the
    sums; a fixed 64-node rule
    is off by 1e-2 over the circle at order 24, so the check has teeth)."""
    lay = DofLayout.ritz(drum_orders=range(0, orders + 1),
                         shoe_modes={"symmetric": modes, "antisymmetric": modes, "rigid": True})
    a = assemble(reference, lay)
    b = assemble(reference, lay, nodes=256)
    for m in ("M", "K", "A", "B"):
        assert _rel(getattr(a, m), getattr(b, m)) <= 2e-13, m
    if orders > 20:
        assert _rel(assemble(reference, lay, nodes=64).M, b.M) > 1e-4


# --------------------------------------------------------------------------- kinematics of friction


def _gap_integrals(brake, layout, name):
    """∫ g_j dψ over shoe ``name``'s arc for every coordinate j, by antiderivatives (not quadrature):
    shoe flexural (radial field) u = Φ → Φ^(−1)(h) − Φ^(−1)(−h); rigid x: 2 sin h; rigid y and
    rotation: 0; drum u = X sin(Sφ) or X cos(Sφ) with φ = P + ψ → −(closed-form trig integral)."""
    from brakegen.ritz_quadrature import drum_amplitudes

    part = getattr(brake, name)
    h, P = part.half_arc, part.mid
    out = np.zeros(layout.size)
    for j, d in enumerate(layout):
        if d.component == name and d.kind == "rigid":
            out[j] = 2 * np.sin(h) if d.motion == "x" else 0.0
        elif d.component == name:
            lam1, lam3 = shoe.characteristic_values(part.arc_rad, d.mode, family=d.family)
            F = lambda x: shoe.mode_shape(x, lam1, lam3, h, d.family, derivative=-1)  # noqa: E731
            out[j] = F(h) - F(-h)
        elif d.component == "drum":
            X, _ = drum_amplitudes(brake, d, layout.drum)
            S, a, b = d.order, P - h, P + h
            if S == 0:
                integral = 2 * h
            elif d.phase == "sin":
                integral = (np.cos(S * a) - np.cos(S * b)) / S
            else:
                integral = (np.sin(S * b) - np.sin(S * a)) / S
            out[j] = -X * integral
    return out


@pytest.mark.parametrize("friction_at", ["surface", "neutral"])
def test_friction_on_a_rigid_shoe(unequal, friction_at):
    """Friction μR per radian acts on the shoe at the contact radius r_c (surface) or at its
    neutral radius R (neutral): its moment about the drum centre makes the rotation row of B
    −r_c·∫g (resp. −R·∫g), and a translation has no section rotation, so its rows do not depend
    on where friction acts. The rotation enters no gap: its column of A and B is zero."""
    lay = DofLayout.ritz(drum_orders=range(0, 6), shoe_modes={"symmetric": 3, "antisymmetric": 3, "rigid": True})
    sys = assemble(unequal, lay, friction_at=friction_at)
    other = assemble(unequal, lay, friction_at="neutral" if friction_at == "surface" else "surface")
    for name in ("leading", "trailing"):
        arm = unequal.lining.contact_radius if friction_at == "surface" else getattr(unequal, name).radius
        rot = lay.index(Dof(name, "rigid", motion="rotation"))
        want = -arm * _gap_integrals(unequal, lay, name)
        np.testing.assert_allclose(sys.B[rot], want, rtol=0, atol=1e-13 * np.abs(want).max())
        assert not sys.A[:, rot].any() and not sys.B[:, rot].any()
        for motion in ("x", "y"):
            i = lay.index(Dof(name, "rigid", motion=motion))
            np.testing.assert_array_equal(sys.B[i], other.B[i])


def test_support_springs_at_the_shoe_ends(reference):
    """½k_r u(end)² + ½k_t v(end)² on the rigid motions, by hand: at ψ = ∓h, x gives u = cos h,
    v = ±sin h; y gives u = ∓sin h, v = cos h; the rotation v = R."""
    kr, kt = 3.0e7, 1.1e7
    lay = DofLayout.ritz(drum_orders=[], shoe_modes={"symmetric": 0, "antisymmetric": 0, "rigid": True},
                         shoes=("trailing",))
    part = reference.trailing
    h, R = part.half_arc, part.radius
    for end, sgn in (("start", -1.0), ("end", 1.0)):
        sys = assemble(reference, lay, supports={"trailing": {end: {"radial": kr, "tangential": kt}}})
        u = {"x": np.cos(h), "y": sgn * np.sin(h), "rotation": 0.0}
        v = {"x": -sgn * np.sin(h), "y": np.cos(h), "rotation": R}
        want = np.array([[kr * u[a.motion] * u[b.motion] + kt * v[a.motion] * v[b.motion] for b in lay] for a in lay])
        np.testing.assert_allclose(sys.K_sup, want, rtol=0, atol=1e-15 * kr)
        assert not sys.K.any()  # rigid motions: no strain energy


def test_system_batches_over_designs(reference, unequal):
    lay = DofLayout.paper(3)
    a, b = assemble(reference, lay), assemble(unequal.with_value("lining.E", 0.5e9), lay)
    from brakegen.system import System

    stacked = System(lay, *(np.stack([getattr(a, m), getattr(b, m)]) for m in ("M", "K", "K_sup", "A", "B")),
                     L=np.array([a.L, b.L]))
    mu = np.array([0.2, -0.3])
    got = stacked.stiffness(mu)
    np.testing.assert_allclose(got[0], a.stiffness(0.2), rtol=1e-15)
    np.testing.assert_allclose(got[1], b.stiffness(-0.3), rtol=1e-15)
    assert b.L != a.L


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
        assemble(params.reference("paper"), lay, friction_at="rim")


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
