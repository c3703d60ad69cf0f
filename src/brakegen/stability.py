"""Complex modes, flutter onset and batched growth rates of M ẍ + C ẋ + K x = 0.

Conventions (used by every function here):

- Eigenvalues are ``s = σ + iω`` of ``(s² M + s C + K) x = 0``, in rad/s. ``σ = Re s`` is the
  growth rate (1/s; positive means the mode grows, ``e^{st}``), ``ω = Im s`` the circular
  frequency (rad/s; Hz = ω/2π). The damping ratio is ``ζ = −σ/|ω|`` (negative: unstable).
- Undamped systems (``C is None``): with ``λ = ω²`` the generalised eigenvalues of ``K x = λ M x``
  the eigenvalues are ``s = ±i√λ``. Real ``λ > 0``: stable, ``s = ±iω``. Complex ``λ``: flutter
  (binary flutter — squeal), ``σ = |Im √λ|``. Real ``λ < 0``: divergence, ``σ = √(−λ)``, ω = 0.
- Matrices are NumPy arrays of shape ``(..., n, n)``; leading axes are batch axes and broadcast.
  M must be invertible; K, C may be non-symmetric (friction is circulatory).

Functions:

- :func:`complex_modes` — eigenvalues and displacement mode shapes, batched.
- :func:`flutter_onset` — the first p ≥ 0 at which ``K0 + p K1`` has a growing mode.
- :func:`growth_rates` — the largest growth rate per point, fast for undamped 4×4 sweeps.
- :func:`damping_ratio`, :func:`component_damping` — small helpers.

Only NumPy and SciPy (SciPy imported inside functions that need it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
import numpy as np

from brakegen.errors import InputError

__all__ = [
    "ComplexModes",
    "complex_modes",
    "damping_ratio",
    "component_damping",
    "Onset",
    "flutter_onset",
    "GrowthRates",
    "growth_rates",
    "SIGMA_TOL",
    "SPLIT_TOL",
]


# ----------------------------------------------------------------------------------------------
# input checking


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


# ----------------------------------------------------------------------------------------------
# complex modes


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


# ----------------------------------------------------------------------------------------------
# growth rates (batched, fast path for undamped 4×4)

#: Growth rates at or below ``SIGMA_TOL × ω_scale`` (ω_scale = √(mean of λ) of the point) are
#: inside the tolerance band: "stable" for comparisons between methods. See :func:`growth_rates`.
SIGMA_TOL = 1e-9

#: Closed-form quartic points whose roots in different quadratic factors come closer than about
#: SPLIT_TOL times the spread of the roots go to LAPACK. See :func:`growth_rates`.
SPLIT_TOL = 1e-6
# Within a quadratic factor, in units of λ̄² (the discriminant d = squared root separation):
_TAU_REAL = 1e-10     # |d| below: real/complex unsure (exact and near doublets, coalescence)
_TAU_COMPLEX = 1e-6   # complex pair with |d| below (σ/ω ≲ 2.5e-4): σ to LAPACK for accuracy


class GrowthRates(tuple):
    """``(sigma, omega)`` per point — unpacks as a pair — plus the attribute ``fallback``.

    ``sigma`` = max Re s (1/s); ``omega`` = |Im s| of that eigenvalue (rad/s; NaN for an
    undamped point with σ = 0, where every mode ties); ``fallback`` = True where the
    closed-form path handed the point to LAPACK (always False off that path).
    """

    def __new__(cls, sigma: np.ndarray, omega: np.ndarray, fallback: np.ndarray):
        self = super().__new__(cls, (sigma, omega))
        self.fallback = fallback
        return self

    @property
    def sigma(self) -> np.ndarray:
        return self[0]

    @property
    def omega(self) -> np.ndarray:
        return self[1]


def growth_rates(M, K, C=None, *, method: str = "auto", chunk: int = 8192) -> GrowthRates:
    """Largest growth rate σ = max Re s and its frequency per point, batched over (..., n, n).

    Paths:

    - ``"closed"`` (chosen by ``"auto"`` for undamped 4×4): the characteristic quartic of
      ``M⁻¹K − λ̄I`` (λ̄ = tr(M⁻¹K)/4, so the quartic is already depressed; the minors are formed
      from the shifted matrix, which keeps clustered roots accurate), solved by Ferrari: the
      largest root of the resolvent cubic (trigonometric or Cardano form, then one Newton
      step) splits it into two real quadratics, solved stably. σ = max |Im √λ| over the roots.
      A point goes to LAPACK (``numpy.linalg.eigvals`` on those points only, ``fallback=True``)
      when the closed form is unsure. Each quadratic factor's discriminant d (the squared
      separation of its two roots, units of λ̄²) carries an absolute error of a few ε however
      the roots are spread, so: |d| ≤ 1e-10 — real or complex undecided (exact and near
      doublets, points at coalescence) —, or a complex pair with |d| < 1e-6 — σ/ω ≲ 2.5e-4,
      where σ ∝ √|d| would lose digits. A close pair of *real* roots above 1e-10 stays on
      the fast path (it is stable whatever its exact split: the reference brake's two near-equal
      shoe modes). Also to LAPACK: the resolvent's derivative at u (the product of the four
      cross-factor root differences) below ``SPLIT_TOL``·ρ⁴ or u below ``SPLIT_TOL``·ρ², with
      ρ² = |P| + √|R| the squared spread of the roots in z = (λ − λ̄)/λ̄; a factorisation
      residual above 1e-10; λ̄ ≤ 0; a complex λ with Re λ < 0; non-finite values. Measured
      (bench/eigen.py, and μ × lining-modulus grids of the reference brake for S = 2, 5, 6):
      σ agrees with LAPACK to ≤ 2e-9 relative outside the band, no stable/unstable
      disagreement, 0.002–0.5 % of the points handed to LAPACK.
    - ``"lapack"``: ``numpy.linalg.eigvals`` of M⁻¹K (undamped, any n) or of the 2n×2n
      state-space matrix (damped: C given; always this path).

    Tolerance band: σ ≤ ``SIGMA_TOL``·√λ̄ counts as stable when comparing methods (LAPACK
    returns tiny spurious σ ≈ 1e-8·ω at near-defective points; the closed form returns exactly
    0 for real roots). ``omega`` is NaN for undamped points with σ = 0.

    Work is done in chunks of ``chunk`` points, so temporary memory is O(chunk) beyond the
    inputs and outputs.
    """
    M = _square("M", M)
    n = M.shape[-1]
    K = _square("K", K, n)
    if method not in ("auto", "closed", "lapack"):
        raise InputError("method: must be 'auto', 'closed' or 'lapack'")
    if C is not None:
        C = _square("C", C, n)
        if method == "closed":
            raise InputError("method: 'closed' is for undamped 4×4 systems (C=None)")
    if not (isinstance(chunk, (int, np.integer)) and chunk > 0):
        raise InputError("chunk: must be a positive integer")
    use_closed = C is None and n == 4 and method in ("auto", "closed")
    if method == "closed" and n != 4:
        raise InputError("method: 'closed' is for 4×4 systems")
    shapes = [M.shape[:-2], K.shape[:-2]] + ([C.shape[:-2]] if C is not None else [])
    batch = np.broadcast_shapes(*shapes)
    total = int(np.prod(batch, dtype=np.int64))
    sigma = np.empty(total)
    omega = np.empty(total)
    fb = np.zeros(total, dtype=bool)

    def flat(a):
        if a.shape[:-2] == batch:
            return a.reshape((total, n, n))
        if a.ndim == 2:
            return a  # one matrix shared by every point
        return np.broadcast_to(a, batch + (n, n)).reshape((total, n, n))

    Mf, Kf = flat(M), flat(K)
    if Mf.ndim == 3 and Mf.strides[0] == 0:
        Mf = Mf[0]  # the same M at every point (a broadcast view)
    Cf = flat(C) if C is not None else None
    off = [i for i in range(n * n) if i % (n + 1)]
    Mdiag = Mf.ndim == 2 and not np.any(Mf.reshape(-1)[off])
    if Mdiag:
        if np.any(np.diagonal(Mf) == 0):
            raise InputError("M: the mass matrix must be invertible (zero on its diagonal)")
        minv = 1.0 / np.diagonal(Mf)
    for start in range(0, total, chunk):
        sl = slice(start, min(start + chunk, total))
        Mc = Mf if Mf.ndim == 2 else Mf[sl]
        Kc = Kf if Kf.ndim == 2 else Kf[sl]
        Kc = np.broadcast_to(Kc, (sl.stop - sl.start, n, n))
        if C is None:
            if use_closed:
                rows = _closed_rows(Mc, Kc, minv if Mdiag else None, off)
                s_, o_, bad = _quartic_growth(rows)
                if np.any(bad):
                    s_[bad], o_[bad] = _lapack_undamped(
                        _mass_inverse_apply(Mc if Mc.ndim == 2 else Mc[bad], Kc[bad]))
                sigma[sl], omega[sl], fb[sl] = s_, o_, bad
            else:
                sigma[sl], omega[sl] = _lapack_undamped(_mass_inverse_apply(Mc, Kc))
        else:
            Cc = Cf if Cf.ndim == 2 else Cf[sl]
            sigma[sl], omega[sl] = _lapack_damped(Mc, Kc, Cc)
    return GrowthRates(sigma.reshape(batch), omega.reshape(batch), fb.reshape(batch))


def _closed_rows(Mc, Kc, minv, off):
    """The 16 entries of M⁻¹K for a chunk as contiguous rows: an array (16, ch).

    The transposition from K's (ch, 4, 4) layout is fused with the row scaling by the diagonal
    of M (one strided pass); when K is already an entry-major view
    (``np.moveaxis(E.reshape(4, 4, N), -1, 0)`` of a C-contiguous E of shape (16, N)) the pass
    reads contiguous rows. Non-diagonal M goes through ``numpy.linalg.solve``.
    """
    Kt = Kc.reshape(-1, 16).T
    out = np.empty(Kt.shape)
    if minv is not None:  # one diagonal M for every point
        np.multiply(Kt, np.repeat(minv, 4)[:, None], out=out)
        return out
    F = Mc.reshape(-1, 16) if Mc.ndim == 3 else None
    # off-diagonal entries are the column blocks 1–4, 6–9, 11–14 (slices: no gather)
    if F is not None and not (np.any(F[:, 1:5]) or np.any(F[:, 6:10]) or np.any(F[:, 11:15])):
        d = F[:, ::5]
        if np.any(d == 0):
            raise InputError("M: the mass matrix must be invertible (zero on its diagonal)")
        inv = (1.0 / d).T
        for i in range(4):
            np.multiply(Kt[4 * i:4 * i + 4], inv[i], out=out[4 * i:4 * i + 4])
        return out
    A = _mass_inverse_apply(Mc, Kc)
    return np.ascontiguousarray(A.reshape(-1, 16).T)


def _lapack_undamped(A: np.ndarray):
    """σ, ω from eigenvalues λ of A = M⁻¹K: σ = max |Im √λ|, ω = |Re √λ| there (NaN if σ = 0)."""
    root = np.sqrt(np.linalg.eigvals(A).astype(complex))
    im = np.abs(root.imag)
    k = np.argmax(im, axis=-1)[..., None]
    sig = np.take_along_axis(im, k, axis=-1)[..., 0]
    om = np.abs(np.take_along_axis(root.real, k, axis=-1)[..., 0])
    return sig, np.where(sig > 0, om, np.nan)


def _lapack_damped(M, K, C):
    n = K.shape[-1]
    batch = np.broadcast_shapes(M.shape[:-2], K.shape[:-2], C.shape[:-2])
    Mb = np.broadcast_to(M, batch + (n, n))
    S = np.zeros(batch + (2 * n, 2 * n))
    S[..., :n, n:] = np.eye(n)
    S[..., n:, :n] = -_mass_inverse_apply(Mb, np.broadcast_to(K, batch + (n, n)))
    S[..., n:, n:] = -_mass_inverse_apply(Mb, np.broadcast_to(C, batch + (n, n)))
    s = np.linalg.eigvals(S)
    k = np.argmax(s.real, axis=-1)[..., None]
    top = np.take_along_axis(s, k, axis=-1)[..., 0]
    return top.real, np.abs(top.imag)


_NEWTON_STEPS = 1  # one step from the closed form is at rounding level (tested on 5.6e6 points)


def _quartic_growth(a, tau: float = SPLIT_TOL, _diag: dict | None = None):
    """Closed-form σ, ω for undamped 4×4 points; ``a`` is (16, N): row-major entries of M⁻¹K.

    Returns (sigma, omega, bad); ``bad`` marks points the caller must redo with LAPACK.
    """
    (a00, a01, a02, a03, a10, a11, a12, a13,
     a20, a21, a22, a23, a30, a31, a32, a33) = a
    lbar = 0.25 * (a00 + a11 + a22 + a33)
    # Shift first: minors of A − λ̄I give the depressed quartic directly and stay accurate when
    # the four roots cluster around λ̄ (shifting the coefficients afterwards loses ~1e-9).
    a00 = a00 - lbar
    a11 = a11 - lbar
    a22 = a22 - lbar
    a33 = a33 - lbar
    # 2×2 minors of rows (0,1) and (2,3), by column pair (Laplace expansion shares them)
    p01 = a00 * a11 - a01 * a10
    p02 = a00 * a12 - a02 * a10
    p03 = a00 * a13 - a03 * a10
    p12 = a01 * a12 - a02 * a11
    p13 = a01 * a13 - a03 * a11
    p23 = a02 * a13 - a03 * a12
    q01 = a20 * a31 - a21 * a30
    q02 = a20 * a32 - a22 * a30
    q03 = a20 * a33 - a23 * a30
    q12 = a21 * a32 - a22 * a31
    q13 = a21 * a33 - a23 * a31
    q23 = a22 * a33 - a23 * a32
    e4 = p01 * q23 - p02 * q13 + p03 * q12 + p12 * q03 - p13 * q02 + p23 * q01
    e2 = (p01 + q23 + (a00 * a22 - a02 * a20) + (a00 * a33 - a03 * a30)
          + (a11 * a22 - a12 * a21) + (a11 * a33 - a13 * a31))
    e3 = ((a20 * p12 - a21 * p02 + a22 * p01) + (a30 * p13 - a31 * p03 + a33 * p01)
          + (a00 * q23 - a02 * q03 + a03 * q02) + (a11 * q23 - a12 * q13 + a13 * q12))
    with np.errstate(all="ignore"):
        r = 1.0 / lbar
        r2 = r * r
        # z = (λ − λ̄)/λ̄ solves z⁴ + P z² + Q z + R = 0 (det(zI − B) with tr B = 0)
        P = e2 * r2
        Q = -e3 * (r2 * r)
        R = e4 * (r2 * r2)
        # Ferrari: u = (z_i + z_j)² solves u³ + 2P u² + (P² − 4R) u − Q² = 0; take the largest
        # (real, ≥ 0) root. Depressed cubic v³ + pa v + pb, u = v − 2P/3.
        c2 = 2.0 * P
        c1 = P * P - 4.0 * R
        c0 = -Q * Q
        sh = c2 * (1.0 / 3.0)
        pa = c1 - c2 * sh
        pb = (2.0 / 27.0) * c2 * c2 * c2 - c2 * c1 * (1.0 / 3.0) + c0
        D = 0.25 * pb * pb + pa * pa * pa * (1.0 / 27.0)
        t = np.sqrt(np.maximum(pa * (-1.0 / 3.0), 0.0))
        arg = np.clip(-0.5 * pb / (t * t * t), -1.0, 1.0)
        v_trig = 2.0 * t * np.cos(np.arccos(arg) * (1.0 / 3.0))  # three real roots (D < 0)
        w3 = np.cbrt(-0.5 * pb - np.copysign(np.sqrt(np.maximum(D, 0.0)), pb))
        v_card = w3 - pa / (3.0 * w3)  # one real root (D ≥ 0); no cancellation in w3
        u = np.where(D < 0.0, v_trig, v_card) - sh
        for _ in range(_NEWTON_STEPS):  # Newton polish: the closed forms lose digits near D = 0
            f = ((u + c2) * u + c1) * u + c0
            fp = (3.0 * u + 2.0 * c2) * u + c1
            u = u - f / fp
        fp = (3.0 * u + 2.0 * c2) * u + c1
        w = np.sqrt(u)
        h = 0.5 * (P + u)
        g = 0.5 * Q / w
        res = (h + g) * (h - g) - R  # ≈ 0 iff u is a resolvent root
        # factors z² − w z + (h + g) and z² + w z + (h − g); in x = λ/λ̄ = z + 1:
        rs = np.sqrt(lbar)
        sig2 = np.zeros_like(lbar)  # σ² and ω² of the best root so far (sqrt once at the end)
        om2 = np.full_like(lbar, np.nan)
        weak = np.zeros(lbar.shape, dtype=bool)    # a factor's classification or σ unsure
        neg_re = np.zeros(lbar.shape, dtype=bool)
        for b, c in ((-(w + 2.0), h + g + w + 1.0), (w - 2.0, h - g - w + 1.0)):
            d = b * b - 4.0 * c
            ad = np.abs(d)
            # complex pair (d < 0): x = −b/2 ± i√(−d)/2 with |x| = √c; t = |x| + Re x gives
            # σ² = (Im x)²/(2t) = −d/(8t) and ω² = t/2, free of cancellation while Re x > 0
            t = np.sqrt(np.abs(c)) - 0.5 * b
            s2c = ad / (8.0 * t)
            # real pair: x1 the root of larger modulus, c/x1 the other; σ² = −(negative root)
            x1 = -0.5 * (b + np.copysign(np.sqrt(ad), b))
            s2r = -np.minimum(x1, c / x1)
            cplx = d < 0.0
            # d carries an absolute error of a few ε (units of λ̄²) whatever the spread: real vs
            # complex is unsure below tau_real, and σ ∝ √|d| loses digits below tau_complex
            weak |= (ad <= _TAU_REAL) | (cplx & (ad < _TAU_COMPLEX))
            cand = np.where(cplx, s2c, s2r)
            better = cand > sig2
            om2 = np.where(better, np.where(cplx, 0.5 * t, 0.0), om2)
            sig2 = np.where(better, cand, sig2)
            neg_re |= cplx & (b > 0.0)  # complex λ with Re λ < 0: leave it to LAPACK
        sig = np.sqrt(sig2)
        om = np.sqrt(om2)
        # thresholds relative to the spread of the roots: ρ² ~ z² (Σz² = −2P, Πz = R)
        rho2 = np.abs(P) + np.sqrt(np.abs(R))
        good = (~weak & (np.abs(fp) > tau * (rho2 * rho2)) & (u > tau * rho2)
                & (lbar > 0.0) & ~neg_re & (np.abs(res) <= 1e-10 * (h * h + g * g + np.abs(R))))
        if _diag is not None:
            _diag.update(fp=fp, u=u, res=res, rho2=rho2, P=P, Q=Q, R=R)
        bad = ~good  # NaN anywhere lands here too
        sig = sig * rs
        om = om * rs
    return sig, om, bad


# ----------------------------------------------------------------------------------------------
# flutter onset

#: Relative tolerances of flutter_onset's stability indicator (see its docstring).
_TAU_IM = 1e-7      # undamped: |Im λ| > _TAU_IM·|λ| + _TAU_RE·max|λ| is complex (flutter)
_TAU_RE = 1e-12     # undamped: λ < −_TAU_RE·max|λ| is divergence
_TAU_S = 1e-12      # damped: Re s > _TAU_S·max|s| is growing
_CLUSTER = 1e-9     # eigenvalues closer than this (× scale) form one cluster (doublet)


@dataclass(frozen=True)
class Onset:
    """Result of :func:`flutter_onset`.

    p: the onset value (first p ≥ 0 with a growing mode; 0.0 for ``start`` "already"/"doublet").
    omega: |Im s| of the mode that goes unstable, at p (rad/s; 0 for divergence).
    frequency_hz: omega/2π.
    modes: (i, j), indices at p = 0 in :func:`complex_modes` order (upper half, ω ascending) of
        the two branches that merge (i < j); (i, i) for divergence of a single branch. For
        damped systems, the branch that crosses and the branch nearest to it at onset.
    mechanism: "flutter" (ω > 0) or "divergence" (ω = 0).
    start: "interior" (stable on [0, p), unstable just above p), "already" (unstable at p = 0),
        "doublet" (stable at p = 0, unstable for every small p > 0: friction splits a
        degenerate pair into a complex pair at once).
    growth_law: "sqrt" (σ ≈ growth_coefficient·√(p' − p): undamped coalescence or divergence),
        "linear" (σ ≈ growth_coefficient·(p' − p): damped crossing, doublet split), or "none"
        for start "already" (then growth_coefficient is σ at p = 0, 1/s).
    growth_coefficient: measured just above p (1/s per unit p, or per √(unit p)).
    evaluations: number of eigenvalue problems solved.
    unresolved: intervals accepted only because ``max_evals`` was exhausted (0 normally).
    """

    p: float
    omega: float
    frequency_hz: float
    modes: tuple[int, int]
    mechanism: str
    start: str
    growth_law: str
    growth_coefficient: float
    evaluations: int
    unresolved: int = 0


class _Node:
    __slots__ = ("p", "vals", "ders", "unstable", "alpha", "scale")


class _Problem:
    """Eigenvalue problem along p. Undamped: λ of Â(p) = L⁻¹(K0 + pK1)L⁻ᵀ (M = LLᵀ when M is
    symmetric positive definite, else M⁻¹(K0 + pK1)). Damped: s of the state-space matrix."""

    def __init__(self, M, K0, K1, C):
        import scipy.linalg as sl

        self.sl = sl
        self.damped = C is not None
        n = M.shape[0]
        self.n = n
        if self.damped:
            Minv = np.linalg.inv(M)
            self.A0 = np.zeros((2 * n, 2 * n))
            self.A0[:n, n:] = np.eye(n)
            self.A0[n:, :n] = -Minv @ K0
            self.A0[n:, n:] = -Minv @ C
            self.A1 = np.zeros((2 * n, 2 * n))
            self.A1[n:, :n] = -Minv @ K1
        else:
            sym = np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
            L = None
            if sym:
                try:
                    L = np.linalg.cholesky(0.5 * (M + M.T))
                except np.linalg.LinAlgError:
                    L = None
            if L is not None:
                Li = sl.solve_triangular(L, np.eye(n), lower=True)
                self.A0 = Li @ K0 @ Li.T
                self.A1 = Li @ K1 @ Li.T
            else:
                Minv = np.linalg.inv(M)
                self.A0 = Minv @ K0
                self.A1 = Minv @ K1
        self.count = 0

    def eig(self, p):
        self.count += 1
        A = self.A0 + p * self.A1
        w, vl, vr = self.sl.eig(A, left=True, right=True)
        return w, vl, vr

    def node(self, p) -> _Node:
        w, vl, vr = self.eig(p)
        nd = _Node()
        nd.p = p
        nd.vals = w
        nd.scale = float(np.max(np.abs(w))) or 1.0
        nd.ders = _derivatives(w, vl, vr, self.A1, _CLUSTER * nd.scale)
        if self.damped:
            nd.alpha = float(np.max(w.real))
            nd.unstable = nd.alpha > _TAU_S * nd.scale
        else:
            nd.alpha = float(np.max(np.abs(np.sqrt(w.astype(complex)).imag)))
            nd.unstable = bool(np.any(np.abs(w.imag) > _TAU_IM * np.abs(w) + _TAU_RE * nd.scale)
                               or np.any(w.real < -_TAU_RE * nd.scale))
        return nd


def _clusters(w, tol):
    """Groups of indices of eigenvalues within ``tol`` of each other (single linkage)."""
    k = len(w)
    label = list(range(k))
    for i in range(k):
        for j in range(i + 1, k):
            if abs(w[i] - w[j]) <= tol:
                a, b = label[i], label[j]
                label = [a if x == b else x for x in label]
    groups: dict[int, list[int]] = {}
    for i, g in enumerate(label):
        groups.setdefault(g, []).append(i)
    return list(groups.values())


def _derivatives(w, vl, vr, A1, tol):
    """dλ/dp of each eigenvalue of A0 + pA1; for a cluster of (near-)equal eigenvalues the
    eigenvalues of the restricted operator (Yᴴ X)⁻¹ Yᴴ A1 X — the first-order splitting,
    correct for a semi-simple doublet where the single-vector formula is meaningless."""
    d = np.empty(len(w), dtype=complex)
    for g in _clusters(w, tol):
        X = vr[:, g]
        Y = vl[:, g]
        G = Y.conj().T @ X
        H = Y.conj().T @ A1 @ X
        if len(g) == 1:
            d[g[0]] = H[0, 0] / G[0, 0] if G[0, 0] != 0 else np.inf
            continue
        try:
            nu = np.linalg.eigvals(np.linalg.solve(G, H))
        except np.linalg.LinAlgError:
            nu = np.full(len(g), np.inf)
        d[g] = nu  # members coincide to within tol, so which rate goes to which is immaterial
    return d


def _resolved(a: _Node, m: _Node, b: _Node, damped: bool, eta: float = 0.25) -> bool:
    """Is [a, b] free of instability to first order? (see flutter_onset's docstring)

    1. every eigenvalue at m lies within η·(its gap) of the first-order predictions from both
       ends, and every prediction lies near an eigenvalue;
    2. undamped: no two real branches exchange order between a and b (matched by the
       predictions) — two real branches can only swap by meeting, and a meeting with any
       circulatory coupling is a flutter window as narrow as the coupling;
    3. damped: no branch is predicted (linearly, from either end) to reach Re s > 0 at m.
    """
    from scipy.optimize import linear_sum_assignment

    h = b.p - a.p
    floor = _CLUSTER * 10 * m.scale
    vm = m.vals
    gaps = np.abs(vm[:, None] - vm[None, :])
    gaps[gaps <= floor] = np.inf
    gap = np.min(gaps, axis=1)
    gap = np.where(np.isfinite(gap), gap, m.scale)
    tol = eta * np.maximum(gap, floor)
    for pred in (a.vals + 0.5 * h * a.ders, b.vals - 0.5 * h * b.ders):
        if not np.all(np.isfinite(pred)):
            return False
        dist = np.abs(vm[:, None] - pred[None, :])
        if np.any(np.min(dist, axis=1) > tol):
            return False
        # and each prediction must land on some eigenvalue
        j = np.argmin(dist, axis=0)
        if np.any(dist[j, np.arange(len(pred))] > tol[j]):
            return False
        if damped and np.any(pred.real > 0):
            return False
    # branches exchanging order: matched through the predictions over the whole interval
    fa = np.where(np.isfinite(a.ders), a.vals + h * a.ders, a.vals)
    bb = np.where(np.isfinite(b.ders), b.vals - h * b.ders, b.vals)
    cost = np.abs(fa[:, None] - b.vals[None, :]) + np.abs(a.vals[:, None] - bb[None, :])
    rows, cols = linear_sum_assignment(cost)
    sep = 1e3 * np.finfo(float).eps * max(a.scale, b.scale)  # noise level, not the floor
    if damped:  # order in ω among branches in the upper half plane at both ends
        keep = (a.vals[rows].imag > sep) & (b.vals[cols].imag > sep)
        va, vb = a.vals[rows][keep].imag, b.vals[cols][keep].imag
    else:       # order of the real λ
        va, vb = a.vals[rows].real, b.vals[cols].real
    da = va[:, None] - va[None, :]
    db = vb[:, None] - vb[None, :]
    if np.any((np.abs(da) > sep) & (np.abs(db) > sep) & (np.sign(da) != np.sign(db))):
        return False
    return True


def flutter_onset(M, K0, K1, C=None, p_max: float = 2.0, *, n_scan: int = 64,
                  min_width: float | None = None, max_evals: int = 4000) -> Onset | None:
    """The first p ≥ 0 at which ``M ẍ + C ẋ + (K0 + p K1) x = 0`` has a growing mode.

    Single system (M, K0, K1, C of shape (n, n); not batched). ``p`` is typically the friction
    coefficient (K1 = −L·B for the brake, K0 = K − L·A). Returns :class:`Onset`, or ``None``
    when the system is stable on the whole of [0, p_max] (to the scan's guarantee below).

    What "first" means: the infimum of {p ∈ [0, p_max] : max Re s(p) > 0}. Three starts:

    - already unstable at p = 0 → p = 0, start "already";
    - stable at p = 0 with a degenerate pair (doublet, e.g. the drum's two modes) that the
      first-order splitting (eigenvalues of the restricted operator, see ``_derivatives``) turns
      into a complex pair (undamped) or pushes to Re s > 0 (damped, a cluster on the imaginary
      axis) → p = 0, start "doublet" (onset at 0+). A doublet that splits into two real
      branches is not unstable and the scan goes on;
    - otherwise the scan below finds a bracket [a, b] (a stable, b unstable), refined by
      ``brentq`` to ~1e-13 relative on a smooth function that changes sign at the onset:
      undamped flutter — the signed squared distance of the merging pair, (λ_i − λ_j)²
      (positive while real, negative once complex; a symmetric function of the pair, so it is
      computed to O(ε) although the eigenvalues themselves carry √ε errors at the defective
      point); undamped divergence — the real eigenvalue crossing zero; damped — max Re s.

    Stability indicator at a node (tolerances relative to the largest |eigenvalue|):
    undamped — some λ with |Im λ| > 1e-7·|λ| (maps to a p-band of ~1e-14 relative at a
    √-coalescence, since |Im λ| ∝ √(p − p_c)) or λ < −1e-12·max|λ|; damped — Re s > 1e-12·max|s|.

    Scan and its guarantee: [0, p_max] is cut into ``n_scan`` intervals, processed left to
    right (so the first instability is the one found). At each node the eigenvalues and their
    derivatives d/dp (from left and right eigenvectors; for a cluster of equal eigenvalues the
    eigenvalues of the restricted operator) are computed. An interval is accepted (no
    instability inside) when its midpoint is stable and

    1. every eigenvalue at the midpoint lies within a quarter of its distance to the nearest
       other eigenvalue of the first-order predictions from both ends (and every prediction
       lands on an eigenvalue);
    2. no two branches exchange order between the ends (undamped: the real λ; damped: ω of the
       upper-half branches), matched through the predictions — two real branches can swap only
       by meeting, and a meeting with any circulatory coupling q is a flutter window of width
       ~q, invisible to rule 1;
    3. damped: no branch is predicted to reach Re s > 0 at the midpoint.

    Otherwise it is halved, down to ``min_width`` (default 1e-12·p_max). Near a coalescence the
    branch curvature grows like |p − p_c|^(−3/2) while the gap shrinks like |p − p_c|^(1/2), so
    rule 1 shrinks the intervals in proportion to their distance from p_c and the instability is
    reached, not stepped over; rule 2 bisects every branch crossing down to the point where a
    window of width > 2·min_width must contain a node.

    What is and is not guaranteed: every accepted interval had stable ends and midpoint,
    branches resolved to first order and no order exchange. Missed can be: a window narrower
    than ``min_width``; an instability whose |Im λ| stays below the indicator's 1e-7·|λ| (e.g.
    a crossing with coupling q < 1e-7·λ — σ/ω < 5e-8, below any physical meaning); an
    instability produced between nodes by a near-approach in the complex plane without any
    order exchange and without showing in the first-order predictions (not seen in tests);
    and anything after ``max_evals`` eigen-solves, after which intervals are accepted as they
    stand and counted in ``Onset.unresolved`` (lost when the result is None — rerun with a
    larger ``n_scan`` if in doubt). Costs: ~60–200 eigen-solves of size n (undamped) or 2n
    (damped) for the toy and the reference brake, a few ms to tens of ms.
    """
    M = _square("M", M)
    n = M.shape[-1]
    if M.ndim != 2:
        raise InputError("M: flutter_onset takes a single system, shape (n, n)")
    K0 = _square("K0", K0, n)
    K1 = _square("K1", K1, n)
    if K0.ndim != 2 or K1.ndim != 2:
        raise InputError("K0, K1: flutter_onset takes a single system, shape (n, n)")
    if C is not None:
        C = _square("C", C, n)
        if C.ndim != 2:
            raise InputError("C: flutter_onset takes a single system, shape (n, n)")
    if not (isinstance(p_max, (int, float, np.floating)) and math.isfinite(p_max) and p_max > 0):
        raise InputError("p_max: must be a finite number > 0")
    if not (isinstance(n_scan, (int, np.integer)) and n_scan >= 1):
        raise InputError("n_scan: must be an integer >= 1")
    if abs(np.linalg.det(M)) == 0 or np.linalg.cond(M) > 1e14:
        raise InputError("M: the mass matrix must be invertible")
    if min_width is None:
        min_width = 1e-12 * p_max
    prob = _Problem(M, K0, K1, C)
    cache: dict[float, _Node] = {}

    def node(p: float) -> _Node:
        if p not in cache:
            cache[p] = prob.node(p)
        return cache[p]

    n0 = node(0.0)
    ref = _reference_order(prob, n0)
    if n0.unstable:
        return _report_zero(prob, n0, ref, "already")
    split = _doublet_split(prob, n0)
    if split is not None:
        return _report_zero(prob, n0, ref, "doublet", split)

    grid = np.linspace(0.0, float(p_max), int(n_scan) + 1)
    stack = [(float(grid[i]), float(grid[i + 1])) for i in range(len(grid) - 2, -1, -1)]
    accepted: list[float] = [0.0]
    unresolved = 0
    bracket = None
    while stack:
        a, b = stack.pop()
        nb = node(b)
        w = b - a
        m = 0.5 * (a + b)
        exhausted = prob.count >= max_evals
        if nb.unstable:
            if w <= max(1e-9 * b, min_width) or m in (a, b):
                bracket = (a, b)
                break
            nm = node(m)
            if nm.unstable:
                stack.append((a, m))
            else:
                stack.append((m, b))
                stack.append((a, m))
            continue
        if exhausted or w <= min_width or m in (a, b):
            # at min_width: a genuine crossing or a defective stable point — accepted as such
            unresolved += 1 if exhausted and w > min_width else 0
            accepted.append(b)
            continue
        nm = node(m)
        if nm.unstable:
            stack.append((a, m))
            continue
        if _resolved(node(a), nm, nb, prob.damped):
            accepted.extend([m, b])
            continue
        stack.append((m, b))
        stack.append((a, m))
    if bracket is None:
        return None
    # every node left of the bracket lies in the verified-stable region
    verified = sorted(p for p in cache if p <= bracket[0])
    return _report_interior(prob, node, verified, bracket, ref, unresolved)


def _reference_order(prob: _Problem, n0: _Node):
    """p = 0 values in complex_modes order (upper half, ω then σ ascending) as tracked values."""
    v = n0.vals
    if prob.damped:
        s = v
    else:
        r = 1j * np.sqrt(v.astype(complex))
        s = np.concatenate([r, -r])
    order = np.lexsort((s.real, s.imag))
    upper = s[order][len(s) // 2:]
    return upper


def _mode_map(prob: _Problem, ref, v0) -> np.ndarray:
    """Index in the p = 0 complex_modes order (``ref``) of each tracked value ``v0`` at p = 0,
    one-to-one (an exact doublet's two members get two indices, not one twice)."""
    from scipy.optimize import linear_sum_assignment

    n = len(ref)
    out = np.empty(len(v0), dtype=int)
    if prob.damped:
        # ref is the upper half of v0 in complex_modes order; each lower member is the
        # conjugate of an upper one (real systems), which it joins
        order = np.lexsort((v0.real, v0.imag))
        upper, lower = order[n:], order[:n]
        out[upper] = np.arange(n)
        rows, cols = linear_sum_assignment(np.abs(np.conj(v0[lower])[:, None] - v0[upper][None, :]))
        out[lower[rows]] = cols
        return out
    r = 1j * np.sqrt(v0.astype(complex))
    reps = np.where((r.imag < 0) | ((r.imag == 0) & (r.real < 0)), -r, r)
    rows, cols = linear_sum_assignment(np.abs(reps[:, None] - ref[None, :]))
    out[rows] = cols
    return out


def _doublet_split(prob: _Problem, n0: _Node):
    """Clusters at p = 0 that become unstable for every small p > 0 (first order)."""
    v = n0.vals
    tol = _CLUSTER * n0.scale
    for g in _clusters(v, tol):
        nu = n0.ders[g]
        if prob.damped:
            on_axis = abs(v[g[0]].real) <= _TAU_S * n0.scale
            if on_axis and np.any(nu.real > 1e-9 * np.max(np.abs(nu)) + 0.0) and np.all(np.isfinite(nu)):
                if np.max(nu.real) > 0:
                    return g, nu
        else:
            if len(g) >= 2 and np.all(np.isfinite(nu)):
                if np.any(np.abs(nu.imag) > 1e-8 * (np.max(np.abs(nu)) + 1e-300)):
                    return g, nu
            if abs(v[g[0]]) <= _TAU_RE * n0.scale and np.any(nu.real < 0):
                return g, nu
    return None


def _sigma_of(prob: _Problem, p: float) -> tuple[float, complex]:
    """max Re s at p and that eigenvalue (undamped: from λ, s = ±i√λ)."""
    w, _, _ = prob.eig(p)
    if prob.damped:
        k = int(np.argmax(w.real))
        return float(w[k].real), complex(w[k])
    r = 1j * np.sqrt(w.astype(complex))
    r = np.where(r.real < 0, -r, r)
    k = int(np.argmax(r.real))
    return float(r[k].real), complex(r[k])


def _report_zero(prob, n0, ref, start, split=None) -> Onset:
    v = n0.vals
    mm = _mode_map(prob, ref, v)
    if start == "already":
        sig, s = _sigma_of(prob, 0.0)
        omega = abs(s.imag)
        if prob.damped:
            k = int(np.argmin(np.abs(v - s)))
            i = j = mm[k]
            others = [q for q in range(len(v)) if q != k and v[q].imag >= 0 and mm[q] != i]
            if others:
                j = mm[min(others, key=lambda q: abs(v[q] - v[k]))]
        else:
            lam = -(s * s)  # s = i√λ → λ = −s²
            k = int(np.argmin(np.abs(v - lam)))
            i = j = mm[k]
            if abs(v[k].imag) > 0:
                kk = int(np.argmin(np.abs(v - np.conj(v[k])) + (np.arange(len(v)) == k) * 1e300))
                j = mm[kk]
        mech = "flutter" if omega > 0 else "divergence"
        return Onset(0.0, omega, omega / (2 * math.pi), (int(min(i, j)), int(max(i, j))), mech,
                     start, "none", sig, prob.count)
    g, nu = split
    idx = sorted({int(mm[k]) for k in g})
    if len(idx) == 1:  # a single branch on the axis (damped), not a pair
        idx = idx * 2
    lam0 = v[g[0]]
    if prob.damped:
        omega = abs(lam0.imag)
    else:
        omega = math.sqrt(max(lam0.real, 0.0))
    # σ grows linearly from 0+: measure the coefficient a little above 0
    dp = 1e-6 / (float(np.max(np.abs(nu))) / max(n0.scale, 1e-300) + 1e-300)
    sig, _ = _sigma_of(prob, dp)
    mech = "flutter" if omega > 0 else "divergence"
    law = "linear" if mech == "flutter" else "sqrt"
    coef = sig / dp if law == "linear" else sig / math.sqrt(dp)
    return Onset(0.0, omega, omega / (2 * math.pi), (idx[0], idx[1]), mech, "doublet", law,
                 coef, prob.count)


def _track(prob: _Problem, nodes: list[_Node]) -> np.ndarray:
    """perm[k] = index at nodes[0] (p = 0) of the branch found at index k of nodes[-1]."""
    from scipy.optimize import linear_sum_assignment

    cur = np.arange(len(nodes[0].vals))  # cur[k]: origin of branch at index k of current node
    for x, y in zip(nodes[:-1], nodes[1:]):
        h = y.p - x.p
        fx = np.where(np.isfinite(x.ders), x.vals + h * x.ders, x.vals)
        by = np.where(np.isfinite(y.ders), y.vals - h * y.ders, y.vals)
        cost = np.abs(fx[:, None] - y.vals[None, :]) + np.abs(x.vals[:, None] - by[None, :])
        rows, cols = linear_sum_assignment(cost)
        nxt = np.empty_like(cur)
        nxt[cols] = cur[rows]
        cur = nxt
    return cur


def _report_interior(prob, node, accepted, bracket, ref, unresolved) -> Onset:
    from scipy.optimize import brentq

    a, b = bracket
    na, nb = node(a), node(b)
    damped = prob.damped
    if damped:
        def f(p):
            return _sigma_of(prob, p)[0]
        mech_guess = None
    else:
        wb = nb.vals
        cplx = np.abs(wb.imag) > _TAU_IM * np.abs(wb) + _TAU_RE * nb.scale
        if np.any(cplx):
            k = int(np.argmax(np.abs(wb.imag) * cplx))
            target = wb[k].real
            mech_guess = "flutter"

            def f(p):
                w, _, _ = prob.eig(p)
                kk = np.argsort(np.abs(w - target))[:2]
                d = w[kk[0]] - w[kk[1]]
                if abs(w[kk[0]].imag) > 0 and abs(w[kk[0]] - np.conj(w[kk[1]])) < abs(d):
                    return -(abs(d) ** 2)
                return abs(d) ** 2
        else:
            mech_guess = "divergence"

            def f(p):
                w, _, _ = prob.eig(p)
                return float(w[int(np.argmin(np.abs(w)))].real)
    fb = f(b)
    # a passed the thresholded indicator, so it may sit a hair past the true onset (f(a) on the
    # unstable side); step back through the verified nodes to a clean sign change
    fa = None
    step = max(b - a, 1e-15 * b)
    q = a
    for _ in range(200):
        fq = f(q)
        if (fq < 0) if damped else (fq > 0):
            a, fa = q, fq
            break
        if q == 0.0:
            break
        q = max(a - step, 0.0)
        step *= 2.0
    ok = fa is not None and ((fb > 0) if damped else (fb < 0))
    if ok:
        pc = brentq(f, a, b, xtol=1e-14 * max(abs(b), 1e-300), rtol=4 * np.finfo(float).eps,
                    maxiter=200)
    else:  # no clean sign change: bisection on the indicator
        lo, hi = a, b
        while hi - lo > 1e-13 * hi:
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if prob.node(mid).unstable:
                hi = mid
            else:
                lo = mid
        pc = hi
    # frequency, branches
    w, _, _ = prob.eig(pc)
    if damped:
        sig_c, s_c = _sigma_of(prob, pc)
        omega = abs(s_c.imag)
    elif mech_guess == "flutter":
        kk = np.argsort(np.abs(w - target))[:2]
        omega = math.sqrt(max(float(np.mean(w[kk].real)), 0.0))
    else:
        omega = 0.0
    mech = "flutter" if omega > 0 else "divergence"
    # track branches from 0 to the last accepted node below the bracket
    pts = [p for p in accepted if p <= a]
    if pts[-1] != a:
        pts.append(a)
    chain = [node(p) for p in pts]
    origin = _track(prob, chain)
    va = na.vals
    if damped:
        _, s_b = _sigma_of(prob, b)
        s_b = s_b if s_b.imag >= 0 else np.conj(s_b)
        cand = np.where(va.imag >= -1e-12 * na.scale)[0]
        k1 = cand[int(np.argmin(np.abs(va[cand] - s_b)))]
        rest = [c for c in cand if c != k1]
        k2 = min(rest, key=lambda c: abs(va[c] - va[k1])) if (rest and mech == "flutter") else k1
    elif mech == "flutter":
        kk = np.argsort(np.abs(va - target))[:2]
        k1, k2 = int(kk[0]), int(kk[1])
    else:
        k1 = k2 = int(np.argmin(np.abs(va)))
    v0 = chain[0].vals
    mm = _mode_map(prob, ref, v0)
    i, j = int(mm[origin[k1]]), int(mm[origin[k2]])
    # growth just above onset
    dp = 1e-6 * max(pc, 1e-3 * (b if b > 0 else 1.0))
    sig, _ = _sigma_of(prob, pc + dp)
    law = "linear" if damped else "sqrt"
    coef = sig / dp if law == "linear" else sig / math.sqrt(dp)
    return Onset(float(pc), omega, omega / (2 * math.pi), tuple(sorted((i, j))), mech,
                 "interior", law, coef, prob.count, unresolved)
