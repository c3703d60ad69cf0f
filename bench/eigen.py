"""Eigenvalues: growth_rates (closed-form quartic + LAPACK fallback) against batched LAPACK.

Three sets of 1e6 undamped 4×4 points (M ẍ + K x = 0, K non-symmetric):

- ``toy4``: two copies of the canonical toy model (brakegen.toy, different spring angles and
  contact stiffnesses) coupled by a random symmetric spring, μ uniform in [0, 0.6] — a
  mode-coupling system whose points are stable below and unstable above their thresholds;
- ``random``: random SPD K plus a circulatory (skew) friction part of random size, random
  diagonal M — a broader mix (clustered, spread and complex roots);
- ``brake S=5``: the reference brake's drum order 5 on a 1000 μ × 1000 lining-stiffness grid
  (skipped when the generated kernels are not importable).

For each: ``growth_rates`` (per-point diagonal M and shared M), batched ``numpy.linalg.eigvals``
of M⁻¹K (the division and σ = max |Im √λ| included), and ``scipy.linalg.eig(K, M)`` per point
(timed on 2000 points, extrapolated). Agreement: σ against eigvals' wherever either is above
the band SIGMA_TOL·√λ̄ (λ̄ = tr(M⁻¹K)/4), stable/unstable disagreements outside the band, and
the number of points handed to LAPACK. One thread: OMP_NUM_THREADS/OPENBLAS_NUM_THREADS=1 are
set before NumPy is imported (threadpoolctl is not a dependency); run from bench/run.py or alone.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
_root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, os.path.join(_root, "src"))
sys.path.insert(0, os.path.join(_root, "generated"))

import numpy as np  # noqa: E402

from timing import median_time, row  # noqa: E402

N_POINTS = 1_000_000
N_SAMPLE = 2000


def toy4_points(n: int, seed: int = 1):
    """Two toy models (2 DOF each) coupled by a random symmetric spring; μ ∈ [0, 0.6]."""
    from brakegen.toy import ToyModel

    rng = np.random.default_rng(seed)
    a = ToyModel()
    b = ToyModel(k1=1.4e6, k2=0.5e6, k3=1.6e6, alpha1=math.radians(40.0),
                 alpha2=math.radians(140.0))
    Ma, K0a, K1a, _ = a.matrices()
    Mb, K0b, K1b, _ = b.matrices()
    K0 = np.zeros((4, 4))
    K1 = np.zeros((4, 4))
    K0[:2, :2], K0[2:, 2:] = K0a, K0b
    K1[:2, :2], K1[2:, 2:] = K1a, K1b
    mu = rng.uniform(0.0, 0.6, n)
    c = rng.uniform(0.0, 2.0e5, (n, 2))  # coupling springs x1–x2 and y1–y2, N/m
    K = K0 + mu[:, None, None] * K1
    for i, (p, q) in enumerate(((0, 2), (1, 3))):
        K[:, p, p] += c[:, i]
        K[:, q, q] += c[:, i]
        K[:, p, q] -= c[:, i]
        K[:, q, p] -= c[:, i]
    m = np.array([a.m, a.m, 1.3 * b.m, 1.3 * b.m])
    M = np.broadcast_to(np.diag(m), (n, 4, 4)).copy()
    return M, K


def random_points(n: int, seed: int = 7):
    """Random SPD stiffness, diagonal masses, skew friction part scaled for a stable/unstable mix."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, (n, 4))
    Q = rng.standard_normal((n, 4, 4)) * 0.8
    K = np.einsum("nij,nkj->nik", Q, Q) + rng.uniform(1, 30, (n, 4))[:, :, None] * np.eye(4)
    F = rng.standard_normal((n, 4, 4))
    K += rng.uniform(0, 1.5, (n, 1, 1)) * (F - np.swapaxes(F, 1, 2))
    return m[:, :, None] * np.eye(4), K


def brake_points(n: int, S: int = 5):
    """The reference brake, drum order S, on a μ ∈ [0, 1] × lining stiffness ∈ [0.3, 3]·L grid
    (√n × √n): two near-equal shoe modes and a merging drum pair — the sweep's real data."""
    from brakegen import assembly, params

    model = assembly.assemble(params.reference("paper"), orders=[S])[0]
    side = int(round(math.sqrt(n)))
    mu = np.linspace(0.0, 1.0, side)
    L = model.L * np.linspace(0.3, 3.0, side)
    K = model.K - L[None, :, None, None] * (model.A + mu[:, None, None, None] * model.B)
    K = K.reshape(-1, 4, 4)
    return np.broadcast_to(model.M, K.shape).copy(), K


def lapack_sigma(M, K):
    """Batched numpy.linalg.eigvals of M⁻¹K (M diagonal), σ = max |Im √λ|."""
    A = K / np.diagonal(M, axis1=-2, axis2=-1)[..., :, None]
    root = np.sqrt(np.linalg.eigvals(A).astype(complex))
    return np.max(np.abs(root.imag), axis=-1)


def scipy_sigma(M, K):
    import scipy.linalg as sl

    out = np.empty(len(K))
    for i in range(len(K)):
        lam = sl.eig(K[i], M[i], right=False)
        out[i] = np.max(np.abs(np.sqrt(lam.astype(complex)).imag))
    return out


def one_set(name: str, M, K) -> None:
    from brakegen.stability import SIGMA_TOL, growth_rates

    n = len(K)
    shared = M[0].copy()
    print(f"\n  {name}: {n:,} undamped 4×4 points")
    g = growth_rates(M, K)
    ref = lapack_sigma(M, K)
    t_fast = median_time(lambda: growth_rates(M, K), repeat=5)
    t_shared = median_time(lambda: growth_rates(shared, K), repeat=5)
    t_eig = median_time(lambda: lapack_sigma(M, K), repeat=3)
    idx = np.random.default_rng(0).choice(n, N_SAMPLE, replace=False)
    scipy_sigma(M[idx[:20]], K[idx[:20]])  # warm-up: import and first-call costs
    t0 = time.perf_counter()
    sp = scipy_sigma(M[idx], K[idx])
    t_sp = (time.perf_counter() - t0) / N_SAMPLE
    print(row("scipy.linalg.eig(K, M) per point (baseline)", t_sp))
    print(row("numpy.linalg.eigvals, batched", t_eig / n, t_sp))
    print(row("growth_rates, M per point", t_fast / n, t_sp))
    print(row("growth_rates, one shared M", t_shared / n, t_sp))
    print(f"  growth_rates per 1e6 points: {t_fast / n * 1e6:.3f} s (M per point), "
          f"{t_shared / n * 1e6:.3f} s (shared M); eigvals {t_eig / n * 1e6:.2f} s; "
          f"scipy per point {t_sp * 1e6:.1f} s (extrapolated); "
          f"speed-up vs eigvals {t_eig / t_fast:.1f}x")
    scale = np.sqrt(np.trace(K / np.diagonal(M, axis1=-2, axis2=-1)[..., :, None],
                             axis1=-2, axis2=-1) / 4)
    band = SIGMA_TOL * scale
    out = (ref > band) | (g.sigma > band)
    rel = np.abs(g.sigma[out] - ref[out]) / np.maximum(ref[out], 1e-300)
    wrong = int(np.count_nonzero((g.sigma > band) != (ref > band)))
    fb = int(np.count_nonzero(g.fallback))
    print(f"  agreement with eigvals: {np.count_nonzero(ref > band):,} unstable points "
          f"({np.mean(ref > band):.1%}); max rel. error of σ outside the band "
          f"{rel.max() if rel.size else 0.0:.2e}; stable/unstable disagreements {wrong}; "
          f"fallbacks to LAPACK {fb} ({fb / n:.3%})")
    o2 = (sp > band[idx]) | (g.sigma[idx] > band[idx])
    rel2 = np.abs(g.sigma[idx][o2] - sp[o2]) / np.maximum(sp[o2], 1e-300)
    print(f"  agreement with scipy (sample of {N_SAMPLE}): max rel. error "
          f"{rel2.max() if rel2.size else 0.0:.2e}; disagreements "
          f"{int(np.count_nonzero((sp > band[idx]) != (g.sigma[idx] > band[idx])))}")


def main() -> None:
    print("  (one thread; medians of repeats; the machine is shared — read the ratios)")
    sets = [("toy4", toy4_points), ("random", random_points)]
    try:
        import brakegen_kernels  # noqa: F401  (generated/ on the path: the brake set too)

        sets.append(("brake S=5", brake_points))
    except ImportError:
        print("  (generated kernels not importable: the reference-brake set is skipped)")
    for name, make in sets:
        M, K = make(N_POINTS)
        one_set(name, M, K)
        del M, K


if __name__ == "__main__":
    main()
