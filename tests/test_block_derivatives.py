"""The generated derivative kernels ``brakegen_block_derivatives`` against independent references.

References:

- the partial derivatives of every kind, at 1200 random points that hold every coincidence the
  values are safe at (equal λ1 of the two slots — i = j —, λ3 1e-9 apart, S = S′, λ1 = S exactly,
  drum order 0 and frequency 0): eighth-order central differences of the VALUE kernels
  ``brakegen_blocks`` (NumPy), a relative step of 1e-3 (truncation ~1e-13, round-off ~1e-12 of
  the largest entry), so the derivative code is checked against code it does not share;
- the values the derivative kernels return: the value kernels' own numbers (the same closed
  forms through another CSE);
- the ``dtanhc`` helpers of both back ends: 40-digit mpmath of (1 − tanh²x − tanh x/x)/x;
- the compiled C: the NumPy module's numbers (every kernel, batch and scalar entries).
"""

from __future__ import annotations

import ctypes
import math

import mpmath
import numpy as np
import pytest

from test_block_kernels import _points, assert_c_equals_numpy, compiled_package

#: Eighth-order central difference: offsets 1..4 and their weights (f' ≈ Σ w_k (f(x+kh) − f(x−kh))/h).
STENCIL = ((1, 4.0 / 5.0), (2, -1.0 / 5.0), (3, 4.0 / 105.0), (4, -1.0 / 280.0))
INTEGER = {"S", "S_i", "S_j", "order", "frequency"}


def _coincident_points(names, n, seed):
    """:func:`test_block_kernels._points` plus λ1 = S exactly in a quarter of the points (the
    resonance Sinc((λ1 − S)h) of the shoe × drum kinds and of the moments)."""
    pts = _points(names, n, seed)
    quarter = np.arange(n) % 4 == 3
    if "lam1_i" in pts and "S_j" in pts:
        pts["lam1_i"] = np.where(quarter, pts["S_j"], pts["lam1_i"])
    if "lam1_j" in pts and "S_i" in pts:
        pts["lam1_j"] = np.where(quarter, pts["S_i"], pts["lam1_j"])
    if "lam1_i" in pts and "order" in pts:
        order = np.where(quarter, np.round(pts["lam1_i"]), pts["order"])
        pts["order"] = order
        pts["lam1_i"] = np.where(quarter, order, pts["lam1_i"])
    return pts


def _kinds():
    from derivations.blocks.kinds import all_kinds

    return all_kinds()


def test_one_derivative_kernel_per_kind_with_the_value_kernels_arguments():
    import brakegen_block_derivatives as bd
    import brakegen_blocks

    assert list(bd.KERNELS) == [f"derivatives_{k.name}" for k in _kinds()]
    for k in _kinds():
        value, deriv = brakegen_blocks.SIGNATURES[k.name], bd.SIGNATURES[f"derivatives_{k.name}"]
        assert deriv["arguments"] == value["arguments"], k.name
        real = [a for a in value["arguments"] if a not in INTEGER]
        want = list(value["outputs"]) + [f"d{o}__{a}" for o in value["outputs"] for a in real]
        assert list(deriv["outputs"]) == want, k.name
        assert set(value["zero"]) <= set(deriv["zero"]), k.name


def test_every_partial_derivative_against_high_order_differences_of_the_values():
    """∂o/∂a of every kind at 1200 points (coincidences included) within 1e-8 of the largest
    |∂o/∂a| over the points (or of |o|·(1/step) for a structurally zero one, which must be
    exactly 0), against eighth-order central differences of the value kernel."""
    import brakegen_block_derivatives as bd
    import brakegen_blocks

    n = 1200
    worst = (0.0, "")
    for k in _kinds():
        sig = brakegen_blocks.SIGNATURES[k.name]
        names = sig["arguments"]
        pts = _coincident_points(names, n, seed=len(k.name) + 1)
        dsig = bd.SIGNATURES[f"derivatives_{k.name}"]
        got = dict(zip(dsig["outputs"], bd.KERNELS[f"derivatives_{k.name}"](*(pts[a] for a in names))))
        values = dict(zip(sig["outputs"], brakegen_blocks.KERNELS[k.name](*(pts[a] for a in names))))
        for o in sig["outputs"]:
            scale = max(np.abs(values[o]).max(), 1e-300)
            assert np.abs(got[o] - values[o]).max() <= 1e-12 * scale, (k.name, o)
        real = [a for a in names if a not in INTEGER]
        # every shifted point of every argument in one call of the value kernel
        shifted = {a: np.tile(pts[a], (len(real), 2 * len(STENCIL), 1)) for a in names}
        steps = []
        for r, a in enumerate(real):
            x = pts[a]
            h = 1e-3 * (np.abs(x) + np.median(np.abs(x)) + 1e-3)
            steps.append(h)
            for s, (m, _) in enumerate(STENCIL):
                shifted[a][r, 2 * s] = x + m * h
                shifted[a][r, 2 * s + 1] = x - m * h
        out = brakegen_blocks.KERNELS[k.name](*(shifted[a] for a in names))
        for o, f in zip(sig["outputs"], out):
            for r, a in enumerate(real):
                fd = sum(w * (f[r, 2 * s] - f[r, 2 * s + 1]) for s, (_, w) in enumerate(STENCIL)) / steps[r]
                d = got[f"d{o}__{a}"]
                assert np.all(np.isfinite(d)), (k.name, o, a)
                if f"d{o}__{a}" in dsig["zero"]:
                    assert np.all(d == 0.0), (k.name, o, a)
                    floor = max(np.abs(values[o]).max(), 1e-300) / steps[r].min()
                    assert np.abs(fd).max() <= 1e-9 * floor, (k.name, o, a, "structurally zero")
                    continue
                scale = max(np.abs(fd).max(), np.abs(d).max(), 1e-300)
                err = np.abs(d - fd).max() / scale
                worst = max(worst, (err, f"{k.name}.d{o}__{a}"))
                assert err <= 1e-8, (k.name, o, a, err)
    print("worst relative error", worst)


def _dtanhc_arguments():
    x = [0.0, 5e-324, 1e-300, 1e-12, 1e-6, 1e-3, 0.1, 0.2499999, 0.25, 0.2500001, 0.5, 1.0, 3.0, 19.0, 20.0,
         40.0, 1e3, 1e100]
    x += list(np.geomspace(1e-8, 50.0, 300))
    return np.array(x + [-v for v in x])


def _dtanhc_exact(x):
    # the quotient cancels like 2x²/3: carry the digits it loses (2·|log10 x|) on top of 40
    with mpmath.workdps(40 + 2 * max(0, -math.floor(math.log10(abs(x)))) if x else 40):
        if x == 0:
            return mpmath.mpf(0)
        xm = mpmath.mpf(x)
        t = mpmath.tanh(xm)
        return (1 - t * t - t / xm) / xm


def _relative(got, exact):
    return float(abs(mpmath.mpf(got) - exact) / max(abs(exact), mpmath.mpf(1e-300)))


def test_numpy_dtanhc_against_mpmath():
    """d/dx tanhc: exactly 0 at 0, odd, within 1e-14 relative on both sides of the series'
    threshold 0.25 and out to huge |x| (no warning)."""
    import brakegen_block_derivatives as bd

    x = _dtanhc_arguments()
    with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
        got = bd.dtanhc(x)
    worst = max(_relative(g, _dtanhc_exact(v)) for g, v in zip(got, x) if v != 0)
    assert worst <= 1e-14, worst
    assert bd.dtanhc(0.0) == 0.0 and np.all(got[: len(x) // 2] == -got[len(x) // 2:])


@pytest.fixture(scope="module")
def derivatives_lib(tmp_path_factory):
    """brakegen_block_derivatives.c compiled (-O1: its size makes -O2 slow to build), plus a
    helper that exposes the static dtanhc."""
    return compiled_package(tmp_path_factory, "brakegen_block_derivatives", "dtanhc", "-O1")


def test_c_dtanhc_against_mpmath(derivatives_lib):
    f = derivatives_lib.helper_dtanhc
    f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    x = _dtanhc_arguments()
    worst = max(_relative(f(float(v)), _dtanhc_exact(v)) for v in x if v != 0)
    assert worst <= 1e-14, worst
    assert f(0.0) == 0.0


def test_every_c_derivative_kernel_equals_numpy(derivatives_lib):
    """Every derivative kernel's C batch and scalar entries give the NumPy module's numbers
    (≤ 1e-12 of the largest |value| of each output; the C uses its own block sin/cos/tanh)."""
    import brakegen_block_derivatives as bd

    assert_c_equals_numpy(derivatives_lib, bd, lambda names, n: _coincident_points(names, n, seed=11), 1e-12)

