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
  order; Ritz: the content at the onset), with quantiles and a histogram on [0, μ_max].
- **Importance** of each scattered key for the squeal verdict (``unstable``, 0/1): Spearman's
  rank correlation over the N designs (``scipy.stats.spearmanr``; positive: larger values
  squeal more often), and under ``sobol`` the first-order (and total) Sobol' indices of the
  verdict from the Saltelli design (``scipy.stats.sobol_indices`` on the evaluated f_A, f_B,
  f_AB: the Saltelli 2010 first-order and Jansen total estimators). Undefined values (a
  constant verdict or key) are null.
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


def summarise(study, results: dict) -> dict:
    """The JSON summary of a study (module docstring; schema in ``brakegen montecarlo --help``)."""
    from scipy import stats

    design = results["design"]
    base = design == 0
    unstable = results["unstable"][base].astype(bool)
    n = int(base.sum())
    k = int(unstable.sum())
    lo, hi = proportion_ci(k, n)
    out = {
        "samples": n,
        "evaluations": int(design.size),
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
    f = results["frequency_hz"][base][unstable]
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
    mu = results["onset_mu"][base]
    fam = results["onset_family"][base]
    edges = np.linspace(0.0, study.mu_max, HIST_BINS + 1)
    families = []
    names = [str(x) for x in results["family_labels"]]
    present = np.unique(fam[~np.isnan(mu)])
    for code, label in sorted(((int(c), names[c]) for c in present if c >= 0), key=lambda cl: _family_order(cl[1])):
        vals = mu[(fam == code) & ~np.isnan(mu)]
        counts, _ = np.histogram(vals, bins=edges)
        families.append({
            "family": label, "onsets": int(vals.size), "fraction": vals.size / n,
            "mu_c": {"mean": float(vals.mean()), "sd": float(vals.std(ddof=1)) if vals.size > 1 else None,
                     "min": float(vals.min()), "p05": float(np.quantile(vals, 0.05)),
                     "p50": float(np.quantile(vals, 0.5)), "p95": float(np.quantile(vals, 0.95)),
                     "max": float(vals.max())},
            "histogram": {"edges": edges.tolist(), "counts": counts.tolist()},
        })
    out["families"] = families
    mu_c = results["mu_c"][base]
    has = ~np.isnan(mu_c)
    out["mu_c"] = {"with_onset": int(has.sum()),
                   "p05": _clean(np.quantile(mu_c[has], 0.05)) if has.any() else None,
                   "p50": _clean(np.quantile(mu_c[has], 0.5)) if has.any() else None,
                   "p95": _clean(np.quantile(mu_c[has], 0.95)) if has.any() else None}
    X = results["values"][base]
    sobol = _sobol(study, results) if study.sampler == "sobol" else None
    importance = []
    for i, s in enumerate(study.scatters):
        rho = None
        if n > 2 and np.ptp(X[:, i]) > 0 and 0 < k < n:
            rho = _clean(stats.spearmanr(X[:, i], unstable.astype(float)).statistic)
        importance.append({"key": s.key, "rank_correlation": rho,
                           "sobol_first": None if sobol is None else _clean(sobol[0][i]),
                           "sobol_total": None if sobol is None else _clean(sobol[1][i])})
    out["importance"] = importance
    return out


def _family_order(label: str):
    """Families in a readable order: drum orders by S, then the shoes' groups."""
    if label.startswith("S=") or label.startswith("drum S="):
        return (0, int(label.rsplit("=", 1)[1]), label)
    return (1, 0, label)


def _sobol(study, results):
    """(first, total) Sobol' indices of the verdict from the Saltelli rows, or None if the
    verdict is constant (zero variance)."""
    from scipy.stats import sobol_indices

    d = len(study.scatters)
    f = results["unstable"].astype(float).reshape(study.samples, d + 2)
    if np.ptp(f[:, :2]) == 0:
        return None
    f_A, f_B = f[:, 0][None, :], f[:, 1][None, :]
    f_AB = f[:, 2:].T[:, None, :]
    with np.errstate(all="ignore"):
        res = sobol_indices(func={"f_A": f_A, "f_B": f_B, "f_AB": f_AB}, n=study.samples)
    return np.atleast_1d(np.squeeze(res.first_order)), np.atleast_1d(np.squeeze(res.total_order))
