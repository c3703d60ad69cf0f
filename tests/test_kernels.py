"""The kernels, three ways: SymPy at 50 digits, the generated NumPy module, the compiled C.

The reference is each output of ``derivations.build_kernels()`` as derived (no CSE), evaluated
with mpmath at 50 significant digits at the very float64 inputs the other two paths see. The
generated NumPy module and the C kernel (compiled here with strict flags, and through the
runtime loader) must agree with it to 1e-13 in the norm

    max_ij |X_ij − X_ref,ij|  ≤  1e-13 · max_ij |X_ref,ij|     (per point and per matrix)

i.e. relative to the scale of that matrix: entries that cancel to ~0 (a12, b11 …) are held to
an absolute error small against the matrix, not to a relative error of their own, which no
floating-point evaluation of a cancelling sum can promise.

Points: >= 50 per kernel, S = 2…8, arcs 60°–170°, orders 1–3 with λ's from
``brakegen.shoe.characteristic_values`` of the kernel's family, shoes anywhere on the drum,
material and section values spread over realistic ranges, plus points at exact resonance
(λ1 = S) and within 1e-9 of it.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import mpmath
import numpy as np
import pytest

from conftest import ROOT

FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")
KEYS = [(f, fam) for f in FIELDS for fam in FAMILIES]
PACKAGE = ROOT / "generated" / "brakegen_kernels"
CC = shutil.which("cc") or shutil.which("gcc")
RTOL = 1e-13


def random_points(n: int, seed: int, family: str = "symmetric") -> np.ndarray:
    """(n, 24) kernel inputs in ARGUMENTS order; for n >= 12 the last 6 rows are (near-)resonant."""
    from brakegen import shoe

    rng = np.random.default_rng(seed)
    X = np.empty((n, 24))
    X[:, 0] = rng.integers(2, 9, size=n)
    X[:, 1] = rng.uniform(70e9, 210e9, n)  # drum E
    X[:, 2] = rng.uniform(2700, 7900, n)  # rho
    X[:, 3] = rng.uniform(5e-4, 3e-3, n)  # area
    X[:, 4] = rng.uniform(1e-9, 1e-7, n)  # inertia
    X[:, 5] = rng.uniform(0.08, 0.25, n)  # radius
    for base in (6, 15):
        arc = np.radians(rng.uniform(60, 170, n))
        order = rng.integers(1, 4, size=n)
        X[:, base + 0] = rng.uniform(70e9, 210e9, n)
        X[:, base + 1] = rng.uniform(2700, 7900, n)
        X[:, base + 2] = rng.uniform(1e-4, 6e-4, n)
        X[:, base + 3] = rng.uniform(5e-9, 8e-8, n)
        X[:, base + 4] = rng.uniform(0.07, 0.2, n)
        X[:, base + 5] = arc / 2
        X[:, base + 6] = rng.uniform(-2 * np.pi, 2 * np.pi, n)
        lam1, lam3 = shoe.characteristic_values(arc, order, family)
        X[:, base + 7] = lam1
        X[:, base + 8] = lam3
    if n < 12:
        return X
    # resonance S = λ1 (the kernels take any λ's; λ3 keeps λ1² − λ3² = 2)
    for row, offset, column in ((-6, 0.0, 13), (-5, 0.0, 22), (-4, 4e-10, 13), (-3, -7e-10, 22), (-2, 1e-12, 13), (-1, 0.0, 13)):
        X[row, column] = X[row, 0] + offset
        X[row, column + 1] = math.sqrt(X[row, column] ** 2 - 2)
    X[-1, 22], X[-1, 23] = X[-1, 13], X[-1, 14]  # both shoes resonant at once
    return X


def _mp_sinc(x):
    return mpmath.mpf(1) if x == 0 else mpmath.sin(x) / x


@pytest.fixture(scope="module")
def derived():
    import derivations

    return {tuple(k.name.split("_")[1:]): k for k in derivations.build_kernels()}


def mpmath_reference(kernel, X, dps=50):
    """The kernel's outputs as derived (no CSE), at ``dps`` digits: (n, 4, 4, 4) float64."""
    import sympy as sp

    symbols = [a.symbol for a in kernel.args]
    funcs = [sp.lambdify(symbols, o.expr, modules=[{"Sinc": _mp_sinc}, "mpmath"], cse=False) for o in kernel.outputs]
    out = np.empty((len(X), len(funcs), 4, 4))
    with mpmath.workdps(dps):
        for p, row in enumerate(X):
            point = [mpmath.mpf(float(v)) for v in row]  # exactly the float64 inputs
            for o, f in enumerate(funcs):
                out[p, o] = np.array(f(*point).tolist(), dtype=float)
    return out


def relative_error(got, ref):
    scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
    return np.max(np.abs(got - ref) / scale)


@pytest.fixture(scope="module")
def strict_c_library(tmp_path_factory):
    if CC is None:
        pytest.skip("needs a C compiler")
    lib = tmp_path_factory.mktemp("c") / "k.so"
    subprocess.run(
        [CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-fPIC", "-shared",
         str(PACKAGE / "brakegen_kernels.c"), "-o", str(lib), "-lm"],
        check=True,
    )
    return ctypes.CDLL(str(lib))


def c_batch(lib, key, X):
    fn = getattr(lib, f"brakegen_matrices_{key[0]}_{key[1]}_batch")
    fn.restype = None
    X = np.ascontiguousarray(X, dtype=np.float64)
    out = np.empty((len(X), 64))
    p = ctypes.POINTER(ctypes.c_double)
    fn(ctypes.c_size_t(len(X)), X.ctypes.data_as(p), out.ctypes.data_as(p))
    return out.reshape(len(X), 4, 4, 4)


@pytest.mark.parametrize("key", KEYS, ids=["-".join(k) for k in KEYS])
def test_three_paths_agree(key, derived, strict_c_library):
    """SymPy (no CSE) at 50 digits vs generated NumPy vs compiled C, 56 points (6 resonant)."""
    import brakegen_kernels

    X = random_points(56, seed=100 + KEYS.index(key), family=key[1])
    ref = mpmath_reference(derived[key], X)
    numpy_out = np.stack(brakegen_kernels.KERNELS[key](*X.T), axis=1)
    c_out = c_batch(strict_c_library, key, X)
    assert np.all(np.isfinite(ref))
    assert relative_error(numpy_out, ref) <= RTOL
    assert relative_error(c_out, ref) <= RTOL
    resonant = ref[-6:]
    assert relative_error(numpy_out[-6:], resonant) <= RTOL and relative_error(c_out[-6:], resonant) <= RTOL


def test_the_mpmath_reference_is_sympys_own_evalf(derived):
    """The lambdified mpmath reference equals SymPy's evalf (Sinc._eval_evalf) at 50 digits.

    One ordinary and one exactly resonant point (S = λ1 of the trailing shoe), every entry of
    one kernel: the reference path itself is checked, not assumed.
    """
    import sympy as sp

    kernel = derived[("paper", "symmetric")]
    X = random_points(12, seed=3)[[0, -6]]
    ref = mpmath_reference(kernel, X)
    for p, row in enumerate(X):
        point = {a.symbol: sp.Float(float(v), 60) for a, v in zip(kernel.args, row)}
        for o, output in enumerate(kernel.outputs):
            for k, element in enumerate(output.expr):
                value = float(sp.sympify(element).evalf(50, subs=point))
                assert abs(value - ref[p, o].flat[k]) <= 1e-15 * max(abs(value), np.max(np.abs(ref[p, o]))), (output.name, k)


def test_the_generated_arguments_are_the_contract():
    import brakegen_kernels

    from brakegen import kernels

    assert brakegen_kernels.ARGUMENTS == kernels.ARGUMENTS
    assert set(brakegen_kernels.KERNELS) == set(KEYS)
    assert brakegen_kernels.OUTPUTS == ("M", "K", "A", "B")


# ------------------------------------------------------------------------- runtime loader


@pytest.fixture
def fresh_c(tmp_path, monkeypatch):
    """The runtime's C backend with an empty cache of its own."""
    from brakegen import kernels

    monkeypatch.setenv("BRAKEGEN_CACHE_DIR", str(tmp_path / "cache"))
    kernels._reset_c_backend()
    yield kernels, tmp_path / "cache"
    kernels._reset_c_backend()


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_runtime_c_backend_compiles_once_and_matches_numpy(fresh_c, capsys):
    kernels, cache = fresh_c
    X = random_points(20, seed=5).reshape(4, 5, 24)
    for key in KEYS:
        a = kernels.matrices(*key, X)
        b = kernels.matrices(*key, X, backend="c")
        for x, y in zip(a, b):
            assert x.shape == y.shape == (4, 5, 4, 4)
            assert relative_error(y, x) <= RTOL
    libraries = list(cache.glob("brakegen_kernels-*.so"))
    assert len(libraries) == 1
    assert capsys.readouterr().err == ""
    # a new process (fresh state) reuses the cached library: same file, no new build
    kernels._reset_c_backend()
    kernels.matrices("paper", "symmetric", X, backend="c")
    assert list(cache.glob("brakegen_kernels-*.so")) == libraries


def test_runtime_without_compiler_notices_once_and_uses_numpy(fresh_c, monkeypatch, capsys):
    kernels, cache = fresh_c
    monkeypatch.setenv("CC", "/nonexistent/cc")
    X = random_points(3, seed=6)
    a = kernels.matrices("radial", "symmetric", X, backend="c")
    kernels.matrices("radial", "symmetric", X, backend="c")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "NumPy" in err[0] and "compiler" in err[0]
    for x, y in zip(a, kernels.matrices("radial", "symmetric", X)):
        np.testing.assert_array_equal(x, y)
    assert not cache.exists()


def test_runtime_accepts_a_mapping_that_broadcasts():
    from brakegen import kernels

    X = random_points(4, seed=8)
    args = {name: X[:, k] for k, name in enumerate(kernels.ARGUMENTS)}
    args["S"] = np.array([[2.0], [3.0], [5.0]])  # (3, 1) against (4,)
    M, K, A, B = kernels.matrices("paper", "symmetric", args)
    assert M.shape == (3, 4, 4, 4)
    row = X[2].copy()
    row[0] = 5.0
    for full, single in zip((M, K, A, B), kernels.matrices("paper", "symmetric", row)):
        np.testing.assert_array_equal(full[2, 2], single)


@pytest.mark.parametrize(
    "call, fragments",
    [
        (lambda k, X: k.matrices("radiall", "symmetric", X), ["field", "radiall", "paper, radial"]),
        (lambda k, X: k.matrices("radial", "sym", X), ["family", "sym"]),
        (lambda k, X: k.matrices("radial", "symmetric", X, backend="fortran"), ["backend", "fortran"]),
        (lambda k, X: k.matrices("radial", "symmetric", X[:, :23]), ["(..., 24)"]),
        (lambda k, X: k.matrices("radial", "symmetric", {**dict(zip(k.ARGUMENTS, X.T)), "S_typo": 1}), ["S_typo"]),
        (lambda k, X: k.matrices("radial", "symmetric", {n: v for n, v in zip(k.ARGUMENTS[1:], X.T[1:])}), ["missing", "S"]),
        (lambda k, X: k.matrices("radial", "symmetric", {**dict(zip(k.ARGUMENTS, X.T)), "S": np.ones(7)}), ["broadcast"]),
    ],
)
def test_runtime_bad_input_is_an_input_error(call, fragments):
    from brakegen import kernels
    from brakegen.errors import InputError

    X = random_points(3, seed=9)
    with pytest.raises(InputError) as info:
        call(kernels, X)
    for fragment in fragments:
        assert fragment in str(info.value)


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    from brakegen import kernels

    monkeypatch.setenv("BRAKEGEN_CACHE_DIR", str(tmp_path / "a"))
    assert kernels.cache_dir() == tmp_path / "a"
    monkeypatch.delenv("BRAKEGEN_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert kernels.cache_dir() == tmp_path / "x" / "brakegen"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "h"))
    assert kernels.cache_dir() == tmp_path / "h" / ".cache" / "brakegen"
