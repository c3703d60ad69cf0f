"""The antiderivative table: ∫_{−h}^{h} of products of {cos, sin, cosh, sinh} (SPEC §6).

Every matrix entry is an integral over one arc, ψ ∈ [−h, h], of a sum of products of at most two
of cos(aψ), sin(aψ), cosh(aψ), sinh(aψ) (a constant counts as cos(0·ψ)), once the drum's
sin S(ψ + P) is expanded as sin Sψ cos SP + cos Sψ sin SP. Odd products vanish by parity; the
even ones are, with H(x) = sin(x h)/x (H(0) = h)::

    ∫ cos aψ cos bψ   = H(a − b) + H(a + b)
    ∫ sin aψ sin bψ   = H(a − b) − H(a + b)
    ∫ cosh aψ cos bψ  = 2 (a sinh ah cos bh + b cosh ah sin bh) / (a² + b²)
    ∫ sinh aψ sin bψ  = 2 (a cosh ah sin bh − b sinh ah cos bh) / (a² + b²)
    ∫ cosh² aψ        = h + sinh ah cosh ah / a
    ∫ sinh² aψ        = sinh ah cosh ah / a − h

This is why plain ``integrate`` is not used: it returns ``Piecewise`` on a = b and takes about a
second per entry, while the table is exact for every a, b and takes microseconds.

Two numerical rules are applied while integrating:

- **resonance**: when a and b are two different frequencies (the shoe's λ1 against the drum's
  S) H(a − b) is written ``h·Sinc((a − b)·h)`` — exact at and near a = b. H(a + b) cannot
  resonate (a, b > 0) and is written (sin ah cos bh + cos ah sin bh)/(a + b), H(2a) as
  sin(ah) cos(ah)/a: no transcendental argument beyond a h and b h.
- **overflow**: cosh(λ3 h) and sinh(λ3 h) are kept as placeholder symbols (:class:`Hyperbolic`),
  the shapes carry their normaliser 1/cosh(λ3 h) or 1/sinh(λ3 h) in the same placeholders, and
  :func:`bounded` rewrites the result in tanh(λ3 h) alone — and refuses if a growing power of
  cosh or sinh would be left. Nothing exported then overflows for large λ3 h.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from brakegen.codegen.spec import Sinc

from .symbols import psi

_EVEN = (sp.cos, sp.cosh)
_HYPERBOLIC = (sp.cosh, sp.sinh)
_KINDS = (sp.cosh, sp.sinh, sp.cos, sp.sin)  # canonical order of the two factors of a pair


@dataclass(frozen=True)
class Hyperbolic:
    """Placeholders for one arc's hyperbolic frequency ``a`` (= λ3) and half arc ``h``.

    ``ch``, ``sh`` stand for cosh(a h), sinh(a h) in the table's results; ``inv`` stands for the
    shapes' normaliser 1/cosh(a h) (``normaliser`` "cosh", symmetric family) or 1/sinh(a h)
    ("sinh", antisymmetric). All three only ever appear in numerators (positive powers), so
    expanding keeps each term a monomial in them and :func:`bounded` can cancel them exactly.
    """

    a: sp.Expr
    h: sp.Expr
    normaliser: str
    ch: sp.Symbol
    sh: sp.Symbol
    inv: sp.Symbol

    @classmethod
    def of(cls, a: sp.Expr, h: sp.Expr, normaliser: str, tag: str) -> "Hyperbolic":
        if normaliser not in ("cosh", "sinh"):
            raise ValueError(normaliser)
        return cls(
            a,
            h,
            normaliser,
            sp.Symbol(f"_cosh_{tag}", positive=True),
            sp.Symbol(f"_sinh_{tag}", positive=True),
            sp.Symbol(f"_inv{normaliser}_{tag}", positive=True),
        )


def shift_trig(expr: sp.Expr) -> sp.Expr:
    """sin(a(ψ + P)) → sin aψ cos aP + cos aψ sin aP (and cos alike) for ψ-free a, P."""

    def split(f):
        arg = sp.expand(f.args[0])
        a = arg.diff(psi)
        rest = sp.expand(arg - a * psi)
        if rest == 0 or a.has(psi):
            return None
        return a, rest

    def rewrite(f):
        a, rest = split(f)
        if f.func is sp.sin:
            return sp.sin(a * psi) * sp.cos(rest) + sp.cos(a * psi) * sp.sin(rest)
        return sp.cos(a * psi) * sp.cos(rest) - sp.sin(a * psi) * sp.sin(rest)

    return expr.replace(
        lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(psi) and split(e) is not None,
        rewrite,
    )


def _frequency(f: sp.Function) -> sp.Expr:
    arg = f.args[0]
    a = arg.diff(psi)
    if a.has(psi) or sp.expand(arg - a * psi) != 0:
        raise ValueError(f"not a pure frequency of psi: {f}")
    return a


def _H_difference(a: sp.Expr, b: sp.Expr, h: sp.Expr) -> sp.Expr:
    """H(a − b) = sin((a − b) h)/(a − b): resonance-safe, since a − b can vanish (λ1 = S)."""
    k = sp.expand(a - b)
    if k == 0:
        return h
    if k.could_extract_minus_sign():
        k = -k
    if a == 0 or b == 0:
        return sp.sin(k * h) / k
    return h * Sinc(k * h)


def _H_sum(a: sp.Expr, b: sp.Expr, h: sp.Expr) -> sp.Expr:
    """H(a + b) for positive a, b: a + b never vanishes, so no Sinc is needed; the addition
    theorem reuses sin/cos of a h and b h (no further transcendental call)."""
    if a == 0 or b == 0:
        k = a + b
        return sp.sin(k * h) / k
    return (sp.sin(a * h) * sp.cos(b * h) + sp.cos(a * h) * sp.sin(b * h)) / (a + b)


def _pair(f, a, g, b, h, hyp: Hyperbolic | None):
    """∫_{−h}^{h} f(aψ) g(bψ) dψ for f, g in canonical order (hyperbolic first)."""
    if (f in _EVEN) != (g in _EVEN):
        return sp.S.Zero  # odd integrand
    if f in _HYPERBOLIC:
        if hyp is None or sp.expand(a - hyp.a) != 0:
            raise ValueError(f"hyperbolic frequency {a} has no placeholders on this arc")
        ch, sh = hyp.ch, hyp.sh
        if g in _HYPERBOLIC:
            if sp.expand(b - a) != 0:
                raise ValueError("products of two different hyperbolic frequencies do not occur")
            return h + sh * ch / a if f is sp.cosh else sh * ch / a - h
        if f is sp.cosh:
            return 2 * (a * sh * sp.cos(b * h) + b * ch * sp.sin(b * h)) / (a**2 + b**2)
        return 2 * (a * ch * sp.sin(b * h) - b * sh * sp.cos(b * h)) / (a**2 + b**2)
    if sp.expand(a - b) == 0:
        same = sp.sin(a * h) * sp.cos(a * h) / a  # H(2a)
        return h + same if f is sp.cos else h - same
    if f is sp.cos:
        return _H_difference(a, b, h) + _H_sum(a, b, h)
    return _H_difference(a, b, h) - _H_sum(a, b, h)


def _factors(dep: sp.Expr) -> list[tuple]:
    """A ψ-dependent product as a list of (kind, frequency), repeated by multiplicity."""
    out = []
    for base, e in (f.as_base_exp() for f in sp.Mul.make_args(dep)):
        if base == 1:
            continue
        if not (isinstance(base, _KINDS) and e.is_Integer and e > 0):
            raise ValueError(f"cannot integrate factor {base}**{e} with the table")
        out.extend([(base.func, _frequency(base))] * int(e))
    return out


def integrate_arc(integrand: sp.Expr, h: sp.Expr, hyp: Hyperbolic | None = None) -> sp.Expr:
    """∫_{−h}^{h} integrand dψ by the table (no ``integrate``, no ``Piecewise``).

    ``integrand`` is a polynomial in cos/sin/cosh/sinh of multiples of ψ (and of ψ + P); its
    coefficients may hold any ψ-free symbols (placeholders stay atomic). ``hyp`` carries the
    placeholders for the arc's hyperbolic frequency.
    """
    total = []
    for term in sp.Add.make_args(sp.expand(shift_trig(integrand))):
        coeff, dep = term.as_independent(psi, as_Add=False)
        fs = _factors(dep)
        if len(fs) == 0:
            total.append(coeff * 2 * h)
            continue
        if len(fs) == 1:
            fs.append((sp.cos, sp.S.Zero))
        if len(fs) != 2:
            raise ValueError(f"more than two factors in {dep}")
        fs.sort(key=lambda kf: _KINDS.index(kf[0]))
        (f, a), (g, b) = fs
        total.append(coeff * _pair(f, a, g, b, h, hyp))
    return sp.Add(*total)


def bounded(expr: sp.Expr, hyp: Hyperbolic) -> sp.Expr:
    """Rewrite the placeholders as bounded functions of x = λ3 h, or refuse.

    Symmetric shapes (normaliser cosh x): sinh x = t cosh x with t = tanh x; every term then
    holds cosh(x)^j (1/cosh x)^k and must have j <= k (else AssertionError: it would grow with
    x); an even remainder 1/cosh²ᵐ x is written (1 − t²)ᵐ. Antisymmetric (normaliser sinh x):
    cosh x = sinh x / t, and 1/sinh²ᵐ x = (1/t² − 1)ᵐ. So the exported forms hold tanh(λ3 h)
    alone — no cosh or sinh whose evaluation could overflow for large λ3 h, and one
    transcendental call per shoe. (An odd remainder, which the derivation does not produce,
    would stay 1/cosh x or 1/sinh x: bounded as well.)
    """
    x = hyp.a * hyp.h
    t = sp.Symbol("_t", positive=True)  # tanh x
    if hyp.normaliser == "cosh":
        keep, gone, sub = hyp.ch, hyp.sh, t * hyp.ch
        inv_sq, odd = 1 - t**2, 1 / sp.cosh(x)
    else:
        keep, gone, sub = hyp.sh, hyp.ch, hyp.sh / t
        inv_sq, odd = 1 / t**2 - 1, 1 / sp.sinh(x)
    e = sp.expand(expr.xreplace({gone: sub}))
    out = []
    for term in sp.Add.make_args(e):
        powers = term.as_powers_dict()
        j, k = powers.get(keep, 0), powers.get(hyp.inv, 0)
        if j > k:
            raise AssertionError(f"unbounded term {term}: {keep.name}**{j - k} left")
        rest = term.xreplace({keep: sp.S.One, hyp.inv: sp.S.One})
        m = k - j
        out.append(rest * inv_sq ** (m // 2) * odd ** (m % 2))
    return sp.expand(sp.Add(*out)).xreplace({t: sp.tanh(x)})
