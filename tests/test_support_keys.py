"""The support springs as parameter keys (``leading.supports.start.radial`` …,
:data:`brakegen.params.SUPPORT_KEYS`): read and edited by ``Brake.value``/``with_value``, sweep
axes and sensitivity keys of the Ritz model.

References: the parameter file's own tables (value, edit, validation); the quadrature-free
assembler's K_sup on the edited brake (a sweep point); dμ_c/dk against Richardson differences
of μ_c of :func:`brakegen.ritz_analysis.onsets` on brakes edited through ``with_value``
(central for a spring > 0, one-sided for a free end, k = 0).
"""

from __future__ import annotations

import json

import pytest

from brakegen import params, ritz_analysis
from brakegen.errors import InputError
from brakegen.sensitivity import onsets
from conftest import assert_usage_error
from test_sensitivity_ritz import MU_MAX, _nearest, small


def test_value_and_with_value_read_and_edit_the_supports_tables():
    brake = params.reference()
    table = brake.model.ritz.supports_dict
    for key in params.SUPPORT_KEYS:
        shoe, _, end, comp = key.split(".")
        assert brake.value(key) == table.get(shoe, {}).get(end, {}).get(comp, 0.0), key
        edited = brake.with_value(key, 3.5e7)
        assert edited.value(key) == 3.5e7 and edited.model.ritz.supports_dict[shoe][end][comp] == 3.5e7, key
        assert brake.value(key) == table.get(shoe, {}).get(end, {}).get(comp, 0.0), "the original brake changed"
        assert brake.with_value(key, brake.value(key)) == brake, key
        assert params.loads(edited.to_toml()) == edited, key
    with pytest.raises(InputError, match=r"leading.supports.end.radial = -1.*must be a stiffness"):
        brake.with_value("leading.supports.end.radial", -1.0)
    with pytest.raises(InputError, match="unknown parameter leading.supports.middle.radial"):
        brake.with_value("leading.supports.middle.radial", 1.0)


def test_a_sweep_over_a_support_spring_is_the_brakes_edited_by_with_value(cli, tmp_path):
    brake, text = small(2, 1)
    path = tmp_path / "ritz.toml"
    path.write_text(text, encoding="utf-8")
    out = cli("sweep", "--params", path, "--vary", "leading.supports.end.tangential=5e7:2e8:3",
              "--out", tmp_path / "grid.json")
    assert out.status == 0, out.stderr
    data = json.loads((tmp_path / "grid.json").read_text())
    assert [row[0] for row in data["rows"]] == [5e7, 1.25e8, 2e8]
    for k, growth, f in data["rows"]:
        # the same point through the file parser: the spring written into [leading.supports]
        edited = tmp_path / "edited.toml"
        edited.write_text(text.replace("end   = { tangential = 1e8 }                 # wheel cylinder (132°)",
                                       f"end   = {{ tangential = {k!r} }}"), encoding="utf-8")
        assert params.load(edited).value("leading.supports.end.tangential") == k
        one = cli("sweep", "--params", edited, "--vary", "friction=0.4", "--out", tmp_path / "one.json")
        assert one.status == 0, one.stderr
        [[_, g, ff]] = json.loads((tmp_path / "one.json").read_text())["rows"]
        assert (growth, f) == (g, ff)
    out = cli("sensitivity", "--params", path, "--wrt", "leading.supports.end.tangential,lining.E", "--json")
    assert out.status == 0, out.stderr
    rows = [s for o in json.loads(out.stdout)["onsets"] for s in o["sensitivities"]]
    assert {s["key"] for s in rows} == {"leading.supports.end.tangential", "lining.E"}
    assert {s["value"] for s in rows if s["key"].startswith("leading")} == {1e8}
    paper = tmp_path / "paper.toml"
    paper.write_text(text.replace('basis    = "ritz"', 'basis    = "paper"'), encoding="utf-8")
    assert_usage_error(cli("sweep", "--params", paper, "--vary", "leading.supports.end.tangential=0:1e8:2",
                           "--out", tmp_path / "x.csv"), "leading.supports.end.tangential", "Ritz model")
    assert_usage_error(cli("sensitivity", "--params", paper, "--wrt", "leading.supports.end.tangential"),
                       "leading.supports.end.tangential")


@pytest.mark.parametrize("key", ["leading.supports.end.tangential", "trailing.supports.end.radial",
                                 "leading.supports.end.radial"])  # the last one is a free end (k = 0)
def test_d_mu_c_by_a_support_spring_matches_differences_of_mu_c(key):
    """dμ_c/dk of every onset of the small brake within 1e-4 relative of Richardson-extrapolated
    differences of μ_c (central, steps h and 2h; one-sided at k = 0), df/dk within 1e-3."""
    brake, _ = small(3, 1)
    results = [r for r in onsets.onset_sensitivities(brake, [key], mu_max=MU_MAX) if r.sensitivities]
    assert len(results) >= 3
    k0 = brake.value(key)
    h = 1e-3 * k0 if k0 else 1e4
    at = {m: ritz_analysis.onsets(brake.with_value(key, k0 + m * h), MU_MAX)
          for m in ((-2, -1, 1, 2) if k0 else (1, 2, 4))}
    for r in results:
        row = r.sensitivities[0]
        near = {m: _nearest(v, r.frequency_hz, r.mu_c) for m, v in at.items()}
        for attr, mine, tol in (("mu_c", row.d_mu_c, 1e-4), ("frequency_hz", row.d_frequency_hz, 1e-3)):
            x0 = getattr(r, attr)
            g = {m: getattr(o, attr) for m, o in near.items()}
            if k0:
                d1, d2 = (g[1] - g[-1]) / (2 * h), (g[2] - g[-2]) / (4 * h)
                reference = (4 * d1 - d2) / 3
            else:  # forward differences at h, 2h, 4h: second-order Richardson
                f1, f2, f4 = ((g[m] - x0) / (m * h) for m in (1, 2, 4))
                r1, r2 = 2 * f1 - f2, 2 * f2 - f4
                reference = (4 * r1 - r2) / 3
            floor = 1e-3 * x0 / max(k0, 1e8)  # a normalised sensitivity of 1e-3 at a stiff spring
            assert abs(mine - reference) <= tol * max(abs(reference), floor), (key, r.label, attr, mine, reference)
