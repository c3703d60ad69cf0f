"""The DOF layout: which generalised coordinate is which component, kind, mode and order.

A :class:`DofLayout` is an ordered tuple of :class:`Dof`; coordinate i of a
:class:`~brakegen.system.System` is ``layout[i]``. Every runtime index of a component comes from
a layout lookup (:meth:`DofLayout.index`, :meth:`DofLayout.indices`), never from a literal, so
a layout may list its coordinates in any order (SPEC §10, DESIGN "The next shape").

What each coordinate means (SPEC §3, §4, §10; φ drum angle, ψ = φ − P the angle from a shoe's
arc middle P; u radial outward, v circumferential along +φ; the shapes themselves are built in
:mod:`brakegen.ritz_quadrature`):

Drum (component ``"drum"``; the layout's ``drum`` is ``"extensible"`` or ``"inextensible"``):

- ``phase`` names the drum function that multiplies u: ``"sin"`` (u ∝ sin Sφ, v ∝ cos Sφ) or
  ``"cos"`` (u ∝ cos Sφ, v ∝ sin Sφ). In SPEC §3's doublet q_d1 is the ``"sin"`` phase
  (u = sin Sφ, v = cos Sφ/S) and q_d2 the ``"cos"`` phase (u = −cos Sφ, v = sin Sφ/S).
- inextensible ring: kind ``"flexural"``, orders S ≥ 2, exactly SPEC §3's shapes (u = −v').
- extensible ring: per order S and phase the coordinates are the bare ring's own modes of that
  order (the eigenvectors of its 2×2 energies in the Fourier amplitudes of u and v): kind
  ``"flexural"`` (the lower; sign as the inextensible shape, to which it tends as E A → ∞) and
  ``"extensional"`` (the upper). The hub removes the rigid motions: S = 0 keeps only
  ``"breathing"`` (u = 1, v = 0, phase "cos"; the rotation v = const is dropped) and S = 1 only
  its ``"extensional"`` pair (the flexural S = 1 mode is the rigid translation).

Shoes (component ``"leading"`` or ``"trailing"``):

- kind ``"rigid"``, ``motion`` ``"x"`` (translation along the shoe's own mid-radius, outward),
  ``"y"`` (translation along +φ at the arc middle) or ``"rotation"`` (about the drum centre, rad):
  u = x cos ψ + y sin ψ, v = −x sin ψ + y cos ψ + R θ, with R the shoe's neutral radius. The
  axes are the shoe's own (x through its arc middle), so a mirrored brake has mirrored axes.
- kind ``"flexural"``, ``family`` ``"symmetric"``/``"antisymmetric"``, ``mode`` n ≥ 1: the
  free-free shape Φ of eq. 15/16 (:func:`brakegen.shoe.mode_shape`) in the layout's
  ``shoe_field``: ``"radial"`` (u = Φ, v = κ − ∫₀^ψ Φ with κ making ∫v dψ = 0: no rigid
  rotation, SPEC §4) or ``"paper"`` (v = Φ, u = −Φ', the paper's appendix).

Units: drum and shoe-flexural coordinates and rigid x, y are displacement amplitudes in m
(dimensionless shapes); the rigid rotation is in rad.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable, Iterator, Mapping

import numpy as np

from brakegen.errors import InputError

COMPONENTS = ("drum", "leading", "trailing")
SHOES = ("leading", "trailing")
DRUM_KINDS = ("breathing", "flexural", "extensional")
SHOE_KINDS = ("rigid", "flexural")
FAMILIES = ("symmetric", "antisymmetric")
MOTIONS = ("x", "y", "rotation")
PHASES = ("sin", "cos")
DRUMS = ("extensible", "inextensible")
SHOE_FIELDS = ("radial", "paper")


def _one_of(what: str, value, allowed) -> None:
    if value not in allowed:
        raise InputError(f"{what} {value!r} is not allowed; allowed: {', '.join(map(str, allowed))}")


@dataclass(frozen=True)
class Dof:
    """One generalised coordinate: what moves and in which shape (module docstring).

    Fields that do not apply to a kind are None: drum coordinates have ``order`` and ``phase``;
    shoe flexural ones ``family`` and ``mode``; shoe rigid ones ``motion``.
    """

    component: str
    kind: str
    order: int | None = None
    phase: str | None = None
    family: str | None = None
    mode: int | None = None
    motion: str | None = None

    def __post_init__(self):
        _one_of("component", self.component, COMPONENTS)
        if self.component == "drum":
            _one_of("drum kind", self.kind, DRUM_KINDS)
            _one_of("drum phase", self.phase, PHASES)
            if not isinstance(self.order, (int, np.integer)) or self.order < 0:
                raise InputError(f"drum order {self.order!r} must be an integer >= 0")
            if self.family is not None or self.mode is not None or self.motion is not None:
                raise InputError("a drum coordinate has no family, mode or motion")
            if self.kind == "breathing" and (self.order != 0 or self.phase != "cos"):
                raise InputError("the breathing coordinate is order 0, phase 'cos'")
            if self.order == 0 and self.kind != "breathing":
                raise InputError("order 0 of the hub-mounted drum is the breathing mode only")
            if self.order == 1 and self.kind != "extensional":
                raise InputError("order 1 of the hub-mounted drum is its extensional pair only")
        else:
            _one_of("shoe kind", self.kind, SHOE_KINDS)
            if self.order is not None or self.phase is not None:
                raise InputError("a shoe coordinate has no drum order or phase")
            if self.kind == "rigid":
                _one_of("rigid motion", self.motion, MOTIONS)
                if self.family is not None or self.mode is not None:
                    raise InputError("a rigid shoe coordinate has no family or mode")
            else:
                _one_of("shoe family", self.family, FAMILIES)
                if not isinstance(self.mode, (int, np.integer)) or self.mode < 1:
                    raise InputError(f"shoe mode {self.mode!r} must be an integer >= 1")
                if self.motion is not None:
                    raise InputError("a flexural shoe coordinate has no rigid motion")

    @property
    def label(self) -> str:
        """A short readable name, e.g. ``drum flexural S=2 sin``, ``leading symmetric 1``."""
        if self.component == "drum":
            return f"drum {self.kind} S={self.order} {self.phase}"
        if self.kind == "rigid":
            return f"{self.component} rigid {self.motion}"
        return f"{self.component} {self.family} {self.mode}"

    def matches(self, **fields) -> bool:
        """True when every given field equals this coordinate's (a field may be a tuple of options)."""
        for name, want in fields.items():
            have = getattr(self, name)
            if isinstance(want, (tuple, list, set, frozenset)):
                if have not in want:
                    return False
            elif have != want:
                return False
        return True


def _swap_shoe(component: str) -> str:
    return {"leading": "trailing", "trailing": "leading"}.get(component, component)


@dataclass(frozen=True)
class DofLayout:
    """An ordered tuple of distinct :class:`Dof` plus the basis choices they are read in.

    ``drum``: ``"extensible"`` or ``"inextensible"`` (an inextensible layout has only flexural
    drum coordinates of orders ≥ 2). ``shoe_field``: ``"radial"`` or ``"paper"`` (how a shoe's
    flexural Φ becomes u and v; module docstring).
    """

    dofs: tuple[Dof, ...]
    drum: str = "extensible"
    shoe_field: str = "radial"

    def __post_init__(self):
        object.__setattr__(self, "dofs", tuple(self.dofs))
        _one_of("drum", self.drum, DRUMS)
        _one_of("shoe field", self.shoe_field, SHOE_FIELDS)
        if not self.dofs:
            raise InputError("a layout needs at least one coordinate")
        for d in self.dofs:
            if not isinstance(d, Dof):
                raise InputError(f"layout entry {d!r} is not a Dof")
            if self.drum == "inextensible" and d.component == "drum" and (d.kind != "flexural" or d.order < 2):
                raise InputError(f"{d.label}: the inextensible drum has flexural orders >= 2 only")
        if len(set(self.dofs)) != len(self.dofs):
            raise InputError("a layout lists a coordinate twice")

    # ------------------------------------------------------------------ lookups

    def __len__(self) -> int:
        return len(self.dofs)

    def __iter__(self) -> Iterator[Dof]:
        return iter(self.dofs)

    def __getitem__(self, i: int) -> Dof:
        return self.dofs[i]

    @property
    def size(self) -> int:
        """n, the number of coordinates."""
        return len(self.dofs)

    def index(self, dof: Dof) -> int:
        """Position of ``dof`` in the layout; InputError if absent."""
        try:
            return self.dofs.index(dof)
        except ValueError:
            raise InputError(f"{dof.label} is not in this layout") from None

    def indices(self, **fields) -> np.ndarray:
        """Positions (int array, layout order) of the coordinates whose fields match, e.g.
        ``indices(component="leading")``, ``indices(component="drum", kind="flexural", order=2)``."""
        return np.array([i for i, d in enumerate(self.dofs) if d.matches(**fields)], dtype=int)

    def labels(self) -> list[str]:
        return [d.label for d in self.dofs]

    # ------------------------------------------------------------------ derived layouts

    def reordered(self, order: Iterable[int]) -> "DofLayout":
        """The same coordinates in the order ``order`` (a permutation of range(n))."""
        order = list(order)
        if sorted(order) != list(range(len(self))):
            raise InputError("reordered: not a permutation of the layout's coordinates")
        return replace(self, dofs=tuple(self.dofs[i] for i in order))

    def permutation_to(self, other: "DofLayout") -> np.ndarray:
        """p with ``other[i] == self[p[i]]``: a System of ``other`` is this one's ``[p][:, p]``."""
        if (other.drum, other.shoe_field) != (self.drum, self.shoe_field) or set(other) != set(self):
            raise InputError("permutation_to: the layouts hold different coordinates")
        return np.array([self.index(d) for d in other], dtype=int)

    def shoes_swapped(self) -> "DofLayout":
        """The layout with the labels leading and trailing exchanged (positions unchanged)."""
        return replace(self, dofs=tuple(replace(d, component=_swap_shoe(d.component)) for d in self.dofs))

    # ------------------------------------------------------------------ constructors

    @classmethod
    def paper(cls, S: int, *, family: str = "symmetric", mode: int = 1, shoe_field: str = "radial") -> "DofLayout":
        """The paper's 4 coordinates X = [q_ss, q_sp, q_d1, q_d2] for drum order S ≥ 2:
        trailing flexural, leading flexural (``family``, ``mode``), the inextensible drum's
        doublet (q_d1 the "sin" phase, q_d2 the "cos" phase, SPEC §3)."""
        return cls(
            (
                Dof("trailing", "flexural", family=family, mode=mode),
                Dof("leading", "flexural", family=family, mode=mode),
                Dof("drum", "flexural", order=int(S), phase="sin"),
                Dof("drum", "flexural", order=int(S), phase="cos"),
            ),
            drum="inextensible",
            shoe_field=shoe_field,
        )

    @classmethod
    def ritz(
        cls,
        drum_orders: Iterable[int] = range(0, 13),
        drum: str = "extensible",
        shoe_modes: Mapping[str, object] | None = None,
        *,
        shoe_field: str = "radial",
        shoes: Iterable[str] = ("trailing", "leading"),
    ) -> "DofLayout":
        """A Ritz layout (SPEC §10): shoes first (``shoes`` order; per shoe rigid x, y, rotation
        then symmetric 1…n, antisymmetric 1…n), then the drum by order (breathing; extensible:
        flexural sin, flexural cos, extensional sin, extensional cos).

        ``shoe_modes``: ``{"symmetric": n, "antisymmetric": n, "rigid": bool}`` (default
        1, 1, True). ``drum``: ``"extensible"`` (orders ≥ 0; S = 0 gives breathing, S = 1 the
        extensional pair) or ``"inextensible"`` (orders 0 and 1 are pure rigid motion, which the
        hub removes: they contribute no coordinate).
        """
        _one_of("drum", drum, DRUMS)
        modes = {"symmetric": 1, "antisymmetric": 1, "rigid": True}
        if shoe_modes is not None:
            unknown = set(shoe_modes) - set(modes)
            if unknown:
                raise InputError(f"shoe_modes: unknown keys {sorted(unknown)}; allowed: symmetric, antisymmetric, rigid")
            modes.update(shoe_modes)
        dofs: list[Dof] = []
        for name in shoes:
            _one_of("shoe", name, SHOES)
            if modes["rigid"]:
                dofs += [Dof(name, "rigid", motion=m) for m in MOTIONS]
            for fam in FAMILIES:
                dofs += [Dof(name, "flexural", family=fam, mode=n) for n in range(1, int(modes[fam]) + 1)]
        for S in drum_orders:
            S = int(S)
            if S < 0:
                raise InputError(f"drum order {S} must be >= 0")
            if drum == "inextensible":
                if S >= 2:
                    dofs += [Dof("drum", "flexural", order=S, phase=p) for p in PHASES]
            elif S == 0:
                dofs.append(Dof("drum", "breathing", order=0, phase="cos"))
            elif S == 1:
                dofs += [Dof("drum", "extensional", order=1, phase=p) for p in PHASES]
            else:
                dofs += [Dof("drum", k, order=S, phase=p) for k in ("flexural", "extensional") for p in PHASES]
        return cls(tuple(dofs), drum=drum, shoe_field=shoe_field)
