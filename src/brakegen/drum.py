"""The drum as a thin inextensible ring in in-plane flexure (SPEC §3).

For drum order S >= 2 (S = 0, 1 are rigid or extensional motions and are excluded) the ring
has the classical inextensional frequencies, each a degenerate doublet::

    ω_S² = (E I / (ρ A l⁴)) · S² (S² − 1)² / (S² + 1)

with E in Pa, ρ in kg/m³, A (cross-section area) in m², I (in-plane second moment) in m⁴ and
l (neutral radius) in m; ω in rad/s.
"""

from __future__ import annotations

import math

import numpy as np

from brakegen.errors import InputError


def _check_orders(orders) -> np.ndarray:
    o = np.asarray(orders)
    if o.dtype.kind not in "iuf" or o.size == 0:
        raise InputError(f"orders {orders!r} must be integers >= 2")
    of = o.astype(float)
    ok = np.isfinite(of) & (of == np.round(of)) & (of >= 2)
    if not np.all(ok):
        bad = o[~ok].ravel()[0].item()
        raise InputError(f"orders: {bad!r} is not allowed; drum orders are integers >= 2 "
                         "(S = 0, 1 are not flexural)")
    return of


def _check_positive(**values) -> None:
    for name, value in values.items():
        try:
            v = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name} {value!r} must be a finite number > 0") from None
        ok = np.isfinite(v) & (v > 0)
        if not np.all(ok):
            raise InputError(f"{name} {v[~ok].ravel()[0].item()!r} must be a finite number > 0")


def ring_angular_frequencies(E, rho, radius, area, inertia, orders):
    """ω_S in rad/s for each drum order S (broadcasts over all inputs)."""
    _check_positive(E=E, rho=rho, radius=radius, area=area, inertia=inertia)
    s2 = _check_orders(orders) ** 2
    k2 = np.asarray(E, float) * inertia / (np.asarray(rho, float) * area * np.asarray(radius, float) ** 4)
    return np.sqrt(k2 * s2 * (s2 - 1.0) ** 2 / (s2 + 1.0))


def ring_frequencies(E, rho, radius, area, inertia, orders):
    """Bare-ring natural frequencies in Hz for drum orders S (integers >= 2), vectorised.

    ``radius`` is the neutral radius l in m; the other units as in the module docstring.
    Returns an array of the broadcast shape (a float for scalar inputs).
    """
    f = ring_angular_frequencies(E, rho, radius, area, inertia, orders) / (2.0 * math.pi)
    return float(f) if np.ndim(f) == 0 else f
