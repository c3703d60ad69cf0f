"""`brakegen shoe` against the printed Table 1, the classical frequency formula and bad input."""

from __future__ import annotations

import json
import math

import pytest
from conftest import assert_usage_error

from brakegen import paper

MATERIAL = dict(E=206e9, rho=7850.0, area=330e-6, inertia=3.5135e-8, radius=0.0853)
MATERIAL_ARGS = [x for k, v in MATERIAL.items() for x in (f"--{k}", str(v))]


@pytest.mark.parametrize("method", ["exact", "improved"])
def test_json_reproduces_printed_table1(cli, method):
    r = cli("shoe", "--arc", "132", "--family", "symmetric", "--orders", "1-5", "--method", method, "--json")
    assert r.status == 0, r.stderr
    data = json.loads(r.stdout)
    assert [m["order"] for m in data["modes"]] == [1, 2, 3, 4, 5]
    assert data["material"] is None and data["plot"] is None
    for m, row in zip(data["modes"], paper.TABLE1):
        assert (round(m["lam1"], 2), round(m["lam3"], 2)) == getattr(row, method)
        assert m["frequency_hz"] is None
        assert abs(m["alpha"] ** 2 - m["omega"]) < 1e-12 * m["omega"]


def test_frequency_from_material(cli):
    r = cli("shoe", "--arc", "132", "--orders", "1,3", "--json", *MATERIAL_ARGS)
    assert r.status == 0, r.stderr
    data = json.loads(r.stdout)
    K = math.sqrt(MATERIAL["E"] * MATERIAL["inertia"] / (MATERIAL["rho"] * MATERIAL["area"] * MATERIAL["radius"] ** 4))
    for m in data["modes"]:
        omega = m["lam1"] ** 2 - 1.0  # exact roots: Ω = α² = λ1² − 1
        assert abs(m["omega"] - omega) < 1e-12 * omega
        assert abs(m["frequency_hz"] - K * omega / (2 * math.pi)) < 1e-9 * m["frequency_hz"]
    text = cli("shoe", "--arc", "132", "--orders", "1", *MATERIAL_ARGS).stdout
    assert "f (Hz)" in text and f"{data['modes'][0]['frequency_hz']:.2f}" in text


def test_antisymmetric_text(cli):
    r = cli("shoe", "--arc", "90", "--family", "antisymmetric", "--orders", "2", "--method", "okamura")
    assert r.status == 0, r.stderr
    assert "antisymmetric family, okamura method, arc 90°" in r.stdout


def test_plot_written(cli, tmp_path):
    out = tmp_path / "modes.png"
    r = cli("shoe", "--arc", "132", "--orders", "1-3", "--plot", str(out), "--json")
    assert r.status == 0, r.stderr
    assert json.loads(r.stdout)["plot"] == str(out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    img = matplotlib.image.imread(str(out))
    assert img.shape[0] > 100 and img.shape[1] > 300
    assert [p.name for p in tmp_path.iterdir()] == ["modes.png"]  # no temporary left behind


def test_help_and_plot_in_fresh_interpreter(cli_subprocess, tmp_path):
    r = cli_subprocess("shoe", "--help")
    assert r.status == 0
    for fragment in ("degrees", "--json schema", "frequency_hz", "kg/m³", "Ω = α²"):
        assert fragment in r.stdout
    r = cli_subprocess("shoe", "--orders", "2", "--family", "antisymmetric", "--plot", "a.png", cwd=tmp_path)
    assert r.status == 0, r.stderr
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--arc", "0"], ["--arc", "0 < arc < 360"]),
        (["--arc", "360"], ["--arc", "0 < arc < 360"]),
        (["--arc", "-10"], ["--arc"]),
        (["--arc", "abc"], ["--arc", "not a number"]),
        (["--arc", "nan"], ["--arc"]),
        (["--orders", "0"], ["--orders", ">= 1"]),
        (["--orders", "1-x"], ["--orders"]),
        (["--orders", "3-1"], ["--orders"]),
        (["--family", "sym"], ["--family", "symmetric", "antisymmetric"]),
        (["--method", "newton"], ["--method", "exact", "improved", "okamura"]),
        (["--E", "-1", "--rho", "1", "--area", "1", "--inertia", "1", "--radius", "1"], ["--E", "> 0"]),
        (["--E", "2e11", "--rho", "7850"], ["--area", "--inertia", "--radius", "missing"]),
        (["--plot", "modes.txt"], ["--plot", ".png"]),
        (["--plot", "no/such/folder/m.png"], ["--plot", "does not exist"]),
        (["--orders", "1-13", "--plot", "m.png"], ["--plot", "12"]),
        (["--arc", "300", "--orders", "1"], ["order 1", "λ3"]),
    ],
)
def test_bad_input(cli, args, fragments, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert_usage_error(cli("shoe", *args), *fragments)
    assert list(tmp_path.iterdir()) == []
