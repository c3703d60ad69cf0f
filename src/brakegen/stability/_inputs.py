"""Input checking shared by the stability modules: square real arrays, M⁻¹ applied.

Conventions: see :mod:`brakegen.stability`.
"""

from __future__ import annotations

import math

import numpy as np

from brakegen.errors import InputError


def _square(name: str, a, n: int | None = None) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: must be a real array of shape (..., n, n)") from None
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2] or arr.shape[-1] == 0:
        raise InputError(f"{name}: must have shape (..., n, n), got {arr.shape}")
    if n is not None and arr.shape[-1] != n:
        raise InputError(f"{name}: must be {n}×{n} like M, got {arr.shape[-2]}×{arr.shape[-1]}")
    # one sum instead of an elementwise pass (inf − inf and NaN make it non-finite); the full
    # check only runs when the sum is not finite, to tell overflow from bad entries
    if not math.isfinite(float(np.sum(arr))) and not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: entries must be finite")
    return arr


def _mass_inverse_apply(M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """M⁻¹ X, by division when M is diagonal (the common case) and by LU otherwise."""
    n = M.shape[-1]
    off = M.reshape(M.shape[:-2] + (n * n,))[..., [i for i in range(n * n) if i % (n + 1)]]
    if not np.any(off):
        d = np.diagonal(M, axis1=-2, axis2=-1)
        if np.any(d == 0):
            raise InputError("M: the mass matrix must be invertible (zero on its diagonal)")
        return X / d[..., :, None]
    try:
        return np.linalg.solve(*np.broadcast_arrays(M, X))
    except np.linalg.LinAlgError:
        raise InputError("M: the mass matrix must be invertible") from None
