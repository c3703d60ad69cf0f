"""Flutter onset: the first p ≥ 0 at which M ẍ + C ẋ + (K0 + p K1) x = 0 has a growing mode.

Conventions: see :mod:`brakegen.stability`; what "growing" means: :mod:`brakegen.stability.band`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from brakegen.errors import InputError
from brakegen.stability._inputs import _condense, _free_coordinates, _square
from brakegen.stability.band import NEUTRAL, growth_roundoff, normalised_growth

#: Eigenvalues within this of each other, relative to their own size, form one cluster (a
#: doublet) for the eigenvalue derivatives. Relative to *their own* size: a wide spectrum (a
#: 60 kHz shoe mode beside a 2 kHz drum pair) must not lump the drum pair's 1e-4 split.
_CLUSTER = 1e-9
#: A cluster at p = 0 splits into growing modes at first order when its restricted operator's
#: growth part exceeds this fraction of the perturbation's norm ‖A1‖ (round-off is ~1e-16).
_SPLIT = 1e-8


#: The scan's first grid (intervals of [0, p_max]) by default. Its nodes are where the work
#: starts; the rules below decide where it is refined. Undamped, a window opens only where two
#: real branches meet, which rules 1b and 2 see on an interval of any width: 16 intervals (the
#: undamped 109-DOF reference brake: 2.4x fewer solves than 64, the same onsets; 64 and 16 agree
#: on every onset of 110 random Ritz brakes, bench/ritz_onset_check.py draws). Damped, a branch
#: can cross σ = 0 and back between nodes with no order exchange, seen by the midpoint count
#: (rule 3) only: 64 (a coarser grid saves ~15 % there, so the margin is kept).
N_SCAN_UNDAMPED = 16
N_SCAN_DAMPED = 64


@dataclass(frozen=True)
class Onset:
    """Result of :func:`flutter_onset`.

    p: the onset value (first p ≥ 0 with a growing mode; 0.0 for ``start`` "already"/"doublet").
    omega: |Im s| of the mode that goes unstable, at p (rad/s; 0 for divergence).
    frequency_hz: omega/2π.
    modes: (i, j), indices at p = 0 in :func:`complex_modes` order (upper half, ω ascending) of
        the two branches that merge (i < j); (i, i) for divergence of a single branch. For
        damped systems, the branch that crosses and the branch nearest to it in frequency.
    mechanism: "flutter" (ω > 0) or "divergence" (ω = 0).
    start: "interior" (stable on [0, p), unstable just above p), "already" (unstable at p = 0),
        "doublet" (stable at p = 0, unstable for every small p > 0: friction splits a
        degenerate pair into a growing pair at once).
    growth_law: "sqrt" (σ ≈ growth_coefficient·√(p' − p): undamped coalescence or divergence,
        or a damped pair neutral until it meets), "linear" (σ ≈ growth_coefficient·(p' − p):
        damped crossing, doublet split), "edge" (placed on the band's edge — damped: σ = 0
        neither crossed within 1e-3·p before it nor met by a pair; undamped: a pair that met
        more than 1e-3·p before it, or no clean sign change to refine; σ taken as linear), or "none"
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


#: Eigen-solves of one scan by default (:func:`flutter_onsets`; :func:`flutter_onset`, which
#: stops at the first onset: :data:`MAX_EVALS_FIRST`). Past it, intervals are accepted as they
#: stand and counted in :attr:`Onsets.unresolved`.
MAX_EVALS = 8000
MAX_EVALS_FIRST = 4000


class Onsets(list):
    """The onsets of one scan (:class:`Onset` items, ascending p — a plain ``list`` to every
    caller) and what the scan spent, which an empty list must carry too:

    evaluations: eigen-solves of the whole scan (its refinements included);
    unresolved: intervals accepted only because ``max_evals`` was exhausted (0 normally: then
        every accepted interval met the scan's rules; otherwise an onset in one of them may be
        missing or misplaced — raise ``max_evals``);
    max_evals: the budget the scan had.
    """

    def __init__(self, items=(), *, evaluations: int = 0, unresolved: int = 0, max_evals: int | None = None):
        super().__init__(items)
        self.evaluations = int(evaluations)
        self.unresolved = int(unresolved)
        self.max_evals = max_evals

    def __repr__(self) -> str:
        return (f"Onsets({list.__repr__(self)}, evaluations={self.evaluations}, "
                f"unresolved={self.unresolved}, max_evals={self.max_evals})")


class _Node:
    __slots__ = ("p", "vals", "ders", "unstable", "growth", "scale", "count", "partner", "grows")


class _Problem:
    """The eigenvalue problem along p, in the form that keeps round-off at ε of the spectrum.

    Undamped: λ of Â(p) = L⁻¹(K0 + pK1)L⁻ᵀ (M = LLᵀ; M⁻¹(K0 + pK1) when M is not symmetric
    positive definite), s = ±i√λ. Damped: s of the state-space matrix of y = [x, ẋ/ω0],
    [[0, ω0 I], [−Â/ω0, −Ĉ]] with ω0 = √(mean |diag Â(0)|): both blocks O(ω0), so balancing is
    not left to LAPACK alone.
    """

    def __init__(self, M, K0, K1, C, band: float = math.inf):
        import scipy.linalg as sl

        self.band = band  # |s| above it (rad/s) is outside the asked frequency band
        self.sl = sl
        self.damped = C is not None
        n = M.shape[0]
        self.n = n
        sym = np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
        L = None
        if sym:
            try:
                L = np.linalg.cholesky(0.5 * (M + M.T))
            except np.linalg.LinAlgError:
                L = None
        if L is not None:
            Li = sl.solve_triangular(L, np.eye(n), lower=True)
            def reduce(X):
                return Li @ X @ Li.T
        else:
            Minv = np.linalg.inv(M)
            def reduce(X):
                return Minv @ X
        A0, A1 = reduce(K0), reduce(K1)
        if self.damped:
            Cr = reduce(C)
            w0 = math.sqrt(float(np.mean(np.abs(np.diag(A0))))) or 1.0
            self.A0 = np.zeros((2 * n, 2 * n))
            self.A0[:n, n:] = w0 * np.eye(n)
            self.A0[n:, :n] = -A0 / w0
            self.A0[n:, n:] = -Cr
            self.A1 = np.zeros((2 * n, 2 * n))
            self.A1[n:, :n] = -A1 / w0
        else:
            self.A0, self.A1 = A0, A1
        self.norm1 = float(np.linalg.norm(self.A1, 2))
        self.count = 0

    def eig(self, p):
        """Eigenvalues, left and right eigenvectors at p (for the derivatives of a node)."""
        self.count += 1
        return self.sl.eig(self.A0 + p * self.A1, left=True, right=True, check_finite=False)

    def vals(self, p) -> np.ndarray:
        """Eigenvalues only at p (refinement needs no vectors: ~1.5× cheaper)."""
        self.count += 1
        return self.sl.eigvals(self.A0 + p * self.A1, check_finite=False)

    def s_of(self, vals) -> np.ndarray:
        """All eigenvalues s of the second-order system from the tracked values."""
        if self.damped:
            return vals
        r = 1j * np.sqrt(vals.astype(complex))
        return np.concatenate([r, -r])

    def zero(self, scale: float) -> float:
        """The round-off of s = 0 among tracked values whose largest |value| is ``scale``:
        ZERO_RADIUS·√ε·|s|max in s (damped), its square in λ = −s² (undamped)."""
        r = ZERO_RADIUS * math.sqrt(np.finfo(float).eps)
        return r * scale if self.damped else r * r * scale

    def in_band(self, vals, margin: float = 1.0) -> np.ndarray:
        """Mask of tracked values whose |s| lies within ``margin`` × the band."""
        mag = np.abs(vals) if self.damped else np.sqrt(np.abs(vals))
        return mag <= margin * self.band

    def growth(self, p) -> tuple[float, complex]:
        """Largest normalised growth g (:mod:`~brakegen.stability.band`) at p, among the modes in
        the band, and its s."""
        w = self.vals(p)
        s = self.s_of(w)
        g = np.where(np.abs(s.imag) <= self.band, normalised_growth(s), -np.inf)
        k = int(np.argmax(g))
        return float(g[k]), complex(s[k])

    def node(self, p) -> _Node:
        w, vl, vr = self.eig(p)
        nd = _Node()
        nd.p = p
        nd.vals = w
        nd.scale = float(np.max(np.abs(w))) or 1.0
        nd.ders = _derivatives(w, vl, vr, self.A1, nd.scale)
        s = self.s_of(w)
        g = normalised_growth(s)
        nd.growth = float(np.max(g))
        # growing modes in the band (two s per complex λ pair of an undamped system)
        nd.count = int(np.count_nonzero((g > NEUTRAL) & (np.abs(s.imag) <= self.band)))
        nd.unstable = nd.count > 0
        nd.grows = self.grows(w)
        nd.partner = _partners(w, nd.ders, nd.scale)
        return nd

    def grows(self, vals) -> np.ndarray:
        """Per tracked value: does it give a growing mode in the band? (undamped: a complex λ
        gives one growing s of its ±i√λ, a conjugate pair two; a negative λ one)."""
        if self.damped:
            s = vals
            return (normalised_growth(s) > NEUTRAL) & (np.abs(s.imag) <= self.band)
        s = self.s_of(vals)
        g = (normalised_growth(s) > NEUTRAL) & (np.abs(s.imag) <= self.band)
        n = len(vals)
        return g[:n] | g[n:]


def _clusters(w, scale):
    """Groups of indices of eigenvalues within _CLUSTER of each other relative to their own
    size (floor 1e-14 of ``scale``), by single linkage (connected components of "close")."""
    mag = np.abs(w)
    tol = _CLUSTER * np.maximum(mag[:, None], mag[None, :]) + 1e-14 * scale
    close = np.abs(w[:, None] - w[None, :]) <= tol
    if np.count_nonzero(close) == len(w):  # the common case: all distinct
        return [[i] for i in range(len(w))]
    # only the members of some cluster (a few of ~100) are grouped: connected components of
    # "close" by a flood fill over them
    busy = [int(i) for i in np.flatnonzero(np.count_nonzero(close, axis=1) > 1)]
    seen: set[int] = set()
    groups = [[i] for i in range(len(w)) if i not in set(busy)]
    for i in busy:
        if i in seen:
            continue
        group, todo = [], [i]
        seen.add(i)
        while todo:
            k = todo.pop()
            group.append(k)
            for j in np.flatnonzero(close[k]):
                if int(j) not in seen:
                    seen.add(int(j))
                    todo.append(int(j))
        groups.append(sorted(group))
    return groups


def _derivatives(w, vl, vr, A1, scale):
    """dλ/dp of each eigenvalue of A0 + pA1; for a cluster of (near-)equal eigenvalues the
    eigenvalues of the restricted operator (Yᴴ X)⁻¹ Yᴴ A1 X — the first-order splitting,
    correct for a semi-simple doublet where the single-vector formula is meaningless."""
    G = np.einsum("ik,ik->k", vl.conj(), vr)
    H = np.einsum("ik,ik->k", vl.conj(), A1 @ vr)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(G != 0, H / np.where(G != 0, G, 1.0), np.inf).astype(complex)
    for g in _clusters(w, scale):
        if len(g) == 1:
            continue
        X = vr[:, g]
        Y = vl[:, g]
        try:
            nu = np.linalg.eigvals(np.linalg.solve(Y.conj().T @ X, Y.conj().T @ A1 @ X))
        except np.linalg.LinAlgError:
            nu = np.full(len(g), np.inf)
        d[g] = nu  # members coincide to within tol, so which rate goes to which is immaterial
    return d


#: Two eigenvalues nearer each other than this fraction of their distance to any third are
#: predicted as a pair (through their symmetric functions, below).
_PAIR = 0.25


def _partners(w, ders, scale) -> np.ndarray:
    """partner[i] = j when λ_i, λ_j are each other's nearest, within _PAIR of the distance to
    any third, and not one cluster (a doublet splits at first order, a pair does not); −1
    otherwise.

    Why: near a coalescence λ_i, λ_j ≈ m ± ½√D with D = (λ_i − λ_j)² ∝ p − p_c — each branch has
    a square-root singularity (first-order predictions useless, intervals halved without end),
    while the mean m and D are analytic through it. Predicting a pair by m ± ½√D (first order
    in m and D) follows it through the coalescence (D < 0: a conjugate pair) and out again."""
    n = len(w)
    partner = np.full(n, -1)
    if n < 2:
        return partner
    dist = np.abs(w[:, None] - w[None, :])
    np.fill_diagonal(dist, np.inf)
    order = np.argsort(dist, axis=1)
    nn = order[:, 0]
    d1 = dist[np.arange(n), nn]
    d2 = dist[np.arange(n), order[:, 1]] if n > 2 else np.full(n, np.inf)
    tiny = _CLUSTER * np.abs(w) + 1e-14 * scale
    fin = np.isfinite(ders)
    for i in range(n):
        j = int(nn[i])
        if j > i and nn[j] == i and d1[i] > max(tiny[i], tiny[j]) and fin[i] and fin[j] \
                and d1[i] <= _PAIR * min(d2[i], d2[j]):
            partner[i], partner[j] = j, i
    return partner


def _predict(nd: _Node, dp: float, pairs: bool = True) -> np.ndarray:
    """First-order predictions at nd.p + dp: λ + dp·λ′ (inf where λ′ is not finite: a
    defective cluster), pairs (``pairs=True``) by mean ± ½√D, see _partners. Which is better
    depends: a coalescence needs the pair form, two branches that cross without coupling the
    single form (the pair form predicts a coalescence for every crossing)."""
    v, d = nd.vals, nd.ders
    pred = (v + dp * d).astype(complex)
    i = np.flatnonzero(nd.partner > np.arange(len(v)))
    if len(i) and pairs:
        j = nd.partner[i]
        mean = 0.5 * (v[i] + v[j]) + 0.5 * dp * (d[i] + d[j])
        diff = v[i] - v[j]
        # ½√D with D = diff²(1 + t) to first order, on the branch that is λ_i − m at dp = 0
        t = 2 * dp * (d[i] - d[j]) / diff
        r = 0.5 * diff * np.sqrt((1 + t).astype(complex))
        pred[i], pred[j] = mean + r, mean - r
    return pred


def _dist(vals: np.ndarray, nd: _Node, dp: float) -> np.ndarray:
    """|vals[r] − prediction of branch c of nd| (rows r, columns c), the better of the pair and
    the single prediction (non-finite predictions: the value itself)."""
    out = None
    for pairs in (True, False):
        pred = _predict(nd, dp, pairs)
        pred = np.where(np.isfinite(pred), pred, nd.vals)
        d = np.abs(vals[:, None] - pred[None, :])
        out = d if out is None else np.minimum(out, d)
    return out


def _match(a: _Node, b: _Node) -> np.ndarray:
    """perm[k] = index at b of the branch at index k of a (one-to-one), through the predictions
    from both ends."""
    from scipy.optimize import linear_sum_assignment

    h = b.p - a.p
    cost = _dist(b.vals, a, h).T + _dist(a.vals, b, -h)
    rows, cols = linear_sum_assignment(cost)
    perm = np.empty(len(a.vals), dtype=int)
    perm[rows] = cols
    return perm


#: A pair's D = (λ_i − λ_j)² at the midpoint must lie within this fraction of its change
#: (or of its size) of the first-order prediction: ≤ 0.1 makes a quadratic D monotone on the
#: interval (at most one coalescence), so no window opens and closes between the nodes.
_ETA_D = 0.1


def _d_off(m1, m2, p1, p2, e1, e2, scale, zero: float = 0.0) -> np.ndarray:
    """Rule 1b per pair: does D = (λ1 − λ2)² at the midpoint (members m1, m2) miss its first-order
    prediction (p1, p2) by more than _ETA_D·max(|ΔD| from the end's e1, e2, |D|), plus the
    round-off of a coalescence, (1e-7·λ)², below the band? Never for a pair whose members at
    the midpoint both lie within ``zero`` of 0 (the round-off of s = 0, :meth:`_Problem.zero`)."""
    Dm = (m1 - m2) ** 2
    tol = (_ETA_D * np.maximum(np.abs(Dm - (e1 - e2) ** 2), np.abs(Dm))
           + (1e-7 * 0.5 * np.abs(m1 + m2)) ** 2 + (1e-13 * scale) ** 2)
    noise = np.maximum(np.abs(m1), np.abs(m2)) <= zero
    return (np.abs(Dm - (p1 - p2) ** 2) > tol) & ~noise


def _resolved(a: _Node, m: _Node, b: _Node, prob: _Problem, eta: float = 0.25):
    """Is [a, b] resolved to first order? Returns (verdict, perm) with perm from :func:`_match`
    (index at b of each branch at a; None when the verdict came before it). Rules (see
    flutter_onset's docstring):

    1. every eigenvalue at m lies within η·(its gap) of the first-order predictions
       (:func:`_predict`) from both ends, and every prediction lies near an eigenvalue; for a
       pair at m (:func:`_partners`) the gap is to the other eigenvalues, and its D = (λ_i −
       λ_j)² lies within _ETA_D·max(|ΔD|, |D|) of the predicted D (plus the round-off of a
       coalescence, (1e-7·λ)² — below the band's growth), unless both lie inside the round-off
       of s = 0 (:meth:`_Problem.zero`);
    2. no two branches exchange order between a and b (undamped: real λ; damped: ω of the upper
       half), matched by the predictions, unless they are a pair at an end — two real branches
       can only swap by meeting, and a meeting with any circulatory coupling is a flutter
       window as narrow as the coupling — or, damped, their σ differ (same sign at both ends)
       by at least twice the change of their ω difference across the interval: they pass
       without meeting, and the interval lies inside the region (|Δω| ≲ |Δσ|) where they
       interact;
    3. damped: as many branches are predicted (linearly, from either end) to be growing at m
       as are growing there, outside the round-off of s = 0 on both sides.

    With a frequency band, only eigenvalues within 1.2× the band (|s|) are checked.
    """
    damped = prob.damped
    h = b.p - a.p
    zero = prob.zero(m.scale)
    floor = _CLUSTER * 10 * np.abs(m.vals) + 1e-13 * m.scale
    vm = m.vals
    watch_m = prob.in_band(vm, 1.2)
    gaps = np.abs(vm[:, None] - vm[None, :])
    gaps[gaps <= floor[:, None]] = np.inf
    pi = np.flatnonzero(m.partner > np.arange(len(vm)))  # pairs (i, partner) at m, i < partner
    pj = m.partner[pi]
    gaps[pi, pj] = gaps[pj, pi] = np.inf
    gap = np.min(gaps, axis=1)
    gap = np.where(np.isfinite(gap), gap, m.scale)
    tol = eta * np.maximum(gap, floor)
    watch_pair = watch_m[pi] | watch_m[pj]
    pi, pj = pi[watch_pair], pj[watch_pair]
    strict = False  # rule 2 without the pair exemption
    for end, dp in ((a, 0.5 * h), (b, -0.5 * h)):
        pred = _predict(end, dp)
        watch_p = prob.in_band(np.where(np.isfinite(pred), pred, 0.0), 1.2) | ~np.isfinite(pred)
        if not np.all(np.isfinite(pred[watch_p])):
            return False, None
        pred = np.where(np.isfinite(pred), pred, 0.0)
        dist = np.abs(vm[:, None] - pred[None, :])
        near = np.minimum(dist, _dist(vm, end, dp))  # the single predictions too
        if np.any((np.min(near, axis=1) > tol) & watch_m):
            return False, None
        # and each prediction must land on some eigenvalue
        j = np.argmin(near, axis=0)
        if np.any((near[j, np.arange(len(pred))] > tol[j]) & watch_p):
            return False, None
        if len(pi):
            # the ends' branches of each pair at m: the predictions nearest its two members
            k = np.argmin(dist[pi], axis=1)
            dj = dist[pj].copy()
            dj[np.arange(len(pj)), k] = np.inf
            ll = np.argmin(dj, axis=1)
            bad = _d_off(vm[pi], vm[pj], pred[k], pred[ll], end.vals[k], end.vals[ll], m.scale, zero)
            if np.any(bad):
                # not a resolved pair: resolved as two branches instead (the single predictions
                # within η of their distance), and then they must not exchange order (rule 2
                # without the pair exemption) — a veering, not a coalescence
                single = np.abs(vm[:, None] - _predict(end, dp, pairs=False)[None, :])
                own = eta * np.abs(vm[pi] - vm[pj])
                if np.any(bad & ((np.min(single[pi], axis=1) > own) | (np.min(single[pj], axis=1) > own))):
                    return False, None
                strict = True
        # a pair at this end that is no pair at m (a third branch came near) is not checked
        # above, yet rule 2 lets its members swap: check its D too, on the two eigenvalues at m
        # nearest its predictions — without this, a window between two nodes was passed over
        # whenever its pair was a pair at one end only (the 1e-4 window of the tests was missed
        # for p_max ≥ 4 with the default grid)
        ei = np.flatnonzero(end.partner > np.arange(len(end.vals)))
        ei = ei[prob.in_band(end.vals[ei], 1.2) | prob.in_band(end.vals[end.partner[ei]], 1.2)]
        if len(ei) and not strict:
            ej = end.partner[ei]
            mk = np.argmin(dist[:, ei], axis=0)
            dl = dist[:, ej].copy()
            dl[mk, np.arange(len(ej))] = np.inf
            ml = np.argmin(dl, axis=0)
            if np.any(_d_off(vm[mk], vm[ml], pred[ei], pred[ej], end.vals[ei], end.vals[ej], m.scale, zero)):
                strict = True
        if damped:
            grows = (normalised_growth(pred) > NEUTRAL) & (np.abs(pred.imag) <= prob.band)
            if np.count_nonzero(grows & (np.abs(pred) > zero)) != np.count_nonzero(m.grows & (np.abs(vm) > zero)):
                return False, None
    # branches exchanging order: matched through the predictions over the whole interval
    perm = _match(a, b)
    rows = np.arange(len(perm))
    keep = prob.in_band(a.vals, 1.2) | prob.in_band(b.vals[perm], 1.2)
    rows = rows[keep]
    cols = perm[rows]
    sep = 1e3 * np.finfo(float).eps * max(a.scale, b.scale)  # noise level, not the floor
    if damped:  # order in ω among branches in the upper half plane at both ends
        up = (a.vals[rows].imag > sep) & (b.vals[cols].imag > sep)
        rows, cols = rows[up], cols[up]
        va, vb = a.vals[rows].imag, b.vals[cols].imag
    else:       # order of the real λ
        va, vb = a.vals[rows].real, b.vals[cols].real
    da = va[:, None] - va[None, :]
    db = vb[:, None] - vb[None, :]
    # a pair at either end may swap: its members are interchangeable (m ± ½√D)
    partners = (a.partner[rows][:, None] == rows[None, :]) | (b.partner[cols][:, None] == cols[None, :])
    if strict:
        partners[:] = False
    swap = (np.abs(da) > sep) & (np.abs(db) > sep) & (np.sign(da) != np.sign(db)) & ~partners
    if damped and np.any(swap):
        # two damped branches passing each other in ω with σ well apart do not meet: their
        # interaction (a 2 × 2 model: σ moves by ~c²/Δσ) spans |Δω| ≲ |Δσ|, which covers the
        # whole interval when Δω changes by less than |Δσ| across it — a window it opens is
        # then as wide as the interval and shows in the nodes' counts (rule 3)
        sa, sb = a.vals[rows].real, b.vals[cols].real
        dsa, dsb = sa[:, None] - sa[None, :], sb[:, None] - sb[None, :]
        apart = (np.sign(dsa) == np.sign(dsb)) \
            & (np.minimum(np.abs(dsa), np.abs(dsb)) >= 2 * np.abs(db - da))
        swap &= ~apart
    if np.any(swap):
        return False, perm
    return True, perm


def flutter_onset(M, K0, K1, C=None, p_max: float = 2.0, *, n_scan: int | None = None,
                  min_width: float | None = None, max_evals: int = MAX_EVALS_FIRST,
                  f_max_hz: float | None = None) -> Onset | None:
    """The first p ≥ 0 at which ``M ẍ + C ẋ + (K0 + p K1) x = 0`` has a growing mode.

    Single system (M, K0, K1, C of shape (n, n); not batched). ``p`` is typically the friction
    coefficient (K1 = −L·B for the brake, K0 = K − L·A). Returns :class:`Onset`, or ``None``
    when the system is stable on the whole of [0, p_max] (to the scan's guarantee below).

    "Growing" is the stated tolerance of :mod:`brakegen.stability.band`: some eigenvalue with
    σ > 5e-8·|s| (normalised growth g > NEUTRAL). What "first" means: the infimum of
    {p ∈ [0, p_max] : the system has a growing mode at p}. Three starts:

    - growing at p = 0 → p = 0, start "already";
    - not growing at p = 0, but a degenerate pair (doublet, e.g. the drum's two modes) that
      friction splits into a growing pair at once: the first-order splitting (eigenvalues of
      the restricted operator, see ``_derivatives``) predicts growth above 1e-8·‖A1‖, *and* the
      prediction is confirmed by solving at the p where it says g = 1000·NEUTRAL and at ten
      times that p → p = 0, start "doublet" (onset at 0+). Any other doublet (one friction does
      not split, or splits into neutral branches — two identical shoes) is left to the scan;
    - otherwise the scan below finds an interval [a, b] on which one branch starts to grow
      (a not growing, b growing), which is refined with eigenvalues only (no vectors):
      undamped — the coalescence of the pair, the root of D = (λ_i − λ_j)² (analytic through
      it, positive while the pair is real, negative once it is complex), by ``brentq`` from a
      bracket narrowed by the cubic Hermite interpolant of D (values and slopes at both ends),
      to 1e-12 relative. When the pair is complex but not yet growing beyond the band at a (a
      weak coupling) the chain of finished nodes is walked back to where it is real. The
      coalescence is the onset when the pair grows beyond the band within 1e-3·p of it
      (``_WEAK``; the dense check applies the same rule); a coupling weaker still is no growth
      (σ/|s| ≤ 5e-8) until the band's edge, which is then the onset (root of the pair's
      g − NEUTRAL). Damped — the band's edge bisected to 1e-9 relative, then ``brentq`` on the
      normalised growth g of the crossing branch (the eigenvalue nearest the one growing at
      b), where g changes sign (the onset is where σ = 0, not the band's edge). Undamped
      divergence — ``brentq`` on the real λ nearest zero.

    Scan and its guarantee: [0, p_max] is cut into ``n_scan`` intervals (default
    :data:`N_SCAN_UNDAMPED` = 16 without C, :data:`N_SCAN_DAMPED` = 64 with it), processed left to
    right (so the first instability is the one found). At each node the eigenvalues and their
    derivatives d/dp (from left and right eigenvectors; for a cluster of equal eigenvalues the
    eigenvalues of the restricted operator) are computed, and the first-order predictions at
    other p: λ + Δp·λ′ for a single branch; for a *pair* (two eigenvalues each other's nearest,
    within a quarter of the distance to any third, ``_partners``) mean ± ½√D with the mean and
    D = (λ_i − λ_j)² to first order — both analytic through a coalescence, where each λ has a
    square-root singularity (single predictions there would halve the intervals without end).
    An interval is resolved when, from both ends,

    1. every eigenvalue at the midpoint lies within a quarter of its distance to the nearest
       other eigenvalue (for a pair member: to the nearest non-member) of a prediction (pair or
       single form), and every prediction lands on an eigenvalue;
    1b. for each pair at the midpoint, D lies within 0.1·max(|ΔD|, |D|) (+ the round-off of a
       coalescence, (1e-7·λ)², below the band) of its prediction — which makes D monotone on
       the interval, so no window opens and closes between the nodes; failing that, both
       members are resolved as single branches (rule 1 with their own distance) and the pair
       loses its exemption from rule 2. Not for a pair inside the round-off of s = 0 (both
       members within ZERO_RADIUS·√ε·|s|max of it: D is noise there, and a divergence's
       flicker pair failed this on every interval down to 1e-9·p — bench/hostile_inputs.py seed
       71 fuzz file 26: 6413 of its 6493 failed intervals, the 8000-solve budget spent);
    2. no two branches exchange order between the ends (undamped: the real λ; damped: ω of the
       upper-half branches), matched through the predictions, except the two members of a pair
       at an end — two real branches can swap only by meeting, and a meeting with any
       circulatory coupling q is a flutter window of width ~q, invisible to rule 1 — and,
       damped, two branches whose σ stay apart by at least twice the change of their ω
       difference across the interval (they pass each other without meeting; halving there
       cost ≈ 45 solves per passage on the damped 77-DOF brake);
    3. damped: as many branches are predicted to be growing at the midpoint as are growing
       (both counted outside the round-off of s = 0, where "growing" flickers; a divergence
       still changes the nodes' counts, which brackets it).

    A resolved interval (growing count at the midpoint equal to one end's) is accepted when the
    branches matched from a to b that start to grow there are none (quiet, or only
    restabilisations) or one event (an undamped pair turning into a growing conjugate pair; a
    damped branch with its conjugate; a divergence), which is refined as above. Otherwise it is
    halved, down to ``min_width`` (default 1e-12·p_max; an interval whose growing count changes
    is refined from 1e-9 relative). Rule 1b bisects a pair that does not coalesce (a veering,
    or a crossing without coupling) until D's curvature is resolved down to (1e-7·λ)², where
    a window wide enough to clear the band must contain a node.

    What is and is not guaranteed: every accepted interval had its branches resolved to first
    order, no unexplained order exchange and at most one onset, located on its own branch.
    Missed can be: a window narrower than ``min_width``; an instability whose σ stays below
    the band (σ/|s| ≤ 5e-8 — e.g. a crossing with coupling q < 1e-7·λ); an instability
    produced between nodes by a near-approach in the complex plane without any order exchange
    and without showing in the first-order predictions (not seen in tests); and anything after
    ``max_evals`` eigen-solves, after which intervals are accepted as they stand and counted in
    ``Onset.unresolved`` — and in :attr:`Onsets.unresolved` of ``flutter_onsets(…,
    first_only=True)``, the same scan, which carries the count when no onset is found. The dense reference :func:`brakegen.stability.dense.dense_onset` checks it on
    random brakes and systems (tests and ``make bench``). Costs: ~60–300 eigen-solves of size
    n (undamped) or 2n (damped), a few ms to tens of ms for the 4-DOF brake; ~300 with vectors
    and ~300 without for every onset of the 77-DOF Ritz brake (bench/onset_speed.py).
    """
    onsets = _onsets(M, K0, K1, C, p_max, n_scan, min_width, max_evals, f_max_hz, first_only=True)
    return onsets[0] if onsets else None


def flutter_onsets(M, K0, K1, C=None, p_max: float = 2.0, *, n_scan: int | None = None,
                   min_width: float | None = None, max_evals: int | None = None,
                   f_max_hz: float | None = None, first_only: bool = False) -> Onsets:
    """Every onset in [0, p_max]: each p at which one more mode starts to grow, ascending — an
    :class:`Onsets` list, which also carries the scan's eigen-solves and its unresolved
    intervals (``max_evals`` exhausted), also when it is empty.

    The scan of :func:`flutter_onset` (same arguments, same guarantee), carried on past the first
    onset: an interval is split until its branches are resolved to first order and at most one
    of them (with its partner or conjugate) starts to grow on it; each such event is refined
    like the first onset, on its own branch. Restabilisations (a pair turning neutral again)
    are passed over. Also behind :func:`brakegen.stability.solvers.get` ("tracking"). Modes growing already at p = 0 give one onset
    with start "already" (the fastest); a doublet start gives one with start "doublet".

    ``f_max_hz`` (both functions): only modes with frequency |Im s|/2π ≤ f_max_hz count, and
    only branches within 1.2× that band are resolved — the top of a Ritz basis is not
    converged and goes unstable at tiny p, which would cost most of the scan's work.

    ``first_only``: the scan of :func:`flutter_onset`, which stops at the first onset (at most
    one item; ``max_evals`` default :data:`MAX_EVALS_FIRST` instead of :data:`MAX_EVALS`).
    """
    if max_evals is None:
        max_evals = MAX_EVALS_FIRST if first_only else MAX_EVALS
    return _onsets(M, K0, K1, C, p_max, n_scan, min_width, max_evals, f_max_hz, first_only=bool(first_only))


def _onsets(M, K0, K1, C, p_max, n_scan, min_width, max_evals, f_max_hz, first_only) -> Onsets:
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
    if n_scan is None:
        n_scan = N_SCAN_UNDAMPED if C is None else N_SCAN_DAMPED
    if not (isinstance(n_scan, (int, np.integer)) and n_scan >= 1):
        raise InputError("n_scan: must be an integer >= 1")
    # The condition number of M with its diagonal scaled to 1 (what the Cholesky reduction
    # sees): det(M) underflows to 0 for a small brake (109 coordinates of ~1e-3 kg: a 10 mm
    # drum was refused as "singular") and overflows for a large one, and the raw cond(M) of a
    # valid brake whose drum is 1e8 times heavier than its shoes' rotations is ~1e15 (scaled: 40).
    d = np.sqrt(np.abs(np.diag(M))) if np.all(np.isfinite(M)) else np.zeros(n)
    if not np.all(d > 0) or np.linalg.cond(M / d[:, None] / d[None, :]) > 1e14:
        raise InputError("M: the mass matrix must be invertible")
    if not (isinstance(max_evals, (int, np.integer)) and not isinstance(max_evals, bool) and max_evals >= 1):
        raise InputError("max_evals: must be an integer >= 1")
    if min_width is None:
        min_width = 1e-12 * p_max
    free = _free_coordinates(K0, K1, C)
    if len(free) == n:
        return Onsets(max_evals=int(max_evals))  # nothing holds any coordinate: pure drift, nothing grows
    M, K0, K1, C = _condense(M, K0, K1, C, free)
    if f_max_hz is not None and not (isinstance(f_max_hz, (int, float, np.floating)) and f_max_hz > 0):
        raise InputError("f_max_hz: must be a number > 0 (Hz) or None")
    band = math.inf if f_max_hz is None else 2 * math.pi * float(f_max_hz)
    found = _scan(M, K0, K1, C, p_max, n_scan, min_width, max_evals, band, first_only)
    if len(free):  # the free drifts (ω = 0) sort first in complex_modes order
        found = Onsets([replace(o, modes=(o.modes[0] + len(free), o.modes[1] + len(free))) for o in found],
                       evaluations=found.evaluations, unresolved=found.unresolved, max_evals=found.max_evals)
    return found


def _scan(M, K0, K1, C, p_max, n_scan, min_width, max_evals, band, first_only) -> Onsets:
    """The scan (docstring of :func:`flutter_onset`): the :class:`Onsets` with its counts."""
    prob = _Problem(M, K0, K1, C, band)
    unresolved = 0

    def done(found) -> Onsets:
        return Onsets(found, evaluations=prob.count, unresolved=unresolved, max_evals=int(max_evals))

    cache: dict[float, _Node] = {}

    def node(p: float) -> _Node:
        if p not in cache:
            cache[p] = prob.node(p)
        return cache[p]

    n0 = node(0.0)
    ref = _reference_order(prob, n0)
    found: list[Onset] = []
    if n0.unstable:
        found.append(_report_zero(prob, n0, ref, "already"))
    else:
        split = _doublet_split(prob, n0, float(p_max))
        if split is not None:
            found.append(_report_zero(prob, n0, ref, "doublet", split))
    if first_only and found:
        return done(found)

    grid = np.linspace(0.0, float(p_max), int(n_scan) + 1)
    stack = [(float(grid[i]), float(grid[i + 1])) for i in range(len(grid) - 2, -1, -1)]
    # the chain of finished intervals, left to right: origin[p][k] = index at p = 0 of the
    # branch at index k of the node at p (one matching per interval, composed as it grows)
    chain: list[float] = [0.0]
    origin: dict[float, np.ndarray] = {0.0: np.arange(len(n0.vals))}

    def link(a: float, b: float, perm: np.ndarray | None = None) -> None:
        if perm is None:
            perm = _match(node(a), node(b))
        o = np.empty_like(origin[a])
        o[perm] = origin[a]
        origin[b] = o
        chain.append(b)

    pending: list[tuple] = []  # ("pair", a, b, ka), ("bracket", a, b[, s]), left to right

    def report(item) -> Onset | None:
        if item[0] == "pair":
            onset = _report_pair(prob, node, chain, origin, item[1], item[2], item[3], ref, unresolved)
            if onset is not _LOST:
                return onset
        a, b = item[1], item[2]
        na = node(a)
        # a damped crossing or a divergence: the band's edge bisected first (eigenvalues only)
        # to the width the refinement expects (its search steps back at most 1e-3·b). Counted
        # near the new mode (within half its distance to the modes growing at a, at most 5 %
        # of its ω beyond its σ): another mode restabilising in the same interval (a handoff)
        # leaves the total count unchanged, and the event was lost
        nb = node(b)
        # the branch the scan matched as starting to grow (a resolved interval may be wide: the
        # eigenvalue growing at b farthest from those growing at a is then not always it)
        s_new = item[3] if item[0] == "bracket" and len(item) > 3 else _new_growing(prob, na.vals, nb.vals)
        w_new = abs(s_new.imag)
        # and where that branch was at a (matched by the scan; else unknown: s_new)
        known_u = item[0] == "bracket" and len(item) > 4
        u = item[4] if known_u else s_new
        u, v = complex(u.real, abs(u.imag)), complex(s_new.real, w_new)

        def growing(vals):
            s = prob.s_of(vals)
            return s[(normalised_growth(s) > NEUTRAL) & (np.abs(s.imag) <= prob.band)]

        def dist(s):
            # flutter: distance in the upper half-plane to the new branch's path from a to b
            # (the segment between its two ends), not in ω to its end alone — a mode growing
            # at a whose ω passes the new mode's inside the interval (σ 4800 against 0 1/s)
            # was counted as the new one where it drifted into the window, and the bracket
            # closed there, 1 % early (bench/ritz_onset_hostile.py seed 21, brake 2); a fast
            # 457 → 378 Hz branch left a window 19 Hz wide about its end, 0.4 % early (seed
            # 23, brake 3). A real root: ω
            if w_new == 0:
                return np.abs(s.imag)
            return _point_segment(_fold(s), u, v)

        grow_a = growing(na.vals)
        gap = float(np.min(dist(grow_a))) if len(grow_a) else math.inf
        # a real root at b that was no growing complex pair first (undamped: λ crossed 0; damped:
        # real at a too) crossed s = 0: the window is the strip |ω| ≤ r about the real axis, r at
        # most |σ| of the root at b and half the least |ω| of each branch growing at a, at a and
        # at b. Without it r was 0 and the total count decided, which a pair restabilising in the
        # same interval (a handoff) keeps from rising: an undamped divergence 0.7 % past its root
        # was listed at the scan's node (ritz_onset_hostile.py 30 83 reverse, brake 15)
        strip = w_new == 0 and len(grow_a) > 0 and (not prob.damped or (known_u and u.imag == 0))
        if strip:
            gap = min(gap, _strip_gap(prob, na, nb))
        if w_new and len(grow_a):
            # flutter: the least distance between the new branch's path and the path of each
            # branch growing at a (from a to b, matched), not its place at a alone — a growing
            # branch 10 Hz above the new one, drifting down faster, entered the window
            # mid-interval and was counted as the new one: μ_c 0.3 % early at the other
            # branch's frequency, where nothing starts to grow (ritz_onset_hostile.py "twins",
            # equal shoes 180° apart, seed 72 brake 6)
            gap = min(gap, _path_gap(prob, na, nb, u, v))
        # (+ |σ| of the new mode at b: the window holds its path from σ = 0 at its onset)
        r = min(0.05 * w_new + (abs(s_new.real) if w_new or strip else 0.0), 0.5 * gap)

        def near(s):
            return int(np.count_nonzero(dist(s) <= r))

        c_a = near(grow_a)
        # (a damped mode growing as a real root at b may have grown first as a complex pair
        # that turned real inside the interval — a window of zero width around ω = 0 would miss
        # the pair's onset and bracket the splitting instead: counted on the total then)
        # (r = 0: a growing branch's path crosses the new one's, no window parts them — the
        # total count then)
        windowed = r > 0 and near(growing(nb.vals)) > c_a and not (prob.damped and s_new.imag == 0 and not strip)
        lo, hi = a, b
        # (the values each end was judged on, kept for naming the new mode: eig at a node and
        # eigvals here differ in round-off, and a divergence's λ is round-off, ε·λ_max, within
        # 1e-9·p of its crossing — a stiff basis's top at 1.5e7 rad/s gave λ = +6.6e-4 on the
        # node's eig where eigvals, which closed the bracket, had it negative: the new root
        # was not growing there, and an old flutter mode at 2697 Hz was reported in its place)
        v_lo, v_hi = na.vals, nb.vals
        while hi - lo > max(_EDGE * hi, min_width):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            w = prob.vals(mid)
            s = growing(w)
            if (near(s) > c_a) if windowed else (len(s) > na.count):
                hi, v_hi = mid, w
            else:
                lo, v_lo = mid, w
        o = origin[a] if lo == a else None
        if o is None:
            perm = _match(na, node(lo))
            o = np.empty_like(origin[a])
            o[perm] = origin[a]
        return _report_interior(prob, node, o, (lo, hi), ref, unresolved, (v_lo, v_hi))

    while stack:
        a, b = stack.pop()
        na, nb = node(a), node(b)
        w = b - a
        m = 0.5 * (a + b)
        exhausted = prob.count >= max_evals
        tiny = w <= max(1e-9 * b, min_width) or m in (a, b)
        if nb.count != na.count and (tiny or exhausted):
            # past max_evals a flickering count (a defective or drifting mode at round-off)
            # must not be halved for ever: take the bracket as it is, and say so
            unresolved += 0 if tiny else 1
            link(a, b)
            if nb.count > na.count and not (found and a == 0.0):
                pending.append(("bracket", a, b))
            if first_only and pending:
                onset = report(pending.pop())
                if onset is not None:  # (a band entry is no onset: go on)
                    return done(found + [onset])
            continue  # a restabilisation, or the doublet/already start reported above
        if (exhausted and nb.count == na.count) or w <= min_width or m in (a, b):
            # at min_width: a genuine crossing or a defective point — accepted as such
            unresolved += 1 if exhausted and w > min_width else 0
            link(a, b)
            continue
        nm = node(m)
        ok, perm = _resolved(na, nm, nb, prob)
        if ok and nm.count in (na.count, nb.count):
            event = _event(prob, na, nb, perm)
            if event is not None:
                link(a, b, perm)
                if event != "quiet" and not (found and a == 0.0):
                    pending.append(event if event[0] == "bracket" else ("pair", a, b, event[1]))
                    if first_only:
                        onset = report(pending.pop())
                        if onset is not None:
                            return done(found + [onset])
                continue
        stack.append((m, b))
        stack.append((a, m))
    if first_only:
        return done(found)
    # Near s = 0 (a divergence: K0 + pK1 nearly singular) the eigenvalues carry the round-off of
    # λ = s², ε·λ_max, so |s| carries √ε·|s|max — far above the band's floor (5e-10·|s|max): the
    # count flickers there, and each flicker was bracketed and listed as one more onset (a
    # fuzzed 19-DOF brake on 5e13 N/m supports, √ε·|s|max = 0.08 rad/s: 1555 "onsets" at
    # 0–0.009 Hz within 4e-6·p of its one divergence, det(K0 + pK1) = 0 at 0.20699872 — mpmath
    # at 50 digits: one real root crossing s = 0 there —, 60 s of reports). Such a run — each
    # bracket within _WEAK·p of the last, its new growing mode within ZERO_RADIUS·√ε·|s|max of
    # s = 0 — is one event: listed once, at the pencil's real root nearest the run's middle
    # within _WEAK·p of it (a divergence is det(K0 + pK1) = 0 whatever M and C), else at the
    # run's first onset. (Two divergences that close, both inside the round-off, are one.)
    top = float(np.max(np.abs(prob.s_of(n0.vals)), initial=0.0))
    radius = ZERO_RADIUS * math.sqrt(np.finfo(float).eps) * top
    run: list = []  # [index in found, first p, last p] of the current run at s ≈ 0

    def close_run():
        if run and run[2] > run[1]:
            root = _pencil_root(K0, K1, run[1] * (1 - _WEAK), run[2] * (1 + _WEAK))
            if root is not None:
                found[run[0]] = replace(found[run[0]], p=root, omega=0.0, frequency_hz=0.0,
                                        mechanism="divergence")
        run.clear()

    for item in pending:
        a, b = item[1], item[2]
        if run and a - run[2] <= _WEAK * b:
            try:
                s_new = _new_growing(prob, node(a).vals, node(b).vals)
            except ValueError:  # (no growing mode at b: leave it to the report)
                s_new = complex(math.inf)
            if abs(s_new) <= radius:
                run[2] = b
                continue
        onset = report(item)
        if onset is None:
            continue
        if run and onset.p - run[2] <= _WEAK * onset.p and onset.omega <= radius:
            run[2] = onset.p
            continue
        close_run()
        last = found[-1] if found else None
        # at a coalescence the eigenvalues carry √ε errors, so the count may flicker across the
        # band within ~1e-9 of the onset and the scan bracket the same event more than once
        if last is not None and abs(onset.p - last.p) <= 1e-7 * max(onset.p, 1e-300) \
                and abs(onset.omega - last.omega) <= 1e-6 * max(onset.omega, 1e-300):
            continue
        found.append(onset)
        if onset.omega <= radius:
            run[:] = [len(found) - 1, onset.p, onset.p]
    close_run()
    return done(found)


#: An onset whose mode lies within ZERO_RADIUS·√ε·|s|max of s = 0 is inside the round-off of a
#: divergence (:func:`_scan`: a run of such brackets is one event).
ZERO_RADIUS = 4.0


def _pencil_root(K0, K1, lo: float, hi: float) -> float | None:
    """The real root p of det(K0 + pK1) = 0 in [lo, hi] nearest its middle (the generalised
    eigenvalues of K0 x = −p K1 x), or None."""
    import scipy.linalg as sl

    w = sl.eigvals(K0, -K1, check_finite=False)
    w = w[np.isfinite(w)]
    real = w[np.abs(w.imag) <= 1e-9 * np.maximum(np.abs(w), 1e-300)].real
    real = real[(real >= lo) & (real <= hi)]
    if not real.size:
        return None
    return float(real[int(np.argmin(np.abs(real - 0.5 * (lo + hi))))])


def _fold(z):
    """z reflected into the upper half-plane (σ + i|ω|): a conjugate pair as one point."""
    return np.real(z) + 1j * np.abs(np.imag(z))


def _point_segment(z, p0: complex, p1: complex):
    """Distance of the points ``z`` to the segment p0–p1 of the complex plane."""
    t = np.clip(((z - p0) * np.conj(p1 - p0)).real / max(abs(p1 - p0) ** 2, 1e-300), 0.0, 1.0)
    return np.abs(z - (p0 + t * (p1 - p0)))


def _path_gap(prob: _Problem, na: _Node, nb: _Node, u: complex, v: complex) -> float:
    """The least distance between the segment u–v (the new branch from a to b, upper half-plane)
    and the segments of every branch growing in the band at a from its place at a to its matched
    place at b (0 where two paths cross). Straight paths: the scan's interval is resolved, its
    branches move about linearly across it."""
    best = math.inf
    for q0, q1 in zip(*(_fold(x) for x in _growing_paths(prob, na, nb))):
        d = np.concatenate([_point_segment(np.array([q0, q1]), u, v), _point_segment(np.array([u, v]), q0, q1)])
        # (proper crossing: the endpoints of each lie on both sides of the other's line)
        c1 = ((q0 - u) * np.conj(v - u)).imag, ((q1 - u) * np.conj(v - u)).imag
        c2 = ((u - q0) * np.conj(q1 - q0)).imag, ((v - q0) * np.conj(q1 - q0)).imag
        crossed = c1[0] * c1[1] < 0 and c2[0] * c2[1] < 0
        best = min(best, 0.0 if crossed else float(np.min(d)))
    return best


def _strip_gap(prob: _Problem, na: _Node, nb: _Node) -> float:
    """The least |ω| of every branch growing in the band at a, at a and at its matched place at
    b: how far the branches growing already keep from the real axis across the interval."""
    sa, sb = _growing_paths(prob, na, nb)
    if not len(sa):
        return math.inf
    return float(np.min(np.minimum(np.abs(sa.imag), np.abs(sb.imag))))


def _growing_paths(prob: _Problem, na: _Node, nb: _Node) -> tuple[np.ndarray, np.ndarray]:
    """(s at a, s at b) of every branch growing in the band at a, matched from a to b (entry k
    of both: one branch)."""
    perm = _match(na, nb)
    sa, sb = prob.s_of(na.vals), prob.s_of(nb.vals[perm])
    k = np.flatnonzero((normalised_growth(sa) > NEUTRAL) & (np.abs(sa.imag) <= prob.band))
    return sa[k], sb[k]


def _event(prob: _Problem, na: _Node, nb: _Node, perm: np.ndarray):
    """What happens on a resolved interval [a, b], from the growing flags of the matched
    branches: "quiet" (no branch starts or stops growing; also when some only stop — a
    restabilisation), ("pair", ka) (one undamped pair, indices ka at a, turns into a growing
    conjugate pair), ("bracket", a, b, s) (one damped branch with its conjugate, or one divergence
    — refined by _report_interior), or None (more than one event: to be halved)."""
    ga, gb = na.grows, nb.grows[perm]
    new = np.flatnonzero(gb & ~ga)
    if len(new) == 0:
        return "quiet"
    vb, va = nb.vals[perm[new]], na.vals[new]
    if len(new) == 2 and vb[0].imag != 0 and vb[0] == np.conj(vb[1]):
        if prob.damped:
            return ("bracket", na.p, nb.p, *_growing_s(prob, vb, va))
        return ("pair", new)
    if len(new) == 1 and vb[0].imag == 0:
        return ("bracket", na.p, nb.p, *_growing_s(prob, vb, va))
    return None


def _growing_s(prob: _Problem, vals, before) -> tuple[complex, complex]:
    """The fastest-growing s of the tracked values ``vals`` (their s: :meth:`_Problem.s_of`),
    and the same branch's s among ``before`` (its matched values at the interval's start)."""
    s = prob.s_of(np.asarray(vals))
    k = int(np.argmax(normalised_growth(s)))
    return complex(s[k]), complex(prob.s_of(np.asarray(before))[k])


#: A pair's coalescence is its onset when it grows beyond the band within this fraction of p
#: past it (the dense check, :mod:`brakegen.stability.dense`, applies the same rule).
_WEAK = 1e-3


#: A damped crossing's (or a divergence's) bracket from the scan is narrowed on the band's edge
#: to this width relative to p before ``brentq`` takes its root (≈ 26 bisections from a first
#: grid cell): narrow, because a nearly undamped coalescence's σ is round-off just before it —
#: at 1e-6, brentq found a root of that noise 6e-8 early (ζ = 1e-308,
#: tests/test_onset_robust.py) — and the crossing branch moves far less than its distance to
#: any other within it.
_EDGE = 1e-9

#: _report_pair could not follow the pair: the interval is refined by _report_interior instead.
_LOST = object()


def _signed_D(l1: complex, l2: complex) -> float:
    """(λ1 − λ2)² of a pair that is real (> 0) or a conjugate pair (< 0): analytic in p through
    their coalescence (a symmetric function of the pair, accurate to O(ε) although each λ
    there carries √ε)."""
    d = l1 - l2
    if l1.imag == 0 and l2.imag == 0:
        return float(d.real * d.real)
    if l1 == np.conj(l2):
        return -float(abs(d) ** 2)
    return float((d * d).real)


def _pair_slope(nd: _Node, kk) -> float:
    """dD/dp of the pair kk at a node: Re 2(λ_i − λ_j)(λ_i′ − λ_j′) (finite through a
    coalescence although each λ′ is not); NaN when a derivative is not finite."""
    l, d = nd.vals[kk], nd.ders[kk]
    if not np.all(np.isfinite(d)):
        return math.nan
    return float((2 * (l[0] - l[1]) * (d[0] - d[1])).real)


def _tight_bracket(f, lo, hi, f_lo, f_hi, d_lo, d_hi):
    """A bracket of the root of f (f_lo > 0 > f_hi) much narrower than [lo, hi], so that brentq
    needs a few steps instead of ~15: the root of the cubic Hermite interpolant of f from the
    values and slopes at both ends, then steps of 1e-7·(hi − lo), growing 30-fold, towards the
    sign change. [lo, hi] itself when the slopes are not finite or the steps leave it."""
    h = hi - lo
    if not (math.isfinite(d_lo) and math.isfinite(d_hi)) or h <= 0:
        return lo, hi
    # H(t) = f_lo h00 + h d_lo h10 + f_hi h01 + h d_hi h11, t ∈ [0, 1]
    m0, m1 = h * d_lo, h * d_hi
    coef = [2 * f_lo + m0 - 2 * f_hi + m1, -3 * f_lo - 2 * m0 + 3 * f_hi - m1, m0, f_lo]
    t = [r.real for r in np.roots(coef) if abs(r.imag) < 1e-12 and 0 <= r.real <= 1]
    t_lin = f_lo / (f_lo - f_hi)
    x = lo + h * (min(t, key=lambda r: abs(r - t_lin)) if t else t_lin)
    fx = f(x)
    if fx == 0:
        return x, x
    step = 1e-7 * h
    while step < h:
        y = x + step if fx > 0 else x - step
        if not lo < y < hi:
            break
        fy = f(y)
        if (fy > 0) != (fx > 0) or fy == 0:
            return (x, y) if x < y else (y, x)
        x, fx, step = y, fy, 30 * step
    return (x, hi) if fx > 0 else (lo, x)


def _report_pair(prob, node, chain, origin, a, b, ka, ref, unresolved) -> Onset | None:
    """The onset of an undamped pair (indices ka at a) that is a growing conjugate pair at b:
    its coalescence, the root of D = (λ_i − λ_j)² (brentq, eigenvalues only). When the pair is
    complex already at a (a weak coupling: σ below the band for a while past the coalescence)
    the chain of finished nodes is walked back to the last node where it is real. None when
    the pair was growing already at a (entering the band from above); _LOST when it cannot be
    followed or is complex back to p = 0 (then the band's edge in [a, b] is refined instead,
    by _report_interior)."""
    from scipy.optimize import brentq

    na = node(a)
    g = normalised_growth(prob.s_of(na.vals))
    if np.any(g[ka] > NEUTRAL) or np.any(g[ka + len(na.vals)] > NEUTRAL):
        return None  # growing (outside the band) already at a
    key = origin[a][ka]
    pos = chain.index(a)
    hi = b
    lo = None
    for q in reversed(chain[:pos + 1]):
        nq = node(q)
        k = np.flatnonzero(np.isin(origin[q], key))
        if len(k) != 2:
            return _LOST
        l1, l2 = nq.vals[k[0]], nq.vals[k[1]]
        if not ((l1.imag == 0 and l2.imag == 0) or l1 == np.conj(l2)):
            return _LOST  # not one pair here: the tracking lost it
        if _signed_D(l1, l2) > 0:
            lo = q
            break
        hi = q
    if lo is None:
        return _LOST
    n_lo, n_hi = node(lo), node(hi)
    k_lo = np.flatnonzero(np.isin(origin[lo], key))
    k_hi = np.flatnonzero(np.isin(origin[hi], key)) if hi in origin else _match(na, n_hi)[ka]

    def members(p, with_growth=False):
        """The pair's two eigenvalues at p: those nearest the predictions from the nearer end
        (and the pair's largest normalised growth g, with the spectrum's scale)."""
        w = prob.vals(p)
        nd, kk = (n_lo, k_lo) if p - lo <= hi - p else (n_hi, k_hi)
        pred = _predict(nd, p - nd.p)[kk]
        d = np.abs(w[:, None] - pred[None, :])
        i = int(np.argmin(d[:, 0]))
        d[i, 1] = np.inf
        j = int(np.argmin(d[:, 1]))
        if not with_growth:
            return w[i], w[j]
        g = normalised_growth(prob.s_of(w))
        n = len(w)
        return w[i], w[j], float(np.max(g[[i, j, i + n, j + n]]))

    ends = {lo: _signed_D(*n_lo.vals[k_lo]), hi: _signed_D(*n_hi.vals[k_hi])}

    def f(p):  # (cached: brentq evaluates the bracket's ends again)
        if p not in ends:
            ends[p] = _signed_D(*members(p))
        return ends[p]
    if not ends[lo] > 0 or not ends[hi] < 0:
        return _LOST
    a_, b_ = _tight_bracket(f, lo, hi, ends[lo], ends[hi], _pair_slope(n_lo, k_lo), _pair_slope(n_hi, k_hi))
    # to 1e-12 relative: D's round-off (O(ε) of the spectrum's scale) dominates it closer in,
    # where brentq would only bisect noise
    pc = brentq(f, a_, b_, xtol=1e-12 * max(hi, 1e-300), rtol=4 * np.finfo(float).eps, maxiter=200)
    # the coalescence is the onset when the pair grows beyond the band within 1e-3·pc of it;
    # a coupling so weak that σ/|s| stays below NEUTRAL longer is no growth until the band's
    # edge (module band), found as the root of the pair's g − NEUTRAL
    q = pc * (1 + _WEAK)
    edge = q < b and members(q, True)[2] <= NEUTRAL
    if edge:
        pc = brentq(lambda p: members(p, True)[2] - NEUTRAL, q, b, xtol=1e-12 * b,
                    rtol=4 * np.finfo(float).eps, maxiter=200)
    l1, l2 = members(pc)
    omega = math.sqrt(max(0.5 * (l1 + l2).real, 0.0))
    # growth just above onset: σ = |Im √λ| of the pair
    dp = 1e-6 * max(pc, 1e-3 * (b if b > 0 else 1.0))
    sig = float(np.max(np.abs(np.sqrt(np.asarray(members(pc + dp), dtype=complex)).imag)))
    mm = _mode_map(prob, ref, node(0.0).vals)
    i, j = (int(mm[k]) for k in key)
    # (on the band's edge the onset is not the meeting: "edge", σ there taken as linear — the
    # sensitivities differentiate it by differences of the onset, not by the meeting's formula,
    # which was 18 % off: bench/hostile_answers.py seed 8)
    law, coef = ("edge", sig / dp) if edge else ("sqrt", sig / math.sqrt(dp))
    return Onset(float(pc), omega, omega / (2 * math.pi), tuple(sorted((i, j))), "flutter",
                 "interior", law, coef, prob.count, unresolved)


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


def _doublet_split(prob: _Problem, n0: _Node, p_max: float):
    """A cluster at p = 0 that friction turns into a growing pair for every small p > 0.

    Predicted by the first-order splitting (growth part of the restricted operator's
    eigenvalues above _SPLIT·‖A1‖ — round-off is ~1e-16·‖A1‖, so a doublet that friction does
    not split, like two identical shoes, never qualifies) and confirmed by solving at the p
    where the prediction gives g = 1000·NEUTRAL and at ten times that p. Returns (cluster,
    rates) or None."""
    v = n0.vals
    for g in _clusters(v, n0.scale):
        nu = n0.ders[g]
        if len(g) < 2 or not np.all(np.isfinite(nu)):
            continue
        mag = float(np.max(np.abs(v[g])))
        if prob.damped:
            if abs(float(normalised_growth(prob.s_of(v))[g[0]])) > NEUTRAL:
                continue  # not on the imaginary axis: damped, the scan decides
            rate = float(np.max(nu.real))
            p_chk = 1e3 * NEUTRAL * mag / rate if rate > 0 else math.inf
        else:
            rate = float(np.max(np.abs(nu.imag)))
            p_chk = 2e3 * NEUTRAL * mag / rate if rate > 0 else math.inf
        if rate <= _SPLIT * prob.norm1 or not 10 * p_chk <= p_max:
            continue
        # solved directly (not cached): these nodes must not join the scan's verified ones
        if prob.node(p_chk).unstable and prob.node(10 * p_chk).unstable:
            return g, nu
    return None


def _sigma_of(prob: _Problem, p: float) -> tuple[float, complex]:
    """max Re s at p (1/s) among the modes in the band, and that eigenvalue."""
    w = prob.vals(p)
    s = prob.s_of(w)
    k = int(np.argmax(np.where(np.abs(s.imag) <= prob.band, s.real, -np.inf)))
    return float(s[k].real), complex(s[k])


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
            if others and omega > 0:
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
    lam0 = v[g[0]]
    omega = abs(lam0.imag) if prob.damped else math.sqrt(max(lam0.real, 0.0))
    # σ grows linearly from 0+: measure the coefficient a little above 0
    dp = 1e-6 / (float(np.max(np.abs(nu))) / max(n0.scale, 1e-300) + 1e-300)
    sig, _ = _sigma_of(prob, dp)
    return Onset(0.0, omega, omega / (2 * math.pi), (idx[0], idx[-1]), "flutter", "doublet",
                 "linear", sig / dp, prob.count)


def _new_growing(prob: _Problem, vals_a: np.ndarray, vals_b: np.ndarray) -> complex:
    """The eigenvalue s growing at b that is farthest from every s growing at a (the first
    onset: the fastest growing at b), from the tracked values at a and b."""
    sa, sb = prob.s_of(vals_a), prob.s_of(vals_b)
    ga, gb = normalised_growth(sa), normalised_growth(sb)
    inb = np.abs(sb.imag) <= prob.band
    grow_a, cand = sa[(ga > NEUTRAL) & (np.abs(sa.imag) <= prob.band)], np.flatnonzero((gb > NEUTRAL) & inb)
    if len(grow_a) == 0:
        return complex(sb[int(np.argmax(np.where(inb, gb, -np.inf)))])
    dist = np.min(np.abs(sb[cand][:, None] - grow_a[None, :]), axis=1)
    return complex(sb[int(cand[int(np.argmax(dist))])])


def _brentq_back(f, a, b, positive_below):
    """Root of ``f`` in (q, b]: step back from a to a q where f has the stable side's sign
    (positive, or negative with ``positive_below=False``), no farther than b(1 − 1e-3) — the
    window the batched study (:mod:`brakegen.studies.paper_batch`) applies too — then
    ``brentq``. None when no such q is found or f(b) is not on the unstable side."""
    from scipy.optimize import brentq

    def stable_side(v):
        return v > 0 if positive_below else v < 0
    fb = f(b)
    if stable_side(fb) or fb == 0:
        return None
    q_min = max(b - 1e-3 * b, 0.0)
    step, q = b - a, a
    fq = f(q)
    if not stable_side(fq) and abs(fb) > abs(fq) and a > q_min:
        # the first step to where f's secant through a and b reaches the stable side, overshot
        # by half: a damped crossing (f linear) takes one step; at a coalescence f(a) is noise
        # ≪ f(b) and the step stays tiny. Then doubling steps.
        jump = 1.5 * abs(fq) * (b - a) / (abs(fb) - abs(fq))
        if jump > 0 and math.isfinite(jump):
            q = max(a - jump, q_min)
            step, fq = max(a - q, step), f(q)
    while not stable_side(fq):
        if q <= q_min:
            return None
        q, step = max(q - step, q_min), 2 * step
        fq = f(q)
    return brentq(f, q, b, xtol=1e-15 * max(b, 1e-300), rtol=4 * np.finfo(float).eps, maxiter=200)


def _linear_crossing(prob, branch, pc: float, b: float) -> bool:
    """Whether the root pc of a damped branch's g is a crossing of σ = 0, not a root of its
    round-off: mirrored about pc, the growth g(b) > 0 at the bracket's end must be met by a
    decay — of at least a tenth of it (g ∝ p − pc), or, for a crossing that bends (a weakly
    damped pair veering near a meeting: g from −5e-9 to +5e-8 over 1e-4·p), of more than
    :data:`ROUNDOFF_MARGIN` × the branch's round-off there
    (:func:`~brakegen.stability.band.growth_roundoff`). A branch
    whose σ is round-off until it grows (an undamped pair of a brake damped elsewhere — drum
    and one shoe undamped, the other shoe damped — coalescing: σ ≈ ±1e-13·|s| flickering until
    the coalescence, then √(p − p_c)) has no such decay, and brentq on g found a root of its
    round-off up to 1e-3·b early (a paper brake's S = 7 onset 1.3e-4 early); its onset is the
    band's edge, at its coalescence. Without the second form, σ = 0 crossed 5e-5·p and 8e-4·p
    before the band's edge by two paper brakes (bench/hostile_answers.py seed 2) was passed over
    for the edge."""
    g_b = branch(b)[0]
    q = max(2 * pc - b, 0.0)
    g_q, s_q = branch(q)
    if g_q < -0.1 * g_b:
        return True
    return g_q < 0 and -g_q > ROUNDOFF_MARGIN * float(growth_roundoff(prob.A0 + q * prob.A1, s_q))


#: How far above its round-off (:func:`~brakegen.stability.band.growth_roundoff`) a damped
#: branch's decay must be for a root of its σ to be a crossing when the decay is less than
#: linear (the batched study, :mod:`brakegen.studies.paper_batch`, applies it too).
ROUNDOFF_MARGIN = 100.0


def _damped_coalescence(prob, s_b: complex, a: float, b: float) -> float | None:
    """The coalescence of the two upper-half eigenvalues nearest ``s_b`` (the mode growing at
    the band's edge b): the root of Re (s1 − s2)² — negative while they are apart in ω with
    σ ≈ 0, positive once they are apart in σ, smooth through the meeting (a symmetric function
    of the pair) — when the pair grows beyond the band within _WEAK·p of it, as
    :func:`_report_pair` decides for an undamped pair (and bench/onset_check's dense scan
    for both); None otherwise (the band's edge). A pair so weakly coupled that it grows
    beyond the band 7e-4·p after it meets (σ ≈ 4e-10 1/s before) was placed at the band's edge,
    7e-4 late."""
    sb = complex(s_b.real, abs(s_b.imag))

    def members(p):
        s = prob.vals(p)
        up = s[s.imag >= 0]
        k = np.argsort(np.abs(up - sb))[:2]
        return up[k]

    def pair(p):
        m = members(p)
        return float(((m[0] - m[1]) ** 2).real) if len(m) == 2 else math.nan

    pc = _brentq_back(pair, a, b, positive_below=False)
    if pc is None or b - pc > _WEAK * pc:
        return None
    m = members(pc)
    if abs(m[0] - m[1]) > 1e-3 * abs(sb):  # two modes apart, not a meeting
        return None
    return pc


def _report_interior(prob, node, origin_a, bracket, ref, unresolved, judged=None) -> Onset | None:
    """The onset in ``bracket`` (a, b): the count of growing modes is higher at b. ``judged``:
    the tracked values at a and b on which that count was taken (default the nodes' own)."""
    a, b = bracket
    va, vb = judged if judged is not None else (node(a).vals, node(b).vals)
    s_b = _new_growing(prob, va, vb)  # the mode that starts to grow in the bracket
    s_scale = float(np.max(np.abs(prob.s_of(node(b).vals))))
    if math.isfinite(prob.band):
        s_a = prob.s_of(node(a).vals)
        k = int(np.argmin(np.abs(s_a - s_b)))
        if normalised_growth(s_a)[k] > NEUTRAL and abs(s_a[k].imag) > prob.band:
            # a mode growing already, entering the band from above: not an onset. (Inside the
            # band it is the same mode at the band's edge, where eig and eigvals may differ in
            # the last digit: a near-zero-frequency damped mode crossing there was lost.)
            return None

    def branch(p):
        """(g, s) of the crossing branch: the eigenvalue at p nearest to s_b."""
        w = prob.vals(p)
        s = prob.s_of(w)
        k = int(np.argmin(np.abs(s - s_b)))
        return float(normalised_growth(s)[k]), complex(s[k])

    pc, meeting = None, False
    if prob.damped:
        # the onset is where σ of the crossing branch changes sign (it may sit inside the band
        # at a): brentq on a clean sign change
        pc = _brentq_back(lambda p: branch(p)[0], a, b, positive_below=False)
        if pc is None or not _linear_crossing(prob, branch, pc, b):
            # no crossing of σ = 0 within 1e-3·b, or a root of round-off: a pair whose σ is
            # (nearly) zero until it coalesces — its coalescence, or else the band's edge
            pc = _damped_coalescence(prob, s_b, a, b)
            meeting = pc is not None
    elif abs(s_b.imag) > 1e-9 * s_scale:
        # undamped flutter: the signed squared distance of the merging pair, (λ_i − λ_j)² —
        # positive while real, negative once complex, smooth through the coalescence (a
        # symmetric function of the pair, computed to O(ε) although each λ there carries √ε)
        target = (-(s_b * s_b)).real

        def pair(p):
            w = prob.vals(p)
            kk = np.argsort(np.abs(w - target))[:2]
            d = w[kk[0]] - w[kk[1]]
            if abs(w[kk[0]].imag) > 0 and abs(w[kk[0]] - np.conj(w[kk[1]])) < abs(d):
                return -(abs(d) ** 2)
            return abs(d) ** 2
        pc = _brentq_back(pair, a, b, positive_below=True)
    else:  # undamped divergence: the real λ nearest zero crosses it
        def lowest(p):
            w = prob.vals(p)
            return float(w[int(np.argmin(np.abs(w)))].real)
        pc = _brentq_back(lowest, a, b, positive_below=True)
    edge = pc is None
    if edge:  # no clean sign change: bisect the band
        lo, hi = a, b
        while hi - lo > 1e-13 * hi:
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if prob.growth(mid)[0] > NEUTRAL:
                hi = mid
            else:
                lo = mid
        pc = hi
    _, s_c = branch(pc)
    flutter = abs(s_b.imag) > 1e-9 * s_scale
    omega = abs(s_c.imag) if flutter else 0.0
    mech = "flutter" if flutter else "divergence"
    # the branches at a, named by their origin at p = 0 (the scan's chain), and the two that meet
    origin = origin_a
    chain = [node(0.0), node(a)]
    va = chain[-1].vals
    if prob.damped:
        sb = s_b if s_b.imag >= 0 else np.conj(s_b)
        cand = np.where(va.imag >= -1e-12 * chain[-1].scale)[0]
        k1 = int(cand[int(np.argmin(np.abs(va[cand] - sb)))])
        rest = [int(c) for c in cand if c != k1]
        k2 = min(rest, key=lambda c: abs(va[c].imag - va[k1].imag)) if (rest and flutter) else k1
    else:
        lam_b = -(s_b * s_b)
        kk = np.argsort(np.abs(va - lam_b))
        k1, k2 = (int(kk[0]), int(kk[1])) if (flutter and len(kk) > 1) else (int(kk[0]),) * 2
    mm = _mode_map(prob, ref, chain[0].vals)
    i, j = int(mm[origin[k1]]), int(mm[origin[k2]])
    # growth just above onset
    dp = 1e-6 * max(pc, 1e-3 * (b if b > 0 else 1.0))
    sig, _ = _sigma_of(prob, pc + dp)
    # (a damped pair's meeting: √; an onset placed on the band's edge, damped or not: "edge",
    # its σ taken as linear — as _report_pair labels an undamped one)
    law = "edge" if edge else ("linear" if not meeting else "sqrt") if prob.damped else "sqrt"
    coef = sig / math.sqrt(dp) if law == "sqrt" else sig / dp
    return Onset(float(pc), omega, omega / (2 * math.pi), tuple(sorted((i, j))), mech,
                 "interior", law, coef, prob.count, unresolved)
