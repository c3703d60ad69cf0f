"""`brakegen report` of a basis = "ritz" brake (brakegen.report_ritz).

References: the FE model's onsets of the reference brake (tests/test_ritz_cli.py FE_ONSETS,
bench/ritz_vs_fe.py), the eigenvalues of the assembled system computed here with scipy, and
the sweep command the report states (it must redraw the same figure).
"""

from __future__ import annotations

import math
import re
import shlex

import numpy as np
import pytest

from test_ritz_cli import FE_ONSETS, RITZ, ritz_text


@pytest.fixture(scope="module")
def ritz_report(tmp_path_factory):
    from brakegen.cli import main

    d = tmp_path_factory.mktemp("ritz_report")
    path = d / "ritz.toml"
    path.write_text(ritz_text(RITZ), encoding="utf-8")
    out = d / "report"
    assert main(["report", "--params", str(path), "--out", str(out)]) == 0
    return path, out, (out / "report.md").read_text(encoding="utf-8")


def table(text: str, heading: str) -> list[list[str]]:
    section = text.split(heading)[1].split("\n## ")[0]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and not ln.startswith("| mode |")
            and not ln.startswith("| μ_c")]
    return [[c.strip() for c in r.strip("|").split("|")] for r in rows]


def test_onsets_are_the_fe_references(ritz_report):
    _, _, text = ritz_report
    onsets = [r for r in table(text, "## 3. Stability") if re.fullmatch(r"\d+\.\d{4}", r[0])]
    mu = [float(r[0]) for r in onsets]
    assert len(mu) >= 4
    np.testing.assert_allclose(mu[:4], FE_ONSETS, rtol=0.02)
    assert onsets[0][3] == "drum S=5"  # the S = 5 flutter comes first, as in the FE model


def test_frequencies_are_the_eigenvalues_of_the_system(ritz_report):
    import scipy.linalg as sl

    from brakegen import params, ritz_analysis

    path, _, text = ritz_report
    sys = ritz_analysis.system(params.load(path))
    lam = sl.eigh(sys.K0, sys.M, eigvals_only=True)
    want = np.sqrt(np.clip(lam, 0, None)) / (2 * math.pi)
    want = want[want < 10_000.0]
    got = [float(r[1]) for r in table(text, "## 2. Natural frequencies at μ = 0")]
    np.testing.assert_allclose(got, want, atol=0.051)  # printed to 0.1 Hz


def test_stated_sweep_redraws_the_stability_map(ritz_report, cli, monkeypatch):
    path, out, text = ritz_report
    section = text.split("## 5. Stability map")[1].split("\n## ")[0]
    (line,) = [ln for ln in section.splitlines() if "Reproduce: `brakegen sweep" in ln]
    command = shlex.split(line.split("Reproduce: `")[1].split("`")[0])
    assert command[:4] == ["brakegen", "sweep", "--params", str(path)]
    monkeypatch.chdir(path.parent)
    result = cli(*command[1:])
    assert result.status == 0, result.stderr
    assert (path.parent / "stability_map.png").read_bytes() == (out / "stability_map.png").read_bytes()
    assert {p.name for p in out.iterdir()} >= {"report.md", "mode_coupling.png", "stability_map.png"}


def test_what_raises_mu_c_sentences_against_central_differences(ritz_report):
    """Section 9: one sentence per onset, each stated change of μ_c against central differences
    of μ_c of the onsets ``ritz_analysis.onsets`` finds on the changed brakes."""
    from advice_check import check, nearest

    from brakegen import params, ritz_analysis

    path, out, text = ritz_report
    brake = params.load(str(path))

    def mu_c_of(b, f, mu):
        return nearest([(o.mu_c, o.frequency_hz) for o in ritz_analysis.onsets(b, 1.5)], f, mu)

    n = check(text, "## 9. What raises μ_c", brake, mu_c_of)
    assert n == len(ritz_analysis.onsets(brake, 1.5))
    assert (out / "sensitivity_tornado.png").exists()


def test_propensity_section_is_what_its_stated_study_prints(ritz_report, cli):
    """Section 8 runs a small study of the Ritz brake; the `brakegen montecarlo` command it
    states (here synchronous, --json) gives the same propensity, interval and bands. (That each
    design's onsets are `brakegen stability`'s: tests/test_montecarlo_ritz.py.)"""
    import json

    from brakegen import params
    from brakegen.studies.report_section import SAMPLES, samples

    path, out, text = ritz_report
    assert samples(params.load(path)) == SAMPLES["ritz"]
    section = text.split("## 8. Squeal propensity under scatter (Monte-Carlo)")[1].split("\n## ")[0]
    line = [x for x in section.splitlines() if x.startswith("Reproduce: `brakegen montecarlo")][0]
    command = shlex.split(line[len("Reproduce: `"):-2])
    assert command[command.index("--samples") + 1] == str(SAMPLES["ritz"])
    csv_path = out.parent / "study.csv"
    r = cli(*command[1:-2], "--scheduler", "synchronous", "--json", "--out", str(csv_path))
    assert r.status == 0, r.stderr
    s = json.loads(r.stdout)
    lo, hi = s["ci95"]
    assert (f"**Squeal propensity {100 * s['propensity']:.1f} %** ({s['unstable']} of {s['samples']} designs "
            f"unstable at their own friction), 95 % interval [{100 * lo:.1f}, {100 * hi:.1f}] %") in section
    assert s["bands"] and all(f"| {b['center_hz']:.0f} | {100 * b['propensity']:.1f} % |" in section for b in s["bands"])
    # the family table, counted here from the per-design table: every onset of a content, and
    # the designs with at least one (a design may have two onsets of one content)
    import csv

    with open(csv_path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == SAMPLES["ritz"]
    per = [[row[k] for k in row if k.startswith("onset") and k.endswith("_family") and row[k]] for row in rows]
    block = section.split("| onset family |")[1].split("\n\n")[0].splitlines()[2:]
    fams = [[c.strip() for c in ln.strip("|").split("|")] for ln in block]
    assert fams and {f[0] for f in fams} == {x for p in per for x in p}
    for f in fams:
        assert int(f[1]) == sum(p.count(f[0]) for p in per), f
        assert int(f[2]) == sum(f[0] in p for p in per), f
        hz = sorted(float(row[k[: -len("_family")] + "_frequency_hz"]) for row in rows for k in row
                    if k.startswith("onset") and k.endswith("_family") and row[k] == f[0])
        assert f[6] == f"{float(np.median(hz)):.0f} ({hz[0]:.0f} … {hz[-1]:.0f})", f
    assert (out / "montecarlo.png").stat().st_size > 0 and "montecarlo.png" in text.split("## Files")[-1]


def test_every_onset_has_its_growing_mode_drawn_and_listed(ritz_report):
    """Section 3 draws one figure per onset of its table (``onset_mode_<k>.png``, in μ_c order,
    titled by the onset's content; what they draw is checked against the FE's own growing modes
    in tests/test_ritz_fields.py), each written and in the Files table with its SHA-256."""
    import hashlib

    _, out, text = ritz_report
    section = text.split("## 3. Stability")[1].split("\n## ")[0]
    onsets = [r for r in table(text, "## 3. Stability") if re.fullmatch(r"\d+\.\d{4}", r[0])]
    links = re.findall(r"!\[onset (\d+): ([^]]+)\]\((onset_mode_\d+\.png)\)", section)
    assert [int(k) for k, _, _ in links] == list(range(1, len(onsets) + 1)) and len(onsets) >= 4
    files = text.split("## Files")[-1]
    for (k, name, png), row in zip(links, onsets):
        assert png == f"onset_mode_{k}.png" and name == row[3], (k, name, row)
        digest = hashlib.sha256((out / png).read_bytes()).hexdigest()
        assert f"| {png} | `{digest}` |" in files


def test_stability_section_against_the_quadrature_system(ritz_report):
    """Section 3 to its printed digits against the test's own: onsets (μ_c to 4 decimals, Hz to
    0.1) of ``ritz_quadrature.assemble`` + ``flutter_onsets`` (tests/test_ritz_cli.py), the
    complex modes at μ = 0.4 (f to 0.1 Hz, σ to 4 significant digits, ζ = −σ/|s|, −2σ/ω) from
    numpy eigvals of M⁻¹K(0.4) of that system. Fails with μ_c to 3 decimals or σ's sign flipped.
    (tests/test_ritz_cli.py checks ``brakegen stability``; this the report.)"""
    from test_ritz_cli import direct, expected_onsets

    _, _, text = ritz_report
    system = direct()
    want = sorted(expected_onsets(system, 1.5))
    section = text.split("## 3. Stability")[1].split("\n## ")[0]
    onsets = [r for r in table(text, "## 3. Stability") if re.fullmatch(r"\d+\.\d{4}", r[0])]
    assert len(onsets) == len(want) >= 4
    for row, (mu, f) in zip(onsets, want):
        assert abs(float(row[0]) - mu) <= 0.5e-4 + 1e-9 and abs(float(row[1]) - f) <= 0.05 + 1e-6, (row, mu, f)
    lam = np.linalg.eigvals(np.linalg.solve(system.M, system.K0 + 0.4 * system.K1))
    s = 1j * np.sqrt(lam.astype(complex))
    top = float(np.max(np.abs(s)))  # the whole spectrum's |s|max: the band's floor (stability.band)
    s = s[s.imag / (2 * math.pi) < 10_000.0]
    modes = [[c.strip() for c in ln.strip().strip("|").split("|")]
             for ln in section.split("Complex modes at the configured")[1].splitlines()
             if re.match(r"\| \d+ \|", ln)]
    assert len(modes) == len(s)
    got = sorted((float(r[1]), float(r[2]), r[3], r[4], r[5]) for r in modes)
    for (f, sigma, zeta, eff, grows), ref in zip(got, sorted(zip(s.imag / (2 * math.pi), s.real))):
        assert abs(f - ref[0]) <= 0.05 + 1e-6, (f, ref)
        growing = ref[1] > 5e-8 * max(math.hypot(ref[1], 2 * math.pi * ref[0]), 0.01 * top)
        assert grows == ("yes" if growing else "—"), (f, sigma, grows)
        assert abs(sigma - ref[1]) <= 5e-4 * abs(ref[1]) + 0.05 + 1e-9, (sigma, ref)
        if ref[0] > 1.0:  # the rigid rotations (0 Hz) print "—"
            omega = 2 * math.pi * ref[0]
            for cell, value in ((zeta, -ref[1] / math.hypot(ref[1], omega)), (eff, -2 * ref[1] / omega)):
                x = float(cell)  # printed as %+.2e: half a unit of its third digit
                half = 0.5 * 10.0 ** (math.floor(math.log10(abs(x))) - 2) if x else 0.0
                assert abs(x - value) <= half + 1e-12, (cell, value)
    assert max(sigma for _, sigma, _, _, _ in got) > 100  # the S = 5 flutter pair grows at μ = 0.4
    assert sum(g == "yes" for *_, g in got) >= 1 and f"{5e-10 * top:.3g} 1/s" in section  # the stated floor


def test_a_damped_ritz_brakes_report_study_is_smaller():
    """The report's study: 1000 designs of the paper model, 32 of an undamped Ritz brake, 8 of a
    damped one (its onset scan ≈ 8 s per design at n = 109 against ≈ 1 s)."""
    from brakegen import params
    from brakegen.studies.report_section import samples

    ritz = params.reference()
    assert ritz.model.basis == "ritz" and not any(vars(ritz.model.damping).values())
    assert samples(ritz) == 32 and samples(params.reference("paper")) == 1000
    assert samples(ritz.with_value("model.damping.trailing", 0.005)) == 8
    assert samples(params.reference("paper").with_value("model.damping.drum", 0.01)) == 1000


def test_an_onset_on_the_bands_edge_is_marked_in_the_report():
    """Section 3 of the weakly held brake (tests/conftest.py): its 20 Hz onset — σ of its branch
    positive at half its μ_c (complex_modes, computed here) — is marked "*" and explained; its
    4.7 kHz damped crossing is not."""
    from brakegen import ritz_analysis, report_ritz
    from brakegen.stability import complex_modes
    from conftest import weakly_held_brake

    b = weakly_held_brake()
    sys_ = ritz_analysis.system(b)
    ons = ritz_analysis.onsets(b, 0.6, sys=sys_)
    lines = report_ritz._onset_lines(b, ons, ritz_analysis.operating_modes(b, sys_), 0.6, [])
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines if re.match(r"\| \d\.\d{4} \|", ln)]
    assert len(rows) == len(ons) == 2
    for row in rows:
        mu, hz = float(row[0]), float(row[1])
        cm = complex_modes(sys_.M, sys_.K0 + 0.5 * mu * sys_.K1, sys_.C)
        sigma = cm.sigma[np.argmin(np.abs(cm.frequency_hz - hz))]
        assert row[2] == ("flutter *" if sigma > 0 else "flutter"), (row, sigma)
    assert sum(r[2] == "flutter *" for r in rows) == 1
    assert any(ln.startswith("\\* On the band's edge") for ln in lines)
