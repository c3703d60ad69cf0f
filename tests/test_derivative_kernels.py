"""The generated derivative kernels ``derivatives_<field>_<family>`` against complex-step
differentiation of the value closed forms, at 1000+ random points including the coincidences.

Reference: the closed forms of ``derivations.build_kernels()`` (the value kernels as derived,
no CSE, no derivative taken symbolically), lambdified to NumPy with a complex-safe sinc and
differentiated by the complex step ``Im f(x + i h) / h`` (h = 1e-30 |x|: no subtraction, so
exact to rounding; the sinc as its Taylor series near 0, where complex sin(z)/z would cancel). Norm, per point, matrix and argument, relative to that derivative matrix's
scale (as tests/test_kernels.py does for the values):

    max_ij |dX_ij − dX_ref,ij|  ≤  1e-8 · max_ij |dX_ref,ij|

and exactly zero where the reference is exactly zero (an argument the matrix does not depend
on). Points: tests/test_kernels.py's random brakes (S 2…8, arcs 60°–170°, orders 1–3) plus rows
at exact and near resonance S = λ1 of either shoe and both at once. Also: the values the
derivative kernels return are the value kernels' bit for bit, the C twin agrees with NumPy,
and the ``dsinc`` helpers against mpmath.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import mpmath
import numpy as np
import pytest
from test_kernels import random_points

from conftest import ROOT

FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")
KEYS = [(f, fam) for f in FIELDS for fam in FAMILIES]
PACKAGE = ROOT / "generated" / "brakegen_kernels"
CC = shutil.which("cc") or shutil.which("gcc")
N_POINTS = 1000
RTOL = 1e-8


def _points(family: str, seed: int) -> np.ndarray:
    X = random_points(N_POINTS, seed, family)
    rng = np.random.default_rng(seed + 1)
    # 60 more coincidences: S = λ1 exactly (either shoe, or both) and within 1e-10 … 1e-6
    rows = rng.choice(N_POINTS - 6, size=60, replace=False)
    for n, row in enumerate(rows):
        column = 13 if n % 2 else 22
        offset = 0.0 if n % 3 == 0 else rng.choice([1e-10, -1e-8, 1e-6])
        X[row, column] = X[row, 0] + offset
        X[row, column + 1] = math.sqrt(X[row, column] ** 2 - 2)
        if n % 5 == 0:
            X[row, 22 if column == 13 else 13] = X[row, 0]
    return X


def _complex_sinc(x):
    """sin(z)/z for complex z: the Taylor series for |z| < 0.5 (complex sin(z)/z cancels there in
    its imaginary part, which is what the complex step reads), the quotient elsewhere."""
    x = np.asarray(x, dtype=complex)
    small = np.abs(x) < 0.5
    z2 = x * x
    series = np.zeros_like(x)
    term = np.ones_like(x)
    for n in range(1, 14):
        series = series + term
        term = -term * z2 / ((2 * n) * (2 * n + 1))
    safe = np.where(small, 1.0, x)
    return np.where(small, series, np.sin(safe) / safe)


@pytest.fixture(scope="module")
def value_forms():
    """(field, family) → function of the 24 arguments (complex arrays) → (n, 4, 4, 4)."""
    import sympy as sp

    import derivations

    out = {}
    for k in derivations.build_kernels():
        symbols = [a.symbol for a in k.args]
        elements = [e for o in k.outputs for e in o.expr]
        f = sp.lambdify(symbols, elements, modules=[{"Sinc": _complex_sinc}, "numpy"], cse=False)

        def evaluate(X, f=f):
            n = len(X)
            cols = [X[:, j] for j in range(X.shape[1])]
            vals = [np.broadcast_to(np.asarray(v, dtype=complex), (n,)) for v in f(*cols)]
            return np.stack(vals, axis=1).reshape(n, 4, 4, 4)

        out[tuple(k.name.split("_")[1:])] = evaluate
    return out


def complex_step(evaluate, X) -> np.ndarray:
    """(n, 23, 4, 4, 4): d(M, K, A, B)/d(argument k+1) by the complex step."""
    n = len(X)
    out = np.empty((n, X.shape[1] - 1, 4, 4, 4))
    for k in range(1, X.shape[1]):
        h = 1e-30 * np.maximum(np.abs(X[:, k]), 1.0)
        Z = X.astype(complex)
        Z[:, k] += 1j * h
        out[:, k - 1] = evaluate(Z).imag / h[:, None, None, None]
    return out


def _generated(field, family, X):
    import brakegen_kernels as bk

    fn = getattr(bk, f"derivatives_{field}_{family}")
    values = fn(*X.T)
    value = np.stack(values[:4], axis=1)  # (n, 4, 4, 4)
    deriv = np.stack(values[4:], axis=2)  # (n, 23, 4, 4, 4)
    return value, deriv


def _check(got, ref, what):
    scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
    exact_zero = scale == 0
    assert np.all(got[np.broadcast_to(exact_zero, got.shape)] == 0), f"{what}: nonzero where the reference is 0"
    err = np.where(exact_zero, 0.0, np.abs(got - ref) / np.where(exact_zero, 1.0, scale))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= RTOL, f"{what}: {err.max():.2e} at (point, arg, matrix, i, j) = {worst}"
    return err.max()


@pytest.mark.parametrize("key", KEYS, ids=["-".join(k) for k in KEYS])
def test_derivatives_match_the_complex_step_of_the_values(key, value_forms):
    import brakegen_kernels as bk

    X = _points(key[1], seed=11 + KEYS.index(key))
    value, deriv = _generated(*key, X)
    ref = complex_step(value_forms[key], X)
    _check(deriv, ref, f"derivatives_{key[0]}_{key[1]}")
    # the values beside them are the value kernel's own numbers (same closed forms, joint CSE)
    plain = np.stack(bk.KERNELS[key](*X.T), axis=1)
    scale = np.max(np.abs(plain), axis=(-2, -1), keepdims=True)
    assert np.max(np.abs(value - plain) / scale) <= 1e-14
    assert np.all(np.isfinite(deriv))


@pytest.mark.parametrize("x", [0.0, 1e-300, -1e-20, 1e-8, -3e-3, 0.1, -0.4999, 0.5, 0.5000001, 1.7, -12.3, 400.0])
def test_dsinc_helper_against_mpmath(x):
    """NumPy's dsinc (series below 0.5, quotient above) vs (cos x − sin x / x)/x in mpmath with
    the digits the quotient loses added (2·|log2 x| bits) — the C helper is the same series and
    quotient, checked through the C kernels against NumPy at the coincidences above."""
    import brakegen_kernels as bk

    ref = 0.0
    if x != 0:
        with mpmath.workprec(120 + 2 * max(0, -int(mpmath.mag(x)))):
            xm = mpmath.mpf(x)
            ref = float((mpmath.cos(xm) - mpmath.sin(xm) / xm) / xm)
    got = float(bk.dsinc(x))
    assert got == ref or abs(got - ref) <= 4e-15 * abs(ref), (got, ref)


@pytest.fixture(scope="module")
def c_library(tmp_path_factory):
    """The extra C source with strict flags (it needs nothing from the main one)."""
    if CC is None:
        return None
    lib = tmp_path_factory.mktemp("cd") / "d.so"
    subprocess.run(
        [CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O0", "-fPIC", "-shared",
         str(PACKAGE / "brakegen_kernels_extra.c"), "-o", str(lib), "-lm"],
        check=True,
    )
    return ctypes.CDLL(str(lib))


@pytest.mark.parametrize("key", KEYS, ids=["-".join(k) for k in KEYS])
def test_c_derivative_kernels_match_numpy(key, c_library):
    if c_library is None:
        pytest.skip("needs a C compiler")
    X = np.ascontiguousarray(_points(key[1], seed=3 + KEYS.index(key))[::5])
    value, deriv = _generated(*key, X)
    fn = getattr(c_library, f"brakegen_derivatives_{key[0]}_{key[1]}_batch")
    fn.restype = None
    n_out = 4 * 16 + 4 * 23 * 16
    out = np.empty((len(X), n_out))
    p = ctypes.POINTER(ctypes.c_double)
    fn(ctypes.c_size_t(len(X)), X.ctypes.data_as(p), out.ctypes.data_as(p))
    c_value = out[:, :64].reshape(len(X), 4, 4, 4)
    c_deriv = out[:, 64:].reshape(len(X), 4, 23, 4, 4).transpose(0, 2, 1, 3, 4)
    for got, ref in ((c_value, value), (c_deriv, deriv)):
        scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
        err = np.abs(got - ref) / np.where(scale == 0, 1.0, scale)
        assert err.max() <= 1e-13
