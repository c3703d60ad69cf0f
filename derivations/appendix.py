"""The paper's printed appendix, transcribed, and the derived appendix compared with it.

The printed appendix ("Elements of the Coefficient Matrix in Eq. (11)") uses the *paper*
field (v = Ψ, u = −Ψ′), the trailing shoe's shape ψ1(θ) on θ ∈ [β1, β2] with drum angle θ + α
and the leading shoe's ψ2(φ) on φ ∈ [γ1, γ2]. Read in this toolkit's notation — ψ1 → Ψ_ss,
θ + α → P_ss + ψ, ψ2 → Ψ_sp, φ → P_sp + ψ, ψ ∈ [−h, h] — each printed entry below holds:

- ``printed``: the entry as printed (OCR text, LaTeX);
- ``integrand``: what the printed integrand says, literally, per arc (None: not an integral);
- ``corrected``: the integrand after the errata (None: same as printed);
- ``prefactor``: the (corrected) factor in front of the integral;
- ``value``: for the entries printed as closed values (the drum's m_d, k_d), the corrected value;
- ``errata``: what SPEC §9 says is wrong in it (empty: nothing).

:func:`compare` checks, entry by entry, that the paper field's Lagrange-derived integrand equals
prefactor × corrected integrand (and, where an erratum changes the integrand, that the printed one
does *not*: the erratum is needed). :func:`appendix` assembles the derived appendix: definition
(LaTeX, printed from the derived integrands), closed form and the comparison text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from brakegen.codegen.spec import Appendix, AppendixEntry

from . import arc
from .arc import FAMILIES, FIELDS
from .coupled import EntryIntegral, closed_matrices, generic_entries
from .symbols import ARGS, LATEX_NAMES, LEADING, RING, SHOES, TRAILING, S, phi, psi

#: Entry names in document order: the diagonals of M and K, A's upper triangle, all of B.
ENTRY_NAMES: tuple[str, ...] = (
    tuple(f"m{i}{i}" for i in range(1, 5))
    + tuple(f"k{i}{i}" for i in range(1, 5))
    + tuple(f"a{i}{j}" for i in range(1, 5) for j in range(i, 5))
    + tuple(f"b{i}{j}" for i in range(1, 5) for j in range(1, 5))
)

SAME = "same as printed"


@dataclass(frozen=True)
class Printed:
    name: str
    printed: str
    integrand: dict | None = None  # arc -> integrand as printed
    corrected: dict | None = None  # arc -> integrand after errata (None: as printed)
    prefactor: sp.Expr = sp.S.One
    value: sp.Expr | None = None  # closed value (drum entries)
    errata: tuple[str, ...] = field(default=())


def _Psi(shoe):
    return arc.generic_functions("paper", shoe)[0](psi)


def _d(f, n=1):
    return f.diff(psi, n)


def _sin(shoe):
    return sp.sin(S * (shoe.P + psi))


def _cos(shoe):
    return sp.cos(S * (shoe.P + psi))


def _both(fn):
    return {sh.key: fn(sh) for sh in SHOES}


def _transcription() -> dict[str, Printed]:
    ss, sp_ = TRAILING, LEADING
    p1, p2 = _Psi(ss), _Psi(sp_)
    shoe_m = ("'I\\rho\\sigma' is l ρ A (neutral radius, density, section); limits '∫₀^r' are the "
              "shoe's arc (and in the body, T_sp/T_ss lack ρ and the time derivatives)")
    shoe_k = ("'EJ/ρ³' is E I / l³; limits '∫₀^r' are the shoe's arc; the integrand is garbled: "
              "(Ψ''' + Ψ')² (and in the body, U_sp/U_ss have l⁴ for l³; eq. 11 prints K as a second 'M')")
    m_d = ("printed as the off-diagonal 'm_θφ = m_φθ': it is the drum's m_d (m33 = m44); "
           "no π², no extra A: π l_d ρ_d A_d (1 + 1/S²), as eq. 4")
    k_d = ("printed as the off-diagonal 'K_θφ = K_φθ': it is the drum's k_d (k33 = k44); "
           "'J_d/ρ_d³' is I_d / l_d³ (and in the body, U_d has 1/(2 l_d⁴) for 1/(2 l_d³), eq. 5 a "
           "spurious minus and I_s for I_d; eq. 11 prints K as a second 'M')")
    out = [
        Printed("m11", r"m_{\theta\theta} = I\rho\sigma \int_0^r \left\{ \left( -\frac{d\psi_1}{d\theta} \right)^2 + \psi_1^2 \right\} d\theta",
                {"ss": (-_d(p1)) ** 2 + p1**2}, prefactor=ss.radius * ss.rho * ss.area, errata=(shoe_m,)),
        Printed("m22", r"m_{\phi\phi} = I\rho\sigma \int_0^r \left\{ \left( -\frac{d\psi_2}{d\phi} \right)^2 + \psi_2^2 \right\} d\phi",
                {"sp": (-_d(p2)) ** 2 + p2**2}, prefactor=sp_.radius * sp_.rho * sp_.area, errata=(shoe_m,)),
        Printed("m33", r"m_{\theta\phi} = m_{\phi\theta} = \pi^2 I_d \rho_a \sigma_a A \left( 1 + \frac{1}{S^2} \right)",
                value=sp.pi * RING.radius * RING.rho * RING.area * (1 + 1 / S**2), errata=(m_d,)),
        Printed("m44", r"m_{\theta\phi} = m_{\phi\theta} = \pi^2 I_d \rho_a \sigma_a A \left( 1 + \frac{1}{S^2} \right)",
                value=sp.pi * RING.radius * RING.rho * RING.area * (1 + 1 / S**2), errata=(m_d,)),
        Printed("k11", r"K_{\theta\theta} = \frac{EJ}{\rho^3} \int_0^r \left\{ \left( \frac{d^2\psi_1}{d\theta^2} + \frac{d^2\psi_1}{d\theta^2} \right)^2 \right\} d\theta",
                {"ss": (_d(p1, 2) + _d(p1, 2)) ** 2}, {"ss": (_d(p1, 3) + _d(p1)) ** 2},
                prefactor=ss.E * ss.inertia / ss.radius**3, errata=(shoe_k,)),
        Printed("k22", r"K_{\phi\phi} = \frac{EJ}{\rho^3} \int_0^r \left\{ \left( -\frac{d^2\psi_2}{d\phi^2} + \frac{d^2\psi_2}{d\phi^2} \right)^2 \right\} d\phi",
                {"sp": (-_d(p2, 2) + _d(p2, 2)) ** 2}, {"sp": (_d(p2, 3) + _d(p2)) ** 2},
                prefactor=sp_.E * sp_.inertia / sp_.radius**3, errata=(shoe_k,)),
        Printed("k33", r"K_{\theta\phi} = K_{\phi\theta} = \frac{\pi E_d J_d}{\rho_d^3} (S^2 - 1)^2",
                value=sp.pi * RING.E * RING.inertia * (S**2 - 1) ** 2 / RING.radius**3, errata=(k_d,)),
        Printed("k44", r"K_{\theta\phi} = K_{\phi\theta} = \frac{\pi E_d J_d}{\rho_d^3} (S^2 - 1)^2",
                value=sp.pi * RING.E * RING.inertia * (S**2 - 1) ** 2 / RING.radius**3, errata=(k_d,)),
        Printed("a11", r"a_{11} = -\int_{\beta_1}^{\beta_2} \left( \frac{d\psi_1}{d\theta} \right)^2 d\theta", {"ss": -_d(p1) ** 2}),
        Printed("a12", r"A_{12} = 0 \text{ (matrix)}", {}),
        Printed("a13", r"a_{13} = -\int_{\beta_1}^{\beta_2} \sin S(\theta + \alpha) \frac{d\psi_1}{d\theta} d\theta", {"ss": -_sin(ss) * _d(p1)}),
        Printed("a14", r"a_{14} = \int_{\beta_1}^{\beta_2} \cos S(\theta + \alpha) \frac{d\psi_1}{d\theta} d\theta", {"ss": _cos(ss) * _d(p1)}),
        Printed("a22", r"a_{22} = -\int_{\gamma_1}^{\gamma_2} \left( \frac{d\psi_2}{d\phi} \right)^2 d\phi", {"sp": -_d(p2) ** 2}),
        Printed("a23", r"a_{23} = -\int_{\gamma_1}^{\gamma_2} \sin S\phi \frac{d\psi_2}{d\phi} d\phi", {"sp": -_sin(sp_) * _d(p2)}),
        Printed("a24", r"a_{24} = \int_{\gamma_1}^{\gamma_2} \cos S\phi \frac{d\psi_2}{d\phi} d\phi", {"sp": _cos(sp_) * _d(p2)}),
        Printed("a33", r"b_{33} = -\int_{\gamma_1}^{\gamma_2} \sin^2 S\phi d\phi - \int_{\beta_1}^{\beta_2} \sin^2 S(\theta + \alpha) d\theta",
                _both(lambda s: -_sin(s) ** 2), errata=("printed under the name 'b33' (the first of two): it is a33",)),
        Printed("a34", r"a_{34} = \int_{\gamma_1}^{\gamma_2} \sin S\phi \cos S\phi d\phi + \int_{\beta_1}^{\beta_2} \sin S(\theta + \alpha) \cos S(\theta + \alpha) d\theta",
                _both(lambda s: _sin(s) * _cos(s))),
        Printed("a44", r"a_{44} = -\int_{\gamma_1}^{\gamma_2} \cos^2 S\phi d\phi - \int_{\beta_1}^{\beta_2} \cos^2 S(\theta + \alpha) d\theta",
                _both(lambda s: -_cos(s) ** 2)),
        Printed("b11", r"b_{11} = \int_{\beta_1}^{\beta_2} \psi_1 \frac{d\psi_1}{d\theta} d\theta", {"ss": p1 * _d(p1)}),
        Printed("b12", r"B_{12} = 0 \text{ (matrix)}", {}),
        Printed("b13", r"b_{13} = \int_{\beta_1}^{\beta_2} \sin S(\theta + \alpha) \psi_1 d\theta", {"ss": _sin(ss) * p1}),
        Printed("b14", r"b_{14} = -\int_{\beta_1}^{\beta_2} \cos S(\theta + \alpha) \psi_1 d\theta", {"ss": -_cos(ss) * p1}),
        Printed("b21", r"B_{21} = 0 \text{ (matrix)}", {}),
        Printed("b22", r"b_{22} = \int_{\gamma_1}^{\gamma_2} \psi_2 \frac{d\psi_2}{d\phi} d\phi", {"sp": p2 * _d(p2)}),
        Printed("b23", r"b_{23} = \int_{\gamma_1}^{\gamma_2} \sin S\phi \psi_2 d\phi", {"sp": _sin(sp_) * p2}),
        Printed("b24", r"b_{24} = -\int_{\gamma_1}^{\gamma_2} \cos S\phi \psi_2 d\phi", {"sp": -_cos(sp_) * p2}),
        Printed("b31", r"b_{31} = -\frac{a_{14}}{S}", {"ss": -_cos(ss) * _d(p1) / S}),
        Printed("b32", r"b_{32} = -\frac{a_{24}}{S}", {"sp": -_cos(sp_) * _d(p2) / S}),
        Printed("b33", r"b_{33} = -\frac{1}{S} \int_{\gamma_1}^{\gamma_2} \sin S\phi \cos S\phi d\phi - \frac{1}{S} \int_{\beta_1}^{\beta_2} \sin S(\theta + \alpha) \cos S(\theta + \alpha) d\theta",
                _both(lambda s: -_sin(s) * _cos(s) / S)),
        Printed("b34", r"b_{34} = -\frac{a_{44}}{S}", _both(lambda s: _cos(s) ** 2 / S)),
        Printed("b41", r"b_{41} = \frac{a_{13}}{S}", {"ss": -_sin(ss) * _d(p1) / S}),
        Printed("b42", r"b_{42} = \frac{a_{23}}{S}", {"sp": -_sin(sp_) * _d(p2) / S}),
        Printed("b43", r"b_{43} = \frac{a_{33}}{S}", _both(lambda s: -_sin(s) ** 2 / S)),
        Printed("b44", r"b_{44} = \frac{1}{S} \int_{\gamma_1}^{\gamma_2} \sin S\phi \cos S\phi d\phi + \frac{1}{S} \int_{\beta_1}^{\beta_2} \sin S(\theta + \alpha) \cos S(\theta + \alpha) d\theta",
                _both(lambda s: _sin(s) * _cos(s) / S),
                errata=("the B matrix of the appendix shows 'a44' in position (4,4); the entry list gives b44 = +a34/S",)),
    ]  # fmt: skip
    return {p.name: p for p in out}


PRINTED: dict[str, Printed] = _transcription()
assert tuple(PRINTED) == tuple(n for n in ENTRY_NAMES if n in PRINTED)
#: Entries of the document the printed appendix does not list on their own (b-entries it gives
#: through their relations are listed): all are zero or mirror an A entry.
assert set(ENTRY_NAMES) - set(PRINTED) == {"a12", "b12", "b21"} - set(PRINTED)


def _entry(field: str, name: str) -> EntryIntegral:
    m, i, j = name[0].upper(), int(name[1]) - 1, int(name[2]) - 1
    return generic_entries(field)[m][i][j]


def compare(name: str) -> str:
    """Check the paper field's derived entry ``name`` against the transcription; the verdict.

    Raises AssertionError if the derived integrand (or value) differs from the corrected print,
    or if an erratum claimed to change the integrand does not (the printed one would fit).
    """
    p = PRINTED[name]
    if p.value is not None:
        closed = closed_matrices("paper", FAMILIES[0])[name[0].upper()][int(name[1]) - 1, int(name[2]) - 1]
        assert sp.cancel(closed - p.value) == 0, f"{name}: derived {closed} != corrected {p.value}"
    else:
        derived = dict(_entry("paper", name).parts)
        target = p.corrected if p.corrected is not None else p.integrand
        assert set(derived) == set(target), f"{name}: arcs {sorted(derived)} != {sorted(target)}"
        for key in derived:
            diff = sp.expand(derived[key] - p.prefactor * target[key])
            assert diff == 0, f"{name} on arc {key}: derived - printed = {diff}"
            if p.corrected is not None:
                literal = sp.expand(derived[key] - p.prefactor * p.integrand[key])
                assert literal != 0, f"{name}: the printed integrand fits, the erratum is not needed"
    return SAME if not p.errata else "; ".join(p.errata)


# --------------------------------------------------------------------------- LaTeX


def _function_latex(fn) -> str:
    head, key = fn.__name__.split("_")
    return {"Psi": r"\Psi", "Phi": r"\Phi", "v": "v"}[head] + f"_{{{key}}}"


def _primes(expr: sp.Expr, names: dict) -> sp.Expr:
    """Function applications and ψ-derivatives → symbols printed Ψ_{ss}(ψ), Ψ_{ss}'(ψ), …"""
    mapping = {}
    for d in sorted(expr.atoms(sp.Derivative), key=sp.default_sort_key):
        n = d.variable_count[0][1]
        s = sp.Symbol(f"_{d.expr.func.__name__}_d{n}")
        mapping[d] = s
        names[s] = _function_latex(d.expr.func) + "'" * n + r"(\psi)"
    for f in sorted(expr.atoms(sp.core.function.AppliedUndef), key=sp.default_sort_key):
        s = sp.Symbol(f"_{f.func.__name__}_d0")
        mapping[f] = s
        names[s] = _function_latex(f.func) + r"(\psi)"
    return expr.xreplace(mapping)


def integral_latex(entry: EntryIntegral, field: str) -> str:
    """The entry's definition, Σ over arcs of prefactor × ∫ integrand, in LaTeX."""
    if not entry.parts:
        return rf"{entry.name[0]}_{{{entry.name[1:]}}} = 0"
    names = dict(LATEX_NAMES)
    shoes = {s.key: s for s in SHOES}
    pieces = []
    for key, integrand in entry.parts:
        const, dep = integrand.as_independent(psi, phi, as_Add=False)
        # Readable form: squares factored, drum arguments as S(ψ + P).
        const, dep = sp.factor(const), sp.factor(dep).replace(
            lambda e: isinstance(e, (sp.sin, sp.cos)), lambda e: e.func(sp.factor(e.args[0]))
        )
        if key == "ring":
            body = sp.Integral(dep, (phi, 0, 2 * sp.pi))
        else:
            h = shoes[key].h
            body = sp.Integral(_primes(dep, names), (psi, -h, h))
        tex = sp.latex(body, symbol_names=names)
        if const == -1:
            tex = "-" + tex
        elif const != 1:
            tex = sp.latex(const, symbol_names=names) + r" \, " + tex
        pieces.append(tex)
    tex = f"{entry.name[0]}_{{{entry.name[1:]}}} = " + " + ".join(pieces)
    tex = tex.replace("+ -", "- ").replace("+ - ", "- ")
    if field == "radial" and "v_{" in tex:
        tex += r", \quad v_{j}(\psi) = \kappa_{j} - \int_{0}^{\psi} \Phi_{j}(t)\, dt, \ \int_{-h_j}^{h_j} v_{j} = 0"
    return tex


_RADIAL = ("not in the paper: its appendix uses the paper field; the radial field (u = Φ, "
           "v = κ − ∫₀^ψ Φ, SPEC §4) has the same structure with these integrands")


#: Errata of the paper that bear on every entry rather than on one (SPEC §9).
GENERAL_ERRATA: tuple[str, ...] = (
    "Lining: R = (E_l/h)(u_s - u_d) lacks b_l r_c; here L = E_l b_l r_c / h_l, factored out of A and B.",
    "Eq. 11: the second 'M' is the stiffness matrix K.",
    "Drum field: eq. 2 has -B2/2 cos 2φ for +B2/2 cos 2φ and eq. 3's (1,2) entry lacks a minus; the "
    "appendix's labelling is q_d1 = q_2s, q_d2 = -q_1s (u_d = sin Sφ q_d1 - cos Sφ q_d2).",
    "Modelling: the shape derived as the radial displacement (§III) is used as the circumferential "
    "one in eqs. 6-7 and the appendix (the 'paper' field); the 'radial' field uses it as derived.",
)


def appendix() -> Appendix:
    """The derived appendix: every entry of every field and family, in ENTRY_NAMES order."""
    verdicts = {name: compare(name) for name in ENTRY_NAMES if name in PRINTED}
    entries = []
    for shoe_field in FIELDS:
        integrals = {name: integral_latex(_entry(shoe_field, name), shoe_field) for name in ENTRY_NAMES}
        for family in FAMILIES:
            mats = closed_matrices(shoe_field, family)
            for name in ENTRY_NAMES:
                form = mats[name[0].upper()][int(name[1]) - 1, int(name[2]) - 1]
                if shoe_field == "paper":
                    note = verdicts.get(name, SAME)
                    if name in ("b11", "b22"):
                        note += "; zero for both families (Ψ Ψ' is odd)"
                elif not any(isinstance(a, sp.core.function.AppliedUndef)
                             for _, e in _entry(shoe_field, name).parts for a in e.atoms(sp.Function)):
                    note = verdicts.get(name, SAME) + " (drum-only: the same in both fields)"
                else:
                    note = _RADIAL
                entries.append(AppendixEntry(name, (shoe_field, family), integrals[name], form, note))
    return Appendix(tuple(entries), ARGS, GENERAL_ERRATA, levels=("field", "family"), json_key="fields")
