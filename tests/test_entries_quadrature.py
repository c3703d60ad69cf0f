"""Every closed-form entry against brute-force quadrature of its integral definition.

Reference: :func:`brakegen.quadrature.entries` — ``scipy.integrate.quad`` of the definitions
(SPEC §5, team contract), with the shapes of :func:`brakegen.shoe.mode_shape`; nothing of the
derivation is shared. The closed forms are the derived SymPy expressions
(``derivations.coupled.closed_matrices``) evaluated by ``sympy.lambdify`` in float64, with the
resonant factor ``Sinc`` mapped to a series-safe NumPy sinc.

Criterion, per entry and point: |closed − quad| <= 1e-12 · ∫|integrand|
(:func:`brakegen.quadrature.magnitudes`); entries that are zero by construction must be exactly 0.

Points per field and family: 200 random — arcs 60°–170°, S = 2…8, orders 1–3 (λ's from
``characteristic_values``, exact method), shoes anywhere on the drum, materials and sections
spread — plus resonance points: the arc solved for λ1(arc) = S (|S − λ1| at rounding), λ1 = S
exactly with the λ3 of that arc, and λ1 = S ± 1e-9 … 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from brakegen import quadrature
from brakegen.shoe import characteristic_values

FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")
KEYS = [(f, fam) for f in FIELDS for fam in FAMILIES]
N_RANDOM = 200
RTOL = 1e-12


def safe_sinc(x):
    """sin(x)/x, by its Taylor series below |x| = 1e-2 (error < 3e-22 there)."""
    x = np.asarray(x, float)
    x2 = x * x
    small = np.abs(x) < 1e-2
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)), np.sin(xs) / xs)


_CLOSED = {}


def closed(field, family):
    """lambdify of the four derived matrices: f(*24 arrays) -> 64 entries (M, K, A, B row-major)."""
    if (field, family) not in _CLOSED:
        from derivations.coupled import closed_matrices
        from derivations.symbols import ARGS

        mats = closed_matrices(field, family)
        _CLOSED[field, family] = sp.lambdify(
            [a.symbol for a in ARGS], [e for m in "MKAB" for e in mats[m]], modules=[{"Sinc": safe_sinc}, "numpy"]
        )
    return _CLOSED[field, family]


def evaluate(field, family, points: list[dict]) -> np.ndarray:
    """(n, 4, 4, 4) closed forms at the points (vectorised over points)."""
    cols = [np.array([p[n] for p in points], float) for n in quadrature.ARGUMENTS]
    flat = [np.broadcast_to(np.asarray(e, float), (len(points),)) for e in closed(field, family)(*cols)]
    return np.stack(flat, axis=-1).reshape(len(points), 4, 4, 4)


def _material(rng, prefix):
    return {
        f"{prefix}_E": rng.uniform(70e9, 210e9),
        f"{prefix}_rho": rng.uniform(2700, 7900),
        f"{prefix}_area": rng.uniform(1e-4, 3e-3),
        f"{prefix}_inertia": rng.uniform(1e-9, 1e-7),
        f"{prefix}_radius": rng.uniform(0.08, 0.25),
    }


def random_point(rng, family, S=None):
    p = {"S": float(S if S is not None else rng.integers(2, 9))}
    p.update(_material(rng, "drum"))
    for key in ("ss", "sp"):
        arc = math.radians(rng.uniform(60.0, 170.0))
        lam1, lam3 = characteristic_values(arc, int(rng.integers(1, 4)), family, "exact")
        p.update(_material(rng, key))
        p.update({f"{key}_half_arc": arc / 2, f"{key}_mid": rng.uniform(0.0, 2 * math.pi),
                  f"{key}_lam1": lam1, f"{key}_lam3": lam3})
    return p


def resonant_arc(S, order, family):
    """The arc (rad) in 60°–170° where λ1 = S for this order, or None."""
    from scipy.optimize import brentq

    def f(g):
        return characteristic_values(g, order, family, "exact")[0] - S

    lo, hi = math.radians(60.0), math.radians(170.0)
    grid = np.linspace(lo, hi, 23)
    vals = [f(g) for g in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if fa * fb <= 0:
            return brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return None


def resonance_points(rng, family):
    """Points with λ1 of the trailing shoe (and, every other one, of the leading shoe) at S."""
    pts = []
    offsets = (None, 0.0, 1e-9, -1e-9, 3e-11, -1e-12)
    for S in (2, 3, 4, 5):
        for order in (1, 2, 3):
            g = resonant_arc(S, order, family)
            if g is None:
                continue
            lam1, lam3 = characteristic_values(g, order, family, "exact")
            for k, off in enumerate(offsets):
                p = random_point(rng, family, S)
                keys = ("ss", "sp") if k % 2 else ("ss",)
                for key in keys:
                    p[f"{key}_half_arc"] = g / 2
                    p[f"{key}_lam3"] = lam3
                    p[f"{key}_lam1"] = lam1 if off is None else S + off
                pts.append(p)
    return pts


def points_for(family, seed):
    rng = np.random.default_rng(seed)
    return [random_point(rng, family) for _ in range(N_RANDOM)] + resonance_points(rng, family)


@pytest.mark.parametrize("field,family", KEYS)
def test_closed_forms_agree_with_quadrature(field, family):
    # ~250 points × ~50 quad integrals: ~3–4 s per field and family (slow by design: it is
    # the brute-force reference of record).
    pts = points_for(family, seed=1234 + KEYS.index((field, family)))
    assert sum(abs(p["ss_lam1"] - p["S"]) < 1e-9 for p in pts) >= 10
    assert any(p["ss_lam1"] == p["S"] for p in pts)
    got = evaluate(field, family, pts)
    worst = 0.0
    for n, p in enumerate(pts):
        ref = np.array(quadrature.entries(field, family, **p))
        scale = np.array(quadrature.magnitudes(field, family, **p))
        err = np.abs(got[n] - ref)
        zero = scale == 0
        assert np.all(got[n][zero] == 0), f"point {n}: structurally zero entries are not 0"
        rel = np.where(zero, 0.0, err / np.where(zero, 1.0, scale))
        worst = max(worst, rel.max())
        if rel.max() > RTOL:
            m, i, j = np.unravel_index(rel.argmax(), rel.shape)
            pytest.fail(
                f"{field}/{family} point {n}: {'MKAB'[m]}{i + 1}{j + 1} closed {got[n][m, i, j]!r} "
                f"quad {ref[m, i, j]!r} rel {rel.max():.3g} at {p}"
            )
    print(f"{field}/{family}: {len(pts)} points, max error / ∫|integrand| = {worst:.2e}")


def test_gauss_second_opinion_agrees_with_quad():
    rng = np.random.default_rng(7)
    for field, family in KEYS:
        for _ in range(5):
            p = random_point(rng, family)
            q = np.array(quadrature.entries(field, family, **p))
            g = np.array(quadrature.gauss_entries(field, family, **p))
            w = np.array(quadrature.magnitudes(field, family, **p))
            assert np.all(np.abs(q - g) <= 1e-12 * w)


def test_quadrature_radial_field_has_no_rigid_rotation():
    # κ: ∫ v dψ = 0 on the arc (by quad), for the antisymmetric family where it is not 0.
    from scipy.integrate import quad

    lam1, lam3 = characteristic_values(2.4, 1, "antisymmetric")
    shoe = quadrature._Shoe("radial", "antisymmetric", 1.2, lam1, lam3)
    assert abs(shoe.kappa) > 1e-3
    assert abs(quad(lambda x: shoe.fields(x)[1], -1.2, 1.2)[0]) < 1e-13


def test_quadrature_rejects_bad_input():
    from brakegen.errors import InputError

    p = random_point(np.random.default_rng(1), "symmetric")
    with pytest.raises(InputError, match="field"):
        quadrature.entries("tangential", "symmetric", **p)
    with pytest.raises(InputError, match="missing"):
        quadrature.entries("paper", "symmetric", **{k: v for k, v in p.items() if k != "S"})
