"""Monte-Carlo studies: designs per second, batched chunks against single-brake evaluations.

Timed in this run on the reference brake with five scattered keys (lining.E, shoe.E,
leading.arc, drum.wall, friction; every design distinct, so each needs its own kernels,
characteristic values and onset scan):

- the chunked batched path (``brakegen.studies.montecarlo.evaluate_chunk``, one chunk of
  4096 designs, synchronous) against a loop over ``brakegen stability``-equivalent single
  evaluations (``Brake.with_value`` per key, ``analysis.critical_friction``: flutter_onset per
  drum order, one design at a time) — timed on a sample and per design;
- 1 against 2 local worker processes (``--scheduler processes``) on 8 chunks, pool start-up
  included, median of 3 runs each (alternated); the machine's two cores are shared with other jobs, so
  beside it a control (a fixed pure-Python loop alone and in two processes at once) says how
  many cores two processes actually get — the speed-up cannot exceed that;
- a large study in a child process (``brakegen montecarlo … --out``, 2 workers): wall time and
  peak resident memory of the parent and of its largest worker; 1e6 designs when
  BRAKEGEN_BENCH_MC_FULL=1, else 1e5 and the 1e6 time extrapolated linearly (stated so);
- the Ritz model (the embedded reference brake, 109 coordinates, f_max 10 kHz), friction
  normal(0.4, 10 %) so onsets are searched up to its sampled end, |μ| ≤ 0.64: the batched chunk
  path (``ritz_batch.evaluate``: rows → Designs → one assemble_batch → the tracking solver per
  design) against the single-brake loop ``brakegen stability`` runs (a validated Brake per
  design, ``ritz_analysis.system``, ``onsets``, ``operating_modes``), on the same designs,
  medians of 3; and what 1e4 designs take on two workers.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from timing import median_time

SCATTER = ["lining.E=normal:3e8:10%", "shoe.E=normal:2.06e11:2%", "leading.arc=normal:132:0.5",
           "drum.wall=normal:0.024427:2%", "friction=normal:0.4:10%"]


def _single(brake, keys, X):
    from brakegen import analysis
    from brakegen.studies.ritz_batch import design_brake

    for row in X:
        analysis.critical_friction(design_brake(brake, keys, row))


def _burn(_=None) -> float:
    """A fixed pure-Python loop: seconds it takes (the control of the worker speed-up)."""
    t0 = time.perf_counter()
    x = 0
    for i in range(10_000_000):
        x += i
    return time.perf_counter() - t0


def _free_cores() -> float:
    """How many cores two processes get now: 2 × (alone / side by side) of the control loop —
    the machine is shared, and a speed-up beyond it cannot be measured."""
    import multiprocessing as mp

    alone = _burn()
    with mp.get_context("spawn").Pool(2) as pool:
        pool.map(_burn, [0, 0])  # start-up
        both = max(pool.map(_burn, [0, 0]))
    return 2 * alone / both


def main() -> None:
    from brakegen import params
    from brakegen.studies import montecarlo

    print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    brake = params.reference("paper")
    study = montecarlo.prepare(brake, SCATTER, samples=4096, seed=1, chunk=4096)
    montecarlo.evaluate_chunk(study, 0, 4096)  # warm-up (imports, kernels)
    t_batch = median_time(lambda: montecarlo.evaluate_chunk(study, 0, 4096), repeat=3) / 4096
    X = montecarlo.evaluate_chunk(study, 0, 64)["values"]
    t_single = median_time(lambda: _single(brake, study.keys, X[:40]), repeat=3) / 40
    print(f"  batched chunk of 4096 designs      {1 / t_batch:10.0f} designs/s ({1e3 * t_batch:.3f} ms each)")
    print(f"  loop of single evaluations         {1 / t_single:10.1f} designs/s ({1e3 * t_single:.1f} ms each)")
    print(f"  ratio (one core)                   {t_single / t_batch:10.0f}x")

    big = montecarlo.prepare(brake, SCATTER, samples=32 * 4096, seed=1, chunk=4096)  # ~40 s: start-up amortised
    runs = {1: [], 2: []}
    for _ in range(3):  # alternated, so that a change of the machine's load hits both alike
        for workers in (1, 2):
            t0 = time.perf_counter()
            montecarlo.run(big, "processes", workers=workers)
            runs[workers].append(time.perf_counter() - t0)
    times = {w: statistics.median(r) for w, r in runs.items()}
    for workers in (1, 2):
        print(f"  {big.samples} designs, {workers} worker process(es)  {times[workers]:7.1f} s median of 3 "
              f"({big.samples / times[workers]:.0f} designs/s; runs {', '.join(f'{t:.1f}' for t in runs[workers])} s)")
    print(f"  speed-up 1 -> 2 workers            {times[1] / times[2]:10.2f}x "
          f"(load average now {os.getloadavg()[0]:.1f}; a control loop in two processes gets "
          f"{_free_cores():.2f} cores now)")

    full = os.environ.get("BRAKEGEN_BENCH_MC_FULL") == "1"
    n = 1_000_000 if full else 100_000
    with tempfile.TemporaryDirectory() as tmp:
        paper = os.path.join(tmp, "paper.toml")  # (the embedded brake is a Ritz brake)
        with open(paper, "w", encoding="utf-8") as f:
            f.write(params.reference_text("paper"))
        code = (
            "import resource, sys, time\n"
            "from brakegen.cli import main\n"
            "t0 = time.perf_counter()\n"
            f"status = main(['montecarlo', '--params', {paper!r}, "
            + ", ".join(f"'--scatter', {s!r}" for s in SCATTER)
            + f", '--samples', '{n}', '--seed', '1', '--workers', '2', '--quiet', '--json', "
            f"'--out', {os.path.join(tmp, 'designs.csv')!r}])\n"
            "dt = time.perf_counter() - t0\n"
            "me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
            "kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024\n"
            "print(f'@@ {dt} {me} {kids}', file=sys.stderr)\n"
        )
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
        line = [x for x in r.stderr.splitlines() if x.startswith("@@")]
        if r.returncode or not line:
            print(f"  large study failed: {r.stderr.strip()[-300:]}")
        else:
            dt, me, kids = (float(v) for v in line[0].split()[1:])
            size = os.path.getsize(os.path.join(tmp, "designs.csv")) / 2 ** 20 if os.path.exists(
                os.path.join(tmp, "designs.csv")) else 0.0
            print(f"  {n:.0e} designs, 2 workers, CSV out  {dt:7.1f} s wall; peak RSS parent {me:.0f} MiB, "
                  f"largest worker {kids:.0f} MiB; CSV {size:.0f} MiB")
            if not full:
                print(f"  1e6 designs (extrapolated x10)     {10 * dt:7.0f} s (measured 1e5; "
                      f"BRAKEGEN_BENCH_MC_FULL=1 runs 1e6)")

    ritz_side_by_side()


RITZ_SCATTER = SCATTER[:4] + ["friction=normal:0.4:10%"]


def _ritz_single(brake, keys, X, mu_max):
    """``brakegen stability`` per design: a validated Brake, its system, onsets, operating point."""
    from brakegen import ritz_analysis
    from brakegen.studies.ritz_batch import design_brake

    for row in X:
        b = design_brake(brake, keys, row)
        sys_ = ritz_analysis.system(b)
        ritz_analysis.onsets(b, mu_max=mu_max, sys=sys_)
        ritz_analysis.operating_modes(b, sys_)


def ritz_side_by_side(n: int = 4) -> None:
    from scipy import stats

    from brakegen import params
    from brakegen.studies import montecarlo, ritz_batch

    brake = params.reference()
    mu_max = round(float(stats.norm(0.4, 0.04).ppf(1 - 1e-9)) + 5e-4, 3)  # the sampled friction's end
    study = montecarlo.prepare(brake, RITZ_SCATTER, samples=n, seed=1, mu_max=mu_max)
    X = montecarlo.evaluate_chunk(study, 0, n)["values"]
    t_single = median_time(lambda: _ritz_single(brake, study.keys, X, mu_max), repeat=3) / n
    t_batch = median_time(lambda: ritz_batch.evaluate(brake, study.keys, X, mu_max), repeat=3) / n
    print(f"  Ritz reference brake (n = 109), onsets |mu| <= {mu_max}, {n} designs, medians of 3:")
    print(f"    single-brake loop (brakegen stability)  {t_single:8.2f} s per design")
    print(f"    batched chunk (full model, = stability) {t_batch:8.2f} s per design  "
          f"{t_single / t_batch:6.2f}x")
    print(f"    1e4 designs on two free cores ≈ {1e4 * t_batch / 7200:.1f} h "
          f"(load average now {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    main()
