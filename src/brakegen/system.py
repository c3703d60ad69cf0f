"""The assembled brake: M q̈ + C q̇ + (K + K_sup − L·A − μ·L·B) q = 0 on a DOF layout.

:class:`System` holds the matrices of one brake (or a batch of designs along leading axes) with
the :class:`~brakegen.layout.DofLayout` that names their coordinates (SPEC §5, §10):

- ``M`` kinetic energy T = ½ q̇ᵀ M q̇ (kg, kg·m for rows of a rotation, kg·m² on its diagonal);
- ``K`` the components' own strain energy U = ½ qᵀ K q (N/m);
- ``K_sup`` the shoe supports' springs ½ qᵀ K_sup q (N/m; zeros for free shoes);
- ``A`` lining shape matrix, without L: the lining potential is −½ L qᵀ A q (A symmetric,
  negative semidefinite, in rad — an integral over the arcs);
- ``B`` friction shape matrix, without L and μ: the friction's generalised force is μ L B q
  (non-symmetric, circulatory);
- ``L`` the lining stiffness per radian of arc (N/m per rad), a float or an array of the batch
  shape; ``C`` damping (N·s/m) or None (undamped).

μ is the signed friction of the equations of motion (reversing the drum is μ → −μ, SPEC §1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brakegen.layout import DofLayout


@dataclass(frozen=True)
class System:
    """Matrices (…, n, n) of the brake on ``layout`` (module docstring for units and signs)."""

    layout: DofLayout
    M: np.ndarray
    K: np.ndarray
    K_sup: np.ndarray
    A: np.ndarray
    B: np.ndarray
    L: float | np.ndarray
    C: np.ndarray | None = None

    def __post_init__(self):
        n = self.layout.size
        for name in ("M", "K", "K_sup", "A", "B") + (("C",) if self.C is not None else ()):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim < 2 or a.shape[-2:] != (n, n):
                raise ValueError(f"System.{name} has shape {a.shape}; the layout has n = {n}")
            object.__setattr__(self, name, a)

    @property
    def n(self) -> int:
        return self.layout.size

    def _lining(self) -> np.ndarray:
        return np.asarray(self.L, dtype=float)[..., None, None]

    def stiffness(self, mu=0.0) -> np.ndarray:
        """K + K_sup − L·A − μ·L·B at signed friction μ (scalar or broadcasting with the batch)."""
        return self.K0 + np.asarray(mu, dtype=float)[..., None, None] * self.K1

    @property
    def K0(self) -> np.ndarray:
        """K + K_sup − L·A: the μ = 0 stiffness (``flutter_onset``'s K0)."""
        return self.K + self.K_sup - self._lining() * self.A

    @property
    def K1(self) -> np.ndarray:
        """−L·B: d(stiffness)/dμ (``flutter_onset``'s K1)."""
        return -self._lining() * self.B

    def permuted(self, order) -> "System":
        """The same system with its coordinates in the order ``order`` (a permutation of range(n)):
        entry (i, j) of the result is entry (order[i], order[j]) here."""
        order = np.asarray(order, dtype=int)
        take = lambda a: None if a is None else a[..., order[:, None], order[None, :]]  # noqa: E731
        return System(self.layout.reordered(order.tolist()), take(self.M), take(self.K), take(self.K_sup),
                      take(self.A), take(self.B), self.L, take(self.C))
