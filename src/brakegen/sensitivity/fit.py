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
unknowns x_k = p_k/p_k,start; ``scipy.optimize.least_squares`` (trust region reflective, within
the bounds) with the analytic Jacobian J_ik = w_i x-scaled df_i/dp_k / f_i (frequency
derivatives of :func:`brakegen.sensitivity.eigen.frequency_derivatives` from the provider's
matrix derivatives, :mod:`brakegen.sensitivity.paper` or :mod:`brakegen.sensitivity.ritz`). Covariance of p: s² (JᵀJ)⁻¹ in x, s² = Σ r²/(m − n) (m measured, n free; with
m = n there is no residual to estimate s from, and the standard errors are not given);
correlation from it. Identifiability: the singular values of the column-normalised J; a
direction with σ/σ_max < :data:`UNIDENTIFIABLE` is a combination of parameters the frequencies
do not determine — reported (its keys and coefficients in ln p), its standard errors are not
given, nothing is fixed silently.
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
    key: str
    start: float
    lo: float
    hi: float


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
    """``KEY[=LO:HI],…`` → free parameters (default bounds: start/100 … start·100)."""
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
        if start <= 0:
            raise InputError(f"--free {key}: the starting value {start:g} must be > 0 (the fit works in p/p_start)")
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
            if lo <= 0:
                raise InputError(f"--free {item}: LO must be > 0")
            for v in (lo, hi):
                try:
                    brake.with_value(key, v)
                except InputError as exc:
                    raise InputError(f"--free {item}: bound {v:g}: {exc}") from None
        else:
            lo, hi = start / 100.0, start * 100.0
        out.append(Free(key, start, lo, hi))
    return out


def _model(brake: Brake, free: list[Free], values):
    for f, v in zip(free, values):
        brake = brake.with_value(f.key, float(v))
    return brake


def model_frequencies(brake: Brake, keys, contents: list | None = None, sys=None) -> tuple[list, np.ndarray, dict]:
    """μ = 0 frequencies (Hz) of the model: (labels [(S, i, dominant component)], f (n,),
    {key: df (n,)}). Paper basis: every mode of every drum order (i: the mode within its order);
    Ritz basis: the whole brake's modes below f_max (i: the index among them, S the drum order
    holding most of the drum's energy). ``contents``: if a list, it receives each mode's content
    (kinetic-energy shares by name, adding to 1: per drum order and component for the paper
    basis, per drum order and shoe rigid/flexural part for the Ritz basis) in the same order.
    ``sys``: the Ritz brake's system if already assembled (:func:`brakegen.ritz_analysis.system`)."""
    import scipy.linalg

    if brake.model.basis == "ritz":
        return _ritz_frequencies(brake, keys, contents, sys)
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


def frequencies(brake: Brake, sys=None) -> np.ndarray:
    """The model frequencies (Hz) of :func:`model_frequencies`, in its order, without labels or
    derivatives (the Ritz basis: one assembly — none if ``sys`` is given — and one symmetric
    eigenvalue solve)."""
    if brake.model.basis != "ritz":
        return model_frequencies(brake, [])[1]
    import scipy.linalg

    from brakegen import ritz_analysis

    sys = ritz_analysis.system(brake) if sys is None else sys
    # the same solve and arithmetic as frequency_derivatives: the residuals and the Jacobian
    # see bitwise the same frequencies
    f = np.sqrt(np.maximum(scipy.linalg.eigh(sys.K0, sys.M)[0], 0.0)) / (2 * math.pi)
    return f[f < brake.model.ritz.f_max]


def _ritz_frequencies(brake: Brake, keys, contents, sys=None):
    import scipy.linalg

    from brakegen import ritz_analysis
    from brakegen.sensitivity import ritz

    sys = ritz_analysis.system(brake) if sys is None else sys
    [s] = ritz.systems(brake, keys, sys=sys)
    omega, dw = eigen.frequency_derivatives(s.M, s.K0, {k: (d[0], d[1]) for k, d in s.derivatives.items()})
    f = omega / (2 * math.pi)
    keep = np.nonzero(f < brake.model.ritz.f_max)[0]
    _, X = scipy.linalg.eigh(s.K0, s.M)
    labels = []
    for n, k in enumerate(keep):
        c = ritz_analysis.content(s.M, sys.layout, X[:, k])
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


def fit(brake: Brake, measured: Measured, free: list[Free], *, tol: float = 1e-14, max_rounds: int = 5) -> FitResult:
    """Fit ``free`` to ``measured`` (see the module docstring)."""
    from scipy.optimize import least_squares

    onsets.provider_for(brake)
    n, m = len(free), len(measured.frequency_hz)
    if m < n:
        raise InputError(f"--measured: {m} frequencies for {n} free parameters (need at least as many frequencies)")
    keys = [f.key for f in free]
    fm, w = measured.frequency_hz, measured.weight
    scale = np.array([f.start for f in free])
    contents: list = []
    labels, f0, df0 = model_frequencies(brake, keys, contents)
    chosen = pair(measured, labels, f0, contents)
    for f in free:
        effect = np.abs(df0[f.key][chosen] * f.start / f0[chosen])
        if not np.any(effect > NO_EFFECT):
            raise InputError(f"--free {f.key}: moves none of the paired frequencies "
                             f"(largest (p/f)·df/dp {effect.max():.1e}); it cannot be fitted from them")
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
            if derivatives:
                cache[k] = (*model_frequencies(model, keys, sys=sys)[1:], model, sys)
            else:
                cache[k] = (frequencies(model, sys), None, model, sys)
        return cache[k][:2]

    def residuals(x):
        f, _ = evaluate(x, derivatives=False)
        return w * (f[chosen] - fm) / fm

    def jacobian(x):
        _, df = evaluate(x)
        return np.stack([w * df[k][chosen] * s / fm for k, s in zip(keys, scale)], axis=1)

    x = np.ones(n)
    lo = np.array([f.lo for f in free]) / scale
    hi = np.array([f.hi for f in free]) / scale
    nfev = 0
    for _ in range(max_rounds):
        sol = least_squares(residuals, x, jac=jacobian, bounds=(lo, hi), method="trf",
                            xtol=tol, ftol=tol, gtol=tol, x_scale="jac", max_nfev=200 * n)
        x, nfev = sol.x, nfev + sol.nfev
        contents = []
        labels, f_fit, _ = model_frequencies(_model(brake, free, x * scale), keys, contents)
        again = pair(measured, labels, f_fit, contents)
        if again == chosen:
            break
        chosen = again
    J = jacobian(x)
    r = residuals(x)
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
    # (least_squares' active_mask, or the value within 1e-6 of a bound: the reflective TRF
    # iterates stay strictly inside and stopped 1e-9 … 1e-8 short of it, unflagged)
    near = np.where(np.abs(x - lo) <= 1e-6 * np.abs(lo), -1, np.where(np.abs(x - hi) <= 1e-6 * np.abs(hi), 1, 0))
    at_bound = [{-1: "lower", 1: "upper"}.get(int(a or b)) for a, b in zip(sol.active_mask, near)]
    std = [None if at else e for e, at in zip(std, at_bound)]
    fitted = _model(brake, free, values)
    return FitResult(fitted, free, values, std, corr, measured, f_fit[chosen], [labels[c] for c in chosen],
                     unidentifiable, float(0.5 * r @ r), nfev, sol.message, at_bound)
