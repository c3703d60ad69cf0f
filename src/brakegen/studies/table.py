"""The per-design table of a study as CSV (written atomically, in row order).

Columns: one per scattered key (named by the key, file units), then ``mu_c`` (the smallest
onset |μ|, empty if none up to μ_max), ``unstable`` (0/1 at the design's own friction),
``growth_rate`` (largest σ there, 1/s), ``frequency_hz`` (of that mode, empty unless it grows),
then for j = 1 … k ``onset<j>_mu_c``, ``onset<j>_frequency_hz``, ``onset<j>_family`` (every
onset; paper model: one per drum order in ``model.drum_orders`` order, family "S=<S>"; Ritz:
sorted by μ_c), and under ``--sampler sobol`` a last column ``design``: "A", "B" or
"AB:<key>" (the Saltelli rows; propensity uses the A rows).
"""

from __future__ import annotations

import numpy as np


def columns(study, results) -> list[str]:
    cols = list(study.keys) + ["mu_c", "unstable", "growth_rate", "frequency_hz"]
    for j in range(results["onset_mu"].shape[1]):
        cols += [f"onset{j + 1}_mu_c", f"onset{j + 1}_frequency_hz", f"onset{j + 1}_family"]
    if study.sampler == "sobol":
        cols.append("design")
    return cols


def _num(a) -> list[str]:
    return ["" if x != x else repr(x) for x in np.asarray(a, dtype=float).tolist()]


def write_csv(path, study, results, block: int = 16384) -> None:
    """The table to ``path`` (atomic: complete or absent)."""
    from brakegen.fileio import atomic_open

    names = ["A", "B"] + [f"AB:{k}" for k in study.keys]
    labels = [str(x) for x in results["family_labels"]] + [""]  # code −1: no onset slot
    with atomic_open(path) as handle:
        handle.write(",".join(columns(study, results)) + "\n")
        total = results["design"].size
        for lo in range(0, total, block):
            sl = slice(lo, min(lo + block, total))
            cells = [_num(results["values"][sl, i]) for i in range(results["values"].shape[1])]
            cells += [_num(results["mu_c"][sl]), [str(int(x)) for x in results["unstable"][sl]],
                      _num(results["growth_rate"][sl]), _num(results["frequency_hz"][sl])]
            for j in range(results["onset_mu"].shape[1]):
                cells += [_num(results["onset_mu"][sl, j]), _num(results["onset_hz"][sl, j]),
                          [labels[c] for c in results["onset_family"][sl, j].tolist()]]
            if study.sampler == "sobol":
                cells.append([names[int(x)] for x in results["design"][sl]])
            handle.write("".join(",".join(row) + "\n" for row in zip(*cells)))
