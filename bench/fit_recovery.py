"""How often ``brakegen fit`` recovers the parameters its data were made from — the local fit
from the file's values against the search from quasi-random starts (``fit.fit(…, starts=…)``).

Cases: exact μ = 0 frequencies (the lowest 10; with ``labelled``, each row also gives its mode's
drum order, as a user of the paper basis can) of the brake with one or two keys of lining.E,
drum.E, shoe.E, lining.thickness (log-uniform ×⅓ … 3), leading.arc, trailing.arc (±10°) and, on
the Ritz basis, trailing.start (±12°) drawn from numpy.random.default_rng(SEED), fitted from
the file's values within those ranges. lining.E with lining.thickness is left out (only E/t
enters: not identifiable). Recovered: every fitted value within 1e-6 of the one the data were
made from — the truth is the drawn value, not another fit.

Brakes: ``paper`` the embedded reference brake on the paper basis; ``ritz`` the reference Ritz
brake on drum orders 0…4 and 2 shoe modes per family (tests/test_sensitivity_ritz.py's small).

Run: PYTHONPATH=. .venv/bin/python bench/fit_recovery.py paper|ritz N SEED [labelled] [STARTS/LOCAL …]
(default configurations 0/0 and the fit's defaults; recorded in docs/measurements.md: paper 40 1,
paper 40 1 labelled, ritz 30 2).
"""

from __future__ import annotations

import re
import sys
import time

import numpy as np

from brakegen import params
from brakegen.errors import InputError
from brakegen.sensitivity import fit

LOG_KEYS = ("lining.E", "drum.E", "shoe.E", "lining.thickness")
ANGLE_KEYS = {"leading.arc": 10.0, "trailing.arc": 10.0, "trailing.start": 12.0}


def brake_of(basis: str):
    if basis == "paper":
        return params.reference("paper")
    text = params.reference_text().replace("drum_max_order = 12", "drum_max_order = 4")
    text = re.sub(r"shoe_modes\s*=\s*\{[^}]*\}", "shoe_modes = { symmetric = 2, antisymmetric = 2, rigid = true }", text)
    return params.loads(text)


def cases(brake, basis: str, n: int, seed: int, labelled: bool = False):
    """[(keys, --free spec, the brake the data were made from, Measured)] of ``n`` cases."""
    rng = np.random.default_rng(seed)
    keys_all = list(LOG_KEYS) + [k for k in ANGLE_KEYS if basis == "ritz" or k != "trailing.start"]
    out = []
    while len(out) < n:
        keys = list(rng.choice(keys_all, int(rng.integers(1, 3)), replace=False))
        if set(keys) == {"lining.E", "lining.thickness"}:
            continue
        spec, truth = [], brake
        for k in keys:
            v = float(brake.value(k))
            if k in LOG_KEYS:
                lo, hi = v / 3, v * 3
                value = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
            else:
                lo, hi = v - ANGLE_KEYS[k], v + ANGLE_KEYS[k]
                value = float(rng.uniform(lo, hi))
            spec.append(f"{k}={lo!r}:{hi!r}")
            truth = truth.with_value(k, value)
        try:
            labels, f, _ = fit.model_frequencies(truth, [])
        except InputError:  # the drawn arcs overlap the shoes
            continue
        rows = np.argsort(f, kind="stable")[:10]
        orders = [labels[i][0] if labelled else None for i in rows]
        out.append((keys, ",".join(spec), truth, fit.Measured(f[rows], np.ones(len(rows)), orders, [""] * len(rows))))
    return out


def main(argv):
    basis, n, seed, rest = argv[0], int(argv[1]), int(argv[2]), argv[3:]
    labelled = bool(rest) and rest[0] == "labelled"
    configs = [tuple(int(x) for x in c.split("/")) for c in rest[labelled:]] or [(0, 0), (fit.STARTS, fit.LOCAL_STARTS)]
    brake = brake_of(basis)
    drawn = cases(brake, basis, n, seed, labelled)
    for starts, local in configs:
        t0, ok, missed = time.perf_counter(), 0, []
        for keys, spec, truth, measured in drawn:
            r = fit.fit(brake, measured, fit.parse_free(spec, brake), starts=starts, local_starts=local)
            good = all(abs(v - truth.value(k)) <= 1e-6 * abs(truth.value(k)) for k, v in zip(keys, r.values))
            ok += good
            if not good:
                rms = float(np.sqrt(np.mean((r.model_hz / measured.frequency_hz - 1) ** 2)))
                missed.append(f"    {spec}: {[round(float(truth.value(k)), 6) for k in keys]} -> "
                              f"{[round(float(v), 6) for v in r.values]} (rms {rms:.2e})")
        print(f"{basis}{' labelled' if labelled else ''} (seed {seed}), starts {starts}, probes {local}: {ok} of {len(drawn)} recovered, "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        print("\n".join(missed))


if __name__ == "__main__":
    main(sys.argv[1:])
