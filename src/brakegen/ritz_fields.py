"""Displacement fields of the whole-brake Ritz model (SPEC §10) for a coordinate vector.

What a Ritz mode shape is on the brake: for coordinates x (n,) in the layout's order, the drum's
radial u and circumferential v at drum angles φ, u(φ) = Σ_i x_i u_i(φ), and each shoe's at
ψ = φ − P on its own arc [−h, h] (P the arc middle), with the shapes u_i, v_i of the
reference assembler (:mod:`brakegen.ritz_quadrature`: the drum's breathing, inextensible or
extensible orders, the shoes' rigid x, y and rotation and their flexural modes in the layout's
shoe field) — the definitions every matrix of the model is checked against, so that a drawn
shape is the field those matrices integrate. Complex x (a flutter mode): complex fields, whose
real and imaginary parts are the mode a quarter period apart.

Units: displacements in the units of x (a mode's amplitude is arbitrary); angles in radians.
"""

from __future__ import annotations

import math

import numpy as np

from brakegen import ritz_quadrature as rq
from brakegen.layout import SHOES, DofLayout
from brakegen.params import Brake

#: Points per drawn component (the drum's every 0.5°): enough for drum order 40 and the shoes'
#: highest flexural modes.
POINTS = 720


def drum(brake: Brake, layout: DofLayout, x, phi) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of the drum at drum angles ``phi`` (rad) for coordinates ``x`` (real or complex)."""
    x = np.asarray(x)
    phi = np.asarray(phi, dtype=float)
    u = np.zeros(phi.shape, dtype=x.dtype)
    v = np.zeros(phi.shape, dtype=x.dtype)
    for i in layout.indices(component="drum"):
        dof = layout[int(i)]
        f = rq.drum_fields(dof, *rq.drum_amplitudes(brake, dof, layout.drum), phi)
        u = u + x[int(i)] * f["u"]
        v = v + x[int(i)] * f["v"]
    return u, v


def shoe(brake: Brake, layout: DofLayout, name: str, x, psi) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of shoe ``name`` at ψ (rad from its arc middle, within ±half arc) for ``x``."""
    x = np.asarray(x)
    psi = np.asarray(psi, dtype=float)
    h = getattr(brake, name).half_arc
    idx = layout.indices(component=name)
    # the rule the assembler takes the radial field's mean over (κ; exact for these shapes)
    mean_rule = rq.gauss_rule(-h, h, rq.auto_nodes(h, rq.shoe_wavenumber(brake, name, layout, idx)))
    u = np.zeros(psi.shape, dtype=x.dtype)
    v = np.zeros(psi.shape, dtype=x.dtype)
    for i in idx:
        f = rq.shoe_fields(brake, name, layout[int(i)], layout.shoe_field, psi, mean_rule)
        u = u + x[int(i)] * f["u"]
        v = v + x[int(i)] * f["v"]
    return u, v


def shape_rows(brake: Brake, layout: DofLayout, rows, points: int = POINTS) -> tuple[dict, list[dict]]:
    """What :func:`brakegen.plots.mode_shape_pair` draws for real coordinate vectors ``rows``
    (k, n) — e.g. a complex mode's real and imaginary parts: (drum {"phi", "u", "v"} with u, v
    (k, points)), [{"name", "phi", "radius", "u", "v"} per shoe] (drum angles of the shoe's
    points; its neutral radius in m)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    phi = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)
    fields = [drum(brake, layout, r, phi) for r in rows]
    ring = {"phi": phi, "u": np.array([f[0] for f in fields]), "v": np.array([f[1] for f in fields])}
    shoes = []
    for name in SHOES:
        part = getattr(brake, name)
        psi = np.linspace(-part.half_arc, part.half_arc, points)
        fields = [shoe(brake, layout, name, r, psi) for r in rows]
        shoes.append({"name": name, "phi": part.mid + psi, "radius": part.radius,
                      "u": np.array([f[0] for f in fields]), "v": np.array([f[1] for f in fields])})
    return ring, shoes
