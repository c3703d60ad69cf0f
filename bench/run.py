"""``make bench``: every benchmark, side by side in one run on this machine.

Each part prints medians of repeated timings and ratios against the baseline a user would
otherwise use (per-point quadrature, plain ``lambdify``, LAPACK per point). One thread for
every library (set before NumPy is imported), so the figures are per core. The machine is
shared and noisy: read the ratios, not the last digit.
"""

import os
import sys
import time

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import eigen  # noqa: E402
import onset_check  # noqa: E402
import onset_speed  # noqa: E402
import ritz_onset_check  # noqa: E402
import ritz_assembly  # noqa: E402
import sensitivity  # noqa: E402
import kernels  # noqa: E402
import sweep  # noqa: E402
import montecarlo  # noqa: E402


def main() -> None:
    t0 = time.perf_counter()
    for part in (kernels, eigen, onset_check, ritz_onset_check, onset_speed, sweep, ritz_assembly, sensitivity, montecarlo):
        print(f"\n=== {part.__name__}: {part.__doc__.strip().splitlines()[0]}")
        part.main()
    print(f"\n(all benchmarks: {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
