"""Stability sweeps of a ``basis = "ritz"`` brake: one whole-brake system per grid point.

The grid, its validation and its point order are :mod:`brakegen.sweep`'s (the same axes, keys
and limits). What differs is the model: the Ritz system couples every drum order, so each point
has one largest growth rate, not one per order. As in the paper model, μ and the lining
stiffness L enter only through K + K_sup − L·A − μ·L·B, so friction and lining axes are *fast*
(one n × n eigenvalue problem per point) and every other axis is *slow* (one assembly per
combination, :func:`brakegen.ritz_analysis.system`).

Per point (SPEC §10, "Stability output"): the eigenvalues s = σ + iω of M s² + C s + K(μ) = 0
(batched LAPACK: ``eigvals`` of M⁻¹K, or of the state-space matrix when damped) restricted to
the model's band |ω| < 2π·f_max (the truncated basis's top modes are not converged and may go
unstable at tiny μ); ``growth_rate`` is the largest σ among them, ``frequency_hz`` its ω/2π.
Undamped, a mode that is not growing by the stated verdict of :mod:`brakegen.stability.band`
has σ = 0 exactly (its computed σ is round-off), and a point where none grows has frequency
NaN, as in the paper sweep. Coordinates nothing holds (a free shoe's rotation: zero columns of
K + K_sup, A, B and C) are condensed out first — their exact s = 0 drift is no growth.

Memory: points are solved ``chunk`` at a time (default 256: 256 × n² doubles, 12 MB at
n = 77); one slow combination's matrices are held at a time when the slow axes lead, else all
of them (at most :data:`MAX_HELD`).
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from brakegen.errors import InputError
from brakegen.params import Brake
from brakegen.sweep import Axis, Chunk, _variant, check_axes, fast_values

#: Points solved per batched eigenvalue call.
CHUNK = 256
#: Most slow combinations whose matrices are held when a fast axis precedes a slow one.
MAX_HELD = 2_000


def _reduced(brake: Brake):
    """(M, K + K_sup, A, B, C) of one brake with its free coordinates condensed out."""
    from brakegen import ritz_analysis
    from brakegen.stability._inputs import _condense, _free_coordinates

    sys = ritz_analysis.system(brake)
    Ks = sys.K + sys.K_sup
    # a column is free for every L > 0 and μ exactly when it is zero in K + K_sup, A and B
    free = _free_coordinates(np.abs(Ks) + np.abs(sys.A), sys.B, sys.C)
    M, Ks_r, A_r, C_r = _condense(sys.M, Ks, sys.A, sys.C, free)
    _, B_r, _, _ = _condense(sys.M, sys.B, sys.B, None, free)
    return M, Ks_r, A_r, B_r, C_r


def _growth(M, K, C, band: float) -> tuple[np.ndarray, np.ndarray]:
    """Largest σ in the band and its frequency (Hz), for M (n, n), a stack K (N, n, n), C or None."""
    from brakegen.stability.band import growing

    n = M.shape[-1]
    MK = np.linalg.solve(M, K)
    if C is None:
        # s² = −λ: of each pair ±i√λ keep ω = Re √λ ≥ 0 with the pair's larger σ = |Im √λ|
        r = np.sqrt(np.linalg.eigvals(MK).astype(complex))
        s = np.abs(r.imag) + 1j * r.real
    else:
        A = np.zeros((K.shape[0], 2 * n, 2 * n))
        A[:, :n, n:] = np.eye(n)
        A[:, n:, :n] = -MK
        A[:, n:, n:] = -np.linalg.solve(M, C)
        s = np.linalg.eigvals(A)
    inside = np.abs(s.imag) < band
    sigma = np.where(inside, s.real, -np.inf)
    if C is None:  # undamped: σ of a mode that is not growing by the verdict is round-off
        # (the verdict `stability` gives: |s|max over the whole spectrum, not the band's alone)
        grows = growing(s) & inside
        sigma = np.where(grows, s.real, np.where(inside, 0.0, -np.inf))
    k = np.argmax(sigma, axis=-1)[:, None]
    best = np.take_along_axis(sigma, k, axis=-1)[:, 0]
    freq = np.abs(np.take_along_axis(s, k, axis=-1)[:, 0].imag) / (2 * math.pi)
    if C is None:
        freq = np.where(best > 0, freq, np.nan)  # every mode neutral: none is "largest"
    return np.where(np.isfinite(best), best, np.nan), freq


def run(brake: Brake, axes: list[Axis], chunk: int = CHUNK, progress=None) -> Iterator[Chunk]:
    """The sweep of a Ritz brake: :class:`~brakegen.sweep.Chunk` results in order, each with
    ``growth_rate`` and ``frequency_hz`` of shape (1, points). Validation first (as
    :func:`brakegen.sweep.run`); ``progress(done, total)`` is called as held slow
    combinations are assembled."""
    if brake.model.ritz is None:
        raise InputError(f'{brake.source}: model.basis = "paper"; this needs basis = "ritz"')
    check_axes(brake, axes)
    shape = tuple(len(a.values) for a in axes)
    slow = [i for i, a in enumerate(axes) if not a.fast]
    slow_axes = [axes[i] for i in slow]
    slow_shape = tuple(shape[i] for i in slow)
    n_slow = math.prod(slow_shape)
    n_fast = math.prod(n for i, n in enumerate(shape) if i not in slow)
    stream = slow == list(range(len(slow)))
    cache: dict[int, tuple] = {}

    def matrices(j: int):
        if j not in cache:
            if stream:
                cache.clear()  # slow-major order: combination j is never needed again
            index = np.unravel_index(j, slow_shape) if slow_shape else ()
            cache[j] = _reduced(_variant(brake, slow_axes, [a.values[i] for a, i in zip(slow_axes, index)]))
        return cache[j]

    if not stream:
        if n_slow > MAX_HELD:
            raise InputError(f"--vary: {n_slow} combinations of the slow axes after a fast axis need their "
                             f"matrices held (> {MAX_HELD}); give the slow axes first (before friction and lining.*)")
        for j in range(n_slow):
            if progress is not None:
                progress(j, n_slow)
            matrices(j)
    return _chunks(brake, axes, shape, slow, slow_shape, n_fast, stream, matrices, chunk)


def _chunks(brake, axes, shape, slow, slow_shape, n_fast, stream, matrices, chunk) -> Iterator[Chunk]:
    band = 2 * math.pi * brake.model.ritz.f_max
    total = math.prod(shape)
    for start in range(0, total, chunk):
        flat = np.arange(start, min(start + chunk, total))
        index, coords, mu, L = fast_values(brake, axes, shape, flat)
        combo = (flat // n_fast if stream else
                 (np.ravel_multi_index(tuple(index[i] for i in slow), slow_shape) if slow else np.zeros_like(flat)))
        sigma = np.empty(flat.size)
        freq = np.empty(flat.size)
        for j in np.unique(combo):  # points of one slow combination share M, K, A, B, C
            at = np.flatnonzero(combo == j)
            M, Ks, A, B, C = matrices(int(j))
            K = Ks - L[at, None, None] * A - (L[at] * mu[at])[:, None, None] * B
            sigma[at], freq[at] = _growth(M, K, C, band)
        yield Chunk(start, coords, sigma[None, :], freq[None, :])
