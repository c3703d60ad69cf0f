"""The plain data the derive stage hands to the lower stage: a :class:`Catalog` of kernels.

A derivation package returns one :class:`Catalog`: the generated package's name and ABI
version, its documentation, its :class:`Kernel` objects and an :class:`Appendix`. Each kernel
declares its own *ordered* :class:`Arg` list and its own named :class:`Output` arrays with
their shapes; nothing in the code generator assumes what the kernels compute, how many
arguments they take or what their outputs are called. Nothing here evaluates or prints
anything; later stages consume these objects only.

:class:`Sinc` and :class:`Tanhc` are the special functions the closed forms use:
``Sinc(x) = sin(x)/x`` and ``Tanhc(x) = tanh(x)/x``, both 1 at 0. A resonant factor
``sin((a − b) h)/(a − b)`` is written ``h·Sinc((a − b) h)`` (``tanh((a − b) h)/(a − b)`` is
``h·Tanhc((a − b) h)``) so kernels stay exact at and near ``a = b``; each backend prints them as
calls to small helpers that are exact at 0 and finite for every real x. The derivative
:class:`DSinc` of Sinc (``d/dx sinc``, 0 at 0) has helpers of its own, so that derivatives of
those factors stay exact at the same coincidences; so has the derivative :class:`DTanhc` of
Tanhc (``d/dx tanhc``, 0 at 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mpmath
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
        # not (cos x - sinc x)/x: that is 0/0 at the coincidences the Sinc is there for
        return DSinc(self.args[0])


def _evalf_cancelling(arg, prec: int, quotient):
    """``evalf`` to ``prec`` bits of a function that is 0 at 0 and elsewhere ``quotient(x)`` (an
    mpmath expression that cancels like x² near 0: DSinc, DTanhc): the quotient evaluated with
    the digits it loses carried, plus a margin; None for a non-real or unevaluable argument."""
    x = arg._eval_evalf(prec)
    if x is None or not x.is_real:
        return None
    if x.is_zero:
        return sp.Float(0, prec)
    with mpmath.workprec(prec + max(0, -2 * int(mpmath.mag(x._to_mpmath(prec)))) + 32):
        value = quotient(mpmath.mpf(x._to_mpmath(prec)))  # (x exact: the work precision only grows)
    return sp.Float._new(value._mpf_, prec)


class DSinc(sp.Function):
    """``d/dx sinc(x) = (cos x − sinc x)/x``, 0 at 0 (odd; ≈ −x/3 near 0).

    Printed as a helper that sums the Taylor series for small ``|x|`` (where the quotient
    cancels) and the quotient elsewhere.
    """

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.S.Zero
        return None

    def _eval_rewrite_as_sin(self, x, **kwargs):
        return (sp.cos(x) - sp.sin(x) / x) / x

    def _eval_evalf(self, prec):
        return _evalf_cancelling(self.args[0], prec, lambda x: (mpmath.cos(x) - mpmath.sin(x) / x) / x)
    # no fdiff: the second derivative's plain form is unsafe at 0, and nothing needs it


class Tanhc(sp.Function):
    """``tanh(x)/x``, 1 at 0 (even, in (0, 1] for real x): the hyperbolic twin of :class:`Sinc`."""

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.S.One
        if x.could_extract_minus_sign():
            return cls(-x)
        return None

    def _eval_rewrite_as_tanh(self, x, **kwargs):
        return sp.tanh(x) / x

    def _eval_evalf(self, prec):
        x = self.args[0]._eval_evalf(prec)
        if x is None:
            return None
        if x.is_zero:
            return sp.Float(1, prec)
        return (sp.tanh(x) / x)._eval_evalf(prec)

    def fdiff(self, argindex=1):
        # not (1 - tanh(x)**2 - tanhc x)/x: that is 0/0 at the coincidences the Tanhc is there for
        return DTanhc(self.args[0])


class DTanhc(sp.Function):
    """``d/dx tanhc(x) = (1 − tanh²x − tanhc x)/x``, 0 at 0 (odd; ≈ −2x/3 near 0).

    Printed as a helper that sums the Taylor series for small ``|x|`` (where the quotient
    cancels) and the quotient elsewhere; finite for every real x (tanh saturates).
    """

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_zero:
            return sp.S.Zero
        if x.could_extract_minus_sign():
            return -cls(-x)
        return None

    def _eval_rewrite_as_tanh(self, x, **kwargs):
        return (1 - sp.tanh(x) ** 2 - sp.tanh(x) / x) / x

    def _eval_evalf(self, prec):
        return _evalf_cancelling(self.args[0], prec, lambda x: (1 - mpmath.tanh(x) ** 2 - mpmath.tanh(x) / x) / x)
    # no fdiff: nothing needs the second derivative


@dataclass(frozen=True)
class Arg:
    """One scalar input of a kernel: its symbol, public name, unit and meaning.

    ``latex`` (optional) is the symbol's name in formulas, e.g. ``h_{1}`` for ``half_arc_1``
    (for ``LatexPrinter(symbol_names=…)``); empty means "print the symbol's own name".
    """

    symbol: sp.Symbol
    name: str
    unit: str
    doc: str
    latex: str = ""


@dataclass(frozen=True)
class Output:
    """One output of a kernel: a SymPy matrix in the kernel's declared arguments only.

    ``shape`` (optional) is the output's array shape, of any rank (``()`` a scalar, ``(3,)``,
    ``(4, 4)``, …); the elements of ``expr`` fill it in row-major order, so their number must be
    the product of the shape (1 for a scalar). Default: the matrix's own shape (a column ``Matrix([a, b, c])`` is then
    ``(3, 1)``; pass ``shape=(3,)`` for a vector).
    """

    name: str
    doc: str
    expr: sp.Matrix
    shape: tuple[int, ...] | None = None

    @property
    def dims(self) -> tuple[int, ...]:
        """The declared shape, else the matrix's (see the class docstring)."""
        return tuple(self.shape) if self.shape is not None else tuple(self.expr.shape)


@dataclass(frozen=True)
class Kernel:
    """A function to emit: ordered arguments in, named arrays out.

    ``key`` (optional): labelled values under which the generated package's registry lists the
    kernel, e.g. ``(("variant", "a"), ("order", "2"))`` → ``KERNELS[("a", "2")]``; its docs then
    read "Variant "a", order "2"". Empty: the registry key is the kernel's name.

    ``cse``: the pre-optimisations of the joint CSE (:mod:`brakegen.codegen.lower`), ``"basic"``
    (the default: SymPy's factor-terms and negation passes, fewest operations) or ``"none"``
    (the common subexpressions as they stand: about 3x faster to lower for large derivative
    kernels, 15–50 % more operations).

    ``derivatives`` (optional): symbols of declared arguments to differentiate every output by.
    Lowering then appends, after the declared outputs, for each output ``o`` and each of these
    arguments ``a`` (in that order) the output ``d<o>__<a's name>`` of ``o``'s shape: the
    elementwise ∂o/∂a, by forward-mode differentiation of the CSE'd value program (SymPy's
    ``diff`` of each small temporary, the chain rule through the others), then one CSE over the
    derivative definitions that reuses the values' temporaries: values and derivatives in one
    program. Done at lowering (not in the derivation) so that it runs where the kernels are
    lowered, in parallel (:mod:`brakegen.codegen.pipeline`), on expressions a fraction of the
    size of the differentiated closed forms.
    """

    name: str
    doc: str
    args: tuple[Arg, ...]
    outputs: tuple[Output, ...]
    key: tuple[tuple[str, str], ...] = field(default=())
    cse: str = "basic"
    derivatives: tuple[sp.Symbol, ...] = field(default=())


@dataclass(frozen=True)
class AppendixEntry:
    """One closed form of the appendix, as derived.

    ``group`` places it in the appendix (one value per :attr:`Appendix.levels`, e.g. a variant
    and a sub-variant); ``integral`` is its definition in LaTeX, ``form`` the closed form (SymPy,
    in the appendix's arguments), ``paper`` how it compares with a printed reference ("same as
    printed", or what differs).
    """

    name: str
    group: tuple[str, ...]
    integral: str
    form: sp.Expr
    paper: str


@dataclass(frozen=True)
class Appendix:
    """Every entry of every group, in a fixed order, plus the arguments its forms use.

    ``levels`` names the parts of each entry's ``group`` (headings read "Level `value`, …");
    ``json_key`` is the key of ``appendix.json`` under which the entries nest, one level per part
    of the group; ``notes`` (optional): remarks that concern all entries rather than one.
    """

    entries: tuple[AppendixEntry, ...]
    args: tuple[Arg, ...] = field(default=())
    notes: tuple[str, ...] = field(default=())
    levels: tuple[str, ...] = field(default=())
    json_key: str = "groups"


@dataclass(frozen=True)
class Catalog:
    """Everything one generated package holds: kernels, appendix and the package's metadata.

    ``appendix``: the closed forms the appendix documents, or None (the package then has no
    ``appendix.json`` and writes no ``appendix.md``; at most one catalog of a generation has one).

    ``package``: name of the generated Python package and of its C files (``<package>.h``,
    ``<package>.c``); ``abi_version``: bumped whenever an entry point or a layout changes;
    ``title``: one line, lower case, what the package holds; ``docs``: verbatim text per
    generated file kind — ``"numpy"`` (the module docstring's body), ``"c"`` (the header comment's
    body, without comment markers) and ``"appendix"`` (Markdown: the document's heading and
    introduction).

    ``shared_interface``: every kernel takes the same arguments and writes the same outputs; the
    generated files then also document and export that one interface at package level
    (``ARGUMENTS``, ``<PACKAGE>_N_INPUTS``, ``BRAKEGEN_IN_<ARG>``, …), and emit refuses a kernel
    that differs. Otherwise every kernel's interface is exported under its own name.


    ``extra_kernels`` (optional): kernels emitted after ``kernels`` into the same files, each
    documenting and exporting its own interface (as in a catalog without a shared one), and kept
    out of the shared check and of the ``KERNELS`` registry (``SIGNATURES`` lists them) — e.g.
    derivative kernels beside the value kernels of one shared interface.
    """

    package: str
    abi_version: int
    title: str
    docs: dict[str, str]
    kernels: tuple[Kernel, ...]
    appendix: Appendix | None
    shared_interface: bool = False
    extra_kernels: tuple[Kernel, ...] = field(default=())

    @property
    def all_kernels(self) -> tuple[Kernel, ...]:
        """``kernels`` then ``extra_kernels``: everything lowered and emitted, in that order."""
        return tuple(self.kernels) + tuple(self.extra_kernels)
