"""`brakegen sweep` of a basis = "ritz" brake (brakegen.ritz_sweep).

References: the complex modes of the same brake at each point computed another way
(ritz_analysis.operating_modes: complex_modes of the assembled system, not the sweep's batched
reduced eigvals), and the onsets of `brakegen stability` (the scan of stability.onset): the
sweep's growth rate must be 0 just below each onset and > 0 just above it.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from conftest import assert_usage_error

RITZ = ('\n[model.ritz]\ndrum_orders = [0, 1, 2, 3, 4, 5, 6]\n'
        'shoe_modes = { symmetric = 1, antisymmetric = 1, rigid = true }\n')
DAMPING = "damping = { drum = 0.01, leading = 0.02, trailing = 0.02 }"


def ritz_file(tmp_path, name="ritz.toml", damping=None):
    from brakegen import params

    text = params.reference_text("paper")
    if damping is not None:
        old = "damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }"
        assert text.count(old) == 1
        text = text.replace(old, damping)
    text = text.replace("\n[model]\n", '\n[model]\nbasis = "ritz"\n', 1) + RITZ
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def rows(out):
    assert out.status == 0, out.stderr
    return list(csv.DictReader(io.StringIO(out.stdout)))


def largest_growth(brake):
    """max σ (and its Hz) of the operating modes below f_max, the free shoes' rotation drift left
    out (the sweep condenses it); undamped, σ = 0 where nothing grows."""
    from brakegen import ritz_analysis
    from brakegen.stability.band import growing

    modes = ritz_analysis.operating_modes(brake)
    s = np.array([m.growth_rate + 2j * math.pi * m.frequency_hz for m in modes])
    s = s[np.abs(s) > 1e-6 * np.abs(s).max()]  # the free rotations' s = 0 drift: not a vibration
    if brake.model.damping.drum == 0:
        s = np.where(growing(s), s, 1j * s.imag)
    k = int(np.argmax(s.real))
    return float(s.real[k]), float(s.imag[k] / (2 * math.pi))


@pytest.mark.parametrize("damped", [False, True])
def test_growth_equals_the_complex_modes_at_each_point(cli, tmp_path, damped):
    from brakegen import params

    path = ritz_file(tmp_path, damping=DAMPING if damped else None)
    got = rows(cli("sweep", "--params", path, "--vary", "friction=0.1:0.7:4", "--vary", "lining.E=1.5e8,3e8"))
    brake = params.load(path)
    assert len(got) == 8
    for r in got:
        b = brake.with_value("friction", float(r["friction"])).with_value("lining.E", float(r["lining.E"]))
        sigma, f = largest_growth(b)
        assert math.isclose(float(r["growth_rate"]), sigma, rel_tol=1e-7, abs_tol=1e-6 * abs(sigma) + 1e-9)
        if sigma > 0 or damped:
            assert math.isclose(float(r["frequency_hz"]), f, rel_tol=1e-9)


def test_growth_switches_on_at_the_onsets_of_stability(cli, tmp_path):
    path = ritz_file(tmp_path)
    out = cli("stability", "--params", path, "--json", "--mu-max", "0.9")
    assert out.status == 0, out.stderr
    first = json.loads(out.stdout)["onsets"][0]["mu_c"]
    mus = [first * (1 - 1e-4), first * (1 + 1e-4)]
    got = rows(cli("sweep", "--params", path, "--vary", "friction=" + ",".join(map(repr, mus))))
    assert float(got[0]["growth_rate"]) == 0.0 and got[0]["frequency_hz"] == "nan"
    assert float(got[1]["growth_rate"]) > 0.0


def test_slow_axis_reassembles_and_json_names_the_basis(cli, tmp_path):
    from brakegen import params

    path = ritz_file(tmp_path)
    out = cli("sweep", "--params", path, "--vary", "drum.E=1.9e11,2.2e11", "--vary", "friction=0.3,0.5", "--json")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["basis"] == "ritz" and "drum_orders" not in data
    assert data["columns"] == ["drum.E", "friction", "growth_rate", "frequency_hz"]
    brake = params.load(path)
    for row in data["rows"]:
        sigma, _ = largest_growth(brake.with_value("drum.E", row[0]).with_value("friction", row[1]))
        assert math.isclose(row[2], sigma, rel_tol=1e-7)


def test_ritz_sweep_bad_input(cli, tmp_path):
    path = ritz_file(tmp_path)
    assert_usage_error(cli("sweep", "--params", path, "--vary", "friction=0:1:3", "--orders", "2-4"), "--orders")
    assert_usage_error(cli("sweep", "--params", path, "--vary", "friction=0:1:3", "--backend", "c"), "--backend c")
    assert_usage_error(cli("sweep", "--params", path, "--vary", "lining.E=-1,2"), "lining.E")
