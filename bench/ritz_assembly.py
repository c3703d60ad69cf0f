"""Ritz assembly: the generated block kernels (brakegen.ritz_assembly) against the quadrature.

Side by side, on the converged reference basis of bench/ritz_vs_fe.py (drum orders 0…12
extensible, 6 flexural modes per family + rigid per shoe: 77 coordinates), reference brake, free
shoes, surface friction:

- ``ritz_quadrature.assemble`` — the reference of record (vectorised Gauss–Legendre of the
  definitions), what a user would otherwise call: its first call (Legendre rules not yet
  cached) and the median of warm calls — the baseline of every ratio;
- ``ritz_assembly.assemble`` with each kernel back end (``backend="numpy"``, the generated
  NumPy module; ``"c"``, its compiled twin from ``make blocks``, if built) — one design (target
  ≤ 1 ms): the same brake again and again (median; its shoes' λ's then come from the
  assembler's small cache) and 21 brakes whose arcs all differ (median; every call solves its
  λ's);
- ``ritz_assembly.assemble_batch`` per back end — 10⁴ designs (drum E, shoe E and I, lining
  stiffness spread ±10 %; arcs as the reference) in chunks of CHUNK designs (the five 77×77
  matrices of 10⁴ designs are 2.4 GB), µs per design (target ≤ 50 µs, ≥ 1000× the
  quadrature), the same in chunks of SMALL_CHUNK (outputs and temporaries stay in cache), and
  1000 designs whose arcs differ too (every design's λ's solved);
- what no assembler of this output avoids, per design: allocating and writing the five (n·n, N)
  matrices (np.zeros + one full assignment, as the assembler allocates them; np.empty + one
  assignment, a single pass), and the kernels alone (every kernel call of the layout's plan on
  a ready value table: no gathers into the matrices, no products, no scatter);
- where the batched time goes (cProfile of one chunk, by module), the kernel points evaluated
  per design.

Run alone: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python bench/ritz_assembly.py``.
Shared machine: read the ratios and the CPU times, not the last digit.
"""

from __future__ import annotations

import cProfile
import pstats
import time

import numpy as np


N_BATCH = 10_000
CHUNK = 250
SMALL_CHUNK = 50
N_ARCS = 1_000
TARGETS = {"single_ms": 1.0, "batch_us": 50.0, "ratio": 1000.0}


def _layout():
    from brakegen.layout import DofLayout

    return DofLayout.ritz(drum_orders=range(0, 13), shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True})


def _designs(n: int, seed: int, arcs: bool = False):
    from brakegen import params
    from brakegen.ritz_assembly import Designs

    base = Designs.from_brakes([params.reference("paper")])
    rng = np.random.default_rng(seed)
    values = {k: np.repeat(v, n) for k, v in base.values.items()}
    for key in ("drum.E", "leading.E", "trailing.E", "leading.inertia", "trailing.inertia", "lining.stiffness"):
        values[key] = values[key] * rng.uniform(0.9, 1.1, n)
    if arcs:
        for shoe in ("leading", "trailing"):
            values[f"{shoe}.half_arc"] = np.radians(rng.uniform(100.0, 160.0, n)) / 2
    return Designs(values, base.method)


def _chunks(designs, size):
    from brakegen.ritz_assembly import Designs

    for lo in range(0, designs.n, size):
        yield Designs({k: v[lo:lo + size] for k, v in designs.values.items()}, designs.method)


def _profile(fn) -> str:
    """Shares of fn()'s time by where it is spent (own time per module)."""
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    stats = pstats.Stats(prof).stats
    groups = {"generated kernels": 0.0, "compiled kernels + their gathers": 0.0,
              "ritz_assembly (gather, products, scatter)": 0.0, "λ solves (shoe)": 0.0, "numpy/other": 0.0}
    for (filename, _, _), (_, _, tottime, _, _) in stats.items():
        if "brakegen_blocks" in filename:
            groups["generated kernels"] += tottime
        elif filename.endswith("block_library.py"):
            groups["compiled kernels + their gathers"] += tottime
        elif filename.endswith("ritz_assembly.py"):
            groups["ritz_assembly (gather, products, scatter)"] += tottime
        elif filename.endswith("shoe.py") or "scipy" in filename:
            groups["λ solves (shoe)"] += tottime
        else:
            groups["numpy/other"] += tottime
    total = sum(groups.values()) or 1.0
    return ", ".join(f"{k} {100 * v / total:.0f} %" for k, v in groups.items() if v)


def _kernel_points(layout) -> str:
    """Kernel evaluations per design of the plan, by group."""
    from brakegen import ritz_assembly as ra

    points = ra._plan(layout).points()
    return (f"{sum(points.values())} per design: " + ", ".join(f"{v} {k}" for k, v in points.items())
            + " (one kernel per block pair would be 7633)")


def _output_floor(n: int, size: int, alloc=np.zeros) -> None:
    """Allocate the five (n·n, size) matrices of a chunk and write each entry once."""
    for _ in range(5):
        m = alloc((n * n, size))
        m[...] = 1.0


def _kernels_alone(layout, designs, backend: str):
    """fn() evaluating every kernel call of the layout's plan on a ready value table."""
    from brakegen import ritz_assembly as ra

    plan, lib = ra._plan(layout), ra._library(backend)
    V = ra._values(designs, plan, "surface")
    if lib is not None:
        V = np.ascontiguousarray(V.T)
    f = plan.factored
    calls = ([c for c, _ in plan.arcs] + [c for c, _ in plan.circles] + [c for c, _, _, _ in f.weights]
             + [f.trig] + [c for c, _, _ in f.moments])

    def run():
        for call in calls:
            ra._evaluate(call, V, lib)
    return run


def _distinct_brakes(count: int, seed: int):
    """``count`` reference brakes whose shoe arcs all differ (100°–160°)."""
    from brakegen import params

    rng = np.random.default_rng(seed)
    base = params.reference("paper")
    return [base.with_value("leading.arc", float(a)).with_value("trailing.arc", float(b))
            for a, b in rng.uniform(100.0, 160.0, (count, 2))]


def _both(fn, repeat: int, per: int = 1) -> tuple[float, float]:
    """(median wall, median CPU) seconds of ``fn()`` over ``repeat`` runs, divided by ``per``.
    On this shared machine other jobs inflate the wall time; the CPU time of this process is
    the steadier figure (both are printed)."""
    wall, cpu = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)) / per, float(np.median(cpu)) / per


def main() -> None:
    from brakegen import block_library, params
    from brakegen import ritz_assembly as ra
    from brakegen import ritz_quadrature as rq

    brake, layout = params.reference("paper"), _layout()
    backends = ["numpy"] + (["c"] if block_library.library() is not None else [])
    print(f"  reference brake, {layout.size} coordinates (drum orders 0-12 extensible, 6+6 modes + rigid per shoe), "
          f"free shoes, surface friction; wall and CPU time medians, ratios against the warm quadrature")
    if "c" not in backends:
        print(f"  compiled block kernels: not used ({block_library.reason()})")

    t0 = time.perf_counter()
    ref = rq.assemble(brake, layout)
    quad_cold = time.perf_counter() - t0
    quad = _both(lambda: rq.assemble(brake, layout), repeat=7)

    def line(label, t, unit, target=""):
        scale = 1e3 if unit == "ms" else 1e6
        print(f"  {label:<58} {t[0] * scale:9.2f} {unit} {quad[0] / t[0]:8.1f}x   CPU {t[1] * scale:9.2f} {unit} "
              f"{quad[1] / t[1]:8.1f}x{target}")

    print(f"  {'ritz_quadrature.assemble, first call':<58} {quad_cold * 1e3:9.2f} ms")
    line("ritz_quadrature.assemble, warm", quad, "ms")
    designs = _designs(N_BATCH, seed=1)
    chunks = list(_chunks(designs, CHUNK))
    small = list(_chunks(_designs(10 * SMALL_CHUNK * 4, seed=5), SMALL_CHUNK))
    varied = list(_chunks(_designs(N_ARCS, seed=2, arcs=True), CHUNK))
    others = _distinct_brakes(21, seed=4)
    errors = {}
    for backend in backends:
        new = ra.assemble(brake, layout, backend=backend)
        errors[backend] = max(np.abs(getattr(new, m) - getattr(ref, m)).max() / np.abs(getattr(ref, m)).max()
                              for m in ("M", "K", "A", "B"))
        single = _both(lambda: ra.assemble(brake, layout, backend=backend), repeat=41)
        it = iter(others * 2)
        ra.assemble(next(it), layout, backend=backend)  # (every one of the 21 below is a first call for its arcs)
        single_new = _both(lambda: ra.assemble(next(it), layout, backend=backend), repeat=20)
        ra.assemble_batch(chunks[0], layout, backend=backend)  # warm up (the plan of the layout)

        def run(parts):
            def go():
                for c in parts:
                    ra.assemble_batch(c, layout, backend=backend)
            return go

        batched = _both(run(chunks), repeat=3, per=N_BATCH)
        in_cache = _both(run(small), repeat=3, per=len(small) * SMALL_CHUNK)
        arcs_varied = _both(run(varied), repeat=3, per=N_ARCS)  # (250 distinct arcs a chunk: λ's not cached)
        alone = _both(_kernels_alone(layout, chunks[0], backend), repeat=5, per=CHUNK)
        alone_one = _both(_kernels_alone(layout, ra.Designs.from_brakes([brake]), backend), repeat=41)
        line(f"ritz_assembly.assemble, one design [{backend}]", single, "ms",
             f"   (target <= {TARGETS['single_ms']:g} ms)")
        line("  the same, 20 brakes with their own arcs", single_new, "ms")
        line("  its kernel calls alone", alone_one, "ms")
        line(f"ritz_assembly.assemble_batch, {N_BATCH} designs / {CHUNK} [{backend}]", batched, "us",
             f"   (target <= {TARGETS['batch_us']:g} us, >= {TARGETS['ratio']:g}x)")
        line(f"  the same in chunks of {SMALL_CHUNK}", in_cache, "us")
        line(f"  the same, {N_ARCS} designs with their own arcs", arcs_varied, "us")
        line(f"  its kernel calls alone (chunk of {CHUNK})", alone, "us")
    floor = _both(lambda: _output_floor(layout.size, CHUNK), repeat=5, per=CHUNK)
    single_pass = _both(lambda: _output_floor(layout.size, CHUNK, np.empty), repeat=5, per=CHUNK)
    line("floor: np.zeros + one write of the 5 output matrices", floor, "us")
    line("floor: np.empty + one write of the 5 output matrices", single_pass, "us")
    print("  generated = quadrature to " + ", ".join(f"{e:.1e} [{b}]" for b, e in errors.items())
          + " of each matrix's largest entry")
    print(f"  kernel points: {_kernel_points(layout)}")
    for backend in backends:
        print(f"  where the batched time goes [{backend}]: "
              f"{_profile(lambda: ra.assemble_batch(chunks[1], layout, backend=backend))}")
        one = _profile(lambda: [ra.assemble(b, layout, backend=backend) for b in others])
        print(f"  one design [{backend}]: {one}")


if __name__ == "__main__":
    import os
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
