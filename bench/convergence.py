"""What the convergence study costs, rung by rung (issue 8 item 7).

The default ladder of :mod:`brakegen.convergence` on the reference brake (run as a Ritz brake):
per rung the assembly (:func:`brakegen.ritz_analysis.system`), the μ = 0 modes and the onset
scan (0 ≤ μ ≤ 1.5, the report's range), medians of ``REPEATS`` runs, one BLAS thread. The
baseline a user would otherwise run is the same: ``brakegen stability`` on one Ritz file per
rung; the study adds only the matching (milliseconds).

Run: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python bench/convergence.py [REPEATS]``.
"""

from __future__ import annotations

import statistics
import sys
import time

REPEATS = 3


def main(repeats: int = REPEATS) -> None:
    from brakegen import convergence as cv
    from brakegen import params, ritz_analysis as ra

    rb, _ = cv.ritz_variant(params.reference("paper"))
    ra.system(cv.with_basis(rb, 2, 1))  # imports and first-call costs out of the timings
    total = 0.0
    for N, n in zip(cv.DEFAULT_DRUM_ORDERS, cv.DEFAULT_SHOE_MODES):
        b = cv.with_basis(rb, N, n)
        times = {"assembly": [], "modes": [], "onsets": []}
        for _ in range(repeats):
            t0 = time.perf_counter()
            system = ra.system(b)
            t1 = time.perf_counter()
            ra.natural_modes(b, system)
            t2 = time.perf_counter()
            ra.onsets(b, mu_max=1.5, sys=system)
            t3 = time.perf_counter()
            for key, t in zip(times, (t1 - t0, t2 - t1, t3 - t2)):
                times[key].append(t)
        med = {k: statistics.median(v) for k, v in times.items()}
        total += sum(med.values())
        print(f"rung {N}/{n}: n = {system.n:3d}  assembly {med['assembly']:.3f} s  modes {med['modes']:.3f} s  "
              f"onsets {med['onsets']:.2f} s")
    t0 = time.perf_counter()
    cv.study(params.reference("paper"), mu_max=1.5)
    print(f"ladder, sum of medians {total:.2f} s; the whole study once (matching included) "
          f"{time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else REPEATS)
