"""``brakegen stability`` — critical friction, onset frequency and growth rate per drum order."""

from __future__ import annotations

from brakegen.commands._args import add_json_flag, add_max_evals_flag, add_params_flag, mu_max

HELP = "critical friction coefficient per drum order, onset frequency, growth rates"
DESCRIPTION = """\
Binary-flutter stability per drum order S: the critical friction coefficient mu_c (the first
|mu| >= 0, in the configured drum rotation, at which an eigenvalue s = sigma + i*omega gets
sigma > 0), the onset frequency (Hz), which two mu = 0 modes merge, and the largest growth rate
sigma (1/s) at the configured friction model.friction, then the complex-mode table at that
friction (every mode's frequency, sigma, zeta = -sigma/|s|, the CEA effective damping
-2 sigma/omega, content). Reversing the drum rotation (model.rotation = "reverse") is
mu -> -mu; the onset is searched in the direction of the signed friction, so friction = -0.4
forward and friction = 0.4 reverse are the same brake. Damping: model.damping (modal ratios).
"Unstable" means sigma > 5e-8 max(|s|, 0.01 |s|max) (a stated band above round-off; |s|max the
largest |s| of the model, so that near-rigid modes are not judged by their own noise), not
sigma > 0.

--json schema:
  {"params": FILE|"reference", "friction": mu, "rotation": "forward"|"reverse", "mu_max": float,
   "drum_orders": [{"S": int, "mu_critical": float|null, "onset_frequency_hz": Hz|null,
                    "merging": [str, str]|null, "growth_rate": 1/s, "growth_frequency_hz": Hz|null,
                    "unstable": bool, "scan": {"evaluations", "unresolved", "max_evals"}}],
   "operating_point": {"mu": signed mu, "drum_orders": [{"S": int, "modes": [{"frequency_hz",
       "growth_rate", "damping_ratio", "effective_damping", "unstable",
       "content": {"drum", "leading", "trailing"}}]}]}}
mu_critical is null when the order is stable for |mu| <= mu_max. "scan": the order's onset scan —
eigen-solves, intervals left unresolved because its budget (--max-evals; 4000 per order here,
the scan stops at the first onset) ran out, and that budget. unresolved > 0 also prints a
warning line on stderr: an onset in those intervals may be missing or misplaced (raise
--max-evals).

basis = "ritz" (the whole-brake Ritz model; model.damping damps each component in its own
modes): every onset for 0 <= |mu| <= mu_max in the direction of the signed friction with
frequency below model.ritz.f_max, sorted by mu_c (|mu| at the onset), and the complex modes at
the signed friction below f_max. --json:
  {"params", "basis": "ritz", "n", "f_max", "friction", "rotation", "mu_max",
   "onsets": [{"mu_c", "frequency_hz", "content", "mechanism", "growth_law"}],
   "scan": {"evaluations", "unresolved", "max_evals"},
   "operating_point": {"mu", "modes": [{"frequency_hz", "growth_rate", "damping_ratio",
       "effective_damping", "unstable", "content"}], "growing_unlisted": int}}
   (scan: as above, one scan for every onset, budget 8000 by default)
   (content as in `brakegen modes --help`; growing_unlisted: modes growing at mu that no listed
   onset up to |mu| accounts for — a branch that started to grow above f_max and came down into
   the band, or an onset beyond --mu-max; the text prints a note)
The text table marks each growing mode ("grows") and states the band's floor for this basis:
|s|max is the basis's top (far above f_max, not converged), so below 0.01 |s|max / 2 pi Hz a
mode grows only with sigma > 5e-10 |s|max — a slower growth there is no onset. growth_law:
"sqrt" (a coalescence), "linear" (a damped crossing, placed where sigma = 0) or "edge" (placed
where sigma clears the band; it may be positive below: marked "*" in the text table).
"""


def add_arguments(parser):
    add_params_flag(parser)
    parser.add_argument("--mu-max", type=mu_max, default=2.0, metavar="MU",
                        help="search the onset in 0 <= |mu| <= MU (default 2)")
    add_max_evals_flag(parser)
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import analysis, params
    from brakegen.commands import _modetable
    from brakegen.commands._args import scan_json, warn_unresolved_orders
    from brakegen.fileio import to_json

    brake = params.load(args.params)
    if brake.model.basis == "ritz":
        from brakegen.commands._ritz import run_stability

        return run_stability(args, brake)
    onsets = analysis.critical_friction(brake, mu_max=args.mu_max, max_evals=args.max_evals)
    operating = analysis.operating_modes(brake)
    m = brake.model
    warn_unresolved_orders(onsets)
    if args.json:
        print(to_json({
            "params": args.params or "reference", "friction": m.friction, "rotation": m.rotation,
            "mu_max": args.mu_max,
            "drum_orders": [{
                "S": o.S, "mu_critical": o.mu_critical, "onset_frequency_hz": o.frequency_hz,
                "merging": list(o.merging) if o.merging else None,
                "growth_rate": o.growth_rate, "growth_frequency_hz": o.growth_frequency_hz,
                "unstable": o.unstable, "scan": scan_json(o),
            } for o in onsets],
            "operating_point": _modetable.to_json(m.signed_friction, operating),
        }), end="")
        return 0
    print(f"Stability — {args.params or 'reference brake'}; mu = {m.friction} ({m.rotation} rotation)")
    print(f"{'S':>3} {'mu_c':>8} {'onset Hz':>10} {'sigma [1/s]':>12} {'at Hz':>9}  merging modes")
    for o in onsets:
        mu_c = f"{o.mu_critical:8.4f}" if o.mu_critical is not None else f"{'> ' + str(o.mu_max):>8}"
        f = f"{o.frequency_hz:10.1f}" if o.frequency_hz is not None else " " * 10
        merging = " + ".join(o.merging) if o.merging else "—"
        # the frequency of the fastest mode only where it grows (beyond the band): a decaying
        # brake has no squeal frequency to name
        fg = f"{o.growth_frequency_hz:9.1f}" if o.unstable else f"{'—':>9}"
        print(f"{o.S:>3} {mu_c} {f} {o.growth_rate + 0.0:12.3f} {fg}  {merging}")
    print()
    print("\n".join(_modetable.lines(m.signed_friction, operating)))
    return 0
