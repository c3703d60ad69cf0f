"""The shoes: free-free curved beams on their arcs (SPEC §2, §4; paper §III, eqs. 6–7, 19).

Each shoe j moves as u_s = U_j(ψ)·q_j, v_s = V_j(ψ)·q_j over its arc ψ ∈ [−h_j, h_j], the drum
angle being φ = P_j + ψ. Two kinematic fields, both inextensible (u = −∂v/∂ψ):

- ``paper``  — the paper's eqs. 6–7 and appendix: v = Ψ, u = −Ψ′ (the shape used as the
  *circumferential* displacement).
- ``radial`` — the shape as derived in §III, as the radial displacement: u = Φ,
  v = κ − ∫₀^ψ Φ, with κ making ∫ v dψ = 0 (no rigid rotation; κ = 0 for the symmetric family).

The energies are written first for a *generic* shape (an undefined function), which is what the
printed appendix is checked against; :func:`concrete` then supplies the normalised shapes of the
team contract::

    symmetric:      Φ = cosh(λ3ψ)/cosh(λ3h) + c cos(λ1ψ),  c = (λ3²+1)/((λ1²−1) cos(λ1h))
    antisymmetric:  Φ = sinh(λ3ψ)/sinh(λ3h) + c sin(λ1ψ),  c = (λ3²+1)/((λ1²−1) sin(λ1h))

Energies of a shoe: T = (l ρ A/2) ∫ (u̇² + v̇²) dψ, U = (E I/2 l³) ∫ (u″ + u)² dψ.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .integrals import Hyperbolic, integrate_arc
from .symbols import Shoe, psi

FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")


def generic_functions(field: str, shoe: Shoe) -> tuple[sp.Function, ...]:
    """The undefined shape functions of ``field`` for ``shoe``: (Ψ,) or (Φ, v)."""
    if field == "paper":
        return (sp.Function(f"Psi_{shoe.key}"),)
    if field == "radial":
        return (sp.Function(f"Phi_{shoe.key}"), sp.Function(f"v_{shoe.key}"))
    raise ValueError(f"unknown field {field!r}")


def generic_shapes(field: str, shoe: Shoe) -> tuple[sp.Expr, sp.Expr]:
    """(U, V): radial and circumferential displacement per unit q_j, generic shape."""
    fns = generic_functions(field, shoe)
    if field == "paper":
        (Psi,) = fns
        return -Psi(psi).diff(psi), Psi(psi)
    Phi, v = fns
    return Phi(psi), v(psi)


def kinetic_energy_density(field: str, shoe: Shoe, rate: sp.Symbol) -> sp.Expr:
    """Integrand of the shoe's T over ψ, for coordinate rate ``rate``."""
    U, V = generic_shapes(field, shoe)
    return shoe.radius * shoe.rho * shoe.area / 2 * (U**2 + V**2) * rate**2


def strain_energy_density(field: str, shoe: Shoe, coord: sp.Symbol) -> sp.Expr:
    """Integrand of the shoe's U over ψ, for coordinate ``coord``."""
    U, _ = generic_shapes(field, shoe)
    return shoe.E * shoe.inertia / (2 * shoe.radius**3) * (U.diff(psi, 2) + U) ** 2 * coord**2


@dataclass(frozen=True)
class ConcreteShoe:
    """The normalised shapes of one shoe for one field and family, with their placeholders.

    ``replacements`` maps every generic function application and derivative to its expression
    (in ψ and the placeholders ``c``, ``kappa``, ``hyp``); ``values`` gives the placeholders'
    expressions in the kernel arguments (κ itself still in ``c`` and ``hyp``).
    """

    shoe: Shoe
    field: str
    family: str
    hyp: Hyperbolic
    c: sp.Symbol
    c_value: sp.Expr
    kappa: sp.Symbol
    kappa_value: sp.Expr
    shape: sp.Expr  # Φ
    functions: dict  # generic function -> expression in ψ

    def substitute(self, expr: sp.Expr) -> sp.Expr:
        """Replace the generic shape functions (and their ψ-derivatives) in ``expr``."""
        mapping = {}
        for d in sorted(expr.atoms(sp.Derivative), key=sp.default_sort_key):
            fn = d.expr.func
            if fn in self.functions:
                mapping[d] = self.functions[fn].diff(*d.variable_count)
        for fn, e in self.functions.items():
            mapping[fn(psi)] = e
        return expr.xreplace(mapping)


def shape(shoe: Shoe, family: str, hyp: Hyperbolic, c: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(Φ, ∫₀^ψ Φ) of the normalised shape; 1/cosh(λ3h) or 1/sinh(λ3h) is ``hyp.inv``."""
    l1, l3 = shoe.lam1, shoe.lam3
    if family == "symmetric":
        Phi = sp.cosh(l3 * psi) * hyp.inv + c * sp.cos(l1 * psi)
        W = sp.sinh(l3 * psi) * hyp.inv / l3 + c * sp.sin(l1 * psi) / l1
    elif family == "antisymmetric":
        Phi = sp.sinh(l3 * psi) * hyp.inv + c * sp.sin(l1 * psi)
        W = (sp.cosh(l3 * psi) - 1) * hyp.inv / l3 + c * (1 - sp.cos(l1 * psi)) / l1
    else:
        raise ValueError(f"unknown family {family!r}")
    # The antiderivative is written by hand; check it.
    assert sp.expand(W.diff(psi) - Phi) == 0 and W.subs(psi, 0) == 0
    return Phi, W


def shape_coefficient(shoe: Shoe, family: str) -> sp.Expr:
    """c from the moment condition Φ″ + Φ = 0 at ψ = ±h (for any λ's)."""
    trig = sp.cos if family == "symmetric" else sp.sin
    return (shoe.lam3**2 + 1) / ((shoe.lam1**2 - 1) * trig(shoe.lam1 * shoe.h))


def _check_moment_condition(shoe: Shoe, family: str, Phi: sp.Expr, hyp: Hyperbolic, c) -> None:
    x = shoe.lam3 * shoe.h
    norm = sp.cosh(x) if family == "symmetric" else sp.sinh(x)
    end = (Phi.diff(psi, 2) + Phi).subs(psi, shoe.h)
    end = end.xreplace({hyp.inv: 1 / norm, c: shape_coefficient(shoe, family)})
    assert sp.cancel(sp.expand(end)) == 0, "shape violates the free-end moment condition"


def concrete(field: str, family: str, shoe: Shoe) -> ConcreteShoe:
    """The shapes of ``field``/``family`` for ``shoe``, ready to substitute and integrate."""
    hyp = Hyperbolic.of(
        shoe.lam3, shoe.h, "cosh" if family == "symmetric" else "sinh", shoe.key
    )
    c = sp.Symbol(f"_c_{shoe.key}", real=True)
    kappa = sp.Symbol(f"_kappa_{shoe.key}", real=True)
    Phi, W = shape(shoe, family, hyp, c)
    _check_moment_condition(shoe, family, Phi, hyp, c)
    # κ: the constant that removes the rigid rotation from v = κ − W (radial field).
    kappa_value = integrate_arc(W, shoe.h, hyp) / (2 * shoe.h)
    if family == "symmetric":
        assert kappa_value == 0, "W is odd for the symmetric family: kappa must vanish"
    fns = generic_functions(field, shoe)
    if field == "paper":
        functions = {fns[0]: Phi}
        U, V = -Phi.diff(psi), Phi
    else:
        functions = {fns[0]: Phi, fns[1]: kappa - W}
        U, V = Phi, kappa - W
    assert sp.expand(U + V.diff(psi)) == 0, "shoe field violates u = -dv/dpsi"
    return ConcreteShoe(
        shoe, field, family, hyp, c, shape_coefficient(shoe, family), kappa,
        sp.expand(kappa_value), Phi, functions,
    )
