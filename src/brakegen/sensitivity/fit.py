"""Model updating: fit free parameters so that the μ = 0 frequencies match measured ones.

Measured: a CSV with a ``frequency_hz`` column (Hz, > 0) and optionally ``weight`` (> 0,
default 1), ``drum_order`` (the S the mode belongs to), ``component`` (``drum``, ``leading`` or
``trailing``: the part holding most of the mode's kinetic energy) and ``label`` (free text,
echoed). Each measured frequency is paired with one model mode (paper basis: the μ = 0
frequencies of every drum order of the model; Ritz basis: the whole brake's μ = 0 frequencies
below f_max): one-to-one, minimising Σ |ln(f_measured / f_model)| plus a content tie-break
where a row gives its drum order or component (:func:`pair`;
``scipy.optimize.linear_sum_assignment``), among the modes of the given (dominant) drum order
and component where they are given; the pairing is made on the starting model, and again on the
fitted one until it no longer changes (at most 5 rounds).

Residuals r_i = w_i (f_model,i − f_i)/f_i (relative, so modes of every frequency weigh alike);
unknowns x_k = p_k/c_k with c_k = |p_k,start| (the bounds' width where the start is 0: an angle, a
free end's spring); ``scipy.optimize.least_squares`` (trust region reflective, within
the bounds) with the analytic Jacobian J_ik = w_i x-scaled df_i/dp_k / f_i (frequency
derivatives of :func:`brakegen.sensitivity.eigen.frequency_derivatives` from the provider's
matrix derivatives, :mod:`brakegen.sensitivity.paper` or :mod:`brakegen.sensitivity.ritz`). Covariance of p: s² (JᵀJ)⁻¹ in x, s² = Σ r²/(m − n) (m measured, n free; with
m = n there is no residual to estimate s from, and the standard errors are not given);
correlation from it. Identifiability: the singular values of the column-normalised J; a
direction with σ/σ_max < :data:`UNIDENTIFIABLE` is a combination of parameters the frequencies
do not determine — reported (its keys and coefficients in x: ln p where the start is > 0), its
standard errors are not given, nothing is fixed silently.

Local minima. Paired by frequency, the residuals are continuous but kinked where two model modes
cross (the pairing swaps there), and a kink makes a local minimum the trust region stops in: on
the reference brake, data made at trailing.start = 184° and fitted from 180° stopped at 181.786°
(rms 0.28 %, "± 0.32°") on the near side of the S = 2 pair's crossing at 182.6°. So the residual
is also evaluated at :data:`STARTS` quasi-random points within the bounds (scrambled Sobol',
seed 0; log-uniform in p where the lower bound is > 0), each paired on its own, and a local fit
runs from the :data:`LOCAL_STARTS` best of them (a probe of :data:`PROBE_NFEV` evaluations per
parameter on the point's pairing, then in full from each probe that ends within
:data:`PROMISING` × the best minimum so far, away from the minima found) — unless the fit from the file's values matches
the data to round-off (rms < :data:`EXACT`: nothing can be lower); the best minimum is returned
and the others found are listed (:attr:`FitResult.minima`). How often it matters
(``bench/fit_recovery.py``: the 10 lowest frequencies, exact, made at random values of one or two
of lining.E, drum.E, shoe.E, lining.thickness (×⅓ … 3), the arcs (±10°), trailing.start (±12°)):
the fit from the file's values recovered them in 24 of 30 cases on a small Ritz basis and 29 of
40 on the paper basis, the search in 30 of 30 and 39 of 40. A search, not a proof: a basin
narrower than the points' spacing can be missed.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field

import numpy as np

from brakegen.errors import InputError
from brakegen.params import Brake
from brakegen.sensitivity import eigen, onsets, paper

#: Relative singular value (of the column-normalised Jacobian) below which a direction of the
#: parameters is unidentifiable from the frequencies.
UNIDENTIFIABLE = 1e-6

#: A free parameter whose normalised effect (p/f)·df/dp on every paired frequency is below this
#: moves no frequency (bad input).
NO_EFFECT = 1e-9

#: Weight of the content tie-break in the pairing cost (:func:`pair`): a content mismatch costs
#: as much as a frequency 1 % off, so content decides between modes of close frequency only.
TIE = 0.01

#: Quasi-random points of the bounds at which the residual is evaluated, looking for a better
#: basin than the fit from the file's values (module docstring; ``brakegen fit --starts``).
STARTS = 16
#: Local fits run from this many of the best of those points.
LOCAL_STARTS = 3
#: Evaluations (per free parameter) of a probe from one of those points.
PROBE_NFEV = 10
#: A probe is continued in full when its cost is below the best minimum so far, or below this
#: multiple of it and farther than :data:`NEAR` (a fraction of the bounds, in the sampling
#: coordinate) from every minimum found.
PROMISING = 2.0
NEAR = 1e-2
#: A fit whose rms relative residual is below this matches the data to round-off: no other
#: minimum can be lower (the cost is ≥ 0), so no search follows it.
EXACT = 1e-9
#: Two minima are the same when their values differ by less than this fraction of the bounds
#: (in the sampling coordinate: ln p, or p where the lower bound is ≤ 0).
SAME_MINIMUM = 1e-4

#: The angle keys of a shoe (degrees): ×100 is no range for them, so their bounds are asked for.
ANGLES = ("start", "arc")

COLUMNS = ("frequency_hz", "weight", "drum_order", "component", "label")
COMPONENTS = ("trailing", "leading", "drum")


@dataclass(frozen=True)
class Measured:
    frequency_hz: np.ndarray
    weight: np.ndarray
    drum_order: list  # int or None per row
    label: list  # str per row
    component: list = None  # "drum" | "leading" | "trailing" | None per row


@dataclass(frozen=True)
class Free:
    """A free parameter: its key, the file's value, and the bounds (the file's units)."""

    key: str
    start: float
    lo: float
    hi: float

    @property
    def scale(self) -> float:
        """c of the fit's unknown x = p/c: |start|, or the bounds' width where the start is 0."""
        return abs(self.start) or self.hi - self.lo

    @property
    def logarithmic(self) -> bool:
        """Whether starts are sampled log-uniformly (the bounds positive) or uniformly."""
        return self.lo > 0


@dataclass
class FitResult:
    brake: Brake
    free: list[Free]
    values: np.ndarray
    std_errors: list  # float or None
    correlation: np.ndarray  # NaN where undefined
    measured: Measured
    model_hz: np.ndarray  # paired model frequencies at the fit
    pairs: list  # (drum order, mode index) per measured row
    unidentifiable: list = field(default_factory=list)  # [{keys: coefficient}]
    cost: float = 0.0
    nfev: int = 0
    status: str = ""
    at_bound: list = field(default_factory=list)  # "lower" | "upper" | None per free parameter
    #: the other local minima found: (values, rms relative residual, whether it is the fit from
    #: the file's values), best first
    minima: list = field(default_factory=list)
    starts: int = 0  # quasi-random points drawn
    skipped: int = 0  # of them: no valid brake there, or no model mode to pair a row with
    from_start: bool = True  # whether the returned minimum is the fit from the file's values

    @property
    def residuals_hz(self) -> np.ndarray:
        return self.model_hz - self.measured.frequency_hz


def read_measured(path: str) -> Measured:
    """The measured CSV (see the module docstring); InputError naming the row/column."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise InputError(f"--measured {path}: cannot read ({exc.strerror or exc})") from None
    return parse_measured(text, path)


def parse_measured(text: str, where: str = "<csv>") -> Measured:
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError(f"--measured {where}: empty file (need a header with frequency_hz)")
    header = [h.strip() for h in rows[0]]
    if "frequency_hz" not in header:
        raise InputError(f"--measured {where}: no frequency_hz column (header: {', '.join(header)}; "
                         f"columns allowed: {', '.join(COLUMNS)})")
    for h in header:
        if h not in COLUMNS:
            raise InputError(f"--measured {where}: unknown column {h!r} (allowed: {', '.join(COLUMNS)})")
    if len(set(header)) != len(header):
        raise InputError(f"--measured {where}: a column is given twice ({', '.join(header)})")
    col = {h: i for i, h in enumerate(header)}
    f, w, S, labels, parts = [], [], [], [], []
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"--measured {where} line {n}: {len(row)} fields for {len(header)} columns")
        cell = {h: row[i].strip() for h, i in col.items()}
        try:
            fv = float(cell["frequency_hz"])
        except ValueError:
            raise InputError(f"--measured {where} line {n}: frequency_hz {cell['frequency_hz']!r} is not a number") from None
        if not (math.isfinite(fv) and fv > 0):
            raise InputError(f"--measured {where} line {n}: frequency_hz {cell['frequency_hz']} must be a finite number > 0")
        wv = 1.0
        if cell.get("weight", ""):
            try:
                wv = float(cell["weight"])
            except ValueError:
                wv = float("nan")
            if not (math.isfinite(wv) and wv > 0):
                raise InputError(f"--measured {where} line {n}: weight {cell['weight']!r} must be a finite number > 0")
        sv = None
        if cell.get("drum_order", ""):
            try:
                sv = int(cell["drum_order"])
            except ValueError:
                raise InputError(f"--measured {where} line {n}: drum_order {cell['drum_order']!r} is not an integer") from None
        part = cell.get("component", "") or None
        if part is not None and part not in COMPONENTS:
            raise InputError(f"--measured {where} line {n}: component {part!r} (allowed: {', '.join(COMPONENTS)})")
        f.append(fv)
        w.append(wv)
        S.append(sv)
        labels.append(cell.get("label", ""))
        parts.append(part)
    if not f:
        raise InputError(f"--measured {where}: no frequencies (only a header)")
    return Measured(np.array(f), np.array(w), S, labels, parts)


def parse_free(text: str, brake: Brake) -> list[Free]:
    """``KEY[=LO:HI],…`` → free parameters. Bounds in the file's units, each a valid value of the
    key; without them start/100 … start·100 where the start is > 0 (moduli, densities, sections,
    springs) — an angle (:data:`ANGLES`), or a start of 0 (a free end's spring), needs them
    given. Values of a default range outside the key's limits are skipped by the search
    (:func:`fit`)."""
    out: list[Free] = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise InputError(f"--free {text!r}: empty entry (give KEY[=LO:HI],... e.g. lining.E=1e8:1e9)")
        key, _, bounds = item.partition("=")
        key = key.strip()
        onsets.check_keys(brake, [key], flag="--free")
        if key in [f.key for f in out]:
            raise InputError(f"--free {key}: given twice")
        start = float(brake.value(key))
        if bounds:
            try:
                lo_text, hi_text = bounds.split(":")
                lo, hi = float(lo_text), float(hi_text)
            except ValueError:
                raise InputError(f"--free {item}: bounds must read LO:HI (two numbers)") from None
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise InputError(f"--free {item}: bounds must be finite")
            if not lo < hi:
                raise InputError(f"--free {item}: LO must be below HI (bound order)")
            if not lo <= start <= hi:
                raise InputError(f"--free {item}: the starting value {start:g} is outside [{lo:g}, {hi:g}]")
            for v in (lo, hi):
                try:
                    brake.with_value(key, v)
                except InputError as exc:
                    raise InputError(f"--free {item}: bound {v:g}: {exc}") from None
        elif key.rpartition(".")[2] in ANGLES:
            raise InputError(f"--free {key}: give its bounds in degrees, {key}=LO:HI (an angle has no "
                             f"default range; e.g. {key}={start - 10:g}:{start + 10:g})")
        elif start <= 0:
            raise InputError(f"--free {key}: give its bounds, {key}=LO:HI (its starting value {start:g} "
                             f"has no default range start/100 ... start*100)")
        else:
            lo, hi = start / 100.0, start * 100.0
        out.append(Free(key, start, lo, hi))
    return out


def _model(brake: Brake, free: list[Free], values):
    for f, v in zip(free, values):
        brake = brake.with_value(f.key, float(v))
    return brake


def model_frequencies(brake: Brake, keys, contents: list | None = None, sys=None,
                      below_f_max: bool = True) -> tuple[list, np.ndarray, dict]:
    """μ = 0 frequencies (Hz) of the model: (labels [(S, i, dominant component)], f (n,),
    {key: df (n,)}). Paper basis: every mode of every drum order (i: the mode within its order);
    Ritz basis: the whole brake's modes below f_max (i: the index among them, S the drum order
    holding most of the drum's energy). ``contents``: if a list, it receives each mode's content
    (kinetic-energy shares by name, adding to 1: per drum order and component for the paper
    basis, per drum order and shoe rigid/flexural part for the Ritz basis) in the same order.
    ``sys``: the Ritz brake's system if already assembled (:func:`brakegen.ritz_analysis.system`).
    ``below_f_max`` False (Ritz basis): f and df of every mode of the basis, ascending — the
    modes below f_max are its first entries — and no labels (the fit's residuals: a paired mode
    may cross f_max during a step)."""
    import scipy.linalg

    if brake.model.basis == "ritz":
        return _ritz_frequencies(brake, keys, contents, sys, below_f_max)
    from brakegen.assembly import energy_shares

    systems = paper.systems(brake, keys)
    labels, f, df = [], [], {k: [] for k in keys}
    for S, s in zip(brake.model.drum_orders, systems):
        omega, dw = eigen.frequency_derivatives(s.M, s.K0, {k: (d[0], d[1]) for k, d in s.derivatives.items()})
        shares = energy_shares(s.M, scipy.linalg.eigh(s.K0, s.M)[1])
        for i in range(len(omega)):
            labels.append((int(S), i, COMPONENTS[int(np.argmax(shares[:, i]))]))
            if contents is not None:
                contents.append({f"S={S} {c}": float(shares[k, i]) for k, c in enumerate(COMPONENTS)})
        f.append(omega / (2 * math.pi))
        for k in keys:
            df[k].append(dw[k] / (2 * math.pi))
    return labels, np.concatenate(f), {k: np.concatenate(v) for k, v in df.items()}


def frequencies(brake: Brake, sys=None, below_f_max: bool = True) -> np.ndarray:
    """The model frequencies (Hz) of :func:`model_frequencies`, in its order, without labels or
    derivatives (the Ritz basis: one assembly — none if ``sys`` is given — and one symmetric
    eigenvalue solve; ``below_f_max`` as there)."""
    if brake.model.basis != "ritz":
        return model_frequencies(brake, [])[1]
    import scipy.linalg

    from brakegen import ritz_analysis

    sys = ritz_analysis.system(brake) if sys is None else sys
    # the same solve and arithmetic as frequency_derivatives: the residuals and the Jacobian
    # see bitwise the same frequencies
    f = np.sqrt(np.maximum(scipy.linalg.eigh(sys.K0, sys.M)[0], 0.0)) / (2 * math.pi)
    return f[f < brake.model.ritz.f_max] if below_f_max else f


def _ritz_frequencies(brake: Brake, keys, contents, sys=None, below_f_max: bool = True):
    from brakegen import ritz_analysis
    from brakegen.sensitivity import ritz

    sys = ritz_analysis.system(brake) if sys is None else sys
    [s] = ritz.systems(brake, keys, sys=sys)
    omega, dw, X = eigen.frequency_derivatives(s.M, s.K0, {k: (d[0], d[1]) for k, d in s.derivatives.items()},
                                               vectors=True)
    f = omega / (2 * math.pi)
    if not below_f_max:
        return [], f, {k: dw[k] / (2 * math.pi) for k in keys}
    keep = np.nonzero(f < brake.model.ritz.f_max)[0]
    labels = []
    for n, c in enumerate(ritz_analysis.contents(s.M, sys.layout, X[:, keep])):
        S = max(c["drum_orders"], key=lambda o: c["drum_orders"][o]) if c["drum_orders"] else None
        labels.append((None if S is None else int(S), n, max(COMPONENTS, key=lambda p: c[p])))
        if contents is not None:
            contents.append({**{f"drum S={o}": v for o, v in c["drum_orders"].items()},
                             **{f"{sh}_{part}": c[f"{sh}_{part}"] for sh in ("leading", "trailing")
                                for part in ("rigid", "flexural")}})
    return labels, f[keep], {k: dw[k][keep] / (2 * math.pi) for k in keys}


def _affinity(S, part, content: dict) -> float:
    """How well a mode's content fits a measured row's drum order and component (0 … 1; the
    mean of the drum order's share and the component's share over the ones given)."""
    got = []
    if S is not None:
        got.append(sum(v for k, v in content.items() if k == f"drum S={S}" or k.startswith(f"S={S} ")))
    if part is not None:
        got.append(sum(v for k, v in content.items() if k.startswith(f"{part}_") or k.endswith(f" {part}")
                       or (part == "drum" and k.startswith("drum S="))))
    return float(np.mean(got)) if got else 1.0


def pair(measured: Measured, labels, f_model, contents=None) -> list[int]:
    """Model mode index for each measured row: one-to-one, least Σ cost with
    cost = |ln(f/f_model)| + :data:`TIE`·(1 − affinity).

    The affinity (``contents`` given: each model mode's content) is how much of the mode's
    kinetic energy is in the row's drum order and component, where the CSV gives them (1
    otherwise: a row without labels is paired by frequency alone). It breaks ties between modes
    of close frequency (within about TIE relative) — on the Ritz basis, where every mode mixes
    drum orders and components, the mode with most of the row's order wins over a neighbour that
    merely has it as its largest share. Modes whose dominant drum order or component is not the
    row's are excluded."""
    from scipy.optimize import linear_sum_assignment

    m = len(measured.frequency_hz)
    if m > len(f_model):
        orders = sorted({s for s, _, _ in labels if s is not None})
        which = f"drum orders {orders}" if orders else "none below the model's f_max"
        raise InputError(f"--measured: {m} frequencies but the model has only {len(f_model)} modes "
                         f"({which}; add drum orders or modes to the model, or raise f_max)")
    cost = np.abs(np.log(measured.frequency_hz[:, None] / np.maximum(f_model[None, :], 1e-300)))
    parts = measured.component or [None] * m
    if contents is not None:
        for r in range(m):
            if measured.drum_order[r] is not None or parts[r] is not None:
                cost[r] += [TIE * (1.0 - _affinity(measured.drum_order[r], parts[r], c)) for c in contents]
    for r, (S, part) in enumerate(zip(measured.drum_order, parts)):
        if S is not None:
            if S not in {s for s, _, _ in labels}:
                raise InputError(f"--measured row {r + 1}: drum_order {S} is not among the model's drum orders")
            cost[r, [s != S for s, _, _ in labels]] = 1e6
        if part is not None:
            cost[r, [c != part for _, _, c in labels]] = 1e6
    rows, cols = linear_sum_assignment(cost)
    out = [0] * m
    for r, c in zip(rows, cols):
        if cost[r, c] >= 1e6:
            raise InputError(f"--measured row {r + 1}: no model mode left for it (drum order "
                             f"{measured.drum_order[r]}, component {parts[r]}): too many rows of that kind")
        out[r] = int(c)
    return out


def start_points(free: list[Free], count: int) -> np.ndarray:
    """(count, n) quasi-random values of the free parameters within their bounds (file units):
    scrambled Sobol' points of seed 0, log-uniform where :attr:`Free.logarithmic`."""
    from scipy.stats import qmc

    if count <= 0:
        return np.empty((0, len(free)))
    u = qmc.Sobol(d=len(free), scramble=True, seed=0).random(count)
    cols = [np.exp(np.log(f.lo) + u[:, k] * (np.log(f.hi) - np.log(f.lo))) if f.logarithmic
            else f.lo + u[:, k] * (f.hi - f.lo) for k, f in enumerate(free)]
    return np.stack(cols, axis=1)


def _sampling(free: list[Free], values) -> np.ndarray:
    """Values in the sampling coordinate of :func:`start_points`, each bound range mapped to [0, 1]."""
    return np.array([(math.log(v) - math.log(f.lo)) / (math.log(f.hi) - math.log(f.lo)) if f.logarithmic
                     else (v - f.lo) / (f.hi - f.lo) for f, v in zip(free, values)])


def fit(brake: Brake, measured: Measured, free: list[Free], *, tol: float = 1e-14, max_rounds: int = 5,
        starts: int = STARTS, local_starts: int = LOCAL_STARTS) -> FitResult:
    """Fit ``free`` to ``measured`` (see the module docstring): the local fit from the file's
    values and, with ``starts`` > 0 and that fit not exact, from the ``local_starts`` best of
    that many quasi-random points."""
    from scipy.optimize import least_squares

    onsets.provider_for(brake)
    n, m = len(free), len(measured.frequency_hz)
    if m < n:
        raise InputError(f"--measured: {m} frequencies for {n} free parameters (need at least as many frequencies)")
    keys = [f.key for f in free]
    fm, w = measured.frequency_hz, measured.weight
    scale = np.array([f.scale for f in free])
    contents: list = []
    labels, f0, df0 = model_frequencies(brake, keys, contents)
    chosen0 = pair(measured, labels, f0, contents)
    for f, c in zip(free, scale):
        effect = np.abs(df0[f.key][chosen0] * c / f0[chosen0])
        if not np.any(effect > NO_EFFECT):
            raise InputError(f"--free {f.key}: moves none of the paired frequencies "
                             f"(largest (c/f)·df/dp {effect.max():.1e}, c = {c:g}); it cannot be fitted from them")
    cache: dict = {}

    def evaluate(x, derivatives: bool = True):
        # the residuals need the frequencies only: their derivatives (a batched assembly per
        # key) are made when the Jacobian is asked for at that point
        k = tuple(np.asarray(x, dtype=float))
        if k not in cache or (derivatives and cache[k][1] is None):
            model, sys = cache.pop(k, (None, None, _model(brake, free, x * scale), None))[2:]
            cache.clear()
            if brake.model.basis == "ritz" and sys is None:
                from brakegen import ritz_analysis

                sys = ritz_analysis.system(model)  # kept: the Jacobian at this point reuses it
            # every mode of the basis, not only those below f_max: a mode paired below f_max
            # may cross it during a step (its index then lay beyond the modes below f_max: an
            # IndexError, a traceback of `brakegen fit`); the pairing itself stays below f_max
            if derivatives:
                # (no labels: the Jacobian does not need the modes' contents, a fifth of a fit's time)
                cache[k] = (*model_frequencies(model, keys, sys=sys, below_f_max=False)[1:], model, sys)
            else:
                cache[k] = (frequencies(model, sys, below_f_max=False), None, model, sys)
        return cache[k][:2]

    def residuals(x, chosen):
        f, _ = evaluate(x, derivatives=False)
        return w * (f[chosen] - fm) / fm

    def jacobian(x, chosen):
        _, df = evaluate(x)
        return np.stack([w * df[k][chosen] * s / fm for k, s in zip(keys, scale)], axis=1)

    lo = np.array([f.lo for f in free]) / scale
    hi = np.array([f.hi for f in free]) / scale

    def local(x, chosen, rounds=max_rounds, max_nfev=200 * n) -> dict:
        """The trust region from x, re-paired on its result until the pairing holds."""
        nfev = 0
        for _ in range(rounds):
            sol = least_squares(residuals, x, jac=jacobian, bounds=(lo, hi), args=(chosen,), method="trf",
                                xtol=tol, ftol=tol, gtol=tol, x_scale="jac", max_nfev=max_nfev)
            x, nfev = sol.x, nfev + sol.nfev
            # re-paired on the frequencies and contents alone (no derivatives), on the system
            # the last evaluation assembled
            evaluate(x, derivatives=False)
            model, sys = cache[tuple(np.asarray(x, dtype=float))][2:]
            contents = []
            labels, f_fit, _ = model_frequencies(model, [], contents, sys=sys)
            again = pair(measured, labels, f_fit, contents)
            if again == chosen:
                break
            chosen = again
        r = residuals(x, chosen)
        return {"x": x, "chosen": chosen, "nfev": nfev, "sol": sol, "f": f_fit, "labels": labels,
                "cost": float(0.5 * r @ r)}

    found = [{**local(np.array([f.start for f in free]) / scale, chosen0), "from_start": True}]
    nfev = found[0]["nfev"]
    # the other basins: the residual, paired on its own, at quasi-random points of the bounds
    labelled = any(S is not None for S in measured.drum_order) or any(measured.component or [])
    exact = math.sqrt(2.0 * found[0]["cost"] / float(np.sum(w**2))) < EXACT
    scanned, points = [], start_points(free, 0 if exact else starts)
    for p in points:
        try:
            model = _model(brake, free, p)
            if labelled:
                contents = []
                labels, f, _ = model_frequencies(model, [], contents)
            else:
                f, contents = frequencies(model), None
                labels = [(None, i, None) for i in range(len(f))]
            chosen = pair(measured, labels, f, contents)
        except InputError:  # an invalid combination of the values (shoes overlap), or too few modes there
            continue
        r = w * (f[chosen] - fm) / fm
        scanned.append((float(0.5 * r @ r), p / scale, chosen))
    nfev += len(scanned)
    # a short probe (one pairing, PROBE_NFEV·n evaluations) from each of the best points; a
    # probe that ends below the best minimum so far — or within PROMISING of it, away from the
    # minima found — is then fitted in full (best first): a better minimum, or a second one
    # about as good (a better probe near a minimum is not skipped: kinks part basins closely)
    probes = []
    for cost, x, chosen in sorted(scanned, key=lambda t: t[0])[:local_starts]:
        try:
            probes.append(local(x, chosen, rounds=1, max_nfev=PROBE_NFEV * n))
        except InputError:  # the trust region stepped onto an invalid combination
            continue
        nfev += probes[-1]["nfev"]
    for probe in sorted(probes, key=lambda d: d["cost"]):
        best = min(d["cost"] for d in found)
        if probe["cost"] >= PROMISING * best:
            break
        u = _sampling(free, probe["x"] * scale)
        if probe["cost"] >= best and any(np.max(np.abs(u - _sampling(free, d["x"] * scale))) < NEAR for d in found):
            continue  # not better, and on its way to a minimum already found
        try:
            found.append({**local(probe["x"], probe["chosen"]), "from_start": False})
        except InputError:
            continue
        nfev += found[-1]["nfev"]
    found.sort(key=lambda d: d["cost"])
    distinct = []  # best first; a minimum reached from several starts once (from the file's values if one was)
    for d in found:
        u = _sampling(free, d["x"] * scale)
        same = [e for e in distinct if np.max(np.abs(u - _sampling(free, e["x"] * scale))) <= SAME_MINIMUM]
        if same:
            same[0]["from_start"] |= d["from_start"]
        else:
            distinct.append(d)
    best = distinct[0]
    x, chosen, sol, f_fit, labels = best["x"], best["chosen"], best["sol"], best["f"], best["labels"]
    J = jacobian(x, chosen)
    r = residuals(x, chosen)
    values = x * scale
    # identifiability and covariance from the SVD of the column-normalised Jacobian
    norms = np.linalg.norm(J, axis=0)
    U, sv, Vt = np.linalg.svd(J / norms, full_matrices=False)
    weak = sv / sv[0] < UNIDENTIFIABLE
    unidentifiable = [{keys[k]: float(Vt[j, k]) for k in range(n) if abs(Vt[j, k]) > 1e-3} for j in np.nonzero(weak)[0]]
    std = [None] * n
    corr = np.full((n, n), np.nan)
    if not weak.any():
        inv = (Vt.T / sv**2) @ Vt / np.outer(norms, norms)  # (JᵀJ)⁻¹ in x
        d = np.sqrt(np.diag(inv))
        corr = inv / np.outer(d, d)
        if m > n:
            s2 = float(r @ r) / (m - n)
            std = [float(math.sqrt(s2) * d[k] * scale[k]) for k in range(n)]
    # a parameter the optimum holds at a bound (data it cannot fit inside them): s²(JᵀJ)⁻¹ is no
    # uncertainty of it — the fit would go on past the bound — so no standard error (was given:
    # lining.E = 3e6 ± 8.9e7 Pa at its lower bound start/100)
    # (least_squares' active_mask, or the value within 1e-6 of a bound — of the bounds' width
    # for a bound of 0: the reflective TRF iterates stay strictly inside and stopped 1e-9 … 1e-8
    # short of it, unflagged)
    near_lo = 1e-6 * np.where(lo != 0, np.abs(lo), hi - lo)
    near_hi = 1e-6 * np.where(hi != 0, np.abs(hi), hi - lo)
    near = np.where(np.abs(x - lo) <= near_lo, -1, np.where(np.abs(x - hi) <= near_hi, 1, 0))
    at_bound = [{-1: "lower", 1: "upper"}.get(int(a or b)) for a, b in zip(sol.active_mask, near)]
    std = [None if at else e for e, at in zip(std, at_bound)]
    fitted = _model(brake, free, values)
    minima = [(d["x"] * scale, float(np.sqrt(np.mean(((d["f"][d["chosen"]] - fm) / fm) ** 2))), d["from_start"])
              for d in distinct[1:]]
    return FitResult(fitted, free, values, std, corr, measured, f_fit[chosen], [labels[c] for c in chosen],
                     unidentifiable, float(0.5 * r @ r), nfev, sol.message, at_bound, minima,
                     len(points), len(points) - len(scanned), best["from_start"])
