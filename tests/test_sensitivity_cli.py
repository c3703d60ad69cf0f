"""``brakegen sensitivity`` and ``brakegen fit`` end to end.

References: ``brakegen stability --json`` for the onsets the sensitivities belong to; central
differences of μ_c through ``params`` + ``stability`` for one printed derivative; for the fit,
frequencies computed from a brake with known changed parameters (synthetic recovery, noise-free
and with 0.5 % noise: the ±1σ intervals must cover the truth about as often as 1σ should);
the fact that only E·I of the shoe enters the model (an unidentifiable pair); ``params --check``
for the written file.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from brakegen import params, stability
from brakegen.sensitivity import fit, paper
from conftest import assert_usage_error, paper_params

TRUE = {"lining.E": 0.3e9 * 1.3, "drum.E": 110e9 * 0.95, "shoe.inertia": 3.5135e-8 * 1.1}


def _true_brake():
    brake = params.reference("paper")
    for key, value in TRUE.items():
        brake = brake.with_value(key, value)
    return brake


def _write_csv(path, freqs, extra=None):
    lines = ["frequency_hz" + ("," + ",".join(extra[0]) if extra else "")]
    for n, f in enumerate(freqs):
        lines.append(repr(float(f)) + ("," + ",".join(extra[1][n]) if extra else ""))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_sensitivity_json_follows_the_stability_onsets(cli, tmp_path):
    out = cli("sensitivity", "--params", paper_params(), "--json", "--wrt", "lining.E,drum.wall", "--plot", tmp_path / "t.png")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    stab = json.loads(cli("stability", "--params", paper_params(), "--json").stdout)
    expected = [(f"S = {o['S']}", o["mu_critical"], o["onset_frequency_hz"]) for o in stab["drum_orders"] if o["mu_critical"]]
    assert [o["label"] for o in data["onsets"]] == [e[0] for e in expected]
    for o, (_, mu_c, f) in zip(data["onsets"], expected):
        # the derivative kernels' values agree with the value kernels' to ~1e-15 (joint CSE);
        # the onset frequency of a bisected coalescence is only good to ~1e-8
        assert o["mu_c"] == pytest.approx(mu_c, rel=1e-12)
        assert o["frequency_hz"] == pytest.approx(f, rel=1e-7)
    for o in data["onsets"]:
        assert {s["key"] for s in o["sensitivities"]} == {"lining.E", "drum.wall"}
        for s in o["sensitivities"]:
            assert set(s) == {"key", "value", "d_mu_c", "d_frequency_hz", "normalised", "scale"}
            assert s["scale"] == s["value"]  # (not a start angle)
            assert s["normalised"] == pytest.approx(s["value"] / o["mu_c"] * s["d_mu_c"], rel=1e-12)
    # one printed derivative against a central difference of mu_c (S = 2, lining.E)
    h = 0.3e9 * 1e-4
    brake = params.reference("paper")

    def mu_c(E):
        s = paper.systems(brake.with_value("lining.E", E), [])[0]
        return stability.flutter_onset(s.M, s.K0, s.K1, p_max=2.0).p

    fd = (mu_c(0.3e9 + h) - mu_c(0.3e9 - h)) / (2 * h)
    d = next(s for s in data["onsets"][0]["sensitivities"] if s["key"] == "lining.E")["d_mu_c"]
    assert d == pytest.approx(fd, rel=1e-5)
    assert (tmp_path / "t.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _s2_onset(brake, S=2):
    """(μ_c, onset Hz) of the S = 2 order (or S): flutter_onset on the value kernels' assembly, the
    frequency from the merging pair's mean eigenvalue of M⁻¹K(μ) just past μ_c (analytic through
    the merge, so differences of it are not limited by the bisection)."""
    from brakegen.assembly import assemble

    m = next(m for m in assemble(brake) if m.S == S)
    mu = stability.flutter_onset(m.M, m.lining_stiffness, m.friction_stiffness, p_max=2.0).p
    lam = np.linalg.eigvals(np.linalg.solve(m.M, m.stiffness(mu * (1 + 1e-9))))
    pair = lam[np.argsort(-np.abs(lam.imag))[:2]]
    return mu, np.sqrt(pair.real.mean()) / (2 * np.pi)


def test_sensitivity_text_rows_against_central_differences(cli):
    """Every row of the S = 2 block of the text table (all 18 default keys of the paper brake):
    dμ_c/dp and df/dp against central differences (step 1e-4 of p, 1e-2° for angles) of
    :func:`_s2_onset` on brakes rebuilt with ``with_value``, (p/μ_c)·dμ_c/dp from those to its 4
    printed decimals, the header's μ_c and onset Hz, and the ranking by |(p/μ_c)dμ_c/dp|. Fails
    with a derivative's sign flipped, a key's derivative under another key's name, the
    normalisation by f instead of μ_c, or angles differentiated per radian."""
    out = cli("sensitivity", "--params", paper_params())
    assert out.status == 0, out.stderr
    block = out.stdout.split("S = 2:")[1].split("S = 5:")[0]
    head, _, *lines = block.splitlines()
    rows = [line.split() for line in lines if line.strip()]
    base = params.reference("paper")
    assert sorted(r[0] for r in rows) == sorted(paper.default_keys(base))
    mu0, f0 = _s2_onset(base)
    assert head.strip() == f"mu_c = {mu0:.6g} at {f0:.2f} Hz"
    normalised = []
    for key, value, d_mu, d_f, norm, *_ in rows:
        p = base.value(key)
        ref = base.value(key.replace(".start", ".arc")) if key.endswith(".start") else p  # a start: its arc
        assert float(value) == pytest.approx(p, rel=5e-5)
        h = 1e-2 if key.endswith((".start", ".arc")) else 1e-4 * p  # degrees for angles
        (mu_hi, f_hi), (mu_lo, f_lo) = (_s2_onset(base.with_value(key, p + s)) for s in (h, -h))
        fd_mu, fd_f = (mu_hi - mu_lo) / (2 * h), (f_hi - f_lo) / (2 * h)
        assert float(d_mu) == pytest.approx(fd_mu, rel=2e-4), (key, d_mu, fd_mu)
        assert float(d_f) == pytest.approx(fd_f, rel=2e-4, abs=1e-7 * f0 / (h / 1e-4)), (key, d_f, fd_f)
        assert abs(float(norm) - ref / mu0 * fd_mu) <= 5e-5 + 2e-4 * abs(ref / mu0 * fd_mu), (key, norm)
        normalised.append(abs(ref / mu0 * fd_mu))
    assert all(a >= b - 1e-4 for a, b in zip(normalised, normalised[1:]))  # ranked, largest first
    assert max(normalised) > 1.0 and sum(n > 0.01 for n in normalised) >= 10  # the ranking is not trivial


def test_tornado_bars_are_central_differences(cli, tmp_path, monkeypatch):
    """``--plot``: one panel per onset (S = 2, S = 5 of the paper brake), titled with its μ_c and
    onset Hz, one bar per key of length (p/μ_c)·dμ_c/dp (% change of μ_c per 1 % of p) from
    central differences of :func:`_s2_onset` computed here, green when it raises μ_c, the
    largest |bar| on top; read back from the Figure as written. Fails with the bars of one
    onset drawn in another's panel, the labels reversed against the bars, or a factor (the
    chart drew 10× the sensitivity, "+10 % of p", once)."""
    from matplotlib.colors import to_rgb

    from brakegen import plots

    figures = []
    real = plots._write_figure
    monkeypatch.setattr(plots, "_write_figure", lambda fig, path: (figures.append(fig), real(fig, path))[1])
    keys = ["lining.E", "leading.arc", "shoe.radius", "drum.wall"]
    out = cli("sensitivity", "--params", paper_params(), "--wrt", ",".join(keys), "--plot", tmp_path / "t.png")
    assert out.status == 0, out.stderr
    (fig,) = figures
    base = params.reference("paper")
    assert len(fig.axes) == 2
    for ax, S in zip(fig.axes, (2, 5)):
        mu0, f0 = _s2_onset(base, S)
        assert ax.get_title() == f"S = {S}: μ_c = {mu0:.4g} at {f0:.1f} Hz"
        want = {}
        for key in keys:
            p = base.value(key)
            h = 1e-2 if key.endswith(".arc") else 1e-4 * p
            d = (_s2_onset(base.with_value(key, p + h), S)[0] - _s2_onset(base.with_value(key, p - h), S)[0]) / (2 * h)
            want[key] = p / mu0 * d
        bars = sorted(ax.patches, key=lambda b: b.get_y())
        labels = [t.get_text() for t in ax.get_yticklabels()]
        assert sorted(labels) == sorted(keys) and len(bars) == len(keys)
        for bar, key in zip(bars, labels):
            assert bar.get_width() == pytest.approx(want[key], rel=2e-4, abs=1e-6), (S, key)
            green = tuple(bar.get_facecolor()[:3]) == pytest.approx(to_rgb("tab:green"))
            assert green == (want[key] > 0), (S, key)
        widths = [abs(b.get_width()) for b in bars]
        assert widths == sorted(widths)  # bottom to top: the largest on top
        assert max(widths) > 0.5  # (a chart of zeros would pass the rest)


def test_sensitivity_text_states_an_effect_the_brake_shows(cli):
    """The last column's linearised change of μ_c for the stated step of p is the change of μ_c
    the brake shows when p is changed by that step (the S = 2 onset of the paper brake,
    recomputed with ``stability.flutter_onset`` on the changed brake); every stated effect stays
    within the 50 % of μ_c the step rule allows."""
    from brakegen.assembly import assemble

    out = cli("sensitivity", "--params", paper_params(), "--wrt", "lining.E,leading.arc,shoe.radius")
    assert out.status == 0, out.stderr
    block = out.stdout.split("S = 2:")[1].split("S = 5:")[0]
    lines = [line for line in block.splitlines()[2:] if line.strip()]
    assert sorted(line.split()[0] for line in lines) == ["leading.arc", "lining.E", "shoe.radius"]

    def mu_c(brake):
        m = next(m for m in assemble(brake) if m.S == 2)
        return stability.flutter_onset(m.M, m.lining_stiffness, m.friction_stiffness, p_max=2.0).p

    base = params.reference("paper")
    for line in lines:
        key, value = line.split()[0], float(line.split()[1])
        step, effect = line.rsplit("  ", 1)[1].split(": mu_c ")  # "+10 %", "+1.38 %"
        stated = float(effect.rstrip(" %")) / 100
        assert abs(stated) <= 0.5
        changed = (value + float(step.rstrip("°")) if step.endswith("°")
                   else value * (1 + float(step.rstrip(" %")) / 100))
        actual = mu_c(base.with_value(key, changed)) / mu_c(base) - 1
        assert actual == pytest.approx(stated, abs=max(0.1 * abs(stated), 2e-3)), (key, step, stated, actual)


@pytest.mark.parametrize("args,fragments", [
    (["--wrt", "lining.Q"], ["lining.Q", "allowed"]),
    (["--wrt", "friction"], ["friction", "not a physical parameter"]),
    (["--wrt", "lining.E,lining.E"], ["given twice"]),
    (["--wrt", "drum.radius"], ["drum.radius", "braking_radius"]),
    (["--plot", "x.gif"], [".gif", ".png"]),
    (["--wrt", ","], ["empty key"]),
])
def test_sensitivity_bad_input_exits_2(cli, args, fragments):
    assert_usage_error(cli("sensitivity", "--params", paper_params(), *args), *fragments)


def test_fit_recovers_known_parameters_noise_free(cli, tmp_path):
    _, f, _ = fit.model_frequencies(_true_brake(), [])
    measured = _write_csv(tmp_path / "m.csv", f)
    out = cli("fit", "--params", paper_params(), "--measured", measured, "--free", "lining.E,drum.E=5e10:2e11,shoe.inertia",
              "--json", "--out", tmp_path / "fitted.toml")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    assert [r["key"] for r in data["fitted"]] == list(TRUE)
    for r in data["fitted"]:
        assert r["value"] == pytest.approx(TRUE[r["key"]], rel=1e-6)
        assert 0 <= r["std_error"] <= 1e-9 * r["value"]  # noise-free: round-off residuals, round-off errors
    assert max(abs(x) for x in data["residuals_hz"]) < 1e-6 * max(f)
    assert len(data["correlation"]) == 3 and data["correlation"][0][0] == pytest.approx(1.0)
    assert data["unidentifiable"] == []
    assert cli("params", "--check", tmp_path / "fitted.toml").status == 0
    back = params.load(tmp_path / "fitted.toml")
    for key, value in TRUE.items():
        assert back.value(key) == pytest.approx(value, rel=1e-6)


def test_fit_with_noise_covers_the_truth_within_its_standard_errors():
    """0.5 % noise on 16 frequencies, 12 seeds × 3 parameters: the ±1σ intervals should cover
    the truth ~68 % of the time (binomial sd ~8 % over 36 intervals); bench/sensitivity.py runs 100.
    The local fit alone (starts=0): its intervals are the subject here; the search from other
    starts is tested on its own (tests/test_sensitivity_ritz.py)."""
    _, f, _ = fit.model_frequencies(_true_brake(), [])
    brake = params.reference("paper")
    free = fit.parse_free("lining.E,drum.E,shoe.inertia", brake)
    hits = []
    for seed in range(12):
        noisy = f * (1 + 0.005 * np.random.default_rng(seed).standard_normal(len(f)))
        m = fit.Measured(noisy, np.ones(len(f)), [None] * len(f), [""] * len(f))
        r = fit.fit(brake, m, free, starts=0)
        hits += [abs(v - TRUE[k.key]) <= e for k, v, e in zip(free, r.values, r.std_errors)]
    assert 0.4 <= np.mean(hits) <= 0.95, np.mean(hits)


def test_fit_reports_an_unidentifiable_combination(cli, tmp_path):
    _, f, _ = fit.model_frequencies(_true_brake(), [])
    out = cli("fit", "--params", paper_params(), "--measured", _write_csv(tmp_path / "m.csv", f), "--free", "shoe.E,shoe.inertia,lining.E", "--json")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    (combo,) = data["unidentifiable"]  # only E·I of the shoe enters: ln E − ln I is free
    assert set(combo) == {"shoe.E", "shoe.inertia"}
    assert combo["shoe.E"] == pytest.approx(-combo["shoe.inertia"], rel=1e-6)
    assert all(r["std_error"] is None for r in data["fitted"])
    text = cli("fit", "--params", paper_params(), "--measured", tmp_path / "m.csv", "--free", "shoe.E,shoe.inertia")
    assert "unidentifiable" in text.stdout and "shoe.E" in text.stdout


def test_fit_pairs_by_drum_order_and_component(tmp_path):
    labels, f, _ = fit.model_frequencies(params.reference("paper"), [])
    S3 = [k for k, (S, _, c) in enumerate(labels) if S == 3 and c == "drum"]
    m = fit.parse_measured(f"frequency_hz,drum_order,component\n{f[S3[0]] * 1.01},3,drum\n{f[S3[1]] * 0.99},3,drum\n")
    chosen = fit.pair(m, labels, f)
    assert chosen == S3


@pytest.mark.parametrize("csv,free,fragments", [
    ("frequency_hz\n1000\n2000\n", "lining.Q", ["--free lining.Q", "allowed"]),
    ("frequency_hz\n1000\n2000\n", "lining.E,lining.E", ["--free lining.E", "given twice"]),
    ("frequency_hz\n1000\n2000\n", "lining.E=5e8:1e8", ["bound order"]),
    ("frequency_hz\n1000\n2000\n", "lining.E=1e9:2e9", ["outside"]),
    ("freq\n1000\n2000\n", "lining.E", ["no frequency_hz column"]),
    ("frequency_hz\n1000\n", "lining.E,drum.E", ["1 frequencies for 2 free parameters"]),
    ("frequency_hz\n1700\n2300\n", "trailing.start=170:190", ["trailing.start", "moves none"]),
    ("frequency_hz\n1700\n2300\n", "trailing.start", ["trailing.start", "bounds in degrees"]),
    ("frequency_hz\n1700\n2300\n", "trailing.start=0:190", ["bound 0", "overlap"]),
    ("frequency_hz\nabc\n", "lining.E", ["line 2", "not a number"]),
    ("frequency_hz,drum_order\n1000,9\n", "lining.E", ["drum_order 9"]),
])
def test_fit_bad_input_exits_2(cli, tmp_path, csv, free, fragments):
    path = tmp_path / "m.csv"
    path.write_text(csv)
    assert_usage_error(cli("fit", "--params", paper_params(), "--measured", path, "--free", free), *fragments)


def _frequencies(brake) -> np.ndarray:
    """μ = 0 frequencies (Hz) of every drum order, ascending within each: scipy.linalg.eigh of
    K − L·A and M assembled for this brake alone (no derivative kernels)."""
    import scipy.linalg

    from brakegen.assembly import assemble

    return np.concatenate([np.sqrt(scipy.linalg.eigh(m.lining_stiffness, m.M, eigvals_only=True)) / (2 * np.pi)
                           for m in assemble(brake)])


def test_fit_values_standard_errors_and_correlation_against_finite_differences(cli, tmp_path):
    """``brakegen fit --json`` on 16 frequencies with 0.5 % noise (three free parameters) against
    a fit made here: ``scipy.optimize.least_squares`` on the relative residuals of the
    frequencies of brakes rebuilt with ``Brake.with_value`` (eigh of each order's K − L·A, M),
    with its own finite-difference Jacobian ('3-point'), each measured frequency paired with the
    model mode it was made from (the rows name their drum order); then at that optimum the Jacobian in ln p by Richardson
    extrapolated central differences (steps 1e-4 and 5e-5 in ln p) and the covariance
    s² (JᵀJ)⁻¹, s² = Σr²/(m − n), in plain ``numpy.linalg.inv``: the printed values, standard
    errors, correlation and residuals. Fails if the standard errors miss s (or use m for
    m − n), if the Jacobian is wrong, or if the fit stops short of the optimum."""
    from scipy.optimize import least_squares

    base = params.reference("paper")
    f_true = _frequencies(_true_brake())
    measured = f_true * (1 + 0.005 * np.random.default_rng(4).standard_normal(f_true.size))
    # each row names its mode's drum order (a shoe mode of 7579.47 Hz lies in every order: by
    # frequency alone the rows would pair across orders); within an order the noise keeps the
    # modes' order, so the least-cost pairing is the one the rows were made from
    S = np.repeat(base.model.drum_orders, 4)
    assert all(np.all(np.diff(measured[S == s]) > 0) for s in base.model.drum_orders)
    csv = _write_csv(tmp_path / "m.csv", measured, (["drum_order"], [[str(s)] for s in S]))
    out = cli("fit", "--params", paper_params(), "--measured", csv, "--free", "lining.E,drum.E,shoe.inertia", "--json")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    assert [(p["drum_order"], p["mode"]) for p in data["pairs"]] == [(int(s), 1 + i % 4) for i, s in enumerate(S)]
    keys = list(TRUE)
    start = np.array([base.value(k) for k in keys])

    def model(lnx):
        brake = base
        for k, p in zip(keys, start * np.exp(lnx)):
            brake = brake.with_value(k, float(p))
        return (_frequencies(brake) - measured) / measured

    ref = least_squares(model, np.log(np.array([TRUE[k] for k in keys]) / start), jac="3-point",
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    values = start * np.exp(ref.x)
    got = np.array([r["value"] for r in data["fitted"]])
    np.testing.assert_allclose(got, values, rtol=1e-6)
    r = model(ref.x)
    np.testing.assert_allclose(data["residuals_hz"], r * measured, rtol=1e-4, atol=1e-6 * measured.max())

    def central(h):
        return np.stack([(model(ref.x + h * e) - model(ref.x - h * e)) / (2 * h) for e in np.eye(3)], axis=1)

    J = (4 * central(5e-5) - central(1e-4)) / 3  # ∂r/∂ln p
    m, n = J.shape
    cov = float(r @ r) / (m - n) * np.linalg.inv(J.T @ J)  # of ln p
    std = values * np.sqrt(np.diag(cov))
    corr = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
    np.testing.assert_allclose([p["std_error"] for p in data["fitted"]], std, rtol=1e-3)
    np.testing.assert_allclose(data["correlation"], corr, rtol=1e-3, atol=1e-4)
    assert np.max(np.abs(corr - np.eye(3))) > 0.05  # the parameters do correlate: off-diagonals checked
    assert all(abs(v / TRUE[k] - 1) < 4 * e / TRUE[k] for k, v, e in zip(keys, got, std))  # noise-sized errors
