"""The generated kernels from your own Python code: matrices for an array of shoe arcs.

Needs NumPy and the generated package ``brakegen_kernels`` only (not brakegen itself)::

    PYTHONPATH=generated python examples/kernels_from_python.py 100 132 160
    PYTHONPATH=generated python examples/kernels_from_python.py --order 3 --json 120 140

Both shoes get the same arc (degrees), the leading one starting at 0°, the trailing one at 180°,
in their first symmetric mode. The characteristic values λ1, λ3 come from the free-free
frequency equation (SPEC §2, eq. 15), solved below by bisection:

    (λ1 h) tan(λ1 h) = −(λ3 h) tanh(λ3 h),   λ3² = λ1² − 2,   h = arc/2.

The brake is the one of SPEC §8 (steel shoes, cast-iron drum), written out as plain numbers;
every array below has one entry per arc and all of them go through the kernel in one call.
"""

import argparse
import json
import math

import numpy as np

import brakegen_kernels

#: SPEC §8: drum ring (neutral radius = braking radius + wall/2) and T-section steel shoes.
WALL, LENGTH = 0.024427, 0.055
DRUM = {"E": 110e9, "rho": 7200.0, "radius": 0.100 + WALL / 2, "area": LENGTH * WALL, "inertia": LENGTH * WALL**3 / 12}
SHOE = {"E": 206e9, "rho": 7850.0, "radius": 0.100 - 0.005 - 0.009727, "area": 330e-6, "inertia": 3.5135e-8}


def first_symmetric_lambdas(half_arc: float) -> tuple[float, float]:
    """λ1, λ3 of the first symmetric mode: bisection of eq. 15 in x = λ1·h on (max(π/2, √2·h), π)."""

    def f(x):
        y = math.sqrt(max(x * x - 2 * half_arc * half_arc, 0.0))  # y = λ3·h
        return x * math.tan(x) + y * math.tanh(y)

    lo, hi = max(math.pi / 2, math.sqrt(2) * half_arc) + 1e-15, math.pi  # f(lo) < 0 < f(hi)
    if not lo < hi:
        raise SystemExit(f"arc {math.degrees(2 * half_arc):g} deg is too wide for this example (< 254 deg)")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 4 * math.ulp(hi):
            break
    lam1 = 0.5 * (lo + hi) / half_arc
    return lam1, math.sqrt(lam1 * lam1 - 2)


def kernel_arguments(order: int, arcs_deg: np.ndarray) -> dict[str, np.ndarray]:
    """The 24 kernel arguments (brakegen_kernels.ARGUMENTS), one entry per arc."""
    half = np.radians(arcs_deg) / 2
    lams = np.array([first_symmetric_lambdas(h) for h in half])
    args = {"S": np.full(half.shape, float(order))}
    args.update({f"drum_{k}": np.full(half.shape, v) for k, v in DRUM.items()})
    for key, start in (("ss", math.pi), ("sp", 0.0)):  # trailing from 180°, leading from 0°
        args.update({f"{key}_{k}": np.full(half.shape, v) for k, v in SHOE.items()})
        args[f"{key}_half_arc"] = half
        args[f"{key}_mid"] = start + half
        args[f"{key}_lam1"] = lams[:, 0]
        args[f"{key}_lam3"] = lams[:, 1]
    return {name: args[name] for name in brakegen_kernels.ARGUMENTS}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arcs", nargs="+", type=float, metavar="ARC_DEG", help="shoe arcs in degrees")
    parser.add_argument("--order", type=int, default=2, help="drum order S (default 2)")
    parser.add_argument("--json", action="store_true", help="print arguments and matrices as JSON")
    options = parser.parse_args()

    arcs = np.array(options.arcs)
    args = kernel_arguments(options.order, arcs)
    M, K, A, B = brakegen_kernels.matrices_radial_symmetric(**args)  # each (len(arcs), 4, 4)

    if options.json:
        points = [
            {"arc_deg": float(arc), "args": {n: float(v[i]) for n, v in args.items()},
             "M": M[i].tolist(), "K": K[i].tolist(), "A": A[i].tolist(), "B": B[i].tolist()}
            for i, arc in enumerate(arcs)
        ]
        print(json.dumps(points, indent=1))
        return
    np.set_printoptions(precision=6, linewidth=120)
    for i, arc in enumerate(arcs):
        print(f"arc {arc:g} deg: lambda1 = {args['ss_lam1'][i]:.6f}, lambda3 = {args['ss_lam3'][i]:.6f}, S = {options.order}")
        for name, matrix in (("M", M), ("K", K), ("A", A), ("B", B)):
            print(f"{name} =\n{matrix[i]}")


if __name__ == "__main__":
    main()
