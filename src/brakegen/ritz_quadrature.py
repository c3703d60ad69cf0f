"""Reference assembler: a :class:`~brakegen.system.System` by Gauss–Legendre quadrature of SPEC §10.

This is the reference of record for the Ritz model: every matrix entry is the fixed-order
Gauss–Legendre quadrature of its *definition* — no closed form, no symbolic step. The block
kernels (generated code) are to be tested against it.

Definitions (φ drum angle, ψ = φ − P on a shoe's arc [−h, h], ' = d/dφ = d/dψ; the shapes of
each coordinate are those of :mod:`brakegen.layout`; per unit coordinate i the fields are
u_i, v_i):

- drum, over the full circle:  M_ij = ρ_d A_d R_d ∫₀^{2π} (u_i u_j + v_i v_j) dφ,
  K_ij = (E_d A_d/R_d) ∫ (u_i + v_i')(u_j + v_j') dφ + (E_d I_d/R_d³) ∫ (v_i' − u_i'')(v_j' − u_j'') dφ
  (the first, membrane, term is absent for the inextensible drum, whose shapes have u = −v');
- shoe, over its arc:  M_ij = ρAR ∫ (u_i u_j + v_i v_j) dψ (full kinetic energy),
  K_ij = (EI/R³) ∫ (u_i'' + u_i)(u_j'' + u_j) dψ;
- supports: K_sup_ij = Σ_ends k_r u_i(end) u_j(end) + k_t v_i(end) v_j(end);
- lining (without L): A_ij = −Σ_arcs ∫ g_i g_j dψ, gap g = u_shoe − u_drum;
- friction (without L, μ): B_ij = Σ_arcs ∫ w_i g_j dψ, slip w = v_drum^c − v_shoe^c, where the
  tangential displacement at the contact is v^c = v + (e/R)(v − u') with e_shoe = r_c − R_shoe,
  e_drum = r_c − R_drum (``friction_at="surface"``), or v^c = v (``"neutral"``, the paper's).

so that M q̈ + (K + K_sup − L A − μ L B) q = 0 (SPEC §5 signs; L the lining stiffness per
radian, μ the signed friction). The drum's doublet shapes and the shoes' rigid and flexural
shapes are built here from the layout's names; the shoes' Φ come from
:func:`brakegen.shoe.mode_shape` with the brake's characteristic-value method.

Accuracy: the integrands are smooth products of two fields (trigonometric and hyperbolic), so
an n-point rule is exact to round-off once n exceeds about half the phase the product turns
through over the interval, a·2k_max/2 = a·k_max (a the half-length, k_max the largest wavenumber
of any field there: drum order S, shoe λ1 or λ3, 1 for rigid motion), plus a margin. The
default picks n = a·k_max + 32 per interval (:func:`auto_nodes`); measured on the reference
brake, the matrices then agree with a 300-node rule to ≤ 1e-13 of each matrix's largest entry
(the round-off of the sums) up to drum order 40 and 20 shoe modes per family, while a fixed 64 (96) nodes already fails at
order 20 (30) over the circle.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Mapping

import numpy as np

from brakegen import shoe as shoe_beam
from brakegen.errors import InputError
from brakegen.layout import SHOES, Dof, DofLayout
from brakegen.params import Brake
from brakegen.system import System

FRICTION_AT = ("surface", "neutral")
#: Nodes beyond a·k_max of the automatic rule (see :func:`auto_nodes`).
NODE_MARGIN = 32


@lru_cache(maxsize=8)
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def auto_nodes(half_length: float, wavenumber: float) -> int:
    """Gauss–Legendre nodes for products of fields of wavenumber ≤ ``wavenumber`` (rad⁻¹) over
    an interval of half-length ``half_length`` (rad): ⌈a·k⌉ + NODE_MARGIN (module docstring)."""
    return int(math.ceil(half_length * max(wavenumber, 1.0))) + NODE_MARGIN


def gauss_rule(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the n-point Gauss–Legendre rule on [a, b]."""
    x, w = _legendre(n)
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    return mid + half * x, half * w


# --------------------------------------------------------------------------- drum shapes


def drum_amplitudes(brake: Brake, dof: Dof, drum: str) -> tuple[float, float]:
    """(X, Y) of a drum coordinate: u = X·f_u(Sφ), v = Y·f_v(Sφ) (phase "sin": f_u = sin,
    f_v = cos; "cos": f_u = cos, f_v = sin).

    Inextensible: SPEC §3's doublet, (1, 1/S) for "sin", (−1, 1/S) for "cos". Extensible: the
    bare ring's modes of order S in that phase — with u + v' = (X + σSY) f_u and
    v' − u'' = S(SX + σY) f_u (σ = +1 for "cos", −1 for "sin"), the strain energy per π is
    (E A/R)(X + σSY)² + (E I/R³)S²(SX + σY)² and the kinetic energy ∝ X² + Y², so the modes are
    the eigenvectors of that 2×2 form: the lower "flexural" (sign of X as the inextensible
    shape), the upper "extensional" (X > 0); each scaled to max(|X|, |Y|) = 1. Breathing: (1, 0).
    """
    S = dof.order
    if dof.kind == "breathing":
        return 1.0, 0.0
    if drum == "inextensible":
        return (1.0 if dof.phase == "sin" else -1.0), 1.0 / S
    ring = brake.drum
    sigma = 1.0 if dof.phase == "cos" else -1.0
    membrane = ring.E * ring.area / ring.radius
    bending = ring.E * ring.inertia / ring.radius**3
    k = membrane * np.array([[1.0, sigma * S], [sigma * S, S * S]]) + bending * S * S * np.array(
        [[S * S, sigma * S], [sigma * S, 1.0]]
    )
    _, vecs = np.linalg.eigh(k)
    vec = vecs[:, 0] if dof.kind == "flexural" else vecs[:, 1]
    vec = vec / np.abs(vec).max()
    want = (1.0 if dof.phase == "sin" else -1.0) if dof.kind == "flexural" else 1.0
    if vec[0] * want < 0:
        vec = -vec
    return float(vec[0]), float(vec[1])


def drum_fields(dof: Dof, X: float, Y: float, phi: np.ndarray) -> dict[str, np.ndarray]:
    """u, u', u'', v, v' of a drum coordinate at drum angles φ."""
    S = dof.order
    c, s = np.cos(S * phi), np.sin(S * phi)
    if dof.phase == "sin":
        return {"u": X * s, "u1": X * S * c, "u2": -X * S * S * s, "v": Y * c, "v1": -Y * S * s}
    return {"u": X * c, "u1": -X * S * s, "u2": -X * S * S * c, "v": Y * s, "v1": Y * S * c}


# --------------------------------------------------------------------------- shoe shapes


def shoe_fields(brake: Brake, name: str, dof: Dof, field: str, psi: np.ndarray,
                 mean_rule: tuple[np.ndarray, np.ndarray]) -> dict[str, np.ndarray]:
    """u, u', u'', v of a shoe coordinate at ψ on its own arc (layout docstring)."""
    part = getattr(brake, name)
    if dof.kind == "rigid":
        c, s = np.cos(psi), np.sin(psi)
        if dof.motion == "x":
            return {"u": c, "u1": -s, "u2": -c, "v": -s}
        if dof.motion == "y":
            return {"u": s, "u1": c, "u2": -s, "v": c}
        zero = np.zeros_like(psi)
        return {"u": zero, "u1": zero, "u2": zero, "v": np.full_like(psi, part.radius)}
    lam1, lam3 = shoe_beam.characteristic_values(part.arc_rad, dof.mode, family=dof.family,
                                                 method=brake.model.method)
    h = part.half_arc

    def phi(x, k):
        return shoe_beam.mode_shape(x, lam1, lam3, h, dof.family, derivative=k)

    if field == "paper":
        return {"u": -phi(psi, 1), "u1": -phi(psi, 2), "u2": -phi(psi, 3), "v": phi(psi, 0)}
    # κ: the mean of ∫₀^ψ Φ over the arc, so that v = κ − ∫₀^ψ Φ carries no rigid rotation.
    x, w = mean_rule
    kappa = float(w @ phi(x, -1)) / (2.0 * h)
    return {"u": phi(psi, 0), "u1": phi(psi, 1), "u2": phi(psi, 2), "v": kappa - phi(psi, -1)}


def shoe_wavenumber(brake: Brake, name: str, layout: DofLayout, idx: np.ndarray) -> float:
    """The largest of λ1, λ3 over the shoe's flexural coordinates (1 for rigid motion only)."""
    part = getattr(brake, name)
    k = 1.0
    for i in idx:
        d = layout[int(i)]
        if d.kind == "flexural":
            lam1, lam3 = shoe_beam.characteristic_values(part.arc_rad, d.mode, family=d.family,
                                                         method=brake.model.method)
            k = max(k, abs(float(lam1)), abs(float(lam3)))
    return k


# --------------------------------------------------------------------------- supports


def _check_supports(supports) -> dict[str, dict[str, dict[str, float]]]:
    """{shoe: {"start"|"end": {"radial": k_r, "tangential": k_t}}} with missing entries 0 (N/m)."""
    out = {name: {} for name in SHOES}
    if supports is None:
        return out
    if not isinstance(supports, Mapping) or set(supports) - set(SHOES):
        raise InputError(f"supports: a mapping with keys among {SHOES}")
    for name, ends in supports.items():
        if not isinstance(ends, Mapping) or set(ends) - {"start", "end"}:
            raise InputError(f"supports.{name}: a mapping with keys among start, end")
        for end, springs in ends.items():
            if not isinstance(springs, Mapping) or set(springs) - {"radial", "tangential"}:
                raise InputError(f"supports.{name}.{end}: a mapping with keys among radial, tangential")
            vals = {k: float(springs.get(k, 0.0)) for k in ("radial", "tangential")}
            for k, v in vals.items():
                if not (math.isfinite(v) and v >= 0.0):
                    raise InputError(f"supports.{name}.{end}.{k} = {v!r} must be a finite number >= 0 (N/m)")
            out[name][end] = vals
    return out


# --------------------------------------------------------------------------- assembly


def assemble(brake: Brake, layout: DofLayout, *, friction_at: str = "surface", supports=None,
             nodes: int | None = None) -> System:
    """The :class:`System` of ``brake`` on ``layout`` by ``nodes``-point Gauss–Legendre per arc
    and over the drum circle (module docstring for the definitions).

    ``friction_at``: ``"surface"`` (the contact radius r_c, SPEC §10's default) or ``"neutral"``
    (the neutral axes, the paper's). ``supports``: ``{"leading"|"trailing": {"start"|"end":
    {"radial": k_r, "tangential": k_t}}}`` in N/m on the neutral-axis displacement at that end
    ("start" is the shoe's first end, drum angle ``start``, ψ = −h); absent = free. Damping is
    not assembled (C = None). ``nodes``: Gauss–Legendre nodes per arc and over the circle, or
    None for :func:`auto_nodes` per interval. Returns an unbatched System (n = ``layout.size``).
    """
    if friction_at not in FRICTION_AT:
        raise InputError(f"friction_at {friction_at!r} is not allowed; allowed: {', '.join(FRICTION_AT)}")
    if nodes is not None and (not isinstance(nodes, int) or nodes < 8):
        raise InputError(f"nodes {nodes!r} must be None or an integer >= 8")
    springs = _check_supports(supports)
    n = layout.size
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    K_sup = np.zeros((n, n))
    A = np.zeros((n, n))
    B = np.zeros((n, n))
    drum_idx = layout.indices(component="drum")
    amplitudes = {int(i): drum_amplitudes(brake, layout[int(i)], layout.drum) for i in drum_idx}
    ring = brake.drum
    drum_k = max((layout[int(i)].order for i in drum_idx), default=0)

    # Drum over the circle.
    if drum_idx.size:
        phi, w = gauss_rule(0.0, 2.0 * math.pi, nodes or auto_nodes(math.pi, drum_k))
        f = [drum_fields(layout[int(i)], *amplitudes[int(i)], phi) for i in drum_idx]
        U = np.array([d["u"] for d in f])
        V = np.array([d["v"] for d in f])
        bend = np.array([d["v1"] - d["u2"] for d in f])
        blk = np.ix_(drum_idx, drum_idx)
        M[blk] = ring.rho * ring.area * ring.radius * ((U * w) @ U.T + (V * w) @ V.T)
        K[blk] = ring.E * ring.inertia / ring.radius**3 * ((bend * w) @ bend.T)
        if layout.drum == "extensible":
            stretch = np.array([d["u"] + d["v1"] for d in f])
            K[blk] += ring.E * ring.area / ring.radius * ((stretch * w) @ stretch.T)

    e_drum = brake.lining.contact_radius - ring.radius if friction_at == "surface" else 0.0
    for name in SHOES:
        shoe_idx = layout.indices(component=name)
        if shoe_idx.size == 0 and drum_idx.size == 0:
            continue
        part = getattr(brake, name)
        h, P, R = part.half_arc, part.mid, part.radius
        psi, w = gauss_rule(-h, h, nodes or auto_nodes(h, max(drum_k, shoe_wavenumber(brake, name, layout, shoe_idx))))
        mean_rule = (psi, w)
        fs = [shoe_fields(brake, name, layout[int(i)], layout.shoe_field, psi, mean_rule) for i in shoe_idx]
        fd = [drum_fields(layout[int(i)], *amplitudes[int(i)], P + psi) for i in drum_idx]
        e_shoe = brake.lining.contact_radius - R if friction_at == "surface" else 0.0

        # The shoe's own energies.
        if shoe_idx.size:
            Us = np.array([d["u"] for d in fs])
            Vs = np.array([d["v"] for d in fs])
            curv = np.array([d["u2"] + d["u"] for d in fs])
            blk = np.ix_(shoe_idx, shoe_idx)
            M[blk] = part.rho * part.area * R * ((Us * w) @ Us.T + (Vs * w) @ Vs.T)
            K[blk] = part.E * part.inertia / R**3 * ((curv * w) @ curv.T)
            end_rule = {"start": -h, "end": h}
            for end, k in springs[name].items():
                at = np.array([end_rule[end]])
                pt = [shoe_fields(brake, name, layout[int(i)], layout.shoe_field, at, mean_rule) for i in shoe_idx]
                u_end = np.array([d["u"][0] for d in pt])
                v_end = np.array([d["v"][0] for d in pt])
                K_sup[blk] += k["radial"] * np.outer(u_end, u_end) + k["tangential"] * np.outer(v_end, v_end)

        # Lining and friction on this arc: gap g = u_shoe − u_drum, slip w = v_drum^c − v_shoe^c,
        # rows of every coordinate that moves this arc (the other shoe's rows are zero here).
        rows = np.concatenate([shoe_idx, drum_idx])
        gap = np.array([d["u"] for d in fs] + [-d["u"] for d in fd]).reshape(rows.size, psi.size)
        slip = np.array(
            [-(d["v"] + (e_shoe / R) * (d["v"] - d["u1"])) for d in fs]
            + [d["v"] + (e_drum / ring.radius) * (d["v"] - d["u1"]) for d in fd]
        ).reshape(rows.size, psi.size)
        blk = np.ix_(rows, rows)
        A[blk] -= (gap * w) @ gap.T
        B[blk] += (slip * w) @ gap.T

    return System(layout, M, K, K_sup, A, B, brake.lining.stiffness, None)
