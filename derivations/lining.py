"""The lining: Winkler layer between drum and shoes, and the friction it carries (SPEC §1, §5).

On the arc of shoe j (drum angle φ = P_j + ψ) the lining is squeezed by the relative radial
displacement u_s − u_d. With L the lining stiffness per radian of arc (L = E_l b_l r_c / h_l;
the paper's E_l/h lacks b_l r_c), the normal force per radian on the drum, outward, is

    R = L (u_s − u_d),      and the friction force per radian is F = μ R,

acting on the drum along +v and on the shoe along −v (the drum turns toward −φ).

- Lining potential:  V = (L/2) Σ_arcs ∫ (u_s − u_d)² dψ.
- Generalised forces (paper eqs. 8–10): on the drum coordinates Q_di = ∫ (R ∂u_d/∂q_di +
  F ∂v_d/∂q_di), on a shoe Q_s = ∫ (−R ∂u_s/∂q_s − F ∂v_s/∂q_s). The normal-force part must be
  −∂V/∂q — :func:`check_normal_force_is_conservative` asserts it, arc by arc, for every q.
- Friction's virtual work: δW = ∫ F (δv_d − δv_s), i.e. Q^F_i = ∫ F ∂(v_d − v_s)/∂q_i; it is
  not the gradient of anything (B below is not symmetric): the circulatory, destabilising part.
"""

from __future__ import annotations

import sympy as sp

from . import arc, ring
from .symbols import L, Shoe, mu, psi, q


def displacements(field: str, shoe: Shoe) -> dict[str, sp.Expr]:
    """u_s, v_s, u_d, v_d on the arc of ``shoe`` (generic shape), in the coordinates q."""
    U, V = arc.generic_shapes(field, shoe)
    u_d, v_d = ring.drum_displacements(shoe.P + psi)
    return {"u_s": U * q[shoe.index], "v_s": V * q[shoe.index], "u_d": u_d, "v_d": v_d}


def normal_force(field: str, shoe: Shoe) -> sp.Expr:
    """R = L (u_s − u_d), per radian, outward on the drum."""
    d = displacements(field, shoe)
    return L * (d["u_s"] - d["u_d"])


def potential_density(field: str, shoe: Shoe) -> sp.Expr:
    """Integrand of V over the arc of ``shoe``: (L/2)(u_s − u_d)²."""
    d = displacements(field, shoe)
    return L / 2 * (d["u_s"] - d["u_d"]) ** 2


def normal_force_work(field: str, shoe: Shoe) -> list[sp.Expr]:
    """Integrands of the normal force's generalised forces Q^R_i (eqs. 8–10), i = 0..3."""
    d, R = displacements(field, shoe), normal_force(field, shoe)
    return [R * d["u_d"].diff(qi) - R * d["u_s"].diff(qi) for qi in q]


def friction_work(field: str, shoe: Shoe) -> list[sp.Expr]:
    """Integrands of the friction's generalised forces Q^F_i = F ∂(v_d − v_s)/∂q_i."""
    d, F = displacements(field, shoe), mu * normal_force(field, shoe)
    return [F * (d["v_d"] - d["v_s"]).diff(qi) for qi in q]


def check_normal_force_is_conservative(field: str, shoe: Shoe) -> None:
    """Assert Q^R_i = −∂V/∂q_i on the arc of ``shoe`` (eqs. 8–10 against the potential)."""
    V = potential_density(field, shoe)
    for qi, Q in zip(q, normal_force_work(field, shoe)):
        assert sp.expand(Q + V.diff(qi)) == 0, f"normal force is not -dV/d{qi} ({field})"
