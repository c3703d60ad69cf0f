"""One symbolic derivation per block kind of the Ritz model (SPEC §10), by the table.

Matrix entry (r, c) of the Ritz system is a sum over the arcs of *arc blocks* — integrals over
one arc of products of a field of the row coordinate (slot i) and one of the column coordinate
(slot j), :mod:`derivations.blocks.fields` — plus the drum's own *circle blocks* and the shoe
supports' *point terms*. With g the lining gap per unit coordinate (u for a shoe coordinate,
−u for a drum one) and w the friction slip (−v^c for a shoe, +v^c for the drum), the forms
are those of :mod:`brakegen.ritz_quadrature` (SPEC §5, §10; ∫ over ψ ∈ [−h, h]):

- ``arc_<ti>__<tj>`` (any two coordinate types on one arc, ordered: row type, column type):
  ``A`` = −∫ g_i g_j (rad), ``B`` = ∫ w_i g_j (rad); when both are shoe coordinates also
  ``M`` = ρAR ∫ (u_i u_j + v_i v_j) (kg) and ``K`` = (EI/R³) ∫ (u_i″+u_i)(u_j″+u_j) (N/m);
- ``circle_<t>`` (one drum type and order S with itself: ring modes of different orders or
  phases are orthogonal over the circle, so nothing else is nonzero): ``M`` = ρ_d A_d R_d ∫
  (u_i u_j + v_i v_j), ``K_membrane`` = (E_d A_d/R_d) ∫ (u_i + v_i′)(u_j + v_j′) (absent for the
  inextensible drum), ``K_bending`` = (E_d I_d/R_d³) ∫ (v_i′ − u_i″)(v_j′ − u_j″), over φ ∈ [0, 2π);
- ``end_<t>`` (a shoe coordinate type): its u and v at ψ = −h ("start") and ψ = +h ("end");
  a support of springs k_r, k_t at an end adds k_r u_i u_j + k_t v_i v_j to K_sup.

Shoe flexural types are derived in each shoe field (``radial``, ``paper``); kinds without a
flexural coordinate are field-free (102 kinds, plus 11 factored drum kinds below: 113 in all, derived in
about 2–3 s). Each kind's
arguments are ordered: the arc's (:class:`~derivations.blocks.fields.ArcSymbols`, those used),
then slot i's, then slot j's; a flexural slot takes λ1, λ3 *and* its shape coefficient c
(:func:`~derivations.blocks.fields.shape_coefficient` gives c of the exact modes), so the forms
hold for any λ's and stay finite at λ1 = 1 (rigid-motion resonance) where that c does not.

Numerics (tests/test_blocks.py): every output is a rational function of sin, cos of a h, b h,
tanh(λ3 h), Sinc((a − b)h) and Tanhc((a − b)h) — finite at every coincidence and for any λ3 h
(no cosh, sinh or exp). Measured against quadrature of the definitions: ≤ 9e-13 of ∫|integrand|
over λ3 h ≥ 0.5 (real modes have λ3 h ≥ 0.84 up to 229° arcs); the antisymmetric radial forms
lose about (λ3 h)⁻² ulps as λ3 h → 0 (arcs near 255°, where λ3 stops being real), where the
field itself is a small difference of O(1/λ3) terms.

The generated kernels are the package ``brakegen_blocks`` (:func:`derivations.blocks.catalog`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from derivations.symbols import psi

from .fields import ARC, ARC_TYPES, DRUM_TYPES, SHOE_FIELDS, Field, Slot, drum, field_of
from .functions import Sinc
from .table import at_point, integrate_arc

I, J = Slot("i"), Slot("j")
#: The drum ring's symbols for the circle blocks: ρ_d, A_d, E_d, I_d (R_d is ARC.R_d).
RING = tuple(sp.Symbol(n, positive=True) for n in ("rho_d", "area_d", "E_d", "inertia_d"))
SHOE_TYPES = tuple(t for t in ARC_TYPES if t not in DRUM_TYPES)


@dataclass(frozen=True)
class Kind:
    """One block kind: named closed-form outputs in an ordered argument list."""

    name: str
    doc: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]

    def __post_init__(self):
        declared = set(self.args)
        assert len(declared) == len(self.args), f"{self.name}: an argument twice"
        for name, e in self.outputs:
            missing = sorted(map(str, e.free_symbols - declared))
            assert not missing, f"{self.name}.{name}: undeclared symbols {missing}"
            assert not e.has(sp.Piecewise, sp.Integral), f"{self.name}.{name}"

    def output(self, name: str) -> sp.Expr:
        return dict(self.outputs)[name]


def _args(exprs, head, fi: Field, fj: Field) -> tuple[sp.Symbol, ...]:
    used = set().union(*(e.free_symbols for e in exprs))
    order = list(head) + list(fi.args) + list(fj.args)
    return tuple(s for s in order if s in used)


def _gap(f: Field) -> sp.Expr:
    return f.u if f.component == "shoe" else -f.u


def _slip(f: Field) -> sp.Expr:
    return -f.contact() if f.component == "shoe" else f.contact()


def _kind_name(ti: str, tj: str, shoe_field: str) -> str:
    flex = ti.startswith("flexural") or tj.startswith("flexural")
    return f"arc_{ti}__{tj}" + (f"__{shoe_field}" if flex else "")


def arc_kind(ti: str, tj: str, shoe_field: str = "radial") -> Kind:
    """The arc block of row type ``ti`` against column type ``tj`` (module docstring)."""
    fi, fj = field_of(ti, I, shoe_field), field_of(tj, J, shoe_field)
    hyps = fi.hyps + fj.hyps
    h = ARC.h

    def integral(e):
        return integrate_arc(e, h, hyps)

    outs = []
    if fi.component == fj.component == "shoe":
        outs.append(("M", ARC.rho * ARC.area * ARC.R * integral(fi.u * fj.u + fi.v * fj.v)))
        ki, kj = fi.du(2) + fi.u, fj.du(2) + fj.u
        outs.append(("K", ARC.E * ARC.inertia / ARC.R**3 * integral(ki * kj)))
    outs.append(("A", -integral(_gap(fi) * _gap(fj))))
    outs.append(("B", integral(_slip(fi) * _gap(fj))))
    doc = f"arc block, row {ti} (slot i), column {tj} (slot j)" + (
        f", {shoe_field} shoe field" if "__" + shoe_field in _kind_name(ti, tj, shoe_field) else ""
    )
    return Kind(_kind_name(ti, tj, shoe_field), doc, _args([e for _, e in outs], ARC.ordered(), fi, fj),
                tuple(outs))


def circle_kind(t: str) -> Kind:
    """The drum's own block of type ``t`` (one order S, slot i's amplitudes against slot j's)."""
    # ∫₀^{2π} of a 2π-periodic integrand = ∫_{−π}^{π}: the table with h = π, P = 0; S = S′ is
    # one symbol (integer), so sin(Sπ) and sin(2Sπ) vanish exactly.
    S = sp.Symbol("S", integer=True, positive=True)
    si, sj = Slot("i"), Slot("j")
    fi = drum(t, si, ARC, at=psi)
    fj = drum(t, sj, ARC, at=psi)
    sub = {si.S: S, sj.S: S}
    ui, vi, uj, vj = (x.xreplace(sub) for x in (fi.u, fi.v, fj.u, fj.v))
    rho, area, E, inertia = RING
    R = ARC.R_d

    def integral(e):
        return integrate_arc(e, sp.pi, ())

    d = lambda e: e.diff(psi)  # noqa: E731
    # Factored (small polynomials in X, Y, S): the expanded K_membrane, π(S²Y_iY_j − S X_iY_j
    # − …), would cancel to the strain amplitude (X_i − S Y_i)(X_j − S Y_j) and lose digits.
    outs = tuple((n, sp.factor(e)) for n, e in (
        ("M", rho * area * R * integral(ui * uj + vi * vj)),
        ("K_membrane", E * area / R * integral((ui + d(vi)) * (uj + d(vj)))),
        ("K_bending", E * inertia / R**3 * integral((d(vi) - d(d(ui))) * (d(vj) - d(d(uj))))),
    ))
    head = (S,) + RING + (R,)
    args = tuple(x for x in head + (si.X, si.Y, sj.X, sj.Y)
                 if any(e.has(x) for _, e in outs))
    return Kind(f"circle_{t}", f"drum over the circle, {t}, one order S", args, outs)


def end_kind(t: str, shoe_field: str = "radial") -> Kind:
    """u, v of a shoe coordinate type at its arc's ends ψ = −h (start) and +h (end)."""
    f = field_of(t, I, shoe_field)
    h = ARC.h
    outs = []
    for end, where in (("start", -h), ("end", h)):
        outs.append((f"u_{end}", at_point(f.u, where, h, f.hyps)))
        outs.append((f"v_{end}", at_point(f.v, where, h, f.hyps)))
    name = f"end_{t}" + (f"__{shoe_field}" if t.startswith("flexural") else "")
    empty = Field("", "shoe", sp.S.Zero, sp.S.Zero, ())
    return Kind(name, f"end values of {t}", _args([e for _, e in outs], ARC.ordered(), f, empty), tuple(outs))


# --------------------------------------------------------------------------- factored drum kinds
#
# Every drum field on an arc is ONE trigonometric atom of the drum angle φ = P + ψ times a
# coefficient: a ring coordinate of order S has gap g = −u = −X·f(Sφ) and slip w = v^c = W·f̃(Sφ)
# (f, f̃ = sin, cos or cos, sin), the breathing one g = −1 = −cos(0φ), w = 0. So the arc blocks
# with a drum coordinate factor into per-coordinate coefficients (``drum_weights_<t>``) times
# integrals of atoms that no longer depend on the coordinate's amplitudes:
#
# - drum × drum: ∫ f(Sφ) f′(S′φ) over the arc, which the product-to-sum identities reduce to
#   ∫ cos kφ and ∫ sin kφ at the integer frequencies k = |S ± S′| (``arc_trig_integral``:
#   2h·Sinc(kh)·(cos kP, sin kP), exact at k = 0, i.e. S = S′);
# - shoe × drum: ∫ g_i sin(Sφ), ∫ g_i cos(Sφ), ∫ w_i sin(Sφ), ∫ w_i cos(Sφ) of a shoe coordinate
#   (``moment_<shoe type>[__<field>]``, by the same table, order S ≥ 0: S = 0 is the breathing
#   atom, finite there by h·Sinc(Sh); λ1 = S exact as in every arc kind).
#
# The assembler (brakegen.ritz_assembly) then forms A = −∫ g g and B = ∫ w g of those pairs
# from these few values instead of one full kernel per pair; tests/test_block_kernels.py
# checks the factorisation against the arc kinds and against quadrature.

ORDER = sp.Symbol("order", integer=True, nonnegative=True)
FREQUENCY = sp.Symbol("freq", nonnegative=True)
PHI = sp.Symbol("phi", real=True)
ATOMS = (("sin", sp.sin), ("cos", sp.cos))


def trig_integral_kind() -> Kind:
    """∫_{−h}^{h} cos(k(P + ψ)) dψ and ∫ sin(k(P + ψ)) dψ for a frequency k ≥ 0 (1/rad)."""
    k, h, P = FREQUENCY, ARC.h, ARC.P
    outs = (("int_cos", 2 * h * Sinc(k * h) * sp.cos(k * P)), ("int_sin", 2 * h * Sinc(k * h) * sp.sin(k * P)))
    # the table's forms for k > 0 (which divide by k) are the same functions
    kp = sp.Symbol("kp", positive=True)
    for (_, e), f in zip(outs, (sp.cos, sp.sin)):
        table = integrate_arc(f(kp * (P + psi)), h)
        mine = e.xreplace({k: kp}).replace(Sinc, lambda x: sp.sin(x) / x)
        assert sp.simplify(sp.expand_trig(table - mine)) == 0
    return Kind("arc_trig_integral", "integrals over an arc of cos and sin of k times the drum angle",
                (h, P, k), outs)


def drum_weights_kind(t: str) -> Kind:
    """The coefficients of a drum coordinate's gap g = −u and slip w = v^c on sin(Sφ), cos(Sφ)."""
    f = drum(t, I, ARC)
    outs = []
    for field, e in (("gap", -f.u), ("slip", f.contact())):
        on_phi = sp.expand(e.xreplace({psi: PHI - ARC.P}))
        S = I.S if t != "breathing" else sp.S.Zero
        coeffs = {name: sp.expand(on_phi).coeff(fn(S * PHI)) if t != "breathing" else sp.S.Zero
                  for name, fn in ATOMS}
        if t == "breathing":
            coeffs["cos"] = on_phi  # a constant: cos(0φ) = 1
        rest = on_phi - sum(c * fn(S * PHI) for (name, fn), c in zip(ATOMS, coeffs.values()))
        assert sp.simplify(rest) == 0, (t, field, rest)
        assert not any(c.has(PHI, psi, ARC.P) for c in coeffs.values())
        outs += [(f"{field}_on_{name}", coeffs[name]) for name, _ in ATOMS]
    empty = Field("", "shoe", sp.S.Zero, sp.S.Zero, ())
    head = (ARC.R_d, ARC.e_d)
    return Kind(f"drum_weights_{t}", f"coefficients of the gap and slip of {t} on its atoms",
                _args([e for _, e in outs], head, f, empty), tuple(outs))


#: The transcendental values a moment kind takes as arguments (computed once per coordinate or
#: once per order and arc by the caller, shared by every pair): name → the value it stands for.
SHARED = {
    "sinl1h_i": sp.sin(I.lam1 * ARC.h), "cosl1h_i": sp.cos(I.lam1 * ARC.h), "tanhl3h_i": sp.tanh(I.lam3 * ARC.h),
    "sinSh": sp.sin(ORDER * ARC.h), "cosSh": sp.cos(ORDER * ARC.h),
    "sinSP": sp.sin(ORDER * ARC.P), "cosSP": sp.cos(ORDER * ARC.P),
}
SHARED_SYMBOLS = {name: sp.Symbol(name, real=True) for name in SHARED}


def moment_kind(t: str, shoe_field: str = "radial") -> Kind:
    """∫ g_i·atom and ∫ w_i·atom over the arc for a shoe coordinate type ``t`` and the drum
    atoms sin(Sφ), cos(Sφ) of order S ≥ 0 (φ = P + ψ).

    The per-coordinate values sin λ1h, cos λ1h, tanh λ3h and the per-order sin Sh, cos Sh,
    sin SP, cos SP are arguments (:data:`SHARED`): only Sinc((λ1 − S)h) — the one coincidence-
    safe factor, λ1 = S — is left to compute per pair (the caller passes consistent values:
    tests/test_block_kernels.py checks the kernels so against quadrature)."""
    f = field_of(t, I, shoe_field)
    phi = ARC.P + psi
    outs = []
    swap = {v: SHARED_SYMBOLS[k] for k, v in SHARED.items()}
    for field, e in (("gap", _gap(f)), ("slip", _slip(f))):
        for name, fn in ATOMS:
            value = integrate_arc(e * fn(ORDER * phi), ARC.h, f.hyps, zero_ok={ORDER})
            outs.append((f"{field}_{name}", value.xreplace(swap)))
    left = {g for _, e in outs for g in e.atoms(sp.sin, sp.cos, sp.tanh)} & set(SHARED.values())
    assert not left, (t, left)
    name = f"moment_{t}" + (f"__{shoe_field}" if t.startswith("flexural") else "")
    empty = Field("", "drum", sp.S.Zero, sp.S.Zero, (ORDER,) + tuple(SHARED_SYMBOLS.values()))
    return Kind(name, f"moments of the gap and slip of {t} against the drum atoms of one order",
                _args([e for _, e in outs], ARC.ordered(), f, empty), tuple(outs))


def _per_shoe_type(make, seen: set) -> list[Kind]:
    """``make(t, shoe_field)`` for every shoe type and field, each kind once (a kind without a
    flexural coordinate is the same in both fields); ``seen`` holds the names taken so far."""
    out = []
    for shoe_field in SHOE_FIELDS:
        for t in SHOE_TYPES:
            k = make(t, shoe_field)
            if k.name not in seen:
                seen.add(k.name)
                out.append(k)
    return out


def factored_kinds() -> tuple[Kind, ...]:
    """The factored drum kinds (comment above), in a fixed order."""
    return tuple([trig_integral_kind()] + [drum_weights_kind(t) for t in DRUM_TYPES]
                 + _per_shoe_type(moment_kind, set()))


@lru_cache(maxsize=None)
def all_kinds() -> tuple[Kind, ...]:
    """Every kind, in a fixed order: arc kinds (field-free ones once, flexural ones per field),
    circle kinds, end kinds, then the factored drum kinds (:func:`factored_kinds`)."""
    out, seen = [], set()
    for shoe_field in SHOE_FIELDS:
        for ti in ARC_TYPES:
            for tj in ARC_TYPES:
                name = _kind_name(ti, tj, shoe_field)
                if name not in seen:
                    seen.add(name)
                    out.append(arc_kind(ti, tj, shoe_field))
    out += [circle_kind(t) for t in DRUM_TYPES]
    out += _per_shoe_type(end_kind, seen)
    out += factored_kinds()
    return tuple(out)


def kind(name: str) -> Kind:
    for k in all_kinds():
        if k.name == name:
            return k
    raise KeyError(name)
