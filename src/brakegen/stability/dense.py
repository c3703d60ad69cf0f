"""The brute-force onset: a dense scan of the state-space eigenvalues, refined by bisection.

This is the independent check of :func:`~brakegen.stability.flutter_onset` (tests and
``make bench``) and the baseline it is timed against. It shares nothing with the adaptive
solver but the definition of "growing" (:mod:`brakegen.stability.band`): no mass
normalisation, no eigenvalue derivatives, no branch tracking — the 2n × 2n state-space matrix
[[0, I], [−M⁻¹K, −M⁻¹C]] of every grid point (undamped systems too) through batched
``numpy.linalg.eigvals``, the first grid point with a growing mode, and bisection between it
and the grid point before:

- on σ against the round-off of the neutral modes when some mode decays clearly at the left
  end (damped: σ ∝ p − p_c crosses zero at the onset, which the band's edge would miss by
  NEUTRAL/g′);
- on the band (σ > NEUTRAL·|s|) otherwise (undamped: a coalescence, σ ∝ √(p − p_c), so the
  band's edge is the onset to ~(NEUTRAL/g′)², tiny unless the coupling is very weak).

What it can miss: an instability window narrower than the grid step that lies between two
grid points. Cost: ``n_grid`` eigenvalue problems of size 2n plus ~50 per onset for the
bisection. :func:`dense_onsets` lists every onset (each grid cell where the number of growing
modes rises, each rise bisected until all of it is found), the check of :func:`~brakegen.stability.flutter_onsets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.stability._inputs import _condense, _free_coordinates
from brakegen.stability.band import NEUTRAL, normalised_growth


@dataclass(frozen=True)
class DenseOnset:
    """p: the onset; frequency_hz: |Im s|/2π of the growing mode there; evaluations: solves."""

    p: float
    frequency_hz: float
    evaluations: int


def _state(M, K, C):
    n = M.shape[-1]
    Minv = np.linalg.inv(M)
    S = np.zeros(K.shape[:-2] + (2 * n, 2 * n))
    S[..., :n, n:] = np.eye(n)
    S[..., n:, :n] = -Minv @ K
    if C is not None:
        S[..., n:, n:] = -Minv @ C
    return S


def _eigs(M, K0, K1, C, p):
    p = np.atleast_1d(np.asarray(p, dtype=float))
    return np.linalg.eigvals(_state(M, K0 + p[:, None, None] * K1, C))


def dense_onset(M, K0, K1, C=None, p_max: float = 2.0, n_grid: int = 2001) -> DenseOnset | None:
    """First p in [0, p_max] with a growing mode, on an ``n_grid``-point grid, then bisected
    to 1e-13 relative. None when no grid point grows."""
    found = dense_onsets(M, K0, K1, C, p_max, n_grid, first_only=True)
    return found[0] if found else None


def dense_onsets(M, K0, K1, C=None, p_max: float = 2.0, n_grid: int = 2001, *,
                 first_only: bool = False) -> list[DenseOnset]:
    """Every grid cell where the number of growing modes rises, each bisected to 1e-13
    relative (p = 0 when modes grow already at the first grid point)."""
    M, K0, K1 = (np.asarray(a, dtype=float) for a in (M, K0, K1))
    C = None if C is None else np.asarray(C, dtype=float)
    # coordinates nothing holds (a free shoe's rotation) drift without growing: condensed out
    M, K0, K1, C = _condense(M, K0, K1, C, _free_coordinates(K0, K1, C))
    grid = np.linspace(0.0, float(p_max), int(n_grid))
    g = normalised_growth(_eigs(M, K0, K1, C, grid))
    count = np.count_nonzero(g > NEUTRAL, axis=-1)
    evaluations = len(grid)
    out: list[DenseOnset] = []
    if count[0] > 0:
        s = _eigs(M, K0, K1, C, 0.0)[0]
        out.append(DenseOnset(0.0, abs(s[int(np.argmax(normalised_growth(s)))].imag) / (2 * math.pi),
                              evaluations))
    for k in np.flatnonzero(count[1:] > count[:-1]) + 1:
        lo, before = float(grid[k - 1]), int(count[k - 1])
        while before < count[k] and not (first_only and out):  # several onsets in one cell
            p, f, after, used = _bisect(M, K0, K1, C, lo, float(grid[k]), before)
            evaluations += used
            out.append(DenseOnset(p, f, evaluations))
            lo, before = p, after
    return out


def _bisect(M, K0, K1, C, lo, hi, before):
    """Bisect [lo, hi] for the p where more than ``before`` modes grow; (p, Hz, the number
    growing there, solves)."""
    # some mode clearly decaying at lo (damped): count modes with σ above the round-off of the
    # neutral ones (|g| ≤ NEUTRAL at lo, e.g. of an undamped component) — σ ∝ p − p_c crosses
    # zero at the onset, which the band's edge would miss by NEUTRAL/g′; all modes neutral
    # (undamped): count on the band (σ ∝ √(p − p_c): its edge is the onset to ~(NEUTRAL/g′)²)
    s_lo = _eigs(M, K0, K1, C, lo)[0]
    g_lo = normalised_growth(s_lo)
    neutral = np.abs(g_lo) <= NEUTRAL
    on_sign = not np.all(neutral)
    noise = 10 * float(np.max(np.abs(s_lo.real[neutral]), initial=0.0)) + 1e-13 * np.abs(s_lo).max()

    def growing(s):
        return s.real > noise if on_sign else normalised_growth(s) > NEUTRAL

    used = 1
    while hi - lo > 1e-13 * hi:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        used += 1
        if np.count_nonzero(growing(_eigs(M, K0, K1, C, mid)[0])) > before:
            hi = mid
        else:
            lo = mid
    s_hi = _eigs(M, K0, K1, C, hi)[0]
    s_lo = _eigs(M, K0, K1, C, lo)[0]
    # the new one: growing at hi, farthest from every mode growing at lo
    cand = s_hi[growing(s_hi)]
    old = s_lo[growing(s_lo)]
    if len(old):
        new = cand[int(np.argmax(np.min(np.abs(cand[:, None] - old[None, :]), axis=1)))]
    else:
        new = cand[int(np.argmax(normalised_growth(cand)))] if len(cand) else s_hi[0]
    return hi, abs(new.imag) / (2 * math.pi), int(np.count_nonzero(growing(s_hi))), used + 2
