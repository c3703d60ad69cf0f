"""brakegen.plots: the figures are valid PNGs of the stated size, and what they draw is right.

References are independent of the plotting code: closed-form eigenvalues of a 2-DOF
circulatory system (for branch tracking), analytically known stability boundaries (for the
σ = 0 contour), and the exaggeration rule "largest displacement = 15 % of the drum radius"
checked on the drawn coordinates of a cos 2φ ring mode.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import paper_params
from matplotlib.figure import Figure  # a declared dependency: missing it is a failure, not a skip
from matplotlib.image import imread

from brakegen import plots
from brakegen.errors import InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path, width_in, height_in):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    image = imread(path)
    assert image.shape[:2] == (round(height_in * plots.DPI), round(width_in * plots.DPI))
    # not a blank canvas: something was drawn
    assert np.ptp(image[..., :3]) > 0.5


def only_file(directory):
    return sorted(p.name for p in directory.iterdir())


# --------------------------------------------------------------------------------------------
# the canonical toy: 2-DOF circulatory system with a closed-form flutter threshold
#   M = I, K(μ) = [[k1, μc], [−μc, k2]] (+ equal damping 2ζω0 I):
#   ω² = (k1+k2)/2 ± sqrt(((k1−k2)/2)² − μ²c²)  (undamped)  -> merges at μ_c = |k1−k2|/(2c)

K1, K2, COUPLING = (2 * np.pi * 900.0) ** 2, (2 * np.pi * 960.0) ** 2, 0.5 * (2 * np.pi * 930.0) ** 2
MU_C = abs(K1 - K2) / (2 * COUPLING)


def toy_eigenvalues(mu):
    """Closed form: s with Im s > 0 for each μ, columns (+σ branch, −σ branch) after merging."""
    mean, half = (K1 + K2) / 2, (K1 - K2) / 2
    root = np.sqrt((half**2 - (mu * COUPLING) ** 2).astype(complex))
    lam = np.stack([mean + root, mean - root], axis=-1)  # ω², complex past μ_c
    s = 1j * np.sqrt(lam)  # principal sqrt: Im s > 0
    return s


def frequency_sorted(s, rng):
    """Shuffle merged pairs the way a sort by frequency does (equal frequencies: random order)."""
    f = s.imag / (2 * np.pi)
    g = s.real.copy()
    order = np.argsort(f + 1e-9 * rng.standard_normal(f.shape), axis=1)
    return np.take_along_axis(f, order, axis=1), np.take_along_axis(g, order, axis=1)


def test_track_branches_follows_the_closed_form_branches():
    mu = np.linspace(0.0, 3 * MU_C, 181)
    s = toy_eigenvalues(mu)
    rng = np.random.default_rng(1)
    freq, growth = frequency_sorted(s, rng)
    # the sorted input really zigzags past the merge (otherwise this test proves nothing)
    merged = mu > MU_C * 1.01
    assert np.any(np.diff(np.sign(growth[merged, 0])) != 0)
    order = plots.track_branches(mu, freq, growth)
    tracked = np.take_along_axis(growth, order, axis=1)
    # after tracking each column keeps one sign of σ past the merge, and equals ±|σ| closed form
    sigma = np.abs(s.real[merged, 0])
    signs = np.sign(tracked[merged])
    assert np.all(signs == signs[0])
    np.testing.assert_allclose(np.abs(tracked[merged]), np.stack([sigma, sigma], axis=1), rtol=1e-9)
    # before the merge the columns stay in their first-row identity (lower, upper frequency)
    ftracked = np.take_along_axis(freq, order, axis=1)
    before = mu < MU_C * 0.99
    assert np.all(ftracked[before, 0] < ftracked[before, 1])


def test_mode_coupling_png_and_drawn_data(tmp_path):
    mu = np.linspace(0.0, 2 * MU_C, 101)
    s = toy_eigenvalues(mu)
    freq, growth = frequency_sorted(s, np.random.default_rng(2))
    out = plots.mode_coupling(tmp_path / "mc.png", mu, freq, growth, drum_order=2, mu_critical=MU_C,
                              labels=["drum 1", "drum 2"], title="toy")
    assert out == tmp_path / "mc.png"
    assert_png(out, 7.0, 5.0)
    assert only_file(tmp_path) == ["mc.png"]

    data = plots._check_dataset(0, dict(mu=mu, frequency_hz=freq, growth_rate=growth, mu_critical=MU_C))
    fig = plots._mode_coupling_figure([data], None, plots.GROWTH_TOL)
    ax_f, ax_g = fig.axes
    # the red overlay marks exactly the points the closed form calls unstable (σ > tol)
    red = [line for line in ax_g.lines if (line.get_gid() or "").startswith("unstable:")]
    assert len(red) == 1  # tracking puts the whole unstable part on one branch
    drawn = np.isfinite(red[0].get_ydata())
    np.testing.assert_array_equal(drawn, np.abs(s.real[:, 0]) > plots.GROWTH_TOL)
    np.testing.assert_allclose(red[0].get_ydata()[drawn], np.abs(s.real[drawn, 0]), rtol=1e-9)
    (vline,) = [line for line in ax_g.lines if line.get_gid() == "mu-critical"]
    assert vline.get_xdata()[0] == pytest.approx(MU_C)


def test_a_long_legend_stays_inside_the_figure():
    """A Ritz diagram names 17 branches by content ("shoes rigid, drum S=0 (breathing) + S=2"…):
    the legend under it, rendered, lies within the figure's width (it ran off both sides)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    mu = np.linspace(0.0, 0.6, 31)
    k = 17
    freq = 1000.0 * (1 + np.arange(k))[None, :] + 0 * mu[:, None]
    growth = np.zeros_like(freq)
    names = [f"shoes rigid, drum S={j} (breathing) + S={j + 2}" for j in range(k)]
    data = plots._check_dataset(0, dict(mu=mu, frequency_hz=freq, growth_rate=growth, mu_critical=0.3,
                                        labels=names))
    with plots._style():  # as plots.mode_coupling draws it
        fig = plots._mode_coupling_figure([data], "t", plots.GROWTH_TOL, mu_configured=0.4)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
    (legend,) = fig.legends
    box = legend.get_window_extent(canvas.get_renderer())
    assert len(legend.get_texts()) == k + 2  # every branch, the onset and the configured μ
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (box, fig.bbox)


def test_mode_coupling_grid_one_column_per_order(tmp_path):
    mu = np.linspace(0.0, 1.0, 41)
    s = toy_eigenvalues(mu)
    sets = [dict(mu=mu, frequency_hz=s.imag / (2 * np.pi), growth_rate=s.real, drum_order=order,
                 mu_critical=MU_C if order == 2 else float("nan")) for order in (2, 3, 4)]
    out = plots.mode_coupling_grid(tmp_path / "grid.png", sets, title="three orders")
    assert_png(out, 3 * 3.3, 5.0)
    # four orders wrap into 2 × 2 diagrams (readable at page width), five into 3 + 2
    out = plots.mode_coupling_grid(tmp_path / "grid4.png", sets + [dict(sets[0], drum_order=5)])
    assert_png(out, 7.0, 2 * 4.6)
    out = plots.mode_coupling_grid(tmp_path / "grid5.png", sets + sets[:2])
    assert_png(out, 3 * 3.3, 2 * 4.6)


def test_mode_coupling_all_stable_and_nan(tmp_path):
    mu = np.linspace(0.0, 0.5 * MU_C, 30)
    s = toy_eigenvalues(mu)
    freq, growth = s.imag / (2 * np.pi), s.real + 1e-12  # undamped round-off, not flutter
    freq[3, 1] = growth[3, 1] = np.nan
    out = plots.mode_coupling(tmp_path / "stable.png", mu, freq, growth)
    assert_png(out, 7.0, 5.0)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(growth_rate=np.zeros((10, 3))), "growth_rate"),
        (dict(frequency_hz=np.zeros((9, 2))), "frequency_hz"),
        (dict(mu=np.zeros((10, 1))), "mu"),
        (dict(labels=["a"]), "labels"),
        (dict(drum_order=1), "drum_order"),
        (dict(tol=-1.0), "tol"),
    ],
)
def test_mode_coupling_bad_input(tmp_path, kwargs, fragment):
    args = dict(mu=np.linspace(0, 1, 10), frequency_hz=np.ones((10, 2)), growth_rate=np.zeros((10, 2)))
    args.update(kwargs)
    target = tmp_path / "bad.png"
    with pytest.raises(InputError) as info:
        plots.mode_coupling(target, args.pop("mu"), args.pop("frequency_hz"), args.pop("growth_rate"), **args)
    message = str(info.value)
    assert message.startswith(fragment) and "\n" not in message
    assert only_file(tmp_path) == []


def test_mode_coupling_grid_rejects_unknown_key(tmp_path):
    with pytest.raises(InputError, match=r"datasets\[0\]: unknown key 'freq'"):
        plots.mode_coupling_grid(tmp_path / "x.png", [dict(mu=[0, 1], freq=[1, 2], growth_rate=[0, 0])])


# --------------------------------------------------------------------------------------------
# stability map


def boundary_points(lines):
    assert lines, "expected a boundary"
    return np.concatenate(lines)


def test_boundary_of_a_linear_field_is_exact():
    # σ = 40 (y − 0.2 − 0.5 x): stable below the line y = 0.2 + 0.5 x, with damping (σ < 0)
    x = np.linspace(0.0, 1.0, 23)
    y = np.linspace(0.0, 1.0, 31)
    growth = 40.0 * (y[:, None] - 0.2 - 0.5 * x[None, :])
    points = boundary_points(plots.stability_boundary(x, y, growth, tol=0.0))
    np.testing.assert_allclose(points[:, 1], 0.2 + 0.5 * points[:, 0], atol=1e-12)
    # it spans the whole x range (one unbroken line)
    assert points[:, 0].min() == pytest.approx(0.0) and points[:, 0].max() == pytest.approx(1.0)
    # a sweep given STOP → START is the same map
    flipped = plots.stability_boundary(x[::-1], y[::-1], growth[::-1, ::-1], tol=0.0)
    np.testing.assert_allclose(np.concatenate(flipped), points, atol=1e-15)


def test_boundary_of_a_curved_field_within_interpolation_error():
    # boundary y = g(x) = 0.45 + 0.25 sin(3x); σ = y − g(x) is linear in y, so vertices on
    # vertical grid edges are exact and those on horizontal edges err by at most h²·max|g''|/8
    x = np.linspace(0.0, 2.0, 81)
    y = np.linspace(0.0, 1.0, 61)
    g = 0.45 + 0.25 * np.sin(3 * x)
    growth = y[:, None] - g[None, :]
    points = boundary_points(plots.stability_boundary(x, y, growth, tol=0.0))
    h = x[1] - x[0]
    error = points[:, 1] - (0.45 + 0.25 * np.sin(3 * points[:, 0]))
    # chord error of g over one cell: |g_lin − g| ≤ h²·max|g''|/8, max|g''| = 0.25·9
    assert np.max(np.abs(error)) <= h**2 * 0.25 * 9 / 8 + 1e-12


def test_boundary_of_an_undamped_field_is_exact():
    # undamped flutter: σ = 0 exactly on the stable side and 150 √(μ − μ_c(x)) past it; σ² is
    # linear in (x, μ), so the σ²-extrapolated contour lands on μ_c(x) to round-off
    x = np.linspace(1e8, 1e9, 37)
    mu = np.linspace(0.0, 1.0, 51)
    mu_c = 0.2 + 0.5 * (x - 1e8) / 9e8
    growth = 150.0 * np.sqrt(np.clip(mu[:, None] - mu_c[None, :], 0.0, None))
    growth[growth == 0] = 3e-12 * np.random.default_rng(0).standard_normal(np.count_nonzero(growth == 0))
    points = boundary_points(plots.stability_boundary(x, mu, growth))
    np.testing.assert_allclose(points[:, 1], 0.2 + 0.5 * (points[:, 0] - 1e8) / 9e8, atol=1e-9)
    assert points[:, 0].min() == pytest.approx(1e8) and points[:, 0].max() == pytest.approx(1e9)


def test_boundary_of_a_curved_undamped_field_within_interpolation_error():
    # μ_c(x) = 0.45 + 0.25 sin 3x, σ = √(μ − μ_c): σ² is linear in μ (extrapolation along μ is
    # exact) but not in x: extrapolating along x errs by ≤ h²·max|μ_c''| and interpolating by
    # the chord error h²·max|μ_c''|/8, with max|μ_c''| = 0.25·9 and ∂σ²/∂μ = 1
    x = np.linspace(0.0, 2.0, 81)
    mu = np.linspace(0.0, 1.0, 61)
    mu_c = 0.45 + 0.25 * np.sin(3 * x)
    growth = np.sqrt(np.clip(mu[:, None] - mu_c[None, :], 0.0, None))
    points = boundary_points(plots.stability_boundary(x, mu, growth))
    error = points[:, 1] - (0.45 + 0.25 * np.sin(3 * points[:, 0]))
    h = x[1] - x[0]
    assert np.max(np.abs(error)) <= h**2 * 0.25 * 9 * (1 + 1 / 8)
    # versus interpolating σ itself, which sits up to a whole μ cell low: the test can tell
    assert np.max(np.abs(error)) < 0.1 * (mu[1] - mu[0])


def test_stability_map_png_draws_the_boundary(tmp_path):
    x = np.linspace(0.0, 1.0, 23)
    y = np.linspace(0.0, 1.0, 31)
    growth = 40.0 * (y[:, None] - 0.2 - 0.5 * x[None, :])
    out = plots.stability_map(tmp_path / "map.png", x, y, growth, xlabel="x (-)", ylabel="friction μ",
                              mu_critical_curve=(x, 0.2 + 0.5 * x), title="linear")
    assert_png(out, 7.0, 4.8)
    fig = plots._stability_map_figure(x, y, growth, "x", "y", (x, 0.2 + 0.5 * x), None, False, False, 0.0)
    drawn = [line for line in fig.axes[0].lines if line.get_gid() == "stability-boundary"]
    points = np.concatenate([line.get_xydata() for line in drawn])
    np.testing.assert_allclose(points[:, 1], 0.2 + 0.5 * points[:, 0], atol=1e-12)
    assert len(fig.axes) == 2  # the map and its colour bar


def test_stability_map_log_axes(tmp_path):
    # boundary straight in log10(x): μ_c = 0.1 + 0.2·log10(x/1e7); contouring in the plotted
    # (log) coordinate keeps it exact
    x = np.geomspace(1e7, 1e10, 40)
    y = np.linspace(0.0, 1.0, 41)
    growth = 10.0 * (y[:, None] - 0.1 - 0.2 * np.log10(x[None, :] / 1e7))
    points = boundary_points(plots.stability_boundary(x, y, growth, tol=0.0, log_x=True))
    np.testing.assert_allclose(points[:, 1], 0.1 + 0.2 * np.log10(points[:, 0] / 1e7), atol=1e-10)
    out = plots.stability_map(tmp_path / "log.png", x, y, growth, xlabel="E_l (Pa)", ylabel="μ", log_x=True)
    assert_png(out, 7.0, 4.8)


def test_stability_map_cells_of_a_positive_axis_stay_positive():
    # a two-value modulus axis (1e8, 1e9 Pa): the cells are halfway between the nodes and the
    # outer ones as wide as their inner halves — but not past 0 (by hand: 0, 5.5e8, 1.45e9)
    x = np.array([1e8, 1e9])
    y = np.array([-3.0, -1.0])
    growth = np.array([[1.0, -1.0], [-1.0, 1.0]])
    fig = plots._stability_map_figure(x, y, growth, "E", "μ", None, None, False, False, 0.0)
    mesh = next(c for c in fig.axes[0].collections if hasattr(c, "get_coordinates"))
    corners = mesh.get_coordinates()
    np.testing.assert_allclose(np.unique(corners[..., 0]), [0.0, 5.5e8, 1.45e9], rtol=1e-15)
    np.testing.assert_allclose(np.unique(corners[..., 1]), [-4.0, -2.0, 0.0], rtol=1e-15)
    # an axis through 0 keeps its outer halves: −2 … 2
    fig = plots._stability_map_figure(np.array([-1.0, 1.0]), y, growth, "x", "μ", None, None, False, False, 0.0)
    mesh = next(c for c in fig.axes[0].collections if hasattr(c, "get_coordinates"))
    np.testing.assert_allclose(np.unique(mesh.get_coordinates()[..., 0]), [-2.0, 0.0, 2.0], rtol=1e-15)


def test_stability_map_all_stable_draws_no_contour(tmp_path):
    x = np.linspace(0, 1, 10)
    y = np.linspace(0, 1, 12)
    growth = np.full((12, 10), 1e-11)  # undamped and stable: σ is round-off
    assert plots.stability_boundary(x, y, growth) == []
    out = plots.stability_map(tmp_path / "stable.png", x, y, growth, xlabel="x", ylabel="y")
    assert_png(out, 7.0, 4.8)
    fig = plots._stability_map_figure(x, y, growth, "x", "y", None, None, False, False, plots.GROWTH_TOL)
    assert [line for line in fig.axes[0].lines if line.get_gid() == "stability-boundary"] == []
    assert len(fig.axes) == 1  # no colour bar without unstable cells


def test_stability_map_nan_values(tmp_path):
    x = np.linspace(0.0, 1.0, 23)
    y = np.linspace(0.0, 1.0, 31)
    growth = 40.0 * (y[:, None] - 0.2 - 0.5 * x[None, :])
    growth[:, 10:13] = np.nan  # a band of failed points
    points = boundary_points(plots.stability_boundary(x, y, growth, tol=0.0))
    assert not np.any((points[:, 0] > x[9]) & (points[:, 0] < x[13]))  # the line stops at NaN
    np.testing.assert_allclose(points[:, 1], 0.2 + 0.5 * points[:, 0], atol=1e-12)
    assert_png(plots.stability_map(tmp_path / "nan.png", x, y, growth, xlabel="x", ylabel="y"), 7.0, 4.8)
    everything_nan = np.full_like(growth, np.nan)
    assert plots.stability_boundary(x, y, everything_nan) == []
    assert_png(plots.stability_map(tmp_path / "nan2.png", x, y, everything_nan, xlabel="x", ylabel="y"), 7.0, 4.8)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(growth=np.zeros((5, 4))), "growth"),  # transposed: (len(x), len(y))
        (dict(x=[0.0, 1.0, 1.0, 2.0, 3.0]), "x"),  # not strictly monotonic
        (dict(y=[1.0]), "y"),
        (dict(x=np.linspace(-1, 1, 5), log_x=True), "x"),
        (dict(mu_critical_curve=([0, 1], [0, 1, 2])), "mu_critical_curve"),
        (dict(growth=np.full((4, 5), np.inf)), "growth"),
    ],
)
def test_stability_map_bad_input(tmp_path, kwargs, fragment):
    args = dict(x=np.linspace(0, 1, 5), y=np.linspace(0, 1, 4), growth=np.zeros((4, 5)))
    args.update(kwargs)
    with pytest.raises(InputError) as info:
        plots.stability_map(tmp_path / "bad.png", args.pop("x"), args.pop("y"), args.pop("growth"),
                            xlabel="x", ylabel="y", **args)
    message = str(info.value)
    assert message.startswith(fragment) and "\n" not in message
    assert only_file(tmp_path) == []


# --------------------------------------------------------------------------------------------
# mode-shape pair

DRUM_RADIUS = 0.112
SHOE_RADIUS = 0.0853


def ring_pair(order=2, amplitude=1e-6, second=1.0, points=360):
    """The drum field of SPEC §3 for (q_d1, q_d2) = (1, 0) and (0, second), and shoes following."""
    phi = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
    q = [(1.0, 0.0), (0.0, second)]
    u = amplitude * np.array([np.sin(order * phi) * a - np.cos(order * phi) * b for a, b in q])
    v = amplitude * np.array([(np.cos(order * phi) * a + np.sin(order * phi) * b) / order for a, b in q])
    shoes = []
    for name, start in (("leading", 0.0), ("trailing", np.pi)):
        sp = np.linspace(start, start + np.radians(132.0), 67)
        su = 0.7 * amplitude * np.array([np.sin(order * sp) * a - np.cos(order * sp) * b for a, b in q])
        sv = 0.7 * amplitude * np.array([(np.cos(order * sp) * a + np.sin(order * sp) * b) / order for a, b in q])
        shoes.append(dict(name=name, phi=sp, radius=SHOE_RADIUS, u=su, v=sv))
    return dict(phi=phi, u=u, v=v), shoes


def drawn(fig, panel, gid):
    (line,) = [line for line in fig.axes[panel].lines if line.get_gid() == gid]
    return line.get_xydata()


def test_mode_shape_auto_scale_gives_fifteen_percent(tmp_path):
    drum, shoes = ring_pair()
    scale = plots.displacement_scale(DRUM_RADIUS, drum, shoes)
    # the largest |(u, v)| is the drum's radial amplitude (at sin 2φ = ±1, where v = 0)
    assert scale == pytest.approx(0.15 * DRUM_RADIUS / 1e-6, rel=1e-12)
    out = plots.mode_shape_pair(tmp_path / "pair.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes,
                                frequency_hz=938.8)
    assert_png(out, 7.0, 4.0)
    assert only_file(tmp_path) == ["pair.png"]

    radius, ring, checked = plots._check_shapes(DRUM_RADIUS, drum, shoes)
    fig = plots._mode_shape_figure(radius, ring, checked, np.array([938.8, 938.8]), None, scale, ("a", "b"))
    for panel in (0, 1):
        xy = drawn(fig, panel, "drum")
        deviation = np.hypot(xy[:, 0], xy[:, 1]) - DRUM_RADIUS
        assert np.max(np.abs(deviation)) == pytest.approx(0.15 * DRUM_RADIUS, rel=1e-12)
        assert np.allclose(xy[0], xy[-1])  # the ring is closed
    # φ = 0 in panel (a): u = 0, v = amplitude/2 -> on the circle, moved along it by s·v/r
    xy = drawn(fig, 0, "drum")
    assert math.atan2(xy[0, 1], xy[0, 0]) == pytest.approx(scale * 0.5e-6 / DRUM_RADIUS, rel=1e-12)
    assert math.hypot(*xy[0]) == pytest.approx(DRUM_RADIUS, rel=1e-14)
    # shoes: same scale, so their 0.7 amplitude stays 0.7 of the drum's
    xy = drawn(fig, 0, "shoe:leading")
    deviation = np.hypot(xy[:, 0], xy[:, 1]) - SHOE_RADIUS
    assert np.max(np.abs(deviation)) == pytest.approx(0.7 * 0.15 * DRUM_RADIUS, rel=1e-3)


def test_mode_shape_same_scale_for_both_panels_and_explicit_scale(tmp_path):
    drum, shoes = ring_pair(second=0.25)  # panel (b) has a quarter of the amplitude
    radius, ring, checked = plots._check_shapes(DRUM_RADIUS, drum, shoes)
    fig = plots._mode_shape_figure(radius, ring, checked, np.array([930.0, 941.0]), None, 2000.0, ("a", "b"))
    dev = [np.max(np.abs(np.hypot(*drawn(fig, p, "drum").T) - DRUM_RADIUS)) for p in (0, 1)]
    assert dev[0] == pytest.approx(2000.0 * 1e-6, rel=1e-12)
    assert dev[1] == pytest.approx(0.25 * dev[0], rel=1e-12)
    out = plots.mode_shape_pair(tmp_path / "split.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes,
                                frequency_hz=[930.0, 941.0], scale=2000.0, title="split doublet")
    assert_png(out, 7.0, 4.0)


@pytest.mark.parametrize(
    "change, fragment",
    [
        (lambda d, s: d.update(u=d["u"][:, :-1]), "drum.u"),
        (lambda d, s: d.update(v=d["v"][0]), "drum.v"),
        (lambda d, s: s[1].update(v=s[1]["v"][:, :10]), "shoes[1].v"),
        (lambda d, s: s[0].update(radius=-1.0), "shoes[0].radius"),
        (lambda d, s: s[0].pop("name"), "shoes[0].name"),
        (lambda d, s: s[0].update(U=1.0), "shoes[0]"),
        (lambda d, s: d["u"].__setitem__((0, 3), np.nan), "drum.u"),
    ],
)
def test_mode_shape_bad_input(tmp_path, change, fragment):
    drum, shoes = ring_pair()
    change(drum, shoes)
    with pytest.raises(InputError) as info:
        plots.mode_shape_pair(tmp_path / "bad.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes,
                              frequency_hz=900.0)
    message = str(info.value)
    assert message.startswith(fragment) and "\n" not in message
    assert only_file(tmp_path) == []


def test_mode_shape_bad_frequency_and_radius(tmp_path):
    drum, shoes = ring_pair()
    with pytest.raises(InputError, match="^frequency_hz"):
        plots.mode_shape_pair(tmp_path / "b.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes,
                              frequency_hz=[1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="^drum_radius"):
        plots.mode_shape_pair(tmp_path / "b.png", drum_radius=0.0, drum=drum, shoes=shoes, frequency_hz=1.0)


@pytest.mark.parametrize("scale", [-0.1, float("nan"), float("inf"), "big"])
def test_mode_shape_bad_scale(tmp_path, scale):
    drum, shoes = ring_pair()
    with pytest.raises(InputError, match=r"^scale: expected a finite number >= 0") as info:
        plots.mode_shape_pair(tmp_path / "b.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes,
                              frequency_hz=900.0, scale=scale)
    assert "\n" not in str(info.value)
    assert only_file(tmp_path) == []


# --------------------------------------------------------------------------------------------
# writing: atomic, old file untouched on failure


def test_failed_rendering_leaves_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "map.png"
    target.write_bytes(b"old figure")

    def broken(self, *args, **kwargs):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(Figure, "savefig", broken)
    x = y = np.linspace(0, 1, 5)
    with pytest.raises(RuntimeError, match="renderer failed"):
        plots.stability_map(target, x, y, np.zeros((5, 5)), xlabel="x", ylabel="y")
    assert target.read_bytes() == b"old figure"
    assert only_file(tmp_path) == ["map.png"]


def test_bad_input_leaves_the_old_file_and_overwrite_replaces_it(tmp_path):
    target = tmp_path / "mc.png"
    target.write_bytes(b"old figure")
    with pytest.raises(InputError):
        plots.mode_coupling(target, [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0], [0.0]])
    assert target.read_bytes() == b"old figure"
    plots.mode_coupling(target, [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
    assert target.read_bytes()[:8] == PNG_SIGNATURE
    assert only_file(tmp_path) == ["mc.png"]


def test_missing_folder_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="^path: folder"):
        plots.mode_coupling(tmp_path / "nowhere" / "mc.png", [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
    assert not (tmp_path / "nowhere").exists()


def test_png_carries_no_software_stamp(tmp_path):
    out = plots.mode_coupling(tmp_path / "mc.png", [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
    data = out.read_bytes()
    assert b"Software" not in data and b"matplotlib" not in data.lower()
    again = plots.mode_coupling(tmp_path / "mc2.png", [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
    assert again.read_bytes() == data  # same input, same bytes
    assert os.path.getsize(out) > 1000


# --------------------------------------------------------------------------------------------
# 1-D sweeps


def test_stability_crossings_of_known_curves():
    x = np.linspace(0.0, 1.0, 41)
    # damped: σ = 50 (x − 0.3137) crosses once, exactly where the line does
    np.testing.assert_allclose(plots.stability_crossings(x, 50.0 * (x - 0.3137), tol=0.0), [0.3137], atol=1e-14)
    # a stable window between two unstable ones: σ = (x − 0.2)(x − 0.7), roots 0.2 and 0.7 on the grid
    np.testing.assert_allclose(plots.stability_crossings(x, (x - 0.2) * (x - 0.7), tol=0.0), [0.2, 0.7], atol=1e-12)
    # undamped onset σ = 7 √(x − 0.31): σ² is linear, so the crossing is exact
    (c,) = plots.stability_crossings(x, 7.0 * np.sqrt(np.clip(x - 0.31, 0.0, None)))
    assert c == pytest.approx(0.31, abs=1e-12)
    # a merge then a split (σ ∝ √ on both sides of an unstable window 0.31 … 0.77)
    window = np.sqrt(np.clip((x - 0.31) * (0.77 - x), 0.0, None))
    np.testing.assert_allclose(plots.stability_crossings(x, window), [0.31, 0.77], atol=5e-3)  # a cell is 0.025
    assert plots.stability_crossings(x, np.zeros_like(x)).size == 0


def test_growth_curve_png_and_bad_input(tmp_path):
    x = np.linspace(0.0, 1.0, 101)
    growth = np.stack([150 * np.sqrt(np.clip(x - 0.32, 0, None)), np.where(x > 0.6, 80 * (x - 0.6), -2.0)], 1)
    out = plots.growth_curve(tmp_path / "curve.png", x, growth, xlabel="friction coefficient μ",
                             labels=["S = 2", "S = 3"])
    assert_png(out, 7.0, 4.0)
    assert_png(plots.growth_curve(tmp_path / "one.png", x[::-1], growth[::-1, 0], xlabel="μ"), 7.0, 4.0)
    assert_png(plots.growth_curve(tmp_path / "flat.png", x, np.zeros_like(x), xlabel="μ"), 7.0, 4.0)
    with pytest.raises(InputError, match="^growth: expected shape"):
        plots.growth_curve(tmp_path / "bad.png", x, growth[:-1], xlabel="μ")
    with pytest.raises(InputError, match="^labels"):
        plots.growth_curve(tmp_path / "bad.png", x, growth, xlabel="μ", labels=["only one"])
    assert not (tmp_path / "bad.png").exists()


def test_mode_coupling_focuses_on_the_merging_pair():
    # the toy's pair (900–960 Hz) plus a far branch at 4000 Hz that never couples
    mu = np.linspace(0.0, 2 * MU_C, 81)
    s = toy_eigenvalues(mu)
    freq = np.column_stack([s.imag / (2 * np.pi), np.full(mu.size, 4000.0)])
    growth = np.column_stack([s.real, np.zeros(mu.size)])
    data = plots._check_dataset(0, dict(mu=mu, frequency_hz=freq, growth_rate=growth))
    pair = freq[:, :2]
    for focus, zoomed in ((None, True), (True, True), (False, False)):
        fig = plots._mode_coupling_figure([data], None, plots.GROWTH_TOL, focus)
        low, high = fig.axes[0].get_ylim()
        assert low < pair.min() and high > pair.max()  # the whole pair is always in view
        assert (high < 4000.0) == zoomed
        assert ("off scale: 1 branch at 4000 Hz" in fig.axes[0].get_title()) == zoomed


def test_mode_shape_panels_name_their_frequency():
    drum, shoes = ring_pair()
    radius, ring, checked = plots._check_shapes(DRUM_RADIUS, drum, shoes)
    for freqs in ([938.8, 938.8], [930.04, 941.0]):
        fig = plots._mode_shape_figure(radius, ring, checked, np.array(freqs), "my title", 1.0, ("(a)", "(b)"))
        assert [ax.get_title() for ax in fig.axes[:2]] == [f"(a)  f = {freqs[0]:.1f} Hz", f"(b)  f = {freqs[1]:.1f} Hz"]
        labels = [t.get_text() for t in fig.axes[0].texts]
        assert labels == ["leading", "trailing"]


# --------------------------------------------------------------------------------------------
# formats: the extension decides (issue 7 item 15)

MAGIC = {"png": (PNG_SIGNATURE,), "pdf": (b"%PDF",), "svg": (b"<?xml", b"<svg")}


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_figure_written_in_the_format_its_extension_names(tmp_path, fmt):
    for name in (f"mc.{fmt}", f"MC.{fmt.upper()}"):
        out = plots.mode_coupling(tmp_path / name, [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
        assert out.read_bytes().startswith(MAGIC[fmt]), out.read_bytes()[:16]
    again = plots.mode_coupling(tmp_path / f"again.{fmt}", [0.0, 1.0], [[1.0], [2.0]], [[0.0], [0.0]])
    assert again.read_bytes() == (tmp_path / f"mc.{fmt}").read_bytes()  # no date or version stamp


@pytest.mark.parametrize("name", ["map.jpg", "map", "map.png.txt"])
def test_other_extensions_are_refused_before_drawing(tmp_path, name):
    with pytest.raises(InputError) as info:
        plots.stability_map(tmp_path / name, [0, 1], [0, 1], np.zeros((2, 2)), xlabel="x", ylabel="y")
    message = str(info.value)
    assert "\n" not in message and name in message and ".png, .svg, .pdf" in message
    assert only_file(tmp_path) == []


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_sweep_plot_format_follows_the_extension(cli, tmp_path, fmt):
    out = tmp_path / f"curve.{fmt}"
    result = cli("sweep", "--params", paper_params(), "--vary", "lining.E=1e8,5e8", "--orders", "2", "--out", tmp_path / "g.csv", "--plot", out)
    assert result.status == 0, result.stderr
    assert out.read_bytes().startswith(MAGIC[fmt])


def test_sweep_refuses_an_unknown_plot_format_before_any_work(cli, tmp_path):
    from conftest import assert_usage_error

    result = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:3", "--out", tmp_path / "g.csv", "--plot", tmp_path / "map.gif")
    assert_usage_error(result, "--plot", "map.gif", ".png, .svg, .pdf")
    assert only_file(tmp_path) == []


# --------------------------------------------------------------------------------------------
# what the figures say (issue 7 item 17): checked on the Figure objects as written


@pytest.fixture
def captured(monkeypatch):
    """Every Figure a plotting function writes, in order (the file is still written)."""
    figures = []
    real = plots._write_figure

    def capture(fig, path):
        figures.append(fig)
        return real(fig, path)

    monkeypatch.setattr(plots, "_write_figure", capture)
    return figures


def legend_texts(fig):
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for legend in legends for t in legend.get_texts()]


def gid_lines(ax, gid):
    return [line for line in ax.lines if line.get_gid() == gid]


@pytest.mark.parametrize("vary, xlabel, ylabel, xscale, yscale", [
    (["friction=0:1:5", "lining.E=1e8:1e9:5:log"], "friction coefficient μ", "lining modulus lining.E (Pa)", "linear", "log"),
    (["lining.E=1e8:1e9:9:log"], "lining modulus lining.E (Pa)", "largest growth rate σ (1/s)", "log", "linear"),
    (["leading.arc=110,130,150"], "leading shoe opening angle leading.arc (deg)", "σ (1/s)", "linear", "linear"),
    (["drum.rho=7000:7400:3", "lining.thickness=0.004:0.006:3"], "drum density drum.rho (kg/m³)",
     "lining thickness lining.thickness (m)", "linear", "linear"),
])
def test_sweep_axes_are_named_with_units_and_log_axes_drawn_log(cli, tmp_path, captured, vary, xlabel, ylabel,
                                                                xscale, yscale):
    args = [a for v in vary for a in ("--vary", v)]
    result = cli("sweep", "--params", paper_params(), *args, "--orders", "2,5", "--out", tmp_path / "g.csv", "--plot", tmp_path / "p.png")
    assert result.status == 0, result.stderr
    ax = captured[-1].axes[0]
    assert xlabel in ax.get_xlabel() and ylabel in ax.get_ylabel()
    assert (ax.get_xscale(), ax.get_yscale()) == (xscale, yscale)


def span_extent(patch):
    xs = patch.get_path().transformed(patch.get_patch_transform()).vertices[:, 0]
    return float(xs.min()), float(xs.max())


def test_growth_curve_shades_only_where_unstable_and_marks_the_configured_value(tmp_path, captured):
    # two damped curves; unstable where either is: σ_a > 0 for x < 0.2, σ_b > 0 for x > 0.7
    x = np.linspace(0.0, 1.0, 41)
    growth = np.stack([50 * (0.2 - x), 80 * (x - 0.7)], 1)
    plots.growth_curve(tmp_path / "c.png", x, growth, xlabel="lining modulus lining.E (Pa)", labels=["S = 2", "S = 5"],
                       marker=(0.45, "configured lining.E = 0.45"))
    ax = captured[-1].axes[0]
    spans = sorted(span_extent(p) for p in ax.patches if p.get_gid() == "unstable-span")
    np.testing.assert_allclose(spans, [(0.0, 0.2), (0.7, 1.0)], atol=1e-7)  # σ = tol = 1e-6 edges
    (line,) = gid_lines(ax, "configured")
    assert list(line.get_xdata()) == [0.45, 0.45]
    assert "configured lining.E = 0.45" in legend_texts(captured[-1])
    # all stable: nothing shaded
    plots.growth_curve(tmp_path / "s.png", x, -np.ones_like(x), xlabel="x (m)")
    assert [p for p in captured[-1].axes[0].patches if p.get_gid() == "unstable-span"] == []
    np.testing.assert_allclose(plots.unstable_intervals(x, (x - 0.2) * (x - 0.7), tol=0.0), [(0.0, 0.2), (0.7, 1.0)],
                               atol=1e-12)


def test_mode_coupling_marks_the_configured_mu(tmp_path, captured):
    mu = np.linspace(0.0, 2 * MU_C, 41)
    s = toy_eigenvalues(mu)
    plots.mode_coupling(tmp_path / "mc.png", mu, s.imag / (2 * np.pi), s.real, mu_configured=0.3 * MU_C)
    fig = captured[-1]
    for ax in fig.axes:
        (line,) = gid_lines(ax, "configured")
        assert line.get_xdata()[0] == pytest.approx(0.3 * MU_C)
    assert f"configured μ = {0.3 * MU_C:.4g}" in legend_texts(fig)


def test_sweep_mode_coupling_legend_names_modes_by_content(cli, tmp_path, captured):
    """Branches are named "drum S=2, 1666 Hz" etc.: content at μ = 0 and the μ = 0 eigenfrequency."""
    import scipy.linalg

    from brakegen import params
    from brakegen.assembly import assemble

    result = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1.2:25", "--orders", "2,5", "--out", tmp_path / "g.csv",
                 "--plot", tmp_path / "mc.png")
    assert result.status == 0, result.stderr
    texts = legend_texts(captured[-1])
    assert not any(t.startswith("branch") for t in texts)
    for model in assemble(params.reference("paper"), [2, 5]):
        lam, vec = scipy.linalg.eigh(model.lining_stiffness, model.M)
        for f, x in zip(np.sqrt(lam) / (2 * np.pi), vec.T):
            drum_share = (x[2:] @ model.M[2:, 2:] @ x[2:]) / (x @ model.M @ x)
            name = [t for t in texts if t.endswith(f", {f:.0f} Hz") and f"S={model.S}" in t or
                    t.endswith(f", {f:.0f} Hz") and "shoe" in t]
            assert name, (model.S, f, texts)
            assert any(("drum" in n) == (drum_share >= 0.5) for n in name)
    assert any(t.startswith("configured μ = 0.4") for t in texts)


def test_stability_map_names_the_fastest_growing_order_where_and_marks_the_brake(tmp_path, captured):
    x = np.linspace(0.0, 1.0, 41)
    y = np.geomspace(1e8, 1e9, 31)
    X, Y = np.meshgrid(x, np.log10(y))
    sigma = np.stack([100 * (X - 0.5), 100 * (Y - 8.5) + 20 * (X - 0.3)])  # two "orders"
    index = np.argmax(sigma, axis=0)
    plots.stability_map(tmp_path / "m.png", x, y, sigma.max(axis=0), xlabel="μ", ylabel="E (Pa)", log_y=True,
                        regions=(["S = 2", "S = 5"], index), marker=(0.4, 3e8, "configured brake"))
    ax = captured[-1].axes[0]
    labels = [t for t in ax.texts if (t.get_gid() or "").startswith("region:")]
    assert sorted(t.get_text() for t in labels) == ["S = 2", "S = 5"]
    for t in labels:
        k = int(t.get_gid().split(":")[1])
        i, j = np.argmin(np.abs(y - t.get_position()[1])), np.argmin(np.abs(x - t.get_position()[0]))
        assert index[i, j] == k and sigma[k, i, j] > 0  # each name sits where that order grows fastest
    assert gid_lines(ax, "region-boundary")
    (line,) = gid_lines(ax, "configured")
    assert line.get_xdata()[0] == 0.4
    (point,) = gid_lines(ax, "configured-point")
    assert tuple(point.get_xydata()[0]) == (0.4, 3e8)
    assert "configured brake" in legend_texts(captured[-1])


def test_mode_shape_unstable_mode_beside_the_pair_and_the_scale_stated(tmp_path, captured):
    drum, shoes = ring_pair()
    complex_drum, complex_shoes = ring_pair(order=2, amplitude=3e-6, second=0.4)  # Re, Im rows
    plots.mode_shape_pair(tmp_path / "p.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes, frequency_hz=938.8,
                          unstable=dict(drum=complex_drum, shoes=complex_shoes, frequency_hz=2048.9,
                                        growth_rate=399.0, mu=1.08))
    fig = captured[-1]
    assert_png(tmp_path / "p.png", 7.0, 7.4)
    assert len(fig.axes) == 4
    assert "real part" in fig.axes[2].get_title() and "2048.9 Hz" in fig.axes[2].get_title()
    assert "σ = 399 1/s" in fig.axes[2].get_title() and "μ = 1.08" in fig.axes[2].get_title()
    assert "imaginary part" in fig.axes[3].get_title()
    # each row's largest displacement is 15 % of the drum radius; Im keeps its 0.4 of Re
    for panel, share in ((0, 1.0), (2, 1.0), (3, 0.4)):
        deviation = np.hypot(*drawn(fig, panel, "drum").T) - DRUM_RADIUS
        assert np.max(np.abs(deviation)) == pytest.approx(share * 0.15 * DRUM_RADIUS, rel=1e-9)
    assert fig.legends[0].get_title().get_text() == "max displacement drawn as 15 % of the drum radius"
    # an explicit exaggeration is stated the same way, as the share of the radius it gives
    plots.mode_shape_pair(tmp_path / "q.png", drum_radius=DRUM_RADIUS, drum=drum, shoes=shoes, frequency_hz=938.8,
                          scale=0.05 * DRUM_RADIUS / 1e-6)
    assert captured[-1].legends[0].get_title().get_text() == "max displacement drawn as 5 % of the drum radius"
