"""``brakegen sweep`` — stability over a grid of parameters."""

from __future__ import annotations

import sys
import time
import warnings

from brakegen.commands._args import add_max_evals_flag, add_params_flag, drum_orders, output_file

HELP = "stability over a grid: friction, lining and any other parameter by its TOML key"
DESCRIPTION = """\
Stability over the Cartesian product of the --vary axes, per drum order.

  brakegen sweep --vary friction=0:1:1001 --vary lining.E=1e8:1e9:101 --out grid.csv

Axes: NAME=START:STOP:COUNT (linear), NAME=START:STOP:COUNT:log (geometric) or NAME=V1,V2,...
NAME is a TOML key of the parameter file (SI units, angles in degrees): friction (alias of
model.friction; the signed coefficient follows model.rotation), lining.E, lining.thickness,
lining.width, lining.contact_radius, drum.*, shoe.*, leading.*, trailing.* (numeric keys).
Friction and lining axes are cheap; every other axis re-evaluates the kernels per value.
Grids of up to 1e7 points run in chunks; memory does not grow with the grid.

Output (CSV by default, --format json): one row per grid point, in C order over the axes as
given (the last --vary varies fastest). Columns: the axes' keys, then for each drum order S
  growth_rate_S<S>   largest real part of the eigenvalues s = sigma + i*omega, 1/s (> 0: it
                     grows; `stability` calls a mode growing beyond the stated band only,
                     sigma > 5e-8 max(|s|, 0.01 |s|max): a damped sigma of 0 … that band is
                     printed here as measured)
  frequency_hz_S<S>  frequency of that eigenvalue, Hz (nan in CSV, null in JSON where the point
                     is undamped and stable: every mode has sigma = 0, so none is "largest")
JSON: {"axes": [{"key", "values"}...], "drum_orders": [...], "columns": [...], "rows": [[...]...]}.
A basis = "ritz" brake (all drum orders in one system) has the columns growth_rate and
frequency_hz (largest sigma among the modes below model.ritz.f_max; undamped, sigma = 0 unless
the mode grows) and "basis": "ritz" in place of "drum_orders"; each slow value re-assembles the
whole system (about a second), friction and lining points cost one n x n eigenvalue problem.
The file appears only when complete. --plot FILE.png (or .svg, .pdf: the extension decides
the format; others are refused) draws the stability map (two axes) or
growth rate against the axis (one axis), largest growth rate over the drum orders; a sweep of
friction alone draws the mode-coupling diagram instead (every branch of every drum order).
A progress bar goes to stderr for runs longer than a few seconds (--quiet: off).

Limits: at most 10000000 points (checked from the axis specs before anything is computed);
every list value and every combination of the slow axes is validated as in a parameter file.
Give the slow axes (anything but friction and lining.*) first: they are then evaluated chunk by
chunk in bounded memory. After a fast axis they are held, at most 40000 combinations x orders.
An axis whose end lies outside the plausible range of its key prints a warning line.
The mode-coupling diagram (paper basis, friction alone) dashes each order's mu_c, from its
onset scan (budget --max-evals); a scan that left intervals unresolved prints a warning line.
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--vary", action="append", metavar="NAME=START:STOP:COUNT", required=True,
                        help="an axis of the grid (repeatable)")
    parser.add_argument("--orders", metavar="S,…", type=drum_orders, default=None,
                        help="drum orders (integers >= 2, e.g. 2-5); default: model.drum_orders (paper basis only)")
    parser.add_argument("--out", metavar="FILE", type=output_file, default=None,
                        help="output file (default: stdout)")
    parser.add_argument("--format", choices=("csv", "json"), default=None,
                        help="output format (default: from --out's suffix, else csv)")
    parser.add_argument("--json", action="store_true", help="same as --format json")
    parser.add_argument("--plot", metavar="FILE.png", type=output_file, default=None,
                        help="also draw the stability map (.png, .svg or .pdf)")
    parser.add_argument("--backend", choices=("numpy", "c"), default="numpy", help="kernel backend")
    add_max_evals_flag(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


class _Progress:
    """A one-line progress bar on stderr, shown only once a run has taken > 2 s."""

    def __init__(self, total: int, quiet: bool):
        self.total, self.quiet = total, quiet
        self.t0 = self.last = time.perf_counter()
        self.shown = False
        self.phase = ("points", self.t0)  # what is counted, and since when (for the eta)

    def update(self, done: int, total: int | None = None, what: str = "points"):
        total = self.total if total is None else total
        now = time.perf_counter()
        if what != self.phase[0]:
            self.phase = (what, now)
        if self.quiet or now - self.t0 < 2.0 or (now - self.last < 0.25 and done < total):
            return
        self.last, self.shown = now, True
        frac = done / total
        bar = "#" * int(30 * frac)
        eta = (now - self.phase[1]) * (1 - frac) / max(frac, 1e-9)
        sys.stderr.write(f"\rsweep [{bar:<30}] {100 * frac:5.1f}%  {done}/{total} {what}  eta {eta:6.1f} s ")
        sys.stderr.flush()

    def kernels(self, done: int, total: int):
        """Progress of the slow axes' kernel evaluations (before the first point)."""
        self.update(done, total, "kernel sets")

    def close(self):
        if self.shown:
            sys.stderr.write("\n")


def _fmt(x) -> str:
    return repr(float(x))


def _fmt_json(x) -> str:
    # JSON has no NaN: an undefined frequency (undamped and stable, every mode ties) is null.
    return "null" if x != x else repr(float(x))


def run(args) -> int:
    import numpy as np

    from brakegen import params, sweep
    from brakegen.cli import release_warnings
    from brakegen.errors import InputError, PlausibilityWarning
    from brakegen.fileio import atomic_open

    brake = params.load(args.params)
    ritz = brake.model.basis == "ritz"
    if ritz and args.orders:
        raise InputError('--orders: a basis = "ritz" brake couples its drum orders in one system '
                         '(set them in [model.ritz])')
    if ritz and args.backend != "numpy":
        raise InputError(f'--backend {args.backend}: a basis = "ritz" sweep has only the numpy backend')
    axes = sweep.parse_axes(args.vary)
    orders = [] if ritz else (args.orders or list(brake.model.drum_orders))
    fmt = "json" if args.json else args.format
    if fmt is None:
        fmt = "json" if (args.out or "").endswith(".json") else "csv"
    if args.plot and len(axes) > 2:
        raise InputError("--plot: a stability map needs one or two --vary axes")
    if args.plot:
        from brakegen.plots import figure_format

        figure_format(args.plot, "--plot")  # .png, .svg or .pdf: refused before any work

    columns = [a.key for a in axes]
    for S in orders:
        columns += [f"growth_rate_S{S}", f"frequency_hz_S{S}"]
    if ritz:
        columns += ["growth_rate", "frequency_hz"]
    total = sweep.grid_size(axes)
    progress = _Progress(total, args.quiet)
    if ritz:
        from brakegen import ritz_sweep

        chunks = ritz_sweep.run(brake, axes, progress=progress.kernels)
    else:
        chunks = sweep.run(brake, axes, orders, backend=args.backend, progress=progress.kernels)
    # The input is valid (sweep.run validates before returning): warn about implausible axis
    # ends, and show every warning now rather than after a long run.
    for axis in axes:
        for value in dict.fromkeys((float(axis.values.min()), float(axis.values.max()))):
            line = params.value_warning(axis.key, value)
            if line is not None:
                warnings.warn(f"--vary {axis.key}: {line}", PlausibilityWarning, stacklevel=1)
    release_warnings()
    keep = which = None
    if args.plot:
        keep = np.empty(total)
        which = np.empty(total, dtype=int)  # the drum order (index) with the largest σ

    def write(handle):
        if fmt == "csv":
            handle.write(",".join(columns) + "\n")
        else:
            import json

            # json.dumps of the head, written piecewise: an axis may hold 1e7 values.
            handle.write('{"axes": [')
            for i, a in enumerate(axes):
                handle.write(("" if i == 0 else ", ") + '{"key": ' + json.dumps(a.key) + ', "values": [')
                for j in range(0, len(a.values), 65536):
                    handle.write(("" if j == 0 else ", ") + ", ".join(map(_fmt, a.values[j:j + 65536].tolist())))
                handle.write("]}")
            head = '"basis": "ritz"' if ritz else f'"drum_orders": {json.dumps(orders)}'
            handle.write(f'], {head}, "columns": {json.dumps(columns)}, "rows": [')
        first = True
        for chunk in chunks:
            n = chunk.growth_rate.shape[1]
            cols = list(chunk.coords)
            for k in range(chunk.growth_rate.shape[0]):
                cols += [chunk.growth_rate[k], chunk.frequency_hz[k]]
            table = np.column_stack(cols)
            if fmt == "csv":
                handle.write("\n".join(",".join(map(_fmt, row)) for row in table.tolist()) + "\n")
            else:
                body = ", ".join("[" + ", ".join(map(_fmt_json, row)) + "]" for row in table.tolist())
                handle.write(("" if first else ", ") + body)
            first = False
            if keep is not None:
                keep[chunk.start:chunk.start + n] = chunk.growth_rate.max(axis=0)
                which[chunk.start:chunk.start + n] = chunk.growth_rate.argmax(axis=0)
            progress.update(chunk.start + n)
        if fmt == "json":
            handle.write("]}\n")

    try:
        if args.out:
            with atomic_open(args.out) as handle:
                write(handle)
        else:
            write(sys.stdout)
    finally:
        progress.close()

    if args.plot:
        draw_plot(args.plot, brake, axes, args.vary, None if ritz else orders, keep, None if ritz else which,
                  max_evals=args.max_evals)
    return 0


def draw_plot(path, brake, axes, vary, orders, keep, which, max_evals=None) -> None:
    """--plot (also the report's stability map): axes named with units, log axes drawn log
    (``vary``: the --vary texts), the configured brake marked; ``keep``, ``which``: the largest
    σ over the drum ``orders`` per grid point and the index of the order it belongs to.
    A Ritz brake (``orders`` and ``which`` None): the whole system's largest σ below f_max, no
    per-order regions, and a growth curve for friction alone. The paper's mode-coupling diagram
    (friction alone) marks each order's μ_c from its onset scan (budget ``max_evals``; a warning
    when it left intervals unresolved)."""
    import numpy as np

    from brakegen import analysis, plots

    log = [text.strip().endswith(":log") for text in vary]
    labels = [plots.parameter_label(a.key) for a in axes]
    configured = [_configured(brake, a.key) for a in axes]
    ritz = orders is None
    title = (f"largest growth rate below {brake.model.ritz.f_max:g} Hz (Ritz model, all drum orders coupled)"
             if ritz else f"largest growth rate over drum orders {orders}")
    if len(axes) == 2:
        shape = (len(axes[0].values), len(axes[1].values))
        # stability_map wants growth[y, x]: put the first axis on x.
        plots.stability_map(path, axes[0].values, axes[1].values, keep.reshape(shape).T,
                            xlabel=labels[0], ylabel=labels[1], title=title, log_x=log[0], log_y=log[1],
                            regions=None if ritz else ([f"S = {S}" for S in orders], which.reshape(shape).T),
                            marker=None if None in configured else (*configured, "configured brake"))
    elif not ritz and axes[0].key in ("friction", "model.friction"):
        # friction alone: the mode-coupling diagram, every branch of every order against μ
        from brakegen.commands._args import warn_unresolved_orders

        selected = brake.with_value("model.drum_orders", orders)
        scans = analysis.critical_friction(selected, mu_max=max(float(np.max(np.abs(axes[0].values))), 1e-9),
                                           max_evals=max_evals)
        warn_unresolved_orders(scans)
        onsets = {o.S: o.mu_critical for o in scans}
        names = {o.S: analysis.mode_labels(o) for o in analysis.natural_modes(selected)}
        plots.mode_coupling_grid(path, [
            dict(mu=c.mu, frequency_hz=c.frequency_hz, growth_rate=c.growth_rate, drum_order=c.S,
                 mu_critical=onsets.get(c.S), labels=names[c.S])
            for c in analysis.mode_coupling(brake, axes[0].values, orders)
        ], title="Mode coupling: frequency and growth rate against friction", mu_configured=configured[0])
    else:
        marker = None if configured[0] is None else (configured[0], f"configured {axes[0].key} = {configured[0]:.4g}")
        plots.growth_curve(path, axes[0].values, keep, xlabel=labels[0], title=title, log_x=log[0],
                           marker=marker)


def _configured(brake, key: str):
    """The brake's own value of a swept key, or None where it has none (e.g. shoe.E overridden)."""
    from brakegen.errors import InputError

    try:
        return float(brake.value(key))
    except InputError:
        return None
