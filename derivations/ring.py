"""The drum: a thin inextensible ring (SPEC §3; paper §I–II, eqs. 1–5).

For drum order S the doublet q_d1, q_d2 moves the ring as::

    u_d = sin Sφ · q_d1 − cos Sφ · q_d2,    v_d = (cos Sφ · q_d1 + sin Sφ · q_d2) / S

which satisfies the zero-hoop-strain condition u = −∂v/∂φ (eq. 1). This is the paper's eq. 3
with q_d1 = q_2s, q_d2 = −q_1s (eq. 3's (1,2) entry needs a minus; SPEC §9).

Energies, over the whole ring::

    T_d = (l_d ρ_d A_d / 2) ∫ (u̇_d² + v̇_d²) dφ,    U_d = (E_d I_d / 2 l_d³) ∫ (u_d'' + u_d)² dφ

The integrands are 2π-periodic, so they are integrated over φ ∈ [−π, π] with the same table
as the arcs (h = π, P = 0); S being a positive integer kills the sin 2πS terms.
"""

from __future__ import annotations

import sympy as sp

from .symbols import RING, S, phi, q, qd

#: The ring is integrated as one "arc" of half width π centred on φ = 0.
HALF_WIDTH = sp.pi


def drum_displacements(angle: sp.Expr, coords=q) -> tuple[sp.Expr, sp.Expr]:
    """(u_d, v_d) at drum angle ``angle`` for the doublet ``coords`` = (…, …, q_d1, q_d2)."""
    q1, q2 = coords[2], coords[3]
    u = sp.sin(S * angle) * q1 - sp.cos(S * angle) * q2
    v = (sp.cos(S * angle) * q1 + sp.sin(S * angle) * q2) / S
    return u, v


def kinetic_energy_density() -> sp.Expr:
    """Integrand of T_d over φ (per radian), in the rates qd."""
    u, v = drum_displacements(phi, qd)
    return RING.radius * RING.rho * RING.area / 2 * (u**2 + v**2)


def strain_energy_density() -> sp.Expr:
    """Integrand of U_d over φ (per radian), in the coordinates q."""
    u, _ = drum_displacements(phi)
    return RING.E * RING.inertia / (2 * RING.radius**3) * (u.diff(phi, 2) + u) ** 2


def _check_inextensible() -> None:
    u, v = drum_displacements(phi)
    assert sp.expand(u + v.diff(phi)) == 0, "drum field violates u = -dv/dphi"


_check_inextensible()
