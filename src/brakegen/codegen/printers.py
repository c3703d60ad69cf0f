"""Expression printers: SymPy's own printers with only leaves overridden.

Each printer turns one expression into one string; files are the templates' business. The
overrides are deliberately few:

- ``Sinc(x)`` → the helper of each backend (``sinc`` in the Python package, ``brakegen_sinc`` in C,
  ``\\operatorname{sinc}`` in LaTeX); ``Tanhc(x)`` likewise (``tanhc``, ``brakegen_tanhc``,
  ``\\operatorname{tanhc}``), emitted by the templates only into packages that use it; the
  derivative ``DSinc(x)`` of Sinc likewise (``dsinc``, ``brakegen_dsinc``,
  ``\\operatorname{sinc}'``), and ``DTanhc(x)`` of Tanhc (``dtanhc``, ``brakegen_dtanhc``,
  ``\\operatorname{tanhc}'``);
- powers: small integer powers print as products, ``x**3`` → ``(x*x*x)``, ``x**-2`` →
  ``(1.0/(x*x))`` (no ``pow`` call, no float exponent; the threshold is
  :data:`brakegen.codegen.lower.MAX_EXPANDED_POWER`);
- literals: floats print as the shortest round-trip decimal (``repr``), π as a decimal literal in C
  (C99 has no ``M_PI``);
- in the C *kernels* only (:class:`KernelCPrinter`, :func:`kernel_c_code`): ``tanh(x)`` →
  ``brakegen_tanh(x)``, the helper of ``templates/c_source.c.jinja`` that evaluates
  ``(1 - e)/(1 + e)`` with ``e = exp(-2|x|)`` for ``|x| > 0.5`` (``tanh`` itself below): glibc's
  ``exp`` is about three times cheaper than its ``tanh``, and the rewrite costs at most ~3 ulp
  (``e <= exp(-1)``, so ``1 - e`` does not cancel). The NumPy module keeps ``numpy.tanh`` (a
  vectorised ufunc gains nothing from it), and so do the appendix's C forms, which are meant to
  compile on their own with only ``brakegen_sinc`` defined.
"""

from __future__ import annotations

import math

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.latex import LatexPrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence
from sympy.printing.str import StrPrinter

from brakegen.codegen.lower import MAX_EXPANDED_POWER

#: Name of the sinc helper in the generated Python package and in C.
PY_SINC = "sinc"
C_SINC = "brakegen_sinc"

#: Name of the tanhc (tanh(x)/x) helper in the generated Python package and in C.
PY_TANHC = "tanhc"
C_TANHC = "brakegen_tanhc"
#: Name of the helper for d/dx sinc (0 at 0) in the generated Python package and in C.
PY_DSINC = "dsinc"
C_DSINC = "brakegen_dsinc"
#: Name of the helper for d/dx tanhc (0 at 0) in the generated Python package and in C.
PY_DTANHC = "dtanhc"
C_DTANHC = "brakegen_dtanhc"

#: Name of the tanh helper of the C kernels (see :class:`KernelCPrinter`).
C_TANH = "brakegen_tanh"


def _float_literal(value) -> str:
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"non-finite literal {value}")
    return repr(x)


def _small_power(printer, expr) -> str | None:
    """``x**n`` → ``(x*x*…)`` and ``x**-n`` → ``(1.0/(x*x*…))`` for 1 ≤ n ≤ MAX_EXPANDED_POWER.

    The rewrite happens here, on the printed leaf, rather than as unevaluated SymPy products in
    lower: SymPy's printers re-evaluate parts of a tree (e.g. when pulling out a negative
    coefficient) and would fold such products back into powers. The result is parenthesised as a
    whole so that it is safe in any context.
    """
    exp = expr.exp
    if not exp.is_Integer or not 1 <= abs(int(exp)) <= MAX_EXPANDED_POWER:
        return None
    base = printer.parenthesize(expr.base, precedence(sp.Mul(2, 2, evaluate=False)), strict=True)
    product = "*".join([base] * abs(int(exp)))
    if int(exp) > 0:
        return f"({product})"
    return f"(1.0/{product})" if abs(int(exp)) == 1 else f"(1.0/({product}))"


class PythonPrinter(NumPyPrinter):
    """NumPy code (``numpy.<func>``), for the generated module and the appendix's python form."""

    def _print_Sinc(self, expr):
        return f"{PY_SINC}({self._print(expr.args[0])})"

    def _print_Tanhc(self, expr):
        return f"{PY_TANHC}({self._print(expr.args[0])})"
    def _print_DSinc(self, expr):
        return f"{PY_DSINC}({self._print(expr.args[0])})"

    def _print_DTanhc(self, expr):
        return f"{PY_DTANHC}({self._print(expr.args[0])})"

    def _print_Pow(self, expr, rational=False):
        printed = _small_power(self, expr)
        return printed if printed is not None else super()._print_Pow(expr, rational=rational)

    def _print_Float(self, expr):
        return _float_literal(expr)


class CPrinter(C99CodePrinter):
    """C99 code: ``<math.h>`` functions on doubles, literals that need no macros."""

    def _print_Sinc(self, expr):
        return f"{C_SINC}({self._print(expr.args[0])})"

    def _print_Tanhc(self, expr):
        return f"{C_TANHC}({self._print(expr.args[0])})"
    def _print_DSinc(self, expr):
        return f"{C_DSINC}({self._print(expr.args[0])})"

    def _print_DTanhc(self, expr):
        return f"{C_DTANHC}({self._print(expr.args[0])})"

    def _print_Pow(self, expr):
        printed = _small_power(self, expr)
        return printed if printed is not None else super()._print_Pow(expr)

    def _print_Float(self, expr):
        return _float_literal(expr)

    def _print_Pi(self, expr):
        return repr(math.pi)


class KernelCPrinter(CPrinter):
    """C99 code of the kernels: as :class:`CPrinter`, with ``tanh`` through the template's helper."""

    def _print_tanh(self, expr):
        return f"{C_TANH}({self._print(expr.args[0])})"


class TextPrinter(StrPrinter):
    """Plain text (SymPy's ``str``), with ``sinc`` and ``tanhc`` in lower case."""

    def _print_Sinc(self, expr):
        return f"sinc({self._print(expr.args[0])})"

    def _print_Tanhc(self, expr):
        return f"tanhc({self._print(expr.args[0])})"
    def _print_DSinc(self, expr):
        return f"dsinc({self._print(expr.args[0])})"

    def _print_DTanhc(self, expr):
        return f"dtanhc({self._print(expr.args[0])})"


class TexPrinter(LatexPrinter):
    """LaTeX, with ``\\operatorname{sinc}`` and ``\\operatorname{tanhc}``."""

    def _print_Sinc(self, expr, exp=None):
        tex = rf"\operatorname{{sinc}}\left({self._print(expr.args[0])}\right)"
        if exp is not None:
            tex = rf"{tex}^{{{exp}}}"
        return tex

    def _print_Tanhc(self, expr, exp=None):
        tex = rf"\operatorname{{tanhc}}\left({self._print(expr.args[0])}\right)"
        if exp is not None:
            tex = rf"{tex}^{{{exp}}}"
        return tex

    def _print_DSinc(self, expr, exp=None):
        tex = rf"\operatorname{{sinc}}'\left({self._print(expr.args[0])}\right)"
        if exp is not None:
            tex = rf"\left({tex}\right)^{{{exp}}}"
        return tex

    def _print_DTanhc(self, expr, exp=None):
        tex = rf"\operatorname{{tanhc}}'\left({self._print(expr.args[0])}\right)"
        if exp is not None:
            tex = rf"\left({tex}\right)^{{{exp}}}"
        return tex


def python_code(expr) -> str:
    return PythonPrinter({"fully_qualified_modules": True}).doprint(expr)


def c_code(expr) -> str:
    return CPrinter().doprint(expr)


def kernel_c_code(expr) -> str:
    """C of a kernel's temporary or element (``tanh`` → ``brakegen_tanh``)."""
    return KernelCPrinter().doprint(expr)


def text(expr) -> str:
    return TextPrinter().doprint(expr)


def latex(expr, symbol_names: dict | None = None) -> str:
    """LaTeX; ``symbol_names`` maps symbols to their names in formulas (e.g. ``h_{ss}``)."""
    return TexPrinter({"symbol_names": symbol_names or {}}).doprint(expr)
