"""Complex modes, flutter onset and batched growth rates of M ẍ + C ẋ + K x = 0.

Conventions (used by every function here):

- Eigenvalues are ``s = σ + iω`` of ``(s² M + s C + K) x = 0``, in rad/s. ``σ = Re s`` is the
  growth rate (1/s; positive means the mode grows, ``e^{st}``), ``ω = Im s`` the circular
  frequency (rad/s; Hz = ω/2π). The damping ratio is ``ζ = −σ/|ω|`` (negative: unstable).
- Undamped systems (``C is None``): with ``λ = ω²`` the generalised eigenvalues of ``K x = λ M x``
  the eigenvalues are ``s = ±i√λ``. Real ``λ > 0``: stable, ``s = ±iω``. Complex ``λ``: flutter
  (binary flutter — squeal), ``σ = |Im √λ|``. Real ``λ < 0``: divergence, ``σ = √(−λ)``, ω = 0.
- Matrices are NumPy arrays of shape ``(..., n, n)``; leading axes are batch axes and broadcast.
  M must be invertible; K, C may be non-symmetric (friction is circulatory).

Functions:

- :func:`complex_modes` — eigenvalues and displacement mode shapes, batched.
- :func:`flutter_onset` — the first p ≥ 0 at which ``K0 + p K1`` has a growing mode;
  :func:`flutter_onsets` — every onset, as :class:`Onsets` (a list that also carries the scan's
  eigen-solves and the intervals it left unresolved when its budget ran out).
- :func:`growth_rates` — the largest growth rate per point, fast for undamped 4×4 sweeps.
- :func:`damping_ratio`, :func:`component_damping`, :func:`block_damping` — small helpers.

- :mod:`~brakegen.stability.solvers` — the onset solvers behind one protocol, by name:
  ``solvers.get("tracking")`` (flutter_onsets) and ``solvers.get("dense")`` (the check).

Modules: ``modes`` (complex modes, damping), ``growth`` (batched growth rates), ``onset``
(flutter onset), ``dense`` (the brute-force scan), ``solvers`` (the protocol), ``band`` (what
"growing" means), ``_inputs`` (shared input checks). Only NumPy and SciPy (SciPy imported inside
functions that need it).
"""

from brakegen.stability.growth import SIGMA_TOL, SPLIT_TOL, GrowthRates, growth_rates
from brakegen.stability.modes import ComplexModes, block_damping, complex_modes, component_damping, damping_ratio
from brakegen.stability.onset import Onset, Onsets, flutter_onset, flutter_onsets

__all__ = [
    "ComplexModes",
    "complex_modes",
    "damping_ratio",
    "component_damping",
    "block_damping",
    "Onset",
    "Onsets",
    "flutter_onset",
    "flutter_onsets",
    "GrowthRates",
    "growth_rates",
    "SIGMA_TOL",
    "SPLIT_TOL",
]
