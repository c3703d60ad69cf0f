"""An independent in-plane finite-element model of a drum brake (written from SPEC.md §1, §5, §10).

It shares no code with the Ritz model or the paper's kernels: it is their yardstick.

Components (all concentric with the drum centre; polar components, SPEC §1):

- **drum**: a closed ring of ``n_drum`` curved-beam elements (:mod:`.fe_elements`: exact static
  shape functions, translational consistent mass, no rotary inertia — SPEC's energies omit it),
  neutral radius ``brake.drum.radius``, extensible (its true E·A). Nodes at drum angles
  φ_j = 2πj/n_drum. **Hub**: the ring's three rigid-body motions (x and y translation, rotation
  about the centre) are removed by constraints: the admissible drum motions are those
  mass-orthogonal to the three rigid-body vectors r (rᵀ M_drum q = 0 — the drum's centre of mass
  and mean rotation are held), realised as q = T q_r with T an orthonormal null-space basis of
  those three constraint rows (Householder QR; SPEC §10: "keep the mass-orthogonal complement").
- **shoes**: each an arc of ``n_shoe`` elements from ``start`` to ``start + arc`` (drum angles),
  free-free (all three rigid-body motions kept) unless ``supports`` say otherwise, neutral
  radius, E, ρ, A, I of that shoe. Inextensible: by default exactly (``shoe_ea_factor =
  math.inf``: the elements' shape functions are the inextensional arc's static solutions,
  u = −∂v/∂ψ in every element, no membrane energy); a finite factor scales E·A instead
  (the difference falls as 1/factor: E·A × 1e4 agrees with ∞ to 2e-6 in the reference
  brake's frequencies below 10 kHz).
- **supports** (SPEC §10, optional per shoe end): point springs to ground on the neutral-axis
  radial (k_r) and tangential (k_t) displacement of the end node: ½k_r u² + ½k_t v².
- **lining** (SPEC §5): Winkler layer over each shoe's arc, R = L (u_shoe − u_drum) per radian
  at the same drum angle, potential V = (L/2) ∫ (u_s − u_d)² dφ, both displacements from their
  own elements' shape functions (consistent interpolation; the meshes need not coincide: the
  integral is split at every node of either mesh and done by Gauss–Legendre quadrature).
- **friction** (SPEC §1, §10): F = μR per radian on the drum along +v and on the shoe along −v
  (forward rotation; the matrices are built for it, and the brake's direction — reverse is
  μ → −μ, ``brake.model.friction_direction`` — is kept as :attr:`FEModel.direction`, the sign
  in which :func:`onsets` and :func:`damped_onsets` search by default); δW = ∫ μR (δv_d^c − δv_s^c) dφ with the tangential displacement at the
  contact surface v^c = v + (e/R)(v − ∂u/∂φ) (``friction_at="surface"``; e = r_c − R, positive
  for the shoe, negative for the drum) or at the neutral axis v^c = v (``"neutral"``).

Equations of motion (SPEC §5 form), in the constrained coordinates q_r:

    M q̈ + (K − L·A − μ·L·B) q = 0,   K including the supports,
    A = −∫ (N_us − N_ud)ᵀ (N_us − N_ud) dφ         (symmetric, negative semidefinite; NOT × L)
    B =  ∫ (N_vd^c − N_vs^c)ᵀ (N_us − N_ud) dφ      (non-symmetric; NOT × L)

(N_x: the row of shape-function values giving the field x at drum angle φ), so that the paper's
4 × 4 entries follow: b13 = ∫ sin Sφ Ψ (shoe row, drum column) and A ≤ 0. Use
``brakegen.stability`` with K0 = K − L·A, K1 = −L·B (:meth:`FEModel.K0`, :meth:`FEModel.K1`).

Node DOFs (u, v, β) per node, u outward (m), v counter-clockwise (m), β = (v − ∂u/∂φ)/R the
counter-clockwise section rotation (rad). Full DOF vector: drum nodes, then leading, then
trailing (``FEModel.slices``); the constrained coordinates are q_full = T q.

SI units throughout, angles in radians in the API.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from brakegen.reference.fe_elements import MAX_HALF_ANGLE, ArcElement, arc_element

__all__ = ["FEModel", "model", "natural_frequencies_hz", "modal_basis", "free_rotations", "onsets", "scan_onsets", "Onset",
           "component_damping", "damped_onsets",
           "mode_content", "DEFAULT_DRUM_ELEMENTS"]

#: Default drum mesh: 3° elements (doubling it changes the reference brake's frequencies below
#: 10 kHz by < 1e-4; the error is O(h²), from the extensible drum's tangential field).
DEFAULT_DRUM_ELEMENTS = 120

#: Gauss–Legendre points per lining sub-interval (integrand ≈ degree 10 in the local coordinate).
_GAUSS = 8

_COMPONENTS = ("drum", "leading", "trailing")

#: :func:`component_damping` solves a component's modes with λ below this fraction of its largest
#: λ again in their own span (the dense solve leaves them an absolute round-off ~ n·ε·λ_max).
_REFINE_BELOW = 1e-6


@dataclass
class FEModel:
    """The assembled FE brake. Matrices in the constrained coordinates q (q_full = T q):

    ``M`` (kg), ``K`` (N/m, supports included), ``K_sup`` (the supports' part of K), ``A``, ``B``
    (lining and friction, dimensionless per unit L — multiply by ``L``), ``L`` (N/m per rad,
    E_l b_l r_c / h_l). ``rslices``: component → slice of the constrained coordinates (drum
    first, 3 fewer than its nodal DOFs; the shoes' are their nodal DOFs). ``T``: (n_full, n) null-space basis of the hub constraints. ``slices``:
    component → slice of the full DOF vector; ``node_angles``: component → drum angles of its
    nodes (rad); ``radius``: component → neutral radius (m). Full-coordinate matrices are kept
    as ``M_full`` … ``B_full``. ``direction``: ±1, the brake's friction direction
    (``brake.model.friction_direction``: −1 for reverse rotation with μ > 0): the sign of μ in
    which :func:`onsets` and :func:`damped_onsets` search unless told otherwise (A and B are
    those of forward rotation; reverse is μ → −μ).
    """

    M: np.ndarray
    K: np.ndarray
    K_sup: np.ndarray
    A: np.ndarray
    B: np.ndarray
    L: float
    T: np.ndarray
    slices: dict
    node_angles: dict
    radius: dict
    friction_at: str
    rslices: dict
    M_full: np.ndarray = field(repr=False)
    K_full: np.ndarray = field(repr=False)
    A_full: np.ndarray = field(repr=False)
    B_full: np.ndarray = field(repr=False)
    direction: float = 1.0
    # (strain factor (r, 6), element DOFs (n_el, 6)) per component: K_full without supports is
    # Σ_e Pₑᵀ Gᵀ G Pₑ; used to form reduced stiffnesses with rigid-body energies O(ε²).
    _factors: list = field(default_factory=list, repr=False)

    def stiffness_in(self, Phi: np.ndarray) -> np.ndarray:
        """Φᵀ K Φ for a basis Φ (n, m) of constrained coordinates, elastic part from the strain
        factors (so a rigid-body vector's energy is O(ε²), not O(ε·‖K‖)), supports added."""
        X = self.T @ Phi
        out = Phi.T @ self.K_sup @ Phi
        for G, dofs in self._factors:
            Y = np.einsum("rk,ekm->erm", G, X[dofs])       # (n_el, r, m) strains of each column
            out = out + np.einsum("erm,ern->mn", Y, Y)
        return 0.5 * (out + out.T)

    def K0_in(self, Phi: np.ndarray) -> np.ndarray:
        """Φᵀ (K − L·A) Φ, the elastic part from the strain factors (see :meth:`stiffness_in`)."""
        return self.stiffness_in(Phi) - self.L * (Phi.T @ self.A @ Phi)

    @property
    def K0(self) -> np.ndarray:
        """K − L·A: the stiffness at μ = 0."""
        return self.K - self.L * self.A

    @property
    def K1(self) -> np.ndarray:
        """−L·B: the stiffness per unit μ (K(μ) = K0 + μ K1)."""
        return -self.L * self.B

    @property
    def n(self) -> int:
        return self.M.shape[0]


# ------------------------------------------------------------------------------------------
# Meshes
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Mesh:
    """A component's mesh: node angles (rad), element size, closed ring or open arc."""

    name: str
    nodes: np.ndarray      # drum angles of the nodes (rad)
    step: float            # element opening (rad)
    closed: bool
    element: ArcElement
    offset: int            # first full DOF of this component

    @property
    def n_elements(self) -> int:
        return len(self.nodes) if self.closed else len(self.nodes) - 1

    def element_dofs(self, e: np.ndarray) -> np.ndarray:
        """Full DOF indices (…, 6) of elements e: left node then right node, (u, v, β) each."""
        left = np.asarray(e)
        right = (left + 1) % len(self.nodes) if self.closed else left + 1
        base = np.stack([left, right], axis=-1)[..., :, None] * 3 + np.arange(3)
        return self.offset + base.reshape(base.shape[:-2] + (6,))

    def locate(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index and local coordinate t ∈ [−1, 1] of drum angles ``phi``."""
        x = (phi - self.nodes[0]) / self.step
        if self.closed:
            x = np.mod(x, len(self.nodes))
        e = np.clip(np.floor(x).astype(int), 0, self.n_elements - 1)
        return e, 2.0 * (x - e) - 1.0


def _check_mesh(n: int, arc: float, name: str) -> None:
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"{name}: number of elements must be a positive integer, got {n!r}")
    if arc / n / 2 > MAX_HALF_ANGLE:
        raise ValueError(f"{name}: {n} elements over {math.degrees(arc):g}° are longer than "
                         f"{math.degrees(2 * MAX_HALF_ANGLE):g}°; use more")


def _assemble(mesh: _Mesh, n_full: int, local: np.ndarray) -> np.ndarray:
    out = np.zeros((n_full, n_full))
    dofs = mesh.element_dofs(np.arange(mesh.n_elements))
    for d in dofs:  # a few hundred 6 × 6 blocks
        out[np.ix_(d, d)] += local
    return out


def _rigid_block(phi: np.ndarray, radius: float) -> np.ndarray:
    """The three rigid-body vectors (3·len(phi), 3) of nodes at drum angles ``phi`` on a neutral
    radius: x and y translation and the rotation about the drum centre (1 rad) — zero-strain
    static solutions of every element."""
    blk = np.zeros((len(phi), 3, 3))
    blk[:, 0, 0], blk[:, 1, 0] = np.cos(phi), -np.sin(phi)          # x: u = cos φ, v = −sin φ, β = 0
    blk[:, 0, 1], blk[:, 1, 1] = np.sin(phi), np.cos(phi)           # y: u = sin φ, v = cos φ, β = 0
    blk[:, 1, 2], blk[:, 2, 2] = radius, 1.0                        # rotation: v = R, β = 1
    return blk.reshape(-1, 3)


def _rigid_ring(mesh: _Mesh, n_full: int) -> np.ndarray:
    """The drum's three rigid-body vectors in full DOFs: x, y translation and rotation (1 rad)."""
    r = np.zeros((n_full, 3))
    r[mesh.offset:mesh.offset + 3 * len(mesh.nodes)] = _rigid_block(mesh.nodes, mesh.element.radius)
    return r


class _Householder:
    """The orthogonal Q = H₀H₁H₂ of a QR factorisation Gᵀ = Q R of the three hub-constraint
    rows G (3 × n_d), kept as its three Householder reflectors H = I − 2wwᵀ: Q[:, 3:] is an
    orthonormal basis of {q : G q = 0}. Applying the reflectors costs O(n_d²) per matrix where
    forming Tᵀ X T with an explicit dense T costs O(n_d³) (3.7 s of 5.8 s at 0.75° elements)."""

    def __init__(self, Gt: np.ndarray):
        A = np.array(Gt, dtype=float)
        n, k = A.shape
        self.w = []
        for j in range(k):
            x = A[j:, j]
            w = x.copy()
            w[0] += math.copysign(np.linalg.norm(x), x[0])
            w /= np.linalg.norm(w)
            A[j:, :] -= 2.0 * np.outer(w, w @ A[j:, :])
            self.w.append(w)
        diag = np.abs(np.diag(A[:k, :k]))
        if diag.min() <= 1e-12 * diag.max():  # pragma: no cover - the three rows are independent
            raise RuntimeError("hub constraints are dependent")
        self.n = n

    def apply_t(self, X: np.ndarray) -> np.ndarray:
        """Qᵀ X (X: (n_d, m)) = H₂H₁H₀ X."""
        X = np.array(X, dtype=float)
        for j, w in enumerate(self.w):
            X[j:] -= 2.0 * np.outer(w, w @ X[j:])
        return X

    def congruence(self, X: np.ndarray) -> np.ndarray:
        """(Qᵀ X Q)[3:, 3:] for a square X (n_d, n_d)."""
        Y = self.apply_t(X)            # Qᵀ X
        Y = self.apply_t(Y.T).T        # (Qᵀ (Qᵀ X)ᵀ)ᵀ = Qᵀ X Q
        k = len(self.w)
        return Y[k:, k:]

    def null_basis(self) -> np.ndarray:
        """Q[:, 3:] (n_d, n_d − 3), orthonormal columns spanning the constraints' null space."""
        k = len(self.w)
        E = np.zeros((self.n, self.n - k))
        E[k:] = np.eye(self.n - k)
        for j, w in reversed(list(enumerate(self.w))):   # Q E = H₀(H₁(H₂ E))
            E[j:] -= 2.0 * np.outer(w, w @ E[j:])
        return E


# ------------------------------------------------------------------------------------------
# The model
# ------------------------------------------------------------------------------------------


def model(brake, *, n_drum: int = DEFAULT_DRUM_ELEMENTS, n_shoe: int | None = None,
          friction_at: str = "surface", supports: dict | None = None,
          shoe_ea_factor: float = math.inf, drum_ea_factor: float = 1.0,
          lining: bool = True) -> FEModel:
    """Assemble the FE brake for a :class:`brakegen.params.Brake`.

    ``n_drum``: elements of the drum ring. ``n_shoe``: elements per shoe (an int for both, or a
    dict {"leading": n, "trailing": n}); default: the drum's element size, rounded
    (max(2, round(arc/step))). ``friction_at``: "surface" or "neutral". ``supports``:
    {"leading": {"start": {"radial": k_r, "tangential": k_t}, "end": {…}}, "trailing": …}
    (N/m; any part optional; None = free shoes). ``shoe_ea_factor``: E·A multiplier of the
    shoes (``math.inf`` = exactly inextensible). ``drum_ea_factor``: the same for the drum
    (default 1: its true E·A; ``math.inf`` is the inextensible ring of the paper). ``lining=False`` drops the lining and friction
    (A = B = 0: bare components).
    """
    if friction_at not in ("surface", "neutral"):
        raise ValueError(f"friction_at must be 'surface' or 'neutral', got {friction_at!r}")
    _check_mesh(n_drum, 2 * math.pi, "drum")
    d = brake.drum
    step_d = 2 * math.pi / n_drum
    shoes = {"leading": brake.leading, "trailing": brake.trailing}
    if n_shoe is None or isinstance(n_shoe, (int, np.integer)):
        counts = {k: (n_shoe if n_shoe is not None else max(2, round(s.arc_rad / step_d)))
                  for k, s in shoes.items()}
    else:
        counts = dict(n_shoe)
    meshes: dict[str, _Mesh] = {}
    drum_el = arc_element(step_d / 2, d.radius, d.E, d.rho, d.area, d.inertia, drum_ea_factor)
    meshes["drum"] = _Mesh("drum", step_d * np.arange(n_drum), step_d, True, drum_el, 0)
    offset = 3 * n_drum
    cache: dict[tuple, ArcElement] = {}
    for name, s in shoes.items():
        n = counts[name]
        _check_mesh(n, s.arc_rad, name)
        step = s.arc_rad / n
        key = (step, s.radius, s.E, s.rho, s.area, s.inertia)
        if key not in cache:  # identical shoes share one element computation
            cache[key] = arc_element(step / 2, s.radius, s.E, s.rho, s.area, s.inertia, shoe_ea_factor)
        nodes = s.start_rad + step * np.arange(n + 1)
        meshes[name] = _Mesh(name, nodes, step, False, cache[key], offset)
        offset += 3 * (n + 1)
    n_full = offset

    M = sum(_assemble(m, n_full, m.element.mass) for m in meshes.values())
    K = sum(_assemble(m, n_full, m.element.stiffness) for m in meshes.values())
    K_sup = _supports(meshes, n_full, supports)
    A = np.zeros((n_full, n_full))
    B = np.zeros((n_full, n_full))
    if lining:
        r_c = brake.lining.contact_radius
        for name in ("leading", "trailing"):
            a, b = _lining(meshes["drum"], meshes[name], n_full, r_c, friction_at)
            A += a
            B += b

    # Hub: q_full = T q with T spanning {q : rᵀ M q = 0} for the drum's three rigid vectors r.
    # M is block-diagonal by component, so the constraints touch drum DOFs only and T is the
    # identity on the shoes (their DOFs stay nodal).
    nd = 3 * n_drum
    G = (_rigid_ring(meshes["drum"], n_full).T @ M)[:, :nd]
    hub = _Householder(G.T)
    T = np.zeros((n_full, n_full - 3))
    T[:nd, : nd - 3] = hub.null_basis()
    T[nd:, nd - 3:] = np.eye(n_full - nd)

    def red(X):  # Tᵀ X T, using T = diag(T_drum, I) and T_drum = Q[:, 3:] (Q = H₀H₁H₂)
        out = np.empty((n_full - 3, n_full - 3))
        out[: nd - 3, : nd - 3] = hub.congruence(X[:nd, :nd])
        out[: nd - 3, nd - 3:] = hub.apply_t(X[:nd, nd:])[3:]
        out[nd - 3:, : nd - 3] = hub.apply_t(X[nd:, :nd].T)[3:].T
        out[nd - 3:, nd - 3:] = X[nd:, nd:]
        return out

    Kt = K + K_sup
    Mr = red(M)
    return FEModel(
        M=0.5 * (Mr + Mr.T), K=red(Kt), K_sup=red(K_sup), A=red(A), B=red(B),
        L=brake.lining.stiffness, T=T,
        slices={k: slice(m.offset, m.offset + 3 * len(m.nodes)) for k, m in meshes.items()},
        node_angles={k: m.nodes.copy() for k, m in meshes.items()},
        radius={k: m.element.radius for k, m in meshes.items()},
        friction_at=friction_at,
        rslices={"drum": slice(0, nd - 3),
                 **{k: slice(m.offset - 3, m.offset - 3 + 3 * len(m.nodes))
                    for k, m in meshes.items() if k != "drum"}},
        M_full=M, K_full=Kt, A_full=A, B_full=B,
        # The brake's friction direction, not +1: a reverse brake's onsets are at negative μ
        # (before this, onsets() searched μ > 0 whatever the brake, so a reverse brake got the
        # forward brake's onsets).
        direction=float(brake.model.friction_direction),
        _factors=[(m.element.strain, m.element_dofs(np.arange(m.n_elements))) for m in meshes.values()],
    )


def _supports(meshes, n_full, supports) -> np.ndarray:
    K = np.zeros((n_full, n_full))
    if not supports:
        return K
    for name, ends in supports.items():
        if name not in ("leading", "trailing"):
            raise ValueError(f"supports: unknown shoe {name!r}")
        m = meshes[name]
        for end, springs in (ends or {}).items():
            if end not in ("start", "end"):
                raise ValueError(f"supports.{name}: unknown end {end!r} (start or end)")
            node = 0 if end == "start" else len(m.nodes) - 1
            for kind, k in (springs or {}).items():
                comp = {"radial": 0, "tangential": 1}.get(kind)
                if comp is None:
                    raise ValueError(f"supports.{name}.{end}: unknown spring {kind!r}")
                i = m.offset + 3 * node + comp
                K[i, i] += float(k)
    return K


def _gauss_points(breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(_GAUSS)
    a, b = breaks[:-1, None], breaks[1:, None]
    return (0.5 * (a + b) + 0.5 * (b - a) * x).ravel(), (0.5 * (b - a) * w).ravel()


def _rows(mesh: _Mesh, phi: np.ndarray, e_off: float | None):
    """Values at drum angles ``phi`` of u and of the tangential displacement v^c, as
    (DOF indices (len(phi), 6), u-weights, v-weights). ``e_off``: radial offset of the contact
    surface from the neutral axis (None: the neutral axis itself)."""
    el, t = mesh.locate(phi)
    u, v, du = mesh.element.shapes(t)
    if e_off is not None:
        v = v + (e_off / mesh.element.radius) * (v - du)
    return mesh.element_dofs(el), u, v


def _lining(drum: _Mesh, shoe: _Mesh, n_full: int, r_c: float, friction_at: str):
    a0, a1 = shoe.nodes[0], shoe.nodes[-1]
    j = np.arange(math.floor(a0 / drum.step) - 1, math.ceil(a1 / drum.step) + 2)
    inner = j * drum.step
    inner = inner[(inner > a0 + 1e-12) & (inner < a1 - 1e-12)]
    breaks = np.unique(np.concatenate([shoe.nodes, inner]))
    breaks = breaks[np.concatenate([[True], np.diff(breaks) > 1e-12])]
    phi, w = _gauss_points(breaks)
    surface = friction_at == "surface"
    ds, us, vs = _rows(shoe, phi, r_c - shoe.element.radius if surface else None)
    dd, ud, vd = _rows(drum, phi, r_c - drum.element.radius if surface else None)
    # Work on the DOFs the arc touches only, then scatter into the full matrices.
    dofs, inv = np.unique(np.concatenate([ds, dd], axis=1), return_inverse=True)
    inv = inv.reshape(len(phi), 12)
    rows = np.arange(len(phi))[:, None]
    D = np.zeros((len(phi), len(dofs)))   # relative radial displacement (shoe − drum)
    V = np.zeros((len(phi), len(dofs)))   # δ of the friction work: drum +v, shoe −v
    np.add.at(D, (rows, inv), np.concatenate([us, -ud], axis=1))
    np.add.at(V, (rows, inv), np.concatenate([-vs, vd], axis=1))
    A = np.zeros((n_full, n_full))
    B = np.zeros((n_full, n_full))
    A[np.ix_(dofs, dofs)] = -(D.T * w) @ D
    B[np.ix_(dofs, dofs)] = (V.T * w) @ D
    return 0.5 * (A + A.T), B


# ------------------------------------------------------------------------------------------
# Results
# ------------------------------------------------------------------------------------------


def natural_frequencies_hz(fm: FEModel, mu: float = 0.0, f_max_hz: float | None = None) -> np.ndarray:
    """Frequencies (Hz) at friction μ, ascending.

    μ = 0: the symmetric problem (K0, M); a negative ω² (round-off of a zero mode) is returned
    as −√|ω²|/2π; ``f_max_hz`` limits the solve to the modes below it and refines them
    (:func:`modal_basis`: zero modes then come out exactly 0 instead of at ε·λ_max). μ ≠ 0: √ of the complex
    eigenvalues ω² of (K0 + μ K1, M), ordered by real part (all modes; ``f_max_hz`` filters).
    """
    import scipy.linalg

    if mu == 0.0:
        if f_max_hz is None:
            lam = scipy.linalg.eigh(fm.K0, fm.M, eigvals_only=True)
        else:
            lam = modal_basis(fm, f_max_hz)[0]
        return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * math.pi)
    lam = scipy.linalg.eigvals(fm.K0 + mu * fm.K1, fm.M)
    lam = lam[np.argsort(lam.real)]
    f = np.sqrt(lam.astype(complex)) / (2 * math.pi)
    return f if f_max_hz is None else f[f.real < f_max_hz]


def modal_basis(fm: FEModel, f_max_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """μ = 0 modes with f < ``f_max_hz``: (λ = ω² ascending, Φ mass-normalised, (n, m)).

    The zero modes — the rigid rotation about the drum centre of each shoe no tangential support
    holds (:func:`free_rotations`) — are put in exactly, λ = 0: the lining and the elements
    store no energy in them (K0 r = 0), so they are exact eigenvectors. The others: the dense
    symmetric solve of (K0, M), then a Rayleigh–Ritz re-solve in the span of the modes found
    (plus a margin of 20 % in frequency), made M-orthogonal to the exact rotations, with the
    stiffness formed from the strain factors (:meth:`FEModel.stiffness_in`). The first step's
    λ carry round-off ε·λ_max (λ_max ∝ h⁻⁴: ~2 Hz on the zero-stiffness shoe rotations at 3°
    elements, ~20 Hz at 1.5°), and its eigenvectors of the zero modes errors that grow with
    it: used as they come, at 0.75° they gave friction (K1) columns 2e-7 of ‖K1‖ where exact
    rotations give 0, and a spurious flutter onset at 1.5 Hz (μ = 1.57, unequal shoes, modes
    to 20 kHz). The second step resolves the rest to ~ε·λ_cut.
    """
    import scipy.linalg

    cut = (2 * math.pi * f_max_hz) ** 2
    _, Phi = scipy.linalg.eigh(fm.K0, fm.M, subset_by_value=(-np.inf, 1.44 * cut))
    R = free_rotations(fm)
    if R.shape[1]:
        # The complement of the exact rotations in the span found: project, then keep an
        # M-orthonormal basis of what is left — all but the k directions the approximate zero
        # modes leave (they project to ~nothing: measured ≤ 1e-12 of the rest at 0.75°).
        k = R.shape[1]
        Phi = Phi - R @ (R.T @ (fm.M @ Phi))
        g, V = scipy.linalg.eigh(Phi.T @ fm.M @ Phi)
        if g[k - 1] > 1e-6 * g[-1]:  # pragma: no cover - the dense solve found the zero modes
            raise RuntimeError("the modes found do not contain the free shoes' rotations")
        Phi = Phi @ (V[:, k:] / np.sqrt(g[k:]))
    Kr = fm.K0_in(Phi)
    Mr = Phi.T @ fm.M @ Phi
    lam, Y = scipy.linalg.eigh(Kr, 0.5 * (Mr + Mr.T))
    keep = lam < cut
    lam, Phi = lam[keep], Phi @ Y[:, keep]
    return np.concatenate([np.zeros(R.shape[1]), lam]), np.hstack([R, Phi])


def free_rotations(fm: FEModel) -> np.ndarray:
    """The rigid rotations about the drum centre (u = 0, v = R, β = 1 at every node; 1 rad) of
    the shoes whose supports do not resist them, M-normalised: (n, k), constrained coordinates,
    k = 0, 1 or 2. Exact zero modes: each is one of the elements' own static solutions (zero
    strain), and leaves u_shoe = 0, so the lining's A and the friction's B have zero columns
    for it; only a tangential support spring gives it energy."""
    cols = []
    for name in ("leading", "trailing"):
        r = np.zeros(fm.n)
        r[fm.rslices[name]] = _rigid_block(fm.node_angles[name], fm.radius[name])[:, 2]
        if np.any(fm.K_sup @ r):
            continue
        cols.append(r / math.sqrt(r @ fm.M @ r))
    return np.column_stack(cols) if cols else np.zeros((fm.n, 0))


def _newest(vals_b: np.ndarray, grow_b: np.ndarray, vals_a: np.ndarray, grow_a: np.ndarray) -> int:
    """Index in ``vals_b`` of the root that started to grow: growing at b (mask ``grow_b``),
    farthest from every root growing at a."""
    old = vals_a[grow_a]
    grow = np.flatnonzero(grow_b)
    dist = [np.min(np.abs(old - vals_b[g])) if len(old) else np.inf for g in grow]
    return int(grow[int(np.argmax(dist))])


def _vector_of(X: np.ndarray, root: complex) -> tuple[complex, np.ndarray]:
    """The eigenpair of X whose eigenvalue is nearest ``root``: (eigenvalue, eigenvector).

    The onsets' roots are told apart on ``np.linalg.eigvals``, the solver the count and its
    bisection use; ``np.linalg.eig`` (which also returns vectors) runs another LAPACK path whose
    round-off differs, and a root that has just crossed the growth test by a hair at b can fail
    it there. Picking the new root among eig's values then named an old one: in the wide draw's
    4th brake at 1.5° (bench/ritz_vs_fe.py wide) a pair at 23.3 kHz crossing the test at μ =
    0.0380 was reported as a second onset of the 8172 Hz pair that grows from 0.0189 — an onset
    below 10 kHz neither the Ritz model nor the 0.75° mesh has. So the root is picked on the
    count's own eigenvalues and only its vector taken from eig."""
    vals, vecs = np.linalg.eig(X)
    k = int(np.argmin(np.abs(vals - root)))
    return vals[k], vecs[:, k]


def _named_by(x: np.ndarray, lam0: np.ndarray) -> tuple:
    """The μ = 0 frequencies (Hz) of the two modal coordinates storing most of the strain energy
    |x_j|²·λ_j of ``x`` (the kinetic weighting |x_j|² would name the zero-stiffness shoe
    rotations it drags along), ascending."""
    top = np.argsort(-(np.abs(x) ** 2 * np.maximum(lam0, 0.0)))[:2]
    return tuple(float(np.sqrt(max(lam0[j], 0.0)) / (2 * math.pi)) for j in sorted(top))


def _rises(count, mu_max: float, n_grid: int):
    """The brackets (a, b), b − a ≤ 1e-10·mu_max, of every rise of ``count`` (the number of
    growing roots at μ) between neighbours of an ``n_grid``-point grid on [0, mu_max], each
    bisected on the count; left to right. A step whose count rises by k > 1 holds k onsets (or
    more, with restabilisations between): after each bracket the rest of the step, from its b
    on, is bisected again while the count at the step's end is still above the count at b —
    one bracket per step named only the first, and two onsets 2e-4 apart in μ (the reversed
    truck brake with PIN supports, neutral-axis friction, 0.75° mesh: 0.95660 at 4823 Hz and
    0.95681 at 7488 Hz) lost the second on a 4001-point grid (step 5e-4). Two onsets within one 1e-10·mu_max bracket, or a
    window opening and closing within one step, are still one bracket, or none."""
    grid = np.linspace(0.0, mu_max, n_grid)
    counts = [count(x) for x in grid]
    for i in range(1, n_grid):
        low, a = counts[i - 1], grid[i - 1]
        while counts[i] > low:
            b, at_b = grid[i], counts[i]
            while b - a > 1e-10 * mu_max:
                c = 0.5 * (a + b)
                n_c = count(c)
                if n_c > low:
                    b, at_b = c, n_c
                else:
                    a = c
            yield a, b
            low, a = at_b, b


def component_damping(fm: FEModel, ratios: dict) -> np.ndarray:
    """Viscous damping C (constrained coordinates, N·s/m) of a damping ratio per component,
    ``ratios`` = {"drum": ζ, "leading": ζ, "trailing": ζ} (SPEC's ``[model.damping]``): each
    component on its own — its block of M and K (the shoes with their supports; the lining is in
    A, not K) — damped at ζ in every one of its FE modes, C_g = M_g Φ diag(2ζω) Φᵀ M_g (Φ
    mass-normalised), so each mode of the component alone decays at exactly ζ; its rigid-body
    motions that no support resists get none. Those are found exactly, not by a tolerance on
    ω: the rigid vectors (:func:`_rigid_block`) that the supports' stiffness leaves at zero
    energy; the modes are then those of the M-orthogonal complement. (The drum has none: the
    hub holds it.) Blocks between components are zero."""
    import scipy.linalg

    C = np.zeros((fm.n, fm.n))
    for name in _COMPONENTS:
        zeta = float(ratios.get(name, 0.0))
        if zeta == 0.0:
            continue
        idx = fm.rslices[name]
        # the block's stiffness from the strain factors (:meth:`FEModel.stiffness_in`): the
        # assembled K carries ε·λ_max (λ_max ~ (68 MHz)² at 3° elements), which moved a shoe's
        # first elastic mode by 2.6e-5 relative
        E = np.zeros((fm.n, idx.stop - idx.start))
        E[idx] = np.eye(idx.stop - idx.start)
        Mg, Kg = fm.M[idx, idx], fm.stiffness_in(E)
        Q = np.eye(Mg.shape[0])
        if name != "drum":
            R = _rigid_block(fm.node_angles[name], fm.radius[name])  # in the shoe's own block
            ksup = R.T @ fm.K_sup[idx, idx] @ R   # exactly zero on a motion no spring touches
            w, U = np.linalg.eigh(0.5 * (ksup + ksup.T))
            free = R @ U[:, w <= 1e-12 * max(float(np.max(np.abs(w))), 1e-300)]
            if free.shape[1]:
                Q = scipy.linalg.null_space((Mg @ free).T)
        lam, Y = scipy.linalg.eigh(Q.T @ Kg @ Q, Q.T @ Mg @ Q)
        Phi = Q @ Y
        # The dense solve's λ carry an absolute round-off ~ n·ε·λ_max (λ_max ∝ h⁻⁴: the
        # elements' top modes), which a mode far below λ_max does not survive: a shoe held by
        # a stiff pin (1e11–1e12 N/m) and a soft actuator (5e3 N/m; bench/ritz_vs_fe.py's
        # corners 4) rotates about its pin at 20.04 Hz (a rigid arc: 20.04 Hz in closed form,
        # the Ritz model 20.04), which the dense solve put at 20.24 / 10.53 / "−138" Hz on 3° /
        # 1.5° / 0.75° elements — and with it that mode's damping 2ζω, which moved corners 4's
        # damped onsets at 638 and 160 Hz by 12 % and 3 % in μ_c at 1.5°. So the modes below
        # _REFINE_BELOW·λ_max are solved again in their own span (Rayleigh–Ritz, as in
        # :func:`modal_basis`), the stiffness from the strain factors: what is left of the
        # round-off is that of the small problem, ~n·ε·_REFINE_BELOW·λ_max.
        low = lam < _REFINE_BELOW * lam[-1]
        if low.any():
            P = Phi[:, low]
            Ep = np.zeros((fm.n, P.shape[1]))
            Ep[idx] = P
            Mr = P.T @ Mg @ P
            lam[low], Z = scipy.linalg.eigh(fm.stiffness_in(Ep), 0.5 * (Mr + Mr.T))
            Phi[:, low] = P @ Z
        MP = Mg @ Phi
        C[idx, idx] = (MP * (2.0 * zeta * np.sqrt(np.clip(lam, 0.0, None)))) @ MP.T
    return 0.5 * (C + C.T)


def damped_onsets(fm: FEModel, ratios: dict, mu_max: float = 2.0, *, f_max_hz: float = 80e3,
                  band_hz: float = math.inf, n_grid: int = 801, sign: float | None = None,
                  tol: float = 1e-7) -> list[Onset]:
    """Every μ in [0, ``mu_max``] (times ``sign``, default the brake's :attr:`FEModel.direction`) at which one more mode below ``band_hz``
    starts to grow, with :func:`component_damping` of ``ratios``: on the μ = 0 modes below
    ``f_max_hz`` (:func:`modal_basis`), the state-space matrix [[0, I], [−(Λ + μK1), −C]] of
    each of ``n_grid`` points; a root s grows when σ > ``tol``·max(|s|, 1e-2·max|s|) (the
    same measure as :func:`scan_onsets`); each rise of the count bisected to 1e-10·mu_max.
    ``Onset.vector`` is the growing mode's displacement part, constrained coordinates.

    The free shoes' rigid rotations (:func:`free_rotations`, the exact zero modes of
    :func:`modal_basis`) are left out: friction has no column for them (B r = 0: they leave
    u_shoe = 0) and the damping none (C r = 0: rigid, undamped), so they decouple exactly (s = 0,
    a defective pair driven by the others), and computed as they are the pair's round-off
    splits into a real root that passes the growth test at small μ (0.0003 on the reference
    brake) — no instability."""
    sign = fm.direction if sign is None else sign
    lam0, Phi = modal_basis(fm, f_max_hz)
    k = free_rotations(fm).shape[1]
    lam0, Phi = lam0[k:], Phi[:, k:]
    m = len(lam0)
    K1 = Phi.T @ fm.K1 @ Phi
    C = Phi.T @ component_damping(fm, ratios) @ Phi
    band = 2 * math.pi * band_hz

    def state(mu):
        S = np.zeros((2 * m, 2 * m))
        S[:m, m:] = np.eye(m)
        S[m:, :m] = -(np.diag(lam0) + sign * mu * K1)
        S[m:, m:] = -C
        return S

    def growing(s):
        scale = np.max(np.abs(s))
        return (s.real > tol * np.maximum(np.abs(s), 1e-2 * scale)) & (np.abs(s.imag) < band)

    out = []
    for a, b in _rises(lambda mu: int(growing(np.linalg.eigvals(state(mu))).sum()), float(mu_max), n_grid):
        S_b = state(b)
        s_a, s_b = np.linalg.eigvals(state(a)), np.linalg.eigvals(S_b)  # (the count's solver)
        s = s_b[_newest(s_b, growing(s_b), s_a, growing(s_a))]
        x = _vector_of(S_b, s)[1][:m]
        out.append(Onset(mu_c=float(sign * 0.5 * (a + b)), frequency_hz=abs(float(s.imag)) / (2 * math.pi),
                         mechanism="divergence" if s.imag == 0 else "flutter",
                         modes=_named_by(x, lam0), vector=Phi @ x))
    return out


def mode_content(fm: FEModel, q: np.ndarray, orders: int = 8) -> dict:
    """Kinetic-energy shares of a mode q (constrained coordinates; complex allowed) by component,
    and the drum's radial-displacement shares by order S = 0 … ``orders`` (Fourier of u_d at the
    nodes). For a shoe, ``"<shoe>_rigid"`` is the share of its kinetic energy in its best-fit
    rigid-body motion (least squares on the nodal u, v)."""
    qf = fm.T @ np.asarray(q)
    out = {}
    total = np.real(np.conj(qf) @ fm.M_full @ qf)
    for name, sl in fm.slices.items():
        x = np.zeros_like(qf)
        x[sl] = qf[sl]
        out[name] = float(np.real(np.conj(x) @ fm.M_full @ x) / total)
    for name in ("leading", "trailing"):
        phi = fm.node_angles[name]
        R = fm.radius[name]
        nodal = qf[fm.slices[name]].reshape(-1, 3)
        # Rigid motions about the drum centre: x, y, rotation, on (u, v).
        G = np.zeros((2 * len(phi), 3))
        G[0::2, 0], G[1::2, 0] = np.cos(phi), -np.sin(phi)
        G[0::2, 1], G[1::2, 1] = np.sin(phi), np.cos(phi)
        G[1::2, 2] = R
        y = nodal[:, :2].ravel()
        c, *_ = np.linalg.lstsq(G, y, rcond=None)
        fit = G @ c
        out[name + "_rigid"] = float(np.real(np.vdot(fit, fit)) / max(np.real(np.vdot(y, y)), 1e-300))
    ud = qf[fm.slices["drum"]].reshape(-1, 3)[:, 0]
    F = np.abs(np.fft.fft(ud)) ** 2          # complex modes: orders ±S together
    n = len(F)
    spec = np.array([F[S] + (F[n - S] if 0 < S < n - S else 0.0) for S in range(n // 2 + 1)])
    spec = spec[: orders + 1] / max(F.sum(), 1e-300)
    out["drum_orders"] = {S: float(spec[S]) for S in range(min(orders + 1, len(spec)))}
    return out


@dataclass(frozen=True)
class Onset:
    """One branch becoming unstable: ``mu_c`` (signed: μ < 0 when searched in the reverse
    direction), ``frequency_hz`` (at μ_c; 0 for divergence),
    ``mechanism`` ("flutter" or "divergence"), ``modes`` (the μ = 0 frequencies, Hz, of the two
    modal coordinates with the largest strain-energy share in the unstable mode at μ_c)."""

    mu_c: float
    frequency_hz: float
    mechanism: str
    modes: tuple
    vector: np.ndarray = field(repr=False, compare=False)


def _unstable(lam: np.ndarray, tol: float) -> np.ndarray:
    """Mask of the roots λ = ω² that give a growing mode: complex (|Im λ| > tol·scale) or
    negative real — each gives one growing s = ±i√λ, so that the count is that of growing modes:
    a flutter onset (a conjugate pair of λ) adds 2, a divergence 1, and a growing pair whose
    frequency falls to 0 — its λ pair meeting on the negative axis and parting into two
    negative reals, two growing real s — adds none. (Counting only Im λ > 0 of a pair made that
    meeting a rise by one, an onset: corners 1 of bench/ritz_vs_fe.py had one at μ = 1.935,
    0 Hz, that no real λ crossing 0 and no Ritz onset had.)"""
    scale = np.max(np.abs(lam))
    cplx = np.abs(lam.imag) > tol * np.maximum(np.abs(lam), 1e-2 * scale)
    neg = (~cplx) & (lam.real < -tol * scale)
    return cplx | neg


def onsets(fm: FEModel, mu_max: float = 2.0, *, f_max_hz: float = 80e3, n_grid: int = 801,
           sign: float | None = None, tol: float = 1e-7) -> list[Onset]:
    """Every μ in [0, ``mu_max``] (times ``sign``, default the brake's :attr:`FEModel.direction`)
    at which one more branch becomes unstable (``mu_c`` signed: negative for a reverse brake).

    Reduced on the μ = 0 modes below ``f_max_hz`` (:func:`modal_basis`; modal truncation —
    onsets well below the cut move by < 1e-3 between 40 and 80 kHz on the reference brake),
    then :func:`scan_onsets`. ``Onset.vector`` is the unstable mode in constrained coordinates.
    """
    sign = fm.direction if sign is None else sign
    lam0, Phi = modal_basis(fm, f_max_hz)
    found = scan_onsets(lam0, Phi.T @ fm.K1 @ Phi, mu_max, n_grid=n_grid, sign=sign, tol=tol)
    return [dataclasses.replace(o, vector=Phi @ o.vector) for o in found]


def scan_onsets(lam0: np.ndarray, K1: np.ndarray, mu_max: float = 2.0, *, n_grid: int = 801,
                sign: float = 1.0, tol: float = 1e-7) -> list[Onset]:
    """Onsets of q̈ + (diag(lam0) + μ·K1) q = 0 (modal coordinates, M = I) for μ = sign·[0, mu_max].

    The count of growing roots λ = ω² (complex with |Im λ| > ``tol``·max(|λ|, 1e-2·max|λ|), or
    real below −``tol``·max|λ|) on ``n_grid`` points; each increase bisected to 1e-10·mu_max.
    A window narrower than the grid step between two grid points can be missed.
    """
    K0 = np.diag(lam0)
    mu_max = float(mu_max)
    out = []
    for a, b in _rises(lambda mu: int(_unstable(np.linalg.eigvals(K0 + sign * mu * K1), tol).sum()), mu_max, n_grid):
        K_b = K0 + sign * b * K1
        lam_a = np.linalg.eigvals(K0 + sign * a * K1)
        lam_b = np.linalg.eigvals(K_b)  # the count's solver (see _vector_of)
        lam = lam_b[_newest(lam_b, _unstable(lam_b, tol), lam_a, _unstable(lam_a, tol))]
        mech = "divergence" if abs(lam.imag) <= tol * abs(lam) else "flutter"
        x = _vector_of(K_b, lam)[1]
        out.append(Onset(
            mu_c=float(sign * 0.5 * (a + b)),
            frequency_hz=0.0 if mech == "divergence" else float(np.sqrt(lam).real / (2 * math.pi)),
            mechanism=mech, modes=_named_by(x, lam0), vector=x,
        ))
    return out


def _main(argv=None) -> None:
    """``python -m brakegen.reference.fe [--friction-at surface|neutral] …``: the reference
    brake's μ = 0 frequencies below 10 kHz and its onsets for 0 ≤ μ ≤ mu_max (those below
    ``--band`` Hz printed)."""
    import argparse

    from brakegen.params import reference

    p = argparse.ArgumentParser(prog="python -m brakegen.reference.fe", description=_main.__doc__)
    p.add_argument("--friction-at", default="surface", choices=("surface", "neutral"))
    p.add_argument("--n-drum", type=int, default=DEFAULT_DRUM_ELEMENTS)
    p.add_argument("--f-max", type=float, default=80e3, help="modal truncation, Hz")
    p.add_argument("--mu-max", type=float, default=2.0)
    p.add_argument("--band", type=float, default=20e3, help="print onsets below this frequency, Hz")
    a = p.parse_args(argv)
    fm = model(reference(), n_drum=a.n_drum, friction_at=a.friction_at)
    print(f"FE reference brake: {fm.n} DOFs, friction at the {a.friction_at}")
    print("mu = 0, Hz:", " ".join(f"{f:.2f}" for f in natural_frequencies_hz(fm, f_max_hz=10e3)))
    for o in onsets(fm, a.mu_max, f_max_hz=a.f_max):
        if o.frequency_hz >= a.band:
            continue
        c = mode_content(fm, o.vector)
        S = max(c["drum_orders"], key=c["drum_orders"].get)
        print(f"mu_c = {o.mu_c:.5f}  {o.mechanism:10s} {o.frequency_hz:9.2f} Hz  from modes "
              f"{' + '.join(f'{m:.1f}' for m in o.modes)} Hz  drum {c['drum']:.2f} (S = {S}: "
              f"{c['drum_orders'][S]:.2f}), shoes {c['leading']:.2f}/{c['trailing']:.2f} "
              f"(rigid {c['leading_rigid']:.2f}/{c['trailing_rigid']:.2f})")


if __name__ == "__main__":
    _main()
