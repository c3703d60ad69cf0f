"""``brakegen sensitivity`` — which parameter raises μ_c: dμ_c/dp, df_onset/dp per onset, ranked."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_params_flag, mu_max, output_file

HELP = "sensitivities of every onset (mu_c, frequency) to the parameters, ranked; tornado chart"
DESCRIPTION = """\
For every onset in 0 <= |mu| <= --mu-max (as `brakegen stability` finds it: paper basis, the
first onset of every drum order; Ritz basis, every onset of the whole brake below f_max, labelled
by its content), the derivatives of the critical friction coefficient mu_c and of the onset frequency with
respect to each parameter key (as in parameter files and sweep axes: lining.E, leading.arc,
shoe.E, drum.wall, ...), and the normalised sensitivity (p/mu_c)*dmu_c/dp — the percentage
change of mu_c per percent of p, so that parameters of different units compare ("raise
lining.E 10 % -> mu_c +x %", linearised); for a shoe's start angle, a position whose origin is
arbitrary (0 deg or 360 deg), p is that shoe's arc: the change of mu_c per shift of the shoe by
1 % of its arc ("scale" in --json: the p used). Ranked by |normalised|, largest first. The last
column of the table: the linearised change of mu_c for raising p by 10 %, or by 1 % or 0.1 %
when the larger step would move mu_c by more than 50 % (angles: 1, 0.1 or 0.01 degree) — a
linear estimate far outside its range says nothing.

Paper basis: generated derivative kernels of M, K, A, B and the chain rule to the keys
(lambda1, lambda3 by implicit differentiation of the characteristic equation). Ritz basis: the
exact chain from the keys to the assembler's design values, and the derivatives of the assembled
whole-brake matrices along it from the generated derivative kernels of the blocks
(brakegen_block_derivatives; lambda1, lambda3 and the shape coefficients by implicit
differentiation; brakegen.sensitivity.ritz); the support springs are keys too
(leading.supports.start.radial, ..., N/m). Both: the implicit function theorem on the
onset (undamped: the discriminant of the merging pair; damped: Re s = 0). Units: per unit of the key as written in the file (per degree for start and
arc; Hz per unit for the frequency). An onset at mu = 0 (unstable already) has no derivative
and is listed with a note. --wrt KEY,...: only these keys (default: drum.*, shoe.*, both shoes'
start and arc, lining.*). --plot FILE.png|svg|pdf: a tornado chart per onset.

--json schema:
  {"params": FILE|"reference", "mu_max": float,
   "onsets": [{"label": "S = 2" | "drum S=3" (Ritz: the content), "mu_c": float, "frequency_hz": Hz, "note": str,
               "sensitivities": [{"key", "value", "d_mu_c", "d_frequency_hz", "normalised", "scale"}]}]}
"""


def _keys(text: str) -> list[str]:
    import argparse

    keys = [k.strip() for k in text.split(",")]
    if not all(keys):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty key (give KEY,KEY,... e.g. lining.E,leading.arc)")
    return keys


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--wrt", type=_keys, default=None, metavar="KEY,...",
                        help="parameter keys to differentiate by (default: every physical key)")
    parser.add_argument("--mu-max", type=mu_max, default=2.0, metavar="MU",
                        help="search the onsets in 0 <= |mu| <= MU (default 2)")
    parser.add_argument("--plot", type=output_file, default=None, metavar="FILE.png",
                        help="write a tornado chart (.png, .svg or .pdf)")
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import params
    from brakegen.fileio import to_json
    from brakegen.sensitivity import onsets as sens
    from brakegen.sensitivity.report_section import step_effect

    if args.plot:
        from brakegen.plots import figure_format

        figure_format(args.plot, "--plot")
    brake = params.load(args.params)
    keys = sens.check_keys(brake, args.wrt) if args.wrt is not None else None
    if keys is None:
        sens.provider_for(brake)
    results = sens.onset_sensitivities(brake, keys, mu_max=args.mu_max)
    if brake.model.basis == "ritz":  # the onsets differentiated are the basis's: is it resolved?
        from brakegen.commands._ritz import warn_basis

        warn_basis(brake, None)
    if args.plot:
        from brakegen.sensitivity.plot import tornado

        tornado(args.plot, results, f"What raises μ_c — {args.params or 'reference brake'}")
    if args.json:
        print(to_json({
            "params": args.params or "reference", "mu_max": args.mu_max,
            "onsets": [{
                "label": r.label, "mu_c": r.mu_c, "frequency_hz": r.frequency_hz, "note": r.note,
                "sensitivities": [{"key": s.key, "value": s.value, "d_mu_c": s.d_mu_c,
                                   "d_frequency_hz": s.d_frequency_hz, "normalised": s.normalised,
                                   "scale": s.scale}
                                  for s in r.sensitivities],
            } for r in results],
        }), end="")
        return 0
    print(f"Sensitivities of the onsets — {args.params or 'reference brake'} (0 <= |mu| <= {args.mu_max})")
    if not results:
        print("no onset in the range: nothing to differentiate")
    for r in results:
        print()
        print(f"{r.label}: mu_c = {r.mu_c:.6g} at {r.frequency_hz:.2f} Hz")
        if r.note:
            print(f"  {r.note}")
            continue
        w = max([22] + [len(s.key) for s in r.sensitivities])  # a support spring's key is longer
        print(f"  {'key':<{w}} {'value':>12} {'dmu_c/dp':>12} {'df/dp [Hz]':>12} {'(p/mu_c)dmu_c/dp':>17}  "
              "linearised: raise p by")
        for s in r.sensitivities:
            print(f"  {s.key:<{w}} {s.value:12.6g} {s.d_mu_c:12.4e} {s.d_frequency_hz:12.4e} {s.normalised:17.4f}  "
                  f"{step_effect(s, r.mu_c)}")
    return 0
