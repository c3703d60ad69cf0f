"""``modes`` and ``stability`` for a ``basis = "ritz"`` brake (:mod:`brakegen.ritz_analysis`).

--json schemas (Hz, 1/s, signed μ; content: :mod:`brakegen.ritz_analysis`):
  modes:     {"params", "basis": "ritz", "n": int, "f_max": Hz,
              "modes": [{"frequency_hz", "content": {…}}]}
  stability: {"params", "basis": "ritz", "n", "f_max", "friction", "rotation", "mu_max",
              "onsets": [{"mu_c", "frequency_hz", "content", "mechanism", "growth_law"}],
              "scan": {"evaluations", "unresolved", "max_evals"},
              "operating_point": {"mu", "modes": [{"frequency_hz", "growth_rate",
                  "damping_ratio", "effective_damping", "unstable", "content"}],
                  "growing_unlisted": int}}
  ("unstable": growing by the stated band, stability.band — as the onset scan judges it;
   "growth_law": "sqrt" a coalescence, "linear" a damped crossing at sigma = 0, "edge" an onset
   on the band's edge — the text table marks it "*"; "growing_unlisted": modes growing at mu
   beyond what the listed onsets up to |mu| account for — onsets beyond --mu-max, or branches
   that started to grow above f_max and came down into the band — with a note in the text;
   "scan": the onset scan's eigen-solves, the intervals it left unresolved when its budget
   --max-evals ran out — then also a warning line on stderr — and that budget)
"""

from __future__ import annotations

import math

RITZ_HELP = """\
basis = "ritz" ([model] basis, [model.ritz]): the whole-brake Ritz model (all drum orders in one
system, shoe rigid motion, supports, component damping). Listed below model.ritz.f_max only.
"""


def _operating_lines(mu, modes) -> list[str]:
    from brakegen import ritz_analysis as ra
    from brakegen.commands._modetable import CONVENTIONS
    from brakegen.stability.band import floor

    out = [f"Complex modes at mu = {mu:g} (signed, as in the equations of motion)", f"  {CONVENTIONS}"]
    if modes:
        sigma, below = floor(modes[0].spectrum_scale)
        out.append(f"  here |s|max = 2 pi x {modes[0].spectrum_scale / (2 * math.pi):.4g} Hz (the basis's top): "
                   f"below {below:.4g} Hz a mode grows only with sigma > {sigma:.3g} 1/s")
    out.append(f"{'mode':>4} {'f [Hz]':>10} {'sigma [1/s]':>12} {'zeta':>10} {'eff':>10} {'grows':>5}  "
               f"{ra.content_header()}")
    for i, m in enumerate(modes):
        z = f"{m.damping_ratio:+10.2e}" if m.damping_ratio is not None else f"{'—':>10}"
        e = f"{m.effective_damping:+10.2e}" if m.effective_damping is not None else f"{'—':>10}"
        g = "yes" if m.unstable else "—"
        out.append(f"{i + 1:>4} {m.frequency_hz:10.2f} {m.growth_rate:12.4g} {z} {e} {g:>5}  "
                   f"{ra.content_cells(m.content)}")
    return out


def warn_basis(brake, sys) -> None:
    """A :class:`~brakegen.errors.BasisWarning` when the brake's basis does not resolve its band
    (:func:`brakegen.convergence.basis_check`; printed after the command's output)."""
    import warnings

    from brakegen.convergence import basis_check
    from brakegen.errors import BasisWarning

    message = basis_check(brake, sys)
    if message:
        warnings.warn(BasisWarning(message), stacklevel=2)


def run_modes(args, brake) -> int:
    from brakegen import ritz_analysis as ra
    from brakegen.fileio import to_json

    sys = ra.system(brake)
    modes = ra.natural_modes(brake, sys)
    r = brake.model.ritz
    warn_basis(brake, sys)
    if args.json:
        print(to_json({"params": args.params or "reference", "basis": "ritz", "n": sys.n, "f_max": r.f_max,
                       "modes": [ra.mode_json(m, complex_=False) for m in modes]}), end="")
        return 0
    print(f"Natural frequencies at mu = 0 below {r.f_max:g} Hz — {args.params or 'reference brake'}; "
          f"Ritz basis, n = {sys.n} ({r.drum} drum, friction at {r.friction_at})")
    print(f"{'mode':>4} {'f [Hz]':>10}  {ra.content_header()}")
    for i, m in enumerate(modes):
        print(f"{i + 1:>4} {m.frequency_hz:10.2f}  {ra.content_cells(m.content)}")
    return 0


def run_stability(args, brake) -> int:
    from brakegen import ritz_analysis as ra
    from brakegen.fileio import to_json

    from brakegen.commands._args import scan_json, warn_unresolved

    sys = ra.system(brake)
    warn_basis(brake, sys)
    ons = ra.onsets(brake, mu_max=args.mu_max, sys=sys, max_evals=args.max_evals)
    operating = ra.operating_modes(brake, sys)
    m, r = brake.model, brake.model.ritz
    warn_unresolved(ons.unresolved, ons.evaluations, ons.max_evals)
    if args.json:
        print(to_json({
            "params": args.params or "reference", "basis": "ritz", "n": sys.n, "f_max": r.f_max,
            "friction": m.friction, "rotation": m.rotation, "mu_max": args.mu_max,
            "onsets": [{"mu_c": o.mu_c, "frequency_hz": o.frequency_hz, "content": o.content,
                        "mechanism": o.mechanism, "growth_law": o.growth_law} for o in ons],
            "scan": scan_json(ons),
            "operating_point": {"mu": m.signed_friction,
                                "modes": [ra.mode_json(md, complex_=True) for md in operating],
                                "growing_unlisted": ra.unlisted_growing(ons, operating, m.signed_friction)},
        }), end="")
        return 0
    print(f"Stability — {args.params or 'reference brake'}; mu = {m.friction} ({m.rotation} rotation); "
          f"Ritz basis, n = {sys.n}; onsets for |mu| <= {args.mu_max:g} below {r.f_max:g} Hz")
    print(f"{'mu_c':>8} {'onset Hz':>10} {'mechanism':>10}  {ra.content_header()}")
    for o in ons:
        mark = "*" if o.growth_law == "edge" else " "
        print(f"{o.mu_c:8.4f} {o.frequency_hz:10.1f} {o.mechanism:>10}{mark} {ra.content_cells(o.content)}")
    if not ons:
        print("  (none)")
    if any(o.growth_law == "edge" for o in ons):
        print("  * on the band's edge: the branch's sigma may turn positive at a lower |mu|, but stays below "
              "the floor stated under the mode table until mu_c")
    print()
    print("\n".join(_operating_lines(m.signed_friction, operating)))
    note = unlisted_note(ons, operating, m.signed_friction, args.mu_max, r.f_max)
    if note:
        print(f"  note: {note}")
    return 0


def unlisted_note(ons, operating, mu: float, mu_max: float, f_max: float) -> str:
    """The sentence for modes growing at ``mu`` without a listed onset (:func:`brakegen.ritz_analysis.unlisted_growing`), or ""."""
    from brakegen import ritz_analysis as ra

    k = ra.unlisted_growing(ons, operating, mu)
    if not k:
        return ""
    head = f"{k} mode(s) grow at mu = {mu:g} beyond what the onsets listed up to |mu| account for: "
    if abs(mu) > mu_max:
        return head + f"onsets were searched only for |mu| <= {mu_max:g} (raise --mu-max)"
    return head + (f"they started to grow above f_max = {f_max:g} Hz and came down into the band (the list holds "
                   "branches that start to grow below f_max; raise model.ritz.f_max to list their onsets)")

