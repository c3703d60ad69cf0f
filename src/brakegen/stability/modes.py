"""Complex modes of M ẍ + C ẋ + K x = 0, damping ratios and modal (component) damping.

Conventions: see :mod:`brakegen.stability`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.errors import InputError
from brakegen.stability._inputs import _mass_inverse_apply, _square


@dataclass(frozen=True)
class ComplexModes:
    """Eigenvalues ``s`` (..., m) and displacement mode shapes ``shapes`` (..., n, m), column k
    belonging to ``s[..., k]``; m = n (default, the ω ≥ 0 half) or 2n (``both_signs=True``)."""

    s: np.ndarray
    shapes: np.ndarray

    @property
    def sigma(self) -> np.ndarray:
        """Growth rates Re s, 1/s."""
        return self.s.real

    @property
    def omega(self) -> np.ndarray:
        """Circular frequencies Im s, rad/s."""
        return self.s.imag

    @property
    def frequency_hz(self) -> np.ndarray:
        """Im s / 2π, Hz."""
        return self.s.imag / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """ζ = −σ/|ω| (dimensionless; negative = unstable; ±inf/NaN where ω = 0)."""
        return damping_ratio(self.s)


def damping_ratio(s) -> np.ndarray:
    """ζ = −Re s / |Im s| for eigenvalues ``s`` (any shape). Negative ζ means the mode grows.

    Where ω = 0 (a real eigenvalue) ζ is −inf, +inf or NaN (s = 0) by IEEE division.
    """
    s = np.asarray(s, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -s.real / np.abs(s.imag)


def complex_modes(M, K, C=None, *, both_signs: bool = False) -> ComplexModes:
    """Eigenvalues s = σ + iω (rad/s) and mode shapes of ``M ẍ + C ẋ + K x = 0``, batched.

    Parameters: M, K, C of shape (..., n, n), leading axes broadcast; ``C=None`` means
    undamped.

    Ordering: the 2n eigenvalues of the real system come in conjugate pairs. They are sorted
    by ω ascending, then σ ascending for equal ω; by default only the upper half (the last n
    of that order) is returned — one eigenvalue per mode, every ω ≥ 0 — so an undamped stable
    system gives ``s = iω_k`` with ω_1 ≤ … ≤ ω_n, ``ω_k = √λ_k`` of ``K x = λ M x``. Real
    eigenvalues (divergence, over-damping) have ω = 0 and sort first; the upper half keeps the
    larger-σ ones (for divergence the growing root +√(−λ)). A flutter pair of an undamped
    system appears as σ + iω and −σ + iω. ``both_signs=True`` returns all 2n.

    Mode shapes: the displacement part x (n entries) of each eigenvector, normalised so that
    ``xᴴ M x = 1`` (mass-normalised for real modes; the symmetric part of M is used) and the
    entry of largest modulus is real and positive.

    Method: undamped — eigenvalues/vectors of M⁻¹K (LAPACK geev), s = ±i√λ. Damped — the
    2n×2n state-space matrix [[0, I], [−M⁻¹K, −M⁻¹C]].
    """
    M = _square("M", M)
    n = M.shape[-1]
    K = _square("K", K, n)
    batch = np.broadcast_shapes(M.shape[:-2], K.shape[:-2])
    if C is None:
        A = _mass_inverse_apply(M, np.broadcast_to(K, batch + (n, n)))
        lam, vec = np.linalg.eig(A)
        root = 1j * np.sqrt(lam.astype(complex))  # principal root: Im(root) >= 0
        s = np.concatenate([root, -root], axis=-1)
        X = np.concatenate([vec, vec], axis=-1).astype(complex)
    else:
        C = _square("C", C, n)
        batch = np.broadcast_shapes(batch, C.shape[:-2])
        Mb = np.broadcast_to(M, batch + (n, n))
        MinvK = _mass_inverse_apply(Mb, np.broadcast_to(K, batch + (n, n)))
        MinvC = _mass_inverse_apply(Mb, np.broadcast_to(C, batch + (n, n)))
        S = np.zeros(batch + (2 * n, 2 * n))
        S[..., :n, n:] = np.eye(n)
        S[..., n:, :n] = -MinvK
        S[..., n:, n:] = -MinvC
        s, vec = np.linalg.eig(S)
        X = vec[..., :n, :]
    # sort by (ω, σ); the exact ties of conjugate/±root construction keep pairs adjacent
    order = np.lexsort((s.real, s.imag), axis=-1)
    s = np.take_along_axis(s, order, axis=-1)
    X = np.take_along_axis(X, order[..., None, :], axis=-1)
    if not both_signs:
        s = s[..., n:]
        X = X[..., n:]
    Ms = 0.5 * (M + np.swapaxes(M, -1, -2))
    norm2 = np.einsum("...ik,...ij,...jk->...k", X.conj(), np.broadcast_to(Ms, batch + (n, n)), X).real
    with np.errstate(invalid="ignore", divide="ignore"):
        X = X / np.sqrt(np.abs(norm2))[..., None, :]
    kbig = np.argmax(np.abs(X), axis=-2)[..., None, :]
    big = np.take_along_axis(X, kbig, axis=-2)
    phase = np.where(big == 0, 1.0, big / np.abs(np.where(big == 0, 1.0, big)))
    X = X / phase
    np.put_along_axis(X, kbig, np.abs(big), axis=-2)  # exactly real, not real + 1e-18j
    return ComplexModes(s=s, shapes=X)


# ----------------------------------------------------------------------------------------------
# component (modal) damping


def component_damping(M, K, ratios) -> np.ndarray:
    """Viscous damping from a damping ratio per component mode: ``C = diag(2 ζ_i √(k_ii m_ii))``.

    M, K: the *component* (uncoupled) mass and stiffness matrices, diagonal, shape (..., n, n) —
    for the brake, M = diag(m_ss, m_sp, m_d, m_d) and K = diag(k_ss, k_sp, k_d, k_d) before the
    lining is added. ``ratios``: ζ_i ≥ 0 per coordinate, shape broadcastable to (..., n); for
    the brake pass ``[ζ_trailing, ζ_leading, ζ_drum, ζ_drum]`` (the drum doublet shares one
    ratio). Each component mode on its own then decays as ``e^{−ζ_i ω_i t}``, ω_i = √(k_ii/m_ii).
    Returns C (N·s/m in the units of M, K), shape (..., n, n).

    ζ_i here is the classical ratio c/(2√(km)) = −σ/|s| of the uncoupled mode; the
    :func:`damping_ratio` ζ = −σ/|ω| of the same mode is ζ_i/√(1 − ζ_i²) (0.005 % larger at 1 %).
    """
    M = _square("M", M)
    n = M.shape[-1]
    K = _square("K", K, n)
    for name, a in (("M", M), ("K", K)):
        if np.any(a * (1.0 - np.eye(n)) != 0):
            raise InputError(f"{name}: component_damping needs the diagonal component-mode matrix")
    try:
        z = np.asarray(ratios, dtype=float)
    except (TypeError, ValueError):
        raise InputError("ratios: must be real damping ratios, one per coordinate") from None
    if z.ndim == 0 or z.shape[-1] not in (1, n):
        raise InputError(f"ratios: need one damping ratio per coordinate ({n}), got shape {z.shape}")
    if not np.all(np.isfinite(z)) or np.any(z < 0):
        raise InputError("ratios: damping ratios must be finite and >= 0")
    m = np.diagonal(M, axis1=-2, axis2=-1)
    k = np.diagonal(K, axis1=-2, axis2=-1)
    if np.any(m <= 0) or np.any(k < 0):
        raise InputError("M, K: component masses must be > 0 and stiffnesses >= 0")
    c = 2.0 * z * np.sqrt(k * m)
    return c[..., :, None] * np.eye(n)


def block_damping(M, K, groups, ratios) -> np.ndarray:
    """Viscous damping from a damping ratio per *component*, for coupled coordinates.

    The generalisation of :func:`component_damping` to components with several coordinates
    (the Ritz model: a shoe's rigid and flexural coordinates are not M-orthogonal, an
    extensible ring order has coupled amplitudes). For each group g of coordinate indices
    (a component) with ratio ζ_g, the component on its own — M_gg, K_gg, no coupling to the
    other groups — has modes Φ (mass-normalised, Φᵀ M_gg Φ = I) and circular frequencies ω_k;
    its damping block is C_gg = M_gg Φ diag(2 ζ_g ω_k) Φᵀ M_gg, so each of its modes decays as
    ``e^{−ζ_g ω_k t}`` (and −σ/|s| = ζ_g exactly, |s| = ω_k). Zero-frequency (rigid-body) modes
    get no damping. Blocks between groups, and coordinates in no group, are zero.

    M, K: (n, n) symmetric, K_gg ≥ 0 (the component's own stiffness: for a shoe, its strain
    energy plus its supports, not the lining). Coordinates with an all-zero column of K_gg get
    exactly zero rows and columns of C (they are null vectors of K_gg, which C annihilates
    analytically). ``groups``: a sequence of index arrays;
    ``ratios``: one ζ ≥ 0 per group. Returns C (n, n) in the units of M and K (N·s/m).
    For diagonal M, K and one coordinate per group this is ``diag(2 ζ_i √(k_ii m_ii))``.
    """
    import scipy.linalg as sl

    M = _square("M", M)
    n = M.shape[-1]
    K = _square("K", K, n)
    if M.ndim != 2:
        raise InputError("block_damping: one system at a time (M, K of shape (n, n))")
    ratios = np.asarray(ratios, dtype=float)
    if ratios.shape != (len(groups),) or not np.all(np.isfinite(ratios)) or np.any(ratios < 0):
        raise InputError(f"ratios: need one finite damping ratio >= 0 per group ({len(groups)})")
    C = np.zeros((n, n))
    for idx, zeta in zip(groups, ratios):
        idx = np.asarray(idx, dtype=int)
        if zeta == 0 or idx.size == 0:
            continue
        Mg, Kg = M[np.ix_(idx, idx)], K[np.ix_(idx, idx)]
        lam, phi = sl.eigh(0.5 * (Kg + Kg.T), 0.5 * (Mg + Mg.T))
        # λ of a rigid-body mode is 0 to round-off (±1e-12·max λ): no damping for it. The
        # round-off must be cut, not only its negative half: a shoe held by its supports in all
        # but one combination of x, y, rotation has λ ≈ +6e-6 of 1e14 there, whose √ damped a
        # rigid motion (and moved a slow damped onset by 1e-4 between a brake and its scaled twin)
        tol = 1e-12 * float(np.max(np.abs(lam), initial=0.0))
        omega = np.sqrt(np.where(lam > tol, lam, 0.0))
        MP = Mg @ phi
        Cg = (MP * (2.0 * zeta * omega)) @ MP.T
        # A coordinate that the component's own stiffness does not hold at all (K_gg column
        # exactly 0: a free shoe's rigid motions) is a null vector e of K_gg, and C e = 0
        # exactly (e is M-orthogonal to every mode with ω > 0). Set it so, not to round-off:
        # a rotation that nothing holds must stay recognisably free (stability's condensation).
        null = ~np.any(Kg != 0, axis=0)
        Cg[null, :] = 0.0
        Cg[:, null] = 0.0
        C[np.ix_(idx, idx)] = Cg
    return C
