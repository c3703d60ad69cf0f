"""The canonical 2-DOF mode-coupling model: a mass on two inclined springs pressed on a belt.

The minimal model of friction-induced binary flutter (after Hoffmann, Fischer, Gaul & Mehl,
2002), shared by the tests, the docs and the benchmarks as the small model whose threshold is
known in closed form.

Model. A point mass m moves in the plane: x tangential (along the sliding direction), y
normal (positive into the contact). Two springs k1, k2 hold it, their axes at angles α1, α2
(radians, measured from the x axis); a contact spring k3 acts along y between the mass and the
belt, which slides in +x under the mass with friction coefficient μ. A spring of stiffness k
along the unit vector e = (cos α, sin α) stores ½ k (eᵀX)², so with X = (x, y)

    K0 = [[k11, k12], [k12, k22]],  k11 = Σ k_i cos²α_i,  k12 = Σ k_i cos α_i sin α_i,
                                    k22 = Σ k_i sin²α_i + k3        (i = 1, 2).

The normal force perturbation is N = k3 y, the friction force on the mass +μN along x (the belt
drags it), so  m ẍ + k11 x + k12 y = μ k3 y:  the friction matrix is the circulatory

    K1 = [[0, −k3], [0, 0]],   M ẍ + C ẋ + (K0 + μ K1) X = 0,   M = m I,  C = c I (equal damping).

Threshold, undamped (c = 0). det(K0 + μK1 − λ m I) = 0 with λ = ω²:

    m²λ² − m(k11 + k22) λ + k11 k22 − k12² + μ k3 k12 = 0,
    λ± = [(k11 + k22) ± √Δ] / (2m),   Δ(μ) = (k11 − k22)² + 4 k12² − 4 μ k3 k12.

Both λ are real while Δ ≥ 0 (stable, s = ±i√λ); at Δ = 0 they merge and for Δ < 0 they are a
complex pair, s = ±i√λ has a root with Re s > 0: flutter. Δ decreases with μ only if
k12 > 0 (for k12 < 0 the same happens at negative μ, i.e. reversed sliding), so

    μ_c = [(k11 − k22)² + 4 k12²] / (4 k3 k12),    ω_c = √((k11 + k22)/(2m)).

(Divergence would need det(K0 + μK1) = k11 k22 − k12² + μ k3 k12 < 0, which does not happen for
μ ≥ 0, k12 > 0 and K0 positive definite.)

Threshold with equal damping c on both DOFs. C = cI commutes with everything, so the modes are
those of the undamped problem: every λ of M⁻¹(K0 + μK1) gives s² + 2γ s + λ = 0, γ = c/(2m),
s = −γ ± √(γ² − λ). Write λ = a + ib and √(γ² − λ) = X + iY: X² − Y² = γ² − a, 2XY = −b. The
root −γ + X + iY reaches Re s = 0 when X = γ; then Y = −b/(2γ) and γ² − b²/(4γ²) = γ² − a, i.e.
b² = 4γ² a. So the pair is unstable iff |Im λ| > 2γ √(Re λ). Above μ_c(0),
Re λ = (k11 + k22)/(2m) = ω_c² and |Im λ| = √(−Δ)/(2m), so the condition is −Δ > 4 c² ω_c²:

    μ_c(c) = [(k11 − k22)² + 4 k12² + 2 c² (k11 + k22)/m] / (4 k3 k12)
           = μ_c(0) + c² ω_c² / (k3 k12),

and at onset Y = √a: the onset frequency is still ω_c (the damped pair crosses at Im s = ω_c).
Equal damping therefore only raises the threshold; unequal damping can lower it (the
destabilisation paradox) and is not covered by this closed form.

Units: SI (kg, N/m, N·s/m, rad); frequencies in rad/s unless named ``_hz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakegen.errors import InputError

__all__ = ["ToyModel", "REFERENCE"]


@dataclass(frozen=True)
class ToyModel:
    """Mass on two inclined springs with a frictional contact spring (see the module doc).

    m (kg), k1, k2, k3 (N/m), alpha1, alpha2 (rad, spring axes from the sliding direction),
    c (N·s/m, equal viscous damping on both DOFs; 0 = undamped).
    Defaults: μ_c ≈ 0.2309, ω_c = √1.3e6 ≈ 1140 rad/s (≈ 181 Hz).
    """

    m: float = 1.0
    k1: float = 1.0e6
    k2: float = 0.6e6
    k3: float = 1.0e6
    alpha1: float = math.radians(30.0)
    alpha2: float = math.radians(150.0)
    c: float = 0.0

    def __post_init__(self):
        for name in ("m", "k1", "k2", "k3", "alpha1", "alpha2", "c"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"{name}: must be a finite number")
        for name in ("m", "k3"):
            if getattr(self, name) <= 0:
                raise InputError(f"{name}: must be > 0")
        for name in ("k1", "k2", "c"):
            if getattr(self, name) < 0:
                raise InputError(f"{name}: must be >= 0")

    # stiffness entries -----------------------------------------------------------------
    @property
    def k11(self) -> float:
        return self.k1 * math.cos(self.alpha1) ** 2 + self.k2 * math.cos(self.alpha2) ** 2

    @property
    def k12(self) -> float:
        return (self.k1 * math.cos(self.alpha1) * math.sin(self.alpha1)
                + self.k2 * math.cos(self.alpha2) * math.sin(self.alpha2))

    @property
    def k22(self) -> float:
        return (self.k1 * math.sin(self.alpha1) ** 2 + self.k2 * math.sin(self.alpha2) ** 2
                + self.k3)

    # matrices --------------------------------------------------------------------------
    def matrices(self):
        """(M, K0, K1, C): 2×2 arrays; C is None when c = 0. Friction μ multiplies K1."""
        M = self.m * np.eye(2)
        K0 = np.array([[self.k11, self.k12], [self.k12, self.k22]])
        K1 = np.array([[0.0, -self.k3], [0.0, 0.0]])
        C = self.c * np.eye(2) if self.c else None
        return M, K0, K1, C

    def stiffness(self, mu):
        """K0 + μK1 for μ of any shape: array of shape μ.shape + (2, 2)."""
        _, K0, K1, _ = self.matrices()
        mu = np.asarray(mu, dtype=float)
        return K0 + mu[..., None, None] * K1

    # closed forms ----------------------------------------------------------------------
    def critical_friction(self) -> float:
        """μ_c(c) = [(k11 − k22)² + 4k12² + 2c²(k11 + k22)/m] / (4 k3 k12); inf if k12 ≤ 0."""
        if self.k12 <= 0:
            return math.inf
        return (((self.k11 - self.k22) ** 2 + 4 * self.k12 ** 2
                 + 2 * self.c ** 2 * (self.k11 + self.k22) / self.m)
                / (4 * self.k3 * self.k12))

    def onset_omega(self) -> float:
        """ω_c = √((k11 + k22)/(2m)), rad/s (the same with equal damping)."""
        return math.sqrt((self.k11 + self.k22) / (2 * self.m))

    def discriminant(self, mu):
        """Δ(μ) = (k11 − k22)² + 4k12² − 4μ k3 k12 (N²/m²); flutter (undamped) where Δ < 0."""
        mu = np.asarray(mu, dtype=float)
        return (self.k11 - self.k22) ** 2 + 4 * self.k12 ** 2 - 4 * mu * self.k3 * self.k12

    def lambdas(self, mu):
        """The two λ = ω² of M⁻¹(K0 + μK1) in closed form (complex array, shape μ.shape + (2,)),
        ordered (−√Δ, +√Δ) with the principal complex square root."""
        d = np.sqrt(np.asarray(self.discriminant(mu), dtype=complex))
        t = self.k11 + self.k22
        return np.stack([(t - d) / (2 * self.m), (t + d) / (2 * self.m)], axis=-1)

    def eigenvalues(self, mu):
        """All four s of m s² + c s + (K0 + μK1) = 0, closed form (shape μ.shape + (4,)):
        s = −γ ± √(γ² − λ) for both λ, γ = c/(2m)."""
        lam = self.lambdas(mu)
        g = self.c / (2 * self.m)
        r = np.sqrt(g * g - lam.astype(complex))
        return np.concatenate([-g + r, -g - r], axis=-1)


#: The shared default instance (undamped).
REFERENCE = ToyModel()
