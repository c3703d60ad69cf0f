"""The main job: a Markdown report with its figures for one brake (default: the reference).

Sections: the parameters; Table 1 reproduced (three methods against the printed values); the
coupled natural frequencies beside the paper's Table 2, with what can honestly be compared;
the bare-ring ratios; the critical friction per drum order; the mode-coupling diagram; a
stability map over friction and lining modulus; the coupled mode shapes (the paper's
Figs. 2–5); damping; the model's known accuracy limits; the Ritz model's convergence against
basis size and the paper's basis against it (:mod:`brakegen.convergence`); a Monte-Carlo study;
what raises μ_c (:mod:`brakegen.sensitivity.report_section`).

Every sentence is computed from, or true of, the brake it is about: the reference brake's
"assumptions" statement appears only for the reference brake, a user's file is named; every
comparison with the paper prints its difference and says "agree" only within :data:`AGREE_TOL`;
the ranges of the diagrams follow the brake's onsets and lining modulus; the "Reproduce" lines
repeat the ``--params``, ``--mu-max`` and ``--out`` used.

The folder is written as a whole (:func:`publish`): everything is built in a hidden sibling
folder, which then takes the target's place, so ``report.md`` and its figures always come from
one run — an interrupted run (Ctrl-C) leaves the old folder as it was, and of two concurrent runs
into one folder the last to finish wins whole. Because the swap replaces the whole folder, an
existing target is replaced only when it is empty or looks like a brakegen report (see
:func:`check_out_dir`); anything else is refused, so no file of the user's is ever deleted.
``report.md`` ends with a manifest (SHA-256 of each figure) that ties the figures to it.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakegen import analysis, paper
from brakegen.assembly import assemble
from brakegen.errors import InputError, OutputError
from brakegen.fileio import make_folder
from brakegen.params import Brake

#: The first line of every report.md (how :func:`check_out_dir` recognises a report folder).
REPORT_HEADING = "# brakegen report"

#: Names a report folder holds: report.md and its figures. A folder with anything else in it
#: is not replaced (its other files would be lost).
_REPORT_NAMES = re.compile(r"report\.md|mode_coupling\.png|stability_map\.png|mode_shapes_S\d+\.png|onset_mode_\d+\.png|convergence\.png|montecarlo\.png|sensitivity_tornado\.png")


@dataclass(frozen=True)
class Summary:
    """What ``brakegen report`` prints when it is done."""

    path: Path
    figures: list[Path]
    lines: list[str]
    seconds: float


def _table1_section(out: list[str]) -> list[str]:
    from brakegen.commands.table1 import compare

    result = compare(paper.TABLE1_ARC_DEG)
    out += [
        "## 1. Shoe characteristic values — the paper's Table 1",
        "",
        f"Symmetric modes of a free-free curved beam at an opening angle of {paper.TABLE1_ARC_DEG:g}° "
        "(the arc is not printed; it is the one at which eq. 15 reproduces the printed exact column, "
        "see `brakegen table1 --fit-arc`). Each cell: computed λ1 / λ3 against the printed value; "
        "✓ where the computed value rounds to the printed digits. This section checks brakegen's shoe "
        "solver against the paper; it is the same for every brake.",
        "",
        "| n | exact (eq. 15) | printed | improved | printed | Okamura (reconstructed) | printed |",
        "|---|---|---|---|---|---|---|",
    ]
    mark = {True: "✓", False: "✗"}
    for row in result["rows"]:
        cells = [str(row["order"])]
        for method in ("exact", "improved", "okamura"):
            l1, l3 = row[method]["lam1"], row[method]["lam3"]
            cells.append(f"{l1['computed']:.4f} {mark[l1['reproduced']]} / {l3['computed']:.4f} {mark[l3['reproduced']]}")
            cells.append(f"{l1['printed']:.2f} / {l3['printed']:.2f}")
        out.append("| " + " | ".join(cells) + " |")
    summary = result["summary"]
    counts = ", ".join(f"{m} {summary[m]['reproduced']}/{summary[m]['entries']}" for m in ("exact", "improved", "okamura"))
    err = result["approximation_error"][0]["improved"]
    out += [
        "",
        f"Printed digits reproduced: {counts}. The improved closed form's own error against the exact "
        f"roots is largest at order 1: λ1 {err['lam1_pct']:+.2f} %, λ3 {err['lam3_pct']:+.3f} %, "
        f"Ω {err['omega_pct']:+.2f} %.",
        "",
        *[f"- {note}" for note in result["notes"]],
        "",
    ]
    return [f"Table 1 at {paper.TABLE1_ARC_DEG:g} deg: printed digits reproduced — {counts}"]


#: Two frequencies (or frequency ratios) "agree" when they differ by at most this fraction.
AGREE_TOL = 0.02


def _versus(ours: float, theirs: float) -> str:
    """"+0.4 %, agree" — the measured difference and the verdict at :data:`AGREE_TOL`."""
    d = ours / theirs - 1.0
    return f"{100 * d:+.1f} %, {'agree' if abs(d) <= AGREE_TOL else 'differ'}"


def _fmt_mu(o: analysis.Onset, mu_max: float) -> str:
    return f"{o.mu_critical:.4f}" if o.mu_critical is not None else f"> {mu_max:g}"


def _drum_pair(order: analysis.OrderModes) -> list[analysis.Mode]:
    """The two modes with the largest drum share (the ring's doublet, split by the shoes), by frequency."""
    return sorted(sorted(order.modes, key=lambda m: -m.shares["drum"])[:2], key=lambda m: m.frequency_hz)


def _nearest_ring(order: analysis.OrderModes) -> analysis.Mode:
    """Of the doublet, the member nearest the bare ring's frequency (the one compared)."""
    return min(_drum_pair(order), key=lambda m: abs(m.frequency_hz - order.bare_ring_hz))


def _modes_section(brake: Brake, out: list[str], reference: bool):
    orders = analysis.natural_modes(brake)
    shoes = analysis.shoe_frequencies(brake)
    out += [
        "## 2. Coupled natural frequencies at μ = 0",
        "",
        f"Free shoes (own mode, {brake.model.family} order {brake.model.order}): leading "
        f"{shoes['leading']:.1f} Hz, trailing {shoes['trailing']:.1f} Hz.",
        "",
        "| S | bare ring [Hz] | mode | f [Hz] | drum | leading | trailing | content |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for o in orders:
        for i, m in enumerate(o.modes):
            ring = f"{o.bare_ring_hz:.1f}" if i == 0 else ""
            S = str(o.S) if i == 0 else ""
            out.append(f"| {S} | {ring} | {i + 1} | {m.frequency_hz:.2f} | {m.shares['drum']:.3f} | "
                       f"{m.shares['leading']:.3f} | {m.shares['trailing']:.3f} | {analysis.content(m, o.S)} |")
    out += ["", "Share of kinetic energy per component in each mode (columns drum, leading, trailing).", ""]

    by_S = {o.S: o for o in orders}
    t2 = paper.TABLE2
    paper_S = {0: 2, 1: 3, 3: 4}  # the paper's modes 1, 2, 4 follow the ring law of S = 2, 3, 4
    out += [
        "### Beside the paper's Table 2",
        "",
        f"The paper's Table 2 is for its own brake: {paper.TABLE2_NOTE} Beside each ring-like mode: "
        "this brake's bare ring of that order and its coupled drum-dominated doublet; Δ is against "
        f"the paper's calculation, and values within ±{100 * AGREE_TOL:g} % are called \"agree\".",
        "",
        "| paper mode | calculation | measurement | FEM | S | bare ring [Hz] (Δ) | coupled drum doublet [Hz] (Δ) |",
        "|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for k in range(4):
        head = f"| {k + 1} | {t2['calculation'][k]} | {t2['measurement'][k]} | {t2['fem'][k]} |"
        S = paper_S.get(k)
        if S is None:
            out.append(head + " — | shoe-dominated in the paper: not compared | — |")
            continue
        if S not in by_S:
            out.append(head + f" {S} | not analysed (S = {S} is not in model.drum_orders) | — |")
            continue
        o, f_paper = by_S[S], t2["calculation"][k]
        pair = " / ".join(f"{m.frequency_hz:.1f} ({_versus(m.frequency_hz, f_paper)})" for m in _drum_pair(o))
        out.append(head + f" {S} | {o.bare_ring_hz:.1f} ({_versus(o.bare_ring_hz, f_paper)}) | {pair} |")
        verdicts.append((S, o.bare_ring_hz / f_paper - 1.0, _nearest_ring(o).frequency_hz / f_paper - 1.0))
    out.append("")
    if reference and 2 in by_S:
        ring2 = by_S[2].bare_ring_hz
        out.append(f"The reference brake was tuned only so that its bare S = 2 ring mode lies near the paper's "
                   f"mode 1: {ring2:.1f} Hz against {t2['calculation'][0]} Hz ({_versus(ring2, t2['calculation'][0])}).")
    if verdicts:
        agree = [S for S, _, coupled in verdicts if abs(coupled) <= AGREE_TOL]
        worst = max(verdicts, key=lambda v: abs(v[2]))
        out.append(
            f"Of this brake's coupled drum-dominated modes (the doublet member nearest the bare ring), "
            f"{len(agree)} of {len(verdicts)} agree with the paper's calculation"
            + (f" (S = {', '.join(map(str, agree))})" if agree else "")
            + f"; the largest difference is {100 * worst[2]:+.1f} % at S = {worst[0]}. The paper gives no "
            "drum, shoe or lining data, so absolute frequencies are a plausibility check, not a validation."
            + (" The bare-ring frequency ratios below depend on S alone (the ring law), so they test the "
               "paper's weak-coupling reading whatever its brake; the coupled ratios show how far this "
               "brake's lining moves its modes from that law." if 2 in by_S else ""))
    out.append("")

    base = {o.S: o.bare_ring_hz for o in orders}
    if 2 in base:
        ratios = " : ".join(f"{base[S] / base[2]:.3f}" for S in sorted(base))
        coupled = {S: _nearest_ring(by_S[S]).frequency_hz for S in sorted(base)}
        ours = " : ".join(f"{coupled[S] / coupled[2]:.3f}" for S in sorted(base))
        t2r = " : ".join(f"{t2['calculation'][k] / t2['calculation'][0]:.3f}" for k in (0, 1, 3))
        out += [
            "### Frequency ratios to S = 2",
            "",
            f"- bare ring, S = {', '.join(map(str, sorted(base)))}: {ratios}",
            f"- coupled drum-dominated modes (doublet member nearest the bare ring): {ours}",
            f"- paper's calculation, modes 1, 2, 4: {t2r}",
        ]
        for k, S in ((1, 3), (3, 4)):
            if S in base:
                theirs = t2["calculation"][k] / t2["calculation"][0]
                out.append(f"- S = {S} against the paper's mode {k + 1}: bare ring {_versus(base[S] / base[2], theirs)}; "
                           f"coupled {_versus(coupled[S] / coupled[2], theirs)}")
        out.append("")
    else:
        out += ["S = 2 is not among the drum orders analysed, so no frequency ratios are compared with the paper.", ""]
    return orders, [f"S = {o.S}: " + ", ".join(f"{m.frequency_hz:.1f}" for m in o.modes) + " Hz" for o in orders]


def _damping_text(d) -> str:
    return f"drum {d.drum:g}, leading {d.leading:g}, trailing {d.trailing:g}"


def _stability_section(brake: Brake, out: list[str], mu_max: float, max_evals: int | None = None):
    from brakegen.commands._args import unresolved_orders, unresolved_sentence, warn_unresolved

    onsets = analysis.critical_friction(brake, mu_max=mu_max, max_evals=max_evals)
    d = brake.model.damping
    damping = (f"modal damping ratios {_damping_text(d)}" if (d.drum, d.leading, d.trailing) != (0, 0, 0)
               else "no damping configured (undamped)")
    out += [
        "## 3. Critical friction per drum order",
        "",
        f"Configured friction μ = {brake.model.friction:g} ({brake.model.rotation} rotation); {damping}; "
        f"search range 0 ≤ μ ≤ {mu_max:g} in the configured rotation.",
        "",
        "| S | μ_c | onset frequency [Hz] | merging modes (at μ = 0) | σ at configured μ [1/s] |",
        "|---|---|---|---|---|",
    ]
    lines = []
    for o in onsets:
        mu_c = _fmt_mu(o, mu_max)
        f = f"{o.frequency_hz:.1f}" if o.frequency_hz is not None else "—"
        merging = " + ".join(o.merging) if o.merging else "—"
        out.append(f"| {o.S} | {mu_c} | {f} | {merging} | {o.growth_rate:.3f} |")
        lines.append(f"S = {o.S}: " + (f"mu_c = {mu_c} at {f} Hz" if o.mu_critical is not None else f"mu_c {mu_c}"))
    growing = [o.S for o in onsets if o.unstable]
    verdict = (f"At the configured μ the brake squeals in S = {', '.join(map(str, growing))}." if growing
               else "At the configured μ no drum order grows.")
    out += ["", f"σ > 5e-8·|s| is a growing (squealing) mode (the stated band above round-off, "
            f"`brakegen.stability.band`). {verdict} Per-S decoupling is the paper's approximation "
            "(SPEC §5).", ""]
    unresolved = unresolved_orders(onsets)
    if unresolved:
        sentence = unresolved_sentence(*unresolved)
        out += [f"**Unresolved:** {sentence}.", ""]
        lines.append(f"unresolved: {sentence}")
        warn_unresolved(*unresolved)
    out += _complex_modes_table(brake)
    return onsets, lines


def _complex_modes_table(brake: Brake) -> list[str]:
    """Every mode at the configured μ, as complex eigenvalue analysis prints it."""
    mu = brake.model.signed_friction
    out = [f"Complex modes at the configured μ (signed μ = {mu:g} in the equations of motion): "
           "ζ = −σ/|s| is the damping ratio, the CEA \"effective damping\" is −2σ/ω (both negative "
           "for a growing mode); content is the kinetic-energy share of drum, leading and trailing shoe.",
           "",
           "| S | mode | f [Hz] | σ [1/s] | ζ | effective damping | grows | drum | leading | trailing |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for order in analysis.operating_modes(brake):
        for i, m in enumerate(order.modes):
            z = "—" if m.damping_ratio is None else f"{m.damping_ratio:+.2e}"
            e = "—" if m.effective_damping is None else f"{m.effective_damping:+.2e}"
            out.append(f"| {order.S} | {i + 1} | {m.frequency_hz:.1f} | {m.growth_rate:.4g} | {z} | {e} | "
                       f"{'yes' if m.unstable else ''} | {m.shares['drum']:.3f} | {m.shares['leading']:.3f} | "
                       f"{m.shares['trailing']:.3f} |")
    return out + [""]


def _nan_if_none(value):
    """NaN for "no onset in the search range" (the diagram then says so), else the value."""
    return float("nan") if value is None else value


def _round_up(x: float) -> float:
    """``x`` rounded up to 2 significant digits (a range end that prints exactly)."""
    if x <= 0:
        return x
    digits = 1 - int(np.floor(np.log10(x)))
    return float(np.ceil(x * 10**digits - 1e-9) / 10**digits)


def _mu_range(brake: Brake, onsets, mu_max: float) -> tuple[float, str]:
    """The friction range [0, hi] of the diagrams, and why (stated in the report).

    1.5 × the larger of the largest onset and the configured |μ|, at most ``mu_max``; the whole
    search range when no order has an onset.
    """
    found = [(o.mu_critical, o.S) for o in onsets if o.mu_critical is not None]
    if not found:
        return mu_max, f"the whole search range (--mu-max {mu_max:g}): no drum order has an onset there"
    largest, S = max(found)
    hi = _round_up(1.5 * max(largest, abs(brake.model.friction)))
    if hi >= mu_max:
        return mu_max, f"the search range --mu-max {mu_max:g} (1.5 × the largest onset, μ_c = {largest:.4g} at S = {S}, would exceed it)"
    return hi, f"about 1.5 × the larger of the largest onset (μ_c = {largest:.4g} at S = {S}) and the configured μ"


def build(brake: Brake, out_dir: str | Path, mu_max: float = 1.5, params_path: str | None = None,
          max_evals: int | None = None) -> Summary:
    """Compute everything and write ``report.md`` with its figures as the folder ``out_dir``.

    ``params_path``: the parameter file ``brake`` was read from, as the user gave it (None: the
    embedded reference brake); it is named in the report and in its "Reproduce" lines.
    ``max_evals``: the eigen-solve budget of the stability section's onset scans (None: the
    scan's default); intervals they leave unresolved are stated there and warned about.
    The folder appears whole or not at all (:func:`publish`); an existing ``out_dir`` that is
    not a previous report is refused (:func:`check_out_dir`) before anything is computed.
    """
    t0 = time.perf_counter()
    target = check_out_dir(out_dir)
    report, figures, lines = publish(lambda work: _write(brake, work, out_dir, params_path, mu_max, max_evals),
                                     out_dir)
    return Summary(target / report.name, [target / f.name for f in figures], lines, time.perf_counter() - t0)


def _source(brake: Brake, params_path: str | None) -> tuple[bool, str]:
    """(is the reference brake, the sentence naming the brake)."""
    from brakegen.params import reference

    # the reference brake for either model (`brakegen params --show [--basis paper]`)
    same = brake in (reference(), reference("paper"))
    assumptions = ("Its values are assumptions — a plausible passenger-car drum brake, not the paper's "
                   "brake (the paper gives no drum, shoe or lining data).")
    if params_path is not None:
        return same, (f"Brake: the parameter file `{params_path}`, values as given there"
                      + (f": the embedded reference brake's (SPEC §8). {assumptions}" if same else "."))
    if same:
        return True, f"Brake: the embedded reference brake (SPEC §8). {assumptions}"
    return False, f"Brake: {brake.source}, changed in code (not the reference brake's values)."


def _reproduce(command: list[str]) -> str:
    import shlex

    return " ".join(shlex.quote(c) for c in command)


def _write(brake: Brake, out_dir: Path, shown_dir, params_path: str | None, mu_max: float,
           max_evals: int | None = None):
    """Write the report into the (temporary) folder ``out_dir``; ``shown_dir`` is the name shown."""
    from brakegen import plots

    m = brake.model
    reference, source = _source(brake, params_path)
    params_args = [] if params_path is None else ["--params", str(params_path)]
    budget_args = [] if max_evals is None else ["--max-evals", str(max_evals)]
    if m.basis == "ritz":
        from brakegen import report_ritz

        md = [REPORT_HEADING, "", f"{source} SI units.", "", "```", brake.summary(), "```", ""]
        figures, lines, _ = report_ritz.write(brake, out_dir, shown_dir, params_path, mu_max, md, max_evals)
        return _finish(brake, out_dir, shown_dir, params_args + budget_args, mu_max, md, figures, lines)
    md: list[str] = [
        REPORT_HEADING,
        "",
        f"{source} Shoe field `{m.field}`, shape family `{m.family}`, shoe mode order {m.order}, "
        f"characteristic values by the `{m.method}` method; drum orders {list(m.drum_orders)}. SI units.",
        "",
        "```",
        brake.summary(),
        "```",
        "",
    ]
    lines = _table1_section(md)
    orders, mode_lines = _modes_section(brake, md, reference)
    lines += mode_lines
    onsets, onset_lines = _stability_section(brake, md, mu_max, max_evals)
    lines += onset_lines
    hi, why = _mu_range(brake, onsets, mu_max)
    mu_conf = m.friction
    shown = 0.0 <= mu_conf <= hi
    marked = (f"dotted: the configured μ = {mu_conf:g}" if shown
              else f"the configured μ = {mu_conf:g} lies outside the range drawn")

    figures = []
    coupling = analysis.mode_coupling(brake, np.linspace(0.0, hi, 201))
    mu_c = {o.S: o.mu_critical for o in onsets}
    names = {o.S: analysis.mode_labels(o) for o in orders}
    path = out_dir / "mode_coupling.png"
    plots.mode_coupling_grid(path, [
        dict(mu=c.mu, frequency_hz=c.frequency_hz, growth_rate=c.growth_rate, drum_order=c.S,
             mu_critical=_nan_if_none(mu_c.get(c.S)), labels=names[c.S]) for c in coupling
    ], title="Mode coupling: frequency and growth rate against friction", mu_configured=mu_conf)
    figures.append(path)
    md += [
        "## 4. Mode-coupling diagram",
        "",
        f"Frequencies and growth rates of the four branches of each drum order against μ from 0 to {hi:g}, "
        f"{why}. Each branch is named by its content at μ = 0; merging branches are binary flutter. "
        f"Dashed: μ_c; {marked}.",
        "",
        f"![mode coupling]({path.name})",
        "",
    ]

    path, sweep_args = _stability_map(brake, out_dir, hi)
    figures.append(path)
    md += [
        "## 5. Stability map",
        "",
        f"Largest growth rate over the drum orders, against friction (0 to {hi:g}, as in section 4) and "
        f"lining modulus (a decade around this brake's {brake.lining.E:.3g} Pa, log scale); each unstable "
        "region is labelled with the drum order that grows fastest there; "
        + ("the star is the configured brake. " if shown else f"the configured μ = {mu_conf:g} lies outside the map. ")
        + "The σ = 0 contour is μ_c as a function of the lining modulus. Reproduce: "
        f"`{_reproduce(['brakegen', 'sweep', *params_args, *sweep_args])}`.",
        "",
        f"![stability map]({path.name})",
        "",
    ]

    md += ["## 6. Coupled mode shapes", "",
           "For each drum order, the two drum-dominated modes at μ = 0 (the ring's doublet, split by the "
           "shoes), drawn deformed on the brake's geometry — the paper's Figs. 2–5. Where the order has a "
           "flutter onset, the unstable (complex) mode is drawn beneath: its real and imaginary parts, the "
           "shape at two instants a quarter period apart.", ""]
    for order, onset in zip(orders, onsets):
        path, note = _mode_shape_figure(brake, order, onset, out_dir)
        figures.append(path)
        md += [f"![mode shapes S = {order.S}]({path.name})", ""] + ([note, ""] if note else [])

    md += _damping_section(brake, onsets, mu_max, max_evals)
    md += _accuracy_section(brake, orders, reference, params_path)
    from brakegen.convergence import report_sections
    from brakegen.studies.report_section import section as montecarlo_section

    section, path, conv_lines = report_sections(brake, out_dir, mu_max, 9, params_args)
    md += section
    figures.append(path)
    lines += conv_lines
    mc_lines, mc_figures = montecarlo_section(brake, out_dir, params_args, mu_max, 11)
    md += mc_lines
    figures += mc_figures
    from brakegen.sensitivity.report_section import section as sensitivity_section

    sens_lines, sens_figures = sensitivity_section(brake, out_dir, params_args, mu_max, 12)
    md += sens_lines
    figures += sens_figures
    return _finish(brake, out_dir, shown_dir, params_args + budget_args, mu_max, md, figures, lines)


def _finish(brake: Brake, out_dir: Path, shown_dir, params_args, mu_max: float, md, figures, lines):
    """The "Reproduce" line and the "Files" table; writes report.md into ``out_dir``."""
    command = ["brakegen", "report", *params_args, "--mu-max", repr(float(mu_max)), "--out", str(shown_dir)]
    md += [
        f"_Reproduce: `{_reproduce(command)}`._",
        "",
        "## Files",
        "",
        f"Written by one run for brake id `{brake_id(brake, mu_max)}` (SHA-256 of the brake's "
        "parameters and μ_max). The SHA-256 of each figure (check with `sha256sum`):",
        "",
        "| file | SHA-256 |",
        "|---|---|",
        *[f"| {f.name} | `{_sha256(f)}` |" for f in figures],
        "",
    ]
    report = out_dir / "report.md"
    report.write_text("\n".join(md), encoding="utf-8")  # the whole folder is published at once
    return report, figures, lines


def _accuracy_section(brake: Brake, orders, reference: bool, params_path) -> list[str]:
    m = brake.model
    models = assemble(brake, [orders[0].S])
    shoes = analysis.shoe_frequencies(brake)
    rayleigh = float(np.sqrt(models[0].K[1, 1] / models[0].M[1, 1]) / (2 * np.pi))  # X[1] = leading shoe
    gap = 100 * (rayleigh / shoes["leading"] - 1)
    high = 100 * (shoes["leading"] / rayleigh - 1)  # how much eq. 12 is high against the Rayleigh value
    shifts = [(100 * (_nearest_ring(o).frequency_hz / o.bare_ring_hz - 1), o.S) for o in orders]
    lo, hi = min(shifts), max(shifts)
    span = f"{lo[0]:+.1f} % (S = {lo[1]})" + ("" if lo == hi else f" to {hi[0]:+.1f} % (S = {hi[1]})")
    if lo[0] > 0:
        ground = ("so the lining also acts as a spring to ground on the drum and raises its drum-dominated "
                  f"frequencies above the bare ring's: here by {span}.")
    else:
        ground = ("so the lining also acts as a spring to ground on the drum; here the drum-dominated "
                  f"frequencies lie {span} from the bare ring's.")
    values = ("The reference brake's values are assumptions (SPEC §8), not the paper's brake." if reference
              else f"The brake's values are those of {'`' + str(params_path) + '`' if params_path else 'the brake given'}; "
                   "brakegen checks their ranges, not their realism.")
    return [
        "## 8. Model accuracy",
        "",
        "- The shoe's field equation (eq. 12) neglects tangential inertia, which makes the shoe's "
        "own frequencies 0.5–3 % high for practical arcs (most for the lowest modes and widest arcs). "
        f"Here: eq. 12 gives the leading shoe {shoes['leading']:.1f} Hz; the Rayleigh quotient of the same "
        f"shape with the kinetic energy of both displacements (the `{m.field}` field's k11/m11) gives "
        f"{rayleigh:.1f} Hz ({gap:+.1f} %): eq. 12 is {high:.1f} % high here, "
        f"{'within' if 0.5 <= high <= 3.0 else 'outside'} that range.",
        "- The shoes carry one flexural mode each and no rigid-body motion, " + ground,
        "- Per-S decoupling: on an arc, drum modes of different S couple and each shoe couples to every "
        "S; the per-order model is exact only for weak lining coupling.",
        f"- {values}",
        "",
    ]


#: Example modal damping ratios, shown (labelled as an example) when a brake configures none.
DAMPING_EXAMPLE = {"drum": 0.002, "leading": 0.01, "trailing": 0.01}


def _damping_section(brake: Brake, onsets, mu_max: float, max_evals: int | None = None) -> list[str]:
    """The configured damping's effect on μ_c (against the undamped brake), or an example's."""
    d = brake.model.damping
    configured = (d.drum, d.leading, d.trailing) != (0.0, 0.0, 0.0)
    if configured:
        other = brake
        for key in DAMPING_EXAMPLE:
            other = other.with_value(f"model.damping.{key}", 0.0)
        undamped, damped = analysis.critical_friction(other, mu_max=mu_max, max_evals=max_evals), onsets
        intro = (f"Damping as configured (`[model] damping`: {_damping_text(d)}), beside the same brake "
                 "undamped.")
        head = "| S | μ_c undamped | μ_c as configured (damped) | onset [Hz] as configured |"
    else:
        other = brake
        for key, value in DAMPING_EXAMPLE.items():
            other = other.with_value(f"model.damping.{key}", value)
        undamped, damped = onsets, analysis.critical_friction(other, mu_max=mu_max, max_evals=max_evals)
        ratios = ", ".join(f"{k} {v:g}" for k, v in DAMPING_EXAMPLE.items())
        intro = ("No damping is configured (`[model] damping` is 0 for drum and shoes): every result above "
                 f"is undamped. As an example only — not this brake's damping — modal damping ratios {ratios} "
                 "would give:")
        head = "| S | μ_c as configured (undamped) | μ_c with the example damping | onset [Hz] with it |"
    out = ["## 7. Damping", "", intro, "", head, "|---|---|---|---|"]
    lower, higher = [], []
    for a, b in zip(undamped, damped):
        f = f"{b.frequency_hz:.1f}" if b.frequency_hz is not None else "—"
        out.append(f"| {a.S} | {_fmt_mu(a, mu_max)} | {_fmt_mu(b, mu_max)} | {f} |")
        if a.mu_critical is not None and (b.mu_critical is None or b.mu_critical > a.mu_critical):
            higher.append(a.S)
        elif b.mu_critical is not None and (a.mu_critical is None or b.mu_critical < a.mu_critical):
            lower.append(b.S)
    effect = []
    if higher:
        effect.append(f"raises μ_c (or removes the onset) for S = {', '.join(map(str, higher))}")
    if lower:
        effect.append(f"lowers μ_c for S = {', '.join(map(str, lower))}")
    verdict = ("Here damping " + " and ".join(effect) + "." if effect
               else "Here damping changes no onset within the search range.")
    return out + ["", verdict + " Unequal damping of the merging modes can lower μ_c: damping is not "
                  "always stabilising.", ""]


def _stability_map(brake: Brake, out_dir: Path, mu_hi: float) -> tuple[Path, list[str]]:
    """The map over friction 0…mu_hi and lining.E over a decade around the brake's, drawn by the
    code ``brakegen sweep --plot`` uses, so the stated sweep command redraws the same figure."""
    from brakegen import sweep
    from brakegen.commands.sweep import draw_plot

    E = brake.lining.E
    lo, hi = (float(f"{v:.3g}") for v in (E / np.sqrt(10.0), E * np.sqrt(10.0)))
    vary = [f"friction=0:{mu_hi:g}:121", f"lining.E={lo:g}:{hi:g}:81:log"]
    axes = [sweep.parse_vary(v) for v in vary]
    orders = list(brake.model.drum_orders)
    n = sweep.grid_size(axes)
    keep, which = np.empty(n), np.empty(n, dtype=int)
    for chunk in sweep.run(brake, axes):
        k = chunk.growth_rate.shape[1]
        keep[chunk.start:chunk.start + k] = chunk.growth_rate.max(axis=0)
        which[chunk.start:chunk.start + k] = chunk.growth_rate.argmax(axis=0)
    path = out_dir / "stability_map.png"
    draw_plot(path, brake, axes, vary, orders, keep, which)
    args = [a for v in vary for a in ("--vary", v)] + ["--out", "stability_map.csv", "--plot", "stability_map.png"]
    return path, args


def _complex_shape(x: np.ndarray) -> np.ndarray:
    """Rows (Re, Im) of ``x`` turned so the real part is the larger one, scaled to max |x| = 1."""
    x = x * np.exp(-0.5j * np.angle(np.sum(x * x)))  # maximises |Re|: Re and Im are the principal axes
    x = x / np.max(np.abs(x))
    return np.stack([x.real, x.imag])


def _displacements(brake: Brake, S: int, vectors: np.ndarray, phi: np.ndarray):
    """Drum and shoe records of :func:`plots.mode_shape_pair` for two real coordinate vectors (2, 4)."""
    from brakegen.assembly import characteristic_values
    from brakegen.fields import drum_displacement, shoe_displacement

    lams = characteristic_values(brake)
    du, dv = zip(*(drum_displacement(phi, S, x[2], x[3]) for x in vectors))
    shoes = []
    for index, name in ((0, "trailing"), (1, "leading")):
        part = getattr(brake, name)
        psi = np.linspace(-part.half_arc, part.half_arc, 181)
        u1, v1 = shoe_displacement(psi, *lams[name], part.half_arc, brake.model.family, brake.model.field)
        shoes.append(dict(name=name, phi=part.mid + psi, radius=part.radius,
                          u=np.array([x[index] * u1 for x in vectors]), v=np.array([x[index] * v1 for x in vectors])))
    return dict(phi=phi, u=np.array(du), v=np.array(dv)), shoes


def _mode_shape_figure(brake: Brake, order: analysis.OrderModes, onset: analysis.Onset, out_dir: Path):
    from brakegen import plots

    pair = _drum_pair(order)
    phi = np.linspace(0.0, 2 * np.pi, 721)
    vectors = []
    for mode in pair:
        x = mode.shape
        x = (x * np.exp(-1j * np.angle(x[np.argmax(np.abs(x))]))).real  # μ = 0 modes are real up to phase
        vectors.append(x / np.max(np.abs(x)))
    drum, shoes = _displacements(brake, order.S, np.array(vectors), phi)
    unstable, note = None, None
    if onset.mu_critical is not None:
        # the flutter mode where this brake has it: at the configured μ if it grows there, else just past μ_c
        grows = onset.unstable  # the stability table's verdict (the band), not a second tolerance
        mu = brake.model.friction if grows else 1.02 * onset.mu_critical
        # the μ of the equations of motion: the configured one, or just past μ_c in the direction
        # the onset was searched (friction_direction), whatever the sign of the configured value
        signed = brake.model.signed_friction if grows else brake.model.friction_direction * mu
        model = assemble(brake, [order.S])[0]
        mode = max(analysis.modes_at(model, signed), key=lambda md: md.growth_rate)
        udrum, ushoes = _displacements(brake, order.S, _complex_shape(mode.shape), phi)
        unstable = dict(drum=udrum, shoes=ushoes, frequency_hz=mode.frequency_hz, growth_rate=mode.growth_rate, mu=mu)
        where = "the configured μ" if grows else "1.02 μ_c, just past the onset"
        note = (f"S = {order.S}, beneath: the unstable mode at μ = {mu:.4g} ({where}), "
                f"{mode.frequency_hz:.1f} Hz, σ = {mode.growth_rate:.3g} 1/s.")
    path = out_dir / f"mode_shapes_S{order.S}.png"
    plots.mode_shape_pair(path, drum_radius=brake.drum.radius, drum=drum, shoes=shoes,
                          frequency_hz=[m.frequency_hz for m in pair], unstable=unstable,
                          title=f"Drum order S = {order.S}: mode pair at μ = 0, "
                                + " and ".join(f"{m.frequency_hz:.0f} Hz" for m in pair))
    return path, note


# --------------------------------------------------------------------------------------------
# the folder as a whole


def check_out_dir(out_dir: str | Path, name: str = "--out") -> Path:
    """The absolute target folder, if a report may be written there; else an InputError.

    Allowed: a folder that does not exist yet, an empty folder, or a previous report — a folder
    whose entries are all files a report writes (``report.md``, ``mode_coupling.png``,
    ``stability_map.png``, ``mode_shapes_S<S>.png``, ``onset_mode_<k>.png``, ``convergence.png``, ``montecarlo.png``, ``sensitivity_tornado.png``) and whose ``report.md`` starts with
    :data:`REPORT_HEADING`. Refused: a file, a symbolic link, or a folder holding anything else.
    """
    target = Path(os.path.abspath(out_dir))
    if target.is_symlink():
        raise InputError(f"{name} {out_dir}: is a symbolic link; give the folder itself")
    if not target.exists():
        return target
    if not target.is_dir():
        raise InputError(f"{name} {out_dir}: is a file, not a folder")
    entries = sorted(p.name for p in target.iterdir())
    if not entries:
        return target
    foreign = [e for e in entries if not (_REPORT_NAMES.fullmatch(e) and (target / e).is_file())]
    heading = ""
    if "report.md" in entries and not foreign:
        with open(target / "report.md", encoding="utf-8", errors="replace") as handle:
            heading = handle.readline().rstrip("\n")
    if foreign or heading != REPORT_HEADING:
        what = f"it holds {foreign[0]!r}" if foreign else f"its report.md does not start with {REPORT_HEADING!r}"
        raise InputError(f"{name} {out_dir}: the folder exists and is not a brakegen report ({what}); "
                         "the report replaces the whole folder, so give a new or empty folder")
    return target


def _dir_mode() -> int:
    """The mode an ordinary ``mkdir`` would give (mkdtemp's is 0700)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


def publish(build_into, out_dir: str | Path, name: str = "--out"):
    """Call ``build_into(folder)`` on a fresh hidden sibling of ``out_dir``, then swap it in.

    Returns what ``build_into`` returns. On any exception (Ctrl-C included) the sibling is
    removed and ``out_dir`` is as it was. The swap: rename the old folder away (hidden name),
    rename the new one in, delete the old; if another run swaps its folder in meanwhile, this
    one retries, so the final folder is always one run's whole output.
    """
    target = check_out_dir(out_dir, name)
    make_folder(target.parent)  # a read-only or forbidden place: one line, exit 2
    try:
        work = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    except OSError as exc:
        raise OutputError(f"cannot create folder {target}: {exc.strerror or exc}") from None
    try:
        os.chmod(work, _dir_mode())
        try:
            result = build_into(work)
        except OSError as exc:  # e.g. a full disk while the figures are written
            raise OutputError(f"cannot write {out_dir}: {exc.strerror or exc}") from None
        _swap_in(work, target, out_dir, name)
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)  # gone already when the swap succeeded


def _swap_in(work: Path, target: Path, out_dir, name: str) -> None:
    for _ in range(100):
        try:
            os.rename(work, target)  # target missing (or an empty folder): one atomic step
            return
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                raise
        check_out_dir(out_dir, name)  # still a report (not changed into something else meanwhile)
        old = target.parent / f".{target.name}.{uuid.uuid4().hex[:12]}.old"
        try:
            os.rename(target, old)
        except FileNotFoundError:
            continue  # another run moved it away first: try again
        try:
            os.rename(work, target)
        except OSError as exc:
            if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):  # another run's folder came in between
                shutil.rmtree(old, ignore_errors=True)
                continue
            _restore(old, target)
            raise
        except BaseException:
            _restore(old, target)  # e.g. Ctrl-C between the two renames
            raise
        shutil.rmtree(old, ignore_errors=True)
        return
    raise InputError(f"{name} {out_dir}: other runs kept replacing the folder; try again")


def _restore(old: Path, target: Path) -> None:
    try:
        os.rename(old, target)
    except OSError:
        if target.is_dir():  # another run's report took the place: the old one is obsolete
            shutil.rmtree(old, ignore_errors=True)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def brake_id(brake: Brake, mu_max: float) -> str:
    """A short fingerprint of what a report is about: SHA-256 of the brake's TOML and μ_max."""
    return hashlib.sha256(f"{brake.to_toml()}\nmu_max = {mu_max!r}\n".encode()).hexdigest()[:16]
