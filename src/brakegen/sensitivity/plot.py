"""The tornado chart of ``brakegen sensitivity --plot``: normalised sensitivities per onset."""

from __future__ import annotations

from brakegen.sensitivity.onsets import OnsetSensitivity


def tornado(path, results: list[OnsetSensitivity], title: str, top: int = 12):
    """One panel per onset: horizontal bars of each key's normalised sensitivity
    (p/μ_c)·dμ_c/dp — the change of μ_c (%) per 1 % of the key (a start angle: per shift by 1 %
    of its shoe's arc), a derivative: not the effect of a 10 % change, which for a sensitive
    onset the linearisation does not reach — the largest |effect| on top. Written atomically."""
    from brakegen import plots

    target = plots._check_path(path)
    panels = [r for r in results if r.sensitivities]
    n = max(len(panels), 1)
    rows = min(top, max((len(r.sensitivities) for r in panels), default=1))
    with plots._style():
        fig = plots._new_figure(6.4, 0.9 + n * (0.28 * rows + 0.8))
        axes = fig.subplots(n, 1, squeeze=False)[:, 0]
        for ax, r in zip(axes, panels):
            shown = r.sensitivities[:top][::-1]
            effect = [s.normalised for s in shown]
            colours = ["tab:green" if e > 0 else "tab:red" for e in effect]
            ax.barh(range(len(shown)), effect, color=colours)
            ax.set_yticks(range(len(shown)), [s.key for s in shown])
            ax.axvline(0.0, color="black", linewidth=0.8)
            ax.set_title(f"{r.label}: μ_c = {r.mu_c:.4g} at {r.frequency_hz:.1f} Hz", fontsize="medium")
            ax.set_xlabel("change of μ_c (%) per 1 % of the parameter (start: of its shoe's arc)")
        if not panels:
            axes[0].text(0.5, 0.5, "no onset with sensitivities", ha="center", va="center")
            axes[0].set_axis_off()
        fig.suptitle(title)
        return plots._write_figure(fig, target)
