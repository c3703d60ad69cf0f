"""Kernel.derivatives, DTanhc and the lower stage's worker processes, on a toy catalog (no brake).

A kernel ``t(x, k, n)`` → y = (Tanhc((x − k)·2)·exp(−x), sin(k·x)·n), with derivatives by x and
k declared (``Kernel.derivatives``), not by the integer-like n. References: SymPy's own ``diff``
of the declared outputs, evaluated at 50 digits (DTanhc with the digits its quotient loses);
a generation in one process for the output of two worker processes (byte-identical files).
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import sympy as sp

from brakegen.codegen import lower as lower_stage
from brakegen.codegen import pipeline, write
from brakegen.codegen.spec import Arg, Catalog, DTanhc, Kernel, Output, Tanhc
from conftest import ROOT

TEMPLATES = ROOT / "templates"
PACKAGE = "toy_derivatives"
x, k, n = sp.symbols("x k n", real=True)
ARGS = (Arg(x, "x", "m", "a length"), Arg(k, "k", "1/m", "a wave number"), Arg(n, "count", "-", "a count"))
Y = sp.Matrix([Tanhc((x - k) * 2) * sp.exp(-x), sp.sin(k * x) * n])


def _catalog(cse="basic") -> Catalog:
    t = Kernel("t", "Values and their derivatives by x and k.", ARGS, (Output("y", "values", Y, shape=(2,)),),
               cse=cse, derivatives=(x, k))
    docs = {"numpy": "Toy.", "c": "Toy.", "appendix": ""}
    return Catalog(PACKAGE, 1, "toy derivatives", docs, (t,), None)


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    out = tmp_path_factory.mktemp("derivatives")
    gen = pipeline.generate(_catalog(), TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(gen.files, out)
    spec = importlib.util.spec_from_file_location(PACKAGE, out / PACKAGE / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return gen, module


def test_the_derivative_outputs_follow_the_declared_ones(toy):
    _, module = toy
    assert module.SIGNATURES["t"]["outputs"] == {"y": (2,), "dy__x": (2,), "dy__k": (2,)}
    assert Y.diff(x).has(DTanhc)  # Tanhc differentiates to the safe DTanhc, not its 0/0 quotient


def test_the_derivatives_equal_sympys_diff_at_50_digits_including_the_coincidence(toy):
    _, module = toy
    rng = np.random.default_rng(3)
    X = rng.uniform(-2, 2, size=(30, 3))
    X[0, 1] = X[0, 0]  # x = k: Tanhc and DTanhc at 0
    X[1, 1] = X[1, 0] + 1e-9  # near it: DTanhc's series
    X[2, 1] = X[2, 0] + 0.12  # argument 0.24: series; 0.26: quotient
    X[3, 1] = X[3, 0] + 0.13
    y, dx, dk = module.t(X[:, 0], X[:, 1], X[:, 2])
    for p, (xv, kv, nv) in enumerate(X):
        subs = {x: sp.Float(float(xv), 50), k: sp.Float(float(kv), 50), n: sp.Float(float(nv), 50)}
        for got, want in ((y[p], Y), (dx[p], Y.diff(x)), (dk[p], Y.diff(k))):
            exact = np.array([float(sp.sympify(e).subs(subs).evalf(50)) for e in want])
            assert np.abs(got - exact).max() <= 1e-14 * max(1.0, np.abs(exact).max()), (p, got, exact)


def test_derivatives_by_an_undeclared_symbol_are_refused():
    bad = Kernel("t", "x.", ARGS, (Output("y", "values", Y, shape=(2,)),), derivatives=(sp.Symbol("z"),))
    with pytest.raises(lower_stage.LoweringError, match="derivatives by z, which is not a declared argument"):
        lower_stage.lower(bad)
    with pytest.raises(lower_stage.LoweringError, match="cse 'fast' is not one of basic, none"):
        lower_stage.lower(Kernel("t", "x.", ARGS, (Output("y", "values", Y, shape=(2,)),), cse="fast"))


def test_two_worker_processes_write_the_same_files_as_one(monkeypatch):
    catalogs = [_catalog(), Catalog("toy_second", 1, "toy", {"numpy": "T.", "c": "T.", "appendix": ""},
                                    (Kernel("u", "U.", ARGS, (Output("z", "z", Y * 3, shape=(2,)),),
                                            cse="none", derivatives=(k,)),), None)]
    sources = {"derivations/toy.py": b"toy"}
    monkeypatch.setattr(pipeline, "WORKERS", 1)
    one = pipeline.generate(catalogs, TEMPLATES, sources=sources).files
    monkeypatch.setattr(pipeline, "WORKERS", 2)
    two = pipeline.generate(catalogs, TEMPLATES, sources=sources).files
    assert one == two and "toy_second/__init__.py" in two
