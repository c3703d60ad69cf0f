"""Assembly: the matrices of eq. 11 for each drum order, from a :class:`~brakegen.params.Brake`.

Coordinates X = [q_ss, q_sp, q_d1, q_d2] (trailing shoe, leading shoe, drum doublet). For a
drum order S the generated kernels give M, K (component modes: diagonal) and the lining and
friction shape matrices A, B (without the lining stiffness L and without μ). The equations of
motion are

    M Ẍ + C Ẋ + (K − L·A − μ·L·B) X = 0,

with C from the modal damping ratios of the component modes (drum, each shoe). Reversing the
drum rotation is μ → −μ (SPEC §1); :func:`friction_stiffness` applies it.

Per-S decoupling is the paper's approximation (SPEC §5): each drum order is its own 4-DOF model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brakegen import kernels, shoe
from brakegen.errors import InputError
from brakegen.params import Brake

#: Index of each component in X, and the names used in reports.
COMPONENTS = ("trailing", "leading", "drum")
DOF_COMPONENT = (0, 1, 2, 2)


@dataclass(frozen=True)
class OrderModel:
    """The 4-DOF model of one drum order S.

    The coordinates are displacement amplitudes (m) of dimensionless shapes (the shoes' shapes
    are normalised to O(1) on the arc, SPEC §2), so ``M`` is in kg, ``K`` in N/m, ``A`` and ``B``
    (integrals over the arcs, in radians) are dimensionless, ``L`` is the lining stiffness per
    radian of arc (N/m per rad; L·A is in N/m) and ``C`` (damping) in N·s/m.
    """

    S: int
    M: np.ndarray
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    L: float
    C: np.ndarray | None

    def stiffness(self, mu: float = 0.0) -> np.ndarray:
        """Effective stiffness K − L·A − μ·L·B at signed friction μ."""
        return self.K - self.L * self.A - mu * self.L * self.B

    @property
    def lining_stiffness(self) -> np.ndarray:
        """K0 = K − L·A: the μ = 0 stiffness, the base of the onset search."""
        return self.K - self.L * self.A

    @property
    def friction_stiffness(self) -> np.ndarray:
        """K1 = −L·B: d(stiffness)/dμ."""
        return -self.L * self.B


def characteristic_values(brake: Brake) -> dict[str, tuple[float, float]]:
    """(λ1, λ3) of each shoe for the model's family, order and method."""
    model = brake.model
    return {
        name: tuple(
            float(v)
            for v in shoe.characteristic_values(
                getattr(brake, name).arc_rad, model.order, family=model.family, method=model.method
            )
        )
        for name in ("trailing", "leading")
    }


def kernel_args(brake: Brake, S: int, lams: dict[str, tuple[float, float]] | None = None) -> dict[str, float]:
    """The 24 kernel inputs (contract order) for drum order S."""
    lams = characteristic_values(brake) if lams is None else lams
    drum = brake.drum
    args = {
        "S": float(S),
        "drum_E": drum.E,
        "drum_rho": drum.rho,
        "drum_area": drum.area,
        "drum_inertia": drum.inertia,
        "drum_radius": drum.radius,
    }
    for prefix, name in (("ss", "trailing"), ("sp", "leading")):
        part = getattr(brake, name)
        lam1, lam3 = lams[name]
        args.update(
            {
                f"{prefix}_E": part.E,
                f"{prefix}_rho": part.rho,
                f"{prefix}_area": part.area,
                f"{prefix}_inertia": part.inertia,
                f"{prefix}_radius": part.radius,
                f"{prefix}_half_arc": part.half_arc,
                f"{prefix}_mid": part.mid,
                f"{prefix}_lam1": lam1,
                f"{prefix}_lam3": lam3,
            }
        )
    return args


def damping_matrix(brake: Brake, M: np.ndarray, K: np.ndarray) -> np.ndarray | None:
    """C from the modal damping ratios of the component modes; None when all ratios are 0."""
    from brakegen.stability import component_damping

    damping = brake.model.damping
    ratios = np.array([damping.trailing, damping.leading, damping.drum, damping.drum], dtype=float)
    if not np.any(ratios):
        return None
    return component_damping(M, K, ratios)


def assemble(brake: Brake, orders=None, backend: str = "numpy") -> list[OrderModel]:
    """One :class:`OrderModel` per drum order (default: the model's ``drum_orders``)."""
    orders = list(brake.model.drum_orders if orders is None else orders)
    lams = characteristic_values(brake)
    rows = [kernel_args(brake, S, lams) for S in orders]
    stacked = {name: np.array([row[name] for row in rows]) for name in rows[0]}
    M, K, A, B = kernels.matrices(brake.model.field, brake.model.family, stacked, backend=backend)
    _check_matrices(brake, orders, M, K, A, B)
    L = brake.lining.stiffness
    return [
        OrderModel(int(S), M[i], K[i], A[i], B[i], L, damping_matrix(brake, M[i], K[i]))
        for i, S in enumerate(orders)
    ]


#: Largest ratio of component masses (the diagonal of M) a model may have: the eigen-solvers
#: treat M as singular beyond ~1e14 (stability.flutter_onset's condition limit).
MAX_MASS_RATIO = 1e12


def _check_matrices(brake: Brake, orders, M, K, A, B) -> None:
    """Refuse, naming the parameter keys, a brake whose values are each within the validation
    limits but together give non-finite or numerically singular matrices — so the library below
    never reports an internal matrix ("M", "K0") for what is a parameter problem."""
    where = f"{brake.source}: " if brake.source else ""
    for name, X in (("mass", M), ("stiffness", K), ("lining", A), ("friction", B)):
        if not np.all(np.isfinite(X)):
            raise InputError(
                f"{where}the {name} matrix overflows for these values: the magnitudes of drum.*, "
                f"shoe.*, leading.*, trailing.* and lining.* are too far apart for double precision"
            )
    masses = np.abs(np.diagonal(M, axis1=-2, axis2=-1))
    for i, S in enumerate(orders):
        lo, hi = float(masses[i].min()), float(masses[i].max())
        if not lo > 0 or hi / lo > MAX_MASS_RATIO:
            shown = ", ".join(f"{n} {m:.3g}" for n, m in zip(("trailing", "leading", "drum"), masses[i][:3]))
            raise InputError(
                f"{where}drum order {S}: the modal masses ({shown}) differ by more than a factor "
                f"{MAX_MASS_RATIO:g}; check the magnitudes of drum.rho/area/radius against "
                f"shoe.rho/area/radius (or the [leading]/[trailing] overrides)"
            )


def energy_shares(M: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Share of kinetic energy per component (trailing, leading, drum) of each mode.

    ``shapes`` (..., 4, k): displacement parts of k modes (complex allowed). Returns (..., 3, k),
    columns summing to 1.
    """
    weights = np.einsum("...ii->...i", M)[..., :, None] * np.abs(shapes) ** 2
    shares = np.stack([weights[..., 0, :], weights[..., 1, :], weights[..., 2, :] + weights[..., 3, :]], axis=-2)
    return shares / shares.sum(axis=-2, keepdims=True)
