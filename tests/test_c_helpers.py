"""The C kernels' own helpers against 40-digit mpmath: the block sin/cos and the two tanh forms.

The generated C is compiled with a small driver that includes it (the helpers are static) and
evaluates each helper on arguments that stress it: dense grids, both sides of every multiple of
pi/2 in the reduced range, signed zeros, subnormals, the edges of the fast range, and the values
the helpers hand to libm (large, infinite, NaN).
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

PACKAGE = ROOT / "generated" / "brakegen_kernels"
CC = shutil.which("cc") or shutil.which("gcc")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off", "-fPIC", "-shared"]

DRIVER = r"""
#include "brakegen_kernels.c"

void helper_sincos(size_t n, double *x, double *s, double *c) { brakegen_sincos_block(n, x, s, c); }
void helper_tanh(size_t n, const double *x, double *t)
{
    size_t p;
    for (p = 0; p < n; ++p) t[p] = brakegen_tanh(x[p]);
}
void helper_tanh_block(size_t n, double *x, double *t) { brakegen_tanh_block(n, x, t); }
"""


@pytest.fixture(scope="module", params=["-O0", "-O3"])
def helpers(request, tmp_path_factory):
    if CC is None:
        pytest.skip("needs a C compiler")
    folder = tmp_path_factory.mktemp("helpers")
    (folder / "driver.c").write_text(DRIVER)
    lib = folder / "helpers.so"
    subprocess.run([CC, *FLAGS, request.param, f"-I{PACKAGE}", str(folder / "driver.c"), "-o", str(lib), "-lm"], check=True)
    return ctypes.CDLL(str(lib))


def _p(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def _ulps(got, exact):
    """|got - exact| in units of the last place of exact (of the smallest normal below it)."""
    scale = math.ulp(max(abs(float(exact)), 2.2250738585072014e-308))
    return float(abs(mpmath.mpf(got) - exact) / scale)


def _arguments():
    rng = np.random.default_rng(3)
    xs = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-8, -1e-8, 0.5, 1.0, 1e5, -1e5, np.nextafter(1e5, 2e5)]
    xs += list(np.linspace(-60.0, 60.0, 4001))
    xs += list(rng.uniform(-1e5, 1e5, 2000))
    for k in range(-40, 41):  # both sides of k pi/2, where the quadrant and the reduction switch
        centre = k * math.pi / 2
        xs += [centre, np.nextafter(centre, -np.inf), np.nextafter(centre, np.inf), centre - 1e-9, centre + 1e-9]
    return np.array(xs)


def test_block_sincos_is_within_two_ulps_of_the_exact_values(helpers):
    mpmath.mp.dps = 40
    x = _arguments()
    s, c = np.empty_like(x), np.empty_like(x)
    helpers.helper_sincos(len(x), _p(x.copy()), _p(s), _p(c))
    worst = 0.0
    for xi, si, ci in zip(x, s, c):
        exact = mpmath.mpf(float(xi))
        worst = max(worst, _ulps(si, mpmath.sin(exact)), _ulps(ci, mpmath.cos(exact)))
    assert worst <= 2.0, worst
    assert math.copysign(1.0, s[1]) == -1.0 or s[1] == 0.0  # sin(-0) is a zero


def test_block_sincos_hands_the_rest_to_libm(helpers):
    x = np.array([1e6, -3.5e7, 1e300, -1e300, np.inf, -np.inf, np.nan, 2e5])
    s, c = np.empty_like(x), np.empty_like(x)
    helpers.helper_sincos(len(x), _p(x.copy()), _p(s), _p(c))
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(s, np.sin(x))
        np.testing.assert_array_equal(c, np.cos(x))


@pytest.mark.parametrize("form", ["helper_tanh", "helper_tanh_block"])
def test_tanh_helpers_are_within_three_ulps_and_exact_at_the_ends(helpers, form):
    mpmath.mp.dps = 40
    x = np.concatenate([np.linspace(-25.0, 25.0, 5001), np.linspace(0.45, 0.55, 1001), np.linspace(18.5, 20.5, 201),
                        [0.5, np.nextafter(0.5, 1.0), -0.5, 1e-300, -0.0, 0.0, 400.0, -400.0, 5e-324]])
    t = np.empty_like(x)
    getattr(helpers, form)(len(x), _p(x.copy()), _p(t))
    worst = max(_ulps(ti, mpmath.tanh(mpmath.mpf(float(xi)))) for xi, ti in zip(x, t))
    assert worst <= 3.0, worst
    assert math.copysign(1.0, t[x.size - 5]) == -1.0  # tanh(-0) = -0
    special = np.array([np.inf, -np.inf, np.nan])
    out = np.empty_like(special)
    getattr(helpers, form)(3, _p(special), _p(out))
    assert out[0] == 1.0 and out[1] == -1.0 and np.isnan(out[2])


def _batch_all(library, X):
    lib = ctypes.CDLL(str(library))
    outs = []
    for field in ("paper", "radial"):
        for family in ("symmetric", "antisymmetric"):
            fn = getattr(lib, f"brakegen_matrices_{field}_{family}_batch")
            fn.restype = None
            fn.argtypes = [ctypes.c_size_t, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
            out = np.empty((len(X), 64))
            fn(len(X), _p(X), _p(out))
            outs.append(out)
    return outs


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_native_build_is_bitwise_the_portable_one_and_refusal_falls_back(tmp_path, monkeypatch):
    from test_kernels import random_points

    from brakegen import kernels

    log = tmp_path / "calls.log"
    fake = tmp_path / "cc-without-native"
    fake.write_text(  # a compiler that refuses -march=native, and logs every call
        f'#!/bin/sh\necho "$@" >> {log}\nfor a in "$@"; do [ "$a" = -march=native ] && exit 1; done\nexec {CC} "$@"\n'
    )
    fake.chmod(0o755)
    plain = kernels.compile_c([str(fake)], tmp_path / "plain")
    assert len(log.read_text().splitlines()) == 2  # native refused, then built without it
    assert kernels.compile_c([str(fake)], tmp_path / "plain") == plain
    assert len(log.read_text().splitlines()) == 2  # reused: no new attempt
    native = kernels.compile_c([CC], tmp_path / "native")
    X = np.ascontiguousarray(random_points(300, seed=21))
    for a, b in zip(_batch_all(plain, X), _batch_all(native, X)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_split_and_point_by_point_kernels_match_mpmath(tmp_path):
    """The toy kernels through the C template: three split into phases (sin/cos/sinc in blocks,
    cosh per point), one with a call inside a call's argument (emitted point by point)."""
    import sympy as sp
    from test_codegen import TEMPLATES, assert_close_matrices, reference, toy_catalog, toy_set
    from test_codegen import random_points as toy_points

    from brakegen.codegen import lower, pipeline, spec, write

    kernels, appendix = toy_set()
    k = kernels[3]
    h = k.args[11].symbol
    M = k.outputs[0].expr.copy()
    M[0, 0] = M[0, 0] + sp.sin(sp.tanh(h)) * sp.cos(2 * sp.sin(h))
    kernels[3] = spec.Kernel(k.name, k.doc, k.args, (spec.Output("M", "mass", M),) + k.outputs[1:], key=k.key)
    assert [lower.split_calls(lower.lower(x)) is None for x in kernels] == [False, False, False, True]
    g = pipeline.generate(toy_catalog(kernels, appendix), TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(g.files, tmp_path / "gen")
    folder = tmp_path / "gen" / "brakegen_kernels"
    lib = tmp_path / "toy.so"
    subprocess.run([CC, *FLAGS, "-O2", f"-I{folder}", str(folder / "brakegen_kernels.c"), "-o", str(lib), "-lm"], check=True)
    X = np.ascontiguousarray(toy_points(150, seed=4))
    dll = ctypes.CDLL(str(lib))
    for kernel, out in zip(kernels, _batch_all(lib, X)):
        got = out.reshape(len(X), 4, 4, 4)
        assert_close_matrices(got, reference(kernel, X), 1e-13)
        scalar = getattr(dll, f"brakegen_{kernel.name}")
        scalar.restype = None
        one = np.empty(64)
        for p in (0, 1, 149):
            scalar(_p(X[p].copy()), _p(one))
            np.testing.assert_array_equal(one, out[p])
