"""Unit-cube points of a study, reproducible whatever the chunking (scipy.stats.qmc, NumPy).

A study of N *base points* in d scattered keys is cut into seed blocks of :data:`BLOCK` base
points. Block b draws from its own child ``numpy.random.SeedSequence(seed, spawn_key=(b,))`` —
the b-th child that ``SeedSequence(seed).spawn`` would hand out — so any chunk (a run of whole
blocks) is generated where it is evaluated, from (seed, block) alone, and the points do not
depend on the scheduler, the number of workers or the chunk size.

Samplers:

- ``random``: ``Generator.random`` of the block's child (plain Monte-Carlo);
- ``lhs``: ``scipy.stats.qmc.LatinHypercube`` per block (each block of BLOCK points is a Latin
  hypercube of its own; the last block holds the remainder);
- ``sobol``: the Saltelli design (Saltelli 2010) of ``scipy.stats.sobol_indices``: one scrambled
  ``scipy.stats.qmc.Sobol`` sequence in 2d dimensions seeded from ``SeedSequence(seed)``, read at
  the block's offset (``fast_forward``); base point j gives the rows A_j (first d coordinates),
  B_j (last d) and AB_j^(i) (A_j with coordinate i from B_j), i = 1 … d — d + 2 evaluations per
  base point, N a power of 2 (the points' balance needs it, as scipy's own estimator does).

Rows are numbered base point by base point: row = j·(rows per point) + k, k = 0 for A (the only
row with ``random``/``lhs``), 1 for B, 1 + i for AB^(i).
"""

from __future__ import annotations

import numpy as np

from brakegen.errors import InputError

SAMPLERS = ("random", "sobol", "lhs")

#: Base points per seed block (a power of 2: Sobol' offsets stay balanced).
BLOCK = 256


def rows_per_point(sampler: str, d: int) -> int:
    """Evaluations per base point: d + 2 for the Saltelli design, else 1."""
    return d + 2 if sampler == "sobol" else 1


def check(sampler: str, samples: int, d: int) -> None:
    if sampler not in SAMPLERS:
        raise InputError(f"--sampler {sampler!r}: allowed: {', '.join(SAMPLERS)}")
    if sampler == "sobol" and (samples & (samples - 1)):
        lo = 1 << (samples.bit_length() - 1)
        raise InputError(f"--samples {samples}: --sampler sobol needs a power of 2 (the Sobol' "
                         f"points balance only then), e.g. {lo} or {2 * lo}")
    if sampler == "sobol" and d < 1:
        raise InputError("--sampler sobol: needs at least one --scatter key")


def _child(seed: int, block: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(block,)))


def unit_points(sampler: str, seed: int, d: int, samples: int, start: int, stop: int) -> np.ndarray:
    """Unit-cube rows of base points ``start … stop − 1`` (both multiples of :data:`BLOCK`, or
    stop = samples): shape ((stop − start)·rows_per_point, d), in row order (module docstring)."""
    if start % BLOCK:
        raise ValueError("start must be a multiple of BLOCK")
    if sampler == "sobol":
        from scipy.stats import qmc

        engine = qmc.Sobol(2 * d, scramble=True, seed=np.random.default_rng(np.random.SeedSequence(seed)))
        if start:
            engine.fast_forward(start)
        # block by block: scipy warns about balance for a first draw that is not a power of 2
        ab = np.concatenate([engine.random(min(lo + BLOCK, stop) - lo) for lo in range(start, stop, BLOCK)])
        a, b = ab[:, :d], ab[:, d:]
        out = np.empty((stop - start, d + 2, d))
        out[:, 0], out[:, 1] = a, b
        for i in range(d):
            out[:, 2 + i] = a
            out[:, 2 + i, i] = b[:, i]
        return out.reshape(-1, d)
    parts = []
    for lo in range(start, stop, BLOCK):
        n = min(lo + BLOCK, samples) - lo
        rng = _child(seed, lo // BLOCK)
        if sampler == "random":
            parts.append(rng.random((n, d)))
        else:
            from scipy.stats import qmc

            parts.append(qmc.LatinHypercube(d, seed=rng).random(n) if d else np.empty((n, 0)))
    return np.concatenate(parts) if parts else np.empty((0, d))
