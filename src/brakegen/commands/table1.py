"""``brakegen table1``: the paper's Table 1 recomputed beside the printed numbers.

The computations are plain functions returning JSON-ready dicts (:func:`compare`,
:func:`fit_arc`) so that other commands (the report) can reuse them.
"""

from __future__ import annotations

import math

from brakegen.commands._args import add_json_flag, arc_degrees

HELP = "reproduce the paper's Table 1 (exact, improved, Okamura characteristic values vs printed)"

DESCRIPTION = """\
Table 1 of the paper: characteristic values λ1 / λ3 of the shoe (a free-free curved beam,
symmetric family, orders 1-5) by three methods, each beside the printed number.

  exact     roots of eq. 15, (λ1h)·tan(λ1h) = −(λ3h)·tanh(λ3h), λ1² − λ3² = 2, h = arc/2
  improved  the paper's closed form (SPEC.md §2)
  okamura   the comparison column, reconstructed from the printed numbers (SPEC.md §2)

For every entry: the computed value, the printed one, the difference (computed − printed) and
whether it reproduces the printed digits (rounded to 2 decimals, as printed). Below the table:
how many of the 10 entries each method reproduces, and the approximate methods' own errors
against the exact roots (relative, in %, for λ1, λ3 and the frequency parameter Ω = α²,
α² = (λ1² + λ3²)/2; ω = K·Ω, so the error in Ω is the error in the shoe's own frequency).

The paper does not state the shoe arc; 132° (the default) reproduces every printed exact
entry. --fit-arc infers the arc from the printed exact column: each printed entry p allows the
arcs where the computed value lies in [p − 0.005, p + 0.005]; the interval reproducing all ten
is the intersection, its edges found by bisection (printed to 0.001°), with the entries that
set them and the least-squares arc.

Units: --arc in degrees (0 < arc < 360); λ's are dimensionless (per radian of the shoe angle).

--json schema (one object):
  {"arc_deg": float, "family": "symmetric", "decimals": 2, "source": str,
   "rows": [{"order": int,
             "<method>": {"lam1": ENTRY, "lam3": ENTRY}} ...],   method: exact|improved|okamura
       ENTRY = {"computed": float, "printed": float, "difference": float, "reproduced": bool}
   "summary": {"<method>": {"reproduced": int, "entries": 10}},
   "approximation_error": [{"order": int,
             "<improved|okamura>": {"lam1_pct": float, "lam3_pct": float, "omega_pct": float}}],
   "notes": [str],
   "fit_arc": null | {"lower_deg": float, "upper_deg": float, "midpoint_deg": float,
             "least_squares_deg": float,
             "lower_set_by": {"order": int, "value": "lam1"|"lam3", "printed": float},
             "upper_set_by": {...same...}}}
  (fit_arc is null unless --fit-arc is given.)

Examples:
  brakegen table1
  brakegen table1 --fit-arc
  brakegen table1 --arc 130 --json
"""

METHOD_ORDER = ("exact", "improved", "okamura")
HALF_UNIT = 0.005  # half a unit of the printed last digit (2 decimals)


def add_arguments(parser) -> None:
    parser.add_argument(
        "--arc",
        type=arc_degrees,
        default=None,
        metavar="DEG",
        help="shoe opening angle in degrees, 0 < DEG < 360 (default: 132, the arc that "
        "reproduces the printed exact column)",
    )
    parser.add_argument(
        "--fit-arc",
        action="store_true",
        help="infer the arc from the printed exact column and report the interval of arcs "
        "that reproduces all ten entries",
    )
    add_json_flag(parser)


def _reproduces(value: float, printed: float) -> bool:
    return abs(round(value, 2) - printed) < 1e-9


def compare(arc_deg: float) -> dict:
    """Table 1 recomputed at ``arc_deg`` (degrees) beside the printed numbers (JSON-ready)."""
    from brakegen import paper, shoe

    arc = math.radians(arc_deg)
    rows, errors = [], []
    summary = {m: {"reproduced": 0, "entries": 0} for m in METHOD_ORDER}
    for printed_row in paper.TABLE1:
        n = printed_row.order
        row = {"order": n}
        lam = {}
        for method in METHOD_ORDER:
            lam[method] = shoe.characteristic_values(arc, n, paper.TABLE1_FAMILY, method)
            entry = {}
            for name, value, printed in zip(("lam1", "lam3"), lam[method], getattr(printed_row, method)):
                ok = _reproduces(value, printed)
                entry[name] = {
                    "computed": value,
                    "printed": printed,
                    "difference": value - printed,
                    "reproduced": ok,
                }
                summary[method]["reproduced"] += ok
                summary[method]["entries"] += 1
            row[method] = entry
        rows.append(row)
        exact_omega = shoe.frequency_parameter(*lam["exact"])
        err = {"order": n}
        for method in ("improved", "okamura"):
            l1, l3 = lam[method]
            err[method] = {
                "lam1_pct": 100.0 * (l1 / lam["exact"][0] - 1.0),
                "lam3_pct": 100.0 * (l3 / lam["exact"][1] - 1.0),
                "omega_pct": 100.0 * (float(shoe.frequency_parameter(l1, l3)) / float(exact_omega) - 1.0),
            }
        errors.append(err)
    notes = [f"{m} λ{v[-1]}({n}): {text}" for (m, n, v), text in paper.TABLE1_SUSPECT.items()]
    notes.append(
        "the arc is not printed in the paper; 132° reproduces the exact column (SPEC.md §2)"
    )
    return {
        "arc_deg": float(arc_deg),
        "family": paper.TABLE1_FAMILY,
        "decimals": paper.TABLE1_DECIMALS,
        "source": paper.SOURCE,
        "rows": rows,
        "summary": summary,
        "approximation_error": errors,
        "notes": notes,
        "fit_arc": None,
    }


def fit_arc(lo_deg: float = 60.0, hi_deg: float = 250.0, xtol_deg: float = 1e-7) -> dict:
    """The interval of arcs (degrees) at which eq. 15 reproduces all ten printed exact entries.

    Each exact λ decreases monotonically with the arc, so each printed entry p allows one
    interval of arcs, [arc(λ = p + 0.005), arc(λ = p − 0.005)]; the edges are found by bisection
    on [lo_deg, hi_deg] and the result is the intersection. Raises InputError if it is empty.
    """
    from scipy.optimize import bisect, minimize_scalar

    from brakegen import paper, shoe
    from brakegen.errors import InputError

    def lam(arc_deg, n, idx):
        return shoe.characteristic_values(math.radians(arc_deg), n, paper.TABLE1_FAMILY)[idx]

    lower = (-math.inf, None)
    upper = (math.inf, None)
    entries = []
    for row in paper.TABLE1:
        for idx, name in enumerate(("lam1", "lam3")):
            p = row.exact[idx]
            entries.append((row.order, idx, p))
            edges = []
            for target in (p + HALF_UNIT, p - HALF_UNIT):  # larger λ ↔ smaller arc
                f = lambda a, n=row.order, i=idx, t=target: lam(a, n, i) - t  # noqa: E731
                if f(lo_deg) * f(hi_deg) > 0:
                    raise InputError(
                        f"printed exact {name}({row.order}) = {p} is not reached by eq. 15 "
                        f"for arcs {lo_deg}°–{hi_deg}°"
                    )
                edges.append(bisect(f, lo_deg, hi_deg, xtol=xtol_deg))
            who = {"order": row.order, "value": name, "printed": p}
            if edges[0] > lower[0]:
                lower = (edges[0], who)
            if edges[1] < upper[0]:
                upper = (edges[1], who)
    if not lower[0] < upper[0]:
        raise InputError("no arc reproduces all ten printed exact entries of Table 1")

    def sq(a):
        return sum((lam(a, n, i) - p) ** 2 for n, i, p in entries)

    best = minimize_scalar(sq, bounds=(lower[0], upper[0]), method="bounded",
                           options={"xatol": 1e-6}).x
    return {
        "lower_deg": lower[0],
        "upper_deg": upper[0],
        "midpoint_deg": 0.5 * (lower[0] + upper[0]),
        "least_squares_deg": float(best),
        "lower_set_by": lower[1],
        "upper_set_by": upper[1],
    }


def _format(result: dict) -> str:
    lines = [
        f"Table 1 — characteristic values λ1 / λ3, {result['family']} family, "
        f"arc {result['arc_deg']:g}° (printed to {result['decimals']} decimals)",
        f"source: {result['source']}",
        "",
        f"{'order':>5}  {'method':<9} {'λ1':>9} {'printed':>8} {'diff':>9} {'ok':>3}"
        f"   {'λ3':>9} {'printed':>8} {'diff':>9} {'ok':>3}",
    ]
    for row in result["rows"]:
        for k, method in enumerate(METHOD_ORDER):
            cells = []
            for name in ("lam1", "lam3"):
                e = row[method][name]
                mark = "yes" if e["reproduced"] else "NO"
                cells.append(f"{e['computed']:9.5f} {e['printed']:8.2f} {e['difference']:+9.5f} {mark:>3}")
            order = str(row["order"]) if k == 0 else ""
            lines.append(f"{order:>5}  {method:<9} " + "   ".join(cells))
    s = result["summary"]
    lines += [
        "",
        "reproduced to the printed digits: "
        + ", ".join(f"{m} {s[m]['reproduced']}/{s[m]['entries']}" for m in METHOD_ORDER),
        "",
        "approximate methods against the exact roots (relative error, %; Ω = α² ∝ frequency):",
        f"{'order':>5}  {'improved λ1':>11} {'λ3':>8} {'Ω':>8}   {'okamura λ1':>11} {'λ3':>8} {'Ω':>8}",
    ]
    for e in result["approximation_error"]:
        cells = [
            f"{e[m]['lam1_pct']:+11.3f} {e[m]['lam3_pct']:+8.3f} {e[m]['omega_pct']:+8.3f}"
            for m in ("improved", "okamura")
        ]
        lines.append(f"{e['order']:>5}  " + "   ".join(cells))
    worst = max(result["approximation_error"], key=lambda e: abs(e["improved"]["lam1_pct"]))
    lines.append(
        f"largest improved-method error: order {worst['order']}, "
        f"λ1 {worst['improved']['lam1_pct']:+.3f} %, Ω {worst['improved']['omega_pct']:+.3f} %"
    )
    lines += ["", "notes:"] + [f"  - {n}" for n in result["notes"]]
    fit = result["fit_arc"]
    if fit is not None:
        def who(w):
            return f"{w['value'].replace('lam', 'λ')}({w['order']}) = {w['printed']:.2f}"

        lines += [
            "",
            "arc inferred from the printed exact column (all ten entries reproduced):",
            f"  {fit['lower_deg']:.3f}° … {fit['upper_deg']:.3f}°  "
            f"(lower edge set by {who(fit['lower_set_by'])}, upper by {who(fit['upper_set_by'])})",
            f"  midpoint {fit['midpoint_deg']:.3f}°, least-squares fit {fit['least_squares_deg']:.3f}°",
        ]
    return "\n".join(lines) + "\n"


def run(args) -> int:
    from brakegen import paper
    from brakegen.fileio import to_json

    arc = paper.TABLE1_ARC_DEG if args.arc is None else args.arc
    result = compare(arc)
    if args.fit_arc:
        result["fit_arc"] = fit_arc()
    print(to_json(result) if args.json else _format(result), end="")
    return 0
