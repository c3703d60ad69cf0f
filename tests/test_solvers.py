"""The onset solvers behind one protocol (:mod:`brakegen.stability.solvers`): the tracking solver
against the dense state-space scan (random n×n systems, undamped and damped; a Ritz brake) and
against closed forms (a 1e-4-wide instability window and the 2-DOF toy, hidden in a rotated
20-DOF system among branches that cross them without coupling)."""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from brakegen.errors import InputError
from brakegen.stability import solvers
from brakegen.toy import ToyModel

ROOT = Path(__file__).resolve().parents[1]


def _same(got, ref, mu_tol=1e-6, rel_hz=1e-3, label=""):
    assert len(got) == len(ref), (label, [o.p for o in got], [o.p for o in ref])
    for o, r in zip(got, ref):
        assert o.p == pytest.approx(r.p, abs=mu_tol), label
        assert o.frequency_hz == pytest.approx(r.frequency_hz, rel=rel_hz, abs=1e-9), label


def test_solvers_by_name_and_a_bad_name():
    assert solvers.get("tracking").name == "tracking" and solvers.get("dense").name == "dense"
    assert solvers.get().name == "tracking"
    with pytest.raises(InputError, match=r'solver: .*"tracking", "dense"'):
        solvers.get("newton")


@pytest.mark.parametrize("n, damped", [(8, False), (8, True), (16, False), (16, True),
                                       (24, False), (32, False), (24, True)])
def test_tracking_equals_dense_on_random_systems(n, damped):
    """Random n-DOF systems (SPD stiffness, circulatory + diagonal friction part, modal damping):
    the tracking solver lists the same onsets as the dense scan (μ within 1e-6, frequency within
    1e-3 relative), through both the protocol's ``onsets`` and ``first``."""
    rng = np.random.default_rng(100 + n + damped)
    m = rng.uniform(0.5, 2.0, n)
    Q = rng.standard_normal((n, n))
    K0 = Q @ Q.T / n + np.diag(rng.uniform(1, 10, n))
    F = rng.standard_normal((n, n))
    K1 = (F - F.T) * rng.uniform(0.1, 0.5) / math.sqrt(n) + 0.3 * np.diag(rng.standard_normal(n))
    C = np.diag(rng.uniform(0, 0.05, n)) * np.sqrt(m * np.diag(K0)) if damped else None
    args = (np.diag(m), K0, K1, C)
    ref = solvers.get("dense").onsets(*args, p_max=2.0)
    got = solvers.get("tracking").onsets(*args, p_max=2.0)
    assert ref  # the draw exercises onsets
    _same(got, ref, label=(n, damped))
    first = solvers.get("tracking").first(*args, p_max=2.0)
    assert first.p == pytest.approx(ref[0].p, abs=1e-6)


def _hidden(q, pc, toy, rest, c=(0.0, 0.0, 0.0), seed=5):
    """M = I, K0 + pK1 = Rᵀ diag(window, toy, rest) R with R a random rotation, C = Rᵀ diag(c₀I,
    c₁I, c₂I) R: the window block (branches 1 + (p − pc) and 1, circulatory coupling q: complex
    for |p − pc| < 2q), the toy's 2×2 block and a symmetric block (real branches only, crossing
    the others without coupling), each with equal damping of its own — the spectrum is the
    blocks', so the onsets are the closed forms."""
    rng = np.random.default_rng(seed)
    n = 4 + rest
    K0 = np.zeros((n, n))
    K1 = np.zeros((n, n))
    K0[:2, :2] = [[1.0 - pc, q], [-q, 1.0]]
    K1[:2, :2] = np.diag([1.0, 0.0])
    M2, K0t, K1t, _ = toy.matrices()
    K0[2:4, 2:4], K1[2:4, 2:4] = K0t / M2[0, 0], K1t / M2[0, 0]
    S, _ = np.linalg.qr(rng.standard_normal((rest, rest)))
    K0[4:, 4:] = S @ np.diag(np.linspace(0.25, 3.0, rest)) @ S.T
    T, _ = np.linalg.qr(rng.standard_normal((rest, rest)))
    K1[4:, 4:] = T @ np.diag(rng.uniform(-0.05, 0.6, rest)) @ T.T
    R, _ = np.linalg.qr(rng.standard_normal((n, n)))
    C = None if not any(c) else R.T @ np.diag([c[0]] * 2 + [c[1]] * 2 + [c[2]] * rest) @ R
    return np.eye(n), R.T @ K0 @ R, R.T @ K1 @ R, C


@pytest.mark.parametrize("damped", [False, True])
def test_a_narrow_window_and_the_toy_hidden_in_a_rotated_system(damped):
    """The window 0.7 ± 5e-5 (width 1e-4) and the toy's μ_c, hidden in a rotated 20-DOF system:
    both onsets, at their closed forms (undamped: 0.7 − 2q and μ_c; damped, window c = 2γ: pc + d,
    d = −4γ² − 2√(4γ⁴ − 4γ² + q²), toy c = 0.02: μ_c(c) = μ_c(0) + c²ω_c²/(k3 k12), toy.py) and
    nothing else; the window's restabilisation is no onset. The dense scan agrees (its grid
    step is 1e-3: it sees the window only because a grid point falls inside it)."""
    q, pc = 2.5e-5, 0.7
    gamma, c_toy = (q / 4, 0.02) if damped else (0.0, 0.0)
    toy = ToyModel(m=1.0, k1=2.0, k2=1.2, k3=2.0, c=c_toy)
    args = _hidden(q, pc, toy, 16, c=(2 * gamma, c_toy, 0.01 if damped else 0.0))
    if damped:
        d = -4 * gamma**2 - 2 * math.sqrt(4 * gamma**4 - 4 * gamma**2 + q**2)
        window = pc + d
        assert toy.critical_friction() - replace(toy, c=0.0).critical_friction() > 1e-3  # resolved
    else:
        window = pc - 2 * q
    mu_toy = toy.critical_friction()  # μ_c(c), toy.py's closed form
    got = solvers.get("tracking").onsets(*args, p_max=2.0)
    assert [o.p for o in got] == [pytest.approx(mu_toy, rel=1e-9), pytest.approx(window, rel=1e-9)]
    assert got[0].omega == pytest.approx(toy.onset_omega(), rel=1e-6)
    assert got[1].omega == pytest.approx(1.0, rel=1e-4)
    ref = solvers.get("dense").onsets(*args, p_max=2.0)
    _same(got, ref)


@pytest.mark.parametrize("p_max, n_scan", [(4.0, None), (8.0, None), (2.0, 8)])
def test_the_narrow_window_whatever_the_first_grid(p_max, n_scan):
    """The undamped 1e-4 window of the test above on first-grid intervals of 1/16 to 1/4: a pair
    at one end of an interval and no pair at its midpoint (a third branch near) was exempt from
    the order-exchange rule without its D being checked, and the window between the nodes was
    passed over (found only for intervals ≤ 1/32). Both onsets at their closed forms."""
    q, pc = 2.5e-5, 0.7
    toy = ToyModel(m=1.0, k1=2.0, k2=1.2, k3=2.0, c=0.0)
    args = _hidden(q, pc, toy, 16)
    kw = {} if n_scan is None else {"n_scan": n_scan}
    from brakegen.stability import flutter_onsets

    got = flutter_onsets(*args, p_max=p_max, **kw)
    assert [o.p for o in got] == [pytest.approx(toy.critical_friction(), rel=1e-9), pytest.approx(pc - 2 * q, rel=1e-9)]


def test_a_damped_ritz_brake_whose_onset_shares_its_interval_with_a_restabilisation():
    """A random damped Ritz brake (55 DOF; bench/ritz_onset_check.py, seed 12, brake 53) on a
    coarse first grid (16 intervals): the onset at μ ≈ 0.8312 (2817 Hz) lies in an interval in
    which another mode restabilises, so the count of growing modes does not rise across it; the
    bracket was bisected on that count and the onset lost. Tracking = the dense scan (every onset,
    μ_c within 1e-6, 0.1 Hz)."""
    from brakegen import params, ritz_analysis

    text = params.reference_text_with(drum_max_order=7, shoe_modes={"symmetric": 6, "antisymmetric": 5},
                                      friction_at="neutral")
    brake = params.loads(text)
    for key, value in {"leading.arc": 127.14542083085404, "leading.start": 13.51549764659216,
                       "trailing.arc": 103.36464367574953, "trailing.start": 197.66589639452758,
                       "drum.E": 101592522911.04712, "lining.E": 376939315.49444383,
                       "lining.thickness": 0.006649704924173225, "model.damping.drum": 0.001409407967576699,
                       "model.damping.leading": 0.005888462642901336,
                       "model.damping.trailing": 0.018033974637131456}.items():
        brake = brake.with_value(key, value)
    s = ritz_analysis.system(brake)
    assert s.C is not None and s.M.shape == (55, 55)
    from brakegen.stability import flutter_onsets

    got = flutter_onsets(s.M, s.K0, s.K1, s.C, p_max=1.0, f_max_hz=1e4, n_scan=16)
    ref = solvers.get("dense").onsets(s.M, s.K0, s.K1, s.C, p_max=1.0, f_max_hz=1e4)
    assert any(abs(o.p - 0.8312) < 1e-3 for o in ref)
    _same(got, ref, rel_hz=1e-4)


def test_a_handoff_in_one_cell_of_the_dense_grid():
    """One window closes and another opens inside the same cell of the dense scan's grid (step
    1e-3): the count of growing modes is the same at both grid points, so the new window shows
    only in the frequencies of the growing modes. Two circulatory blocks (branches λ0 + (p − pc)
    and λ0, coupling q: complex for |p − pc| < 2q) at λ0 = 1 and 2, rotated into 12 DOF among
    uncoupled real branches: onsets at the closed forms pc − 2q = 0.4997 and 0.6006, nothing else
    (the first window's end at 0.6003 is no onset), from both solvers."""
    rng = np.random.default_rng(3)
    blocks = [(1.0, 0.55, 0.02515), (2.0, 0.70, 0.0497)]  # (λ0, pc, q)
    n = 12
    K0, K1 = np.zeros((n, n)), np.zeros((n, n))
    for b, (lam, pc, q) in enumerate(blocks):
        i = slice(2 * b, 2 * b + 2)
        K0[i, i] = [[lam - pc, q], [-q, lam]]
        K1[i, i] = np.diag([1.0, 0.0])
    K0[4:, 4:] = np.diag(np.linspace(0.3, 3.0, n - 4))
    K1[4:, 4:] = np.diag(rng.uniform(-0.2, 0.5, n - 4))
    R, _ = np.linalg.qr(rng.standard_normal((n, n)))
    args = (np.eye(n), R.T @ K0 @ R, R.T @ K1 @ R)
    from brakegen.stability.band import NEUTRAL, normalised_growth
    from brakegen.stability.dense import _eigs

    cell = _eigs(*args, None, [0.600, 0.601])
    assert np.count_nonzero(normalised_growth(cell[0]) > NEUTRAL) == np.count_nonzero(normalised_growth(cell[1]) > NEUTRAL) > 0
    want = [pc - 2 * q for _, pc, q in blocks]
    got = solvers.get("tracking").onsets(*args, p_max=2.0)
    assert [o.p for o in got] == [pytest.approx(w, rel=1e-9) for w in want]
    ref = solvers.get("dense").onsets(*args, p_max=2.0)
    assert [o.p for o in ref] == [pytest.approx(w, abs=1e-9) for w in want]
    assert [o.omega for o in got] == [pytest.approx(math.sqrt(lam + 0.5 * (w - pc)), rel=1e-6)
                                      for (lam, pc, _), w in zip(blocks, want)]


def _passing_pair(q, n=10, seed=5):
    """Two oscillators whose frequencies cross (λ = 1 + p/2 and 1.21, at p = 0.42), damped very
    differently (ζ = 0.1 % and 5 %: σ ≈ −0.001 and −0.055), coupled circulatorily by q, rotated
    into n DOF among uncoupled damped oscillators: (M, K0, K1, C)."""
    rng = np.random.default_rng(seed)
    K0, K1, C = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    K0[:2, :2] = [[1.0, q], [-q, 1.21]]
    K1[:2, :2] = np.diag([0.5, 0.0])
    C[:2, :2] = np.diag([2 * 0.001 * 1.1, 2 * 0.05 * 1.1])
    lam = np.linspace(0.3, 3.0, n - 2)
    K0[2:, 2:], K1[2:, 2:] = np.diag(lam), np.diag(rng.uniform(-0.2, 0.5, n - 2))
    C[2:, 2:] = np.diag(2 * 0.02 * np.sqrt(lam))
    R, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return np.eye(n), R.T @ K0 @ R, R.T @ K1 @ R, R.T @ C @ R


@pytest.mark.parametrize("q", [0.02, 0.0170957])
def test_damped_branches_passing_in_frequency(q):
    """Two damped branches pass each other in ω with σ far apart (Δσ ≈ 0.054 ≫ the change of Δω
    over a scan interval, so the scan does not halve at their passage): their coupling lifts the
    light one's σ above 0 in a window around the passage — 0.26…0.56 for q = 0.02, and
    (just above the threshold, max σ/|s| ≈ 6e-7) one narrower than the scan's first grid
    cell for q = 0.0170957. Reference: the root of the largest σ of the state-space eigenvalues
    (numpy eigvals, a fine grid and brentq); one onset from each solver."""
    from scipy.optimize import brentq

    M, K0, K1, C = _passing_pair(q)
    n = len(M)

    def sigma(p):
        S = np.block([[np.zeros((n, n)), np.eye(n)], [-(K0 + p * K1), -C]])
        return float(np.max(np.linalg.eigvals(S).real))

    grid = np.linspace(0.0, 1.0, 4001)
    up = np.flatnonzero(np.diff((np.array([sigma(p) for p in grid]) > 0).astype(int)) == 1)
    assert len(up) == 1
    want = brentq(sigma, grid[up[0]], grid[up[0] + 1], xtol=1e-15)
    width = np.count_nonzero(np.array([sigma(p) for p in grid]) > 0) * (grid[1] - grid[0])
    assert width > 0.25 if q == 0.02 else width < 1 / 64
    got = solvers.get("tracking").onsets(M, K0, K1, C, p_max=1.0)
    assert [o.p for o in got] == [pytest.approx(want, rel=1e-9)]
    assert len(solvers.get("dense").onsets(M, K0, K1, C, p_max=1.0)) == 1


def test_a_pair_complex_from_zero_grows_at_the_band_edge():
    """λ = 1 ± i(q + cp) (K0 = [[1, q], [−q, 1]], K1 = c·[[0, 1], [−1, 0]]): complex for every
    p ≥ 0 but growing beyond the band (σ/|s| = (q + cp)/2 > 5e-8, to O(y²)) only from
    p = (1e-7 − q)/c = 0.09 — there is no coalescence to walk back to; both solvers give the
    band's edge."""
    q, c = 1e-8, 1e-6
    K0 = np.array([[1.0, q], [-q, 1.0]])
    K1 = c * np.array([[0.0, 1.0], [-1.0, 0.0]])
    for name in ("tracking", "dense"):
        got = solvers.get(name).onsets(np.eye(2), K0, K1, p_max=2.0)
        assert [o.p for o in got] == [pytest.approx((1e-7 - q) / c, rel=1e-8)], name


@pytest.fixture(scope="module")
def small_ritz():
    """The reference brake on a smaller Ritz basis (drum orders 0…6, 3 flexural modes per
    family + rigid: 41 DOF) — the 77-DOF basis is in bench/onset_speed.py (its dense scan
    takes ~30 s)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from ritz_vs_fe import ritz

    from brakegen import params

    return ritz(params.reference("paper"), None, "surface", orders=6, modes=3)


def test_tracking_equals_dense_on_a_ritz_brake(small_ritz):
    """Every onset 0 ≤ μ ≤ 2 of the 41-DOF Ritz brake (the whole spectrum, to ~280 kHz: ten
    onsets) and those below 10 kHz: tracking = dense, μ_c within 1e-6."""
    s = small_ritz
    ref = solvers.get("dense").onsets(s.M, s.K0, s.K1, p_max=2.0)
    got = solvers.get("tracking").onsets(s.M, s.K0, s.K1, p_max=2.0)
    assert len(ref) >= 5
    _same(got, ref, rel_hz=1e-6)
    band = solvers.get("tracking").onsets(s.M, s.K0, s.K1, p_max=2.0, f_max_hz=10e3)
    _same(band, [o for o in ref if o.frequency_hz <= 10e3], rel_hz=1e-6)
    assert len(band) >= 1
