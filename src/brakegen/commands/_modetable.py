"""The complex-mode table at the operating point, shared by ``modes`` and ``stability``.

What complex eigenvalue analysis (CEA) prints, per drum order: every mode's frequency (Hz),
growth rate σ (1/s), damping ratio ζ = −σ/|s| and the CEA "effective damping" −2σ/ω (both
negative when the mode grows), whether it grows beyond the stated band, and its content (kinetic
energy shares of drum, leading and trailing shoe).
"""

from __future__ import annotations

CONVENTIONS = (
    "zeta = -sigma/|s| (damping ratio); eff = -2 sigma/omega (CEA 'effective damping'); "
    "'grows': sigma > 5e-8 max(|s|, 0.01 |s|max), |s|max the model's largest"
)


def _num(x):
    return None if x is None else float(x)


def to_json(mu: float, orders) -> dict:
    """``{"mu", "drum_orders": [{"S", "modes": [{frequency_hz, growth_rate, damping_ratio,
    effective_damping, unstable, content}]}]}`` (None for an undefined ratio)."""
    return {
        "mu": mu,
        "drum_orders": [{
            "S": o.S,
            "modes": [{
                "frequency_hz": m.frequency_hz, "growth_rate": m.growth_rate,
                "damping_ratio": _num(m.damping_ratio), "effective_damping": _num(m.effective_damping),
                "unstable": m.unstable,
                "content": {k: m.shares[k] for k in ("drum", "leading", "trailing")},
            } for m in o.modes],
        } for o in orders],
    }


def _ratio(x) -> str:
    return f"{x:+10.2e}" if x is not None else f"{'—':>10}"


def lines(mu: float, orders) -> list[str]:
    """The text table, one line per mode."""
    out = [f"Complex modes at mu = {mu:g} (signed, as in the equations of motion)",
           f"  {CONVENTIONS}",
           f"{'S':>3} {'mode':>4} {'f [Hz]':>10} {'sigma [1/s]':>12} {'zeta':>10} {'eff':>10}  "
           f"{'':5} {'drum':>5} {'leading':>7} {'trailing':>8}"]
    for o in orders:
        for i, m in enumerate(o.modes):
            S = f"{o.S:>3}" if i == 0 else "   "
            out.append(f"{S} {i + 1:>4} {m.frequency_hz:10.2f} {m.growth_rate:12.4g} "
                       f"{_ratio(m.damping_ratio)} {_ratio(m.effective_damping)}  "
                       f"{'grows' if m.unstable else '':5} {m.shares['drum']:5.3f} "
                       f"{m.shares['leading']:7.3f} {m.shares['trailing']:8.3f}")
    return out
