"""``brakegen modes`` — natural frequencies at μ = 0 per drum order, with mode content."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_params_flag

HELP = "natural frequencies at mu = 0 per drum order, with each mode's energy content"
DESCRIPTION = """\
Coupled natural frequencies (Hz) of drum and shoes at mu = 0, per drum order S, each with its
content: the share of kinetic energy in the drum, the leading and the trailing shoe. Beside each
drum order: the bare (uncoupled) ring's frequency of that order, and the free shoes' own
frequencies. Per-S decoupling is the paper's approximation (SPEC §5). Then the complex-mode
table at the configured friction model.friction (what complex eigenvalue analysis prints):
frequency, growth rate sigma, zeta = -sigma/|s|, the CEA effective damping -2 sigma/omega, and
content of every mode.

--json schema:
  {"params": FILE|"reference", "field", "family", "order", "method",
   "shoe_hz": {"leading": Hz, "trailing": Hz},
   "drum_orders": [{"S": int, "bare_ring_hz": Hz,
                    "modes": [{"frequency_hz": Hz, "growth_rate": 1/s,
                               "energy": {"drum": 0..1, "leading": 0..1, "trailing": 0..1}}]}],
   "operating_point": {"mu": signed mu, "drum_orders": [{"S": int, "modes": [{"frequency_hz",
       "growth_rate", "damping_ratio", "effective_damping", "unstable",
       "content": {"drum", "leading", "trailing"}}]}]}}

basis = "ritz" (the whole-brake Ritz model; no per-order table): the mu = 0 modes below
model.ritz.f_max, each with its kinetic-energy content (drum, each shoe and its rigid/flexural
parts, drum orders). --json: {"params", "basis": "ritz", "n", "f_max",
  "modes": [{"frequency_hz", "content": {"drum", "leading", "trailing", "leading_rigid",
  "leading_flexural", "trailing_rigid", "trailing_flexural", "drum_orders": {"S": share}}}]}
"""


def add_arguments(parser):
    add_params_flag(parser)
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import analysis, params
    from brakegen.commands import _modetable
    from brakegen.fileio import to_json

    brake = params.load(args.params)
    if brake.model.basis == "ritz":
        from brakegen.commands._ritz import run_modes

        return run_modes(args, brake)
    orders = analysis.natural_modes(brake)
    shoes = analysis.shoe_frequencies(brake)
    operating = analysis.operating_modes(brake)
    m = brake.model
    if args.json:
        print(to_json({
            "params": args.params or "reference",
            "field": m.field, "family": m.family, "order": m.order, "method": m.method,
            "shoe_hz": shoes,
            "drum_orders": [{
                "S": o.S, "bare_ring_hz": o.bare_ring_hz,
                "modes": [{"frequency_hz": md.frequency_hz, "growth_rate": md.growth_rate,
                           "energy": {k: md.shares[k] for k in ("drum", "leading", "trailing")}}
                          for md in o.modes],
            } for o in orders],
            "operating_point": _modetable.to_json(m.signed_friction, operating),
        }), end="")
        return 0
    print(f"Natural frequencies at mu = 0 — {args.params or 'reference brake'}; "
          f"{m.field} field, {m.family} shoe mode {m.order} ({m.method})")
    print(f"free shoes: leading {shoes['leading']:.1f} Hz, trailing {shoes['trailing']:.1f} Hz")
    print(f"{'S':>3} {'ring Hz':>9}  {'mode':>4} {'f [Hz]':>10}   {'drum':>5} {'leading':>7} {'trailing':>8}")
    for o in orders:
        for i, md in enumerate(o.modes):
            ring = f"{o.bare_ring_hz:9.1f}" if i == 0 else " " * 9
            S = f"{o.S:>3}" if i == 0 else "   "
            print(f"{S} {ring}  {i + 1:>4} {md.frequency_hz:10.2f}   {md.shares['drum']:5.3f} "
                  f"{md.shares['leading']:7.3f} {md.shares['trailing']:8.3f}")
    print()
    print("\n".join(_modetable.lines(m.signed_friction, operating)))
    return 0
