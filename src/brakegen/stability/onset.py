"""Flutter onset: the first p ≥ 0 at which M ẍ + C ẋ + (K0 + p K1) x = 0 has a growing mode.

Conventions: see :mod:`brakegen.stability`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.errors import InputError
from brakegen.stability._inputs import _square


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
