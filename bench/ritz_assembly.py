"""Ritz assembly: the generated block kernels (brakegen.ritz_assembly) against the quadrature.

Side by side, on the converged reference basis of bench/ritz_vs_fe.py (drum orders 0…12
extensible, 6 flexural modes per family + rigid per shoe: 77 coordinates), reference brake, free
shoes, surface friction:

- ``ritz_quadrature.assemble`` — the reference of record (vectorised Gauss–Legendre of the
  definitions), what a user would otherwise call: its first call (Legendre rules not yet
  cached) and the median of warm calls — the baseline of every ratio;
- the assembler by five paths (:data:`PATHS`): ``numpy`` (backend="numpy": the generated
  NumPy kernels, NumPy products and scatter), ``c kernels`` (the compiled kernels call by call,
  NumPy products and scatter: the path before the fused one, ``fused=False``), ``c fused,
  before`` (the fused path as it was: every kernel call rerun for every design,
  ``reuse=False``), ``c fused`` (backend="c", what "auto" takes: the compiled plan executor
  runs kernels, products and scatter design by design, each entry written once, a kernel call
  whose arguments are the last design's not rerun, nor a product none of whose kernel calls
  reran; the kernels' stiffness factors E·I and the drum's E multiplied in afterwards, so that
  designs differing in materials rerun no kernel) and ``c fused into Buffers`` (the same into
  one ``ritz_assembly.Buffers`` per chunk size, reused for every chunk: no fresh memory, each
  design's zeros written by the first chunk only, the value table's rows of the arcs kept while
  the arcs repeat — what ``studies/ritz_batch`` does) — one
  design (target ≤ 1 ms; not the Buffers path): the same brake again and again (median; its
  shoes' λ's then come from the assembler's small cache) and 21 brakes whose arcs all differ
  (median; every call solves its λ's);
- batched, µs per design (target ≤ 50 µs, ≥ 1000× the quadrature): 10⁴ designs (drum E, shoe
  E and I, lining stiffness spread ±10 %; arcs as the reference) in chunks of CHUNK and of
  SMALL_CHUNK designs, each chunk's matrices dropped before the next (not kept: the five 77×77
  matrices of 10⁴ designs are 2.4 GB), 1000 designs whose arcs differ too (every design's
  λ's solved) and 1000 designs with every parameter spread ±10 % (no kernel call's arguments
  repeat from one design to the next: the fused path's worst case); then the same in a
  subprocess whose allocator keeps freed memory
  (GLIBC_TUNABLES, :data:`RECYCLED`: each chunk's outputs reuse the last one's pages — no page
  faults, as for a study that drops its chunks; with the default allocator a chunk's outputs
  are often fresh pages, which the kernel zeroes and maps one fault at a time, 58 per design);
- what no assembler of this output avoids, per design: allocating and writing the five (n·n, N)
  matrices (np.zeros + one full assignment, as the NumPy path allocates them; np.empty + one
  assignment, a single pass), writing every nonzero entry into Buffers (the executor's
  copy-out alone: their 64-byte lines, streamed — what a chunk writes when every matrix
  changes; a chunk whose designs share M, A and B with what the Buffers hold, as the bench's
  materials study after its first chunk, copies K alone), the kernels alone (every kernel call of the plan on a ready value
  table; for the fused path the executor with no operations: its gathers and kernel calls), the
  value table (NumPy, per chunk);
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
SMALL_CHUNK = 32
N_ARCS = 1_000
TARGETS = {"single_ms": 1.0, "batch_us": 50.0, "ratio": 1000.0}

#: The assembler's paths: keyword arguments of ``ritz_assembly._assemble`` (backend, fused,
#: reuse; "out": into Buffers of the chunk's size, reused chunk after chunk).
PATHS = {"numpy": {"backend": "numpy"}, "c kernels": {"backend": "c", "fused": False},
         "c fused, before": {"backend": "c", "reuse": False}, "c fused": {"backend": "c"},
         "c fused into Buffers": {"backend": "c", "out": True}}
FUSED = ("c fused, before", "c fused", "c fused into Buffers")

#: glibc's allocator keeping freed memory for reuse (the recycled-memory subprocess).
RECYCLED = "glibc.malloc.trim_threshold=4294967296:glibc.malloc.mmap_threshold=33554432"


def _layout():
    from brakegen.layout import DofLayout

    return DofLayout.ritz(drum_orders=range(0, 13), shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True})


def _designs(n: int, seed: int, arcs: bool = False, every: bool = False):
    from brakegen import params
    from brakegen.ritz_assembly import KEYS, Designs

    base = Designs.from_brakes([params.reference("paper")])
    rng = np.random.default_rng(seed)
    values = {k: np.repeat(v, n) for k, v in base.values.items()}
    for key in KEYS if every else ("drum.E", "leading.E", "trailing.E", "leading.inertia", "trailing.inertia",
                                   "lining.stiffness"):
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
    groups = {"generated kernels": 0.0, "compiled kernels (+ gathers; fused: the whole executor)": 0.0,
              "ritz_assembly (gather, products, scatter)": 0.0, "λ solves (shoe)": 0.0, "numpy/other": 0.0}
    for (filename, _, _), (_, _, tottime, _, _) in stats.items():
        if "brakegen_blocks" in filename:
            groups["generated kernels"] += tottime
        elif filename.endswith("block_library.py"):
            groups["compiled kernels (+ gathers; fused: the whole executor)"] += tottime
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


def _kernels_alone(layout, designs, path: str):
    """fn() evaluating every kernel call of the layout's plan on a ready value table (the fused
    paths: the plan executor with no operations — its gathers and kernel calls, outputs unused;
    "c fused" and Buffers: the calls whose arguments repeat skipped)."""
    import dataclasses

    from brakegen import ritz_assembly as ra

    plan, lib = ra._plan(layout), ra._library(PATHS[path]["backend"])
    V = ra._values(designs, plan, "surface")
    if lib is not None:
        V = np.ascontiguousarray(V.T)
    if path in FUSED:
        program = ra._program(layout, plan, ra._check_supports(None))
        program = dataclasses.replace(program, operations=program.operations[:0])
        outputs = tuple(np.empty((designs.n, layout.size, layout.size)) for _ in ra.MATRICES)
        return lambda: lib.run(program, V, outputs, reuse=PATHS[path].get("reuse", True))
    f = plan.factored
    calls = ([c for c, _ in plan.arcs] + [c for c, _ in plan.circles] + [c for c, _, _, _ in f.weights]
             + [f.trig] + [c for c, _, _ in f.moments])

    def run():
        for call in calls:
            ra._evaluate(call, V, lib)
    return run


def _copy_out(layout, size: int):
    """fn() of the Buffers path's unavoidable part: the executor writing a chunk's nonzero
    entries alone (its program's COPY operations, sparse and streamed, no kernel call, no
    product) into Buffers holding the zeros."""
    import dataclasses

    from brakegen import ritz_assembly as ra

    designs, plan, lib = _designs(size, seed=3), ra._plan(layout), ra._library("c")
    buffers = ra.Buffers(layout, size)
    ra._assemble(designs, layout, "surface", None, backend="c", out=buffers)  # (the zeros in place)
    program = ra._program(layout, plan, ra._check_supports(None))
    ops = program.operations
    copies = dataclasses.replace(program, kinds=(), calls=program.calls[:0],
                                 operations=np.ascontiguousarray(ops[ops[:, 0] == ra._COPY]))
    VT, views = buffers._table(designs, plan, "surface"), buffers._views(size)
    return lambda: lib.run(copies, VT, views, stream=True, sparse=True, scratch=buffers._scratch)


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


def _assemble(designs, layout, path: str, buffers=None):
    """The path's matrices (``buffers``: the Buffers of the Buffers path)."""
    from brakegen import ritz_assembly as ra

    kw = dict(PATHS[path])
    if kw.pop("out", False):
        kw["out"] = buffers
    return ra._assemble(designs, layout, "surface", None, **kw)


def _batched(layout, paths, repeat: int = 3) -> dict:
    """(wall, CPU) seconds per design of every path: 10⁴ designs in chunks of CHUNK and of
    SMALL_CHUNK (each chunk's matrices dropped before the next), 1000 with their own arcs,
    1000 with every parameter their own (chunks of CHUNK)."""
    from brakegen import ritz_assembly as ra

    designs = _designs(N_BATCH, seed=1)
    parts = {"chunk": list(_chunks(designs, CHUNK)), "small": list(_chunks(designs, SMALL_CHUNK)),
             "arcs": list(_chunks(_designs(N_ARCS, seed=2, arcs=True), CHUNK)),
             "every": list(_chunks(_designs(N_ARCS, seed=7, every=True), CHUNK))}
    out = {}
    for path in paths:
        buffers = {size: ra.Buffers(layout, size) for size in (CHUNK, SMALL_CHUNK)} if "out" in PATHS[path] else {}
        _assemble(parts["chunk"][0], layout, path, buffers.get(CHUNK))  # warm up (the layout's plan and program)
        for key, chunks in parts.items():
            def go(chunks=chunks):
                for c in chunks:
                    _assemble(c, layout, path, buffers.get(CHUNK if key != "small" else SMALL_CHUNK))
            out[path, key] = _both(go, repeat=repeat, per=sum(c.n for c in chunks))
    return out


def _recycled(paths) -> dict | None:
    """:func:`_batched` in a subprocess whose allocator keeps freed memory (:data:`RECYCLED`)."""
    import json
    import os
    import subprocess
    import sys

    env = dict(os.environ, GLIBC_TUNABLES=RECYCLED)
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); import ritz_assembly as b; "
            "r = b._batched(b._layout(), sys.argv[2].split('|')); "
            "print(json.dumps([[k[0], k[1], v] for k, v in r.items()]))")
    try:
        done = subprocess.run([sys.executable, "-c", code, os.path.dirname(os.path.abspath(__file__)), "|".join(paths)],
                              env=env, capture_output=True, text=True, check=True)
    except subprocess.CalledProcessError as exc:
        print(f"  (recycled-memory run failed: {exc.stderr.strip().splitlines()[-1:]})")
        return None
    return {(p, k): tuple(v) for p, k, v in json.loads(done.stdout.strip().splitlines()[-1])}


def main() -> None:
    from brakegen import block_library, params
    from brakegen import ritz_assembly as ra
    from brakegen import ritz_quadrature as rq

    brake, layout = params.reference("paper"), _layout()
    lib = block_library.library()
    paths = ["numpy"] + (["c kernels"] if lib is not None else []) + (
        list(FUSED) if lib is not None and lib.executor is not None else [])
    single_paths = [p for p in paths if "out" not in PATHS[p]]
    print(f"  reference brake, {layout.size} coordinates (drum orders 0-12 extensible, 6+6 modes + rigid per shoe), "
          f"free shoes, surface friction; wall and CPU time medians, ratios against the warm quadrature")
    if lib is None:
        print(f"  compiled block kernels: not used ({block_library.reason()})")
    else:
        print(f"  compiled library {lib.path} (flags of block_library.FLAGS: {' '.join(block_library.FLAGS[5:8])})")

    t0 = time.perf_counter()
    ref = rq.assemble(brake, layout)
    quad_cold = time.perf_counter() - t0
    quad = _both(lambda: rq.assemble(brake, layout), repeat=7)

    def line(label, t, unit, target=""):
        scale = 1e3 if unit == "ms" else 1e6
        print(f"  {label:<62} {t[0] * scale:9.2f} {unit} {quad[0] / t[0]:8.1f}x   CPU {t[1] * scale:9.2f} {unit} "
              f"{quad[1] / t[1]:8.1f}x{target}")

    print(f"  {'ritz_quadrature.assemble, first call':<62} {quad_cold * 1e3:9.2f} ms")
    line("ritz_quadrature.assemble, warm", quad, "ms")
    one = ra.Designs.from_brakes([brake])
    others = _distinct_brakes(21, seed=4)
    errors = {}
    for path in single_paths:
        new = _assemble(one, layout, path)
        errors[path] = max(np.abs(m[0] - getattr(ref, name)).max() / np.abs(getattr(ref, name)).max()
                           for m, name in zip(new, ra.MATRICES) if name != "K_sup")
        single = _both(lambda: _assemble(ra.Designs.from_brakes([brake]), layout, path), repeat=41)
        it = iter(others * 2)
        _assemble(ra.Designs.from_brakes([next(it)]), layout, path)  # (each of the 21 below: a first call for its arcs)
        single_new = _both(lambda: _assemble(ra.Designs.from_brakes([next(it)]), layout, path), repeat=20)
        alone_one = _both(_kernels_alone(layout, one, path), repeat=41)
        line(f"assemble, one design [{path}]", single, "ms", f"   (target <= {TARGETS['single_ms']:g} ms)")
        line("  the same, 20 brakes with their own arcs", single_new, "ms")
        line("  its kernel calls alone", alone_one, "ms")
    batched = _batched(layout, paths)
    for path in paths:
        line(f"assemble_batch, {N_BATCH} designs / {CHUNK} [{path}]", batched[path, "chunk"], "us",
             f"   (target <= {TARGETS['batch_us']:g} us, >= {TARGETS['ratio']:g}x)")
        line(f"  the same in chunks of {SMALL_CHUNK}", batched[path, "small"], "us")
        line(f"  the same, {N_ARCS} designs with their own arcs", batched[path, "arcs"], "us")
        line(f"  the same, {N_ARCS} designs with every parameter their own", batched[path, "every"], "us")
        for size in (CHUNK, SMALL_CHUNK) if "out" not in PATHS[path] else ():
            designs = _designs(size, seed=3)
            line(f"  its kernel calls alone (chunk of {size})", _both(_kernels_alone(layout, designs, path), repeat=5,
                                                                        per=size), "us")
    for size in (CHUNK, SMALL_CHUNK):
        designs = _designs(size, seed=3)
        plan = ra._plan(layout)
        line(f"floor: the value table (NumPy), chunk of {size}",
             _both(lambda: ra._values(designs, plan, "surface"), repeat=5, per=size), "us")
        line(f"floor: np.zeros + one write of the 5 output matrices, chunk of {size}",
             _both(lambda: _output_floor(layout.size, size), repeat=5, per=size), "us")
        line(f"floor: np.empty + one write of the 5 output matrices, chunk of {size}",
             _both(lambda: _output_floor(layout.size, size, np.empty), repeat=5, per=size), "us")
    if "c fused into Buffers" in paths:
        line(f"floor: writing every nonzero entry (Buffers, streamed; no matrix kept), chunk of {CHUNK}",
             _both(_copy_out(layout, CHUNK), repeat=5, per=CHUNK), "us")
    recycled = _recycled(paths)
    if recycled:
        print("  the same batches with the allocator keeping freed memory (GLIBC_TUNABLES: no page faults):")
        for path in paths:
            line(f"  assemble_batch, {N_BATCH} designs / {CHUNK} [{path}]", recycled[path, "chunk"], "us")
            line(f"    the same in chunks of {SMALL_CHUNK}", recycled[path, "small"], "us")
            line(f"    the same, {N_ARCS} designs with their own arcs", recycled[path, "arcs"], "us")
            line(f"    the same, {N_ARCS} designs with every parameter their own", recycled[path, "every"], "us")
    if "c fused" in paths:
        print("  the fused path before -> now (CPU µs per design; default allocator | allocator keeping freed memory):")
        for key, label in (("chunk", f"chunks of {CHUNK}"), ("small", f"chunks of {SMALL_CHUNK}"),
                           ("arcs", "own arcs"), ("every", "every parameter own")):
            cells = []
            for res in (batched, recycled or {}):
                if (FUSED[0], key) in res:
                    b, n, o = (res[p, key][1] * 1e6 for p in FUSED)
                    cells.append(f"{b:6.1f} -> {n:6.1f} fresh memory, {o:6.1f} into Buffers ({b / o:.2f}x)")
            print(f"    {label:<22} " + " | ".join(cells))
    print("  assembler = quadrature to " + ", ".join(f"{e:.1e} [{b}]" for b, e in errors.items())
          + " of each matrix's largest entry")
    print(f"  kernel points: {_kernel_points(layout)}")
    if "c fused" in paths:
        program = ra._program(layout, ra._plan(layout), ra._check_supports(None))
        copies = program.operations[program.operations[:, 0] == ra._COPY]
        written = sum(int(program.lists[o[4] + 1:o[4] + 2 * o[6]:2].sum()) for o in copies)
        k = ra.MATRICES.index("K")
        written_k = sum(int(program.lists[o[4] + 1:o[4] + 2 * o[6]:2].sum()) for o in copies if o[1] == k)
        print(f"  fused into Buffers: {written} of the {5 * layout.size ** 2} matrix entries written per design "
              f"after the first chunk (the rest zero for every design), in {int(copies[:, 6].sum())} runs; "
              f"{written_k} (K's) where M, A, B and K_sup are held already (the materials study after its "
              f"first chunk: Buffers._kept)")
        print(f"  fused program: {program.entries()} entries computed per design (derived values and the "
              f"structurally nonzero of the {5 * layout.size ** 2} matrix entries; {program.factors.shape[0]} terms, "
              f"the rest in {int((program.operations[:, 0] == ra._OUTER).sum())} outer-product blocks); scratch {8 * program.x_size / 1024:.0f} kB, staging "
              f"{8 * program.staging / 1024:.0f} kB per design")
    chunk = _designs(CHUNK, seed=6)
    buffers = ra.Buffers(layout, CHUNK)
    for path in paths:
        _assemble(chunk, layout, path, buffers)
        print(f"  where the batched time goes [{path}]: {_profile(lambda: _assemble(chunk, layout, path, buffers))}")
        if path in single_paths:
            print(f"  one design [{path}]: "
                  f"{_profile(lambda: [_assemble(ra.Designs.from_brakes([b]), layout, path) for b in others])}")


if __name__ == "__main__":
    import os
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
