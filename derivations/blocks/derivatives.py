"""Derivative kernels of the block kinds: every output and its partial derivatives (issue 9 item 1).

For each kind of :func:`~derivations.blocks.kinds.all_kinds`, the kernel ``derivatives_<kind>``
takes the kind's own arguments (the same public names, units and order as the value kernel of
``brakegen_blocks``) and returns

- the kind's outputs (``M``, ``K``, ``A``, ``B``, ``u_start``, …), the same values, and
- for each output ``o`` and each real argument ``a`` of :func:`wrt`, ``d<o>__<a>`` = ∂o/∂a
  (per unit of the argument: per m, per rad, per Pa, per unit λ, …), taken by the code
  generator's lower stage (:attr:`brakegen.codegen.spec.Kernel.derivatives`).

The arguments held fixed are the integers: the drum orders ``S``, ``S_i``, ``S_j``, ``order``
and the atom ``frequency``. Everything else is differentiated, as an independent argument: the
radii, offsets, material values, half arc and middle, the shoe slots' λ1, λ3 and shape
coefficient c, the drum slots' amplitudes X, Y and the moment kinds' shared sin/cos/tanh values.
How λ1, λ3, c move with the arc (implicit differentiation of the characteristic equation) and
how the shared values move with their λ and the arc is the caller's chain rule
(:mod:`brakegen.ritz_tangents`); so the kernels stay the closed forms' own derivatives.

The derivatives are those of the same closed forms, taken by the lower stage on the kernel's CSE'd
value program (forward mode; ``Kernel.derivatives``): one program per kernel for values and
derivatives (the derivatives reuse the values' sin, cos, tanh, Sinc and Tanhc).
``Sinc`` differentiates to :class:`~brakegen.codegen.spec.DSinc` and ``Tanhc`` to
:class:`~brakegen.codegen.spec.DTanhc`, both printed as helpers that are exact at 0 (series
below a threshold, quotient above): the derivatives stay finite and accurate at the
coincidences the values are safe at (i = j, equal λ's, λ1 = S, S = S′). No form divides by
a − b; the only denominators are those of the values (a + b, a² + b², λ, R, 1/tanh of the
antisymmetric normaliser), squared.

The generated kernels are the package ``brakegen_block_derivatives`` (:func:`catalog`).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from brakegen.codegen.spec import Catalog, Kernel, Output

#: Name of the generated package of derivative kernels (and of its C files).
PACKAGE = "brakegen_block_derivatives"

#: Bump when a kernel's arguments or outputs change.
ABI_VERSION = 1

#: Symbol names of the integer arguments, which have no derivative.
INTEGER_ARGUMENTS = frozenset({"S", "S_i", "S_j", "order", "freq"})

_TITLE = "derivatives of the closed-form block kernels of the whole-brake Ritz model"

_DOCS = {
    "numpy": """\
One function per block kind of the Ritz model, derivatives_<kind>(<the kind's arguments>),
returning the kind's outputs (the values of brakegen_blocks.<kind>) and, for each output o and
each real argument a (every argument but the integers S, S_i, S_j, order, frequency),
d<o>__<a> = the partial derivative of o by a, per unit of a. Each output is a scalar per point:
all arguments broadcast together. SIGNATURES lists every function's arguments, outputs and
structurally zero outputs. brakegen.ritz_tangents assembles the
derivatives of the Ritz matrices along a design direction from them (chain rule through
lambda1, lambda3, c of the arc).""",
    "c": """\
One kernel per block kind of the Ritz model, brakegen_derivatives_<kind>: the kind's outputs and
d<o>__<a>, the partial derivative of each output o by each real argument a (all but the integer
orders and frequencies), one double per point.""",
    "appendix": "",
}


def wrt(args) -> tuple[sp.Symbol, ...]:
    """The arguments a kind's outputs are differentiated by: all but the integers, in order."""
    return tuple(a for a in args if a.name not in INTEGER_ARGUMENTS)


def kernel_name(kind: str) -> str:
    return f"derivatives_{kind}"


@lru_cache(maxsize=None)
def kernels() -> tuple[Kernel, ...]:
    """One derivative kernel per kind, in the order of :func:`~derivations.blocks.kinds.all_kinds`."""
    from . import _OUTPUT_DOCS, _arg
    from .fields import ARC
    from .kinds import all_kinds

    out = []
    for k in all_kinds():
        declared = k.args or (ARC.h,)
        args = tuple(_arg(s) for s in declared)
        outputs = tuple(Output(n, _OUTPUT_DOCS[n], sp.Matrix([e]), shape=()) for n, e in k.outputs)
        by = wrt(declared)
        names = ", ".join(a.name for a, s in zip(args, declared) if s in by)
        doc = f"{k.doc}: the outputs and their derivatives by {names}."
        # the derivatives are taken at lowering (Kernel.derivatives: in the pipeline's worker
        # processes); no CSE pre-optimisation: a third of the lowering time, ~15 % more operations
        out.append(Kernel(kernel_name(k.name), doc, args, outputs, cse="none", derivatives=by))
    return tuple(out)


def catalog() -> Catalog:
    """The package ``brakegen_block_derivatives``: one kernel per block kind, no appendix."""
    return Catalog(
        package=PACKAGE,
        abi_version=ABI_VERSION,
        title=_TITLE,
        docs=dict(_DOCS),
        kernels=kernels(),
        appendix=None,
        shared_interface=False,
    )
