"""``brakegen report`` — the main job: the full report on a brake (default: the reference)."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_max_evals_flag, add_params_flag, output_dir, mu_max

HELP = "the main job: Table 1, coupled frequencies vs Table 2, critical friction, plots (Markdown)"
DESCRIPTION = """\
Writes OUT/report.md with its figures (PNG) for the brake of --params (default: the embedded
reference brake, SPEC §8) and prints a short summary:

  - Table 1 reproduced: exact, improved and Okamura characteristic values against the printed ones
  - coupled natural frequencies at mu = 0 per drum order, beside the paper's Table 2, and the
    bare-ring ratios
  - the critical friction coefficient mu_c per drum order, with onset frequency and merging modes
  - the mode-coupling diagram, a stability map (friction x lining modulus) and the mode shapes
    (with the unstable complex mode where an order has an onset), and the effect of damping: the
    configured [model] damping against none, or, when none is configured, a labelled example
  - model convergence: the whole-brake Ritz model (the brake run as a Ritz brake: extensible
    drum, shoe rigid-body motion, surface friction, free shoes, undamped) on a ladder of bases,
    and the paper model's onsets against it (`brakegen convergence --help`; ~5-10 s more)

Every statement is computed from the brake reported on: comparisons with the paper print the
difference and say "agree" only within the stated tolerance (2 %). The diagrams span friction
0 to 1.5 x the larger of the largest onset and the configured friction (at most --mu-max; all
of it when no order has an onset) and the lining modulus over a decade around the brake's
(log scale); the report's "Reproduce" lines repeat
--params, --mu-max and --out as used.

Figures: mode_coupling.png, stability_map.png, mode_shapes_S<S>.png, convergence.png. The folder is written as a
whole: built in a hidden sibling folder, then swapped in, so report.md and the figures always
come from one run (report.md ends with the SHA-256 of each figure); an interrupted run leaves
the old folder as it was. OUT may be new, empty, or a previous report (only report.md and the
figure names above, report.md starting "# brakegen report"): the swap replaces the whole folder,
so any other folder is refused before anything is computed.

--json schema: {"report": path, "figures": [paths], "summary": [lines], "seconds": float}

--max-evals N: the eigen-solve budget of the stability section's onset scans (and the damping
comparison's). When a scan runs out of it, the intervals it left unresolved are stated in the
stability section and the summary ("unresolved: ..."), and a warning line goes to stderr.
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--out", metavar="DIR", type=output_dir, default="report",
                        help="output folder: new, empty or a previous report (default: ./report)")
    parser.add_argument("--mu-max", type=mu_max, default=1.5, metavar="MU",
                        help="friction range of the onset search; the diagrams' at most (default 1.5)")
    add_max_evals_flag(parser)
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import params, report
    from brakegen.fileio import to_json

    report.check_out_dir(args.out)  # refused before any work
    brake = params.load(args.params)
    summary = report.build(brake, args.out, mu_max=args.mu_max, params_path=args.params,
                           max_evals=args.max_evals)
    if args.json:
        print(to_json({"report": str(summary.path), "figures": [str(p) for p in summary.figures],
                       "summary": summary.lines, "seconds": summary.seconds}), end="")
        return 0
    print(f"brakegen report: {summary.path} ({len(summary.figures)} figures, {summary.seconds:.1f} s)")
    for line in summary.lines:
        print(f"  {line}")
    return 0
