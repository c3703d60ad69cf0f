"""`brakegen table1` against the paper's printed Table 1 (SPEC §7) and brute-force arc scans."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from brakegen import paper, shoe
from conftest import assert_usage_error


def _all_exact_reproduced(arc_deg):
    arc = math.radians(arc_deg)
    return all(
        abs(round(v, 2) - p) < 1e-9
        for row in paper.TABLE1
        for v, p in zip(shoe.characteristic_values(arc, row.order), row.exact)
    )


@pytest.mark.parametrize("arc_deg", [132.0, 131.9])
def test_text_output_against_table1_and_the_roots(cli, arc_deg):
    """The text table at 132° (and at 131.9°, where some entries miss by 0.005–0.01): each printed column is the paper's Table 1, each computed λ is
    ``shoe.characteristic_values`` (mpmath-checked in tests/test_shoe.py) to its 5 decimals, diff
    = computed − printed, "ok" exactly when the computed value rounds to the printed one, the
    summary counts those "ok"s, and the error table is 100·(λ_approx/λ_exact − 1) of the full
    precision roots to 3 decimals. Fails with the printed columns shifted by an order, "ok" from
    a 0.01 tolerance instead of rounding, or the errors against the printed values."""
    import re

    r = cli("table1", "--arc", str(arc_deg))
    assert r.status == 0, r.stderr
    rows = re.findall(r"^ *(\d+)? +(exact|improved|okamura) +(\S+) +(\S+) +(\S+) +(yes|NO) +(\S+) +(\S+) +(\S+) +(yes|NO)$",
                      r.stdout, flags=re.M)
    assert len(rows) == 15
    arc = math.radians(arc_deg)
    ok = {m: 0 for m in ("exact", "improved", "okamura")}
    for k, (_, method, *cells) in enumerate(rows):
        order = k // 3 + 1
        printed = getattr(paper.TABLE1[order - 1], method)
        computed = shoe.characteristic_values(arc, order, "symmetric", method)
        for i in range(2):
            got, pr, diff, flag = cells[4 * i:4 * i + 4]
            assert float(pr) == printed[i]
            assert abs(float(got) - computed[i]) <= 0.5e-5 + 1e-12, (order, method, got, computed[i])
            assert abs(float(diff) - (computed[i] - printed[i])) <= 0.5e-5 + 1e-12
            assert (flag == "yes") == (round(computed[i], 2) == printed[i])
        ok[method] += sum(round(computed[i], 2) == printed[i] for i in range(2))
    assert f"exact {ok['exact']}/10, improved {ok['improved']}/10, okamura {ok['okamura']}/10" in r.stdout
    if arc_deg == 132.0:
        assert ok == {"exact": 10, "improved": 10, "okamura": 9}  # SPEC §7: the one miss is Okamura λ3(5)
    else:  # a rounding rule, not a tolerance: some entries here are off by less than 0.01 yet miss
        assert any(0.005 < abs(v - p) <= 0.01 for row in paper.TABLE1 for m in ok
                   for v, p in zip(shoe.characteristic_values(arc, row.order, "symmetric", m), getattr(row, m)))
    errors = r.stdout.split("approximate methods against the exact roots")[1].splitlines()[2:7]
    for order, line in enumerate(errors, start=1):
        cells = [float(c) for c in line.split()[1:]]
        exact = shoe.characteristic_values(arc, order, "symmetric", "exact")
        for j, method in enumerate(("improved", "okamura")):
            approx = shoe.characteristic_values(arc, order, "symmetric", method)
            for i in range(2):
                assert abs(cells[3 * j + i] - 100 * (approx[i] / exact[i] - 1)) <= 0.5e-3 + 1e-12, (order, method, i)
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
