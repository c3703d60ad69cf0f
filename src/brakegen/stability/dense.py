"""The brute-force onset: a dense scan of the state-space eigenvalues, refined by bisection.

This is the independent check of :func:`~brakegen.stability.flutter_onset` (tests and
``make bench``) and the baseline it is timed against. It shares nothing with the adaptive
solver but the definition of "growing" (:mod:`brakegen.stability.band`): no mass
normalisation, no eigenvalue derivatives, no branch tracking — the 2n × 2n state-space matrix
[[0, I], [−M⁻¹K, −M⁻¹C]] of every grid point (undamped systems too) through batched
``numpy.linalg.eigvals``, the first grid point with a growing mode, and bisection between it
and the grid point before:

- on max σ against the round-off of the neutral modes when some mode decays clearly at the
  left end (damped: σ ∝ p − p_c crosses zero at the onset, which the band's edge would miss by
  NEUTRAL/g′);
- on the band (some mode with σ > NEUTRAL·|s|) otherwise (undamped: a coalescence,
  σ ∝ √(p − p_c), so the band's edge is the onset to ~(NEUTRAL/g′)², tiny unless the coupling
  is very weak).

What it can miss: an instability window narrower than the grid step that lies between two
grid points. Cost: ``n_grid`` eigenvalue problems of size 2n plus ~50 for the bisection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    M, K0, K1 = (np.asarray(a, dtype=float) for a in (M, K0, K1))
    C = None if C is None else np.asarray(C, dtype=float)
    grid = np.linspace(0.0, float(p_max), int(n_grid))
    g = normalised_growth(_eigs(M, K0, K1, C, grid)).max(axis=-1)
    hits = np.flatnonzero(g > NEUTRAL)
    count = len(grid)
    if len(hits) == 0:
        return None
    k = int(hits[0])
    if k == 0:
        s = _eigs(M, K0, K1, C, 0.0)[0]
        j = int(np.argmax(normalised_growth(s)))
        return DenseOnset(0.0, abs(s[j].imag) / (2 * math.pi), count + 1)
    lo, hi = float(grid[k - 1]), float(grid[k])
    # some mode clearly decaying at lo (damped): bisect on max σ against the round-off of the
    # neutral modes (those with |g| ≤ NEUTRAL at lo, e.g. of an undamped component); all modes
    # neutral (undamped): the band
    s_lo = _eigs(M, K0, K1, C, lo)[0]
    g_lo = normalised_growth(s_lo)
    neutral = np.abs(g_lo) <= NEUTRAL
    on_sign = not np.all(neutral)
    noise = 10 * float(np.max(np.abs(s_lo.real[neutral]), initial=0.0)) + 1e-13 * np.abs(s_lo).max()
    while hi - lo > 1e-13 * hi:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        count += 1
        s = _eigs(M, K0, K1, C, mid)[0]
        up = s.real.max() > noise if on_sign else normalised_growth(s).max() > NEUTRAL
        if up:
            hi = mid
        else:
            lo = mid
    s = _eigs(M, K0, K1, C, hi)[0]
    s = s[int(np.argmax(normalised_growth(s)))]
    return DenseOnset(hi, abs(s.imag) / (2 * math.pi), count + 1)
