"""Sweeps: the chunked, closed-form path against per-point LAPACK on the same grid; the command."""

from __future__ import annotations

import csv
import math
import json

import numpy as np
import pytest
import scipy.linalg

from brakegen import params, sweep
from brakegen.assembly import assemble
from conftest import assert_usage_error, paper_params

TOL = 1e-6  # 1/s: σ below this is "not growing" (undamped round-off band)


@pytest.fixture(scope="module")
def reference():
    return params.reference("paper")


def _lapack_sigma(brake, S, mu, E_l=None, **values):
    """max Re s at one point by scipy.linalg.eigvals of the pencil, assembled from scratch."""
    for key, value in values.items():
        brake = brake.with_value(key.replace("__", "."), value)
    if E_l is not None:
        brake = brake.with_value("lining.E", E_l)
    (m,) = assemble(brake, [S])
    lam = scipy.linalg.eigvals(m.K - m.L * m.A - mu * m.L * m.B, m.M)
    return float(np.max((1j * np.sqrt(lam.astype(complex))).real.__abs__()))


def _collect(brake, axes, orders, chunk=65536):
    parts = list(sweep.run(brake, axes, orders, chunk=chunk))
    return np.concatenate([p.growth_rate for p in parts], axis=1), [np.concatenate(c) for c in zip(*(p.coords for p in parts))]


def test_grid_matches_per_point_lapack(reference):
    axes = [
        sweep.Axis("leading.arc", np.array([110.0, 132.0])),
        sweep.Axis("friction", np.linspace(0.0, 1.4, 15)),
        sweep.Axis("lining.E", np.array([1e8, 3e8, 6e8])),
    ]
    sigma, coords = _collect(reference, axes, [2, 5], chunk=7)
    assert sigma.shape == (2, 2 * 15 * 3)
    unstable = 0
    for k, S in enumerate((2, 5)):
        for i in range(sigma.shape[1]):
            arc, mu, E = coords[0][i], coords[1][i], coords[2][i]
            ref = _lapack_sigma(reference, S, mu, E, leading__arc=arc)
            if ref > TOL:
                unstable += 1
                assert sigma[k, i] == pytest.approx(ref, rel=1e-8)
            else:
                assert sigma[k, i] <= TOL
    assert unstable > 10  # the grid crosses the onset: the comparison covers both sides


def test_chunk_size_does_not_change_results(reference):
    axes = [sweep.Axis("friction", np.linspace(0, 1.2, 37)), sweep.Axis("lining.E", np.linspace(1e8, 9e8, 11))]
    a, _ = _collect(reference, axes, [2, 5], chunk=65536)
    b, _ = _collect(reference, axes, [2, 5], chunk=13)
    np.testing.assert_array_equal(a, b)


def test_reverse_rotation_flips_friction(reference):
    axes = [sweep.Axis("friction", np.linspace(0, 1.2, 13))]
    rev = reference.with_value("model.rotation", "reverse")
    neg = [sweep.Axis("friction", -np.linspace(0, 1.2, 13))]
    np.testing.assert_array_equal(_collect(rev, axes, [2, 5])[0], _collect(reference, neg, [2, 5])[0])


def test_parse_vary():
    a = sweep.parse_vary("friction=0:1:11")
    assert a.key == "friction" and a.fast and len(a.values) == 11 and a.values[-1] == 1.0
    b = sweep.parse_vary("lining.E=1e8:1e9:3:log")
    np.testing.assert_allclose(b.values, [1e8, 10**8.5, 1e9])
    c = sweep.parse_vary("leading.arc=100,120.5")
    assert not c.fast and list(c.values) == [100.0, 120.5]
    assert sweep.parse_vary("model.friction=0:1:2").key == "friction"


@pytest.mark.parametrize("start, stop, count", [
    ("-0.9", "0.9", 7), ("0", "1", 11), ("-0.3", "0.1", 5), ("0", "1", 4), ("1e8", "1e9", 10),
    ("0.05", "-1.95", 41), ("180", "190.5", 8), ("1e15", "0", 3), ("-2", "2", 100001),
    ("1.23456789012345678", "2", 3),
])
def test_linear_axis_is_the_correctly_rounded_decimal_grid(start, stop, count):
    """Each value of START:STOP:COUNT is the exact decimal grid point, rounded once — against
    exact rational arithmetic (fractions.Fraction of the texts; float() of a Fraction rounds
    correctly). numpy's linspace wrote -0.9:0.9:7's middle point as -1.1e-16."""
    from fractions import Fraction

    values = sweep.parse_vary(f"friction={start}:{stop}:{count}").values
    a, b = Fraction(start), Fraction(stop)
    picks = sorted({0, 1, count // 3, count // 2, count - 2, count - 1})
    expected = [float(a + (b - a) * k / (count - 1)) for k in picks]
    assert values[picks].tolist() == expected
    assert np.all(np.diff(values) * (b - a) >= 0)  # monotone, as a ranged axis promises
    if count == 7:
        assert values.tolist() == [-0.9, -0.6, -0.3, 0.0, 0.3, 0.6, 0.9]


def test_linear_axis_beyond_exact_integers_is_linspace():
    """More digits than 2**53 holds in the scaled integers: numpy's linspace, within ulps."""
    from fractions import Fraction

    values = sweep.parse_vary("friction=0.1234567890123456789:0.9:3").values
    exact = [Fraction("0.1234567890123456789") + (Fraction("0.9") - Fraction("0.1234567890123456789")) * k / 2
             for k in range(3)]
    np.testing.assert_allclose(values, [float(x) for x in exact], rtol=4e-16, atol=0)
    # ends whose difference overflows: linspace gave nan in between, the axis gives the points
    huge = sweep.parse_vary("friction=1e308:-1e308:5").values
    assert huge.tolist() == [float(Fraction(10) ** 308 * (2 - k) / 2) for k in range(5)]


def test_sweep_grid_through_zero_writes_zero(cli, tmp_path):
    """The middle point of -0.9:0.9:7 is friction 0 in the CSV, and its row is the row of the
    list axis friction=0 (an undamped brake at μ = 0: nothing grows)."""
    out = tmp_path / "grid.csv"
    r = cli("sweep", "--params", paper_params(), "--vary", "friction=-0.9:0.9:7", "--orders", "5", "--out", out)
    assert r.status == 0, r.stderr
    rows = list(csv.reader(out.open()))[1:]
    assert [row[0] for row in rows] == ["-0.9", "-0.6", "-0.3", "0.0", "0.3", "0.6", "0.9"]
    r0 = cli("sweep", "--params", paper_params(), "--vary", "friction=0,0.3", "--orders", "5", "--json")
    data = json.loads(r0.stdout)
    assert data["rows"][0][0] == 0.0 and data["rows"][0][1] == 0.0
    assert [float(x) if x != "nan" else None for x in rows[3]] == data["rows"][0]
    assert [float(x) if x != "nan" else None for x in rows[4]] == data["rows"][1]


def test_sweep_command_csv_and_json(cli, tmp_path):
    out = tmp_path / "grid.csv"
    r = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1.2:4", "--vary", "lining.E=1e8,6e8", "--orders", "2,5", "--out", out)
    assert r.status == 0, r.stderr
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["friction", "lining.E", "growth_rate_S2", "frequency_hz_S2", "growth_rate_S5", "frequency_hz_S5"]
    assert len(rows) == 1 + 8
    assert [float(x) for x in rows[1 + 7][:2]] == [1.2, 6e8]  # the last axis varies fastest
    r = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1.2:4", "--vary", "lining.E=1e8,6e8", "--orders", "2,5", "--json")
    data = json.loads(r.stdout)
    assert data["columns"] == rows[0] and len(data["rows"]) == 8
    for row_csv, row_json in zip(rows[1:], data["rows"]):
        for a, b in zip(row_csv, row_json):
            assert (b is None and a == "nan") or float(a) == b


@pytest.mark.parametrize(
    "vary, fragments",
    [
        ("frction=0:1:3", ("frction", "not a sweepable key")),
        ("lining.E=-1:1:3", ("lining.E", "positive")),
        ("friction=0:1", ("friction=0:1", "START:STOP:COUNT")),
        ("friction=0:1:0", ("COUNT",)),
        ("leading.arc=100,400", ("leading.arc",)),
        ("lining.E=0:1e9:3:log", ("log",)),
        ("friction=a:b:3", ("friction=a:b:3",)),
    ],
)
def test_bad_axes_exit_2_and_write_nothing(cli, tmp_path, vary, fragments):
    out = tmp_path / "grid.csv"
    result = cli("sweep", "--params", paper_params(), "--vary", vary, "--out", out)
    assert_usage_error(result, *fragments)
    assert list(tmp_path.iterdir()) == []


def test_a_failure_mid_sweep_leaves_no_half_written_file(cli, tmp_path, monkeypatch):
    """The output replaces the old file only when complete: a crash keeps the old one intact."""
    out = tmp_path / "grid.csv"
    out.write_text("old\n")
    import brakegen.stability as stability

    real, calls = stability.growth_rates, []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise RuntimeError("disk on fire")
        return real(*args, **kwargs)

    monkeypatch.setattr(stability, "growth_rates", failing)
    monkeypatch.setattr(sweep, "run", lambda *a, **k: _real_run(*a, **{**k, "chunk": 5}))
    with pytest.raises(RuntimeError):
        cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:20", "--orders", "2", "--out", out, "--quiet")
    assert out.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.csv"]


_real_run = sweep.run


def test_too_large_grid_is_refused(cli):
    result = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:10000", "--vary", "lining.E=1e8:1e9:1001")
    assert_usage_error(result, "10010000", "10000000")


def test_axes_that_only_together_overlap_the_shoes_fail_before_any_output(cli):
    """Each value alone is valid; one combination puts the shoes on top of each other."""
    result = cli("sweep", "--params", paper_params(), "--vary", "leading.arc=132,175", "--vary", "trailing.start=180,170", "--orders", "2")
    assert_usage_error(result, "overlap")
    assert result.stdout == ""


def test_progress_bar_only_for_long_runs_and_never_when_quiet(capsys):
    from brakegen.commands.sweep import _Progress

    fresh = _Progress(100, quiet=False)
    fresh.update(50)  # a run younger than 2 s shows nothing
    long_running, quiet = _Progress(100, quiet=False), _Progress(100, quiet=True)
    for bar in (long_running, quiet):
        bar.t0 -= 10.0
        bar.last -= 10.0
        bar.kernels(3, 4)
        bar.last -= 1.0
        bar.update(50)
        bar.close()
    err = capsys.readouterr().err
    assert "3/4 kernel sets" in err and "50/100 points" in err and "50.0%" in err
    assert err.count("\n") == 1  # one line, ended once; the quiet and the fresh bars wrote nothing


@pytest.mark.parametrize("vary", [["friction=0:1.2:25"], ["leading.arc=110,130,150"], ["friction=0:1:5", "lining.E=1e8,5e8"]])
def test_sweep_plots(cli, tmp_path, vary):
    """Friction alone: the mode-coupling diagram; one other axis: σ against it; two: the map."""
    png = tmp_path / "plot.png"
    args = [a for v in vary for a in ("--vary", v)]
    result = cli("sweep", "--params", paper_params(), *args, "--orders", "2,5", "--out", tmp_path / "g.csv", "--plot", png)
    assert result.status == 0, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _top_mode(brake, S):
    """(σ, Hz) of the eigenvalue of largest real part of drum order S at the brake's own friction:
    scipy.linalg.eig of the first-order pencil of eq. 11 assembled for this brake alone (its
    lining stiffness from its own lining values), in the time scale 1/ω₀ (ω₀² = mean of
    diag K / diag M): [[0, I], [−K/ω₀², −C/ω₀]] − z·[[I, 0], [0, M]], s = ω₀·z. Unscaled
    (blocks 1 and 1e10) QZ loses σ ≈ 54 1/s to 1e-3 relative near the S = 5 coalescence."""
    (m,) = assemble(brake, [S])
    n = m.M.shape[0]
    K = m.K - m.L * m.A - brake.model.signed_friction * m.L * m.B
    C = np.zeros((n, n)) if m.C is None else m.C
    w0 = math.sqrt(np.mean(np.diag(K) / np.diag(m.M)))
    I, Z = np.eye(n), np.zeros((n, n))
    s = w0 * scipy.linalg.eig(np.block([[Z, I], [-K / w0**2, -C / w0]]), np.block([[I, Z], [Z, m.M]]), right=False)
    top = s[np.argmax(s.real)]
    return float(top.real), float(abs(top.imag) / (2 * np.pi))


@pytest.mark.parametrize("damped", [False, True])
def test_sweep_command_columns_are_each_points_own_eigenvalues(cli, tmp_path, damped):
    """Every number of the CSV ``brakegen sweep`` writes — growth_rate_S<S> and frequency_hz_S<S>
    of every drum order, undamped and with modal damping — against the eigenvalue of largest
    real part of that point's brake (the axes' values set with ``Brake.with_value``, eq. 11
    assembled for it alone, the 8 × 8 first-order pencil solved by scipy.linalg.eig); a slow
    axis (leading.arc) before the fast ones. Undamped and stable: σ = 0 and no frequency (nan).
    Fails if a column belongs to another drum order, if the frequency is ω (rad/s) or another
    eigenvalue's, or if the damping is left out of the sweep."""
    brake = params.reference("paper")
    if damped:
        brake = brake.with_value("model.damping.drum", 0.003).with_value("model.damping.leading", 0.02) \
            .with_value("model.damping.trailing", 0.01)
    path = tmp_path / "brake.toml"
    path.write_text(brake.to_toml(), encoding="utf-8")
    out = tmp_path / "grid.csv"
    r = cli("sweep", "--params", path, "--vary", "leading.arc=120,135", "--vary", "friction=0:1.4:8",
            "--vary", "lining.E=1.5e8,4e8", "--out", out, "--quiet")
    assert r.status == 0, r.stderr
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    orders = brake.model.drum_orders
    assert len(rows) == 2 * 8 * 2 and len(orders) >= 2
    grows = stable = 0
    for row in rows:
        point = brake
        for key in ("leading.arc", "friction", "lining.E"):
            point = point.with_value(key, float(row[key]))
        for S in orders:
            sigma, f = _top_mode(point, S)
            got_sigma, got_f = float(row[f"growth_rate_S{S}"]), float(row[f"frequency_hz_S{S}"])
            if not damped and sigma <= TOL:  # undamped and stable: every mode on the axis
                assert got_sigma <= TOL and math.isnan(got_f), (row, S)
                stable += 1
                continue
            assert got_sigma == pytest.approx(sigma, rel=1e-8, abs=1e-7), (row, S)
            assert got_f == pytest.approx(f, rel=1e-9), (row, S)
            grows += sigma > TOL
    assert grows >= 10 and (damped or stable >= 10)  # both sides of the onsets
