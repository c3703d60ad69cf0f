"""Brute-force reference: the matrix entries by adaptive quadrature of their definitions.

This module is the independent check of the closed forms (derivations/) and the per-point
baseline of the benchmark. It knows nothing of SymPy: every entry is integrated numerically,
with ``scipy.integrate.quad``, from its *definition* (SPEC §5, team contract)::

    M:  shoe  l ρ A ∫ (u² + v²) dψ,          drum  l_d ρ_d A_d ∫₀^{2π} (∂_i u_d ∂_j u_d + ∂_i v_d ∂_j v_d) dφ
    K:  shoe  (E I / l³) ∫ (u'' + u)² dψ,    drum  (E_d I_d / l_d³) ∫₀^{2π} ∂_i(u_d''+u_d) ∂_j(u_d''+u_d) dφ
    A_ij = −Σ_arcs ∫ ∂_i(u_s − u_d) ∂_j(u_s − u_d) dψ
    B_ij = +Σ_arcs ∫ ∂_i(v_d − v_s) ∂_j(u_s − u_d) dψ

for X = [q_ss, q_sp, q_d1, q_d2] (index 0 trailing shoe, 1 leading shoe, 2, 3 drum doublet),
drum field u_d = sin Sφ q_d1 − cos Sφ q_d2, v_d = (cos Sφ q_d1 + sin Sφ q_d2)/S, and on the
arc of shoe j (ψ ∈ [−h_j, h_j], drum angle φ = P_j + ψ) the shoe field per unit q_j:

- ``"paper"``:  v = Φ, u = −Φ'  (so u'' + u = −(Φ''' + Φ'));
- ``"radial"``: u = Φ, v = κ − ∫₀^ψ Φ, with κ = (1/2h) ∫_{−h}^{h} ∫₀^ψ Φ — itself by ``quad``.

Φ is the contract's normalised shape, taken from :func:`brakegen.shoe.mode_shape`. A and B are
without the lining stiffness L, B without μ. Entries that are zero by construction (a shoe's
coordinate on the other shoe's arc, shoe–drum terms of M and K) are exact zeros; all others,
including the drum's off-diagonal M and K terms, are integrated.

Arguments are the 24 kernel arguments by name (:data:`ARGUMENTS`), scalars, SI units, angles
in radians. Functions:

- :func:`entries` — (M, K, A, B), each a 4×4 ``ndarray``, by ``quad`` (to an absolute
  5e-14 × ∫|integrand|).
- :func:`magnitudes` — the same shapes, holding ∫|integrand| of every entry (Gauss–Legendre,
  accurate to a few digits): the scale for relative tolerances, since entries that cancel
  (b11 = 0, a14 near a node, …) have no useful scale of their own.
- :func:`gauss_entries` — (M, K, A, B) by fixed high-order Gauss–Legendre: a fast second
  opinion, not the reference of record.
- :func:`definitions` — the integrands themselves, {(matrix, i, j): [Definition(a, b, f, scale)]}.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from brakegen.errors import InputError
from brakegen.kernels import ARGUMENTS, FAMILIES, FIELDS
from brakegen.shoe import mode_shape

# The field, family and argument names are the kernel contract's (one list, in brakegen.kernels).
_SHOE_KEYS = ("ss", "sp")  # index 0, 1 of X
_GAUSS_NODES = 200
_Integrand = Callable[[np.ndarray], np.ndarray]


def _check(field: str, family: str, args: dict) -> dict[str, float]:
    if field not in FIELDS:
        raise InputError(f"field {field!r} is not allowed; allowed: {', '.join(FIELDS)}")
    if family not in FAMILIES:
        raise InputError(f"family {family!r} is not allowed; allowed: {', '.join(FAMILIES)}")
    missing = [n for n in ARGUMENTS if n not in args]
    extra = sorted(set(args) - set(ARGUMENTS))
    if missing or extra:
        raise InputError(f"kernel arguments: missing {missing}, unknown {extra}")
    return {n: float(args[n]) for n in ARGUMENTS}


# Abscissae of QUADPACK's 21-point Gauss–Kronrod rule (dqk21), used only to pre-fill the
# shape cache at the nodes quad will ask for; a node missed is simply computed on demand.
_XGK21 = np.array([
    0.995657163025808080735527280689003, 0.973906528517171720077964012084452,
    0.930157491355708226001207180059508, 0.865063366688984510732096688423493,
    0.780817726586416897063717578345042, 0.679409568299024406234327365114874,
    0.562757134668604683339000099272694, 0.433395394129247190799265943165784,
    0.294392862701460198131126603103866, 0.148874338981631210884826001129720,
])  # fmt: skip


def _kronrod_nodes(a: float, b: float, depth: int) -> np.ndarray:
    """The 21 nodes of [a, b] and of its bisections down to ``depth``, as QUADPACK forms them."""
    out = []
    intervals = [(a, b)]
    for _ in range(depth + 1):
        nxt = []
        for lo, hi in intervals:
            centr, hlgth = 0.5 * (lo + hi), 0.5 * (hi - lo)
            absc = hlgth * _XGK21
            out.extend([np.array([centr]), centr - absc, centr + absc])
            mid = 0.5 * (lo + hi)
            nxt += [(lo, mid), (mid, hi)]
        intervals = nxt
    return np.concatenate(out)


class _Shoe:
    """u, v, u''+u of one shoe's field per unit q, with a cache for quad's scalar nodes.

    quad calls the integrand one ψ at a time, and every entry on this arc asks for the same
    nodes; the cache (pre-filled, vectorised, at the Gauss–Kronrod nodes of the arc and its
    first bisections) makes the shapes cost one NumPy call per derivative instead of one per
    node and entry. It changes no value: a cached node holds exactly what a direct call gives.
    """

    def __init__(self, field: str, family: str, h: float, lam1: float, lam3: float):
        self.field, self.family, self.h, self.lam1, self.lam3 = field, family, h, lam1, lam3
        self._cache: dict[float, tuple[float, float, float]] = {}
        self.kappa = 0.0
        if field == "radial" and family == "antisymmetric":
            from scipy.integrate import quad

            # κ makes ∫ v = 0; for the symmetric family ∫₀^ψ Φ is odd and κ = 0.
            scale = abs(self._phi(np.linspace(-h, h, 65), -1)).max() * 2 * h
            self.kappa = quad(
                lambda t: float(self._phi(t, -1)), -h, h, epsabs=5e-14 * scale, epsrel=0.0, limit=200
            )[0] / (2 * h)
        nodes = _kronrod_nodes(-h, h, 3)
        for x, *vals in zip(nodes.tolist(), *(v.tolist() for v in self._fields(nodes))):
            self._cache[x] = tuple(vals)

    def _phi(self, psi, k: int):
        return mode_shape(psi, self.lam1, self.lam3, self.h, self.family, derivative=k)

    def fields(self, psi):
        """(u, v, u'' + u) at ψ (array or scalar)."""
        if isinstance(psi, float):
            hit = self._cache.get(psi)
            if hit is None:
                hit = self._cache[psi] = tuple(float(x) for x in self._fields(psi))
            return hit
        return self._fields(np.asarray(psi, float))

    def _fields(self, psi):
        if self.field == "paper":
            d1, d3 = self._phi(psi, 1), self._phi(psi, 3)
            return -d1, self._phi(psi, 0), -(d3 + d1)
        d0 = self._phi(psi, 0)
        return d0, self.kappa - self._phi(psi, -1), self._phi(psi, 2) + d0


@dataclass(frozen=True)
class Definition:
    """One integral: ∫_a^b f, with f vectorised over ψ (or φ), times ``scale``."""

    a: float
    b: float
    f: _Integrand
    scale: float


def definitions(field: str, family: str, **args) -> dict[tuple[str, int, int], list[Definition]]:
    """The integral definitions of every nonzero entry: {(matrix, i, j): [pieces]}.

    The value of an entry is Σ pieces scale·∫_a^b f. Exposed for the benchmark and for tests
    that want the integrands themselves; most callers want :func:`entries`.
    """
    p = _check(field, family, args)
    S = p["S"]
    out: dict[tuple[str, int, int], list[Definition]] = {}

    def add(key, a, b, f, scale=1.0):
        out.setdefault(key, []).append(Definition(a, b, f, scale))

    # Drum over the whole ring: ∂u_d/∂q_d = (sin Sφ, −cos Sφ), ∂v_d = (cos Sφ, sin Sφ)/S,
    # ∂(u_d''+u_d) = (1 − S²)·∂u_d.
    du = (lambda x: np.sin(S * x), lambda x: -np.cos(S * x))
    dv = (lambda x: np.cos(S * x) / S, lambda x: np.sin(S * x) / S)
    m_d = p["drum_radius"] * p["drum_rho"] * p["drum_area"]
    k_d = p["drum_E"] * p["drum_inertia"] / p["drum_radius"] ** 3
    for i in range(2):
        for j in range(2):
            add(("M", 2 + i, 2 + j), 0.0, 2 * math.pi,
                lambda x, i=i, j=j: du[i](x) * du[j](x) + dv[i](x) * dv[j](x), m_d)
            add(("K", 2 + i, 2 + j), 0.0, 2 * math.pi,
                lambda x, i=i, j=j: (1 - S * S) ** 2 * du[i](x) * du[j](x), k_d)

    for n, key in enumerate(_SHOE_KEYS):
        h, P = p[f"{key}_half_arc"], p[f"{key}_mid"]
        shoe = _Shoe(field, family, h, p[f"{key}_lam1"], p[f"{key}_lam3"])
        add(("M", n, n), -h, h, lambda x, s=shoe: s.fields(x)[0] ** 2 + s.fields(x)[1] ** 2,
            p[f"{key}_radius"] * p[f"{key}_rho"] * p[f"{key}_area"])
        add(("K", n, n), -h, h, lambda x, s=shoe: s.fields(x)[2] ** 2,
            p[f"{key}_E"] * p[f"{key}_inertia"] / p[f"{key}_radius"] ** 3)
        # ∂_i(u_s − u_d) and ∂_i(v_d − v_s) on this arc, for the coordinates that move it (the
        # other shoe's coordinate does not: its entries on this arc are exact zeros).
        gap_u = {n: lambda x, s=shoe: s.fields(x)[0],
                 2: lambda x, P=P: -np.sin(S * (P + x)),
                 3: lambda x, P=P: np.cos(S * (P + x))}
        slip_v = {n: lambda x, s=shoe: -s.fields(x)[1],
                  2: lambda x, P=P: np.cos(S * (P + x)) / S,
                  3: lambda x, P=P: np.sin(S * (P + x)) / S}
        for i in (n, 2, 3):
            for j in (n, 2, 3):
                add(("A", i, j), -h, h, lambda x, f=gap_u[i], g=gap_u[j]: f(x) * g(x), -1.0)
                add(("B", i, j), -h, h, lambda x, f=slip_v[i], g=gap_u[j]: f(x) * g(x), 1.0)
    return out


def _assemble(values: dict[tuple[str, int, int], float]):
    mats = {m: np.zeros((4, 4)) for m in "MKAB"}
    for (m, i, j), v in values.items():
        mats[m][i, j] = v
    return mats["M"], mats["K"], mats["A"], mats["B"]


@lru_cache(maxsize=8)
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def _gauss(d: Definition, n: int = _GAUSS_NODES, absolute: bool = False) -> float:
    x, w = _legendre(n)
    mid, half = 0.5 * (d.a + d.b), 0.5 * (d.b - d.a)
    y = d.f(mid + half * x)
    if absolute:
        y = np.abs(y)
    return abs(d.scale) * half * float(w @ y) if absolute else d.scale * half * float(w @ y)


def magnitudes(field: str, family: str, **args):
    """(M, K, A, B) of ∫|integrand| per entry (sum over arcs), by 200-node Gauss–Legendre.

    |integrand| has kinks, so this is good to a few digits only — enough as the scale of a
    relative tolerance ("error / ∫|integrand|").
    """
    defs = definitions(field, family, **args)
    return _assemble({k: sum(_gauss(d, absolute=True) for d in ds) for k, ds in defs.items()})


def gauss_entries(field: str, family: str, nodes: int = _GAUSS_NODES, **args):
    """(M, K, A, B) by fixed ``nodes``-point Gauss–Legendre per arc: a fast second opinion."""
    defs = definitions(field, family, **args)
    return _assemble({k: sum(_gauss(d, nodes) for d in ds) for k, ds in defs.items()})


def entries(field: str, family: str, *, tolerance: float = 5e-14, **args):
    """(M, K, A, B) at one parameter point by ``scipy.integrate.quad`` of the definitions.

    ``field`` ∈ {"paper", "radial"}, ``family`` ∈ {"symmetric", "antisymmetric"}; ``args`` are
    the 24 kernel arguments by name (scalars, SI, radians). Each integral is asked for an
    absolute error of ``tolerance`` × ∫|integrand| (a relative request would never converge for
    entries that vanish by parity; QUADPACK floors its own error estimate at 50 ε ∫|integrand|
    ≈ 1.1e-14, so 5e-14 is about the tightest request it can confirm — the actual error of the
    converged Gauss–Kronrod rule on these smooth integrands is ~1e-16).

    Returns four 4×4 float arrays; A, B exclude L and μ. Raises InputError on a bad field or
    family or a missing/unknown argument. Cost: ~10 ms per point (about 50 integrals).
    """
    from scipy.integrate import quad

    defs = definitions(field, family, **args)
    values = {}
    for key, ds in defs.items():
        total = 0.0
        for d in ds:
            floor = tolerance * max(_gauss(d, 64, absolute=True) / abs(d.scale), 1e-300)
            val, _ = quad(lambda x, f=d.f: float(f(x)), d.a, d.b, epsabs=floor, epsrel=0.0, limit=200)
            total += d.scale * val
        values[key] = total
    return _assemble(values)
