"""Scatter of one parameter: ``KEY=DIST`` parsed into a frozen :mod:`scipy.stats` distribution.

DIST (numbers in the key's unit as in parameter files: SI, degrees for angles):

- ``normal:MEAN:SD`` — Gaussian; ``normal:MEAN:SD%`` gives SD as a percentage of |MEAN|;
- ``lognormal:MEAN:SD`` (or ``SD%``) — log-normal with that mean and standard deviation of the
  value itself (MEAN > 0): σ_ln² = ln(1 + (SD/MEAN)²), median MEAN/√(1 + (SD/MEAN)²);
- ``truncnormal:MEAN:SD:LO:HI`` (or ``SD%``) — a normal(MEAN, SD) cut to LO ≤ x ≤ HI;
- ``uniform:LO:HI`` — LO < HI;
- ``triangular:LO:MODE:HI`` — LO ≤ MODE ≤ HI, LO < HI.

Samples are ``dist.ppf(u)`` of unit-cube points u from :mod:`brakegen.studies.samplers`.
u is first clipped to [:data:`TAIL`, 1 − TAIL]: the sampled range is then finite and known
before any work, so it is validated up front (each end through the parameter file's own
checks, :meth:`~brakegen.params.Brake.with_value`) and a study never meets an invalid value
half-way. A distribution whose mass outside the key's allowed range exceeds TAIL (a normal
modulus with SD = MEAN/3 puts 0.13 % of the samples below zero; 6 SD from the mean leave
1e-9) is refused, naming the key,
the fraction and what is allowed — use ``truncnormal`` or ``lognormal`` for such a key.
Clipping moves at most a fraction 2·TAIL of the samples, each to its tail quantile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.errors import InputError

#: Tail mass clipped at either end of every distribution (see the module docstring).
TAIL = 1e-9

#: The scatterable keys beyond the parameter file's numeric keys: ``friction`` (the operating
#: Coulomb coefficient, ``model.friction``), the damping ratios (``model.damping.*``) and the
#: Ritz model's support springs (``<shoe>.supports.<end>.radial|tangential``, N/m,
#: :data:`brakegen.params.SUPPORT_KEYS`; a spring absent from the file is 0, a free end, and
#: scattering it gives each design that spring). ``model.order`` is an integer choice, not a
#: scatter.
EXCLUDED = ("model.order", "model.friction")

_FORMS = {
    "normal": "normal:MEAN:SD or normal:MEAN:SD%",
    "lognormal": "lognormal:MEAN:SD or lognormal:MEAN:SD% (MEAN > 0)",
    "truncnormal": "truncnormal:MEAN:SD:LO:HI (SD or SD%)",
    "uniform": "uniform:LO:HI",
    "triangular": "triangular:LO:MODE:HI",
}


@dataclass(frozen=True)
class Scatter:
    """One scattered key: ``key`` (dotted TOML key or ``friction``), ``text`` (DIST as given) and
    ``dist`` (a frozen scipy.stats distribution in the key's unit)."""

    key: str
    text: str
    dist: object

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Values at unit-cube coordinates ``u`` (any shape), u clipped to [TAIL, 1 − TAIL]."""
        return self.dist.ppf(np.clip(u, TAIL, 1.0 - TAIL))

    @property
    def bounds(self) -> tuple[float, float]:
        """The sampled range: the quantiles TAIL and 1 − TAIL."""
        return float(self.dist.ppf(TAIL)), float(self.dist.ppf(1.0 - TAIL))


def scatterable_keys() -> tuple[str, ...]:
    from brakegen.params import SUPPORT_KEYS, SWEEPABLE_KEYS

    return ("friction",) + tuple(k for k in SWEEPABLE_KEYS if k not in EXCLUDED) + SUPPORT_KEYS


def _where(option: str, text: str) -> str:
    """How a message names the DIST: "--scatter lining.E=normal:1:2" or "--mu 'normal:1:2'"."""
    return f"{option}{text}" if option.endswith("=") else f"{option} {text!r}"


def _numbers(option: str, text: str, fields: list[str], percent_at: int | None = None):
    out, percent = [], False
    for i, f in enumerate(fields):
        f = f.strip()
        if i == percent_at and f.endswith("%"):
            f, percent = f[:-1], True
        try:
            v = float(f)
        except ValueError:
            raise InputError(f"{_where(option, text)}: {f!r} is not a number") from None
        if not math.isfinite(v):
            raise InputError(f"{_where(option, text)}: {f!r} is not finite")
        out.append(v)
    return out, percent


def parse_dist(text: str, option: str = "--scatter") -> object:
    """A frozen scipy.stats distribution from DIST (module docstring); InputError otherwise."""
    from scipy import stats

    name, _, rest = text.partition(":")
    name = name.strip().lower()
    if name not in _FORMS:
        raise InputError(f"{_where(option, text)}: unknown distribution {name!r} "
                         f"(allowed: {'; '.join(_FORMS.values())})")
    fields = rest.split(":") if rest else []
    wanted = {"normal": 2, "lognormal": 2, "truncnormal": 4, "uniform": 2, "triangular": 3}[name]
    if len(fields) != wanted:
        raise InputError(f"{_where(option, text)}: expected {_FORMS[name]}")
    if name in ("normal", "lognormal", "truncnormal"):
        (mean, sd, *bounds), percent = _numbers(option, text, fields, percent_at=1)
        if percent:
            sd = abs(mean) * sd / 100.0
        if not sd > 0:
            raise InputError(f"{_where(option, text)}: SD must be > 0 (got {fields[1].strip()})")
        if name == "normal":
            return stats.norm(loc=mean, scale=sd)
        if name == "lognormal":
            if not mean > 0:
                raise InputError(f"{_where(option, text)}: a lognormal needs MEAN > 0")
            s2 = math.log1p((sd / mean) ** 2)
            return stats.lognorm(s=math.sqrt(s2), scale=mean / math.sqrt(1.0 + (sd / mean) ** 2))
        lo, hi = bounds
        if not lo < hi:
            raise InputError(f"{_where(option, text)}: truncnormal needs LO < HI")
        a, b = (lo - mean) / sd, (hi - mean) / sd
        if stats.norm.cdf(b) - stats.norm.cdf(a) < 1e-12 and stats.norm.sf(a) - stats.norm.sf(b) < 1e-12:
            raise InputError(f"{_where(option, text)}: [LO, HI] holds no mass of normal(MEAN, SD)")
        return stats.truncnorm(a, b, loc=mean, scale=sd)
    values, _ = _numbers(option, text, fields)
    if name == "uniform":
        lo, hi = values
        if not lo < hi:
            raise InputError(f"{_where(option, text)}: uniform needs LO < HI")
        return stats.uniform(loc=lo, scale=hi - lo)
    lo, mode, hi = values
    if not (lo < hi and lo <= mode <= hi):
        raise InputError(f"{_where(option, text)}: triangular needs LO <= MODE <= HI and LO < HI")
    return stats.triang(c=(mode - lo) / (hi - lo), loc=lo, scale=hi - lo)


def parse_scatter(text: str, option: str = "--scatter") -> Scatter:
    """``KEY=DIST`` → :class:`Scatter`; the key is checked against :func:`scatterable_keys`
    (``model.friction`` is accepted as ``friction``)."""
    key, sep, dist = text.partition("=")
    key = key.strip()
    if not sep or not key or not dist.strip():
        raise InputError(f"{_where(option, text)}: expected KEY=DIST, e.g. lining.E=normal:3e8:5%")
    if key == "model.friction":
        key = "friction"
    allowed = scatterable_keys()
    if key not in allowed:
        import difflib

        near = difflib.get_close_matches(key, allowed, n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        raise InputError(f"{option} {key}: not a scatterable key{hint}; allowed: {', '.join(allowed)}")
    return Scatter(key, dist.strip(), parse_dist(dist.strip(), f"{option} {key}="))


#: The allowed interval of each kind of key (inclusive flags), for the mass check; the exact
#: limits are then checked at the sampled range's ends by the parameter file's validation.
def _allowed_interval(key: str):
    from brakegen.params import _LIMITS, _SCHEMA, MAX_FRICTION, MIN_ARC, SUPPORT_KEYS
    from brakegen.ritz_params import MAX_SPRING

    if key == "friction":
        return -MAX_FRICTION, MAX_FRICTION, "|friction| <= %g" % MAX_FRICTION
    if key in SUPPORT_KEYS:
        return 0.0, MAX_SPRING, f"a stiffness 0 <= k <= {MAX_SPRING:g} N/m, 0 a free end"
    section, _, name = key.partition(".")
    if section == "model":  # model.damping.*
        return 0.0, 1.0, "a damping ratio 0 <= ζ < 1"
    kind, unit = _SCHEMA[section][name]
    if kind == "arc":
        return MIN_ARC, 360.0, f"{MIN_ARC:g} <= arc < 360 degrees"
    if kind == "start":
        return -360.0, 360.0, "-360 <= start <= 360 degrees"
    lo, hi = _LIMITS[unit]
    return lo, hi, f"between {lo:g} and {hi:g} {unit}"


def check_support(scatter: Scatter) -> None:
    """Refuse a distribution with more than TAIL of its mass outside the key's allowed range."""
    lo, hi, allowed = _allowed_interval(scatter.key)
    outside = float(scatter.dist.cdf(lo)) + float(scatter.dist.sf(hi))
    if outside > TAIL:
        raise InputError(
            f"--scatter {scatter.key}={scatter.text}: {100 * outside:.3g} % of the samples would lie "
            f"outside the allowed range ({allowed}); narrow it, or use truncnormal/lognormal")
