"""Code generation: the lower, emit and write stages (DESIGN.md).

Imported by ``make regenerate`` and the test-suite only; the runtime never imports SymPy.
"""
