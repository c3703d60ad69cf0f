"""The plain data the derive stage hands to the lower stage.

A derivation (``derivations/``) returns :class:`Kernel` objects — named SymPy outputs plus
their *ordered*, declared argument list — and an :class:`Appendix` of per-entry closed forms.
Nothing here evaluates or prints anything; later stages consume these objects only.

:class:`Sinc` is the one special function the closed forms use: ``Sinc(x) = sin(x)/x`` with
``Sinc(0) = 1``. The resonant factor ``sin((λ1 − S) h)/(λ1 − S)`` is written ``h·Sinc((λ1 − S) h)``
so kernels stay exact at and near ``S = λ1`` (SPEC §6); each backend prints it as a call to a
small helper.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp


class Sinc(sp.Function):
    """Unnormalised sinc: ``sin(x)/x``, 1 at 0 (not NumPy's ``sin(πx)/(πx)``)."""

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.S.One
        return None

    def _eval_rewrite_as_sin(self, x, **kwargs):
        return sp.sin(x) / x

    def _eval_evalf(self, prec):
        x = self.args[0]._eval_evalf(prec)
        if x is None:
            return None
        if x.is_zero:
            return sp.Float(1, prec)
        return (sp.sin(x) / x)._eval_evalf(prec)

    def fdiff(self, argindex=1):
        x = self.args[0]
        return (sp.cos(x) - Sinc(x)) / x


@dataclass(frozen=True)
class Arg:
    """One scalar input of a kernel: its symbol, public name, unit and meaning.

    ``latex`` (optional) is the symbol's name in formulas, e.g. ``h_{ss}`` for ``ss_half_arc``
    (for ``LatexPrinter(symbol_names=…)``); empty means "print the symbol's own name".
    """

    symbol: sp.Symbol
    name: str
    unit: str
    doc: str
    latex: str = ""


@dataclass(frozen=True)
class Output:
    """One output of a kernel: a SymPy matrix in the kernel's declared arguments only."""

    name: str
    doc: str
    expr: sp.Matrix


@dataclass(frozen=True)
class Kernel:
    """A function to emit: ordered arguments in, named matrices out."""

    name: str
    doc: str
    args: tuple[Arg, ...]
    outputs: tuple[Output, ...]


@dataclass(frozen=True)
class AppendixEntry:
    """One matrix entry (m11 … b44) of one shoe field and shape family, as derived.

    ``integral`` is the definition in LaTeX, ``form`` the closed form (SymPy, in the arguments of
    the matching kernel), ``paper`` how it compares with the printed appendix ("same as printed"
    or the erratum that applies).
    """

    name: str
    field: str
    family: str
    integral: str
    form: sp.Expr
    paper: str


@dataclass(frozen=True)
class Appendix:
    """Every entry for every (field, family), in a fixed order, plus the kernel arguments.

    ``notes`` (optional): errata of the paper that concern all entries rather than one.
    """

    entries: tuple[AppendixEntry, ...]
    args: tuple[Arg, ...] = field(default=())
    notes: tuple[str, ...] = field(default=())
