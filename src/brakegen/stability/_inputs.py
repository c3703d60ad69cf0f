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


def _free_coordinates(K0: np.ndarray, K1: np.ndarray, C: np.ndarray | None) -> np.ndarray:
    """Coordinates j on which no force depends: column j of K0, K1 (and C) exactly zero.

    A free shoe's rotation about the drum centre is one (it never opens the lining gap, SPEC
    §10): friction may push it, nothing holds it, so it drifts (s = 0 for every p) without
    growing. Its exact zero eigenvalue would come back from LAPACK as ±√ε·ω_max — a spurious
    "divergence" — so such coordinates are condensed out exactly (:func:`_condense`)."""
    cols = np.all(K0 == 0, axis=0) & np.all(K1 == 0, axis=0)
    if C is not None:
        cols &= np.all(C == 0, axis=0)
    return np.flatnonzero(cols)


def _condense(M, K0, K1, C, free):
    """The system of the other coordinates r, exact when K0, K1, C vanish on columns ``free``:
    the rows of ``free`` give ẍ_f = −M_ff⁻¹(M_fr ẍ_r + C_fr ẋ_r + K_fr x_r), and substituting
    into the rows of r leaves M′ = M_rr − M_rf M_ff⁻¹ M_fr and X′ = X_rr − M_rf M_ff⁻¹ X_fr for
    X = K0, K1, C. Its eigenvalues are those of the full system less the free drift (s = 0)."""
    keep = np.setdiff1d(np.arange(M.shape[0]), free)
    if len(free) == 0:
        return M, K0, K1, C
    G = M[np.ix_(keep, free)] @ np.linalg.inv(M[np.ix_(free, free)])

    def reduce(X):
        return X[np.ix_(keep, keep)] - G @ X[np.ix_(free, keep)]
    return reduce(M), reduce(K0), reduce(K1), None if C is None else reduce(C)
