"""What ``brakegen modes`` and ``brakegen stability`` compute for a ``basis = "ritz"`` brake.

The system is :func:`brakegen.ritz_assembly.assemble` (the generated block kernels; equal to the
reference quadrature :func:`brakegen.ritz_quadrature.assemble` to round-off) of the brake on
:meth:`DofLayout.ritz <brakegen.layout.DofLayout.ritz>` of its ``[model.ritz]``, damped by
``[model.damping]`` per component (:func:`with_damping`; C is None when undamped). ``modes``
lists the undamped μ = 0 frequencies; the operating point and the onsets include C.
Frequencies in Hz, growth rates σ in 1/s, μ signed as in the equations of motion
(SPEC §1; the stiffness at μ is K0 + μ·K1). Only modes and onsets below ``f_max`` are listed:
a truncated basis's top modes are not converged.

Content of a mode x (real or complex): kinetic-energy shares of groups of coordinates taken from
the layout (no literal index) — each group g's x_gᴴ M_gg x_g over the sum of all groups'. The
groups are the drum's orders and each shoe's rigid and flexural coordinates; cross terms between
groups (a shoe's rigid and flexural coordinates are not M-orthogonal) are left out, so the shares
are ≥ 0 and add to 1. Keys: "drum", "leading", "trailing" (the components), "leading_rigid",
"leading_flexural", "trailing_rigid", "trailing_flexural" (adding to their shoe's share), and
"drum_orders" {"S": share} (adding to the drum's share).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.errors import InputError


def _ritz(brake):
    if brake.model.ritz is None:
        raise InputError(f'{brake.source}: model.basis = "paper"; this needs basis = "ritz"')
    return brake.model.ritz


def system(brake):
    """The :class:`~brakegen.system.System` of a Ritz brake (layout, M, K, K_sup, A, B; C from the
    damping ratios, :func:`with_damping`)."""
    from brakegen.layout import DofLayout
    from brakegen.ritz_assembly import assemble

    r = _ritz(brake)
    layout = DofLayout.ritz(drum_orders=r.drum_orders, drum=r.drum, shoe_modes=r.shoe_modes)
    if layout.size == 0:
        raise InputError(f"{brake.source}: model.ritz gives an empty basis (no drum order with a coordinate, "
                         f"no shoe mode)")
    sys = assemble(brake, layout, friction_at=r.friction_at, supports=r.supports_dict or None)
    return with_damping(brake, sys)


def with_damping(brake, sys):
    """``sys`` with C from ``[model.damping]``: each component (drum, leading, trailing shoe —
    groups of the layout) damped at its ratio ζ in its own modes
    (:func:`~brakegen.stability.modes.block_damping`; a shoe's own modes are those of its strain
    energy and supports, K + K_sup, without the lining). C stays None when every ratio is 0."""
    d = brake.model.damping
    return damped(sys, {"drum": d.drum, "leading": d.leading, "trailing": d.trailing})


def damped(sys, ratios: dict):
    """``sys`` with C of the modal damping ratios ``ratios`` ({"drum", "leading", "trailing"}:
    ζ, 0 ≤ ζ < 1), as :func:`with_damping` gives it for a brake's ``[model.damping]`` — for
    callers with many designs and no Brake each. C stays None when every ratio is 0."""
    import dataclasses

    from brakegen.stability import block_damping

    if not any(ratios.values()):
        return sys
    names = list(ratios)
    groups = [np.array([i for i, dof in enumerate(sys.layout) if dof.component == c], dtype=int) for c in names]
    C = block_damping(sys.M, sys.K + sys.K_sup, groups, [ratios[c] for c in names])
    return dataclasses.replace(sys, C=C)


def _groups(layout) -> dict[tuple, np.ndarray]:
    """{(component, part): indices}: part an S for the drum, "rigid"/"flexural" for a shoe."""
    out: dict[tuple, list[int]] = {}
    for i, dof in enumerate(layout):
        part = dof.order if dof.component == "drum" else ("rigid" if dof.kind == "rigid" else "flexural")
        out.setdefault((dof.component, part), []).append(i)
    return {k: np.array(v) for k, v in out.items()}


def content(M: np.ndarray, layout, x: np.ndarray) -> dict:
    """The kinetic-energy shares of mode ``x`` (module docstring for the keys)."""
    return contents(M, layout, np.asarray(x)[:, None])[0]


def contents(M: np.ndarray, layout, X: np.ndarray) -> list[dict]:
    """:func:`content` of each column of ``X`` (n, k), in one pass over the groups (a fit's
    pairing takes every mode's content at every point: ~2 ms per mode one at a time)."""
    groups = _groups(layout)
    # e[g, j] = x_gᴴ M_gg x_g of column j
    e = np.array([np.real(np.sum(X[idx].conj() * (M[np.ix_(idx, idx)] @ X[idx]), axis=0))
                  for idx in groups.values()]).reshape(len(groups), X.shape[1])
    total = e.sum(axis=0)
    shares = e / np.where(total == 0, 1.0, total)
    out = []
    for j in range(X.shape[1]):
        c = {name: 0.0 for name in ("drum", "leading", "trailing")}
        for shoe in ("leading", "trailing"):
            for part in ("rigid", "flexural"):
                c[f"{shoe}_{part}"] = 0.0
        orders = {}
        for (comp, part), share in zip(groups, shares[:, j].tolist()):
            c[comp] += share
            if comp == "drum":
                orders[str(part)] = share
            else:
                c[f"{comp}_{part}"] += share
        c["drum_orders"] = {S: orders[S] for S in sorted(orders, key=int)}
        out.append(c)
    return out


@dataclass(frozen=True)
class RitzMode:
    """One mode: ``frequency_hz`` (Hz), ``growth_rate`` σ (1/s; 0 at μ = 0), ``content`` (shares),
    ``spectrum_scale`` the largest |s| of the whole model (rad/s; the basis's top), against
    which :attr:`unstable` judges near-rigid modes (:mod:`brakegen.stability.band`)."""

    frequency_hz: float
    growth_rate: float
    content: dict
    spectrum_scale: float = 0.0

    @property
    def unstable(self) -> bool:
        """Growing by the stated band, as the onset scan judges every mode: σ > 5e-8·max(|s|,
        0.01·spectrum_scale)."""
        from brakegen.stability.band import growing

        s = complex(self.growth_rate, 2 * math.pi * self.frequency_hz)
        return bool(growing(np.array([s]), self.spectrum_scale or abs(s))[0])

    @property
    def damping_ratio(self) -> float | None:
        """ζ = −σ/|s| (None for s = 0)."""
        mag = math.hypot(self.growth_rate, 2 * math.pi * self.frequency_hz)
        return -self.growth_rate / mag + 0.0 if mag > 0 else None  # + 0.0: no −0

    @property
    def effective_damping(self) -> float | None:
        """The CEA effective damping −2σ/ω (None for ω = 0)."""
        w = 2 * math.pi * self.frequency_hz
        return -2.0 * self.growth_rate / w + 0.0 if w > 0 else None


def natural_modes(brake, sys=None) -> list[RitzMode]:
    """The μ = 0 modes below f_max: ``scipy.linalg.eigh(K0, M)``, ω = √max(λ, 0), ascending."""
    import scipy.linalg as sl

    sys = sys or system(brake)
    lam, vec = sl.eigh(sys.K0, sys.M)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    return [RitzMode(float(f[k]) + 0.0, 0.0, content(sys.M, sys.layout, vec[:, k]))
            for k in range(f.size) if f[k] < brake.model.ritz.f_max]


def operating_modes(brake, sys=None) -> list[RitzMode]:
    """The complex modes at the configured signed μ below f_max (``complex_modes`` order:
    ω ascending)."""
    from brakegen.stability import complex_modes

    sys = sys or system(brake)
    cm = complex_modes(sys.M, sys.stiffness(brake.model.signed_friction), sys.C)
    f = cm.frequency_hz
    scale = float(np.max(np.abs(cm.s))) if f.size else 0.0
    return [RitzMode(float(f[k]) + 0.0, float(cm.sigma[k]) + 0.0, content(sys.M, sys.layout, cm.shapes[:, k]), scale)
            for k in range(f.size) if f[k] < brake.model.ritz.f_max]


@dataclass(frozen=True)
class RitzOnset:
    """One onset: ``mu_c`` = |μ| at which the branch starts to grow (in the configured friction
    direction), ``frequency_hz`` there, ``mechanism`` ("flutter"|"divergence"), ``content`` of
    the mode at the onset (the eigenvector at μ_c nearest in s to iω_c), ``growth_law`` the
    solver's (:class:`brakegen.stability.Onset`: "sqrt" for a coalescence — undamped, or a
    damped pair neutral until it meets — "linear" for a damped crossing, "edge" for an onset
    on the band's edge: damped, or an undamped pair met more than 1e-3·μ_c before it)."""

    mu_c: float
    frequency_hz: float
    mechanism: str
    content: dict
    growth_law: str = "linear"


def onsets(brake, mu_max: float = 2.0, sys=None, max_evals: int | None = None):
    """Every onset for 0 ≤ |μ| ≤ mu_max in the direction ``brake.model.friction_direction``
    (the "tracking" solver of :mod:`brakegen.stability.solvers` on M, K0, sign·K1, in the band
    f_max), by mu_c: an :class:`~brakegen.stability.Onsets` list of :class:`RitzOnset`, with the
    scan's ``evaluations`` and ``unresolved`` (intervals left at its budget ``max_evals``;
    None: the scan's default)."""
    sys = sys or system(brake)
    return system_onsets(sys, brake.model.friction_direction, mu_max, brake.model.ritz.f_max, max_evals)


def system_onsets(sys, sign: float, mu_max: float, f_max: float, max_evals: int | None = None):
    """:func:`onsets` of an assembled system: friction direction ``sign`` (±1), 0 ≤ |μ| ≤
    ``mu_max``, the band ``f_max`` (Hz) — for callers with many designs and no Brake each."""
    from brakegen.stability import Onsets, complex_modes, solvers

    K1 = sign * sys.K1
    out = []
    # the band: only branches near it are resolved (the basis's unconverged top goes unstable
    # at tiny μ and would cost most of the scan)
    found = solvers.get("tracking", max_evals=max_evals).onsets(sys.M, sys.K0, K1, sys.C, p_max=mu_max,
                                                                f_max_hz=f_max)
    for o in found:
        if not o.frequency_hz < f_max:
            continue
        cm = complex_modes(sys.M, sys.K0 + o.p * K1, sys.C)
        k = int(np.argmin(np.abs(cm.s - 1j * o.omega)))
        out.append(RitzOnset(float(o.p), float(o.frequency_hz), o.mechanism,
                             content(sys.M, sys.layout, cm.shapes[:, k]), o.growth_law))
    return Onsets(sorted(out, key=lambda o: o.mu_c), evaluations=found.evaluations, unresolved=found.unresolved,
                  max_evals=found.max_evals)


def unlisted_growing(onsets, modes, mu: float) -> int:
    """How many of the operating ``modes`` (at the signed friction ``mu``) grow beyond those the
    listed ``onsets`` with μ_c ≤ |μ| can account for (a branch that restabilised accounts for
    none, so this is a lower bound): a mode that started to grow above f_max and came down into
    the band (the onset list holds only branches that start to grow inside it), or one whose
    onset lies beyond the scan's μ_max. 0 when every growing mode has its onset listed."""
    growing = sum(1 for m in modes if m.unstable)
    return max(0, growing - sum(1 for o in onsets if o.mu_c <= abs(mu)))


def mode_json(m: RitzMode, *, complex_: bool) -> dict:
    """One mode as the ``--json`` schemas have it."""
    if not complex_:
        return {"frequency_hz": m.frequency_hz, "content": m.content}
    return {"frequency_hz": m.frequency_hz, "growth_rate": m.growth_rate, "damping_ratio": m.damping_ratio,
            "effective_damping": m.effective_damping, "unstable": m.unstable, "content": m.content}


def _top_orders(c: dict, n: int = 3) -> str:
    best = sorted(c["drum_orders"].items(), key=lambda kv: -kv[1])[:n]
    return " ".join(f"S{S}:{v:.2f}" for S, v in best if v >= 0.005) or "—"


def content_header() -> str:
    return f"{'drum':>5} {'lead':>5} {'(rig)':>5} {'trail':>5} {'(rig)':>5}  main drum orders"


def content_cells(c: dict) -> str:
    """The text table's content columns: drum, leading (its rigid part), trailing (rigid), orders."""
    return (f"{c['drum']:5.3f} {c['leading']:5.3f} {c['leading_rigid']:5.3f} "
            f"{c['trailing']:5.3f} {c['trailing_rigid']:5.3f}  {_top_orders(c)}")
