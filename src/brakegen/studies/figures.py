"""The figure of a Monte-Carlo study, drawn from its JSON summary (brakegen.plots conventions:
a matplotlib Figure without pyplot, rendered in memory, written atomically; .png/.svg/.pdf).

Three panels: squeal propensity per 1/3-octave band with its 95 % interval; the μ_c histograms
per onset family (counts of onsets: a Ritz design may have two of one content); the importance
of each key (Spearman rank correlation with the squeal verdict — with the smallest μ_c instead
when the verdict is the same for every design — over the shaded band a correlation of N
independent designs stays within by chance, ±1.96/√(N − 1), and the first-order Sobol' index
under ``--sampler sobol``).
"""

from __future__ import annotations

import numpy as np


def study_figure(path, summary: dict, title: str | None = None):
    """Write the three-panel figure of ``summary`` (:func:`brakegen.studies.summary.summarise`)."""
    from brakegen import plots

    target = plots._check_path(path)
    with plots._style():
        fig = plots._new_figure(12.0, 4.2)
        ax_b, ax_h, ax_i = fig.subplots(1, 3)
        bands = summary["bands"]
        if bands:
            x = np.arange(len(bands))
            p = np.array([b["propensity"] for b in bands])
            lo = np.array([b["ci95"][0] for b in bands])
            hi = np.array([b["ci95"][1] for b in bands])
            ax_b.bar(x, 100 * p, color="tab:red", alpha=0.8)
            ax_b.errorbar(x, 100 * p, yerr=100 * np.vstack([p - lo, hi - p]), fmt="none", ecolor="k", capsize=3)
            ax_b.set_xticks(x, [f"{b['center_hz'] / 1000:.3g}" for b in bands], rotation=45)
        else:
            ax_b.text(0.5, 0.5, "no unstable design", ha="center", va="center", transform=ax_b.transAxes)
        ax_b.set_xlabel("1/3-octave band centre (kHz)")
        ax_b.set_ylabel("designs squealing in the band (%)")
        lo, hi = summary["ci95"]
        ax_b.set_title(f"propensity {100 * summary['propensity']:.1f} % "
                       f"[{100 * lo:.1f}, {100 * hi:.1f}] of {summary['samples']}")
        for fam in summary["families"]:
            edges = np.array(fam["histogram"]["edges"])
            ax_h.stairs(fam["histogram"]["counts"], edges, label=f"{fam['family']} ({fam['onsets']})")  # counts: onsets
        ax_h.set_xlabel("critical friction μ_c (|μ| at the onset)")
        # (onsets, not designs: a Ritz design may have two onsets of one content)
        ax_h.set_ylabel("onsets")
        ax_h.set_title("μ_c per onset family")
        if summary["families"]:
            ax_h.legend(fontsize="small")
        imp = summary["importance"]
        y = np.arange(len(imp))
        # a constant verdict (every design squeals, or none does) has no rank correlation with
        # the keys; their correlation with the smallest onset μ_c still ranks them
        constant = all(r["rank_correlation"] is None for r in imp)
        field, what = ("rank_correlation_mu_c", "Spearman ρ with μ_c") if constant \
            else ("rank_correlation", "Spearman ρ with squeal")
        rho = np.array([np.nan if r[field] is None else r[field] for r in imp])
        sob = [r["sobol_first"] for r in imp]
        has_sobol = any(v is not None for v in sob)
        h = 0.4 if has_sobol else 0.8
        ax_i.barh(y + (h / 2 if has_sobol else 0), np.nan_to_num(rho), height=h, label=what)
        if has_sobol:
            ax_i.barh(y - h / 2, [0.0 if v is None else v for v in sob], height=h, label="first-order Sobol' index")
        ax_i.set_yticks(y, [r["key"] for r in imp])
        ax_i.axvline(0.0, color="k", lw=0.8)
        ax_i.set_xlabel("rank correlation with μ_c (every design the same verdict)" if constant
                        else "importance for the squeal verdict (dimensionless)")
        ax_i.set_title("what drives instability")
        # a free strip above the bars for the legend (it covered the top bar)
        ax_i.set_ylim(-0.6, len(imp) + 0.4)
        # Spearman's ρ of N independent designs is within ±1.96/√(N − 1) of 0 by chance (95 %):
        # shaded, so that a bar inside it is not read as a driver (a PolyCollection, no bar)
        if summary["samples"] > 1:
            c = 1.96 / np.sqrt(summary["samples"] - 1)
            ax_i.fill_betweenx([-0.6, len(imp) + 0.4], -c, c, color="0.85", zorder=0,
                               label=f"|ρ| within chance (95 %, N = {summary['samples']})")
        ax_i.legend(fontsize="small", loc="upper center")
        if title:
            fig.suptitle(title)
        return plots._write_figure(fig, target)
