"""``brakegen convergence`` — the Ritz model's convergence against basis size, and the paper's
basis against the converged Ritz model (:mod:`brakegen.convergence`)."""

from __future__ import annotations

import argparse

from brakegen.commands._args import add_json_flag, add_params_flag, mu_max

HELP = "Ritz model convergence against basis size, and paper model vs Ritz model"
DESCRIPTION = """\
Solves the brake on a ladder of Ritz bases — rung k: drum orders 0 ... N_k, n_k flexural modes
per shoe family — and prints, per rung, the
mu = 0 natural frequencies (Hz) below f_max and every onset (mu_c, frequency, content) for
0 <= |mu| <= --mu-max below f_max, each with its relative change to the previous rung. Modes
and onsets are matched between rungs by frequency and content (energy shares of drum orders,
shoe rigid and flexural parts), not by index. Verdict per quantity: "converged" when its last
change is below 0.1 %. The free shoes' rigid rotations (0 Hz) are not judged.

Default ladder: for a basis = "ritz" brake with drum orders 0 ... N0 and n0 modes per family
(the reference brake: 12/14), the rungs (N0 + 3k, n0 + 2k), k = -2, -1, 0, 1 (N >= 2, n >= 1):
two smaller bases, the brake's own and one larger, so the verdict is the change of the
brake's own answers to a larger basis. For any other brake: N = 6, 9, 12, 15 with
n = 2, 4, 6, 8. Giving only one of --drum-orders / --shoe-modes takes the other list from the
default ladder (one value: held fixed).

Then "Paper model vs Ritz model": the onsets of the paper's basis (one drum order at a time,
one flexural mode per shoe from [model] family/order/field/method/drum_orders, no shoe
rigid-body motion, inextensible drum, friction at the neutral axes; undamped) against the last
rung's: matched (same kind — drum-, shoe-rigid- or shoe-flexural-dominated — and drum order,
frequencies within a factor 2), missed by the paper, invented by the paper.

The brake: a basis = "ritz" file keeps its [model.ritz] choices (drum, rigid, friction_at,
f_max) and supports, the ladder sets drum orders and shoe modes; any other brake (a paper
file) is run as a Ritz brake with the defaults of [model.ritz]: extensible drum, shoe
rigid-body motion, friction at the contact surface, f_max = 10 kHz, free shoes, undamped.
Cost: one system per rung; the reference brake's default ladder takes ~15 s on one core.

--json schema (Hz, |mu|; a change is |x_k/x_{k-1} - 1|, null at the first rung, where
unmatched, or for a 0 Hz value; lists are per rung, null where the mode is not matched):
  {"params": FILE|"reference", "assumption": str, "f_max": Hz, "mu_max": float,
   "tolerance": 0.001, "converged": bool, "seconds": float,
   "rungs": [{"drum_max_order": int, "shoe_modes": int, "n": int, "seconds": float}],
   "own_rung": int|null (index in rungs of the brake's own basis; null: it is not a rung),
   "modes": [{"label": str, "converged": bool|null, "content": {...},
              "frequency_hz": [Hz|null], "change": [float|null]}],
   "onsets": [{"label", "converged", "content", "mechanism": "flutter"|"divergence",
               "mu_c": [float|null], "frequency_hz": [Hz|null],
               "change_mu_c": [float|null], "change_frequency": [float|null]}],
   "paper_vs_ritz": {"paper_basis": str,
       "matched": [{"paper": PAPER, "ritz": RITZ}], "missed_by_paper": [RITZ],
       "invented_by_paper": [PAPER]}}
  PAPER = {"S", "mu_c", "frequency_hz", "mechanism", "label", "kind", "shares": {"drum",
           "leading", "trailing"}}
  RITZ  = {"mu_c", "frequency_hz", "mechanism", "label", "kind", "order", "content"}
  (content as in `brakegen modes --help`; kind "drum" | "shoe rigid" | "shoe flexural")
"""


def int_list(text: str) -> list[int]:
    """A comma list of integers ("6,9,12,15"); ranges are checked by the ladder."""
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(not p for p in parts):
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma list of integers (e.g. 6,9,12,15)")
    try:
        return [int(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma list of integers (e.g. 6,9,12,15)") from None


def add_arguments(parser):
    from brakegen.convergence import DEFAULT_DRUM_ORDERS, DEFAULT_SHOE_MODES

    add_params_flag(parser)
    parser.add_argument("--drum-orders", type=int_list, default=None, metavar="N,N,…",
                        help="largest drum order of each rung, orders 0…N (default: around a Ritz brake's own "
                             "basis, N0-6, N0-3, N0, N0+3; else " + ",".join(map(str, DEFAULT_DRUM_ORDERS)) + ")")
    parser.add_argument("--shoe-modes", type=int_list, default=None, metavar="n,n,…",
                        help="flexural modes per shoe family of each rung (default: n0-4, n0-2, n0, n0+2 "
                             "around a Ritz brake's own basis; else " + ",".join(map(str, DEFAULT_SHOE_MODES))
                             + "); one value: held fixed")
    parser.add_argument("--mu-max", type=mu_max, default=2.0, metavar="MU",
                        help="search the onsets in 0 <= |mu| <= MU (default 2)")
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import convergence as cv
    from brakegen import params
    from brakegen.cli import release_warnings
    from brakegen.fileio import to_json

    if args.drum_orders is not None or args.shoe_modes is not None:  # refused before the brake is read
        cv.check_ladder(args.drum_orders or list(cv.DEFAULT_DRUM_ORDERS), args.shoe_modes or list(cv.DEFAULT_SHOE_MODES))
    brake = params.load(args.params)
    release_warnings()
    s = cv.study(brake, args.drum_orders, args.shoe_modes, mu_max=args.mu_max)
    c = cv.paper_vs_ritz(brake, s.rungs[-1].onsets, s.mu_max, s.f_max)
    if args.json:
        print(to_json({"params": args.params or "reference", **cv.to_json(s, c)}), end="")
        return 0
    print("\n".join(cv.table_lines(s, c, args.params or "reference brake")))
    return 0
