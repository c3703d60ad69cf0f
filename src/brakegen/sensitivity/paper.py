"""The paper model's provider: per drum order, M, K0, K1, C and their derivatives by parameter keys.

The 4-DOF model of drum order S is M ẍ + C ẋ + (K0 + μ K1) x = 0 with K0 = K − L·A and
K1 = d·(−L·B) (d = ±1, the configured friction direction: μ ≥ 0 is searched, as
``brakegen stability`` does). M, K, A, B and their derivatives by the 24 kernel arguments come
from the generated kernels ``derivatives_<field>_<family>``; the chain rule to parameter keys
(as in parameter files and sweep axes) is exact:

- ``drum.E``, ``drum.rho``, explicit ``drum.radius|area|inertia``: one argument each;
  rectangular ``drum.braking_radius|wall|length``: radius = braking_radius + wall/2,
  area = length·wall, inertia = length·wall³/12;
- ``shoe.X`` moves the shoes that do not override X; ``leading.X``/``trailing.X`` one shoe;
- ``leading.start`` (degrees) moves the arc middle P = start + arc/2; ``leading.arc`` (degrees)
  moves h = arc/2, P and λ1, λ3 (implicit differentiation, :mod:`brakegen.sensitivity.lambdas`);
- ``lining.*`` move L = E·b·r_c/h_l only.

Damping (component modal ratios) is C = diag(2ζ√(k m)) of the component M, K: it moves with
them. Units: per unit of the key as written in the file (per degree for start and arc).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen import assembly, kernels
from brakegen.errors import InputError
from brakegen.params import Brake
from brakegen.sensitivity.lambdas import dlam_dh

_SHOE_VALUES = ("E", "rho", "radius", "area", "inertia")
_LINING = ("E", "thickness", "width", "contact_radius")
_PREFIX = {"trailing": "ss", "leading": "sp"}


@dataclass(frozen=True)
class System:
    """One linear system M ẍ + C ẋ + (K0 + μ K1) x = 0 (μ ≥ 0 searched) and its derivatives.

    ``derivatives``: {key: (dM, dK0, dK1, dC)} per unit of the key (dC None when undamped).
    ``label``: what it is ("S = 2").
    """

    label: str
    M: np.ndarray
    K0: np.ndarray
    K1: np.ndarray
    C: np.ndarray | None
    derivatives: dict


def default_keys(brake: Brake) -> list[str]:
    """The keys a sensitivity table lists by default: drum, shoe (the [shoe] values), both
    shoes' start and arc, lining — the physical inputs of the paper model."""
    keys = ["drum.E", "drum.rho"]
    keys += [f"drum.{k}" for k in (("radius", "area", "inertia") if brake.drum.form == "explicit" else ("braking_radius", "wall", "length"))]
    for k in _SHOE_VALUES:
        try:
            brake.value(f"shoe.{k}")
            keys.append(f"shoe.{k}")
        except InputError:  # both shoes override it: the per-shoe keys instead
            keys += [f"leading.{k}", f"trailing.{k}"]
    keys += ["leading.start", "leading.arc", "trailing.start", "trailing.arc"]
    keys += [f"lining.{k}" for k in _LINING]
    return keys


def check_keys(brake: Brake, keys, flag: str = "--wrt", model: str = "the paper model") -> list[str]:
    """Each key once, known, physical and applicable to this brake (InputError otherwise,
    naming the key after ``flag``; ``model`` names the model in the message)."""
    allowed = set(_all_physical())
    out = []
    for key in keys:
        if key in out:
            raise InputError(f"{flag} {key}: given twice")
        if key not in allowed:
            raise InputError(
                f"{flag} {key}: not a physical parameter of {model} (allowed: {', '.join(_all_physical())})"
            )
        try:
            value = brake.value(key)
            brake.with_value(key, value)
        except InputError as exc:
            raise InputError(f"{flag} {key}: {exc}") from None
        out.append(key)
    return out


def _all_physical() -> list[str]:
    keys = [f"drum.{k}" for k in ("E", "rho", "radius", "area", "inertia", "braking_radius", "wall", "length")]
    keys += [f"shoe.{k}" for k in _SHOE_VALUES]
    for s in ("leading", "trailing"):
        keys += [f"{s}.{k}" for k in ("start", "arc", *_SHOE_VALUES)]
    return keys + [f"lining.{k}" for k in _LINING]


def argument_derivatives(brake: Brake, key: str, lams: dict) -> tuple[dict[str, float], float]:
    """d(kernel argument)/d(key) for the arguments that move, and dL/d(key)."""
    section, name = key.split(".")
    d = brake.drum
    if section == "drum":
        if name in ("E", "rho", "radius", "area", "inertia"):
            return {f"drum_{name}": 1.0}, 0.0
        if name == "braking_radius":
            return {"drum_radius": 1.0}, 0.0
        if name == "wall":
            return {"drum_radius": 0.5, "drum_area": d.length, "drum_inertia": d.length * d.wall**2 / 4.0}, 0.0
        if name == "length":
            return {"drum_area": d.wall, "drum_inertia": d.wall**3 / 12.0}, 0.0
    if section == "lining":
        lining = brake.lining
        L = lining.stiffness
        return {}, {"E": L / lining.E, "width": L / lining.width, "contact_radius": L / lining.contact_radius,
                    "thickness": -L / lining.thickness}[name]
    if section == "shoe":
        probe = brake.with_value(key, 1.001 * brake.value(key))  # which shoes follow [shoe]?
        moved = [s for s in ("trailing", "leading") if getattr(getattr(probe, s), name) != getattr(getattr(brake, s), name)]
        return {f"{_PREFIX[s]}_{name}": 1.0 for s in moved}, 0.0
    prefix = _PREFIX[section]
    if name in _SHOE_VALUES:
        return {f"{prefix}_{name}": 1.0}, 0.0
    deg = math.pi / 180.0
    if name == "start":
        return {f"{prefix}_mid": deg}, 0.0
    part = getattr(brake, section)
    lam1, lam3 = lams[section]
    model = brake.model
    d1, d3 = dlam_dh(lam1, lam3, part.half_arc, model.family, model.method, model.order)
    return {f"{prefix}_half_arc": deg / 2, f"{prefix}_mid": deg / 2, f"{prefix}_lam1": d1 * deg / 2,
            f"{prefix}_lam3": d3 * deg / 2}, 0.0


def systems(brake: Brake, keys, orders=None) -> list[System]:
    """One :class:`System` per drum order (default: the model's), with derivatives by ``keys``."""
    package = kernels._package()
    model = brake.model
    orders = list(model.drum_orders if orders is None else orders)
    lams = assembly.characteristic_values(brake)
    rows = [assembly.kernel_args(brake, S, lams) for S in orders]
    names = package.SIGNATURES[f"derivatives_{model.field}_{model.family}"]["arguments"]
    columns = [np.array([row[n] for row in rows]) for n in names]
    M, K, A, B, dM, dK, dA, dB = getattr(package, f"derivatives_{model.field}_{model.family}")(*columns)
    wrt = {n: k for k, n in enumerate(names[1:])}  # dX[:, k] is d/d names[k + 1]
    L = brake.lining.stiffness
    sign = model.friction_direction
    chains = {key: argument_derivatives(brake, key, lams) for key in keys}
    damping = model.damping
    ratios = np.array([damping.trailing, damping.leading, damping.drum, damping.drum], dtype=float)
    out = []
    for i, S in enumerate(orders):
        C = assembly.damping_matrix(brake, M[i], K[i])
        ders = {}
        for key, (args, dL) in chains.items():
            def total(dX):
                acc = np.zeros((4, 4))
                for a, v in args.items():
                    acc += v * dX[i, wrt[a]]
                return acc
            dMi, dKi, dAi, dBi = total(dM), total(dK), total(dA), total(dB)
            dK0 = dKi - dL * A[i] - L * dAi
            dK1 = sign * (-dL * B[i] - L * dBi)
            dC = None
            if C is not None:
                m, k = np.diag(M[i]), np.diag(K[i])
                dC = np.diag(ratios * (np.diag(dKi) * m + k * np.diag(dMi)) / np.sqrt(k * m))
            ders[key] = (dMi, dK0, dK1, dC)
        out.append(System(f"S = {S}", M[i], K[i] - L * A[i], sign * (-L * B[i]), C, ders))
    return out
