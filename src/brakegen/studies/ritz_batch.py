"""The whole-brake Ritz model (SPEC §10) for a chunk of designs: parameter rows → onsets.

:func:`evaluate` is the one call per chunk for ``basis = "ritz"`` (same outputs as
:func:`brakegen.studies.paper_batch.evaluate`). Today it loops over the designs: each row
becomes a validated :class:`~brakegen.params.Brake` (:func:`design_brake`) whose system is
assembled by :func:`brakegen.ritz_analysis.system` (Gauss–Legendre quadrature, ~0.8 s for the
77-DOF reference layout) and analysed by :func:`brakegen.ritz_analysis.onsets` and
:func:`~brakegen.ritz_analysis.operating_modes` — exactly what ``brakegen stability`` does for
that file. A batched assembler (generated block kernels) replaces the loop here without
changing anything around it.

Onset families are the mode content at the onset, labelled by its largest kinetic-energy group:
"drum S=<S>", "<shoe> rigid" or "<shoe> flexural" (shoe: leading, trailing).
"""

from __future__ import annotations

import numpy as np


def design_brake(brake, keys, row):
    """The validated brake of one design: ``brake`` with each key set to its value in ``row``."""
    for key, value in zip(keys, row):
        brake = brake.with_value(key, float(value))
    return brake


def family(content: dict) -> str:
    """The label of a mode's largest kinetic-energy group (module docstring)."""
    groups = {f"{s} {part}": content[f"{s}_{part}"] for s in ("leading", "trailing") for part in ("rigid", "flexural")}
    groups.update({f"drum S={S}": v for S, v in content["drum_orders"].items()})
    return max(groups, key=groups.get)


def evaluate(brake, keys, X, mu_max: float = 2.0) -> dict:
    """Onsets and operating point of each design (rows of X); see paper_batch.evaluate. The
    onset columns are as many as the design with the most onsets has (NaN / "" padding)."""
    from brakegen import ritz_analysis
    from brakegen.stability.band import NEUTRAL

    X = np.asarray(X, dtype=float)
    per, growth, freq, unstable = [], [], [], []
    for row in X:
        b = design_brake(brake, keys, row)
        sys = ritz_analysis.system(b)
        per.append(ritz_analysis.onsets(b, mu_max=mu_max, sys=sys))
        modes = ritz_analysis.operating_modes(b, sys)
        top = max(modes, key=lambda m: m.growth_rate) if modes else None
        g = top.growth_rate if top else 0.0
        grows = bool(top and g > NEUTRAL * np.hypot(g, 2 * np.pi * top.frequency_hz))
        growth.append(g)
        unstable.append(grows)
        freq.append(top.frequency_hz if grows else np.nan)
    k = max([len(p) for p in per], default=0)
    n = len(X)
    mu = np.full((n, k), np.nan)
    hz = np.full((n, k), np.nan)
    fam = np.full((n, k), "", dtype="U32")
    for i, ons in enumerate(per):
        for j, o in enumerate(ons):
            mu[i, j], hz[i, j], fam[i, j] = o.mu_c, o.frequency_hz, family(o.content)
    return {"onset_mu": mu, "onset_hz": hz, "onset_family": fam,
            "growth_rate": np.array(growth, dtype=float) + 0.0, "frequency_hz": np.array(freq, dtype=float),
            "unstable": np.array(unstable, dtype=bool)}
