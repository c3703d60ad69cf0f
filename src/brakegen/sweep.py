"""Stability sweeps over parameter grids, in chunks of bounded memory.

A sweep is the Cartesian product of axes, each a TOML key (``lining.E``, ``leading.arc``,
``friction`` …) with a 1-D array of values. Points are numbered in C order over the axes as
given (the last axis varies fastest).

Why it is fast: μ and the lining stiffness L enter eq. 11 only through K − L·A − μ·L·B, with A
and B independent of both. Axes of friction and of the lining (``friction``, ``lining.*``) are
*fast*: they cost one small matrix expression per point. Every other axis is *slow*: the
kernels (and the shoes' characteristic values) are evaluated once per combination of the slow
axes' values. The eigenvalue work per point goes through
:func:`brakegen.stability.growth_rates`, whose closed-form path falls back to LAPACK where it is
ill-conditioned.

Memory: points are processed ``chunk`` at a time and nothing of the size of the grid is held.
When the slow axes come first on the command line (the usual ``--vary shoe.E=… --vary
friction=…``), the points of one chunk share a contiguous run of slow combinations, so those
are evaluated per chunk (at most :data:`SLOW_BLOCK` at a time) and dropped: memory does not
depend on the number of slow values. When a fast axis precedes a slow one the output order
cycles through the slow combinations, so their matrices are evaluated once and held — up to
:data:`MAX_HELD` combinations × drum orders (≈ 25 MB), beyond which the sweep is refused with
the advice to put the slow axes first.

Validation happens before any array of the grid's size exists and before the first row: the
grid size from the axis specs (COUNT parsed as an integer), then every list value, the end
points of every START:STOP:COUNT fast axis (its values lie between them, and the validity of a
lining or friction value is an interval), and every combination of the slow axes (those can be
invalid only together, e.g. two arcs that overlap).
"""

from __future__ import annotations

import decimal
import itertools
import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from brakegen.assembly import assemble
from brakegen.errors import InputError
from brakegen.params import Brake

#: Keys that only change μ or the lining stiffness L (no kernel re-evaluation).
FRICTION_KEYS = ("friction", "model.friction")
LINING_KEYS = ("lining.E", "lining.thickness", "lining.width", "lining.contact_radius")

#: Largest grid a sweep accepts (points); memory does not grow with it.
MAX_POINTS = 10_000_000
#: Most slow combinations evaluated at once when streaming (≈ 2.5 kB each for four orders).
SLOW_BLOCK = 256
#: Most (slow combination × drum order) matrix sets held when they cannot be streamed.
MAX_HELD = 40_000


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its TOML key and the values it takes (SI / degrees as in files).

    ``ranged``: the values are a START:STOP:COUNT range (monotone between the end points), so a
    fast axis is validated at its ends; a list is validated value by value.
    """

    key: str
    values: np.ndarray
    ranged: bool = False

    @property
    def fast(self) -> bool:
        return self.key in FRICTION_KEYS or self.key in LINING_KEYS


_SYNTAX = ("expected NAME=START:STOP:COUNT[:log] with numbers and an integer COUNT >= 1, "
           "or NAME=V1,V2,...")


def _parse_spec(text: str):
    """(name, count, make): the axis's key, its number of values and a function building them —
    so the grid size is known before any array is allocated."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise InputError(f"--vary {text!r}: expected NAME=START:STOP:COUNT (e.g. friction=0:1:101)")
    if name == "model.friction":
        name = "friction"
    if ":" in spec:
        parts = spec.split(":")
        try:
            if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("lin", "log")):
                raise ValueError
            start, stop = float(parts[0]), float(parts[1])
            count = int(parts[2])
        except ValueError:
            raise InputError(f"--vary {text!r}: {_SYNTAX}") from None
        scale = parts[3] if len(parts) == 4 else "lin"
        if count < 1:
            raise InputError(f"--vary {text!r}: COUNT must be an integer >= 1")
        if count > MAX_POINTS:
            raise InputError(f"--vary {text!r}: COUNT = {count}; a grid has at most {MAX_POINTS} points")
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise InputError(f"--vary {text!r}: START and STOP must be finite")
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise InputError(f"--vary {text!r}: a log axis needs START > 0 and STOP > 0")
            return name, count, True, lambda: np.geomspace(start, stop, count)
        return name, count, True, lambda: linear_values(parts[0], parts[1], count)
    count = spec.count(",") + 1
    if count > MAX_POINTS:
        raise InputError(f"--vary {name}: {count} values; a grid has at most {MAX_POINTS} points")
    try:
        values = [float(v) for v in spec.split(",")]
    except ValueError:
        raise InputError(f"--vary {text!r}: {_SYNTAX}") from None
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise InputError(f"--vary {text!r}: values must be finite (got {bad[0]})")
    return name, count, False, lambda: np.array(values)


#: Largest integer that float64 holds exactly, with every integer below it.
_EXACT_INT = 2 ** 53


def linear_values(start: str, stop: str, count: int) -> np.ndarray:
    """The values of a linear axis START:STOP:COUNT given as decimal texts: value k is the
    exact grid point start + k·(stop − start)/(count − 1) correctly rounded to float64, so a
    decimal grid prints as its decimals (``-0.9:0.9:7`` is −0.9, −0.6, −0.3, 0, 0.3, 0.6, 0.9;
    numpy's linspace gives −0.6000000000000001 … −1.1e-16 … 0.29999999999999993).

    With D a power of ten that makes A = start·D and B = stop·D integers, value k is
    (A·(count − 1) + (B − A)·k) / (D·(count − 1)): while every integer in it is below 2⁵³ each
    is exact in float64 and the one division rounds correctly. Otherwise (more digits than
    that) ``numpy.linspace``, whose values are within a few ulps of the same points (where
    stop − start overflows, start·(1 − t) + stop·t: linspace gave nan there).
    """
    a, b = float(start), float(stop)
    if count == 1:
        return np.array([a])
    try:
        da, db = decimal.Decimal(start.strip()), decimal.Decimal(stop.strip())
        exponent = min(da.as_tuple().exponent, db.as_tuple().exponent, 0)
        if exponent < -40:
            raise ValueError
        den = 10 ** (-exponent)
        ia, ib = int(da * den), int(db * den)
    except (decimal.InvalidOperation, ValueError, TypeError):
        ia = ib = den = None
    n1 = count - 1
    if (ia is None or ia != da * den or ib != db * den
            or max(abs(ia), abs(ib - ia), abs(ib)) * n1 >= _EXACT_INT or den * n1 >= _EXACT_INT):
        if not math.isfinite(b - a):  # ends near ±1.8e308 of opposite signs: linspace's step is inf
            t = np.arange(count) / n1
            return a * (1.0 - t) + b * t
        return np.linspace(a, b, count)
    k = np.arange(count, dtype=np.float64)
    values = (float(ia * n1) + float(ib - ia) * k) / float(den * n1)
    values[0], values[-1] = a, b
    return values


def parse_vary(text: str) -> Axis:
    """``NAME=START:STOP:COUNT`` (linear), ``NAME=START:STOP:COUNT:log`` (geometric) or ``NAME=V1,V2,…``."""
    name, _, ranged, make = _parse_spec(text)
    return Axis(name, make(), ranged)


def parse_axes(texts) -> list[Axis]:
    """Every ``--vary`` text as an :class:`Axis`; the grid size is checked against
    :data:`MAX_POINTS` from the specs, before any axis array is built."""
    specs = [_parse_spec(text) for text in texts]
    _check_size(math.prod(count for _, count, _, _ in specs))
    return [Axis(name, make(), ranged) for name, _, ranged, make in specs]


def _check_size(size: int) -> None:
    if size > MAX_POINTS:
        raise InputError(f"--vary: the grid has {size} points; at most {MAX_POINTS} are allowed")


def _shown(value: float) -> str:
    return f"{value:g}"


def check_axes(brake: Brake, axes: list[Axis]) -> None:
    """Validate keys, the grid size and values before any computation (each through
    ``with_value``, the parameter file's own checks; see the module docstring for which)."""
    from brakegen.params import SUPPORT_KEYS, SWEEPABLE_KEYS

    seen = set()
    for axis in axes:
        if axis.key in SUPPORT_KEYS and brake.model.ritz is None:
            raise InputError(f'--vary {axis.key}: a support spring of the Ritz model (model.basis = "ritz"); '
                             f"the paper model has no supports")
        if axis.key != "friction" and axis.key not in SWEEPABLE_KEYS + SUPPORT_KEYS:
            allowed = ", ".join(["friction", *SWEEPABLE_KEYS, *SUPPORT_KEYS])
            raise InputError(f"--vary {axis.key}: not a sweepable key (allowed: {allowed})")
        if axis.key in seen:
            raise InputError(f"--vary {axis.key}: given twice")
        seen.add(axis.key)
    _check_size(grid_size(axes))
    for axis in axes:
        values = axis.values[[0, -1]] if (axis.fast and axis.ranged) else axis.values
        for value in dict.fromkeys(values.tolist()):  # each distinct value once, in order
            try:
                brake.with_value(axis.key, float(value))
            except InputError as exc:
                raise InputError(f"--vary {axis.key} (value {_shown(value)}): {exc}") from None
    slow = [a for a in axes if not a.fast]
    if len(slow) > 1:  # combinations can be invalid where every value alone is fine
        for combo in itertools.product(*(a.values.tolist() for a in slow)):
            try:
                _variant(brake, slow, combo)
            except InputError as exc:
                where = ", ".join(f"{a.key}={_shown(v)}" for a, v in zip(slow, combo))
                raise InputError(f"--vary {where}: {exc}") from None


def _variant(brake: Brake, slow_axes, values) -> Brake:
    for axis, value in zip(slow_axes, values):
        brake = brake.with_value(axis.key, float(value))
    return brake


@dataclass
class Chunk:
    """Results for points ``start … start + len - 1`` (C order over the axes)."""

    start: int
    coords: list[np.ndarray]  # one array per axis: the value of that axis at each point
    growth_rate: np.ndarray  # (orders, n) largest real part of the eigenvalues, 1/s
    frequency_hz: np.ndarray  # (orders, n) frequency of that eigenvalue, Hz


def grid_size(axes: list[Axis]) -> int:
    return math.prod(len(a.values) for a in axes)


def _damped(brake: Brake, axes: list[Axis]) -> bool:
    """Whether any point of the grid has a non-zero damping ratio (then every point gets a C)."""
    swept = {a.key: a.values for a in axes}
    return any(
        np.any(np.asarray(swept.get(f"model.damping.{k}", getattr(brake.model.damping, k))) != 0)
        for k in ("drum", "leading", "trailing")
    )


class _SlowMatrices:
    """M, K, A, B (and C) of the slow combinations, per drum order: arrays (n, orders, 4, 4).

    ``hold=True`` evaluates every combination up front (the slow axes interleave with fast ones);
    otherwise :meth:`block` evaluates a contiguous run on demand and keeps only the last one.
    """

    def __init__(self, brake, slow_axes, orders, backend, damped):
        self.brake, self.axes, self.orders, self.backend, self.damped = brake, slow_axes, orders, backend, damped
        self.shape = tuple(len(a.values) for a in slow_axes)
        self.count = math.prod(self.shape)
        self._last = None  # (index, matrices) of the last combination evaluated

    def _one(self, j: int):
        if self._last is not None and self._last[0] == j:
            return self._last[1]
        index = np.unravel_index(j, self.shape) if self.shape else ()
        variant = _variant(self.brake, self.axes, [a.values[i] for a, i in zip(self.axes, index)])
        models = assemble(variant, self.orders, backend=self.backend)
        out = (
            [m.M for m in models], [m.K for m in models], [m.A for m in models], [m.B for m in models],
            [m.C if m.C is not None else np.zeros((4, 4)) for m in models],
        )
        self._last = (j, out)
        return out

    def block(self, lo: int, hi: int, progress=None):
        """Matrices of combinations lo … hi − 1 as (M, K, A, B, C), C None when undamped."""
        sets = []
        for j in range(lo, hi):
            if progress is not None:
                progress(j - lo, hi - lo)
            sets.append(self._one(j))
        M, K, A, B, C = (np.array([s[i] for s in sets]) for i in range(5))
        return M, K, A, B, (C if self.damped else None)


def run(brake: Brake, axes: list[Axis], orders=None, chunk: int = 65536, backend: str = "numpy",
        progress=None) -> Iterator[Chunk]:
    """Evaluate the sweep: an iterator of :class:`Chunk` results in order.

    Validation (:func:`check_axes`) happens here, before the first chunk is asked for — so bad
    input (e.g. two slow axes that together overlap the shoes) is reported before any output is
    written. ``progress(done, total)``, if given, is called as held slow combinations are
    evaluated (≈ 3 ms each: characteristic values and kernels); streamed ones are evaluated
    with their points.
    """
    check_axes(brake, axes)
    orders = list(brake.model.drum_orders if orders is None else orders)
    shape = tuple(len(a.values) for a in axes)
    slow = [i for i, a in enumerate(axes) if not a.fast]
    slow_axes = [axes[i] for i in slow]
    matrices = _SlowMatrices(brake, slow_axes, orders, backend, _damped(brake, axes))
    n_fast = math.prod(n for i, n in enumerate(shape) if i not in slow)
    stream = slow == list(range(len(slow)))  # slow axes lead: the point order is slow-major
    if stream:
        # at most SLOW_BLOCK slow combinations per chunk of points
        chunk = max(1, min(chunk, n_fast * SLOW_BLOCK))
        held = None
    else:
        if matrices.count * len(orders) > MAX_HELD:
            raise InputError(
                f"--vary: {matrices.count} combinations of the slow axes "
                f"({', '.join(a.key for a in slow_axes)}) after a fast axis need their matrices "
                f"held ({matrices.count} × {len(orders)} orders > {MAX_HELD}); give the slow axes "
                "first (before friction and lining.*), which streams them in bounded memory"
            )
        held = matrices.block(0, matrices.count, progress)
    return _chunks(brake, axes, len(orders), shape, slow, matrices, held, n_fast, chunk)


def fast_values(brake: Brake, axes: list[Axis], shape: tuple[int, ...], flat: np.ndarray):
    """For the grid points ``flat`` (C-order numbers): (their index per axis, each axis's value,
    the signed friction μ, the lining stiffness L in N/m per rad), μ and L of shape flat.shape —
    the axes' values where friction or a lining key is swept, the brake's own elsewhere."""
    lining = brake.lining
    index = np.unravel_index(flat, shape) if shape else ()
    coords = [axes[i].values[index[i]] for i in range(len(axes))]
    values = {a.key: c for a, c in zip(axes, coords)}
    mu = brake.model.rotation_sign * np.asarray(values.get("friction", brake.model.friction), dtype=float)
    E = values.get("lining.E", lining.E)
    width = values.get("lining.width", lining.width)
    radius = values.get("lining.contact_radius", lining.contact_radius)
    thickness = values.get("lining.thickness", lining.thickness)
    L = np.asarray(E * width * radius / thickness, dtype=float)
    return index, coords, np.broadcast_to(mu, flat.shape), np.broadcast_to(L, flat.shape)


def _chunks(brake, axes, n_orders, shape, slow, matrices, held, n_fast, chunk) -> Iterator[Chunk]:
    from brakegen.stability import growth_rates

    slow_shape = tuple(shape[i] for i in slow)
    total = math.prod(shape)
    for start in range(0, total, chunk):
        flat = np.arange(start, min(start + chunk, total))
        index, coords, mu, L = fast_values(brake, axes, shape, flat)
        if held is not None:
            M, K, A, B, C = held
            # Without slow axes every point shares one set of matrices: broadcast, don't gather.
            s = np.ravel_multi_index(tuple(index[i] for i in slow), slow_shape) if slow else 0
        else:
            # slow-major: the slow combination of point p is p // n_fast, a contiguous run here
            lo, hi = start // n_fast, (flat[-1]) // n_fast + 1
            M, K, A, B, C = matrices.block(lo, hi)
            s = flat // n_fast - lo if slow else 0
        sigma = np.empty((n_orders, flat.size))
        freq = np.empty((n_orders, flat.size))
        for k in range(n_orders):
            Kk = K[s, k] - L[:, None, None] * A[s, k] - (L * mu)[:, None, None] * B[s, k]
            g, w = growth_rates(M[s, k], Kk, None if C is None else C[s, k])
            sigma[k] = g
            freq[k] = np.abs(w) / (2 * np.pi)
        yield Chunk(start, coords, sigma, freq)
