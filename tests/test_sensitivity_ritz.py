"""Sensitivities and model updating for the Ritz basis (``brakegen.sensitivity.ritz``).

References, none of them the provider's own route:

- matrix derivatives: central differences (Richardson) of the Gauss–Legendre reference assembler
  :func:`brakegen.ritz_quadrature.assemble` on brakes changed through ``Brake.with_value`` (the
  file key, its validation and derived values — not the provider's chain nor its kernels);
- dμ_c/dp and df/dp of every onset: central differences of μ_c and f of the onsets that
  :func:`brakegen.ritz_analysis.onsets` finds on the changed brakes (step per key, Richardson);
- the fit: frequencies of a brake with known changed parameters (synthetic recovery).

Small bases keep the tests quick (the converged brake is the bench's, bench/sensitivity.py).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from brakegen import params, ritz_analysis, ritz_quadrature
from brakegen.sensitivity import fit, onsets, ritz
from conftest import assert_usage_error


def small(drum: int = 4, modes: int = 2, damping: str | None = None):
    """The reference Ritz brake on a smaller basis (drum orders 0 … drum, ``modes`` per family)."""
    text = params.reference_text()
    text = text.replace("drum_max_order = 12", f"drum_max_order = {drum}")
    text = re.sub(r"shoe_modes\s*=\s*\{[^}]*\}", f"shoe_modes = {{ symmetric = {modes}, antisymmetric = {modes}, rigid = true }}", text)
    if damping:
        text = text.replace("damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }", f"damping = {damping}")
    return params.loads(text), text


def _step(brake, key, rel):
    p = float(brake.value(key))
    return p, (rel * abs(p) if p else rel * 100.0)


def _explicit_drum_and_own_shoes(text: str) -> str:
    """The same brake with an explicit drum (radius, area, inertia) and the leading shoe's own E."""
    text = re.sub(r"\nbraking_radius\s*=.*\nwall\s*=.*\n.*\nlength\s*=.*\n",
                  "\nradius = 0.1122135\narea = 0.001343485\ninertia = 6.68023654030471e-08\n", text)
    return text.replace("[leading]\n", "[leading]\nE = 2.0e11\n", 1)


@pytest.mark.parametrize("variant", ["default keys, damped", "explicit drum, per-shoe keys"])
def test_matrix_derivatives_match_differences_of_the_quadrature_reference(variant):
    """dM, dK0, dK1, dC by every key against Richardson central differences of the Gauss–Legendre
    reference assembler (with_damping on it) on brakes changed by ``with_value``."""
    brake, text = small(3, 2, "{ drum = 0.01, leading = 0.02, trailing = 0.03 }")
    keys = onsets.default_keys(brake)
    if variant.startswith("explicit"):
        brake = params.loads(_explicit_drum_and_own_shoes(text))
        assert brake.drum.form == "explicit" and brake.leading.E == 2.0e11 != brake.trailing.E
        keys = ["drum.radius", "drum.area", "drum.inertia", "leading.E", "trailing.E", "leading.rho",
                "trailing.radius", "shoe.rho"]
    [system] = ritz.systems(brake, keys)
    layout = ritz_analysis.system(brake).layout
    r = brake.model.ritz
    sign = brake.model.friction_direction

    def matrices(b):
        s = ritz_analysis.with_damping(b, ritz_quadrature.assemble(b, layout, friction_at=r.friction_at,
                                                                   supports=r.supports_dict))
        return s.M, s.K0, sign * s.K1, s.C

    for key in keys:
        p, h = _step(brake, key, 1e-4)
        at = {k: matrices(brake.with_value(key, p + k * h)) for k in (-2, -1, 1, 2)}
        for m, name in enumerate(("M", "K0", "K1", "C")):
            d1 = (at[1][m] - at[-1][m]) / (2 * h)
            d2 = (at[2][m] - at[-2][m]) / (4 * h)
            reference = (4 * d1 - d2) / 3
            got = system.derivatives[key][m]
            # a derivative that is 0 is compared at the differences' round-off (~ε/1e-4 of the matrix)
            scale = np.abs(at[1][m]).max() / max(abs(p), h) * 1e-5
            err = np.abs(got - reference).max() / max(np.abs(reference).max(), scale)
            assert err < 1e-6, (key, name, err)


MU_MAX = 1.0  # the onsets of the small brake below μ = 1 (five of them): a shorter scan


def _onsets_at(brake):
    return ritz_analysis.onsets(brake, MU_MAX)


def _nearest(found, f, mu):
    return min(found, key=lambda o: abs(np.log(o.frequency_hz / f)) + abs(o.mu_c - mu))


@pytest.mark.parametrize("damping, keys", [
    (None, None),  # undamped: the onsets are coalescences (the discriminant route); every default key
    ("{ drum = 0.002, leading = 0.004, trailing = 0.004 }",  # damped: crossings of Re s = 0, dC too
     ["drum.wall", "shoe.rho", "leading.arc", "trailing.start", "lining.E"]),
])
def test_onset_derivatives_match_central_differences_of_mu_c(damping, keys):
    """Every onset with a derivative: dμ_c/dp within 1e-4 relative of the Richardson
    extrapolation of central differences of μ_c (steps h, 2h with h chosen per key so that μ_c
    moves by at most ~0.2 % over the stencil), df/dp within 1e-3."""
    brake, _ = small(3, 1, damping)
    keys = onsets.default_keys(brake) if keys is None else keys
    results = [r for r in onsets.onset_sensitivities(brake, keys, mu_max=MU_MAX) if r.sensitivities]
    assert len(results) >= 3
    checked = 0
    for key in keys:
        rel = 1e-4
        while True:
            p, h = _step(brake, key, rel)
            at = {k: _onsets_at(brake.with_value(key, p + k * h)) for k in (-2, 2)}
            moved = max(abs(_nearest(at[2], r.frequency_hz, r.mu_c).mu_c - _nearest(at[-2], r.frequency_hz, r.mu_c).mu_c) / r.mu_c
                        for r in results)
            if moved < 2e-3 or rel < 1e-8:
                break
            rel /= 10.0
        at.update({k: _onsets_at(brake.with_value(key, p + k * h)) for k in (-1, 1)})
        for r in results:
            row = next(s for s in r.sensitivities if s.key == key)
            near = {k: _nearest(v, r.frequency_hz, r.mu_c) for k, v in at.items()}
            for attr, mine, tol in (("mu_c", row.d_mu_c, 1e-4), ("frequency_hz", row.d_frequency_hz, 1e-3)):
                d1 = (getattr(near[1], attr) - getattr(near[-1], attr)) / (2 * h)
                d2 = (getattr(near[2], attr) - getattr(near[-2], attr)) / (4 * h)
                reference = (4 * d1 - d2) / 3
                base = r.mu_c if attr == "mu_c" else r.frequency_hz
                floor = 1e-3 * base / max(abs(p), h)  # a normalised sensitivity of 1e-3
                assert abs(mine - reference) <= tol * max(abs(reference), floor), (key, r.label, attr, mine, reference)
                checked += 1
    assert checked == 2 * len(keys) * len(results)


def test_sensitivity_cli_on_a_ritz_brake(cli, tmp_path):
    brake, text = small(4, 2)
    path = tmp_path / "ritz.toml"
    path.write_text(text, encoding="utf-8")
    out = cli("sensitivity", "--params", path, "--wrt", "lining.E,leading.arc", "--json")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    found = ritz_analysis.onsets(brake)
    assert [o["mu_c"] for o in data["onsets"]] == pytest.approx([o.mu_c for o in found], rel=1e-12)
    assert [o["frequency_hz"] for o in data["onsets"]] == pytest.approx([o.frequency_hz for o in found], rel=1e-12)
    for o in data["onsets"]:
        assert {s["key"] for s in o["sensitivities"]} == {"lining.E", "leading.arc"}
        for s in o["sensitivities"]:
            assert s["scale"] == s["value"]  # (not a start angle)
            assert s["normalised"] == pytest.approx(s["value"] / o["mu_c"] * s["d_mu_c"], rel=1e-12)
    assert_usage_error(cli("sensitivity", "--params", path, "--wrt", "friction"), "friction", "Ritz model")


def test_fit_recovers_known_parameters_on_a_ritz_brake(cli, tmp_path):
    brake, text = small(4, 2)
    truth = {"lining.E": 0.3e9 * 1.3, "drum.E": 110e9 * 0.95, "shoe.inertia": 3.5135e-8 * 1.1}
    changed = brake
    for key, value in truth.items():
        changed = changed.with_value(key, value)
    _, f, _ = fit.model_frequencies(changed, [])
    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz\n" + "".join(f"{float(x)!r}\n" for x in f[1:9]), encoding="utf-8")
    path = tmp_path / "ritz.toml"
    path.write_text(text, encoding="utf-8")
    out = cli("fit", "--params", path, "--measured", measured, "--free", "lining.E,drum.E,shoe.inertia",
              "--json", "--out", tmp_path / "fitted.toml")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    for row in data["fitted"]:
        assert row["value"] == pytest.approx(truth[row["key"]], rel=1e-6)
    assert np.abs(data["residuals_hz"]).max() < 1e-6 * f[8]
    assert cli("params", "--check", tmp_path / "fitted.toml").status == 0


def _rms_by_frequency(brake, key, values, measured):
    """rms relative residual of ``measured`` (ascending) against the lowest model frequencies in
    order, on each value of ``key`` — the objective the fit sees, on a plain grid."""
    out = []
    for v in values:
        f = fit.frequencies(brake.with_value(key, float(v)))[: len(measured)]
        out.append(float(np.sqrt(np.mean((f / measured - 1) ** 2))))
    return np.array(out)


def test_fit_crosses_a_mode_crossing_to_the_truth(cli, tmp_path):
    """Frequencies made at trailing.start = 184°, fitted from the file's 180° within 170 … 190°.
    The S = 2 pair crosses near 182.6°: paired by frequency, the residuals kink there, and on a
    0.1° grid of the rms (plain eigenvalue solves of each brake) there are two minima — 184°
    (rms 0) and one on the near side. The local fit alone (--starts 0) stops in the near one;
    the default search finds 184° to 1e-8 and lists the near one as another local minimum."""
    brake, text = small(4, 2)
    key = "trailing.start"
    f = fit.frequencies(brake.with_value(key, 184.0))[:8]
    grid = np.round(np.arange(170.0, 190.0001, 0.1), 10)
    rms = _rms_by_frequency(brake, key, grid, f)
    interior = np.nonzero((rms[1:-1] < rms[:-2]) & (rms[1:-1] < rms[2:]))[0] + 1
    assert len(interior) == 2 and grid[interior[-1]] == pytest.approx(184.0) and grid[interior[0]] < 183.0
    near = grid[interior[0]]
    path = tmp_path / "ritz.toml"
    path.write_text(text, encoding="utf-8")
    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz\n" + "".join(f"{float(x)!r}\n" for x in f), encoding="utf-8")
    args = ("fit", "--params", path, "--measured", measured, "--free", f"{key}=170:190", "--json")
    alone = json.loads(cli(*args, "--starts", "0").stdout)
    assert alone["fitted"][0]["value"] == pytest.approx(near, abs=0.1)  # the near-side minimum
    assert alone["rms_relative"] > 1e-3 and alone["other_minima"] == [] and alone["from_file_values"]
    out = cli(*args)
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["fitted"][0]["value"] == pytest.approx(184.0, rel=1e-8)
    assert data["rms_relative"] < 1e-8 and not data["from_file_values"] and data["starts"] == 16
    (other,) = data["other_minima"]
    assert other["from_file_values"] and other["values"][key] == pytest.approx(alone["fitted"][0]["value"], rel=1e-9)
    assert other["rms_relative"] == pytest.approx(alone["rms_relative"], rel=1e-9)
    text_out = cli(*args[:-1]).stdout
    assert "other local minima" in text_out and "stopped at another local minimum" in text_out


def test_fit_a_spring_that_starts_free(cli, tmp_path):
    """leading.supports.end.radial is 0 in the file (a free end): fitted within 0 … 1e8 N/m to
    frequencies made at 3e6 N/m it gives 3e6 (x = k/1e8, the bounds' width, as the fit's
    unknown); without bounds it is refused, as are bad --starts."""
    brake, text = small(4, 2)
    key = "leading.supports.end.radial"
    assert brake.value(key) == 0.0
    f = fit.frequencies(brake.with_value(key, 3e6))[:8]
    assert np.abs(f / fit.frequencies(brake)[:8] - 1).max() > 1e-3  # the spring moves them
    path = tmp_path / "ritz.toml"
    path.write_text(text, encoding="utf-8")
    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz\n" + "".join(f"{float(x)!r}\n" for x in f), encoding="utf-8")
    out = cli("fit", "--params", path, "--measured", measured, "--free", f"{key}=0:1e8", "--json")
    assert out.status == 0, out.stderr
    (row,) = json.loads(out.stdout)["fitted"]
    assert row["value"] == pytest.approx(3e6, rel=1e-8) and row["start"] == 0.0
    text_out = cli("fit", "--params", path, "--measured", measured, "--free", f"{key}=0:1e8").stdout
    assert "+3e+06" in text_out  # the change from 0, in N/m
    assert_usage_error(cli("fit", "--params", path, "--measured", measured, "--free", key), key, "give its bounds")
    assert_usage_error(cli("fit", "--params", path, "--measured", measured, "--free", f"{key}=0:1e8", "--starts", "x"),
                       "--starts", "whole number")


def _measured(f, **columns):
    m = len(f)
    return fit.Measured(np.array(f, float), np.ones(m), columns.get("drum_order", [None] * m), [""] * m,
                        columns.get("component"))


def test_pairing_breaks_ties_by_content():
    """Two model modes 0.3 % apart, both dominated by drum order 2 and the drum: the nearer one
    wins on frequency alone and for a row without labels; for a row that gives drum order 2 (or
    component leading), the content term TIE·(1 − share), TIE = 1 %, hands it to the mode with the
    larger share of it — never across a 5 % gap."""
    labels = [(2, 0, "drum"), (2, 1, "drum")]
    contents = [{"drum S=2": 0.6, "drum S=3": 0.3, "leading_rigid": 0.1},
                {"drum S=2": 0.95, "leading_flexural": 0.05}]
    f_model = np.array([1000.0, 1003.0])
    assert fit.pair(_measured([1001.0]), labels, f_model) == [0]
    assert fit.pair(_measured([1001.0]), labels, f_model, contents) == [0]
    assert fit.pair(_measured([1001.0], drum_order=[2]), labels, f_model, contents) == [1]
    assert fit.pair(_measured([1001.0], drum_order=[2]), labels, np.array([1000.0, 1050.0]), contents) == [0]
    labels_l = [(2, 0, "leading"), (2, 1, "leading")]
    contents_l = [{"leading_rigid": 0.5, "drum S=2": 0.5}, {"leading_rigid": 0.3, "leading_flexural": 0.6, "drum S=2": 0.1}]
    assert fit.pair(_measured([1001.0], component=["leading"]), labels_l, f_model, contents_l) == [1]
    assert fit.pair(_measured([1001.0]), labels_l, f_model, contents_l) == [0]


def _unequal_shoes_brake():
    """A 43-coordinate Ritz brake of unequal shoes (155° steel, 45° aluminium, the trailing one
    held by one tangential spring), a stiff lining (1.5e9 Pa), leading-shoe damping, f_max 7 kHz."""
    text = params.reference_text_with(drum_max_order=6, shoe_modes={"symmetric": 4, "antisymmetric": 3, "rigid": True})
    assert "f_max          = 10000.0" in text
    b = params.loads(text.replace("f_max          = 10000.0", "f_max          = 7000.0"), "<unequal>")
    for key, value in (("leading.start", 10.0), ("leading.arc", 155.0), ("trailing.start", 200.0),
                       ("trailing.arc", 45.0), ("trailing.E", 70e9), ("trailing.rho", 2700.0),
                       ("trailing.area", 600e-6), ("trailing.inertia", 1.2e-7), ("lining.E", 1.5e9),
                       ("friction", 0.35), ("model.damping.leading", 0.05),
                       ("leading.supports.end.tangential", 0.0), ("trailing.supports.start.tangential", 0.0),
                       ("trailing.supports.end.radial", 0.0), ("trailing.supports.end.tangential", 5e7)):
        b = b.with_value(key, value)
    return b


def test_fit_whose_step_moves_a_paired_mode_above_f_max(cli, tmp_path):
    """The residuals were evaluated on the modes below f_max only: a quasi-random start paired a
    row with mode 11 of the 11 there, the trust region stepped to where 10 are below 7 kHz, and
    `brakegen fit` ended in an IndexError traceback. Data made at lining.E = 1.05e9 Pa and the
    trailing shoe's spring at 2e8 N/m (all 9 modes below f_max, exact): the fit gives both back
    (the reference: the values the data were made at) and the fitted file's frequencies."""
    brake = _unequal_shoes_brake()
    truth = {"lining.E": 1.05e9, "trailing.supports.end.tangential": 2e8}
    made = brake
    for key, value in truth.items():
        made = made.with_value(key, value)
    f = fit.frequencies(made)
    assert len(f) == 9
    path = tmp_path / "b.toml"
    path.write_text(brake.to_toml(), encoding="utf-8")
    measured = tmp_path / "m.csv"
    measured.write_text("frequency_hz\n" + "".join(f"{float(x)!r}\n" for x in f), encoding="utf-8")
    out = cli("fit", "--params", path, "--measured", measured, "--free", ",".join(truth), "--json",
              "--out", tmp_path / "fitted.toml")
    assert out.status == 0, out.stderr
    data = json.loads(out.stdout)
    for row in data["fitted"]:
        assert row["value"] == pytest.approx(truth[row["key"]], rel=1e-8)
    fitted = params.load(tmp_path / "fitted.toml")
    np.testing.assert_allclose(fit.frequencies(fitted), f, rtol=1e-9)
