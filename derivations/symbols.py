"""The symbols of the model and the kernels' ordered argument list (team contract).

Every kernel takes the same 24 scalar inputs, in this order::

    S,
    drum_E, drum_rho, drum_area, drum_inertia, drum_radius,
    ss_E, ss_rho, ss_area, ss_inertia, ss_radius, ss_half_arc, ss_mid, ss_lam1, ss_lam3,
    sp_E, sp_rho, sp_area, sp_inertia, sp_radius, sp_half_arc, sp_mid, sp_lam1, sp_lam3

Each SymPy symbol is named exactly as its argument (so a printer may print it as is), and
carries the assumptions the derivation relies on: S is a positive *integer* (otherwise the ring
integrals keep sin 2πS terms), the material and geometry values are positive, the arc middles
``*_mid`` are real angles anywhere on the drum.

Shoe index convention: "ss" is the trailing shoe (X[0]), "sp" the leading shoe (X[1]).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from brakegen.codegen.spec import Arg

#: Drum order (circumferential wave number of the ring mode), integer >= 2.
S = sp.Symbol("S", integer=True, positive=True)

#: Shoe-local angle ψ = φ − P ∈ [−h, h] (radians from the arc middle), and the drum angle φ.
psi = sp.Symbol("psi", real=True)
phi = sp.Symbol("phi", real=True)

#: Generalised coordinates X = [q_ss, q_sp, q_d1, q_d2], their rates and accelerations.
q = sp.symbols("q_ss q_sp q_d1 q_d2", real=True)
qd = sp.symbols("qd_ss qd_sp qd_d1 qd_d2", real=True)
qdd = sp.symbols("qdd_ss qdd_sp qdd_d1 qdd_d2", real=True)

#: Lining stiffness per radian (factored out of A and B) and friction coefficient.
L = sp.Symbol("L", positive=True)
mu = sp.Symbol("mu", real=True)


@dataclass(frozen=True)
class Ring:
    """The drum: thin inextensible ring of neutral radius ``radius`` (l_d)."""

    E: sp.Symbol
    rho: sp.Symbol
    area: sp.Symbol
    inertia: sp.Symbol
    radius: sp.Symbol


@dataclass(frozen=True)
class Shoe:
    """One shoe: material, section, neutral radius l, half arc h, arc middle P, λ1, λ3."""

    key: str  # "ss" (trailing) or "sp" (leading)
    index: int  # its position in X
    E: sp.Symbol
    rho: sp.Symbol
    area: sp.Symbol
    inertia: sp.Symbol
    radius: sp.Symbol
    h: sp.Symbol
    P: sp.Symbol
    lam1: sp.Symbol
    lam3: sp.Symbol


def _pos(name: str) -> sp.Symbol:
    return sp.Symbol(name, positive=True)


RING = Ring(*(_pos(f"drum_{n}") for n in ("E", "rho", "area", "inertia", "radius")))


def _shoe(key: str, index: int) -> Shoe:
    return Shoe(
        key,
        index,
        *(_pos(f"{key}_{n}") for n in ("E", "rho", "area", "inertia", "radius", "half_arc")),
        sp.Symbol(f"{key}_mid", real=True),
        _pos(f"{key}_lam1"),
        _pos(f"{key}_lam3"),
    )


TRAILING = _shoe("ss", 0)
LEADING = _shoe("sp", 1)
#: Both shoes in the order of X.
SHOES = (TRAILING, LEADING)

_SHOE_DOCS = (
    ("E", "Pa", "Young's modulus of the {who} shoe"),
    ("rho", "kg/m^3", "density of the {who} shoe"),
    ("area", "m^2", "cross-section area A of the {who} shoe"),
    ("inertia", "m^4", "in-plane second moment of area I of the {who} shoe"),
    ("radius", "m", "neutral-axis radius l of the {who} shoe"),
    ("half_arc", "rad", "half opening angle h of the {who} shoe"),
    ("mid", "rad", "drum angle P of the {who} shoe's arc middle"),
    ("lam1", "1", "characteristic value lambda1 (cos/sin part) of the {who} shoe's mode"),
    ("lam3", "1", "characteristic value lambda3 (cosh/sinh part) of the {who} shoe's mode"),
)

_LATEX = {
    "E": "E", "rho": r"\rho", "area": "A", "inertia": "I", "radius": "l",
    "half_arc": "h", "mid": "P", "lam1": r"\lambda_{1}", "lam3": r"\lambda_{3}",
}


def _args() -> tuple[Arg, ...]:
    out = [Arg(S, "S", "1", "drum order (circumferential wave number), integer >= 2")]
    for name, unit, doc in (
        ("E", "Pa", "Young's modulus of the drum"),
        ("rho", "kg/m^3", "density of the drum"),
        ("area", "m^2", "cross-section area A_d of the drum ring"),
        ("inertia", "m^4", "in-plane second moment of area I_d of the drum ring"),
        ("radius", "m", "neutral-axis radius l_d of the drum ring"),
    ):
        out.append(Arg(getattr(RING, name), f"drum_{name}", unit, doc))
    for shoe, who in ((TRAILING, "trailing (ss)"), (LEADING, "leading (sp)")):
        attr = {"half_arc": "h", "mid": "P"}
        for name, unit, doc in _SHOE_DOCS:
            out.append(
                Arg(getattr(shoe, attr.get(name, name)), f"{shoe.key}_{name}", unit, doc.format(who=who))
            )
    return tuple(out)


def _latex_name(name: str) -> str:
    if name == "S":
        return "S"
    key, base = name.split("_", 1)
    tex = _LATEX[base]
    if key == "drum":
        return f"{tex}_{{d}}"
    return tex[:-1] + f"}}^{{{key}}}" if tex.endswith("}") else f"{tex}_{{{key}}}"


#: The 24 kernel arguments, in contract order (with their LaTeX names, e.g. h_{ss}).
ARGS: tuple[Arg, ...] = tuple(
    Arg(a.symbol, a.name, a.unit, a.doc, _latex_name(a.name)) for a in _args()
)
ARG_NAMES: tuple[str, ...] = tuple(a.name for a in ARGS)

#: LaTeX names for formulas (symbol -> LaTeX): the arguments' plus ψ and φ.
LATEX_NAMES: dict[sp.Symbol, str] = {a.symbol: a.latex for a in ARGS}
LATEX_NAMES.update({psi: r"\psi", phi: r"\varphi"})

assert len(ARGS) == 24
assert ARG_NAMES == (
    "S",
    "drum_E", "drum_rho", "drum_area", "drum_inertia", "drum_radius",
    "ss_E", "ss_rho", "ss_area", "ss_inertia", "ss_radius", "ss_half_arc", "ss_mid", "ss_lam1", "ss_lam3",
    "sp_E", "sp_rho", "sp_area", "sp_inertia", "sp_radius", "sp_half_arc", "sp_mid", "sp_lam1", "sp_lam3",
)  # fmt: skip
assert all(a.symbol.name == a.name for a in ARGS)
