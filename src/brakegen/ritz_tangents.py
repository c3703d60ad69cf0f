"""Derivatives of the Ritz matrices along design directions, from the generated derivative kernels.

:func:`tangents` returns dM, dK, dK_sup, dA, dB — the derivatives of the matrices
:func:`brakegen.ritz_assembly.assemble_batch` assembles — at one design along K directions of its
design values (:data:`brakegen.ritz_assembly.KEYS`, SI and radians) and of the supports' spring
stiffnesses. It runs the assembler itself (its plan, its value table V, its gathers, its
scatter, its factored products and support springs: ``ritz_assembly._fill``) with every
quantity carried as its value and its K tangents:

- the value table's tangent dV (rows, K) (:func:`_tangent_table`): the design values' rows
  are the directions; the friction-fibre offsets (e = r_c − R when friction acts at the
  surface); the flexural coordinates' λ1, λ3 by implicit differentiation of the characteristic
  equation (:func:`brakegen.sensitivity.lambdas.dlam_dh`, no differences) and their shape
  coefficient c = (λ3² + 1)/((λ1² − 1)·T(λ1h)) (T = cos or sin) by the chain rule; the
  extensible drum's amplitudes X, Y (the max-normalised eigenvector of its 2 × 2 stiffness) by
  the eigenvector derivative with the normalised component held; the per-coordinate and
  per-order sin, cos, tanh values by the chain rule;
- every block kernel is replaced by its derivative kernel (``brakegen_block_derivatives``:
  the values and ∂o/∂a for every real argument a) at the same gathered arguments, and the
  tangent of an output is Σ_a ∂o/∂a · da, da gathered from dV by the same index;
- after the kernels the assembler only adds and multiplies (the drum × drum and shoe × drum
  products, k u_i u_j of the springs, the scatter): there a value v with tangent t travels as
  the complex number v + iεt (ε = 2⁻¹⁰⁰), through the assembler's own code —
  (a + iεa′)(b + iεb′) = ab − ε²a′b′ + iε(a′b + ab′) — and the imaginary part over ε is the
  product rule's result. No step is differenced; the neglected terms are ε² ≈ 1e-60 (times the
  tangents' relative size) of it, far below round-off.

The result is exact to round-off (tests/test_ritz_tangents.py: against Richardson differences of
the quadrature assembler :mod:`brakegen.ritz_quadrature`). Units: per unit of the direction's
design value (per m, per rad, per Pa, per N/m of a support spring, …).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

import brakegen_block_derivatives as bd
import brakegen_blocks
from brakegen import ritz_assembly as ra
from brakegen.errors import InputError
from brakegen.layout import SHOES, DofLayout
from brakegen.ritz_assembly import KEYS, Designs
from brakegen.ritz_quadrature import FRICTION_AT, _check_supports

#: Support spring keys of a direction: ``supports.<shoe>.<start|end>.<radial|tangential>`` (N/m).
SUPPORT_KEYS = tuple(f"supports.{s}.{e}.{d}" for s in SHOES for e in ("start", "end") for d in ("radial", "tangential"))

_MATRICES = ("M", "K", "K_sup", "A", "B")

#: The dual unit's scale: a power of two (scaling by it is exact), small enough that ε² terms
#: vanish beside round-off, large enough that ε·tangent and its products stay far from underflow.
_EPS = 2.0 ** -100


class _DualKernels:
    """A kernel back end for ``ritz_assembly._evaluate`` (the interface of
    :class:`brakegen.block_library._Library`): every output of a kind at the gathered points as
    value + iε·tangent, an array (outputs, points, K) complex, from the value table V and
    ``dV`` = ε times its tangent. The tangent of an output is Σ_a ∂o/∂a · da over the arguments
    a that move, from one derivative-kernel call — or, when none moves, one value-kernel call."""

    def __init__(self, dV: np.ndarray):
        self.dV = dV

    def evaluate(self, kind: str, VT: np.ndarray, index_t: np.ndarray) -> np.ndarray:
        index = index_t.T  # (arguments, points): the rows of V and dV of every argument
        args, dargs = VT.T[index], self.dV[index]  # (arguments, points, 1), (arguments, points, K)
        outputs = brakegen_blocks.SIGNATURES[kind]["outputs"]
        out = np.zeros((len(outputs), index.shape[1], dargs.shape[2]), complex)
        value, tangent = out.real, out.imag  # views
        moving = dargs.any(axis=(1, 2))
        if not moving.any():
            for k, v in enumerate(brakegen_blocks.KERNELS[kind](*args)):
                value[k] = v
            return out
        name = "derivatives_" + kind
        sig = bd.SIGNATURES[name]
        values = dict(zip(sig["outputs"], bd.KERNELS[name](*args)))
        zero = set(sig["zero"])
        for k, o in enumerate(outputs):
            value[k] = values[o]
            if o in zero:
                continue
            for a, da, m in zip(sig["arguments"], dargs, moving):
                key = f"d{o}__{a}"
                if m and key in values and key not in zero:
                    tangent[k] += values[key] * da
        return out


def _drum_amplitude_tangents(modes, designs: Designs, X, Y, dv) -> tuple:
    """(dX, dY), (drum coordinates, K), of the drum coordinates of ``modes`` (the plan's
    ``ritz_assembly._DrumModes``; X, Y: their values, (coordinates, 1)).

    Breathing and inextensible ring coordinates have fixed amplitudes. An extensible ring order's
    (X, Y) is an eigenvector v of its 2 × 2 stiffness k (:func:`brakegen.ritz_assembly.
    drum_amplitudes`) scaled so that its larger component is ±1. k/m = [[1 + ρS², (1 + ρ)σS],
    [(1 + ρ)σS, S² + ρ]] (m = E A/R, ρ = I S²/(A R²)) has the same eigenvectors, so v moves with
    ρ alone (not with E: exactly 0): with that component held, (k/m − λ) dv = −(dk/m − dλ) v,
    dλ = vᵀ (dk/m) v / vᵀ v, dk/m = dρ [[S², σS], [σS, 1]], solved for the other component."""
    Kd = next(iter(dv.values())).size
    dX, dY = np.zeros((X.shape[0], Kd)), np.zeros((X.shape[0], Kd))
    ring = modes.ring
    if not ring.size:
        return dX, dY
    A, I, R = (float(designs[f"drum.{n}"][0]) for n in ("area", "inertia", "radius"))
    dlog = dv["drum.inertia"] / I - dv["drum.area"] / A - 2.0 * dv["drum.radius"] / R  # dρ/ρ, (K,)
    if not np.any(dlog):
        return dX, dY
    S, sigma = modes.S[:, 0], modes.sigma[:, 0]
    rho = I * S * S / (A * R * R)
    k = np.empty((ring.size, 2, 2))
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
    rows = np.arange(ring.size)
    free = 1 - np.argmax(np.abs(v), axis=1)  # the component that is not held at ±1
    coef = k[rows, :, free] - lam[:, None] * (np.arange(2)[None, :] == free[:, None])  # (ring, 2)
    best = np.argmax(np.abs(coef), axis=1)  # the better-conditioned row of (k/m − λ)[:, free]
    d = (rhs[rows, best] / coef[rows, best])[:, None] * dlog[None, :]
    dX[ring[free == 0]] = d[free == 0]
    dY[ring[free == 1]] = d[free == 1]
    return dX, dY


def _tangent_table(designs: Designs, plan, V: np.ndarray, friction_at: str, dv) -> np.ndarray:
    """dV (rows, K): the tangent of every row of the value table V (``ritz_assembly._values``,
    rows × 1) along the K directions ``dv`` (key → (K,)); the constant rows (orders,
    frequencies) 0."""
    from brakegen.sensitivity.lambdas import dlam_dh

    rows, at = plan.rows, plan.value_rows
    K = next(iter(dv.values())).size
    dV = np.zeros((rows.size, K))
    dst, src = plan.direct
    dV[dst] = np.stack([dv[k] for k in KEYS])[src]
    surface = 1.0 if friction_at == "surface" else 0.0
    dr_c = dv["lining.contact_radius"]
    dV[at["offset"]] = surface * (dr_c[None, :] - dV[at["radius"]])
    dV[at["drum_offset"]] = surface * (dr_c[None, :] - dV[at["drum_radius"]])
    if plan.drum.size:
        dV[at["X"]], dV[at["Y"]] = _drum_amplitude_tangents(plan.drum_modes, designs, V[at["X"]], V[at["Y"]], dv)
        S = plan.factored.orders.astype(float)[None, :, None]
        for name, lo in at["order_blocks"]:  # sin, cos of S·h and of S·mid per arc and order
            arg = V[at["half_arc"] if name.endswith("_h") else at["mid"]][:, None, :]
            darg = dV[at["half_arc"] if name.endswith("_h") else at["mid"]][:, None, :]
            slope = np.cos(S * arg) if name.startswith("sin") else -np.sin(S * arg)
            dV[lo:lo + 2 * S.size] = (slope * S * darg).reshape(-1, K)
    trig = {"symmetric": (np.cos, lambda x: -np.sin(x)), "antisymmetric": (np.sin, np.cos)}
    for name, family, idx, modes in plan.flexural:
        h = float(designs[f"{name}.half_arc"][0])
        dh = dv[f"{name}.half_arc"]
        T, dT = trig[family]
        for i, mode in zip(idx, modes):
            l1, l3, c = (float(V[rows.coord(slot, i), 0]) for slot in ("lam1", "lam3", "c"))
            d1, d3 = dlam_dh(l1, l3, h, family, designs.method, order=mode)
            dl1, dl3 = d1 * dh, d3 * dh
            # c = (λ3² + 1)/((λ1² − 1) T(λ1 h)): logarithmic derivative
            dlog = (2.0 * l3 * dl3 / (l3 * l3 + 1.0) - 2.0 * l1 * dl1 / (l1 * l1 - 1.0)
                    - dT(l1 * h) / T(l1 * h) * (dl1 * h + l1 * dh))
            dV[rows.coord("lam1", i)], dV[rows.coord("lam3", i)], dV[rows.coord("c", i)] = dl1, dl3, c * dlog
    if plan.shoe_coords.size:  # the moments' sin(λ1 h), cos(λ1 h), tanh(λ3 h) of each coordinate on its arc
        h, dh = V[at["shoe_half_arc"]], dV[at["shoe_half_arc"]]
        for name, lam, slope in (("sin_lam1h", "lam1", np.cos), ("cos_lam1h", "lam1", lambda x: -np.sin(x)),
                                 ("tanh_lam3h", "lam3", lambda x: 1.0 - np.tanh(x) ** 2)):
            value = V[at[f"shoe_{lam}"]]
            dV[at[f"shoe_{name}"]] = slope(value * h) * (dV[at[f"shoe_{lam}"]] * h + value * dh)
    return dV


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
    plan = ra._plan(layout)
    V = ra._values(designs, plan, friction_at)
    dV = _tangent_table(designs, plan, V, friction_at, dv) * _EPS
    # the springs as value + iε·tangent (K,), every end of every shoe once any spring is set or moves
    moves = {s: {e: {d: dv[f"supports.{s}.{e}.{d}"] for d in ("radial", "tangential")} for e in ("start", "end")}
             for s in SHOES}
    if any(springs[s] for s in SHOES) or any(np.any(x) for s in moves.values() for e in s.values() for x in e.values()):
        springs = {s: {e: {d: springs[s].get(e, {}).get(d, 0.0) + 1j * _EPS * moves[s][e][d]
                           for d in ("radial", "tangential")} for e in ("start", "end")} for s in SHOES}
    mats = {m: np.zeros((n * n, K), complex) for m in _MATRICES}
    ra._fill(mats, V, layout, plan, springs, _DualKernels(dV))
    out = {m: np.empty((K, n * n)) for m in _MATRICES}
    for m, v in mats.items():
        np.multiply(v.imag.T, 1.0 / _EPS, out=out[m])  # (exact: ε a power of two)
    return {m: v.reshape(K, n, n) for m, v in out.items()}


__all__ = ["SUPPORT_KEYS", "tangents"]
