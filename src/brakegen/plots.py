"""Report figures: mode-coupling diagrams, stability maps and curves, mode-shape pairs.

The functions take plain NumPy arrays and small geometry records, so they do not depend on how
the matrices were assembled. Each builds a :class:`matplotlib.figure.Figure` directly (no
``pyplot``: no global state, no backend switching), renders it into memory in the format the
file name's extension names (.png, .svg or .pdf: :data:`FIGURE_FORMATS`; any other extension is
an InputError, checked before any drawing) and writes it through
:func:`brakegen.fileio.atomic_write`, so a failed rendering never leaves a half-written or
clobbered file. Each returns the path written.

Conventions (SPEC §1): drum angle φ in radians, counter-clockwise; radial displacement u
outward, circumferential v along +φ; frequencies in Hz; growth rate σ = Re(s) in 1/s, positive
means unstable (squeal). A point is "unstable" when σ > ``tol`` (default :data:`GROWTH_TOL`):
an undamped stable system has σ = 0 only up to eigenvalue round-off, which must not be drawn as
flutter.

This module imports matplotlib at its top: it is imported only when a figure is wanted.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from brakegen.errors import InputError
from brakegen.fileio import atomic_write

__all__ = [
    "GROWTH_TOL",
    "FIGURE_FORMATS",
    "figure_format",
    "parameter_label",
    "mode_coupling",
    "mode_coupling_grid",
    "track_branches",
    "stability_map",
    "stability_boundary",
    "growth_curve",
    "unstable_intervals",
    "stability_crossings",
    "mode_shape_pair",
    "displacement_scale",
]

#: Growth rates σ <= GROWTH_TOL (1/s) count as stable. An e-folding time of 1e6 s is no squeal,
#: and it sits well above LAPACK round-off of undamped eigenvalues away from a merging point.
GROWTH_TOL = 1e-6

#: Largest drawn displacement of a mode-shape pair, as a fraction of the drum radius.
SHAPE_FRACTION = 0.15

DPI = 150

# One palette for all figures. Branch colours leave out red: red means "unstable".
_BRANCH_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#bcbd22", "#e377c2", "#7f7f7f")
_UNSTABLE = "#d62728"
_STABLE_FILL = "#e4e4e4"
_UNDEFORMED = "#a8a8a8"
_DRUM = "#1f4e79"
_SHOE_COLOURS = {"leading": "#d9730d", "trailing": "#2e8b57"}
_OTHER_SHOE_COLOURS = ("#8e44ad", "#b8860b", "#c0392b")

_RC = {
    "font.size": 8.5,
    "axes.titlesize": 9,
    "axes.labelsize": 8.5,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.4,
}


# --------------------------------------------------------------------------------------------
# input checks and output


def _floats(name: str, value, ndim: int | None = None) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected an array of real numbers") from None
    if ndim is not None and array.ndim != ndim:
        raise InputError(f"{name}: expected a {ndim}-d array, got shape {array.shape}")
    return array


def _shape(name: str, array: np.ndarray, expected: tuple[int, ...], what: str) -> None:
    if array.shape != expected:
        raise InputError(f"{name}: expected shape {expected} ({what}), got {array.shape}")


def _finite(name: str, array: np.ndarray) -> None:
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: every value must be finite (no NaN or inf)")


#: The figure formats brakegen writes, by file-name extension (matplotlib's savefig format).
FIGURE_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}

# Metadata keys that would stamp the tool version or the time into a file; None leaves them out,
# so a rerun on the same input gives the same bytes.
_NO_STAMP = {"png": {"Software": None}, "svg": {"Creator": None, "Date": None},
             "pdf": {"Creator": None, "Producer": None, "CreationDate": None}}


def figure_format(path, name: str = "path") -> str:
    """The format ``path``'s extension names ("png", "svg", "pdf"), else an InputError.

    Cheap and free of matplotlib work, so a command checks its ``--plot`` name before it
    computes anything. ``name`` heads the message (e.g. "--plot").
    """
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise InputError(f"{name} {os.fspath(path)!r}: unsupported figure format "
                         f"{suffix or '(no extension)'}; the extension must be one of "
                         f"{', '.join(FIGURE_FORMATS)}")
    return FIGURE_FORMATS[suffix]


def _check_path(path) -> Path:
    try:
        target = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"path: expected a file path, got {type(path).__name__}") from None
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"path: folder {str(directory)!r} does not exist")
    if target.is_dir():
        raise InputError(f"path: {str(target)!r} is a folder, expected a figure file name "
                         f"({', '.join(FIGURE_FORMATS)})")
    figure_format(target)
    return target


def _new_figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), dpi=DPI, layout="constrained")


def _write_figure(fig: Figure, path: Path) -> Path:
    """Render ``fig`` in the format ``path``'s extension names, then write it atomically.

    Rendered into memory first, so a failed rendering keeps the old file.
    """
    fmt = figure_format(path)
    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "brakegen"}):  # stable SVG element ids
        fig.savefig(buffer, format=fmt, dpi=DPI, metadata=_NO_STAMP[fmt])
    return atomic_write(path, buffer.getvalue())


def _style():
    return matplotlib.rc_context(_RC)


def _math_offsets(ax, x: bool, y: bool) -> None:
    """Scientific tick offsets as ×10⁹ rather than 1e9 (a pressure in Pa, a modulus…)."""
    for axis, linear in (("x", x), ("y", y)):
        if linear:
            ax.ticklabel_format(axis=axis, style="sci", scilimits=(-3, 4), useMathText=True)


# Names of the parameters a sweep can vary, for axis labels (units come from the parameter
# schema, so they cannot drift from what the files mean).
_SECTION_NAMES = {"drum": "drum", "shoe": "shoes'", "leading": "leading shoe", "trailing": "trailing shoe",
                  "lining": "lining"}
_QUANTITY_NAMES = {"E": "Young's modulus", "rho": "density", "radius": "neutral radius",
                   "area": "cross-section area", "inertia": "second moment of area",
                   "braking_radius": "braking radius", "wall": "wall thickness", "length": "axial length",
                   "start": "start angle", "arc": "opening angle", "thickness": "thickness",
                   "width": "width", "contact_radius": "contact radius"}


def parameter_label(key: str) -> str:
    """An axis label for a parameter key: its name, the key, and its unit.

    ``"lining.E"`` → "lining modulus lining.E (Pa)"; ``"friction"`` → "friction
    coefficient μ (friction)"; damping ratios and the shoe mode order are dimensionless.
    An unknown key is returned as it is.
    """
    from brakegen.params import _SCHEMA, KEY_ALIASES

    full = KEY_ALIASES.get(key, key)
    section, _, name = full.partition(".")
    if full == "model.friction":
        return f"friction coefficient μ ({key})"
    if full.startswith("model.damping."):
        return f"{full.rsplit('.', 1)[1]} modal damping ratio ζ ({key})"
    if full == "model.order":
        return f"shoe mode order ({key})"
    if section in _SECTION_NAMES and name in _SCHEMA.get(section, {}):
        unit = _SCHEMA[section][name][1]
        quantity = "modulus" if full == "lining.E" else _QUANTITY_NAMES.get(name, name)
        return f"{_SECTION_NAMES[section]} {quantity} {key} ({unit})"
    return key


# --------------------------------------------------------------------------------------------
# 1. mode-coupling diagram


_DATASET_KEYS = ("mu", "frequency_hz", "growth_rate", "drum_order", "mu_critical", "labels", "track")


def mode_coupling(
    path,
    mu,
    frequency_hz,
    growth_rate,
    *,
    drum_order: int | None = None,
    mu_critical: float | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    tol: float = GROWTH_TOL,
    track: bool = True,
    focus: bool | None = None,
    mu_configured: float | None = None,
) -> Path:
    """Write the mode-coupling diagram of one drum order to ``path``; return the path.

    Two stacked panels share the friction axis: frequency of each branch (Hz) against μ, and
    growth rate σ (1/s) against μ.

    ``mu``: shape (n,), the friction coefficients (any order; drawn sorted).
    ``frequency_hz``, ``growth_rate``: shape (n, k), column j is branch j (e.g. the k modes
    sorted by frequency at each μ): Im(s)/2π in Hz and Re(s) in 1/s of the eigenvalue s with
    Im(s) > 0. NaN values leave gaps. Points with σ > ``tol`` are drawn over in red in both
    panels, so two branches that merge (one frequency, σ = ±) show as one red curve on top.
    ``drum_order``: S, shown in the panel title (with μ_c). ``mu_critical``: μ_c, a dashed vertical line
    (None: none drawn; NaN: "no flutter onset found"). ``labels``: k branch names for the
    legend, naming the branches at the smallest μ. ``track``: reorder the columns per μ so each
    branch is continuous (see :func:`track_branches`); needed for frequency-sorted input.
    ``focus``: zoom the frequency panel on the branches that flutter and their partners
    (branches outside are named in a note); None (default) zooms only when that range is under
    a quarter of all branches' range, so a few-Hz merge is not squeezed flat by far-off modes.
    ``mu_configured``: the brake's configured friction, a dotted vertical line (None: none).
    """
    dataset = {"mu": mu, "frequency_hz": frequency_hz, "growth_rate": growth_rate,
               "drum_order": drum_order, "mu_critical": mu_critical, "labels": labels, "track": track}
    return mode_coupling_grid(path, [dataset], title=title, tol=tol, focus=focus, mu_configured=mu_configured)


def mode_coupling_grid(path, datasets: Sequence[Mapping], *, title: str | None = None,
                       tol: float = GROWTH_TOL, focus: bool | None = None,
                       mu_configured: float | None = None) -> Path:
    """Write mode-coupling diagrams of several drum orders side by side (one column each).

    ``datasets``: a sequence of mappings with the keys of :func:`mode_coupling`'s arguments:
    ``mu``, ``frequency_hz``, ``growth_rate`` (required) and ``drum_order``, ``mu_critical``,
    ``labels``, ``track`` (optional). ``title``, ``tol``, ``focus``, ``mu_configured``: as for
    :func:`mode_coupling`, for every column. When the datasets' labels differ (each order's
    modes named by their content), each column has its own legend under it. Returns the path.
    """
    target = _check_path(path)
    tol = _tolerance(tol)
    if isinstance(datasets, Mapping) or not isinstance(datasets, Sequence) or not datasets:
        raise InputError("datasets: expected a non-empty list of mappings (one per drum order)")
    checked = [_check_dataset(i, d) for i, d in enumerate(datasets)]
    if focus is not None and not isinstance(focus, (bool, np.bool_)):
        raise InputError(f"focus: expected true, false or None, got {focus!r}")
    if mu_configured is not None:
        mu_configured = _floats("mu_configured", mu_configured, ndim=0)
        _finite("mu_configured", mu_configured)
        mu_configured = float(mu_configured)
    with _style():
        fig = _mode_coupling_figure(checked, title, tol, None if focus is None else bool(focus), mu_configured)
        return _write_figure(fig, target)


def _nonnegative(name: str, value, unit: str = "") -> float:
    """``value`` as a finite float >= 0, else an InputError naming ``name`` (and its unit)."""
    allowed = f"expected a finite number >= 0{f' ({unit})' if unit else ''}"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: {allowed}") from None
    if not (math.isfinite(number) and number >= 0.0):
        raise InputError(f"{name}: {allowed}, got {value!r}")
    return number


def _tolerance(tol) -> float:
    return _nonnegative("tol", tol, "growth rate in 1/s")


def _check_dataset(index: int, data) -> dict:
    where = "" if index == 0 else f"datasets[{index}]."
    if not isinstance(data, Mapping):
        raise InputError(f"datasets[{index}]: expected a mapping with keys mu, frequency_hz, growth_rate")
    unknown = [key for key in data if key not in _DATASET_KEYS]
    if unknown:
        raise InputError(f"datasets[{index}]: unknown key {unknown[0]!r}; allowed: {', '.join(_DATASET_KEYS)}")
    for key in ("mu", "frequency_hz", "growth_rate"):
        if data.get(key) is None:
            raise InputError(f"{where}{key}: required")
    mu = _floats(f"{where}mu", data["mu"], ndim=1)
    if mu.size < 2:
        raise InputError(f"{where}mu: expected at least 2 friction values, got {mu.size}")
    _finite(f"{where}mu", mu)
    freq = _floats(f"{where}frequency_hz", data["frequency_hz"])
    if freq.ndim == 1:
        freq = freq[:, None]  # one branch
    if freq.ndim != 2 or freq.shape[0] != mu.size:
        raise InputError(f"{where}frequency_hz: expected shape (n, k) with n = len(mu) = {mu.size}, got {freq.shape}")
    growth = _floats(f"{where}growth_rate", data["growth_rate"])
    if growth.ndim == 1:
        growth = growth[:, None]
    _shape(f"{where}growth_rate", growth, freq.shape, "the shape of frequency_hz")
    labels = data.get("labels")
    if labels is None:
        labels = [f"branch {j + 1}" for j in range(freq.shape[1])]
    else:
        if isinstance(labels, str) or len(labels) != freq.shape[1]:
            raise InputError(f"{where}labels: expected {freq.shape[1]} names (one per branch)")
        labels = [str(label) for label in labels]
    order = data.get("drum_order")
    if order is not None:
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 2:
            raise InputError(f"{where}drum_order: expected an integer >= 2, got {order!r}")
        order = int(order)
    mu_c = data.get("mu_critical")
    if mu_c is not None:
        try:
            mu_c = float(mu_c)
        except (TypeError, ValueError):
            raise InputError(f"{where}mu_critical: expected a number or None") from None
    track = data.get("track", True)
    if not isinstance(track, (bool, np.bool_)):
        raise InputError(f"{where}track: expected true or false, got {track!r}")
    sort = np.argsort(mu, kind="stable")
    return {"mu": mu[sort], "frequency_hz": freq[sort], "growth_rate": growth[sort],
            "drum_order": order, "mu_critical": mu_c, "labels": labels, "track": bool(track)}


def track_branches(mu, frequency_hz, growth_rate) -> np.ndarray:
    """Column permutation per μ that makes each branch continuous in the complex plane.

    Input sorted by frequency at each μ swaps the two members of a merged pair at random (they
    share one frequency, σ = ±), so drawn as lines they zigzag. Each step assigns the current
    eigenvalues s = σ + 2πi·f to the branches' values predicted by linear extrapolation from the
    two previous steps (min-cost assignment). Returns ``order`` of shape (n, k): row i of the
    tracked data is ``data[i, order[i]]``; the first row keeps its order (labels name the
    branches at the smallest μ). ``mu`` must be sorted.
    """
    from scipy.optimize import linear_sum_assignment

    mu = _floats("mu", mu, ndim=1)
    freq = _floats("frequency_hz", frequency_hz, ndim=2)
    if freq.shape[0] != mu.size:
        raise InputError(f"frequency_hz: expected shape (n, k) with n = len(mu) = {mu.size}, got {freq.shape}")
    growth = _floats("growth_rate", growth_rate)
    _shape("growth_rate", growth, freq.shape, "the shape of frequency_hz")
    if np.any(np.diff(mu) < 0):
        raise InputError("mu: must be sorted ascending for tracking")
    s = growth + 2j * np.pi * freq
    n, k = s.shape
    order = np.tile(np.arange(k), (n, 1))
    tracked = s.copy()
    for i in range(1, n):
        previous = tracked[i - 1]
        predicted = previous
        if i >= 2 and mu[i - 1] > mu[i - 2]:
            step = (mu[i] - mu[i - 1]) / (mu[i - 1] - mu[i - 2])
            extrapolated = previous + step * (previous - tracked[i - 2])
            predicted = np.where(np.isfinite(extrapolated), extrapolated, previous)
        cost = np.abs(predicted[:, None] - s[i][None, :])
        cost = np.where(np.isfinite(cost), cost, 1e300)  # NaN members take what is left over
        rows, cols = linear_sum_assignment(cost)
        order[i, rows] = cols
        tracked[i] = s[i, order[i]]
    return order


def _focus_window(freq: np.ndarray, unstable: np.ndarray):
    """Frequency range (lo, hi) of the branches that flutter and of their partners, or None.

    A partner is the branch nearest in frequency to an unstable point at the same μ (in an
    undamped merge it carries −σ and is never "unstable" itself).
    """
    rows, cols = np.nonzero(unstable)
    if rows.size == 0:
        return None
    involved = np.zeros(freq.shape[1], dtype=bool)
    involved[cols] = True
    gaps = np.abs(freq[rows] - freq[rows, cols][:, None])
    gaps[np.arange(rows.size), cols] = np.inf
    gaps = np.where(np.isfinite(gaps), gaps, np.inf)
    partner = np.argmin(gaps, axis=1)
    involved[partner[np.isfinite(gaps[np.arange(rows.size), partner])]] = True
    values = freq[:, involved]
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    lo, hi = float(values.min()), float(values.max())
    pad = max(0.12 * (hi - lo), 0.004 * max(abs(lo), abs(hi)), 1e-9)
    return lo - pad, hi + pad


def _legend_columns(names: Sequence[str], width_in: float, handlelength: float) -> int:
    """Columns of a legend of ``names`` under a figure ``width_in`` inches wide: as many as fit,
    each as wide as the longest entry (its text measured at the legend's font size, plus the
    handle and matplotlib's default pads and column spacing), rows balanced. (Two rows whatever
    the count let the 20 names of a Ritz diagram run off both sides of the figure.)"""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath

    prop = FontProperties(size=matplotlib.rcParams["legend.fontsize"])
    em = prop.get_size_in_points()
    path = TextToPath()
    text = max((path.get_text_width_height_descent(n, prop, ismath=False)[0] for n in names), default=em)
    pads = (handlelength + matplotlib.rcParams["legend.handletextpad"]
            + matplotlib.rcParams["legend.columnspacing"]) * em
    fit = max(1, int((72.0 * width_in - 2 * matplotlib.rcParams["legend.borderpad"] * em) / (text + pads)))
    rows = -(-len(names) // fit)
    return max(1, -(-len(names) // rows))


def _grid_shape(count: int) -> tuple[int, int]:
    """(rows, columns) of diagrams: one row up to three, then rows of two or three."""
    if count <= 3:
        return 1, count
    columns = 2 if count == 4 else 3
    return -(-count // columns), columns


_EXTRAS = ("unstable (σ > 0)", "flutter onset μ_c", "configured μ")


def _mode_coupling_figure(datasets: list[dict], title: str | None, tol: float,
                          focus: bool | None = None, mu_configured: float | None = None) -> Figure:
    rows, columns = _grid_shape(len(datasets))
    # the same branch names everywhere: one shared legend; otherwise one per diagram, under it
    shared = all(d["labels"] == datasets[0]["labels"] for d in datasets)
    extra = 0.0 if shared else 0.16 * max(len(d["labels"]) for d in datasets) + 0.1
    fig = _new_figure(max(7.0, 3.3 * columns), (5.0 if rows == 1 else 4.6) * rows + extra * rows)
    grid = fig.add_gridspec(2 * rows, columns, height_ratios=(1.25, 1.0) * rows)
    legend: dict[str, Line2D] = {}
    for index, data in enumerate(datasets):
        row, column = divmod(index, columns)
        ax_f = fig.add_subplot(grid[2 * row, column])
        ax_g = fig.add_subplot(grid[2 * row + 1, column], sharex=ax_f)
        ax_f.tick_params(labelbottom=False)
        entries = _mode_coupling_column(ax_f, ax_g, data, tol, first=column == 0, legend=not shared,
                                        focus=focus, mu_configured=mu_configured)
        for handle, name in zip(*entries):
            if name not in legend and (shared or any(name.startswith(e) for e in _EXTRAS)):
                legend[name] = handle
    if legend:
        # one legend under all diagrams: inside a panel it would cover a branch
        names = ([n for n in legend if not any(n.startswith(e) for e in _EXTRAS)]
                 + [n for e in _EXTRAS for n in legend if n.startswith(e)])
        fig.legend([legend[n] for n in names], names, loc="outside lower center",
                   ncol=_legend_columns(names, fig.get_figwidth(), 1.8), frameon=False, handlelength=1.8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def _mode_coupling_column(ax_f, ax_g, data: dict, tol: float, first: bool, legend: bool,
                          focus: bool | None = None, mu_configured: float | None = None) -> tuple[list, list[str]]:
    """Draw one diagram; return its legend entries (the branches' drawn under it if ``legend``)."""
    mu, freq, growth = data["mu"], data["frequency_hz"], data["growth_rate"]
    n, k = freq.shape
    if data["track"]:
        order = track_branches(mu, freq, growth)
        freq = np.take_along_axis(freq, order, axis=1)
        growth = np.take_along_axis(growth, order, axis=1)
    unstable = np.isfinite(growth) & (growth > tol)
    # Markers only while they can be told apart; a dense sweep gets a thick overlay instead.
    marker = dict(marker="o", markersize=3.2) if n <= 120 else dict(marker=None)
    for j in range(k):
        colour = _BRANCH_COLOURS[j % len(_BRANCH_COLOURS)]
        ax_f.plot(mu, freq[:, j], color=colour, label=data["labels"][j], zorder=2, gid=f"branch:{j}")
        ax_g.plot(mu, growth[:, j], color=colour, zorder=2, gid=f"branch:{j}")
        if unstable[:, j].any():
            for ax, values in ((ax_f, freq[:, j]), (ax_g, growth[:, j])):
                ax.plot(mu, np.where(unstable[:, j], values, np.nan), color=_UNSTABLE,
                        linewidth=2.6, alpha=0.85, zorder=3, gid=f"unstable:{j}", **marker)
    ax_g.axhline(0.0, color="0.55", linewidth=0.7, zorder=1)

    handles, names = ax_f.get_legend_handles_labels()
    if unstable.any():
        handles.append(Line2D([], [], color=_UNSTABLE, linewidth=2.6, **marker))
        names.append("unstable (σ > 0)")
    mu_c = data["mu_critical"]
    if mu_c is not None:
        if math.isfinite(mu_c) and mu[0] <= mu_c <= mu[-1]:
            for ax in (ax_f, ax_g):
                ax.axvline(mu_c, color="black", linestyle="--", linewidth=1.0, zorder=4, gid="mu-critical")
            handles.append(Line2D([], [], color="black", linestyle="--", linewidth=1.0))
            names.append("flutter onset μ_c")
        else:
            note = (f"μ_c = {mu_c:.4g}, outside the range shown" if math.isfinite(mu_c)
                    else "no flutter onset found")
            ax_g.text(0.98, 0.04, note, transform=ax_g.transAxes, ha="right", va="bottom",
                      fontsize=7, color="0.25")
    if mu_configured is not None and mu[0] <= mu_configured <= mu[-1]:
        for ax in (ax_f, ax_g):
            ax.axvline(mu_configured, color="0.2", linestyle=":", linewidth=1.3, zorder=4, gid="configured")
        handles.append(Line2D([], [], color="0.2", linestyle=":", linewidth=1.3))
        names.append(f"configured μ = {mu_configured:.4g}")

    # μ_c goes in the column title: a label inside the panel would sit on some branch
    heading = [] if data["drum_order"] is None else [f"drum order S = {data['drum_order']}"]
    if mu_c is not None and math.isfinite(mu_c) and mu[0] <= mu_c <= mu[-1]:
        heading.append(f"μ_c = {mu_c:.4g}")
    if legend:
        # the branches' names (each order's own) under its diagram; the shared marks go in the figure legend
        own = [(h, n) for h, n in zip(handles, names) if not any(n.startswith(e) for e in _EXTRAS)]
        ax_g.legend(*zip(*own), loc="upper center", bbox_to_anchor=(0.5, -0.28), frameon=False,
                    handlelength=1.6, fontsize=7)
    window = _focus_window(freq, unstable) if focus is not False else None
    finite_f = freq[np.isfinite(freq)]
    if window is not None and finite_f.size:
        span = float(finite_f.max() - finite_f.min())
        if focus or (window[1] - window[0]) < 0.25 * span:
            # zoom on the merging pair; branches wholly outside are named, not squeezed in
            ax_f.set_ylim(*window)
            outside = [j for j in range(k) if np.isfinite(freq[:, j]).any()
                       and np.all(~np.isfinite(freq[:, j]) | (freq[:, j] < window[0]) | (freq[:, j] > window[1]))]
            if outside:
                # a second title line: inside the panel it would sit on a branch or the legend
                lo, hi = np.nanmin(freq[:, outside]), np.nanmax(freq[:, outside])
                where = f"{lo:.0f} Hz" if hi - lo < 0.5 else f"{lo:.0f}–{hi:.0f} Hz"
                count = f"{len(outside)} branch" + ("es" if len(outside) > 1 else "")
                heading.append(f"off scale: {count} at {where}")
    if heading:
        main = [h for h in heading if not h.startswith("off scale")]
        notes = [h for h in heading if h.startswith("off scale")]
        ax_f.set_title("\n".join([",  ".join(main)] * bool(main) + notes), fontsize=8.5)
    ax_f.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax_g.set_xlabel("friction coefficient μ")
    if first:
        ax_f.set_ylabel("frequency (Hz)")
        ax_g.set_ylabel("growth rate σ (1/s)")
    ax_g.set_xlim(mu[0], mu[-1])
    finite = growth[np.isfinite(growth)]
    if finite.size == 0 or np.max(np.abs(finite)) <= tol:
        # all stable and undamped: σ is round-off; show a flat line at 0, not amplified noise
        ax_g.set_ylim(-1.0, 1.0)
        ax_g.set_yticks([-1.0, 0.0, 1.0])
    for ax in (ax_f, ax_g):
        ax.grid(True, linewidth=0.4, color="0.85")
    return handles, names


# --------------------------------------------------------------------------------------------
# 2. stability map


def stability_boundary(x, y, growth, *, tol: float = GROWTH_TOL, log_x: bool = False,
                       log_y: bool = False) -> list[np.ndarray]:
    """The stability boundary σ = ``tol`` of a gridded growth-rate field, as polylines.

    ``x`` (nx,), ``y`` (ny,) node coordinates (strictly monotonic), ``growth`` (ny, nx) with
    ``growth[i, j]`` at (x[j], y[i]); NaN nodes are left out (the line stops there).
    Returns a list of arrays of shape (m, 2), columns (x, y) in data units. The contour is
    interpolated linearly between nodes in the plotted coordinates (log10 for a log axis), of
    σ for damped data and of σ² for undamped data (every stable σ within ±tol of 0), where σ
    rises like √(μ − μ_c) at a merge: exact when σ resp. σ² is linear in the plotted
    coordinates; where the unstable band is under two nodes wide the line falls back to the
    last stable node (at most one cell to the stable side).
    """
    tol = _tolerance(tol)
    xs, ys, field = _check_map(x, y, growth, log_x, log_y)
    return _boundary(xs, ys, field, tol, log_x, log_y)


def _onset_field(growth: np.ndarray, tol: float, *coords: np.ndarray) -> tuple[np.ndarray, float]:
    """The field whose ``level`` contour is the stability boundary, and that level.

    Damped data (some σ < −tol): σ itself at level tol; σ crosses zero linearly there.
    Undamped data (every stable σ is round-off, |σ| ≤ tol): at a merge σ rises like √(p − p_c)
    from exactly zero, so interpolating σ would put the boundary on the last stable node (up to
    a cell off). σ² is linear across the boundary instead: unstable nodes carry σ², and each
    stable node next to them carries σ² extrapolated from the two unstable nodes beyond it
    along a grid line (mean over directions, never above 0); the level is tol².
    ``coords``: the node coordinates of each axis of ``growth``, in the plotted coordinate.
    """
    finite = np.isfinite(growth)
    if np.any(growth[finite] < -tol):
        return growth, tol
    unstable = finite & (growth > tol)
    square = np.where(unstable, growth, np.nan) ** 2
    total = np.zeros(growth.shape)
    count = np.zeros(growth.shape)
    for axis, t in enumerate(coords):
        n = growth.shape[axis]
        if n < 3:
            continue
        F, tot, cnt = (np.moveaxis(a, axis, 0) for a in (square, total, count))  # views
        shape = (-1,) + (1,) * (growth.ndim - 1)
        for a, b, c in ((slice(0, n - 2), slice(1, n - 1), slice(2, n)),
                        (slice(2, n), slice(1, n - 1), slice(0, n - 2))):
            ta, tb, tc = (t[k].reshape(shape) for k in (a, b, c))
            estimate = F[b] + (F[b] - F[c]) * (ta - tb) / (tb - tc)
            ok = np.isfinite(estimate)
            tot[a] += np.where(ok, estimate, 0.0)
            cnt[a] += ok
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), 0.0)
    stable = finite & ~unstable
    field = np.where(unstable, square, np.where(stable, np.minimum(mean, 0.0), np.nan))
    return field, tol**2


def _boundary(x, y, growth, level, log_x, log_y) -> list[np.ndarray]:
    import contourpy  # a matplotlib dependency

    finite = np.isfinite(growth)
    if not finite.any() or not ((growth[finite] > level).any() and (growth[finite] <= level).any()):
        return []
    gx = np.log10(x) if log_x else x
    gy = np.log10(y) if log_y else y
    field, at = _onset_field(growth, level, gy, gx)
    z = np.ma.masked_invalid(field)
    generator = contourpy.contour_generator(gx, gy, z, line_type=contourpy.LineType.Separate)
    lines = []
    for line in generator.lines(at):
        line = np.array(line, dtype=float)
        if log_x:
            line[:, 0] = 10.0 ** line[:, 0]
        if log_y:
            line[:, 1] = 10.0 ** line[:, 1]
        lines.append(line)
    return lines


def _check_map(x, y, growth, log_x, log_y):
    xs = _floats("x", x, ndim=1)
    ys = _floats("y", y, ndim=1)
    for name, values, log in (("x", xs, log_x), ("y", ys, log_y)):
        if values.size < 2:
            raise InputError(f"{name}: expected at least 2 grid values, got {values.size}")
        _finite(name, values)
        steps = np.diff(values)
        if not (np.all(steps > 0) or np.all(steps < 0)):
            raise InputError(f"{name}: grid values must be strictly increasing or strictly decreasing")
        if log and np.any(values <= 0):
            raise InputError(f"{name}: a logarithmic axis needs positive values")
    field = _floats("growth", growth, ndim=2)
    _shape("growth", field, (ys.size, xs.size), "(len(y), len(x))")
    if np.any(np.isinf(field)):
        raise InputError("growth: infinite values are not allowed (NaN marks a missing point)")
    # a sweep from START > STOP: draw it ascending like any other axis
    if xs[0] > xs[-1]:
        xs, field = xs[::-1], field[:, ::-1]
    if ys[0] > ys[-1]:
        ys, field = ys[::-1], field[::-1, :]
    return xs, ys, field


def _cell_edges(nodes: np.ndarray, log: bool) -> np.ndarray:
    """Cell boundaries halfway between nodes (geometric halfway on a log axis); the outer
    cells as wide as their inner halves, but on a linear axis of one sign never past 0 (a
    modulus axis 1e8, 1e9 Pa drew its first cell from −3.5e8 Pa)."""
    t = np.log10(nodes) if log else nodes
    inner = 0.5 * (t[1:] + t[:-1])
    edges = np.concatenate([[t[0] - (inner[0] - t[0])], inner, [t[-1] + (t[-1] - inner[-1])]])
    if log:
        return 10.0 ** edges
    if np.all(nodes > 0) or np.all(nodes < 0):
        edges[0], edges[-1] = (max(edges[0], 0.0), edges[-1]) if nodes[0] > 0 else (edges[0], min(edges[-1], 0.0))
    return edges


def stability_map(
    path,
    x,
    y,
    growth,
    *,
    xlabel: str,
    ylabel: str,
    mu_critical_curve=None,
    title: str | None = None,
    log_x: bool = False,
    log_y: bool = False,
    tol: float = GROWTH_TOL,
    regions: tuple[Sequence[str], object] | None = None,
    marker: tuple[float, float, str] | None = None,
) -> Path:
    """Write a stability map over two swept parameters to ``path``; return the path.

    ``x`` (nx,), ``y`` (ny,): node values of the two parameters (strictly monotonic).
    ``growth`` (ny, nx): the largest growth rate σ (1/s) at (x[j], y[i]); NaN = no result
    (hatched). Cells with σ <= ``tol`` are stable (grey); unstable cells are coloured by σ
    with a colour bar in 1/s. The stability boundary (σ = tol, see :func:`stability_boundary`)
    is drawn in black. ``mu_critical_curve``: optional pair (x_values, mu_c_values) drawn
    dashed, e.g. μ_c(x) from ``flutter_onset`` when y is the friction coefficient.
    ``xlabel``, ``ylabel``: axis labels including units. ``log_x``, ``log_y``: logarithmic axes.
    ``regions``: (names, index) with ``index`` (ny, nx) integers into ``names``: which drum
    order (or mode) has the largest σ at each node, e.g. ``(["S = 2", "S = 5"], argmax)``;
    each unstable region is outlined in white and named where it lies. ``marker``:
    (x, y, label), e.g. the configured brake: a star there and a dotted line at its x.
    """
    target = _check_path(path)
    tol = _tolerance(tol)
    xs, ys, field = _check_map(x, y, growth, log_x, log_y)
    if regions is not None:
        try:
            names, index = regions
            names = [str(n) for n in names]
        except (TypeError, ValueError):
            raise InputError("regions: expected a pair (names, index array)") from None
        index = _floats("regions", index, ndim=2)
        _shape("regions", index, field.shape, "the shape of growth")
        if np.any(~np.isfinite(index) | (index < 0) | (index >= len(names)) | (index != np.round(index))):
            raise InputError(f"regions: every index must be an integer 0 ... {len(names) - 1}")
        # the same flips as _check_map applied to growth
        x0, y0 = _floats("x", x, ndim=1), _floats("y", y, ndim=1)
        index = index[:, ::-1] if x0[0] > x0[-1] else index
        index = index[::-1, :] if y0[0] > y0[-1] else index
        regions = (names, index.astype(int))
    if marker is not None:
        try:
            marker = (float(marker[0]), float(marker[1]), str(marker[2]))
        except (TypeError, ValueError, IndexError):
            raise InputError("marker: expected (x, y, label)") from None
    curve = None
    if mu_critical_curve is not None:
        try:
            cx, cy = mu_critical_curve
        except (TypeError, ValueError):
            raise InputError("mu_critical_curve: expected a pair (x_values, mu_c_values)") from None
        cx = _floats("mu_critical_curve", cx, ndim=1)
        cy = _floats("mu_critical_curve", cy, ndim=1)
        if cx.shape != cy.shape:
            raise InputError(f"mu_critical_curve: x and mu_c lengths differ ({cx.size} vs {cy.size})")
        curve = (cx, cy)
    for name, label in (("xlabel", xlabel), ("ylabel", ylabel)):
        if not isinstance(label, str):
            raise InputError(f"{name}: expected a string (with units)")
    with _style():
        fig = _stability_map_figure(xs, ys, field, xlabel, ylabel, curve, title, log_x, log_y, tol,
                                    regions, marker)
        return _write_figure(fig, target)


def _stability_map_figure(x, y, growth, xlabel, ylabel, curve, title, log_x, log_y, tol,
                          regions=None, marker=None) -> Figure:
    import matplotlib as mpl

    fig = _new_figure(7.0, 4.8)
    ax = fig.subplots()
    ex, ey = _cell_edges(x, log_x), _cell_edges(y, log_y)
    if log_x:
        ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    finite = np.isfinite(growth)
    stable = finite & (growth <= tol)
    unstable = finite & (growth > tol)
    handles = []

    if not finite.all():
        ax.add_patch(Rectangle((min(ex[0], ex[-1]), min(ey[0], ey[-1])), abs(ex[-1] - ex[0]),
                               abs(ey[-1] - ey[0]), facecolor="white", edgecolor="0.7",
                               hatch="////", linewidth=0, zorder=0))
        handles.append(Patch(facecolor="white", edgecolor="0.7", hatch="////", label="no result (NaN)"))
    if stable.any():
        ax.pcolormesh(ex, ey, np.ma.masked_where(~stable, np.zeros_like(growth)),
                      cmap=ListedColormap([_STABLE_FILL]), vmin=0, vmax=1, zorder=1, rasterized=True)
        handles.append(Patch(facecolor=_STABLE_FILL, edgecolor="0.6", label="stable (σ ≤ 0)"))
    if unstable.any():
        vmax = float(np.max(growth[unstable]))
        # start the colour map above white so the weakest flutter still differs from grey
        base = mpl.colormaps["YlOrRd"]
        cmap = ListedColormap(base(np.linspace(0.18, 1.0, 256)))
        mesh = ax.pcolormesh(ex, ey, np.ma.masked_where(~unstable, growth), cmap=cmap,
                             norm=Normalize(0.0, vmax), zorder=1, rasterized=True)
        fig.colorbar(mesh, ax=ax, label="largest growth rate σ (1/s)", pad=0.02)
    else:
        ax.text(0.5, 0.5, "stable everywhere (σ ≤ 0)" if finite.any() else "no results",
                transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.3",
                bbox=dict(facecolor="white", edgecolor="0.7", boxstyle="round,pad=0.4"))

    lines = _boundary(x, y, growth, tol, log_x, log_y)
    for i, line in enumerate(lines):
        ax.plot(line[:, 0], line[:, 1], color="black", linewidth=1.5, zorder=3,
                label="stability boundary σ = 0" if i == 0 else "_nolegend_", gid="stability-boundary")
    if lines:
        handles.append(Line2D([], [], color="black", linewidth=1.5, label="stability boundary σ = 0 (grid)"))
    if curve is not None:
        ax.plot(curve[0], curve[1], color="#1f4e79", linestyle="--", linewidth=1.6, zorder=4,
                gid="mu-critical-curve")
        handles.append(Line2D([], [], color="#1f4e79", linestyle="--", linewidth=1.6, label="μ_c (refined)"))
    if regions is not None and unstable.any():
        _draw_regions(ax, x, y, unstable, *regions, log_x, log_y)
        handles.append(Patch(facecolor="white", edgecolor="0.4", label="boxed: the drum order growing fastest there"))
    if marker is not None:
        ax.axvline(marker[0], color="black", linestyle=":", linewidth=1.2, zorder=5, gid="configured")
        ax.plot([marker[0]], [marker[1]], marker="*", markersize=11, color="black", markeredgecolor="white",
                zorder=6, gid="configured-point", linestyle="none")
        handles.append(Line2D([], [], color="black", linestyle=":", marker="*", markersize=9,
                              markeredgecolor="white", label=marker[2]))

    ax.set_xlim(ex[0], ex[-1])
    ax.set_ylim(ey[0], ey[-1])
    _math_offsets(ax, not log_x, not log_y)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    if handles:
        columns = len(handles) if len(handles) <= 3 else -(-len(handles) // 2)  # wider rows are cut off
        fig.legend(handles=handles, loc="outside lower center", ncol=columns, frameon=False,
                   handlelength=1.8)
    return fig


def _draw_regions(ax, x, y, unstable, names, index, log_x, log_y) -> None:
    """Outline and name the unstable regions by which entry of ``names`` grows fastest."""
    gx = np.log10(x) if log_x else x
    gy = np.log10(y) if log_y else y
    present = sorted(set(index[unstable].tolist()))
    if len(present) > 1:
        import contourpy

        z = np.ma.masked_where(~unstable, index.astype(float))
        generator = contourpy.contour_generator(gx, gy, z, line_type=contourpy.LineType.Separate)
        for k in present[:-1]:
            for line in generator.lines(k + 0.5):
                line = np.array(line, dtype=float)
                px = 10.0 ** line[:, 0] if log_x else line[:, 0]
                py = 10.0 ** line[:, 1] if log_y else line[:, 1]
                ax.plot(px, py, color="white", linewidth=1.1, zorder=2, gid="region-boundary")
    from scipy import ndimage

    X, Y = np.meshgrid((gx - gx.min()) / np.ptp(gx), (gy - gy.min()) / np.ptp(gy))
    smallest = max(3, int(0.01 * unstable.size))  # slivers of a few cells stay unnamed
    for k in present:
        parts, count = ndimage.label(unstable & (index == k))
        for part in range(1, count + 1):
            cells = parts == part
            if cells.sum() < smallest:
                continue
            # the region's node nearest its centroid: inside the region even when it is not convex
            cx, cy = X[cells].mean(), Y[cells].mean()
            d = np.where(cells, (X - cx) ** 2 + (Y - cy) ** 2, np.inf)
            i, j = np.unravel_index(np.argmin(d), d.shape)
            ax.text(x[j], y[i], names[k], ha="center", va="center", fontsize=7.5, zorder=7,
                    gid=f"region:{k}", bbox=dict(facecolor="white", edgecolor="0.4", alpha=0.85,
                                                  boxstyle="round,pad=0.25", linewidth=0.6))


def stability_crossings(x, growth, *, tol: float = GROWTH_TOL) -> np.ndarray:
    """Parameter values where a sampled growth-rate curve crosses σ = 0, ascending in x.

    ``x`` (n,) sorted ascending, ``growth`` (n,); NaN samples break the curve. Interpolated
    between neighbouring samples in σ (damped data) or in σ² (undamped data, where σ rises like
    √(x − x_c) from zero; see :func:`stability_boundary`), so exact for either law.
    """
    tol = _tolerance(tol)
    xs = _floats("x", x, ndim=1)
    g = _floats("growth", growth, ndim=1)
    _shape("growth", g, xs.shape, "len(x)")
    if np.any(np.diff(xs) <= 0):
        raise InputError("x: values must be strictly increasing")
    field, level = _onset_field(g, tol, xs)
    a, b = field[:-1] - level, field[1:] - level
    ok = np.isfinite(a) & np.isfinite(b) & (((a <= 0) & (b > 0)) | ((a > 0) & (b <= 0)))
    i = np.flatnonzero(ok)
    t = a[i] / (a[i] - b[i])
    return xs[i] + t * (xs[i + 1] - xs[i])


def unstable_intervals(x, growth, *, tol: float = GROWTH_TOL) -> list[tuple[float, float]]:
    """The x-intervals where a sampled growth-rate curve is unstable (σ > ``tol``), ascending.

    ``x`` (n,) strictly increasing, ``growth`` (n,). Interval ends are the interpolated
    crossings of :func:`stability_crossings`, or the ends of ``x`` where the curve starts or
    ends unstable. NaN samples count as stable.
    """
    tol = _tolerance(tol)
    xs = _floats("x", x, ndim=1)
    g = _floats("growth", growth, ndim=1)
    _shape("growth", g, xs.shape, "len(x)")
    crossings = stability_crossings(xs, g, tol=tol)
    unstable = np.isfinite(g) & (g > tol)

    def edge(lo: int, hi: int, default: float) -> float:
        """The crossing between samples lo and hi, else ``default`` (a NaN or an end)."""
        if lo < 0 or hi >= xs.size:
            return default
        inside = crossings[(crossings >= xs[lo]) & (crossings <= xs[hi])]
        return float(inside[0]) if inside.size else default

    # runs of unstable samples, each widened to the interpolated crossings beside it
    flips = np.flatnonzero(np.diff(np.concatenate([[0], unstable.astype(int), [0]])))
    return [(edge(i - 1, i, float(xs[i])), edge(j - 1, j, float(xs[j - 1]))) for i, j in zip(flips[::2], flips[1::2])]


def growth_curve(
    path,
    x,
    growth,
    *,
    xlabel: str,
    ylabel: str = "largest growth rate σ (1/s)",
    labels: Sequence[str] | None = None,
    title: str | None = None,
    log_x: bool = False,
    tol: float = GROWTH_TOL,
    marker: tuple[float, str] | None = None,
) -> Path:
    """Write the growth rate against one swept parameter (a 1-D sweep) to ``path``; return it.

    ``x`` (n,): parameter values (any order; drawn sorted). ``growth`` (n,) or (n, k): σ in 1/s,
    one curve per column (e.g. per drum order, named by ``labels``). The x-ranges where some
    curve is unstable (σ > ``tol``, :func:`unstable_intervals` of the largest σ) are shaded;
    each curve's crossings of σ = 0 (:func:`stability_crossings`) are marked and listed in the
    legend. ``marker``: (value, label), e.g. the configured value of the swept parameter, drawn
    as a dotted vertical line. ``log_x``: a logarithmic x axis (positive values).
    """
    target = _check_path(path)
    tol = _tolerance(tol)
    xs = _floats("x", x, ndim=1)
    if xs.size < 2:
        raise InputError(f"x: expected at least 2 values, got {xs.size}")
    _finite("x", xs)
    if log_x and np.any(xs <= 0):
        raise InputError("x: a logarithmic axis needs positive values")
    g = _floats("growth", growth)
    if g.ndim == 1:
        g = g[:, None]
    if g.ndim != 2 or g.shape[0] != xs.size:
        raise InputError(f"growth: expected shape (n,) or (n, k) with n = len(x) = {xs.size}, got {g.shape}")
    if labels is None:
        labels = [None] * g.shape[1] if g.shape[1] == 1 else [f"curve {j + 1}" for j in range(g.shape[1])]
    elif isinstance(labels, str) or len(labels) != g.shape[1]:
        raise InputError(f"labels: expected {g.shape[1]} names (one per column of growth)")
    for name, label in (("xlabel", xlabel), ("ylabel", ylabel)):
        if not isinstance(label, str):
            raise InputError(f"{name}: expected a string (with units)")
    if marker is not None:
        try:
            marker = (float(marker[0]), str(marker[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError("marker: expected a pair (value, label)") from None
    sort = np.argsort(xs, kind="stable")
    xs, g = xs[sort], g[sort]
    if np.any(np.diff(xs) == 0):
        raise InputError("x: values must be distinct")
    with _style():
        fig = _growth_curve_figure(xs, g, xlabel, ylabel, labels, title, log_x, tol, marker)
        return _write_figure(fig, target)


def _growth_curve_figure(xs, g, xlabel, ylabel, labels, title, log_x, tol, marker) -> Figure:
    fig = _new_figure(7.0, 4.0)
    ax = fig.subplots()
    if log_x:
        ax.set_xscale("log")
    ax.axhline(0.0, color="0.55", linewidth=0.7, zorder=1)
    for j in range(g.shape[1]):
        colour = _BRANCH_COLOURS[j % len(_BRANCH_COLOURS)]
        crossings = stability_crossings(xs, g[:, j], tol=tol)
        name = labels[j]
        if crossings.size:
            where = ", ".join(f"{c:.4g}" for c in crossings[:3]) + (" …" if crossings.size > 3 else "")
            name = f"{name}: σ = 0 at {where}" if name else f"σ = 0 at {where}"
        ax.plot(xs, g[:, j], color=colour, label=name, zorder=2, gid=f"curve:{j}")
        for c in crossings:
            ax.axvline(c, color=colour, linestyle="--", linewidth=0.9, zorder=1)
    ax.set_xlim(xs[0], xs[-1])
    finite = g[np.isfinite(g)]
    if finite.size == 0 or np.max(np.abs(finite)) <= tol:
        ax.set_ylim(-1.0, 1.0)
    # shade where the brake is unstable, not the whole half-plane σ > 0
    with np.errstate(invalid="ignore"):
        largest = np.where(np.isfinite(g), g, -np.inf).max(axis=1)
    largest = np.where(np.isfinite(largest), largest, np.nan)
    spans = unstable_intervals(xs, largest, tol=tol)
    for a, b in spans:
        ax.axvspan(a, b, color="#fcecec", zorder=0, linewidth=0, gid="unstable-span")
    if marker is not None:
        ax.axvline(marker[0], color="black", linestyle=":", linewidth=1.2, zorder=4, gid="configured",
                   label=marker[1])
    handles, names = ax.get_legend_handles_labels()
    if spans:
        handles.append(Patch(facecolor="#fcecec", edgecolor="none"))
        names.append("unstable (σ > 0)")
    if any(names):
        ax.legend(handles, names, loc="best", framealpha=0.9)
    _math_offsets(ax, not log_x, True)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, linewidth=0.4, color="0.85")
    return fig


# --------------------------------------------------------------------------------------------
# 3. coupled mode-shape pair (the paper's Figs. 2-5)


_SHOE_KEYS = ("name", "phi", "radius", "u", "v")


def _check_component(name: str, data, keys: tuple[str, ...]) -> dict:
    if not isinstance(data, Mapping):
        raise InputError(f"{name}: expected a mapping with keys {', '.join(keys)}")
    unknown = [key for key in data if key not in keys]
    if unknown:
        raise InputError(f"{name}: unknown key {unknown[0]!r}; allowed: {', '.join(keys)}")
    missing = [key for key in keys if key not in data]
    if missing:
        raise InputError(f"{name}.{missing[0]}: required")
    phi = _floats(f"{name}.phi", data["phi"], ndim=1)
    if phi.size < 2:
        raise InputError(f"{name}.phi: expected at least 2 angles, got {phi.size}")
    _finite(f"{name}.phi", phi)
    out = {"phi": phi}
    for key in ("u", "v"):
        values = _floats(f"{name}.{key}", data[key])
        _shape(f"{name}.{key}", values, (2, phi.size), "(2 panels, len(phi))")
        _finite(f"{name}.{key}", values)
        out[key] = values
    return out


def _check_shapes(drum_radius, drum, shoes):
    try:
        radius = float(drum_radius)
    except (TypeError, ValueError):
        raise InputError("drum_radius: expected a positive length in metres") from None
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"drum_radius: expected a positive length in metres, got {drum_radius!r}")
    ring = _check_component("drum", drum, ("phi", "u", "v"))
    if isinstance(shoes, Mapping) or not isinstance(shoes, Sequence):
        raise InputError("shoes: expected a list of mappings (name, phi, radius, u, v)")
    checked = []
    for i, shoe in enumerate(shoes):
        entry = _check_component(f"shoes[{i}]", shoe, _SHOE_KEYS)
        try:
            r = float(shoe["radius"])
        except (TypeError, ValueError):
            raise InputError(f"shoes[{i}].radius: expected a positive length in metres") from None
        if not (math.isfinite(r) and r > 0):
            raise InputError(f"shoes[{i}].radius: expected a positive length in metres, got {shoe['radius']!r}")
        entry["radius"] = r
        entry["name"] = str(shoe["name"])
        checked.append(entry)
    return radius, ring, checked


def displacement_scale(drum_radius: float, drum: Mapping, shoes: Sequence[Mapping],
                       fraction: float = SHAPE_FRACTION) -> float:
    """The exaggeration factor s of :func:`mode_shape_pair`'s automatic scale.

    s makes the largest displacement magnitude √(u² + v²) over both panels and all components
    (drum and every shoe) equal to ``fraction`` × ``drum_radius``; 1.0 if nothing moves.
    Arguments as in :func:`mode_shape_pair`.
    """
    radius, ring, checked = _check_shapes(drum_radius, drum, shoes)
    return _auto_scale(radius, ring, checked, fraction)


def _auto_scale(radius, ring, shoes, fraction) -> float:
    largest = max(float(np.max(np.hypot(part["u"], part["v"]))) for part in [ring, *shoes])
    return fraction * radius / largest if largest > 0 else 1.0


def _polar(radius: float, phi: np.ndarray, u: np.ndarray, v: np.ndarray, scale: float):
    """Cartesian points of (r + s·u, φ + s·v/r): v moves a point along the circumference."""
    r = radius + scale * u
    angle = phi + scale * v / radius
    return r * np.cos(angle), r * np.sin(angle)


def _closed(phi: np.ndarray, *rows: np.ndarray):
    """Append the first point so the ring is drawn closed (unless it already is)."""
    if abs(((phi[-1] - phi[0]) % (2 * np.pi))) < 1e-9:
        return (phi, *rows)
    return (np.append(phi, phi[0] + 2 * np.pi), *(np.append(row, row[0]) for row in rows))


def mode_shape_pair(
    path,
    *,
    drum_radius: float,
    drum: Mapping,
    shoes: Sequence[Mapping],
    frequency_hz,
    title: str | None = None,
    scale: float | None = None,
    panel_labels: Sequence[str] = ("(a)", "(b)"),
    unstable: Mapping | None = None,
) -> Path:
    """Write a coupled mode-shape pair (the paper's Figs. 2-5) to ``path``; return the path.

    Two side-by-side panels — the two members of a doublet, or the real and imaginary parts of
    a complex mode — each draw the undeformed brake (drum ring at ``drum_radius``, shoe arcs at
    their neutral radii; thin grey) and the deformed drum and shoes.

    ``drum``: mapping ``phi`` (N,) drum angles (rad), ``u``, ``v`` (2, N) radial and
    circumferential displacements for panel 0 and panel 1 (the ring is closed automatically).
    ``shoes``: list of mappings ``name`` (e.g. "leading", "trailing"), ``phi`` (M,) drum angles
    of the shoe's points, ``radius`` (its neutral radius, m), ``u``, ``v`` (2, M).
    A point is drawn at polar (r + s·u, φ + s·v/r). ``scale`` s: exaggeration factor; default
    from :func:`displacement_scale` (largest |(u, v)| drawn as 15 % of the drum radius). One s
    for both panels and all parts, so relative amplitudes are honest. The figure states the
    scale as "max displacement drawn as N % of the drum radius".
    ``frequency_hz``: one frequency (Hz) for the pair, or two (one per panel, a split doublet).

    ``unstable``: optional second row, a complex (flutter) mode beside the pair: a mapping
    ``drum``, ``shoes`` as above with rows (real part, imaginary part) of the complex shape — the
    mode at two instants a quarter period apart — and ``frequency_hz``, ``growth_rate`` (1/s),
    ``mu`` (the friction it is taken at). Its own automatic scale (a complex shape's amplitude
    is arbitrary), or ``scale`` for both rows.
    """
    target = _check_path(path)
    radius, ring, checked = _check_shapes(drum_radius, drum, shoes)
    freqs = _floats("frequency_hz", frequency_hz)
    if freqs.ndim == 0:
        freqs = np.array([float(freqs)] * 2)
    if freqs.shape != (2,):
        raise InputError(f"frequency_hz: expected one frequency or two (one per panel), got shape {freqs.shape}")
    _finite("frequency_hz", freqs)
    if scale is None:
        s = _auto_scale(radius, ring, checked, SHAPE_FRACTION)
    else:
        s = _nonnegative("scale", scale)
    if isinstance(panel_labels, str) or len(panel_labels) != 2:
        raise InputError("panel_labels: expected two strings")
    second = None
    if unstable is not None:
        keys = ("drum", "shoes", "frequency_hz", "growth_rate", "mu")
        if not isinstance(unstable, Mapping) or set(unstable) != set(keys):
            raise InputError(f"unstable: expected a mapping with keys {', '.join(keys)}")
        _, uring, ushoes = _check_shapes(radius, unstable["drum"], unstable["shoes"])
        numbers = {}
        for key in ("frequency_hz", "growth_rate", "mu"):
            value = _floats(f"unstable.{key}", unstable[key], ndim=0)
            _finite(f"unstable.{key}", value)
            numbers[key] = float(value)
        us = _auto_scale(radius, uring, ushoes, SHAPE_FRACTION) if scale is None else s
        second = dict(ring=uring, shoes=ushoes, s=us, **numbers)
    with _style():
        fig = _mode_shape_figure(radius, ring, checked, freqs, title, s, tuple(map(str, panel_labels)), second)
        return _write_figure(fig, target)


def _largest(ring, shoes) -> float:
    return max(float(np.max(np.hypot(part["u"], part["v"]))) for part in [ring, *shoes])


def _scale_statement(radius: float, rows) -> str:
    """ "max displacement drawn as 15 % of the drum radius" (per row if they differ)."""
    percents = [100.0 * s * _largest(ring, shoes) / radius for ring, shoes, s in rows]
    if len({f"{p:.3g}" for p in percents}) == 1:
        return f"max displacement drawn as {percents[0]:.3g} % of the drum radius"
    each = " and ".join(f"{p:.3g} % ({'top' if i == 0 else 'bottom'} row)" for i, p in enumerate(percents))
    return f"max displacement drawn as {each} of the drum radius"


def _shoe_colour(name: str, index: int) -> str:
    key = name.lower().split()[0] if name.strip() else ""
    return _SHOE_COLOURS.get(key, _OTHER_SHOE_COLOURS[index % len(_OTHER_SHOE_COLOURS)])


def _draw_shape(ax, radius, ring, shoes, panel: int, s: float, extent: float) -> None:
    """One panel: the undeformed brake in grey, row ``panel`` of the displacements drawn ×s."""
    phi, u, v = _closed(ring["phi"], ring["u"][panel], ring["v"][panel])
    ax.plot(*_polar(radius, phi, 0 * u, 0 * v, 0.0), color=_UNDEFORMED, linewidth=0.7, zorder=1)
    ax.plot(*_polar(radius, phi, u, v, s), color=_DRUM, linewidth=1.8, zorder=3, gid="drum")
    for i, shoe in enumerate(shoes):
        colour = _shoe_colour(shoe["name"], i)
        sphi, su, sv, r = shoe["phi"], shoe["u"][panel], shoe["v"][panel], shoe["radius"]
        ax.plot(*_polar(r, sphi, 0 * su, 0 * sv, 0.0), color=_UNDEFORMED, linewidth=0.7, zorder=1)
        ax.plot(*_polar(r, sphi, su, sv, s), color=colour, linewidth=1.8, zorder=3, gid=f"shoe:{shoe['name']}")
        mid = sphi[sphi.size // 2]
        ax.text(0.70 * r * math.cos(mid), 0.70 * r * math.sin(mid), shoe["name"], color=colour,
                ha="center", va="center", fontsize=7.5)
    ax.plot([0], [0], marker="+", color="0.5", markersize=6, zorder=1)
    ax.set_aspect("equal")
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_axis_off()


def _extent(radius, ring, shoes, s) -> float:
    extent = radius
    for part, r in [(ring, radius), *((shoe, shoe["radius"]) for shoe in shoes)]:
        extent = max(extent, float(np.max(r + s * np.abs(part["u"]))))
    return extent * 1.06


def _mode_shape_figure(radius, ring, shoes, freqs, title, s, panel_labels, unstable=None) -> Figure:
    rows = 1 if unstable is None else 2
    fig = _new_figure(7.0, 4.0 if rows == 1 else 7.4)
    axes = np.atleast_2d(fig.subplots(rows, 2))
    extent = _extent(radius, ring, shoes, s)
    if unstable is not None:
        extent = max(extent, _extent(radius, unstable["ring"], unstable["shoes"], unstable["s"]))
    same = freqs[0] == freqs[1]
    for panel, ax in enumerate(axes[0]):
        _draw_shape(ax, radius, ring, shoes, panel, s, extent)
        # every panel names its frequency, whatever the caller's title says
        ax.set_title(f"{panel_labels[panel]}  f = {freqs[panel]:.1f} Hz")
    scaled = [(ring, shoes, s)]
    if unstable is not None:
        u = unstable
        for panel, ax in enumerate(axes[1]):
            _draw_shape(ax, radius, u["ring"], u["shoes"], panel, u["s"], extent)
        axes[1, 0].set_title(f"(c)  flutter mode at μ = {u['mu']:.4g}: real part\n"
                             f"f = {u['frequency_hz']:.1f} Hz, σ = {u['growth_rate']:.3g} 1/s", fontsize=8.5)
        axes[1, 1].set_title("(d)  imaginary part\n(the same mode a quarter period later)", fontsize=8.5)
        scaled.append((u["ring"], u["shoes"], u["s"]))

    handles = [Line2D([], [], color=_DRUM, linewidth=1.8, label="drum")]
    for i, shoe in enumerate(shoes):
        handles.append(Line2D([], [], color=_shoe_colour(shoe["name"], i), linewidth=1.8,
                              label=f"{shoe['name']} shoe" if "shoe" not in shoe["name"].lower() else shoe["name"]))
    handles.append(Line2D([], [], color=_UNDEFORMED, linewidth=0.7, label="undeformed"))
    # the scale heads the legend: it belongs to every line drawn
    legend = fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), frameon=False,
                        title=_scale_statement(radius, scaled), title_fontsize=7)
    legend.get_title().set_color("0.35")
    heading = title or (f"Calculated mode shape pair at f = {freqs[0]:.1f} Hz" if same
                        else "Calculated mode shape pair")
    fig.suptitle(heading, fontsize=10)
    return fig
