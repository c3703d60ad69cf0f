"""Parameter files, the embedded reference brake (SPEC §8) and their validation.

References are independent of brakegen.params: SPEC §8's numbers recomputed here from the
stated dimensions (T-section, rectangular ring), the classical inextensible-ring frequency
f_S = S(S²−1)/√(S²+1) · √(E I/(ρ A l⁴)) / 2π, and tomllib parsing the printed file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

from brakegen import params
from brakegen.errors import InputError
from conftest import assert_usage_error

REFERENCE_TEXT = params.reference_text("paper")


def edit(text: str, old: str, new: str) -> str:
    """Replace exactly one occurrence of ``old`` (the test fails if the reference file changed)."""
    assert text.count(old) == 1, old
    return text.replace(old, new)


def section_edit(section: str, old: str, new: str) -> str:
    """Replace ``old`` inside one [section] of the reference file only."""
    head, sep, rest = REFERENCE_TEXT.partition(f"[{section}]\n")
    assert sep
    body, sep2, tail = rest.partition("\n[")
    return head + sep + edit(body, old, new) + sep2 + tail


def drop_section(section: str) -> str:
    """The reference file without one [section]."""
    head, sep, rest = REFERENCE_TEXT.partition(f"[{section}]\n")
    assert sep
    _, sep2, tail = rest.partition("\n[")
    return head + "[" + tail


# --------------------------------------------------------------------------------------------
# The reference brake against SPEC §8, computed independently
# --------------------------------------------------------------------------------------------


def test_reference_drum_derived_values():
    drum = params.reference("paper").drum
    wall, length, braking = 0.024427, 0.055, 0.100
    assert drum.form == "rectangular"
    assert drum.E == 110e9 and drum.rho == 7200.0
    assert drum.radius == pytest.approx(0.1122135, rel=1e-12)  # 100 mm + wall/2
    assert drum.area == pytest.approx(length * wall, rel=1e-14)
    assert drum.inertia == pytest.approx(length * wall**3 / 12.0, rel=1e-14)
    assert drum.inertia == pytest.approx(6.680236540e-08, rel=1e-9)
    assert (drum.braking_radius, drum.wall, drum.length) == (braking, wall, length)


def test_reference_bare_ring_s2_near_935_hz():
    # SPEC §8: the equivalent wall "puts the bare S = 2 mode near 935 Hz".
    d = params.reference("paper").drum

    def f(S):
        return S * (S * S - 1) / math.sqrt(S * S + 1) * math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4)) / (2 * math.pi)

    assert abs(f(2) - 935.0) < 1.0
    # the paper's ring law 1 : 2.828 : 5.423 (SPEC §7) holds for any ring
    assert f(3) / f(2) == pytest.approx(2.828, abs=1e-3)
    assert f(4) / f(2) == pytest.approx(5.423, abs=1e-3)


def test_reference_shoes_match_the_t_section():
    brake = params.reference("paper")
    # T-section 45 × 4 mm rim, 5 × 30 mm web (mm), rim face at y = 0.
    rim_a, web_a = 45 * 4, 5 * 30
    area = rim_a + web_a
    ybar = (rim_a * 2 + web_a * (4 + 15)) / area
    inertia = 45 * 4**3 / 12 + rim_a * (ybar - 2) ** 2 + 5 * 30**3 / 12 + web_a * (19 - ybar) ** 2
    for shoe in brake.shoes:
        assert shoe.E == 206e9 and shoe.rho == 7850.0
        assert shoe.area == pytest.approx(area * 1e-6, rel=1e-12)
        assert shoe.inertia == pytest.approx(inertia * 1e-12, rel=1e-4)  # SPEC rounds to 3.5135e-8
        assert shoe.radius == pytest.approx(0.100 - 0.005 - ybar * 1e-3, abs=5e-7)
        assert shoe.radius == pytest.approx(0.085273, rel=1e-12)
        assert shoe.arc == 132.0
    assert brake.leading.start == 0.0 and brake.trailing.start == 180.0
    assert brake.shoes == (brake.trailing, brake.leading)  # X = [q_ss, q_sp, …]


def test_reference_radian_properties():
    lead, trail = params.reference("paper").leading, params.reference("paper").trailing
    assert lead.arc_rad == pytest.approx(132 * math.pi / 180, rel=1e-15)
    assert lead.half_arc == pytest.approx(66 * math.pi / 180, rel=1e-15)
    assert lead.start_rad == 0.0
    assert lead.mid == pytest.approx(66 * math.pi / 180, rel=1e-15)
    assert trail.start_rad == pytest.approx(math.pi, rel=1e-15)
    assert trail.mid == pytest.approx(246 * math.pi / 180, rel=1e-15)


def test_reference_lining_and_model():
    brake = params.reference("paper")
    assert brake.lining.stiffness == pytest.approx(0.3e9 * 0.045 * 0.100 / 0.005, rel=1e-14)  # 2.7e8
    m = brake.model
    assert (m.field, m.family, m.order, m.method) == ("radial", "symmetric", 1, "exact")
    assert m.drum_orders == (2, 3, 4, 5)
    assert m.friction == 0.4 and m.rotation == "forward" and m.signed_friction == 0.4
    assert m.damping == params.Damping(0.0, 0.0, 0.0)
    # the embedded brake (what no --params means) is the same brake for the Ritz model
    assert params.load() is params.load(None) is params.reference() and params.reference().model.basis == "ritz"
    for part in ("drum", "leading", "trailing", "lining"):
        assert getattr(params.reference(), part) == getattr(brake, part)


def test_brake_is_frozen_and_hashable():
    brake = params.reference("paper")
    with pytest.raises(dataclasses.FrozenInstanceError):
        brake.lining.E = 1.0  # type: ignore[misc]
    assert hash(brake) == hash(params.loads(REFERENCE_TEXT))


# --------------------------------------------------------------------------------------------
# The command: --show round trip, --check, --json
# --------------------------------------------------------------------------------------------


def test_show_round_trip(cli, tmp_path):
    result = cli("params", "--show")
    assert result.status == 0 and result.stderr == ""
    assert result.stdout == params.reference_text()
    assert "assumption" in result.stdout.lower()
    assert params.loads(result.stdout) == params.reference()
    path = tmp_path / "brake.toml"
    path.write_text(result.stdout, encoding="utf-8")
    assert params.load(path) == params.reference()
    # no flag: the same file (documented)
    assert cli("params").stdout == result.stdout
    # --basis paper: the file of the paper model, the same brake data without the Ritz tables
    paper = cli("params", "--show", "--basis", "paper")
    assert paper.status == 0 and paper.stdout == REFERENCE_TEXT
    assert "[model.ritz]" not in paper.stdout and "supports" not in paper.stdout
    assert params.loads(paper.stdout) == params.reference("paper")
    assert params.loads(paper.stdout).model.basis == "paper"
    assert_usage_error(cli("params", "--check", path, "--basis", "paper"), "--basis")


def test_check_ok_one_line(cli, tmp_path):
    path = tmp_path / "brake.toml"
    path.write_text(REFERENCE_TEXT, encoding="utf-8")
    result = cli("params", "--check", path)
    assert result.status == 0 and result.stderr == ""
    lines = result.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{path}: OK")


def test_json_resolved_parameters(cli, tmp_path):
    result = cli("params", "--json")
    assert result.status == 0
    data = json.loads(result.stdout)
    assert data["drum"]["radius"] == pytest.approx(0.1122135, rel=1e-12)
    assert data["drum"]["area"] == pytest.approx(0.055 * 0.024427, rel=1e-14)
    assert data["drum"]["inertia"] == pytest.approx(0.055 * 0.024427**3 / 12, rel=1e-14)
    assert data["lining"]["stiffness"] == pytest.approx(2.7e8, rel=1e-14)
    assert data["leading"]["half_arc"] == pytest.approx(math.radians(66), rel=1e-15)
    assert data["trailing"]["mid"] == pytest.approx(math.radians(246), rel=1e-15)
    assert data["model"]["drum_orders"] == [2, 3, 4, 5]
    assert data["model"]["signed_friction"] == 0.4
    assert set(data) == {"source", "drum", "leading", "trailing", "lining", "model", "warnings"}
    assert data["warnings"] == []  # the reference brake is plausible throughout
    # --check FILE --json: the file's values; the explicit drum form has null rectangular keys
    path = tmp_path / "explicit.toml"
    path.write_text(explicit_drum_text(), encoding="utf-8")
    data = json.loads(cli("params", "--check", path, "--json").stdout)
    assert data["source"] == str(path)
    assert data["drum"]["form"] == "explicit" and data["drum"]["wall"] is None


def test_show_and_check_are_exclusive(cli):
    assert_usage_error(cli("params", "--show", "--check", "x.toml"), "--check", "--show")


# --------------------------------------------------------------------------------------------
# Forms and partial files that are allowed
# --------------------------------------------------------------------------------------------


def explicit_drum_text(radius=0.1122135, area=0.055 * 0.024427, inertia=0.055 * 0.024427**3 / 12) -> str:
    text = REFERENCE_TEXT
    text = edit(text, "braking_radius = 0.100     #", f"radius = {radius!r}  #")
    text = edit(text, "wall           = 0.024427  #", f"area = {area!r}  #")
    text = edit(text, "length         = 0.055     #", f"inertia = {inertia!r}  #")
    return text


def test_explicit_drum_form_equals_rectangular():
    explicit = params.loads(explicit_drum_text()).drum
    rect = params.reference("paper").drum
    assert explicit.form == "explicit" and explicit.wall is None
    for key in ("E", "rho", "radius", "area", "inertia"):
        assert getattr(explicit, key) == pytest.approx(getattr(rect, key), rel=1e-14)


def test_shoe_overrides_and_absent_shoe_section():
    text = section_edit("leading", "arc   = 132.0", "arc   = 132.0\nE = 190e9\nrho = 7000")
    brake = params.loads(text)
    assert brake.leading.E == 190e9 and brake.leading.rho == 7000.0
    assert brake.trailing.E == 206e9 and brake.trailing.rho == 7850.0
    # [shoe] may go entirely when both shoes give every property themselves
    props = "\nE = 206e9\nrho = 7850.0\narea = 330e-6\ninertia = 3.5135e-8\nradius = 0.085273"
    head, _, rest = REFERENCE_TEXT.partition("[shoe]\n")
    _, _, tail = rest.partition("[leading]\n")
    text = head + "[leading]\n" + tail
    text = edit(text, "arc   = 132.0     # opening angle, degrees (assumption)", "arc = 132.0" + props)
    text = edit(text, "arc   = 132.0     # degrees (assumption)", "arc = 132.0" + props)
    assert params.loads(text) == params.reference("paper")


def test_model_defaults_and_integers_for_floats():
    text = REFERENCE_TEXT
    for line in ('field    = "radial"', 'rotation = "forward"', "damping  = {"):
        text = "\n".join(l for l in text.splitlines() if not l.startswith(line)) + "\n"
    assert params.loads(text).model == params.reference("paper").model
    # integers where a float belongs are fine
    brake = params.loads(section_edit("drum", "rho = 7200.0", "rho = 7200"))
    assert brake.drum.rho == 7200.0 and isinstance(brake.drum.rho, float)


@pytest.mark.parametrize(
    "lead, trail",
    [
        ((0, 180), (180, 180)),     # touching at both ends
        ((-66, 132), (114, 132)),   # negative start
        ((300, 100), (40, 200)),    # leading wraps through 0°, touching trailing at 40°
        ((0, 132), (-180, 132)),    # trailing given as −180° ≡ 180°
    ],
)
def test_shoes_that_do_not_overlap(lead, trail):
    text = section_edit("leading", "start = 0.0", f"start = {lead[0]}")
    text = text.replace("arc   = 132.0     # opening angle", f"arc = {lead[1]} # opening angle")
    text = text.replace("start = 180.0", f"start = {trail[0]}").replace(
        "arc   = 132.0     # degrees", f"arc = {trail[1]} # degrees"
    )
    brake = params.loads(text)
    assert (brake.leading.start, brake.leading.arc) == lead
    assert (brake.trailing.start, brake.trailing.arc) == trail


def test_negative_friction_and_reverse_rotation():
    neg = params.loads(section_edit("model", "friction = 0.4", "friction = -0.3"))
    assert neg.model.signed_friction == -0.3
    rev = params.loads(section_edit("model", 'rotation = "forward"    #', 'rotation = "reverse"    #'))
    assert rev.model.friction == 0.4 and rev.model.signed_friction == -0.4


# --------------------------------------------------------------------------------------------
# Bad input: exit 2, one line naming the file and the key, nothing on stdout
# --------------------------------------------------------------------------------------------

# 1-based line of the drum's density in the reference file (where the syntax error goes)
SYNTAX_LINE = REFERENCE_TEXT.splitlines().index("rho = 7200.0      # density, kg/m³ — grey cast iron (assumption)") + 1

BAD = {
    "negative modulus": (section_edit("lining", "E              = 0.3e9", "E = -3"),
                         ["lining.E = -3", "positive finite", "(Pa)"]),
    "zero dimension": (section_edit("lining", "thickness      = 0.005", "thickness = 0"),
                       ["lining.thickness = 0", "positive finite", "(m)"]),
    "inf modulus": (section_edit("drum", "E   = 110e9", "E = inf"), ["drum.E = inf", "positive finite"]),
    "-inf density": (section_edit("shoe", "rho = 7850.0", "rho = -inf"), ["shoe.rho = -inf", "positive finite"]),
    "nan area": (section_edit("shoe", "area    = 330e-6", "area = nan"), ["shoe.area = nan", "positive finite"]),
    "nan override": (section_edit("trailing", "arc   = 132.0", "arc = 132.0\ninertia = nan"),
                     ["trailing.inertia = nan", "positive finite"]),
    "arc 0": (section_edit("leading", "arc   = 132.0", "arc = 0"), ["leading.arc = 0", "0 < arc < 360"]),
    "arc 360": (section_edit("trailing", "arc   = 132.0", "arc = 360.0"), ["trailing.arc = 360.0", "0 < arc < 360"]),
    "arc nan": (section_edit("trailing", "arc   = 132.0", "arc = nan"), ["trailing.arc = nan", "0 < arc < 360"]),
    "start out of range": (section_edit("leading", "start = 0.0", "start = 400"), ["leading.start = 400", "[-360, 360]"]),
    "overlapping shoes": (section_edit("trailing", "start = 180.0", "start = 100.0"),
                          ["leading.start/arc", "trailing.start/arc", "overlap"]),
    "overlap across 0": (section_edit("trailing", "start = 180.0", "start = 300.0"), ["overlap", "300°…432°"]),
    "arcs too long": (section_edit("trailing", "arc   = 132.0", "arc = 230"), ["overlap"]),
    "drum order 1": (section_edit("model", "drum_orders = [2, 3, 4, 5]", "drum_orders = [1, 2]"),
                     ["model.drum_orders", "1 is below 2", "integers >= 2"]),
    "drum order float": (section_edit("model", "drum_orders = [2, 3, 4, 5]", "drum_orders = [2, 3.0]"),
                         ["model.drum_orders", "3.0 (a float)", "not an integer"]),
    "drum order duplicate": (section_edit("model", "drum_orders = [2, 3, 4, 5]", "drum_orders = [2, 3, 2]"),
                             ["model.drum_orders", "2 listed more than once"]),
    "drum orders empty": (section_edit("model", "drum_orders = [2, 3, 4, 5]", "drum_orders = []"),
                          ["model.drum_orders = []", "non-empty"]),
    "drum orders not a list": (section_edit("model", "drum_orders = [2, 3, 4, 5]", "drum_orders = 2"),
                               ["model.drum_orders = 2 (an integer)", "list"]),
    "shoe order float": (section_edit("model", "order    = 1 ", "order = 1.0 "), ["model.order = 1.0 (a float)", "integer >= 1"]),
    "shoe order 0": (section_edit("model", "order    = 1 ", "order = 0 "), ["model.order = 0", "integer >= 1"]),
    "friction inf": (section_edit("model", "friction = 0.4", "friction = inf"), ["model.friction = inf", "finite"]),
    "friction bool": (section_edit("model", "friction = 0.4", "friction = true"),
                      ["model.friction = true (a boolean)", "finite number"]),
    "damping 1": (section_edit("model", "drum = 0.0,", "drum = 1.0,"), ["model.damping.drum = 1.0", "0 <= ratio < 1"]),
    "damping negative": (section_edit("model", "trailing = 0.0", "trailing = -0.01"),
                         ["model.damping.trailing = -0.01", "0 <= ratio < 1"]),
    "damping typo": (section_edit("model", "leading = 0.0", "leadin = 0.0"),
                     ["unknown key model.damping.leadin", "did you mean leading"]),
    "damping not a table": (section_edit("model", "damping  = { drum = 0.0, leading = 0.0, trailing = 0.0 }", "damping = 0.1"),
                            ["model.damping = 0.1 (a float)", "table"]),
    "bad choice": (section_edit("model", 'method   = "exact"', 'method = "exakt"'),
                   ['model.method = "exakt"', '"okamura"', "did you mean exact"]),
    "choice not a string": (section_edit("model", 'field    = "radial"', "field = 1"), ["model.field = 1 (an integer)"]),
    "unknown key (typo)": (section_edit("lining", "width          = 0.045", "widht = 0.045"),
                           ["unknown key lining.widht", "did you mean width"]),
    "unknown section": (REFERENCE_TEXT + "\n[linning]\nE = 1.0\n", ["unknown section [linning]", "did you mean lining"]),
    "top-level key": ("friction = 0.3\n" + REFERENCE_TEXT, ["unknown top-level key friction", "model.friction"]),
    "section not a table": ("lining = 3\n" + drop_section("lining"), ["lining = 3 (an integer)", "section [lining]"]),
    "wrong type string": (section_edit("drum", "E   = 110e9", 'E = "110e9"'),
                          ['drum.E = "110e9" (a string)', "positive finite"]),
    "wrong type bool": (section_edit("lining", "width          = 0.045", "width = true"),
                        ["lining.width = true (a boolean)"]),
    "wrong type array": (section_edit("lining", "width          = 0.045", "width = [0.045]"),
                         ["lining.width = [0.045] (an array)"]),
    "both drum forms": (section_edit("drum", "rho = 7200.0", "rho = 7200.0\nradius = 0.11"),
                        ["drum.radius and drum.braking_radius both given", "not both"]),
    "partial drum form": (section_edit("drum", "wall           = 0.024427", "#"),
                          ["missing key drum.wall", "braking_radius, wall, length"]),
    "mixed partial drum forms": (section_edit("drum", "wall           = 0.024427", "area = 1e-3"),
                                 ["drum.area and drum.braking_radius both given"]),
    "no drum form": (edit(edit(edit(REFERENCE_TEXT, "braking_radius = 0.100", "#"),
                               "wall           = 0.024427", "#"), "length         = 0.055", "#"),
                     ["missing drum cross-section", "radius, area, inertia", "braking_radius, wall, length"]),
    "missing section": (drop_section("lining"), ["missing section [lining]", "params --show"]),
    "missing key": (section_edit("lining", "contact_radius = 0.100", ""), ["missing key lining.contact_radius", "(m)"]),
    "missing shoe key": (section_edit("shoe", "inertia = 3.5135e-8", ""), ["missing key shoe.inertia", "leading.inertia"]),
    "missing model key": (section_edit("model", "friction = 0.4 ", ""), ["missing key model.friction"]),
    "missing arc": (section_edit("trailing", "arc   = 132.0", ""), ["missing key trailing.arc"]),
    "syntax error": (edit(REFERENCE_TEXT, "rho = 7200.0", "rho = = 7200.0"), ["TOML syntax error", f"line {SYNTAX_LINE}, column 7"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_file_exits_2_naming_file_and_key(cli, tmp_path, case):
    text, fragments = BAD[case]
    path = tmp_path / "brake.toml"
    path.write_text(text, encoding="utf-8")
    result = cli("params", "--check", path)
    assert_usage_error(result, f"brakegen params: error: {path}: ", *fragments)
    assert result.stdout == ""
    # the library raises the same one-line message
    with pytest.raises(InputError) as info:
        params.load(path)
    assert result.stderr.strip().endswith(str(info.value))


def test_missing_file(cli, tmp_path):
    path = tmp_path / "nope.toml"
    result = cli("params", "--check", path)
    assert_usage_error(result, str(path), "no such parameter file")
    assert result.stdout == ""
    assert_usage_error(cli("params", "--check", tmp_path), str(tmp_path), "directory")


def test_not_utf8(cli, tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(REFERENCE_TEXT.encode("utf-8") + b"\n# \xe9\n")
    assert_usage_error(cli("params", "--check", path), str(path), "UTF-8")


def test_bad_file_in_a_fresh_interpreter(cli_subprocess, tmp_path):
    path = tmp_path / "brake.toml"
    path.write_text(BAD["negative modulus"][0], encoding="utf-8")
    result = cli_subprocess("params", "--check", path)
    assert_usage_error(result, f"{path}: lining.E = -3 must be a positive finite number (Pa)")
    assert result.stdout == ""


# --------------------------------------------------------------------------------------------
# with_value, SWEEPABLE_KEYS, to_toml
# --------------------------------------------------------------------------------------------


def test_with_value_changes_one_key():
    ref = params.reference("paper")
    stiff = ref.with_value("lining.E", 0.6e9)
    assert stiff.lining.stiffness == pytest.approx(2 * ref.lining.stiffness, rel=1e-14)
    assert stiff.drum == ref.drum and stiff.model == ref.model and stiff != ref
    assert ref.lining.E == 0.3e9  # the original is untouched
    assert ref.with_value("friction", 0.25).model.friction == 0.25
    assert ref.with_value("model.friction", np.float64(0.25)) == ref.with_value("friction", 0.25)
    assert ref.with_value("leading.arc", 120).leading.half_arc == pytest.approx(math.radians(60), rel=1e-15)
    wall = ref.with_value("drum.wall", 0.03).drum
    assert wall.radius == pytest.approx(0.115, rel=1e-14) and wall.inertia == pytest.approx(0.055 * 0.03**3 / 12, rel=1e-14)
    assert ref.with_value("model.order", np.int64(2)).model.order == 2
    assert ref.with_value("model.order", 3.0).model.order == 3  # sweeps pass floats
    assert ref.with_value("model.damping.drum", 0.01).model.damping == params.Damping(0.01, 0.0, 0.0)
    assert ref.with_value("model.method", "okamura").model.method == "okamura"


def test_with_value_shoe_default_respects_overrides():
    brake = params.loads(section_edit("leading", "arc   = 132.0", "arc = 132.0\nE = 190e9"))
    changed = brake.with_value("shoe.E", 100e9)
    assert changed.trailing.E == 100e9
    assert changed.leading.E == 190e9  # overridden in [leading]
    both = params.reference("paper").with_value("shoe.E", 100e9)
    assert both.leading.E == both.trailing.E == 100e9
    one = params.reference("paper").with_value("trailing.E", 100e9)
    assert one.trailing.E == 100e9 and one.leading.E == 206e9


@pytest.mark.parametrize(
    "key, value, fragments",
    [
        ("lining.E", -3, ["lining.E = -3", "positive finite", "(Pa)"]),
        ("friction", float("nan"), ["model.friction = nan", "finite"]),
        ("leading.arc", 250.0, ["overlap"]),
        ("model.order", 1.5, ["model.order = 1.5 (a float)"]),
        ("model.damping.leading", 1.0, ["model.damping.leading = 1.0"]),
        ("drum.radius", 0.11, ["drum.radius cannot be changed", "drum.braking_radius"]),
        ("lining.EE", 1.0, ["unknown parameter lining.EE", "did you mean lining.E"]),
        ("model.damping", 0.1, ["unknown parameter model.damping"]),
        ("mu", 0.1, ["unknown parameter mu"]),
    ],
)
def test_with_value_rejects(key, value, fragments):
    with pytest.raises(InputError) as info:
        params.reference("paper").with_value(key, value)
    message = str(info.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_explicit_drum_has_no_wall():
    brake = params.loads(explicit_drum_text())
    assert brake.with_value("drum.radius", 0.12).drum.radius == 0.12
    with pytest.raises(InputError, match="drum.wall cannot be changed"):
        brake.with_value("drum.wall", 0.02)


def test_every_sweepable_key_round_trips():
    ref = params.reference("paper")
    explicit = params.loads(explicit_drum_text())
    assert "friction" in params.KEY_ALIASES and "lining.E" in params.SWEEPABLE_KEYS
    for key in params.SWEEPABLE_KEYS + tuple(params.KEY_ALIASES):
        brake = explicit if key in ("drum.radius", "drum.area", "drum.inertia") else ref
        value = brake.value(key)
        assert isinstance(value, (int, float)) and not isinstance(value, bool), key
        assert brake.with_value(key, value) == brake, key
        bumped = brake.with_value(key, value + 1 if key == "model.order" else value * 0.9 + 0.001)
        assert bumped != brake, key


def test_to_toml_round_trip():
    for brake in (
        params.reference("paper"),
        params.loads(explicit_drum_text()),
        params.reference("paper").with_value("leading.E", 1.5e11).with_value("model.damping.drum", 0.02),
    ):
        text = brake.to_toml()
        tomllib.loads(text)  # valid TOML
        assert params.loads(text) == brake


def _fields(brake) -> dict:
    """Every scalar field of the Brake dataclass tree by its dotted path (not through Brake.value)."""
    out = {}

    def walk(obj, prefix):
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if dataclasses.is_dataclass(v):
                walk(v, f"{prefix}{f.name}.")
            elif not f.name.startswith("_") and f.name != "source":
                out[prefix + f.name] = v

    walk(brake, "")
    return out


def test_with_value_sets_exactly_its_field_and_what_derives_from_it():
    """For every sweepable key and alias: with_value changes the dataclass field(s) that key names
    to the new value and nothing else — [shoe] keys both shoes, ``friction`` model.friction, and
    the rectangular drum's radius = braking_radius + wall/2, area = length·wall, inertia =
    length·wall³/12 (SPEC §8) follow their dimensions. Read from the dataclass fields, not
    through Brake.value (which shares with_value's key table). Fails when a key writes another
    key's field or a derived value is not recomputed."""
    ref = params.reference("paper")
    explicit = params.loads(explicit_drum_text())
    for key in params.SWEEPABLE_KEYS + tuple(params.KEY_ALIASES):
        brake = explicit if key in ("drum.radius", "drum.area", "drum.inertia") else ref
        before = _fields(brake)
        name = params.KEY_ALIASES.get(key, key)
        section, _, field = name.rpartition(".")
        new = before[name] + 1 if name == "model.order" else (
            before[f"leading.{field}"] if section == "shoe" else before[name]) * 0.9 + 0.001
        after = _fields(brake.with_value(key, new))
        want = {f"{s}.{field}": new for s in ("leading", "trailing")} if section == "shoe" else {name: new}
        d = {k: after[k] for k in ("drum.braking_radius", "drum.wall", "drum.length")}
        if name in ("drum.braking_radius", "drum.wall"):
            want["drum.radius"] = d["drum.braking_radius"] + d["drum.wall"] / 2
        if name in ("drum.wall", "drum.length"):
            want["drum.area"] = d["drum.length"] * d["drum.wall"]
            want["drum.inertia"] = d["drum.length"] * d["drum.wall"] ** 3 / 12
        changed = {k for k in before if after[k] != before[k]}
        assert changed == set(want), (key, changed)
        for k, v in want.items():
            assert after[k] == pytest.approx(v, rel=1e-14), (key, k)
