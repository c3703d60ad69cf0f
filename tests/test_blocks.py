"""Closed-form block kinds of the Ritz model (derivations/blocks) against independent references.

References:

1. Gauss–Legendre quadrature of each block's *definition* (SPEC §10, the forms of
   ``ritz_quadrature``), with fields written here in NumPy from SPEC §2/§10 (not from the
   derivation), at 10⁴ random parameter points per kind including exact and 1e-9 coincidences
   (λ1 = S, λ1 = 1 against rigid motion, equal λ1 or λ3 of two modes, i = j, S = S′). The node
   count is *proved* sufficient per point: every field F here carries a bound |F⁽ᵐ⁾| ≤ A Ωᵐ on
   the arc (normalised cosh/sinh and cos/sin of frequency a have m-th derivatives ≤ aᵐ times
   their sup), products multiply A and add Ω (Leibniz), so the n-point rule's error is
   ≤ 4h·A·(Ωh)²ⁿ/(2n)! (it integrates the degree-(2n−1) Taylor polynomial at 0 exactly and its
   weights sum to 2h). The test asserts that bound ≤ 1e-14·∫|f| and |closed − quadrature| ≤
   1e-12·∫|f|.
2. 50-digit mpmath evaluation of the SymPy closed forms at a few coincident points: the NumPy
   evaluation agrees to round-off there (and the 50-digit value with the quadrature).
3. ``ritz_quadrature.assemble`` on the reference brake: a Ritz system assembled entry by entry
   from the closed forms equals it.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.special import gammaln

from brakegen import params, shoe
from brakegen.layout import DofLayout
from brakegen.ritz_quadrature import assemble, drum_amplitudes
from derivations.blocks import kinds as K
from derivations.blocks.fields import ARC_TYPES, DRUM_TYPES, RIGID, SHOE_FIELDS
from derivations.blocks.numeric import evaluate, evaluate_mp

POINTS = 10_000
DELTA = 1e-9  # the near-coincidence offset


# --------------------------------------------------------------------------- bounded fields


class F:
    """Values of a function on the nodes with a derivative bound |f⁽ᵐ⁾| ≤ A Ωᵐ on the arc."""

    __array_ufunc__ = None  # ndarray * F defers to F.__rmul__ (not an object array of F)

    def __init__(self, val, A, Om):
        self.val = np.asarray(val, float)
        self.A = np.asarray(A, float)
        self.Om = np.asarray(Om, float)

    def __add__(self, o):
        o = _f(o)
        return F(self.val + o.val, self.A + o.A, np.maximum(self.Om, o.Om))

    __radd__ = __add__

    def __neg__(self):
        return F(-self.val, self.A, self.Om)

    def __sub__(self, o):
        return self + (-_f(o))

    def __mul__(self, o):
        if isinstance(o, F):
            return F(self.val * o.val, self.A * o.A, self.Om + o.Om)
        o = np.asarray(o, float)  # a ψ-free factor
        return F(self.val * o, self.A * np.abs(o), self.Om)

    __rmul__ = __mul__


def _f(x):
    return x if isinstance(x, F) else F(x, np.abs(x), 0.0)


ZERO = F(0.0, 0.0, 0.0)


def _hyperbolic(l3, psi, h, normaliser):
    """cosh(l3ψ)/N, sinh(l3ψ)/N (N = cosh or sinh of l3h) without overflow, and r = cosh(l3h)/N."""
    a, b = l3 * np.abs(psi), l3 * h
    e2b = np.exp(-2 * b)
    if normaliser == "cosh":
        den, r = 1.0 + e2b, np.ones_like(b)
    else:
        den, r = -np.expm1(-2 * b), (1.0 + e2b) / (-np.expm1(-2 * b))
    lead = np.exp(a - b) / den
    ch = lead * (1.0 + np.exp(-2 * a))
    sh = np.sign(psi) * lead * (-np.expm1(-2 * a))
    return ch, sh, r


def shoe_flexural(family, field, lam1, lam3, c, h, psi, rule):
    """u, u', u'', v of the normalised shape with coefficient c (SPEC §2, §4, §10)."""
    def parts(x):
        cs, sn = np.cos(lam1 * x), np.sin(lam1 * x)
        if family == "symmetric":
            ch, sh, r = _hyperbolic(lam3, x, h, "cosh")
            even, odd, trig = ch, sh, (cs, -sn, -cs, sn)  # d^k/dx^k cos, per unit λ1^k
            W = sh / lam3 + c * sn / lam1
        else:
            ch, sh, r = _hyperbolic(lam3, x, h, "sinh")
            even, odd, trig = sh, ch, (sn, cs, -sn, -cs)
            inv = 2 * np.exp(-lam3 * h) / (-np.expm1(-2 * lam3 * h))  # 1/sinh(λ3 h)
            W = (ch - inv) / lam3 + c * 2 * np.sin(0.5 * lam1 * x) ** 2 / lam1
        Om = np.maximum(lam1, lam3)
        d = [F(lam3**k * (even if k % 2 == 0 else odd) + c * lam1**k * trig[k],
               r * lam3**k + np.abs(c) * lam1**k, Om) for k in range(4)]
        return d, F(W, 2 * r / lam3 + 2 * np.abs(c) / lam1, Om)

    d, W = parts(psi)
    if field == "paper":
        return {"u": -d[1], "u1": -d[2], "u2": -d[3], "v": d[0]}
    # κ by the rule (n ≥ 64 nodes: W's phase λh ≤ 23 is far inside its exactness).
    x, w = rule
    Wm = W if x is psi else parts(x)[1]
    kappa = (Wm.val * w).sum(-1, keepdims=True) / (2 * h)
    return {"u": d[0], "u1": d[1], "u2": d[2], "v": _f(kappa) - W}


def shoe_rigid(motion, R, psi):
    c, s = np.cos(psi), np.sin(psi)
    one = lambda v: F(v, 1.0, 1.0)  # noqa: E731
    if motion == "rigid_x":
        return {"u": one(c), "u1": one(-s), "u2": one(-c), "v": one(-s)}
    if motion == "rigid_y":
        return {"u": one(s), "u1": one(c), "u2": one(-s), "v": one(c)}
    return {"u": ZERO, "u1": ZERO, "u2": ZERO, "v": F(R + 0 * psi, R, 0.0)}


def drum_field(kind, S, X, Y, phi):
    if kind == "breathing":
        return {"u": F(1.0 + 0 * phi, 1.0, 0.0), "u1": ZERO, "u2": ZERO, "v": ZERO, "v1": ZERO}
    c, s = np.cos(S * phi), np.sin(S * phi)
    aX, aY = np.abs(X), np.abs(Y)
    if kind == "ring_sin":
        return {"u": F(X * s, aX, S), "u1": F(X * S * c, aX * S, S), "u2": F(-X * S * S * s, aX * S * S, S),
                "v": F(Y * c, aY, S), "v1": F(-Y * S * s, aY * S, S)}
    return {"u": F(X * c, aX, S), "u1": F(-X * S * s, aX * S, S), "u2": F(-X * S * S * c, aX * S * S, S),
            "v": F(Y * s, aY, S), "v1": F(Y * S * c, aY * S, S)}


# --------------------------------------------------------------------------- random points


def _draw(rng, n):
    """Arc and both slots' parameters, uniform in ranges wider than any brake's: h up to 1.6
    (183° arcs), λ1 > 1.05, S ≤ 16, any c; λ3 h ≥ 0.5 (real modes have λ3 h ≥ 0.84 up to
    229° arcs; as λ3 h → 0, near the 255° limit of real λ3, the antisymmetric forms lose
    about (λ3 h)⁻² ulps to cancellation — 1e-12 at λ3 h = 0.075)."""
    p = {
        "h": rng.uniform(0.5, 1.6, n), "P": rng.uniform(-np.pi, np.pi, n),
        "R": rng.uniform(0.05, 0.2, n), "e": rng.uniform(0.0, 0.02, n),
        "R_d": rng.uniform(0.05, 0.2, n), "e_d": rng.uniform(-0.02, 0.0, n),
        "rho": rng.uniform(0.5, 2, n), "area": rng.uniform(0.5, 2, n),
        "E": rng.uniform(0.5, 2, n), "inertia": rng.uniform(0.5, 2, n),
    }
    for s in "ij":
        p[f"lam1_{s}"] = rng.uniform(1.05, 14.0, n)
        p[f"lam3_{s}"] = np.maximum(rng.uniform(0.3, 14.0, n), 0.5 / p["h"])
        p[f"c_{s}"] = rng.uniform(-3.0, 3.0, n)
        p[f"S_{s}"] = rng.integers(1, 17, n).astype(float)
        p[f"X_{s}"] = rng.uniform(-1.5, 1.5, n)
        p[f"Y_{s}"] = rng.uniform(-1.5, 1.5, n)
    return p


def _coincide(rng, p):
    """Overwrite slices of the points with every coincidence any type pair can have: each
    kind sees all slices, and the ones of its own pair are its exact and 1e-9 coincidences."""
    n = p["h"].size
    rules = [
        # two flexural modes: equal λ1, equal λ3, i = j, 1e-9 apart, λ3 of one = λ1 of other
        {"lam1_j": "lam1_i"}, {"lam3_j": "lam3_i"}, {"lam1_j": "lam1_i", "lam3_j": "lam3_i", "c_j": "c_i"},
        {"lam1_j": ("lam1_i", DELTA)}, {"lam3_j": ("lam3_i", -DELTA)}, {"lam3_j": "lam1_i"},
        {"lam1_j": ("lam1_i", -DELTA), "lam3_j": ("lam3_i", DELTA)},
        # a flexural mode against a drum order: λ1 = S exactly and 1e-9 off, λ3 = S
        {"lam1_i": "S_j"}, {"lam1_i": ("S_j", DELTA)}, {"lam1_j": "S_i"}, {"lam1_j": ("S_i", -DELTA)},
        {"lam3_i": "S_j", "lam3_j": "S_i"},
        # a flexural mode against rigid motion (frequency 1)
        {"lam1_i": 1.0, "lam1_j": 1.0}, {"lam1_i": 1.0 + DELTA, "lam1_j": 1.0 - DELTA}, {"lam3_i": 1.0, "lam3_j": 1.0},
        # two drum orders: S = S′, the same coordinate, S′ = S + 1; a drum order against rigid motion
        {"S_j": "S_i"}, {"S_j": "S_i", "X_j": "X_i", "Y_j": "Y_i"}, {"S_j": ("S_i", 1.0)},
        {"S_i": 1.0, "S_j": 1.0}, {"S_i": 2.0, "S_j": 1.0},
    ]
    slices = np.array_split(rng.permutation(n), len(rules) + 2)  # the last two stay generic
    for idx, rule in zip(slices, rules):
        for key, src in rule.items():
            if isinstance(src, float):
                p[key][idx] = src
            else:
                base, d = (src, 0.0) if isinstance(src, str) else src
                p[key][idx] = p[base][idx] + d
    p["lam3_i"] = np.maximum(p["lam3_i"], 0.5 / p["h"])  # (S h ≥ 0.5 and 1·h ≥ 0.5 anyway)
    p["lam3_j"] = np.maximum(p["lam3_j"], 0.5 / p["h"])
    return p


def _gauss(n):
    return np.polynomial.legendre.leggauss(n)


def _nodes_for(Omh):
    """Smallest n with (Ωh)^{2n}/(2n)! ≤ 1e-40 over the batch (the bound then decides)."""
    t = float(np.max(Omh))
    n = 8
    while 2 * n * math.log(max(t, 1e-300)) - gammaln(2 * n + 1) > math.log(1e-40):
        n += 4
    return n


def _fields(t, slot, p, psi, rule, shoe_field):
    h = p["h"][:, None]
    if t.startswith("flexural"):
        fam = t.split("_", 1)[1]
        out = shoe_flexural(fam, shoe_field, p[f"lam1_{slot}"][:, None], p[f"lam3_{slot}"][:, None],
                            p[f"c_{slot}"][:, None], h, psi, rule)
        comp, e, R = "shoe", p["e"][:, None], p["R"][:, None]
    elif t in RIGID:
        out = shoe_rigid(t, p["R"][:, None], psi)
        comp, e, R = "shoe", p["e"][:, None], p["R"][:, None]
    else:
        out = drum_field(t, p[f"S_{slot}"][:, None], p[f"X_{slot}"][:, None], p[f"Y_{slot}"][:, None],
                         p["P"][:, None] + psi)
        comp, e, R = "drum", p["e_d"][:, None], p["R_d"][:, None]
    vc = out["v"] + (e / R) * (out["v"] - out["u1"])
    out["gap"] = out["u"] if comp == "shoe" else -out["u"]
    out["slip"] = -vc if comp == "shoe" else vc
    out["comp"] = comp
    return out


def _forms(fi, fj, p):
    """The integrands of a kind's outputs (SPEC §10 forms, ritz_quadrature's definitions)."""
    forms = {}
    if fi["comp"] == fj["comp"] == "shoe":
        forms["M"] = (fi["u"] * fj["u"] + fi["v"] * fj["v"]) * (p["rho"] * p["area"] * p["R"])[:, None]
        forms["K"] = ((fi["u2"] + fi["u"]) * (fj["u2"] + fj["u"])) * (p["E"] * p["inertia"] / p["R"] ** 3)[:, None]
    forms["A"] = -(fi["gap"] * fj["gap"])
    forms["B"] = fi["slip"] * fj["gap"]
    return forms


def _integrate(forms, p, wt, n, panels=1):
    """Per output: (quadrature value, ∫|f|, proved error bound 4h·A·(Ωh/m)^{2n}/(2n)!) for the
    n-point rule on each of m = ``panels`` equal panels (m times the one-panel bound on h/m)."""
    out = {}
    for name, f in forms.items():
        val = np.broadcast_to(f.val, wt.shape)
        A = np.broadcast_to(f.A, wt.shape)[:, 0]
        Omh = np.broadcast_to(f.Om, wt.shape)[:, 0] * p["h"] / panels
        with np.errstate(divide="ignore"):
            logb = np.log(4 * p["h"] * A) + 2 * n * np.log(Omh) - gammaln(2 * n + 1)
        bound = np.where(A * Omh == 0, 0.0, np.exp(np.minimum(logb, 700)))
        out[name] = ((val * wt).sum(-1), (np.abs(val) * wt).sum(-1), bound)
    return out


def _rule(p, n, panels=1):
    """n Gauss–Legendre nodes on each of ``panels`` equal panels of [−h, h]."""
    x, w = _gauss(n)
    mids = -1 + (2 * np.arange(panels) + 1) / panels
    x = (mids[:, None] + x[None, :] / panels).ravel()
    w = np.tile(w / panels, panels)
    h = p["h"][:, None]
    return h * x, h * w


def _reference(ti, tj, p, shoe_field, n, panels=1):
    psi, wt = _rule(p, n, panels)
    fi = _fields(ti, "i", p, psi, (psi, wt), shoe_field)
    fj = _fields(tj, "j", p, psi, (psi, wt), shoe_field)
    return _integrate(_forms(fi, fj, p), p, wt, n, panels)


def _check_kind(k, ref, p, n, tol=1e-12):
    got = evaluate(k, **{a.name: p[a.name] for a in k.args})
    assert set(got) == set(ref), k.name
    worst = 0.0
    for name, (value, l1, bound) in ref.items():
        # (l1 = 0: the integrand vanishes at every node — the rigid motions' u″ + u = 0 — and
        # the closed form must then be exactly 0.)
        assert np.all((bound <= 1e-14 * l1) | (l1 == 0)), f"{k.name}.{name}: {n} nodes not proved enough"
        err = np.abs(got[name] - value)
        bad = err > tol * l1
        assert not bad.any(), (k.name, name, int(bad.sum()), {key: v[bad][:3] for key, v in p.items()},
                               got[name][bad][:3], value[bad][:3])
        worst = max(worst, float(np.max(err / np.where(l1 > 0, l1, 1.0))))
    return worst


# --------------------------------------------------------------------------- 1. quadrature


@pytest.mark.parametrize("shoe_field", SHOE_FIELDS)
def test_arc_kinds_against_quadrature(shoe_field):
    """Every arc kind (row type × column type; field-free kinds with the radial field) at 10⁴
    random points holding every coincidence: closed form = proved-accurate quadrature of its
    definition to 1e-12 ∫|f| (measured worst: printed)."""
    rng = np.random.default_rng(20261216 + len(shoe_field))
    p = _coincide(rng, _draw(rng, POINTS))
    # Largest wavenumber per slot: S ≤ 17 (S′ = S + 1), λ ≤ 14: n for the pair's sum 34.
    n = _nodes_for(2 * 17.0 * p["h"])
    psi, wt = _rule(p, n)
    fields = {(t, s): _fields(t, s, p, psi, (psi, wt), shoe_field) for t in ARC_TYPES for s in "ij"}
    worst, count = 0.0, 0
    for ti in ARC_TYPES:
        for tj in ARC_TYPES:
            flex = ti.startswith("flexural") or tj.startswith("flexural")
            if shoe_field == "paper" and not flex:
                continue  # field-free kinds: tested once
            k = K.kind(K._kind_name(ti, tj, shoe_field))
            ref = _integrate(_forms(fields[ti, "i"], fields[tj, "j"], p), p, wt, n)
            worst = max(worst, _check_kind(k, ref, p, n))
            count += 1
    print(f"\n{shoe_field}: {count} kinds, {POINTS} points, {n} nodes; "
          f"worst |closed - quadrature| / ∫|f| = {worst:.2e}")


@pytest.mark.parametrize("t", DRUM_TYPES)
def test_circle_kinds_against_quadrature(t):
    """Drum over the circle: closed form = quadrature for one order; different orders and
    phases are orthogonal (quadrature ≤ 1e-12 ∫|f|), as the circle kinds assume."""
    rng = np.random.default_rng(7)
    k = K.kind(f"circle_{t}")
    n_pts = POINTS
    S = rng.integers(1, 25, n_pts).astype(float) if t != "breathing" else np.zeros(n_pts)
    Xi, Yi, Xj, Yj = (rng.uniform(-1.5, 1.5, n_pts) for _ in range(4))
    ring = {s.name: rng.uniform(0.5, 2, n_pts) for s in K.RING}
    R_d = rng.uniform(0.05, 0.2, n_pts)
    # The periodic trapezoidal rule on N points is exact for trigonometric polynomials of
    # degree < N; the integrands have degree ≤ 2·(24 + 2) = 52 < 128.
    N = 128
    phi, wt = 2 * np.pi * np.arange(N) / N, np.full(N, 2 * np.pi / N)

    def fields(kind, S_, X, Y):
        return drum_field(kind, S_[:, None], X[:, None], Y[:, None], phi)

    def forms(a, b):
        return {
            "M": (a["u"] * b["u"] + a["v"] * b["v"]).val * (ring["rho_d"] * ring["area_d"] * R_d)[:, None],
            "K_membrane": ((a["u"] + a["v1"]) * (b["u"] + b["v1"])).val * (ring["E_d"] * ring["area_d"] / R_d)[:, None],
            "K_bending": ((a["v1"] - a["u2"]) * (b["v1"] - b["u2"])).val * (ring["E_d"] * ring["inertia_d"] / R_d**3)[:, None],
        }

    values = dict(S=S, X_i=Xi, Y_i=Yi, X_j=Xj, Y_j=Yj, R_d=R_d, **ring)
    got = evaluate(k, **{a.name: values[a.name] for a in k.args})
    ref = forms(fields(t, S, Xi, Yi), fields(t, S, Xj, Yj))
    for name, f in ref.items():
        f = np.broadcast_to(f, (n_pts, phi.size))
        value, l1 = (f * wt).sum(-1), (np.abs(f) * wt).sum(-1)
        assert np.all(np.abs(got[name] - value) <= 1e-12 * l1 + 1e-300), (t, name)
    # orthogonality: other order (S + 1, S + 2) or the other phase
    other = {"ring_sin": "ring_cos", "ring_cos": "ring_sin", "breathing": "ring_cos"}[t]
    for kind_j, S_j in ((t, S + 1), (t, S + 2), (other, np.maximum(S, 1))):
        if kind_j == "breathing":
            continue
        ref = forms(fields(t, S, Xi, Yi), fields(kind_j, S_j, Xj, Yj))
        for name, f in ref.items():
            f = np.broadcast_to(f, (n_pts, phi.size))
            assert np.all(np.abs((f * wt).sum(-1)) <= 1e-12 * (np.abs(f) * wt).sum(-1) + 1e-300), (t, kind_j, name)


@pytest.mark.parametrize("shoe_field", SHOE_FIELDS)
def test_end_kinds(shoe_field):
    """u, v at ψ = ±h of every shoe type = the NumPy fields there (κ by quadrature)."""
    rng = np.random.default_rng(11)
    for t in K.SHOE_TYPES:
        name = f"end_{t}" + (f"__{shoe_field}" if t.startswith("flexural") else "")
        k = K.kind(name)
        p = _draw(rng, POINTS)
        if t.startswith("flexural"):
            put = np.array_split(rng.permutation(POINTS), 3)
            p["lam1_i"][put[0]] = 1.0 + DELTA
        h = p["h"][:, None]
        xm, wm = _gauss(96)
        got = evaluate(k, **{a.name: p[a.name] for a in k.args})
        f = _fields(t, "i", p, np.concatenate([-h, h], axis=1), (h * xm, h * wm), shoe_field)
        for col, end in enumerate(("start", "end")):
            for comp in ("u", "v"):
                ref = np.broadcast_to(f[comp].val, (POINTS, 2))[:, col]
                scale = np.broadcast_to(f[comp].A, (POINTS, 2))[:, col]
                assert np.all(np.abs(got[f"{comp}_{end}"] - ref) <= 1e-13 * scale), (name, comp, end)


# --------------------------------------------------------------------------- 2. mpmath


_MP_CASES = [
    # (row, column, field, overrides): exact and 1e-9 coincidences
    ("flexural_symmetric", "flexural_symmetric", "radial", dict(lam1_j="lam1_i", lam3_j="lam3_i", c_j="c_i")),
    ("flexural_antisymmetric", "flexural_antisymmetric", "radial", dict(lam3_j=("lam3_i", 1e-9))),
    ("flexural_symmetric", "flexural_antisymmetric", "paper", dict(lam1_j=("lam1_i", -1e-9))),
    ("flexural_antisymmetric", "ring_sin", "radial", dict(lam1_i=("S_j", 0.0))),
    ("ring_cos", "flexural_symmetric", "radial", dict(lam1_j=("S_i", 1e-9))),
    ("flexural_symmetric", "rigid_x", "radial", dict(lam1_i=("one", 1e-9))),
    ("ring_sin", "ring_cos", "radial", dict(S_j="S_i")),
]


@pytest.mark.parametrize("ti,tj,sf,over", _MP_CASES)
def test_numpy_matches_50_digit_sympy_form(ti, tj, sf, over):
    """At coincident points the float closed form equals its 50-digit mpmath value to
    1e-13 of ∫|f| (no cancellation near resonance), and so does the quadrature."""
    rng = np.random.default_rng(3)
    p = _draw(rng, 3)
    p["S_i"][:] = p["S_j"][:] = 3.0
    p["one"] = np.ones(3)
    for key, src in over.items():
        base, d = (src, 0.0) if isinstance(src, str) else src
        p[key] = p[base] + d
    k = K.kind(K._kind_name(ti, tj, sf))
    args = {a.name: p[a.name] for a in k.args}
    got = evaluate(k, **args)
    ref = _reference(ti, tj, p, sf, 160)
    for m in range(3):
        mp = evaluate_mp(k, 50, **{n: repr(float(v[m])) for n, v in args.items()})
        for name, (value, l1, _) in ref.items():
            assert abs(got[name][m] - float(mp[name])) <= 1e-13 * l1[m], (k.name, name, m)
            assert abs(value[m] - float(mp[name])) <= 1e-12 * l1[m], (k.name, name, m)


# --------------------------------------------------------------------------- 3. assembly


def _dof_type(d):
    if d.component == "drum":
        return "breathing" if d.kind == "breathing" else f"ring_{d.phase}"
    return f"rigid_{d.motion}" if d.kind == "rigid" else f"flexural_{d.family}"


def _slot_values(brake, layout, d, s):
    if d.component == "drum":
        X, Y = drum_amplitudes(brake, d, layout.drum)
        return {f"S_{s}": float(d.order), f"X_{s}": X, f"Y_{s}": Y}
    if d.kind != "flexural":
        return {}
    part = getattr(brake, d.component)
    lam1, lam3 = shoe.characteristic_values(part.arc_rad, d.mode, family=d.family, method=brake.model.method)
    c = float(shoe.shape_coefficient(lam1, lam3, part.half_arc, d.family))
    return {f"lam1_{s}": lam1, f"lam3_{s}": lam3, f"c_{s}": c}


def _closed_form_system(brake, layout, friction_at, supports):
    """M, K, K_sup, A, B from the block kinds, entry by entry (a loop: this is a test)."""
    n = layout.size
    out = {m: np.zeros((n, n)) for m in ("M", "K", "K_sup", "A", "B")}
    slots = [(_dof_type(d), _slot_values(brake, layout, d, "i"), _slot_values(brake, layout, d, "j")) for d in layout]
    ring = brake.drum
    rc = brake.lining.contact_radius
    for name in ("leading", "trailing"):
        part = getattr(brake, name)
        arc = {"h": part.half_arc, "P": part.mid, "R": part.radius, "R_d": ring.radius,
               "e": rc - part.radius if friction_at == "surface" else 0.0,
               "e_d": rc - ring.radius if friction_at == "surface" else 0.0,
               "rho": part.rho, "area": part.area, "E": part.E, "inertia": part.inertia}
        on = [i for i, d in enumerate(layout) if d.component in ("drum", name)]
        for r in on:
            for c in on:
                (tr, si, _), (tc, _, sj) = slots[r], slots[c]
                k = K.kind(K._kind_name(tr, tc, layout.shoe_field))
                vals = {**arc, **si, **sj}
                got = evaluate(k, **{a.name: vals[a.name] for a in k.args})
                out["A"][r, c] += got["A"]
                out["B"][r, c] += got["B"]
                if "M" in got and layout[r].component == layout[c].component:
                    out["M"][r, c] += got["M"]
                    out["K"][r, c] += got["K"]
        for end, springs in (supports or {}).get(name, {}).items():
            vals = {}
            for r in on:
                if layout[r].component != name:
                    continue
                tr, si, _ = slots[r]
                k = K.kind(f"end_{tr}" + (f"__{layout.shoe_field}" if tr.startswith("flexural") else ""))
                got = evaluate(k, **{a.name: {**arc, **si}[a.name] for a in k.args})
                vals[r] = (float(got[f"u_{end}"]), float(got[f"v_{end}"]))
            for r, (ur, vr) in vals.items():
                for c, (uc, vc) in vals.items():
                    out["K_sup"][r, c] += springs.get("radial", 0.0) * ur * uc + springs.get("tangential", 0.0) * vr * vc
    drum = [i for i, d in enumerate(layout) if d.component == "drum"]
    for r in drum:
        for c in drum:
            dr, dc = layout[r], layout[c]
            if dr.order != dc.order or dr.phase != dc.phase:
                continue
            t = slots[r][0]
            k = K.kind(f"circle_{t}")
            vals = {"S": float(dr.order), "R_d": ring.radius, "rho_d": ring.rho, "area_d": ring.area,
                    "E_d": ring.E, "inertia_d": ring.inertia, **slots[r][1], **slots[c][2]}
            got = evaluate(k, **{a.name: vals[a.name] for a in k.args})
            out["M"][r, c] += got["M"]
            out["K"][r, c] += got["K_bending"] + (got["K_membrane"] if layout.drum == "extensible" else 0.0)
    return out


@pytest.mark.parametrize("shoe_field,drum,friction_at", [
    ("radial", "extensible", "surface"), ("paper", "inextensible", "neutral"), ("radial", "inextensible", "surface"),
])
def test_closed_forms_assemble_to_ritz_quadrature(shoe_field, drum, friction_at):
    """A Ritz system (rigid + 2 modes per family per shoe, drum orders 0…6, supports) from the
    closed forms = ritz_quadrature.assemble, entry by entry, to 1e-12 of each matrix's largest."""
    brake = params.reference("paper")
    layout = DofLayout.ritz(range(0, 7), drum, {"symmetric": 2, "antisymmetric": 2, "rigid": True},
                            shoe_field=shoe_field)
    supports = {"leading": {"start": {"radial": 3e7, "tangential": 5e7}, "end": {"tangential": 1e6}},
                "trailing": {"end": {"radial": 2e7, "tangential": 4e7}}}
    ref = assemble(brake, layout, friction_at=friction_at, supports=supports)
    got = _closed_form_system(brake, layout, friction_at, supports)
    for m in ("M", "K", "K_sup", "A", "B"):
        R = getattr(ref, m)
        assert np.abs(got[m] - R).max() <= 1e-12 * np.abs(R).max(), (m, np.abs(got[m] - R).max() / np.abs(R).max())


# --------------------------------------------------------------------------- cost


def test_derivation_derives_every_kind():
    """Deriving every kind from scratch gives the catalogue's count (its time, ~2 s, is printed,
    not asserted: speed is measured by `make bench`, not by the suite on a loaded machine)."""
    K.all_kinds.cache_clear()
    t0 = time.perf_counter()
    ks = K.all_kinds()
    dt = time.perf_counter() - t0
    print(f"\n{len(ks)} kinds derived in {dt:.2f} s")
    assert len(ks) == 36 + 2 * 28 + 3 + 3 + 2 * 2 + (1 + 3 + 3 + 2 * 2)  # + the factored drum kinds


# --------------------------------------------------------------------------- the table itself


def test_table_pairs_at_coincidences():
    """Each pair of the two-frequency table (cos, sin, normalised cosh/sinh in either
    normaliser, constant) = quadrature over [−h, h] at random a, b with a = b exactly and
    1e-9 apart: the resonance-safe forms hold at and near a = b."""
    import sympy as sp

    from derivations.blocks.functions import NUMPY
    from derivations.blocks.table import HypFreq, pair

    a, b, h = sp.symbols("a b h", positive=True)
    rng = np.random.default_rng(5)
    n = 2000
    av = rng.uniform(0.5, 14, n)
    bv = rng.uniform(0.5, 14, n)
    third = np.array_split(np.arange(n), 3)
    bv[third[0]] = av[third[0]]
    bv[third[1]] = av[third[1]] + DELTA
    hv = rng.uniform(0.5, 1.6, n)
    x, w = _gauss(_nodes_for(28 * hv))
    X, W = hv[:, None] * x, hv[:, None] * w
    kinds = [("cos", None), ("sin", None), ("cosh", "cosh"), ("sinh", "cosh"), ("cosh", "sinh"), ("sinh", "sinh")]

    def values(kind, norm, freq, t):
        if kind in ("cos", "sin"):
            return getattr(np, kind)(freq[:, None] * t)
        ch, sh, _ = _hyperbolic(freq[:, None], t, hv[:, None], norm)
        return ch if kind == "cosh" else sh

    order = (sp.cosh, sp.sinh, sp.cos, sp.sin)
    for kf, nf in kinds:
        for kg, ng in kinds + [("const", None)]:
            f, g = getattr(sp, kf), (getattr(sp, kg) if kg != "const" else sp.cos)
            if order.index(f) > order.index(g) and kg != "const":
                continue  # the table takes hyperbolic first
            hyps = {}
            if nf:
                hyps[a] = HypFreq.of(a, nf)
            if ng:
                hyps[b] = HypFreq.of(b, ng)
            bb = sp.S.Zero if kg == "const" else b
            e = pair(f, a, g, bb, h, hyps)
            fn = sp.lambdify((a, b, h), e, modules=[NUMPY, "numpy"])
            got = np.broadcast_to(fn(av, bv, hv), (n,))
            fv = values(kf, nf, av, X) * (1.0 if kg == "const" else values(kg, ng, bv, X))
            ref, l1 = (fv * W).sum(-1), (np.abs(fv) * W).sum(-1)
            assert np.all(np.abs(got - ref) <= 1e-13 * l1), (kf, nf, kg, ng)


def test_ring_circle_reduces_to_spec_inextensible_ring():
    """With the inextensible doublet amplitudes (X = ±1, Y = 1/S) the circle kinds give
    SPEC §3 exactly (symbolically): no membrane strain, m = π ρ A R (1 + 1/S²),
    k = π E I (S² − 1)²/R³, for both phases."""
    import sympy as sp

    S = sp.Symbol("S", integer=True, positive=True)
    rho, area, E, inertia = K.RING
    R = sp.Symbol("R_d", positive=True)
    for t, X in (("ring_sin", 1), ("ring_cos", -1)):
        k = K.kind(f"circle_{t}")
        sub = {sp.Symbol("X_i", real=True): X, sp.Symbol("X_j", real=True): X,
               sp.Symbol("Y_i", real=True): 1 / S, sp.Symbol("Y_j", real=True): 1 / S}
        assert sp.simplify(k.output("K_membrane").xreplace(sub)) == 0
        assert sp.simplify(k.output("M").xreplace(sub) - sp.pi * rho * area * R * (1 + 1 / S**2)) == 0
        assert sp.simplify(k.output("K_bending").xreplace(sub) - sp.pi * E * inertia * (S**2 - 1) ** 2 / R**3) == 0


def test_no_overflow_at_large_lambda3_h():
    """The closed forms hold only sin, cos, tanh, Sinc, Tanhc (no cosh, sinh or exp that could
    overflow), and at λ3 h up to 600 — where cosh(λ3 h)² overflows — the flexural pairs still
    equal the quadrature to 1e-12 ∫|f| (floating-point errors raised, not ignored)."""
    import sympy as sp

    from derivations.blocks.functions import Sinc, Tanhc

    allowed = {sp.sin, sp.cos, sp.tanh, Sinc, Tanhc}
    for k in K.all_kinds():
        for name, e in k.outputs:
            assert {type(f) for f in e.atoms(sp.Function)} <= allowed, (k.name, name)
    rng = np.random.default_rng(9)
    p = _draw(rng, 20)
    p["h"] = rng.uniform(1.0, 1.5, 20)
    for s in "ij":
        p[f"lam3_{s}"] = rng.uniform(300.0, 400.0, 20)
    # (λ1 kept ≤ 14: trigonometric arguments of ~500 rad cost both sides ~1e-13 of their
    # terms in sin/cos rounding, which is not what this test is about.)
    p["lam3_j"][:5] = p["lam3_i"][:5]
    # 16 panels: the boundary layers e^{−λ3(h − |ψ|)} are resolved by short panels (one
    # 1600-node rule on the whole arc loses ~1e-10 in its end nodes and weights).
    panels = 16
    n = _nodes_for(800.0 * p["h"] / panels)
    for shoe_field in SHOE_FIELDS:
        for ti in ("flexural_symmetric", "flexural_antisymmetric"):
            for tj in ("flexural_symmetric", "flexural_antisymmetric"):
                k = K.kind(K._kind_name(ti, tj, shoe_field))
                ref = _reference(ti, tj, p, shoe_field, n, panels)
                _check_kind(k, ref, p, n)
                got = evaluate(k, **{a.name: p[a.name] for a in k.args})
                for m in range(0, 20, 7):
                    mp = evaluate_mp(k, 50, **{a.name: repr(float(p[a.name][m])) for a in k.args})
                    for name, (_, l1, _) in ref.items():
                        assert abs(got[name][m] - float(mp[name])) <= 1e-13 * l1[m], (k.name, name, m)
