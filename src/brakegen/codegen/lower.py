"""The lower stage: a :class:`~brakegen.codegen.spec.Kernel` → a language-neutral :class:`LoweredKernel`.

What lowering does, in order (each step a plain function of the previous one's result):

1. **validate** the declared arguments (unique symbols, unique names that are identifiers in
   both Python and C) and the outputs: every free symbol of every output must be a declared
   argument — anything else is refused with an error naming the symbol — and every function
   in the outputs must be one the printers know.
2. **rename** each argument symbol to a plain symbol carrying its public name, so printers
   print argument names (the derivation may use LaTeX-ish symbol names).
3. **joint CSE** over all output elements of the kernel (``sympy.cse`` with a numbered,
   deterministic symbol generator, fixed ``"basic"`` optimisations — or none, as the kernel's
   ``cse`` says — canonical order); a kernel's ``derivatives`` then by forward-mode
   differentiation of that program and one more CSE over the derivative definitions
   (:func:`_forward`).
   Structurally zero elements are kept out of the CSE and recorded as zeros.
4. **safe rewrites**: small integer powers ``x**n`` (2 ≤ |n| ≤ :data:`MAX_EXPANDED_POWER`) are
   expanded into repeated products (``x*x``, ``1.0/(x*x)``), never ``pow``. Lower makes every
   such base a plain symbol — a temporary of its own if it is not already an argument or a
   temporary — so that the product repeats a name, never a computation (``cosh(t0)*cosh(t0)``
   would call ``cosh`` twice); the printers' ``Pow`` leaf then writes the product (see
   :mod:`brakegen.codegen.printers` for why that is not done with unevaluated SymPy products).
   Temporaries are finally renumbered in order. Nothing else is rewritten: no reassociation,
   no reciprocal tricks, no fast-math-like identities.
5. **count** operations (``sympy.count_ops``) before and after CSE.

Ordering is always taken from the declared tuples (arguments, outputs, row-major elements);
nothing iterates a set or ``free_symbols`` to decide an order.
"""

from __future__ import annotations

import itertools
import keyword
import re
from dataclasses import dataclass, replace

import sympy as sp

from brakegen.codegen.spec import Arg, DSinc, DTanhc, Kernel, Output, Sinc, Tanhc

#: Functions the printers know how to print (anything else in an output is refused).
ALLOWED_FUNCTIONS = (sp.sin, sp.cos, sp.tan, sp.sinh, sp.cosh, sp.tanh, sp.exp, sp.log, Sinc, Tanhc, DSinc, DTanhc)

#: Prefix of the CSE temporaries (``t0``, ``t1``, …); argument names may not look like them.
TEMP_PREFIX = "t"

#: Integer exponents up to this magnitude are printed as products (``x*x``), never ``pow``.
MAX_EXPANDED_POWER = 8

#: The CSE optimisations, fixed so that output never depends on SymPy's default choice.
CSE_OPTIMIZATIONS = "basic"

#: ``Kernel.cse`` → the ``optimizations`` of ``sympy.cse`` (``"none"``: no pre-optimisation).
_CSE_CHOICES = {"basic": CSE_OPTIMIZATIONS, "none": None}

_IDENTIFIER = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_TEMP_NAME = re.compile(rf"^{TEMP_PREFIX}[0-9]+$")

#: Names a generated function uses for itself; arguments must not shadow them.
_RESERVED_NAMES = frozenset(
    {
        # C keywords (C99) and names the generated C uses
        "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
        "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
        "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "block_out",
        "typedef", "union", "unsigned", "void", "volatile", "while", "in", "out", "n", "p",
        # <math.h> functions the printed C calls (a local of that name would shadow them)
        "sin", "cos", "tan", "sinh", "cosh", "tanh", "exp", "log", "sqrt", "pow", "cbrt",
        "brakegen_sinc", "brakegen_dsinc", "brakegen_tanh", "brakegen_tanhc", "brakegen_dtanhc", "brakegen_sincos_block",
        # names the generated Python uses
        "numpy", "np", "sinc", "dsinc", "tanhc", "dtanhc", "shape",
    }
)


class LoweringError(ValueError):
    """A kernel cannot be emitted as declared (the message names the kernel and the culprit)."""


@dataclass(frozen=True)
class LoweredOutput:
    """One output array: its elements in row-major order, in terms of arguments and temporaries.

    ``shape`` is the declared shape (any rank ≥ 1; see :class:`~brakegen.codegen.spec.Output`).

    A structurally zero element is ``sympy.S.Zero`` (``is_zero[k]`` is True).
    """

    name: str
    doc: str
    shape: tuple[int, ...]
    elements: tuple[sp.Expr, ...]

    @property
    def is_zero(self) -> tuple[bool, ...]:
        return tuple(e == 0 for e in self.elements)


@dataclass(frozen=True)
class LoweredKernel:
    """A kernel ready to print: ordered arguments, temporaries, outputs and operation counts.

    ``args`` keep the declared order; ``symbols[k]`` is the plain symbol named ``args[k].name``
    that the temporaries and outputs use. ``used[k]`` says whether argument k appears at all.
    ``ops`` counts (``sympy.count_ops``) the operations of what is emitted (temporaries + outputs,
    after CSE); ``ops_raw`` those of the outputs as derived (no CSE). ``key`` is the kernel's
    registry key, as declared (:class:`~brakegen.codegen.spec.Kernel`).
    """

    name: str
    doc: str
    args: tuple[Arg, ...]
    symbols: tuple[sp.Symbol, ...]
    used: tuple[bool, ...]
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[LoweredOutput, ...]
    ops_raw: int
    ops: int
    key: tuple[tuple[str, str], ...] = ()

    @property
    def n_inputs(self) -> int:
        return len(self.args)

    @property
    def n_outputs(self) -> int:
        return sum(len(o.elements) for o in self.outputs)


def validate(kernel: Kernel) -> None:
    """Raise :class:`LoweringError` unless the kernel's arguments and outputs are emittable."""
    where = f"kernel {kernel.name!r}"
    if not _IDENTIFIER.match(kernel.name):
        raise LoweringError(f"{where}: the name is not an identifier")
    if not kernel.args:
        raise LoweringError(f"{where}: no arguments declared")
    if kernel.cse not in _CSE_CHOICES:
        raise LoweringError(f"{where}: cse {kernel.cse!r} is not one of {', '.join(_CSE_CHOICES)}")
    for pair in kernel.key:
        if not (isinstance(pair, tuple) and len(pair) == 2 and all(isinstance(x, str) and x for x in pair)):
            raise LoweringError(f"{where}: key item {pair!r} is not a (label, value) pair of strings")
    seen_symbols: dict[sp.Symbol, str] = {}
    seen_names: set[str] = set()
    for arg in kernel.args:
        if not isinstance(arg, Arg) or not isinstance(arg.symbol, sp.Symbol):
            raise LoweringError(f"{where}: argument {arg!r} is not an Arg with a SymPy Symbol")
        if not _IDENTIFIER.match(arg.name) or keyword.iskeyword(arg.name):
            raise LoweringError(f"{where}: argument name {arg.name!r} is not a plain identifier")
        if arg.name in _RESERVED_NAMES or _TEMP_NAME.match(arg.name) or _SPLIT_NAME.match(arg.name):
            raise LoweringError(f"{where}: argument name {arg.name!r} is reserved by the generated code")
        if arg.name in seen_names:
            raise LoweringError(f"{where}: argument name {arg.name!r} is declared twice")
        if arg.symbol in seen_symbols:
            raise LoweringError(
                f"{where}: symbol {arg.symbol} is declared twice "
                f"(arguments {seen_symbols[arg.symbol]!r} and {arg.name!r})"
            )
        seen_names.add(arg.name)
        seen_symbols[arg.symbol] = arg.name
    if not kernel.outputs:
        raise LoweringError(f"{where}: no outputs declared")
    output_names: set[str] = set()
    for output in kernel.outputs:
        if not _IDENTIFIER.match(output.name) or output.name in output_names:
            raise LoweringError(f"{where}: output name {output.name!r} is not a unique identifier")
        output_names.add(output.name)
        if output.name in seen_names or _TEMP_NAME.match(output.name) or output.name in _RESERVED_NAMES:
            raise LoweringError(
                f"{where}: output name {output.name!r} clashes with an argument, a temporary or a reserved name"
            )
        if not isinstance(output.expr, sp.MatrixBase):
            raise LoweringError(f"{where}: output {output.name!r} is not a SymPy Matrix")
        shape = output.dims
        if not all(isinstance(n, int) and n >= 1 for n in shape):
            raise LoweringError(f"{where}: output {output.name!r} has shape {shape!r} (positive integers; () a scalar)")
        size = 1
        for n in shape:
            size *= n
        if size != len(output.expr):
            raise LoweringError(
                f"{where}: output {output.name!r} declares shape {shape} ({size} elements) "
                f"for {len(output.expr)} expressions"
            )
        for k, element in enumerate(output.expr):
            _validate_element(where, output.name, shape, k, sp.sympify(element), seen_symbols)


def multi_index(k: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    """The row-major multi-index of flat element ``k`` of an array of ``shape``."""
    index = []
    for n in reversed(shape):
        k, r = divmod(k, n)
        index.append(r)
    return tuple(reversed(index))


def _validate_element(where, output_name, shape, k, element, declared) -> None:
    at = f"{where}, {output_name}[{','.join(map(str, multi_index(k, shape)))}]"
    undeclared = sorted((s for s in element.free_symbols if s not in declared), key=str)
    if undeclared:
        names = ", ".join(str(s) for s in undeclared)
        raise LoweringError(
            f"{at}: undeclared symbol(s) {names} — every free symbol must be a declared argument"
        )
    for node in sp.preorder_traversal(element):
        if isinstance(node, sp.Piecewise):
            raise LoweringError(f"{at}: contains a Piecewise (closed forms must be branch-free)")
        if isinstance(node, (sp.Integral, sp.Derivative, sp.Subs)):
            raise LoweringError(f"{at}: contains an unevaluated {type(node).__name__}")
        if isinstance(node, sp.Function) and not isinstance(node, ALLOWED_FUNCTIONS):
            raise LoweringError(f"{at}: function {node.func} has no printer (allowed: "
                                + ", ".join(f.__name__ for f in ALLOWED_FUNCTIONS) + ")")
        if isinstance(node, sp.Float) and not node.is_finite:
            raise LoweringError(f"{at}: non-finite literal {node}")
        if node in (sp.zoo, sp.oo, -sp.oo, sp.nan):
            raise LoweringError(f"{at}: non-finite value {node}")
        if node.is_Symbol is False and node.is_Atom and not node.is_number:
            raise LoweringError(f"{at}: unsupported atom {node!r}")


def _is_small_power(node) -> bool:
    return node.is_Pow and node.exp.is_Integer and 2 <= abs(int(node.exp)) <= MAX_EXPANDED_POWER


def _name_power_bases(temporaries, reduced):
    """Give every base of a small integer power a name: (new temporaries, new outputs).

    A base that is not a symbol becomes a new temporary, defined just before its first use
    (it only depends on what that use depends on); equal bases share one temporary.
    """
    fresh = _temp_symbols(start=len(temporaries))
    named: dict[sp.Expr, sp.Symbol] = {}
    out_temps: list[tuple[sp.Symbol, sp.Expr]] = []

    def visit(node):
        if not node.args:
            return node
        args = tuple(visit(a) for a in node.args)
        if _is_small_power(node) and not args[0].is_Symbol and not args[0].is_number:
            base = args[0]
            if base not in named:
                named[base] = next(fresh)
                out_temps.append((named[base], base))
            return sp.Pow(named[base], args[1])
        return node if args == node.args else node.func(*args)

    for t, e in temporaries:
        e = visit(e)
        out_temps.append((t, e))
    outputs = [visit(e) for e in reduced]
    # renumber t0, t1, … in definition order, so the emitted code reads top to bottom
    order = {old: sp.Symbol(f"{TEMP_PREFIX}{k}", real=True) for k, (old, _) in enumerate(out_temps)}
    temps = tuple((order[t], e.xreplace(order)) for t, e in out_temps)
    return temps, [e.xreplace(order) for e in outputs]


def _temp_symbols(start: int = 0):
    k = start
    while True:
        yield sp.Symbol(f"{TEMP_PREFIX}{k}", real=True)
        k += 1


def derivative_output_name(output: str, argument: str) -> str:
    """The name of ∂output/∂argument among a kernel's :attr:`~brakegen.codegen.spec.Kernel.derivatives`."""
    return f"d{output}__{argument}"


def with_derivatives(kernel: Kernel) -> Kernel:
    """``kernel`` with its :attr:`~brakegen.codegen.spec.Kernel.derivatives` as declared outputs
    (``d<o>__<a>``, SymPy's ∂o/∂a of the closed forms, after the declared outputs); unchanged
    without any. :func:`lower` does not use these expressions (it differentiates the CSE'd
    program, :func:`_forward`) but checks the declaration with this function; it is the
    plain-SymPy form of the same outputs."""
    if not kernel.derivatives:
        return kernel
    where = f"kernel {kernel.name!r}"
    args = {a.symbol: a for a in kernel.args}
    if len(set(kernel.derivatives)) != len(kernel.derivatives):
        raise LoweringError(f"{where}: an argument is listed twice in derivatives")
    for s in kernel.derivatives:
        if s not in args:
            raise LoweringError(f"{where}: derivatives by {s}, which is not a declared argument")
    outputs = list(kernel.outputs)
    for o in kernel.outputs:
        for s in kernel.derivatives:
            a = args[s]
            doc = f"d {o.name}/d {a.name}, per {a.unit if a.unit != '-' else 'unit'}"
            outputs.append(Output(derivative_output_name(o.name, a.name), doc, o.expr.diff(s), shape=o.dims))
    names = [o.name for o in outputs]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise LoweringError(f"{where}: derivative output names clash with declared ones: {', '.join(clash)}")
    return replace(kernel, outputs=tuple(outputs), derivatives=())


def _check_derived(where: str, exprs) -> None:
    """The derivatives, as lowered, hold only functions the printers know (a derivative SymPy
    cannot take stays an unevaluated Derivative, refused here, after the CSE: cheap)."""
    for e in exprs:
        for node in sp.preorder_traversal(e):
            if isinstance(node, (sp.Derivative, sp.Subs, sp.Piecewise, sp.Integral)):
                raise LoweringError(f"{where}: a derivative contains an unevaluated {type(node).__name__}")
            if isinstance(node, sp.Function) and not isinstance(node, ALLOWED_FUNCTIONS):
                raise LoweringError(f"{where}: a derivative holds function {node.func}, which has no printer")


def _forward(kernel: Kernel, rename: dict, replacements, reduced, layout):
    """The derivatives of a kernel's :attr:`~brakegen.codegen.spec.Kernel.derivatives`, by
    forward-mode differentiation of its CSE'd value program: each temporary t = f(arguments,
    earlier temporaries) gets, per argument a, dt/da = ∂f/∂a + Σ ∂f/∂t′·dt′/da (a new temporary
    unless 0 or a single symbol), each output element likewise; then one CSE over those new
    definitions and the derivative elements (sharing e.g. the cos of a sine's argument across the
    arguments), each common subexpression placed just before its first use.

    Returns (temporaries in definition order, the declared and derivative output elements in
    layout order without the zeros, the layout of all outputs, the derivative outputs'
    (name, doc, shape), the operation count of the derivative program before its CSE)."""
    wrt = [rename[s] for s in kernel.derivatives]
    by_symbol = {a.symbol: a for a in kernel.args}
    index = {t: k for k, (t, _) in enumerate(replacements)}
    D: dict[sp.Symbol, list[sp.Expr]] = {}
    fresh = (sp.Symbol(f"_d{k}", real=True) for k in itertools.count())

    known: dict[sp.Expr, sp.Symbol] = {}  # a temporary's definition → the temporary (reused in partials)

    def grad(e: sp.Expr) -> list[sp.Expr]:
        free = e.free_symbols
        deps = sorted((x for x in free if x in D and any(d != 0 for d in D[x])), key=index.__getitem__)
        partial = {x: e.diff(x).xreplace(known) for x in deps}
        out = []
        for j, a in enumerate(wrt):
            g = e.diff(a).xreplace(known) if a in free else sp.S.Zero
            for x in deps:
                if D[x][j] != 0:
                    g = g + partial[x] * D[x][j]
            out.append(g)
        return out

    sequence: list[tuple[bool, sp.Symbol, sp.Expr]] = []  # (is a derivative definition, symbol, expr)
    for t, e in replacements:
        sequence.append((False, t, e))
        known[e] = t
        row = []
        for g in grad(e):
            if g == 0 or g.is_Symbol:
                row.append(g)
            else:
                d = next(fresh)
                sequence.append((True, d, g))
                row.append(d)
        D[t] = row
    # the declared outputs' elements (reduced, zeros left out) and their derivatives
    it = iter(reduced)
    values = [[sp.S.Zero] * len(o.expr) for o in kernel.outputs]
    for oi, k, zero in layout:
        if not zero:
            values[oi][k] = next(it)
    spec, elements = [], []
    for oi, o in enumerate(kernel.outputs):
        grads = [grad(e) if e != 0 else [sp.S.Zero] * len(wrt) for e in values[oi]]
        for j, s in enumerate(kernel.derivatives):
            a = by_symbol[s]
            doc = f"d {o.name}/d {a.name}, per {a.unit if a.unit != '-' else 'unit'}"
            spec.append((derivative_output_name(o.name, a.name), doc, o.dims))
            elements.append([g[j] for g in grads])
    definitions = [e for is_d, _, e in sequence if is_d]
    nonzero = [e for row in elements for e in row if e != 0]
    ops_raw = sum(int(sp.count_ops(e)) for e in definitions + nonzero)
    common, shared = sp.cse(definitions + nonzero, symbols=(sp.Symbol(f"_c{k}", real=True) for k in itertools.count()),
                            optimizations=None, order="canonical", list=True)
    common = dict(common)  # each defined in terms of arguments, temporaries and earlier ones
    defs_it = iter(shared[: len(definitions)])
    outs_it = iter(shared[len(definitions):])
    temporaries: list[tuple[sp.Symbol, sp.Expr]] = []
    placed: set[sp.Symbol] = set()

    def place(e: sp.Expr) -> None:
        for c in sorted((x for x in e.free_symbols if x in common and x not in placed), key=lambda x: int(x.name[2:])):
            if c not in placed:
                place(common[c])
                placed.add(c)
                temporaries.append((c, common[c]))

    for is_d, t, e in sequence:
        if is_d:
            e = next(defs_it)
            place(e)
        temporaries.append((t, e))
    derivative_elements = []
    for row in elements:
        new = []
        for e in row:
            if e != 0:
                e = next(outs_it)
                place(e)
            new.append(e)
        derivative_elements.append(new)
    # every temporary renamed t0, t1, … in definition order (fresh names for the power bases next)
    order = {old: sp.Symbol(f"{TEMP_PREFIX}{k}", real=True) for k, (old, _) in enumerate(temporaries)}
    temporaries = [(order[t], e.xreplace(order)) for t, e in temporaries]
    all_layout = list(layout)
    flat = [e.xreplace(order) for e in reduced]
    for oi, row in enumerate(derivative_elements):
        for k, e in enumerate(row):
            all_layout.append((len(kernel.outputs) + oi, k, e == 0))
            if e != 0:
                flat.append(e.xreplace(order))
    return temporaries, flat, all_layout, spec, ops_raw


def lower(kernel: Kernel) -> LoweredKernel:
    """Validate, rename, CSE, differentiate (a kernel's ``derivatives``: :func:`_forward`),
    expand small powers and count operations (see the module docstring)."""
    validate(kernel)
    if kernel.derivatives:
        with_derivatives(replace(kernel, outputs=()))  # the declared derivatives' checks, before the work
    symbols = tuple(sp.Symbol(a.name, real=True) for a in kernel.args)
    rename = {a.symbol: s for a, s in zip(kernel.args, symbols)}

    flat: list[sp.Expr] = []
    layout: list[tuple[int, int, bool]] = []  # (output index, element index, is structurally zero)
    for oi, output in enumerate(kernel.outputs):
        for k, element in enumerate(output.expr):
            element = sp.sympify(element).xreplace(rename)
            zero = element == 0
            layout.append((oi, k, zero))
            if not zero:
                flat.append(element)

    ops_raw = sum(int(sp.count_ops(e)) for e in flat)
    replacements, reduced = sp.cse(
        flat, symbols=_temp_symbols(), optimizations=_CSE_CHOICES[kernel.cse], order="canonical", list=True
    )
    declared = [(o.name, o.doc, o.dims) for o in kernel.outputs]
    if kernel.derivatives:
        replacements, reduced, layout, spec, extra = _forward(kernel, rename, replacements, reduced, layout)
        declared += spec
        ops_raw += extra
        names = [name for name, _, _ in declared]
        clash = sorted({n for n in names if names.count(n) > 1})
        if clash:
            raise LoweringError(f"kernel {kernel.name!r}: derivative output names clash with declared ones: "
                                + ", ".join(clash))
    temporaries, reduced = _name_power_bases(replacements, reduced)
    if kernel.derivatives:
        _check_derived(f"kernel {kernel.name!r}", [e for _, e in temporaries] + list(reduced))

    elements: list[list[sp.Expr]] = [[sp.S.Zero] * _size(dims) for _, _, dims in declared]
    it = iter(reduced)
    for oi, k, zero in layout:
        if not zero:
            elements[oi][k] = next(it)
    outputs = tuple(
        LoweredOutput(name, doc, dims, tuple(elements[oi]))
        for oi, (name, doc, dims) in enumerate(declared)
    )

    appearing: set[sp.Symbol] = set()
    for _, e in temporaries:
        appearing |= e.free_symbols
    for e in reduced:
        appearing |= e.free_symbols
    used = tuple(s in appearing for s in symbols)  # membership only; order is the declared one

    ops = sum(int(sp.count_ops(e)) for _, e in temporaries) + sum(int(sp.count_ops(e)) for e in reduced)
    return LoweredKernel(
        name=kernel.name,
        doc=kernel.doc,
        args=tuple(kernel.args),
        symbols=symbols,
        used=used,
        temporaries=temporaries,
        outputs=outputs,
        ops_raw=ops_raw,
        ops=ops,
        key=tuple(kernel.key),
    )


def _size(dims: tuple[int, ...]) -> int:
    size = 1
    for n in dims:
        size *= n
    return size


# --- the call split of a batch kernel -------------------------------------------------------------
#
# A batch back end may evaluate a block of points in phases: (1) per point, the arguments of the
# function calls and the calls that have no block form; (2) per block, sin/cos (and the sine
# inside Sinc) and tanh of those arguments, all at once; (3) per point, the remaining arithmetic, which is
# then free of calls (a compiler can vectorise it). :func:`split_calls` says which expression goes
# to which phase, as plain data; how a phase is written is the template's business.

#: Names of the values phase 3 reads (``sin_0``, ``cos_0``, ``sinc_0``, ``tanh_0``, ``call_0``, …)
#: and of the per-block arrays a back end keeps them in (``trig_x0``, ``trig_s0``, ``trig_c0``,
#: ``trig_sinc0``, ``tanh_x0``, ``tanh_t0``, ``call_v0``).
_SPLIT_NAME = re.compile(r"^(sin|cos|sinc|tanh|call)_[0-9]+$|^(trig_[xsc]|trig_sinc|tanh_[xt]|call_v)[0-9]+$")


@dataclass(frozen=True)
class Trig:
    """One argument ``arg`` whose sine/cosine/sinc the kernel uses: the symbols standing for them
    (None where that value is not used)."""

    arg: sp.Expr
    sin: sp.Symbol | None
    cos: sp.Symbol | None
    sinc: sp.Symbol | None


@dataclass(frozen=True)
class CallSplit:
    """The phases of a batch kernel (see above). Every tuple is in definition order.

    ``pre``: the temporaries the call arguments need (original expressions, free of calls);
    ``trig``: the distinct arguments of sin, cos and Sinc; ``tanh``: each tanh (``symbol``,
    argument); ``calls``: every other call
    (``symbol``, call expression, arguments free of calls); ``temporaries`` and ``outputs``
    (per output, the row-major elements): phase 3, with each call replaced by its symbol, keeping
    only the temporaries the outputs need. ``pre_used``/``used``: which arguments phase 1 /
    phase 3 read.
    """

    pre: tuple[tuple[sp.Symbol, sp.Expr], ...]
    pre_used: tuple[bool, ...]
    trig: tuple[Trig, ...]
    tanh: tuple[tuple[sp.Symbol, sp.Expr], ...]
    calls: tuple[tuple[sp.Symbol, sp.Expr], ...]
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[sp.Expr, ...], ...]
    used: tuple[bool, ...]


def _calls_in(expr) -> list[sp.Expr]:
    """The function calls of ``expr``, outermost first, in a deterministic order."""
    found = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Function) and node not in found:
            found.append(node)
    return found


def split_calls(k: LoweredKernel) -> CallSplit | None:
    """The call split of ``k``, or None when a call's argument itself depends on a call (then a
    back end evaluates the kernel point by point, as written)."""
    definitions = dict(k.temporaries)
    order = {t: n for n, (t, _) in enumerate(k.temporaries)}

    def closure(exprs, defs=definitions) -> set[sp.Symbol]:
        """The temporaries ``exprs`` depend on, transitively, through the definitions ``defs``."""
        seen: set[sp.Symbol] = set()
        stack = [s for e in exprs for s in e.free_symbols if s in defs]
        while stack:
            t = stack.pop()
            if t not in seen:
                seen.add(t)
                stack.extend(s for s in defs[t].free_symbols if s in defs)
        return seen

    calls_in_order: list[sp.Expr] = []
    for e in [e for _, e in k.temporaries] + [e for o in k.outputs for e in o.elements]:
        for c in _calls_in(e):
            if c not in calls_in_order:
                calls_in_order.append(c)
    arguments = [c.args[0] for c in calls_in_order]
    pre_set = closure(arguments)
    for a in arguments:  # refuse nesting: no argument may reach a call
        if _calls_in(a) or any(_calls_in(definitions[t]) for t in pre_set):
            return None

    trig_args: list[sp.Expr] = []
    slots: dict[sp.Expr, dict[str, sp.Symbol]] = {}
    replace: dict[sp.Expr, sp.Symbol] = {}
    others: list[tuple[sp.Symbol, sp.Expr]] = []
    tanhs: list[tuple[sp.Symbol, sp.Expr]] = []
    for c in calls_in_order:
        kind = {sp.sin: "sin", sp.cos: "cos", Sinc: "sinc"}.get(c.func)
        if c.func == sp.tanh:
            symbol = sp.Symbol(f"tanh_{len(tanhs)}", real=True)
            tanhs.append((symbol, c.args[0]))
        elif kind is None:
            symbol = sp.Symbol(f"call_{len(others)}", real=True)
            others.append((symbol, c))
        else:
            u = c.args[0]
            if u not in slots:
                trig_args.append(u)
                slots[u] = {}
            symbol = sp.Symbol(f"{kind}_{trig_args.index(u)}", real=True)
            slots[u][kind] = symbol
        replace[c] = symbol
    trig = tuple(Trig(u, slots[u].get("sin"), slots[u].get("cos"), slots[u].get("sinc")) for u in trig_args)

    def strip(e):
        return e.xreplace(replace)

    outputs = tuple(tuple(strip(e) for e in o.elements) for o in k.outputs)
    stripped = {t: strip(e) for t, e in k.temporaries}
    flat = [e for o in outputs for e in o]
    needed = closure(flat, stripped)
    temporaries = tuple((t, stripped[t]) for t, _ in k.temporaries if t in needed)
    pre = tuple((t, definitions[t]) for t in sorted(pre_set, key=order.__getitem__))

    def reads(exprs) -> tuple[bool, ...]:
        free: set[sp.Symbol] = set()
        for e in exprs:
            free |= e.free_symbols
        return tuple(s in free for s in k.symbols)

    return CallSplit(
        pre=pre,
        pre_used=reads([e for _, e in pre] + arguments),
        trig=trig,
        tanh=tuple(tanhs),
        calls=tuple(others),
        temporaries=temporaries,
        outputs=outputs,
        used=reads([e for _, e in temporaries] + flat),
    )
