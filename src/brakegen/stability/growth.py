"""Batched largest growth rates: closed-form quartic for undamped 4×4, LAPACK otherwise.

Conventions: see :mod:`brakegen.stability`.
"""

from __future__ import annotations

import numpy as np

from brakegen.errors import InputError
from brakegen.stability._inputs import _mass_inverse_apply, _square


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
