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


@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
def test_plot_draws_the_normalised_shapes(cli, tmp_path, monkeypatch, family):
    """--plot draws, per order, the closed-form shape of SPEC §2 evaluated here from the printed
    λ's — Φ = cosh(λ3ψ)/cosh(λ3h) + c·cos(λ1ψ) (sinh/sin for the odd family), c =
    (λ3²+1)/((λ1²−1)·cos(λ1h)) (sin) — as radial displacement r − 1 = s·Φ(ψ), its tangential
    one t − θ with d(t − θ)/dψ = −s·Φ (inextensible ring), the largest |(u, v)| drawn at 10 % of
    the radius, and the λ's, Ω in the panel title. Read back from the Figure as written. Fails
    with the shapes of another order, a sign flip of v, the other family's shape."""
    import numpy as np
    from matplotlib.figure import Figure

    figures = []
    real = Figure.savefig

    def capture(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", capture)
    out = tmp_path / "m.png"
    r = cli("shoe", "--arc", "132", "--family", family, "--orders", "1-3", "--plot", str(out), "--json")
    assert r.status == 0, r.stderr
    data = json.loads(r.stdout)
    (fig,) = figures
    h = data["half_arc_rad"]
    assert h == pytest.approx(math.radians(66.0), rel=1e-15)
    panels = [ax for ax in fig.axes if ax.lines]
    assert len(panels) == 3
    even = family == "symmetric"
    for ax, m in zip(panels, data["modes"]):
        l1, l3 = m["lam1"], m["lam3"]
        assert ax.get_title().startswith(f"order {m['order']}: λ1 = {l1:.4f}, λ3 = {l3:.4f}\nΩ = {m['omega']:.4f}")
        (mode,) = [line for line in ax.lines if line.get_label() == "mode"]
        x, y = mode.get_xydata().T
        psi = np.linspace(-h, h, x.size)
        theta = 0.5 * math.pi + psi
        u = np.hypot(x, y) - 1.0
        v = np.unwrap(np.arctan2(y, x)) - theta
        if even:
            phi = np.cosh(l3 * psi) / np.cosh(l3 * h) + (l3**2 + 1) / ((l1**2 - 1) * np.cos(l1 * h)) * np.cos(l1 * psi)
        else:
            phi = np.sinh(l3 * psi) / np.sinh(l3 * h) + (l3**2 + 1) / ((l1**2 - 1) * np.sin(l1 * h)) * np.sin(l1 * psi)
        s = u[np.argmax(np.abs(phi))] / phi[np.argmax(np.abs(phi))]
        np.testing.assert_allclose(u, s * phi, atol=1e-9 * abs(s))
        dv = np.gradient(v, psi)
        # second-order differences on 601 points: error ≲ (Δψ)²·max|Φ''| ~ 1e-4·λ1²·|s|
        np.testing.assert_allclose(dv[1:-1], -s * phi[1:-1], atol=2e-5 * l1**2 * abs(s))
        assert np.max(np.hypot(u, v)) == pytest.approx(0.1, rel=1e-12)
