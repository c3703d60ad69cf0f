"""The derive stage: SymPy derivations of brakegen's kernels and of the appendix (DESIGN.md).

Read in this order, like the paper's sections they replace:

- :mod:`derivations.symbols`   — the model's symbols and the kernels' 24 ordered arguments;
- :mod:`derivations.ring`      — the drum ring (§I–II, eqs. 1–5);
- :mod:`derivations.arc`       — the shoes, both kinematic fields and both shape families
  (§III, eqs. 6–7, 19);
- :mod:`derivations.lining`    — lining potential, normal force and friction (eqs. 8–10);
- :mod:`derivations.coupled`   — Lagrange's equations → M, K, A, B (eq. 11) and their closed forms;
- :mod:`derivations.integrals` — the antiderivative table behind the closed forms (SPEC §6);
- :mod:`derivations.appendix`  — the printed appendix, transcribed, and the comparison.

Public entry points (consumed by ``brakegen.codegen``):

- :func:`catalogs` → every :class:`~brakegen.codegen.spec.Catalog` that ``make regenerate``
  emits, one generated package each: :func:`catalog` and the Ritz model's block kernels
  (:func:`derivations.blocks.catalog`, the package ``brakegen_blocks``) and their derivatives
  (:func:`derivations.blocks.derivatives.catalog`, the package ``brakegen_block_derivatives``);
- :func:`catalog` → the paper's package ``brakegen_kernels``, its ABI version and docs, the kernels and the appendix (all
  that the generated files say about the brake comes from here, not from the code generator);
- :func:`build_kernels` → four :class:`~brakegen.codegen.spec.Kernel` objects
  ``matrices_<field>_<family>``, each with the 24 contract arguments and outputs M, K, A, B;
- :func:`build_appendix` → the :class:`~brakegen.codegen.spec.Appendix` of every entry;
- :func:`derivations.sensitivities.derivative_kernels` → four more kernels
  ``derivatives_<field>_<family>`` (values and their derivatives by every argument but S), the
  catalog's ``extra_kernels``.

Everything is deterministic: no iteration over sets or ``free_symbols``; the same objects come
out under any PYTHONHASHSEED.
"""

from __future__ import annotations

from brakegen.codegen.spec import Appendix, Catalog, Kernel, Output

from .arc import FAMILIES, FIELDS
from .coupled import MATRICES, closed_matrices
from .sensitivities import derivative_kernels
from .symbols import ARGS

__all__ = ["FIELDS", "FAMILIES", "build_kernels", "build_appendix", "catalog", "catalogs", "kernel_name"]

#: Name of the generated package (and of its C files); users import it.
PACKAGE = "brakegen_kernels"

#: Bump when the C entry points or the input/output layout change.
ABI_VERSION = 1

_TITLE = "closed-form drum-brake matrices M, K, A, B"

#: The generated files' documentation (verbatim; see brakegen.codegen.spec.Catalog).
_DOCS = {
    "numpy": """\
One function per shoe field and shape family, ``matrices_<field>_<family>(S, drum_E, …)``.
Every argument is a float or an array; all arguments broadcast together (NumPy rules) and each
output has shape ``broadcast_shape + (4, 4)``. Generalised coordinates
X = [q_ss, q_sp, q_d1, q_d2] (trailing shoe, leading shoe, drum doublet). Equations of motion:
M X'' + (K - L A - mu L B) X = 0, with L the lining stiffness per radian and mu the friction
coefficient (A and B are given without L, B without mu).""",
    "c": """\
Generalised coordinates X = [q_ss, q_sp, q_d1, q_d2] (trailing shoe, leading shoe, drum
doublet). Equations of motion: M X'' + (K - L A - mu L B) X = 0 with L the lining stiffness
per radian and mu the friction coefficient (A and B are given without L, B without mu).""",
    "appendix": """\
# Appendix, derived: the entries of M, K, A and B

Every entry of the matrices in M X'' + (K − L·A − μ·L·B) X = 0, for X = [q_ss, q_sp, q_d1, q_d2]
(trailing shoe, leading shoe, drum doublet), as the derivations in `derivations/` find it: its
integral definition, its closed form, and how it compares with the appendix printed in the paper.
A and B are given without the lining stiffness L, B without the friction coefficient μ.
`sinc(x) = sin(x)/x` (1 at x = 0) carries the resonant factor, so every form is exact at S = λ1.

The same forms, as text, LaTeX, Python and C: `brakegen appendix [ENTRY …] --format text|latex|python|c
--field paper|radial --family symmetric|antisymmetric`.""",
}

_OUTPUT_DOCS = {
    "M": "mass matrix, kg (diagonal: m_ss, m_sp, m_d, m_d)",
    "K": "stiffness matrix, N/m per unit q (diagonal: k_ss, k_sp, k_d, k_d)",
    "A": "lining coupling without the factor L, rad (L*A in N/m; symmetric, negative semidefinite)",
    "B": "friction coupling without the factors mu and L, rad (mu*L*B in N/m; not symmetric)",
}

_FIELD_DOCS = {
    "paper": "paper field (v = Phi, u = -Phi', as in the printed appendix)",
    "radial": "radial field (u = Phi, v = kappa - int_0^psi Phi, no rigid rotation)",
}


def kernel_name(field: str, family: str) -> str:
    return f"matrices_{field}_{family}"


def build_kernels() -> list[Kernel]:
    """The four kernels, in (field, family) order paper/radial × symmetric/antisymmetric."""
    out = []
    for field in FIELDS:
        for family in FAMILIES:
            mats = closed_matrices(field, family)
            doc = (
                f"M, K, A, B of M X'' + (K - L A - mu L B) X = 0 for drum order S, X = "
                f"[q_ss, q_sp, q_d1, q_d2]; {_FIELD_DOCS[field]}, {family} shoe shapes."
            )
            outputs = tuple(Output(m, _OUTPUT_DOCS[m], mats[m]) for m in MATRICES)
            key = (("field", field), ("family", family))
            out.append(Kernel(kernel_name(field, family), doc, ARGS, outputs, key=key))
    return out


def catalog() -> Catalog:
    """The package ``make regenerate`` writes: the four kernels (one interface, 24 arguments in,
    M, K, A, B out, each 4 × 4), the four derivative kernels (the same arguments; M, K, A, B and
    dM, dK, dA, dB of shape (23, 4, 4)) and the appendix of the values' entries."""
    return Catalog(
        package=PACKAGE,
        abi_version=ABI_VERSION,
        title=_TITLE,
        docs=dict(_DOCS),
        kernels=tuple(build_kernels()),
        appendix=build_appendix(),
        shared_interface=True,
        # derivatives_<field>_<family>: values and derivatives, an interface of their own
        extra_kernels=tuple(derivative_kernels()),
    )


def catalogs() -> list[Catalog]:
    """Every package ``make regenerate`` writes, in order (add a catalog here to add a package)."""
    from . import blocks
    from .blocks import derivatives

    return [catalog(), blocks.catalog(), derivatives.catalog()]


def build_appendix() -> Appendix:
    """Every entry m11 … b44 for every field and family: definition, closed form, vs print."""
    from .appendix import appendix

    return appendix()
