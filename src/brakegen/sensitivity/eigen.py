"""Derivatives of eigenvalues and of flutter onsets of M ẍ + C ẋ + (K0 + μ K1) x = 0.

Everything here takes matrices and their derivatives by one parameter p (dM, dK, dC: same
shapes; None where a matrix does not move) and knows nothing of brakes — the matrices come from
a provider (:mod:`brakegen.sensitivity.paper` today; a Ritz provider can hand over its own).

- :func:`mode_derivatives`: ds/dp of every eigenvalue s = σ + iω, from right and left
  eigenvectors of the state-space matrix (damped or not): ds = yᴴ dA x / yᴴ x. At a
  coalescence (a defective double eigenvalue) s is not differentiable — s − s0 ∝ √(p − p0) —
  and ds/dp is NaN with ``defective`` True (the eigenvector condition |y||x|/|yᴴx| above
  :data:`DEFECTIVE_CONDITION`).
- :func:`frequency_derivatives`: the μ = 0 frequencies of the symmetric undamped problem and
  their derivatives (Hellmann–Feynman, dθ = xᵀ(dK − θ dM)x for M-normalised x, θ = ω²; a
  repeated θ — the drum doublet — takes the eigenvalues of that form on its eigenspace).
- :func:`onset_derivatives`: dμ_c/dp and df_onset/dp by the implicit function theorem.
  Damped (a simple eigenvalue crosses the axis): Re s(μ_c(p), p) = 0 gives
  dμ_c/dp = −Re s_p / Re s_μ, and f = Im s/2π moves by (Im s_p + Im s_μ·dμ_c/dp)/2π.
  Undamped (the onset is a coalescence, where Re s = 0 has no derivative): the two merging
  eigenvalues θ± = ω² of A = M⁻¹K(μ) are the eigenvalues of A restricted to their invariant
  subspace (Schur vectors Q right, W left), T = (WᴴQ)⁻¹WᴴAQ, whose trace and determinant are
  analytic through the coalescence; the onset is where the discriminant
  Δ = tr(T)² − 4 det(T) vanishes, so dμ_c/dp = −Δ_p/Δ_μ, and the merged θ0 = tr(T)/2 moves by
  (tr T_p + tr T_μ·dμ_c/dp)/2 (first-order perturbations of T are WᴴdAQ in the same bases).
  A divergence (ω = 0, damped or not) is neither: a real root s passes 0, which happens exactly
  where det(K0 + μK1) = 0 — whatever M and C are. μ_c is then an eigenvalue of the pencil
  K0 x = −μ K1 x (right x, left y), dμ_c/dp = −yᴴ(dK0 + μ_c dK1)x / yᴴK1x, and the onset
  stays at 0 Hz. (The coalescence formula took the divergence's root and its nearest neighbour
  of M⁻¹K for a pair: dμ_c/dp off by any amount, a frequency derivative where there is none —
  bench/hostile_answers.py seed 12.)
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

#: Eigenvector condition |y|·|x|/|yᴴx| above which an eigenvalue is treated as defective
#: (a coalescence: its derivative does not exist). A simple eigenvalue of a 4- to 100-DOF
#: brake has conditions of 1–1e3; at a coalescence it grows like 1/√|p − p0|.
DEFECTIVE_CONDITION = 1e7


def _z(a, like):
    return np.zeros_like(like, dtype=float) if a is None else np.asarray(a, dtype=float)


def state_matrix(M, K, C=None) -> np.ndarray:
    n = M.shape[0]
    MinvK = np.linalg.solve(M, K)
    MinvC = np.zeros((n, n)) if C is None else np.linalg.solve(M, C)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-MinvK, -MinvC]])


def _d_state(M, K, C, dM, dK, dC) -> np.ndarray:
    """d/dp of the state matrix [[0, I], [−M⁻¹K, −M⁻¹C]]: d(M⁻¹X) = M⁻¹(dX − dM M⁻¹X)."""
    n = M.shape[0]
    Cm = np.zeros((n, n)) if C is None else C
    dM, dK, dC = _z(dM, M), _z(dK, K), _z(dC, M)
    dMK = np.linalg.solve(M, dK - dM @ np.linalg.solve(M, K))
    dMC = np.linalg.solve(M, dC - dM @ np.linalg.solve(M, Cm))
    return np.block([[np.zeros((n, n)), np.zeros((n, n))], [-dMK, -dMC]])


def mode_derivatives(M, K, C=None, derivatives: dict | None = None):
    """Eigenvalues of M ẍ + C ẋ + K x = 0 and their derivatives by each parameter.

    ``derivatives``: {key: (dM, dK, dC)} (None entries: that matrix does not move).
    Returns (s, ds, defective): s (2n,) complex, sorted by ω then σ; ds {key: (2n,) complex,
    NaN where the eigenvalue is defective}; defective (2n,) bool.
    """
    A = state_matrix(M, K, C)
    w, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    order = np.lexsort((w.real, w.imag))
    w, vl, vr = w[order], vl[:, order], vr[:, order]
    yx = np.einsum("ij,ij->j", vl.conj(), vr)
    cond = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.maximum(np.abs(yx), 1e-300)
    defective = cond > DEFECTIVE_CONDITION
    out = {}
    for key, (dM, dK, dC) in (derivatives or {}).items():
        dA = _d_state(M, K, C, dM, dK, dC)
        ds = np.einsum("ij,ik,kj->j", vl.conj(), dA, vr) / yx
        out[key] = np.where(defective, np.nan + 1j * np.nan, ds)
    return w, out, defective


def frequency_derivatives(M, K, derivatives: dict | None = None, rtol: float = 1e-9, *, vectors: bool = False):
    """μ = 0 circular frequencies ω (ascending) of the symmetric problem and dω/dp.

    ``derivatives``: {key: (dM, dK)}. A single θ = ω² has dθ/dp = xᵀ(dK − θ dM)x on its
    M-normalised eigenvector x; a cluster of θ within ``rtol`` (a doublet) gets the ascending
    eigenvalues of Xᵀ(dK − θ dM)X on its M-orthonormal eigenvectors X: the derivatives of the
    ascending branches for an increase of p. Returns (omega, {key: domega}), and the
    eigenvectors X (n, n) as a third item with ``vectors``.
    """
    theta, X = scipy.linalg.eigh(K, M)
    theta = np.maximum(theta, 0.0)
    omega = np.sqrt(theta)
    clusters = []
    i = 0
    while i < len(theta):
        j = i + 1
        while j < len(theta) and abs(theta[j] - theta[i]) <= rtol * max(abs(theta[j]), 1e-300):
            j += 1
        if j - i > 1:
            clusters.append((i, j))
        i = j
    out = {}
    for key, (dM, dK) in (derivatives or {}).items():
        dM, dK = _z(dM, M), _z(dK, K)
        # the singles at once (one pair of products for all modes, not a 1×1 eigvalsh each:
        # 53 000 of them were a fifth of a Ritz fit's time)
        dtheta = np.einsum("ij,ij->j", X, dK @ X - (dM @ X) * theta)
        for i, j in clusters:
            Xg = X[:, i:j]
            form = Xg.T @ (dK - theta[i] * dM) @ Xg
            dtheta[i:j] = np.linalg.eigvalsh(0.5 * (form + form.T))
        out[key] = np.where(omega > 0, dtheta / (2.0 * np.where(omega > 0, omega, 1.0)), np.nan)
    return (omega, out, X) if vectors else (omega, out)


def _pair_bases(A, theta0):
    """Orthonormal bases of the right (Q) and left (W) invariant subspaces of the two
    eigenvalues of A nearest θ0 (ordered complex Schur forms of A and Aᴴ)."""
    ev = np.linalg.eigvals(A)
    dist = np.sort(np.abs(ev - theta0))
    radius = 0.5 * (dist[1] + dist[2]) if len(dist) > 2 else np.inf
    _, Q, k = scipy.linalg.schur(A.astype(complex), output="complex", sort=lambda z: abs(z - theta0) < radius)
    _, W, k2 = scipy.linalg.schur(A.conj().T.astype(complex), output="complex",
                                  sort=lambda z: abs(z - np.conj(theta0)) < radius)
    if k != 2 or k2 != 2:
        raise ValueError(f"the onset's eigenvalue pair is not separated from the rest ({k}, {k2} selected)")
    return Q[:, :2], W[:, :2]


#: A divergence's μ_c must be an eigenvalue of the pencil (K0, −K1) to this relative distance
#: (the solver places it to ~1e-12; farther, the onset is not where det K = 0).
DIVERGENCE_RTOL = 1e-6


def _divergence_derivatives(K0, K1, mu_c: float, derivatives: dict) -> dict:
    """{key: (dμ_c/dp, 0.0)} of a divergence: μ_c the eigenvalue of K0 x = −μ K1 x nearest the
    solver's (module docstring); M and C do not enter."""
    w, vl, vr = scipy.linalg.eig(K0, -K1, left=True, right=True)
    finite = np.isfinite(w)
    if not np.any(finite):
        raise ValueError("no finite mu makes K0 + mu K1 singular: the 0 Hz onset is not a divergence")
    i = int(np.argmin(np.where(finite, np.abs(w - mu_c), np.inf)))
    if abs(w[i] - mu_c) > DIVERGENCE_RTOL * max(abs(mu_c), 1.0):
        raise ValueError(f"K0 + mu K1 is not singular at the divergence's mu_c = {mu_c:.9g} "
                         f"(nearest root {w[i].real:.9g})")
    x, y = vr[:, i], vl[:, i]
    y_k1_x = y.conj() @ K1 @ x
    out = {}
    for key, (_dM, dK0, dK1, _dC) in derivatives.items():
        dK = _z(dK0, K0) + mu_c * _z(dK1, K1)
        out[key] = (float(-(y.conj() @ dK @ x / y_k1_x).real), 0.0)
    return out


def onset_derivatives(M, K0, K1, C, mu_c: float, omega: float, derivatives: dict) -> dict:
    """{key: (dμ_c/dp, df_onset/dp [Hz per unit p])} at the onset (μ_c, ω) of
    M ẍ + C ẋ + (K0 + μ K1) x = 0 (``omega``: the onset's circular frequency, rad/s).

    ``derivatives``: {key: (dM, dK0, dK1, dC)}; damped when C is not None (crossing), else
    undamped (coalescence); see the module docstring for both.
    """
    if omega == 0.0:
        return _divergence_derivatives(K0, K1, mu_c, derivatives)
    K = K0 + mu_c * K1
    if C is not None and np.any(C):
        w, ds, defective = mode_derivatives(M, K, C, {"mu": (None, K1, None),
                                                      **{k: (d[0], d[1] + mu_c * _z(d[2], K1), d[3]) for k, d in derivatives.items()}})
        i = int(np.argmin(np.abs(w - 1j * omega)))
        if defective[i]:
            raise ValueError("the onset's eigenvalue is defective: a damped coalescence on the axis")
        s_mu = ds["mu"][i]
        out = {}
        for key in derivatives:
            s_p = ds[key][i]
            dmu = -s_p.real / s_mu.real
            out[key] = (dmu, (s_p.imag + s_mu.imag * dmu) / (2 * math.pi))
        return out
    A = np.linalg.solve(M, K)
    Q, W = _pair_bases(A, omega**2)
    N = W.conj().T @ Q
    T = np.linalg.solve(N, W.conj().T @ A @ Q)

    def dT(dA):
        return np.linalg.solve(N, W.conj().T @ dA @ Q)

    def dDelta(D):
        tr = T[0, 0] + T[1, 1]
        ddet = T[0, 0] * D[1, 1] + T[1, 1] * D[0, 0] - T[0, 1] * D[1, 0] - T[1, 0] * D[0, 1]
        return 2.0 * tr * (D[0, 0] + D[1, 1]) - 4.0 * ddet

    def dA_of(dM, dK):
        dM, dK = _z(dM, M), _z(dK, K)
        return np.linalg.solve(M, dK - dM @ A)

    D_mu = dT(np.linalg.solve(M, K1))
    delta_mu = dDelta(D_mu)
    theta0 = 0.5 * (T[0, 0] + T[1, 1]).real
    out = {}
    for key, (dM, dK0, dK1, _dC) in derivatives.items():
        D_p = dT(dA_of(dM, _z(dK0, K0) + mu_c * _z(dK1, K1)))
        dmu = -(dDelta(D_p) / delta_mu).real
        dtheta = 0.5 * (D_p[0, 0] + D_p[1, 1] + (D_mu[0, 0] + D_mu[1, 1]) * dmu).real
        out[key] = (dmu, dtheta / (2.0 * math.sqrt(theta0)) / (2 * math.pi))
    return out
