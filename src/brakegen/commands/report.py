"""``brakegen report`` — the main job: the full report on a brake (default: the reference)."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_params_flag, output_dir, mu_max

HELP = "the main job: Table 1, coupled frequencies vs Table 2, critical friction, plots (Markdown)"
DESCRIPTION = """\
Writes OUT/report.md with its figures (PNG) for the brake of --params (default: the embedded
reference brake, SPEC §8) and prints a short summary:

  - Table 1 reproduced: exact, improved and Okamura characteristic values against the printed ones
  - coupled natural frequencies at mu = 0 per drum order, beside the paper's Table 2, and the
    bare-ring ratios
  - the critical friction coefficient mu_c per drum order, with onset frequency and merging modes
  - the mode-coupling diagram, a stability map (friction x lining modulus) and the mode shapes

Figures: mode_coupling.png, stability_map.png, mode_shapes_S<S>.png. Every file appears only when
complete; report.md is written last.

--json schema: {"report": path, "figures": [paths], "summary": [lines], "seconds": float}
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--out", metavar="DIR", type=output_dir, default="report",
                        help="output folder, created if missing (default: ./report)")
    parser.add_argument("--mu-max", type=mu_max, default=1.5, metavar="MU",
                        help="friction range of the onset search and the diagrams (default 1.5)")
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import params, report
    from brakegen.fileio import to_json

    brake = params.load(args.params)
    summary = report.build(brake, args.out, source=args.params or "reference brake (SPEC §8)", mu_max=args.mu_max)
    if args.json:
        print(to_json({"report": str(summary.path), "figures": [str(p) for p in summary.figures],
                       "summary": summary.lines, "seconds": summary.seconds}), end="")
        return 0
    print(f"brakegen report: {summary.path} ({len(summary.figures)} figures, {summary.seconds:.1f} s)")
    for line in summary.lines:
        print(f"  {line}")
    return 0
