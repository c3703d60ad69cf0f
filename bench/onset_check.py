"""Onsets on random brakes: ``brakegen stability`` against the dense brute-force scan.

Brakes are drawn from plausible ranges around the reference brake (arcs, starts, moduli, lining
modulus and thickness, modal damping 0…0.05 per component — a third of the brakes undamped —,
shoe mode order 1…5, both fields and both families). For every drum order of every brake the
onset that ``brakegen stability`` reports (:func:`brakegen.analysis.critical_friction`, the
adaptive :func:`~brakegen.stability.flutter_onset`) is compared with
:func:`~brakegen.stability.dense.dense_onset` (a 2001-point state-space ``eigvals`` scan of
0 ≤ μ ≤ 2, bisected): the same orders unstable, μ_c within 1e-6, onset frequency within 0.1 Hz.

A μ_c difference above 1e-6 on a damped order is then judged by a third computation, the
state-space eigenvalues in mpmath at 30 digits (:func:`dense_resolution`): when σ of the onset's
branch changes sign across the solver's μ_c(1 ∓ 1e-7) and the dense onset lies past it by no
more than the dense scan resolves (its bisection counts σ above 10 × the largest |σ| of the
modes neutral by the band at its grid point before — the crossing mode itself when that point
lies within its band: seed 2028's brakes 2 and 8, S = 5, 3.6e-5 and 2.8e-4 late, σ = 2e-12 and
−2e-12 1/s at the solver's μ_c), the case is counted as "dense resolution", not as an error of
either.

Run alone: ``PYTHONPATH=. .venv/bin/python bench/onset_check.py [N] [SEED]`` (default 200
brakes, seed 2026); ``make bench`` runs it too. ``tests/test_onset_random_brakes.py`` runs a
smaller draw with a fixed seed.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

MU_MAX = 2.0
MU_TOL = 1e-6
HZ_TOL = 0.1


def draw(rng: np.random.Generator):
    """One random plausible brake (a validated :class:`~brakegen.params.Brake`)."""
    from brakegen import params

    b = params.reference("paper")
    lead_arc, trail_arc = rng.uniform(90.0, 150.0, 2)
    lead_start = rng.uniform(0.0, 20.0)
    damped = rng.uniform() > 1 / 3
    values = {
        "leading.arc": lead_arc,
        "leading.start": lead_start,
        "trailing.arc": trail_arc,
        "trailing.start": rng.uniform(max(180.0, lead_start + lead_arc), 200.0),
        "drum.E": rng.uniform(90e9, 130e9),
        "shoe.E": rng.uniform(190e9, 215e9),
        "lining.E": float(np.exp(rng.uniform(np.log(1e8), np.log(1e9)))),
        "lining.thickness": rng.uniform(3e-3, 8e-3),
        "model.order": int(rng.integers(1, 6)),
        "model.field": str(rng.choice(["radial", "paper"])),
        "model.family": str(rng.choice(["symmetric", "antisymmetric"])),
    }
    for part in ("drum", "leading", "trailing"):
        values[f"model.damping.{part}"] = float(rng.uniform(0.0, 0.05)) if damped else 0.0
    for key, value in values.items():
        b = b.with_value(key, value)
    return b


@dataclass
class Counts:
    brakes: int = 0
    orders: int = 0
    unstable_solver: int = 0
    unstable_dense: int = 0
    set_mismatch: int = 0
    mu_mismatch: int = 0
    hz_mismatch: int = 0
    dense_resolution: int = 0
    max_mu_diff: float = 0.0
    max_hz_diff: float = 0.0
    solver_s: float = 0.0
    dense_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.set_mismatch == self.mu_mismatch == self.hz_mismatch == 0


def compare(brakes, failures: list | None = None) -> Counts:
    """Solver against dense scan on every drum order of every brake; ``failures`` collects
    (brake index, S, solver onset, dense onset) of each disagreement."""
    from brakegen import analysis
    from brakegen.assembly import assemble
    from brakegen.stability.dense import dense_onset

    c = Counts()
    for ib, brake in enumerate(brakes):
        c.brakes += 1
        t0 = time.perf_counter()
        onsets = analysis.critical_friction(brake, mu_max=MU_MAX)
        c.solver_s += time.perf_counter() - t0
        sign = brake.model.friction_direction
        for model, onset in zip(assemble(brake), onsets):
            c.orders += 1
            t0 = time.perf_counter()
            ref = dense_onset(model.M, model.lining_stiffness, sign * model.friction_stiffness,
                              model.C, p_max=MU_MAX)
            c.dense_s += time.perf_counter() - t0
            got = onset.mu_critical
            c.unstable_solver += got is not None
            c.unstable_dense += ref is not None
            bad = None
            if (got is None) != (ref is None):
                c.set_mismatch += 1
                bad = "set"
            elif got is not None:
                dmu = abs(got - ref.p)
                dhz = abs(onset.frequency_hz - ref.frequency_hz)
                c.max_mu_diff = max(c.max_mu_diff, dmu)
                c.max_hz_diff = max(c.max_hz_diff, dhz)
                if dmu > MU_TOL and dense_resolution(model.M, model.lining_stiffness,
                                                     sign * model.friction_stiffness, model.C, onset, ref):
                    c.dense_resolution += 1
                elif dmu > MU_TOL:
                    c.mu_mismatch += 1
                    bad = "mu"
                elif dhz > HZ_TOL:
                    c.hz_mismatch += 1
                    bad = "hz"
            if bad and failures is not None:
                failures.append((ib, model.S, bad, onset, ref))
    return c


def _mp_state_eigs(M, K0, K1, C, p: float, dps: int = 30) -> np.ndarray:
    """Eigenvalues s (1/s) of [[0, I], [−M⁻¹K, −M⁻¹C]], K = K0 + p·K1, in mpmath at ``dps``
    digits (independent of brakegen's solvers and of LAPACK)."""
    import mpmath as mp

    with mp.workdps(dps):
        n = M.shape[0]
        Mi = mp.inverse(mp.matrix(M.tolist()))
        MK = Mi * (mp.matrix(K0.tolist()) + mp.mpf(p) * mp.matrix(K1.tolist()))
        MC = Mi * mp.matrix(C.tolist())
        A = mp.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(n):
                A[n + i, j], A[n + i, n + j] = -MK[i, j], -MC[i, j]
        return np.array([complex(e) for e in mp.eig(A, left=False, right=False)])


def dense_resolution(M, K0, K1, C, onset, ref) -> bool:
    """Whether a μ_c difference is the dense scan's resolution (module docstring): damped, the
    same frequency, the dense onset later; mpmath's σ of the branch nearest the onset frequency
    ≤ 0 at μ_c(1 − 1e-7) and > 0 at μ_c(1 + 1e-7), and at the dense onset no more than 1.5 × the
    noise level the dense bisection counts from."""
    from brakegen.stability.band import NEUTRAL, normalised_growth
    from brakegen.stability.dense import _eigs

    mu = onset.mu_critical
    if C is None or not np.any(C) or ref.p <= mu or abs(onset.frequency_hz - ref.frequency_hz) > HZ_TOL:
        return False

    def sigma(p):
        s = _mp_state_eigs(M, K0, K1, C, p)
        up = s[s.imag >= 0]
        return float(up[int(np.argmin(np.abs(up - 2j * np.pi * onset.frequency_hz)))].real)

    if not sigma(mu * (1 - 1e-7)) <= 0 < sigma(mu * (1 + 1e-7)):
        return False
    grid = np.linspace(0.0, MU_MAX, 2001)
    lo = float(grid[max(int(np.searchsorted(grid, ref.p)) - 1, 0)])
    s = _eigs(M, K0, K1, C, lo)[0]
    neutral = np.abs(normalised_growth(s)) <= NEUTRAL
    noise = 10 * float(np.max(np.abs(s.real[neutral]), initial=0.0)) + 1e-13 * float(np.abs(s).max())
    return sigma(ref.p) <= 1.5 * noise


def main(n: int = 200, seed: int = 2026) -> Counts:
    rng = np.random.default_rng(seed)
    brakes = [draw(rng) for _ in range(n)]
    failures: list = []
    c = compare(brakes, failures)
    print(f"{c.brakes} random brakes (seed {seed}), {c.orders} drum orders: "
          f"unstable {c.unstable_solver} (solver) / {c.unstable_dense} (dense scan)")
    print(f"  disagreements: unstable set {c.set_mismatch}, mu_c > {MU_TOL:g}: {c.mu_mismatch}, "
          f"frequency > {HZ_TOL:g} Hz: {c.hz_mismatch}; dense resolution (the solver right by mpmath) "
          f"{c.dense_resolution}")
    print(f"  largest differences: mu_c {c.max_mu_diff:.1e}, frequency {c.max_hz_diff:.1e} Hz")
    print(f"  time: solver (brakegen stability, all orders) {c.solver_s:.2f} s, "
          f"dense scan {c.dense_s:.2f} s ({c.dense_s / max(c.solver_s, 1e-9):.1f}x)")
    for ib, S, kind, onset, ref in failures[:20]:
        print(f"  brake {ib} S={S} {kind}: solver {onset.mu_critical} {onset.frequency_hz} "
              f"dense {None if ref is None else (ref.p, ref.frequency_hz)}")
    return c


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
