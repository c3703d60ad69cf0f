"""The Ritz :class:`~brakegen.system.System` from the generated block kernels, for one design or many.

:func:`assemble` has the signature and the meaning of :func:`brakegen.ritz_quadrature.assemble`
(the reference of record, which integrates the definitions by Gauss–Legendre quadrature);
:func:`assemble_batch` does the same for N designs at once (:class:`Designs`: one array of N
values per parameter) and returns a System whose matrices are (N, n, n) and whose L is (N,).

How (SPEC §10; the block kinds are derived in ``derivations/blocks/kinds.py`` and emitted as the
package ``brakegen_blocks``):

- every coordinate of the layout has a *type* (``flexural_<family>``, ``rigid_x|y|rotation``,
  ``ring_sin``, ``ring_cos``, ``breathing``) and slot values (shoe λ1, λ3 and the shape
  coefficient c; drum order S and amplitudes X, Y), per design;
- on each shoe's arc, every ordered pair (row i, column j) of the coordinates that move it (that
  shoe's and the drum's) is one *arc block*: its A and B (and, for two shoe coordinates, M and
  K) go to entry (i, j). Two shoe coordinates: the kind ``arc_<type i>__<type j>[__<shoe
  field>]``; M, K and A are symmetric, so a kind with only those is evaluated for i ≤ j (and
  its transposed kind not at all) and mirrored;
- a pair with a drum coordinate is *factored* (the factored kinds of ``kinds.py``): a drum
  coordinate's gap g = −u and slip w = v^c are one atom sin(Sφ) or cos(Sφ) times a coefficient
  (``drum_weights_<type>``, per coordinate and design), so drum × drum A = −g_i g_j ∫ atom·atom
  and B = w_i g_j ∫ atom·atom, where the atom products reduce (product to sum) to ∫ cos kφ and
  ∫ sin kφ at the integer frequencies k = |S ± S′| (``arc_trig_integral``: 25 frequencies
  instead of 47² pairs, summed over both arcs since the coefficients are the arcs' own);
  shoe × drum A, B are the drum coefficient times a moment ∫ g_i·atom, ∫ w_i·atom of the shoe
  coordinate at the drum order (``moment_<type>[__<field>]``, per shoe coordinate and order,
  its sin/cos/tanh computed once per coordinate and per order and passed in). A kernel point
  per (coordinate, order) or per frequency instead of one per pair: 904 points per design for
  the 77-coordinate reference basis instead of 7633 (``bench/ritz_assembly.py``);
- the drum's own M and K are *circle blocks* ``circle_<type>`` between coordinates of one type and
  order (others are orthogonal over the circle); K_membrane counts for the extensible drum only;
- a support spring (k_r, k_t) at a shoe end adds k_r u_i u_j + k_t v_i v_j to K_sup, with u, v
  at the end from the *end kinds* ``end_<type>[__<shoe field>]``.

The pairs are grouped by kind — over both arcs and every design — and each kind's kernel is called
once with arrays (a loop over kinds, none over entries); structurally zero outputs and kinds are
skipped (``brakegen_blocks.SIGNATURES[kind]["zero"]``). Every entry is filled by one assignment
from precomputed flat indices (each is one pair on one arc: no addition, no ``np.add.at``).
Every index comes from the layout, never a literal; the plan of a layout is computed once and
cached (the last layout by identity).

Characteristic values come from :func:`brakegen.shoe.characteristic_values` (vectorised: one
call per family for all its modes and the designs' distinct arcs; remembered for a few distinct
arcs, :data:`CACHED_ARCS`), the extensible
drum's amplitudes from the same 2×2 eigenproblem as
:func:`brakegen.ritz_quadrature.drum_amplitudes`, solved for all designs at once.

Units and signs: those of :mod:`brakegen.system` (M q̈ + (K + K_sup − L A − μ L B) q = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Mapping, Sequence

import numpy as np

import brakegen_blocks
from brakegen import shoe as shoe_beam
from brakegen.errors import InputError
from brakegen.layout import FAMILIES, SHOES, Dof, DofLayout
from brakegen.params import Brake
from brakegen.ritz_quadrature import FRICTION_AT, _check_supports
from brakegen.system import System

#: The parameters of one design (:class:`Designs`), SI units, angles in radians.
DRUM_KEYS = ("drum.E", "drum.rho", "drum.area", "drum.inertia", "drum.radius")
SHOE_FIELDS = ("E", "rho", "area", "inertia", "radius", "half_arc", "mid")
KEYS = DRUM_KEYS + tuple(f"{s}.{f}" for s in SHOES for f in SHOE_FIELDS) + (
    "lining.contact_radius", "lining.stiffness")


@dataclass(frozen=True)
class Designs:
    """N designs: ``values[key]`` a float array (N,) for every key of :data:`KEYS` — drum E (Pa),
    rho (kg/m³), area (m²), inertia (m⁴), radius (m); per shoe the same plus half_arc and mid
    (rad: half the opening angle, drum angle of the arc middle); the lining's contact radius r_c
    (m) and stiffness L (N/m per rad) — and the characteristic-value ``method`` of all of them."""

    values: Mapping[str, np.ndarray]
    method: str = "exact"

    def __post_init__(self):
        missing = [k for k in KEYS if k not in self.values]
        unknown = sorted(set(self.values) - set(KEYS))
        if missing or unknown:
            raise InputError(f"Designs: missing keys {missing}, unknown keys {unknown}; needed: {', '.join(KEYS)}")
        arrays = {k: np.atleast_1d(np.asarray(self.values[k], dtype=float)) for k in KEYS}
        sizes = {a.shape for a in arrays.values()}
        if len(sizes) != 1 or len(next(iter(sizes))) != 1:
            raise InputError(f"Designs: every value must be a 1-d array of one length N; got shapes {sorted(sizes)}")
        for k, a in arrays.items():
            if not np.all(np.isfinite(a)):
                raise InputError(f"Designs: {k} has a non-finite value")
            if not k.endswith(".mid") and not np.all(a > 0.0):  # the arc middles are any angle
                raise InputError(f"Designs: {k} = {float(a[~(a > 0.0)][0])!r} must be > 0")
        object.__setattr__(self, "values", arrays)

    @property
    def n(self) -> int:
        """N, the number of designs."""
        return self.values[KEYS[0]].size

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]

    @classmethod
    def from_brakes(cls, brakes: Sequence[Brake]) -> "Designs":
        """The designs of ``brakes`` (all with the same ``model.method``)."""
        brakes = list(brakes)
        if not brakes:
            raise InputError("Designs.from_brakes: no brake given")
        methods = {b.model.method for b in brakes}
        if len(methods) != 1:
            raise InputError(f"Designs.from_brakes: the brakes mix characteristic-value methods {sorted(methods)}")

        def get(b: Brake, key: str) -> float:
            part, name = key.split(".")
            if part == "lining":
                return b.lining.contact_radius if name == "contact_radius" else b.lining.stiffness
            return getattr(getattr(b, part), name)

        values = {k: np.array([float(get(b, k)) for b in brakes]) for k in KEYS}
        if all(np.isfinite(v).all() and (k.endswith(".mid") or (v > 0.0).all()) for k, v in values.items()):
            out = object.__new__(cls)  # the checks of __post_init__ hold: skip its copies
            object.__setattr__(out, "values", values)
            object.__setattr__(out, "method", methods.pop())
            return out
        return cls(values, methods.pop())  # its message names the bad value

    def replace(self, **values) -> "Designs":
        """A copy with some values replaced (keyword: the key with "." as "__", e.g.
        ``lining__stiffness=array``); arrays broadcast to N."""
        new = dict(self.values)
        for name, v in values.items():
            key = name.replace("__", ".")
            if key not in KEYS:
                raise InputError(f"Designs.replace: unknown key {key!r}; allowed: {', '.join(KEYS)}")
            a = np.asarray(v, dtype=float)
            if a.shape not in ((), (self.n,)):
                raise InputError(f"Designs.replace: {key} has shape {a.shape}; every value must be a 1-d array of "
                                 f"one length N = {self.n} (or one number)")
            new[key] = np.broadcast_to(a, (self.n,)).copy()
        return Designs(new, self.method)


# --------------------------------------------------------------------------- the plan of a layout


def coordinate_type(dof: Dof) -> str:
    """The block-kind type of a coordinate (module docstring)."""
    if dof.component == "drum":
        return "breathing" if dof.kind == "breathing" else f"ring_{dof.phase}"
    if dof.kind == "rigid":
        return f"rigid_{dof.motion}"
    return f"flexural_{dof.family}"


def _flex(t: str) -> bool:
    return t.startswith("flexural")


def arc_kind_name(ti: str, tj: str, shoe_field: str) -> str:
    """The kernel of the arc block of row type ``ti``, column type ``tj``."""
    return f"arc_{ti}__{tj}" + (f"__{shoe_field}" if _flex(ti) or _flex(tj) else "")


def end_kind_name(t: str, shoe_field: str) -> str:
    return f"end_{t}" + (f"__{shoe_field}" if _flex(t) else "")


@dataclass(frozen=True)
class _Call:
    """One kernel call: ``kind``, the pairs' arc (index into SHOES), row and column coordinates
    (pairs within one arc are distinct) and the live outputs."""

    kind: str
    arc: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    outputs: tuple[str, ...]  # the outputs that are not structurally zero


def _live_outputs(kind: str) -> tuple[str, ...]:
    sig = brakegen_blocks.SIGNATURES[kind]
    return tuple(o for o in sig["outputs"] if o not in sig["zero"])


@dataclass(frozen=True)
class _Drum:
    """The factored drum terms of a layout (``derivations/blocks/kinds.py``, factored kinds).

    Atoms: sin(Sφ), cos(Sφ) for every drum order S of the layout, atom ``2·r + t`` for the r-th
    order (t = 0 sin, 1 cos). Each drum coordinate's gap and slip are one atom times a
    coefficient (``drum_weights_<type>``): ``weights`` lists per drum type its kernel, the
    positions (into ``coords``) of its coordinates and the live outputs; ``gap_atom`` and
    ``slip_atom`` the atom of each coordinate (any for the breathing one, whose slip is 0).
    ``frequencies``: the integer k = |S − S′| and S + S′ of every pair of orders; the integral
    of a product of two atoms is ½(±∫ f(k₋φ) ± ∫ f(k₊φ)) (product to sum), two rows of a table
    of the signed frequency integrals (``dd_*``). ``moments``: per shoe coordinate type its kernel, the
    layout indices of its coordinates, their arcs and the live outputs; the shoe coordinates'
    positions in the moment table are ``shoe_coords``."""

    coords: np.ndarray
    orders: np.ndarray
    weights: tuple
    gap_atom: np.ndarray
    slip_atom: np.ndarray
    frequencies: np.ndarray
    moments: tuple
    shoe_coords: np.ndarray
    shoe_arc: np.ndarray
    # flat (i·n + j) targets and rows of the integral table, in one order, for _factored's
    # gathers: drum × drum A on i ≤ j (and its mirror), B on every pair
    dd_upper: tuple
    dd_upper_target: tuple
    dd_mirror: np.ndarray
    dd_gap_gap: tuple
    dd_target: np.ndarray
    dd_slip_gap: tuple
    sd_target: np.ndarray
    ds_target: np.ndarray
    sd_gap: np.ndarray
    ds_slip: np.ndarray
    sd_drum: np.ndarray


@dataclass(frozen=True)
class _Plan:
    """Everything :func:`_assemble` needs of a layout, computed once per layout (cached):

    the kernel calls of the shoe × shoe arc blocks (``arcs``; per call ``mirrors``: per output
    the pairs whose transposed entry takes the same value), ``circles`` and ``ends``;
    ``scatter[m]``: the flat entries (i·n + j) of matrix m that the arc calls' live outputs
    and their mirrors fill, in call order (all distinct, so one fancy-index assignment per
    matrix takes them all); ``circle_scatter``: the same for the circle calls (each drum
    pair in one kind); ``factored``: the blocks with a drum coordinate (:class:`_Drum`); the
    drum's coordinates; per (shoe, family) the flexural coordinates and their mode numbers;
    each shoe's coordinates."""

    arcs: tuple[_Call, ...]
    mirrors: tuple[dict, ...]
    circles: tuple[_Call, ...]
    ends: tuple[_Call, ...]
    scatter: dict
    circle_scatter: np.ndarray
    factored: _Drum | None
    drum: np.ndarray
    flexural: tuple[tuple[str, str, np.ndarray, tuple[int, ...]], ...]
    shoe: dict


_ATOMS = ("sin", "cos")


def _live_one(kind: str, prefix: str) -> str | None:
    """The one live output of ``kind`` named ``prefix`` + an atom (None if all are zero)."""
    live = [o for o in _live_outputs(kind) if o.startswith(prefix)]
    if len(live) > 1:
        raise AssertionError(f"{kind}: more than one live {prefix}* output; the factored plan needs one")
    return live[0] if live else None


def _drum_plan(layout: DofLayout, types: list[str], drum: list[int], shoe: dict) -> _Drum | None:
    if not drum:
        return None
    n = layout.size
    orders = np.array(sorted({layout[i].order for i in drum}), dtype=np.intp)
    where = {int(S): r for r, S in enumerate(orders)}
    n_atoms = 2 * orders.size
    gap_atom = np.zeros(len(drum), np.intp)
    slip_atom = np.zeros(len(drum), np.intp)
    weights = []
    for t in dict.fromkeys(types[i] for i in drum):
        kind = f"drum_weights_{t}"
        pos = np.array([p for p, i in enumerate(drum) if types[i] == t], dtype=np.intp)
        gap, slip = _live_one(kind, "gap_on_"), _live_one(kind, "slip_on_")
        for p in pos:
            r = where[layout[drum[p]].order]
            gap_atom[p] = 2 * r + _ATOMS.index(gap.rpartition("_")[2])
            if slip is not None:
                slip_atom[p] = 2 * r + _ATOMS.index(slip.rpartition("_")[2])
        weights.append((kind, pos, gap, slip))
    # product-to-sum: t(Sφ) t′(S′φ) = ½[c₋ f(k₋φ) + c₊ f(k₊φ)] with k∓ = S ∓ S′ (∫ sin of a
    # negative k is −∫ sin of |k|): per atom pair (a, b) the two frequencies, which integral
    # (cos or sin) and the signs
    S_a = np.repeat(orders, 2)
    t_a = np.tile(np.arange(2), orders.size)  # 0 sin, 1 cos
    Sa, Sb = np.meshgrid(S_a, S_a, indexing="ij")
    ta, tb = np.meshgrid(t_a, t_a, indexing="ij")
    k_minus, k_plus = np.abs(Sa - Sb), Sa + Sb
    frequencies = np.unique(np.concatenate([k_minus.ravel(), k_plus.ravel()]))
    fm, fp = np.searchsorted(frequencies, k_minus), np.searchsorted(frequencies, k_plus)
    sign = np.sign(Sa - Sb)
    use_sin = ta != tb  # sin·cos and cos·sin integrate sin of k∓; sin·sin and cos·cos cos of k∓
    c_minus = np.where(use_sin, np.where(ta == 0, sign, -sign), 1).ravel()
    c_plus = np.where(use_sin, 1, np.where(ta == 0, -1, 1)).ravel()
    # as rows of the table [½∫cos; −½∫cos; ½∫sin; −½∫sin; 0] (5 blocks of the K frequencies,
    # the last one row): an atom pair's integral is the sum of two rows
    K = frequencies.size
    base = np.where(use_sin.ravel(), 2 * K, 0)
    first = np.where(c_minus == 0, 4 * K, base + fm.ravel() + np.where(c_minus < 0, K, 0))
    second = base + fp.ravel() + np.where(c_plus < 0, K, 0)
    d = np.array(drum, dtype=np.intp)
    upper_i, upper_j = np.triu_indices(len(drum))
    gap_gap = gap_atom[upper_i] * n_atoms + gap_atom[upper_j]
    slip_gap = (slip_atom[:, None] * n_atoms + gap_atom[None, :]).ravel()
    dd_upper = (d[upper_i] * n + d[upper_j], d[upper_j] * n + d[upper_i])
    shoe_coords = np.concatenate([shoe[name] for name in SHOES]).astype(np.intp)
    shoe_arc = np.concatenate([np.full(shoe[name].size, a, np.intp) for a, name in enumerate(SHOES)])
    pos_of = {int(i): p for p, i in enumerate(shoe_coords)}
    moments = []
    for t in dict.fromkeys(types[int(i)] for i in shoe_coords):
        kind = "moment_" + t + (f"__{layout.shoe_field}" if _flex(t) else "")
        rows = np.array([i for i in shoe_coords if types[int(i)] == t], dtype=np.intp)
        moments.append((kind, rows, np.array([pos_of[int(i)] for i in rows], np.intp), _live_outputs(kind)))
    sp_, dp = np.meshgrid(np.arange(shoe_coords.size), np.arange(len(drum)), indexing="ij")
    return _Drum(
        coords=d, orders=orders, weights=tuple(weights), gap_atom=gap_atom, slip_atom=slip_atom,
        frequencies=frequencies.astype(float), moments=tuple(moments),
        shoe_coords=shoe_coords, shoe_arc=shoe_arc, dd_upper=(upper_i, upper_j), dd_upper_target=dd_upper,
        dd_mirror=np.flatnonzero(upper_i < upper_j),
        dd_gap_gap=(first[gap_gap], second[gap_gap]), dd_target=(d[:, None] * n + d[None, :]).ravel(),
        dd_slip_gap=(first[slip_gap], second[slip_gap]),
        sd_target=(shoe_coords[sp_] * n + d[dp]).ravel(), ds_target=(d[dp] * n + shoe_coords[sp_]).ravel(),
        sd_gap=(sp_ * n_atoms + gap_atom[dp]).ravel(), ds_slip=(sp_ * n_atoms + slip_atom[dp]).ravel(),
        sd_drum=dp.ravel())


_LAST_PLAN: tuple = (None, None)  # (layout, plan) of the last call: no hash of the layout's Dofs


def _plan(layout: DofLayout) -> _Plan:
    """The :class:`_Plan` of ``layout`` (cached; the last one by identity, others by equality).
    One tuple, read and replaced whole: safe when threads assemble different layouts."""
    global _LAST_PLAN
    last = _LAST_PLAN
    if last[0] is layout:
        return last[1]
    plan = _plan_of(layout)
    _LAST_PLAN = (layout, plan)
    return plan


@lru_cache(maxsize=64)
def _plan_of(layout: DofLayout) -> _Plan:
    """The :class:`_Plan` of ``layout``: the pairs of every kind, from the layout's lookups."""
    n = layout.size
    types = [coordinate_type(d) for d in layout]
    drum = [int(i) for i in layout.indices(component="drum")]
    shoe = {name: layout.indices(component=name) for name in SHOES}
    arc_pairs: dict[str, list[list[tuple[int, int]]]] = {}
    for a, name in enumerate(SHOES):
        on_arc = [int(i) for i in shoe[name]]  # pairs with a drum coordinate: the factored kinds
        for i in on_arc:
            for j in on_arc:
                kind = arc_kind_name(types[i], types[j], layout.shoe_field)
                arc_pairs.setdefault(kind, [[] for _ in SHOES])[a].append((i, j))
    # M, K and A are symmetric (A = −∫ g g, over one arc): a kind whose live outputs are all
    # symmetric is evaluated for i ≤ j only (same types) and its transpose kind not at all; the
    # mirrored entries take the same values (``mirror``). B (∫ w g) is not symmetric.
    symmetric = {"M", "K", "A"}
    arc_calls, mirrors = [], []
    for kind, per_arc in arc_pairs.items():
        live = _live_outputs(kind)
        if not live:
            continue
        ti, _, rest = kind[4:].partition("__")
        tj = rest.partition("__")[0]
        other = arc_kind_name(tj, ti, layout.shoe_field)
        if ti != tj and other in arc_pairs and set(live) <= symmetric and set(live) <= set(_live_outputs(other)) \
                and other < kind:
            continue  # the transpose of `other`, which is evaluated (other < kind: one of the two)
        mirror_kind = ti != tj and other in arc_pairs and set(_live_outputs(other)) <= symmetric \
            and set(_live_outputs(other)) <= set(live) and kind < other
        if ti == tj and set(live) <= symmetric:
            per_arc = [[(i, j) for i, j in pairs if i <= j] for pairs in per_arc]
        call = _calls_of(kind, per_arc, live)
        arc_calls.append(call)
        if ti == tj and set(live) <= symmetric:
            sel = np.flatnonzero(call.rows < call.cols)
            mirrors.append({name: sel for name in live})
        elif mirror_kind:
            mirrors.append({name: np.arange(call.rows.size) for name in _live_outputs(other)})
        else:
            mirrors.append({})
    # flat targets (i·n + j) of every live output, then of its mirrored entries, in call order:
    # all distinct (an entry is one pair on one arc), so one assignment per matrix fills them
    scatter: dict[str, list[np.ndarray]] = {m: [] for m in ("M", "K", "A", "B")}
    for call, mirror in zip(arc_calls, mirrors):
        for name in call.outputs:
            scatter[name].append(call.rows * n + call.cols)
            if name in mirror:
                sel = mirror[name]
                scatter[name].append(call.cols[sel] * n + call.rows[sel])
    scatter = {m: np.concatenate(p) if p else np.zeros(0, np.intp) for m, p in scatter.items()}
    for m, idx in scatter.items():
        assert np.unique(idx).size == idx.size, f"{m}: an entry filled twice"
    circle_pairs: dict[str, list[tuple[int, int]]] = {}
    for i in drum:
        for j in drum:
            if types[i] == types[j] and layout[i].order == layout[j].order:
                circle_pairs.setdefault(f"circle_{types[i]}", []).append((i, j))
    circle_calls = tuple(_calls_of(k, [p], _live_outputs(k)) for k, p in circle_pairs.items())
    circle_scatter = (np.concatenate([c.rows * n + c.cols for c in circle_calls]) if circle_calls
                      else np.zeros(0, np.intp))
    end_pairs: dict[str, list[list[tuple[int, int]]]] = {}
    for a, name in enumerate(SHOES):
        for i in shoe[name]:
            kind = end_kind_name(types[int(i)], layout.shoe_field)
            end_pairs.setdefault(kind, [[] for _ in SHOES])[a].append((int(i), int(i)))
    end_calls = tuple(_calls_of(k, p, _live_outputs(k)) for k, p in end_pairs.items())
    flexural = []
    for name in SHOES:
        for family in FAMILIES:
            idx = layout.indices(component=name, kind="flexural", family=family)
            if idx.size:
                flexural.append((name, family, idx, tuple(layout[int(i)].mode for i in idx)))
    return _Plan(tuple(arc_calls), tuple(mirrors), circle_calls, end_calls, scatter, circle_scatter,
                 _drum_plan(layout, types, drum, shoe), np.array(drum, dtype=np.intp), tuple(flexural), shoe)


def _calls_of(kind: str, per_arc: list[list[tuple[int, int]]], live) -> _Call:
    arcs, rows, cols = [], [], []
    for a, pairs in enumerate(per_arc):
        arcs += [a] * len(pairs)
        rows += [p[0] for p in pairs]
        cols += [p[1] for p in pairs]
    as_int = lambda v: np.array(v, dtype=np.intp)  # noqa: E731
    return _Call(kind, as_int(arcs), as_int(rows), as_int(cols), tuple(live))


# --------------------------------------------------------------------------- per-design values


def drum_amplitudes(designs: Designs, layout: DofLayout, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X, Y), arrays (len(indices), N), of the drum coordinates ``indices`` of ``layout`` in
    every design — the convention of :func:`brakegen.ritz_quadrature.drum_amplitudes`, whose
    2×2 eigenproblem (extensible drum) is solved here for all coordinates and designs with one
    batched ``eigh``."""
    N = designs.n
    dofs = [layout[int(i)] for i in indices]
    X = np.empty((len(dofs), N))
    Y = np.empty((len(dofs), N))
    for r, d in enumerate(dofs):
        if d.kind == "breathing":
            X[r], Y[r] = 1.0, 0.0
        elif layout.drum == "inextensible":
            X[r], Y[r] = (1.0 if d.phase == "sin" else -1.0), 1.0 / d.order
    ring = [r for r, d in enumerate(dofs) if d.kind != "breathing" and layout.drum == "extensible"]
    if ring:
        S = np.array([dofs[r].order for r in ring], dtype=float)[:, None]
        sigma = np.array([1.0 if dofs[r].phase == "cos" else -1.0 for r in ring])[:, None]
        R = designs["drum.radius"]
        membrane = (designs["drum.E"] * designs["drum.area"] / R)[None, :]
        bending = (designs["drum.E"] * designs["drum.inertia"] / R**3)[None, :] * S * S
        k = np.empty((len(ring), N, 2, 2))
        k[..., 0, 0] = membrane + bending * S * S
        k[..., 0, 1] = k[..., 1, 0] = membrane * sigma * S + bending * sigma * S
        k[..., 1, 1] = membrane * S * S + bending
        _, vecs = np.linalg.eigh(k)
        upper = np.array([dofs[r].kind != "flexural" for r in ring])[:, None, None]
        vec = np.where(upper, vecs[..., 1], vecs[..., 0])  # (ring, N, 2): flexural the lower mode
        vec = vec / np.abs(vec).max(axis=-1, keepdims=True)
        want = np.array([(1.0 if dofs[r].phase == "sin" else -1.0) if dofs[r].kind == "flexural" else 1.0
                         for r in ring])[:, None]
        vec = np.where((vec[..., 0] * want < 0)[..., None], -vec, vec)
        X[ring], Y[ring] = vec[..., 0], vec[..., 1]
    return X, Y


#: At most this many distinct arcs are solved through the cache of :func:`_solved` (one brake's
#: or a few designs' arcs: the same arcs come back in sweeps and material studies).
CACHED_ARCS = 8


@lru_cache(maxsize=256)
def _solved(arcs: tuple[float, ...], modes: tuple[int, ...], family: str, method: str):
    lam1, lam3 = shoe_beam.characteristic_values(np.array(arcs)[None, :], np.asarray(modes)[:, None],
                                                 family=family, method=method)
    lam1, lam3 = np.asarray(lam1), np.asarray(lam3)
    lam1.flags.writeable = lam3.flags.writeable = False  # shared by every caller of the cache
    return lam1, lam3


def characteristic_values(arc: np.ndarray, modes: Sequence[int], family: str, method: str
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(λ1, λ3), arrays (len(modes), N), of one shoe's modes of one family over the designs'
    arcs (rad): :func:`brakegen.shoe.characteristic_values` (vectorised) on the distinct arcs —
    remembered for up to :data:`CACHED_ARCS` distinct arcs (a pure function of the arc, the
    modes, the family and the method)."""
    unique, where = np.unique(arc, return_inverse=True)
    if unique.size <= CACHED_ARCS:
        lam1, lam3 = _solved(tuple(unique.tolist()), tuple(int(m) for m in modes), family, method)
    else:
        lam1, lam3 = shoe_beam.characteristic_values(unique[None, :], np.asarray(modes)[:, None],
                                                     family=family, method=method)
    return np.asarray(lam1)[:, where], np.asarray(lam3)[:, where]


def _tables(designs: Designs, layout: DofLayout, friction_at: str):
    """Per-coordinate slot values {name: (n, N)}, per-arc values {name: (2, N)} and the drum's
    {name: (1, N)} (coordinates or arcs first, designs last: gathers are contiguous rows)."""
    N, n = designs.n, layout.size
    plan = _plan(layout)
    coord = {name: np.zeros((n, N)) for name in ("lam1", "lam3", "c", "S", "X", "Y")}
    drum_idx = plan.drum
    if drum_idx.size:
        coord["S"][drum_idx] = np.array([layout[int(i)].order for i in drum_idx], dtype=float)[:, None]
        coord["X"][drum_idx], coord["Y"][drum_idx] = drum_amplitudes(designs, layout, drum_idx)
    for family in FAMILIES:  # one solve per family: every mode of it, both shoes' arcs
        groups = [(name, idx, modes) for name, fam, idx, modes in plan.flexural if fam == family]
        if not groups:
            continue
        modes = sorted({m for _, _, ms in groups for m in ms})
        h = np.concatenate([designs[f"{name}.half_arc"] for name, _, _ in groups])
        lam1, lam3 = characteristic_values(2.0 * h, modes, family, designs.method)
        c = shoe_beam.shape_coefficient(lam1, lam3, h[None, :], family)
        for g, (name, idx, ms) in enumerate(groups):
            rows = [modes.index(m) for m in ms]
            cols = slice(g * N, (g + 1) * N)
            coord["lam1"][idx], coord["lam3"][idx], coord["c"][idx] = (
                lam1[rows, cols], lam3[rows, cols], c[rows, cols])
    surface = 1.0 if friction_at == "surface" else 0.0
    r_c = designs["lining.contact_radius"]
    arc = {name: np.stack([designs[f"{s}.{name}"] for s in SHOES])
           for name in ("half_arc", "mid", "radius", "rho", "area", "E", "inertia")}
    arc["offset"] = surface * (r_c[None, :] - arc["radius"])
    arc["drum_radius"] = np.repeat(designs["drum.radius"][None, :], len(SHOES), axis=0)
    arc["drum_offset"] = surface * (r_c[None, :] - arc["drum_radius"])
    drum = {name: designs[f"drum.{name[5:]}"][None, :]
            for name in ("drum_rho", "drum_area", "drum_E", "drum_inertia", "drum_radius")}
    return coord, arc, drum


def _arguments(call: _Call, coord, arc, drum) -> list[np.ndarray]:
    """The kernel's arguments, in its declared order, as (pairs, N) arrays (or (1, N))."""
    out = []
    for name in brakegen_blocks.SIGNATURES[call.kind]["arguments"]:
        stem, _, slot = name.rpartition("_")
        if slot == "i" and stem in coord:
            out.append(coord[stem][call.rows])
        elif slot == "j" and stem in coord:
            out.append(coord[stem][call.cols])
        elif name in drum and call.kind.startswith("circle_"):
            out.append(drum[name])
        elif name == "S":
            out.append(coord["S"][call.rows])
        else:
            out.append(arc[name][call.arc])
    return out


# --------------------------------------------------------------------------- assembly


def _factored(plan: _Drum, coord, arc, drum, N: int, flat: dict) -> None:
    """A and B entries of every pair with a drum coordinate, added into ``flat`` ((n·n, N) per
    matrix): A = −∫ g_i g_j and B = ∫ w_i g_j with each drum field one atom times its
    coefficient (:class:`_Drum`)."""
    K = brakegen_blocks.KERNELS
    n_drum, n_atoms = plan.coords.size, 2 * plan.orders.size
    gap = np.empty((n_drum, N))
    slip = np.zeros((n_drum, N))
    for kind, pos, g, w in plan.weights:
        rows = plan.coords[pos]
        values = dict(zip(brakegen_blocks.SIGNATURES[kind]["outputs"],
                          K[kind](*_factor_arguments(kind, rows, coord, arc, drum))))
        gap[pos] = values[g]
        if w is not None:
            slip[pos] = values[w]
    # ∫ cos kφ, ∫ sin kφ over both arcs (the drum's coefficients are the same on both)
    ic, is_ = K["arc_trig_integral"](arc["half_arc"][:, None, :], arc["mid"][:, None, :],
                                     plan.frequencies[None, :, None])
    half = 0.5 * np.concatenate([ic.sum(axis=0), is_.sum(axis=0)])
    table = np.concatenate([half[:plan.frequencies.size], -half[:plan.frequencies.size],
                            half[plan.frequencies.size:], -half[plan.frequencies.size:], np.zeros((1, N))])
    # (each entry below is filled here only: assignments, no read of the zeros)
    i, j = plan.dd_upper
    first, second = plan.dd_gap_gap
    a = (gap[i] * -gap[j]) * (table[first] + table[second])  # A is symmetric: i ≤ j, then mirrored
    flat["A"][plan.dd_upper_target[0]] = a
    flat["A"][plan.dd_upper_target[1][plan.dd_mirror]] = a[plan.dd_mirror]
    first, second = plan.dd_slip_gap
    flat["B"][plan.dd_target] = (slip[:, None, :] * gap[None, :, :]).reshape(-1, N) * (table[first] + table[second])
    if not plan.shoe_coords.size:
        return
    m_gap = np.zeros((plan.shoe_coords.size, n_atoms, N))
    m_slip = np.zeros((plan.shoe_coords.size, n_atoms, N))
    # the moments' shared values per order and arc (2, orders, N): computed once, not per pair
    S = plan.orders.astype(float)[None, :, None]
    Sh, SP = S * arc["half_arc"][:, None, :], S * arc["mid"][:, None, :]
    per_order = {"sin_order_h": np.sin(Sh), "cos_order_h": np.cos(Sh),
                 "sin_order_mid": np.sin(SP), "cos_order_mid": np.cos(SP)}
    for kind, rows, pos, live in plan.moments:
        arcs = plan.shoe_arc[pos]
        args = _factor_arguments(kind, rows, coord, arc, drum, arcs, plan.orders, per_order)
        values = dict(zip(brakegen_blocks.SIGNATURES[kind]["outputs"], K[kind](*args)))
        for name in live:
            field, _, atom = name.partition("_")
            (m_gap if field == "gap" else m_slip)[pos, _ATOMS.index(atom)::2] = values[name]
    m_gap, m_slip = m_gap.reshape(-1, N), m_slip.reshape(-1, N)
    g_d = gap[plan.sd_drum]
    a = -g_d * m_gap[plan.sd_gap]
    flat["A"][plan.sd_target] = a
    flat["A"][plan.ds_target] = a
    flat["B"][plan.sd_target] = g_d * m_slip[plan.sd_gap]
    flat["B"][plan.ds_target] = slip[plan.sd_drum] * m_gap[plan.ds_slip]


#: The moment kinds' per-coordinate shared values (derivations/blocks/kinds.py, SHARED): the
#: function and the slot value whose product with the half arc it takes.
_PER_COORDINATE = {"sin_lam1h_i": (np.sin, "lam1"), "cos_lam1h_i": (np.cos, "lam1"), "tanh_lam3h_i": (np.tanh, "lam3")}


def _factor_arguments(kind, rows, coord, arc, drum, arcs=None, orders=None, per_order=None) -> list[np.ndarray]:
    """Arguments of a weights kernel (rows: drum coordinates, (rows, N)) or a moment kernel
    (rows: shoe coordinates on ``arcs``, against every drum order: (rows, orders, N); the
    per-order shared values from ``per_order``, (2 arcs, orders, N))."""
    out = []
    moment = arcs is not None
    for name in brakegen_blocks.SIGNATURES[kind]["arguments"]:
        stem, _, slot = name.rpartition("_")
        if name in _PER_COORDINATE:
            fn, value = _PER_COORDINATE[name]
            out.append(fn(coord[value][rows] * arc["half_arc"][arcs])[:, None, :])
        elif per_order is not None and name in per_order:
            out.append(per_order[name][arcs])
        elif slot == "i" and stem in coord:
            v = coord[stem][rows]
            out.append(v[:, None, :] if moment else v)
        elif name == "order":
            out.append(orders.astype(float)[None, :, None])
        elif moment:
            out.append(arc[name][arcs][:, None, :])
        else:  # drum_radius, drum_offset: the same on both arcs; half_arc of a kernel without arguments
            out.append(arc[name][:1])
    return out


def _assemble(designs: Designs, layout: DofLayout, friction_at: str, supports) -> tuple[np.ndarray, ...]:
    """M, K, K_sup, A, B of every design, each (N, n, n)."""
    if friction_at not in FRICTION_AT:
        raise InputError(f"friction_at {friction_at!r} is not allowed; allowed: {', '.join(FRICTION_AT)}")
    if not isinstance(layout, DofLayout):
        raise InputError(f"layout {layout!r} is not a DofLayout")
    springs = _check_supports(supports)
    N, n = designs.n, layout.size
    # entries first, designs last (n*n, N): each kind's values scatter as whole rows
    mats = {m: np.zeros((n * n, N)) for m in ("M", "K", "K_sup", "A", "B")}
    plan = _plan(layout)
    coord, arc, drum = _tables(designs, layout, friction_at)
    pieces: dict[str, list[np.ndarray]] = {m: [] for m in plan.scatter}
    for call, mirror in zip(plan.arcs, plan.mirrors):
        values = dict(zip(brakegen_blocks.SIGNATURES[call.kind]["outputs"],
                          brakegen_blocks.KERNELS[call.kind](*_arguments(call, coord, arc, drum))))
        for name in call.outputs:
            pieces[name].append(values[name])
            if name in mirror:
                pieces[name].append(values[name][mirror[name]])
    for name, p in pieces.items():
        if p:  # the plan's entries in the same order: distinct, untouched by anything else
            mats[name][plan.scatter[name]] = np.concatenate(p)
    if plan.factored is not None:
        _factored(plan.factored, coord, arc, drum, N, mats)
    extensible = layout.drum == "extensible"
    m_parts, k_parts = [], []
    for call in plan.circles:
        values = dict(zip(brakegen_blocks.SIGNATURES[call.kind]["outputs"],
                          brakegen_blocks.KERNELS[call.kind](*_arguments(call, coord, arc, drum))))
        m_parts.append(values["M"])
        k = values["K_bending"] + (values["K_membrane"] if extensible else 0.0)
        k_parts.append(k)
    if m_parts:  # drum × drum entries: no arc kind fills M or K there
        mats["M"][plan.circle_scatter] = np.concatenate(m_parts)
        mats["K"][plan.circle_scatter] = np.concatenate(k_parts)
    # (N, n, n) views of the (n*n, N) arrays: no transposing copy (a design's matrix is then
    # strided in memory; LAPACK copies what it needs anyway)
    out = {m: v.T.reshape(N, n, n) for m, v in mats.items()}
    if any(springs[s] for s in SHOES):
        ends = {name: np.zeros((n, N)) for name in ("u_start", "v_start", "u_end", "v_end")}
        for call in plan.ends:
            values = brakegen_blocks.KERNELS[call.kind](*_arguments(call, coord, arc, drum))
            for name, v in zip(brakegen_blocks.SIGNATURES[call.kind]["outputs"], values):
                ends[name][call.rows] = v
        for name in SHOES:
            idx = plan.shoe[name]
            blk = (slice(None),) + np.ix_(idx, idx)
            for end, k in springs[name].items():
                u, v = ends[f"u_{end}"][idx].T, ends[f"v_{end}"][idx].T
                out["K_sup"][blk] += (k["radial"] * u[:, :, None] * u[:, None, :]
                                      + k["tangential"] * v[:, :, None] * v[:, None, :])
    return out["M"], out["K"], out["K_sup"], out["A"], out["B"]


def assemble(brake: Brake, layout: DofLayout, *, friction_at: str = "surface", supports=None) -> System:
    """The :class:`System` of ``brake`` on ``layout`` from the generated block kernels: the same
    arguments and the same matrices as :func:`brakegen.ritz_quadrature.assemble` (to round-off),
    unbatched (n × n; L a float; C None)."""
    M, K, K_sup, A, B = _assemble(Designs.from_brakes([brake]), layout, friction_at, supports)
    return System(layout, M[0], K[0], K_sup[0], A[0], B[0], brake.lining.stiffness, None)


def assemble_batch(designs: Designs | Sequence[Brake], layout: DofLayout, *, friction_at: str = "surface",
                   supports=None) -> System:
    """The Systems of N designs at once (``designs``: :class:`Designs` or a sequence of brakes):
    M, K, K_sup, A, B of shape (N, n, n), L of shape (N,). The matrices are views with the
    designs innermost in memory (``np.ascontiguousarray(system.M[k])`` for one design's own
    contiguous copy). Memory: 5·N·n² doubles for the matrices plus temporaries of about the
    size of one (n², N) matrix (the drum × drum products); assemble 10⁴ designs of 77
    coordinates in chunks of a few hundred (``bench/ritz_assembly.py``)."""
    if not isinstance(designs, Designs):
        designs = Designs.from_brakes(designs)
    M, K, K_sup, A, B = _assemble(designs, layout, friction_at, supports)
    return System(layout, M, K, K_sup, A, B, designs["lining.stiffness"].copy(), None)


__all__ = ["Designs", "KEYS", "assemble", "assemble_batch", "coordinate_type", "arc_kind_name",
           "end_kind_name", "drum_amplitudes", "characteristic_values"]
