"""Symbolic fields u, v of every coordinate type of the Ritz model on one arc (SPEC §10).

Conventions are those of :mod:`brakegen.layout` and :mod:`brakegen.ritz_quadrature`: ψ = φ − P
the angle from the arc middle P (rad), u radial outward, v circumferential along +φ, fields per
unit coordinate. A block is an integral over one arc of a product of one field of a *row*
coordinate (slot ``i``) and one of a *column* coordinate (slot ``j``); each slot has its own
symbols, so coincidences (i = j, λ1 = S, S = S′, …) are values of arguments, not cases.

Coordinate types on an arc (``TYPES``):

- shoe flexural, ``flexural_<family>`` in a shoe ``field``: the normalised free-free shape
  (brakegen.shoe, SPEC §2) with the shape coefficient ``c`` as an argument of its own,
      symmetric:      Φ = cosh(λ3ψ)/cosh(λ3h) + c cos λ1ψ,
      antisymmetric:  Φ = sinh(λ3ψ)/sinh(λ3h) + c sin λ1ψ,
  (c = (λ3²+1)/((λ1²−1) cos λ1h) or … sin λ1h for the exact modes: :func:`shape_coefficient`);
  ``radial`` field u = Φ, v = κ − ∫₀^ψ Φ with κ = the mean of ∫₀^ψ Φ over the arc (no rigid
  rotation); ``paper`` field v = Φ, u = −Φ′;
- shoe rigid ``rigid_x`` (u = cos ψ, v = −sin ψ), ``rigid_y`` (u = sin ψ, v = cos ψ),
  ``rigid_rotation`` (u = 0, v = R, R the shoe's neutral radius, m; per rad);
- drum ``ring_sin`` (u = X sin Sφ, v = Y cos Sφ), ``ring_cos`` (u = X cos Sφ, v = Y sin Sφ)
  of order S ≥ 1 and amplitudes X, Y (the layout's inextensible doublet is X = ±1, Y = 1/S; the
  extensible modes' X, Y come from ``ritz_quadrature.drum_amplitudes``), φ = P + ψ;
  ``breathing`` (u = 1, v = 0).

Tangential displacement at a fibre of radial offset e (SPEC §10): v^c = v + (e/R)(v − u′),
with (e, R) = (e_shoe, R_shoe) for shoe types and (e_drum, R_drum) for drum types; e = 0 is
friction at the neutral axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivations.symbols import psi

from .table import HypFreq, integrate_arc

FAMILIES = ("symmetric", "antisymmetric")
SHOE_FIELDS = ("radial", "paper")
RIGID = ("rigid_x", "rigid_y", "rigid_rotation")
DRUM_TYPES = ("ring_sin", "ring_cos", "breathing")


def _pos(name):
    return sp.Symbol(name, positive=True)


def _real(name):
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class ArcSymbols:
    """The symbols of one arc: half arc h (rad), mid angle P (rad), shoe neutral radius R (m),
    shoe and drum fibre offsets e, e_d (m; r_c − R, r_c − R_d), drum neutral radius R_d (m),
    and the shoe's ρ (kg/m³), A (m²), E (Pa), I (m⁴) for its own mass and stiffness."""

    h: sp.Symbol = _pos("h")
    P: sp.Symbol = _real("P")
    R: sp.Symbol = _pos("R")
    e: sp.Symbol = _real("e")
    R_d: sp.Symbol = _pos("R_d")
    e_d: sp.Symbol = _real("e_d")
    rho: sp.Symbol = _pos("rho")
    area: sp.Symbol = _pos("area")
    E: sp.Symbol = _pos("E")
    inertia: sp.Symbol = _pos("inertia")

    def ordered(self) -> tuple[sp.Symbol, ...]:
        return (self.h, self.P, self.R, self.e, self.R_d, self.e_d, self.rho, self.area, self.E, self.inertia)


ARC = ArcSymbols()


@dataclass(frozen=True)
class Slot:
    """The symbols of one coordinate (slot ``i`` or ``j``): shoe λ1, λ3 (1/rad), shape
    coefficient c (1); drum order S (integer ≥ 1), amplitudes X, Y (1)."""

    name: str

    @property
    def lam1(self):
        return _pos(f"lam1_{self.name}")

    @property
    def lam3(self):
        return _pos(f"lam3_{self.name}")

    @property
    def c(self):
        return _real(f"c_{self.name}")

    @property
    def S(self):
        return sp.Symbol(f"S_{self.name}", integer=True, positive=True)

    @property
    def X(self):
        return _real(f"X_{self.name}")

    @property
    def Y(self):
        return _real(f"Y_{self.name}")


@dataclass(frozen=True)
class Field:
    """u and v of one coordinate (expressions in ψ and its slot's symbols), what it is
    (``component`` "shoe" or "drum"), its ordered arguments and its hyperbolic frequencies."""

    type: str
    component: str
    u: sp.Expr
    v: sp.Expr
    args: tuple[sp.Symbol, ...]
    hyps: tuple[HypFreq, ...] = ()

    def du(self, k: int = 1) -> sp.Expr:
        return self.u.diff(psi, k)

    def contact(self, arc: ArcSymbols = ARC) -> sp.Expr:
        """v^c = v + (e/R)(v − u′) at the contact surface (offsets of this component)."""
        e, R = (arc.e, arc.R) if self.component == "shoe" else (arc.e_d, arc.R_d)
        return self.v + e / R * (self.v - self.du())


def shape(slot: Slot, family: str) -> tuple[sp.Expr, sp.Expr, HypFreq]:
    """(Φ, ∫₀^ψ Φ, its HypFreq) of the normalised shape with free coefficient c."""
    l1, l3, c = slot.lam1, slot.lam3, slot.c
    if family == "symmetric":
        hf = HypFreq.of(l3, "cosh")
        Phi = sp.cosh(l3 * psi) * hf.inv + c * sp.cos(l1 * psi)
        W = sp.sinh(l3 * psi) * hf.inv / l3 + c * sp.sin(l1 * psi) / l1
    elif family == "antisymmetric":
        hf = HypFreq.of(l3, "sinh")
        Phi = sp.sinh(l3 * psi) * hf.inv + c * sp.sin(l1 * psi)
        W = (sp.cosh(l3 * psi) - 1) * hf.inv / l3 + c * (1 - sp.cos(l1 * psi)) / l1
    else:
        raise ValueError(f"unknown family {family!r}")
    # Written by hand: check it is the antiderivative from 0.
    assert sp.expand(W.diff(psi) - Phi) == 0 and W.subs(psi, 0) == 0
    return Phi, W, hf


def shape_coefficient(slot: Slot, h: sp.Expr, family: str) -> sp.Expr:
    """c of the exact normalised shapes (moment condition Φ″ + Φ = 0 at ψ = ±h)."""
    trig = sp.cos if family == "symmetric" else sp.sin
    return (slot.lam3**2 + 1) / ((slot.lam1**2 - 1) * trig(slot.lam1 * h))


def flexural(slot: Slot, family: str, field: str, arc: ArcSymbols = ARC) -> Field:
    Phi, W, hf = shape(slot, family)
    if field == "radial":
        kappa = integrate_arc(W, arc.h, (hf,), bare=True) / (2 * arc.h)
        u, v = Phi, sp.expand(kappa - W)  # the bare 1/N of κ cancels against W's
    elif field == "paper":
        u, v = -Phi.diff(psi), Phi
    else:
        raise ValueError(f"unknown shoe field {field!r}")
    assert sp.expand(u + v.diff(psi)) == 0, "shoe field violates u = -dv/dpsi"
    if field == "radial":  # no rigid rotation: ∫ v = 0
        assert sp.expand(integrate_arc(v, arc.h, (hf,))) == 0
    return Field(f"flexural_{family}", "shoe", u, v, (slot.lam1, slot.lam3, slot.c), (hf,))


def rigid(motion: str, arc: ArcSymbols = ARC) -> Field:
    c, s = sp.cos(psi), sp.sin(psi)
    u, v = {"rigid_x": (c, -s), "rigid_y": (s, c), "rigid_rotation": (sp.S.Zero, arc.R)}[motion]
    return Field(motion, "shoe", u, v, ())


def drum(kind: str, slot: Slot, arc: ArcSymbols = ARC, at: sp.Expr | None = None) -> Field:
    """A drum coordinate at φ = ``at`` (default P + ψ, on the arc)."""
    phi = arc.P + psi if at is None else at
    if kind == "breathing":
        return Field(kind, "drum", sp.S.One, sp.S.Zero, ())
    S, X, Y = slot.S, slot.X, slot.Y
    if kind == "ring_sin":
        u, v = X * sp.sin(S * phi), Y * sp.cos(S * phi)
    elif kind == "ring_cos":
        u, v = X * sp.cos(S * phi), Y * sp.sin(S * phi)
    else:
        raise ValueError(f"unknown drum kind {kind!r}")
    return Field(kind, "drum", u, v, (S, X, Y))


def field_of(type_: str, slot: Slot, shoe_field: str = "radial", arc: ArcSymbols = ARC) -> Field:
    """The Field of coordinate type ``type_`` (``flexural_<family>``, a rigid motion or a drum
    type) in slot ``slot``."""
    if type_.startswith("flexural_"):
        return flexural(slot, type_.split("_", 1)[1], shoe_field, arc)
    if type_ in RIGID:
        return rigid(type_, arc)
    return drum(type_, slot, arc)


ARC_TYPES = ("flexural_symmetric", "flexural_antisymmetric") + RIGID + DRUM_TYPES
