"""Brake parameters: TOML parameter files, the embedded reference brake, validation.

A parameter file is TOML in SI units (Pa, kg/m³, m, m², m⁴) with angles in degrees; every
``radius`` is the neutral-axis radius of that ring or shoe. ``brakegen params --show`` prints the
embedded reference brake (SPEC.md §8, ``brakegen/data/reference.toml``) as a commented file to
start from. Sections:

``[drum]``
    ``E``, ``rho`` and EITHER ``radius``, ``area``, ``inertia`` OR, for a rectangular ring,
    ``braking_radius``, ``wall``, ``length`` (then radius = braking_radius + wall/2,
    area = length·wall, inertia = length·wall³/12). Exactly one complete form.
``[shoe]``
    ``E``, ``rho``, ``radius``, ``area``, ``inertia``: defaults for both shoes.
``[leading]``, ``[trailing]``
    ``start``, ``arc`` (degrees) and optional overrides of the five ``[shoe]`` keys.
``[lining]``
    ``E``, ``thickness``, ``width``, ``contact_radius``.
``[model]``
    ``family``, ``order``, ``method``, ``drum_orders``, ``friction`` (required) and ``field``
    (default "radial"), ``rotation`` (default "forward"), ``damping`` (a table of modal damping
    ratios ``{drum, leading, trailing}``, each default 0).
    ``basis`` (default "paper"): "ritz" selects the whole-brake Ritz model, configured by the
    ``[model.ritz]`` table and the shoes' ``[leading.supports]`` / ``[trailing.supports]``
    (:mod:`brakegen.ritz_params`; with basis = "paper" written out both are validated but unused,
    without a basis line they are an error). With "ritz" the
    paper-only keys (family, order, method, drum_orders, field) are still required and validated
    but unused;
    ``damping`` damps each component in its own modes (:func:`brakegen.ritz_analysis.with_damping`).

Partial files — the policy. A file is a *complete description* of one brake; nothing is taken
from the reference brake. Every section is required, and every key in it except the documented
defaults of ``[model]`` (``field``, ``rotation``, ``damping`` and its entries). ``[shoe]`` may be
partial or absent only when both ``[leading]`` and ``[trailing]`` give the missing keys
themselves. Unknown sections and keys are errors, so a typo'd key is reported (with the nearest
valid name) instead of silently falling back to a default. Wrong types are errors: a string, a
boolean or a table where a number belongs, a float where an integer belongs (``model.order``,
``model.drum_orders``); integers are accepted where a float belongs.

Validation happens on load, before any computation: moduli, densities and dimensions positive and
finite; ``start`` finite in [-360°, 360°]; arcs 0° < arc < 360°; the two shoes must not overlap on
the drum (arcs taken modulo 360°, touching ends allowed); drum orders distinct integers ≥ 2; the
shoe order an integer ≥ 1; friction finite (any sign); damping ratios 0 ≤ ζ < 1. Every failure is
an :class:`~brakegen.errors.InputError` with one line naming the file, the dotted key and what is
allowed, e.g. ``brake.toml: lining.E = -3 must be a positive finite number (Pa)``.

Limits (also errors), far beyond any brake, so that every valid value keeps the computation
finite: moduli 1e-6 … 1e13 Pa, densities 1e-3 … 1e6 kg/m³, lengths 1e-6 … 1e3 m, areas 1e-12 … 1e6
m², second moments 1e-24 … 1e12 m⁴ (:data:`_LIMITS`); arcs ≥ :data:`MIN_ARC`; |friction| ≤
:data:`MAX_FRICTION`; ``model.order`` ≤ :data:`MAX_SHOE_ORDER`; at most :data:`MAX_DRUM_ORDERS`
drum orders, each ≤ :data:`MAX_DRUM_ORDER`; a file at most :data:`MAX_FILE_BYTES`. Values each
within their limits can still be absurd together (a drum 1e15 times heavier than the shoes):
:func:`brakegen.assembly.assemble` refuses those, naming the keys.

Plausibility (warnings, not errors — the model is defined there): :func:`plausibility` lists the
values outside the range of real drum brakes, each with the likely unit slip ("an arc in
radians?", "a modulus in MPa?"), and a shoe radius above the drum's braking radius or a contact
radius neither the braking radius nor between shoes and drum; :func:`load` issues each as a
:class:`~brakegen.errors.PlausibilityWarning` (the command line prints them one a line).

Friction sign convention (SPEC.md §1): with ``rotation = "forward"`` the drum turns toward −φ and
the friction force μR acts on the drum along +v and on the shoe along −v. ``"reverse"`` is exactly
μ → −μ; :attr:`Model.signed_friction` is the μ the equations of motion use. A negative
``friction`` is allowed and means the same as the opposite rotation.

Python API: :func:`load`, :func:`reference`, :func:`plausibility`, :func:`value_warning`, the frozen dataclasses :class:`Brake`, :class:`Ring`,
:class:`Shoe`, :class:`Lining`, :class:`Model`, :class:`Damping`, :meth:`Brake.with_value` (a
validated copy with one dotted key changed, for sweeps) and :data:`SWEEPABLE_KEYS`.
"""

from __future__ import annotations

import collections
import difflib
import functools
import json
import math
import numbers
import tomllib
import warnings
from dataclasses import dataclass, field
from importlib import resources
from os import PathLike
from typing import Any

from brakegen.errors import InputError, PlausibilityWarning
from brakegen.ritz_params import RitzModel, check_ritz, check_supports

__all__ = [
    "Brake",
    "Damping",
    "Lining",
    "Model",
    "Ring",
    "Shoe",
    "SWEEPABLE_KEYS",
    "SUPPORT_KEYS",
    "KEY_ALIASES",
    "load",
    "plausibility",
    "reference",
    "value_warning",
    "reference_text",
]

#: How the embedded reference brake is named in messages and in ``Brake.source``.
REFERENCE_SOURCE = "reference brake"


# --------------------------------------------------------------------------------------------
# The resolved parameters
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Ring:
    """The drum: a thin inextensible ring flexing in its plane.

    ``E`` Pa, ``rho`` kg/m³, ``radius`` m (neutral radius l_d), ``area`` m², ``inertia`` m⁴
    (in-plane second moment). For a drum given in the rectangular form, ``braking_radius``,
    ``wall`` and ``length`` (m) are the values from the file and radius/area/inertia are derived
    from them; for the explicit form they are ``None``.
    """

    E: float
    rho: float
    radius: float
    area: float
    inertia: float
    braking_radius: float | None = None
    wall: float | None = None
    length: float | None = None

    @property
    def form(self) -> str:
        """``"rectangular"`` (braking_radius, wall, length) or ``"explicit"`` (radius, area, inertia)."""
        return "explicit" if self.wall is None else "rectangular"


@dataclass(frozen=True)
class Shoe:
    """One shoe: a free-free circular curved beam on drum angles ``start … start + arc``.

    ``E`` Pa, ``rho`` kg/m³, ``radius`` m (neutral radius l), ``area`` m², ``inertia`` m⁴,
    ``start`` and ``arc`` in degrees as in the file. The radian properties follow the team
    convention: half arc h = arc/2 and arc middle P = start + h (not wrapped into [0, 2π)).
    """

    E: float
    rho: float
    radius: float
    area: float
    inertia: float
    start: float
    arc: float

    @property
    def start_rad(self) -> float:
        """Drum angle of the first end, rad."""
        return math.radians(self.start)

    @property
    def arc_rad(self) -> float:
        """Opening angle g, rad."""
        return math.radians(self.arc)

    @property
    def half_arc(self) -> float:
        """Half opening angle h = g/2, rad."""
        return math.radians(self.arc) / 2.0

    @property
    def mid(self) -> float:
        """Drum angle of the arc middle P = start + h, rad."""
        return math.radians(self.start + self.arc / 2.0)

    @property
    def end(self) -> float:
        """Drum angle of the second end, start + arc, degrees."""
        return self.start + self.arc


@dataclass(frozen=True)
class Lining:
    """The Winkler lining: ``E`` Pa, ``thickness`` h_l m, ``width`` b_l m, ``contact_radius`` r_c m."""

    E: float
    thickness: float
    width: float
    contact_radius: float

    @property
    def stiffness(self) -> float:
        """L = E_l · b_l · r_c / h_l: N per metre of relative radial displacement, per radian of arc."""
        return self.E * self.width * self.contact_radius / self.thickness


@dataclass(frozen=True)
class Damping:
    """Modal damping ratios ζ (dimensionless, 0 ≤ ζ < 1) of the drum mode and of each shoe mode."""

    drum: float = 0.0
    leading: float = 0.0
    trailing: float = 0.0


@dataclass(frozen=True)
class Model:
    """Modelling choices.

    ``field``: shoe kinematics, "radial" (u = Φ) or "paper" (v = Φ, u = −Φ'), SPEC §4.
    ``family``: "symmetric" or "antisymmetric" shoe mode; ``order``: its order (integer ≥ 1).
    ``method``: characteristic values, "exact", "improved" or "okamura".
    ``drum_orders``: the drum orders S (distinct integers ≥ 2, in file order).
    ``friction``: Coulomb μ as written in the file (any finite number).
    ``rotation``: "forward" or "reverse" (reverse is μ → −μ; see :attr:`signed_friction`).
    ``damping``: modal damping ratios (:class:`Damping`).
    ``basis``: "paper" (the per-order 4-DOF model) or "ritz" (the whole-brake Ritz model, SPEC
    §10); ``ritz``: its :class:`~brakegen.ritz_params.RitzModel` (None for "paper"). With "ritz"
    the paper-only keys (family, order, method, drum_orders, field) are still validated but unused.
    """

    field: str
    family: str
    order: int
    method: str
    drum_orders: tuple[int, ...]
    friction: float
    rotation: str
    damping: Damping
    basis: str = "paper"
    ritz: RitzModel | None = None

    @property
    def rotation_sign(self) -> float:
        """+1 for forward rotation, −1 for reverse: the factor that turns a friction coefficient
        as configured into the μ of the equations of motion (reversing the drum is μ → −μ)."""
        return 1.0 if self.rotation == "forward" else -1.0

    @property
    def signed_friction(self) -> float:
        """The μ of the equations of motion: ``friction`` for forward rotation, −``friction`` for reverse."""
        return self.rotation_sign * self.friction

    @property
    def friction_direction(self) -> float:
        """±1: the sign of μ in which onsets are searched — that of :attr:`signed_friction`
        (the rotation's sign when friction is 0). ``friction = -0.4`` forward and
        ``friction = 0.4`` reverse are the same brake and search the same direction."""
        mu = self.signed_friction
        return self.rotation_sign if mu == 0 else math.copysign(1.0, mu)


@dataclass(frozen=True)
class Brake:
    """A validated brake: drum, the two shoes, the lining and the model choices.

    ``source`` names where it came from (a file path or "reference brake"); it does not take
    part in equality. Build one with :func:`load` or :func:`reference`; change one key with
    :meth:`with_value`.
    """

    drum: Ring
    leading: Shoe
    trailing: Shoe
    lining: Lining
    model: Model
    source: str = field(default=REFERENCE_SOURCE, compare=False)
    # The document as read (nested dicts of TOML values): with_value edits it and re-validates,
    # so "shoe.E changes both shoes unless they override it" falls out of the same resolution.
    _doc: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def shoes(self) -> tuple[Shoe, Shoe]:
        """(trailing, leading): the order of the generalised coordinates X = [q_ss, q_sp, …]."""
        return (self.trailing, self.leading)

    def with_value(self, key: str, value: Any) -> "Brake":
        """A validated copy with one dotted TOML key changed, e.g. ``("lining.E", 5e8)``.

        ``key`` is any key of the schema (``"leading.arc"``, ``"model.damping.drum"``,
        ``"model.method"``…) or an alias of :data:`KEY_ALIASES` (``"friction"``). Numbers are
        in the file's units (degrees for angles); ``model.order`` also takes an integral float
        (2.0), unlike the file. ``shoe.*`` changes both shoes except where
        ``[leading]``/``[trailing]`` override that key. The drum keys must match the drum's
        form: a rectangular drum's radius/area/inertia are derived (vary braking_radius, wall or
        length), an explicit drum has no wall. Raises :class:`InputError` (one line naming the
        key) for an unknown key or a value the file would not allow.
        """
        key = KEY_ALIASES.get(key, key)
        path = _split_key(key)
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            # NumPy scalars become plain Python numbers so validation sees TOML-like types.
            value = int(value) if isinstance(value, numbers.Integral) else float(value)
            # Sweeps hand every value over as a float: an integral float is fine for an integer
            # key here (the file itself stays strict: `order = 1.0` there is an error).
            if key == "model.order" and isinstance(value, float) and value.is_integer():
                value = int(value)
        # Tables are copied down to the edited one; leaves are immutable or replaced, never mutated.
        doc = {k: ({kk: (dict(vv) if isinstance(vv, dict) else vv) for kk, vv in v.items()} if isinstance(v, dict) else v)
               for k, v in self._doc.items()}
        if path[0] == "drum" and path[1] in _DRUM_EXPLICIT + _DRUM_RECTANGULAR:
            drum = doc["drum"]
            mine, other = (
                (_DRUM_EXPLICIT, _DRUM_RECTANGULAR) if path[1] in _DRUM_EXPLICIT else (_DRUM_RECTANGULAR, _DRUM_EXPLICIT)
            )
            if any(k in drum for k in other):
                raise InputError(
                    f"{key} cannot be changed: this drum is given by "
                    f"{', '.join('drum.' + k for k in other)}"
                    + (" (radius, area and inertia are derived from them)" if other is _DRUM_RECTANGULAR else "")
                )
        if len(path) == 4 and isinstance(doc.get(path[0], {}).get("supports"), dict):  # a support spring
            doc[path[0]]["supports"] = {e: (dict(v) if isinstance(v, dict) else v)
                                        for e, v in doc[path[0]]["supports"].items()}
        target = doc
        for part in path[:-1]:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):  # pragma: no cover - a validated doc has tables here
                raise InputError(f"{key}: {part} is not a table")
        target[path[-1]] = value
        return _build(doc, source=self.source, prefix="")

    def value(self, key: str) -> Any:
        """The current value of a dotted key (alias allowed), as resolved (``leading.E`` is the
        leading shoe's modulus whether it comes from [leading] or [shoe])."""
        key = KEY_ALIASES.get(key, key)
        path = _split_key(key)
        section = path[0]
        if len(path) == 4:  # a support spring (SUPPORT_KEYS); absent: 0, a free end
            springs = self._doc.get(section, {}).get("supports", {}).get(path[2], {})
            return float(springs.get(path[3], 0.0)) if isinstance(springs, dict) else 0.0
        if section in ("leading", "trailing"):
            return getattr(getattr(self, section), path[1])
        if section == "shoe":
            if path[1] not in self._doc.get("shoe", {}):
                raise InputError(f"{key} is not given in this brake (both shoes override it)")
            return self._doc["shoe"][path[1]]
        if section == "drum":
            out = getattr(self.drum, path[1])
            if out is None:
                raise InputError(f"{key} is not defined: this drum is given by radius, area, inertia")
            return out
        if section == "lining":
            return getattr(self.lining, path[1])
        if len(path) == 3:
            return getattr(self.model.damping, path[2])
        return getattr(self.model, path[1])

    def to_dict(self) -> dict:
        """The resolved parameters as plain JSON-able data (SI, degrees and radians), the
        schema of ``brakegen params --json`` (documented there)."""

        def shoe(s: Shoe) -> dict:
            return {
                "E": s.E, "rho": s.rho, "radius": s.radius, "area": s.area, "inertia": s.inertia,
                "start": s.start, "arc": s.arc,
                "start_rad": s.start_rad, "arc_rad": s.arc_rad, "half_arc": s.half_arc, "mid": s.mid,
            }

        d, ln, m = self.drum, self.lining, self.model
        return {
            "source": self.source,
            "drum": {
                "form": d.form, "E": d.E, "rho": d.rho,
                "radius": d.radius, "area": d.area, "inertia": d.inertia,
                "braking_radius": d.braking_radius, "wall": d.wall, "length": d.length,
            },
            "leading": shoe(self.leading),
            "trailing": shoe(self.trailing),
            "lining": {
                "E": ln.E, "thickness": ln.thickness, "width": ln.width,
                "contact_radius": ln.contact_radius, "stiffness": ln.stiffness,
            },
            "model": {
                "field": m.field, "family": m.family, "order": m.order, "method": m.method,
                "drum_orders": list(m.drum_orders), "friction": m.friction, "rotation": m.rotation,
                "signed_friction": m.signed_friction,
                "damping": {"drum": m.damping.drum, "leading": m.damping.leading, "trailing": m.damping.trailing},
                # basis and ritz only for a Ritz brake: a paper brake's JSON is as before
                **({"basis": m.basis, "ritz": {
                    "drum_orders": list(m.ritz.drum_orders), "drum": m.ritz.drum,
                    "shoe_modes": m.ritz.shoe_modes, "friction_at": m.ritz.friction_at,
                    "f_max": m.ritz.f_max, "supports": m.ritz.supports_dict,
                }} if m.ritz is not None else {}),
            },
        }

    def to_toml(self) -> str:
        """This brake as a parameter file (no comments; the drum in the form it was given in;
        shoe overrides kept). ``load`` of the text gives an equal Brake."""
        lines = [f"# brakegen parameter file (from {self.source}); SI units, angles in degrees"]
        for section in _SECTIONS:
            table = self._doc.get(section)
            if table is None:
                continue
            lines.append("")
            lines.append(f"[{section}]")
            for key in _SCHEMA[section]:
                if key in table:
                    lines.append(f"{key} = {_toml_value(table[key])}")
        return "\n".join(lines) + "\n"

    def summary(self) -> str:
        """One line: drum, shoes, lining stiffness, friction, drum orders."""
        d, lead, trail, m = self.drum, self.leading, self.trailing, self.model
        return (
            f"drum l_d = {d.radius:.6g} m, E = {d.E:.4g} Pa; "
            f"leading {lead.start:g}°+{lead.arc:g}°, trailing {trail.start:g}°+{trail.arc:g}°; "
            f"L = {self.lining.stiffness:.4g} N/m/rad; "
            f"μ = {m.friction:g} ({m.rotation}); {m.field}, {m.family} order {m.order}, {m.method}; "
            f"S = {', '.join(map(str, m.drum_orders))}"
        )


# --------------------------------------------------------------------------------------------
# The schema: one table drives validation, messages, SWEEPABLE_KEYS and to_toml
# --------------------------------------------------------------------------------------------

# kind → the phrase after "must be" in messages.
_ALLOWED = {
    "positive": "a positive finite number",
    "start": "a finite number of degrees in [-360, 360]",
    "arc": "a number of degrees with 0 < arc < 360",
    "finite": "a finite number",
    "order": "an integer >= 1",
    "orders": "a non-empty list of distinct integers >= 2 (e.g. [2, 3, 4, 5])",
    "ratio": "a number with 0 <= ratio < 1 (modal damping ratio)",
    "damping": "a table { drum = ζ, leading = ζ, trailing = ζ } of damping ratios 0 <= ζ < 1",
}

# Hard limits (errors), per unit of a "positive" key. They are far wider than any brake (the
# plausible ranges below only warn) and exist so that every value that passes validation keeps
# the computation finite: products such as E·I/(ρ·A·l⁴), the rectangular drum's wall³ and the
# kernels' powers of the radii overflow or underflow to 0 (a singular mass matrix) beyond them.
# tests/test_params.py runs modes and stability with each key at each limit.
_LIMITS = {
    "Pa": (1e-6, 1e13),
    "kg/m³": (1e-3, 1e6),
    "m": (1e-6, 1e3),
    "m²": (1e-12, 1e6),
    "m⁴": (1e-24, 1e12),
}
#: Narrowest shoe arc, degrees: λ1 ≈ 2.4/h grows without bound as the arc closes, and its powers
#: overflow for arcs near 1e-300°.
MIN_ARC = 1e-3
#: |friction| limit (μ; a value of 38 is legal but warned about, 1e308 overflows μ·L).
MAX_FRICTION = 1e3
#: Largest shoe mode order (the characteristic values and kernels are tested up to it).
MAX_SHOE_ORDER = 100
#: Largest drum order S, and the most drum orders one brake may list.
MAX_DRUM_ORDER = 1000
MAX_DRUM_ORDERS = 100

_SHOE_KEYS = {
    "E": ("positive", "Pa"),
    "rho": ("positive", "kg/m³"),
    "radius": ("positive", "m"),
    "area": ("positive", "m²"),
    "inertia": ("positive", "m⁴"),
}
_PLACED_SHOE = {"start": ("start", "deg"), "arc": ("arc", "deg"), **_SHOE_KEYS}
_CHOICES = {
    "field": ("radial", "paper"),
    "family": ("symmetric", "antisymmetric"),
    "method": ("exact", "improved", "okamura"),
    "rotation": ("forward", "reverse"),
    "basis": ("paper", "ritz"),
}

_SCHEMA: dict[str, dict[str, tuple[str, str]]] = {
    "drum": {
        "E": ("positive", "Pa"),
        "rho": ("positive", "kg/m³"),
        "radius": ("positive", "m"),
        "area": ("positive", "m²"),
        "inertia": ("positive", "m⁴"),
        "braking_radius": ("positive", "m"),
        "wall": ("positive", "m"),
        "length": ("positive", "m"),
    },
    "shoe": dict(_SHOE_KEYS),
    "leading": {**_PLACED_SHOE, "supports": ("supports", "")},
    "trailing": {**_PLACED_SHOE, "supports": ("supports", "")},
    "lining": {
        "E": ("positive", "Pa"),
        "thickness": ("positive", "m"),
        "width": ("positive", "m"),
        "contact_radius": ("positive", "m"),
    },
    "model": {
        "field": ("choice", ""),
        "family": ("choice", ""),
        "order": ("order", ""),
        "method": ("choice", ""),
        "drum_orders": ("orders", ""),
        "friction": ("finite", ""),
        "rotation": ("choice", ""),
        "damping": ("damping", ""),
        "basis": ("choice", ""),
        "ritz": ("ritz", ""),
    },
}
_SECTIONS = tuple(_SCHEMA)
# Keys that are tables of the Ritz model, not values: not sweepable, not read by Brake.value.
_TABLE_KINDS = ("damping", "ritz", "supports")
_DAMPING_KEYS = ("drum", "leading", "trailing")
_DRUM_EXPLICIT = ("radius", "area", "inertia")
_DRUM_RECTANGULAR = ("braking_radius", "wall", "length")
_MODEL_DEFAULTS = {"field": "radial", "rotation": "forward"}

#: Short names accepted by :meth:`Brake.with_value` (and so by ``sweep --vary``).
KEY_ALIASES = {"friction": "model.friction"}

#: The numeric keys :meth:`Brake.with_value` accepts (plus the aliases of :data:`KEY_ALIASES`).
SWEEPABLE_KEYS: tuple[str, ...] = tuple(
    [f"{s}.{k}" for s in ("drum", "shoe", "leading", "trailing", "lining") for k in _SCHEMA[s]
     if _SCHEMA[s][k][0] not in _TABLE_KINDS]
    + ["model.order", "model.friction"]
    + [f"model.damping.{k}" for k in _DAMPING_KEYS]
)


#: The Ritz model's support springs as dotted keys, ``<shoe>.supports.<end>.<direction>`` (N/m;
#: an entry absent from ``[<shoe>.supports]`` is 0, a free end): :meth:`Brake.value` and
#: :meth:`Brake.with_value` read and edit them (a Ritz-model sweep axis or sensitivity key; not
#: in :data:`SWEEPABLE_KEYS`, which the paper model's batched paths also take).
SUPPORT_KEYS: tuple[str, ...] = tuple(f"{s}.supports.{e}.{d}" for s in ("leading", "trailing")
                                      for e in ("start", "end") for d in ("radial", "tangential"))


def _split_key(key: str) -> tuple[str, ...]:
    """Validate a dotted key against the schema; return its parts."""
    if not isinstance(key, str):
        raise InputError(f"parameter key {key!r} must be a dotted string such as lining.E")
    parts = tuple(key.split("."))
    if key in SUPPORT_KEYS:
        return parts
    if parts[0] in _SCHEMA:
        keys = _SCHEMA[parts[0]]
        if len(parts) == 2 and parts[1] in keys and keys[parts[1]][0] not in _TABLE_KINDS:
            return parts
        if parts[:2] == ("model", "damping") and len(parts) == 3 and parts[2] in _DAMPING_KEYS:
            return parts
    every = [f"{s}.{k}" for s in _SECTIONS for k in _SCHEMA[s] if _SCHEMA[s][k][0] not in _TABLE_KINDS]
    every += [f"model.damping.{k}" for k in _DAMPING_KEYS] + list(KEY_ALIASES)
    raise InputError(f"unknown parameter {key}{_did_you_mean(key, every)} (e.g. lining.E, leading.arc, friction)")


# --------------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    """TOML text of a value (also used to quote the offending value in messages)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, float):
        return repr(value)  # 'inf', 'nan', '1e-08', '110000000000.0' are all valid TOML
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return str(value)  # dates and times


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return "a date/time"


def _did_you_mean(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    if not close:
        close = [c for c in choices if c.lower() == word.lower()]
    return f"; did you mean {close[0]}?" if close else ""


def _bad(prefix: str, key: str, value: Any, allowed: str, unit: str = "", note: str = "",
         tail: str = "") -> InputError:
    shown = _toml_value(value)
    if len(shown) > 60:
        shown = shown[:57] + "..."
    kind = f" ({_type_name(value)})" if note == "type" else ""
    units = f" ({unit})" if unit and unit != "deg" else ""
    return InputError(f"{prefix}{key} = {shown}{kind} must be {allowed}{units}{tail}")


# --------------------------------------------------------------------------------------------
# Validation of single values
# --------------------------------------------------------------------------------------------


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check(prefix: str, key: str, value: Any, kind: str, unit: str) -> Any:
    """Return the normalised value or raise the one-line InputError."""
    if kind == "choice":
        name = key.rsplit(".", 1)[-1]
        choices = _CHOICES[name]
        allowed = "one of " + ", ".join(f'"{c}"' for c in choices)
        if not isinstance(value, str):
            raise _bad(prefix, key, value, allowed, note="type")
        if value not in choices:
            raise InputError(f"{prefix}{key} = {_toml_value(value)} must be {allowed}{_did_you_mean(value, choices)}")
        return value
    if kind == "order":
        if not isinstance(value, int) or isinstance(value, bool):
            raise _bad(prefix, key, value, _ALLOWED[kind], note="type")
        if not 1 <= value <= MAX_SHOE_ORDER:
            raise _bad(prefix, key, value, f"an integer >= 1 and <= {MAX_SHOE_ORDER}")
        return value
    if kind == "orders":
        allowed = _ALLOWED[kind]
        if not isinstance(value, list):
            raise _bad(prefix, key, value, allowed, note="type")
        if not value:
            raise _bad(prefix, key, value, allowed)
        if len(value) > MAX_DRUM_ORDERS:
            raise InputError(
                f"{prefix}{key} lists {len(value)} drum orders; at most {MAX_DRUM_ORDERS} are allowed"
            )
        for item in value:
            if not isinstance(item, int) or isinstance(item, bool):
                raise InputError(
                    f"{prefix}{key} = {_toml_value(value)}: {_toml_value(item)} ({_type_name(item)}) "
                    f"is not an integer; {key} must be {allowed}"
                )
            if item < 2:
                raise InputError(
                    f"{prefix}{key} = {_toml_value(value)}: {item} is below 2 (S = 0, 1 are rigid-body "
                    f"motions); {key} must be {allowed}"
                )
            if item > MAX_DRUM_ORDER:
                raise InputError(
                    f"{prefix}{key} = {_toml_value(value)}: {item} is above {MAX_DRUM_ORDER}; "
                    f"{key} must be {allowed}, each at most {MAX_DRUM_ORDER}"
                )
        counts = collections.Counter(value)  # O(n): list.count per item was quadratic
        duplicates = sorted(s for s, n in counts.items() if n > 1)
        if duplicates:
            raise InputError(
                f"{prefix}{key} = {_toml_value(value)}: {', '.join(map(str, duplicates))} "
                f"listed more than once; {key} must be {allowed}"
            )
        return tuple(value)
    if kind == "ritz":
        return check_ritz(prefix, value)
    if kind == "supports":
        return check_supports(prefix, key.split(".")[0], value)
    if kind == "damping":
        if not isinstance(value, dict):
            raise _bad(prefix, key, value, _ALLOWED[kind], note="type")
        for sub in value:
            if sub not in _DAMPING_KEYS:
                raise InputError(
                    f"{prefix}unknown key {key}.{sub}{_did_you_mean(sub, _DAMPING_KEYS)} "
                    f"(allowed: {', '.join(_DAMPING_KEYS)})"
                )
        return Damping(**{sub: _check(prefix, f"{key}.{sub}", v, "ratio", "") for sub, v in value.items()})
    # numeric kinds
    allowed = _ALLOWED[kind]
    if not _is_number(value):
        raise _bad(prefix, key, value, allowed, unit, note="type")
    x = float(value)
    ok = math.isfinite(x) and {
        "positive": lambda: x > 0.0,
        "start": lambda: -360.0 <= x <= 360.0,
        "arc": lambda: 0.0 < x < 360.0,
        "finite": lambda: True,
        "ratio": lambda: 0.0 <= x < 1.0,
    }[kind]()
    if not ok:
        raise _bad(prefix, key, value, allowed, unit)
    if kind == "positive" and unit in _LIMITS:
        lo, hi = _LIMITS[unit]
        if not lo <= x <= hi:
            raise _bad(prefix, key, value, f"between {lo:g} and {hi:g}", unit,
                       tail="; outside that range the computation over- or underflows")
    if kind == "arc" and x < MIN_ARC:
        raise _bad(prefix, key, value, f"at least {MIN_ARC:g} degrees (and below 360)",
                   tail="; narrower arcs overflow the characteristic values")
    if kind == "finite" and abs(x) > MAX_FRICTION:
        raise _bad(prefix, key, value, f"a finite number with |μ| <= {MAX_FRICTION:g}",
                   tail="; larger values overflow the computation")
    return x


# --------------------------------------------------------------------------------------------
# Building a Brake from a document
# --------------------------------------------------------------------------------------------


def _overlap_degrees(a_start: float, a_arc: float, b_start: float, b_arc: float) -> bool:
    """Whether two arcs [start, start + arc] on the circle share more than an end point."""
    if a_arc + b_arc > 360.0 + 1e-9:
        return True
    # Offset of b's start from a's start, in [0, 360); b must start after a ends and end before
    # a starts again. The tolerance lets ends that touch up to round-off count as touching.
    d = (b_start - a_start) % 360.0
    tol = 1e-9
    return not (d >= a_arc - tol and d + b_arc <= 360.0 + tol)


def _build(doc: dict, source: str, prefix: str) -> Brake:
    """Validate a TOML document (nested dicts) and resolve it into a Brake."""
    if not isinstance(doc, dict):  # pragma: no cover - tomllib always returns a table
        raise InputError(f"{prefix}a parameter file must be a TOML table")

    # 1. Unknown sections and keys first: a typo is reported as such, not as a missing key.
    for name, table in doc.items():
        if name not in _SCHEMA:
            if isinstance(table, dict):
                raise InputError(
                    f"{prefix}unknown section [{name}]{_did_you_mean(name, _SECTIONS)} "
                    f"(allowed: {', '.join('[' + s + ']' for s in _SECTIONS)})"
                )
            hint = [f"{s}.{name}" for s in _SECTIONS if name in _SCHEMA[s]]
            where = f"; did you mean {hint[0]} (key {name} in section [{hint[0].split('.')[0]}])?" if hint else ""
            raise InputError(f"{prefix}unknown top-level key {name}{where} (every key belongs in a section)")
        if not isinstance(table, dict):
            raise InputError(
                f"{prefix}{name} = {_toml_value(table)} ({_type_name(table)}) must be a section [{name}]"
            )
        for key in table:
            if key not in _SCHEMA[name]:
                raise InputError(
                    f"{prefix}unknown key {name}.{key}{_did_you_mean(key, _SCHEMA[name])} "
                    f"(allowed in [{name}]: {', '.join(_SCHEMA[name])})"
                )

    # 2. Missing sections.
    for name in _SECTIONS:
        if name not in doc and name != "shoe":
            raise InputError(
                f"{prefix}missing section [{name}]: a parameter file describes the whole brake, "
                f"[drum], [leading], [trailing], [lining] and [model] are required "
                f"(`brakegen params --show` prints a complete file)"
            )

    # 3. Values, section by section in schema order.
    values: dict[str, dict[str, Any]] = {}
    for name in _SECTIONS:
        table = doc.get(name, {})
        values[name] = {
            key: _check(prefix, f"{name}.{key}", table[key], kind, unit)
            for key, (kind, unit) in _SCHEMA[name].items()
            if key in table
        }

    # 4. Completeness and the drum's two forms.
    d = values["drum"]
    for key in ("E", "rho"):
        if key not in d:
            raise InputError(f"{prefix}missing key drum.{key} ({_SCHEMA['drum'][key][1]})")
    explicit = [k for k in _DRUM_EXPLICIT if k in d]
    rectangular = [k for k in _DRUM_RECTANGULAR if k in d]
    forms = (
        "either radius, area, inertia (neutral radius, m; m²; m⁴) or braking_radius, wall, length "
        "(rectangular ring, m)"
    )
    if explicit and rectangular:
        raise InputError(
            f"{prefix}drum.{explicit[0]} and drum.{rectangular[0]} both given: [drum] takes {forms}, not both"
        )
    if not explicit and not rectangular:
        raise InputError(f"{prefix}missing drum cross-section: [drum] takes {forms}")
    given = explicit or rectangular
    needed = _DRUM_EXPLICIT if explicit else _DRUM_RECTANGULAR
    missing = [k for k in needed if k not in d]
    if missing:
        raise InputError(
            f"{prefix}missing key drum.{missing[0]}: drum.{given[0]} selects the form "
            f"{', '.join(needed)}, which needs all three ([drum] takes {forms})"
        )
    if rectangular:
        drum = Ring(
            E=d["E"], rho=d["rho"],
            radius=d["braking_radius"] + d["wall"] / 2.0,
            area=d["length"] * d["wall"],
            inertia=d["length"] * d["wall"] ** 3 / 12.0,
            braking_radius=d["braking_radius"], wall=d["wall"], length=d["length"],
        )
    else:
        drum = Ring(E=d["E"], rho=d["rho"], radius=d["radius"], area=d["area"], inertia=d["inertia"])

    shoes = {}
    for name in ("leading", "trailing"):
        s = values[name]
        for key in ("start", "arc"):
            if key not in s:
                raise InputError(f"{prefix}missing key {name}.{key} (degrees)")
        props = {}
        for key, (_, unit) in _SHOE_KEYS.items():
            if key in s:
                props[key] = s[key]
            elif key in values["shoe"]:
                props[key] = values["shoe"][key]
            else:
                raise InputError(
                    f"{prefix}missing key shoe.{key} ({unit}): give it in [shoe] for both shoes "
                    f"or as {name}.{key}"
                )
        shoes[name] = Shoe(start=s["start"], arc=s["arc"], **props)

    lead, trail = shoes["leading"], shoes["trailing"]
    if _overlap_degrees(lead.start, lead.arc, trail.start, trail.arc):
        raise InputError(
            f"{prefix}leading.start/arc and trailing.start/arc: the shoes overlap on the drum "
            f"(leading {lead.start:g}°…{lead.end:g}°, trailing {trail.start:g}°…{trail.end:g}°); "
            f"they must not overlap (angles modulo 360°, touching ends allowed)"
        )

    ln = values["lining"]
    for key in _SCHEMA["lining"]:
        if key not in ln:
            raise InputError(f"{prefix}missing key lining.{key} ({_SCHEMA['lining'][key][1]})")
    lining = Lining(**ln)

    m = values["model"]
    for key in ("family", "order", "method", "drum_orders", "friction"):
        if key not in m:
            raise InputError(f"{prefix}missing key model.{key}")
    basis = m.get("basis", "paper")
    supports = values["leading"].get("supports", ()) + values["trailing"].get("supports", ())
    ritz = None
    if basis == "paper":
        # Ritz settings with basis = "paper" *written* are validated, then unused (as the
        # paper-only keys are under "ritz"): switching the basis is a one-line edit. Without a
        # basis line they are an error — a forgotten basis = "ritz" must not silently give
        # the paper model.
        if "basis" not in m:
            given = "[model.ritz]" if "ritz" in m else next(
                (f"[{n}.supports]" for n in ("leading", "trailing") if "supports" in values[n]), None)
            if given is not None:
                raise InputError(f'{prefix}{given} given without model.basis: write basis = "ritz" to use '
                                 f'it (or basis = "paper" to keep the paper model)')
        if "ritz" in m:
            RitzModel(**m["ritz"], supports=supports)
    else:
        if "ritz" not in m:
            raise InputError(f'{prefix}missing section [model.ritz]: model.basis = "ritz" needs its basis '
                             f'(drum_orders or drum_max_order)')
        ritz = RitzModel(**m["ritz"], supports=supports)
    model = Model(
        field=m.get("field", _MODEL_DEFAULTS["field"]),
        family=m["family"],
        order=m["order"],
        method=m["method"],
        drum_orders=m["drum_orders"],
        friction=m["friction"],
        rotation=m.get("rotation", _MODEL_DEFAULTS["rotation"]),
        damping=m.get("damping", Damping()),
        basis=basis,
        ritz=ritz,
    )
    _check_wide_arcs(prefix, lead, trail, model)
    return Brake(drum=drum, leading=lead, trailing=trail, lining=lining, model=model, source=source, _doc=doc)


def _check_wide_arcs(prefix: str, lead, trail, model) -> None:
    """An arc on which a shoe mode the model uses has no real λ3 (exact method: symmetric order
    1 above 254.56°, SPEC §2) is refused here, naming the arc, not later by the solver."""
    if model.method != "exact":
        return
    from brakegen.shoe import _real_lam3_limit

    if model.ritz is not None and model.basis == "ritz":
        used = [(fam, 1, f"model.ritz.shoe_modes.{fam} = 0") for fam in ("symmetric", "antisymmetric")
                if getattr(model.ritz, fam) >= 1]
    else:
        used = [(model.family, model.order, None)]
    for name, shoe in (("leading", lead), ("trailing", trail)):
        for fam, order, way in used:
            limit = math.degrees(_real_lam3_limit(order, fam))
            if shoe.arc >= limit:
                raise InputError(
                    f"{prefix}{name}.arc = {shoe.arc:g}: the exact {fam} shoe mode of order {order} needs arc < "
                    f"{math.floor(limit * 1000) / 1000:.3f}° (above it λ3 is imaginary, SPEC §2); use a narrower arc, "
                    f'model.method = "improved"' + (f" or {way}" if way else ""))


# --------------------------------------------------------------------------------------------
# Plausibility: legal values that are probably a slip (warnings, never errors)
# --------------------------------------------------------------------------------------------

# field name (or dotted key) → (lo, hi, unit, slips): the range a drum brake's value lies in,
# and unit slips as (factor, hint): a value whose value·factor falls inside the range was probably
# written in that unit. Ranges are generous (from bicycle to truck brakes); see plausibility().
_STEEL_IRON = (1e10, 5e11, "Pa", ((1e9, "a modulus in GPa?"), (1e6, "a modulus in MPa?")))
_LENGTH_SLIPS = ((1e-3, "a length in mm?"), (1e-2, "a length in cm?"))
_PLAUSIBLE: dict[str, tuple[float, float, str, tuple]] = {
    "drum.E": _STEEL_IRON,
    "shoe.E": _STEEL_IRON,
    "lining.E": (1e7, 1e10, "Pa", ((1e6, "a modulus in MPa?"), (1e9, "a modulus in GPa?"), (1e3, "a modulus in kPa?"))),
    "rho": (1000.0, 25000.0, "kg/m³", ((1e3, "a density in g/cm³?"),)),
    "radius": (0.03, 1.0, "m", _LENGTH_SLIPS),
    "braking_radius": (0.03, 1.0, "m", _LENGTH_SLIPS),
    "contact_radius": (0.03, 1.0, "m", _LENGTH_SLIPS),
    "wall": (0.002, 0.1, "m", _LENGTH_SLIPS),
    "length": (0.01, 0.5, "m", _LENGTH_SLIPS),
    "thickness": (0.001, 0.05, "m", _LENGTH_SLIPS),
    "width": (0.01, 0.5, "m", _LENGTH_SLIPS),
    "area": (1e-5, 0.05, "m²", ((1e-6, "an area in mm²?"), (1e-4, "an area in cm²?"))),
    "inertia": (1e-12, 1e-4, "m⁴", ((1e-12, "a second moment in mm⁴?"), (1e-8, "a second moment in cm⁴?"))),
    "arc": (30.0, 180.0, "degrees", ((180.0 / math.pi, "an arc in radians?"),)),
    "model.friction": (-2.0, 2.0, "", ((1e-2, "a percentage?"),)),
    "damping": (0.0, 0.2, "", ((1e-2, "a percentage?"),)),
}


def _plausible_range(key: str):
    section, _, name = key.partition(".")
    if key in _PLAUSIBLE:
        return _PLAUSIBLE[key]
    if section in ("leading", "trailing") and name == "E":
        return _PLAUSIBLE["shoe.E"]
    if key.startswith("model.damping."):
        return _PLAUSIBLE["damping"]
    return _PLAUSIBLE.get(name) if section != "model" else None


def _outside(key: str, value: float, lo: float, hi: float, unit: str, hint: str) -> str:
    units = f" {unit}" if unit else ""
    return (f"{key} = {_toml_value(value)} is outside the plausible range [{lo:g}, {hi:g}]{units}"
            + (f"; {hint}" if hint else ""))


def value_warning(key: str, value: float) -> str | None:
    """The plausibility warning of one value of a dotted key (alias allowed), or None.

    Only the key's own range (:func:`plausibility` adds the checks between keys). The hint names
    the likely unit slip when a conversion lands inside the range ("an arc in radians?").
    """
    key = KEY_ALIASES.get(key, key)
    limits = _plausible_range(key)
    if limits is None or not _is_number(value):
        return None
    lo, hi, unit, slips = limits
    if lo <= value <= hi:
        return None
    hint = next((h for factor, h in slips if lo <= value * factor <= hi), "")
    return _outside(key, value, lo, hi, unit, hint)


def plausibility(brake: Brake) -> list[str]:
    """One line per legal but implausible value of ``brake``, in file order (empty: all plausible).

    Each value as written (``shoe.E`` or ``leading.E``) against a generous range for drum brakes,
    with the likely unit slip; then the geometry: each shoe's neutral radius inside the drum's
    braking radius (``drum.braking_radius``, or the neutral ``drum.radius`` of an explicit drum),
    and the lining's contact radius between the shoes and the drum's neutral radius (the braking
    radius is inside that interval). These are warnings: the model is defined for all of them.
    """
    out = []
    for section, table in brake._doc.items():
        for name, value in table.items():
            if isinstance(value, dict):
                out += [w for k, v in value.items() if (w := value_warning(f"{section}.{name}.{k}", v))]
            elif (w := value_warning(f"{section}.{name}", value)) is not None:
                out.append(w)
    drum = brake.drum
    braking = drum.braking_radius if drum.braking_radius is not None else drum.radius
    for name in ("trailing", "leading"):  # X order; one line for a shared shoe.radius
        key = f"{name}.radius" if "radius" in brake._doc.get(name, {}) else "shoe.radius"
        r = getattr(brake, name).radius
        if r > braking * (1 + 1e-9):
            line = _outside(key, r, 0.5 * braking, braking, "m",
                            f"a shoe's neutral radius lies inside the drum's braking radius ({braking:g} m)")
            if line not in out:
                out.append(line)
    inner = max(brake.leading.radius, brake.trailing.radius)
    lo, hi = (inner, drum.radius) if inner <= drum.radius else (braking, braking)
    rc = brake.lining.contact_radius
    if not lo * (1 - 1e-9) <= rc <= hi * (1 + 1e-9):
        out.append(_outside("lining.contact_radius", rc, lo, hi, "m",
                            f"the contact radius is the braking radius ({braking:g} m), between the "
                            "shoes' and the drum's neutral radii"))
    r = brake.model.ritz
    if brake.model.basis == "ritz" and r is not None:
        from brakegen.ritz_params import WARN_DOF, coordinate_count

        n = coordinate_count(r.drum_orders, r.drum, r.symmetric, r.antisymmetric, r.rigid)
        if n > WARN_DOF:
            out.append(f"model.ritz: the Ritz basis has n = {n} coordinates (more than {WARN_DOF}): one onset scan "
                       f"takes tens of seconds (21 s at n = 341), and montecarlo, convergence and report repeat it")
    return out


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------


#: Where the embedded file's Ritz tables begin (everything after it is basis = "ritz" only).
_RITZ_MARK = "\n# ---- The Ritz model (basis = \"ritz\")"
_BASIS_LINE = 'basis    = "ritz"\n'


def reference_text(basis: str | None = None) -> str:
    """The embedded reference brake as the commented TOML file (what ``params --show`` prints).

    ``basis``: None — the file as embedded (``basis = "ritz"``: the whole-brake Ritz model with
    its supports); ``"paper"`` — the same brake for the source paper's model: the file without
    its basis line (and the comment on it) and its Ritz tables — the same brake data, so it
    reproduces every number of the paper model)."""
    text = resources.files("brakegen").joinpath("data/reference.toml").read_text(encoding="utf-8")
    if basis is None or basis == "ritz":
        return text
    if basis != "paper":
        raise InputError(f'basis {basis!r}: the reference brake exists as "ritz" or "paper"')
    assert text.count(_RITZ_MARK) == 1 and text.count(_BASIS_LINE) == 1, "reference.toml: the Ritz part moved"
    lines = text[:text.index(_RITZ_MARK)].split("\n")
    end = lines.index(_BASIS_LINE.rstrip("\n"))
    start = max(i for i in range(end) if lines[i].startswith("# basis:"))  # its comment block
    return "\n".join(lines[:start] + lines[end + 1:])


#: The lines of the embedded file's [model.ritz] basis that :func:`reference_text_with` rewrites.
_BASIS_KEYS = ("drum_max_order", "drum", "shoe_modes", "friction_at")


def reference_text_with(**basis) -> str:
    """The embedded (Ritz) reference file with some of its basis lines replaced, the rest of the
    file — comments, supports, brake data — as embedded: ``drum_max_order`` (int), ``drum``,
    ``friction_at`` (str), ``shoe_modes`` (dict: symmetric, antisymmetric, rigid — the keys not
    given keep the file's values). For studies over bases (tests, bench/); validate by loading."""
    unknown = sorted(set(basis) - set(_BASIS_KEYS))
    if unknown:
        raise InputError(f"reference_text_with: {', '.join(unknown)}: allowed: {', '.join(_BASIS_KEYS)}")
    lines = reference_text().split("\n")
    for key, value in basis.items():
        at = [i for i, line in enumerate(lines) if line.split("=", 1)[0].strip() == key]
        assert len(at) == 1, f"reference.toml: one {key} line expected"
        if key == "shoe_modes":
            value = {**tomllib.loads(lines[at[0]].split("#", 1)[0])["shoe_modes"], **value}
            value = "{ " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in value.items()) + " }"
        else:
            value = json.dumps(value)
        lines[at[0]] = f"{key} = {value}"
    return "\n".join(lines)


@functools.lru_cache(maxsize=2)
def reference(basis: str | None = None) -> Brake:
    """The embedded reference brake of SPEC.md §8 (every value an assumption; see the file);
    ``basis="paper"`` for the paper model of the same brake (:func:`reference_text`)."""
    return _build(tomllib.loads(reference_text(basis)), source=REFERENCE_SOURCE, prefix=f"{REFERENCE_SOURCE}: ")


#: Largest parameter file read (bytes). A brake is ~3 KiB of TOML; the cap keeps a wrong path
#: (a log, /dev/zero, a FIFO) from being read into memory whole.
MAX_FILE_BYTES = 1 << 20


def loads(text: str, source: str = "<string>") -> Brake:
    """A Brake from TOML text; messages are prefixed with ``source``."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: TOML syntax error: {exc}") from None
    except RecursionError:
        # tomllib parses nested arrays/inline tables recursively; a deep nest is not a brake.
        raise InputError(f"{source}: TOML nested too deeply (arrays or inline tables); "
                         "a parameter file nests at most a few levels") from None
    return _build(doc, source=source, prefix=f"{source}: ")


def load(path: str | PathLike | None = None) -> Brake:
    """The brake of a parameter file, or the embedded reference brake for ``None``.

    Raises :class:`InputError` with one line naming the file (and the key and what is allowed)
    for a missing or unreadable file (or one over :data:`MAX_FILE_BYTES`), a TOML syntax error or
    an invalid value; see the module docstring for the schema and the partial-file policy. A
    valid file's implausible values (:func:`plausibility`) are each issued as a
    :class:`~brakegen.errors.PlausibilityWarning` (the command line prints them one a line).
    """
    if path is None:
        return reference()
    name = str(path)
    try:
        with open(path, "rb") as handle:
            # At most cap + 1 bytes, so a larger (or endless: /dev/zero) file is refused unread.
            raw = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{name}: no such parameter file") from None
    except IsADirectoryError:
        raise InputError(f"{name}: is a directory, not a parameter file") from None
    except OSError as exc:
        raise InputError(f"{name}: cannot read the parameter file: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise InputError(f"{name}: larger than {MAX_FILE_BYTES // 1024} KiB; a parameter file is a few "
                         "KiB of TOML (is this the right file?)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text (byte {exc.start}); TOML files are UTF-8") from None
    brake = loads(text, source=name)
    for line in plausibility(brake):
        warnings.warn(line, PlausibilityWarning, stacklevel=2)
    return brake
