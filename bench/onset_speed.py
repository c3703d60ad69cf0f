"""All onsets 0 ≤ μ ≤ 2 of the 77-DOF reference Ritz brake: tracking solver vs the dense scan.

The system: the reference brake, free shoes, friction at the lining surface, drum orders 0…12
and 6 flexural modes per family + rigid per shoe (:func:`bench.ritz_vs_fe.ritz`, quadrature
assembly; 77 coordinates, 75 after the two free rotations are condensed out). Both solvers of
:mod:`brakegen.stability.solvers` list every onset on it — "tracking" (the one callers use) and
"dense" (2001-point state-space ``eigvals`` grid, bisected: the baseline a user would otherwise
write) — over the whole spectrum (to ~280 kHz: the unconverged top of the basis included) and
in the 10 kHz band (the dense scan computes all and keeps those below; the tracking solver
resolves only the branches near the band), and in the band again with every component damped
at ζ = 1 % in its own modes (the state-space problem of size 2n for both solvers). Medians of repeated runs (wall and CPU time: the
machine is shared), the ratio, and the largest |Δμ_c| and |Δf| over the onsets, matched in order.

Issue 8's target: all onsets for 0 ≤ μ ≤ 2 ≥ 10× faster than the dense scan, at the same onsets
(|Δμ_c| ≤ 1e-6).

Run alone: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python bench/onset_speed.py [REPEAT]``
(default 3 dense runs, 5 tracking runs); ``make bench`` runs it too.
"""

from __future__ import annotations

import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

MU_MAX = 2.0
F_MAX = 10_000.0
MU_TOL = 1e-6
DAMPING = 0.01  # the damped case's modal damping ratio, every component


def system():
    from brakegen import params
    from ritz_vs_fe import ritz

    return ritz(params.reference("paper"), None, "surface")


def timed(fn, repeat):
    """(median wall s, median CPU s, last result) over ``repeat`` runs."""
    wall, cpu, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu), out


def damped(sys_):
    """``sys_`` with modal damping ζ = DAMPING per component (drum, each shoe; in the
    components' own modes, as ``[model.damping]`` gives it): the state-space 2n problem."""
    import dataclasses

    import numpy as np

    from brakegen.stability import block_damping

    groups = [np.array([i for i, d in enumerate(sys_.layout) if d.component == c], dtype=int)
              for c in ("drum", "leading", "trailing")]
    C = block_damping(sys_.M, sys_.K + sys_.K_sup, groups, [DAMPING] * 3)
    return dataclasses.replace(sys_, C=C)


def compare(sys_, f_max_hz, repeat_dense, repeat_tracking):
    from brakegen.stability import solvers

    args = (sys_.M, sys_.K0, sys_.K1, sys_.C)
    runs = {}
    for name, rep in (("dense", repeat_dense), ("tracking", repeat_tracking)):
        s = solvers.get(name)
        runs[name] = timed(lambda: s.onsets(*args, p_max=MU_MAX, f_max_hz=f_max_hz), rep)
    dense, track = runs["dense"][2], runs["tracking"][2]
    same = len(dense) == len(track)
    dmu = max((abs(a.p - b.p) for a, b in zip(track, dense)), default=0.0) if same else float("nan")
    dhz = max((abs(a.frequency_hz - b.frequency_hz) for a, b in zip(track, dense)), default=0.0) \
        if same else float("nan")
    return runs, len(track), len(dense), dmu, dhz


def main(repeat: int = 3) -> None:
    sys_ = system()
    print(f"reference Ritz brake: {sys_.layout.size} DOF, 0 <= mu <= {MU_MAX:g}")
    band = f"onsets < {F_MAX / 1e3:g} kHz"
    for label, f_max, case in (("all onsets", None, sys_), (band, F_MAX, sys_),
                               (f"damped (zeta = {DAMPING:g}), {band}", F_MAX, damped(sys_))):
        runs, nt, nd, dmu, dhz = compare(case, f_max, repeat, max(repeat, 5))
        (dw, dc, _), (tw, tc, track) = runs["dense"], runs["tracking"]
        evals = max((o.evaluations for o in track), default=0)
        print(f"  {label}: tracking {nt}, dense {nd} onsets; max |d mu_c| = {dmu:.1e} "
              f"({'ok' if dmu <= MU_TOL else 'ABOVE'} {MU_TOL:g}), max |df| = {dhz:.1e} Hz")
        print(f"    dense 2001-point scan      {dw:8.2f} s wall {dc:8.2f} s CPU")
        print(f"    tracking ({evals:4d} solves)     {tw:8.2f} s wall {tc:8.2f} s CPU   "
              f"{dw / tw:6.1f}x wall {dc / tc:6.1f}x CPU")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
