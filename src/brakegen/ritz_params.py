"""The ``[model.ritz]`` table and the shoes' ``[leading.supports]`` / ``[trailing.supports]``.

With ``[model] basis = "ritz"`` a parameter file selects the whole-brake Ritz model (SPEC §10):
all drum orders at once, several modes per shoe, shoe rigid-body motion, supports.

``[model.ritz]``
    ``drum_orders = [0, 1, 2, …]`` (distinct integers 0 … :data:`MAX_ORDER`) or
    ``drum_max_order = N`` (orders 0 … N); exactly one. ``drum`` = "extensible" (default) or
    "inextensible" (then orders 0 and 1 are rigid motion the hub removes: no coordinate).
    ``shoe_modes = { symmetric = N, antisymmetric = N, rigid = true }`` (defaults 1, 1, true;
    0 … :data:`MAX_SHOE_MODES` flexural modes per family; the whole basis at least one and at
    most :data:`MAX_DOF` coordinates, :func:`coordinate_count`). ``friction_at`` = "surface"
    (default, the contact radius) or "neutral" (the neutral axes, the paper's). ``f_max`` (Hz,
    default 10000): modes and onsets are listed below it — a truncated basis's top modes are not
    converged.
``[leading.supports]``, ``[trailing.supports]``
    ``start = { radial = k, tangential = k }`` and ``end = { … }`` in N/m on the neutral-axis
    displacement at that end (each entry default 0; an absent end is free).

The values are validated here (one-line :class:`~brakegen.errors.InputError` naming the dotted
key); :mod:`brakegen.params` calls :func:`check_ritz` and :func:`check_supports`; with
``basis = "paper"`` both tables are validated but unused.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

from brakegen.errors import InputError

#: Largest drum order and the most orders of a Ritz basis; most flexural modes per shoe family.
MAX_ORDER = 200
MAX_ORDERS = 201
MAX_SHOE_MODES = 50
#: Largest support stiffness, N/m (a rigid pin is ~1e9; beyond 1e15 M⁻¹K loses all digits).
MAX_SPRING = 1e15
#: Most coordinates n of a Ritz basis. The onset scan is dense eigenvalue problems of size 2n:
#: measured on one core (2026-12-16), ``brakegen stability`` of the reference brake took 5 s at
#: n = 141, 21 s at n = 341 and 273 s (358 MB) at n = 1005 (drum orders 0…200, 50 modes per family),
#: and ``montecarlo``/``convergence``/``report`` repeat it; beyond this limit a basis is refused.
MAX_DOF = 500
#: Above this many coordinates a valid basis gets a plausibility warning stating its cost.
WARN_DOF = 250

_RITZ_KEYS = ("drum_orders", "drum_max_order", "drum", "shoe_modes", "friction_at", "f_max")
_SHOE_MODE_KEYS = ("symmetric", "antisymmetric", "rigid")
_DRUMS = ("extensible", "inextensible")
_FRICTION_AT = ("surface", "neutral")
_ENDS = ("start", "end")
_SPRINGS = ("radial", "tangential")


@dataclass(frozen=True)
class RitzModel:
    """The Ritz basis and options of ``[model.ritz]`` plus the shoes' supports.

    ``drum_orders``: drum orders S (file order); ``drum``: "extensible" | "inextensible";
    ``symmetric``, ``antisymmetric``: flexural modes per shoe and family; ``rigid``: shoe
    rigid-body coordinates; ``friction_at``: "surface" | "neutral"; ``f_max``: Hz.
    ``supports``: ((shoe, end, k_radial, k_tangential), …) in N/m, file order.
    """

    drum_orders: tuple[int, ...]
    drum: str = "extensible"
    symmetric: int = 1
    antisymmetric: int = 1
    rigid: bool = True
    friction_at: str = "surface"
    f_max: float = 10_000.0
    supports: tuple[tuple[str, str, float, float], ...] = ()

    @property
    def shoe_modes(self) -> dict:
        """``{"symmetric": n, "antisymmetric": n, "rigid": bool}`` for :meth:`DofLayout.ritz`."""
        return {"symmetric": self.symmetric, "antisymmetric": self.antisymmetric, "rigid": self.rigid}

    @property
    def supports_dict(self) -> dict:
        """``{shoe: {end: {"radial": k, "tangential": k}}}`` for :func:`ritz_quadrature.assemble`."""
        out: dict = {}
        for shoe, end, kr, kt in self.supports:
            out.setdefault(shoe, {})[end] = {"radial": kr, "tangential": kt}
        return out


def _hint(word, choices) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def _show(value) -> str:
    from brakegen.params import _toml_value

    text = _toml_value(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _kind(value) -> str:
    from brakegen.params import _type_name

    return _type_name(value)


def _unknown(prefix, key, sub, allowed):
    return InputError(f"{prefix}unknown key {key}.{sub}{_hint(sub, allowed)} (allowed in [{key}]: {', '.join(allowed)})")


def _int(prefix, key, value, lo, hi) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise InputError(f"{prefix}{key} = {_show(value)} ({_kind(value)}) must be an integer {lo} … {hi}")
    if not lo <= value <= hi:
        raise InputError(f"{prefix}{key} = {value} must be an integer {lo} … {hi}")
    return value


def _choice(prefix, key, value, choices) -> str:
    allowed = "one of " + ", ".join(f'"{c}"' for c in choices)
    if not isinstance(value, str):
        raise InputError(f"{prefix}{key} = {_show(value)} ({_kind(value)}) must be {allowed}")
    if value not in choices:
        raise InputError(f"{prefix}{key} = {_show(value)} must be {allowed}{_hint(value, choices)}")
    return value


def _table(prefix, key, value, allowed):
    if not isinstance(value, dict):
        raise InputError(f"{prefix}{key} = {_show(value)} ({_kind(value)}) must be a table with keys among "
                         f"{', '.join(allowed)}")
    for sub in value:
        if sub not in allowed:
            raise _unknown(prefix, key, sub, allowed)
    return value


def coordinate_count(drum_orders, drum: str = "extensible", symmetric: int = 1, antisymmetric: int = 1,
                     rigid: bool = True) -> int:
    """Coordinates n of a Ritz basis (as :meth:`brakegen.layout.DofLayout.ritz` lays them out):
    per shoe 3 rigid + ``symmetric`` + ``antisymmetric``; per drum order S: extensible 1 (S = 0),
    2 (S = 1), 4 (S ≥ 2); inextensible 0 (S ≤ 1, rigid motion the hub removes), 2 (S ≥ 2)."""
    per_order = {"extensible": (1, 2, 4), "inextensible": (0, 0, 2)}[drum]
    return 2 * (3 * bool(rigid) + symmetric + antisymmetric) + sum(per_order[min(S, 2)] for S in drum_orders)


def check_size(prefix: str, key: str, n: int) -> None:
    """The one-line InputError of a basis with no coordinate or more than :data:`MAX_DOF`."""
    if n == 0:
        raise InputError(f"{prefix}{key}: the Ritz basis has no coordinate (no shoe rigid motion or flexural "
                         f"mode, and no drum order that is not rigid motion); give shoe_modes.rigid = true, a "
                         f"flexural mode, or a drum order >= 2 (extensible drum: >= 0)")
    if n > MAX_DOF:
        raise InputError(f"{prefix}{key}: the Ritz basis has n = {n} coordinates; at most {MAX_DOF} are "
                         f"allowed (one onset scan took 21 s at n = 341 and 273 s at n = 1005, and montecarlo, convergence "
                         f"and report repeat it); "
                         f"use fewer drum orders or shoe modes")


def check_ritz(prefix: str, value) -> dict:
    """The validated ``[model.ritz]`` table as keyword arguments of :class:`RitzModel` (without
    supports). Raises the one-line InputError naming ``model.ritz.<key>``."""
    key = "model.ritz"
    _table(prefix, key, value, _RITZ_KEYS)
    out: dict = {}
    if ("drum_orders" in value) == ("drum_max_order" in value):
        raise InputError(f"{prefix}{key}: give exactly one of drum_orders (a list of orders) and drum_max_order "
                         f"(orders 0 … N)")
    if "drum_orders" in value:
        orders = value["drum_orders"]
        k = f"{key}.drum_orders"
        allowed = f"a non-empty list of distinct integers 0 … {MAX_ORDER} (e.g. [0, 1, 2, 3])"
        if not isinstance(orders, list) or not orders:
            raise InputError(f"{prefix}{k} = {_show(orders)} ({_kind(orders)}) must be {allowed}")
        if len(orders) > MAX_ORDERS:
            raise InputError(f"{prefix}{k} lists {len(orders)} orders; at most {MAX_ORDERS} are allowed")
        for item in orders:
            if not isinstance(item, int) or isinstance(item, bool) or not 0 <= item <= MAX_ORDER:
                raise InputError(f"{prefix}{k} = {_show(orders)}: {_show(item)} must be {allowed}")
        if len(set(orders)) != len(orders):
            raise InputError(f"{prefix}{k} = {_show(orders)}: an order is listed more than once; must be {allowed}")
        out["drum_orders"] = tuple(orders)
    else:
        n = _int(prefix, f"{key}.drum_max_order", value["drum_max_order"], 0, MAX_ORDER)
        out["drum_orders"] = tuple(range(n + 1))
    if "drum" in value:
        out["drum"] = _choice(prefix, f"{key}.drum", value["drum"], _DRUMS)
    if "friction_at" in value:
        out["friction_at"] = _choice(prefix, f"{key}.friction_at", value["friction_at"], _FRICTION_AT)
    if "shoe_modes" in value:
        modes = _table(prefix, f"{key}.shoe_modes", value["shoe_modes"], _SHOE_MODE_KEYS)
        for fam in ("symmetric", "antisymmetric"):
            if fam in modes:
                out[fam] = _int(prefix, f"{key}.shoe_modes.{fam}", modes[fam], 0, MAX_SHOE_MODES)
        if "rigid" in modes:
            if not isinstance(modes["rigid"], bool):
                raise InputError(f"{prefix}{key}.shoe_modes.rigid = {_show(modes['rigid'])} "
                                 f"({_kind(modes['rigid'])}) must be true or false")
            out["rigid"] = modes["rigid"]
    if "f_max" in value:
        f = value["f_max"]
        if not isinstance(f, (int, float)) or isinstance(f, bool) or not (math.isfinite(f) and 0 < f <= 1e9):
            raise InputError(f"{prefix}{key}.f_max = {_show(f)}{'' if isinstance(f, (int, float)) else ' (' + _kind(f) + ')'} "
                             f"must be a number of Hz with 0 < f_max <= 1e9")
        out["f_max"] = float(f)
    shape = {k: out.get(k, default) for k, default in
             (("drum", "extensible"), ("symmetric", 1), ("antisymmetric", 1), ("rigid", True))}
    check_size(prefix, "model.ritz", coordinate_count(out["drum_orders"], **shape))
    return out


def check_supports(prefix: str, shoe: str, value) -> tuple[tuple[str, str, float, float], ...]:
    """The validated ``[<shoe>.supports]`` table as ((shoe, end, k_radial, k_tangential), …), N/m."""
    key = f"{shoe}.supports"
    _table(prefix, key, value, _ENDS)
    out = []
    for end, springs in value.items():
        _table(prefix, f"{key}.{end}", springs, _SPRINGS)
        ks = []
        for name in _SPRINGS:
            k = springs.get(name, 0.0)
            if (not isinstance(k, (int, float)) or isinstance(k, bool)
                    or not (math.isfinite(k) and 0.0 <= k <= MAX_SPRING)):
                kind = "" if isinstance(k, (int, float)) and not isinstance(k, bool) else f" ({_kind(k)})"
                raise InputError(f"{prefix}{key}.{end}.{name} = {_show(k)}{kind} must be a stiffness "
                                 f"0 <= k <= {MAX_SPRING:g} (N/m)")
            ks.append(float(k))
        out.append((shoe, end, ks[0], ks[1]))
    return tuple(out)
