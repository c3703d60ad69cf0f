"""End-to-end sweep: 1e6 points (1000 mu x 1000 lining moduli), one drum order, reference brake.

Three ways to the same growth rates, timed in this run:

- brakegen's sweep (``brakegen.sweep.run``): entries once, assembly K − L·A − μ·L·B per point,
  closed-form eigenvalues with LAPACK fallback, growth rates — in chunks.
- batched LAPACK: the same assembled matrices, ``numpy.linalg.eigvals`` of M⁻¹K on the batch.
- the naive path: per point, entries by ``scipy.integrate.quad`` of the integral definitions and
  ``scipy.linalg.eig`` of the pencil — timed on a sample and extrapolated.

Agreement: brakegen's σ against batched LAPACK's, relative error where |σ| is above the
tolerance band, and the count of stable/unstable disagreements outside that band. Peak memory
of a 1e7-point sweep is measured in a child process.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from timing import median_time, row

N_MU = 1000
N_E = 1000
#: S = 2 is the lowest drum mode; S = 5 flutters early (μ_c ≈ 0.32), so most of its grid grows.
ORDERS = (2, 5)
#: Tolerance band of the agreement check, as a damping ratio |σ|/ω.
ZETA_BAND = 1e-5


def _grid(brake):
    from brakegen.sweep import Axis

    return [Axis("friction", np.linspace(0.0, 1.0, N_MU)), Axis("lining.E", np.linspace(1e8, 1e9, N_E))]


def _brakegen_sweep(brake, axes, S):
    from brakegen import sweep

    out = np.empty(N_MU * N_E)
    for chunk in sweep.run(brake, axes, [S]):
        out[chunk.start:chunk.start + chunk.growth_rate.shape[1]] = chunk.growth_rate[0]
    return out


def _lapack(brake, axes, S):
    from brakegen.assembly import assemble

    (model,) = assemble(brake, [S])
    mu = axes[0].values[:, None]
    L = (axes[1].values * brake.lining.width * brake.lining.contact_radius / brake.lining.thickness)[None, :]
    sigma = np.empty((N_MU, N_E))
    omega = np.empty((N_MU, N_E))
    Minv = np.linalg.inv(model.M)
    for i in range(N_MU):  # one μ row (1000 points) at a time keeps memory small
        K = model.K - L[0, :, None, None] * (model.A + mu[i, 0] * model.B)
        lam = np.linalg.eigvals(Minv @ K)
        s = 1j * np.sqrt(lam.astype(complex))
        s = np.where(s.real < 0, -s, s)  # of each ±pair, the growing one
        j = np.argmax(s.real, axis=-1)[:, None]
        sigma[i] = np.take_along_axis(s.real, j, -1)[:, 0]
        omega[i] = np.abs(np.take_along_axis(s.imag, j, -1)[:, 0])
    return sigma.ravel(), omega.ravel()


def _naive_point(brake, S, mu, E):
    import scipy.linalg

    from brakegen import quadrature
    from brakegen.assembly import kernel_args

    args = kernel_args(brake, S)
    M, K, A, B = quadrature.entries(brake.model.field, brake.model.family, **args)
    L = E * brake.lining.width * brake.lining.contact_radius / brake.lining.thickness
    w2 = scipy.linalg.eig(K - L * A - mu * L * B, M, right=False)
    s = 1j * np.sqrt(w2.astype(complex))
    return float(np.max(np.abs(s.real)))


def _peak_memory_1e7() -> tuple[float, float]:
    """(peak resident MiB, wall seconds) of a 1e7-point sweep in a fresh interpreter."""
    code = (
        "import numpy as np\n"
        "from brakegen import params, sweep\n"
        "axes=[sweep.Axis('friction', np.linspace(0,1,10000)), sweep.Axis('lining.E', np.linspace(1e8,1e9,1000))]\n"
        "n=0\n"
        "for c in sweep.run(params.reference("paper"), axes, [2]): n += c.growth_rate.shape[1]\n"
        "assert n == 10**7\n"
        # VmHWM, not ru_maxrss: after fork+exec Linux's ru_maxrss still counts the parent's pages.
        "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')][0])\n"
    )
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.strip()) / 1024.0, time.perf_counter() - t0


def _cli_with_output(S: int) -> tuple[float, float]:
    """(wall seconds, MiB written) of the whole command a user runs: ``brakegen sweep`` over the
    same 1e6 points with the CSV written (parsing, kernels, eigenvalues, formatting, atomic
    write), in a fresh interpreter — start-up included."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "grid.csv")
        cmd = [sys.executable, "-m", "brakegen", "sweep", "--vary", f"friction=0:1:{N_MU}",
               "--vary", f"lining.E=1e8:1e9:{N_E}", "--orders", str(S), "--out", out, "--quiet"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        return time.perf_counter() - t0, os.path.getsize(out) / 2**20


def main() -> None:
    from brakegen import params

    brake = params.reference("paper")
    axes = _grid(brake)
    n = N_MU * N_E
    print(f"  grid: {N_MU} mu x {N_E} lining.E = {n} points per drum order, one thread")
    for S in ORDERS:
        ours = _brakegen_sweep(brake, axes, S)
        t_ours = median_time(lambda: _brakegen_sweep(brake, axes, S), repeat=5)
        t0 = time.perf_counter()
        ref, ref_omega = _lapack(brake, axes, S)
        t_lapack = time.perf_counter() - t0
        sample = 20
        rng = np.random.default_rng(1)
        idx = rng.choice(n, sample, replace=False)
        t0 = time.perf_counter()
        naive = [_naive_point(brake, S, axes[0].values[i // N_E], axes[1].values[i % N_E]) for i in idx]
        t_naive = (time.perf_counter() - t0) / sample

        # The tolerance band: |σ| <= ZETA_BAND·ω. Next to a coalescence the eigenvalues of the
        # (nearly defective) double-precision matrix are themselves uncertain: one ulp in the
        # entries moves σ by ~1e-8 relative at σ/ω ~ 1e-5 (measured against 40-digit mpmath).
        tol = ZETA_BAND * np.maximum(ref_omega, 1.0)
        above = np.abs(ref) > tol
        rel = np.abs(ours[above] - ref[above]) / np.abs(ref[above])
        disagree = np.count_nonzero(((ours > tol) != (ref > tol)) & above)
        naive_err = np.max(np.abs(np.array(naive) - ours[idx]) / np.maximum(np.abs(ours[idx]), tol[idx]))

        print(f"  drum order S = {S}:")
        print(row("naive: quad entries + scipy.linalg.eig per point", t_naive))
        print(row("batched numpy.linalg.eigvals (LAPACK)", t_lapack / n, t_naive))
        print(row("brakegen sweep (closed form + LAPACK fallback)", t_ours / n, t_naive))
        print(f"    1e6 points: {t_ours:.3f} s (median of 5); {t_lapack / t_ours:.1f}x batched LAPACK, "
              f"{t_naive * n / t_ours:.0f}x the naive path")
        print(f"    agreement with LAPACK: band |sigma| <= {ZETA_BAND:g}*omega; {above.sum()} points above it "
              f"({100 * np.mean(ref > tol):.0f} % unstable), max rel. error {rel.max() if rel.size else 0:.2e}; "
              f"stable/unstable disagreements outside the band: {disagree}")
        print(f"    naive path vs brakegen on {sample} sampled points: max rel. difference {naive_err:.2e}")
        t_cli, mib = _cli_with_output(S)
        print(f"    whole command with output: brakegen sweep ... --out grid.csv, 1e6 rows: {t_cli:.2f} s "
              f"wall ({mib:.0f} MiB CSV written; start-up and formatting included)")
    peak, t_big = _peak_memory_1e7()
    print(f"  1e7-point sweep (S = 2): peak memory {peak:.0f} MiB (child process), {t_big:.1f} s wall incl. start-up")
