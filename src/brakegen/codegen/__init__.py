"""Code generation: the lower, emit and write stages (DESIGN.md), for any catalog of kernels.

The code generator knows nothing of what it emits. Its input is a list of
:class:`~brakegen.codegen.spec.Catalog` objects, returned by ``derivations.catalogs()``, each one
generated package (one manifest covers them all):

- ``package``, ``abi_version``, ``title`` and ``docs`` (verbatim text for the NumPy module's
  docstring, the C header's comment and the appendix's introduction) — every word the generated
  files say about the model comes from here;
- ``kernels``: :class:`~brakegen.codegen.spec.Kernel` objects, each with its own ordered
  :class:`~brakegen.codegen.spec.Arg` list and its own named
  :class:`~brakegen.codegen.spec.Output` arrays of any shape (``Output("v", doc, expr,
  shape=(3,))``; ``shape=()`` a scalar; a matrix's own shape by default), and optionally a ``key`` under which the
  generated registry ``KERNELS`` lists it (default: its name);
- ``appendix``: the :class:`~brakegen.codegen.spec.Appendix` of closed forms, grouped by the
  levels it declares, or None (at most one catalog writes ``appendix.md``);
- ``shared_interface``: when every kernel takes the same arguments and writes the same outputs,
  the files also export that one interface at package level (``ARGUMENTS``, ``UNITS``,
  ``OUTPUTS``; ``<PACKAGE>_N_INPUTS``, ``BRAKEGEN_IN_<ARG>``, ``BRAKEGEN_OUT_<OUTPUT>``) and a
  kernel that differs is refused. Otherwise each kernel exports its own (``SIGNATURES[name]``;
  ``BRAKEGEN_<KERNEL>_N_INPUTS``, ``_N_OUTPUTS``, ``_IN_<ARG>``, ``_OUT_<OUTPUT>``).

Every kernel becomes a NumPy function (arguments broadcast; each output ``broadcast_shape +
its shape``) and two C entry points, ``brakegen_<kernel>(in, out)`` and
``brakegen_<kernel>_batch(n, in, out)``: ``in`` row-major n × n_inputs, ``out`` row-major
n × Σ output sizes, the outputs one after the other, each row-major.

Imported by ``make regenerate`` and the test-suite only; the runtime never imports SymPy.
"""
