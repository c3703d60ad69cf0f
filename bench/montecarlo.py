"""Monte-Carlo studies: designs per second, batched chunks against single-brake evaluations.

Timed in this run on the reference brake with five scattered keys (lining.E, shoe.E,
leading.arc, drum.wall, friction; every design distinct, so each needs its own kernels,
characteristic values and onset scan):

- the chunked batched path (``brakegen.studies.montecarlo.evaluate_chunk``, one chunk of
  4096 designs, synchronous) against a loop over ``brakegen stability``-equivalent single
  evaluations (``Brake.with_value`` per key, ``analysis.critical_friction``: flutter_onset per
  drum order, one design at a time) — timed on a sample and per design;
- 1 against 2 local worker processes (``--scheduler processes``) on 16 chunks, pool start-up
  included; the machine's two cores are shared with other jobs, so beside it a control (a
  fixed pure-Python loop alone and in two processes at once) says how many cores two
  processes actually get — the speed-up cannot exceed that;
- a large study in a child process (``brakegen montecarlo … --out``, 2 workers): wall time and
  peak resident memory of the parent and of its largest worker; 1e6 designs when
  BRAKEGEN_BENCH_MC_FULL=1, else 1e5 and the 1e6 time extrapolated linearly (stated so);
- the Ritz model (reference layout, drum orders 0…7, 2 modes per family, rigid): seconds per
  design of the per-design loop, and what 1e4 designs would take.
"""

from __future__ import annotations

import os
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

    big = montecarlo.prepare(brake, SCATTER, samples=16 * 4096, seed=1, chunk=4096)
    times = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        montecarlo.run(big, "processes", workers=workers)
        times[workers] = time.perf_counter() - t0
        print(f"  {big.samples} designs, {workers} worker process(es)  {times[workers]:7.1f} s "
              f"({big.samples / times[workers]:.0f} designs/s)")
    print(f"  speed-up 1 -> 2 workers            {times[1] / times[2]:10.2f}x "
          f"(load average now {os.getloadavg()[0]:.1f}; a control loop in two processes gets "
          f"{_free_cores():.2f} cores now)")

    full = os.environ.get("BRAKEGEN_BENCH_MC_FULL") == "1"
    n = 1_000_000 if full else 100_000
    with tempfile.TemporaryDirectory() as tmp:
        code = (
            "import resource, sys, time\n"
            "from brakegen.cli import main\n"
            "t0 = time.perf_counter()\n"
            "status = main(['montecarlo', "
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

    text = params.reference_text("paper").replace("\n[model]\n", '\n[model]\nbasis = "ritz"\n', 1) + (
        "\n[model.ritz]\ndrum_orders = [0, 1, 2, 3, 4, 5, 6, 7]\n"
        "shoe_modes = { symmetric = 2, antisymmetric = 2, rigid = true }\n")
    ritz = params.loads(text)
    rs = montecarlo.prepare(ritz, SCATTER, samples=2, seed=1)
    t0 = time.perf_counter()
    montecarlo.run(rs, "synchronous")
    per = (time.perf_counter() - t0) / 2
    print(f"  Ritz (77 DOF), per-design loop     {per:10.2f} s per design; 1e4 designs "
          f"≈ {1e4 * per / 3600:.1f} h on one core, {1e4 * per / 7200:.1f} h on two (not run)")


if __name__ == "__main__":
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    main()
