"""The curved-beam element of the finite-element reference: exact static shape functions.

A two-node element of a thin circular beam (neutral radius R, in-plane flexure and stretch,
Euler–Bernoulli) in polar components about the ring's centre. Local angle ψ ∈ [−h, h] from the
element middle (opening 2h), scaled coordinate t = ψ/h ∈ [−1, 1].

Nodal degrees of freedom, per node, in this order (left node t = −1, then right node t = +1):

    u   radial displacement of the neutral axis, outward, m
    v   tangential displacement of the neutral axis, +φ (counter-clockwise), m
    β   rotation of the cross-section, counter-clockwise, rad: β = (v − ∂u/∂ψ)/R

Energies (SPEC.md §10, per unit of the beam):

    T = ½ ρ A R ∫ (u̇² + v̇²) dψ                      (translational inertia only; no rotary)
    U = (E A / 2R) ∫ (u + v')² dψ + (E I / 2R³) ∫ (v' − u'')² dψ

Shape functions. The element interpolates with the six homogeneous static solutions of these
energies (Euler–Lagrange: (u + v') + k (v' − u'') = c₁ and (u + v') − k (v' − u'')'' = 0 with
k = E I / (E A R²)), so its stiffness matrix is the exact one for any k — no membrane locking,
and no large membrane entries when the beam is made nearly inextensible (their membrane strain
is O(k)). The solutions, for constants (a, b):

    rigid:   (u, v) = (cos ψ, −sin ψ), (sin ψ, cos ψ), (0, 1)
    c₁:      (u, v) = (−1, ψ)                                          (u + v' = 0)
    a:       u = −(1+k)/2 · ψ sin ψ,  v = −k sin ψ + (1+k)/2 · (sin ψ − ψ cos ψ)
    b:       u =  (1+k)/2 · ψ cos ψ,  v =  k cos ψ − (1+k)/2 · (cos ψ + ψ sin ψ)

k = 0 is the exactly inextensible beam (u = −v' in every element; the membrane energy is
identically zero and omitted).

Numerics: these six functions are nearly dependent on a short element (the nodal matrix has a
condition number ~h⁻⁵), so inverting it in floating point would cost ~7 digits. The inversion is
done instead in exact rational arithmetic (``fractions``) on the Taylor series of the six
functions, truncated at degree ``_DEGREE`` = 23 (truncation error < h^{D+1}/(D+1)! ≈ 1e-33 for the
element sizes allowed, h ≤ π/8); the resulting shape functions are polynomials in t with O(1)
coefficients, rounded to float once. Element matrices are then exact integrals of products of
those polynomials.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = ["ArcElement", "arc_element", "MAX_HALF_ANGLE"]

#: Degree at which the Taylor series of the static solutions are truncated.
_DEGREE = 23

#: Largest half-opening h of one element, rad (22.5°): keeps the truncation error negligible.
MAX_HALF_ANGLE = math.pi / 8


@dataclass(frozen=True)
class ArcElement:
    """One element's matrices and shape-function polynomials (6 nodal DOFs, order above).

    ``half_angle`` h (rad), ``radius`` R (m). ``stiffness`` and ``mass`` are 6 × 6 in the
    nodal DOFs (SI: N/m, kg for the displacement entries; the β rows and columns carry the
    corresponding factors of m/rad). ``poly_u``, ``poly_v``, ``poly_du`` are
    (6, D+1) coefficient arrays in t (ascending powers): u_i(t), v_i(t) and ∂u_i/∂ψ (1/rad) of
    shape function i. ``strain`` (r, 6) is a factor of the stiffness, ``stiffness ≈ strainᵀ
    strain`` (the strain-energy densities at Gauss points, weighted): ``strain @ q`` of a
    rigid-body q is O(ε), so energies formed from it are O(ε²) for rigid motion, where
    qᵀ·stiffness·q carries round-off ε·‖stiffness‖ (large on short inextensible elements).
    """

    half_angle: float
    radius: float
    stiffness: np.ndarray
    mass: np.ndarray
    poly_u: np.ndarray
    poly_v: np.ndarray
    poly_du: np.ndarray
    strain: np.ndarray

    def shapes(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u, v, ∂u/∂ψ) of the six shape functions at local coordinates ``t`` (any shape, in
        [−1, 1]): three arrays of shape t.shape + (6,)."""
        t = np.asarray(t, dtype=float)
        powers = t[..., None] ** np.arange(self.poly_u.shape[1])
        return powers @ self.poly_u.T, powers @ self.poly_v.T, powers @ self.poly_du.T


def _series(kind: str) -> list[Fraction]:
    """Taylor coefficients (ascending powers of ψ, up to _DEGREE) of cos, sin, ψ·cos, ψ·sin, 1, ψ."""
    c = [Fraction(0)] * (_DEGREE + 1)
    if kind == "1":
        c[0] = Fraction(1)
        return c
    if kind == "psi":
        c[1] = Fraction(1)
        return c
    base, shift = {"cos": (0, 0), "sin": (1, 0), "psicos": (0, 1), "psisin": (1, 1)}[kind]
    for m in range(base, _DEGREE + 1 - shift, 2):
        c[m + shift] = Fraction((-1) ** ((m - base) // 2), math.factorial(m))
    return c


def _combo(*terms: tuple[Fraction, str]) -> list[Fraction]:
    out = [Fraction(0)] * (_DEGREE + 1)
    for coef, kind in terms:
        for m, cm in enumerate(_series(kind)):
            out[m] += coef * cm
    return out


def _static_solutions(k: Fraction) -> list[tuple[list[Fraction], list[Fraction]]]:
    """The six (u, v) static solutions of the module docstring, as ψ-series."""
    one = Fraction(1)
    p = (1 + k) / 2
    return [
        (_combo((one, "cos")), _combo((-one, "sin"))),
        (_combo((one, "sin")), _combo((one, "cos"))),
        (_combo(), _combo((one, "1"))),
        (_combo((-one, "1")), _combo((one, "psi"))),
        (_combo((-p, "psisin")), _combo((-k, "sin"), (p, "sin"), (-p, "psicos"))),
        (_combo((p, "psicos")), _combo((k, "cos"), (-p, "cos"), (-p, "psisin"))),
    ]


def _deriv(c: list[Fraction]) -> list[Fraction]:
    return [m * c[m] for m in range(1, len(c))] + [Fraction(0)]


def _value(c: list[Fraction], x: Fraction) -> Fraction:
    out = Fraction(0)
    for cm in reversed(c):
        out = out * x + cm
    return out


def _solve(a: list[list[Fraction]], b: list[list[Fraction]]) -> list[list[Fraction]]:
    """Exact Gauss–Jordan: a⁻¹ b for square a (lists of rows)."""
    n = len(a)
    m = [row[:] + brow[:] for row, brow in zip(a, b)]
    for col in range(n):
        piv = next(r for r in range(col, n) if m[r][col] != 0)
        m[col], m[piv] = m[piv], m[col]
        inv = 1 / m[col][col]
        m[col] = [x * inv for x in m[col]]
        for r in range(n):
            if r != col and m[r][col] != 0:
                f = m[r][col]
                m[r] = [x - f * y for x, y in zip(m[r], m[col])]
    return [row[n:] for row in m]


def _hankel(degree: int) -> np.ndarray:
    """H[m, n] = ∫₋₁¹ t^{m+n} dt."""
    s = np.add.outer(np.arange(degree + 1), np.arange(degree + 1))
    return np.where(s % 2 == 0, 2.0 / (s + 1), 0.0)


def arc_element(half_angle: float, radius: float, E: float, rho: float, area: float,
                inertia: float, ea_factor: float = 1.0) -> ArcElement:
    """The element of opening 2·``half_angle`` (rad) of a beam of neutral radius ``radius`` (m),
    modulus ``E`` (Pa), density ``rho`` (kg/m³), area ``area`` (m²), second moment ``inertia``
    (m⁴). The membrane stiffness is E·A·``ea_factor``; ``ea_factor = math.inf`` is the exactly
    inextensible beam (k = 0)."""
    h = float(half_angle)
    if not (0 < h <= MAX_HALF_ANGLE):
        raise ValueError(f"element half-angle {h!r} rad must be in (0, π/8]")
    R = float(radius)
    ea = E * area * ea_factor
    k = Fraction(0) if math.isinf(ea_factor) else Fraction(E * inertia) / Fraction(ea) / Fraction(R) ** 2
    hq, Rq = Fraction(h), Fraction(R)

    sols = _static_solutions(k)
    # Nodal values (u, v, β) of each solution at ψ = −h and +h: columns of the nodal matrix.
    nodal = [[Fraction(0)] * 6 for _ in range(6)]
    for j, (u, v) in enumerate(sols):
        du = _deriv(u)
        for side, x in enumerate((-hq, hq)):
            uu, vv, dd = _value(u, x), _value(v, x), _value(du, x)
            nodal[3 * side][j], nodal[3 * side + 1][j], nodal[3 * side + 2][j] = uu, vv, (vv - dd) / Rq
    # Shape function i = Σ_j coef[j][i] · solution j, with coef = nodal⁻¹ (exact).
    ident = [[Fraction(int(r == c)) for c in range(6)] for r in range(6)]
    coef = _solve(nodal, ident)

    def shape_series(which: int) -> list[list[Fraction]]:
        out = []
        for i in range(6):
            acc = [Fraction(0)] * (_DEGREE + 1)
            for j in range(6):
                if coef[j][i] != 0:
                    for m, cm in enumerate(sols[j][which]):
                        acc[m] += coef[j][i] * cm
            out.append(acc)
        return out

    su, sv = shape_series(0), shape_series(1)
    sdu = [_deriv(c) for c in su]
    seps = [[a + b for a, b in zip(cu, _deriv(cv))] for cu, cv in zip(su, sv)]           # u + v'
    sw = [[a - b for a, b in zip(_deriv(cv), _deriv(_deriv(cu)))] for cu, cv in zip(su, sv)]  # v' − u''

    # To polynomials in t = ψ/h (coefficient of t^m is c_m h^m), rounded to float once.
    hp = [hq**m for m in range(_DEGREE + 1)]

    def to_t(series: list[list[Fraction]]) -> np.ndarray:
        return np.array([[float(c * hp[m]) for m, c in enumerate(row)] for row in series])

    pu, pv, pdu, peps, pw = (to_t(s) for s in (su, sv, sdu, seps, sw))
    H = _hankel(_DEGREE) * h  # ∫ dψ = h ∫ dt
    mass = rho * area * R * (pu @ H @ pu.T + pv @ H @ pv.T)
    stiff = E * inertia / R**3 * (pw @ H @ pw.T)
    if not math.isinf(ea_factor):
        stiff = stiff + ea / R * (peps @ H @ peps.T)
    # Exact integrals of symmetric bilinear forms: symmetrise away the last-bit asymmetry.
    mass, stiff = 0.5 * (mass + mass.T), 0.5 * (stiff + stiff.T)
    # Factor: Gauss–Legendre (12 points: exact to degree 23 in t, the products' terms beyond
    # that are below h^24/12!² relative) of the two energy densities.
    x, wg = np.polynomial.legendre.leggauss(12)
    powers = x[:, None] ** np.arange(_DEGREE + 1)
    rows = [np.sqrt(wg * h * E * inertia / R**3)[:, None] * (powers @ pw.T)]
    if not math.isinf(ea_factor):
        rows.append(np.sqrt(wg * h * ea / R)[:, None] * (powers @ peps.T))
    return ArcElement(h, R, stiff, mass, pu, pv, pdu, np.vstack(rows))
