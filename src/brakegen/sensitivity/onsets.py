"""Sensitivities of every onset of a brake: dμ_c/dp, df_onset/dp and (p/μ_c)·dμ_c/dp per key.

The systems and their derivatives come from a provider (:func:`provider_for`): the paper model's
(:mod:`brakegen.sensitivity.paper`, one 4-DOF system per drum order) for ``basis = "paper"``, the
Ritz model's (:mod:`brakegen.sensitivity.ritz`, one whole-brake system) for ``basis = "ritz"``.
A provider is a module with ``systems(brake, keys) -> list[System]``
(:class:`~brakegen.sensitivity.paper.System`: M, K0, K1, C and {key: (dM, dK0, dK1, dC)}),
``default_keys`` and ``check_keys``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from brakegen.params import Brake
from brakegen.sensitivity import eigen, paper


@dataclass(frozen=True)
class ParameterSensitivity:
    """One parameter's effect on one onset.

    ``value``: the key's value (file units); ``d_mu_c``: dμ_c/dp (per unit of the key);
    ``d_frequency_hz``: df_onset/dp (Hz per unit); ``normalised``: (p_ref/μ_c)·dμ_c/dp with
    ``scale`` = p_ref (:func:`scale`): the percentage change of μ_c per percent of p — for a
    shoe's start angle, whose value is a position (0° as good an origin as any), per shift of
    the shoe by 1 % of its arc; 0 for another key whose value is 0 (a support spring of 0 N/m:
    its d_mu_c still says what a stiffness there does).
    """

    key: str
    value: float
    d_mu_c: float
    d_frequency_hz: float
    normalised: float
    scale: float


def scale(brake: Brake, key: str) -> float:
    """The p_ref of a key's normalised sensitivity (file units): its value, except for a shoe's
    start angle (``<shoe>.start``, a position on the drum whose origin is arbitrary — normalised
    by its value, the leading shoe's start at 0° read as no effect at all, and the trailing one's
    at 180° or −180° as twice one at 90°), which is normalised by that shoe's arc (degrees)."""
    shoe, _, name = key.rpartition(".")
    if name == "start" and shoe in ("leading", "trailing"):
        return float(brake.value(f"{shoe}.arc"))
    return float(brake.value(key))


@dataclass(frozen=True)
class OnsetSensitivity:
    """One onset (``label``: the drum order, "S = 2") and its sensitivities, ranked by
    |normalised| (largest first). ``note`` says why there are none (onset at μ = 0)."""

    label: str
    mu_c: float
    frequency_hz: float
    sensitivities: list[ParameterSensitivity] = field(default_factory=list)
    note: str = ""


def provider_for(brake: Brake):
    """The provider module of the brake's basis: :mod:`~brakegen.sensitivity.paper` or
    :mod:`~brakegen.sensitivity.ritz` (each with ``systems``, ``default_keys``, ``check_keys``)."""
    from brakegen.sensitivity import ritz

    if brake.model.basis == "ritz":
        return ritz
    return paper


def default_keys(brake: Brake) -> list[str]:
    return provider_for(brake).default_keys(brake)


def check_keys(brake: Brake, keys, flag: str = "--wrt") -> list[str]:
    return provider_for(brake).check_keys(brake, keys, flag)


def _found(brake: Brake, keys, mu_max: float, ritz_onsets=None):
    """[(System with derivatives, [(label, μ_c, ω_c, f_c, start)] of its onsets)]."""
    import math as _m

    if brake.model.basis == "ritz":
        from brakegen import ritz_analysis
        from brakegen.convergence import label
        from brakegen.sensitivity import ritz

        sys, found = ritz_onsets if ritz_onsets is not None else (ritz_analysis.system(brake), None)
        if found is None:
            found = ritz_analysis.onsets(brake, mu_max, sys=sys)
        [system] = ritz.systems(brake, keys, sys=sys)
        return [(system, [(label(o.content), float(o.mu_c), 2 * _m.pi * o.frequency_hz, float(o.frequency_hz),
                           "interior", o.growth_law) for o in found])]
    from brakegen.stability import flutter_onset

    out = []
    for system in paper.systems(brake, keys):
        onset = flutter_onset(system.M, system.K0, system.K1, C=system.C, p_max=mu_max)
        if onset is not None:
            out.append((system, [(system.label, float(onset.p), float(onset.omega), float(onset.frequency_hz),
                                  onset.start, onset.growth_law)]))
    return out


def onset_sensitivities(brake: Brake, keys=None, mu_max: float = 2.0, ritz_onsets=None) -> list[OnsetSensitivity]:
    """Every onset in 0 ≤ μ ≤ mu_max (in the configured direction) with the sensitivities to
    ``keys`` (default :func:`default_keys`): paper basis, the first onset of every drum order
    (orders without one are left out); Ritz basis, every onset of the whole brake below f_max
    (:func:`brakegen.ritz_analysis.onsets`, labelled by content, :func:`brakegen.convergence.label`),
    by μ_c. ``ritz_onsets``: (system, onsets) of :mod:`brakegen.ritz_analysis` for this brake and
    ``mu_max`` when already computed (the report), so the scan is not repeated."""
    keys = default_keys(brake) if keys is None else check_keys(brake, keys)
    out = []
    f_max = brake.model.ritz.f_max if brake.model.basis == "ritz" else None
    for system, found in _found(brake, keys, mu_max, ritz_onsets):
        for label, mu_c, omega, f, start, law in found:
            if start != "interior" or mu_c == 0.0:
                out.append(OnsetSensitivity(label, mu_c, f, [], note=(
                    f"unstable from mu = 0 ({start}): mu_c stays 0 under small changes, no derivative")))
                continue
            try:
                if (system.C is not None and np.any(system.C) and law != "linear") or law == "edge":
                    # a damped pair neutral until it meets (or an onset on the band's edge): the
                    # onset is their coalescence, not one branch's σ = 0, which the crossing
                    # formula differentiates (0.2–40 % off on unusual brakes,
                    # bench/hostile_answers.py); undamped on the band's edge (a pair met more
                    # than 1e-3·μ_c before): the edge, not the meeting the coalescence
                    # formula differentiates (18 % off, hostile_answers seed 8)
                    ders = _meeting_derivatives(system, mu_c, f, {k: float(brake.value(k)) for k in keys}, f_max)
                else:
                    ders = eigen.onset_derivatives(system.M, system.K0, system.K1, system.C, mu_c, omega,
                                                   system.derivatives)
            except ValueError as exc:  # a coalescence the pair cannot be isolated at
                out.append(OnsetSensitivity(label, mu_c, f, [], note=f"no derivative: {exc}"))
                continue
            rows = []
            for key in keys:
                value, ref = float(brake.value(key)), scale(brake, key)
                dmu, dfreq = ders[key]
                rows.append(ParameterSensitivity(key, value, float(dmu), float(dfreq), float(ref / mu_c * dmu), ref))
            rows.sort(key=lambda r: (-abs(r.normalised), r.key))
            out.append(OnsetSensitivity(label, mu_c, f, rows))
    return out


#: The meeting onsets' central differences: each parameter moved by this fraction of its value
#: and by half of it, extrapolated (Richardson: error O(h⁴)) — not smaller: where a nearly
#: defective pair meets, its place carries round-off far above the solver's 1e-12 (its two
#: eigenvalues are apart by ~√ε of their size); the moved brakes' onsets are scanned up to
#: μ_c(1 + _FD_WINDOW).
_FD_STEP = 1e-4
_FD_WINDOW = 1e-2


def _meeting_derivatives(system, mu_c: float, f_c: float, values: dict, f_max) -> dict:
    """{key: (dμ_c/dp, df/dp [Hz per unit p])} of a damped pair's meeting (or an onset on the
    band's edge) by central differences of the solver's own onset: the matrices moved along
    their derivatives (``system.derivatives``: {key: (dM, dK0, dK1, dC)}) by ±h = ±_FD_STEP·|p|
    (and ±h/2; ``values``: p of each key), their onsets scanned from μ = 0 as the brake's were (the
    solver's windows are relative to μ: a scan started near μ_c would apply others) — the one
    nearest μ_c within 0.1 % of f_c."""
    from brakegen.stability import flutter_onsets

    def onset(M, K0, K1, C) -> tuple[float, float]:
        found = [o for o in flutter_onsets(M, K0, K1, C, p_max=(1 + _FD_WINDOW) * mu_c, f_max_hz=f_max)
                 if o.start == "interior" and abs(o.frequency_hz - f_c) <= 1e-3 * f_c]
        if not found:
            raise ValueError("the moved brakes' onset was not found near it (central differences)")
        o = min(found, key=lambda o: abs(o.p - mu_c))
        return o.p, o.frequency_hz

    base = (system.M, system.K0, system.K1, system.C)
    out = {}
    for key, d in system.derivatives.items():
        slopes, h0 = [], _FD_STEP * (abs(values[key]) or 1.0)
        for h in (h0, 0.5 * h0):
            ends = [onset(*(X if dX is None else X + sign * h * dX for X, dX in zip(base, d))) for sign in (1, -1)]
            slopes.append(np.array([(ends[0][0] - ends[1][0]) / (2 * h), (ends[0][1] - ends[1][1]) / (2 * h)]))
        best = slopes[1] + (slopes[1] - slopes[0]) / 3
        out[key] = (float(best[0]), float(best[1]))
    return out


def _finite(x: float) -> bool:
    return math.isfinite(x)
