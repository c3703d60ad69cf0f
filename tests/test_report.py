"""The main job and the analysis commands: content against independent numbers, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg

from brakegen import params, paper
from brakegen.assembly import assemble
from conftest import assert_usage_error


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    from brakegen.cli import main

    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--out", str(out)]) == 0
    return out


def test_report_files(report_dir):
    names = sorted(p.name for p in report_dir.iterdir())
    assert names == ["mode_coupling.png", "mode_shapes_S2.png", "mode_shapes_S3.png", "mode_shapes_S4.png",
                     "mode_shapes_S5.png", "report.md", "stability_map.png"]
    for name in names:
        if name.endswith(".png"):
            assert (report_dir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (report_dir / "report.md").read_text()
    for name in names:
        if name.endswith(".png"):
            assert f"]({name})" in text  # every figure is referenced by the report


def test_report_reproduces_table1_and_quotes_table2(report_dir):
    text = (report_dir / "report.md").read_text()
    assert "exact 10/10, improved 10/10, okamura 9/10" in text
    for value in paper.TABLE2["measurement"]:
        assert str(value) in text


def test_report_frequencies_are_the_eigenvalues(report_dir):
    """Every μ = 0 frequency in the report is √(eig(K − L·A, M))/2π of the assembled model."""
    text = (report_dir / "report.md").read_text()
    for model in assemble(params.reference()):
        lam = scipy.linalg.eigh(model.lining_stiffness, model.M, eigvals_only=True)
        for f in np.sqrt(lam) / (2 * math.pi):
            assert f"| {f:.2f} |" in text


def test_modes_json_schema(cli):
    r = cli("modes", "--json")
    assert r.status == 0
    data = json.loads(r.stdout)
    assert [o["S"] for o in data["drum_orders"]] == [2, 3, 4, 5]
    d = params.reference().drum
    for o in data["drum_orders"]:
        S = o["S"]
        ring = math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)) / (2 * math.pi)
        assert o["bare_ring_hz"] == pytest.approx(ring, rel=1e-12)
        assert len(o["modes"]) == 4
        for m in o["modes"]:
            assert set(m["energy"]) == {"drum", "leading", "trailing"}
            assert sum(m["energy"].values()) == pytest.approx(1.0)


def test_stability_json_matches_onset_definition(cli):
    """At μ_c − ε every order is stable, at μ_c + ε it grows (LAPACK, independently assembled)."""
    r = cli("stability", "--json")
    assert r.status == 0
    data = json.loads(r.stdout)
    found = 0
    for o, model in zip(data["drum_orders"], assemble(params.reference())):
        if o["mu_critical"] is None:
            continue
        found += 1
        mu = o["mu_critical"]
        for p, grows in ((mu * (1 - 1e-6), False), (mu * (1 + 1e-6), True)):
            lam = scipy.linalg.eigvals(model.stiffness(p), model.M)
            sigma = np.max(np.abs((1j * np.sqrt(lam.astype(complex))).real))
            assert (sigma > 1e-3) == grows, (o["S"], p, sigma)
    assert found >= 1


@pytest.mark.parametrize("command", ["report", "modes", "stability", "sweep"])
def test_bad_parameter_file_exits_2_and_writes_nothing(cli, tmp_path, command):
    bad = tmp_path / "brake.toml"
    bad.write_text(params.reference().to_toml().replace("E = 300000000.0", "E = -3.0"))
    out = tmp_path / "out"
    extra = {"report": ["--out", out], "sweep": ["--vary", "friction=0:1:3", "--out", out]}.get(command, [])
    result = cli(command, "--params", bad, *extra)
    assert_usage_error(result, "brake.toml", "lining.E")
    assert not out.exists()


def test_missing_parameter_file(cli, tmp_path):
    result = cli("modes", "--params", tmp_path / "nope.toml")
    assert_usage_error(result, "nope.toml")


def test_bad_mu_max(cli):
    assert_usage_error(cli("stability", "--mu-max", "-1"), "--mu-max")
    assert_usage_error(cli("report", "--mu-max", "abc"), "--mu-max")


@pytest.mark.parametrize(
    "args, fragments",
    [
        (("report", "--out", "{file}"), ("--out", "is a file, not a folder")),
        (("report", "--out", "{file}/sub"), ("--out", "is a file, not a folder")),
        (("sweep", "--vary", "friction=0:1:3", "--out", "{missing}/grid.csv"), ("--out", "does not exist")),
        (("sweep", "--vary", "friction=0:1:3", "--plot", "{missing}/map.png"), ("--plot", "does not exist")),
        (("sweep", "--vary", "friction=0:1:3", "--out", "{folder}"), ("--out", "is a folder")),
        (("shoe", "--arc", "132", "--plot", "{folder}"), ("--plot", "is a folder")),
    ],
)
def test_unwritable_outputs_are_refused_before_any_work(cli, tmp_path, args, fragments):
    afile = tmp_path / "afile"
    afile.write_text("keep\n")
    names = {"file": afile, "missing": tmp_path / "missing", "folder": tmp_path}
    result = cli(*(a.format(**names) for a in args))
    assert_usage_error(result, *fragments)
    assert result.stdout == ""  # nothing computed and printed before the refusal
    assert afile.read_text() == "keep\n" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
