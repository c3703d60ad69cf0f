"""brakegen.stability: complex modes, damping helpers, flutter onset, batched growth rates.

References: 1-DOF and 2×2 closed forms, systems built so their onset is known in closed form,
and LAPACK (numpy.linalg.eigvals) for the closed-form quartic path of growth_rates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakegen.errors import InputError
from brakegen.stability import (
    SIGMA_TOL,
    complex_modes,
    component_damping,
    damping_ratio,
    flutter_onset,
    growth_rates,
)


def _lapack_sigma(M, K):
    """Reference: σ = max |Im √λ| from numpy.linalg.eigvals of M⁻¹K (the benchmark's baseline)."""
    lam = np.linalg.eigvals(np.linalg.solve(M, K))
    return np.max(np.abs(np.sqrt(lam.astype(complex)).imag), axis=-1)


def _random_points(n_points, seed=7):
    """Random-but-realistic undamped 4×4 points: SPD stiffness, diagonal masses and a
    circulatory (skew) friction part scaled to give a mix of stable and unstable points."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, (n_points, 4))
    Q = rng.standard_normal((n_points, 4, 4)) * 0.8
    K = np.einsum("nij,nkj->nik", Q, Q) + rng.uniform(1, 30, (n_points, 4))[:, :, None] * np.eye(4)
    F = rng.standard_normal((n_points, 4, 4))
    K = K + rng.uniform(0, 1.5, (n_points, 1, 1)) * (F - np.swapaxes(F, 1, 2))
    return m[:, :, None] * np.eye(4), K


# --- complex_modes ---------------------------------------------------------------------------


def test_complex_modes_undamped_diagonal_closed_form():
    m = np.array([2.0, 1.0, 0.5])
    k = np.array([8.0, 9.0, 0.5])
    modes = complex_modes(np.diag(m), np.diag(k))
    omega = np.sort(np.sqrt(k / m))
    np.testing.assert_allclose(modes.s.imag, omega, rtol=1e-15)
    np.testing.assert_array_equal(modes.s.real, 0.0)
    np.testing.assert_allclose(modes.frequency_hz, omega / (2 * math.pi), rtol=1e-15)
    # mass-normalised, real positive: x = e_i / √m_i
    order = np.argsort(np.sqrt(k / m))
    expect = np.eye(3)[:, order] / np.sqrt(m[order])
    np.testing.assert_allclose(modes.shapes, expect, atol=1e-15)


def test_complex_modes_damped_batched_one_dof():
    """m s² + c s + k = 0 over a (3, 2) batch broadcast from (3,1,1,1) and (2,1,1)."""
    m = np.array([1.0, 2.0, 4.0]).reshape(3, 1, 1, 1)
    c = np.array([0.1, 3.0]).reshape(2, 1, 1)
    k = np.full((1, 1), 9.0)
    modes = complex_modes(m, k, c, both_signs=True)
    assert modes.s.shape == (3, 2, 2)
    mm, cc = np.broadcast_arrays(m[..., 0, 0], c[..., 0, 0])
    disc = np.sqrt((cc**2 - 4 * mm * 9.0).astype(complex))
    expect = np.sort_complex(np.stack([(-cc - disc) / (2 * mm), (-cc + disc) / (2 * mm)], -1))
    got = modes.s
    for e, g in zip(expect.reshape(-1, 2), got.reshape(-1, 2)):
        assert np.allclose(np.sort_complex(g), e, rtol=1e-13)
    zeta = damping_ratio(complex_modes(m, k, c).s)
    # ζ = −σ/|ω| with σ = −c/2m, ω = √(k/m − σ²) (all these modes are underdamped)
    sig = -cc / (2 * mm)
    np.testing.assert_allclose(zeta[..., 0], -sig / np.sqrt(9.0 / mm - sig**2), rtol=1e-12)


def test_complex_modes_shapes_solve_the_problem_and_are_normalised():
    rng = np.random.default_rng(3)
    M = np.diag([1.0, 2.0, 3.0, 0.5])
    K = rng.standard_normal((4, 4)) * 0.5 + np.diag([10.0, 20.0, 30.0, 15.0])
    C = 0.1 * np.eye(4) + 0.02 * rng.standard_normal((4, 4))
    for CC in (None, C):
        md = complex_modes(M, K, CC, both_signs=True)
        assert md.s.shape == (8,)
        for s, x in zip(md.s, md.shapes.T):
            Cm = CC if CC is not None else 0 * K
            r = (s * s * M + s * Cm + K) @ x
            assert np.linalg.norm(r) <= 1e-10 * np.linalg.norm(K)
            assert np.vdot(x, M @ x).real == pytest.approx(1.0, rel=1e-12)
            big = x[np.argmax(np.abs(x))]
            assert big.imag == 0 and big.real > 0
        # conjugate-symmetric spectrum, sorted by ω
        assert np.all(np.diff(md.s.imag) >= -1e-12)
        np.testing.assert_allclose(np.sort_complex(md.s), np.sort_complex(md.s.conj()), atol=1e-9)


def test_complex_modes_divergence_keeps_growing_root():
    modes = complex_modes(np.eye(2), np.diag([-4.0, 1.0]))
    np.testing.assert_allclose(modes.s, [2.0, 1j], atol=1e-15)


def test_complex_modes_bad_input():
    with pytest.raises(InputError, match="K"):
        complex_modes(np.eye(2), np.eye(3))
    with pytest.raises(InputError, match="M"):
        complex_modes(np.ones(3), np.eye(3))
    with pytest.raises(InputError, match="C"):
        complex_modes(np.eye(2), np.eye(2), np.full((2, 2), np.nan))


# --- damping helpers --------------------------------------------------------------------------


def test_component_damping_gives_each_component_its_ratio():
    m = np.array([0.4, 0.5, 3.0, 3.0])
    k = np.array([4.0e6, 6.0e6, 9.0e7, 9.0e7])
    ratios = [0.01, 0.02, 0.005, 0.005]
    C = component_damping(np.diag(m), np.diag(k), ratios)
    np.testing.assert_allclose(np.diag(C), 2 * np.array(ratios) * np.sqrt(k * m), rtol=1e-15)
    zeta = complex_modes(np.diag(m), np.diag(k), C).damping_ratio
    om = complex_modes(np.diag(m), np.diag(k), C).omega
    # 1-DOF closed form: s = ω_n(−ζ_i ± i√(1 − ζ_i²)), so −σ/|ω| = ζ_i/√(1 − ζ_i²)
    for w, z in zip(np.sqrt(k / m), ratios):
        i = np.argmin(np.abs(om - w * math.sqrt(1 - z * z)))
        assert om[i] == pytest.approx(w * math.sqrt(1 - z * z), rel=1e-12)
        assert zeta[i] == pytest.approx(z / math.sqrt(1 - z * z), rel=1e-10)


def test_component_damping_bad_input():
    with pytest.raises(InputError, match="ratios"):
        component_damping(np.eye(2), np.eye(2), [0.1, -0.1])
    with pytest.raises(InputError, match="ratios"):
        component_damping(np.eye(2), np.eye(2), [0.1, 0.1, 0.1])
    with pytest.raises(InputError, match="K"):
        component_damping(np.eye(2), np.ones((2, 2)), [0.1, 0.1])


# --- flutter_onset ----------------------------------------------------------------------------


def test_onset_doublet_splitting_real_then_coalescing_later():
    """Doublet at λ = 1 splits into real branches 1 ± p; branch 1 + p meets the mode at 2
    through a circulatory coupling βp: (p − 1)² = 4β²p² ⇒ p* = 1/(1 + 2β)."""
    beta = 0.5
    K0 = np.diag([1.0, 1.0, 2.0])
    K1 = np.array([[1.0, 0.0, beta], [0.0, -1.0, 0.0], [-beta, 0.0, 0.0]])
    r = flutter_onset(np.eye(3), K0, K1, p_max=2.0)
    assert r.start == "interior"
    assert r.p == pytest.approx(1 / (1 + 2 * beta), rel=1e-10)
    lam = (1 + r.p + 2) / 2
    assert r.omega == pytest.approx(math.sqrt(lam), rel=1e-8)
    assert r.modes in ((0, 2), (1, 2))


def test_onset_doublet_split_complex_at_zero_plus():
    """K0 = 4I, K1 skew: λ = 4 ± ip for every p > 0 — unstable from 0+."""
    K1 = np.array([[0.0, 1.0], [-1.0, 0.0]])
    r = flutter_onset(np.eye(2), 4 * np.eye(2), K1)
    assert (r.p, r.start, r.mechanism, r.modes) == (0.0, "doublet", "flutter", (0, 1))
    assert r.omega == pytest.approx(2.0, rel=1e-12)
    # σ = Im √(4 + ip) ≈ p/4
    assert r.growth_law == "linear" and r.growth_coefficient == pytest.approx(0.25, rel=1e-5)
    # the same with a zero damping matrix goes through the state-space path
    r2 = flutter_onset(np.eye(2), 4 * np.eye(2), K1, np.zeros((2, 2)))
    assert (r2.p, r2.start, r2.modes) == (0.0, "doublet", (0, 1))


def test_onset_doublet_with_equal_damping_moves_to_4gamma():
    """C = 2γI, λ = 4 ± ip: unstable iff |Im λ| > 2γ√(Re λ) = 4γ ⇒ p* = 4γ (toy derivation)."""
    K1 = np.array([[0.0, 1.0], [-1.0, 0.0]])
    gamma = 0.05
    r = flutter_onset(np.eye(2), 4 * np.eye(2), K1, 2 * gamma * np.eye(2))
    assert r.start == "interior"
    assert r.p == pytest.approx(4 * gamma, rel=1e-10)
    assert r.omega == pytest.approx(2.0, rel=1e-10)


def test_onset_already_unstable():
    K0 = np.array([[4.0, 1.0], [-1.0, 4.0]])
    r = flutter_onset(np.eye(2), K0, np.eye(2))
    assert (r.p, r.start, r.mechanism) == (0.0, "already", "flutter")


def test_onset_divergence():
    r = flutter_onset(np.eye(2), np.diag([1.0, 2.0]), np.diag([-1.0, 0.0]), p_max=3.0)
    assert (r.mechanism, r.modes, r.omega) == ("divergence", (0, 0), 0.0)
    assert r.p == pytest.approx(1.0, rel=1e-12)


def test_onset_stable_returns_none_including_defective_doublet():
    # symmetric perturbation: never unstable
    assert flutter_onset(np.eye(2), np.diag([1.0, 3.0]), np.diag([0.5, 0.1]), p_max=5) is None
    # Jordan block for every p > 0 (double real λ, no exponential growth): not unstable
    K1 = np.array([[0.0, -1.0], [0.0, 0.0]])
    assert flutter_onset(np.eye(2), 2 * np.eye(2), K1) is None


def _window_system(q, pc):
    """Two branches 1 + (p − pc) and 1 crossing at pc with circulatory coupling q: complex for
    |p − pc| < 2q — an instability window of width 4q."""
    K0 = np.array([[1.0 - pc, q], [-q, 1.0]])
    K1 = np.diag([1.0, 0.0])
    return K0, K1


@pytest.mark.parametrize("q", [1e-3, 1e-6, 2e-7])
def test_onset_finds_narrow_window(q):
    # q down to 2e-7: the window's |Im λ| ≤ q must clear the indicator's 1e-7·|λ| tolerance
    K0, K1 = _window_system(q, 0.7)
    r = flutter_onset(np.eye(2), K0, K1, p_max=2.0)
    assert r is not None and r.start == "interior"
    assert r.p == pytest.approx(0.7 - 2 * q, rel=1e-10)


def test_onset_reports_the_first_of_two_windows():
    """A narrow window at 0.7 ± 2e-6 before a wide instability from 1.5 − 0.6 = 0.9 on."""
    K0a, K1a = _window_system(1e-6, 0.7)
    K0b = np.array([[5.0 - 1.5, 0.3], [-0.3, 5.0]])
    K1b = np.diag([1.0, 0.0])
    K0 = np.zeros((4, 4))
    K1 = np.zeros((4, 4))
    K0[:2, :2], K0[2:, 2:] = K0a, K0b
    K1[:2, :2], K1[2:, 2:] = K1a, K1b
    K0[:2, :2] *= 10  # keep the two blocks' frequencies apart
    K1[:2, :2] *= 10
    r = flutter_onset(np.eye(4), K0, K1, p_max=2.0)
    assert r.p == pytest.approx(0.7 - 2e-6, rel=1e-10)
    # λ(0) = 3, 3.5, 5, 10: the window block's branches are the first and the last
    assert r.modes == (0, 3)


def test_onset_narrow_window_with_equal_damping():
    """Window system with C = 2γI: onset where q² − d²/4 = 4γ²(1 + d/2), d = p − pc:
    d = −4γ² − 2√(4γ⁴ − 4γ² + q²)."""
    q, pc = 1e-4, 0.7
    gamma = q / 4
    K0, K1 = _window_system(q, pc)
    r = flutter_onset(np.eye(2), K0, K1, 2 * gamma * np.eye(2), p_max=2.0)
    d = -4 * gamma**2 - 2 * math.sqrt(4 * gamma**4 - 4 * gamma**2 + q**2)
    assert r.p == pytest.approx(pc + d, rel=1e-10)


def test_onset_bad_input():
    with pytest.raises(InputError, match="p_max"):
        flutter_onset(np.eye(2), np.eye(2), np.eye(2), p_max=0.0)
    with pytest.raises(InputError, match="K1"):
        flutter_onset(np.eye(2), np.eye(2), np.eye(3))
    with pytest.raises(InputError, match="M"):
        flutter_onset(np.zeros((2, 2)), np.eye(2), np.eye(2))


# --- growth_rates -----------------------------------------------------------------------------


def test_growth_rates_closed_form_matches_lapack():
    M, K = _random_points(40000)
    g = growth_rates(M, K, chunk=4096)
    ref = _lapack_sigma(M, K)
    scale = np.sqrt(np.trace(np.linalg.solve(M, K), axis1=1, axis2=2) / 4)
    band = SIGMA_TOL * scale
    assert 0.15 < np.mean(ref > band) < 0.6  # a real mix of stable and unstable points
    out = (ref > band) | (g.sigma > band)
    np.testing.assert_allclose(g.sigma[out], ref[out], rtol=1e-8)
    assert np.count_nonzero((g.sigma > band) != (ref > band)) == 0
    assert np.mean(g.fallback) < 0.01
    # the same with method="lapack" and with another chunk size
    gl = growth_rates(M, K, method="lapack")
    np.testing.assert_allclose(gl.sigma, ref, rtol=1e-9, atol=1e-13)
    np.testing.assert_array_equal(growth_rates(M, K, chunk=999).sigma, g.sigma)


def test_growth_rates_frequency_matches_lapack():
    M, K = _random_points(5000, seed=11)
    g = growth_rates(M, K)
    lam = np.linalg.eigvals(np.linalg.solve(M, K))
    r = np.sqrt(lam.astype(complex))
    k = np.argmax(np.abs(r.imag), axis=-1)
    om = np.abs(r.real[np.arange(len(k)), k])
    unstable = g.sigma > 1e-6
    np.testing.assert_allclose(g.omega[unstable], om[unstable], rtol=1e-9)
    assert np.all(np.isnan(g.omega[g.sigma == 0]))


def _degenerate_points():
    """Points built to defeat the closed form: each must fall back to LAPACK."""
    pts = []
    pts.append(np.diag([2.0, 2.0, 5.0, 7.0]))                        # exact doublet
    pts.append(np.diag([3.0, 3.0, 3.0, 3.0]))                        # fourfold root
    pts.append(np.diag([1.0, 1.0 + 1e-9, 4.0, 9.0]))                 # near-doublet
    J = np.diag([2.0, 2.0, 5.0, 7.0])
    J[0, 1] = 1e-3                                                   # Jordan block (defective)
    pts.append(J)
    # toy-like pair exactly at coalescence (Δ = 0) plus two other modes
    a = np.array([[1.2, 0.1732], [0.1732, 1.4]])
    K1 = np.array([[0.0, -1.0], [0.0, 0.0]])
    mu_c = ((a[0, 0] - a[1, 1]) ** 2 + 4 * a[0, 1] ** 2) / (4 * a[0, 1])
    B = np.zeros((4, 4))
    B[:2, :2] = a + mu_c * K1
    B[2:, 2:] = np.diag([5.0, 9.0])
    pts.append(B)
    B2 = B.copy()
    B2[:2, :2] = a + mu_c * (1 + 1e-9) * K1                          # just past coalescence
    pts.append(B2)
    # complex pair close to a real root from the other factor
    R = np.array([[3.0, 1e-4, 0, 0], [-1e-4, 3.0, 0, 0], [0, 0, 3.0 + 1e-5, 0], [0, 0, 0, 8.0]])
    pts.append(R)
    neg = np.diag([-1.0, 2.0, 3.0, 4.0]) - 3.0 * np.eye(4)          # negative trace
    pts.append(neg)
    return np.array(pts)


def test_growth_rates_ill_conditioned_points_fall_back_to_lapack():
    D = _degenerate_points()
    M = np.broadcast_to(np.eye(4), D.shape)
    g = growth_rates(M, D)
    assert np.all(g.fallback), g.fallback
    ref = _lapack_sigma(np.eye(4), D)
    np.testing.assert_array_equal(g.sigma, ref)
    # mixed into a batch of ordinary points, only they fall back
    Mr, Kr = _random_points(2000, seed=5)
    ok = ~growth_rates(Mr, Kr).fallback
    Mr, Kr = Mr[ok][:500], Kr[ok][:500]
    K = np.concatenate([Kr[:100], D, Kr[100:]])
    Mm = np.concatenate([Mr[:100], M, Mr[100:]])
    g2 = growth_rates(Mm, K)
    assert np.array_equal(np.flatnonzero(g2.fallback), 100 + np.arange(len(D)))


def test_growth_rates_general_and_shared_mass_matrix():
    Md, K = _random_points(3000, seed=9)
    rng = np.random.default_rng(1)
    S = rng.standard_normal((4, 4)) * 0.1
    Mg = np.diag([1.0, 1.5, 2.0, 0.7]) + S @ S.T  # full SPD M, shared by all points
    g = growth_rates(Mg, K)
    ref = _lapack_sigma(np.broadcast_to(Mg, K.shape), K)
    big = ref > 1e-6
    np.testing.assert_allclose(g.sigma[big], ref[big], rtol=1e-8)
    assert np.all((g.sigma > 1e-6) == big)
    # per-point full M, and a shared diagonal M
    g2 = growth_rates(np.broadcast_to(Mg, K.shape).copy(), K)
    np.testing.assert_allclose(g2.sigma, g.sigma, rtol=1e-10, atol=1e-14)
    g3 = growth_rates(np.diag([1.0, 2.0, 3.0, 4.0]), K)
    ref3 = _lapack_sigma(np.broadcast_to(np.diag([1.0, 2.0, 3.0, 4.0]), K.shape), K)
    np.testing.assert_allclose(g3.sigma[ref3 > 1e-6], ref3[ref3 > 1e-6], rtol=1e-8)


def test_growth_rates_entry_major_layout_and_batch_shape():
    M, K = _random_points(2000, seed=2)
    E = np.ascontiguousarray(K.reshape(-1, 16).T)
    Kem = np.moveaxis(E.reshape(4, 4, -1), -1, 0)
    np.testing.assert_array_equal(growth_rates(M, Kem).sigma, growth_rates(M, K).sigma)
    g = growth_rates(M.reshape(40, 50, 4, 4), K.reshape(40, 50, 4, 4))
    assert g.sigma.shape == (40, 50) and g.fallback.shape == (40, 50)


def test_growth_rates_damped_and_other_sizes():
    # 1-DOF damped: σ = −c/2m (underdamped)
    g = growth_rates(np.full((3, 1, 1), 2.0), np.full((3, 1, 1), 50.0),
                     np.array([0.4, 1.0, -0.2]).reshape(3, 1, 1))
    np.testing.assert_allclose(g.sigma, [-0.1, -0.25, 0.05], rtol=1e-12)
    np.testing.assert_allclose(g.omega, np.sqrt(25 - np.array([0.1, 0.25, 0.05]) ** 2),
                               rtol=1e-12)
    # n = 3 undamped goes through LAPACK
    K = np.diag([4.0, -9.0, 1.0])
    g = growth_rates(np.eye(3), K)
    assert g.sigma == pytest.approx(3.0) and g.omega == 0.0
    sigma, omega = g  # unpacks as (sigma, omega); fallback is an attribute
    assert sigma == g.sigma and omega == g.omega and not g.fallback


def test_growth_rates_bad_input():
    with pytest.raises(InputError, match="method"):
        growth_rates(np.eye(4), np.eye(4), method="fast")
    with pytest.raises(InputError, match="method"):
        growth_rates(np.eye(3), np.eye(3), method="closed")
    with pytest.raises(InputError, match="chunk"):
        growth_rates(np.eye(4), np.eye(4), chunk=0)


# --- the reference brake: flutter_onset against a dense LAPACK scan -------------------------


def _reference_models():
    assembly = pytest.importorskip("brakegen.assembly")
    params = pytest.importorskip("brakegen.params")
    return assembly.assemble(params.reference("paper"), orders=[2, 5, 6])


@pytest.mark.parametrize("damped", [False, True])
def test_onset_on_reference_brake_matches_dense_scan(damped):
    """The first μ with σ > 0 on a 4001-point LAPACK grid (batched eigvals of the 8×8 or 4×4
    problem) lies in the grid cell that contains flutter_onset's μ_c, for S = 2, 5, 6."""
    for model in _reference_models():
        M, K0, K1 = model.M, model.lining_stiffness, model.friction_stiffness
        C = component_damping(M, model.K, [0.01, 0.01, 0.002, 0.002]) if damped else None
        r = flutter_onset(M, K0, K1, C, p_max=2.0)
        assert r is not None and r.start == "interior"
        mu = np.linspace(0.0, 2.0, 4001)
        Ks = K0 + mu[:, None, None] * K1
        g = growth_rates(np.broadcast_to(M, Ks.shape), Ks, None if C is None else
                         np.broadcast_to(C, Ks.shape), method="lapack")
        band = 1e-7 * np.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M, K0)))))
        first = int(np.argmax(g.sigma > band))
        assert g.sigma[first] > band
        assert mu[first - 1] <= r.p <= mu[first], (model.S, r.p, mu[first])
        # and σ just above the onset is positive, just below it is not
        lo = growth_rates(M, K0 + r.p * (1 - 1e-6) * K1, C, method="lapack").sigma
        hi = growth_rates(M, K0 + r.p * (1 + 1e-6) * K1, C, method="lapack").sigma
        assert hi > 0 and lo <= band


def test_growth_rates_close_real_pair_stays_on_fast_path():
    """Two real roots 0.2 % apart (like the reference brake's two shoe modes) are stable
    whatever their exact split: no fallback, and σ of the complex pair elsewhere still exact."""
    K = np.diag([1.0, 1.002, 4.0, 4.5])
    K[2, 3], K[3, 2] = 0.4, -0.4  # (4, 4.5) block: λ = 4.25 ± i√(0.16 − 0.0625)
    g = growth_rates(np.eye(4), K[None])
    assert not g.fallback[0]
    assert g.sigma[0] == pytest.approx(_lapack_sigma(np.eye(4), K[None])[0], rel=1e-12)
    lam = 4.25 + 1j * math.sqrt(0.16 - 0.0625)
    assert g.sigma[0] == pytest.approx(abs(np.sqrt(lam).imag), rel=1e-12)


def test_growth_rates_on_reference_brake_grid():
    """μ × lining-modulus grid of the reference brake, S = 5 (two near-equal shoe modes and a
    merging drum pair): the closed form against LAPACK."""
    model = _reference_models()[1]
    mu = np.linspace(0.0, 1.0, 120)
    L = model.L * np.linspace(0.3, 3.0, 80)
    K = model.K - L[None, :, None, None] * (model.A + mu[:, None, None, None] * model.B)
    g = growth_rates(model.M, K)
    ref = _lapack_sigma(np.broadcast_to(model.M, K.shape), K)
    scale = np.sqrt(np.trace(np.linalg.solve(model.M, K), axis1=-2, axis2=-1) / 4)
    band = SIGMA_TOL * scale
    assert 0.2 < np.mean(ref > band) < 0.8
    out = (ref > band) | (g.sigma > band)
    np.testing.assert_allclose(g.sigma[out], ref[out], rtol=1e-8)
    assert np.count_nonzero((g.sigma > band) != (ref > band)) == 0
    assert np.mean(g.fallback) < 0.02


def test_onset_random_systems_against_dense_scan():
    """40 random 4-DOF systems (half with damping): flutter_onset is never later than the first
    unstable point of a 4001-point LAPACK grid, never None when the grid sees an instability,
    and the system is unstable just above the returned p."""
    rng = np.random.default_rng(5)
    mu = np.linspace(0.0, 2.0, 4001)
    for trial in range(40):
        m = rng.uniform(0.5, 2.0, 4)
        M = np.diag(m)
        Q = rng.standard_normal((4, 4))
        K0 = Q @ Q.T + np.diag(rng.uniform(1, 10, 4))
        F = rng.standard_normal((4, 4))
        K1 = (F - F.T) * rng.uniform(0.1, 3.0) + 0.3 * np.diag(rng.standard_normal(4))
        C = np.diag(rng.uniform(0, 0.3, 4)) * np.sqrt(m * np.diag(K0)) if trial % 2 else None
        r = flutter_onset(M, K0, K1, C, p_max=2.0)
        Ks = K0 + mu[:, None, None] * K1
        g = growth_rates(np.broadcast_to(M, Ks.shape), Ks,
                         None if C is None else np.broadcast_to(C, Ks.shape), method="lapack")
        band = 1e-6 * np.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M, K0)))))
        unstable = np.flatnonzero(g.sigma > band)
        if r is None:
            assert len(unstable) == 0, trial
            continue
        if len(unstable):
            assert r.p <= mu[unstable[0]] + 1e-12, trial
        above = growth_rates(M, K0 + (r.p * (1 + 1e-7) + 1e-12) * K1, C, method="lapack")
        assert above.sigma > 0, trial


# --- flutter_onsets: every branch -------------------------------------------------------------


def test_onsets_lists_both_windows_and_skips_the_restabilisation():
    """The narrow window 0.7 ± 2e-6 (it restabilises at 0.7 + 2e-6) and the wide instability
    from 0.9 on: two onsets, in order, each with its own branches."""
    from brakegen.stability import flutter_onsets

    K0a, K1a = _window_system(1e-6, 0.7)
    K0b = np.array([[5.0 - 1.5, 0.3], [-0.3, 5.0]])
    K1b = np.diag([1.0, 0.0])
    K0 = np.zeros((4, 4))
    K1 = np.zeros((4, 4))
    K0[:2, :2], K0[2:, 2:] = 10 * K0a, K0b
    K1[:2, :2], K1[2:, 2:] = 10 * K1a, K1b
    found = flutter_onsets(np.eye(4), K0, K1, p_max=2.0)
    assert [o.p for o in found] == [pytest.approx(0.7 - 2e-6, rel=1e-10), pytest.approx(0.9, rel=1e-10)]
    assert found[0].modes == (0, 3) and found[1].modes == (1, 2)
    assert found[1].omega == pytest.approx(math.sqrt((3.5 + 0.9 + 5.0) / 2), rel=1e-8)  # at 0.9


def test_onsets_of_random_systems_match_the_dense_scan():
    """30 random 6-DOF systems (half damped): flutter_onsets and the dense state-space scan list
    the same onsets (μ within 1e-6; frequency within 1e-3 relative — at a steep coalescence the
    dense scan's point, up to 1e-6 off, sits where ω has already moved by ~σ²/2ω)."""
    from brakegen.stability import flutter_onsets
    from brakegen.stability.dense import dense_onsets

    rng = np.random.default_rng(11)
    several = 0
    for trial in range(30):
        m = rng.uniform(0.5, 2.0, 6)
        Q = rng.standard_normal((6, 6))
        K0 = Q @ Q.T + np.diag(rng.uniform(1, 10, 6))
        F = rng.standard_normal((6, 6))
        K1 = (F - F.T) * rng.uniform(0.1, 1.5) + 0.3 * np.diag(rng.standard_normal(6))
        C = np.diag(rng.uniform(0, 0.1, 6)) * np.sqrt(m * np.diag(K0)) if trial % 2 else None
        got = flutter_onsets(np.diag(m), K0, K1, C, p_max=2.0)
        ref = dense_onsets(np.diag(m), K0, K1, C, p_max=2.0)
        assert len(got) == len(ref), (trial, [o.p for o in got], [o.p for o in ref])
        for o, r in zip(got, ref):
            assert o.p == pytest.approx(r.p, abs=1e-6), trial
            assert o.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-3), trial
        several += len(got) > 1
    assert several >= 5  # the draw does exercise more than one onset per system


def test_onsets_in_a_frequency_band_are_the_full_list_filtered():
    """f_max_hz resolves only the branches in (1.2×) the band: the same onsets as the full scan
    filtered to the band, on random 8-DOF systems whose frequencies spread over a decade."""
    from brakegen.stability import flutter_onsets

    rng = np.random.default_rng(21)
    compared = 0
    for trial in range(12):
        w = np.sort(rng.uniform(1.0, 10.0, 8))
        K0 = np.diag(w**2)
        F = rng.standard_normal((8, 8))
        K1 = (F - F.T) * rng.uniform(0.5, 3.0)
        C = np.diag(0.01 * w) if trial % 2 else None
        f_max = float(w[4] / (2 * np.pi))
        full = [o for o in flutter_onsets(np.eye(8), K0, K1, C, p_max=2.0) if o.frequency_hz <= f_max]
        band = flutter_onsets(np.eye(8), K0, K1, C, p_max=2.0, f_max_hz=f_max)
        assert [round(o.p, 9) for o in band] == [round(o.p, 9) for o in full], trial
        compared += len(full)
    assert compared >= 5


def test_first_onset_in_a_band_is_the_first_of_the_band_list():
    from brakegen.stability import flutter_onsets

    rng = np.random.default_rng(21)
    for trial in range(12):
        w = np.sort(rng.uniform(1.0, 10.0, 8))
        F = rng.standard_normal((8, 8))
        K1 = (F - F.T) * rng.uniform(0.5, 3.0)
        f_max = float(w[4] / (2 * np.pi))
        args = (np.eye(8), np.diag(w**2), K1)
        first = flutter_onset(*args, p_max=2.0, f_max_hz=f_max)
        every = flutter_onsets(*args, p_max=2.0, f_max_hz=f_max)
        assert (first is None) == (not every), trial
        if first is not None:
            assert first.p == every[0].p, trial


def test_block_damping_reduces_to_component_damping_and_annihilates_rigid_motion():
    """One coordinate per group, diagonal M and K: the classical 2ζ√(km) (component_damping).
    A coupled group with a rigid-body (null) direction e of K: C e = 0, exactly on the
    coordinates whose K column is exactly zero."""
    from brakegen.stability import block_damping, component_damping

    rng = np.random.default_rng(11)
    m, k, z = rng.uniform(1, 3, 4), rng.uniform(1e3, 1e5, 4), rng.uniform(0, 0.1, 4)
    got = block_damping(np.diag(m), np.diag(k), [np.array([i]) for i in range(4)], z)
    np.testing.assert_allclose(got, component_damping(np.diag(m), np.diag(k), z), rtol=1e-13, atol=0)
    # a 3-coordinate component: coordinate 0 is free (K column 0), 1–2 a coupled pair
    X = rng.standard_normal((3, 3))
    M = X @ X.T + 3 * np.eye(3)
    K = np.zeros((3, 3))
    K[1:, 1:] = [[2e4, -5e3], [-5e3, 1e4]]
    C = block_damping(M, K, [np.arange(3)], [0.03])
    assert np.all(C[0] == 0) and np.all(C[:, 0] == 0)
    # each elastic mode decays at exactly ζ: −σ/|s| = 0.03
    from brakegen.stability import complex_modes

    cm = complex_modes(M, K, C)
    elastic = cm.s[np.abs(cm.s) > 1.0]
    assert elastic.size == 2
    np.testing.assert_allclose(-elastic.real / np.abs(elastic), 0.03, rtol=1e-10)
