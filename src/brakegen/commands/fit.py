"""``brakegen fit`` — model updating: fit free parameters to measured μ = 0 frequencies."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_params_flag, count, output_file

HELP = "fit free parameters to measured mu = 0 frequencies (model updating)"
DESCRIPTION = """\
Model updating (paper or Ritz basis): the free parameters (--free KEY[=LO:HI],..., keys as in
parameter files and sweep axes, bounds in the file's units, each a valid value of the key;
default bounds start/100 .. start*100 where the start is > 0; an angle, leading|trailing.start
or .arc, or a spring that starts at 0, needs its bounds) are fitted so that the model's mu = 0
frequencies — undamped: the [model.damping] ratios are not applied (`brakegen modes` of a
damped paper-basis brake lists the damped ones, lower by the factor sqrt(1 - zeta^2) of light
damping) — match the measured ones, by
scipy.optimize.least_squares (trust region, within the bounds) on the relative residuals
w*(f_model - f)/f with the Jacobian of the frequency derivatives (Hellmann-Feynman on the
provider's matrix derivatives, as `brakegen sensitivity`).

--measured F.csv: a header and one row per measured frequency; columns frequency_hz (Hz,
required), weight (> 0, default 1), drum_order (S of the mode), component (drum, leading or
trailing: the part with most of the mode's kinetic energy), label (echoed). Each row is paired
with one model mode (one-to-one, least sum of |ln(f/f_model)| + 0.01*(1 - content affinity),
within its drum order and component where given — Ritz basis: the mode's dominant ones; the
content term, for rows that give a drum order or component, breaks ties between modes within
about 1 % of each other by the mode's energy share in that order and component; re-paired at
the fit until stable). Ritz basis: the modes below model.ritz.f_max.

--starts N (default 16; 0: the local fit alone; points where no valid brake or no pairing
exists are skipped and counted): where two model modes cross, the pairing by
frequency swaps and the residuals kink, and a local fit can stop on the near side of the crossing
(on the reference brake: data made at trailing.start = 184 fitted from 180 stopped at 181.8, rms
0.28 %). So the residual is also evaluated at N quasi-random points within the bounds
(scrambled Sobol', seed 0: the same points on every run; log-uniform where the bounds are > 0),
each paired on its own; from the best 3 a short local fit (10 evaluations per parameter) runs,
continued in full where it ends below twice the best minimum so far, away from the minima
already found (no search when the fit from the file's values matches the data to round-off,
rms < 1e-9). The best minimum is reported; the other minima found are listed ("other local
minima"), so a second solution that fits about as well is seen, not hidden. A search, not a
proof: a basin narrower than the points' spacing can be missed.

Output: fitted values with standard errors (from the Jacobian: s^2 (J^T J)^-1, s^2 the residual
variance; not given when there are as many frequencies as free parameters, the parameters are
not identifiable, or the fit holds a parameter at a bound: "at its lower/upper bound", the data
pull it further and no uncertainty follows), residuals per mode, the correlation of the free parameters, and the
combinations of parameters the frequencies do not determine (e.g. shoe.E with shoe.inertia: only
E*I enters), reported, not fixed. --out fitted.toml: the brake with the fitted values (a complete
parameter file that `brakegen params --check` accepts).

--json schema:
  {"params": FILE|"reference", "fitted": [{"key", "start", "value", "std_error": float|null,
               "at_bound": "lower"|"upper"|null}],
   "residuals_hz": [float], "pairs": [{"frequency_hz", "model_hz", "drum_order", "mode",
   "component", "label"}], "correlation": [[float|null]], "unidentifiable": [{KEY: coefficient}],
   "rms_relative": float, "evaluations": int, "starts": int, "starts_skipped": int, "from_file_values": bool,
   "other_minima": [{"values": {KEY: float}, "rms_relative": float, "from_file_values": bool}]}
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--measured", required=True, metavar="F.csv", help="measured frequencies (CSV)")
    parser.add_argument("--free", required=True, metavar="KEY[=LO:HI],...", help="free parameters and bounds")
    parser.add_argument("--out", type=output_file, default=None, metavar="fitted.toml",
                        help="write the fitted parameter file")
    parser.add_argument("--starts", type=count(4096), default=None, metavar="N",
                        help="quasi-random starts within the bounds (default 16; 0: the local fit alone)")
    add_json_flag(parser)


def _num(x):
    import math

    return None if x is None or not math.isfinite(x) else float(x)


def run(args) -> int:
    import math

    import numpy as np

    from brakegen import params
    from brakegen.fileio import atomic_write, to_json
    from brakegen.sensitivity import fit, onsets

    brake = params.load(args.params)
    onsets.provider_for(brake)
    free = fit.parse_free(args.free, brake)
    measured = fit.read_measured(args.measured)
    result = fit.fit(brake, measured, free, starts=fit.STARTS if args.starts is None else args.starts)
    if brake.model.basis == "ritz":  # the fitted brake's frequencies are its basis's: resolved?
        from brakegen.commands._ritz import warn_basis

        warn_basis(result.brake, None)
    minima = [{"values": {f.key: float(v) for f, v in zip(free, x)}, "rms_relative": rms,
               "from_file_values": own} for x, rms, own in result.minima]
    if args.out:
        atomic_write(args.out, result.brake.to_toml())
    rel = (result.model_hz - measured.frequency_hz) / measured.frequency_hz
    rms = float(math.sqrt(np.mean(rel**2)))
    if args.json:
        print(to_json({
            "params": args.params or "reference",
            "fitted": [{"key": f.key, "start": f.start, "value": float(v), "std_error": e, "at_bound": at}
                       for f, v, e, at in zip(free, result.values, result.std_errors, result.at_bound)],
            "residuals_hz": [float(r) for r in result.residuals_hz],
            "pairs": [{"frequency_hz": float(fm), "model_hz": float(f), "drum_order": S, "mode": i + 1,
                       "component": c, "label": lab}
                      for fm, f, (S, i, c), lab in zip(measured.frequency_hz, result.model_hz, result.pairs, measured.label)],
            "correlation": [[_num(x) for x in row] for row in result.correlation],
            "unidentifiable": result.unidentifiable,
            "rms_relative": rms,
            "evaluations": result.nfev,
            "starts": result.starts,
            "starts_skipped": result.skipped,
            "from_file_values": result.from_start,
            "other_minima": minima,
        }), end="")
        return 0
    print(f"Fit to {args.measured} — {args.params or 'reference brake'}: {len(measured.frequency_hz)} "
          f"frequencies, {len(free)} free parameters ({result.nfev} evaluations)")
    w = max([22] + [len(f.key) for f in free])  # a support spring's key is longer
    print(f"  {'key':<{w}} {'start':>12} {'fitted':>12} {'std error':>11}  change")
    for f, v, e, at in zip(free, result.values, result.std_errors, result.at_bound):
        err = f"{e:11.3g}" if e is not None else f"{'—':>11}"
        bound = f"  at its {at} bound (the data pull it further)" if at else ""
        change = f"{100 * (v / f.start - 1):+.2f} %" if f.start else f"{v - f.start:+.6g}"
        print(f"  {f.key:<{w}} {f.start:12.6g} {v:12.6g} {err}  {change}{bound}")
    print()
    print(f"  {'measured Hz':>12} {'model Hz':>10} {'residual':>9}  S  mode  component  label")
    for fm, fmod, (S, i, c), lab in zip(measured.frequency_hz, result.model_hz, result.pairs, measured.label):
        print(f"  {fm:12.2f} {fmod:10.2f} {100 * (fmod - fm) / fm:+8.2f}% {'-' if S is None else S:>2} {i + 1:>5}  {c:<9}  {lab}")
    print(f"  rms relative residual {100 * rms:.3g} %")
    if len(free) > 1 and not np.isnan(result.correlation).all():
        print()
        print("  correlation: " + "; ".join(
            f"{free[a].key}~{free[b].key} {result.correlation[a, b]:+.3f}"
            for a in range(len(free)) for b in range(a + 1, len(free))))
    coordinate = {f.key: f"ln({f.key})" if f.start > 0 else f"({f.key}/{f.scale:g})" for f in free}
    for combo in result.unidentifiable:
        print("  unidentifiable: the frequencies do not determine the combination "
              + " ".join(f"{c:+.3f}·{coordinate[k]}" for k, c in combo.items()) + " (standard errors not given)")
    if not result.from_start:
        skipped = (f" ({result.skipped} skipped: no valid brake, or no mode to pair a row with, there)"
                   if result.skipped else "")
        print(f"  the best of the fit from the file's values and {result.starts} quasi-random starts within the "
              f"bounds{skipped}; the fit from the file's values stopped at another local minimum (below)")
    if minima:
        print("  other local minima: " + "; ".join(
            ", ".join(f"{k} = {v:.6g}" for k, v in mm["values"].items())
            + f" (rms {100 * mm['rms_relative']:.3g} %{', the fit from the file values' if mm['from_file_values'] else ''})"
            for mm in minima))
    if all(e is None for e in result.std_errors) and not result.unidentifiable:
        print("  standard errors not given: as many frequencies as free parameters (no residual to estimate the noise)")
    if args.out:
        print(f"  wrote {args.out}")
    return 0
