"""brakegen.shoe against independent references.

References: the paper's printed Table 1 (brakegen.paper is data only); 40-digit mpmath roots
of the 2×2 free-end determinant built from the general solution (not from eq. 15/16); a
family-agnostic root count of that determinant on a fine grid; the straight free-free beam
(cos βL·cosh βL = 1, solved with mpmath); mpmath evaluation (diff/quad) of the unnormalised
shapes; Gauss–Legendre quadrature for orthogonality and the Rayleigh quotient.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from brakegen import paper, shoe
from brakegen.errors import InputError

FAMILIES = ("symmetric", "antisymmetric")


def _gauss(h, n=400):
    x, w = np.polynomial.legendre.leggauss(n)
    return h * x, h * w


# --------------------------------------------------------------------------- Table 1


@pytest.mark.parametrize("method", ["exact", "improved", "okamura"])
def test_table1_printed_digits(method):
    arc = math.radians(paper.TABLE1_ARC_DEG)
    hits = 0
    for row in paper.TABLE1:
        lam = shoe.characteristic_values(arc, row.order, "symmetric", method)
        printed = getattr(row, method)
        hits += sum(round(v, 2) == p for v, p in zip(lam, printed))
    assert hits >= (9 if method == "okamura" else 10)
    if method == "okamura":
        lam3_5 = shoe.characteristic_values(arc, 5, "symmetric", "okamura")[1]
        assert round(lam3_5, 2) == 12.83  # the one printed entry (12.85) it does not reproduce


# --------------------------------------------------------------------------- exact roots


def _mp_det(alpha, h, family):
    """Free-end determinant of the general solution A·hyp(λ3ψ) + C·trig(λ1ψ) at ψ = h."""
    l1 = mp.sqrt(alpha**2 + 1)
    l3 = mp.sqrt(alpha**2 - 1)
    if family == "symmetric":  # A cosh(λ3ψ) + C cos(λ1ψ)
        m = [[(l3**2 + 1) * mp.cosh(l3 * h), (1 - l1**2) * mp.cos(l1 * h)],
             [(l3**3 + l3) * mp.sinh(l3 * h), (l1**3 - l1) * mp.sin(l1 * h)]]
    else:  # A sinh(λ3ψ) + C sin(λ1ψ)
        m = [[(l3**2 + 1) * mp.sinh(l3 * h), (1 - l1**2) * mp.sin(l1 * h)],
             [(l3**3 + l3) * mp.cosh(l3 * h), (l1 - l1**3) * mp.cos(l1 * h)]]
    return m[0][0] * m[1][1] - m[0][1] * m[1][0]


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("arc_deg", [30.0, 75.0, 132.0, 180.0, 240.0])
def test_exact_roots_match_mpmath_determinant(family, arc_deg):
    arc = math.radians(arc_deg)
    with mp.workdps(40):
        h = mp.mpf(arc) / 2
        for n in range(1, 21):
            lam1, lam3 = shoe.characteristic_values(arc, n, family)
            a0 = math.sqrt(lam1**2 - 1.0)
            lo, hi = mp.mpf(a0) * (1 - mp.mpf("1e-7")), mp.mpf(a0) * (1 + mp.mpf("1e-7"))
            assert mp.sign(_mp_det(lo, h, family)) != mp.sign(_mp_det(hi, h, family)), n
            # |det| carries a cosh(λ3h) factor, so mpmath's absolute verify step is meaningless
            a = mp.findroot(lambda t: _mp_det(t, h, family), (lo, hi), solver="anderson",
                            verify=False)
            assert lo <= a <= hi
            ref1, ref3 = mp.sqrt(a**2 + 1), mp.sqrt(a**2 - 1)
            assert abs(lam1 - ref1) / ref1 < 1e-10, (n, lam1, ref1)
            assert abs(lam3 - ref3) / ref3 < 1e-10, (n, lam3, ref3)
            # relative to the squares themselves: each is rounded to ~1e-16·λ1²
            assert abs(lam1**2 - lam3**2 - 2.0) < 1e-12 * max(1.0, lam1**2)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("arc_deg", [1.0, 30.0, 132.0, 250.0])
def test_no_order_skipped(family, arc_deg):
    """The n-th sign change of the scaled determinant (in α, fine grid) is the order-n root."""
    arc = math.radians(arc_deg)
    h = arc / 2
    roots = np.array([math.sqrt(shoe.characteristic_values(arc, n, family)[0] ** 2 - 1)
                      for n in range(1, 21)])
    step = (math.pi / h) / 400
    alpha = np.arange(1.0 + 1e-12, roots[-1] + 0.5 * math.pi / h, step)
    l1, l3 = np.sqrt(alpha**2 + 1), np.sqrt(alpha**2 - 1)
    # The determinant of _mp_det with the hyperbolic column divided by cosh(λ3h) (no overflow).
    if family == "symmetric":
        d = (l3**2 + 1) * (l1**3 - l1) * np.sin(l1 * h) \
            - (1 - l1**2) * np.cos(l1 * h) * (l3**3 + l3) * np.tanh(l3 * h)
    else:
        d = (l3**2 + 1) * np.tanh(l3 * h) * (l1 - l1**3) * np.cos(l1 * h) \
            - (1 - l1**2) * np.sin(l1 * h) * (l3**3 + l3)
    change = np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]
    assert len(change) == 20
    assert np.all(alpha[change] <= roots) and np.all(roots <= alpha[change + 1])


def test_straight_beam_limit():
    """arc → 0: λ·arc/2 → roots of the free-free beam, cos βL cosh βL = 1 with βL = 2x."""
    with mp.workdps(30):
        beam = [float(mp.findroot(lambda b: mp.cos(b) * mp.cosh(b) - 1, (2 * k + 1) * mp.pi / 2)) / 2
                for k in range(1, 9)]
    arc = 1e-3
    for n in range(1, 5):
        for family, ref in (("symmetric", beam[2 * n - 2]), ("antisymmetric", beam[2 * n - 1])):
            lam1, lam3 = shoe.characteristic_values(arc, n, family)
            assert abs(lam1 * arc / 2 - ref) < 1e-6 * ref
            assert abs(lam3 * arc / 2 - ref) < 1e-6 * ref
    assert round(beam[0], 4) == 2.3650 and round(beam[1], 4) == 3.9266  # SPEC §2


def test_vectorised_path_matches_scalar():
    arcs = np.radians([10.0, 90.0, 132.0, 200.0])
    orders = np.array([[1], [3], [17]])
    for family in FAMILIES:
        for method in shoe.METHODS:
            lam1, lam3 = shoe.characteristic_values(arcs, orders, family, method)
            assert lam1.shape == (3, 4)
            for i, n in enumerate(orders[:, 0]):
                for j, a in enumerate(arcs):
                    assert (lam1[i, j], lam3[i, j]) == shoe.characteristic_values(a, int(n), family, method)


def test_wide_arc_limit_is_reported():
    crit = math.sqrt(2.0) * math.pi  # symmetric order 1: λ3 = 0 where λ1·h = π, λ1 = √2
    lam1, lam3 = shoe.characteristic_values(crit * (1 - 1e-6), 1)
    assert 0.0 < lam3 < 1e-2 and abs(lam1 - math.sqrt(2)) < 1e-5
    with pytest.raises(InputError, match=r"order 1 .*no real λ3.*arc < 254\.56°"):
        shoe.characteristic_values(crit * (1 + 1e-6), 1)
    # order 2 and the antisymmetric family stay real up to 360°
    assert shoe.characteristic_values(math.radians(359.0), 2)[1] > 0
    assert shoe.characteristic_values(math.radians(359.0), 1, "antisymmetric")[1] > 0


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(arc=0.0, order=1), "arc"),
        (dict(arc=-1.0, order=1), "arc"),
        (dict(arc=2 * math.pi, order=1), "arc"),
        (dict(arc=float("nan"), order=1), "arc"),
        (dict(arc=1.0, order=0), "order"),
        (dict(arc=1.0, order=1.5), "order"),
        (dict(arc=1.0, order=1, family="sym"), "family"),
        (dict(arc=1.0, order=1, method="newton"), "method"),
    ],
)
def test_bad_input(kwargs, fragment):
    with pytest.raises(InputError, match=fragment):
        shoe.characteristic_values(**kwargs)


# --------------------------------------------------------------------------- mode shapes


@pytest.mark.parametrize("family", FAMILIES)
def test_exact_shapes_meet_free_end_conditions(family):
    for arc_deg in (10.0, 60.0, 132.0, 200.0, 250.0):
        arc = math.radians(arc_deg)
        h = arc / 2
        grid = np.linspace(-h, h, 801)
        for n in range(1, 31):
            lam1, lam3 = shoe.characteristic_values(arc, n, family)
            d = {k: shoe.mode_shape(np.array([-h, h]), lam1, lam3, h, family, k) for k in range(4)}
            scale2 = np.max(np.abs(shoe.mode_shape(grid, lam1, lam3, h, family, 2)))
            scale3 = np.max(np.abs(shoe.mode_shape(grid, lam1, lam3, h, family, 3)))
            assert np.all(np.abs(d[2] + d[0]) <= 1e-10 * scale2), (arc_deg, n)
            assert np.all(np.abs(d[3] + d[1]) <= 1e-10 * scale3), (arc_deg, n)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("order, arc_deg", [(1, 132.0), (4, 200.0), (40, 60.0), (100, 250.0)])
def test_shape_and_derivatives_match_mpmath(family, order, arc_deg):
    """Exponential rewriting vs plain cosh/cosh etc. at 30 digits, derivatives by mp.diff/quad."""
    arc = math.radians(arc_deg)
    h = arc / 2
    lam1, lam3 = shoe.characteristic_values(arc, order, family)
    with mp.workdps(30):
        l1, l3, hh = mp.mpf(lam1), mp.mpf(lam3), mp.mpf(h)
        if family == "symmetric":
            c = (l3**2 + 1) / ((l1**2 - 1) * mp.cos(l1 * hh))
            f = lambda p: mp.cosh(l3 * p) / mp.cosh(l3 * hh) + c * mp.cos(l1 * p)  # noqa: E731
        else:
            c = (l3**2 + 1) / ((l1**2 - 1) * mp.sin(l1 * hh))
            f = lambda p: mp.sinh(l3 * p) / mp.sinh(l3 * hh) + c * mp.sin(l1 * p)  # noqa: E731
        for p in (-h, -0.7 * h, -0.1 * h, 0.0, 0.33 * h, 0.95 * h, h):
            refs = {-1: mp.quad(f, [0, mp.mpf(p)]), 0: f(mp.mpf(p))}
            for k in (1, 2, 3):
                refs[k] = mp.diff(f, mp.mpf(p), k)
            for k, ref in refs.items():
                got = shoe.mode_shape(p, lam1, lam3, h, family, k)
                scale = max(lam1, lam3) ** k if k >= 0 else h
                assert abs(got - float(ref)) <= 1e-11 * scale, (k, p, got, float(ref))


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("arc_deg", [60.0, 132.0, 200.0])
def test_shapes_orthogonal(family, arc_deg):
    arc = math.radians(arc_deg)
    h = arc / 2
    x, w = _gauss(h)
    shapes = [shoe.mode_shape(x, *shoe.characteristic_values(arc, n, family), h, family)
              for n in range(1, 11)]
    gram = np.array([[np.sum(w * a * b) for b in shapes] for a in shapes])
    norm = np.sqrt(np.diag(gram))
    off = gram / np.outer(norm, norm) - np.eye(len(shapes))
    assert np.max(np.abs(off)) < 1e-10


@pytest.mark.parametrize("family", FAMILIES)
def test_rayleigh_quotient_gives_frequency(family):
    """∫(Φ''+Φ)² / ∫Φ² = Ω² for free ends, so ω = K·Ω; checked by quadrature."""
    E, rho, area, inertia, radius = 206e9, 7850.0, 330e-6, 3.5135e-8, 0.0853
    arc = math.radians(132.0)
    h = arc / 2
    x, w = _gauss(h)
    for n in (1, 2, 5):
        lam1, lam3 = shoe.characteristic_values(arc, n, family)
        phi = shoe.mode_shape(x, lam1, lam3, h, family)
        curv = shoe.mode_shape(x, lam1, lam3, h, family, 2) + phi
        omega_rq = math.sqrt(np.sum(w * curv**2) / np.sum(w * phi**2))
        assert abs(shoe.frequency_parameter(lam1, lam3) - omega_rq) < 1e-9 * omega_rq
        assert abs(shoe.alpha(lam1, lam3) ** 2 - (lam1**2 - 1)) < 1e-12 * lam1**2
        K = math.sqrt(E * inertia / (rho * area * radius**4))
        hz = shoe.natural_frequency_hz(lam1, lam3, E, rho, area, inertia, radius)
        assert abs(hz - K * omega_rq / (2 * math.pi)) < 1e-9 * hz


def test_nothing_overflows_up_to_order_100():
    arcs = np.radians(np.linspace(1.0, 254.0, 24))
    orders = np.arange(1, 101)[:, None]
    for family in FAMILIES:
        for method in ("exact", "improved"):
            lam1, lam3 = shoe.characteristic_values(arcs, orders, family, method)
            assert np.all(np.isfinite(lam1)) and np.all(np.isfinite(lam3))
            h = arcs / 2
            psi = np.linspace(-1.0, 1.0, 41)[:, None, None] * h
            for k in (-1, 0, 1, 2, 3):
                with np.errstate(all="raise"):
                    v = shoe.mode_shape(psi, lam1, lam3, h, family, k)
                assert np.all(np.isfinite(v))
            v0 = shoe.mode_shape(psi, lam1, lam3, h, family)
            assert np.max(np.abs(v0)) < 3.0  # normalised: bounded by ~1 on the arc


def test_moment_condition_holds_for_any_lambdas():
    """The c prefactor keeps Φ''+Φ = 0 at the ends even for approximate λ's (contract)."""
    h = math.radians(132.0) / 2
    for family in FAMILIES:
        for method in ("improved", "okamura"):
            lam1, lam3 = shoe.characteristic_values(2 * h, 3, family, method)
            ends = np.array([-h, h])
            r = shoe.mode_shape(ends, lam1, lam3, h, family, 2) + shoe.mode_shape(ends, lam1, lam3, h, family)
            assert np.all(np.abs(r) < 1e-12 * lam1**2)


def test_every_order_to_100_at_arcs_1_to_254_degrees():
    """One root per branch, increasing with order, and each a root of the scaled determinant."""
    arcs = np.radians(np.arange(1.0, 255.0, 1.0))
    n = np.arange(1, 101)[:, None]
    for family in FAMILIES:
        lam1, lam3 = shoe.characteristic_values(arcs, n, family)
        x, y = lam1 * arcs / 2, lam3 * arcs / 2
        assert np.all(np.diff(lam1, axis=0) > 0) and np.all(lam3 > 0)
        if family == "symmetric":  # x sin x cosh y + y sinh y cos x, divided by cosh y
            r = x * np.sin(x) + y * np.tanh(y) * np.cos(x)
        else:  # x cos x sinh y − y cosh y sin x, divided by cosh y
            r = x * np.cos(x) * np.tanh(y) - y * np.sin(x)
        assert np.max(np.abs(r) / x) < 1e-12
        lo = (n - 0.5) * np.pi if family == "symmetric" else n * np.pi
        assert np.all((x > lo) & (x < lo + 0.5 * np.pi))


def test_vectorised_newton_equals_brentq():
    """The exact roots, solved for whole arrays at once (bracketed Newton), against the bracketed
    scalar Brent solver (scipy.optimize.brentq) root by root: λ1 to 2e-15 relative and λ3² to
    5e-15 of λ1² (λ3 = √(λ1² − 2) itself loses digits as λ3 → 0 at the wide-arc limit, in both
    solvers alike), over arcs 1°…254° (and symmetric order 1 within 0.1° of its limit at
    254.56°) and orders 1…40."""
    arcs = np.radians(np.concatenate([np.linspace(1.0, 254.0, 37), [254.5]]))
    orders = np.array([1, 2, 3, 7, 19, 40])[:, None]
    for family in FAMILIES:
        lam1, lam3 = shoe.characteristic_values(arcs, orders, family)
        for i, n in enumerate(orders[:, 0]):
            for j, a in enumerate(arcs):
                ref1, ref3 = shoe._exact_scalar(a / 2, int(n), family)
                assert abs(lam1[i, j] - ref1) <= 2e-15 * ref1, (family, n, a)
                assert abs(lam3[i, j] ** 2 - ref3**2) <= 5e-15 * ref1**2, (family, n, a)
