"""The main job and the analysis commands: content against independent numbers, bad input."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
import scipy.linalg

from brakegen import params, paper, stability
from brakegen.assembly import assemble
from conftest import assert_usage_error, paper_params


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    from brakegen.cli import main

    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--params", str(paper_params()), "--out", str(out)]) == 0
    return out


def test_report_files(report_dir):
    names = sorted(p.name for p in report_dir.iterdir())
    assert names == ["convergence.png", "mode_coupling.png", "mode_shapes_S2.png", "mode_shapes_S3.png",
                     "mode_shapes_S4.png", "mode_shapes_S5.png", "montecarlo.png", "report.md", "sensitivity_tornado.png",
                     "stability_map.png"]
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
    for model in assemble(params.reference("paper")):
        lam = scipy.linalg.eigh(model.lining_stiffness, model.M, eigvals_only=True)
        for f in np.sqrt(lam) / (2 * math.pi):
            assert f"| {f:.2f} |" in text


def test_report_convergence_sections_against_the_fe_reference(report_dir):
    """Sections 9 and 10 (brakegen.convergence): the last rung's onsets are the independent FE
    model's (0.3 % in μ_c, 0.02 % in Hz) for μ ≤ the report's 1.5, and the paper's S = 2 onset
    (analysis.critical_friction) is the one the table says the paper invents."""
    import re

    from brakegen import analysis
    from brakegen.reference import fe

    text = (report_dir / "report.md").read_text()
    conv = text[text.index("## 9. Model convergence"):text.index("## 10. Paper model vs Ritz model")]
    rows = [r.split("|")[1:-1] for r in conv.splitlines() if re.match(r"\| \d+ \| ", r) and " onset" not in r]
    onsets = [r for r in rows if len(r) == 8]  # onset rows: index, content, 4 rungs, f, verdict
    fm = fe.model(params.reference("paper"), friction_at="surface")
    want = [o for o in fe.onsets(fm, 1.5, f_max_hz=80e3) if o.frequency_hz < 10e3]
    assert len(onsets) == len(want) == 4
    for row, o in zip(onsets, want):
        assert float(row[5].split()[0]) == pytest.approx(o.mu_c, rel=3e-3)
        assert float(row[6].split()[0]) == pytest.approx(o.frequency_hz, rel=2e-4)
        assert row[7].strip() == "converged (< 0.1 %)"
    assert "![model convergence](convergence.png)" in conv
    paper_part = text[text.index("## 10. Paper model vs Ritz model"):text.index("_Reproduce")]
    S2 = next(o for o in analysis.critical_friction(params.reference("paper"), mu_max=1.5) if o.S == 2)
    assert f"| drum S=2 | {S2.mu_critical:.4f} | {S2.frequency_hz:.1f} | — | |  | invented by the paper |" in paper_part
    assert paper_part.count("missed by the paper |") == 3 and paper_part.count("| matched |") == 1


def _shares(M, x):
    """Kinetic-energy shares (trailing, leading, drum) of displacement shape x: x_cᴴ M_cc x_c / xᴴ M x
    over the coordinate blocks [q_ss], [q_sp], [q_d1, q_d2] (SPEC §5)."""
    blocks = ([0], [1], [2, 3])
    e = [float(np.real(np.vdot(x[b], M[np.ix_(b, b)] @ x[b]))) for b in blocks]
    return dict(zip(("trailing", "leading", "drum"), np.array(e) / float(np.real(np.vdot(x, M @ x)))))


def test_modes_json_and_text_against_eigh_and_state_space(cli, tmp_path):
    """``brakegen modes`` of a brake with unequal shoes (leading arc 120°, so a leading/trailing
    swap shows): every μ = 0 frequency and energy share against scipy.linalg.eigh of (K − L·A, M)
    and xᴴM_ccx/xᴴMx computed here; the bare ring by its closed form; the operating point's
    f, σ, ζ = −σ/|s|, −2σ/ω and content against numpy eigvals of the state-space matrix at the
    configured μ; the text table to its printed digits. Fails with the shares swapped or taken
    from the stiffness, with ζ's sign flipped, or with the operating point at μ = 0."""
    brake = params.reference("paper").with_value("leading.arc", 120.0)
    path = tmp_path / "unequal.toml"
    path.write_text(brake.to_toml())
    r = cli("modes", "--params", path, "--json")
    assert r.status == 0, r.stderr
    data = json.loads(r.stdout)
    text = cli("modes", "--params", path).stdout
    rows = [ln.split() for ln in text.split("Complex modes")[0].splitlines()[3:] if ln.strip()]
    assert [o["S"] for o in data["drum_orders"]] == [2, 3, 4, 5]
    d = brake.drum
    mu = brake.model.signed_friction
    models = assemble(brake)
    k = 0
    for o, op, model in zip(data["drum_orders"], data["operating_point"]["drum_orders"], models):
        S = o["S"]
        assert model.S == S == op["S"]
        ring = math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)) / (2 * math.pi)
        assert o["bare_ring_hz"] == pytest.approx(ring, rel=1e-12)
        lam, vec = scipy.linalg.eigh(model.lining_stiffness, model.M)
        f = np.sqrt(lam) / (2 * math.pi)
        assert np.min(np.diff(f)) > 1.0  # no degenerate pair: each shape is unique
        for m, fk, x in zip(o["modes"], f, vec.T):
            assert m["frequency_hz"] == pytest.approx(fk, rel=1e-11) and m["growth_rate"] == 0.0
            want = _shares(model.M, x)
            for key in want:
                assert m["energy"][key] == pytest.approx(want[key], abs=1e-10), (S, fk, key)
            row = rows[k][-5:]  # mode, f, drum, leading, trailing
            k += 1
            assert abs(float(row[1]) - fk) <= 0.005 + 1e-9
            assert [abs(float(row[2 + i]) - want[key]) <= 5e-4 + 1e-9 for i, key in enumerate(("drum", "leading", "trailing"))] == [True] * 3
        # the operating point: state-space eigenvalues of this order at the configured μ
        n = 4
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(model.M, model.stiffness(mu)), np.zeros((n, n))]])
        s, V = np.linalg.eig(A)
        up = s.imag > 0
        want = sorted(zip(s[up].imag / (2 * math.pi), s[up].real, [_shares(model.M, v[:n]) for v in V[:, up].T]),
                      key=lambda t: (round(t[0], 6), t[1]))
        got = sorted(op["modes"], key=lambda m: (round(m["frequency_hz"], 6), m["growth_rate"]))
        assert len(got) == len(want) == 4
        for m, (fk, sigma, shares) in zip(got, want):
            assert m["frequency_hz"] == pytest.approx(fk, rel=1e-10)
            assert m["growth_rate"] == pytest.approx(sigma, abs=1e-6)
            absolute = math.hypot(sigma, 2 * math.pi * fk)
            assert m["damping_ratio"] == pytest.approx(-sigma / absolute, abs=1e-9)
            assert m["effective_damping"] == pytest.approx(-2 * sigma / (2 * math.pi * fk), abs=1e-9)
            assert m["unstable"] == (sigma > 1e-6 * absolute)
            for key in shares:
                assert m["content"][key] == pytest.approx(shares[key], abs=1e-8), (S, fk, key)
    assert k == len(rows) == 16
    assert any(m["unstable"] for op in data["operating_point"]["drum_orders"] for m in op["modes"])


def test_stability_json_matches_onset_definition(cli):
    """At μ_c − ε every order is stable, at μ_c + ε it grows (LAPACK, independently assembled)."""
    r = cli("stability", "--params", paper_params(), "--json")
    assert r.status == 0
    data = json.loads(r.stdout)
    found = 0
    for o, model in zip(data["drum_orders"], assemble(params.reference("paper"))):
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
    bad.write_text(params.reference("paper").to_toml().replace("E = 300000000.0", "E = -3.0"))
    out = tmp_path / "out"
    extra = {"report": ["--out", out], "sweep": ["--vary", "friction=0:1:3", "--out", out]}.get(command, [])
    result = cli(command, "--params", bad, *extra)
    assert_usage_error(result, "brake.toml", "lining.E")
    assert not out.exists()


def test_missing_parameter_file(cli, tmp_path):
    result = cli("modes", "--params", tmp_path / "nope.toml")
    assert_usage_error(result, "nope.toml")


def test_bad_mu_max(cli):
    assert_usage_error(cli("stability", "--params", paper_params(), "--mu-max", "-1"), "--mu-max")
    assert_usage_error(cli("report", "--params", paper_params(), "--mu-max", "abc"), "--mu-max")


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


# --------------------------------------------------------------------------------------------
# the folder as a whole (issue 7 item 11)


def manifest(folder):
    """(brake id, {figure: sha256}) as report.md's "Files" section lists them."""
    import re

    text = (folder / "report.md").read_text()
    brake = re.search(r"brake id `([0-9a-f]{16})`", text).group(1)
    return brake, dict(re.findall(r"^\| (\S+\.png) \| `([0-9a-f]{64})` \|$", text, flags=re.M))


def assert_one_runs_folder(folder):
    """report.md and every figure beside it come from the same run; no temporary siblings."""
    import hashlib

    _, listed = manifest(folder)
    present = {p.name for p in folder.iterdir()} - {"report.md"}
    assert present == set(listed)
    for name, digest in listed.items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest, name
    assert sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(".")) == []


def soft_lining_file(tmp_path):
    path = tmp_path / "soft.toml"
    path.write_text(params.reference("paper").with_value("lining.E", 1.5e8).to_toml())
    return path


def test_two_concurrent_runs_leave_one_runs_folder(tmp_path):
    import subprocess
    import sys

    from brakegen import report

    out = tmp_path / "runs" / "report"
    soft = soft_lining_file(tmp_path)
    # (two paper-model brakes: the folder logic is the basis's own no more than the brake's, and
    # the default Ritz brake's report takes ≈ 45 s)
    commands = [[sys.executable, "-m", "brakegen", "report", "--params", str(paper_params()), "--out", str(out)],
                [sys.executable, "-m", "brakegen", "report", "--params", str(soft), "--out", str(out)]]
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in commands]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    assert_one_runs_folder(out)
    ids = {report.brake_id(params.load(paper_params()), 1.5), report.brake_id(params.load(soft), 1.5)}
    assert manifest(out)[0] in ids


def test_ctrl_c_during_the_build_leaves_the_old_folder(tmp_path, report_dir, monkeypatch):
    import shutil

    from brakegen import plots, report

    out = tmp_path / "report"
    shutil.copytree(report_dir, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "mode_shape_pair", interrupted)  # after the first two figures
    with pytest.raises(KeyboardInterrupt):
        report.build(params.load(soft_lining_file(tmp_path)), out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report", "soft.toml"]  # no temporary folder


def _tiny_report(text):
    def build_into(folder):
        (folder / "report.md").write_text(f"# brakegen report\n{text}\n")
        return text
    return build_into


def test_ctrl_c_between_the_two_renames_puts_the_old_folder_back(tmp_path, monkeypatch):
    from brakegen import report

    out = tmp_path / "r"
    report.publish(_tiny_report("old"), out)
    real_rename, calls = os.rename, []

    def rename(src, dst):
        calls.append((src, dst))
        if len(calls) == 3:  # 1: new -> r (refused: r exists), 2: r -> old, 3: new -> r
            raise KeyboardInterrupt
        return real_rename(src, dst)

    monkeypatch.setattr(report.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        report.publish(_tiny_report("new"), out)
    assert (out / "report.md").read_text() == "# brakegen report\nold\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_a_run_swapping_in_meanwhile_is_replaced_whole(tmp_path, monkeypatch):
    """Another run's folder lands between this run's two renames: this one retries and wins."""
    from brakegen import report

    out = tmp_path / "r"
    report.publish(_tiny_report("first"), out)
    real_rename, calls = os.rename, []

    def rename(src, dst):
        calls.append(src)
        if len(calls) == 3:  # just before "new -> r": a concurrent run publishes its report
            monkeypatch.setattr(report.os, "rename", real_rename)
            report.publish(_tiny_report("concurrent"), out)
            monkeypatch.setattr(report.os, "rename", rename)
        return real_rename(src, dst)

    monkeypatch.setattr(report.os, "rename", rename)
    assert report.publish(_tiny_report("last"), out) == "last"
    assert (out / "report.md").read_text() == "# brakegen report\nlast\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


@pytest.mark.parametrize("content", [{"notes.txt": "mine"}, {"report.md": "# my own notes\n"},
                                     {"report.md": "# brakegen report\n", "data.csv": "1,2"}])
def test_a_folder_that_is_not_a_report_is_refused_and_kept(cli, tmp_path, content):
    out = tmp_path / "mine"
    out.mkdir()
    for name, text in content.items():
        (out / name).write_text(text)
    result = cli("report", "--params", paper_params(), "--out", out)
    assert_usage_error(result, "--out", str(out), "not a brakegen report")
    assert result.stdout == ""
    assert {p.name: p.read_text() for p in out.iterdir()} == content
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_an_empty_folder_and_a_previous_report_are_replaced(tmp_path, report_dir):
    import shutil

    from brakegen import report

    out = tmp_path / "empty"
    out.mkdir()
    report.publish(_tiny_report("into empty"), out)
    assert (out / "report.md").read_text() == "# brakegen report\ninto empty\n"
    previous = tmp_path / "previous"
    shutil.copytree(report_dir, previous)
    report.publish(_tiny_report("over a report"), previous)
    assert sorted(p.name for p in previous.iterdir()) == ["report.md"]


# --------------------------------------------------------------------------------------------
# every sentence is about the brake reported on (issue 7 item 5)

USER_MU_MAX = "2.0"


@pytest.fixture(scope="module")
def user_report(tmp_path_factory):
    """A report on a user's file (softer lining, damping configured, μ = 0.5), path with a space."""
    from brakegen.cli import main

    folder = tmp_path_factory.mktemp("user")
    brake = (params.reference("paper").with_value("lining.E", 1.5e8).with_value("model.friction", 0.5)
             .with_value("model.damping.drum", 0.003).with_value("model.damping.leading", 0.02))
    path = folder / "my brake.toml"
    path.write_text(brake.to_toml())
    out = folder / "out"
    assert main(["report", "--params", str(path), "--mu-max", USER_MU_MAX, "--out", str(out)]) == 0
    return path, out, (out / "report.md").read_text()


def verdicts(text):
    """Every "(+x.x %, agree|differ)" claim: (x, verdict)."""
    import re

    return [(float(x), v) for x, v in re.findall(r"([+-]\d+\.\d) %, (agree|differ)\b", text)]


def test_user_report_names_its_file_and_claims_no_assumptions(user_report):
    path, _, text = user_report
    assert f"Brake: the parameter file `{path}`" in text
    assert "assumption" not in text.lower() and "by construction" not in text and "tuned" not in text
    assert f"The brake's values are those of `{path}`" in text


def test_reference_report_keeps_its_assumptions_and_computes_the_tuning_claim(report_dir):
    text = (report_dir / "report.md").read_text()
    assert "the embedded reference brake's (SPEC §8). Its values are assumptions" in text
    assert "The reference brake's values are assumptions (SPEC §8)" in text
    d = params.reference("paper").drum
    ring = math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4) * 4 * 9 / 5) / (2 * math.pi)
    delta = 100 * (ring / paper.TABLE2["calculation"][0] - 1)
    assert f"its bare S = 2 ring mode lies near the paper's mode 1: {ring:.1f} Hz against 938.83 Hz " \
           f"({delta:+.1f} %, agree)" in text
    assert "by construction" not in text


@pytest.mark.parametrize("which", ["reference", "user"])
def test_every_agree_claim_is_the_printed_difference_within_the_stated_tolerance(which, report_dir, user_report):
    text = (report_dir / "report.md").read_text() if which == "reference" else user_report[2]
    assert "values within ±2 % are called \"agree\"" in text
    claims = verdicts(text)
    assert len(claims) >= 10 and {v for _, v in claims} == {"agree", "differ"}
    for delta, verdict in claims:
        assert (abs(delta) <= 2.0) == (verdict == "agree"), (delta, verdict)
    # and the printed differences are the report's own frequencies against the paper's calculation
    d = params.reference("paper").drum
    for S, k in ((2, 0), (3, 1), (4, 3)):
        ring = math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)) / (2 * math.pi)
        f = paper.TABLE2["calculation"][k]
        assert f"| {S} | {ring:.1f} ({100 * (ring / f - 1):+.1f} %, " in text


def test_user_report_damping_section_uses_the_configured_ratios(user_report):
    """The section names the configured ratios (its numbers: test_damping_section_against_a_state_space_scan)."""
    path, _, text = user_report
    section = text.split("## 7. Damping")[1].split("## 8.")[0]
    assert "drum 0.003, leading 0.02, trailing 0" in section and "example" not in section.lower()


def test_reference_report_damping_section_is_labelled_an_example(report_dir):
    section = (report_dir / "report.md").read_text().split("## 7. Damping")[1].split("## 8.")[0]
    assert "No damping is configured" in section and "As an example only" in section


def test_stability_map_ranges_follow_the_brake_and_its_reproduce_line_redraws_it(user_report, cli, monkeypatch):
    import shlex

    path, out, text = user_report
    section = text.split("## 5. Stability map")[1].split("## 6.")[0]
    (line,) = [ln for ln in section.splitlines() if "Reproduce:" in ln]
    command = shlex.split(line.split("Reproduce: `")[1].split("`")[0])
    assert command[:4] == ["brakegen", "sweep", "--params", str(path)]
    friction, lining = command[5], command[7]
    # μ from 0 to ~1.5 × the largest onset (capped by --mu-max), E over a decade around the brake's
    onsets = json.loads(cli("stability", "--params", path, "--mu-max", USER_MU_MAX, "--json").stdout)
    largest = max(o["mu_critical"] for o in onsets["drum_orders"] if o["mu_critical"] is not None)
    hi = float(friction.split(":")[1])
    assert friction.startswith("friction=0:") and (hi == float(USER_MU_MAX) or 1.5 * largest <= hi <= 1.6 * largest)
    lo_E, hi_E = (float(v) for v in lining.split("=")[1].split(":")[:2])
    assert lining.endswith(":log") and hi_E / lo_E == pytest.approx(10, rel=1e-2)
    assert math.sqrt(lo_E * hi_E) == pytest.approx(1.5e8, rel=1e-2)
    # the stated command draws the very same figure
    monkeypatch.chdir(path.parent)
    result = cli(*command[1:])
    assert result.status == 0, result.stderr
    assert (path.parent / "stability_map.png").read_bytes() == (out / "stability_map.png").read_bytes()


def test_report_reproduce_line_carries_params_mu_max_and_out(user_report, cli, tmp_path):
    import shlex

    path, out, text = user_report
    (line,) = [ln for ln in text.splitlines() if ln.startswith("_Reproduce: `brakegen report")]
    command = shlex.split(line.split("`")[1])
    assert command == ["brakegen", "report", "--params", str(path), "--mu-max", USER_MU_MAX, "--out", str(out)]
    # run again as stated: the same report
    before = (out / "report.md").read_bytes()
    assert cli(*command[1:]).status == 0
    assert (out / "report.md").read_bytes() == before


def test_accuracy_section_states_this_brakes_own_numbers(report_dir, user_report):
    """The eq. 12 error and the lining's frequency shift are this brake's, with the verdict they earn."""
    from brakegen import analysis

    for brake, text in ((params.reference("paper"), (report_dir / "report.md").read_text()),
                        (params.load(user_report[0]), user_report[2])):
        model = assemble(brake, [brake.model.drum_orders[0]])[0]
        rayleigh = math.sqrt(model.K[1, 1] / model.M[1, 1]) / (2 * math.pi)
        high = 100 * (analysis.shoe_frequencies(brake)["leading"] / rayleigh - 1)
        verdict = "within" if 0.5 <= high <= 3.0 else "outside"
        assert f"eq. 12 is {high:.1f} % high here, {verdict} that range." in text
        shifts = [100 * (min((m.frequency_hz for m in sorted(o.modes, key=lambda m: -m.shares["drum"])[:2]),
                             key=lambda f: abs(f - o.bare_ring_hz)) / o.bare_ring_hz - 1)
                  for o in analysis.natural_modes(brake)]
        assert f"{min(shifts):+.1f} % (S = " in text and f"{max(shifts):+.1f} % (S = " in text
        assert ("raises its drum-dominated frequencies" in text) == (min(shifts) > 0)


def test_report_has_the_complex_mode_table_of_the_configured_mu(tmp_path):
    """Issue 7 item 16: every mode at the configured μ with f, σ, ζ = −σ/|s| and −2σ/ω, from
    eigenvalues computed here independently (state-space eigvals of the assembled system)."""
    import numpy as np

    from brakegen import params, report
    from brakegen.assembly import assemble

    brake = params.reference("paper")
    summary = report.build(brake, tmp_path / "r")
    text = summary.path.read_text()
    assert "effective damping" in text
    rows = [line for line in text.splitlines() if line.startswith("| ") and line.count("|") == 11
            and line.split("|")[2].strip().isdigit()]
    mu = brake.model.signed_friction
    for model in assemble(brake):
        lam = np.linalg.eigvals(np.linalg.solve(model.M, model.stiffness(mu)))
        s = 1j * np.sqrt(lam.astype(complex))
        s = np.concatenate([s, -s])
        s = np.sort_complex(s[s.imag > 0])
        mine = [r for r in rows if r.split("|")[1].strip() == str(model.S)]
        assert len(mine) == 4
        f = sorted(float(r.split("|")[3]) for r in mine)
        np.testing.assert_allclose(f, np.sort(s.imag) / (2 * np.pi), atol=0.05)
        sig = max(float(r.split("|")[4]) for r in mine)
        assert sig == pytest.approx(max(s.real), rel=1e-3, abs=1e-6)


def test_what_raises_mu_c_sentences_against_central_differences(report_dir):
    """Section 12: each onset's sentence ("raise KEY x % → μ_c +y %") against central
    differences of μ_c from the per-order paper models (assembly.assemble + flutter_onset)."""
    from advice_check import check, nearest

    brake = params.load(paper_params())

    def mu_c_of(b, f, mu):
        sign = b.model.friction_direction
        found = []
        for model in assemble(b):
            o = stability.flutter_onset(model.M, model.lining_stiffness, sign * model.friction_stiffness, p_max=2.0)
            if o is not None:
                found.append((o.p, o.frequency_hz))
        return nearest(found, f, mu)

    text = (report_dir / "report.md").read_text(encoding="utf-8")
    assert check(text, "## 12. What raises μ_c", brake, mu_c_of) >= 2
    assert "![what raises mu_c](sensitivity_tornado.png)" in text


# --------------------------------------------------------------------------------------------
# the onset tables (sections 3 and 7) against the test's own state-space scan


def _eigenvalues(model, p, sign):
    """State-space eigenvalues s (Im s > 0) of one order at |μ| = p in the rotation's sign:
    numpy.linalg.eigvals of [[0, I], [−M⁻¹K(±p), −M⁻¹C]] (C = 0 when undamped)."""
    n = model.M.shape[0]
    minv = np.linalg.inv(model.M)
    C = np.zeros((n, n)) if model.C is None else model.C
    s = np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ model.stiffness(sign * p), -minv @ C]]))
    return s[s.imag > 0]


def _grows(s, band=1e-11):
    # 1e-11·|s| is far above the undamped round-off (~1e-16·|s|) and moves a damped crossing by ~1e-9 in μ
    return bool(np.any(s.real > band * np.abs(s)))


def scanned_onsets(brake, mu_max, points=300):
    """{S: (μ_c, onset Hz) or None, σ_max at the configured μ}: a 300-point scan of 0…mu_max per
    order for the first growing point, then 60 bisections; the onset frequency is the growing
    eigenvalue's just past μ_c. Independent of brakegen.stability (only the assembled matrices)."""
    sign = brake.model.friction_direction
    out = {}
    for model in assemble(brake):
        onset, prev = None, 0.0
        for p in np.linspace(0.0, mu_max, points + 1)[1:]:
            if _grows(_eigenvalues(model, p, sign)):
                lo, hi = prev, p
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if _grows(_eigenvalues(model, mid, sign)) else (mid, hi)
                s = _eigenvalues(model, hi, sign)
                onset = (hi, s[np.argmax(s.real)].imag / (2 * math.pi))
                break
            prev = p
        sigma = float(_eigenvalues(model, abs(brake.model.friction), sign).real.max())
        out[model.S] = (onset, sigma)
    return out


def _rows(section, cells):
    return [[c.strip() for c in r.strip().strip("|").split("|")] for r in section.splitlines()
            if r.startswith("| ") and r.count("|") == cells + 1 and r.split("|")[1].strip().isdigit()]


def _assert_mu(cell, onset, mu_max):
    if onset is None:
        assert cell == f"> {mu_max:g}", cell
    else:
        assert abs(float(cell) - onset[0]) <= 0.5e-4 + 1e-7, (cell, onset)  # printed to 4 decimals


def _undamped(brake):
    for key in ("drum", "leading", "trailing"):
        brake = brake.with_value(f"model.damping.{key}", 0.0)
    return brake


def test_critical_friction_table_against_a_state_space_scan(report_dir, user_report):
    """Section 3 of both reports (the undamped reference brake, μ = 0.4, --mu-max 1.5; the
    user's damped brake, μ = 0.5, --mu-max 2): μ_c to its 4 printed decimals, the onset frequency
    to 0.1 Hz, σ at the configured μ to 3 decimals and the "squeals in S = …" verdict, each
    against the scan above. Fails when μ_c is printed to 3 decimals, when the onset search drops
    the damping, or when σ is taken at μ = 0."""
    cases = ((params.reference("paper"), (report_dir / "report.md").read_text(), 1.5),
             (params.load(user_report[0]), user_report[2], float(USER_MU_MAX)))
    for brake, text, mu_max in cases:
        section = text.split("## 3. Critical friction per drum order")[1].split("Complex modes at the configured")[0]
        rows = _rows(section, 5)
        want = scanned_onsets(brake, mu_max)
        assert [int(r[0]) for r in rows] == list(want)
        for S, mu_c, f, _, sigma in rows:
            onset, growth = want[int(S)]
            _assert_mu(mu_c, onset, mu_max)
            assert f == "—" if onset is None else abs(float(f) - onset[1]) <= 0.05 + 1e-6, (S, f, onset)
            assert abs(float(sigma) - growth) <= 5e-4 + 1e-9 * abs(growth), (S, sigma, growth)
        squealing = [S for S, (_, g) in want.items() if g > 1e-6]
        assert (f"the brake squeals in S = {', '.join(map(str, squealing))}." if squealing
                else "At the configured μ no drum order grows.") in section
    assert any(o is not None for o, _ in scanned_onsets(params.load(user_report[0]), 2.0).values())


def test_damping_section_against_a_state_space_scan(report_dir, user_report):
    """Section 7: the reference brake (undamped) beside its stated example damping, the user's
    brake as configured beside the same brake undamped — μ_c to 4 decimals and the damped onset
    to 0.1 Hz against the scan above, and the "raises / lowers μ_c for S = …" sentence against
    the scanned μ_c. Fails when the columns are swapped or the example's ratios are not the
    stated ones."""
    import re

    ref_text = (report_dir / "report.md").read_text()
    example = re.search(r"modal damping ratios drum ([\d.]+), leading ([\d.]+), trailing ([\d.]+) would give",
                        ref_text).groups()
    reference = params.reference("paper")
    damped_ref = reference
    for key, value in zip(("drum", "leading", "trailing"), example):
        damped_ref = damped_ref.with_value(f"model.damping.{key}", float(value))
    user = params.load(user_report[0])
    cases = ((reference, damped_ref, ref_text, 1.5), (_undamped(user), user, user_report[2], float(USER_MU_MAX)))
    for undamped, damped, text, mu_max in cases:
        section = text.split("## 7. Damping")[1].split("## 8.")[0]
        a, b = scanned_onsets(undamped, mu_max), scanned_onsets(damped, mu_max)
        rows = _rows(section, 4)
        assert [int(r[0]) for r in rows] == list(a)
        higher, lower = [], []
        for S, mu_a, mu_b, f in rows:
            (oa, _), (ob, _) = a[int(S)], b[int(S)]
            _assert_mu(mu_a, oa, mu_max)
            _assert_mu(mu_b, ob, mu_max)
            assert f == "—" if ob is None else abs(float(f) - ob[1]) <= 0.05 + 1e-6, (S, f, ob)
            if oa is not None and (ob is None or ob[0] > oa[0]):
                higher.append(S)
            elif ob is not None and (oa is None or ob[0] < oa[0]):
                lower.append(S)
        assert higher or lower
        if higher:
            assert f"raises μ_c (or removes the onset) for S = {', '.join(higher)}" in section
        if lower:
            assert f"lowers μ_c for S = {', '.join(lower)}" in section
