"""The report's Monte-Carlo section: a default small study of the report's brake.

The scatter is stated relative to the brake's own values (an example of production scatter,
not measured data): lining modulus ±10 % (normal), the shoes' modulus ±2 % where both shoes
share it, each shoe's arc ±0.5° (normal, SD), and the operating friction ±10 % (normal) around
the configured μ (uniform 0 … 0.1 if μ = 0). :data:`SAMPLES` random designs of the brake's
basis, seed 0, synchronous scheduler: 1000 of the paper model in a few seconds; 32 of a Ritz
brake, whose every design is a whole-brake onset scan (≈ 0.5–1 s at n = 109, so ≈ 30 s), 8 of
a damped one (≈ 8 s each): a small study, its interval wide — the section says how to run a
larger one. A key the brake cannot take (e.g. arcs whose spread would make the shoes overlap)
is left out and said so.
"""

from __future__ import annotations

import math
import shlex

from brakegen.errors import InputError

#: Designs of the report's study per basis (``brake.model.basis``; "ritz damped": a Ritz brake
#: with any damping ratio, whose onset scan costs ≈ 8 s per design at n = 109 against ≈ 1 s).
SAMPLES = {"paper": 1000, "ritz": 32, "ritz damped": 8}
SEED = 0


def _damped_ritz(brake) -> bool:
    d = brake.model.damping
    return brake.model.basis == "ritz" and any((d.drum, d.leading, d.trailing))


def samples(brake) -> int:
    """The number of designs of ``brake``'s report study (:data:`SAMPLES`)."""
    return SAMPLES["ritz damped" if _damped_ritz(brake) else brake.model.basis]


def default_scatter(brake) -> list[str]:
    m = brake.model
    out = [f"lining.E=normal:{brake.lining.E!r}:10%"]
    try:
        out.append(f"shoe.E=normal:{float(brake.value('shoe.E'))!r}:2%")
    except InputError:
        pass
    out += [f"leading.arc=normal:{brake.leading.arc!r}:0.5", f"trailing.arc=normal:{brake.trailing.arc!r}:0.5"]
    out.append(f"friction=normal:{m.friction!r}:10%" if m.friction != 0 else "friction=uniform:0:0.1")
    return out


def section(brake, out_dir, params_args: list[str], mu_max: float, number: int = 9) -> tuple[list[str], list]:
    """(markdown lines, figures written) of the section, numbered ``number``."""
    from brakegen.studies import montecarlo, summary
    from brakegen.studies.figures import study_figure

    scatter, dropped = default_scatter(brake), []
    n = samples(brake)
    while True:
        try:
            study = montecarlo.prepare(brake, scatter, n, SEED, mu_max=mu_max)
            break
        except InputError as exc:
            geo = [s for s in scatter if s.startswith(("leading.arc", "trailing.arc"))]
            if not geo:
                return [f"## {number}. Squeal propensity under scatter (Monte-Carlo)", "",
                        f"Not run for this brake: {exc}", ""], []
            dropped += [s.partition("=")[0] for s in geo]
            scatter = [s for s in scatter if s not in geo]
    res = montecarlo.run(study, "synchronous")
    s = summary.summarise(study, res)
    path = out_dir / "montecarlo.png"
    study_figure(path, s, title="Squeal propensity under scatter")
    lo, hi = s["ci95"]
    command = ["brakegen", "montecarlo", *params_args]
    for text in scatter:
        command += ["--scatter", text]
    command += ["--samples", str(n), "--seed", str(SEED), "--mu-max", repr(float(mu_max)), "--plot", "montecarlo.png"]
    md = [f"## {number}. Squeal propensity under scatter (Monte-Carlo)", "",
          f"An example of production scatter (not measured data): {', '.join(f'`{t}`' for t in scatter)} "
          f"(normal SDs as stated; % of the brake's own value)"
          + (f"; {', '.join(dropped)} left out (their spread is not a valid brake)" if dropped else "")
          + f". {s['samples']} random designs (seed {SEED}), each analysed as `brakegen stability` "
          f"analyses its parameter file, with onsets searched up to μ = {mu_max:g}.", "",
          f"**Squeal propensity {100 * s['propensity']:.1f} %** ({s['unstable']} of {s['samples']} designs "
          f"unstable at their own friction), 95 % interval [{100 * lo:.1f}, {100 * hi:.1f}] % (Clopper–Pearson)."
          + (f" A small study: each design of the Ritz model is a whole-brake onset scan"
             + (", damped here (≈ 8 s per design at n = 109)" if _damped_ritz(brake) else "")
             + f", so the report runs {n}; for a narrower interval run the command below with more "
             f"`--samples` (the designs are evaluated in parallel by default, one process per core)."
             if brake.model.basis == "ritz" else ""), "",
          "| 1/3-octave band (Hz) | squealing designs | 95 % interval |", "|---|---|---|"]
    for b in s["bands"]:
        md.append(f"| {b['center_hz']:.0f} | {100 * b['propensity']:.1f} % | "
                  f"[{100 * b['ci95'][0]:.1f}, {100 * b['ci95'][1]:.1f}] % |")
    md += ["", "μ_c of every onset below μ = " f"{s['mu_max']:g} by its content (a design may have two onsets "
           "of one content: both count, in the quantiles too; a content is not one branch — a wide "
           "range of onset frequencies is several):", "",
           "| onset family | onsets | designs with one | μ_c 5 % | median | 95 % | onset f [Hz] median (min … max) |",
           "|---|---|---|---|---|---|---|"]
    for f in s["families"]:
        q, h = f["mu_c"], f["frequency_hz"]
        md.append(f"| {f['family']} | {f['onsets']} | {f['designs']} | {q['p05']:.4f} | {q['p50']:.4f} | "
                  f"{q['p95']:.4f} | {h['p50']:.0f} ({h['min']:.0f} … {h['max']:.0f}) |")
    chance = 1.96 / math.sqrt(max(s["samples"] - 1, 1))
    md += ["", f"Spearman's ρ of each key with the verdict and with the smallest μ_c (— where undefined: a "
           f"constant verdict); with {s['samples']} designs, |ρ| below ≈ {chance:.2f} is within chance of "
           "zero (95 %, 1.96/√(N − 1)).", "",
           "| key | Spearman ρ with squeal | Spearman ρ with μ_c |", "|---|---|---|"]
    for r in s["importance"]:
        rho = "—" if r["rank_correlation"] is None else f"{r['rank_correlation']:+.3f}"
        rho_mu = "—" if r["rank_correlation_mu_c"] is None else f"{r['rank_correlation_mu_c']:+.3f}"
        md.append(f"| `{r['key']}` | {rho} | {rho_mu} |")
    md += ["", f"![squeal propensity]({path.name})", "",
           f"Reproduce: `{' '.join(shlex.quote(c) for c in command)}`.", ""]
    return md, [path]
