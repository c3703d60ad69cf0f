"""Resonance-safe special functions of the block closed forms, and their numeric twins.

- ``Sinc(x) = sin(x)/x`` (1 at 0) is the codegen's own (:class:`brakegen.codegen.spec.Sinc`):
  the trigonometric difference-frequency factor sin((a − b)h)/(a − b) = h·Sinc((a − b)h).
- ``Tanhc(x) = tanh(x)/x`` (1 at 0), also the codegen's own (:class:`brakegen.codegen.spec.Tanhc`,
  with NumPy and C printers): the hyperbolic difference-frequency factor.
  Two shoe modes i, j carry cosh(aψ)/N_a and cosh(bψ)/N_b (a = λ3 of i, b = λ3 of j, N the
  normaliser cosh or sinh at the arc end), and the product integrates to a term
  sinh((a − b)h)/((a − b) N_a N_b). With t = tanh, sinh((a − b)h)/(cosh ah cosh bh) =
  t(ah) − t(bh) = (1 − t(ah) t(bh))·tanh((a − b)h), so the term is
  h·(1 − t_a t_b)·Tanhc((a − b)h)·(C_a C_b/(N_a N_b)): exact at a = b (i = j or equal λ3), no
  division by a − b, and nothing that grows with λ3 h.

``NUMPY`` and ``MPMATH`` are the lambdify namespaces for these two functions (tests and the
reference evaluator; the generated kernels ``brakegen_blocks`` use the codegen's printers).
"""

from __future__ import annotations

import mpmath
import numpy as np

from brakegen.codegen.spec import Sinc, Tanhc

__all__ = ["Sinc", "Tanhc", "NUMPY", "MPMATH", "np_sinc", "np_tanhc"]


# Below |x| = 1e-3 the 4-term series is exact to < 1e-18 relative (next terms x⁶/5040, 17x⁶/315).
_SMALL = 1e-3


def np_sinc(x):
    """sin(x)/x, 1 at 0, to round-off for every real x (series below |x| = 1e-3)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SMALL
    safe = np.where(small, 1.0, x)
    x2 = x * x
    return np.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, np.sin(safe) / safe)


def np_tanhc(x):
    """tanh(x)/x, 1 at 0, to round-off for every real x (series below |x| = 1e-3)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SMALL
    safe = np.where(small, 1.0, x)
    x2 = x * x
    return np.where(small, 1.0 - x2 / 3.0 + 2.0 * x2 * x2 / 15.0, np.tanh(safe) / safe)


def _mp_sinc(x):
    return mpmath.mpf(1) if x == 0 else mpmath.sin(x) / x


def _mp_tanhc(x):
    return mpmath.mpf(1) if x == 0 else mpmath.tanh(x) / x


NUMPY = {"Sinc": np_sinc, "Tanhc": np_tanhc}
MPMATH = {"Sinc": _mp_sinc, "Tanhc": _mp_tanhc}
