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

Memory: points are processed ``chunk`` at a time; nothing of size of the grid is held except
the slow combinations' matrices (4×4 per order per combination).
"""

from __future__ import annotations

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


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its TOML key and the values it takes (SI / degrees as in files)."""

    key: str
    values: np.ndarray

    @property
    def fast(self) -> bool:
        return self.key in FRICTION_KEYS or self.key in LINING_KEYS


def parse_vary(text: str) -> Axis:
    """``NAME=START:STOP:COUNT`` (linear), ``NAME=START:STOP:COUNT:log`` (geometric) or ``NAME=V1,V2,…``."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise InputError(f"--vary {text!r}: expected NAME=START:STOP:COUNT (e.g. friction=0:1:101)")
    try:
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("lin", "log")):
                raise ValueError
            start, stop = float(parts[0]), float(parts[1])
            count = int(parts[2])
            scale = parts[3] if len(parts) == 4 else "lin"
        else:
            values = np.array([float(v) for v in spec.split(",")])
            start = stop = None
    except ValueError:
        raise InputError(
            f"--vary {text!r}: expected NAME=START:STOP:COUNT[:log] with numbers and an integer "
            "COUNT >= 1, or NAME=V1,V2,..."
        ) from None
    if start is not None:
        if count < 1:
            raise InputError(f"--vary {text!r}: COUNT must be an integer >= 1")
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise InputError(f"--vary {text!r}: START and STOP must be finite")
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise InputError(f"--vary {text!r}: a log axis needs START > 0 and STOP > 0")
            values = np.geomspace(start, stop, count)
        else:
            values = np.linspace(start, stop, count)
    if not np.all(np.isfinite(values)):
        raise InputError(f"--vary {text!r}: values must be finite")
    if name == "model.friction":
        name = "friction"
    return Axis(name, values)


def check_axes(brake: Brake, axes: list[Axis]) -> None:
    """Validate keys and values before any computation (every value through ``with_value``)."""
    from brakegen.params import SWEEPABLE_KEYS

    seen = set()
    for axis in axes:
        if axis.key != "friction" and axis.key not in SWEEPABLE_KEYS:
            allowed = ", ".join(["friction", *SWEEPABLE_KEYS])
            raise InputError(f"--vary {axis.key}: not a sweepable key (allowed: {allowed})")
        if axis.key in seen:
            raise InputError(f"--vary {axis.key}: given twice")
        seen.add(axis.key)
        # Validation is per value; for a linear or geometric fast axis the end points bound all.
        values = axis.values if not axis.fast else np.unique(axis.values[[0, -1]])
        for value in values:
            try:
                brake.with_value(axis.key, float(value))
            except InputError as exc:
                raise InputError(f"--vary {axis.key}: {exc}") from None
    size = math.prod(len(a.values) for a in axes)
    if size > MAX_POINTS:
        raise InputError(f"--vary: the grid has {size} points; at most {MAX_POINTS} are allowed")


@dataclass
class Chunk:
    """Results for points ``start … start + len - 1`` (C order over the axes)."""

    start: int
    coords: list[np.ndarray]  # one array per axis: the value of that axis at each point
    growth_rate: np.ndarray  # (orders, n) largest real part of the eigenvalues, 1/s
    frequency_hz: np.ndarray  # (orders, n) frequency of that eigenvalue, Hz


def grid_size(axes: list[Axis]) -> int:
    return math.prod(len(a.values) for a in axes)


def run(brake: Brake, axes: list[Axis], orders=None, chunk: int = 65536, backend: str = "numpy",
        progress=None) -> Iterator[Chunk]:
    """Evaluate the sweep: an iterator of :class:`Chunk` results in order.

    Validation and the kernels of every slow combination happen here, before the first chunk
    is asked for — so bad input (e.g. two slow axes that together overlap the shoes) is
    reported before any output is written. ``progress(done, total)``, if given, is called as
    the slow combinations are evaluated (≈ 1 ms each: characteristic values and kernels).
    """
    check_axes(brake, axes)
    orders = list(brake.model.drum_orders if orders is None else orders)
    shape = tuple(len(a.values) for a in axes)
    slow = [i for i, a in enumerate(axes) if not a.fast]

    # Matrices of every slow combination, per order: arrays (n_slow, orders, 4, 4).
    models = []
    n_slow = math.prod(shape[i] for i in slow)
    for done, combo in enumerate(itertools.product(*(range(shape[i]) for i in slow))):
        if progress is not None:
            progress(done, n_slow)
        variant = brake
        for i, j in zip(slow, combo):
            variant = variant.with_value(axes[i].key, float(axes[i].values[j]))
        models.append(assemble(variant, orders, backend=backend))
    M = np.array([[m.M for m in ms] for ms in models])
    K = np.array([[m.K for m in ms] for ms in models])
    A = np.array([[m.A for m in ms] for ms in models])
    B = np.array([[m.B for m in ms] for ms in models])
    damped = any(m.C is not None for ms in models for m in ms)
    C = np.array([[m.C if m.C is not None else np.zeros((4, 4)) for m in ms] for ms in models]) if damped else None

    return _chunks(brake, axes, len(orders), shape, slow, M, K, A, B, C, chunk)


def _chunks(brake, axes, n_orders, shape, slow, M, K, A, B, C, chunk) -> Iterator[Chunk]:
    from brakegen.stability import growth_rates

    slow_shape = tuple(shape[i] for i in slow)
    lining = brake.lining
    sign = brake.model.rotation_sign
    total = math.prod(shape)
    for start in range(0, total, chunk):
        flat = np.arange(start, min(start + chunk, total))
        index = np.unravel_index(flat, shape) if shape else ()
        coords = [axes[i].values[index[i]] for i in range(len(axes))]
        values = {a.key: c for a, c in zip(axes, coords)}
        mu = sign * np.asarray(values.get("friction", brake.model.friction), dtype=float)
        E = values.get("lining.E", lining.E)
        width = values.get("lining.width", lining.width)
        radius = values.get("lining.contact_radius", lining.contact_radius)
        thickness = values.get("lining.thickness", lining.thickness)
        L = np.broadcast_to(np.asarray(E * width * radius / thickness, dtype=float), flat.shape)
        mu = np.broadcast_to(mu, flat.shape)
        # Without slow axes every point shares one set of matrices: broadcast, don't gather.
        s = np.ravel_multi_index(tuple(index[i] for i in slow), slow_shape) if slow else 0
        sigma = np.empty((n_orders, flat.size))
        freq = np.empty((n_orders, flat.size))
        for k in range(n_orders):
            Kk = K[s, k] - L[:, None, None] * A[s, k] - (L * mu)[:, None, None] * B[s, k]
            g, w = growth_rates(M[s, k], Kk, None if C is None else C[s, k])
            sigma[k] = g
            freq[k] = np.abs(w) / (2 * np.pi)
        yield Chunk(start, coords, sigma, freq)
