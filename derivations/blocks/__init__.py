"""Closed-form block integrals of the Ritz model (SPEC §10, issue 8 items 1–2).

- :mod:`~derivations.blocks.functions` — ``Sinc`` and ``Tanhc`` (resonance-safe factors);
- :mod:`~derivations.blocks.table`     — the two-frequency antiderivative table over [−h, h];
- :mod:`~derivations.blocks.fields`    — u, v of every coordinate type on an arc, symbolic;
- :mod:`~derivations.blocks.kinds`     — one derivation per block kind (arc, circle, end);
- :mod:`~derivations.blocks.numeric`   — lambdify evaluators for tests (NumPy, mpmath).

Entry points: :func:`~derivations.blocks.kinds.all_kinds` (deterministic order, cached) and
:func:`catalog`, the generated package ``brakegen_blocks``: one kernel per kind, with the kind's
own arguments (public names, units and meanings from :data:`ARGUMENTS`) and scalar outputs that
broadcast over array arguments. (The catalog lives here, not in a module of its own, so that the
list of derivation modules every generated file names stays that of ``brakegen_kernels``.)
"""

from __future__ import annotations

import sympy as sp

from brakegen.codegen.spec import Arg, Catalog, Kernel, Output

#: Name of the generated package of block kernels (and of its C files).
PACKAGE = "brakegen_blocks"

#: Bump when a kernel's arguments or outputs change.
ABI_VERSION = 1

#: Derivation symbol name → (public argument name, unit, meaning). Slot symbols (``*_i``,
#: ``*_j``) are listed by their stem and take the slot's suffix.
ARGUMENTS = {
    "h": ("half_arc", "rad", "half the arc's opening angle (psi in [-h, h])"),
    "P": ("mid", "rad", "drum angle of the arc middle"),
    "R": ("radius", "m", "shoe neutral radius"),
    "e": ("offset", "m", "shoe friction-fibre offset r_c - R (0: friction at the neutral axis)"),
    "R_d": ("drum_radius", "m", "drum neutral radius"),
    "e_d": ("drum_offset", "m", "drum friction-fibre offset r_c - R_d (0: at the neutral axis)"),
    "rho": ("rho", "kg/m^3", "shoe density"),
    "area": ("area", "m^2", "shoe cross-section area"),
    "E": ("E", "Pa", "shoe Young's modulus"),
    "inertia": ("inertia", "m^4", "shoe second moment of area"),
    "S": ("S", "-", "drum order (integer >= 1)"),
    "rho_d": ("drum_rho", "kg/m^3", "drum density"),
    "area_d": ("drum_area", "m^2", "drum cross-section area"),
    "E_d": ("drum_E", "Pa", "drum Young's modulus"),
    "inertia_d": ("drum_inertia", "m^4", "drum second moment of area"),
    "lam1": ("lam1", "1/rad", "shoe characteristic value lambda1 (cos/sin part)"),
    "lam3": ("lam3", "1/rad", "shoe characteristic value lambda3 (cosh/sinh part)"),
    "c": ("c", "-", "shape coefficient of Phi (brakegen.shoe.shape_coefficient for exact modes)"),
    "S_": ("S", "-", "drum order (integer >= 1)"),
    "X": ("X", "-", "drum radial amplitude (u = X sin or cos S phi)"),
    "Y": ("Y", "-", "drum tangential amplitude (v = Y cos or sin S phi)"),
    "order": ("order", "-", "drum order S of the atoms sin(S phi), cos(S phi) (integer >= 0; 0: the constant)"),
    "sinl1h": ("sin_lam1h", "-", "sin(lam1 h) of the shoe coordinate"),
    "cosl1h": ("cos_lam1h", "-", "cos(lam1 h) of the shoe coordinate"),
    "tanhl3h": ("tanh_lam3h", "-", "tanh(lam3 h) of the shoe coordinate"),
    "sinSh": ("sin_order_h", "-", "sin(order half_arc)"),
    "cosSh": ("cos_order_h", "-", "cos(order half_arc)"),
    "sinSP": ("sin_order_mid", "-", "sin(order mid)"),
    "cosSP": ("cos_order_mid", "-", "cos(order mid)"),
    "freq": ("frequency", "1/rad", "frequency k >= 0 of cos(k phi), sin(k phi) (phi = mid + psi)"),
}

_SLOT = {"i": "row coordinate", "j": "column coordinate"}

_OUTPUT_DOCS = {
    "M": "mass block rho A R int(u_i u_j + v_i v_j), kg per unit coordinates",
    "K": "stiffness block (E I/R^3) int(u_i'' + u_i)(u_j'' + u_j), N/m per unit coordinates",
    "A": "lining block -int g_i g_j without L, rad (g the gap)",
    "B": "friction block int w_i g_j without mu and L, rad (w the slip)",
    "K_membrane": "drum membrane stiffness (E_d A_d/R_d) int(u_i + v_i')(u_j + v_j'), N/m",
    "K_bending": "drum bending stiffness (E_d I_d/R_d^3) int(v_i' - u_i'')(v_j' - u_j''), N/m",
    "u_start": "radial displacement u at psi = -h (the start end), per unit coordinate",
    "v_start": "tangential displacement v at psi = -h (the start end), per unit coordinate",
    "u_end": "radial displacement u at psi = +h (the end end), per unit coordinate",
    "v_end": "tangential displacement v at psi = +h (the end end), per unit coordinate",
    "int_cos": "int cos(k phi) dpsi over the arc (phi = mid + psi), rad",
    "int_sin": "int sin(k phi) dpsi over the arc (phi = mid + psi), rad",
    "gap_on_sin": "coefficient of sin(S phi) in the drum coordinate's gap g = -u, per unit coordinate",
    "gap_on_cos": "coefficient of cos(S phi) in the drum coordinate's gap g = -u, per unit coordinate",
    "slip_on_sin": "coefficient of sin(S phi) in the drum coordinate's slip w = v^c, per unit coordinate",
    "slip_on_cos": "coefficient of cos(S phi) in the drum coordinate's slip w = v^c, per unit coordinate",
    "gap_sin": "int g_i sin(S phi) over the arc (g_i = u the shoe coordinate's gap), rad",
    "gap_cos": "int g_i cos(S phi) over the arc (g_i = u the shoe coordinate's gap), rad",
    "slip_sin": "int w_i sin(S phi) over the arc (w_i = -v^c the shoe coordinate's slip), rad",
    "slip_cos": "int w_i cos(S phi) over the arc (w_i = -v^c the shoe coordinate's slip), rad",
}

_TITLE = "closed-form block kernels of the whole-brake Ritz model"

_DOCS = {
    "numpy": """\
One function per block kind of the Ritz model (SPEC 10; derivations/blocks/kinds.py): arc_<row
type>__<column type>[__<shoe field>] (an integral over one shoe's arc: M, K for two shoe
coordinates, A and B for every pair), circle_<drum type> (the drum's own M, K_membrane, K_bending
for one order S) and end_<shoe type>[__<shoe field>] (u, v at the arc's ends, for supports);
the factored drum kinds arc_trig_integral, drum_weights_<drum type> and moment_<shoe
type>[__<shoe field>] give the same arc blocks with a drum coordinate as per-coordinate
coefficients times integrals of trigonometric atoms (derivations/blocks/kinds.py).
Each output is a scalar per point: call a function with arrays of its arguments (all broadcast
together) to evaluate many blocks at once. brakegen.ritz_assembly assembles the Ritz System
from them; SIGNATURES lists every function's arguments, outputs and structurally zero outputs.""",
    "c": """\
One kernel per block kind of the Ritz model (SPEC 10): arc_<row type>__<column type>[__<field>],
circle_<drum type>, end_<shoe type>[__<field>] and the factored drum kinds arc_trig_integral,
drum_weights_<drum type>, moment_<shoe type>[__<field>]; each output is one double per point.
brakegen.ritz_assembly (Python) assembles the Ritz System from the NumPy twins of these kernels.""",
    "appendix": "",
}


def _arg(symbol: sp.Symbol) -> Arg:
    name = symbol.name
    for slot, meaning in _SLOT.items():
        if name.endswith("_" + slot) and name not in ARGUMENTS:
            stem = name[: -len(slot) - 1]
            public, unit, doc = ARGUMENTS["S_" if stem == "S" else stem]
            return Arg(symbol, f"{public}_{slot}", unit, f"{doc}, {meaning} (slot {slot})")
    public, unit, doc = ARGUMENTS[name]
    return Arg(symbol, public, unit, doc)


def kernels() -> list[Kernel]:
    """One :class:`Kernel` per kind of :func:`~derivations.blocks.kinds.all_kinds`, in its order.

    A kind whose every output is zero has no argument; it is declared with ``half_arc`` (unused)
    so that it, too, broadcasts over an array of arcs.
    """
    from .fields import ARC
    from .kinds import all_kinds

    out = []
    for k in all_kinds():
        args = tuple(_arg(s) for s in (k.args or (ARC.h,)))
        outputs = tuple(Output(n, _OUTPUT_DOCS[n], sp.Matrix([e]), shape=()) for n, e in k.outputs)
        out.append(Kernel(k.name, k.doc + ".", args, outputs))
    return out


def catalog() -> Catalog:
    """The package ``brakegen_blocks``: one kernel per block kind, no appendix."""
    return Catalog(
        package=PACKAGE,
        abi_version=ABI_VERSION,
        title=_TITLE,
        docs=dict(_DOCS),
        kernels=tuple(kernels()),
        appendix=None,
        shared_interface=False,
    )
