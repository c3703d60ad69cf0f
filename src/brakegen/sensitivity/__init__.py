"""Sensitivities: which parameter change moves the onsets and the frequencies, and by how much.

- :mod:`~brakegen.sensitivity.eigen`: derivatives of eigenvalues (right and left eigenvectors;
  NaN at a coalescence, where none exists), of μ = 0 frequencies, and of onsets (implicit
  function theorem: on Re s = 0 for a damped crossing, on the pair's discriminant for an
  undamped coalescence) — matrices in, nothing brake-specific;
- :mod:`~brakegen.sensitivity.paper`: the paper model's provider — per drum order M, K0, K1, C
  and their exact derivatives by parameter keys, from the generated derivative kernels
  ``derivatives_<field>_<family>`` and the chain rule (λ1, λ3 by implicit differentiation of
  the characteristic equation, :mod:`~brakegen.sensitivity.lambdas`);
- :mod:`~brakegen.sensitivity.onsets`: per onset, dμ_c/dp, df/dp and (p/μ_c)·dμ_c/dp per key,
  ranked (``brakegen sensitivity``);
- :mod:`~brakegen.sensitivity.fit`: model updating to measured μ = 0 frequencies
  (``brakegen fit``).

Keys are those of parameter files and sweep axes (``lining.E``, ``leading.arc``, ``shoe.E``…),
derivatives per unit of the key as written in the file (per degree for angles).
"""

from brakegen.sensitivity.onsets import OnsetSensitivity, ParameterSensitivity, default_keys, onset_sensitivities

__all__ = ["OnsetSensitivity", "ParameterSensitivity", "default_keys", "onset_sensitivities"]
