"""Sensitivities and model updating: all dmu_c/dp vs one mu_c evaluation vs central differences; fit time.

Side by side on the reference brake (paper model, drum orders 2-5; onsets at S = 2 and 5):

- one mu_c evaluation: assemble the four drum orders and find every onset (flutter_onset), as
  `brakegen stability` does;
- analytic: the same onsets plus dmu_c/dp and df_onset/dp for 20 parameter keys (derivative
  kernels, chain rule, implicit function theorem);
- central differences: 2 x 20 more mu_c evaluations on rebuilt brakes (with_value);
- the fit of 3 free parameters (lining.E, drum.E, shoe.inertia) to 8 synthetic frequencies
  (0.5 % noise), and the coverage of the reported +-1 sigma intervals over 100 noise seeds
  (16 frequencies).

Then the same on the converged reference Ritz brake (the embedded default, 109 DOF, 8 onsets
below 10 kHz; basis = "ritz"):

- one mu_c evaluation: assemble the whole brake and find every onset in the band
  (ritz_analysis.onsets, the tracking solver), as `brakegen stability` does;
- analytic: the same onsets plus dmu_c/dp and df_onset/dp for 20 keys (the Ritz provider: exact
  chain to the design values, one batched assembly of 4 x 20 designs for the matrix derivatives,
  the implicit function theorem per onset);
- central differences: 2 x 20 more whole-brake onset scans on rebuilt brakes (one run: ~2 min);
- the fit of 3 free parameters to 8 synthetic frequencies (0.5 % noise) of the whole brake,
  and the coverage of the reported +-1 sigma intervals over 100 noise seeds (16 frequencies).

Run: PYTHONPATH=. .venv/bin/python bench/sensitivity.py
"""

from __future__ import annotations

import os
import sys

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from timing import median_time  # noqa: E402

KEYS_EXTRA = ("leading.E", "trailing.rho")
TRUE = {"lining.E": 0.3e9 * 1.3, "drum.E": 110e9 * 0.95, "shoe.inertia": 3.5135e-8 * 1.1}


def _onsets(brake):
    from brakegen import stability
    from brakegen.sensitivity import paper

    return [stability.flutter_onset(s.M, s.K0, s.K1, C=s.C, p_max=2.0) for s in paper.systems(brake, [])]


def main() -> None:
    from brakegen import params
    from brakegen.sensitivity import fit, onset_sensitivities, paper

    brake = params.reference("paper")
    keys = paper.default_keys(brake) + list(KEYS_EXTRA)
    onset_sensitivities(brake, keys)  # warm-up: imports, first kernel calls

    one = median_time(lambda: _onsets(brake), repeat=7)
    analytic = median_time(lambda: onset_sensitivities(brake, keys), repeat=7)

    def central():
        for key in keys:
            v = float(brake.value(key))
            h = 1e-4 * abs(v) if v else 0.01
            _onsets(brake.with_value(key, v + h))
            _onsets(brake.with_value(key, v - h))

    fd = median_time(central, repeat=3)
    print(f"  {len(keys)} parameter keys, {sum(o is not None for o in _onsets(brake))} onsets")
    print(f"  one mu_c evaluation (all drum orders)         {1e3 * one:9.1f} ms")
    print(f"  analytic: onsets + all dmu_c/dp, df/dp        {1e3 * analytic:9.1f} ms  = {analytic / one:5.2f}x one evaluation (target <= 3x)")
    print(f"  central differences (2 x {len(keys)} evaluations)       {1e3 * fd:9.1f} ms  = {fd / analytic:5.1f}x the analytic (target >= 10x)")

    truth = brake
    for k, v in TRUE.items():
        truth = truth.with_value(k, v)
    _, f, _ = fit.model_frequencies(truth, [])
    free = fit.parse_free(",".join(TRUE), brake)
    rng = np.random.default_rng(0)
    idx = np.arange(8)
    noisy8 = f[idx] * (1 + 0.005 * rng.standard_normal(8))
    m8 = fit.Measured(noisy8, np.ones(8), [None] * 8, [""] * 8)
    t_fit = median_time(lambda: fit.fit(brake, m8, free), repeat=5)
    r = fit.fit(brake, m8, free)
    print(f"  fit of 3 parameters to 8 frequencies           {1e3 * t_fit:9.1f} ms  ({r.nfev} evaluations; target <= 2 s)")
    exact = fit.fit(brake, fit.Measured(f.copy(), np.ones(len(f)), [None] * len(f), [""] * len(f)), free)
    worst = max(abs(v / TRUE[fr.key] - 1) for fr, v in zip(free, exact.values))
    print(f"  noise-free recovery (16 frequencies): worst relative error {worst:.1e}")
    coverage(brake, f, free)
    ritz_main()


def coverage(brake, f, free, seeds: int = 100) -> np.ndarray:
    """The fraction of ``seeds`` fits to ``f`` with 0.5 % noise whose reported ±1σ interval
    covers the true value (TRUE), per free parameter; printed."""
    from brakegen.sensitivity import fit

    hits = []
    for seed in range(seeds):
        noisy = f * (1 + 0.005 * np.random.default_rng(seed).standard_normal(len(f)))
        rr = fit.fit(brake, fit.Measured(noisy, np.ones(len(f)), [None] * len(f), [""] * len(f)), free)
        hits.append([abs(v - TRUE[fr.key]) <= e for fr, v, e in zip(free, rr.values, rr.std_errors)])
    cover = np.mean(hits, axis=0)
    print(f"  0.5 % noise, {seeds} seeds, {len(f)} frequencies: +-1 sigma covers the truth "
          + ", ".join(f"{fr.key} {100 * c:.0f} %" for fr, c in zip(free, cover)) + " (1 sigma: 68 %)")
    return cover


def ritz_main() -> None:
    from brakegen import params, ritz_analysis
    from brakegen.sensitivity import fit, onset_sensitivities, ritz

    brake = params.reference()
    keys = ritz.default_keys(brake) + list(KEYS_EXTRA)
    print(f"\n  Ritz basis: the reference brake, n = {ritz_analysis.system(brake).n}")
    onset_sensitivities(brake, keys)  # warm-up
    one = median_time(lambda: ritz_analysis.onsets(brake), repeat=3)
    analytic = median_time(lambda: onset_sensitivities(brake, keys), repeat=3)

    differences = {}

    def central():
        for key in keys:
            v = float(brake.value(key))
            h = 1e-4 * abs(v) if v else 0.01
            differences[key] = (h, ritz_analysis.onsets(brake.with_value(key, v + h)),
                                ritz_analysis.onsets(brake.with_value(key, v - h)))

    fd = median_time(central, repeat=1)
    print(f"  {len(keys)} parameter keys, {len(ritz_analysis.onsets(brake))} onsets")
    print(f"  one mu_c evaluation (whole-brake onset scan)  {1e3 * one:9.1f} ms")
    print(f"  analytic: onsets + all dmu_c/dp, df/dp        {1e3 * analytic:9.1f} ms  = {analytic / one:5.2f}x one evaluation (target <= 3x)")
    print(f"  central differences (2 x {len(keys)} evaluations)       {1e3 * fd:9.1f} ms  = {fd / analytic:5.1f}x the analytic (target >= 10x)")
    # agreement with those differences (one step, 1e-4 relative: too coarse where a 1e-4 change
    # moves mu_c by more than ~1 %, so those pairs are counted apart)
    rel, coarse = [], 0
    for r in onset_sensitivities(brake, keys):
        for row in r.sensitivities:
            h, up, down = differences[row.key]
            near = [min(o, key=lambda x: abs(np.log(x.frequency_hz / r.frequency_hz)) + abs(x.mu_c - r.mu_c))
                    for o in (up, down)]
            if abs(near[0].mu_c - near[1].mu_c) > 0.02 * r.mu_c:
                coarse += 1
                continue
            d = (near[0].mu_c - near[1].mu_c) / (2 * h)
            rel.append(abs(row.d_mu_c - d) / max(abs(d), 1e-3 * r.mu_c / max(abs(row.value), h)))
    print(f"  dmu_c/dp vs those differences: median relative difference {np.median(rel):.1e}, worst "
          f"{np.max(rel):.1e} over {len(rel)} (onset, key) pairs; {coarse} pairs where the step moves mu_c by > 2 % left out")

    truth = brake
    for k, v in TRUE.items():
        truth = truth.with_value(k, v)
    _, f, _ = fit.model_frequencies(truth, [])
    free = fit.parse_free(",".join(TRUE), brake)
    idx = np.arange(1, 9)  # the 8 lowest elastic modes (the lowest is the shoes' rigid motion on the lining)
    noisy8 = f[idx] * (1 + 0.005 * np.random.default_rng(0).standard_normal(8))
    m8 = fit.Measured(noisy8, np.ones(8), [None] * 8, [""] * 8)
    t_fit = median_time(lambda: fit.fit(brake, m8, free), repeat=3)
    r = fit.fit(brake, m8, free)
    print(f"  fit of 3 parameters to 8 frequencies           {1e3 * t_fit:9.1f} ms  ({r.nfev} evaluations; target <= 2 s)")
    exact = fit.fit(brake, fit.Measured(f[idx].copy(), np.ones(8), [None] * 8, [""] * 8), free)
    worst = max(abs(v / TRUE[fr.key] - 1) for fr, v in zip(free, exact.values))
    print(f"  noise-free recovery (8 frequencies): worst relative error {worst:.1e}")
    coverage(brake, f[1:], free)  # the 16 elastic modes below f_max (~1 s per fit)


if __name__ == "__main__":
    main()
