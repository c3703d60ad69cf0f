"""How the shoe's characteristic values λ1, λ3 move with its half arc h: dλ1/dh, dλ3/dh.

Method "exact": implicit differentiation of the characteristic equation (SPEC §2, eq. 15/16),
written as in :func:`brakegen.shoe._residual` without poles, in x = λ1·h, y = λ3·h with
λ3 = √(λ1² − 2)::

    symmetric:      R = x sin x + (y tanh y) cos x = 0
    antisymmetric:  R = x cos x − (y coth y) sin x = 0

G(λ1, h) = R(λ1 h, λ3(λ1) h) = 0 gives dλ1/dh = −G_h / G_λ1 with G_h = λ1 R_x + λ3 R_y and
G_λ1 = h (R_x + (λ1/λ3) R_y); then dλ3/dh = (λ1/λ3) dλ1/dh (from λ1² − λ3² = 2).

Methods "improved" and "okamura" are closed forms in the arc: their derivative is taken by the
complex step through the same functions (exact to rounding, no subtraction).
"""

from __future__ import annotations

import math

import numpy as np

from brakegen import shoe


def _tanh_term(y: float) -> tuple[float, float]:
    """(y tanh y, d(y tanh y)/dy)."""
    t = math.tanh(y)
    return y * t, t + y * (1.0 - t * t)


def _coth_term(y: float) -> tuple[float, float]:
    """(y coth y, d(y coth y)/dy), finite as y → 0 (1 and 2y/3 there)."""
    if y < 1e-4:
        return 1.0 + y * y / 3.0, 2.0 * y / 3.0
    s = math.sinh(y)
    return y * math.cosh(y) / s, (s * math.cosh(y) - y) / (s * s)


def dlam_dh(lam1: float, lam3: float, half_arc: float, family: str, method: str = "exact",
            order: int = 1) -> tuple[float, float]:
    """(dλ1/dh, dλ3/dh) per radian of half arc h, at the characteristic values (λ1, λ3) of
    ``method`` (``order``: the mode order, used by the closed-form methods only)."""
    if method != "exact":
        return _closed_form_derivative(half_arc, order, family, method)
    h = half_arc
    x, y = lam1 * h, lam3 * h
    if family == "symmetric":
        f, df = _tanh_term(y)
        R_x = math.sin(x) + x * math.cos(x) - f * math.sin(x)
        R_y = df * math.cos(x)
    else:
        f, df = _coth_term(y)
        R_x = math.cos(x) - x * math.sin(x) - f * math.cos(x)
        R_y = -df * math.sin(x)
    G_h = lam1 * R_x + lam3 * R_y
    G_l = h * (R_x + (lam1 / lam3) * R_y)
    d1 = -G_h / G_l
    return d1, (lam1 / lam3) * d1


def _closed_form_derivative(half_arc: float, order: int, family: str, method: str) -> tuple[float, float]:
    """Complex step of the paper's closed forms (functions of the arc g = 2h; d/dh = 2 d/dg)."""
    g = 2.0 * half_arc
    step = 1e-30 * g
    fn = shoe._improved if method == "improved" else shoe._okamura
    l1, l3 = fn(np.array(g + 1j * step), np.array(float(order)), family)
    return 2.0 * float(np.imag(l1)) / step, 2.0 * float(np.imag(l3)) / step
