"""What a Monte-Carlo study reports: squeal propensity, its bands, μ_c families, importance.

- **Propensity**: the fraction of the N base designs (the rows A of the Saltelli design under
  ``sobol``; every row otherwise) unstable at their own friction, with the exact
  Clopper–Pearson 95 % interval of a binomial proportion (``scipy.stats.binomtest``): its
  coverage is at least 95 % for independent samples (``random``); for ``lhs`` and ``sobol``
  points, which are not independent, it is conservative.
- **Bands**: the same per 1/3-octave band of the fastest-growing mode's frequency, as
  dynamometer noise matrices (SAE J2521) report squeal: base-ten bands of IEC 61260-1, midband
  f_m = 1000·10^(k/10) Hz, edges f_m·10^(∓1/20). Every band from the lowest to the highest one
  any unstable design falls in is listed (zeros included); per band the fraction of *all* N
  designs that squeal in it (the bands add up to the propensity) and its interval.
- **Families**: μ_c of every onset, grouped by the onset's family label (paper model: the drum
  order; Ritz: the content at the onset), with quantiles and a histogram on [0, μ_max];
  ``onsets`` counts them, ``designs`` the designs with at least one (a Ritz design can have two
  onsets of one content — two branches of the same shoe's rigid motion, say — whose μ_c then
  share the family's quantiles), ``fraction`` = designs / N, and the onsets' frequencies
  (min, median, max, Hz): a label is one content, not one branch — on a Ritz brake the
  largest-share label "trailing rigid" can hold onsets at 5.0, 6.4 and 9.1 kHz, which the range
  shows.
- **Importance** of each scattered key for the squeal verdict (``unstable``, 0/1): Spearman's
  rank correlation over the N designs (``scipy.stats.spearmanr``; positive: larger values
  squeal more often), and under ``sobol`` the first-order (and total) Sobol' indices of the
  verdict from the Saltelli design (``scipy.stats.sobol_indices`` on the evaluated f_A, f_B,
  f_AB: the Saltelli 2010 first-order and Jansen total estimators); and
  ``rank_correlation_mu_c``, Spearman's ρ of the key with the smallest onset μ_c over the
  designs that have one (negative: larger values lower μ_c) — it still ranks the keys when
  every design squeals, or none does. Undefined values (a constant verdict, μ_c or key) are null.
"""

from __future__ import annotations

import math

import numpy as np

#: Bins of each μ_c histogram on [0, μ_max].
HIST_BINS = 20


def proportion_ci(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Clopper–Pearson interval of k successes in n trials."""
    from scipy.stats import binomtest

    if n == 0:
        return (0.0, 1.0)
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


def band_index(f_hz: np.ndarray) -> np.ndarray:
    """The base-ten 1/3-octave band number k (midband 1000·10^(k/10) Hz) of each frequency."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.floor(10.0 * np.log10(np.asarray(f_hz) / 1000.0) + 0.5).astype(float)


def band_center(k) -> float:
    return 1000.0 * 10.0 ** (k / 10.0)


def _clean(x):
    """A float for JSON: None for NaN/inf."""
    x = float(x)
    return x if math.isfinite(x) else None


def summarise(study, results) -> dict:
    """The JSON summary of a study (module docstring; schema in ``brakegen montecarlo --help``).

    ``results``: the dict :func:`~brakegen.studies.montecarlo.run` returns, or the study's
    :class:`~brakegen.studies.montecarlo.Parts` — read a few fields at a time, so that the
    memory it needs is a few columns of the study (≈ 8 bytes per design each: the verdicts, one
    key's values, one family's μ_c), never the whole table."""
    from scipy import stats

    from brakegen.studies.montecarlo import source

    src = source(results)

    def column(name, rows=None):
        """One field over the whole study (the base rows only, or ``rows(part)`` of each)."""
        picked = []
        for part in src.each(name, "design"):
            keep = part["design"] == 0 if rows is None else rows(part)
            picked.append(part[name][keep])
        return np.concatenate(picked)

    evaluations = sum(p["design"].size for p in src.each("design"))
    unstable = column("unstable").astype(bool)
    n = int(unstable.size)
    k = int(unstable.sum())
    lo, hi = proportion_ci(k, n)
    out = {
        "samples": n,
        "evaluations": int(evaluations),
        "basis": study.basis,
        "sampler": study.sampler,
        "seed": study.seed,
        "mu_max": study.mu_max,
        "scatter": [{"key": s.key, "dist": s.text} for s in study.scatters],
        "unstable": k,
        "propensity": k / n if n else 0.0,
        "ci95": [lo, hi],
        "ci_method": "clopper-pearson",
    }
    f = []
    for part in src.each("frequency_hz", "unstable", "design"):
        f.append(part["frequency_hz"][(part["design"] == 0) & part["unstable"].astype(bool)])
    # a divergence (the fastest-growing mode real, 0 Hz) lies in no band: log10(0) overflowed
    # the band index (a traceback on a fuzzed Ritz brake growing at 0 Hz at its friction)
    f = np.concatenate(f)
    f = f[f > 0]
    bands = []
    if f.size:
        idx = band_index(f)
        for b in range(int(idx.min()), int(idx.max()) + 1):
            c = int(np.count_nonzero(idx == b))
            blo, bhi = proportion_ci(c, n)
            center = band_center(b)
            bands.append({"center_hz": center, "lower_hz": center * 10 ** (-1 / 20), "upper_hz": center * 10 ** (1 / 20),
                          "unstable": c, "propensity": c / n, "ci95": [blo, bhi]})
    out["bands"] = bands
    # the decimal grid 0 … mu_max correctly rounded (numpy's linspace wrote 0.30000000000000004)
    from brakegen.sweep import linear_values

    edges = linear_values("0", repr(float(study.mu_max)), HIST_BINS + 1)
    families = []
    for label in sorted(src.labels, key=_family_order):  # one family's μ_c in memory at a time
        vals, hz, designs = [], [], 0
        for part in src.each("onset_mu", "onset_hz", "onset_family", "family_labels", "design"):
            codes = [i for i, x in enumerate(part["family_labels"]) if str(x) == label]
            if not codes:
                continue
            mu = part["onset_mu"][part["design"] == 0]
            hit = (part["onset_family"][part["design"] == 0] == codes[0]) & ~np.isnan(mu)
            vals.append(mu[hit])
            hz.append(part["onset_hz"][part["design"] == 0][hit])
            # a design may have two onsets of one family (two branches of the same content)
            designs += int(np.count_nonzero(hit.any(axis=-1)))
        vals = np.concatenate(vals) if vals else np.zeros(0)
        if not vals.size:
            continue
        hz = np.concatenate(hz)
        counts, _ = np.histogram(vals, bins=edges)
        families.append({
            "family": label, "onsets": int(vals.size), "designs": designs, "fraction": designs / n,
            "mu_c": {"mean": float(vals.mean()), "sd": float(vals.std(ddof=1)) if vals.size > 1 else None,
                     "min": float(vals.min()), "p05": float(np.quantile(vals, 0.05)),
                     "p50": float(np.quantile(vals, 0.5)), "p95": float(np.quantile(vals, 0.95)),
                     "max": float(vals.max())},
            "histogram": {"edges": edges.tolist(), "counts": counts.tolist()},
            "frequency_hz": {"min": float(hz.min()), "p50": float(np.quantile(hz, 0.5)), "max": float(hz.max())},
        })
    out["families"] = families
    mu_c = column("mu_c")
    has = ~np.isnan(mu_c)
    out["mu_c"] = {"with_onset": int(has.sum()),
                   "p05": _clean(np.quantile(mu_c[has], 0.05)) if has.any() else None,
                   "p50": _clean(np.quantile(mu_c[has], 0.5)) if has.any() else None,
                   "p95": _clean(np.quantile(mu_c[has], 0.95)) if has.any() else None}
    del mu_c, has
    sobol = _sobol(study, column("unstable", rows=lambda p: slice(None))) if study.sampler == "sobol" else None
    importance = []
    mu_c = column("mu_c")
    has = ~np.isnan(mu_c)
    for i, s in enumerate(study.scatters):
        rho = rho_mu = None
        x = np.concatenate([p["values"][p["design"] == 0, i] for p in src.each("values", "design")])
        if n > 2 and 0 < k < n and np.ptp(x) > 0:
            rho = _clean(stats.spearmanr(x, unstable.astype(float)).statistic)
        # which way the key moves the smallest onset, over the designs that have one — what
        # still ranks the keys when every design squeals (or none does)
        if has.sum() > 2 and np.ptp(x[has]) > 0 and np.ptp(mu_c[has]) > 0:
            rho_mu = _clean(stats.spearmanr(x[has], mu_c[has]).statistic)
        importance.append({"key": s.key, "rank_correlation": rho, "rank_correlation_mu_c": rho_mu,
                           "sobol_first": None if sobol is None else _clean(sobol[0][i]),
                           "sobol_total": None if sobol is None else _clean(sobol[1][i])})
    out["importance"] = importance
    out["scan"] = _scan_summary(study, src)
    return out


def _scan_summary(study, src) -> dict | None:
    """The Ritz designs' onset scans over every row (Saltelli rows too): {"designs_unresolved"
    (rows whose scan left intervals unresolved at its budget), "unresolved" (those intervals in
    all), "evaluations" (eigen-solves of every scan), "evaluations_unresolved" (of those rows'
    scans), "max_evals"}; None for the paper model,
    whose batched scan has a fixed grid."""
    if study.basis != "ritz":
        return None
    designs = unresolved = evaluations = spent = 0
    for part in src.each("unresolved", "scan_evaluations"):
        u, e = part["unresolved"], part["scan_evaluations"]
        designs += int(np.count_nonzero(u))
        unresolved += int(u.sum())
        evaluations += int(e.sum())
        spent += int(e[u > 0].sum())
    from brakegen.stability.onset import MAX_EVALS

    return {"designs_unresolved": designs, "unresolved": unresolved, "evaluations": evaluations,
            "evaluations_unresolved": spent,
            "max_evals": study.max_evals if study.max_evals is not None else MAX_EVALS}


def _family_order(label: str):
    """Families in a readable order: drum orders by S, then the shoes' groups."""
    if label.startswith("S=") or label.startswith("drum S="):
        return (0, int(label.rsplit("=", 1)[1]), label)
    return (1, 0, label)


def _sobol(study, unstable):
    """(first, total) Sobol' indices of the verdict (every row's, in order) from the Saltelli
    rows, or None if the verdict is constant (zero variance)."""
    from scipy.stats import sobol_indices

    d = len(study.scatters)
    f = unstable.astype(float).reshape(study.samples, d + 2)
    if np.ptp(f[:, :2]) == 0:
        return None
    f_A, f_B = f[:, 0][None, :], f[:, 1][None, :]
    f_AB = f[:, 2:].T[:, None, :]
    with np.errstate(all="ignore"):
        res = sobol_indices(func={"f_A": f_A, "f_B": f_B, "f_AB": f_AB}, n=study.samples)
    return np.atleast_1d(np.squeeze(res.first_order)), np.atleast_1d(np.squeeze(res.total_order))
