"""The Ritz model against the independent finite-element reference (issue 8, item 6).

For each brake variant: the μ = 0 frequencies below 10 kHz of the Ritz system (quadrature
assembly, :mod:`brakegen.ritz_quadrature`; drum orders 0…12 extensible, 6 flexural modes per
family + rigid per shoe) against the FE model (:mod:`brakegen.reference.fe`, 3° curved-beam
elements, written separately), and every onset below 10 kHz for 0 ≤ μ ≤ 2 — Ritz by
:func:`brakegen.stability.flutter_onsets`, FE by its own 4001-point grid scan (bisected) on a
modal basis to 80 kHz.

Targets (issue 8): frequencies within 0.3 %, every onset μ_c within 2 % and none missing or
extra, onset frequencies within 0.5 %.

Run: ``PYTHONPATH=. .venv/bin/python bench/ritz_vs_fe.py [VARIANT …]``.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

F_MAX = 10_000.0
MU_MAX = 2.0
PIN = {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}}


def brakes():
    """{name: (brake, supports, friction_at)} of the compared variants."""
    from brakegen import params

    ref = params.reference("paper")
    unequal = (ref.with_value("leading.arc", 110.0).with_value("trailing.arc", 140.0)
               .with_value("trailing.start", 190.0))
    truck = ref
    for key, value in (("drum.braking_radius", 0.2), ("drum.wall", 0.03), ("drum.length", 0.15),
                       ("shoe.radius", 0.2 - 0.008 - 0.012), ("shoe.area", 1.2e-3),
                       ("shoe.inertia", 2.4e-7), ("lining.thickness", 0.008), ("lining.width", 0.15),
                       ("lining.contact_radius", 0.2)):
        truck = truck.with_value(key, value)
    return {
        "reference, free, surface": (ref, None, "surface"),
        "reference, free, neutral": (ref, None, "neutral"),
        "reference, supported, surface": (ref, {"leading": PIN, "trailing": PIN}, "surface"),
        "unequal shoes, free, surface": (unequal, None, "surface"),
        "truck, free, surface": (truck, None, "surface"),
    }


def ritz(brake, supports, friction_at, orders=12, modes=6):
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    layout = DofLayout.ritz(drum_orders=range(0, orders + 1),
                            shoe_modes={"symmetric": modes, "antisymmetric": modes, "rigid": True})
    return assemble(brake, layout, friction_at=friction_at, supports=supports)


def ritz_results(system):
    import scipy.linalg as sl

    from brakegen.stability import flutter_onsets

    w2 = sl.eigh(system.K0, system.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    ons = flutter_onsets(system.M, system.K0, system.K1, p_max=MU_MAX, f_max_hz=F_MAX)
    return f[f < F_MAX], [(o.p, o.frequency_hz) for o in ons]


def fe_results(brake, supports, friction_at):
    from brakegen.reference import fe

    fm = fe.model(brake, friction_at=friction_at, supports=supports)
    f = fe.natural_frequencies_hz(fm, f_max_hz=F_MAX)
    ons = fe.onsets(fm, MU_MAX, f_max_hz=80e3, n_grid=4001)  # 801 points miss a window (supported)
    return f, [(o.mu_c, o.frequency_hz) for o in ons if o.frequency_hz < F_MAX]


def compare(name, brake, supports, friction_at):
    t0 = time.perf_counter()
    system = ritz(brake, supports, friction_at)
    fr, onr = ritz_results(system)
    t1 = time.perf_counter()
    ff, onf = fe_results(brake, supports, friction_at)
    t2 = time.perf_counter()
    # rigid rotations of free shoes are exact zeros in both: compare the modes above 1 Hz
    fr, ff = fr[fr > 1.0], ff[ff > 1.0]
    n = min(len(fr), len(ff))
    df = np.max(np.abs(fr[:n] - ff[:n]) / ff[:n]) if n else 0.0
    out = {"name": name, "n_ritz": system.layout.size, "freqs": (len(fr), len(ff)), "max_df": df,
           "onsets": (onr, onf), "t": (t1 - t0, t2 - t1)}
    if len(onr) == len(onf):
        out["max_dmu"] = max((abs(a[0] - b[0]) / b[0] for a, b in zip(onr, onf)), default=0.0)
        out["max_dhz"] = max((abs(a[1] - b[1]) / b[1] for a, b in zip(onr, onf)), default=0.0)
    return out


def main(names=()):
    variants = brakes()
    for name in names or variants:
        r = compare(name, *variants[name])
        print(f"{name}: Ritz n = {r['n_ritz']} ({r['t'][0]:.1f} s), FE ({r['t'][1]:.1f} s)")
        print(f"  modes < 10 kHz: Ritz {r['freqs'][0]}, FE {r['freqs'][1]}; max |Δf|/f = {100 * r['max_df']:.3f} %")
        onr, onf = r["onsets"]
        print(f"  onsets < 10 kHz: Ritz {len(onr)}, FE {len(onf)}"
              + (f"; max |Δμ_c|/μ_c = {100 * r['max_dmu']:.2f} %, max |Δf|/f = {100 * r['max_dhz']:.3f} %"
                 if "max_dmu" in r else " — DIFFERENT COUNTS"))
        for a, b in zip(onr + [None] * (len(onf) - len(onr)), onf + [None] * (len(onr) - len(onf))):
            fa = f"{a[0]:.5f} @ {a[1]:8.1f} Hz" if a else "—"
            fb = f"{b[0]:.5f} @ {b[1]:8.1f} Hz" if b else "—"
            print(f"    Ritz {fa:>24}   FE {fb:>24}")


if __name__ == "__main__":
    main(sys.argv[1:])
