"""The convergence study (`brakegen.convergence`, `brakegen convergence`).

References: the independent finite-element model (`brakegen.reference.fe`, 3° elements, its own
grid-scan onsets and its own mode content) for "converged means right" and for the content of
each onset; independent solves (`ritz_quadrature.assemble` on a `DofLayout.ritz` built here +
`stability.flutter_onsets` / `scipy.linalg.eigh`) for the per-rung values and their relative
changes; the paper model's own first onsets (`analysis.critical_friction`) for the paper side.

Hand-checked case (the reference brake, free shoes, friction at the contact surface; SPEC §10 and
issue 8): the FE reference has four onsets below 10 kHz for μ ≤ 2 — 0.0757 at 8400 Hz (drum,
S = 5), 0.4814 at 8083 Hz (drum, S = 1: the extensional pair), 0.6476 at 5460 Hz (drum S = 4 with
breathing), 1.4217 at 3271 Hz (the shoes' rigid-body motion, with some drum S = 3). The paper's
per-order model has two: S = 5 at 0.3199 (8467 Hz) and S = 2 at 1.0593 (2047 Hz). So the paper
matches the S = 5 one (at a μ_c 4× too high), invents the S = 2 one and misses the other three.
(Issue 8 names the missed ones "S = 3, S = 4 + breathing and shoe-rigid-body"; on this brake the
shoe-rigid onset is the one carrying the drum's S = 3, and the S = 1 onset is missed as well.)
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg as sl

from conftest import assert_usage_error, paper_params

LADDER = ((6, 9, 11), (2, 4, 5))  # 37, 57, 69 DOF: the last rung is converged to < 0.1 %
F_MAX = 10_000.0


@pytest.fixture(scope="module")
def reference_study():
    from brakegen import convergence, params

    return convergence.study(params.reference("paper"), *LADDER, mu_max=2.0)


@pytest.fixture(scope="module")
def fe_reference():
    """The FE brake's μ = 0 frequencies below 10 kHz and its onsets below 10 kHz with content."""
    from brakegen import params
    from brakegen.reference import fe

    fm = fe.model(params.reference("paper"), friction_at="surface")
    f = fe.natural_frequencies_hz(fm, f_max_hz=F_MAX)
    ons = [o for o in fe.onsets(fm, 2.0, f_max_hz=80e3) if o.frequency_hz < F_MAX]
    return f, [(o.mu_c, o.frequency_hz, fe.mode_content(fm, o.vector)) for o in ons]


def _direct(N, n):
    """Rung (N, n) solved here: μ = 0 frequencies below 10 kHz, onsets [(μ_c, Hz)] below 10 kHz."""
    from brakegen import params
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble
    from brakegen.stability import flutter_onsets

    layout = DofLayout.ritz(drum_orders=range(N + 1), drum="extensible",
                            shoe_modes={"symmetric": n, "antisymmetric": n, "rigid": True})
    s = assemble(params.reference("paper"), layout, friction_at="surface")
    w2 = sl.eigh(s.K0, s.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * math.pi)
    ons = [(o.p, o.frequency_hz) for o in flutter_onsets(s.M, s.K0, s.K1, p_max=2.0, f_max_hz=F_MAX)
           if o.frequency_hz < F_MAX]
    return layout.size, f[f < F_MAX], sorted(ons)


def test_converged_rung_agrees_with_the_fe_reference(reference_study, fe_reference):
    """Independent evidence that "converged" means right: every onset and every judged μ = 0
    frequency the study calls converged is the FE model's to 0.3 % in μ_c and 0.02 % in Hz."""
    f_fe, ons_fe = fe_reference
    s = reference_study
    assert s.converged and len(s.onsets) == len(ons_fe) == 4
    for t, (mu, f, _) in zip(s.onsets, ons_fe):  # both sorted by μ_c
        assert t.converged is True
        assert t.values[-1][0] == pytest.approx(mu, rel=3e-3)
        assert t.values[-1][1] == pytest.approx(f, rel=2e-4)
    judged = [t.values[-1][0] for t in s.modes if t.converged is not None]
    f_fe = f_fe[f_fe > 1.0]  # the free shoes' rotations: 0 Hz in both
    assert len(judged) == len(f_fe) >= 15 and all(t.converged for t in s.modes if t.converged is not None)
    np.testing.assert_allclose(judged, f_fe, rtol=1e-3)


def test_values_changes_and_verdicts_against_independent_solves(reference_study):
    """Per rung the study's values are independent solves of that basis; its changes are their
    relative changes (onsets paired by hand: they lie kHz apart); the verdict is the last change
    against 0.1 % — here 6/2 → 9/4 moves two onsets by more, 9/4 → 11/5 none."""
    s = reference_study
    direct = [_direct(N, n) for N, n in zip(*LADDER)]
    for rung, (n, f, ons) in zip(s.rungs, direct):
        assert rung.n == n
        np.testing.assert_allclose([m.frequency_hz for m in rung.modes if m.frequency_hz < F_MAX], f,
                                   rtol=1e-10, atol=1e-2)
        np.testing.assert_allclose([(o.mu_c, o.frequency_hz) for o in rung.onsets], ons, rtol=1e-10)
    big = 0
    for t in s.onsets:
        f_last = t.values[-1][1]
        chain = [min(ons, key=lambda o: abs(o[1] - f_last)) for _, _, ons in direct]
        for k in (1, 2):
            want = (abs(chain[k][0] / chain[k - 1][0] - 1), abs(chain[k][1] / chain[k - 1][1] - 1))
            np.testing.assert_allclose(t.changes[k], want, rtol=1e-6, atol=1e-12)
        big += max(t.changes[1]) > 1.5e-3
        assert t.converged == (max(t.changes[2]) < 1e-3)
    assert big == 2  # S = 5 (0.17 %) and S = 1 (0.19 %) were not converged on rung 9/4 (S = 4: 0.10 %)


def test_paper_vs_ritz_on_the_reference_brake(reference_study, fe_reference):
    """The hand-checked classification of the module docstring, with the FE reference's own
    content of each Ritz onset (drum share, largest drum order, shoe rigid share)."""
    from brakegen import analysis, convergence, params

    brake = params.reference("paper")
    c = convergence.paper_vs_ritz(brake, reference_study.rungs[-1].onsets, 2.0, F_MAX)
    first = {o.S: o for o in analysis.critical_friction(brake, mu_max=2.0)}
    assert [(p.S, p.mu_c) for p in c.invented] == [(2, pytest.approx(first[2].mu_critical, rel=1e-9))]
    assert len(c.matched) == 1
    p, r = c.matched[0]
    assert (p.S, p.mu_c) == (5, pytest.approx(first[5].mu_critical, rel=1e-9))
    _, ons_fe = fe_reference
    by_f = {round(f): (mu, content) for mu, f, content in ons_fe}
    mu_fe, content_fe = by_f[8400]
    assert r.mu_c == pytest.approx(mu_fe, rel=3e-3) and content_fe["drum"] > 0.9
    assert max(content_fe["drum_orders"], key=content_fe["drum_orders"].get) == 5
    missed = sorted(c.missed, key=lambda o: -o.frequency_hz)
    assert [round(o.frequency_hz) for o in missed] == [8082, 5460, 3271]
    fe_missed = [by_f[k] for k in (8083, 5460, 3271)]
    for o, (mu, cf) in zip(missed, fe_missed):
        assert o.mu_c == pytest.approx(mu, rel=3e-3)
        kind, order = convergence.kind(o.content)
        assert (kind == "drum") == (cf["drum"] >= 0.5)
        assert order == max(cf["drum_orders"], key=cf["drum_orders"].get)  # FE: Fourier of u_drum
    assert convergence.kind(missed[2].content)[0] == "shoe rigid"
    assert min(fe_missed[2][1]["leading_rigid"], fe_missed[2][1]["trailing_rigid"]) > 0.9
    assert [convergence.label(o.content) for o in missed] == [
        "drum S=1", "drum S=4 + S=0 (breathing)", "shoes rigid, drum S=3"]
    assert fe_missed[1][1]["drum_orders"][0] > 0.1  # breathing: the FE's S = 0 share too


def test_cli_json_shape_and_values(cli):
    """--json keys as documented; per-rung lists as long as the ladder; sizes, the last rung's
    onsets and the paper's onsets from independent solves."""
    from brakegen import params
    from brakegen.assembly import assemble
    from brakegen.stability import flutter_onsets

    out = cli("convergence", "--params", paper_params(), "--drum-orders", "4,6", "--shoe-modes", "1,2", "--mu-max", "0.5", "--json")
    assert out.status == 0, out.stderr
    d = json.loads(out.stdout)
    assert set(d) == {"params", "assumption", "f_max", "mu_max", "tolerance", "rungs", "own_rung", "modes",
                      "onsets", "converged", "paper_vs_ritz", "seconds"}
    assert d["own_rung"] is None  # a paper file has no Ritz basis of its own
    assert d["params"] == str(paper_params()) and d["f_max"] == F_MAX and d["mu_max"] == 0.5 and d["tolerance"] == 1e-3
    assert [(r["drum_max_order"], r["shoe_modes"]) for r in d["rungs"]] == [(4, 1), (6, 2)]
    assert [r["n"] for r in d["rungs"]] == [_direct(4, 1)[0], 37]
    n, f, ons = _direct(6, 2)
    ons = [o for o in ons if o[0] <= 0.5]
    for m in d["modes"]:
        assert set(m) == {"label", "converged", "content", "frequency_hz", "change"}
        assert len(m["frequency_hz"]) == len(m["change"]) == 2 and m["change"][0] is None
    np.testing.assert_allclose([m["frequency_hz"][-1] for m in d["modes"]], f, rtol=1e-10, atol=1e-2)
    assert [m["converged"] for m in d["modes"][:2]] == [None, None]  # the free shoes' rotations
    for o in d["onsets"]:
        assert set(o) == {"label", "converged", "content", "mechanism", "mu_c", "frequency_hz", "change_mu_c",
                          "change_frequency"}
        assert isinstance(o["converged"], bool)
    np.testing.assert_allclose([(o["mu_c"][-1], o["frequency_hz"][-1]) for o in d["onsets"]], ons, rtol=1e-10)
    pv = d["paper_vs_ritz"]
    assert set(pv) == {"paper_basis", "matched", "missed_by_paper", "invented_by_paper"}
    paper = sorted((m.S, o.p) for m in assemble(params.reference("paper"))
                   for o in flutter_onsets(m.M, m.lining_stiffness, m.friction_stiffness, p_max=0.5))
    got = sorted([(x["paper"]["S"], x["paper"]["mu_c"]) for x in pv["matched"]]
                 + [(x["S"], x["mu_c"]) for x in pv["invented_by_paper"]])
    assert len(paper) == len(got) == 1 and got[0][0] == paper[0][0] == 5  # S = 5 at 0.3199
    assert got[0][1] == pytest.approx(paper[0][1], rel=1e-12)
    assert len(pv["matched"]) + len(pv["missed_by_paper"]) == len(d["onsets"])
    assert {"mu_c", "frequency_hz", "mechanism", "label", "kind", "order", "content"} == set(pv["matched"][0]["ritz"])

    text = cli("convergence", "--params", paper_params(), "--drum-orders", "4,6", "--shoe-modes", "1,2", "--mu-max", "0.5")
    assert text.status == 0 and "Model convergence" in text.stdout and "Paper model vs Ritz model" in text.stdout


def test_default_ladder_judges_the_brakes_own_basis(cli, tmp_path):
    """A Ritz brake's default ladder holds its own basis and one larger rung, and the verdict is
    the change between those two: per-rung onsets from independent solves (quadrature assembly of
    a layout built here + flutter_onsets), their relative change recomputed here."""
    from brakegen import convergence, params
    from test_ritz_cli import ritz_text

    assert convergence.default_ladder(params.reference()) == ([6, 9, 12, 15], [10, 12, 14, 16])  # its 12/14
    assert convergence.default_ladder(params.reference("paper")) == ([6, 9, 12, 15], [2, 4, 6, 8])
    path = tmp_path / "ritz.toml"
    path.write_text(ritz_text(), encoding="utf-8")  # the reference brake on drum orders 0…7, 2 modes per family
    out = cli("convergence", "--params", str(path), "--mu-max", "0.5", "--json")
    assert out.status == 0, out.stderr
    d = json.loads(out.stdout)
    assert [(r["drum_max_order"], r["shoe_modes"]) for r in d["rungs"]] == [(7, 2), (10, 4)]  # (4, 0) has no modes
    assert d["own_rung"] == 0
    own, big = (sorted(o for o in _direct(N, n)[2] if o[0] <= 0.5) for N, n in ((7, 2), (10, 4)))
    assert len(d["onsets"]) == len(big) >= 2
    for o, b in zip(d["onsets"], big):
        assert o["mu_c"][1] == pytest.approx(b[0], rel=1e-8)
        a = min(own, key=lambda x: abs(x[1] - b[1]))  # the same onset on the brake's own basis
        assert o["mu_c"][0] == pytest.approx(a[0], rel=1e-8)
        change = abs(b[0] / a[0] - 1.0)
        assert o["change_mu_c"][1] == pytest.approx(change, rel=1e-6)
        assert o["converged"] is (change < 1e-3 and o["change_frequency"][1] < 1e-3)
    text = cli("convergence", "--params", str(path), "--mu-max", "0.5")
    assert "the brake's own basis 7/2 against the larger rung 10/4" in text.stdout


@pytest.mark.parametrize("args, fragments", [
    (["--drum-orders", "6,x"], ("--drum-orders", "comma list of integers")),
    (["--drum-orders", ""], ("--drum-orders", "comma list of integers")),
    (["--shoe-modes", "2.5,4"], ("--shoe-modes", "comma list of integers")),
    (["--drum-orders", "6,201"], ("--drum-orders", "201", "0 … 200")),
    (["--drum-orders=-1,6"], ("--drum-orders", "-1", "0 … 200")),
    (["--shoe-modes", "2,51"], ("--shoe-modes", "51", "0 … 50")),
    (["--drum-orders", "9,6"], ("--drum-orders", "must not decrease")),
    (["--drum-orders", "6,9,12", "--shoe-modes", "2,4"], ("--drum-orders has 3", "--shoe-modes 2")),
    (["--drum-orders", "6", "--shoe-modes", "2"], ("at least two rungs",)),
    (["--drum-orders", "6,6", "--shoe-modes", "2"], ("repeat",)),
    (["--mu-max", "0"], ("--mu-max",)),
    (["--params", "/nonexistent/brake.toml"], ("brake.toml",)),
])
def test_bad_input_exits_2_with_one_line(cli, args, fragments):
    assert_usage_error(cli("convergence", "--params", paper_params(), *args), *fragments)


def test_mode_changes_and_verdicts_against_independent_solves(cli):
    """``brakegen convergence --json`` on a short ladder (4/1 → 6/2: 25 and 37 DOF) where many
    modes are not yet converged: each judged mode's frequencies, its change and its verdict
    against the two bases solved here (``ritz_quadrature.assemble`` on a ``DofLayout.ritz`` built
    here, ``scipy.linalg.eigh``). A mode's counterpart on the smaller basis is taken by
    frequency where that is unambiguous (the nearest within the study's 2 % window and the next
    one at least 3× farther); none within 2 %: it has no counterpart, no change, and is not
    converged. The change is |f₆/₂ / f₄/₁ − 1| and the verdict that change < 0.1 %. Fails if the
    change is taken the other way round (f₄/₁ / f₆/₂), against a mode's neighbour, or the
    tolerance is not 0.1 %."""
    from brakegen import convergence

    out = cli("convergence", "--params", paper_params(), "--drum-orders", "4,6", "--shoe-modes", "1,2",
              "--mu-max", "0.1", "--json")
    assert out.status == 0, out.stderr
    d = json.loads(out.stdout)
    (_, small, _), (_, big, _) = (_direct_modes(N, n) for N, n in ((4, 1), (6, 2)))
    small = small[small >= convergence.ZERO_HZ]
    modes = [m for m in d["modes"] if m["converged"] is not None]
    assert all(m["frequency_hz"][-1] < convergence.ZERO_HZ for m in d["modes"] if m["converged"] is None)
    np.testing.assert_allclose([m["frequency_hz"][-1] for m in modes], big[big >= convergence.ZERO_HZ][:len(modes)],
                               rtol=1e-10)
    assert len(modes) == np.count_nonzero((big >= convergence.ZERO_HZ) & (big < F_MAX))
    checked, verdicts, unmatched = 0, set(), 0
    for m in modes:
        f = m["frequency_hz"][-1]
        near = np.argsort(np.abs(small / f - 1))
        d1, d2 = (abs(small[near[k]] / f - 1) for k in (0, 1))
        if d1 > convergence.FREQ_WINDOW:
            assert m["change"] == [None, None] and m["converged"] is False, m
            unmatched += 1
        elif d2 >= 3 * d1:
            change = abs(f / small[near[0]] - 1)
            assert m["frequency_hz"][0] == pytest.approx(small[near[0]], rel=1e-10), m
            assert m["change"][1] == pytest.approx(change, rel=1e-6), m
            assert m["converged"] is bool(change < 1e-3), m
            checked += 1
            verdicts.add(m["converged"])
    assert checked >= 10 and verdicts == {True, False} and unmatched >= 1, (checked, verdicts, unmatched)


def _direct_modes(N, n):
    """Rung (N, n) solved here, modes only: (size, μ = 0 frequencies up to 1.2 × 10 kHz — the
    study's candidates for matching —, None)."""
    from brakegen import params
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    layout = DofLayout.ritz(drum_orders=range(N + 1), drum="extensible",
                            shoe_modes={"symmetric": n, "antisymmetric": n, "rigid": True})
    s = assemble(params.reference("paper"), layout, friction_at="surface")
    f = np.sqrt(np.clip(sl.eigh(s.K0, s.M, eigvals_only=True), 0, None)) / (2 * math.pi)
    return layout.size, f[f < 1.2 * F_MAX], None
