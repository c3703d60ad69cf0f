"""Sensitivities of every onset of a brake: dμ_c/dp, df_onset/dp and (p/μ_c)·dμ_c/dp per key.

The systems and their derivatives come from a provider (:func:`provider_for`): the paper model's
(:mod:`brakegen.sensitivity.paper`) for ``basis = "paper"``. A provider is any function
``(brake, keys) -> list[System]`` (:class:`~brakegen.sensitivity.paper.System`: M, K0, K1, C and
{key: (dM, dK0, dK1, dC)}); the Ritz model's, from derivative kernels of its blocks, is to come
(``basis = "ritz"`` is refused until then).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from brakegen.errors import InputError
from brakegen.params import Brake
from brakegen.sensitivity import eigen, paper


@dataclass(frozen=True)
class ParameterSensitivity:
    """One parameter's effect on one onset.

    ``value``: the key's value (file units); ``d_mu_c``: dμ_c/dp (per unit of the key);
    ``d_frequency_hz``: df_onset/dp (Hz per unit); ``normalised``: (p/μ_c)·dμ_c/dp — the
    percentage change of μ_c per percent of p (0 for a key whose value is 0, e.g. a start at 0°).
    """

    key: str
    value: float
    d_mu_c: float
    d_frequency_hz: float
    normalised: float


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
    if brake.model.basis != "paper":
        raise InputError(
            f'model.basis = "{brake.model.basis}": sensitivities exist for the paper model only so far '
            '(the Ritz model needs derivative kernels of its blocks; allowed: "paper")'
        )
    return paper.systems


def default_keys(brake: Brake) -> list[str]:
    return paper.default_keys(brake)


def check_keys(brake: Brake, keys, flag: str = "--wrt") -> list[str]:
    provider_for(brake)
    return paper.check_keys(brake, keys, flag)


def onset_sensitivities(brake: Brake, keys=None, mu_max: float = 2.0) -> list[OnsetSensitivity]:
    """Every drum order's onset in 0 ≤ μ ≤ mu_max (in the configured direction), with the
    sensitivities to ``keys`` (default :func:`default_keys`). Orders without an onset are left out."""
    from brakegen.stability import flutter_onset

    provider = provider_for(brake)
    keys = default_keys(brake) if keys is None else check_keys(brake, keys)
    out = []
    for system in provider(brake, keys):
        onset = flutter_onset(system.M, system.K0, system.K1, C=system.C, p_max=mu_max)
        if onset is None:
            continue
        mu_c, f = float(onset.p), float(onset.frequency_hz)
        if onset.start != "interior" or mu_c == 0.0:
            out.append(OnsetSensitivity(system.label, mu_c, f, [], note=(
                f"unstable from mu = 0 ({onset.start}): mu_c stays 0 under small changes, no derivative")))
            continue
        ders = eigen.onset_derivatives(system.M, system.K0, system.K1, system.C, mu_c, onset.omega, system.derivatives)
        rows = []
        for key in keys:
            value = float(brake.value(key))
            dmu, dfreq = ders[key]
            rows.append(ParameterSensitivity(key, value, float(dmu), float(dfreq), float(value / mu_c * dmu)))
        rows.sort(key=lambda r: (-abs(r.normalised), r.key))
        out.append(OnsetSensitivity(system.label, mu_c, f, rows))
    return out


def percent_phrase(row: ParameterSensitivity, mu_c: float, step: float = 0.10) -> str:
    """'raise lining.E 10 % -> mu_c +3.1 %' (linearised)."""
    if row.value == 0.0:
        return f"move {row.key} by +1 -> mu_c {100 * row.d_mu_c / mu_c:+.3g} % (value 0: no relative change)"
    return f"raise {row.key} {100 * step:g} % -> mu_c {100 * step * row.normalised:+.3g} %"


def _finite(x: float) -> bool:
    return math.isfinite(x)
