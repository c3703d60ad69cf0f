"""Input limits, plausibility warnings and bounded sweeps (issue 7, items 6, 12, 13, 14).

Each test names the hostile-tester finding it covers. The observable contract throughout: bad
input exits 2 with one stderr line naming the key (never an internal matrix, never a traceback,
no warning lines before it); a legal but implausible value prints one warning line per value.
"""

from __future__ import annotations

import json
import math
import sys
import tomllib
import tracemalloc
import warnings

import numpy as np
import pytest

from brakegen import params, sweep
from brakegen.errors import PlausibilityWarning
from conftest import assert_usage_error, paper_params


def brake_text(**changes) -> str:
    """The reference brake as a file with dotted keys changed (``leading__arc=…``), unvalidated."""
    doc = tomllib.loads(params.reference("paper").to_toml())
    for key, value in changes.items():
        section, name = key.split("__", 1)
        doc[section][name] = value
    return "".join(
        f"[{section}]\n" + "".join(f"{k} = {params._toml_value(v)}\n" for k, v in table.items())
        for section, table in doc.items()
    )


@pytest.fixture
def write(tmp_path):
    def make(name: str = "brake.toml", text: str | None = None, **changes):
        path = tmp_path / name
        path.write_text(brake_text(**changes) if text is None else text, encoding="utf-8")
        return path

    return make


def _finite_json(text: str):
    """json.loads that refuses NaN and ±Infinity (to_json never writes them)."""
    def refuse(constant):
        raise AssertionError(f"{constant} in JSON output")

    return json.loads(text, parse_constant=refuse)


# ---- item 6: every list value of a sweep axis is validated --------------------------------


@pytest.mark.parametrize("vary, fragments", [
    ("lining.E=1e9,-5,1e9", ("lining.E", "-5", "positive")),       # a fast axis: was computed
    ("friction=0,5000,1", ("friction", "5000", "1000")),            # beyond the |μ| limit
    ("leading.arc=100,400,120", ("leading.arc", "400")),            # a slow axis
])
def test_every_list_value_of_an_axis_is_validated(cli, vary, fragments):
    result = cli("sweep", "--params", paper_params(), "--vary", vary, "--orders", "2")
    assert_usage_error(result, *fragments)
    assert result.stdout == ""


# ---- item 12: refuse before allocating; stream slow axes --------------------------------


def test_count_is_checked_against_the_cap_before_any_array_exists():
    """COUNT 2e7 (160 MB of values) used to be allocated before the grid-size check."""
    tracemalloc.start()
    try:
        with pytest.raises(params.InputError, match="10000000"):
            sweep.parse_axes(["friction=0:1:20000000"])
        with pytest.raises(params.InputError, match="20000000 points"):
            sweep.parse_axes(["friction=0:1:5000", "lining.E=1e8:1e9:4000"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000, peak


def test_a_huge_count_is_one_line(cli):
    assert_usage_error(cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:1000000000"), "COUNT", "10000000")


def _peak_bytes(brake, axes) -> int:
    tracemalloc.start()
    try:
        for _ in sweep.run(brake, axes, [2]):
            pass
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_slow_axis_memory_does_not_grow_with_its_values(monkeypatch):
    """Leading slow axes are streamed: 16× the slow values, about the same peak (the old code held
    every value's matrices and OrderModels: 0.12 MB for 20 values, 1.2 MB for 320 here)."""
    monkeypatch.setattr(sweep, "SLOW_BLOCK", 4, raising=False)  # raising: also runs on the old code
    brake = params.reference("paper").with_value("model.method", "okamura")  # closed form: quick kernels
    friction = sweep.Axis("friction", np.linspace(0, 1, 3))

    def peak(n):
        return _peak_bytes(brake, [sweep.Axis("shoe.E", np.linspace(1e11, 3e11, n)), friction])

    peak(4)  # first use: imports and caches, not the sweep's own memory
    small, large = peak(20), peak(320)
    assert large < 2 * small, (small, large)


def test_streamed_and_held_slow_axes_give_identical_numbers():
    """Slow axis first (streamed) and last (held): the same points, bit for bit."""
    brake = params.reference("paper")
    arcs = sweep.Axis("leading.arc", np.array([110.0, 125.0, 140.0]))
    mu = sweep.Axis("friction", np.linspace(0, 1.2, 7))
    first = list(sweep.run(brake, [arcs, mu], [2, 5], chunk=4))
    last = list(sweep.run(brake, [mu, arcs], [2, 5], chunk=5))
    a = np.concatenate([c.growth_rate for c in first], axis=1).reshape(2, 3, 7)
    b = np.concatenate([c.growth_rate for c in last], axis=1).reshape(2, 7, 3).transpose(0, 2, 1)
    assert np.array_equal(a, b)


def test_many_held_slow_values_are_refused_with_advice(cli):
    result = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:2", "--vary", "shoe.E=1e11:2e11:10001", "--orders", "2-5")
    assert_usage_error(result, "shoe.E", "first")


def test_drum_orders_are_capped_and_checked_in_linear_time(cli, write):
    """20000 orders used to pass (after a quadratic duplicate check); 1e5 hung."""
    path = write(text=brake_text().replace("drum_orders = [2, 3, 4, 5]",
                                           f"drum_orders = {list(range(2, 20002))}"))
    assert_usage_error(cli("params", "--check", path), "model.drum_orders", "20000", "at most 100")
    path = write(model__drum_orders=[2, 5000])
    assert_usage_error(cli("params", "--check", path), "model.drum_orders", "5000", "1000")
    assert_usage_error(cli("sweep", "--params", paper_params(), "--vary", "friction=0,1", "--orders", "2-100000"), "--orders")


def test_parameter_file_size_is_capped(cli, write):
    big = write(text=brake_text() + "#" * (2 << 20) + "\n")
    assert_usage_error(cli("params", "--check", big), str(big), "1024 KiB")


def test_endless_file_is_refused_unread(cli):
    # (not run against the unfixed code: it reads /dev/zero until memory runs out)
    assert_usage_error(cli("stability", "--params", "/dev/zero"), "/dev/zero", "1024 KiB")


def test_deeply_nested_toml_is_one_line(cli, write):
    path = write(text="[model]\nx = " + "[" * 5000 + "]" * 5000 + "\n")
    assert_usage_error(cli("params", "--check", path), "nested too deeply")


# ---- item 13: plausibility warnings ---------------------------------------------------


IMPLAUSIBLE = dict(leading__arc=1.92, lining__thickness=17.5, lining__E=800, model__friction=38,
                   shoe__radius=0.12, lining__contact_radius=0.09)
EXPECTED = [  # (key as written, the range's unit, the hint)
    ("leading.arc = 1.92", "[30, 180] degrees", "radians"),
    ("lining.E = 800", "Pa", "MPa"),
    ("lining.thickness = 17.5", "m", "mm"),
    ("model.friction = 38", "[-2, 2]", "percentage"),
    ("shoe.radius = 0.12", "m", "braking radius"),
    ("lining.contact_radius = 0.09", "m", "braking radius"),
]


def _check_warnings(lines, prog):
    assert len(lines) == len(EXPECTED), lines
    for line, (value, unit, hint) in zip(lines, EXPECTED):
        assert line.startswith(f"{prog}: warning: {value} is outside the plausible range ["), line
        assert unit in line and hint in line, line


def test_params_check_warns_once_per_implausible_value(cli, write):
    path = write(**IMPLAUSIBLE)
    result = cli("params", "--check", path)
    assert result.status == 0 and result.stdout.startswith(f"{path}: OK")
    _check_warnings(result.stderr.splitlines(), "brakegen params")
    data = _finite_json(cli("params", "--check", path, "--json").stdout)
    assert len(data["warnings"]) == len(EXPECTED)
    assert all(w.startswith(v) for w, (v, _, _) in zip(data["warnings"], EXPECTED))


def test_every_command_that_loads_a_brake_warns(cli, write):
    path = write(**IMPLAUSIBLE)
    for command in (["modes"], ["stability"], ["sweep", "--vary", "friction=0,0.5", "--orders", "2"]):
        result = cli(command[0], "--params", path, *command[1:])
        assert result.status == 0, result.stderr
        _check_warnings(result.stderr.splitlines(), f"brakegen {command[0]}")


def test_sweep_warns_about_implausible_axis_ends(cli):
    result = cli("sweep", "--params", paper_params(), "--vary", "lining.E=300,3e8", "--orders", "2")
    assert result.status == 0
    (line,) = result.stderr.splitlines()
    assert line.startswith("brakegen sweep: warning: --vary lining.E: lining.E = 300.0 is outside")


def test_a_failing_command_prints_its_error_alone(cli, write):
    """Warnings only for a brake (and arguments) that passed validation."""
    path = write(**IMPLAUSIBLE, drum__E=-1.0)
    assert_usage_error(cli("params", "--check", path), "drum.E = -1.0")
    path = write(**IMPLAUSIBLE)
    assert_usage_error(cli("sweep", "--params", path, "--vary", "lining.E=1e9,-5"), "lining.E", "-5")


def test_plausibility_api():
    assert params.plausibility(params.reference("paper")) == []
    assert params.value_warning("lining.E", 3e8) is None
    assert "GPa" in params.value_warning("drum.E", 110.0)
    assert "g/cm³" in params.value_warning("shoe.rho", 7.85)
    assert "radians" in params.value_warning("trailing.arc", math.radians(132))
    assert "percentage" in params.value_warning("model.damping.drum", 0.5)
    lines = params.plausibility(params.loads(brake_text(**IMPLAUSIBLE)))
    assert [line.split(" is ")[0] for line in lines] == [value for value, _, _ in EXPECTED]


def test_load_issues_python_warnings(write):
    with pytest.warns(PlausibilityWarning) as record:
        params.load(write(**IMPLAUSIBLE))
    assert len(record) == len(EXPECTED)


# ---- item 14: values that passed validation and then crashed ----------------------------


@pytest.mark.parametrize("changes, fragments", [
    (dict(drum__wall=1e308), ("drum.wall = 1e+308", "1000", "(m)")),
    (dict(drum__rho=1e-308), ("drum.rho = 1e-308", "0.001")),
    (dict(shoe__rho=1e-308), ("shoe.rho = 1e-308",)),
    (dict(model__order=10**18), ("model.order = 1000000000000000000", "100")),
    (dict(leading__arc=1e-300), ("leading.arc = 1e-300", "0.001 degrees")),
    (dict(lining__E=1e300), ("lining.E = 1e+300",)),
    (dict(shoe__radius=1e300), ("shoe.radius = 1e+300",)),
    (dict(model__friction=1e300), ("model.friction = 1e+300", "1000")),
])
@pytest.mark.parametrize("command", ["modes", "stability"])
def test_extreme_values_are_errors_naming_the_key(cli, write, changes, fragments, command):
    assert_usage_error(cli(command, "--params", write(**changes)), *fragments)


def test_values_only_together_too_far_apart_name_keys_not_matrices(cli, write):
    """Each value within its limit, but a 1e5-tonne drum on micro-shoes: the modal masses differ
    by ~1e15 (stability used to fail with "M: the mass matrix must be invertible")."""
    path = write(shoe__radius=2.7e-5, drum__braking_radius=40.0, drum__wall=250.0, drum__length=900.0)
    for command in ("stability", "modes"):
        result = cli(command, "--params", path)
        assert_usage_error(result, "modal masses", "drum.rho/area/radius")
        assert "M:" not in result.stderr and "K0" not in result.stderr


LIMIT_CASES = [  # every positive key of the reference brake (a rectangular drum), at both limits
    (f"{section}.{key}", bound)
    for section in ("drum", "shoe", "lining")
    for key, (kind, unit) in params._SCHEMA[section].items()
    if kind == "positive" and not (section == "drum" and key in ("radius", "area", "inertia"))
    for bound in params._LIMITS[unit]
]


@pytest.mark.parametrize("key, value", LIMIT_CASES + [
    ("model.friction", params.MAX_FRICTION), ("model.friction", -params.MAX_FRICTION),
    ("leading.arc", params.MIN_ARC), ("model.order", params.MAX_SHOE_ORDER),
    ("model.drum_orders", [2, params.MAX_DRUM_ORDER]),
])
def test_every_value_at_its_limit_computes_cleanly(cli, write, key, value):
    """Each key at each limit, the others as in the reference brake: stability and modes exit 0
    with no Python warning (overflow) and finite JSON."""
    section, name = key.split(".")
    path = write(**{f"{section}__{name}": value})
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for command in (["stability", "--json", "--mu-max", "1000"], ["modes", "--json"]):
            result = cli(command[0], "--params", path, *command[1:])
            assert result.status == 0, result.stderr
            assert all(": warning: " in line for line in result.stderr.splitlines()), result.stderr
            _finite_json(result.stdout)


@pytest.mark.parametrize("argv, fragments", [
    (["stability", "--mu-max", "1e308"], ("--mu-max", "1000")),
    (["report", "--mu-max", "1e308"], ("--mu-max",)),
    (["shoe", "--E", "1e308", "--rho", "1", "--area", "1", "--inertia", "1", "--radius", "1", "--json"],
     ("--E", "1e+13")),
    (["shoe", "--arc", "1e-300", "--json"], ("--arc", "0.001")),
    (["shoe", "--orders", "1-1000000000"], ("--orders", "100")),
    (["shoe", "--orders", "1000000000000000000"], ("--orders",)),
])
def test_extreme_arguments_are_one_line_errors(cli, argv, fragments):
    assert_usage_error(cli(*argv), *fragments)


def test_cc_with_an_unbalanced_quote_falls_back_to_numpy(cli_subprocess, monkeypatch):
    monkeypatch.setenv("CC", 'gcc "-O2')
    result = cli_subprocess("sweep", "--params", paper_params(), "--vary", "friction=0,1", "--orders", "2", "--backend", "c")
    assert result.status == 0, result.stderr
    (line,) = result.stderr.splitlines()
    assert "cannot be parsed" in line and "NumPy" in line
    assert result.stdout.count("\n") == 3


def test_warnings_raised_before_an_input_error_are_not_printed(cli, monkeypatch):
    """The CLI holds every warning while a command runs: on bad input only the error line shows
    (the old code printed numpy's overflow RuntimeWarnings before "K0: entries must be finite")."""
    import brakegen.commands.modes as modes

    def run(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        warnings.warn("leading.arc = 1.92 is outside …", PlausibilityWarning)
        raise params.InputError("lining.E = -1 must be a positive finite number (Pa)")

    monkeypatch.setattr(modes, "run", run)
    # print warnings as a plain interpreter would (pytest records them otherwise)
    monkeypatch.setattr(warnings, "showwarning", lambda m, c, f, n, file=None, line=None:
                        sys.stderr.write(warnings.formatwarning(m, c, f, n)))
    warnings.simplefilter("always")
    assert_usage_error(cli("modes", "--params", paper_params()), "brakegen modes: error: lining.E = -1")
