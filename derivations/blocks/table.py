"""The two-frequency antiderivative table: ∫_{−h}^{h} f(aψ) g(bψ) dψ, resonance-safe (SPEC §6, §10).

The integrands of every block are polynomials in the atoms

    cos aψ, sin aψ                       (trigonometric; a a shoe λ1, a drum order S, or 1),
    cosh aψ / N_a, sinh aψ / N_a         (hyperbolic, *normalised*; a a shoe λ3),
    1                                    (a constant: frequency 0),

where the drum's sin S(ψ + P) is first split by the addition theorem
(:func:`derivations.integrals.shift_trig`) and N_a is the shape's normaliser, cosh(ah)
(symmetric family) or sinh(ah) (antisymmetric). Each product of two atoms is even or odd in ψ;
odd ones vanish. Every frequency is a different symbol per mode (λ of mode i and of mode j, S
and S′), so a coincidence — i = j, λ1 = S, two equal λ's, S = S′ — is only a value of the
arguments, and the table's forms must be exact there. With t_a = tanh(ah),
r_c = cosh(ah)/N_a, r_s = sinh(ah)/N_a (1 and t_a for N = cosh; 1/t_a and 1 for N = sinh):

    ∫ cos aψ cos bψ          = h·Sinc((a − b)h) + H⁺(a, b)
    ∫ sin aψ sin bψ          = h·Sinc((a − b)h) − H⁺(a, b)
        H⁺ = (sin ah cos bh + cos ah sin bh)/(a + b)  (a + b > 0: all frequencies are positive)
    ∫ cos aψ                 = 2 sin(ah)/a
    ∫ (cosh aψ/N_a) cos bψ   = 2 (a r_s cos bh + b r_c sin bh)/(a² + b²)     (never resonant)
    ∫ (sinh aψ/N_a) sin bψ   = 2 (a r_c sin bh − b r_s cos bh)/(a² + b²)
    ∫ (cosh aψ/N_a)(cosh bψ/N_b) = D + Σ,   ∫ (sinh aψ/N_a)(sinh bψ/N_b) = Σ − D
        Σ = (r_s^a r_c^b + r_c^a r_s^b)/(a + b)          (= sinh((a + b)h)/((a + b) N_a N_b))
        D = h r_c^a r_c^b (1 − t_a t_b) Tanhc((a − b)h)  (= sinh((a − b)h)/((a − b) N_a N_b))
    ∫ 1                      = 2h

No result divides by a − b, none holds a cosh or sinh that grows with λ3 h (only tanh), and no
``integrate`` or ``Piecewise`` is involved. Only the arguments a h, b h and (a − b) h reach a
transcendental function.

The hyperbolic normalisers are bookkept by :class:`HypFreq`: the shapes write cosh aψ·ι_a
with a placeholder ι_a = 1/N_a, and each hyperbolic factor of a product consumes one ι of its
own frequency — a hyperbolic atom without its ι (unnormalised) is refused, and so is a bare ι
left over, unless ``bare=True`` keeps it as the symbol (the antisymmetric radial field's
rigid-rotation constant κ holds one, which cancels in v = κ − ∫Φ).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivations.integrals import shift_trig
from derivations.symbols import psi

from .functions import Sinc, Tanhc

_TRIG = (sp.cos, sp.sin)
_HYP = (sp.cosh, sp.sinh)
_EVEN = (sp.cos, sp.cosh)
_ORDER = (sp.cosh, sp.sinh, sp.cos, sp.sin)  # canonical order of the two factors of a pair


@dataclass(frozen=True)
class HypFreq:
    """A hyperbolic frequency ``a`` (a symbol, λ3 of one mode) with its normaliser.

    ``normaliser``: ``"cosh"`` (N_a = cosh ah) or ``"sinh"`` (N_a = sinh ah); ``inv`` is the
    placeholder symbol the shapes carry for 1/N_a.
    """

    a: sp.Symbol
    normaliser: str
    inv: sp.Symbol

    @classmethod
    def of(cls, a: sp.Symbol, normaliser: str) -> "HypFreq":
        if normaliser not in ("cosh", "sinh"):
            raise ValueError(normaliser)
        return cls(a, normaliser, sp.Symbol(f"_inv{normaliser}_{a.name}", positive=True))

    def t(self, h: sp.Expr) -> sp.Expr:
        return sp.tanh(self.a * h)

    def ratios(self, h: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """(r_c, r_s) = (cosh ah, sinh ah)/N_a in tanh(ah) alone."""
        t = self.t(h)
        return (sp.S.One, t) if self.normaliser == "cosh" else (1 / t, sp.S.One)


def _frequency(f: sp.Function) -> sp.Expr:
    arg = f.args[0]
    a = arg.diff(psi)
    if a.has(psi) or sp.expand(arg - a * psi) != 0:
        raise ValueError(f"not a pure frequency of psi: {f}")
    return a


def _canonical(k: sp.Expr) -> sp.Expr:
    k = sp.expand(k)
    return -k if k.could_extract_minus_sign() else k


def h_difference(a: sp.Expr, b: sp.Expr, h: sp.Expr, zero_ok=frozenset()) -> sp.Expr:
    """sin((a − b)h)/(a − b) for frequencies a, b ≥ 0, exact at a = b: h·Sinc((a − b)h).

    ``zero_ok``: frequency symbols that may take the value 0 (a drum order S ≥ 0 of the moment
    kinds); against the constant (frequency 0) such a one gives h·Sinc(ah), finite at a = 0."""
    k = _canonical(a - b)
    if k == 0:
        return h
    if a == 0 or b == 0:
        if k in zero_ok:
            return h * Sinc(k * h)
        return sp.sin(k * h) / k  # the other is positive: no resonance
    return h * Sinc(k * h)


def h_sum(a: sp.Expr, b: sp.Expr, h: sp.Expr, zero_ok=frozenset()) -> sp.Expr:
    """sin((a + b)h)/(a + b) for a + b > 0, by the addition theorem (no new argument);
    ``zero_ok`` as in :func:`h_difference`."""
    if a == 0 and b == 0:
        return h
    if b == 0 or a == 0:
        k = a + b
        if k in zero_ok:
            return h * Sinc(k * h)
        return sp.sin(k * h) / k
    if sp.expand(a - b) == 0:
        return sp.sin(a * h) * sp.cos(a * h) / a
    return (sp.sin(a * h) * sp.cos(b * h) + sp.cos(a * h) * sp.sin(b * h)) / (a + b)


def pair(f, a, g, b, h, hyps: dict, zero_ok=frozenset()) -> sp.Expr:
    """∫_{−h}^{h} f(aψ) g(bψ) dψ for f, g in canonical order (hyperbolic first); a hyperbolic
    factor stands for its normalised atom (divided by N of its frequency, from ``hyps``);
    ``zero_ok``: trigonometric frequencies that may be 0 (:func:`h_difference`)."""
    if (f in _EVEN) != (g in _EVEN):
        return sp.S.Zero  # odd integrand
    if f in _HYP:
        ha = hyps[a]
        rca, rsa = ha.ratios(h)
        if g in _HYP:
            hb = hyps[b]
            rcb, rsb = hb.ratios(h)
            ta, tb = ha.t(h), hb.t(h)
            if sp.expand(a - b) == 0:
                D = h * rca * rcb * (1 - ta * tb)
                Sig = (rsa * rcb + rca * rsb) / (2 * a)
            else:
                D = h * rca * rcb * (1 - ta * tb) * Tanhc(_canonical(a - b) * h)
                Sig = (rsa * rcb + rca * rsb) / (a + b)
            return D + Sig if f is sp.cosh else Sig - D
        if f is sp.cosh:
            return 2 * (a * rsa * sp.cos(b * h) + b * rca * sp.sin(b * h)) / (a**2 + b**2)
        return 2 * (a * rca * sp.sin(b * h) - b * rsa * sp.cos(b * h)) / (a**2 + b**2)
    if f is sp.cos:
        return h_difference(a, b, h, zero_ok) + h_sum(a, b, h, zero_ok)
    return h_difference(a, b, h, zero_ok) - h_sum(a, b, h, zero_ok)


def _factors(dep: sp.Expr) -> list[tuple]:
    out = []
    for base, e in (x.as_base_exp() for x in sp.Mul.make_args(dep)):
        if base == 1:
            continue
        if not (isinstance(base, _ORDER) and e.is_Integer and e > 0):
            raise ValueError(f"cannot integrate factor {base}**{e} with the table")
        out.extend([(base.func, _frequency(base))] * int(e))
    return out


def integrate_arc(integrand: sp.Expr, h: sp.Expr, hyps=(), *, bare: bool = False, zero_ok=()) -> sp.Expr:
    """∫_{−h}^{h} ``integrand`` dψ by the table (module docstring).

    ``integrand``: a polynomial in the atoms (drum atoms may have arguments S(ψ + P)); its
    coefficients may hold any ψ-free symbols. ``hyps``: the :class:`HypFreq` of every
    hyperbolic frequency present. ``bare``: keep a leftover 1/N placeholder as its symbol
    instead of refusing it. ``zero_ok``: frequency symbols that may be 0 (their pair with the
    constant is h·Sinc, :func:`h_difference`); empty for every arc, circle and end kind.
    """
    zero_ok = frozenset(zero_ok)
    by_freq = {hf.a: hf for hf in hyps}
    total = []
    for term in sp.Add.make_args(sp.expand(shift_trig(integrand))):
        if term == 0:
            continue
        coeff, dep = term.as_independent(psi, as_Add=False)
        fs = _factors(dep)
        powers = coeff.as_powers_dict()
        for hf in hyps:
            need = sum(1 for f, a in fs if f in _HYP and a == hf.a)
            have = powers.get(hf.inv, 0)
            if have < need:
                raise ValueError(f"unnormalised hyperbolic atom of {hf.a} in {term}")
            if have > need and not bare:
                raise ValueError(f"bare 1/N of {hf.a} left in {term}")
            coeff = coeff * hf.inv ** (-need)
        for f, a in fs:
            if f in _HYP and a not in by_freq:
                raise ValueError(f"hyperbolic frequency {a} has no HypFreq")
        if len(fs) == 0:
            total.append(coeff * 2 * h)
            continue
        if len(fs) == 1:
            fs.append((sp.cos, sp.S.Zero))
        if len(fs) != 2:
            raise ValueError(f"more than two factors in {dep}")
        fs.sort(key=lambda kf: _ORDER.index(kf[0]))
        (f, a), (g, b) = fs
        total.append(coeff * pair(f, a, g, b, h, by_freq, zero_ok))
    return sp.Add(*total)


def at_point(expr: sp.Expr, where: sp.Expr, h: sp.Expr, hyps=()) -> sp.Expr:
    """``expr`` (atoms in ψ) at ψ = ``where`` ∈ {−h, h}, its normalised hyperbolic atoms in
    tanh(λ3 h) alone (cosh(λ3h)/N = r_c, sinh(λ3h)/N = r_s); a bare 1/N is refused."""
    e = sp.expand(expr.xreplace({psi: where}))
    out = []
    for term in sp.Add.make_args(e):
        for hf in hyps:
            rc, rs = hf.ratios(h)
            x = hf.a * h
            p = term.as_powers_dict()
            n_c, n_s, n_i = p.get(sp.cosh(x), 0), p.get(sp.sinh(x), 0), p.get(hf.inv, 0)
            if n_c + n_s != n_i:
                raise ValueError(f"unbalanced normaliser of {hf.a} in {term}")
            term = term.xreplace({sp.cosh(x): rc, sp.sinh(x): rs, hf.inv: sp.S.One})
        out.append(term)
    return sp.Add(*out)
