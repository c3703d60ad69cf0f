"""The code generator knows no brake: any catalog of kernels goes through lower → emit → run.

References: SymPy's own evaluation of each declared output at 50 significant digits (``evalf``,
independent of every printer and template), the compilers' diagnostics (-Werror -pedantic,
AddressSanitizer and UndefinedBehaviorSanitizer), and — for the scan of the generator's sources —
the derivations and the committed generated files, in which the same scan must find the brake
(so that a scan that finds nothing means something).
"""

from __future__ import annotations

import ast
import dataclasses
import ctypes
import importlib.util
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

from brakegen.codegen import emit, lower, pipeline, write
from brakegen.codegen.spec import Appendix, AppendixEntry, Arg, Catalog, Kernel, Output, Sinc
from conftest import ROOT

TEMPLATES = ROOT / "templates"
CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
PACKAGE = "toy_blocks"

x, k = sp.symbols("x k", real=True)
a, b, c = sp.symbols("a b c", real=True)


def toy_catalog(shared: bool = False) -> Catalog:
    """Two kernels of different interfaces, made of sin/exp/Sinc (and cos, tanh).

    ``wave(x, k)`` → v (3,) and W (2, 2); ``pair(a, b, c)`` → y (2,). Sinc((x − k)·…) is
    evaluated at x = k by the points below (its removable singularity).
    """
    wave = Kernel(
        "wave",
        "A toy kernel of two arguments.",
        (Arg(x, "x", "m", "a length"), Arg(k, "k", "1/m", "a wave number")),
        (
            Output("v", "a vector", sp.Matrix([sp.sin(k * x), sp.exp(-x) * Sinc(k * x), x * k**2]), shape=(3,)),
            Output("W", "a matrix", sp.Matrix([[sp.exp(k) * sp.sin(x), 3 * Sinc(x - k)],
                                               [sp.cos(x) * sp.exp(-k * x / 4), 0]])),
        ),
    )
    pair = Kernel(
        "pair",
        "A toy kernel of three arguments.",
        (Arg(a, "a", "1", "first"), Arg(b, "b", "1", "second"), Arg(c, "c", "s", "third")),
        (Output("y", "two numbers", sp.Matrix([sp.tanh(a * b) + Sinc(c), sp.exp(a) / (1 + b**2)]), shape=(2,)),),
    )
    entries = (
        AppendixEntry("v1", ("wave",), r"v_1 = \sin(k x)", sp.sin(k * x), "same as printed"),
        AppendixEntry("y2", ("pair",), r"y_2 = e^a/(1 + b^2)", sp.exp(a) / (1 + b**2), "same as printed"),
    )
    args = wave.args + pair.args
    appendix = Appendix(entries, args, levels=("kernel",), json_key="kernels")
    docs = {"numpy": "Toy kernels for the test.", "c": "Toy kernels for the test.", "appendix": "# Toy appendix"}
    return Catalog(PACKAGE, 7, "toy blocks", docs, (wave, pair), appendix, shared_interface=shared)


def reference(kernel: Kernel, X: np.ndarray) -> np.ndarray:
    """Every output element at every point, from SymPy's evalf at 50 digits (N × Σ sizes)."""
    elements = [sp.sympify(e) for o in kernel.outputs for e in o.expr]
    out = np.empty((len(X), len(elements)))
    for p, row in enumerate(X):
        subs = {arg.symbol: sp.Float(float(v), 50) for arg, v in zip(kernel.args, row)}
        for n, e in enumerate(elements):
            # Sinc(0) evaluates to 1 only once its argument is a number: substitute, then evalf
            out[p, n] = float(e.subs(subs).evalf(50))
    return out


def points(kernel: Kernel, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-3.0, 3.0, size=(n, len(kernel.args)))
    X[0] = X[0, 0]  # wave: x = k (Sinc(x - k) at 0); pair: c = a
    if len(kernel.args) == 3:
        X[1, 2] = 0.0  # Sinc(0)
    return X


def assert_agree(got, ref, rtol=1e-14):
    """|got − ref| ≤ rtol · max|ref| of the point (its outputs' max norm): round-off, not maths."""
    scale = np.max(np.abs(ref), axis=-1, keepdims=True)
    err = np.max(np.abs(got - ref) / scale)
    assert err <= rtol, f"max relative error {err:.3g} > {rtol}"


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    out = tmp_path_factory.mktemp("catalog")
    catalog = toy_catalog()
    g = pipeline.generate(catalog, TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(g.files, out)
    spec = importlib.util.spec_from_file_location(PACKAGE, out / PACKAGE / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return catalog, g, out, module


def test_files_are_named_for_the_catalog_and_say_nothing_of_brakes(toy):
    _, g, _, _ = toy
    assert sorted(g.files) == sorted([f"{PACKAGE}/__init__.py", f"{PACKAGE}/{PACKAGE}.h", f"{PACKAGE}/{PACKAGE}.c",
                                      f"{PACKAGE}/appendix.json", "appendix.md", write.MANIFEST])
    for name, text in g.files.items():
        found = BRAKE_WORDS.findall(text)
        assert not found, f"{name} mentions {sorted(set(found))} for a catalog with no brake"
        assert not re.search(r"BRAKEGEN_KERNELS|brakegen_kernels", text), name
    header = g.files[f"{PACKAGE}/{PACKAGE}.h"]
    assert "#define TOY_BLOCKS_ABI_VERSION 7" in header and "#define BRAKEGEN_WAVE_N_INPUTS 2" in header
    assert "#define BRAKEGEN_WAVE_N_OUTPUTS 7" in header and "#define BRAKEGEN_PAIR_N_INPUTS 3" in header
    assert "W[i][j] = out[3 + 2*i + j]" in header and "v[i] = out[0 + i]" in header


def test_numpy_module_matches_sympy_at_50_digits(toy):
    catalog, _, _, module = toy
    assert module.ABI_VERSION == 7
    for kernel in catalog.kernels:
        sig = module.SIGNATURES[kernel.name]
        assert sig["arguments"] == tuple(arg.name for arg in kernel.args)
        assert sig["outputs"] == {o.name: o.dims for o in kernel.outputs}
        X = points(kernel, 40, seed=3)
        with np.errstate(all="raise"):  # Sinc at 0 and the rest: no warnings
            outs = module.KERNELS[kernel.name](*X.T)
        assert [o.shape for o in outs] == [(len(X),) + o.dims for o in kernel.outputs]
        got = np.concatenate([o.reshape(len(X), -1) for o in outs], axis=1)
        assert_agree(got, reference(kernel, X))
    # broadcasting: a scalar with an array (2, 5)
    v, W = module.wave(0.7, np.linspace(-1, 1, 10).reshape(2, 5))
    assert v.shape == (2, 5, 3) and W.shape == (2, 5, 2, 2)


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_c_batch_and_scalar_entries_match_sympy_at_50_digits(toy, tmp_path):
    catalog, _, out, _ = toy
    folder = out / PACKAGE
    lib = tmp_path / "toy.so"
    subprocess.run([CC, *STRICT, "-O2", "-fPIC", "-shared", "-ffp-contract=off", f"-I{folder}",
                    str(folder / f"{PACKAGE}.c"), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    dp = ctypes.POINTER(ctypes.c_double)
    assert dll.toy_blocks_abi_version() == 7
    for kernel in catalog.kernels:
        n_out = sum(len(o.expr) for o in kernel.outputs)
        X = np.ascontiguousarray(points(kernel, 150, seed=5))  # > one block of 64, with a tail
        got = np.full((len(X), n_out), np.nan)
        batch = getattr(dll, f"brakegen_{kernel.name}_batch")
        batch.restype, batch.argtypes = None, [ctypes.c_size_t, dp, dp]
        batch(len(X), X.ctypes.data_as(dp), got.ctypes.data_as(dp))
        assert_agree(got, reference(kernel, X))
        scalar = getattr(dll, f"brakegen_{kernel.name}")
        scalar.restype, scalar.argtypes = None, [dp, dp]
        one = np.full(n_out, np.nan)
        for p in (0, 1, 149):
            scalar(np.ascontiguousarray(X[p]).ctypes.data_as(dp), one.ctypes.data_as(dp))
            np.testing.assert_array_equal(one, got[p])


DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "toy_blocks.h"

int main(void)
{
    /* exact sizes from the per-kernel macros: any overrun is an AddressSanitizer error */
    const size_t n = 70;
    double *in = malloc(n * BRAKEGEN_WAVE_N_INPUTS * sizeof *in);
    double *out = malloc(n * BRAKEGEN_WAVE_N_OUTPUTS * sizeof *out);
    size_t p;
    if (!in || !out) return 4;
    for (p = 0; p < n; ++p) {
        in[BRAKEGEN_WAVE_N_INPUTS * p + BRAKEGEN_WAVE_IN_X] = -2.0 + 0.05 * (double)p;
        in[BRAKEGEN_WAVE_N_INPUTS * p + BRAKEGEN_WAVE_IN_K] = p == 3 ? -2.0 + 0.05 * (double)p : 1.25; /* x = k */
    }
    brakegen_wave_batch(n, in, out);
    for (p = 0; p < n; ++p) {
        printf("%a %a\n", out[BRAKEGEN_WAVE_N_OUTPUTS * p + BRAKEGEN_WAVE_OUT_V + 1],
               out[BRAKEGEN_WAVE_N_OUTPUTS * p + BRAKEGEN_WAVE_OUT_W + 2 * 0 + 1]);
    }
    free(in);
    free(out);
    return 0;
}
"""


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_per_kernel_macros_address_the_outputs_under_sanitizers(toy, tmp_path):
    """A C user's program, written against the header's macros only, under ASan + UBSan."""
    catalog, _, out, _ = toy
    folder = out / PACKAGE
    (tmp_path / "driver.c").write_text(DRIVER)
    exe = tmp_path / "driver"
    compiled = subprocess.run(
        [CC, *STRICT, "-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
         "-fno-sanitize-recover=all", f"-I{folder}", str(tmp_path / "driver.c"), str(folder / f"{PACKAGE}.c"),
         "-lm", "-o", str(exe)],
        capture_output=True, text=True,
    )
    assert compiled.returncode == 0, compiled.stderr
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "ASAN_OPTIONS": "detect_leaks=1"})
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr[-3000:]
    got = np.array([float.fromhex(v) for v in proc.stdout.split()]).reshape(70, 2)
    p = np.arange(70)
    X = np.stack([-2.0 + 0.05 * p, np.where(p == 3, -2.0 + 0.05 * p, 1.25)], axis=1)
    assert X[3, 0] == X[3, 1]  # Sinc(x - k) at exactly 0
    ref = reference(catalog.kernels[0], X)[:, [1, 4]]  # v[1] = exp(-x) Sinc(kx); W[0][1] = 3 Sinc(x - k)
    assert_agree(got, ref)


def test_shared_interface_is_refused_for_kernels_that_differ():
    low = [lower.lower(kk) for kk in toy_catalog().kernels]
    with pytest.raises(emit.EmitError, match="arguments differ"):
        emit.emit(low, toy_catalog(shared=True), emit.Provenance(()), TEMPLATES)


def test_output_shape_must_hold_its_elements():
    bad = Kernel("bad", "doc", (Arg(x, "x", "m", "a length"),), (Output("v", "vector", sp.Matrix([x, x]), shape=(3,)),))
    with pytest.raises(lower.LoweringError, match=r"shape \(3,\) \(3 elements\) for 2"):
        lower.lower(bad)


def test_appendix_nests_under_the_declared_key(toy):
    import json

    _, g, _, _ = toy
    data = json.loads(g.files[f"{PACKAGE}/appendix.json"])
    assert list(data["kernels"]) == ["wave", "pair"] and data["kernels"]["pair"]["y2"]["text"] == "exp(a)/(b**2 + 1)"
    assert "## Kernel `wave`" in g.files["appendix.md"] and '<a id="pair-y2"></a>y2 (pair)' in g.files["appendix.md"]


# ------------------------------------------------------------------ the generator's own sources

#: Words of the brake model; ``brakegen`` (the tool's name) is not one of them.
BRAKE_WORDS = re.compile(
    r"\b(drums?|shoes?|linings?|friction|squeal|brakes?|trailing|leading|famil(?:y|ies)|matrices|"
    r"q_ss|q_sp|q_d1|q_d2|ss_\w+|sp_\w+|lam[13])\b",
    re.IGNORECASE,
)

#: The paper's matrix names and the shared interface's sizes, as hard-coded identifiers or values.
MATRIX_NAMES = {"M", "K", "A", "B"}


def _generator_sources():
    sources = sorted((ROOT / "src" / "brakegen" / "codegen").glob("*.py")) + sorted(TEMPLATES.glob("*.jinja"))
    assert len(sources) >= 10
    return sources


def _python_names(text: str) -> list[str]:
    """String constants (docstrings excluded) and identifiers that are exactly M, K, A or B."""
    tree = ast.parse(text)
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef)) and node.body
        and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)
    }
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            found += [node.value] if node.value in MATRIX_NAMES else []
        elif isinstance(node, ast.Name) and node.id in MATRIX_NAMES:
            found.append(node.id)
        elif isinstance(node, ast.Attribute) and node.attr in MATRIX_NAMES:
            found.append(node.attr)
    return found


def _template_names(text: str) -> list[str]:
    """Standalone M, K, A, B and the old interface's sizes (24 inputs, 64 outputs, 4x4) in a template."""
    return re.findall(r"(?<![\w.\[])[MKAB](?![\w])|\b24\b|\b4x4\b|\(4, ?4\)|\bn_outputs\s*=\s*64", text)


def test_code_generator_sources_name_no_brake():
    for path in _generator_sources():
        text = path.read_text(encoding="utf-8")
        words = BRAKE_WORDS.findall(text)
        assert not words, f"{path.relative_to(ROOT)} names {sorted(set(words))}"
        names = _python_names(text) if path.suffix == ".py" else _template_names(text)
        assert not names, f"{path.relative_to(ROOT)} hard-codes {sorted(set(names))}"


def test_the_scan_finds_the_brake_where_it_is():
    """Positive control: the same scans flag the derivations and the committed generated files."""
    catalog_source = (ROOT / "derivations" / "__init__.py").read_text(encoding="utf-8")
    assert {"drum", "shoe", "lining", "friction"} <= {w.lower() for w in BRAKE_WORDS.findall(catalog_source)}
    assert set(_python_names(catalog_source)) == MATRIX_NAMES  # the output docs' keys "M", …
    header = (ROOT / "generated" / "brakegen_kernels" / "brakegen_kernels.h").read_text(encoding="utf-8")
    assert {"M", "K", "A", "B", "24", "4x4"} <= set(_template_names(header))
    assert BRAKE_WORDS.search(header)


def test_registry_key_and_labels_come_from_the_kernel(tmp_path):
    base = toy_catalog()
    wave = dataclasses.replace(base.kernels[0], key=(("variant", "a"), ("order", "2")))
    catalog = dataclasses.replace(base, kernels=(wave, base.kernels[1]))
    g = pipeline.generate(catalog, TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(g.files, tmp_path)
    spec = importlib.util.spec_from_file_location("keyed", tmp_path / PACKAGE / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert list(module.KERNELS) == [("a", "2"), "pair"] and module.KERNELS[("a", "2")] is module.wave
    assert list(module.OPERATION_COUNTS) == [("a", "2"), "pair"]
    assert 'Variant "a", order "2". Arguments' in module.wave.__doc__
    assert ' * Variant "a", order "2"; ' in g.files[f"{PACKAGE}/{PACKAGE}.h"]


def test_names_that_collide_as_c_macros_are_refused():
    y = sp.Symbol("y", real=True)
    kernel = Kernel("clash", "doc", (Arg(x, "x", "m", "one"), Arg(y, "X", "m", "two")),
                    (Output("v", "vector", sp.Matrix([x + y]), shape=(1,)),))
    catalog = dataclasses.replace(toy_catalog(), kernels=(kernel,))
    with pytest.raises(emit.EmitError, match="differ only in case"):
        emit.emit([lower.lower(kernel)], catalog, emit.Provenance(()), TEMPLATES)


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_a_shared_interface_of_mixed_shapes_compiles_and_runs(tmp_path):
    """With ``shared_interface`` the package-level macros address the same outputs."""
    base = toy_catalog()
    twin = dataclasses.replace(base.kernels[0], name="wave_twin")
    catalog = dataclasses.replace(base, kernels=(base.kernels[0], twin), shared_interface=True)
    g = pipeline.generate(catalog, TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(g.files, tmp_path)
    header = g.files[f"{PACKAGE}/{PACKAGE}.h"]
    assert "#define TOY_BLOCKS_N_INPUTS 2" in header and "#define BRAKEGEN_OUT_W 3" in header
    assert "Every kernel takes the same 2 inputs" in header and "BRAKEGEN_WAVE_N_INPUTS" not in header
    folder = tmp_path / PACKAGE
    lib = tmp_path / "shared.so"
    subprocess.run([CC, *STRICT, "-O2", "-fPIC", "-shared", "-ffp-contract=off", str(folder / f"{PACKAGE}.c"),
                    "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    dp = ctypes.POINTER(ctypes.c_double)
    X = np.ascontiguousarray(points(base.kernels[0], 70, seed=8))
    got = np.full((len(X), 7), np.nan)
    batch = dll.brakegen_wave_twin_batch
    batch.restype, batch.argtypes = None, [ctypes.c_size_t, dp, dp]
    batch(len(X), X.ctypes.data_as(dp), got.ctypes.data_as(dp))
    assert_agree(got, reference(base.kernels[0], X))


# --------------------------------------------------------------------------- several catalogs


def scalar_catalog(package: str = "toy_scalars") -> Catalog:
    """No appendix; scalar outputs (shape ()), a one-argument kernel, Tanhc, a zero output."""
    from brakegen.codegen.spec import Tanhc

    one = Kernel("one", "One argument.", (Arg(x, "x", "m", "a length"),),
                 (Output("f", "tanh(x)/x", sp.Matrix([Tanhc(x)]), shape=()),
                  Output("z", "nothing", sp.Matrix([0]), shape=())))
    two = Kernel("two", "Two arguments.", (Arg(a, "a", "1", "first"), Arg(b, "b", "1", "second")),
                 (Output("g", "a sum", sp.Matrix([a * Tanhc(a - b) + Sinc(b)]), shape=()),))
    docs = {"numpy": "Scalar toys.", "c": "Scalar toys.", "appendix": ""}
    return Catalog(package, 1, "scalar toys", docs, (one, two), None)


def test_several_catalogs_one_manifest_and_scalar_outputs(tmp_path):
    """Two packages in one generation: each its own files, one manifest listing both, the
    appendix only from the catalog that has one; scalar outputs broadcast; Tanhc against
    SymPy's evalf at 50 digits (0 included), the one-argument kernel over an array."""
    g = pipeline.generate([toy_catalog(), scalar_catalog()], TEMPLATES, sources={"derivations/toy.py": b"toy"})
    assert sorted(n for n in g.files if n.startswith("toy_scalars/")) == [
        "toy_scalars/__init__.py", "toy_scalars/toy_scalars.c", "toy_scalars/toy_scalars.h"]
    assert "appendix.md" in g.files and f"{PACKAGE}/appendix.json" in g.files
    manifest = __import__("json").loads(g.files[write.MANIFEST])
    assert set(manifest["kernels"]) == {"wave", "pair", "one", "two"}
    write.write(g.files, tmp_path)
    spec = importlib.util.spec_from_file_location("toy_scalars", tmp_path / "toy_scalars" / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.SIGNATURES["one"]["zero"] == ("z",) and module.SIGNATURES["two"]["zero"] == ()
    xs = np.array([0.0, 1e-5, 0.7, -3.0, 40.0])
    f, z = module.one(xs)
    assert f.shape == z.shape == (5,) and not z.any()
    want = [float(sp.tanh(sp.Float(v, 50)) / sp.Float(v, 50)) if v else 1.0 for v in xs]
    np.testing.assert_allclose(f, want, rtol=2e-16, atol=0)
    (gv,) = module.two(np.array([[0.3], [1.0]]), np.array([0.3, 2.0]))
    assert gv.shape == (2, 2)
    ref = [[float((sp.Float(av, 50) * (sp.tanh(sp.Float(av - bv, 50)) / sp.Float(av - bv, 50) if av != bv else 1)
                   + sp.sin(sp.Float(bv, 50)) / sp.Float(bv, 50))) for bv in (0.3, 2.0)] for av in (0.3, 1.0)]
    np.testing.assert_allclose(gv, ref, rtol=1e-15)
    if CC is not None:
        subprocess.run([CC, *STRICT, "-O2", "-c", str(tmp_path / "toy_scalars" / "toy_scalars.c"),
                        "-o", str(tmp_path / "s.o")], check=True)


def test_catalogs_that_collide_are_refused():
    with pytest.raises(emit.EmitError, match="generated twice"):
        pipeline.generate([scalar_catalog(), scalar_catalog()], TEMPLATES, sources={})
    clash = dataclasses.replace(scalar_catalog("toy_other"), kernels=toy_catalog().kernels[:1])
    with pytest.raises(emit.EmitError, match="'wave' is in both"):
        pipeline.generate([toy_catalog(), clash], TEMPLATES, sources={})
    with pytest.raises(emit.EmitError, match="more than one catalog has an appendix"):
        pipeline.generate([toy_catalog(), dataclasses.replace(toy_catalog(), package="toy_again",
                                                              kernels=scalar_catalog().kernels)], TEMPLATES, sources={})
