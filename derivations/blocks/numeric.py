"""Numeric evaluators of the block kinds for tests: ``sympy.lambdify`` with NumPy or mpmath.

Not the generated kernels (those come from the codegen catalog): a plain, vectorised way to
evaluate a :class:`~derivations.blocks.kinds.Kind`'s closed forms — NumPy with the safe
``Sinc``/``Tanhc`` of :mod:`derivations.blocks.functions`, or mpmath at any precision.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from .functions import MPMATH, NUMPY
from .kinds import Kind, kind


@lru_cache(maxsize=None)
def _numpy(name: str):
    k = kind(name)
    return sp.lambdify(k.args, [e for _, e in k.outputs], modules=[NUMPY, "numpy"], cse=True)


def evaluate(k: Kind, **values) -> dict[str, np.ndarray]:
    """Every output of ``k`` at arrays of its arguments (by name; broadcast together)."""
    names = [a.name for a in k.args]
    missing = [n for n in names if n not in values]
    if missing:
        raise TypeError(f"{k.name}: missing arguments {missing}")
    arrays = [np.asarray(values[n], dtype=float) for n in names]
    shape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else ()
    with np.errstate(all="raise"):
        out = _numpy(k.name)(*arrays)
    return {n: np.broadcast_to(np.asarray(v, dtype=float), shape) for (n, _), v in zip(k.outputs, out)}


@lru_cache(maxsize=None)
def _mpmath(name: str):
    k = kind(name)
    return sp.lambdify(k.args, [e for _, e in k.outputs], modules=[MPMATH, "mpmath"])


def evaluate_mp(k: Kind, dps: int = 50, **values) -> dict[str, object]:
    """Every output of ``k`` at one point, in mpmath at ``dps`` digits (values: numbers or
    strings, converted to mpf at that precision)."""
    import mpmath

    f = _mpmath(k.name)
    with mpmath.workdps(dps):
        args = [mpmath.mpf(values[a.name]) for a in k.args]
        out = f(*args)
        return {n: mpmath.mpf(v) for (n, _), v in zip(k.outputs, out)}
