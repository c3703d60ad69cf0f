"""The brake shoe as a free-free circular curved beam (SPEC §2).

Field equation (radial displacement u = Φ(ψ)·f(t), tangential inertia neglected)::

    Φ'''' + 2Φ'' + (1 − Ω²)Φ = 0,   Ω = ω/K,   K² = E I / (ρ A l⁴)

Writing Ω = α², the characteristic values are λ1² = α² + 1 (cos/sin part) and λ3² = α² − 1
(cosh/sinh part), so λ1² − λ3² = 2 and ω = K α².

Conventions (team contract):

- ``arc`` is the shoe's opening angle g in **radians**; the half arc is h = g/2. The shoe-local
  angle ψ is measured from the arc middle, ψ ∈ [−h, h].
- Free ends: bending moment ∝ Φ'' + Φ = 0 and shear ∝ Φ''' + Φ' = 0 at ψ = ±h.
- ``family``: ``"symmetric"`` (Φ even, eq. 15: (λ1h)·tan(λ1h) = −(λ3h)·tanh(λ3h)) or
  ``"antisymmetric"`` (Φ odd, corrected eq. 16: (λ1h)·cot(λ1h) = +(λ3h)·coth(λ3h)).
- ``order`` n = 1, 2, … counts the flexible modes of a family from the lowest.
- Normalised shapes (bounded by ~1 on the arc for every order and arc)::

      symmetric:      Φ(ψ) = cosh(λ3ψ)/cosh(λ3h) + c·cos(λ1ψ),  c = (λ3²+1)/((λ1²−1)·cos(λ1h))
      antisymmetric:  Φ(ψ) = sinh(λ3ψ)/sinh(λ3h) + c·sin(λ1ψ),  c = (λ3²+1)/((λ1²−1)·sin(λ1h))

  c comes from the moment condition, so Φ'' + Φ = 0 at the ends holds for any λ's; the shear
  condition is what the characteristic equation enforces.

Methods for the characteristic values (the paper's Table 1):

- ``"exact"``: the roots of eq. 15 / 16, bracketed per branch of tan/cot (see
  :func:`_exact_scalar`) and solved with Brent's method to full double precision.
- ``"improved"``: the paper's closed form (SPEC §2).
- ``"okamura"``: the comparison column of Table 1, reconstructed from the printed numbers
  (antisymmetric family by analogy; nothing printed to compare with).

SciPy (``brentq``) is imported inside the exact solver only.
"""

from __future__ import annotations

import math

import numpy as np

from brakegen.errors import InputError

FAMILIES = ("symmetric", "antisymmetric")
METHODS = ("exact", "improved", "okamura")

#: Relative tolerance of the exact root in x = λ1·h (a few ulps).
_RTOL = 4.0 * np.finfo(float).eps

#: A Newton step of at most this relative size ends the exact solve (:func:`_exact`): the error
#: left is of the order of its square times |f''/2f'| (≈ 1e-20 of x), below one ulp.
_QUADRATIC = 1e-10


# --------------------------------------------------------------------------- validation


def _check_family(family: str) -> str:
    if family not in FAMILIES:
        raise InputError(f"family {family!r} is unknown; allowed: {', '.join(FAMILIES)}")
    return family


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise InputError(f"method {method!r} is unknown; allowed: {', '.join(METHODS)}")
    return method


def _first_bad(values: np.ndarray, ok: np.ndarray):
    """The first offending value as a plain Python number (for one-line messages)."""
    v = values[~ok].ravel()[0]
    return v.item() if hasattr(v, "item") else v


def _check_arc(arc) -> np.ndarray:
    try:
        a = np.asarray(arc, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"arc {arc!r} is not a number (radians, 0 < arc < 2π)") from None
    ok = np.isfinite(a) & (a > 0.0) & (a < 2.0 * math.pi)
    if not np.all(ok):
        raise InputError(f"arc {_first_bad(a, ok)!r} rad is outside the allowed range 0 < arc < 2π rad")
    return a


def _check_order(order) -> np.ndarray:
    o = np.asarray(order)
    if o.dtype.kind not in "iuf":
        raise InputError(f"order {order!r} must be an integer >= 1")
    of = o.astype(float)
    ok = np.isfinite(of) & (of == np.round(of)) & (of >= 1)
    if not np.all(ok):
        raise InputError(f"order {_first_bad(o, ok)!r} must be an integer >= 1")
    return o.astype(np.int64)


def _out(x: np.ndarray, scalar: bool):
    return float(x) if scalar else x


# --------------------------------------------------------------------------- closed forms


def _quarter_period(order: np.ndarray, family: str) -> np.ndarray:
    """m_n = (4n−1)π/4 (symmetric) or (4n+1)π/4 (antisymmetric)."""
    shift = -1.0 if family == "symmetric" else 1.0
    return (4.0 * order + shift) * math.pi / 4.0


def _improved(arc: np.ndarray, order: np.ndarray, family: str):
    m = _quarter_period(order, family)
    delta = arc**2 / (8.0 * m)
    x = -delta * (1.0 - 1.0 / m)
    return (2.0 / arc) * (m + x + delta), (2.0 / arc) * (m + x - delta)


def _okamura(arc: np.ndarray, order: np.ndarray, family: str):
    m = _quarter_period(order, family)
    lam1 = (2.0 / arc) * (m - 3.0 * arc**2 / (16.0 * m**2))
    lam3 = (2.0 / arc) * (m - 3.0 * arc**2 / (8.0 * m) - 3.0 * arc**2 / (16.0 * m**2))
    return lam1, lam3


# --------------------------------------------------------------------------- exact roots


def _residual(x: float, h: float, family: str) -> float:
    """Eq. 15 (symmetric) or 16 (antisymmetric) multiplied through by cos x resp. sin x.

    x = λ1·h, y = λ3·h = sqrt(x² − 2h²). Multiplying removes the poles of tan/cot, so the
    function is continuous on a whole branch interval:

        symmetric:      x·sin x + (y·tanh y)·cos x
        antisymmetric:  x·cos x − (y·coth y)·sin x        (y·coth y → 1 as y → 0)
    """
    r = math.sqrt(2.0) * h
    y = math.sqrt(max((x - r) * (x + r), 0.0))
    if family == "symmetric":
        return x * math.sin(x) + (y * math.tanh(y)) * math.cos(x)
    ycothy = y / math.tanh(y) if y > 0.0 else 1.0
    return x * math.cos(x) - ycothy * math.sin(x)


def _real_lam3_limit(n: int, family: str) -> float:
    """The arc (radians) above which order n has no real λ3 (λ3 = 0 there, Ω = 1).

    At λ3 = 0, x = λ1h = √2·h and eq. 15 reduces to sin x = 0 (x = nπ), eq. 16 to tan x = x
    (its root in (nπ, (n+½)π)); the arc is 2x/√2 = √2·x.
    """
    if family == "symmetric":
        return math.sqrt(2.0) * n * math.pi
    from scipy.optimize import brentq

    x = brentq(lambda t: math.sin(t) - t * math.cos(t), n * math.pi, (n + 0.5) * math.pi - 1e-12)
    return math.sqrt(2.0) * x


def _exact_scalar(h: float, n: int, family: str) -> tuple[float, float]:
    """Exact (λ1, λ3) of order n for half arc h (radians).

    Why the bracket is right: in x = λ1h with y = λ3h = sqrt(x² − 2h²) real,

    - symmetric: F(x) = x tan x + y tanh y is strictly increasing wherever it is defined
      (d(x tan x)/dx = (x + sin x cos x)/cos²x > 0, d(y tanh y)/dx > 0), and a root needs
      tan x < 0, i.e. x ∈ ((n−½)π, nπ). F → −∞ at the left end and F(nπ) = y tanh y > 0:
      exactly one root per branch, and branch n is order n (straight-beam limit 2.365, 5.498…).
    - antisymmetric: G(x) = x cot x − y coth y is strictly decreasing, needs cot x > 0, i.e.
      x ∈ (nπ, (n+½)π) (the branch n = 0 has x cot x < 1 ≤ y coth y: no root). Exactly one
      root per branch; branch n is order n (3.927, 7.069…).

    λ3 is real only for x ≥ √2·h. If that lower limit lies inside the branch and the
    residual there already has the sign of the right end, the order-n root needs an imaginary
    λ3 (Ω < 1): that is reported, not solved.
    """
    from scipy.optimize import brentq

    if family == "symmetric":
        lo, hi = (n - 0.5) * math.pi, n * math.pi
    else:
        lo, hi = n * math.pi, (n + 0.5) * math.pi
    # Signs at the branch ends are known in closed form: (−1)^(n+1) at the symmetric left end,
    # (−1)^n at the antisymmetric left end; the right end has the opposite sign.
    left_sign = (-1.0) ** (n + 1) if family == "symmetric" else (-1.0) ** n
    x_min = math.sqrt(2.0) * h
    if x_min > lo:
        if x_min >= hi or _residual(x_min, h, family) * left_sign <= 0.0:
            raise InputError(
                f"order {n} of the {family} family at arc {math.degrees(2 * h):.6g}° has no real "
                "λ3: its frequency parameter Ω < 1, where the tangential-inertia-free shoe model "
                f"(SPEC §2) has an imaginary λ3; this order needs arc < "
                f"{math.degrees(_real_lam3_limit(n, family)):.2f}°"
            )
        lo = x_min
    x = brentq(_residual, lo, hi, args=(h, family), xtol=1e-300, rtol=_RTOL, maxiter=200)
    r = math.sqrt(2.0) * h
    y = math.sqrt(max((x - r) * (x + r), 0.0))
    return x / h, y / h


def _residual_and_slope(x: np.ndarray, h: np.ndarray, family: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_residual` and its derivative in x, elementwise (y = λ3h ≥ 0 as there).

    With y' = x/y: d(y tanh y)/dx = x (tanh(y)/y + sech² y) and d(y coth y)/dx =
    x (coth y − y/sinh² y)/y, both finite at y = 0 (2x and 2x/3; series below y = 1e-3).
    """
    r = math.sqrt(2.0) * h
    y = np.sqrt(np.maximum((x - r) * (x + r), 0.0))
    small = y < 1e-3
    s, c = np.sin(x), np.cos(x)
    if y.size and not small.any() and y.max() < 300.0:
        # (the common case, every y in [1e-3, 300): the same numbers as the general branch below
        # without its selections — a quarter of the operations of a Newton step over many designs)
        t = np.tanh(y)
        if family == "symmetric":
            g = y * t
            dg = t / y + 1.0 / np.cosh(y) ** 2
            return x * s + g * c, s + x * c + x * dg * c - g * s
        q = y / t
        dq = (1.0 / t - y / np.sinh(y) ** 2) / y
        return x * c - q * s, c - x * s - x * dq * s - q * c
    ys = np.where(small, 1.0, y)
    yc = np.minimum(ys, 300.0)  # sinh² stays finite; beyond, the terms it divides are 0
    t = np.tanh(ys)
    if family == "symmetric":
        g = np.where(small, y * y, y * t)
        dg = np.where(small, 2.0 - (4.0 / 3.0) * y * y, t / ys + 1.0 / np.cosh(yc) ** 2)
        return x * s + g * c, s + x * c + x * dg * c - g * s
    q = np.where(small, 1.0 + y * y / 3.0, ys / t)
    dq = np.where(small, 2.0 / 3.0 - (4.0 / 45.0) * y * y, (1.0 / t - np.where(ys < 300.0, ys / np.sinh(yc) ** 2, 0.0)) / ys)
    return x * c - q * s, c - x * s - x * dq * s - q * c


def _exact(h: np.ndarray, n: np.ndarray, family: str) -> tuple[np.ndarray, np.ndarray]:
    """Exact (λ1, λ3) for arrays of half arcs h and orders n (broadcast), all at once.

    The same bracket as :func:`_exact_scalar` per element (its docstring says why it holds the
    one root of order n), then Newton's method on :func:`_residual` from the "improved" closed
    form, kept inside the bracket: a step that leaves it is replaced by bisection, and every
    residual's sign shrinks it. Stops when the Newton correction is below 4 ulp of x (quadratic
    convergence: 3–6 residuals for real arcs; bisection bounds the worst case). The order whose root would need an imaginary λ3 is reported as
    by :func:`_exact_scalar`.
    """
    h, n = np.broadcast_arrays(np.asarray(h, float), np.asarray(n, np.int64))
    shape = h.shape
    h, n = h.ravel().copy(), n.ravel().copy()
    nf = n.astype(float)
    if family == "symmetric":
        lo, hi = (nf - 0.5) * math.pi, nf * math.pi
        left = np.where(n % 2 == 1, 1.0, -1.0)  # (−1)^(n+1)
    else:
        lo, hi = nf * math.pi, (nf + 0.5) * math.pi
        left = np.where(n % 2 == 0, 1.0, -1.0)  # (−1)^n
    x_min = math.sqrt(2.0) * h
    inside = x_min > lo
    if np.any(inside):
        r_min, _ = _residual_and_slope(np.where(inside, x_min, lo), h, family)
        bad = inside & ((x_min >= hi) | (r_min * left <= 0.0))
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            _exact_scalar(float(h[k]), int(n[k]), family)  # raises the one-line InputError
        lo = np.where(inside, x_min, lo)
    # start from the "improved" closed form (within a few % of the root), else the middle
    m = _quarter_period(nf, family)
    delta = (2.0 * h) ** 2 / (8.0 * m)
    guess = m - delta * (1.0 - 1.0 / m) + delta
    x = np.where((guess > lo) & (guess < hi), guess, 0.5 * (lo + hi))
    todo = np.arange(x.size)  # the elements still iterating (compressed as they converge)
    for _ in range(200):
        # (no gather while every element iterates: the first steps of a batch, the costly ones)
        full = todo.size == x.size
        xt, lt, ht, st, hh = (x, lo, hi, left, h) if full else (x[todo], lo[todo], hi[todo], left[todo], h[todo])
        f, df = _residual_and_slope(xt, hh, family)
        zero = f == 0.0
        same = f * st > 0.0
        lt = np.where(same, xt, lt)
        ht = np.where(same | zero, ht, xt)
        with np.errstate(divide="ignore", invalid="ignore"):
            correction = f / df
        step = xt - correction
        # converged: the Newton correction is below the tolerance (x is then the root to a few
        # ulp, whichever side of it x lies), an exact zero, or a bracket that small
        tol = _RTOL * np.abs(xt)
        tiny = (np.abs(correction) <= tol) | zero | (ht - lt <= tol)
        ok = np.isfinite(step) & (step > lt) & (step < ht)
        new = np.where(ok, step, np.where(tiny, xt, 0.5 * (lt + ht)))
        # also converged: a Newton step inside the bracket of at most _QUADRATIC of x — its
        # error is of the order of the step squared (quadratic convergence), far below an ulp:
        # the residual that would confirm it is not evaluated (one evaluation fewer per root)
        done = tiny | (np.abs(new - xt) <= tol) | (ok & (np.abs(correction) <= _QUADRATIC * np.abs(xt)))
        if full:
            x, lo, hi = new, lt, ht
        else:
            x[todo], lo[todo], hi[todo] = new, lt, ht
        todo = todo[~done]
        if todo.size == 0:
            break
    r = math.sqrt(2.0) * h
    y = np.sqrt(np.maximum((x - r) * (x + r), 0.0))
    return (x / h).reshape(shape), (y / h).reshape(shape)


def characteristic_values(arc, order, family: str = "symmetric", method: str = "exact"):
    """Characteristic values (λ1, λ3) of a free-free curved beam.

    Parameters
    ----------
    arc : float or array_like
        Opening angle g of the shoe in radians, 0 < g < 2π.
    order : int or array_like of int
        Mode order n >= 1 within the family (broadcast against ``arc``).
    family : {"symmetric", "antisymmetric"}
    method : {"exact", "improved", "okamura"}

    Returns
    -------
    (lam1, lam3) : floats when ``arc`` and ``order`` are scalars, else arrays of their
        broadcast shape. Dimensionless (per radian of ψ).

    Raises
    ------
    InputError
        Bad arc/order/family/method, or (exact method) an order whose root would need an
        imaginary λ3 (Ω < 1, only for very wide arcs: symmetric order 1 above ≈ 254.6°).
    """
    _check_family(family)
    _check_method(method)
    a = _check_arc(arc)
    o = _check_order(order)
    scalar = a.ndim == 0 and o.ndim == 0
    a, o = np.broadcast_arrays(a, o)
    if method == "improved":
        lam1, lam3 = _improved(a, o, family)
    elif method == "okamura":
        lam1, lam3 = _okamura(a, o, family)
    else:
        lam1, lam3 = _exact(0.5 * a, o, family)
    return _out(lam1, scalar), _out(lam3, scalar)


# --------------------------------------------------------------------------- frequencies


def alpha(lam1, lam3):
    """α with Ω = α², from α² = (λ1² + λ3²)/2 (= λ1² − 1 = λ3² + 1 for exact roots).

    The mean of the two squares is used so that the approximate methods, whose λ's do not
    satisfy λ1² − λ3² = 2 exactly, get one well-defined α.
    """
    return np.sqrt(0.5 * (np.asarray(lam1, float) ** 2 + np.asarray(lam3, float) ** 2))


def frequency_parameter(lam1, lam3):
    """Ω = ω/K = α² (dimensionless); see :func:`alpha`."""
    return 0.5 * (np.asarray(lam1, float) ** 2 + np.asarray(lam3, float) ** 2)


def stiffness_constant(E, rho, area, inertia, radius):
    """K = sqrt(E I / (ρ A l⁴)) in rad/s, with E in Pa, ρ in kg/m³, A in m², I in m⁴, l in m."""
    return np.sqrt(np.asarray(E, float) * inertia / (np.asarray(rho, float) * area * radius**4))


def natural_frequency(lam1, lam3, E, rho, area, inertia, radius):
    """The free shoe's own angular frequency ω = K·Ω in rad/s (see :func:`stiffness_constant`)."""
    return stiffness_constant(E, rho, area, inertia, radius) * frequency_parameter(lam1, lam3)


def natural_frequency_hz(lam1, lam3, E, rho, area, inertia, radius):
    """The free shoe's own natural frequency ω/2π in Hz (SI inputs as in :func:`natural_frequency`)."""
    return natural_frequency(lam1, lam3, E, rho, area, inertia, radius) / (2.0 * math.pi)


# --------------------------------------------------------------------------- mode shapes


def shape_coefficient(lam1, lam3, half_arc, family: str):
    """c of the normalised shape (contract formula), from the moment condition at ψ = ±h.

    symmetric: c = (λ3²+1)/((λ1²−1)·cos(λ1h)); antisymmetric: sin instead of cos. ``half_arc``
    is h in radians. Broadcasts.
    """
    _check_family(family)
    lam1 = np.asarray(lam1, float)
    lam3 = np.asarray(lam3, float)
    trig = np.cos if family == "symmetric" else np.sin
    return (lam3**2 + 1.0) / ((lam1**2 - 1.0) * trig(lam1 * np.asarray(half_arc, float)))


# Ratios of hyperbolic functions written with exponentials of non-positive arguments
# (a = λ3|ψ| <= b = λ3h on the arc), so no order or arc overflows.


def _cosh_over_cosh(a, b):
    return np.exp(a - b) * (1.0 + np.exp(-2.0 * a)) / (1.0 + np.exp(-2.0 * b))


def _sinh_over_cosh(a, b):
    return np.exp(a - b) * (-np.expm1(-2.0 * a)) / (1.0 + np.exp(-2.0 * b))


def _sinh_over_sinh(a, b):
    return np.exp(a - b) * np.expm1(-2.0 * a) / np.expm1(-2.0 * b)


def _cosh_over_sinh(a, b):
    return np.exp(a - b) * (1.0 + np.exp(-2.0 * a)) / (-np.expm1(-2.0 * b))


def _cosh_minus_one_over_sinh(a, b):
    # cosh a − 1 = 2 sinh²(a/2): no cancellation for small a.
    return np.exp(a - b) * np.expm1(-a) ** 2 / (-np.expm1(-2.0 * b))


def mode_shape(psi, lam1, lam3, half_arc, family: str, derivative: int = 0):
    """The normalised shape Φ or one of its derivatives at ψ (radians from the arc middle).

    ``derivative`` k ∈ {−1, 0, 1, 2, 3}: Φ^(k) = d^kΦ/dψ^k, and k = −1 is the antiderivative
    ∫₀^ψ Φ(t) dt. Broadcasts over ``psi``, ``lam1``, ``lam3`` and ``half_arc``. The shape
    is the contract's normalised one (module docstring); the c prefactor is kept for every
    method. λ3 enters through |λ3| (the shapes are even in λ3); λ3 = 0 is taken as its limit.
    """
    _check_family(family)
    if derivative not in (-1, 0, 1, 2, 3):
        raise InputError(f"derivative {derivative!r} is not allowed; allowed: -1, 0, 1, 2, 3")
    psi = np.asarray(psi, float)
    lam1 = np.asarray(lam1, float)
    lam3 = np.abs(np.asarray(lam3, float))
    h = np.asarray(half_arc, float)
    # λ3 = 0: every ratio below is analytic in λ3, so a tiny value gives the limit to rounding.
    lam3 = np.where(lam3 == 0.0, 1e-150, lam3)
    c = shape_coefficient(lam1, lam3, h, family)
    s = np.sign(psi)
    a = lam3 * np.abs(psi)
    b = lam3 * h
    t = lam1 * psi
    k = derivative
    if family == "symmetric":
        hyp = {
            -1: lambda: s * _sinh_over_cosh(a, b) / lam3,
            0: lambda: _cosh_over_cosh(a, b),
            1: lambda: lam3 * s * _sinh_over_cosh(a, b),
            2: lambda: lam3**2 * _cosh_over_cosh(a, b),
            3: lambda: lam3**3 * s * _sinh_over_cosh(a, b),
        }[k]()
        trig = {
            -1: lambda: np.sin(t) / lam1,
            0: lambda: np.cos(t),
            1: lambda: -lam1 * np.sin(t),
            2: lambda: -(lam1**2) * np.cos(t),
            3: lambda: lam1**3 * np.sin(t),
        }[k]()
    else:
        hyp = {
            -1: lambda: _cosh_minus_one_over_sinh(a, b) / lam3,
            0: lambda: s * _sinh_over_sinh(a, b),
            1: lambda: lam3 * _cosh_over_sinh(a, b),
            2: lambda: lam3**2 * s * _sinh_over_sinh(a, b),
            3: lambda: lam3**3 * _cosh_over_sinh(a, b),
        }[k]()
        trig = {
            -1: lambda: 2.0 * np.sin(0.5 * t) ** 2 / lam1,
            0: lambda: np.sin(t),
            1: lambda: lam1 * np.cos(t),
            2: lambda: -(lam1**2) * np.sin(t),
            3: lambda: -(lam1**3) * np.cos(t),
        }[k]()
    return hyp + c * trig
