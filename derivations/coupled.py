"""The coupled drum + two-shoe system: Lagrange's equations → M, K, A, B (SPEC §5, eq. 11).

With X = [q_ss, q_sp, q_d1, q_d2], the kinetic energy T (ring + shoes), strain energy U
(ring + shoes), lining potential V and the friction's generalised forces Q^F (see
:mod:`derivations.lining`), Lagrange's equations

    d/dt ∂T/∂Ẋ − ∂T/∂X + ∂(U + V)/∂X = Q^F

are linear with constant coefficients and read M Ẍ + (K − L A − μ L B) X = 0, i.e. eq. 11:
M Ẍ + K X = L A X + μ L B X. Every coefficient is a sum over "arcs" (the ring, the trailing
shoe's arc, the leading shoe's arc) of an integral over that arc; :func:`generic_entries`
keeps them as integrands of the generic shapes, :func:`closed_matrices` integrates them with the
table of :mod:`derivations.integrals` for a concrete field and family (:func:`closed_form`).

Checks that run during the build: the normal force's virtual work is −∂V/∂q (eqs. 8–10), the
equations are linear in L and μ, and SPEC §5's structure holds (M, K diagonal, A symmetric,
a12 = b12 = b21 = 0, the b–a relations on the integrands; the drum doublet equal once integrated).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from brakegen.codegen.spec import Sinc

from . import arc, lining, ring
from .integrals import bounded, integrate_arc
from .symbols import SHOES, L, S, mu, phi, psi, q, qd, qdd

MATRICES = ("M", "K", "A", "B")
#: Arcs an entry integrates over: the whole ring, then the trailing and the leading shoe's arc.
ARCS = ("ring", "ss", "sp")


@dataclass(frozen=True)
class EntryIntegral:
    """One matrix entry as Σ over arcs of ∫ integrand dψ (dφ on the ring).

    ``parts`` is a tuple of (arc, integrand), arcs in :data:`ARCS` order, zero parts omitted.
    Integrands are in the generic shape functions of :mod:`derivations.arc`.
    """

    matrix: str
    i: int
    j: int
    parts: tuple[tuple[str, sp.Expr], ...]

    @property
    def name(self) -> str:
        return f"{self.matrix.lower()}{self.i + 1}{self.j + 1}"


def _densities(field: str):
    """T, U, V integrands and Q^F integrands per arc."""
    shoes = {s.key: s for s in SHOES}
    T = {"ring": ring.kinetic_energy_density()}
    U = {"ring": ring.strain_energy_density()}
    V = {"ring": sp.S.Zero}
    QF = {"ring": [sp.S.Zero] * 4}
    for key, shoe in shoes.items():
        T[key] = arc.kinetic_energy_density(field, shoe, qd[shoe.index])
        U[key] = arc.strain_energy_density(field, shoe, q[shoe.index])
        V[key] = lining.potential_density(field, shoe)
        QF[key] = lining.friction_work(field, shoe)
        lining.check_normal_force_is_conservative(field, shoe)
    return T, U, V, QF


@lru_cache(maxsize=None)
def generic_entries(field: str) -> dict[str, tuple[tuple[EntryIntegral, ...], ...]]:
    """Lagrange's equations for ``field`` → {"M"|"K"|"A"|"B": 4×4 tuple of EntryIntegral}."""
    T, U, V, QF = _densities(field)
    n = len(q)
    eom = {}  # (i, arc) -> integrand of the i-th equation of motion
    for key in ARCS:
        for i in range(n):
            # T is quadratic in the rates with constant coefficients: d/dt ∂T/∂q̇_i = Σ_j ∂²T/∂q̇_i∂q̇_j q̈_j
            inertia = sum(T[key].diff(qd[i], qd[j]) * qdd[j] for j in range(n))
            eom[i, key] = inertia - T[key].diff(q[i]) + (U[key] + V[key]).diff(q[i]) - QF[key][i]
    out = {m: [[None] * n for _ in range(n)] for m in MATRICES}
    for i in range(n):
        for j in range(n):
            parts = {m: [] for m in MATRICES}
            for key in ARCS:
                e = eom[i, key]
                stiff = sp.expand(e.diff(q[j]))  # K − L A − μ L B
                pieces = {
                    "M": sp.expand(e.diff(qdd[j])),
                    "K": stiff.subs({L: 0, mu: 0}),
                    "A": -stiff.diff(L).subs(mu, 0),
                    "B": -stiff.diff(L, mu),
                }
                assert sp.expand(
                    stiff - (pieces["K"] - L * pieces["A"] - mu * L * pieces["B"])
                ) == 0, "equations of motion are not linear in L and mu"
                for m, e_m in pieces.items():
                    if e_m != 0:
                        parts[m].append((key, sp.factor_terms(e_m)))
            for m in MATRICES:
                out[m][i][j] = EntryIntegral(m, i, j, tuple(parts[m]))
    _check_structure(out)
    return {m: tuple(tuple(r) for r in rows) for m, rows in out.items()}


def _same(a: EntryIntegral, b: EntryIntegral, scale=1) -> bool:
    pa, pb = dict(a.parts), dict(b.parts)
    if set(pa) != set(pb):
        return False
    return all(sp.expand(pa[k] - scale * pb[k]) == 0 for k in pa)


def _check_structure(E) -> None:
    """SPEC §5: M, K diagonal; A symmetric with a12 = 0; the B relations; b11 = b22 = 0 on
    the generic integrands (b11 = ∫ΨΨ′ vanishes only once the shape is even or odd)."""
    M, K, A, B = (E[m] for m in MATRICES)
    for i in range(4):
        for j in range(4):
            if i != j:  # the ring's sin·cos parts vanish only once integrated: closed_matrices
                assert all(k == "ring" for k, _ in M[i][j].parts + K[i][j].parts), "M, K diagonal"
            assert _same(A[i][j], A[j][i]), "A must be symmetric"
    assert not A[0][1].parts and not B[0][1].parts and not B[1][0].parts
    inv = 1 / S
    rel = {  # b_ij = s · a_kl / S
        (2, 0): (-1, 0, 3), (2, 1): (-1, 1, 3), (2, 2): (-1, 2, 3), (2, 3): (-1, 3, 3),
        (3, 0): (1, 0, 2), (3, 1): (1, 1, 2), (3, 2): (1, 2, 2), (3, 3): (1, 2, 3),
    }  # fmt: skip
    for (i, j), (s, k, l) in rel.items():
        assert _same(B[i][j], A[k][l], s * inv), f"b{i + 1}{j + 1} != {s}*a{k + 1}{l + 1}/S"


# --------------------------------------------------------------------------- closed forms


@lru_cache(maxsize=None)
def concrete_shoes(field: str, family: str) -> dict[str, arc.ConcreteShoe]:
    return {s.key: arc.concrete(field, family, s) for s in SHOES}


def closed_form(entry: EntryIntegral, field: str, family: str) -> sp.Expr:
    """The entry's closed form in the kernel arguments (table integration, bounded, c inlined).

    Per arc: the ψ-free prefactor (l ρ A, E I / l³, 1/S, …) is kept outside, the rest goes
    through the table; κ is inlined, the hyperbolic placeholders are rewritten as bounded
    functions, sin² SP is written 1 − cos² SP (so the drum terms collapse to h − …), the
    c is inlined and the coefficients of each transcendental monomial are summed and factored
    (:func:`group_coefficients`). Ring parts are factored (they are tiny).
    """
    shoes = concrete_shoes(field, family)
    total = sp.S.Zero
    for key, integrand in entry.parts:
        const, dep = integrand.as_independent(psi, phi, as_Add=False)
        if key == "ring":
            total += sp.factor(const * integrate_arc(dep.subs(phi, psi), ring.HALF_WIDTH))
            continue
        cs = shoes[key]
        value = integrate_arc(cs.substitute(dep), cs.shoe.h, cs.hyp)
        sin_sp = sp.sin(S * cs.shoe.P)
        value = value.xreplace({cs.kappa: cs.kappa_value, sin_sp**2: 1 - sp.cos(S * cs.shoe.P) ** 2})
        # c = r / trig(λ1 h): r joins the rational coefficients (so (λ1² − 1) cancels where it
        # can), 1/trig(λ1 h) stays a transcendental factor, through a placeholder.
        sh = cs.shoe
        trig = sp.cos if family == "symmetric" else sp.sin
        inv_trig = sp.Symbol(f"_inv_{trig.__name__}_{sh.key}", positive=True)
        r = (sh.lam3**2 + 1) / (sh.lam1**2 - 1)
        assert sp.cancel(r / trig(sh.lam1 * sh.h) - cs.c_value) == 0
        value = bounded(value, cs.hyp).xreplace({cs.c: r * inv_trig})
        value = group_coefficients(value, inv_trig).xreplace({inv_trig: 1 / trig(sh.lam1 * sh.h)})
        total += const * value
    return total.replace(lambda e: isinstance(e, Sinc), _canonical_sinc)


def _canonical_sinc(e: Sinc) -> Sinc:
    """Sinc(h·(λ1 − S)) rather than the expanded Sinc(S h − h λ1): one subtraction, one sign."""
    arg = sp.factor(e.args[0])
    return Sinc(-arg if arg.could_extract_minus_sign() else arg)


def group_coefficients(expr: sp.Expr, *extra: sp.Symbol) -> sp.Expr:
    """Σ (factored rational coefficient) × (product of sin/cos/tanh/Sinc and ``extra``).

    The expanded table result repeats each transcendental monomial with many small rational
    coefficients in λ1, λ3, S, h; summing and factoring those coefficients (cheap: they are
    small rational functions) shortens the forms and their operation count. Order follows
    ``Add.make_args`` (canonical), so the result is deterministic. ``expr`` must be expanded.
    """
    groups: dict[sp.Expr, list[sp.Expr]] = {}
    for term in sp.Add.make_args(expr):
        trans = [f for f in sp.Mul.make_args(term)
                 if f.has(sp.sin, sp.cos, sp.tanh, Sinc, *extra)]  # fmt: skip
        key = sp.Mul(*trans)
        groups.setdefault(key, []).append(term / key)
    return sp.Add(*((cs[0] if len(cs) == 1 else sp.factor(sp.Add(*cs))) * key for key, cs in groups.items()))


@lru_cache(maxsize=None)
def closed_matrices(field: str, family: str) -> dict[str, sp.Matrix]:
    """{"M", "K", "A", "B"} → 4×4 closed-form matrices (A's lower triangle mirrors the upper)."""
    E = generic_entries(field)
    out = {}
    for m in MATRICES:
        rows = [[None] * 4 for _ in range(4)]
        for i in range(4):
            for j in range(4):
                if m == "A" and j < i:
                    rows[i][j] = rows[j][i]
                else:
                    rows[i][j] = closed_form(E[m][i][j], field, family)
        out[m] = sp.Matrix(rows)
    for m in ("M", "K"):
        assert all(out[m][i, j] == 0 for i in range(4) for j in range(4) if i != j), m
        assert sp.expand(out[m][2, 2] - out[m][3, 3]) == 0, f"{m}: the drum doublet differs"
    return out
