"""Catalog.extra_kernels and DSinc, on a toy catalog (no brake).

A shared interface of two kernels, ``f(x, k)`` and ``g(x, k)`` → y (2,), plus an extra kernel
``dy(x, k)`` → y (2,) and dy (2, 2) (its derivatives, with DSinc). References: SymPy's evalf at
50 digits of the declared outputs (DSinc evaluated with the digits its quotient loses), and the
compilers' diagnostics for the two C files built together.
"""

from __future__ import annotations

import ctypes
import importlib.util
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

from brakegen.codegen import pipeline, write
from brakegen.codegen.spec import Appendix, AppendixEntry, Arg, Catalog, DSinc, Kernel, Output, Sinc
from conftest import ROOT

TEMPLATES = ROOT / "templates"
CC = shutil.which("cc") or shutil.which("gcc")
PACKAGE = "toy_extra"
x, k = sp.symbols("x k", real=True)
ARGS = (Arg(x, "x", "m", "a length"), Arg(k, "k", "1/m", "a wave number"))
Y = sp.Matrix([Sinc((x - k) * 2) * sp.exp(-x), sp.sin(k * x)])


def _catalog() -> Catalog:
    f = Kernel("f", "Values.", ARGS, (Output("y", "values", Y, shape=(2,)),), key=(("kind", "f"),))
    g = Kernel("g", "Values, twice.", ARGS, (Output("y", "values", 2 * Y, shape=(2,)),), key=(("kind", "g"),))
    D = sp.Matrix([[e.diff(v) for v in (x, k)] for e in Y])
    assert D.has(DSinc)  # Sinc differentiates to the safe DSinc, not (cos - sinc)/x
    dy = Kernel("dy", "Values and derivatives.", ARGS,
                (Output("y", "values", Y, shape=(2,)), Output("dy", "dy[i][j] = dy_i/d(x, k)_j", D)))
    entries = (AppendixEntry("y1", ("f",), "y_1", Y[0], "same as printed"),)
    docs = {"numpy": "Toy.", "c": "Toy.", "appendix": "# Toy"}
    return Catalog(PACKAGE, 1, "toy extra", docs, (f, g), Appendix(entries, ARGS, levels=("kernel",)),
                   shared_interface=True, extra_kernels=(dy,))


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    out = tmp_path_factory.mktemp("extra")
    catalog = _catalog()
    gen = pipeline.generate(catalog, TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(gen.files, out)
    spec = importlib.util.spec_from_file_location(PACKAGE, out / PACKAGE / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return catalog, gen, out, module


def _points():
    rng = np.random.default_rng(5)
    X = rng.uniform(-2, 2, size=(40, 2))
    X[0, 1] = X[0, 0]  # x = k: Sinc and DSinc at 0
    X[1, 1] = X[1, 0] + 1e-9  # near it: DSinc's series
    X[2, 1] = X[2, 0] + 0.2  # DSinc argument 0.4: series; 0.25 and more: quotient
    return X


def _reference(kernel, X):
    elements = [e for o in kernel.outputs for e in o.expr]
    out = np.empty((len(X), len(elements)))
    for p, (xv, kv) in enumerate(X):
        subs = {x: sp.Float(float(xv), 50), k: sp.Float(float(kv), 50)}
        out[p] = [float(sp.sympify(e).subs(subs).evalf(50)) for e in elements]
    return out


def test_the_shared_interface_stays_and_the_extra_kernel_has_its_own(toy):
    _, gen, _, module = toy
    assert module.ARGUMENTS == ("x", "k") and module.OUTPUTS == ("y",)
    assert set(module.KERNELS) == {("f",), ("g",)}
    assert module.SIGNATURES == {"dy": {"arguments": ("x", "k"), "units": {"x": "m", "k": "1/m"},
                                        "outputs": {"y": (2,), "dy": (2, 2)}, "zero": ()}}
    header = gen.files[f"{PACKAGE}/{PACKAGE}.h"]
    assert "#define TOY_EXTRA_N_OUTPUTS 2" in header and "#define BRAKEGEN_DY_N_OUTPUTS 6" in header
    assert "#define BRAKEGEN_F_N_OUTPUTS" not in header
    main, extra = gen.files[f"{PACKAGE}/{PACKAGE}.c"], gen.files[f"{PACKAGE}/{PACKAGE}_extra.c"]
    assert "brakegen_dy" not in main and "brakegen_dy_batch" in extra and "brakegen_f(" not in extra
    assert "toy_extra_abi_version" in main and "toy_extra_abi_version" not in extra


def test_numpy_extra_kernel_matches_sympy_at_50_digits(toy):
    catalog, _, _, module = toy
    X = _points()
    y, dy = module.dy(X[:, 0], X[:, 1])
    ref = _reference(catalog.extra_kernels[0], X)
    got = np.concatenate([y, dy.reshape(len(X), 4)], axis=1)
    assert np.max(np.abs(got - ref)) <= 1e-14 * np.max(np.abs(ref))
    assert np.array_equal(module.f(X[:, 0], X[:, 1])[0], y)


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_c_files_compile_strictly_together_and_match(toy, tmp_path):
    catalog, _, out, _ = toy
    lib = tmp_path / "t.so"
    subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-fPIC", "-shared",
                    str(out / PACKAGE / f"{PACKAGE}.c"), str(out / PACKAGE / f"{PACKAGE}_extra.c"), "-o", str(lib), "-lm"],
                   check=True)
    so = ctypes.CDLL(str(lib))
    X = np.ascontiguousarray(_points())
    res = np.empty((len(X), 6))
    fn = so.brakegen_dy_batch
    fn.restype = None
    p = ctypes.POINTER(ctypes.c_double)
    fn(ctypes.c_size_t(len(X)), X.ctypes.data_as(p), res.ctypes.data_as(p))
    ref = _reference(catalog.extra_kernels[0], X)
    assert np.max(np.abs(res - ref)) <= 1e-14 * np.max(np.abs(ref))
