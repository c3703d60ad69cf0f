"""brakegen montecarlo: reproducibility across schedulers, agreement with the single-brake path,
propensity against closed forms, resume, bad input.

References: ``brakegen stability --json`` on each design's own parameter file (flutter_onset's
adaptive scan, one brake at a time — not the batched scan under test); the 2-DOF toy's
closed-form threshold (brakegen.toy) and the normal CDF; the brentq roots of
brakegen.shoe.characteristic_values; scipy.stats' own Saltelli layout.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from conftest import paper_params

from brakegen import params
from brakegen.studies import montecarlo, samplers

SCATTER = ["lining.E=normal:3e8:15%", "shoe.E=uniform:1.9e11:2.2e11", "leading.arc=triangular:120:132:140",
           "drum.wall=lognormal:0.0244:3%", "friction=normal:0.35:0.1"]

FIELDS = ("values", "design", "mu_c", "growth_rate", "frequency_hz", "unstable", "onset_mu", "onset_hz",
          "onset_family", "family_labels")


def _same(a: dict, b: dict) -> bool:
    """Bit-identical results (NaN in the same places)."""
    return all(a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes() for k in FIELDS)


@pytest.fixture(scope="module")
def study():
    return montecarlo.prepare(params.reference("paper"), SCATTER, samples=1024, seed=7, chunk=256)


@pytest.fixture(scope="module")
def reference_run(study):
    return montecarlo.run(study, "synchronous")


def test_same_seed_same_results_on_every_scheduler(study, reference_run):
    from distributed import LocalCluster

    for scheduler in ("threads", "processes"):
        assert _same(reference_run, montecarlo.run(study, scheduler, workers=2)), scheduler
    # two workers (threads of this process) behind a scheduler on TCP loopback: the tasks and
    # results go through distributed's serialisation and network path
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert _same(reference_run, montecarlo.run(study, cluster.scheduler_address))


def test_results_do_not_depend_on_the_chunk_size(study, reference_run):
    one = montecarlo.prepare(study.brake, SCATTER, samples=1024, seed=7, chunk=1024)
    assert len(one.chunks()) == 1 and len(study.chunks()) == 4
    assert _same(reference_run, montecarlo.run(one, "synchronous"))
    other = montecarlo.run(montecarlo.prepare(study.brake, SCATTER, samples=1024, seed=8, chunk=256), "synchronous")
    assert not np.array_equal(other["values"], reference_run["values"])


def test_sampled_values_follow_their_distributions(reference_run):
    from scipy import stats

    X = reference_run["values"]
    for i, text in enumerate(SCATTER):
        s = montecarlo.parse_scatter(text)
        assert stats.kstest(X[:, i], s.dist.cdf).pvalue > 1e-3, text


def _stability_json(cli, tmp_path, brake, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(brake.to_toml(), encoding="utf-8")
    r = cli("stability", "--params", path, "--json")
    assert r.status == 0, r.stderr
    return json.loads(r.stdout)


def test_twenty_designs_match_brakegen_stability(cli, tmp_path, study, reference_run):
    from brakegen.studies.ritz_batch import design_brake

    rng = np.random.default_rng(3)
    for i in rng.choice(study.rows, size=20, replace=False):
        brake = design_brake(study.brake, study.keys, reference_run["values"][i])
        ref = _stability_json(cli, tmp_path, brake, f"d{i}")
        mu = [o["mu_critical"] for o in ref["drum_orders"]]
        hz = [o["onset_frequency_hz"] for o in ref["drum_orders"]]
        got_mu, got_hz = reference_run["onset_mu"][i], reference_run["onset_hz"][i]
        for S, m, f, gm, gf in zip(brake.model.drum_orders, mu, hz, got_mu, got_hz):
            if m is None:
                assert math.isnan(gm), (i, S)
            else:  # the batched scan bisects the band; flutter_onset refines the coalescence
                assert gm == pytest.approx(m, rel=1e-7, abs=1e-12), (i, S)
                assert gf == pytest.approx(f, rel=1e-6), (i, S)
        labels = reference_run["family_labels"][reference_run["onset_family"][i]].tolist()
        assert labels == [f"S={S}" for S in brake.model.drum_orders]
        known = [m for m in mu if m is not None]
        assert (reference_run["mu_c"][i] == pytest.approx(min(known), rel=1e-7)) if known \
            else math.isnan(reference_run["mu_c"][i])
        unstable = any(o["unstable"] for o in ref["drum_orders"])
        assert bool(reference_run["unstable"][i]) == unstable
        top = max(o["growth_rate"] for o in ref["drum_orders"])
        assert reference_run["growth_rate"][i] == pytest.approx(top, rel=1e-6, abs=1e-6)
        if unstable:
            f_top = max(ref["drum_orders"], key=lambda o: o["growth_rate"])["growth_frequency_hz"]
            assert reference_run["frequency_hz"][i] == pytest.approx(f_top, rel=1e-9)
        else:
            assert math.isnan(reference_run["frequency_hz"][i])


def test_damped_designs_match_brakegen_stability(cli, tmp_path):
    from brakegen.studies.ritz_batch import design_brake

    scatter = ["model.damping.drum=uniform:0:0.01", "model.damping.leading=uniform:0:0.02",
               "friction=uniform:-0.6:0.6"]
    s = montecarlo.prepare(params.reference("paper"), scatter, samples=6, seed=2)
    res = montecarlo.run(s, "synchronous")
    for i in range(6):
        brake = design_brake(s.brake, s.keys, res["values"][i])
        ref = _stability_json(cli, tmp_path, brake, f"damped{i}")
        for o, gm in zip(ref["drum_orders"], res["onset_mu"][i]):
            assert (math.isnan(gm) if o["mu_critical"] is None else gm == pytest.approx(o["mu_critical"], rel=1e-7))
        assert bool(res["unstable"][i]) == any(o["unstable"] for o in ref["drum_orders"])


def test_toy_propensity_within_its_interval_for_95_percent_of_seeds():
    """The 2-DOF toy under μ ~ normal(m, sd): exactly 1 − Φ((μ_c − m)/sd) of the designs flutter
    (μ_c in closed form). Each seed's verdicts go through the study's sampling, the batched
    growth verdict and the Clopper–Pearson interval."""
    from scipy import stats

    from brakegen import toy
    from brakegen.studies import summary
    from brakegen.studies.distributions import parse_scatter
    from brakegen.studies.paper_batch import _verdict

    model = toy.REFERENCE
    mu_c = model.critical_friction()
    scatter = parse_scatter(f"friction=normal:{mu_c + 0.01}:0.04")
    exact = float(stats.norm.sf(mu_c, loc=mu_c + 0.01, scale=0.04))
    M, K0, K1, _ = model.matrices()
    n, hits = 200, 0
    for seed in range(200):
        mu = scatter.sample(samplers.unit_points("random", seed, 1, n, 0, n)[:, 0])
        grow, _, _ = _verdict(np.broadcast_to(M, (n, 2, 2)), K0 + mu[:, None, None] * K1, None)
        lo, hi = summary.proportion_ci(int(grow.sum()), n)
        hits += lo <= exact <= hi
    assert hits >= 190, hits


def test_brake_propensity_under_friction_scatter_matches_the_onset():
    """Friction alone scattered on the reference brake: the designs squeal exactly when
    μ > μ_c of drum order 5 (flutter_onset, one brake; checked unstable throughout the sampled
    range), so the propensity is a normal tail; its interval must hold it for ≥ 95 of 100 seeds
    (the toy above runs the issue's 200)."""
    from scipy import stats

    from brakegen import analysis
    from brakegen.studies import summary

    brake = params.reference("paper")
    onsets = analysis.critical_friction(brake)
    mu_c = min(o.mu_critical for o in onsets if o.mu_critical is not None)
    mean, sd = mu_c + 0.01, 0.02  # sampled within mean ± 6.0 sd (the 1e-9 quantiles)
    grid = np.linspace(mu_c * (1 + 1e-6), mean + 7.2 * sd, 400)
    for c in analysis.mode_coupling(brake, grid):
        if c.S == 5:
            assert np.all(c.growth_rate.max(axis=1) > 1e-3)
    exact = float(stats.norm.sf(mu_c, loc=mean, scale=sd))
    hits = 0
    base = montecarlo.prepare(brake, [f"friction=normal:{mean}:{sd}"], samples=100, seed=0)
    for seed in range(100):  # the study's own chunk function, without the scheduler around it
        s = dataclasses.replace(base, seed=seed)
        res = montecarlo.assemble([montecarlo.evaluate_chunk(s, 0, 100)])
        lo, hi = summary.summarise(s, res)["ci95"]
        hits += lo <= exact <= hi
    assert hits >= 95, hits


def test_vectorised_characteristic_values_equal_the_brentq_roots():
    from brakegen import shoe
    from brakegen.studies.paper_batch import characteristic_values

    arcs = np.linspace(20.0, 250.0, 37)
    for family in ("symmetric", "antisymmetric"):
        for order in (1, 2, 5):
            got = characteristic_values(arcs, order, family, "exact")
            for a, l1, l3 in zip(arcs, *got):
                r1, r3 = shoe.characteristic_values(math.radians(a), order, family=family)
                assert l1 == pytest.approx(r1, rel=1e-13) and l3 == pytest.approx(r3, rel=1e-12, abs=1e-13)


def test_saltelli_rows_and_sobol_indices(cli, tmp_path):
    """The sobol design's rows are scipy's (A, B from one 2d-dimensional scrambled Sobol'
    sequence; AB_i = A with column i from B), and the summary's indices are scipy's
    estimators on those evaluations: friction drives the verdict, lining.width barely."""
    s = montecarlo.prepare(params.reference("paper"), ["friction=uniform:0.25:0.4", "lining.width=uniform:0.044:0.046"],
                           samples=256, seed=1, sampler="sobol")
    res = montecarlo.run(s, "synchronous")
    X = res["values"].reshape(256, 4, 2)
    A, B = X[:, 0], X[:, 1]
    np.testing.assert_array_equal(X[:, 2, 0], B[:, 0])
    np.testing.assert_array_equal(X[:, 2, 1], A[:, 1])
    np.testing.assert_array_equal(X[:, 3, 1], B[:, 1])
    np.testing.assert_array_equal(X[:, 3, 0], A[:, 0])
    from brakegen.studies import summary

    out = summary.summarise(s, res)
    imp = {r["key"]: r for r in out["importance"]}
    assert imp["friction"]["sobol_first"] > 0.5 > abs(imp["lining.width"]["sobol_first"])
    assert out["samples"] == 256 and out["evaluations"] == 1024


def test_sobol_indices_equal_the_exact_ones_of_a_known_threshold():
    """friction ~ U(0.25, 0.40), lining.E ~ U(2e8, 4e8) on the paper brake: a design squeals
    exactly when μ > μ_c(E) (drum order 5's onset; checked: stable below it, growing above it,
    at three E), so the verdict's Sobol' indices follow by quadrature from μ_c(E) alone —
    flutter_onset of each brake on 17 values of E, a cubic spline between them:
    Var(E[Y|μ]), Var(E[Y|E]) (first order) and E[Var(Y|E)], E[Var(Y|μ)] (total) over p(1 − p).
    The study's estimates (Saltelli design, N = 512, mean of six seeds; their spread is ≈ 0.02
    per seed) must be within 0.03 of them — about four standard errors of that mean. The exact
    values are far apart (first order 0.65 and 0.09, total 0.91 and 0.35), so keys or orders
    swapped fail."""
    from scipy.interpolate import CubicSpline

    from brakegen import analysis
    from brakegen.studies import summary

    brake = params.reference("paper")
    lo, hi = 0.25, 0.40
    E = np.linspace(2e8, 4e8, 17)

    def mu_c(e):
        return min(o.mu_critical for o in analysis.critical_friction(brake.with_value("lining.E", float(e)))
                   if o.mu_critical is not None)
    m = np.array([mu_c(e) for e in E])
    for e, mc in zip(E[[0, 8, 16]], m[[0, 8, 16]]):  # the verdict is the threshold's
        grid = np.concatenate([np.linspace(lo, mc * (1 - 1e-6), 40), np.linspace(mc * (1 + 1e-6), hi, 40)])
        growth = np.max([c.growth_rate.max(axis=1) for c in analysis.mode_coupling(brake.with_value("lining.E", float(e)), grid)], axis=0)
        assert np.all(growth[:40] <= 1e-9) and np.all(growth[40:] > 1e-3)
    fine = CubicSpline(E, m)(np.linspace(2e8, 4e8, 200_001))
    given_E = np.clip((hi - fine) / (hi - lo), 0.0, 1.0)  # P(squeal | E)
    given_mu = np.searchsorted(np.sort(fine), np.linspace(lo, hi, 200_001)) / len(fine)  # P(squeal | μ)
    p = given_E.mean()
    var = p * (1 - p)
    exact = {"friction": (given_mu.var() / var, np.mean(given_E * (1 - given_E)) / var),
             "lining.E": (given_E.var() / var, np.mean(given_mu * (1 - given_mu)) / var)}
    est = {k: [] for k in exact}
    for seed in range(6):
        s = montecarlo.prepare(brake, [f"friction=uniform:{lo}:{hi}", "lining.E=uniform:2e8:4e8"],
                               samples=512, seed=seed, sampler="sobol")
        for r in summary.summarise(s, montecarlo.run(s, "synchronous"))["importance"]:
            est[r["key"]].append((r["sobol_first"], r["sobol_total"]))
    for key, (first, total) in exact.items():
        got = np.mean(est[key], axis=0)
        assert abs(got[0] - first) <= 0.03 and abs(got[1] - total) <= 0.03, (key, got, first, total)


def test_cli_table_json_resume(cli, tmp_path):
    out = tmp_path / "designs.csv"
    args = ["montecarlo", "--params", str(paper_params()), "--scatter", "lining.E=normal:3e8:10%", "--mu", "normal:0.33:0.03",
            "--samples", "600", "--seed", "5", "--chunk", "256", "--scheduler", "synchronous", "--json"]
    r = cli(*args, "--out", out, "--plot", tmp_path / "study.png")
    assert r.status == 0, r.stderr
    summary = json.loads(r.stdout)
    assert set(summary) >= {"samples", "propensity", "ci95", "bands", "importance"}
    assert summary["ci95"][0] <= summary["propensity"] <= summary["ci95"][1]
    assert sum(b["unstable"] for b in summary["bands"]) == summary["unstable"]
    assert [r["key"] for r in summary["importance"]] == ["lining.E", "friction"]
    lines = out.read_text().splitlines()
    head = lines[0].split(",")
    assert head[:6] == ["lining.E", "friction", "mu_c", "unstable", "growth_rate", "frequency_hz"]
    rows = [line.split(",") for line in lines[1:]]
    assert len(rows) == 600
    assert sum(int(r[3]) for r in rows) == summary["unstable"]
    assert all((r[5] == "") == (r[3] == "0") for r in rows)
    assert (tmp_path / "study.png").stat().st_size > 0
    assert not (tmp_path / "designs.csv.parts").exists()

    # interrupted after two of three chunks (Dask picks the order), then resumed: the same
    # table, only the missing chunk computed
    study = montecarlo.prepare(params.load(paper_params()), ["lining.E=normal:3e8:10%", "friction=normal:0.33:0.03"],
                               samples=600, seed=5, chunk=256)
    again = tmp_path / "again.csv"
    parts = tmp_path / "again.csv.parts"

    def stop_after_two(done, total):
        if done >= 2 * 256 - 256 + 88 and len(list(parts.glob("chunk-*"))) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        montecarlo.run(study, "synchronous", parts=parts, progress=stop_after_two)
    written = {p.name for p in parts.glob("chunk-*")}
    every = {montecarlo._chunk_name(a, b) for a, b in study.chunks()}
    assert len(written) == 2 and written < every
    missing = [c for c in study.chunks() if montecarlo._chunk_name(*c) not in written]
    r = cli(*args, "--out", again)
    assert r.status == 2 and "--resume" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    counted = []
    original = montecarlo.evaluate_chunk

    def counting(study_, a, b):
        counted.append((a, b))
        return original(study_, a, b)

    montecarlo.evaluate_chunk = counting
    try:
        r = cli(*args, "--out", again, "--resume")
    finally:
        montecarlo.evaluate_chunk = original
    assert r.status == 0, r.stderr
    assert counted == missing
    assert again.read_text() == out.read_text()
    assert not parts.exists()


@pytest.mark.parametrize("extra, needle", [
    (["--scatter", "lining.E=gamma:1:2"], "unknown distribution"),
    (["--scatter", "lining.E=normal:3e8:-1e7"], "SD must be > 0"),
    (["--scatter", "lining.modulus=normal:3e8:1e7"], "not a scatterable key"),
    (["--scatter", "lining.E=normal:3e8:50%"], "outside the allowed range"),
    (["--scatter", "lining.E=uniform:5:1"], "LO < HI"),
    (["--scatter", "drum.radius=uniform:0.1:0.2"], "drum.radius"),
    (["--scatter", "leading.arc=uniform:100:200"], "overlap"),
    (["--scatter", "friction=normal:0.3:0.01", "--mu", "normal:0.3:0.01"], "once"),
    (["--scatter", "lining.E=normal:3e8:1%", "--sampler", "sobol", "--samples", "1000"], "power of 2"),
    (["--scatter", "lining.E=normal:3e8:1%", "--sampler", "halton"], "--sampler"),
    (["--scatter", "lining.E=normal:3e8:1%", "--scheduler", "fast"], "--scheduler"),
    (["--scatter", "lining.E=normal:3e8:1%", "--scheduler", "tcp://127.0.0.1:9"], "cannot reach"),
    (["--scatter", "lining.E=normal:3e8:1%", "--resume"], "--resume"),
    (["--scatter", "lining.E=normal:3e8:1%", "--out", "x.xlsx"], "allowed extensions"),
    (["--scatter", "lining.E=normal:3e8:1%", "--samples", "0"], "--samples"),
])
def test_bad_input_exits_2_with_one_line(cli, monkeypatch, tmp_path, extra, needle):
    monkeypatch.chdir(tmp_path)
    called = []
    monkeypatch.setattr(montecarlo, "evaluate_chunk", lambda *a: called.append(a))
    r = cli("montecarlo", "--params", paper_params(), "--scheduler", "synchronous", *extra)
    assert r.status == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("brakegen montecarlo: error:") and needle in lines[0], r.stderr
    assert not called


def test_report_section_states_what_its_reproduce_line_prints(cli, tmp_path):
    import shlex

    from brakegen.studies.report_section import section

    md, figures = section(params.load(paper_params()), tmp_path, ["--params", str(paper_params())], 1.5)
    text = "\n".join(md)
    line = [x for x in md if x.startswith("Reproduce: `brakegen montecarlo")][0]
    command = shlex.split(line[len("Reproduce: `"):-2])
    r = cli(*command[1:-2], "--scheduler", "synchronous", "--json")
    assert r.status == 0, r.stderr
    s = json.loads(r.stdout)
    assert f"**Squeal propensity {100 * s['propensity']:.1f} %** ({s['unstable']} of {s['samples']}" in text
    for b in s["bands"]:
        assert f"| {b['center_hz']:.0f} | {100 * b['propensity']:.1f} % |" in text
    assert figures[0].name == "montecarlo.png" and figures[0].stat().st_size > 0


def test_importance_ranks_the_keys_by_mu_c_when_every_design_squeals(tmp_path):
    """Friction far above every onset: every design squeals, so the verdict's rank correlation
    is undefined (null), while the keys' rank correlation with μ_c still ranks them: it equals
    Spearman's ρ of the key with each design's smallest onset from the single-brake path
    (``analysis.critical_friction`` of the design's own Brake), and μ_c does not depend on the
    friction coefficient at all."""
    from scipy import stats

    from brakegen import analysis
    from brakegen.studies import summary
    from brakegen.studies.ritz_batch import design_brake

    s = montecarlo.prepare(params.reference("paper"), ["lining.E=normal:3e8:10%", "friction=normal:1.5:0.01"],
                           samples=24, seed=4)
    res = montecarlo.run(s, "synchronous")
    imp = {r["key"]: r for r in summary.summarise(s, res)["importance"]}
    assert res["unstable"].all() and imp["lining.E"]["rank_correlation"] is None
    ref = [min(o.mu_critical for o in analysis.critical_friction(design_brake(s.brake, s.keys, row))
               if o.mu_critical is not None) for row in res["values"]]
    want = stats.spearmanr(res["values"][:, 0], ref).statistic
    assert imp["lining.E"]["rank_correlation_mu_c"] == pytest.approx(want, abs=1e-12)
    assert abs(want) > 0.5  # the lining's modulus does move μ_c
    # and the figure's importance panel draws that ρ (the verdict's is undefined: it drew nothing)
    from brakegen import plots
    from brakegen.studies.figures import study_figure

    drawn = []
    real = plots._write_figure
    plots._write_figure = lambda fig, path: (drawn.append(fig), real(fig, path))[1]
    try:
        study_figure(tmp_path / "all_squeal.png", summary.summarise(s, res))
    finally:
        plots._write_figure = real
    ax_i = drawn[0].axes[2]
    np.testing.assert_allclose([p.get_width() for p in ax_i.patches], [want, imp["friction"]["rank_correlation_mu_c"]],
                               rtol=1e-12)
    assert {t.get_text() for t in ax_i.get_legend().get_texts()} == {
        "Spearman ρ with μ_c", f"|ρ| within chance (95 %, N = {s.samples})"}
    friction_alone = montecarlo.prepare(params.reference("paper"), ["friction=normal:1.5:0.01"], samples=8, seed=4)
    r = summary.summarise(friction_alone, montecarlo.run(friction_alone, "synchronous"))["importance"][0]
    assert r["rank_correlation_mu_c"] is None  # one μ_c for every design: no ranking


def _midranks(x) -> np.ndarray:
    """Ranks 1 … n, ties given the mean of the ranks they share (Spearman's convention)."""
    x = np.asarray(x, dtype=float)
    order = np.argsort(x, kind="stable")
    ranks = np.empty(x.size)
    ranks[order] = np.arange(1, x.size + 1)
    for v in np.unique(x):
        tie = x == v
        ranks[tie] = ranks[tie].mean()
    return ranks


def _type7_quantile(sorted_x, q: float) -> float:
    """Hyndman & Fan's definition 7: linear between the order statistics at h = (n − 1)·q."""
    h = (len(sorted_x) - 1) * q
    j = math.floor(h)
    return float(sorted_x[j] + (h - j) * (sorted_x[min(j + 1, len(sorted_x) - 1)] - sorted_x[j]))


def test_summary_bands_families_and_ranks_from_each_designs_own_brake():
    """Every number of the summary of a Saltelli study (friction, lining.E and drum.wall
    scattered on the paper brake; N = 64 base designs, 320 evaluations), recomputed from the
    N base designs alone — rows A of the design (``values`` reshaped (N, d + 2, d)) — each
    through the single-brake path (``analysis.critical_friction`` of the design's own Brake:
    every drum order's μ_c, the verdict and the fastest-growing mode's frequency at its
    friction), with the definitions written out here: the 1/3-octave band of IEC 61260-1 by its
    edges 1000·10^(k/10)·10^(∓1/20) Hz (searched, not rounded), the Clopper–Pearson limits by
    their beta quantiles, the μ_c quantiles by Hyndman–Fan definition 7, the histogram by
    counting against the edges, Spearman's ρ as Pearson's r of mid-ranks. Fails if the summary
    reads the Saltelli rows AB (or B), a design's other drum order, or rounds a band wrongly."""
    from scipy import stats

    from brakegen import analysis
    from brakegen.studies import summary
    from brakegen.studies.ritz_batch import design_brake

    brake = params.reference("paper")
    scatter = ["friction=uniform:0.2:1.4", "lining.E=normal:3e8:15%", "drum.wall=lognormal:0.0244:4%"]
    N, d = 64, len(scatter)
    s = montecarlo.prepare(brake, scatter, samples=N, seed=3, sampler="sobol")
    res = montecarlo.run(s, "synchronous")
    out = summary.summarise(s, res)
    X = res["values"].reshape(N, d + 2, d)[:, 0]
    onsets = [analysis.critical_friction(design_brake(brake, s.keys, row), mu_max=s.mu_max) for row in X]
    unstable = np.array([any(o.unstable for o in r) for r in onsets])
    top_hz = np.array([max(r, key=lambda o: o.growth_rate).growth_frequency_hz if u else np.nan
                       for r, u in zip(onsets, unstable)])
    k = int(unstable.sum())
    assert 0 < k < N  # both verdicts: the ranks of the verdict are defined

    def clopper_pearson(c):
        return (0.0 if c == 0 else stats.beta.ppf(0.025, c, N - c + 1),
                1.0 if c == N else stats.beta.ppf(0.975, c + 1, N - c))

    assert (out["samples"], out["evaluations"], out["unstable"]) == (N, N * (d + 2), k)
    assert out["propensity"] == k / N
    np.testing.assert_allclose(out["ci95"], clopper_pearson(k), rtol=1e-9)

    # bands: the k whose edges hold f, every k from the lowest to the highest
    def band(f):
        (b,) = [b for b in range(-30, 30) if 1000 * 10 ** (b / 10 - 1 / 20) <= f < 1000 * 10 ** (b / 10 + 1 / 20)]
        return b

    held = [band(f) for f in top_hz[unstable]]
    want = list(range(min(held), max(held) + 1))
    assert len(want) >= 3 and len(set(held)) >= 2  # squeal in more than one band, empty ones between
    assert [round(10 * math.log10(b["center_hz"] / 1000)) for b in out["bands"]] == want
    for b, j in zip(out["bands"], want):
        c = held.count(j)
        assert b["unstable"] == c and b["propensity"] == c / N, (j, b)
        np.testing.assert_allclose([b["center_hz"], b["lower_hz"], b["upper_hz"]],
                                   [1000 * 10 ** (j / 10), 1000 * 10 ** (j / 10 - 1 / 20), 1000 * 10 ** (j / 10 + 1 / 20)],
                                   rtol=1e-12)
        np.testing.assert_allclose(b["ci95"], clopper_pearson(c), rtol=1e-9, atol=1e-15)

    # families: μ_c of each drum order over the base designs with an onset below μ_max
    # the edges: the decimal grid 0 … μ_max, each point exact in rationals and rounded once
    from fractions import Fraction

    edges = np.array([float(Fraction(repr(float(s.mu_max))) * k / summary.HIST_BINS)
                      for k in range(summary.HIST_BINS + 1)])
    assert [f["family"] for f in out["families"]] == [f"S={S}" for S in (2, 5)]
    for fam in out["families"]:
        S = int(fam["family"][2:])
        mu = np.sort([o.mu_critical for r in onsets for o in r if o.S == S and o.mu_critical is not None])
        # (the paper model: at most one onset per order and design)
        assert fam["onsets"] == fam["designs"] == mu.size and fam["fraction"] == mu.size / N
        got = fam["mu_c"]
        assert got["mean"] == pytest.approx(math.fsum(mu) / mu.size, rel=1e-7)
        assert got["sd"] == pytest.approx(math.sqrt(math.fsum((mu - mu.mean()) ** 2) / (mu.size - 1)), rel=1e-5)
        for name, q in (("min", 0.0), ("p05", 0.05), ("p50", 0.5), ("p95", 0.95), ("max", 1.0)):
            assert got[name] == pytest.approx(_type7_quantile(mu, q), rel=1e-7), (S, name)
        counts = [int(np.sum((lo <= mu) & ((mu < hi) if j < summary.HIST_BINS - 1 else (mu <= hi))))
                  for j, (lo, hi) in enumerate(zip(edges[:-1], edges[1:]))]
        assert fam["histogram"]["counts"] == counts and sum(counts) == mu.size
        assert fam["histogram"]["edges"] == edges.tolist()  # 0.3, not linspace's 0.30000000000000004
        hz = np.sort([o.frequency_hz for r in onsets for o in r if o.S == S and o.mu_critical is not None])
        got_hz = fam["frequency_hz"]
        for name, q in (("min", 0.0), ("p50", 0.5), ("max", 1.0)):
            assert got_hz[name] == pytest.approx(_type7_quantile(hz, q), rel=1e-6), (S, name)

    # the smallest onset of each design, and the keys' rank correlations
    mu_c = np.array([min((o.mu_critical for o in r if o.mu_critical is not None), default=np.nan) for r in onsets])
    has = ~np.isnan(mu_c)
    assert out["mu_c"]["with_onset"] == int(has.sum())
    for name, q in (("p05", 0.05), ("p50", 0.5), ("p95", 0.95)):
        assert out["mu_c"][name] == pytest.approx(_type7_quantile(np.sort(mu_c[has]), q), rel=1e-7)
    assert [r["key"] for r in out["importance"]] == s.keys
    for i, r in enumerate(out["importance"]):
        rho = np.corrcoef(_midranks(X[:, i]), _midranks(unstable))[0, 1]
        rho_mu = np.corrcoef(_midranks(X[has, i]), _midranks(mu_c[has]))[0, 1]
        assert r["rank_correlation"] == pytest.approx(rho, abs=1e-12), r["key"]
        assert r["rank_correlation_mu_c"] == pytest.approx(rho_mu, abs=1e-9), r["key"]
    rho = {r["key"]: r["rank_correlation"] for r in out["importance"]}
    assert rho["friction"] > 0.3  # more friction, more squeal: the sign is the verdict's, not μ_c's


def test_study_figure_draws_the_summarys_numbers(cli, tmp_path, monkeypatch):
    """``brakegen montecarlo --plot`` (a Saltelli study) draws what its ``--json`` summary states
    — the summary's numbers are themselves checked against each design's own brake above: per
    1/3-octave band a bar of 100 × its propensity with the error bar of its interval, the band
    centre in kHz below it; per onset family a histogram with the summary's counts on its edges;
    per key a bar of Spearman's ρ and one of the first-order Sobol' index. Read back from the
    matplotlib Figure as written."""
    from brakegen import plots

    figures = []
    real = plots._write_figure
    monkeypatch.setattr(plots, "_write_figure", lambda fig, path: (figures.append(fig), real(fig, path))[1])
    r = cli("montecarlo", "--params", paper_params(), "--scatter", "lining.E=normal:3e8:15%", "--scatter",
            "drum.wall=lognormal:0.0244:4%", "--mu", "uniform:0.2:1.4", "--samples", "64", "--seed", "3",
            "--sampler", "sobol", "--scheduler", "synchronous", "--json", "--plot", tmp_path / "study.png")
    assert r.status == 0, r.stderr
    s = json.loads(r.stdout)
    (fig,) = figures
    ax_b, ax_h, ax_i = fig.axes
    bands = s["bands"]
    assert len(bands) >= 3
    np.testing.assert_allclose([p.get_height() for p in ax_b.patches], [100 * b["propensity"] for b in bands], rtol=1e-12)
    (bars,) = [c for c in ax_b.containers if hasattr(c, "has_yerr") and c.has_yerr]
    (segments,) = bars.lines[2]
    spans = np.array([seg[:, 1] for seg in segments.get_segments()])
    np.testing.assert_allclose(np.sort(spans, axis=1), [[100 * b["ci95"][0], 100 * b["ci95"][1]] for b in bands],
                               rtol=1e-12, atol=1e-12)
    assert [t.get_text() for t in ax_b.get_xticklabels()] == [f"{b['center_hz'] / 1000:.3g}" for b in bands]
    steps = [p for p in ax_h.patches if type(p).__name__ == "StepPatch"]
    assert len(steps) == len(s["families"]) >= 2
    for p, fam in zip(steps, s["families"]):
        values, edges, _ = p.get_data()
        assert values.tolist() == fam["histogram"]["counts"] and sum(values) == fam["onsets"]
        np.testing.assert_allclose(edges, fam["histogram"]["edges"], rtol=0, atol=0)
    widths = [p.get_width() for p in ax_i.patches]
    rho = [x["rank_correlation"] for x in s["importance"]]
    sob = [x["sobol_first"] for x in s["importance"]]
    assert all(v is not None for v in rho + sob)
    np.testing.assert_allclose(widths, rho + sob, rtol=1e-12, atol=1e-15)
    assert [t.get_text() for t in ax_i.get_yticklabels()] == [x["key"] for x in s["importance"]]
    # the shaded chance band of Spearman's ρ over the N = 64 base designs: ±1.96/√63
    (band,) = ax_i.collections
    x = np.concatenate([p.vertices[:, 0] for p in band.get_paths()])
    np.testing.assert_allclose([x.min(), x.max()], [-1.96 / math.sqrt(63), 1.96 / math.sqrt(63)], rtol=1e-12)


def test_a_design_diverging_at_0_hz_lies_in_no_band():
    """A design whose fastest-growing mode is a divergence (σ > 0 at 0 Hz, as a fuzzed Ritz
    brake on 5e13 N/m supports has at its friction) counts as unstable but lies in no
    1/3-octave band: log10(0) overflowed the band index (a traceback). Counted by hand: four
    designs, three unstable — at 0 Hz, 1000 Hz (band centre 1000) and 1100 Hz (the same band:
    its edges are 1000·10^(±1/20) = 891 … 1122 Hz)."""
    from brakegen.studies import summary

    study = montecarlo.prepare(params.load(paper_params()), ["lining.E=uniform:2e8:3e8"], samples=4, seed=0)
    results = {"values": np.array([[2.1e8], [2.2e8], [2.3e8], [2.4e8]]), "design": np.zeros(4, dtype=np.int8),
               "mu_c": np.array([0.1, 0.2, 0.3, np.nan]), "growth_rate": np.array([5.0, 1.0, 2.0, -1.0]),
               "frequency_hz": np.array([0.0, 1000.0, 1100.0, np.nan]),
               "unstable": np.array([True, True, True, False]),
               "onset_mu": np.array([[0.1], [0.2], [0.3], [np.nan]]), "onset_hz": np.array([[0.0], [1e3], [1.1e3], [np.nan]]),
               "onset_family": np.array([[0], [0], [0], [-1]], dtype=np.int16), "family_labels": np.array(["S=2"])}
    got = summary.summarise(study, results)
    assert got["unstable"] == 3 and got["propensity"] == 0.75
    assert [(b["center_hz"], b["unstable"]) for b in got["bands"]] == [(1000.0, 2)]
