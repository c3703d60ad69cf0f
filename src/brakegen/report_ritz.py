"""The report of a ``basis = "ritz"`` brake: the whole-brake model's modes, onsets and maps.

:func:`brakegen.report.build` calls :func:`write` for a Ritz brake (the folder, its atomic
publication, the "Files" table and the brake id are report.py's). Sections:

1. the model — basis size and make-up, drum kind, where friction acts, supports, damping, band;
2. natural frequencies at μ = 0 below f_max, with kinetic-energy content (drum, each shoe and its
   rigid share, main drum orders: :func:`brakegen.ritz_analysis.content`);
3. every flutter/divergence onset for 0 ≤ |μ| ≤ μ_max, and the complex modes at the configured μ;
   each onset's growing mode drawn on the brake (:func:`onset_mode`, :mod:`brakegen.ritz_fields`);
4. the mode-coupling diagram — frequency and growth rate of every mode below f_max against μ;
5. the stability map over friction × lining modulus (the code of ``brakegen sweep --plot``, so
   the stated command redraws it);
6.–7. the basis's convergence and the paper model's onsets against it
   (:func:`brakegen.convergence.report_sections`); 8. squeal propensity of a small Monte-Carlo
   study (:mod:`brakegen.studies.report_section`);
9. what raises μ_c (:mod:`brakegen.sensitivity.report_section`).

Every number comes from :mod:`brakegen.ritz_analysis` and :mod:`brakegen.ritz_sweep` (the
same paths as ``brakegen modes/stability/sweep``); the tests check them against the FE
reference and a dense eigenvalue scan.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from brakegen.convergence import label
from brakegen.params import Brake

#: Friction values of the mode-coupling diagram.
COUPLING_POINTS = 161
#: Onsets whose growing mode is drawn (the first by μ_c): a brake with many stays readable.
SHAPES = 8
#: Each growing mode is drawn just past its onset, at μ = (1 + SHAPE_PAST)·μ_c.
SHAPE_PAST = 0.02


def _model_lines(brake: Brake, sys) -> list[str]:
    r = brake.model.ritz
    counts: dict[str, int] = {}
    for dof in sys.layout:
        key = dof.component if dof.component == "drum" else f"{dof.component} {'rigid' if dof.kind == 'rigid' else 'flexural'}"
        counts[key] = counts.get(key, 0) + 1
    make_up = ", ".join(f"{k} {v}" for k, v in counts.items())
    supports = r.supports_dict or {}
    if supports:
        sup = "; ".join(
            f"{shoe}: " + ", ".join(f"{end} (radial {v['radial']:.3g} N/m, tangential {v['tangential']:.3g} N/m)"
                                    for end, v in ends.items())
            for shoe, ends in supports.items())
    else:
        sup = "none — both shoes float free (their rotation about the drum centre is a free drift, s = 0)"
    d = brake.model.damping
    damping = ("undamped" if not (d.drum or d.leading or d.trailing) else
               f"modal damping per component (drum ζ = {d.drum:g}, leading {d.leading:g}, trailing {d.trailing:g})")
    return [
        "## 1. Model",
        "",
        f"The whole-brake Ritz model (SPEC §10): one system of n = {sys.n} coordinates ({make_up}); drum orders "
        f"{list(r.drum_orders)}, {r.drum} drum; shoe modes {dict(r.shoe_modes)}; friction acts at the "
        f"{'contact surface' if r.friction_at == 'surface' else 'neutral axes (the paper kinematics)'}; {damping}. "
        f"Supports: {sup}. Results are listed below f_max = {r.f_max:g} Hz (the truncated basis's top modes are "
        "not converged).",
        "",
    ]


def _modes_lines(modes) -> list[str]:
    out = ["## 2. Natural frequencies at μ = 0", "",
           "Undamped, below f_max; content = kinetic-energy shares (the rigid part of each shoe in brackets).", "",
           "| mode | f [Hz] | name | drum | leading (rigid) | trailing (rigid) | main drum orders |",
           "|---|---|---|---|---|---|---|"]
    for i, m in enumerate(modes):
        c = m.content
        top = sorted(c["drum_orders"].items(), key=lambda kv: -kv[1])[:3]
        orders = " ".join(f"S{S}:{v:.2f}" for S, v in top if v >= 0.005) or "—"
        out.append(f"| {i + 1} | {m.frequency_hz:.1f} | {label(c)} | {c['drum']:.3f} | {c['leading']:.3f} "
                   f"({c['leading_rigid']:.3f}) | {c['trailing']:.3f} ({c['trailing_rigid']:.3f}) | {orders} |")
    return out + [""]


def _onset_lines(brake: Brake, onsets, operating, mu_max: float, params_args) -> list[str]:
    from brakegen import ritz_analysis as ra
    from brakegen.report import _reproduce
    from brakegen.stability.band import floor

    m = brake.model
    out = ["## 3. Stability", "",
           f"Every branch that becomes unstable for 0 ≤ |μ| ≤ {mu_max:g} in the configured friction direction "
           f"({m.rotation} rotation), below f_max, by μ_c. Reproduce: "
           f"`{_reproduce(['brakegen', 'stability', *params_args, '--mu-max', repr(float(mu_max))])}`.", ""]
    if onsets:
        out += ["| μ_c | onset f [Hz] | mechanism | name | drum | leading | trailing |", "|---|---|---|---|---|---|---|"]
        for o in onsets:
            c = o.content
            mech = o.mechanism + (" *" if o.growth_law == "edge" else "")
            out.append(f"| {o.mu_c:.4f} | {o.frequency_hz:.1f} | {mech} | {label(c)} | {c['drum']:.3f} | "
                       f"{c['leading']:.3f} | {c['trailing']:.3f} |")
        if any(o.growth_law == "edge" for o in onsets):
            out += ["", "\\* On the band's edge: the branch's σ may turn positive at a lower |μ| but stays below "
                    "the floor stated under the mode table until μ_c."]
    else:
        out.append(f"No onset for |μ| ≤ {mu_max:g}: the brake is stable over the whole range.")
    floor_note = ""
    if operating:
        sigma, below = floor(operating[0].spectrum_scale)
        floor_note = (f" A mode grows when σ > 5e-8·max(|s|, 0.01·|s|max), the band the onsets are found with; "
                      f"|s|max is the basis's top (2π × {operating[0].spectrum_scale / (2 * math.pi):.4g} Hz), so "
                      f"below {below:.4g} Hz σ must exceed {sigma:.3g} 1/s.")
    out += ["", f"Complex modes at the configured μ = {m.signed_friction:g} (ζ = −σ/|s|; "
            f"eff = −2σ/ω, the CEA effective damping).{floor_note}", "",
            "| mode | f [Hz] | σ [1/s] | ζ | eff | grows | name |", "|---|---|---|---|---|---|---|"]
    for i, md in enumerate(operating):
        z = "—" if md.damping_ratio is None else f"{md.damping_ratio:+.2e}"
        e = "—" if md.effective_damping is None else f"{md.effective_damping:+.2e}"
        g = "yes" if md.unstable else "—"
        out.append(f"| {i + 1} | {md.frequency_hz:.1f} | {md.growth_rate:.4g} | {z} | {e} | {g} | {label(md.content)} |")
    k = ra.unlisted_growing(onsets, operating, m.signed_friction)
    if k:
        why = (f"their onsets lie beyond |μ| = {mu_max:g}, where the list stops" if abs(m.signed_friction) > mu_max else
               f"they started to grow above f_max = {m.ritz.f_max:g} Hz and came down into the band (the list holds "
               "branches that start to grow below f_max; a larger `model.ritz.f_max` lists their onsets)")
        out += ["", f"{k} of these modes grow beyond what the onsets listed up to |μ| = {abs(m.signed_friction):g} "
                f"account for: {why}."]
    return out + [""]


def onset_mode(brake: Brake, sys, onset):
    """(μ, s, x) of an onset's growing mode just past it: at μ = (1 + SHAPE_PAST)·μ_c (signed
    as the friction direction; 1e-4 for an onset at μ = 0), the complex mode growing (σ > 0)
    nearest the onset's frequency — the nearest in frequency if none grows there yet (a damped
    crossing's σ, linear in μ − μ_c, may still be within round-off). x: its Ritz coordinates
    (:func:`~brakegen.stability.complex_modes`' normalisation)."""
    from brakegen.stability import complex_modes

    mu = (1.0 + SHAPE_PAST) * onset.mu_c if onset.mu_c > 0 else 1e-4
    cm = complex_modes(sys.M, sys.K0 + brake.model.friction_direction * mu * sys.K1, sys.C)
    near = np.abs(cm.frequency_hz - onset.frequency_hz)
    grows = cm.sigma > 0
    j = int(np.argmin(np.where(grows, near, np.inf))) if grows.any() else int(np.argmin(near))
    return mu, complex(cm.s[j]), cm.shapes[:, j]


def _onset_shapes(brake: Brake, sys, onsets, out_dir: Path) -> tuple[list[str], list[Path]]:
    """The subsection of section 3 drawing each onset's growing mode, and its figures."""
    from brakegen import plots, ritz_fields

    if not onsets:
        return [], []
    shown = onsets[:SHAPES]
    md = ["### The growing mode of each onset", "",
          f"Each onset's growing mode just past it (μ = {1 + SHAPE_PAST:g}·μ_c), drawn deformed on the brake's "
          "geometry from its Ritz coordinates — every drum order and each shoe's rigid and flexural shapes "
          "(`brakegen.ritz_fields`): (a) its real and (b) its imaginary part, the shape a quarter period apart; "
          "the largest displacement drawn as 15 % of the drum radius"
          + (f"; the first {SHAPES} of the {len(onsets)} onsets" if len(onsets) > SHAPES else "") + ".", ""]
    figures = []
    for k, o in enumerate(shown, 1):
        mu, s, x = onset_mode(brake, sys, o)
        ring, shoes = ritz_fields.shape_rows(brake, sys.layout, [x.real, x.imag])
        path = out_dir / f"onset_mode_{k}.png"
        plots.mode_shape_pair(path, drum_radius=brake.drum.radius, drum=ring, shoes=shoes,
                              frequency_hz=abs(s.imag) / (2 * math.pi),
                              title=f"Onset {k}: {label(o.content)}, μ_c = {o.mu_c:.4f}\n"
                                    f"its growing mode at μ = {mu:.4g}, σ = {s.real:.3g} 1/s",
                              panel_labels=("(a) real part", "(b) imaginary part"))
        figures.append(path)
        md += [f"![onset {k}: {label(o.content)}]({path.name})", ""]
    return md, figures


def _coupling(brake: Brake, sys, mu_hi: float):
    """Frequencies (Hz) and growth rates (1/s) of the modes below f_max at each μ, (N, k) each
    with k the count at μ = 0 (NaN where fewer lie in the band), frequency-sorted, and the
    branches' names at μ = 0. The free shoes' s = 0 drift is left out."""
    from brakegen import ritz_analysis as ra
    from brakegen.stability import complex_modes

    sign = brake.model.friction_direction
    mu = np.linspace(0.0, mu_hi, COUPLING_POINTS)
    f_max = brake.model.ritz.f_max
    rows_f, rows_g, labels = [], [], []
    for p in mu:
        cm = complex_modes(sys.M, sys.K0 + sign * p * sys.K1, sys.C)
        keep = (cm.frequency_hz < f_max) & (np.abs(cm.s) > 1e-6 * np.abs(cm.s).max())  # no free drift
        rows_f.append(cm.frequency_hz[keep])
        rows_g.append(cm.sigma[keep])
        if not labels:  # the branches are named by their content at μ = 0
            labels = [label(ra.content(sys.M, sys.layout, cm.shapes[:, j])) for j in np.flatnonzero(keep)]
    k = len(rows_f[0])
    F = np.full((mu.size, k), np.nan)
    G = np.full((mu.size, k), np.nan)
    for i, (f, g) in enumerate(zip(rows_f, rows_g)):
        F[i, :min(k, f.size)] = f[:k]
        G[i, :min(k, g.size)] = g[:k]
    return mu, F, G, labels


def _mu_hi(onsets, mu_max: float, friction: float) -> float:
    """The diagrams' friction range: past the last onset shown and the configured μ, ≤ mu_max."""
    want = max([abs(friction)] + [o.mu_c for o in onsets[:4]]) * 1.25
    return float(min(mu_max, max(want, 0.1)))


def unresolved_note(onsets) -> str:
    """The sentence on the intervals the onset scan (an :class:`~brakegen.stability.Onsets`)
    left unresolved at its budget, with a :class:`~brakegen.errors.ScanWarning` of it; "" when
    it left none."""
    from brakegen.commands._args import unresolved_sentence, warn_unresolved

    if not onsets.unresolved:
        return ""
    warn_unresolved(onsets.unresolved, onsets.evaluations, onsets.max_evals)
    return unresolved_sentence(onsets.unresolved, onsets.evaluations, onsets.max_evals)


def write(brake: Brake, out_dir: Path, shown_dir, params_path, mu_max: float, md: list[str],
          max_evals: int | None = None):
    """Append the Ritz sections to ``md`` and write the figures into ``out_dir``; returns
    (figures, summary lines, params args). ``max_evals``: the stability section's onset scan's
    eigen-solve budget (None: its default); intervals it leaves unresolved are stated there,
    in the summary lines, and warned about (:func:`unresolved_note`)."""
    from brakegen import plots, ritz_analysis as ra
    from brakegen.report import _reproduce

    params_args = [] if params_path is None else ["--params", str(params_path)]
    sys = ra.system(brake)
    modes = ra.natural_modes(brake, sys)
    onsets = ra.onsets(brake, mu_max=mu_max, sys=sys, max_evals=max_evals)
    operating = ra.operating_modes(brake, sys)
    md += _model_lines(brake, sys)
    md += _modes_lines(modes)
    md += _onset_lines(brake, onsets, operating, mu_max, params_args)
    unresolved = unresolved_note(onsets)
    if unresolved:
        md += [f"**Unresolved:** {unresolved}.", ""]
    shape_lines, shape_figures = _onset_shapes(brake, sys, onsets, out_dir)
    md += shape_lines
    lines = [f"Ritz model, n = {sys.n}: {len(modes)} modes below {brake.model.ritz.f_max:g} Hz, "
             f"{len(onsets)} onsets for |mu| <= {mu_max:g}"
             + (f", the first at mu_c = {onsets[0].mu_c:.4f} ({onsets[0].frequency_hz:.0f} Hz, "
                f"{label(onsets[0].content)})" if onsets else "")]
    if unresolved:
        lines.append(f"unresolved: {unresolved}")

    figures = list(shape_figures)
    hi = _mu_hi(onsets, mu_max, brake.model.friction)
    mu, F, G, names = _coupling(brake, sys, hi)
    path = out_dir / "mode_coupling.png"
    first = onsets[0].mu_c if onsets else math.nan
    plots.mode_coupling(path, mu, F, G, mu_critical=first, labels=names,
                        title=f"Mode coupling (Ritz model, n = {sys.n}): every mode below "
                              f"{brake.model.ritz.f_max:g} Hz against friction",
                        focus=True, mu_configured=abs(brake.model.friction) if abs(brake.model.friction) <= hi else None)
    figures.append(path)
    md += ["## 4. Mode-coupling diagram", "",
           f"Frequency and growth rate of every mode below f_max against |μ| from 0 to {hi:g} (zoomed on the "
           "branches that flutter and their partners); dashed: the first μ_c; dotted: the configured μ.", "",
           f"![mode coupling]({path.name})", ""]

    path, sweep_args = _stability_map(brake, out_dir, hi)
    figures.append(path)
    md += ["## 5. Stability map", "",
           f"Largest growth rate of the whole system (below f_max) against friction (0 to {hi:g}) and lining "
           f"modulus (a decade around this brake's {brake.lining.E:.3g} Pa, log scale); the σ = 0 contour is the "
           f"first μ_c as a function of the lining modulus. Reproduce: "
           f"`{_reproduce(['brakegen', 'sweep', *params_args, *sweep_args])}`.", "",
           f"![stability map]({path.name})", ""]

    from brakegen.convergence import report_sections

    section, path, conv_lines = report_sections(brake, out_dir, mu_max, 6, params_args)
    md += section
    figures.append(path)
    lines += conv_lines
    from brakegen.studies.report_section import section as montecarlo_section

    mc_lines, mc_figures = montecarlo_section(brake, out_dir, params_args, mu_max, 8)
    md += mc_lines
    figures += mc_figures
    from brakegen.sensitivity.report_section import section as sensitivity_section

    sens_lines, sens_figures = sensitivity_section(brake, out_dir, params_args, mu_max, 9, ritz_onsets=(sys, onsets))
    md += sens_lines
    figures += sens_figures
    return figures, lines, params_args


def _stability_map(brake: Brake, out_dir: Path, mu_hi: float):
    from brakegen import ritz_sweep, sweep
    from brakegen.commands.sweep import draw_plot

    E = brake.lining.E
    lo, hi = (float(f"{v:.3g}") for v in (E / np.sqrt(10.0), E * np.sqrt(10.0)))
    vary = [f"friction=0:{mu_hi:g}:61", f"lining.E={lo:g}:{hi:g}:21:log"]
    axes = [sweep.parse_vary(v) for v in vary]
    n = sweep.grid_size(axes)
    keep = np.empty(n)
    for chunk in ritz_sweep.run(brake, axes):
        k = chunk.growth_rate.shape[1]
        keep[chunk.start:chunk.start + k] = chunk.growth_rate[0]
    path = out_dir / "stability_map.png"
    draw_plot(path, brake, axes, vary, None, keep, None)
    args = [a for v in vary for a in ("--vary", v)] + ["--out", "stability_map.csv", "--plot", "stability_map.png"]
    return path, args
