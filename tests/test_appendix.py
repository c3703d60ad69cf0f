"""``brakegen appendix``: the derived closed forms, printed four ways.

References: the generated kernels (which went through CSE, so the printed raw forms are an
independent path to the same numbers), a C compiler for the C forms, and the entry list of the
derived appendix.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from conftest import ROOT, assert_usage_error

CC = shutil.which("cc") or shutil.which("gcc")
MATRICES = {"m": 0, "k": 1, "a": 2, "b": 3}


def _point():
    from test_kernels import random_points

    return random_points(12, seed=31)  # the last 6 points are (near-)resonant


def _kernel_entries(field, family, X, name):
    import brakegen_kernels

    out = brakegen_kernels.KERNELS[(field, family)](*X.T)
    return out[MATRICES[name[0]]][:, int(name[1]) - 1, int(name[2]) - 1]


def test_all_entries_by_default_in_order(cli):
    data = json.loads((ROOT / "generated" / "brakegen_kernels" / "appendix.json").read_text())
    result = cli("appendix")
    assert result.status == 0
    names = [line.split(" = ", 1)[0] for line in result.stdout.splitlines()]
    assert names == [n for n in data["names"] if n in data["fields"]["radial"]["symmetric"]]
    assert {"m11", "k33", "a13", "b44"} <= set(names)


@pytest.mark.parametrize("field", ["paper", "radial"])
@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
def test_python_forms_evaluate_to_the_kernels(cli, field, family):
    import brakegen_kernels

    result = cli("appendix", "--format", "python", "--field", field, "--family", family, "--json")
    assert result.status == 0
    forms = json.loads(result.stdout)
    X = _point()
    env = {"numpy": np, "sinc": brakegen_kernels.sinc, **{n: X[:, k] for k, n in enumerate(brakegen_kernels.ARGUMENTS)}}
    for name, form in forms.items():
        got = np.broadcast_to(eval(form, env), (len(X),))
        ref = _kernel_entries(field, family, X, name)
        scale = np.max(np.abs(np.stack(brakegen_kernels.KERNELS[(field, family)](*X.T), axis=1)[:, MATRICES[name[0]]]), axis=(-2, -1))
        assert np.all(np.abs(got - ref) <= 1e-13 * scale), name


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_c_forms_compile_and_evaluate_to_the_kernels(cli, tmp_path):
    import brakegen_kernels

    names = ["m11", "k22", "a13", "a34", "b31", "b44"]
    result = cli("appendix", *names, "--format", "c", "--field", "paper")
    assert result.status == 0
    lines = result.stdout.strip().splitlines()
    assert [line.split(" = ")[0] for line in lines] == names
    loads = "\n".join(f"    const double {n} = in[{k}];" for k, n in enumerate(brakegen_kernels.ARGUMENTS))
    stores = "\n".join(f"    double {line}\n    out[{k}] = {names[k]};" for k, line in enumerate(lines))
    src = tmp_path / "forms.c"
    src.write_text(
        "#include <math.h>\nstatic double brakegen_sinc(double x) { return x == 0.0 ? 1.0 : sin(x) / x; }\n"
        f"void forms(const double *in, double *out)\n{{\n{loads}\n{stores}\n}}\n"
    )
    lib = tmp_path / "forms.so"
    subprocess.run([CC, "-std=c99", "-O2", "-fPIC", "-shared", "-Wno-unused-variable", str(src), "-o", str(lib), "-lm"], check=True)
    import ctypes

    forms = ctypes.CDLL(str(lib)).forms
    X = _point()
    for p, row in enumerate(X):
        inp = (ctypes.c_double * 24)(*row)
        out = (ctypes.c_double * len(names))()
        forms(inp, out)
        for k, name in enumerate(names):
            ref = _kernel_entries("paper", "symmetric", X[p : p + 1], name)[0]
            matrix = np.stack(brakegen_kernels.KERNELS[("paper", "symmetric")](*X[p]), axis=0)[MATRICES[name[0]]]
            assert abs(out[k] - ref) <= 1e-13 * np.max(np.abs(matrix)), (name, p)


def test_latex_and_text_formats(cli):
    latex = cli("appendix", "a13", "--format", "latex", "--field", "paper")
    assert latex.status == 0 and latex.stdout.startswith("a13: ")
    assert r"\operatorname{sinc}" in latex.stdout
    text = cli("appendix", "a13", "m33")
    assert text.status == 0
    assert text.stdout.splitlines()[0].startswith("a13 = ") and "sinc(" in text.stdout
    assert "pi" in text.stdout.splitlines()[1]  # m33 = π l_d ρ_d A_d (1 + 1/S²)


def test_fields_and_families_differ(cli):
    outputs = {
        (f, fam): cli("appendix", "a13", "--field", f, "--family", fam, "--json").stdout
        for f in ("paper", "radial")
        for fam in ("symmetric", "antisymmetric")
    }
    assert len(set(outputs.values())) == 4


def test_unknown_entry_names_the_valid_ones(cli):
    result = cli("appendix", "m11", "x99")
    assert_usage_error(result, "x99", "m11", "b44")


@pytest.mark.parametrize("args, fragment", [(["--format", "rtf"], "rtf"), (["--field", "tangential"], "tangential")])
def test_bad_choices_are_usage_errors(cli, args, fragment):
    assert_usage_error(cli("appendix", *args), fragment)


def test_appendix_runs_without_sympy(tmp_path):
    code = textwrap.dedent(
        """
        import sys

        class NoSympy:
            def find_spec(self, name, path=None, target=None):
                if name == "sympy" or name.startswith("sympy."):
                    raise ImportError("sympy is blocked in this test")

        sys.meta_path.insert(0, NoSympy())
        from brakegen.cli import main
        raise SystemExit(main(["appendix", "b31", "--format", "c"]))
        """
    )
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), str(ROOT / "generated")]))
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("b31 = ") and proc.stdout.rstrip().endswith(";")
