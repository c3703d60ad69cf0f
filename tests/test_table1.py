"""`brakegen table1` against the paper's printed Table 1 (SPEC §7) and brute-force arc scans."""

from __future__ import annotations

import json
import math

import numpy as np

from brakegen import paper, shoe
from conftest import assert_usage_error


def _all_exact_reproduced(arc_deg):
    arc = math.radians(arc_deg)
    return all(
        abs(round(v, 2) - p) < 1e-9
        for row in paper.TABLE1
        for v, p in zip(shoe.characteristic_values(arc, row.order), row.exact)
    )


def test_text_output_at_132(cli):
    r = cli("table1")
    assert r.status == 0, r.stderr
    assert "exact 10/10, improved 10/10, okamura 9/10" in r.stdout
    assert "largest improved-method error: order 1" in r.stdout
    assert "12.85" in r.stdout and "misprint" in r.stdout


def test_json_entries_against_printed(cli):
    r = cli("table1", "--json")
    assert r.status == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["arc_deg"] == 132.0 and data["fit_arc"] is None
    assert {m: s["reproduced"] for m, s in data["summary"].items()} == {
        "exact": 10, "improved": 10, "okamura": 9}
    for row, printed in zip(data["rows"], paper.TABLE1):
        for method in ("exact", "improved", "okamura"):
            for i, name in enumerate(("lam1", "lam3")):
                e = row[method][name]
                assert e["printed"] == getattr(printed, method)[i]
                assert abs(e["difference"] - (e["computed"] - e["printed"])) < 1e-15
                # the one miss is Okamura λ3(5)
                assert e["reproduced"] == (not (method == "okamura" and name == "lam3" and row["order"] == 5))
    # improved-method error is largest at order 1 (and order 1 is > 1 % in λ1)
    err = [abs(e["improved"]["lam1_pct"]) for e in data["approximation_error"]]
    assert int(np.argmax(err)) == 0 and err[0] > 1.0


def test_fit_arc_interval_edges(cli):
    r = cli("table1", "--fit-arc", "--json")
    assert r.status == 0, r.stderr
    fit = json.loads(r.stdout)["fit_arc"]
    lo, hi = fit["lower_deg"], fit["upper_deg"]
    assert abs(lo - 131.98) < 0.005 and abs(hi - 132.02) < 0.005  # SPEC §2: 131.98°–132.02°
    assert lo < fit["least_squares_deg"] < hi
    # brute force: every arc in the interval reproduces all ten entries, just outside does not
    for a in np.linspace(lo + 1e-5, hi - 1e-5, 9):
        assert _all_exact_reproduced(a)
    assert not _all_exact_reproduced(lo - 1e-4)
    assert not _all_exact_reproduced(hi + 1e-4)
    text = cli("table1", "--fit-arc").stdout
    assert f"{lo:.3f}° … {hi:.3f}°" in text


def test_exact_values_decrease_with_arc():
    """fit_arc assumes each exact λ is monotone in the arc; check on 60°–250°."""
    arcs = np.radians(np.linspace(60.0, 250.0, 400))
    lam1, lam3 = shoe.characteristic_values(arcs, np.arange(1, 6)[:, None])
    assert np.all(np.diff(lam1, axis=1) < 0) and np.all(np.diff(lam3, axis=1) < 0)


def test_other_arc(cli):
    data = json.loads(cli("table1", "--arc", "120", "--json").stdout)
    assert data["arc_deg"] == 120.0
    assert data["summary"]["exact"]["reproduced"] < 10
    assert data["rows"][0]["exact"]["lam1"]["computed"] == shoe.characteristic_values(math.radians(120), 1)[0]


def test_bad_input(cli):
    assert_usage_error(cli("table1", "--arc", "0"), "--arc", "0 < arc < 360")
    assert_usage_error(cli("table1", "--arc", "360"), "--arc", "0 < arc < 360")
    assert_usage_error(cli("table1", "--arc", "-5"), "--arc")
    assert_usage_error(cli("table1", "--arc", "wide"), "--arc", "not a number")
    assert_usage_error(cli("table1", "--arc", "300"), "order 1", "λ3")
