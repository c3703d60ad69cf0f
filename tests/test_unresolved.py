"""What the onset scan could not resolve is never silent: its eigen-solves and the intervals it
accepted only because its budget (``max_evals``) ran out travel with every result — also an
empty one — and every command that lists onsets warns (one stderr line) and says so in --json.

References: the closed-form root of det(K0 + μK1) and the dense scan
(:mod:`brakegen.stability.dense`, which shares nothing with the tracking scan but the band) for
the onsets; the first grid of the scan (``n_scan`` intervals, each accepted unresolved when the
budget is gone before it is judged) for a forced count.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from conftest import assert_usage_error, flicker_system, paper_params

from brakegen.stability import Onsets, flutter_onsets
from brakegen.stability.dense import dense_onsets
from brakegen.stability.onset import MAX_EVALS, N_SCAN_UNDAMPED

WARNING = re.compile(r"^brakegen (\w+): warning: (.*) left (\d+) interval\(s\) unresolved after (\d+) eigen-solves "
                     r"\(budget --max-evals (\d+) per scan\): .* raise --max-evals")


def _warnings(stderr: str) -> list[re.Match]:
    return [m for m in (WARNING.match(line) for line in stderr.splitlines()) if m]


def test_a_divergences_round_off_pair_does_not_spend_the_budget():
    M, K0, K1, C, d = flicker_system()
    got = flutter_onsets(M, K0, K1, C, p_max=2.0)
    assert isinstance(got, Onsets) and got.max_evals == MAX_EVALS
    assert got.unresolved == 0  # (52 before the fix: every solve of the budget spent)
    assert got.evaluations < MAX_EVALS / 4
    # the one onset: the closed-form root μ = 1, to the round-off of λ (ε·λ_max / |dλ/dμ| = 7e-3)
    assert len(got) == 1 and got[0].mechanism == "divergence"
    assert abs(got[0].p - 1.0) <= 2.2e-16 * d.max()
    dense = dense_onsets(M, K0, K1, C, p_max=2.0)
    assert len(dense) == 1 and abs(dense[0].p - got[0].p) <= 2.2e-16 * d.max()


def test_an_empty_result_carries_what_the_scan_could_not_resolve():
    """Stable on [0, 2] (K0 + μK1 symmetric positive definite there: real ω² > 0, nothing
    grows — and the dense scan agrees): with a budget of one solve every interval of the first
    grid is accepted as it stands, so exactly n_scan are unresolved, and the empty list says so;
    with the default budget none."""
    K0 = np.array([[4.0, -1.0], [-1.0, 3.0]])
    K1 = np.array([[0.5, 0.2], [0.2, 0.1]])
    M = np.diag([1.0, 2.0])
    for p in np.linspace(0.0, 2.0, 21):
        assert np.all(np.linalg.eigvalsh(K0 + p * K1) > 0)
    assert dense_onsets(M, K0, K1, None, p_max=2.0) == []
    starved = flutter_onsets(M, K0, K1, p_max=2.0, max_evals=1)
    assert starved == [] and starved.unresolved == N_SCAN_UNDAMPED and starved.max_evals == 1
    assert starved.evaluations >= 1
    full = flutter_onsets(M, K0, K1, p_max=2.0)
    assert full == [] and full.unresolved == 0 and full.evaluations > starved.evaluations
    first = flutter_onsets(M, K0, K1, p_max=2.0, max_evals=1, first_only=True)
    assert first == [] and first.unresolved == N_SCAN_UNDAMPED


def test_max_evals_must_be_a_whole_number():
    from brakegen.errors import InputError

    M, K0, K1 = np.eye(2), np.diag([1.0, 2.0]), np.zeros((2, 2))
    for bad in (0, -3, 2.5, True):
        with pytest.raises(InputError, match="max_evals"):
            flutter_onsets(M, K0, K1, max_evals=bad)


@pytest.fixture(scope="module")
def small_ritz(tmp_path_factory):
    from brakegen import params

    text = params.reference_text("paper").replace("\n[model]\n", '\n[model]\nbasis = "ritz"\n', 1)
    text += ("\n[model.ritz]\ndrum_orders = [0, 1, 2, 3, 4]\n"
             "shoe_modes = { symmetric = 1, antisymmetric = 1, rigid = true }\n")
    path = tmp_path_factory.mktemp("unresolved") / "small.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_ritz_stability_warns_and_says_so_in_json(cli, small_ritz):
    from brakegen import params, ritz_analysis

    full = cli("stability", "--params", small_ritz, "--mu-max", "0.8", "--json")
    assert full.status == 0 and not _warnings(full.stderr)
    data = json.loads(full.stdout)
    assert data["scan"]["unresolved"] == 0 and data["scan"]["max_evals"] == MAX_EVALS
    # the default budget's onsets are the dense scan's
    sys_ = ritz_analysis.system(params.load(small_ritz))
    dense = [o for o in dense_onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=0.8, f_max_hz=1e4)
             if o.frequency_hz < 1e4]
    assert len(data["onsets"]) == len(dense) >= 1
    np.testing.assert_allclose([o["mu_c"] for o in data["onsets"]], [o.p for o in dense], rtol=1e-4)

    starved = cli("stability", "--params", small_ritz, "--mu-max", "0.8", "--json", "--max-evals", "20")
    assert starved.status == 0
    scan = json.loads(starved.stdout)["scan"]  # stdout is the JSON alone
    (w,) = _warnings(starved.stderr)
    assert w.group(1) == "stability" and w.group(2) == "the onset scan"
    assert (int(w.group(3)), int(w.group(4)), int(w.group(5))) == (scan["unresolved"], scan["evaluations"], 20)
    assert scan["unresolved"] > 0 and scan["max_evals"] == 20
    # the text output: the same one warning line, stdout without it
    text = cli("stability", "--params", small_ritz, "--mu-max", "0.8", "--max-evals", "20")
    assert len(_warnings(text.stderr)) == 1 and "warning" not in text.stdout


def test_paper_stability_names_the_orders_left_unresolved(cli):
    full = cli("stability", "--params", paper_params(), "--json")
    assert full.status == 0 and not _warnings(full.stderr)
    orders = json.loads(full.stdout)["drum_orders"]
    assert all(o["scan"]["unresolved"] == 0 for o in orders)
    starved = cli("stability", "--params", paper_params(), "--json", "--max-evals", "5")
    assert starved.status == 0
    orders = json.loads(starved.stdout)["drum_orders"]
    bad = [o for o in orders if o["scan"]["unresolved"]]
    assert bad and all(o["scan"]["max_evals"] == 5 for o in orders)
    (w,) = _warnings(starved.stderr)
    named = [int(S) for S in re.search(r"S = ([\d, ]+)", w.group(2)).group(1).split(",")]
    assert named == [o["S"] for o in bad]
    assert int(w.group(3)) == sum(o["scan"]["unresolved"] for o in bad)
    assert int(w.group(4)) == sum(o["scan"]["evaluations"] for o in bad)


@pytest.mark.parametrize("value", ["0", "-1", "1.5", "lots", "100000001"])
def test_a_bad_budget_is_one_error_line(cli, value):
    for command in (("stability",), ("sweep", "--vary", "friction=0:1:3"), ("report",),
                    ("montecarlo", "--scatter", "lining.E=uniform:2e8:3e8", "--samples", "2")):
        assert_usage_error(cli(*command, "--max-evals", value), "--max-evals")


def test_paper_montecarlo_has_no_budget_to_set(cli):
    r = cli("montecarlo", "--params", paper_params(), "--scatter", "lining.E=uniform:2e8:3e8", "--samples", "2",
            "--max-evals", "100")
    assert_usage_error(r, "--max-evals", "ritz")


def test_sweep_diagram_warns(cli, tmp_path):
    args = ("sweep", "--params", paper_params(), "--vary", "friction=0:1.2:4", "--out", tmp_path / "g.csv",
            "--plot", tmp_path / "m.png", "--quiet")
    assert not _warnings(cli(*args).stderr)
    r = cli(*args, "--max-evals", "5")
    assert r.status == 0 and (tmp_path / "m.png").exists()
    (w,) = _warnings(r.stderr)
    assert w.group(1) == "sweep" and int(w.group(5)) == 5


def test_montecarlo_ritz_column_summary_and_warning(cli, small_ritz, tmp_path):
    import csv

    base = ("montecarlo", "--params", small_ritz, "--scatter", "lining.E=uniform:2e8:3e8", "--samples", "3",
            "--seed", "1", "--scheduler", "synchronous", "--mu-max", "0.4", "--quiet", "--json")
    full = cli(*base, "--out", tmp_path / "a.csv")
    assert full.status == 0 and not _warnings(full.stderr)
    scan = json.loads(full.stdout)["scan"]
    assert scan["unresolved"] == 0 and scan["designs_unresolved"] == 0 and scan["max_evals"] == MAX_EVALS
    starved = cli(*base, "--out", tmp_path / "b.csv", "--max-evals", "15")
    assert starved.status == 0
    scan = json.loads(starved.stdout)["scan"]
    with open(tmp_path / "b.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    per = [int(r["unresolved"]) for r in rows]
    assert scan["unresolved"] == sum(per) > 0 and scan["designs_unresolved"] == sum(1 for u in per if u)
    (w,) = _warnings(starved.stderr)
    assert int(w.group(3)) == scan["unresolved"] and int(w.group(5)) == 15
    assert f"{scan['designs_unresolved']} of 3 designs" in w.group(2)
    # each design's count is that of its own scan (the design's file through `stability`)
    from brakegen import params

    for r, u in zip(rows, per):
        brake = params.load(small_ritz).with_value("lining.E", float(r["lining.E"]))
        from brakegen import ritz_analysis

        assert ritz_analysis.onsets(brake, mu_max=0.4, max_evals=15).unresolved == u


def test_report_sections_state_it(small_ritz):
    import warnings

    from brakegen import params, report, ritz_analysis
    from brakegen.errors import ScanWarning
    from brakegen.report_ritz import unresolved_note

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        md: list[str] = []
        _, lines = report._stability_section(params.load(paper_params()), md, 1.5, max_evals=5)
        assert any(line.startswith("**Unresolved:** the onset scan") for line in md)
        assert any(line.startswith("unresolved: ") for line in lines)
        ons = ritz_analysis.onsets(params.load(small_ritz), mu_max=0.8, max_evals=20)
        assert ons.unresolved > 0 and f"left {ons.unresolved} interval(s)" in unresolved_note(ons)
    assert sum(issubclass(w.category, ScanWarning) for w in caught) == 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        md = []
        report._stability_section(params.load(paper_params()), md, 1.5)
        assert not any("Unresolved" in line for line in md)
        assert unresolved_note(ritz_analysis.onsets(params.load(small_ritz), mu_max=0.8)) == ""
    assert not any(issubclass(w.category, ScanWarning) for w in caught)
