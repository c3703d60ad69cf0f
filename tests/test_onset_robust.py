"""Onsets that used to be confidently wrong (issue 7, items 1–4 and 16), each against a reference
computed another way: the dense state-space scan (:mod:`brakegen.stability.dense`), 40-digit
mpmath eigenvalues, or the same brake described the other way round."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest

from conftest import flicker_system, paper_params, pencil_real_roots

from brakegen import analysis, params
from brakegen.assembly import assemble
from brakegen.stability import flutter_onset
from brakegen.stability.dense import dense_onset

ROOT = Path(__file__).resolve().parents[1]


def _brake(**values):
    b = params.reference("paper")
    for key, value in values.items():
        b = b.with_value(key.replace("__", "."), value)
    return b


def _dense(brake, mu_max=2.0):
    sign = brake.model.friction_direction
    return [dense_onset(m.M, m.lining_stiffness, sign * m.friction_stiffness, m.C, p_max=mu_max)
            for m in assemble(brake)]


def _assert_matches_dense(brake, mu_tol=1e-6, hz_tol=0.1):
    got = analysis.critical_friction(brake)
    for o, d in zip(got, _dense(brake)):
        assert (o.mu_critical is None) == (d is None), (o.S, o.mu_critical, d)
        if d is not None:
            assert o.mu_critical == pytest.approx(d.p, abs=mu_tol), o.S
            assert o.frequency_hz == pytest.approx(d.frequency_hz, abs=hz_tol), o.S
    return got


# --- item 1: no false "unstable from μ = 0" ---------------------------------------------------


def test_identical_shoes_degenerate_pair_is_not_a_zero_onset():
    """Shoe order 3: the two identical shoes' modes form an exact doublet at 63.8 kHz that friction
    does not split. It used to give S = 2 "μ_c = 0.0000 at 63802.8 Hz"; the dense scan (and
    mpmath, next test) put the onset at 0.4421 where the two drum modes merge."""
    got = _assert_matches_dense(_brake(model__order=3))
    s2 = got[0]
    assert s2.S == 2 and s2.mu_critical == pytest.approx(0.44210, abs=1e-5)
    assert s2.frequency_hz == pytest.approx(2137.8, abs=0.1)
    assert all(o.mu_critical is None or o.mu_critical > 0.05 for o in got)


def _mp_growth(model, mu):
    """max |Im √λ| of M⁻¹(K0 + μK1) in 40-digit arithmetic (rad/s; 0 while all λ are real)."""
    mp.mp.dps = 40
    K = model.lining_stiffness + mu * model.friction_stiffness
    A = mp.matrix(np.linalg.inv(model.M).tolist()) * mp.matrix(K.tolist())
    return max(abs(mp.im(mp.sqrt(e))) for e in mp.eig(A, left=False, right=False))


@pytest.mark.parametrize("key, value, S", [("lining.E", 1e3, 2), ("lining.E", 1e5, 3),
                                           ("model.order", 3, 2)])
def test_weak_coupling_onset_brackets_the_mpmath_coalescence(key, value, S):
    """Very soft linings couple the drum pair so weakly that σ/ω stays ~1e-8 for a while past the
    coalescence; the onset must still be the coalescence itself: real eigenvalues (at 40
    digits) just below μ_c, complex ones just above."""
    brake = params.reference("paper").with_value(key, value)
    model = next(m for m in assemble(brake) if m.S == S)
    o = next(o for o in analysis.critical_friction(brake) if o.S == S)
    assert o.mu_critical is not None and o.mu_critical > 0.1
    below = _mp_growth(model, o.mu_critical * (1 - 1e-6))
    above = _mp_growth(model, o.mu_critical * (1 + 1e-6))
    assert below < 1e-20 and above > 1e-6


@pytest.mark.parametrize("values", [
    {"leading__arc": 5.0, "trailing__arc": 5.0},
    {"drum__E": 1e13},  # the limit of [drum] E; 1e15 (the tester's) is refused now
    {"model__drum_orders": [26, 27, 30]},
    {"model__order": 50},
], ids=["arcs-5deg", "drum-E-1e13", "drum-orders-26+", "shoe-order-50"])
def test_extreme_brakes_match_the_dense_scan(values):
    got = _assert_matches_dense(_brake(**values), mu_tol=1e-4)
    assert all(o.mu_critical is None or o.mu_critical > 0.01 for o in got)


# --- item 2: damped brakes --------------------------------------------------------------------


def test_vanishing_damping_gives_the_undamped_onsets():
    """ζ = 1e-308 used to report μ_c = 0 with a mode "merging" with itself."""
    plain = analysis.critical_friction(params.reference("paper"))
    tiny = analysis.critical_friction(_brake(model__damping__drum=1e-308,
                                             model__damping__leading=1e-308))
    for a, b in zip(plain, tiny):
        assert (a.mu_critical is None) == (b.mu_critical is None)
        if a.mu_critical is not None:
            assert b.mu_critical == pytest.approx(a.mu_critical, rel=1e-8)
            assert b.frequency_hz == pytest.approx(a.frequency_hz, abs=0.1)
            assert b.merging == a.merging and b.merging[0] != b.merging[1]
        assert b.unstable == a.unstable


def test_drum_damping_onsets_and_frequencies_match_the_dense_scan():
    """Drum damping 0.01: S = 2 stable to 1.0593, S = 3 stable to 2, and the S = 5 onset at the
    growing mode's 8466.8 Hz (it was printed at a shoe mode's 6850.2 Hz)."""
    got = _assert_matches_dense(_brake(model__damping__drum=0.01))
    by = {o.S: o for o in got}
    assert by[2].mu_critical == pytest.approx(1.0593, abs=1e-4)
    assert by[3].mu_critical is None
    assert by[5].frequency_hz == pytest.approx(8466.75, abs=0.1)
    assert by[5].merging[0] != by[5].merging[1]


def test_unstable_flag_is_beyond_the_band_not_round_off(tmp_path):
    """JSON "unstable" used to be true for σ = 1.3e-12 (round-off of a damped but stable point)."""
    text = params.reference_text("paper").replace("damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }",
                                           "damping  = { drum = 0.0, leading = 1e-12, trailing = 0.0 }")
    f = tmp_path / "b.toml"
    f.write_text(text)
    out = subprocess.run([sys.executable, "-m", "brakegen", "stability", "--params", str(f), "--json"],
                         capture_output=True, text=True, check=True)
    orders = {o["S"]: o for o in json.loads(out.stdout)["drum_orders"]}
    assert [orders[S]["unstable"] for S in (2, 3, 4, 5)] == [False, False, False, True]
    # and the verdict is the band's: growing modes are the ones with σ > 5e-8·|s|
    for o in json.loads(out.stdout)["operating_point"]["drum_orders"]:
        for m in o["modes"]:
            s = abs(complex(m["growth_rate"], 2 * math.pi * m["frequency_hz"]))
            assert m["unstable"] == (m["growth_rate"] > 5e-8 * s)


def test_a_modes_verdict_uses_the_spectrums_floor():
    """Mode.unstable is the verdict of :mod:`brakegen.stability.band` on the mode's whole spectrum
    (σ normalised by max(|s|, 1 % of the spectrum's largest |s|), as onsets, sweeps and studies
    judge): a slow mode, |s| = 1e-4 of the largest, with σ = 1e-4 1/s is growing alone
    (σ/|s| = 1e-6) but neutral in its spectrum (1e-8) — it was judged alone. modes_at gives each
    mode its spectrum's scale."""
    from brakegen.analysis import Mode, modes_at
    from brakegen.stability.band import growing

    spectrum = np.array([complex(1e-4, 100.0), complex(-1.0, 1e6)])
    for k, s in enumerate(spectrum):
        alone, within = Mode(s, {}, np.zeros(4)), Mode(s, {}, np.zeros(4), float(np.abs(spectrum).max()))
        assert alone.unstable == bool(growing(spectrum[k:k + 1])[0])
        assert within.unstable == bool(growing(spectrum)[k])
    assert Mode(spectrum[0], {}, np.zeros(4)).unstable and not Mode(spectrum[0], {}, np.zeros(4), 1e6).unstable
    model = assemble(params.reference("paper"))[0]
    modes = modes_at(model, 0.4)
    assert {m.spectrum_scale for m in modes} == {max(abs(m.s) for m in modes)}


# --- item 3: the sign of friction -------------------------------------------------------------


def test_negative_friction_forward_is_positive_friction_reverse():
    """Unequal shoes (so the two directions differ): friction = -0.4 forward and 0.4 reverse are
    the same brake (it gave 1.2499 vs 1.7528 at S = 5)."""
    base = _brake(leading__arc=110.0, trailing__arc=140.0, trailing__start=190.0)
    a = analysis.critical_friction(base.with_value("friction", -0.4))
    b = analysis.critical_friction(base.with_value("friction", 0.4).with_value("model.rotation", "reverse"))
    fwd = analysis.critical_friction(base.with_value("friction", 0.4))
    assert [o.mu_critical for o in a] == [o.mu_critical for o in b]
    assert [o.frequency_hz for o in a] == [o.frequency_hz for o in b]
    assert [o.mu_critical for o in a] != [o.mu_critical for o in fwd]  # the direction matters
    _assert_matches_dense(base.with_value("friction", -0.4))


# --- item 4: the README's Python example on a damped brake -----------------------------------


def test_readme_python_example_keeps_damping(tmp_path):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    assert "C=model.C" in block
    f = tmp_path / "mybrake.toml"
    f.write_text(params.reference_text("paper").replace(
        "damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }",
        "damping  = { drum = 0.02, leading = 0.05, trailing = 0.05 }"))
    code = block.replace('"mybrake.toml"', repr(str(f)))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=tmp_path)
    printed = [line.split(" ", 1) for line in out.stdout.splitlines() if line[:1].isdigit()]
    cli = subprocess.run([sys.executable, "-m", "brakegen", "stability", "--params", str(f), "--json"],
                         capture_output=True, text=True, check=True)
    expect = {o["S"]: o["mu_critical"] for o in json.loads(cli.stdout)["drum_orders"]}
    assert len(printed) == len(expect)
    for S, rest in printed:
        got = eval(rest)  # the example prints `onset and (onset.p, onset.frequency_hz)`
        if expect[int(S)] is None:
            assert got is None
        else:
            assert got[0] == pytest.approx(expect[int(S)], rel=1e-12)


# --- item 16: the complex-mode table ----------------------------------------------------------


def test_operating_point_table_against_eigenvalues():
    """Every mode of the table is an eigenvalue of the assembled system at the configured μ, with
    ζ = −σ/|s| and effective damping −2σ/ω, on a damped brake."""
    brake = _brake(model__damping__drum=0.02)
    out = subprocess.run([sys.executable, "-m", "brakegen", "modes", "--params", str(paper_params()), "--json"], capture_output=True,
                         text=True, check=True)
    assert "operating_point" in json.loads(out.stdout)
    table = analysis.operating_modes(brake)
    mu = brake.model.signed_friction
    for model, order in zip(assemble(brake), table):
        n = 4
        S = np.zeros((2 * n, 2 * n))
        S[:n, n:] = np.eye(n)
        S[n:, :n] = -np.linalg.solve(model.M, model.stiffness(mu))
        S[n:, n:] = -np.linalg.solve(model.M, model.C)
        ev = np.linalg.eigvals(S)
        ev = np.sort_complex(ev[ev.imag > 0])
        got = np.sort_complex(np.array([m.s for m in order.modes]))
        np.testing.assert_allclose(got, ev, rtol=1e-10)
        for m in order.modes:
            assert m.damping_ratio == pytest.approx(-m.s.real / abs(m.s))
            assert m.effective_damping == pytest.approx(-2 * m.s.real / m.s.imag)
            assert sum(m.shares.values()) == pytest.approx(1.0)



def test_an_undamped_onset_bisected_on_the_bands_edge_says_so(monkeypatch):
    """When the refinement of an undamped onset falls back to bisecting the band's edge (the
    pair cannot be followed, _LOST, and its squared distance has no clean sign change), the
    onset is labelled "edge" with a linear σ coefficient, as _report_pair labels one (the
    sensitivities then differentiate the onset itself, not the meeting's formula). The
    fallback forced here on the 2-DOF toy: the edge still lies at the closed-form μ_c (an
    undamped coalescence clears the band within ~1e-14·μ_c), and the coefficient is σ/dp of
    numpy's eigenvalues dp = 1e-6·μ_c above it."""
    from brakegen import toy
    from brakegen.stability import onset as on

    model = toy.REFERENCE
    M, K0, K1, _ = model.matrices()
    monkeypatch.setattr(on, "_report_pair", lambda *a, **k: on._LOST)
    monkeypatch.setattr(on, "_brentq_back", lambda *a, **k: None)
    o = flutter_onset(M, K0, K1, p_max=2.0)
    mu_c = model.critical_friction()
    assert o.p == pytest.approx(mu_c, rel=1e-9)
    assert o.growth_law == "edge" and o.start == "interior" and o.mechanism == "flutter"
    dp = 1e-6 * o.p
    s = np.linalg.eigvals(np.linalg.solve(M, K0 + (o.p + dp) * K1)).astype(complex)
    sigma = float(np.max(np.abs(np.sqrt(s).imag)))
    assert o.growth_coefficient == pytest.approx(sigma / dp, rel=1e-3)


def test_a_divergence_within_round_off_of_a_stiff_top_is_named_a_divergence():
    """A Ritz brake with anchor pins of 8e11 N/m and soft actuators (bench/ritz_vs_fe.py corners 4:
    a soft lining, 163° and 167° shoes, friction at the neutral axes; drum orders 0…24, 18 shoe
    modes per family: the basis's top at 1.5e7 rad/s) has a divergence at μ = 1.03630 — at its
    bracket's end (1e-9·μ wide) the real λ nearest 0 is round-off, ε·λ_max ≈ 0.05 rad²/s², and
    the node's eig had it +6.6e-4 where eigvals, on which the count closed the bracket, had it
    negative: the new root was "not growing" and the tracking solver named an old flutter pair
    instead — μ_c right, "flutter at 2696.8 Hz" for a divergence. Reference: a divergence is
    where a real root λ = ω² passes 0, det(K0 + μK1) = 0 — a real eigenvalue μ of the pencil
    K0 x = −μ K1 x (scipy), which a flutter onset (a coalescence at ω > 0) generically is not:
    each onset is a divergence at 0 Hz exactly when its μ_c is such an eigenvalue (to 1e-7)."""
    from bench import ritz_vs_fe as rv

    from brakegen.stability import flutter_onsets

    name, (brake, supports, friction_at) = list(rv.corners(params.reference("paper")).items())[3]
    assert name.startswith("corners 4") and friction_at == "neutral"
    s = rv.ritz(brake, supports, friction_at, orders=24, modes=18)
    got = flutter_onsets(s.M, s.K0, s.K1, None, p_max=2.0, f_max_hz=1e4)
    real = pencil_real_roots(s.K0, s.K1)
    assert len(got) == 7
    divergences = 0
    for o in got:
        is_root = bool(np.any(np.abs(real - o.p) <= 1e-7 * o.p))
        assert (o.mechanism == "divergence") == is_root, o
        assert (o.frequency_hz == 0.0) == is_root, o
        divergences += is_root
    assert divergences == 2  # μ ≈ 1.0363 and 1.1515


def test_a_divergence_inside_the_round_off_of_s_0_is_listed_once():
    """Near s = 0 the eigenvalues carry the round-off of λ = s², ε·λ_max, so |s| carries
    √ε·|s|max — 30× the band's floor (5e-10·|s|max): around a divergence the growing count
    flickers, and each flicker was bracketed and listed as an onset (a fuzzed 19-DOF Ritz brake,
    bench/hostile_inputs.py seed 71 file 26, on 5e13 N/m supports: 1555 "onsets" at 0–0.009 Hz
    within 4e-6·μ of its one divergence, mpmath at 50 digits: one real root crossing s = 0; the
    run took 60 s). Here: a soft mode (λ = 1) beside stiff ones (1e13 … 3e13) in a random basis,
    friction taking the soft one through λ = 0 with circulatory terms that form no cycle with it,
    the stiff modes damped — det(K0 + μK1) = (1 − μ)·Πd exactly (closed form), so there is one
    divergence, at μ = 1, resolvable in double precision to ε·λ_max/|dλ/dμ| ≈ 7e-3."""
    from brakegen.stability import flutter_onsets

    M, K0, K1, C, d = flicker_system()  # (conftest)
    got = flutter_onsets(M, K0, K1, C, p_max=2.0, max_evals=1500)
    assert len(got) == 1  # (7 before: one per flicker)
    assert got[0].mechanism == "divergence" and got[0].frequency_hz == 0.0
    assert abs(got[0].p - 1.0) <= 2.2e-16 * d.max()
