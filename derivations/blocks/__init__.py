"""Closed-form block integrals of the Ritz model (SPEC §10, issue 8 item 1).

- :mod:`~derivations.blocks.functions` — ``Sinc`` and the new ``Tanhc`` (resonance-safe factors);
- :mod:`~derivations.blocks.table`     — the two-frequency antiderivative table over [−h, h];
- :mod:`~derivations.blocks.fields`    — u, v of every coordinate type on an arc, symbolic;
- :mod:`~derivations.blocks.kinds`     — one derivation per block kind (arc, circle, end);
- :mod:`~derivations.blocks.numeric`   — lambdify evaluators for tests (NumPy, mpmath).

Entry point: :func:`~derivations.blocks.kinds.all_kinds` (deterministic order, cached).
"""
