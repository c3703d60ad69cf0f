"""The lower, emit and write stages on small hand-made kernels (independent of derivations/).

References: the SymPy expression itself (evaluated exactly or with mpmath), Python's and C's
own evaluation of the printed code, and the properties the stages promise (refusal to emit
undeclared symbols, declared argument order, strict templates, fixed preamble).
"""

from __future__ import annotations

import ctypes
import importlib.util
import math
import shutil
import subprocess

import jinja2
import mpmath
import numpy as np
import pytest
import sympy as sp

from brakegen.codegen import emit, lower, pipeline, printers, write
from brakegen.codegen.spec import Appendix, AppendixEntry, Arg, Catalog, Kernel, Output, Sinc
from conftest import ROOT

TEMPLATES = ROOT / "templates"
NAMES = ["S", "drum_E", "drum_rho", "drum_area", "drum_inertia", "drum_radius"] + [
    f"{p}_{n}"
    for p in ("ss", "sp")
    for n in ("E", "rho", "area", "inertia", "radius", "half_arc", "mid", "lam1", "lam3")
]


def toy(field="paper", family="symmetric", *, reverse_symbol_names=False):
    """A 24-argument kernel with the contract's shape and the real forms' ingredients.

    With ``reverse_symbol_names`` the SymPy symbol names sort opposite to the declared order,
    so any code that orders arguments by name (or by a set) would get them wrong.
    """
    symbol_names = [f"z{99 - k:02d}" if reverse_symbol_names else n.replace("_", "^") for k, n in enumerate(NAMES)]
    sym = {n: sp.Symbol(s, positive=True) for n, s in zip(NAMES, symbol_names)}
    args = tuple(Arg(sym[n], n, "1", f"meaning of {n}") for n in NAMES)
    S = sym["S"]
    M, K, A, B = (sp.zeros(4, 4) for _ in range(4))
    for j, p in enumerate(("ss", "sp")):
        h, P, l1, l3 = (sym[f"{p}_{n}"] for n in ("half_arc", "mid", "lam1", "lam3"))
        c = (l3**2 + 1) / ((l1**2 - 1) * sp.cos(l1 * h))
        M[j, j] = sym[f"{p}_rho"] * sym[f"{p}_area"] * sym[f"{p}_radius"] * (2 * h + c**2 * (h + sp.sin(2 * l1 * h) / (2 * l1)))
        K[j, j] = sym[f"{p}_E"] * sym[f"{p}_inertia"] / sym[f"{p}_radius"] ** 3 * (l1**2 - 1) ** 2 * c**2 * h
        resonant = h * Sinc((l1 - S) * h) + h * Sinc((l1 + S) * h)
        A[j, 2] = A[2, j] = -c * sp.sin(S * P) * resonant - sp.cosh(l3 * h) ** 2 * sp.sin(S * h) / (S * sp.cosh(l3 * h) ** 2)
        A[j, 3] = A[3, j] = c * sp.cos(S * P) * resonant
        A[j, j] = -(2 * h + c**2 * h)
        B[j, 2] = c * sp.sin(S * P) * h * Sinc((l1 - S) * h)
        B[2, j] = -A[j, 3] / S
        B[3, j] = A[j, 2] / S
    d = {n: sym[f"drum_{n}"] for n in ("E", "rho", "area", "inertia", "radius")}
    M[2, 2] = M[3, 3] = sp.pi * d["radius"] * d["rho"] * d["area"] * (1 + 1 / S**2)
    K[2, 2] = K[3, 3] = sp.pi * d["E"] * d["inertia"] * (S**2 - 1) ** 2 / d["radius"] ** 3
    for p in ("ss", "sp"):
        h, P = sym[f"{p}_half_arc"], sym[f"{p}_mid"]
        A[2, 2] -= h - sp.sin(2 * S * h) * sp.cos(2 * S * P) / (2 * S)
        A[3, 3] -= h + sp.sin(2 * S * h) * sp.cos(2 * S * P) / (2 * S)
        A[2, 3] += sp.sin(2 * S * h) * sp.sin(2 * S * P) / (2 * S)
    A[3, 2] = A[2, 3]
    outputs = (Output("M", "mass", M), Output("K", "stiffness", K), Output("A", "lining", A), Output("B", "friction", B))
    return Kernel(f"matrices_{field}_{family}", f"Toy kernel {field} {family}.", args, outputs,
                  key=(("field", field), ("family", family)))


def toy_set(**kw):
    kernels = [toy(f, fam, **kw) for f in ("paper", "radial") for fam in ("symmetric", "antisymmetric")]
    entries = []
    for k in kernels:
        field, family = k.name.split("_")[1:]
        for o in k.outputs:
            for i in range(4):
                for j in range(4):
                    entries.append(AppendixEntry(f"{o.name.lower()}{i + 1}{j + 1}", (field, family),
                                                 r"\int_{-h}^{h} \Phi^{2}\,d\psi", o.expr[i, j], "same as printed"))
    return kernels, Appendix(tuple(entries), kernels[0].args, levels=("field", "family"), json_key="fields")


TOY_DOCS = {"numpy": "Toy kernels.", "c": "Toy kernels.", "appendix": "# Toy appendix"}


def toy_catalog(kernels, appendix, **kw):
    """The toy kernels as the package brakegen_kernels with one shared interface (like derivations/)."""
    return Catalog("brakegen_kernels", 1, "toy matrices", TOY_DOCS, tuple(kernels), appendix, **{"shared_interface": True, **kw})


def random_points(n, seed=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.5, 1.5, size=(n, 24))
    X[:, 0] = rng.integers(2, 9, size=n)
    for base in (6, 15):
        X[:, base + 5] = np.radians(rng.uniform(30, 85, size=n))  # half arc
        X[:, base + 6] = rng.uniform(-np.pi, np.pi, size=n)  # mid
        X[:, base + 7] = rng.uniform(1.5, 8.0, size=n)  # lam1
        X[:, base + 8] = np.sqrt(X[:, base + 7] ** 2 - 2)  # lam3
    X[:3, 13] = X[:3, 0]  # exactly resonant: S = lam1
    return X


def _mp_sinc(x):
    return mpmath.mpf(1) if x == 0 else mpmath.sin(x) / x


def reference(kernel, X, dps=40):
    """The kernel's SymPy outputs (no CSE) evaluated with mpmath, one point per row of X."""
    symbols = [a.symbol for a in kernel.args]
    funcs = [sp.lambdify(symbols, o.expr, modules=[{"Sinc": _mp_sinc}, "mpmath"]) for o in kernel.outputs]
    out = np.empty((len(X), len(funcs), 4, 4))
    with mpmath.workdps(dps):
        for p, row in enumerate(X):
            point = [mpmath.mpf(float(v)) for v in row]
            for o, f in enumerate(funcs):
                out[p, o] = np.array(f(*point).tolist(), dtype=float)
    return out


def assert_close_matrices(got, ref, rtol):
    """|got − ref| ≤ rtol · max|ref| per point and matrix (the max norm of that matrix)."""
    scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
    err = np.abs(got - ref) / scale
    assert np.max(err) <= rtol, f"max relative error {np.max(err):.3g} > {rtol}"


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The toy kernel set emitted into a temporary folder, its package imported."""
    kernels, appendix = toy_set()
    out = tmp_path_factory.mktemp("gen")
    g = pipeline.generate(toy_catalog(kernels, appendix), TEMPLATES, sources={"derivations/toy.py": b"toy"})
    write.write(g.files, out)
    spec = importlib.util.spec_from_file_location("toy_kernels", out / "brakegen_kernels" / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return kernels, g, out, module


# ----------------------------------------------------------------------------------- lower


def test_undeclared_symbol_is_refused_by_name():
    k = toy()
    stray = sp.Symbol("mu_stray")
    M = k.outputs[0].expr.copy()
    M[1, 1] = M[1, 1] * stray
    bad = Kernel(k.name, k.doc, k.args, (Output("M", "mass", M),) + k.outputs[1:])
    with pytest.raises(lower.LoweringError, match=r"M\[1,1\].*undeclared symbol\(s\) mu_stray"):
        lower.lower(bad)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: a[:3] + (a[1],) + a[4:], "declared twice"),
        (lambda a: (Arg(a[0].symbol, "t3", "1", "x"),) + a[1:], "reserved"),
        (lambda a: (Arg(a[0].symbol, "out", "1", "x"),) + a[1:], "reserved"),
        (lambda a: (Arg(a[0].symbol, "cosh", "1", "x"),) + a[1:], "reserved"),
        (lambda a: (Arg(a[0].symbol, "M", "1", "x"),) + a[1:], "reserved"),
        (lambda a: (Arg(a[0].symbol, "2S", "1", "x"),) + a[1:], "not a plain identifier"),
    ],
)
def test_bad_argument_lists_are_refused(change, message):
    k = toy()
    with pytest.raises(lower.LoweringError, match=message):
        lower.lower(Kernel(k.name, k.doc, change(k.args), k.outputs))


@pytest.mark.parametrize(
    "element, message",
    [
        (lambda x: sp.Piecewise((x, x > 1), (0, True)), "Piecewise"),
        (lambda x: sp.Integral(x, (x, 0, 1)) + x, "Integral"),
        (lambda x: sp.besselj(0, x), "no printer"),
    ],
)
def test_unprintable_outputs_are_refused(element, message):
    k = toy()
    x = k.args[1].symbol
    M = k.outputs[0].expr.copy()
    M[0, 1] = element(x)
    with pytest.raises(lower.LoweringError, match=message):
        lower.lower(Kernel(k.name, k.doc, k.args, (Output("M", "mass", M),)))


def test_cse_is_a_rewriting_of_the_outputs():
    """Temporaries substituted back give the derived outputs: equal at 60 digits at a random point."""
    k = toy()
    low = lower.lower(k)
    assert 0 < low.ops < low.ops_raw
    back = {}
    for t, e in low.temporaries:
        back[t] = e.xreplace(back)
    rename = {s: a.symbol for s, a in zip(low.symbols, k.args)}
    point = {a.symbol: sp.Rational(int(v * 1000), 1000) for a, v in zip(k.args, random_points(1, seed=7)[0])}
    for o_low, o in zip(low.outputs, k.outputs):
        for e_low, e in zip(o_low.elements, o.expr):
            rebuilt = e_low.xreplace(back).xreplace(rename)
            a = sp.N(rebuilt.xreplace(point).rewrite(sp.sin), 60)
            b = sp.N(sp.sympify(e).xreplace(point).rewrite(sp.sin), 60)
            assert abs(a - b) <= sp.Float("1e-50") * (1 + abs(b))


def test_lowering_keeps_the_declared_order_and_zero_structure():
    k = toy(reverse_symbol_names=True)
    low = lower.lower(k)
    assert [s.name for s in low.symbols] == NAMES
    assert all(low.used)
    M = low.outputs[0]
    assert M.is_zero == tuple(e == 0 for e in k.outputs[0].expr)


# ---------------------------------------------------------------------------------- printers


X = sp.Symbol("x", positive=True)
Y = sp.Symbol("y", real=True)
PRINT_CASES = [
    3 * Y / X**2 + X**2 / 3 - sp.pi * sp.sin(X) ** 2,
    -1 / (2 * X**3) + (X + Y) ** 4 - 1 / (X * Y) ** 2,
    X**7 + X ** sp.Rational(1, 2) + sp.exp(-X) * sp.cosh(Y),
    Sinc(X - 2) ** 2 / X + Sinc(Y * 0) + sp.Float("0.1") * Y,
]


@pytest.mark.parametrize("expr", PRINT_CASES)
def test_python_printer_evaluates_to_the_expression(expr):
    code = printers.python_code(expr)
    env = {"numpy": np, "sinc": lambda v: np.where(v == 0, 1.0, np.sin(v) / np.where(v == 0, 1.0, v)), "x": 1.37, "y": -0.61}
    got = float(eval(code, env))
    ref = float(expr.subs({X: sp.Rational(137, 100), Y: sp.Rational(-61, 100)}).rewrite(sp.sin).evalf(30))
    assert math.isclose(got, ref, rel_tol=1e-14)
    assert "**2" not in code and "**3" not in code and "**(-2" not in code


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_printer_evaluates_to_the_expression(tmp_path):
    body = "\n".join(f"double f{i}(double x, double y) {{ return {printers.c_code(e)}; }}" for i, e in enumerate(PRINT_CASES))
    src = tmp_path / "p.c"
    src.write_text(
        "#include <math.h>\nstatic double brakegen_sinc(double x) { return x == 0.0 ? 1.0 : sin(x) / x; }\n" + body + "\n"
    )
    lib = tmp_path / "p.so"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-fPIC", "-shared", str(src), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    for i, e in enumerate(PRINT_CASES):
        f = getattr(dll, f"f{i}")
        f.restype = ctypes.c_double
        f.argtypes = [ctypes.c_double, ctypes.c_double]
        ref = float(e.subs({X: sp.Rational(137, 100), Y: sp.Rational(-61, 100)}).rewrite(sp.sin).evalf(30))
        assert math.isclose(f(1.37, -0.61), ref, rel_tol=1e-14)
    text = src.read_text()
    assert "M_PI" not in text and "pow(x, 2)" not in text and "pow(x, 3)" not in text


def test_latex_and_text_print_sinc_by_name():
    assert r"\operatorname{sinc}" in printers.latex(Sinc(X))
    assert printers.text(Sinc(X) * 2) == "2*sinc(x)"


# ------------------------------------------------------------------------------ emit, write


def test_templates_are_strict(tmp_path):
    (tmp_path / "t.jinja").write_text("{{ defined }} {{ missing }}\n")
    env = emit.environment(tmp_path)
    with pytest.raises(jinja2.UndefinedError):
        env.get_template("t.jinja").render(defined=1)


def test_every_file_opens_with_the_fixed_preamble(generated):
    _, g, out, _ = generated
    for name, text in g.files.items():
        # JSON has no comments: there the preamble is the first key, on the second line
        first = text.splitlines()[1 if name.endswith(".json") else 0]
        assert "generated by brakegen from derivations/toy.py via " in first, name
        assert "do not edit" in first, name
        assert str(out) not in text and str(ROOT) not in text, name
        assert sp.__version__ not in first, name


def test_manifest_hashes_every_output_and_input(generated):
    import json

    _, g, out, _ = generated
    manifest = json.loads((out / write.MANIFEST).read_text())
    assert set(manifest["outputs"]) == set(g.files) - {write.MANIFEST}
    for name, digest in manifest["outputs"].items():
        assert write.sha256((out / name).read_bytes()) == digest
    assert manifest["inputs"] == {"derivations/toy.py": write.sha256(b"toy")}


def test_generated_numpy_matches_mpmath_reference(generated):
    kernels, _, _, module = generated
    X = random_points(40)
    for k in kernels:
        field, family = k.name.split("_")[1:]
        got = np.stack(module.KERNELS[(field, family)](*X.T), axis=1)
        assert_close_matrices(got, reference(k, X), 1e-13)


def test_generated_numpy_broadcasts(generated):
    _, _, _, module = generated
    X = random_points(6)
    columns = [X[:, k] for k in range(24)]
    columns[0] = np.array([[2.0], [3.0]])  # (2, 1) against (6,) → (2, 6)
    M, K, A, B = module.matrices_radial_symmetric(*columns)
    assert M.shape == K.shape == A.shape == B.shape == (2, 6, 4, 4)
    single = module.matrices_radial_symmetric(*[c[1, 0] if c.ndim == 2 else c[4] for c in columns])
    for full, one in zip((M, K, A, B), single):
        np.testing.assert_array_equal(full[1, 4], one)
    assert module.ARGUMENTS == tuple(NAMES)


def test_compare_reports_a_diff_with_the_file_name(generated, tmp_path):
    _, g, out, _ = generated
    shutil.copytree(out, tmp_path / "copy")
    assert write.compare(g.files, tmp_path / "copy") == ""
    target = tmp_path / "copy" / "brakegen_kernels" / "brakegen_kernels.c"
    target.write_text(target.read_text().replace("out[0] =", "out[0] = 1.0 +"))
    diff = write.compare(g.files, tmp_path / "copy")
    assert "brakegen_kernels/brakegen_kernels.c" in diff and diff.count("\n-") >= 1


def test_write_removes_only_files_it_wrote_before(generated, tmp_path):
    _, g, _, _ = generated
    write.write(g.files, tmp_path)
    (tmp_path / "unrelated.txt").write_text("keep me")
    fewer = {k: v for k, v in g.files.items() if k != "appendix.md"}
    fewer[write.MANIFEST] = g.files[write.MANIFEST].replace('"appendix.md"', '"gone.md"')
    write.write(fewer, tmp_path)
    assert not (tmp_path / "appendix.md").exists()
    assert (tmp_path / "unrelated.txt").exists()


def test_emit_refuses_kernels_with_different_arguments():
    kernels, appendix = toy_set()
    low = [lower.lower(k) for k in kernels]
    k = kernels[1]
    shuffled = Kernel(k.name, k.doc, (k.args[1], k.args[0]) + k.args[2:], k.outputs)
    with pytest.raises(emit.EmitError, match="arguments differ"):
        emit.emit([low[0], lower.lower(shuffled)], toy_catalog(kernels, appendix), emit.Provenance(()), TEMPLATES)


def test_appendix_forms_print_in_every_format(generated):
    kernels, g, _, module = generated
    import json

    data = json.loads(g.files[emit.appendix_json_path("brakegen_kernels")])
    entry = data["fields"]["radial"]["symmetric"]["a13"]
    assert set(entry) == {"tex_name", "integral", "paper", "text", "latex", "python", "c"}
    X = random_points(3)
    env = {"numpy": np, "sinc": module.sinc, **{n: X[:, k] for k, n in enumerate(NAMES)}}
    A = module.matrices_radial_symmetric(*X.T)[2]
    np.testing.assert_allclose(eval(entry["python"], env), A[:, 0, 2], rtol=1e-13)
    assert "brakegen_sinc(" in entry["c"] and r"\operatorname{sinc}" in entry["latex"]


def test_sinc_helper_is_exact_and_silent(generated):
    _, _, _, module = generated
    with np.errstate(all="raise"):
        x = np.array([0.0, -0.0, 1e-300, 1e-9, 0.5, -3.0])
        got = module.sinc(x)
    ref = [1.0, 1.0, 1.0, 1.0, math.sin(0.5) / 0.5, math.sin(-3.0) / -3.0]
    np.testing.assert_allclose(got, ref, rtol=1e-16, atol=0)
    assert float(module.sinc(0.0)) == 1.0


def test_small_powers_repeat_a_name_never_a_computation():
    """After lowering, every base of x**n (2 <= |n| <= 8) is a symbol, so x*x*… recomputes nothing."""
    low = lower.lower(toy())
    exprs = [e for _, e in low.temporaries] + [e for o in low.outputs for e in o.elements]
    powers = [p for e in exprs for p in e.atoms(sp.Pow) if p.exp.is_Integer and 2 <= abs(p.exp) <= lower.MAX_EXPANDED_POWER]
    assert powers, "the toy kernel has small powers"
    assert all(p.base.is_Symbol for p in powers)
    names = [str(t) for t, _ in low.temporaries]
    assert names == [f"t{k}" for k in range(len(names))]  # renumbered in definition order
    defined = set(low.symbols)
    for t, e in low.temporaries:  # each temporary uses only arguments and earlier temporaries
        assert e.free_symbols <= defined, t
        defined.add(t)


def test_appendix_notes_are_listed_in_the_document():
    kernels, appendix = toy_set()
    noted = Appendix(appendix.entries, appendix.args, notes=("eq. 2: the sign of B2 is wrong",),
                     levels=appendix.levels, json_key=appendix.json_key)
    g = pipeline.generate(toy_catalog(kernels, noted), TEMPLATES, sources={"derivations/toy.py": b"toy"})
    assert "- eq. 2: the sign of B2 is wrong\n" in g.files["appendix.md"]
    plain = pipeline.generate(toy_catalog(kernels, appendix), TEMPLATES, sources={"derivations/toy.py": b"toy"})
    assert "Errata that concern every entry" not in plain.files["appendix.md"]


def test_docs_that_would_break_the_files_are_refused():
    kernels, appendix = toy_set()
    k = kernels[0]
    broken = Kernel(k.name, "ends the comment */ early", k.args, k.outputs)
    with pytest.raises(emit.EmitError, match="documentation"):
        emit.emit([lower.lower(broken)], toy_catalog([broken], appendix), emit.Provenance(()), TEMPLATES)
