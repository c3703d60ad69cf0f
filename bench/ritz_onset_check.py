"""Onsets on random Ritz brakes: the tracking solver against the dense brute-force scan.

Brakes are drawn around the embedded (Ritz) reference brake: arcs, starts, drum and lining
moduli, lining thickness, the basis (drum orders 0…5–9, 3–7 flexural modes per family, rigid
shoe motion, the supports of the embedded file), the drum's extensibility and where friction
acts; two thirds damped (ζ 0…0.03 per component). For each brake every onset below 10 kHz for
0 ≤ μ ≤ 1 from the tracking solver (``solvers.get("tracking")``, what ``brakegen stability``
uses) is compared with the dense scan (``solvers.get("dense")``: 2001 state-space ``eigvals``,
bisected): the same number of onsets, μ_c within 1e-6, frequency within 0.1 Hz.

A disagreement is then judged by a third computation, the mass-normalised eigenvalues of the
tracking solver's ``_Problem`` (balanced: σ to ~ε|s|, where the dense scan's unbalanced
state-space σ carries ~ε‖S‖ ≈ 1e-7|s| on a Ritz basis whose top is at ~1 MHz): at
p·(1 ∓ 1e-7) around each solver's onset, whether the branch at that frequency is growing below
and above. A damped crossing this slow (dσ/dμ small) is placed by the dense scan where σ
clears its own round-off, past where σ = 0 up to the noise level its bisection counts from (:func:`_dense_noise`:
6.8e-6 … 2.6e-4 in μ measured); such a case is counted as "dense resolution",
not as an error of either.

Run alone: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/ritz_onset_check.py
[N] [SEED]`` (default 40 brakes, seed 8; ~5 s per brake).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

MU_MAX = 1.0
F_MAX = 1e4
MU_TOL = 1e-6
HZ_TOL = 0.1


def draw(rng: np.random.Generator):
    """One random Ritz brake (a validated :class:`~brakegen.params.Brake`)."""
    from brakegen import params

    order = int(rng.integers(5, 10))
    modes = {"symmetric": int(rng.integers(3, 8)), "antisymmetric": int(rng.integers(3, 8))}
    text = params.reference_text_with(drum_max_order=order, shoe_modes=modes,
                                      friction_at=str(rng.choice(["surface", "neutral"])),
                                      drum=str(rng.choice(["extensible", "inextensible"])))
    b = params.loads(text, "<random Ritz brake>")
    lead_arc, trail_arc = rng.uniform(100.0, 140.0, 2)
    lead_start = rng.uniform(0.0, 20.0)
    damped = rng.uniform() > 1 / 3
    values = {
        "leading.arc": lead_arc, "leading.start": lead_start, "trailing.arc": trail_arc,
        "trailing.start": rng.uniform(max(180.0, lead_start + lead_arc), 200.0),
        "drum.E": rng.uniform(90e9, 130e9),
        "lining.E": float(np.exp(rng.uniform(np.log(1e8), np.log(1e9)))),
        "lining.thickness": rng.uniform(3e-3, 8e-3),
    }
    for part in ("drum", "leading", "trailing"):
        values[f"model.damping.{part}"] = float(rng.uniform(0.0, 0.03)) if damped else 0.0
    for key, value in values.items():
        b = b.with_value(key, value)
    return b


def _growing_near(prob, p: float, hz: float) -> bool:
    """Whether a mode within 0.5 Hz of ``hz`` grows at p (balanced eigenvalues, σ > 0)."""
    s = prob.s_of(prob.vals(p))
    near = np.abs(np.abs(s.imag) / (2 * np.pi) - hz) < 0.5
    return bool(np.any(s.real[near] > 0))


def _sigma_near(prob, p: float, hz: float) -> float:
    """The largest σ of the modes within 0.5 Hz of ``hz`` at p (balanced eigenvalues)."""
    s = prob.s_of(prob.vals(p))
    near = np.abs(np.abs(s.imag) / (2 * np.pi) - hz) < 0.5
    return float(np.max(s.real[near])) if near.any() else -math.inf


def _dense_noise(sys_, p: float, n_grid: int = 2001) -> float:
    """The σ level the dense scan's bisection counts as growing in the grid cell holding p
    (stability.dense._bisect: 10 × the largest |σ| of the modes with |g| ≤ NEUTRAL at the
    cell's left end, + 1e-13·max|s|)."""
    from brakegen.stability.band import NEUTRAL, normalised_growth
    from brakegen.stability.dense import _eigs

    grid = np.linspace(0.0, MU_MAX, n_grid)
    lo = float(grid[max(int(np.searchsorted(grid, p)) - 1, 0)])
    s = _eigs(sys_.M, sys_.K0, sys_.K1, sys_.C, lo)[0]
    neutral = np.abs(normalised_growth(s)) <= NEUTRAL
    return 10 * float(np.max(np.abs(s.real[neutral]), initial=0.0)) + 1e-13 * float(np.abs(s).max())


def judge(sys_, got, ref) -> str:
    """"agree", "dense resolution" (a slow damped crossing, see the module) or "DISAGREE"."""
    from brakegen.stability.onset import _Problem

    def same(a, b):
        return abs(a.p - b.p) <= MU_TOL * max(1.0, b.p) and abs(a.frequency_hz - b.frequency_hz) < HZ_TOL

    if len(got) == len(ref) and all(same(a, b) for a, b in zip(got, ref)):
        return "agree"
    if len(got) != len(ref) or sys_.C is None:
        return "DISAGREE"
    prob = _Problem(sys_.M, sys_.K0, sys_.K1, sys_.C)
    for a, b in zip(got, ref):
        if same(a, b):
            continue
        if abs(a.frequency_hz - b.frequency_hz) > 1.0:
            return "DISAGREE"
        # the tracking's p is where that branch's σ changes sign, and the dense p lies past it
        lo, hi = a.p * (1 - 1e-7), a.p * (1 + 1e-7)
        if _growing_near(prob, lo, a.frequency_hz) or not _growing_near(prob, hi, a.frequency_hz) or b.p < a.p:
            return "DISAGREE"
        # by no more than the dense scan resolves: its bisection counts σ above a noise level
        # taken at its grid point before (10 × the largest |σ| of the modes neutral by the band
        # there, stability.dense._bisect) — which holds the crossing mode itself when that
        # point lies within the band of the crossing; the dense p is where the branch's
        # balanced σ reaches that level. (A fixed cap of 1e-4 in p was here: seed 23's brake
        # 32, dσ/dμ = 123 1/s at 7638 Hz, 2.6e-4 late — mpmath at 30 digits: σ = −3e-11 1/s at
        # the tracking's p —, and seed 24's brakes 14 and 27, 4.3e-5 and 1.8e-5 late.)
        if _sigma_near(prob, b.p, a.frequency_hz) > 1.5 * _dense_noise(sys_, b.p):
            return "DISAGREE"
    return "dense resolution"


def main(n: int = 40, seed: int = 8) -> int:
    from brakegen import ritz_analysis
    from brakegen.stability import solvers

    rng = np.random.default_rng(seed)
    tally = {"agree": 0, "dense resolution": 0, "DISAGREE": 0}
    onsets, t_track, t_dense = 0, [], []
    for i in range(n):
        sys_ = ritz_analysis.system(draw(rng))
        t0 = time.process_time()
        got = solvers.get("tracking").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=MU_MAX, f_max_hz=F_MAX)
        t1 = time.process_time()
        ref = solvers.get("dense").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=MU_MAX, f_max_hz=F_MAX)
        t2 = time.process_time()
        t_track.append(t1 - t0)
        t_dense.append(t2 - t1)
        verdict = judge(sys_, got, ref)
        tally[verdict] += 1
        onsets += len(ref)
        if verdict != "agree":
            print(f"  brake {i} (n = {sys_.M.shape[0]}, {'damped' if sys_.C is not None else 'undamped'}): {verdict}\n"
                  f"    tracking {[(round(o.p, 7), round(o.frequency_hz, 1)) for o in got]}\n"
                  f"    dense    {[(round(o.p, 7), round(o.frequency_hz, 1)) for o in ref]}", flush=True)
    print(f"{n} random Ritz brakes (seed {seed}), {onsets} onsets below {F_MAX:.0f} Hz for 0 <= mu <= {MU_MAX}: "
          + ", ".join(f"{k} {v}" for k, v in tally.items()))
    print(f"  CPU per brake, medians: tracking {np.median(t_track):.2f} s, dense scan {np.median(t_dense):.2f} s "
          f"({np.median(np.array(t_dense) / np.array(t_track)):.1f}x)")
    return 1 if tally["DISAGREE"] else 0


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    sys.exit(main(*args))
