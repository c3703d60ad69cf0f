"""Eigenvalue and onset sensitivities against finite differences of the quantities themselves.

References, all independent of the derivative formulas:

- dμ_c/dp: central differences of μ_c from ``stability.flutter_onset`` (bisected to 1e-13
  relative) on brakes rebuilt with ``Brake.with_value(key, p ± h)``, Richardson-extrapolated
  from steps h and h/2 (h = 1e-4·|p|, 0.01° for a start at 0) — every drum order with an
  onset; every default key of the reference brake (undamped: coalescences), six keys of a damped
  variant (crossings); ≤ 1e-4 relative (plus 1e-9·μ_c/unit for derivatives that vanish by symmetry);
- df_onset/dp: the same differences of the onset frequency, ≤ 1e-3 relative (the onset
  frequency of a bisected coalescence is itself only good to ~1e-5 Hz);
- ds/dp of every mode: central differences of sorted eigenvalues (``numpy.linalg.eigvals``);
  at a coalescence the derivative is reported as missing (NaN, ``defective``);
- dλ/dh: central differences of ``shoe.characteristic_values`` (Brent roots);
- μ = 0 frequency derivatives: central differences of ``scipy.linalg.eigh`` frequencies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakegen import params, shoe, stability
from brakegen.sensitivity import eigen, onsets, paper
from brakegen.sensitivity.lambdas import dlam_dh


def _onsets(brake):
    return [stability.flutter_onset(s.M, s.K0, s.K1, C=s.C, p_max=2.0) for s in paper.systems(brake, [])]


def _step(brake, key):
    value = float(brake.value(key))
    return (1e-4 * abs(value)) if value != 0 else 0.01


def _richardson(brake, key, what):
    """Central differences of what(onset) per drum order, extrapolated from steps h and h/2."""
    value, h = float(brake.value(key)), _step(brake, key)

    def central(step):
        up, dn = _onsets(brake.with_value(key, value + step)), _onsets(brake.with_value(key, value - step))
        return [None if (u is None or d is None) else (what(u) - what(d)) / (2 * step) for u, d in zip(up, dn)]

    a, b = central(h), central(h / 2)
    return [None if x is None else (4 * y - x) / 3 for x, y in zip(a, b)]


DAMPED = {"model.damping.drum": 0.002, "model.damping.leading": 0.01, "model.damping.trailing": 0.005}


def _brake(kind):
    brake = params.reference("paper")
    if kind == "damped":
        for key, value in DAMPED.items():
            brake = brake.with_value(key, value)
    return brake


@pytest.fixture(scope="module", params=["undamped", "damped"])
def case(request):
    brake = _brake(request.param)
    systems = paper.systems(brake, paper.default_keys(brake))
    found = []
    for i, (s, o) in enumerate(zip(systems, _onsets(brake))):
        if o is not None and o.p > 0:
            found.append((i, o, eigen.onset_derivatives(s.M, s.K0, s.K1, s.C, o.p, o.omega, s.derivatives)))
    assert len(found) >= 2, "the reference brake has onsets at S = 2 and 5"
    return brake, found


#: The damped variant checks a subset (each key costs ~1 s of damped onsets there).
DAMPED_KEYS = ("drum.rho", "drum.wall", "shoe.inertia", "leading.arc", "trailing.start", "lining.thickness")


def test_dmu_c_matches_central_differences_for_every_key(case):
    brake, found = case
    worst = 0.0
    damped = bool(brake.model.damping.drum)
    for key in DAMPED_KEYS if damped else paper.default_keys(brake):
        ref = _richardson(brake, key, lambda o: o.p)
        for i, onset, ders in found:
            got = ders[key][0]
            floor = 1e-9 * onset.p  # per unit: derivatives that vanish (a start, by symmetry)
            err = abs(got - ref[i])
            assert err <= 1e-4 * abs(ref[i]) + floor, (key, i, got, ref[i])
            if abs(ref[i]) > 1e3 * floor:
                worst = max(worst, err / abs(ref[i]))
    assert worst < 1e-4


def test_onset_frequency_derivative_matches_central_differences(case):
    brake, found = case
    for key in ("lining.E", "shoe.area", "leading.arc"):
        value = float(brake.value(key))
        ref = [None] * 8
        h = 2e-3 * abs(value)  # the onset frequency is noisy at ~1e-5 Hz: a wider step
        up, dn = _onsets(brake.with_value(key, value + h)), _onsets(brake.with_value(key, value - h))
        up2, dn2 = _onsets(brake.with_value(key, value + h / 2)), _onsets(brake.with_value(key, value - h / 2))
        for i, onset, ders in found:
            a = (up[i].frequency_hz - dn[i].frequency_hz) / (2 * h)
            b = (up2[i].frequency_hz - dn2[i].frequency_hz) / h
            ref[i] = (4 * b - a) / 3
            assert abs(ders[key][1] - ref[i]) <= 1e-3 * abs(ref[i]), (key, i, ders[key][1], ref[i])


def test_normalised_sensitivities_and_ranking():
    brake = params.reference("paper")
    result = onsets.onset_sensitivities(brake, ["lining.E", "shoe.E", "shoe.inertia", "leading.start"])
    assert [o.label for o in result] == ["S = 2", "S = 5"]
    for o in result:
        by_key = {r.key: r for r in o.sensitivities}
        for r in o.sensitivities:
            ref = brake.value("leading.arc") if r.key == "leading.start" else r.value
            assert r.scale == ref and r.normalised == pytest.approx(ref / o.mu_c * r.d_mu_c, rel=1e-15)
        # only E·I enters the shoe's stiffness: equal normalised sensitivities (independent fact)
        assert by_key["shoe.E"].normalised == pytest.approx(by_key["shoe.inertia"].normalised, rel=1e-9)
        ranks = [abs(r.normalised) for r in o.sensitivities]
        assert ranks == sorted(ranks, reverse=True)


def test_a_start_angle_is_normalised_by_its_shoes_arc_not_its_origin():
    """A shoe's start is a position: turning both shoes together leaves every onset where it was
    (the drum is axisymmetric — an independent fact, checked here by moving both starts by
    0.01°), so dμ_c/d(leading.start) = −dμ_c/d(trailing.start); normalised by each shoe's arc,
    the two rank alike. Normalised by its value, the leading shoe's start at 0° read as no
    effect at all (S = 2: 0 against −5.19 for the trailing shoe at 188°; now +3.20 and −3.81).
    Unequal shoes, so the derivatives are not 0 by symmetry."""
    brake = (params.reference("paper").with_value("leading.arc", 116.0).with_value("trailing.arc", 138.0)
             .with_value("trailing.start", 188.0))
    result = onsets.onset_sensitivities(brake, ["leading.start", "trailing.start"])
    assert result
    for o in result:
        lead, trail = ({r.key: r for r in o.sensitivities}[k] for k in ("leading.start", "trailing.start"))
        assert lead.d_mu_c == pytest.approx(-trail.d_mu_c, rel=1e-6) and abs(lead.d_mu_c) > 1e-4
        assert (lead.scale, trail.scale) == (116.0, 138.0)
        assert lead.normalised == pytest.approx(116.0 / o.mu_c * lead.d_mu_c, rel=1e-15)
        assert trail.normalised == pytest.approx(138.0 / o.mu_c * trail.d_mu_c, rel=1e-15)
        # the whole brake turned by 0.01°: the same onset (to the solver's tolerance)
        turned = brake.with_value("leading.start", 0.01).with_value("trailing.start", 188.01)
        (same,) = [t for t in onsets.onset_sensitivities(turned, ["lining.E"]) if t.label == o.label]
        assert same.mu_c == pytest.approx(o.mu_c, rel=1e-9)


@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
@pytest.mark.parametrize("method", ["exact", "improved", "okamura"])
@pytest.mark.parametrize("order,arc", [(1, 132.0), (2, 95.0), (4, 160.0)])
def test_dlambda_dh_against_central_differences(family, method, order, arc):
    g = math.radians(arc)
    lam1, lam3 = shoe.characteristic_values(g, order, family, method)
    d1, d3 = dlam_dh(lam1, lam3, g / 2, family, method, order)
    e = 1e-5
    up = shoe.characteristic_values(g + 2 * e, order, family, method)
    dn = shoe.characteristic_values(g - 2 * e, order, family, method)
    assert d1 == pytest.approx((up[0] - dn[0]) / (2 * e), rel=1e-7)
    assert d3 == pytest.approx((up[1] - dn[1]) / (2 * e), rel=1e-7)


def _random_system(seed, n=4, damped=True):
    rng = np.random.default_rng(seed)
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K = np.diag(rng.uniform(1.0, 10.0, n)) + 0.3 * rng.standard_normal((n, n))
    C = (np.diag(rng.uniform(0.01, 0.1, n)) if damped else None)
    dM = np.diag(rng.standard_normal(n))
    dK = rng.standard_normal((n, n))
    dC = np.diag(rng.standard_normal(n)) * 0.01 if damped else None
    return M, K, C, dM, dK, dC


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("damped", [False, True])
def test_mode_derivatives_match_central_differences(seed, damped):
    M, K, C, dM, dK, dC = _random_system(seed, damped=damped)
    s, ds, defective = eigen.mode_derivatives(M, K, C, {"p": (dM, dK, dC)})
    assert not defective.any()
    h = 1e-6

    def matched_eigs(t):  # each eigenvalue of the perturbed system nearest to one of s
        w = np.linalg.eigvals(eigen.state_matrix(M + t * dM, K + t * dK, None if C is None else C + t * dC))
        return w[[int(np.argmin(np.abs(w - z))) for z in s]]

    fd = (matched_eigs(h) - matched_eigs(-h)) / (2 * h)
    assert np.allclose(matched_eigs(0.0), s, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(ds["p"] - fd)) <= 1e-6 * np.max(np.abs(fd))


def test_mode_derivative_at_a_coalescence_is_reported_missing():
    """The 2-DOF follower-force system at its flutter onset: a defective double eigenvalue."""
    M = np.eye(2)
    K0 = np.diag([1.0, 2.0])
    K1 = np.array([[0.0, 1.0], [-1.0, 0.0]])
    onset = stability.flutter_onset(M, K0, K1, p_max=2.0)
    assert onset.p == pytest.approx(0.5, rel=1e-9)  # (k2 - k1)/2: closed form of the toy model
    s, ds, defective = eigen.mode_derivatives(M, K0 + onset.p * K1, None, {"p": (None, K1, None)})
    assert defective.sum() >= 2 and np.all(np.isnan(ds["p"][defective]))
    # while the onset's own derivative exists: d mu_c / d k2 = 1/2 for this model
    d = eigen.onset_derivatives(M, K0, K1, None, onset.p, onset.omega, {"k2": (None, np.diag([0.0, 1.0]), None, None)})
    assert d["k2"][0] == pytest.approx(0.5, rel=1e-6)
    # and the merged frequency: θ0 = (k1 + k2)/2 -> dθ0/dk2 = 1/2, f = √θ0/2π
    theta0 = onset.omega**2
    assert d["k2"][1] == pytest.approx(0.5 / (2 * math.sqrt(theta0)) / (2 * math.pi), rel=1e-6)


def test_frequency_derivatives_match_central_differences():
    import scipy.linalg

    brake = params.reference("paper")
    keys = ["lining.E", "drum.wall", "shoe.inertia", "leading.arc", "trailing.start"]
    systems = paper.systems(brake, keys)
    for i, s in enumerate(systems):
        omega, dw = eigen.frequency_derivatives(s.M, s.K0, {k: (d[0], d[1]) for k, d in s.derivatives.items()})
        for key in keys:
            v, h = float(brake.value(key)), _step(brake, key)

            def central(step):
                up = paper.systems(brake.with_value(key, v + step), [])[i]
                dn = paper.systems(brake.with_value(key, v - step), [])[i]
                return (np.sqrt(scipy.linalg.eigvalsh(up.K0, up.M)) - np.sqrt(scipy.linalg.eigvalsh(dn.K0, dn.M))) / (2 * step)

            fd = (4 * central(h / 2) - central(h)) / 3  # Richardson: the drum pair veers near S = 2
            atol = max(1e-6 * np.max(np.abs(fd)), 1e-9 * np.max(omega))  # floor: a start moves nothing
            assert np.allclose(dw[key], fd, rtol=1e-6, atol=atol), (key, i, dw[key], fd)
