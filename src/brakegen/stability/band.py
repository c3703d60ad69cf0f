"""What "growing" means: the stated, scale-aware tolerance every stability verdict uses.

Computed eigenvalues carry round-off: a few ε of the spectrum's scale for simple eigenvalues
and ≈ √ε (1e-8) relative near a coalescence (a defective pair), where LAPACK returns spurious
growth rates σ ≈ 1e-8·ω for a pair that is exactly neutral. A verdict "unstable" must not rest
on such noise, so a mode counts as growing only when its *normalised growth rate*

    g = σ / max(|s|, FLOOR · max|s|)          (dimensionless; −g is ζ = −σ/|s| of the mode)

exceeds ``NEUTRAL`` = 5e-8 (for an undamped mode, |Im λ| > 1e-7·|λ| of λ = ω²) — an e-fold
growth per ≈ 3 million cycles, far below anything audible, yet several times the round-off
at a coalescence (≈ 1e-8). ``FLOOR`` keeps modes with
|s| ≪ max|s| (near-rigid motion) from dividing by their own noise.

Consequences (stated so that results can be read): an undamped coalescence (σ ∝ √(μ − μ_c))
clears the band within ~1e-14·μ_c of its onset; a damped crossing (σ ∝ μ − μ_c) clears it
within 5e-8/g′ — which is why :func:`~brakegen.stability.flutter_onset` refines a damped onset
on the root of g itself, not on the band's edge.
"""

from __future__ import annotations

import numpy as np

#: |σ| ≤ NEUTRAL·|s| is neither growing nor decaying (a verdict, not a measurement).
NEUTRAL = 5e-8

#: Modes with |s| below FLOOR·max|s| are normalised by FLOOR·max|s| instead of their own |s|.
FLOOR = 1e-2


def normalised_growth(s, scale=None) -> np.ndarray:
    """g = σ/max(|s|, FLOOR·max|s|) of each eigenvalue ``s`` (..., m), max|s| over the last axis
    — or ``scale`` (rad/s), the largest |s| of the spectrum ``s`` was taken from, where it is a
    part of one (the modes below a band)."""
    s = np.asarray(s, dtype=complex)
    mag = np.abs(s)
    if scale is None:
        scale = np.max(mag, axis=-1, keepdims=True) if s.shape[-1] else mag
    with np.errstate(invalid="ignore", divide="ignore"):
        g = s.real / np.maximum(mag, FLOOR * scale)
    return np.where(np.isfinite(g), g, 0.0)


def growing(s, scale=None) -> np.ndarray:
    """Boolean per eigenvalue: is this mode growing (g > NEUTRAL)? (``scale``: as
    :func:`normalised_growth`.)"""
    return normalised_growth(s, scale) > NEUTRAL


def floor(scale: float) -> tuple[float, float]:
    """(σ, f): below f (Hz) a mode counts as growing only when σ (1/s) exceeds this, for a
    spectrum whose largest |s| is ``scale`` (rad/s) — NEUTRAL·FLOOR·scale and FLOOR·scale/2π.
    On a Ritz basis ``scale`` is the basis's top (unconverged, far above f_max), so this
    resolution is coarser the larger the basis: a slow growth inside it is not an onset."""
    return NEUTRAL * FLOOR * float(scale), FLOOR * float(scale) / (2 * np.pi)


def growth_roundoff(A, s) -> np.ndarray:
    """Round-off of g of the eigenvalue of ``A`` nearest ``s``, per matrix of a stack A (..., m,
    m) whose eigenvalues are the modes' s (a state-space matrix), s (...,) complex:
    ε‖A‖_F·κ, normalised as :func:`normalised_growth`, with κ = ‖x‖‖y‖/|yᴴx| the eigenvalue's
    condition number (right vector x, left yᴴ the row of V⁻¹) — a few ε·|s| for a simple
    eigenvalue, large for a nearly defective pair, whose computed σ is as uncertain. inf where V
    is singular (a defective eigenvalue: its σ is unknown to round-off)."""
    A = np.asarray(A)
    w, V = np.linalg.eig(A)
    k = np.argmin(np.abs(w - np.asarray(s)[..., None]), axis=-1)[..., None]
    try:
        Vi = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return np.full(A.shape[:-2], np.inf)
    x = np.take_along_axis(V, k[..., None, :], axis=-1)[..., 0]
    y = np.take_along_axis(Vi, k[..., :, None], axis=-2)[..., 0, :]
    kappa = np.linalg.norm(x, axis=-1) * np.linalg.norm(y, axis=-1)
    mag = np.abs(np.take_along_axis(w, k, axis=-1)[..., 0])
    norm = np.maximum(mag, FLOOR * np.max(np.abs(w), axis=-1))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        out = np.finfo(float).eps * np.linalg.norm(A, axis=(-2, -1)) * kappa / norm
    return np.where(np.isfinite(out), out, np.inf)
