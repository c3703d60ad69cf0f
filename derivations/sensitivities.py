"""Derivative kernels: M, K, A, B and their derivatives by every kernel argument but S.

For each field and family, ``derivatives_<field>_<family>`` takes the 24 arguments of
``matrices_<field>_<family>`` (:data:`derivations.symbols.ARGS`) and returns

- ``M, K, A, B`` — the same values as the value kernel (4 × 4 each), and
- ``dM, dK, dA, dB`` — shape (23, 4, 4): ``dM[k] = ∂M/∂ARGS[k + 1]`` for the 23 arguments
  after ``S`` (:data:`WRT`), in the same order and units (per unit of the argument: per Pa, per
  m, per radian, per unit λ).

S is an integer (the drum order) and has no derivative. λ1 and λ3 are arguments here, like the
rest: how they move with the arc (implicit differentiation of the characteristic equations)
is the runtime's chain rule (:mod:`brakegen.sensitivity`).

The derivatives are SymPy's of the closed forms of :func:`derivations.coupled.closed_matrices`,
with one joint CSE per kernel over values and derivatives (the derivatives reuse the values'
sin, cos, tanh and Sinc; without SymPy's pre-optimisations, ``Kernel.cse = "none"``). ``Sinc``
differentiates to :class:`~brakegen.codegen.spec.DSinc` (``d/dx sinc``, 0 at 0), printed as a helper that is exact at the coincidence S = λ1, like the
values.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from brakegen.codegen.spec import Kernel, Output

from .arc import FAMILIES, FIELDS
from .coupled import MATRICES, closed_matrices
from .symbols import ARGS

__all__ = ["WRT", "derivative_kernels", "derivative_kernel_name"]

#: The arguments the derivatives are taken by: every kernel argument but S, in contract order.
WRT = tuple(a for a in ARGS if a.name != "S")

_DOCS = {
    "M": "mass matrix, kg (as matrices_<field>_<family>)",
    "K": "stiffness matrix, N/m per unit q (as matrices_<field>_<family>)",
    "A": "lining coupling without L, rad (as matrices_<field>_<family>)",
    "B": "friction coupling without mu and L, rad (as matrices_<field>_<family>)",
}


def derivative_kernel_name(field: str, family: str) -> str:
    return f"derivatives_{field}_{family}"


@lru_cache(maxsize=None)
def derivative_matrices(field: str, family: str) -> dict[str, tuple[sp.Matrix, ...]]:
    """{"M", …, "B"} → one 4 × 4 matrix of derivatives per argument of :data:`WRT`."""
    mats = closed_matrices(field, family)
    return {m: tuple(mats[m].diff(a.symbol) for a in WRT) for m in MATRICES}


def derivative_kernels() -> list[Kernel]:
    """The four derivative kernels, in (field, family) order paper/radial × symmetric/antisymmetric."""
    wrt = ", ".join(a.name for a in WRT)
    out = []
    for field in FIELDS:
        for family in FAMILIES:
            mats = closed_matrices(field, family)
            ders = derivative_matrices(field, family)
            outputs = [Output(m, _DOCS[m], mats[m]) for m in MATRICES]
            for m in MATRICES:
                flat = sp.Matrix([e for d in ders[m] for e in d])
                doc = f"d{m}[k] = d{m}/d(argument k+1), k = 0..{len(WRT) - 1} (every argument after S, in order)"
                outputs.append(Output(f"d{m}", doc, flat, shape=(len(WRT), 4, 4)))
            doc = (
                f"M, K, A, B of {field} field, {family} shoe shapes (the values of matrices_{field}_{family}) "
                f"and their derivatives by each argument but S ({wrt}), in the arguments' units."
            )
            # no CSE pre-optimisation (Kernel.cse): a third of the lowering time of these 4 × 368
            # derivative elements (~8 s of make regenerate), for ~50 % more operations (about
            # 2 200 instead of 1 500 per point) in kernels that cost microseconds per brake
            out.append(Kernel(derivative_kernel_name(field, family), doc, ARGS, tuple(outputs), cse="none"))
    return out
