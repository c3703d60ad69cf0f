"""The analyses the commands and the report share: natural modes, flutter onset, mode coupling.

Each function takes a :class:`~brakegen.params.Brake` and returns plain records (dataclasses of
floats and small arrays); formatting is the commands' business. Frequencies in Hz, growth
rates σ in 1/s (an eigenvalue is s = σ + iω; σ > 0 grows: squeal), friction μ signed by the
drum rotation (``model.rotation = "reverse"`` is μ → −μ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brakegen import drum, shoe
from brakegen.assembly import COMPONENTS, OrderModel, assemble, energy_shares
from brakegen.params import Brake

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Mode:
    """One coupled (complex) mode at a given μ: eigenvalue s = σ + iω (rad/s), energy shares.

    ``damping_ratio`` ζ = −σ/|s| and ``effective_damping`` −2σ/ω are the two conventions of
    complex eigenvalue analysis (CEA): ζ is the classical ratio of a decaying oscillator
    (e^{−ζ|s|t}); the "effective damping" −2σ/ω is what CEA tools print (≈ 2ζ for light damping;
    negative: the mode grows — squeal). ``unstable`` is σ above the stated band of
    :mod:`brakegen.stability.band` (σ > 5e-8·max(|s|, 1e-2·``spectrum_scale``)), not σ > 0:
    round-off is not squeal; ``spectrum_scale`` (rad/s) is the largest |s| of the spectrum the
    mode belongs to — the floor every other verdict (onsets, sweeps, studies) applies — or 0 for
    a mode taken alone.
    """

    s: complex
    shares: dict[str, float]  # kinetic-energy share per component: trailing, leading, drum
    shape: np.ndarray  # (4,) complex displacement vector in X = [q_ss, q_sp, q_d1, q_d2]
    spectrum_scale: float = 0.0

    @property
    def frequency_hz(self) -> float:
        return self.s.imag / TWO_PI

    @property
    def growth_rate(self) -> float:
        """σ = Re s, 1/s (positive grows)."""
        return self.s.real

    @property
    def damping_ratio(self) -> float | None:
        """ζ = −σ/|s| (dimensionless; None for s = 0)."""
        return -self.s.real / abs(self.s) + 0.0 if self.s != 0 else None  # + 0.0: no −0

    @property
    def effective_damping(self) -> float | None:
        """−2σ/ω, the CEA convention (None for a real eigenvalue, ω = 0)."""
        return -2.0 * self.s.real / self.s.imag + 0.0 if self.s.imag != 0 else None

    @property
    def unstable(self) -> bool:
        from brakegen.stability.band import growing

        return bool(growing(np.array([self.s]), self.spectrum_scale or abs(self.s))[0])

    @property
    def dominant(self) -> str:
        return max(self.shares, key=self.shares.get)


@dataclass(frozen=True)
class OrderModes:
    S: int
    bare_ring_hz: float
    modes: list[Mode]  # ascending frequency


def modes_at(model: OrderModel, mu: float) -> list[Mode]:
    """The four modes of one drum order at signed friction μ (ω ≥ 0 half of the spectrum)."""
    from brakegen.stability import complex_modes

    modes = complex_modes(model.M, model.stiffness(mu), model.C)  # upper half, ω ascending
    shares = energy_shares(model.M, modes.shapes)
    scale = float(np.max(np.abs(modes.s), initial=0.0))
    return [
        Mode(
            complex(modes.s[j]),
            {name: float(shares[c, j]) for c, name in enumerate(COMPONENTS)},
            modes.shapes[:, j],
            scale,
        )
        for j in range(modes.s.shape[-1])
    ]


def operating_modes(brake: Brake, backend: str = "numpy") -> list[OrderModes]:
    """The complex modes at the configured (signed) friction, per drum order — the table a
    complex eigenvalue analysis prints: f, σ, ζ, effective damping and content of every mode."""
    mu = brake.model.signed_friction
    d = brake.drum
    out = []
    for model in assemble(brake, backend=backend):
        ring = float(drum.ring_frequencies(d.E, d.rho, d.radius, d.area, d.inertia, [model.S])[0])
        out.append(OrderModes(model.S, ring, modes_at(model, mu)))
    return out


def content(mode: Mode, S: int) -> str:
    """What a mode is made of, from its kinetic-energy shares (for legends and tables).

    "drum S=<S>" when the drum holds at least half the energy; otherwise the shoes: "leading
    shoe" or "trailing shoe" when one holds over three times the other's share, else "shoes in
    phase" / "shoes in antiphase" by the relative sign of the two shoe coordinates (q_ss, q_sp
    of the same sign: in phase).
    """
    shares = mode.shares
    if shares["drum"] >= 0.5:
        return f"drum S={S}"
    lead, trail = shares["leading"], shares["trailing"]
    if lead > 3.0 * trail:
        return "leading shoe"
    if trail > 3.0 * lead:
        return "trailing shoe"
    q_ss, q_sp = mode.shape[0], mode.shape[1]
    return "shoes in phase" if (q_ss * np.conj(q_sp)).real >= 0 else "shoes in antiphase"


def mode_labels(order: "OrderModes") -> list[str]:
    """Legend names of one order's modes at μ = 0, ascending in frequency: content and frequency."""
    return [f"{content(m, order.S)}, {m.frequency_hz:.0f} Hz" for m in order.modes]


def natural_modes(brake: Brake, backend: str = "numpy") -> list[OrderModes]:
    """μ = 0 modes per drum order, with the bare-ring frequency of that order beside them."""
    d = brake.drum
    result = []
    for model in assemble(brake, backend=backend):
        ring = float(drum.ring_frequencies(d.E, d.rho, d.radius, d.area, d.inertia, [model.S])[0])
        result.append(OrderModes(model.S, ring, modes_at(model, 0.0)))
    return result


def shoe_frequencies(brake: Brake) -> dict[str, float]:
    """Each free shoe's own natural frequency (Hz) for the model's mode (SPEC §2: ω = K α²)."""
    out = {}
    for name in ("leading", "trailing"):
        part = getattr(brake, name)
        lam1, lam3 = shoe.characteristic_values(part.arc_rad, brake.model.order,
                                                family=brake.model.family, method=brake.model.method)
        out[name] = float(shoe.natural_frequency_hz(lam1, lam3, part.E, part.rho, part.area,
                                                    part.inertia, part.radius))
    return out


@dataclass(frozen=True)
class Onset:
    """Flutter onset of one drum order (``mu_critical`` None: stable up to ``mu_max``).

    ``mu_critical`` is |μ| in the direction of the configured signed friction; ``frequency_hz``
    the frequency of the mode that starts to grow there. ``growth_rate`` is the largest σ at the
    configured μ (1/s) and ``unstable`` whether that mode grows beyond the stated band
    (:mod:`brakegen.stability.band`).
    """

    S: int
    mu_critical: float | None
    frequency_hz: float | None
    merging: tuple[str, str] | None  # the two μ = 0 modes that merge, described
    growth_rate: float  # largest σ at the configured μ, 1/s
    growth_frequency_hz: float | None  # frequency of that eigenvalue, Hz (None: σ = 0, all tie)
    mu_max: float
    unstable: bool = False  # at the configured μ, beyond the band
    evaluations: int = 0  # eigen-solves of the order's onset scan
    unresolved: int = 0  # intervals it accepted only because its budget (max_evals) ran out
    max_evals: int | None = None  # that budget


def _describe(modes: list[Mode], index: int) -> str:
    m = modes[index]
    return f"mode {index + 1} ({m.frequency_hz:.1f} Hz, {m.dominant})"


def critical_friction(brake: Brake, mu_max: float = 2.0, backend: str = "numpy",
                      max_evals: int | None = None) -> list[Onset]:
    """μ_c per drum order: the first |μ| ≥ 0 (in the direction of the configured signed
    friction, :attr:`~brakegen.params.Model.friction_direction`) where one mode grows — with
    the scan's eigen-solves and the intervals it left unresolved at its budget ``max_evals``
    (None: the scan's default, :data:`~brakegen.stability.onset.MAX_EVALS_FIRST`)."""
    from brakegen.stability import solvers

    sign = brake.model.friction_direction
    mu = brake.model.signed_friction
    result = []
    solver = solvers.get("tracking", max_evals=max_evals)
    for model in assemble(brake, backend=backend):
        scan = solver.onsets(model.M, model.lining_stiffness, sign * model.friction_stiffness, model.C,
                             p_max=mu_max, first_only=True)
        onset = scan[0] if scan else None
        base = modes_at(model, 0.0)
        if onset is None:
            mu_c = freq = merging = None
        else:
            mu_c, freq = float(onset.p), float(onset.frequency_hz)
            merging = tuple(_describe(base, i) for i in onset.modes) if onset.modes is not None else None
        # the operating point: the mode with the largest σ, and whether it grows beyond the band
        top = max(modes_at(model, mu), key=lambda m: m.growth_rate)
        f_sigma = abs(top.frequency_hz) if top.growth_rate != 0 else None  # σ = 0: all modes tie
        result.append(Onset(model.S, mu_c, freq, merging, float(top.growth_rate), f_sigma, mu_max,
                            top.unstable, scan.evaluations, scan.unresolved, scan.max_evals))
    return result


@dataclass(frozen=True)
class Coupling:
    """Mode-coupling diagram data of one drum order: branches against μ."""

    S: int
    mu: np.ndarray  # (n,) signed friction as configured (|μ| grows with the rotation's sign)
    frequency_hz: np.ndarray  # (n, 4) ascending per μ
    growth_rate: np.ndarray  # (n, 4) σ of the same eigenvalues, 1/s


def mode_coupling(brake: Brake, mu, orders=None, backend: str = "numpy") -> list[Coupling]:
    """Frequencies and growth rates of all branches at the friction values ``mu``, per drum order.

    ``mu`` (1-D) is the friction coefficient as configured: the drum rotation applies its sign
    (``model.rotation = "reverse"`` evaluates −μ), as everywhere else.
    """
    from brakegen.stability import complex_modes

    sign = brake.model.rotation_sign
    mus = np.asarray(mu, dtype=float)
    out = []
    for model in assemble(brake, orders, backend=backend):
        K = model.K[None] - model.L * (model.A[None] + sign * mus[:, None, None] * model.B[None])
        M = np.broadcast_to(model.M, K.shape)
        C = None if model.C is None else np.broadcast_to(model.C, K.shape)
        modes = complex_modes(M, K, C)  # the ω ≥ 0 half, ascending in ω
        out.append(Coupling(model.S, mus, modes.frequency_hz, modes.sigma))
    return out
