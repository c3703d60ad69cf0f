"""The report section "What raises μ_c": ranked normalised sensitivities per onset, a tornado
chart and one sentence per onset a brake engineer can act on (both bases).

The numbers are :func:`brakegen.sensitivity.onsets.onset_sensitivities` on the default keys —
what ``brakegen sensitivity`` prints. The sentence names the key with the largest effect of
either sign and the change that *raises* μ_c (raising it when (p/μ_c)·dμ_c/dp > 0, lowering it
otherwise), linearised: a relative change of :data:`STEPS` (10 %, else 1 % or 0.1 % — the largest
that moves μ_c by at most :data:`LINEAR` by the linear estimate, so the estimate stays a fair
guide), or for an angle (start, arc: any value, 0° included) a change of 1°, 0.1° or 0.01° likewise.
"""

from __future__ import annotations

from brakegen.sensitivity.onsets import OnsetSensitivity, ParameterSensitivity

#: Relative changes tried for a sentence, largest first; angles: the same in degrees × 10.
STEPS = (0.10, 0.01, 0.001)
#: Largest linearised change of μ_c a sentence states (a fraction of μ_c).
LINEAR = 0.5
#: Keys per onset in the table.
TOP = 5


def _angle(key: str) -> bool:
    return key.endswith(".start") or key.endswith(".arc")


def advice(row: ParameterSensitivity, mu_c: float) -> tuple[str, float, float]:
    """(sentence, change of the key in its file units, predicted relative change of μ_c) for
    the change of ``row.key`` that raises μ_c (module docstring)."""
    up = row.d_mu_c >= 0.0
    if _angle(row.key):
        for step in STEPS:
            deg = 10.0 * step
            effect = abs(row.d_mu_c) * deg / mu_c
            if effect <= LINEAR:
                break
        change = deg if up else -deg
        text = f"move {row.key} by {change:+g}° → μ_c {100 * effect:+.3g} %"
        return text, change, effect
    for step in STEPS:
        effect = abs(row.normalised) * step
        if effect <= LINEAR:
            break
    change = (step if up else -step) * row.value
    verb = "raise" if up else "lower"
    return f"{verb} {row.key} {100 * step:g} % → μ_c {100 * effect:+.3g} %", change, effect


def step_effect(row: ParameterSensitivity, mu_c: float) -> str:
    """The linearised effect of raising ``row.key`` by the largest step of :data:`STEPS` (angles:
    degrees × 10) that moves μ_c by at most :data:`LINEAR` ("+10 %: μ_c +4.1 %",
    "+0.01°: μ_c −12 %"); a key whose value is 0 has no relative step ("(value 0)")."""
    for step in STEPS:
        if _angle(row.key):
            change, effect = f"+{10 * step:g}°", row.d_mu_c * 10.0 * step / mu_c
        elif row.value == 0:
            return "(value 0)"
        else:
            change, effect = f"+{100 * step:g} %", row.normalised * step
        if abs(effect) <= LINEAR:
            break
    return f"{change}: mu_c {100 * effect:+.3g} %"


def _sentence(r: OnsetSensitivity) -> str:
    best = r.sensitivities[0]
    text, _, _ = advice(best, r.mu_c)
    return (f"- **{r.label}** (μ_c = {r.mu_c:.4g} at {r.frequency_hz:.0f} Hz): {text} "
            "(linearised; the key of largest normalised sensitivity).")


def section(brake, out_dir, params_args: list[str], mu_max: float, number: int, ritz_onsets=None
            ) -> tuple[list[str], list]:
    """(markdown lines, figures written) of the section, numbered ``number`` (``ritz_onsets``: as
    for :func:`~brakegen.sensitivity.onsets.onset_sensitivities`)."""
    from brakegen.report import _reproduce
    from brakegen.sensitivity.onsets import onset_sensitivities
    from brakegen.sensitivity.plot import tornado

    results = onset_sensitivities(brake, mu_max=mu_max, ritz_onsets=ritz_onsets)
    command = _reproduce(["brakegen", "sensitivity", *params_args, "--mu-max", repr(float(mu_max))])
    md = [f"## {number}. What raises μ_c", "",
          "For every onset, the normalised sensitivity (p/μ_c)·dμ_c/dp of each parameter key — the percentage "
          "change of μ_c per percent of the parameter, so parameters of different units compare (for a shoe's "
          "start angle, a position, p is the shoe's arc: a shift by 1 % of it); derivatives by "
          "the implicit function theorem on the onset (`brakegen sensitivity --help`). A positive value: raising "
          "the parameter raises μ_c (the brake needs more friction to squeal). Below, the "
          f"{TOP} keys of largest effect per onset and, for each onset, the change that raises its μ_c most "
          "(linearised: good for small changes; recheck a large one with `brakegen stability`). "
          f"Reproduce: `{command}`.", ""]
    shown = [r for r in results if r.sensitivities]
    for r in results:
        if not r.sensitivities:
            md += [f"- **{r.label}** (μ_c = {r.mu_c:.4g} at {r.frequency_hz:.0f} Hz): {r.note}."]
    md += [_sentence(r) for r in shown]
    md += [""]
    if not results:
        md += [f"No onset for |μ| ≤ {mu_max:g}: nothing to raise.", ""]
        return md, []
    md += ["| onset | μ_c | f (Hz) | key | value | (p/μ_c)·dμ_c/dp | dμ_c/dp | df/dp (Hz) |", "|---|---|---|---|---|---|---|---|"]
    for r in shown:
        for k, s in enumerate(r.sensitivities[:TOP]):
            head = f"| {r.label} | {r.mu_c:.4f} | {r.frequency_hz:.1f} |" if k == 0 else "| | | |"
            md.append(f"{head} {s.key} | {s.value:.6g} | {s.normalised:+.4g} | {s.d_mu_c:.4e} | {s.d_frequency_hz:.4e} |")
    md += [""]
    path = out_dir / "sensitivity_tornado.png"
    tornado(path, shown, "What raises μ_c: normalised sensitivities (% of μ_c per % of the parameter)", top=8)
    md += [f"![what raises mu_c]({path.name})", ""]
    return md, [path]
