"""The brute-force onset: a dense scan of the state-space eigenvalues, refined by bisection.

This is the independent check of :func:`~brakegen.stability.flutter_onset` (tests and
``make bench``) and the baseline it is timed against. It shares nothing with the adaptive
solver but the definition of "growing" (:mod:`brakegen.stability.band`): no mass
normalisation, no eigenvalue derivatives, no branch tracking — the 2n × 2n state-space matrix
[[0, I], [−M⁻¹K, −M⁻¹C]] of every grid point (undamped systems too) through batched
``numpy.linalg.eigvals``, the first grid point with a growing mode, and bisection between it
and the grid point before:

- on σ against the round-off of the neutral modes when the system is damped and some mode
  decays clearly at the left end (σ ∝ p − p_c crosses zero at the onset, which the band's
  edge would miss by NEUTRAL/g′);
- on the band (σ > NEUTRAL·|s|) otherwise (undamped: a coalescence, σ ∝ √(p − p_c), so the
  band's edge is the onset to ~(NEUTRAL/g′)², tiny unless the coupling is very weak). When
  the new growing pair is complex already at the band's edge (a weak coupling), its
  coalescence — the sign change of Re (s₁ − s₂)² of the pair — is bisected too, and is the
  onset if it lies within ``WEAK`` = 1e-3·p before the edge (the adaptive solver's rule: a
  coupling weaker still is no growth until the band's edge).

What it can miss: an instability window narrower than the grid step that lies between two
grid points. (A mode restabilising in the same cell as another starts to grow leaves the count
of growing modes unchanged; such a cell is found by the frequencies of the growing modes and
re-scanned finer — until that, a random Ritz brake's onset went unseen by this check while the
tracking solver had it right.) Cost: ``n_grid`` eigenvalue problems of size 2n plus ~50 per onset for the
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
                 first_only: bool = False, f_max_hz: float | None = None) -> list[DenseOnset]:
    """Every grid cell where a mode starts to grow, each onset bisected to 1e-13 relative (p = 0
    when modes grow already at the first grid point).

    A cell is searched when the number of growing modes rises across it, or — a *handoff*, one
    mode restabilising and another starting to grow in the same cell, which leaves the count
    unchanged — when a mode growing at its right end has no growing mode at its left end within
    :data:`HANDOFF` of its frequency. A handoff cell is re-scanned on a sub-grid of
    :data:`SUB_GRID` points (twice at most), where the two events fall in different cells.
    ``f_max_hz`` (Hz): only growing modes below 1.2 × it are looked at for handoffs (the top of
    a Ritz basis grows and moves fast and would send every cell to the sub-grid); rises of the
    count are searched at every frequency, as before."""
    M, K0, K1 = (np.asarray(a, dtype=float) for a in (M, K0, K1))
    C = None if C is None else np.asarray(C, dtype=float)
    # coordinates nothing holds (a free shoe's rotation) drift without growing: condensed out
    M, K0, K1, C = _condense(M, K0, K1, C, _free_coordinates(K0, K1, C))
    band = math.inf if f_max_hz is None else 1.2 * 2 * math.pi * float(f_max_hz)
    grid = np.linspace(0.0, float(p_max), int(n_grid))
    s = _eigs(M, K0, K1, C, grid)
    count = np.count_nonzero(normalised_growth(s) > NEUTRAL, axis=-1)
    used = [len(grid)]
    out: list[DenseOnset] = []
    if count[0] > 0:
        s0 = s[0]
        out.append(DenseOnset(0.0, abs(s0[int(np.argmax(normalised_growth(s0)))].imag) / (2 * math.pi),
                              used[0]))

    def scan(grid, s, count, depth):
        for k in range(1, len(grid)):
            if first_only and out:
                return
            if count[k] > count[k - 1]:
                lo, before = float(grid[k - 1]), int(count[k - 1])
                while before < count[k] and not (first_only and out):  # several onsets in one cell
                    p, f, after, n = _bisect(M, K0, K1, C, lo, float(grid[k]), before)
                    used[0] += n
                    if after <= before:
                        # the sign test sees no new growing mode in [lo, grid[k]] (its σ is
                        # below the neutral modes' round-off): the band's rise is bisected
                        # instead — before this, the loop repeated the same bisection forever
                        p, f, after, n = _bisect(M, K0, K1, C, lo, float(grid[k]), before, on_band=True)
                        used[0] += n
                        if after <= before:
                            break
                    out.append(DenseOnset(p, f, used[0]))
                    lo, before = p, after
            elif depth < 2 and _handoff(s[k - 1], s[k], band):
                sub = np.linspace(float(grid[k - 1]), float(grid[k]), SUB_GRID)
                s_sub = _eigs(M, K0, K1, C, sub)
                used[0] += SUB_GRID - 2
                scan(sub, s_sub, np.count_nonzero(normalised_growth(s_sub) > NEUTRAL, axis=-1), depth + 1)

    scan(grid, s, count, 0)
    return out


#: A mode growing at a cell's right end with no mode growing at its left end within this
#: relative frequency is a new one (a growing branch moves ~1e-4 per cell of the 2001-point grid).
HANDOFF = 2e-3
#: Points of the sub-grid a handoff cell is re-scanned on.
SUB_GRID = 17


def _handoff(s_lo, s_hi, band) -> bool:
    """Some mode below ``band`` (rad/s) grows at hi with no growing mode at lo near its
    frequency (upper half-plane; a divergence at ω = 0)."""
    def growing(s):
        w = np.abs(s[(normalised_growth(s) > NEUTRAL) & (s.imag >= 0)].imag)
        return w[w <= band]

    hi, lo = growing(s_hi), growing(s_lo)
    if not len(hi):
        return False
    if not len(lo):
        return True
    gap = np.min(np.abs(hi[:, None] - lo[None, :]), axis=1)
    return bool(np.any(gap > HANDOFF * np.maximum(hi, 1e-300)))


def _bisect(M, K0, K1, C, lo, hi, before, on_band: bool = False):
    """Bisect [lo, hi] for the p where more than ``before`` modes grow; (p, Hz, the number
    growing there, solves). Undamped: the onset is the coalescence, which may lie a little
    before the band's edge (``_coalescence``). ``on_band``: count on the band even when damped."""
    # some mode clearly decaying at lo (damped): count modes with σ above the round-off of the
    # neutral ones (|g| ≤ NEUTRAL at lo, e.g. of an undamped component) — σ ∝ p − p_c crosses
    # zero at the onset, which the band's edge would miss by NEUTRAL/g′; all modes neutral
    # (undamped): count on the band (σ ∝ √(p − p_c): its edge is the onset to ~(NEUTRAL/g′)²)
    s_lo = _eigs(M, K0, K1, C, lo)[0]
    g_lo = normalised_growth(s_lo)
    neutral = np.abs(g_lo) <= NEUTRAL
    # (undamped, every mode is neutral but the mirrored pairs ±σ of those growing already:
    # those are no sign to bisect on)
    on_sign = C is not None and not np.all(neutral) and not on_band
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
    used += 2
    if not on_sign:
        new = _new(s_hi[growing(s_hi)], s_lo[growing(s_lo)], s_hi)
        if new.imag != 0:
            p_c, omega, extra = _coalescence(M, K0, K1, C, lo, hi, new)
            used += extra
            if p_c < lo:  # a weak coupling: the pair merged before it grew beyond the band
                return p_c, omega / (2 * math.pi), int(np.count_nonzero(growing(s_hi))), used
    cand, old = s_hi[growing(s_hi)], s_lo[growing(s_lo)]
    new = _new(cand, old, s_hi)
    return hi, abs(new.imag) / (2 * math.pi), int(np.count_nonzero(growing(s_hi))), used


def _new(cand, old, s_hi):
    """The new growing eigenvalue: growing at hi (``cand``), farthest from every mode growing
    at lo (``old``)."""
    if len(old):
        return cand[int(np.argmax(np.min(np.abs(cand[:, None] - old[None, :]), axis=1)))]
    return cand[int(np.argmax(normalised_growth(cand)))] if len(cand) else s_hi[0]


#: The coalescence of a pair is its onset when the pair grows beyond the band within this
#: fraction of p past it; otherwise the band's edge is (as in the adaptive solver).
WEAK = 1e-3


def _coalescence(M, K0, K1, C, lo, hi, new):
    """Where the undamped pair of ``new`` (growing at hi) merges: the sign change of
    Re (s1 − s2)² of the two upper-half eigenvalues nearest it (−(√λ1 − √λ2)² < 0 while the
    pair is real, 4 (Im √λ)² > 0 once it is complex; a symmetric function of the pair, O(ε)
    accurate although each member carries √ε there), searched on [hi/(1 + WEAK), lo] and
    bisected to 1e-13 relative. (p_c, the pair's ω there, solves)."""
    target = 1j * abs(new.imag)

    def pair(p):
        s = _eigs(M, K0, K1, C, p)[0]
        up = s[s.imag > 0]
        k = np.argsort(np.abs(up - target))[:2]
        d = up[k[0]] - up[k[1]]
        return float((d * d).real), 1j * float(np.mean(up[k].imag))

    used = 1
    f_lo, t = pair(lo)
    if f_lo <= 0:
        return hi, abs(new.imag), used  # real at lo: the band's edge is the coalescence (~1e-14)
    # the coalescence counts only within WEAK·p of the band's edge: a coupling weaker than that
    # is no growth (σ/|s| ≤ NEUTRAL) until the edge
    b, a = lo, max(hi / (1 + WEAK), 0.0)
    if pair(a)[0] > 0:
        return hi, abs(new.imag), used + 1
    used += 1
    while b - a > 1e-13 * b:
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        used += 1
        if pair(mid)[0] > 0:
            b = mid
        else:
            a = mid
    return b, abs(pair(b)[1].imag), used + 1
