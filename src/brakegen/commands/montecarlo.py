"""``brakegen montecarlo`` — squeal propensity under parameter scatter (Dask-scheduled chunks)."""

from __future__ import annotations

import sys
import time

from brakegen.commands._args import add_params_flag, max_evals, mu_max, output_file

HELP = "squeal propensity under manufacturing scatter: Monte-Carlo study in chunks on Dask"
DESCRIPTION = """\
How often does this brake squeal, and at which frequency, when its parameters scatter?

  brakegen montecarlo --scatter lining.E=normal:3e8:10% --scatter shoe.E=uniform:2e11:2.1e11 \\
      --mu normal:0.4:0.05 --samples 10000 --seed 1 --out designs.csv --plot study.png

--scatter KEY=DIST (repeatable): KEY is a numeric key of the parameter file (drum.*, shoe.*,
leading.*, trailing.*, lining.*, model.damping.drum|leading|trailing) or friction; --mu DIST is
--scatter friction=DIST (the operating friction coefficient, signed by model.rotation). With
basis = "ritz" also the support springs leading|trailing.supports.start|end.radial|tangential
(N/m, allowed 0 <= k <= 1e15, 0 = free; the paper model has none: refused there); a spring
absent from the file (a free end) can be scattered too, each design then has that spring.
DIST, in the key's unit (SI, degrees): normal:MEAN:SD, normal:MEAN:SD% (SD a percentage of |MEAN|),
lognormal:MEAN:SD[%] (mean and SD of the value, MEAN > 0), truncnormal:MEAN:SD[%]:LO:HI,
uniform:LO:HI, triangular:LO:MODE:HI. Each distribution is sampled between its 1e-9 and
1 - 1e-9 quantiles, and both ends are checked like a parameter file's values before any work;
one with more mass than that outside the key's allowed range (a normal modulus that can go
negative) is refused.

--sampler random (default; plain Monte-Carlo), lhs (Latin hypercube per block of 256) or
sobol (scrambled Sobol' points in the Saltelli design: N x (d + 2) evaluations for d keys,
N a power of 2; adds first-order Sobol' indices). Points come from one SeedSequence(--seed),
one child per block of 256 designs: the same --seed gives bit-identical results with any
--scheduler, --workers or --chunk.

Per design, as `brakegen stability` computes it for that design's parameter file: every
onset (mu_c = |mu| at which a mode starts to grow, in the direction of the design's signed
friction, searched up to --mu-max; paper model: one per drum order by a batched scan of 128
intervals and bisection; Ritz: one assemble_batch per chunk, then per design the tracking
solver below model.ritz.f_max, equal to `brakegen stability --mu-max` to round-off), and at the
design's own friction the largest growth rate and whether it grows (sigma > 5e-8 |s|). The
Ritz model's cost is its onset scan
(~1 s per design for |mu| <= 0.64 on the reference brake): set --mu-max to the largest |mu|
the study needs (the sampled friction's upper end) — that changes no onset below it.

--scheduler synchronous | threads | processes (default; --workers processes, default one per
core) | ADDRESS of a dask.distributed scheduler (tcp://HOST:PORT; checked before any work;
its workers must have brakegen installed). --chunk designs per task (default 4096 paper,
256 Ritz; rounded up to whole blocks of 256).

--out FILE.csv | FILE.parquet | FILE.nc: one row per design. Columns: each scattered key,
mu_c (empty if none), unstable (0/1), growth_rate (1/s), frequency_hz (of the fastest-growing
mode, empty if stable), onset<j>_mu_c, onset<j>_frequency_hz, onset<j>_family for every onset,
and under sobol a column design (A, B, AB:<key>). Parquet (pandas + pyarrow) and NetCDF
(NetCDF-4 by h5netcdf + h5py, dimension "row"; xarray.open_dataset reads it) need the optional
extra brakegen[tables] (pip install 'brakegen[tables]'); without it, exit 2 naming the missing
package. Finished chunks go to FILE.parts/ as they complete and leave memory at once (the
summary and the table are read back from there, the table written one chunk at a time, so the
parent's memory does not grow with the study); after an interruption --resume continues from
them (the same study: parameter values by their SHA-256, whatever file path they are given by;
scatter, samples, seed, sampler, mu-max, chunk), and the folder is removed once FILE is
written (a device or FIFO such as /dev/stdout is written directly as CSV, its parts in a
temporary folder).

--json prints the summary:
  {"samples", "evaluations", "basis", "sampler", "seed", "mu_max", "scatter": [{"key", "dist"}],
   "unstable", "propensity", "ci95": [lo, hi], "ci_method": "clopper-pearson",
   "bands": [{"center_hz", "lower_hz", "upper_hz", "unstable", "propensity", "ci95"}],
   "families": [{"family", "onsets", "designs", "fraction", "mu_c": {"mean", "sd", "min", "p05", "p50",
                 "p95", "max"}, "histogram": {"edges", "counts"}, "frequency_hz": {"min", "p50", "max"}}],
   "mu_c": {"with_onset", "p05", "p50", "p95"},
   "importance": [{"key", "rank_correlation", "rank_correlation_mu_c", "sobol_first", "sobol_total"}],
   "scan": {"designs_unresolved", "unresolved", "evaluations", "evaluations_unresolved",
            "max_evals"} | null}
propensity: fraction of the N designs unstable at their own friction, with the exact
Clopper-Pearson 95 % interval; bands: base-ten 1/3-octave bands (IEC 61260-1) of the
fastest-growing mode, each the fraction of all N designs squealing in it (a design whose
fastest-growing mode is a divergence, 0 Hz, is in none); importance: Spearman
rank correlation of each key with the verdict, Sobol' indices (sobol only; else null);
families: every onset's mu_c by the onset's content (paper: its drum order), "onsets" of it,
"designs" with at least one (a Ritz design can have two of one content), fraction = designs / N.
scan (Ritz; null for the paper model, whose batched scan has a fixed grid): the designs' onset
scans over every row — rows that left intervals unresolved when the budget --max-evals N
(default 8000 eigen-solves per design) ran out, those intervals in all (per design: the table's
column "unresolved"), the eigen-solves of all scans and of those rows'; > 0 also prints a warning line on stderr
(an onset of those designs may be missing or misplaced: raise --max-evals).
--plot FILE.png|.svg|.pdf: propensity by band, mu_c histograms, importance. Progress with an
estimate of the time left goes to stderr for runs over 2 s (--quiet: off).
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--scatter", action="append", default=[], metavar="KEY=DIST",
                        help="a scattered parameter and its distribution (repeatable)")
    parser.add_argument("--mu", metavar="DIST", default=None,
                        help="distribution of the operating friction coefficient (= --scatter friction=DIST)")
    parser.add_argument("--samples", type=int, default=1000, metavar="N", help="designs (default 1000)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the study (default 0)")
    parser.add_argument("--sampler", default="random", metavar="random|sobol|lhs", help="default random")
    parser.add_argument("--scheduler", default="processes", metavar="synchronous|threads|processes|ADDRESS",
                        help="Dask scheduler (default processes)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local workers (default: one per core)")
    parser.add_argument("--chunk", type=int, default=None, metavar="N", help="designs per task")
    parser.add_argument("--mu-max", type=mu_max, default=2.0, metavar="MU",
                        help="search onsets in 0 <= |mu| <= MU (default 2)")
    parser.add_argument("--max-evals", type=max_evals, default=None, metavar="N",
                        help="eigen-solve budget of each Ritz design's onset scan (default 8000)")
    parser.add_argument("--out", type=output_file, default=None, metavar="FILE.csv|.parquet|.nc",
                        help="per-design table")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted study from FILE.parts/")
    parser.add_argument("--plot", type=output_file, default=None, metavar="FILE.png", help="the study's figure")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


class _Progress:
    """One line on stderr with the designs done and the time left, once a run takes > 2 s."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.t0 = time.perf_counter()
        self.first = None  # (time, done) of the first report: resumed chunks do not count
        self.shown = False

    def __call__(self, done: int, total: int):
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, done)
            return
        if self.quiet or now - self.t0 < 2.0:
            return
        rate = (done - self.first[1]) / max(now - self.first[0], 1e-9)
        eta = (total - done) / rate if rate > 0 else float("inf")
        bar = "#" * int(30 * done / max(total, 1))
        sys.stderr.write(f"\rmontecarlo [{bar:<30}] {100 * done / max(total, 1):5.1f}%  {done}/{total} "
                         f"designs  {rate:8.1f}/s  eta {eta:7.1f} s ")
        sys.stderr.flush()
        self.shown = True

    def close(self):
        if self.shown:
            sys.stderr.write("\n")


def run(args) -> int:
    import shutil
    import tempfile
    from pathlib import Path

    from brakegen import params
    from brakegen.cli import release_warnings
    from brakegen.errors import InputError
    from brakegen.fileio import to_json
    from brakegen.studies import montecarlo, summary, table

    brake = params.load(args.params)
    scatter = list(args.scatter)
    if args.mu is not None:
        if any(s.partition("=")[0].strip() in ("friction", "model.friction") for s in scatter):
            raise InputError("--mu and --scatter friction=…: give the friction distribution once")
        scatter.append(f"friction={args.mu}")
    # a device or FIFO (--out /dev/stdout) is written directly (as CSV); its parts are temporary
    special = args.out is not None and Path(args.out).exists() and not Path(args.out).is_file()
    if args.out is not None and not special:
        table.table_format(args.out)  # the extension, and its library installed
    if args.resume and args.out is None:
        raise InputError("--resume: needs --out FILE (the finished chunks are kept in FILE.parts/)")
    if args.plot:
        from brakegen.plots import figure_format

        figure_format(args.plot, "--plot")
    kind = montecarlo.scheduler_kind(args.scheduler)
    if args.workers is not None:
        if kind == "address":
            raise InputError("--workers: applies to the local schedulers; a dask.distributed cluster has its own")
        if args.workers < 1:
            raise InputError(f"--workers {args.workers}: must be >= 1")
    study = montecarlo.prepare(brake, scatter, args.samples, args.seed, args.sampler, args.mu_max, args.chunk,
                               args.max_evals)
    client = montecarlo.connect(args.scheduler) if kind == "address" else None
    if brake.model.basis == "ritz":  # every design is solved on the file's basis: say if it is too small
        from brakegen.commands._ritz import warn_basis

        warn_basis(brake, None)
    release_warnings()
    if special and args.resume:
        raise InputError(f"--resume: {args.out} is not a regular file; a resumable study needs --out FILE.csv")
    # every finished chunk goes to a parts folder and leaves memory at once; the summary and the
    # table are read back from it a few columns / one chunk at a time (memory bounded)
    scratch = None
    if args.out and not special:
        parts = Path(args.out + ".parts")
    else:
        scratch = tempfile.mkdtemp(prefix="brakegen-montecarlo-")
        parts = Path(scratch) / "parts"
    progress = _Progress(args.quiet)
    try:
        try:
            montecarlo.run(study, args.scheduler, args.workers, parts=parts, resume=args.resume,
                           progress=progress, client=client, collect=False)
        finally:
            progress.close()
            if client is not None:
                client.close()
        results = montecarlo.Parts(parts, study)
        result = summary.summarise(study, results)
        if args.out:
            table.write(args.out, study, results)
            shutil.rmtree(parts, ignore_errors=True)
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    scan = result["scan"]
    if scan and scan["unresolved"]:
        from brakegen.commands._args import warn_unresolved

        warn_unresolved(scan["unresolved"], scan["evaluations_unresolved"], scan["max_evals"],
                        f"the onset scans of {scan['designs_unresolved']} of {result['evaluations']} designs "
                        f"(column unresolved of --out)")
    if args.plot:
        from brakegen.studies.figures import study_figure

        study_figure(args.plot, result, title=f"Monte-Carlo study — {args.params or 'reference brake'}")
    if args.json:
        print(to_json(result), end="")
        return 0
    print(_text(result, args.params or "reference brake"))
    return 0


def _text(s: dict, source: str) -> str:
    lo, hi = s["ci95"]
    lines = [f"Monte-Carlo study — {source}; {s['samples']} designs ({s['sampler']}, seed {s['seed']}), "
             f"{s['basis']} model",
             "scatter: " + ", ".join(f"{x['key']}={x['dist']}" for x in s["scatter"]),
             f"squeal propensity {100 * s['propensity']:.2f} % ({s['unstable']} of {s['samples']}), "
             f"95 % interval [{100 * lo:.2f}, {100 * hi:.2f}] % (Clopper-Pearson)", ""]
    if s["bands"]:
        lines.append(f"{'band Hz':>9} {'squeal %':>9} {'95 % interval':>17}")
        for b in s["bands"]:
            lines.append(f"{b['center_hz']:9.0f} {100 * b['propensity']:9.2f} "
                         f"[{100 * b['ci95'][0]:6.2f}, {100 * b['ci95'][1]:6.2f}]")
        lines.append("")
    if s["families"]:
        lines.append(f"{'onset family':<22} {'onsets':>7} {'designs':>7} {'mu_c p05':>9} {'p50':>8} {'p95':>8}"
                     f"  {'onset Hz p50 (min … max)'}")
        for f in s["families"]:
            m, h = f["mu_c"], f["frequency_hz"]
            lines.append(f"{f['family']:<22} {f['onsets']:>7} {f['designs']:>7} {m['p05']:9.4f} {m['p50']:8.4f} "
                         f"{m['p95']:8.4f}  {h['p50']:.0f} ({h['min']:.0f} … {h['max']:.0f})")
        lines.append("")
    lines.append(f"{'key':<26} {'rho(squeal)':>12} {'rho(mu_c)':>10} {'Sobol S1':>9}")
    for r in s["importance"]:
        rho = "—" if r["rank_correlation"] is None else f"{r['rank_correlation']:+.3f}"
        rho_mu = "—" if r["rank_correlation_mu_c"] is None else f"{r['rank_correlation_mu_c']:+.3f}"
        s1 = "—" if r["sobol_first"] is None else f"{r['sobol_first']:.3f}"
        lines.append(f"{r['key']:<26} {rho:>12} {rho_mu:>10} {s1:>9}")
    return "\n".join(lines)
