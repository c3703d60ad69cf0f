"""The Ritz model's provider: the whole-brake M, K0, K1, C and their derivatives by parameter keys.

One :class:`~brakegen.sensitivity.paper.System` for the whole brake (``basis = "ritz"``,
SPEC §10): M, K0 = K + K_sup − L·A, K1 = d·(−L·B) (d = ±1, the configured friction direction:
μ ≥ 0 is searched, as ``brakegen stability`` does) and C from the component damping ratios
(:func:`brakegen.ritz_analysis.with_damping`), on the layout of the brake's ``[model.ritz]``.

Keys are those of parameter files and sweep axes, as for the paper model
(:mod:`brakegen.sensitivity.paper`): ``drum.*`` (E, rho, and the radius/area/inertia of an
explicit drum or braking_radius/wall/length of a rectangular one), ``shoe.*`` (the shoes that
do not override it), ``leading.*``/``trailing.*`` (E, rho, radius, area, inertia, start, arc),
``lining.*``, and the supports' springs ``leading.supports.start.radial`` …
(:data:`brakegen.params.SUPPORT_KEYS`, N/m; not in the default table: ``--wrt`` names them).

How the derivatives are made, per key:

- the chain from the key to the assembler's design values (:data:`brakegen.ritz_assembly.KEYS`)
  is exact: ``drum.wall`` moves radius = braking_radius + wall/2, area = length·wall and
  inertia = length·wall³/12; ``leading.start`` (degrees) moves the arc middle, ``leading.arc``
  (degrees) the half arc and the middle; ``lining.E``, ``width``, ``thickness`` move
  L = E·b·r_c/h_l only (exact: dK0 = −dL·A, dK1 = −d·dL·B), ``lining.contact_radius`` moves L
  and the friction-fibre offsets;
- the derivatives of the assembled matrices along those directions — every key at once — come
  from the generated derivative kernels of the blocks (``brakegen_block_derivatives``, issue 9
  item 1) through :func:`brakegen.ritz_tangents.tangents`: exact to round-off, λ1, λ3 and the
  shape coefficients by implicit differentiation of the characteristic equation, the drum's
  amplitudes by the eigenvector derivative (no differences). Only a damped brake's dC — C a
  matrix function of M and K (:func:`brakegen.stability.block_damping`) — is a fourth-order
  central difference of that function along the exact (dM, dK). The fourth-order central
  difference of the batched assembler (:func:`tangents_by_difference`, the relative step
  :data:`STEP` = 1e-4: truncation ~1e-11, round-off ~1e-12) is kept as the tests' reference;
  the implicit function theorem on the onset is the same either way
  (:mod:`brakegen.sensitivity.eigen`).

Units: per unit of the key as written in the file (per degree for start and arc).
"""

from __future__ import annotations

import math

import numpy as np

from brakegen.errors import InputError
from brakegen.params import SUPPORT_KEYS, Brake
from brakegen.sensitivity.paper import System, argument_derivatives  # noqa: F401  (System re-exported)

#: Relative step of the fourth-order central difference of the assembled matrices (of the key's
#: value; for a key whose value is 0 — a start at 0° — an absolute step of STEP·180/π degrees).
STEP = 1e-4

#: The stencil: offsets in steps and weights of f'(p) ≈ Σ w f(p + k h)/h.
_STENCIL = ((-2, 1.0 / 12.0), (-1, -8.0 / 12.0), (1, 8.0 / 12.0), (2, -1.0 / 12.0))

_LINING_ONLY = ("lining.E", "lining.width", "lining.thickness")


def design_direction(brake: Brake, key: str) -> tuple[dict[str, float], float]:
    """({design key: d(design value)/d(key)}, dL/d(key)) — the exact chain from a file key to the
    assembler's design values (:data:`brakegen.ritz_assembly.KEYS`, SI and radians) and the
    lining stiffness L."""
    if key in SUPPORT_KEYS:  # a spring of K_sup: the assembler's own direction
        return {"supports." + key.replace(".supports.", "."): 1.0}, 0.0
    section, name = key.split(".")
    if section == "lining":
        lining = brake.lining
        L = lining.stiffness
        dL = {"E": L / lining.E, "width": L / lining.width, "contact_radius": L / lining.contact_radius,
              "thickness": -L / lining.thickness}[name]
        return ({"lining.contact_radius": 1.0} if name == "contact_radius" else {}), dL
    if section == "drum":
        args, _ = argument_derivatives(brake, key, {})
        return {f"drum.{a[5:]}": v for a, v in args.items()}, 0.0
    if section == "shoe":
        probe = brake.with_value(key, 1.001 * brake.value(key))  # which shoes follow [shoe]?
        moved = [s for s in ("trailing", "leading") if getattr(getattr(probe, s), name) != getattr(getattr(brake, s), name)]
        return {f"{s}.{name}": 1.0 for s in moved}, 0.0
    deg = math.pi / 180.0
    if name == "start":
        return {f"{section}.mid": deg}, 0.0
    if name == "arc":
        return {f"{section}.half_arc": deg / 2.0, f"{section}.mid": deg / 2.0}, 0.0
    return {f"{section}.{name}": 1.0}, 0.0


def default_keys(brake: Brake) -> list[str]:
    """The keys a sensitivity table lists by default: those of the paper model
    (:func:`brakegen.sensitivity.paper.default_keys`: drum, shoe, both shoes' start and arc, lining)."""
    from brakegen.sensitivity import paper

    return paper.default_keys(brake)


def check_keys(brake: Brake, keys, flag: str = "--wrt") -> list[str]:
    """As :func:`brakegen.sensitivity.paper.check_keys` (the same physical keys), plus the
    support springs of :data:`brakegen.params.SUPPORT_KEYS`."""
    from brakegen.sensitivity import paper

    keys = list(keys)
    springs = [k for k in keys if k in SUPPORT_KEYS]
    for key in springs:
        if keys.count(key) > 1:
            raise InputError(f"{flag} {key}: given twice")
        brake.with_value(key, brake.value(key))
    checked = iter(paper.check_keys(brake, [k for k in keys if k not in SUPPORT_KEYS], flag, model="the Ritz model"))
    return [k if k in SUPPORT_KEYS else next(checked) for k in keys]


#: The step scale of a support spring that is 0 (a free end), N/m: a stiff spring's order.
_SPRING_SCALE = 1e8


def _step(brake: Brake, key: str) -> float:
    value = float(brake.value(key))
    if key in SUPPORT_KEYS and value == 0.0:
        return STEP * _SPRING_SCALE
    return STEP * abs(value) if value != 0.0 else STEP * 180.0 / math.pi


def _layout(brake: Brake):
    from brakegen.layout import DofLayout

    r = brake.model.ritz
    return DofLayout.ritz(drum_orders=r.drum_orders, drum=r.drum, shoe_modes=r.shoe_modes)


def _damping(brake: Brake, layout, M, K):
    """C of each design (N, n, n) as :func:`brakegen.ritz_analysis.with_damping` makes it, or None."""
    from brakegen.stability import block_damping

    d = brake.model.damping
    ratios = {"drum": d.drum, "leading": d.leading, "trailing": d.trailing}
    if not any(ratios.values()):
        return None
    groups = [np.array([i for i, dof in enumerate(layout) if dof.component == c], dtype=int) for c in ratios]
    return np.stack([block_damping(M[k], K[k], groups, list(ratios.values())) for k in range(M.shape[0])])


def _directions(keys, directions) -> dict[str, np.ndarray]:
    """{design key: (len(keys),) array}: column m the design direction of ``keys[m]``."""
    out: dict[str, np.ndarray] = {}
    for m, key in enumerate(keys):
        for dkey, coef in directions[key][0].items():
            out.setdefault(dkey, np.zeros(len(keys)))[m] += coef
    return out


def tangents(brake: Brake, keys, sys=None) -> tuple[object, dict]:
    """The brake's :class:`~brakegen.system.System` (undamped; C separately) and, per key,
    (dM, dK + dK_sup, dA, dB, dL, dC) — matrices (n, n), dL a float, dC None when undamped.

    The matrices' derivatives along every key's design direction at once from the generated
    derivative kernels (:func:`brakegen.ritz_tangents.tangents`); the damping's (a function of
    M and K) by the fourth-order difference of :func:`_damping` along (dM, dK);
    ``sys``: the brake's system if already assembled (:func:`brakegen.ritz_analysis.system`)."""
    from brakegen.ritz_analysis import system as ritz_system
    from brakegen.ritz_assembly import Designs
    from brakegen.ritz_tangents import tangents as matrix_tangents

    sys = ritz_system(brake) if sys is None else sys
    layout = sys.layout
    r = brake.model.ritz
    directions = {k: design_direction(brake, k) for k in keys}
    moving = [k for k in keys if directions[k][0]]
    out = {}
    n = layout.size
    if moving:
        T = matrix_tangents(Designs.from_brakes([brake]), layout, _directions(moving, directions),
                            friction_at=r.friction_at, supports=r.supports_dict or None)
        dK_all = T["K"] + T["K_sup"]
        dC = _damping_tangents(brake, layout, sys, T["M"], dK_all, [_step(brake, k) for k in moving])
        for m, key in enumerate(moving):
            out[key] = (T["M"][m], dK_all[m], T["A"][m], T["B"][m], directions[key][1],
                        None if dC is None else dC[m])
    zero = np.zeros((n, n))
    for key in keys:
        if key not in out:  # moves L only
            out[key] = (zero, zero, zero, zero, directions[key][1], None if sys.C is None else zero)
    return sys, out


def _damping_tangents(brake: Brake, layout, sys, dM, dK, steps) -> np.ndarray | None:
    """dC (K, n, n) along (dM, dK), or None when undamped: C = block_damping(M, K) is a matrix
    function of M and K (per component, M Φ diag(2ζω) Φᵀ M), differenced to fourth order along
    the exact tangents with the key's step (a few small eigenproblems, no assembly)."""
    d = brake.model.damping
    if not any((d.drum, d.leading, d.trailing)):
        return None
    K0 = sys.K + sys.K_sup
    t = np.array([[k * h for k, _ in _STENCIL] for h in steps])  # (keys, 4)
    Ms = sys.M[None, None] + t[:, :, None, None] * dM[:, None]
    Ks = K0[None, None] + t[:, :, None, None] * dK[:, None]
    nk, n = dM.shape[0], dM.shape[1]
    C = _damping(brake, layout, Ms.reshape(-1, n, n), Ks.reshape(-1, n, n)).reshape(nk, 4, n, n)
    w = np.array([wt for _, wt in _STENCIL])
    return np.einsum("s,ksij->kij", w, C) / np.asarray(steps)[:, None, None]


def tangents_by_difference(brake: Brake, keys, sys=None) -> tuple[object, dict]:
    """As :func:`tangents`, with every derivative the fourth-order central difference (p ± h,
    p ± 2h, :data:`STEP`) of the batched assembler :func:`brakegen.ritz_assembly.assemble_batch`
    — all keys' 4 designs in one call. The reference the generated path is tested against
    (tests/test_sensitivity_ritz.py), not used by the commands."""
    from brakegen.ritz_analysis import system as ritz_system
    from brakegen.ritz_assembly import Designs, assemble_batch

    sys = ritz_system(brake) if sys is None else sys
    layout = sys.layout
    r = brake.model.ritz
    base = Designs.from_brakes([brake])
    directions = {k: design_direction(brake, k) for k in keys}
    moving = [k for k in keys if directions[k][0] and k not in SUPPORT_KEYS]
    out = {}
    n = layout.size
    for key in keys:
        if key in SUPPORT_KEYS:  # K_sup is linear in the spring: a central difference of K_sup alone
            h = _step(brake, key)
            K_sup = [ritz_system(brake.with_value(key, brake.value(key) + t)).K_sup for t in (h, 0.0)]
            zero = np.zeros((n, n))
            dK = (K_sup[0] - K_sup[1]) / h
            dC = _damping_tangents(brake, layout, sys, zero[None], dK[None], [h])
            out[key] = (zero, dK, zero, zero, 0.0, None if dC is None else dC[0])
    if moving:
        values = {k: np.repeat(v, 4 * len(moving)) for k, v in base.values.items()}
        steps = {}
        for m, key in enumerate(moving):
            h = _step(brake, key)
            steps[key] = h
            for s, (offset, _) in enumerate(_STENCIL):
                for dkey, coef in directions[key][0].items():
                    values[dkey][4 * m + s] += offset * h * coef
        batch = assemble_batch(Designs(values, base.method), layout, friction_at=r.friction_at,
                               supports=r.supports_dict or None)
        K_all = batch.K + batch.K_sup
        C_all = _damping(brake, layout, batch.M, K_all)
        for m, key in enumerate(moving):
            h = steps[key]
            w = np.array([wt for _, wt in _STENCIL]) / h
            sl = slice(4 * m, 4 * m + 4)
            diff = lambda a: np.einsum("s,sij->ij", w, np.ascontiguousarray(a[sl]))  # noqa: E731
            out[key] = (diff(batch.M), diff(K_all), diff(batch.A), diff(batch.B), directions[key][1],
                        None if C_all is None else diff(C_all))
    zero = np.zeros((n, n))
    for key in keys:
        if key not in out:  # moves L only
            out[key] = (zero, zero, zero, zero, directions[key][1], None if sys.C is None else zero)
    return sys, out


def systems(brake: Brake, keys, sys=None) -> list[System]:
    """One :class:`~brakegen.sensitivity.paper.System` for the whole brake, with derivatives by
    ``keys`` ({key: (dM, dK0, dK1, dC)}, dC None when undamped); ``sys`` as for :func:`tangents`."""
    if brake.model.ritz is None:
        raise InputError(f'{brake.source}: model.basis = "paper"; the Ritz provider needs basis = "ritz"')
    sys, ders = tangents(brake, keys, sys)
    sign = brake.model.friction_direction
    L = float(sys.L)
    out = {}
    for key, (dM, dK, dA, dB, dL, dC) in ders.items():
        out[key] = (dM, dK - dL * sys.A - L * dA, sign * (-dL * sys.B - L * dB), dC)
    return [System("whole brake", sys.M, sys.K0, sign * sys.K1, sys.C, out)]


__all__ = ["STEP", "check_keys", "default_keys", "design_direction", "systems", "tangents", "tangents_by_difference"]
