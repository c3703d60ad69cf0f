"""The 2-DOF mode-coupling toy model: its matrices, its closed-form threshold, and the
stability routines reproducing it (flutter_onset, complex_modes, growth_rates)."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from brakegen.errors import InputError
from brakegen.stability import complex_modes, flutter_onset, growth_rates
from brakegen.toy import REFERENCE, ToyModel


def _spring_stiffness(t: ToyModel) -> np.ndarray:
    """Independent assembly: Σ k e eᵀ over the two inclined springs plus k3 along y."""
    K = np.zeros((2, 2))
    for k, a in ((t.k1, t.alpha1), (t.k2, t.alpha2)):
        e = np.array([math.cos(a), math.sin(a)])
        K += k * np.outer(e, e)
    K[1, 1] += t.k3
    return K


def _mp_max_re_s(t: ToyModel, mu) -> mp.mpf:
    """max Re s of det(m s² I + c s I + K0 + μ K1) = 0 from the quartic in s at 50 digits."""
    mp.mp.dps = 50
    mu = mp.mpf(mu)
    m, c = mp.mpf(t.m), mp.mpf(t.c)
    k11, k12, k22, k3 = (mp.mpf(x) for x in (t.k11, t.k12, t.k22, t.k3))
    # (m s² + c s + k11)(m s² + c s + k22) − k12 (k12 − μ k3) = 0
    p1 = [m, c, k11]
    p2 = [m, c, k22]
    quart = [mp.mpf(0)] * 5
    for i, x in enumerate(p1):
        for j, y in enumerate(p2):
            quart[i + j] += x * y
    quart[4] -= k12 * (k12 - mu * k3)
    return max(mp.re(r) for r in mp.polyroots(quart, maxsteps=200, extraprec=200))


def test_matrices_match_spring_assembly():
    t = ToyModel(k1=2.0e6, k2=0.7e6, alpha1=0.4, alpha2=2.6, k3=1.5e6)
    M, K0, K1, C = t.matrices()
    np.testing.assert_allclose(K0, _spring_stiffness(t), rtol=1e-15, atol=0)
    np.testing.assert_array_equal(M, t.m * np.eye(2))
    np.testing.assert_array_equal(K1, [[0.0, -t.k3], [0.0, 0.0]])
    assert C is None
    np.testing.assert_allclose(t.stiffness([0.0, 0.5])[1], K0 + 0.5 * K1, rtol=1e-15)


@pytest.mark.parametrize("c", [0.0, 30.0, 120.0])
def test_closed_form_threshold_is_a_sign_change_at_50_digits(c):
    """The derived μ_c(c) separates Re s < 0 (or = 0) from Re s > 0 in a 50-digit root solve."""
    t = ToyModel(c=c)
    mu_c = t.critical_friction()
    below = _mp_max_re_s(t, mu_c * (1 - 1e-6))
    above = _mp_max_re_s(t, mu_c * (1 + 1e-6))
    assert above > 0
    assert below <= mp.mpf(10) ** -30 if c == 0 else below < 0


@pytest.mark.parametrize("c", [0.0, 10.0, 50.0, 300.0])
def test_flutter_onset_reproduces_closed_form(c):
    t = ToyModel(c=c)
    M, K0, K1, C = t.matrices()
    r = flutter_onset(M, K0, K1, C, p_max=2.0)
    assert r is not None and r.start == "interior" and r.mechanism == "flutter"
    assert r.p == pytest.approx(t.critical_friction(), rel=1e-10)
    assert r.omega == pytest.approx(t.onset_omega(), rel=1e-8)
    assert r.frequency_hz == pytest.approx(t.onset_omega() / (2 * math.pi), rel=1e-8)
    assert r.modes == (0, 1)
    assert r.growth_law == ("sqrt" if c == 0 else "linear")
    assert r.unresolved == 0


def test_damping_raises_threshold_by_c2_omega2_over_k3k12():
    t0, t1 = ToyModel(), ToyModel(c=80.0)
    expect = t0.critical_friction() + 80.0**2 * t0.onset_omega() ** 2 / (t0.k3 * t0.k12)
    assert t1.critical_friction() == pytest.approx(expect, rel=1e-14)


def test_undamped_growth_law_coefficient():
    """σ ≈ coefficient·√(μ − μ_c): from λ = ω_c² ± i√(4k3k12(μ − μ_c))/(2m), σ ≈ Im λ/(2ω_c)."""
    t = REFERENCE
    r = flutter_onset(*t.matrices()[:3])
    expect = math.sqrt(4 * t.k3 * t.k12) / (2 * t.m) / (2 * t.onset_omega())
    assert r.growth_coefficient == pytest.approx(expect, rel=1e-4)


def test_reversed_sliding_never_flutters_for_positive_mu():
    t = ToyModel(alpha1=math.radians(150.0), alpha2=math.radians(30.0))  # k12 < 0
    assert t.k12 < 0 and t.critical_friction() == math.inf
    M, K0, K1, _ = t.matrices()
    assert flutter_onset(M, K0, K1, p_max=5.0) is None
    # reversing the sliding direction (μ → −μ) restores the mirrored threshold
    r = flutter_onset(M, K0, -K1, p_max=5.0)
    assert r.p == pytest.approx(ToyModel().critical_friction(), rel=1e-10)


@pytest.mark.parametrize("c", [0.0, 40.0])
@pytest.mark.parametrize("mu", [0.0, 0.1, 0.2309, 0.5, 1.3])
def test_complex_modes_match_closed_form(c, mu):
    t = ToyModel(c=c)
    M, K0, K1, C = t.matrices()
    modes = complex_modes(M, K0 + mu * K1, C, both_signs=True)
    expect = t.eigenvalues(mu)
    got = modes.s
    # compare as sets (the closed form is unordered)
    d = np.abs(got[:, None] - expect[None, :])
    assert np.max(np.min(d, axis=1)) <= 1e-9 * np.max(np.abs(expect))
    assert np.max(np.min(d, axis=0)) <= 1e-9 * np.max(np.abs(expect))


def test_complex_modes_upper_half_is_omega_ascending_for_stable_toy():
    t = REFERENCE
    M, K0, _, _ = t.matrices()
    s = complex_modes(M, K0).s
    lam = np.sort(t.lambdas(0.0).real)
    np.testing.assert_allclose(s.imag, np.sqrt(lam), rtol=1e-13)
    np.testing.assert_array_equal(s.real, 0.0)


def test_growth_rates_on_toy_sweep():
    """2×2 points go through LAPACK; compare with the closed form σ = max |Im √λ±|."""
    t = REFERENCE
    mu = np.linspace(0.0, 1.0, 401)
    M, _, _, _ = t.matrices()
    g = growth_rates(M, t.stiffness(mu))
    lam = t.lambdas(mu)
    sig = np.max(np.abs(np.sqrt(lam).imag), axis=-1)
    tol = 1e-9 * t.onset_omega()
    np.testing.assert_allclose(g.sigma[sig > 1e-4 * t.onset_omega()],
                               sig[sig > 1e-4 * t.onset_omega()], rtol=1e-9)
    assert np.all((g.sigma > tol) == (sig > tol))
    assert np.all((mu > t.critical_friction()) == (sig > 0))
    unstable = sig > 0
    np.testing.assert_allclose(g.omega[unstable], np.sqrt(lam[unstable, 0]).real, rtol=1e-9)


def test_bad_parameters_are_input_errors():
    with pytest.raises(InputError, match="m"):
        ToyModel(m=0.0)
    with pytest.raises(InputError, match="c"):
        ToyModel(c=-1.0)
    with pytest.raises(InputError, match="k1"):
        ToyModel(k1=float("nan"))
