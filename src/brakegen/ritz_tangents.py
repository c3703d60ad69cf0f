"""Derivatives of the Ritz matrices along design directions, from the generated derivative kernels.

:func:`tangents` returns dM, dK, dK_sup, dA, dB — the derivatives of the matrices
:func:`brakegen.ritz_assembly.assemble_batch` assembles — at one design along K directions of its
design values (:data:`brakegen.ritz_assembly.KEYS`, SI and radians) and of the supports' spring
stiffnesses. It follows the assembler step by step (the same plan, the same kernels' arguments,
the same scatter), with every quantity carried as a value and its K tangents:

- every block kernel is replaced by its derivative kernel (``brakegen_block_derivatives``:
  the values and ∂o/∂a for every real argument a), and the tangent of an output is
  Σ_a ∂o/∂a · da, da the tangent of the argument gathered like the argument itself;
- the arguments' tangents: the arc's (half arc, middle, shoe radius, material values), the
  friction-fibre offsets (e = r_c − R when friction acts at the surface), the drum's; the
  flexural coordinates' λ1, λ3 by implicit differentiation of the characteristic equation
  (:func:`brakegen.sensitivity.lambdas.dlam_dh`, no differences) and their shape coefficient
  c = (λ3² + 1)/((λ1² − 1)·T(λ1h)) (T = cos or sin) by the chain rule; the extensible drum's
  amplitudes X, Y (the max-normalised eigenvector of its 2 × 2 stiffness) by the eigenvector
  derivative with the normalised component held; the moment kinds' shared sin, cos, tanh
  values by the chain rule;
- the products of the factored drum terms (coefficient × integral of atoms) and of the supports
  (k u_i u_j) by the product rule.

The result is exact to round-off (tests/test_ritz_tangents.py: against Richardson differences of
the quadrature assembler :mod:`brakegen.ritz_quadrature`). Units: per unit of the direction's
design value (per m, per rad, per Pa, per N/m of a support spring, …).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

import brakegen_block_derivatives as bd
import brakegen_blocks
from brakegen.errors import InputError
from brakegen.layout import SHOES, DofLayout
from brakegen.ritz_assembly import KEYS, Designs, _arguments, _factor_arguments, _plan, _tables
from brakegen.ritz_quadrature import FRICTION_AT, _check_supports

#: Support spring keys of a direction: ``supports.<shoe>.<start|end>.<radial|tangential>`` (N/m).
SUPPORT_KEYS = tuple(f"supports.{s}.{e}.{d}" for s in SHOES for e in ("start", "end") for d in ("radial", "tangential"))

_MATRICES = ("M", "K", "K_sup", "A", "B")


def _dual(kind: str, args, dargs, K: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{output: (value, tangent)} of block kind ``kind`` at ``args`` along ``dargs`` (the
    arguments' tangents, the design axis last and of length K): one derivative-kernel call — or,
    when no argument moves, one value-kernel call and zero tangents."""
    moving = [bool(np.any(da)) for da in dargs]
    if not any(moving):
        sig = brakegen_blocks.SIGNATURES[kind]
        values = brakegen_blocks.KERNELS[kind](*args)
        return {o: (v, np.zeros(v.shape[:-1] + (K,))) for o, v in zip(sig["outputs"], values)}
    name = "derivatives_" + kind
    sig = bd.SIGNATURES[name]
    values = dict(zip(sig["outputs"], bd.KERNELS[name](*args)))
    zero = set(sig["zero"])
    out = {}
    for o in brakegen_blocks.SIGNATURES[kind]["outputs"]:
        v = values[o]
        t = 0.0
        if o not in zero:
            for a, da, m in zip(sig["arguments"], dargs, moving):
                key = f"d{o}__{a}"
                if m and key in values and key not in zero:
                    t = t + values[key] * da
        out[o] = (v, np.broadcast_to(t, v.shape[:-1] + (K,)))
    return out


def _drum_amplitude_tangents(designs: Designs, layout: DofLayout, idx: np.ndarray, X, Y, dv) -> tuple:
    """(dX, dY) (len(idx), K) of the drum coordinates ``idx`` (X, Y: their values, (len, 1)).

    Breathing and inextensible ring coordinates have fixed amplitudes. An extensible ring order's
    (X, Y) is an eigenvector v of its 2 × 2 stiffness k (:func:`brakegen.ritz_assembly.
    drum_amplitudes`) scaled so that its larger component is ±1. k/m = [[1 + ρS², (1 + ρ)σS],
    [(1 + ρ)σS, S² + ρ]] (m = E A/R, ρ = I S²/(A R²)) has the same eigenvectors, so v moves with
    ρ alone (not with E: exactly 0): with that component held, (k/m − λ) dv = −(dk/m − dλ) v,
    dλ = vᵀ (dk/m) v / vᵀ v, dk/m = dρ [[S², σS], [σS, 1]], solved for the other component."""
    Kd = next(iter(dv.values())).size
    dX, dY = np.zeros((idx.size, Kd)), np.zeros((idx.size, Kd))
    ring = [r for r, i in enumerate(idx) if layout[int(i)].kind != "breathing"]
    if layout.drum != "extensible" or not ring:
        return dX, dY
    A, I, R = (float(designs[f"drum.{n}"][0]) for n in ("area", "inertia", "radius"))
    dlog = dv["drum.inertia"] / I - dv["drum.area"] / A - 2.0 * dv["drum.radius"] / R  # dρ/ρ, (K,)
    if not np.any(dlog):
        return dX, dY
    dofs = [layout[int(idx[r])] for r in ring]
    S = np.array([d.order for d in dofs], dtype=float)
    sigma = np.array([1.0 if d.phase == "cos" else -1.0 for d in dofs])
    rho = I * S * S / (A * R * R)
    k = np.empty((len(ring), 2, 2))
    k[:, 0, 0], k[:, 0, 1], k[:, 1, 1] = 1.0 + rho * S * S, (1.0 + rho) * sigma * S, S * S + rho
    k[:, 1, 0] = k[:, 0, 1]
    dk = np.empty_like(k)  # per unit dρ
    dk[:, 0, 0], dk[:, 0, 1], dk[:, 1, 1] = S * S, sigma * S, 1.0
    dk[:, 1, 0] = dk[:, 0, 1]
    dk *= rho[:, None, None]  # per unit dρ/ρ
    v = np.stack([X[ring, 0], Y[ring, 0]], axis=1)  # (ring, 2)
    vv = np.einsum("ri,ri->r", v, v)
    lam = np.einsum("ri,rij,rj->r", v, k, v) / vv
    dlam = np.einsum("ri,rij,rj->r", v, dk, v) / vv
    rhs = -(np.einsum("rij,rj->ri", dk, v) - dlam[:, None] * v)  # (ring, 2), per unit dρ/ρ
    rows = np.arange(len(ring))
    free = 1 - np.argmax(np.abs(v), axis=1)  # the component that is not held at ±1
    coef = k[rows, :, free] - lam[:, None] * (np.arange(2)[None, :] == free[:, None])  # (ring, 2)
    best = np.argmax(np.abs(coef), axis=1)  # the better-conditioned row of (k/m − λ)[:, free]
    d = (rhs[rows, best] / coef[rows, best])[:, None] * dlog[None, :]
    ring = np.array(ring)
    dX[ring[free == 0]] = d[free == 0]
    dY[ring[free == 1]] = d[free == 1]
    return dX, dY


def _tangent_tables(designs: Designs, layout: DofLayout, friction_at: str, coord, arc, dv):
    """The tangents of :func:`brakegen.ritz_assembly._tables`' values: the same names and
    layouts with the design axis of length K (the directions)."""
    from brakegen.sensitivity.lambdas import dlam_dh

    n = layout.size
    K = next(iter(dv.values())).size
    plan = _plan(layout)
    dcoord = {name: np.zeros((n, K)) for name in coord}
    if plan.drum.size:
        dcoord["X"][plan.drum], dcoord["Y"][plan.drum] = _drum_amplitude_tangents(
            designs, layout, plan.drum, coord["X"][plan.drum], coord["Y"][plan.drum], dv)
    trig = {"symmetric": (np.cos, lambda x: -np.sin(x)), "antisymmetric": (np.sin, np.cos)}
    for name, family, idx, modes in plan.flexural:
        h = float(designs[f"{name}.half_arc"][0])
        dh = dv[f"{name}.half_arc"]
        T, dT = trig[family]
        for i, mode in zip(idx, modes):
            l1, l3 = float(coord["lam1"][i, 0]), float(coord["lam3"][i, 0])
            d1, d3 = dlam_dh(l1, l3, h, family, designs.method, order=mode)
            dl1, dl3 = d1 * dh, d3 * dh
            # c = (λ3² + 1)/((λ1² − 1) T(λ1 h)): logarithmic derivative
            c = float(coord["c"][i, 0])
            dlog = (2.0 * l3 * dl3 / (l3 * l3 + 1.0) - 2.0 * l1 * dl1 / (l1 * l1 - 1.0)
                    - dT(l1 * h) / T(l1 * h) * (dl1 * h + l1 * dh))
            dcoord["lam1"][i], dcoord["lam3"][i], dcoord["c"][i] = dl1, dl3, c * dlog
    surface = 1.0 if friction_at == "surface" else 0.0
    darc = {name: np.stack([dv[f"{s}.{name}"] for s in SHOES])
            for name in ("half_arc", "mid", "radius", "rho", "area", "E", "inertia")}
    dr_c = dv["lining.contact_radius"]
    darc["offset"] = surface * (dr_c[None, :] - darc["radius"])
    darc["drum_radius"] = np.repeat(dv["drum.radius"][None, :], len(SHOES), axis=0)
    darc["drum_offset"] = surface * (dr_c[None, :] - darc["drum_radius"])
    ddrum = {name: dv[f"drum.{name[5:]}"][None, :]
             for name in ("drum_rho", "drum_area", "drum_E", "drum_inertia", "drum_radius")}
    return dcoord, darc, ddrum


#: d(shared value)/d(λ h) of the moment kinds' per-coordinate values (ritz_assembly._PER_COORDINATE).
_PER_COORDINATE = {"sin_lam1h_i": (np.cos, "lam1"), "cos_lam1h_i": (lambda x: -np.sin(x), "lam1"),
                   "tanh_lam3h_i": (lambda x: 1.0 - np.tanh(x) ** 2, "lam3")}


def _factor_tangents(kind, rows, coord, arc, dcoord, darc, arcs=None, orders=None, dper_order=None):
    """The tangents of :func:`brakegen.ritz_assembly._factor_arguments`, in the same shapes."""
    out = []
    moment = arcs is not None
    for name in brakegen_blocks.SIGNATURES[kind]["arguments"]:
        stem, _, slot = name.rpartition("_")
        if name in _PER_COORDINATE:
            fn, value = _PER_COORDINATE[name]
            lam, h = coord[value][rows], arc["half_arc"][arcs]
            d = fn(lam * h) * (dcoord[value][rows] * h + lam * darc["half_arc"][arcs])
            out.append(d[:, None, :])
        elif dper_order is not None and name in dper_order:
            out.append(dper_order[name][arcs])
        elif slot == "i" and stem in dcoord:
            v = dcoord[stem][rows]
            out.append(v[:, None, :] if moment else v)
        elif name == "order":
            out.append(np.zeros((1, 1, 1)))
        elif moment:
            out.append(darc[name][arcs][:, None, :])
        else:
            out.append(darc[name][:1])
    return out


def _factored(plan, coord, arc, drum, dcoord, darc, K: int, flat: dict) -> None:
    """The tangents of :func:`brakegen.ritz_assembly._factored`'s entries, into ``flat``
    ((n·n, K) per matrix), by the product rule."""
    n_drum, n_atoms = plan.coords.size, 2 * plan.orders.size
    gap, slip = np.empty((n_drum, 1)), np.zeros((n_drum, 1))
    dgap, dslip = np.empty((n_drum, K)), np.zeros((n_drum, K))
    for kind, pos, g, w in plan.weights:
        rows = plan.coords[pos]
        vals = _dual(kind, _factor_arguments(kind, rows, coord, arc, drum),
                     _factor_tangents(kind, rows, coord, arc, dcoord, darc), K)
        gap[pos], dgap[pos] = vals[g]
        if w is not None:
            slip[pos], dslip[pos] = vals[w]
    F = plan.frequencies.size
    vals = _dual("arc_trig_integral", [arc["half_arc"][:, None, :], arc["mid"][:, None, :], plan.frequencies[None, :, None]],
                 [darc["half_arc"][:, None, :], darc["mid"][:, None, :], np.zeros((1, 1, 1))], K)
    (ic, dic), (is_, dis) = vals["int_cos"], vals["int_sin"]

    def table_of(c, s):
        half = 0.5 * np.concatenate([c.sum(axis=0), s.sum(axis=0)])
        return np.concatenate([half[:F], -half[:F], half[F:], -half[F:], np.zeros((1, half.shape[1]))])

    table, dtable = table_of(ic, is_), table_of(dic, dis)
    i, j = plan.dd_upper
    first, second = plan.dd_gap_gap
    T, dT = table[first] + table[second], dtable[first] + dtable[second]
    da = -(dgap[i] * gap[j] + gap[i] * dgap[j]) * T - (gap[i] * gap[j]) * dT
    flat["A"][plan.dd_upper_target[0]] = da
    flat["A"][plan.dd_upper_target[1][plan.dd_mirror]] = da[plan.dd_mirror]
    first, second = plan.dd_slip_gap
    T, dT = table[first] + table[second], dtable[first] + dtable[second]
    sg = (slip[:, None, :] * gap[None, :, :]).reshape(-1, 1)
    dsg = (dslip[:, None, :] * gap[None, :, :] + slip[:, None, :] * dgap[None, :, :]).reshape(-1, K)
    flat["B"][plan.dd_target] = dsg * T + sg * dT
    if not plan.shoe_coords.size:
        return
    m_gap, dm_gap = np.zeros((plan.shoe_coords.size, n_atoms, 1)), np.zeros((plan.shoe_coords.size, n_atoms, K))
    m_slip, dm_slip = np.zeros_like(m_gap), np.zeros_like(dm_gap)
    S = plan.orders.astype(float)[None, :, None]
    Sh, SP = S * arc["half_arc"][:, None, :], S * arc["mid"][:, None, :]
    dSh, dSP = S * darc["half_arc"][:, None, :], S * darc["mid"][:, None, :]
    per_order = {"sin_order_h": np.sin(Sh), "cos_order_h": np.cos(Sh),
                 "sin_order_mid": np.sin(SP), "cos_order_mid": np.cos(SP)}
    dper_order = {"sin_order_h": np.cos(Sh) * dSh, "cos_order_h": -np.sin(Sh) * dSh,
                  "sin_order_mid": np.cos(SP) * dSP, "cos_order_mid": -np.sin(SP) * dSP}
    for kind, rows, pos, live in plan.moments:
        arcs = plan.shoe_arc[pos]
        vals = _dual(kind, _factor_arguments(kind, rows, coord, arc, drum, arcs, plan.orders, per_order),
                     _factor_tangents(kind, rows, coord, arc, dcoord, darc, arcs, plan.orders, dper_order), K)
        for name in live:
            field, _, atom = name.partition("_")
            k = ("sin", "cos").index(atom)
            v, dv_ = vals[name]
            if field == "gap":
                m_gap[pos, k::2], dm_gap[pos, k::2] = v, dv_
            else:
                m_slip[pos, k::2], dm_slip[pos, k::2] = v, dv_
    m_gap, m_slip = m_gap.reshape(-1, 1), m_slip.reshape(-1, 1)
    dm_gap, dm_slip = dm_gap.reshape(-1, K), dm_slip.reshape(-1, K)
    g_d, dg_d = gap[plan.sd_drum], dgap[plan.sd_drum]
    da = -(dg_d * m_gap[plan.sd_gap] + g_d * dm_gap[plan.sd_gap])
    flat["A"][plan.sd_target] = da
    flat["A"][plan.ds_target] = da
    flat["B"][plan.sd_target] = dg_d * m_slip[plan.sd_gap] + g_d * dm_slip[plan.sd_gap]
    w_d, dw_d = slip[plan.sd_drum], dslip[plan.sd_drum]
    flat["B"][plan.ds_target] = dw_d * m_gap[plan.ds_slip] + w_d * dm_gap[plan.ds_slip]


def _directions(directions: Mapping[str, object]) -> tuple[dict[str, np.ndarray], int]:
    """Every design key and support key → its (K,) tangent (missing ones 0)."""
    allowed = set(KEYS) | set(SUPPORT_KEYS)
    unknown = sorted(set(directions) - allowed)
    if unknown:
        raise InputError(f"tangents: unknown direction keys {unknown}; allowed: {', '.join(KEYS + SUPPORT_KEYS)}")
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in directions.items()}
    sizes = {a.shape for a in arrays.values()}
    if len(sizes) > 1 or any(len(s) != 1 for s in sizes):
        raise InputError(f"tangents: every direction must be a 1-d array of one length K; got shapes {sorted(sizes)}")
    K = next(iter(sizes))[0] if sizes else 1
    return {k: arrays.get(k, np.zeros(K)) for k in KEYS + SUPPORT_KEYS}, K


def tangents(designs: Designs, layout: DofLayout, directions: Mapping[str, object], *,
             friction_at: str = "surface", supports=None) -> dict[str, np.ndarray]:
    """{"M", "K", "K_sup", "A", "B": (K, n, n)}: the derivatives of the matrices of
    :func:`brakegen.ritz_assembly.assemble_batch` at one design (``designs``, N = 1) along K
    directions — ``directions[key]`` an array (K,) of d(value)/d(direction) for keys of
    :data:`~brakegen.ritz_assembly.KEYS` (radians for angles) and of :data:`SUPPORT_KEYS`
    (N/m); missing keys do not move. ``friction_at`` and ``supports`` as for the assembler."""
    if friction_at not in FRICTION_AT:
        raise InputError(f"friction_at {friction_at!r} is not allowed; allowed: {', '.join(FRICTION_AT)}")
    if not isinstance(layout, DofLayout):
        raise InputError(f"layout {layout!r} is not a DofLayout")
    if designs.n != 1:
        raise InputError(f"tangents: one design at a time (got N = {designs.n})")
    springs = _check_supports(supports)
    dv, K = _directions(directions)
    n = layout.size
    plan = _plan(layout)
    coord, arc, drum = _tables(designs, layout, friction_at)
    dcoord, darc, ddrum = _tangent_tables(designs, layout, friction_at, coord, arc, dv)
    flat = {m: np.zeros((n * n, K)) for m in _MATRICES}
    pieces: dict[str, list[np.ndarray]] = {m: [] for m in plan.scatter}
    for call, mirror in zip(plan.arcs, plan.mirrors):
        vals = _dual(call.kind, _arguments(call, coord, arc, drum), _arguments(call, dcoord, darc, ddrum), K)
        for name in call.outputs:
            t = vals[name][1]
            pieces[name].append(t)
            if name in mirror:
                pieces[name].append(t[mirror[name]])
    for name, p in pieces.items():
        if p:
            flat[name][plan.scatter[name]] = np.concatenate(p)
    if plan.factored is not None:
        _factored(plan.factored, coord, arc, drum, dcoord, darc, K, flat)
    extensible = layout.drum == "extensible"
    m_parts, k_parts = [], []
    for call in plan.circles:
        vals = _dual(call.kind, _arguments(call, coord, arc, drum), _arguments(call, dcoord, darc, ddrum), K)
        m_parts.append(vals["M"][1])
        k_parts.append(vals["K_bending"][1] + (vals["K_membrane"][1] if extensible else 0.0))
    if m_parts:
        flat["M"][plan.circle_scatter] = np.concatenate(m_parts)
        flat["K"][plan.circle_scatter] = np.concatenate(k_parts)
    out = {m: np.ascontiguousarray(v.T).reshape(K, n, n) for m, v in flat.items()}
    moves = {s: {e: {d: dv[f"supports.{s}.{e}.{d}"] for d in ("radial", "tangential")} for e in ("start", "end")}
             for s in SHOES}
    if any(springs[s] for s in SHOES) or any(np.any(x) for s in moves.values() for e in s.values() for x in e.values()):
        ends = {}
        for call in plan.ends:
            vals = _dual(call.kind, _arguments(call, coord, arc, drum), _arguments(call, dcoord, darc, ddrum), K)
            for name, (v, t) in vals.items():
                ends.setdefault(name, [np.zeros((n, 1)), np.zeros((n, K))])
                ends[name][0][call.rows], ends[name][1][call.rows] = v, t
        for name in SHOES:
            idx = plan.shoe[name]
            blk = (slice(None),) + np.ix_(idx, idx)
            for end in ("start", "end"):
                k = springs[name].get(end, {"radial": 0.0, "tangential": 0.0})
                for comp, which in (("radial", "u"), ("tangential", "v")):
                    (u, du) = ends[f"{which}_{end}"]
                    u, du = u[idx, 0], du[idx].T  # (m,), (K, m)
                    uu = u[:, None] * u[None, :]
                    duu = du[:, :, None] * u[None, None, :] + u[None, :, None] * du[:, None, :]
                    out["K_sup"][blk] += k[comp] * duu + moves[name][end][comp][:, None, None] * uu[None]
    return out


__all__ = ["SUPPORT_KEYS", "tangents"]
