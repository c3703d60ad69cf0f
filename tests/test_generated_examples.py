"""The two examples (examples/) run as a user would run them, checked against the runtime.

References: the λ's of ``brakegen.shoe.characteristic_values`` (Brent's method, independent of
the example's own bisection) and the generated NumPy module at the inputs the examples report.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

GENERATED = ROOT / "generated"
PACKAGE = GENERATED / "brakegen_kernels"
CC = shutil.which("cc") or shutil.which("gcc")


def _rel(got, ref):
    return np.max(np.abs(np.asarray(got) - ref)) / np.max(np.abs(ref))


def test_python_example_uses_the_generated_package_alone(tmp_path):
    import brakegen_kernels

    from brakegen import shoe

    arcs = [90.0, 132.0, 165.0]
    # only generated/ on the path: the example cannot import brakegen
    env = dict(os.environ, PYTHONPATH=str(GENERATED))
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "kernels_from_python.py"), "--order", "3", "--json", *map(str, arcs)],
        env=env, capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    points = json.loads(proc.stdout)
    assert [p["arc_deg"] for p in points] == arcs
    for p in points:
        args = p["args"]
        assert list(args) == list(brakegen_kernels.ARGUMENTS)
        lam1, lam3 = shoe.characteristic_values(math.radians(p["arc_deg"]), 1, "symmetric")
        assert math.isclose(args["ss_lam1"], lam1, rel_tol=1e-13) and math.isclose(args["sp_lam3"], lam3, rel_tol=1e-12)
        assert args["S"] == 3.0 and math.isclose(args["sp_half_arc"], math.radians(p["arc_deg"]) / 2)
        ref = brakegen_kernels.matrices_radial_symmetric(**args)
        for name, matrix in zip("MKAB", ref):
            assert _rel(p[name], matrix) <= 1e-15, name
    text = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "kernels_from_python.py"), "132"],
        env=env, capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )
    assert text.returncode == 0 and "lambda1 = 2.18" in text.stdout, text.stderr


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_c_example_compiles_strictly_and_prints_the_kernel(tmp_path):
    import brakegen_kernels

    from brakegen import shoe

    exe = tmp_path / "kernels_from_c"
    subprocess.run(
        [CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", f"-I{PACKAGE}",
         str(ROOT / "examples" / "kernels_from_c.c"), str(PACKAGE / "brakegen_kernels.c"), "-lm", "-o", str(exe)],
        check=True,
    )
    lam1, lam3 = shoe.characteristic_values(math.radians(140.0), 1, "symmetric")
    proc = subprocess.run([str(exe), "4", "140", repr(lam1), repr(lam3)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    inputs = [float(line.split(" = ")[1]) for line in lines[:24]]
    assert inputs[0] == 4.0 and inputs[13] == lam1 and math.isclose(inputs[11], math.radians(70.0))
    printed, rest = {}, lines[24:]
    for m in range(4):
        assert rest[5 * m] == f"{'MKAB'[m]} ="
        printed["MKAB"[m]] = np.array([[float(v) for v in rest[5 * m + 1 + i].split()] for i in range(4)])
    ref = brakegen_kernels.matrices_radial_symmetric(*inputs)
    for name, matrix in zip("MKAB", ref):
        assert _rel(printed[name], matrix) <= 1e-13, name
    bad = subprocess.run([str(exe), "4", "x"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "usage" in bad.stderr
