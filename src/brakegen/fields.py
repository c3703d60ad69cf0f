"""Displacement fields of the drum and the shoes for given generalised coordinates.

What the mode-shape plots draw: the radial u and circumferential v displacements (SPEC §3–4)
along the drum ring and along each shoe's arc, for a coordinate vector X = [q_ss, q_sp, q_d1,
q_d2]. Angles in radians; displacements in the units of the coordinates (mode shapes are
drawn to an arbitrary common scale).
"""

from __future__ import annotations

import numpy as np

from brakegen import shoe

#: Gauss–Legendre nodes for the mean of ∫Φ over an arc (κ of the radial field): exact far
#: beyond the orders a model uses.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(64)


def drum_displacement(phi, S: int, q1, q2):
    """(u, v) of the ring at drum angles ``phi``: u = sin Sφ q1 − cos Sφ q2, v = (cos Sφ q1 + sin Sφ q2)/S."""
    phi = np.asarray(phi, float)
    u = np.sin(S * phi) * q1 - np.cos(S * phi) * q2
    v = (np.cos(S * phi) * q1 + np.sin(S * phi) * q2) / S
    return u, v


def shoe_displacement(psi, lam1: float, lam3: float, half_arc: float, family: str, field: str):
    """(u, v) of a shoe per unit coordinate at ψ (radians from its arc middle).

    ``paper``: v = Φ, u = −Φ'. ``radial``: u = Φ, v = −∫₀^ψ Φ + κ with κ such that the mode
    carries no rigid rotation (∫ v dψ = 0 over the arc).
    """
    psi = np.asarray(psi, float)
    shape = lambda x, k: shoe.mode_shape(x, lam1, lam3, half_arc, family, derivative=k)  # noqa: E731
    if field == "paper":
        return -shape(psi, 1), shape(psi, 0)
    if field != "radial":
        raise ValueError(f"field {field!r}: allowed paper, radial")
    kappa = 0.5 * np.dot(_WEIGHTS, shape(half_arc * _NODES, -1))
    return shape(psi, 0), -shape(psi, -1) + kappa
