"""brakegen montecarlo on the Ritz model: the batched chunk path against the single-brake path.

References: each design's own parameter file (Brake.with_value, the file's resolution of
derived values) for the batched parameter rows; ``brakegen stability --json`` of that file
(one brake: quadrature-free assembly of that brake alone, ritz_analysis.onsets and
operating_modes) for every onset, family, growth rate and verdict.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from brakegen import params
from brakegen.studies import montecarlo, ritz_batch
from conftest import weakly_held_brake

#: A small Ritz basis (drum orders 0…4, one shoe mode per family, rigid shoes): n = 27, fast.
SMALL = params.reference_text("paper").replace("\n[model]\n", '\n[model]\nbasis = "ritz"\n', 1) + (
    "\n[model.ritz]\ndrum_orders = [0, 1, 2, 3, 4]\n"
    "shoe_modes = { symmetric = 1, antisymmetric = 1, rigid = true }\nf_max = 6000\n")

SCATTER = ["lining.E=normal:3e8:10%", "shoe.E=uniform:1.9e11:2.2e11", "leading.arc=triangular:128:132:136",
           "trailing.start=normal:180:1", "drum.wall=lognormal:0.0244:3%", "lining.contact_radius=uniform:0.099:0.101",
           "friction=uniform:-0.6:0.6"]


@pytest.fixture(scope="module")
def small():
    return params.loads(SMALL)


@pytest.fixture(scope="module")
def study(small):
    return montecarlo.prepare(small, SCATTER, samples=48, seed=11, mu_max=1.2)


@pytest.fixture(scope="module")
def results(study):
    return montecarlo.run(study, "synchronous")


def test_batched_rows_are_the_parameter_files_values(small, study, results):
    from brakegen.ritz_assembly import KEYS, Designs

    X = results["values"]
    got, mu, direction = ritz_batch.designs(small, study.keys, X)
    brakes = [ritz_batch.design_brake(small, study.keys, row) for row in X]
    ref = Designs.from_brakes(brakes)
    for key in KEYS:
        np.testing.assert_array_equal(got[key], ref[key], err_msg=key)
    np.testing.assert_array_equal(mu, [b.model.signed_friction for b in brakes])
    np.testing.assert_array_equal(direction, [b.model.friction_direction for b in brakes])


def _same_onsets_as_stability(cli, path, base, study, results, i) -> dict:
    """Design i's file written to ``path``, ``brakegen stability --json`` of it, whose onsets
    (μ_c, frequency, to 1e-12) must be the study's row i; returns that JSON."""
    brake = ritz_batch.design_brake(base, study.keys, results["values"][i])
    path.write_text(brake.to_toml(), encoding="utf-8")
    r = cli("stability", "--params", path, "--mu-max", study.mu_max, "--json")
    assert r.status == 0, r.stderr
    ref = json.loads(r.stdout)
    have = ~np.isnan(results["onset_mu"][i])
    np.testing.assert_allclose(results["onset_mu"][i][have], [o["mu_c"] for o in ref["onsets"]], rtol=1e-12, atol=0)
    np.testing.assert_allclose(results["onset_hz"][i][have], [o["frequency_hz"] for o in ref["onsets"]], rtol=1e-12)
    return ref


def test_twenty_ritz_designs_match_brakegen_stability(cli, tmp_path, small, study, results):
    from brakegen.stability.band import NEUTRAL

    rng = np.random.default_rng(5)
    seen_unstable = seen_stable = 0
    for i in rng.choice(study.rows, size=20, replace=False):
        ref = _same_onsets_as_stability(cli, tmp_path / f"d{i}.toml", small, study, results, i)
        mu = [o["mu_c"] for o in ref["onsets"]]
        have = ~np.isnan(results["onset_mu"][i])
        labels = results["family_labels"][results["onset_family"][i][have]].tolist()
        assert labels == [ritz_batch.family(o["content"]) for o in ref["onsets"]]
        assert results["mu_c"][i] == pytest.approx(min(mu), rel=1e-12) if mu else math.isnan(results["mu_c"][i])
        modes = ref["operating_point"]["modes"]
        top = max(modes, key=lambda m: m["growth_rate"])
        grows = top["growth_rate"] > NEUTRAL * math.hypot(top["growth_rate"], 2 * math.pi * top["frequency_hz"])
        assert bool(results["unstable"][i]) == grows
        assert results["growth_rate"][i] == pytest.approx(top["growth_rate"], rel=1e-9, abs=1e-9)
        if grows:
            assert results["frequency_hz"][i] == pytest.approx(top["frequency_hz"], rel=1e-12)
            seen_unstable += 1
        else:
            assert math.isnan(results["frequency_hz"][i])
            seen_stable += 1
    assert seen_unstable and seen_stable  # both verdicts among the twenty


def test_ritz_results_do_not_depend_on_the_scheduler(study, results):
    again = montecarlo.run(study, "threads", workers=2)
    for key in ("values", "onset_mu", "onset_hz", "onset_family", "growth_rate", "unstable", "family_labels"):
        assert again[key].tobytes() == results[key].tobytes(), key


def test_scattered_damping_is_each_designs_own(cli, tmp_path, small):
    """model.damping.* scattered on a Ritz brake: each design's onsets and growth rate are those
    of ``brakegen stability`` on its own file (the file's [model.damping]), and the damping
    acts — the same rows undamped give other onsets."""
    scatter = ["model.damping.drum=uniform:0.002:0.03", "model.damping.leading=uniform:0:0.05",
               "friction=uniform:0.2:0.6"]
    study = montecarlo.prepare(small, scatter, samples=4, seed=3, mu_max=1.0)
    got = montecarlo.run(study, "synchronous")
    bare = ritz_batch.evaluate(small, ["friction"], got["values"][:, 2:], mu_max=1.0)
    moved = 0
    for i in range(study.rows):
        assert ritz_batch.design_brake(small, study.keys, got["values"][i]).model.damping.drum == got["values"][i][0]
        ref = _same_onsets_as_stability(cli, tmp_path / f"z{i}.toml", small, study, got, i)
        have = ~np.isnan(got["onset_mu"][i])
        top = max(ref["operating_point"]["modes"], key=lambda m: m["growth_rate"])
        assert got["growth_rate"][i] == pytest.approx(top["growth_rate"], rel=1e-9, abs=1e-9)
        undamped = bare["onset_mu"][i][~np.isnan(bare["onset_mu"][i])]
        moved += len(undamped) != have.sum() or not np.allclose(undamped, got["onset_mu"][i][have], rtol=1e-6)
    assert moved == study.rows


def test_operating_verdict_is_the_onset_scans():
    """A design is unstable at its μ exactly when that μ is past its onset — the study's verdict
    and the onset scan apply one band. The reference onset is the dense brute-force scan's
    (stability.solvers "dense"), not the tracking solver the study runs; the case is one where
    the fastest-growing σ alone (σ > 5e-8·|s| of that mode, the study's former rule) called
    the design unstable at every μ > 0."""
    from brakegen import ritz_analysis
    from brakegen.stability import complex_modes, solvers
    from brakegen.stability.band import NEUTRAL

    b = weakly_held_brake()
    sys_ = ritz_analysis.system(b)
    f_max = b.model.ritz.f_max
    dense = [o for o in solvers.get("dense").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=0.3, f_max_hz=f_max)
             if o.frequency_hz < f_max]
    assert len(dense) == 1 and dense[0].frequency_hz < 30.0
    mu_c = dense[0].p
    below = complex_modes(sys_.M, sys_.K0 + 0.5 * mu_c * sys_.K1, sys_.C).s
    top = below[np.argmax(below.real)]
    assert top.real > NEUTRAL * abs(top) and abs(top.imag) / (2 * math.pi) < 30.0  # the old rule: "unstable"
    mus = np.array([0.5 * mu_c, mu_c * (1 - 1e-5), mu_c * (1 + 1e-5), 0.25])
    out = ritz_batch.evaluate(b, ["friction"], mus[:, None], mu_max=0.3)
    assert out["unstable"].tolist() == [False, False, True, True]
    assert np.isnan(out["frequency_hz"][:2]).all()
    assert abs(out["frequency_hz"][2] - dense[0].frequency_hz) < 0.05
    assert out["onset_mu"][:, 0] == pytest.approx(mu_c, rel=1e-4)
