"""The paper's per-order 4-DOF model for many designs at once: parameter rows → onsets.

:func:`evaluate` takes a base brake, the scattered keys and an (n, d) array of their values
(file units: SI, degrees) and returns, per design, every drum order's flutter onset and the
growth rate at the design's own friction — with no per-design Python object:

1. :func:`design_columns` resolves the rows into per-design arrays of the 24 kernel arguments
   (the drum's rectangular form derived, ``shoe.*`` applied to both shoes unless a shoe
   overrides the key, as a parameter file resolves it), the lining stiffness
   L = E·b·r_c/h, the signed friction and the damping ratios;
2. :func:`characteristic_values` solves eq. 15/16 for every arc at once with
   ``scipy.optimize.elementwise.find_root`` (Chandrupatla's bracketing method on the branch
   of order n, the bracket of :func:`brakegen.shoe._exact_scalar`) — "improved"/"okamura" are
   closed forms;
3. the generated kernels (:func:`brakegen.kernels.matrices`) evaluate M, K, A, B for all
   (order, design) pairs in one call;
4. :func:`onsets` finds the first growing |μ| of every system by a batched scan of
   :data:`N_SCAN` intervals of [0, μ_max] with :func:`brakegen.stability.growth_rates`
   (closed-form quartic, LAPACK where unsure; damped: every eigenvalue of the balanced state
   matrix), then bisection of the first bracket on the same verdict to the band's edge, and
   the refinement :func:`~brakegen.stability.flutter_onset` applies there (:func:`_refine`:
   damped, σ's sign change within 1e-3·p before the edge; else the meeting of a pair that is
   neutral until it coalesces within 1e-3·p; else the edge).

"Growing" is the stated band of :mod:`brakegen.stability.band` on the fastest-growing mode:
σ > 5e-8·|s|. What the scan does not guarantee and :func:`~brakegen.stability.flutter_onset`
does (its adaptive first-order checks): a flutter window that opens and closes between two
scan nodes (narrower than μ_max/N_SCAN) is missed. tests/test_montecarlo.py compares random
designs with ``brakegen stability``.
"""

from __future__ import annotations

import math

import numpy as np

from brakegen import kernels
from brakegen.stability.band import NEUTRAL

#: Intervals of the onset scan on [0, μ_max] (flutter_onset starts from 64 and refines).
N_SCAN = 128
#: Bisection steps of a bracket: (μ_max/N_SCAN)·2⁻³² ≈ 4e-12 for μ_max = 2 (the band's own
#: offset from the coalescence is ~1e-8 relative: flutter_onset refines on the pair's distance).
N_BISECT = 32
_SHOE_PROPS = ("E", "rho", "area", "inertia", "radius")


def design_columns(brake, keys, X) -> dict:
    """Per-design arrays (n,) of every input of the paper model (module docstring, step 1).

    Returns {"args": {kernel argument (no S): array or float}, "L", "mu" (signed friction of
    the equations of motion), "direction" (±1, the onset search direction as
    :attr:`~brakegen.params.Model.friction_direction`), "zeta" (n, 4) or None, "arcs"
    {shoe: degrees}}.
    """
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    col = {k: X[:, i] for i, k in enumerate(keys)}
    d, m = brake.drum, brake.model

    def get(key, default):
        return col[key] if key in col else np.full(n, float(default))

    args = {"drum_E": get("drum.E", d.E), "drum_rho": get("drum.rho", d.rho)}
    if d.form == "rectangular":
        br, wall, length = (get(f"drum.{k}", getattr(d, k)) for k in ("braking_radius", "wall", "length"))
        # float_power is C pow, as the parameter file's wall ** 3 on a float; numpy's ** 3
        # multiplies (1 ulp apart for ~5 % of walls)
        args.update(drum_radius=br + wall / 2.0, drum_area=length * wall,
                    drum_inertia=length * np.float_power(wall, 3.0) / 12.0)
    else:
        args.update({f"drum_{k}": get(f"drum.{k}", getattr(d, k)) for k in ("radius", "area", "inertia")})
    arcs = {}
    for prefix, name in (("ss", "trailing"), ("sp", "leading")):
        part = getattr(brake, name)
        own = brake._doc.get(name, {})
        for prop in _SHOE_PROPS:
            if f"{name}.{prop}" in col:
                args[f"{prefix}_{prop}"] = col[f"{name}.{prop}"]
            elif prop not in own and f"shoe.{prop}" in col:
                args[f"{prefix}_{prop}"] = col[f"shoe.{prop}"]
            else:
                args[f"{prefix}_{prop}"] = np.full(n, float(getattr(part, prop)))
        start, arc = get(f"{name}.start", part.start), get(f"{name}.arc", part.arc)
        args[f"{prefix}_half_arc"] = np.radians(arc) / 2.0
        args[f"{prefix}_mid"] = np.radians(start + arc / 2.0)
        arcs[name] = arc
    ln = brake.lining
    L = (get("lining.E", ln.E) * get("lining.width", ln.width) * get("lining.contact_radius", ln.contact_radius)
         / get("lining.thickness", ln.thickness))
    mu = m.rotation_sign * get("friction", m.friction)
    direction = np.where(mu == 0, m.rotation_sign, np.sign(mu))
    ratios = [get(f"model.damping.{k}", getattr(m.damping, k)) for k in ("trailing", "leading", "drum")]
    zeta = None
    if any(np.any(r != 0) for r in ratios):
        zeta = np.stack([ratios[0], ratios[1], ratios[2], ratios[2]], axis=-1)
    return {"args": args, "L": L, "mu": mu, "direction": direction, "zeta": zeta, "arcs": arcs}


def _residual(x, h, family):
    """Eq. 15/16 times cos x (sin x), as :func:`brakegen.shoe._residual`, elementwise."""
    r = math.sqrt(2.0) * h
    y = np.sqrt(np.maximum((x - r) * (x + r), 0.0))
    if family == "symmetric":
        return x * np.sin(x) + (y * np.tanh(y)) * np.cos(x)
    with np.errstate(invalid="ignore", divide="ignore"):
        ycothy = np.where(y > 0.0, y / np.tanh(y), 1.0)
    return x * np.cos(x) - ycothy * np.sin(x)


def characteristic_values(arc_deg, order: int, family: str, method: str):
    """(λ1, λ3) per arc (degrees, any shape), batched; the same roots as
    :func:`brakegen.shoe.characteristic_values` (which solves them one by one with brentq).
    Arcs must have a real λ3 for this order (validated at the sampled range's ends)."""
    from brakegen import shoe

    arc = np.radians(np.asarray(arc_deg, dtype=float))
    if method != "exact":
        return shoe.characteristic_values(arc, order, family=family, method=method)
    from scipy.optimize import elementwise

    h = 0.5 * arc
    n = int(order)
    lo, hi = ((n - 0.5) * math.pi, n * math.pi) if family == "symmetric" else (n * math.pi, (n + 0.5) * math.pi)
    lo = np.maximum(lo, math.sqrt(2.0) * h)
    res = elementwise.find_root(lambda x, hh: _residual(x, hh, family), (lo, np.full_like(h, hi)), args=(h,),
                                tolerances=dict(xatol=1e-300, xrtol=4 * np.finfo(float).eps, fatol=0.0, frtol=0.0))
    x = res.x
    r = math.sqrt(2.0) * h
    y = np.sqrt(np.maximum((x - r) * (x + r), 0.0))
    return x / h, y / h


def _state_eigs(M, K, C) -> np.ndarray:
    """Every eigenvalue s (N, 8) of M s² + C s + K, batched (of :func:`_state_matrix`)."""
    return np.linalg.eigvals(_state_matrix(M, K, C))


def _state_matrix(M, K, C) -> np.ndarray:
    """The state matrices (N, 8, 8) of M s² + C s + K, y = [x, ẋ/ω0]: [[0, ω0 I], [−M⁻¹K/ω0,
    −M⁻¹C]] with ω0² = mean |diag M⁻¹K| per system (both blocks O(ω0), as the single-brake
    solver balances it)."""
    from brakegen.stability._inputs import _mass_inverse_apply

    n = K.shape[-1]
    Mb = np.broadcast_to(M, K.shape)
    MK = _mass_inverse_apply(Mb, K)
    w0 = np.sqrt(np.mean(np.abs(np.diagonal(MK, axis1=-2, axis2=-1)), axis=-1))
    w0 = np.where(w0 > 0, w0, 1.0)[:, None, None]
    S = np.zeros(K.shape[:-2] + (2 * n, 2 * n))
    S[..., :n, n:] = w0 * np.eye(n)
    S[..., n:, :n] = -MK / w0
    S[..., n:, n:] = -_mass_inverse_apply(Mb, np.broadcast_to(C, K.shape))
    return S


def _verdict(M, K, C):
    """(growing, σ, ω) per system: σ the largest growth rate, ω its |Im s|; growing — some mode
    beyond the band of stability.band. Undamped: the fastest-growing mode's σ > NEUTRAL·|s|
    (the closed-form quartic of growth_rates gives σ only; a neutral mode's σ is exactly 0).
    Damped: every eigenvalue, normalised as the single-brake solver does
    (:func:`~brakegen.stability.band.normalised_growth`) — the largest σ may be a 1 MHz mode's
    round-off while a slower mode grows."""
    from brakegen.stability import growth_rates
    from brakegen.stability.band import normalised_growth

    if C is None:
        sigma, omega = growth_rates(M, K, C)
        om = np.nan_to_num(omega)
        grow = sigma > NEUTRAL * np.hypot(sigma, om)
        return grow, sigma, om
    # a design whose C is 0 (its ratios 0 beside damped companions) is undamped: the same
    # numbers as in a batch without damping (the results must not depend on the companions)
    zero = ~np.any(C != 0, axis=(-2, -1))
    grow, sigma, om = np.zeros(len(K), dtype=bool), np.empty(len(K)), np.empty(len(K))
    if zero.any():
        Mz = M[zero] if M.ndim == 3 else M
        grow[zero], sigma[zero], om[zero] = _verdict(Mz, K[zero], None)
    if (~zero).any():
        d = ~zero
        s = _state_eigs(M[d] if M.ndim == 3 else M, K[d], C[d])
        k = np.argmax(s.real, axis=-1)[:, None]
        top = np.take_along_axis(s, k, axis=-1)[:, 0]
        grow[d], sigma[d], om[d] = np.any(normalised_growth(s) > NEUTRAL, axis=-1), top.real, np.abs(top.imag)
    return grow, sigma, om


#: A damped onset's refinement looks back this fraction of p from the band's edge, as the
#: single-brake solver does (stability.onset: _brentq_back's step-back limit and _WEAK).
WEAK = 1e-3


def _refine(M, K0, K1, C, hi, damped):
    """The onsets of systems (arrays (m, 4, 4); C zeros where undamped, ``damped`` (m,) bool)
    whose band's edge is ``hi`` (m,), by the rules of the single-brake solver
    (:func:`brakegen.stability.flutter_onset`): damped, where σ of the crossing branch (the
    eigenvalue nearest the one growing at the edge) changes sign within WEAK·p before the edge
    — a crossing, checked by its decay mirrored about the root (a tenth of its growth at the
    edge, or far above its round-off: stability.onset._linear_crossing) —; else (and
    undamped) the meeting of the two upper-half eigenvalues nearest it (Re (s1 − s2)² changes
    sign there) within WEAK·p — an undamped pair's coalescence, which a weak coupling (a soft
    lining) clears the band up to 1e-3·p after, or a damped brake's pair that is neutral until
    it coalesces —; else the edge. Returns (p, ω) per system; bisection throughout (the points
    a system is solved at do not depend on its companions)."""
    from brakegen.stability.band import growth_roundoff, normalised_growth
    from brakegen.stability.onset import ROUNDOFF_MARGIN

    m = len(hi)
    rows = np.arange(m)

    def eigs(p, sel):
        return _state_eigs(M[sel], K0[sel] + p[:, None, None] * K1[sel], C[sel])

    s_hi = eigs(hi, rows)
    g_hi = np.where(s_hi.imag >= 0, normalised_growth(s_hi), -np.inf)
    kb = np.argmax(g_hi, axis=1)
    s_b = s_hi[rows, kb]
    gb = g_hi[rows, kb]

    def branch_g(p, sel):
        s = eigs(p, sel)
        k = np.argmin(np.abs(s - s_b[sel, None]), axis=1)
        return normalised_growth(s)[np.arange(len(sel)), k], s[np.arange(len(sel)), k]

    def pair(p, sel):
        s = eigs(p, sel)
        d = np.where(s.imag >= 0, np.abs(s - s_b[sel, None]), np.inf)
        k = np.argsort(d, axis=1)[:, :2]
        a, b = s[np.arange(len(sel)), k[:, 0]], s[np.arange(len(sel)), k[:, 1]]
        return ((a - b) ** 2).real, np.abs(a - b)

    def bisect(f, lo, up, sel):
        """The sign change of f (negative at lo, positive at up) for systems sel."""
        for _ in range(45):
            mid = 0.5 * (lo + up)
            pos = f(mid, sel) > 0
            up, lo = np.where(pos, mid, up), np.where(pos, lo, mid)
        return up

    out = hi.copy()
    q = hi * (1 - WEAK)
    cross = np.flatnonzero(damped & (branch_g(q, rows)[0] < 0))
    done = np.zeros(m, dtype=bool)
    if cross.size:
        r = bisect(lambda p, sel: branch_g(p, sel)[0], q[cross], hi[cross], cross)
        # (stability.onset._linear_crossing: decay mirrored about the root, a tenth of the growth
        # at the edge, or far above the branch's round-off for a crossing that bends)
        mirror = np.maximum(2 * r - hi[cross], 0.0)
        g_m, s_m = branch_g(mirror, cross)
        linear = g_m < -0.1 * gb[cross]
        bends = np.flatnonzero(~linear & (g_m < 0))
        if bends.size:
            sel = cross[bends]
            S = _state_matrix(M[sel], K0[sel] + mirror[bends, None, None] * K1[sel], C[sel])
            linear[bends] = -g_m[bends] > ROUNDOFF_MARGIN * growth_roundoff(S, s_m[bends])
        out[cross[linear]] = r[linear]
        done[cross[linear]] = True
    rest = np.flatnonzero(~done)
    if rest.size:
        meet = rest[(pair(q[rest], rest)[0] < 0) & (pair(hi[rest], rest)[0] > 0)]
        if meet.size:
            c = bisect(lambda p, sel: pair(p, sel)[0], q[meet], hi[meet], meet)
            close = pair(c, meet)[1] <= 1e-3 * np.abs(s_b[meet])
            out[meet[close]] = c[close]
    omega = np.abs(branch_g(out, rows)[1].imag)
    return out, omega


def onsets(M, K0, K1, C, direction, mu_max: float):
    """First |μ| in [0, mu_max] with a growing mode of M ẍ + C ẋ + (K0 + μ·dir·K1) x = 0, per
    system (arrays (n, 4, 4); C None or (n, 4, 4); ``direction`` (n,) ±1).

    Returns (mu_c, frequency_hz), NaN where none is found (module docstring for the method).
    Few systems are evaluated at many scan nodes per call (the work per call stays near
    :data:`BATCH` points); each system meets the same μ values whatever its companions.
    """
    n = K0.shape[0]
    K1d = K1 * direction[:, None, None]
    mu_c = np.full(n, np.nan)
    freq = np.full(n, np.nan)
    first = np.full(n, -1)
    step = mu_max / N_SCAN
    todo = np.arange(n)
    Mt, K0t, K1t, Ct = M, K0, K1d, C  # the systems still scanned (compacted when some are found)
    k0 = 0
    while k0 <= N_SCAN and todo.size:
        nodes = np.arange(k0, min(N_SCAN + 1, k0 + max(1, BATCH // todo.size)))
        p = nodes * step
        m = todo.size
        if len(nodes) == 1:
            grow, _, om = _verdict(Mt, K0t + p[0] * K1t, Ct)
        else:  # (nodes, systems) points, node-major
            grow, _, om = _verdict(_tile(Mt, len(nodes)), (K0t[None] + p[:, None, None, None] * K1t[None]).reshape(-1, 4, 4),
                                   None if Ct is None else _tile(Ct, len(nodes)))
        k0 = nodes[-1] + 1
        grow, om = grow.reshape(len(nodes), m), om.reshape(len(nodes), m)
        any_ = grow.any(axis=0)
        if not any_.any():
            continue
        j = np.argmax(grow, axis=0)  # first growing node per system in this block
        first[todo[any_]] = nodes[j[any_]]
        at0 = any_ & (nodes[j] == 0)
        mu_c[todo[at0]] = 0.0
        freq[todo[at0]] = om[0, at0] / (2 * math.pi)
        keep = ~any_
        todo, Mt, K0t, K1t = todo[keep], Mt[keep], K0t[keep], K1t[keep]
        Ct = None if Ct is None else Ct[keep]
    idx = np.flatnonzero(first > 0)
    if idx.size:
        lo = (first[idx] - 1) * step
        hi = first[idx] * step
        Mi, K0i, K1i, Ci = M[idx], K0[idx], K1d[idx], None if C is None else C[idx]
        # plain bisection, whatever the batch: the points a system is evaluated at must not
        # depend on which other systems share its chunk (bit-identical results)
        k, steps = 1, N_BISECT
        frac = np.arange(1, k + 1) / (k + 1)
        for _ in range(steps):
            pts = lo[None] + frac[:, None] * (hi - lo)[None]  # (k, m)
            grow, sigma, _ = _verdict(_tile(Mi, k), (K0i[None] + pts[..., None, None] * K1i[None]).reshape(-1, 4, 4),
                                      None if Ci is None else _tile(Ci, k))
            # on the band (σ > 0 of a mode that is neutral but for round-off — an undamped
            # drum or shoe of a brake damped elsewhere — is no growth: bisecting on it returned
            # the scan node below the onset), then the damped refinement below
            up = grow.reshape(k, -1)
            # the first growing interior point bounds the onset from above, the one before from below
            has = up.any(axis=0)
            j = np.where(has, np.argmax(up, axis=0), k)
            new_hi = np.where(has, pts[np.minimum(j, k - 1), np.arange(idx.size)], hi)
            new_lo = np.where(j > 0, pts[np.maximum(j - 1, 0), np.arange(idx.size)], lo)
            lo, hi = new_lo, new_hi
        damped = np.zeros(idx.size, dtype=bool) if Ci is None else np.any(Ci != 0, axis=(1, 2))
        hi, om = _refine(Mi, K0i, K1i, np.zeros_like(Mi) if Ci is None else Ci, hi, damped)
        # a doublet split at once by friction (flutter_onset's start "doublet"): onset 0
        mu_c[idx] = np.where(hi <= 1e-11 * mu_max, 0.0, hi)
        freq[idx] = om / (2 * math.pi)
    return mu_c, freq


#: Points per growth_rates call the scan aims at (≈ 10 MB of matrices).
BATCH = 32768


def _tile(A, k):
    """A (m, 4, 4) repeated k times, node-major: (k·m, 4, 4)."""
    return np.broadcast_to(A[None], (k,) + A.shape).reshape(-1, 4, 4)


def _scalar_lams(arc_deg: float, m):
    from brakegen import shoe

    return shoe.characteristic_values(math.radians(arc_deg), m.order, family=m.family, method=m.method)


def evaluate(brake, keys, X, mu_max: float = 2.0, backend: str = "numpy") -> dict:
    """Every drum order's onset and the operating point of each design (rows of X).

    Returns arrays: "onset_mu" (n, orders) μ_c (NaN: none up to mu_max), "onset_hz" (n,
    orders), "onset_family" (n, orders) labels "S=<S>" (in the paper model an onset family is a
    drum order: its two merging modes are that order's), "growth_rate" (n,) the largest σ over
    the orders at the design's signed friction (1/s), "frequency_hz" (n,) of that mode (NaN
    unless it grows), "unstable" (n,) bool (beyond the band).

    The friction changes no matrix: designs that differ only in it (a study of the operating
    μ alone) share one assembly and one onset scan — rows are grouped by their other values
    and their search direction.
    """
    from brakegen.stability import component_damping

    X = np.asarray(X, dtype=float)
    m = brake.model
    n = len(X)
    mu = m.rotation_sign * (X[:, keys.index("friction")] if "friction" in keys else np.full(n, m.friction))
    direction = np.where(mu == 0, m.rotation_sign, np.sign(mu))
    other = [i for i, k in enumerate(keys) if k != "friction"]
    _, first, inverse = np.unique(np.column_stack([X[:, other], direction]), axis=0,
                                  return_index=True, return_inverse=True)
    order = np.sort(first)  # one representative per distinct design, in order of appearance
    pick = np.searchsorted(order, first[inverse.reshape(-1)])
    Xu = X[order]
    nu = len(order)
    orders = np.array(m.drum_orders, dtype=float)
    cols = design_columns(brake, keys, Xu)
    args = dict(cols["args"])
    for prefix, name in (("ss", "trailing"), ("sp", "leading")):
        arc = cols["arcs"][name]
        if np.all(arc == arc[0]):  # not scattered: one root for all
            l1, l3 = _scalar_lams(float(arc[0]), m)
            l1, l3 = np.full(nu, l1), np.full(nu, l3)
        else:
            l1, l3 = characteristic_values(arc, m.order, m.family, m.method)
        args[f"{prefix}_lam1"], args[f"{prefix}_lam3"] = l1, l3
    full = {"S": orders[:, None]}
    full.update({k: np.asarray(v)[None, :] for k, v in args.items()})
    M, K, A, B = kernels.matrices(m.field, m.family, full, backend=backend)  # (orders, nu, 4, 4)
    no = len(orders)
    L = cols["L"][None, :, None, None]
    K0, K1 = K - L * A, -L * B
    C = None
    if cols["zeta"] is not None:
        C = component_damping(M, K, np.broadcast_to(cols["zeta"][None], (no, nu, 4)))
    flat = (lambda a: None if a is None else a.reshape(-1, 4, 4))
    mu_c, f_c = onsets(flat(M), flat(K0), flat(K1), flat(C), np.tile(cols["direction"], no), mu_max)
    # the operating point of every design, on its distinct design's matrices
    Mo, K0o, K1o = M[:, pick], K0[:, pick], K1[:, pick]
    Co = None if C is None else C[:, pick]
    mu_o = np.broadcast_to(mu[None, :], (no, n))
    grow, sigma, om = _verdict(flat(Mo), flat(K0o + mu_o[..., None, None] * K1o), flat(Co))
    sigma, om, grow = (a.reshape(no, n) for a in (sigma, om, grow))
    top = np.argmax(sigma, axis=0)
    cols_n = np.arange(n)
    g_top, w_top = sigma[top, cols_n], om[top, cols_n]
    unstable = grow[top, cols_n]
    labels = np.array([f"S={int(S)}" for S in orders])
    return {
        "onset_mu": mu_c.reshape(no, nu).T[pick],
        "onset_hz": f_c.reshape(no, nu).T[pick],
        "onset_family": np.broadcast_to(labels, (n, no)).copy(),
        "growth_rate": g_top + 0.0,
        "frequency_hz": np.where(unstable, w_top / (2 * math.pi), np.nan),
        "unstable": unstable,
    }
