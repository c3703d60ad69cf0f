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
skipped (``brakegen_blocks.SIGNATURES[kind]["zero"]``). Every argument of every call is gathered
from one per-design *value table* V (rows, N) — each coordinate's slot values, each arc's and
the drum's values, the per-order sin/cos — by an index computed once per layout (the *plan*,
cached: the last layout by identity, others by equality), so a call costs one gather. Every
entry is filled by one assignment from precomputed flat indices (each is one pair on one arc:
no addition, no ``np.add.at``; for a few designs the arc entries of each matrix are joined and
written at once); the drum × drum and shoe × drum products are computed in place in their
blocks of the matrices where the coordinates are consecutive. Every index comes from the
layout, never a literal.

Kernel back ends (``backend``, :data:`BACKENDS`): the generated NumPy module (always there) or
its compiled twin (:mod:`brakegen.block_library`, ``make blocks``; "auto" takes it when it is
built and passes its checks). The numbers are the same to round-off; the compiled kernels
remove NumPy's per-operation overhead, which is most of one small design's time.

The fused path (compiled library with its plan executor, ``src/brakegen/_c/plan_executor.c``):
the steps after the value table — the kernel calls, the drum products, the mirrors, the
springs and the scatter — are compiled once per layout and supports into an index program
(:class:`_Program`, :func:`_build_program`, cached in the plan) that the generic C executor runs
design by design: per design its kernel outputs and derived values sit in a scratch vector
that stays in cache, each matrix is built in a staging buffer (its structural zeros written
once per call) and copied out whole, so each output entry reaches memory once; no NumPy
temporaries. The program holds only indices and constants (sums of products of scratch
entries, outer-product blocks for the drum × drum and shoe × drum products, zero runs); the
executor knows no matrix or brake. A kernel call whose value-table rows are bit for bit the
previous design's is not rerun (its outputs are still in the scratch vector: a study that
varies a few parameters reruns only the kernels that read them), nor a product none of whose
kernel calls ran; the kernels whose outputs are proportional to a stiffness factor (a shoe's
E·I, the drum's E: :func:`_stiffness_factor`) run with it at 1.0 and their outputs are
multiplied by it, so that a study of materials reruns no kernel. Into :class:`Buffers`
(``assemble_batch(…, out=)``, reused chunk after chunk) a design's structural zeros are
written once, by the first assembly of that program into those buffers; after that only the
runs of nonzero entries are copied out (63 % of the 77-coordinate basis's entries are zeros
for every design). Its sums and products are those of :func:`_fill` in the
same order (round-off apart, sums of several terms: the same numbers to ≤ 1e-15 of each
matrix's largest entry, tests/test_ritz_assembly_fused.py; the stiffness products an ulp or
two apart). Its matrices are C-contiguous
(N, n, n) (each design's contiguous); the NumPy path's are (N, n, n) views of (n·n, N) arrays.

Characteristic values come from :func:`brakegen.shoe.characteristic_values` (vectorised: one
call per family for all its modes and the designs' distinct arcs; remembered for a few distinct
arcs, :data:`CACHED_ARCS`), the extensible drum's amplitudes from the 2×2 eigenproblem of
:func:`brakegen.ritz_quadrature.drum_amplitudes`, solved in closed form for all designs at once
(without E, which scales the whole 2×2 stiffness; one section's remembered by the drum's A, I
and R). What depends on the arcs alone is computed once for designs that share their arcs.

Units and signs: those of :mod:`brakegen.system` (M q̈ + (K + K_sup − L A − μ L B) q = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from operator import attrgetter
from typing import Mapping, Sequence

import numpy as np

import brakegen_blocks
from brakegen import block_library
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


_POSITIVE = np.array([not k.endswith(".mid") for k in KEYS])  # the arc middles are any angle
_GETTERS = tuple(attrgetter(k) for k in KEYS)  # each key is its Brake attribute path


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

        stacked = np.array([[float(get(b)) for b in brakes] for get in _GETTERS])  # (keys, N)
        rows = tuple(stacked)  # views
        values = dict(zip(KEYS, rows))
        if np.isfinite(stacked).all() and (stacked[_POSITIVE] > 0.0).all():
            out = object.__new__(cls)  # the checks of __post_init__ hold: skip its copies
            object.__setattr__(out, "values", values)
            object.__setattr__(out, "method", methods.pop())
            object.__setattr__(out, "_stacked", (stacked, rows))  # the values as one array, for _values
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


def _live_outputs(kind: str) -> tuple[str, ...]:
    sig = brakegen_blocks.SIGNATURES[kind]
    return tuple(o for o in sig["outputs"] if o not in sig["zero"])


def _position(kind: str, output: str) -> int:
    """Where ``output`` comes in the kernel's outputs."""
    return tuple(brakegen_blocks.SIGNATURES[kind]["outputs"]).index(output)


#: The rows of the per-design value table V (rows, N) that every kernel argument is gathered
#: from (:class:`_Rows`): per coordinate (its slots; the moments' shared sin(λ1 h), cos(λ1 h),
#: tanh(λ3 h) of a shoe coordinate on its arc), per arc, the drum's, per (arc, drum order).
COORD_SLOTS = ("lam1", "lam3", "c", "S", "X", "Y", "sin_lam1h", "cos_lam1h", "tanh_lam3h")
ARC_VALUES = ("half_arc", "mid", "radius", "rho", "area", "E", "inertia", "offset", "drum_radius", "drum_offset")
DRUM_VALUES = ("drum_rho", "drum_area", "drum_E", "drum_inertia", "drum_radius")
ORDER_VALUES = ("sin_order_h", "cos_order_h", "sin_order_mid", "cos_order_mid")


@dataclass(frozen=True)
class _Rows:
    """Row numbers of the value table V (rows, N) of one layout: COORD_SLOTS (n rows each, the
    row of coordinate i), ARC_VALUES (one row per arc, index into SHOES), DRUM_VALUES (one
    row each), ORDER_VALUES (per arc, then per drum order of the layout), the orders and the
    frequencies of the factored drum terms (constants), a row of 1.0."""

    n: int
    n_orders: int
    n_frequencies: int

    def coord(self, name, i):
        return COORD_SLOTS.index(name) * self.n + np.asarray(i)

    def arc(self, name, a):
        return len(COORD_SLOTS) * self.n + 2 * ARC_VALUES.index(name) + np.asarray(a)

    def drum(self, name):
        return len(COORD_SLOTS) * self.n + 2 * len(ARC_VALUES) + DRUM_VALUES.index(name)

    def order_value(self, name, a, r):
        base = len(COORD_SLOTS) * self.n + 2 * len(ARC_VALUES) + len(DRUM_VALUES)
        return base + (2 * ORDER_VALUES.index(name) + np.asarray(a)) * self.n_orders + np.asarray(r)

    def order(self, r):
        return self.order_value(ORDER_VALUES[0], 2 * len(ORDER_VALUES), 0) + np.asarray(r)

    def frequency(self, f):
        return self.order(self.n_orders) + np.asarray(f)

    @cached_property
    def one(self) -> int:
        """A row of 1.0 (the fused program's kernel calls with a stiffness factor taken out)."""
        return int(self.frequency(self.n_frequencies))

    @cached_property
    def size(self) -> int:
        return self.one + 1


@dataclass(frozen=True)
class _Call:
    """One kernel call: ``kind`` and, per argument (its declared order) and point, the row of
    the value table it is gathered from (``index``, (arguments, points))."""

    kind: str
    index: np.ndarray
    index_t: np.ndarray  # the same, (points, arguments) contiguous: the compiled kernels' gather

    @property
    def points(self) -> int:
        return self.index.shape[1]


def _call(rows: _Rows, kind: str, i=0, j=0, a=0, r=0, f=0) -> _Call:
    """The :class:`_Call` of ``kind`` at the points given by arrays (or numbers) of the row
    coordinate ``i``, column coordinate ``j``, arc ``a``, drum order ``r`` (its position in
    the layout's orders) and frequency ``f``."""
    circle = kind.startswith("circle_")
    cols = []
    for name in brakegen_blocks.SIGNATURES[kind]["arguments"]:
        stem, _, slot = name.rpartition("_")
        if slot in ("i", "j") and stem in COORD_SLOTS:
            cols.append(rows.coord(stem, i if slot == "i" else j))
        elif name == "S":
            cols.append(rows.coord("S", i))
        elif circle and name in DRUM_VALUES:
            cols.append(rows.drum(name))
        elif name in ORDER_VALUES:
            cols.append(rows.order_value(name, a, r))
        elif name == "order":
            cols.append(rows.order(r))
        elif name == "frequency":
            cols.append(rows.frequency(f))
        elif name in ARC_VALUES:  # (drum_radius, drum_offset: the same on both arcs)
            cols.append(rows.arc(name, a))
        else:
            raise AssertionError(f"{kind}: no row of the value table for its argument {name!r}")
    index = np.stack(np.broadcast_arrays(*cols, np.asarray(i), np.asarray(j), np.asarray(a))[:len(cols)])
    index = np.ascontiguousarray(index.reshape(len(cols), -1), dtype=np.intp)
    return _Call(kind, index, np.ascontiguousarray(index.T))


def _block(rows: np.ndarray, cols: np.ndarray) -> tuple:
    """The index of the sub-block (rows × cols) of an (n, n, N) array: slices where the
    coordinates are consecutive (an assignment is then a block copy), else index arrays."""
    def one(idx):
        idx = np.asarray(idx, dtype=np.intp)
        if idx.size and (np.diff(idx) == 1).all():
            return slice(int(idx[0]), int(idx[-1]) + 1)
        return idx
    r, c = one(rows), one(cols)
    if isinstance(r, np.ndarray) and isinstance(c, np.ndarray):
        return np.ix_(r, c)
    return r, c


_ATOMS = ("sin", "cos")


@dataclass(frozen=True)
class _Drum:
    """The factored drum terms of a layout (``derivations/blocks/kinds.py``, factored kinds).

    Atoms: sin(Sφ), cos(Sφ) for every drum order S of the layout, atom ``2·r + t`` for the r-th
    order (t = 0 sin, 1 cos). Each drum coordinate's gap and slip are one atom times a
    coefficient (``drum_weights_<type>``): ``weights`` lists per drum type its call, the
    positions (into ``coords``) of its coordinates and the positions of its live gap and slip
    outputs (slip None: the breathing coordinate's slip is 0); ``gap_atom``, ``slip_atom``
    the atom of each coordinate. ``trig``: ∫ cos kφ and ∫ sin kφ on both arcs at the integer
    frequencies k = |S − S′|, S + S′ of every pair of orders; the integral of a product of two
    atoms is ½(±∫ f(k₋φ) ± ∫ f(k₊φ)) (product to sum), the sum of rows ``pair_rows`` of the
    table [½∫cos; −½∫cos; ½∫sin; −½∫sin; 0] (per atom pair a·n_atoms + b). ``dd_gap``,
    ``dd_slip_gap``: the atom pair of every drum × drum entry of A (gap × gap, the same pair
    for (p, q) and (q, p): A is exactly symmetric) and B (slip × gap). ``moments``: per shoe
    coordinate type its call (points: its coordinates × the orders), the positions of its live
    outputs and the rows of the moment table (gap/slip × ``shoe_coords`` × atom) they fill.
    ``dd``, ``sd``, ``ds``: the (drum, drum), (shoe, drum), (drum, shoe) blocks (:func:`_block`)."""

    coords: np.ndarray
    orders: np.ndarray
    frequencies: np.ndarray
    weights: tuple
    gap_atom: np.ndarray
    slip_atom: np.ndarray
    trig: _Call
    pair_rows: tuple[np.ndarray, np.ndarray]
    dd_gap: np.ndarray
    dd_slip_gap: np.ndarray
    moments: tuple
    shoe_coords: np.ndarray
    dd: tuple
    sd: tuple
    ds: tuple


def _live_one(kind: str, prefix: str) -> str | None:
    """The one live output of ``kind`` named ``prefix`` + an atom (None if all are zero)."""
    live = [o for o in _live_outputs(kind) if o.startswith(prefix)]
    if len(live) > 1:
        raise AssertionError(f"{kind}: more than one live {prefix}* output; the factored plan needs one")
    return live[0] if live else None


def _frequencies(orders: np.ndarray) -> np.ndarray:
    return np.unique(np.concatenate([np.abs(orders[:, None] - orders[None, :]).ravel(),
                                     (orders[:, None] + orders[None, :]).ravel()]))


def _drum_plan(layout: DofLayout, rows: _Rows, types: list[str], drum: list[int], shoe: dict,
               orders: np.ndarray) -> _Drum | None:
    if not drum:
        return None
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
        weights.append((_call(rows, kind, i=np.array(drum)[pos]), pos, _position(kind, gap),
                        None if slip is None else _position(kind, slip)))
    # product-to-sum: t(Sφ) t′(S′φ) = ½[c₋ f(k₋φ) + c₊ f(k₊φ)] with k∓ = S ∓ S′ (∫ sin of a
    # negative k is −∫ sin of |k|): per atom pair (a, b) the two frequencies, which integral
    # (cos or sin) and the signs
    S_a = np.repeat(orders, 2)
    t_a = np.tile(np.arange(2), orders.size)  # 0 sin, 1 cos
    Sa, Sb = np.meshgrid(S_a, S_a, indexing="ij")
    ta, tb = np.meshgrid(t_a, t_a, indexing="ij")
    k_minus, k_plus = np.abs(Sa - Sb), Sa + Sb
    frequencies = _frequencies(orders)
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
    p, q = np.meshgrid(np.arange(d.size), np.arange(d.size), indexing="ij")
    lo, hi = np.minimum(p, q), np.maximum(p, q)  # A's entry (p, q) from the pair (min, max): symmetric
    shoe_coords = np.concatenate([shoe[name] for name in SHOES]).astype(np.intp)
    shoe_arc = np.concatenate([np.full(shoe[name].size, a, np.intp) for a, name in enumerate(SHOES)])
    pos_of = {int(i): p for p, i in enumerate(shoe_coords)}
    moments = []
    for t in dict.fromkeys(types[int(i)] for i in shoe_coords):
        kind = "moment_" + t + (f"__{layout.shoe_field}" if _flex(t) else "")
        coords = np.array([i for i in shoe_coords if types[int(i)] == t], dtype=np.intp)
        pos = np.array([pos_of[int(i)] for i in coords], np.intp)
        call = _call(rows, kind, i=np.repeat(coords, orders.size), a=np.repeat(shoe_arc[pos], orders.size),
                     r=np.tile(np.arange(orders.size), coords.size))
        # rows of the moment table (gap/slip, shoe coordinate, order, atom t) that its live
        # outputs fill, output-major then point (coordinate-major, then order) as it returns them
        live = _live_outputs(kind)
        field = np.array([0 if name.startswith("gap") else 1 for name in live])[:, None, None]
        atom = np.array([_ATOMS.index(name.rpartition("_")[2]) for name in live])[:, None, None]
        rows_of = ((field * shoe_coords.size + pos[None, :, None]) * orders.size
                   + np.arange(orders.size)[None, None, :]) * 2 + atom
        moments.append((call, np.array([_position(kind, name) for name in live], dtype=np.intp),
                        rows_of.reshape(-1)))
    arcs = np.arange(len(SHOES))
    trig = _call(rows, "arc_trig_integral", a=np.repeat(arcs, K), f=np.tile(np.arange(K), arcs.size))
    return _Drum(
        coords=d, orders=orders, frequencies=frequencies.astype(float), weights=tuple(weights),
        gap_atom=gap_atom, slip_atom=slip_atom, trig=trig, pair_rows=(first, second),
        dd_gap=gap_atom[lo] * n_atoms + gap_atom[hi], dd_slip_gap=slip_atom[p] * n_atoms + gap_atom[q],
        moments=tuple(moments), shoe_coords=shoe_coords,
        dd=_block(d, d), sd=_block(shoe_coords, d), ds=_block(d, shoe_coords))


@dataclass(frozen=True)
class _Plan:
    """Everything :func:`_assemble` needs of a layout, computed once per layout (cached):

    ``rows``, the value table's rows (:class:`_Rows`); ``arcs``: per shoe × shoe kind its call
    and where its live outputs go — (matrix, output position, flat targets i·n + j, and for
    the symmetric ones the points whose transposed entry takes the same value and those
    entries' targets, else None); every entry is filled by exactly one of them (asserted);
    ``scatter``: per matrix the targets of all of them in that order (outputs, then mirrors);
    ``circles``: per drum type its call and targets (M, and K from K_bending [+ K_membrane]);
    ``ends``: per shoe type its call and coordinates; ``factored``: the blocks with a drum
    coordinate (:class:`_Drum`); ``direct``: value-table rows copied from the Designs' stacked
    :data:`KEYS` (dst, src); the drum's coordinates; per (shoe, family) the flexural
    coordinates and their mode numbers; each shoe's coordinates, all of them with their arcs."""

    rows: _Rows
    arcs: tuple
    scatter: dict
    circles: tuple
    ends: tuple
    factored: _Drum | None
    direct: tuple[np.ndarray, np.ndarray]
    drum: np.ndarray
    flexural: tuple[tuple[str, str, np.ndarray, tuple[int, ...]], ...]
    shoe: dict
    shoe_coords: np.ndarray
    shoe_arc: np.ndarray
    drum_modes: _DrumModes
    families: tuple
    value_rows: dict
    arc_rows: np.ndarray  # the rows of the value table that are functions of the arcs alone (_arc_values)
    memo: dict  # one design's drum amplitudes by (A, I, R) of the drum (_values)
    programs: dict  # the fused programs (:class:`_Program`) by the supports' springs (_program)

    def points(self) -> dict[str, int]:
        """Kernel points per design, by group (``bench/ritz_assembly.py``)."""
        f = self.factored
        out = {"shoe x shoe pairs": sum(c.points for c, _ in self.arcs),
               "circle pairs": sum(c.points for c, _ in self.circles)}
        if f is not None:
            out.update({"moments": sum(c.points for c, _, _ in f.moments), "frequency integrals": f.trig.points,
                        "drum weights": sum(c.points for c, _, _, _ in f.weights)})
        return out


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
    orders = np.array(sorted({layout[i].order for i in drum}), dtype=np.intp)
    rows = _Rows(n, orders.size, _frequencies(orders).size if drum else 0)
    arc_pairs: dict[str, list[list[tuple[int, int]]]] = {}
    for a, name in enumerate(SHOES):
        on_arc = [int(i) for i in shoe[name]]  # pairs with a drum coordinate: the factored kinds
        for i in on_arc:
            for j in on_arc:
                kind = arc_kind_name(types[i], types[j], layout.shoe_field)
                arc_pairs.setdefault(kind, [[] for _ in SHOES])[a].append((i, j))
    # M, K and A are symmetric (A = −∫ g g, over one arc): a kind whose live outputs are all
    # symmetric is evaluated for i ≤ j only (same types) and its transpose kind not at all; the
    # mirrored entries take the same values. B (∫ w g) is not symmetric.
    symmetric = {"M", "K", "A"}
    arc_calls = []
    filled: dict[str, list[np.ndarray]] = {m: [] for m in ("M", "K", "A", "B")}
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
        a = np.array([k for k, pairs in enumerate(per_arc) for _ in pairs], dtype=np.intp)
        i = np.array([p[0] for pairs in per_arc for p in pairs], dtype=np.intp)
        j = np.array([p[1] for pairs in per_arc for p in pairs], dtype=np.intp)
        if ti == tj and set(live) <= symmetric:
            mirror = {name: np.flatnonzero(i < j) for name in live}
        elif mirror_kind:
            mirror = {name: np.arange(i.size) for name in _live_outputs(other)}
        else:
            mirror = {}
        routes = []
        for name in live:
            sel = mirror.get(name)
            routes.append((name, _position(kind, name), i * n + j, sel,
                           None if sel is None else j[sel] * n + i[sel]))
            filled[name] += [i * n + j] + ([] if sel is None else [j[sel] * n + i[sel]])
        arc_calls.append((_call(rows, kind, i=i, j=j, a=a), tuple(routes)))
    scatter = {}
    for m, parts in filled.items():
        scatter[m] = idx = np.concatenate(parts) if parts else np.zeros(0, np.intp)
        assert np.unique(idx).size == idx.size, f"{m}: an entry filled twice"
    circle_pairs: dict[str, list[tuple[int, int]]] = {}
    for i in drum:
        for j in drum:
            if types[i] == types[j] and layout[i].order == layout[j].order:
                circle_pairs.setdefault(f"circle_{types[i]}", []).append((i, j))
    circle_calls = []
    for kind, pairs in circle_pairs.items():
        i, j = (np.array(v, dtype=np.intp) for v in zip(*pairs))
        circle_calls.append((_call(rows, kind, i=i, j=j), i * n + j))
    end_coords: dict[str, list[tuple[int, int]]] = {}
    for a, name in enumerate(SHOES):
        for i in shoe[name]:
            end_coords.setdefault(end_kind_name(types[int(i)], layout.shoe_field), []).append((int(i), a))
    end_calls = []
    for kind, coords in end_coords.items():
        i, a = (np.array(v, dtype=np.intp) for v in zip(*coords))
        end_calls.append((_call(rows, kind, i=i, a=a), i))
    flexural = []
    for name in SHOES:
        for family in FAMILIES:
            idx = layout.indices(component=name, kind="flexural", family=family)
            if idx.size:
                flexural.append((name, family, idx, tuple(layout[int(i)].mode for i in idx)))
    dst, src = [], []
    for a, name in enumerate(SHOES):
        for value in ("half_arc", "mid", "radius", "rho", "area", "E", "inertia"):
            dst.append(rows.arc(value, a))
            src.append(KEYS.index(f"{name}.{value}"))
        dst.append(rows.arc("drum_radius", a))
        src.append(KEYS.index("drum.radius"))
    for value in DRUM_VALUES:
        dst.append(rows.drum(value))
        src.append(KEYS.index(f"drum.{value[5:]}"))
    shoe_coords = np.concatenate([shoe[name] for name in SHOES]).astype(np.intp)
    shoe_arc = np.concatenate([np.full(shoe[name].size, a, np.intp) for a, name in enumerate(SHOES)])
    families = []  # per family: its shoes, modes, the value-table rows of λ1, λ3, c and where they come from
    for family in FAMILIES:
        groups = [(name, idx, ms) for name, fam, idx, ms in flexural if fam == family]
        if groups:
            modes = sorted({m for _, _, ms in groups for m in ms})
            targets, pick = [], []
            for g, (_, idx, ms) in enumerate(groups):
                for v, value in enumerate(("lam1", "lam3", "c")):
                    targets += list(rows.coord(value, idx))
                    pick += [(v, modes.index(m), g) for m in ms]
            families.append((family, tuple(name for name, _, _ in groups), modes, np.array(targets, dtype=np.intp),
                             tuple(np.array(k, dtype=np.intp) for k in zip(*pick))))
    d = np.array(drum, dtype=np.intp)
    factored = _drum_plan(layout, rows, types, drum, shoe, orders)
    value_rows = _value_rows(layout, rows, d, shoe_coords, shoe_arc, orders)
    arc_rows = [targets for _, _, _, targets, _ in families]  # what _arc_values writes
    if d.size:
        arc_rows += [np.arange(lo, lo + 2 * factored.orders.size) for _, lo in value_rows["order_blocks"]]
    if shoe_coords.size:
        arc_rows += [value_rows[f"shoe_{name}"] for name in ("sin_lam1h", "cos_lam1h", "tanh_lam3h")]
    return _Plan(rows, tuple(arc_calls), scatter, tuple(circle_calls), tuple(end_calls), factored,
                 (np.array(dst, dtype=np.intp), np.array(src, dtype=np.intp)),
                 d, tuple(flexural), shoe, shoe_coords, shoe_arc, _drum_modes(layout, d), tuple(families),
                 value_rows, np.concatenate(arc_rows + [np.zeros(0, np.intp)]).astype(np.intp), {}, {})


# --------------------------------------------------------------------------- per-design values


@dataclass(frozen=True)
class _DrumModes:
    """What :func:`drum_amplitudes` needs of the layout: the fixed (X, Y) of the breathing and
    the inextensible coordinates (positions ``fixed``), and for the extensible ring's ones
    (positions ``ring``) the order S, σ (+1 "cos", −1 "sin"), whether the mode is the upper
    ("extensional") one and the sign X must have (``want``)."""

    fixed: np.ndarray
    fixed_X: np.ndarray
    fixed_Y: np.ndarray
    ring: np.ndarray
    S: np.ndarray
    sigma: np.ndarray
    upper: np.ndarray
    want: np.ndarray
    orders: np.ndarray  # the distinct S of the ring coordinates, (k, 1)
    order_of: np.ndarray  # the position in `orders` of each ring coordinate's S


def _drum_modes(layout: DofLayout, indices) -> _DrumModes:
    dofs = [layout[int(i)] for i in indices]
    fixed, fx, fy = [], [], []
    for r, d in enumerate(dofs):
        if d.kind == "breathing":
            fixed.append(r), fx.append(1.0), fy.append(0.0)
        elif layout.drum == "inextensible":
            fixed.append(r), fx.append(1.0 if d.phase == "sin" else -1.0), fy.append(1.0 / d.order)
    ring = [r for r, d in enumerate(dofs) if d.kind != "breathing" and layout.drum == "extensible"]
    col = lambda v: np.array(v, dtype=float)[:, None]  # noqa: E731
    orders, order_of = np.unique(np.array([dofs[r].order for r in ring], dtype=float), return_inverse=True)
    return _DrumModes(
        np.array(fixed, dtype=np.intp), col(fx), col(fy), np.array(ring, dtype=np.intp),
        col([dofs[r].order for r in ring]), col([1.0 if dofs[r].phase == "cos" else -1.0 for r in ring]),
        np.array([dofs[r].kind != "flexural" for r in ring], dtype=bool)[:, None],
        col([(1.0 if dofs[r].phase == "sin" else -1.0) if dofs[r].kind == "flexural" else 1.0 for r in ring]),
        orders[:, None], order_of.astype(np.intp).ravel())


def drum_amplitudes(designs: Designs, layout: DofLayout, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X, Y), arrays (len(indices), N), of the drum coordinates ``indices`` of ``layout`` in
    every design — the convention of :func:`brakegen.ritz_quadrature.drum_amplitudes`, whose
    2×2 eigenproblem (extensible drum) is solved here in closed form for all coordinates and
    designs at once (the same vectors to round-off; LAPACK's ``eigh`` per 2×2 cost more than
    the rest of the drum's values)."""
    return _amplitudes(_drum_modes(layout, indices), designs["drum.area"], designs["drum.inertia"],
                       designs["drum.radius"])


def _amplitudes(modes: _DrumModes, area: np.ndarray, inertia: np.ndarray, R: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """(X, Y) (coordinates, N) of the drum sections ``area``, ``inertia``, ``R`` (arrays (N,))."""
    N = R.size
    n = modes.fixed.size + modes.ring.size
    X = np.empty((n, N))
    Y = np.empty((n, N))
    X[modes.fixed], Y[modes.fixed] = modes.fixed_X, modes.fixed_Y
    if modes.ring.size:
        # the stiffness per distinct order S (the four coordinates of an order share it; σ = ±1
        # only flips k01's sign: (m·σ)·S + (b·σ)·S = σ·(m·S + b·S) exactly), then per coordinate;
        # without the drum's E, a factor of the whole 2×2 stiffness that leaves its eigenvectors
        # (so designs that differ in E alone get the same amplitudes to the bit, and the
        # executor reuses what depends on them: the drum weights, the gap and slip products)
        S, sigma, at = modes.orders, modes.sigma, modes.order_of
        membrane = (area / R)[None, :]
        bending = (inertia / R**3)[None, :] * S * S
        k00 = membrane + bending * S * S
        k01 = membrane * S + bending * S
        k11 = membrane * S * S + bending
        t = 0.5 * (k00 - k11)
        r = np.hypot(t, k01)[at]  # (hypot(t, −k) = hypot(t, k))
        t, k01 = t[at], k01[at] * sigma
        # eigenvectors of [[k00, k01], [k01, k11]] with t = (k00 − k11)/2, r = √(t² + k01²):
        # the upper (λ = mean + r) along (r + t, k01) or (k01, r − t), the lower along
        # (k01, −(r + t)) or (t − r, k01) — of each pair the one without cancellation (t ≥ 0:
        # the first, else the second); only the direction matters (scaled and signed below)
        pos = t >= 0.0
        x = np.where(modes.upper, np.where(pos, r + t, k01), np.where(pos, k01, t - r))
        y = np.where(modes.upper, np.where(pos, k01, r - t), np.where(pos, -(r + t), k01))
        scale = np.maximum(np.abs(x), np.abs(y))
        flip = np.where(x * modes.want < 0, -1.0, 1.0) / scale
        X[modes.ring], Y[modes.ring] = x * flip, y * flip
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
    if arc.size <= 64:  # (np.unique's sort costs more than a set of a few floats)
        values = arc.tolist()
        ordered = sorted(set(values))
        unique = np.array(ordered)
        position = {v: k for k, v in enumerate(ordered)}
        where = np.array([position[v] for v in values], dtype=np.intp)
    else:
        unique, where = np.unique(arc, return_inverse=True)
    if unique.size <= CACHED_ARCS:
        lam1, lam3 = _solved(tuple(unique.tolist()), tuple(int(m) for m in modes), family, method)
    else:
        lam1, lam3 = shoe_beam.characteristic_values(unique[None, :], np.asarray(modes)[:, None],
                                                     family=family, method=method)
    return np.asarray(lam1)[:, where], np.asarray(lam3)[:, where]


def _value_rows(layout: DofLayout, rows: _Rows, drum: np.ndarray, shoe_coords: np.ndarray,
                shoe_arc: np.ndarray, orders: np.ndarray) -> dict:
    """The row sets :func:`_values` writes, per layout (computed once, in the plan)."""
    arcs = np.arange(len(SHOES))
    out = {name: rows.arc(name, arcs) for name in ("offset", "radius", "drum_offset", "drum_radius", "half_arc", "mid")}
    out.update({name: rows.coord(name, drum) for name in ("S", "X", "Y")})
    out["S_values"] = np.array([layout[int(i)].order for i in drum], dtype=float)[:, None]
    out["order_blocks"] = tuple((name, int(rows.order_value(name, 0, 0))) for name in ORDER_VALUES)
    out["order"] = rows.order(np.arange(orders.size))
    out["frequency"] = rows.frequency(np.arange(rows.n_frequencies))
    out.update({f"shoe_{name}": rows.coord(name, shoe_coords) for name in ("lam1", "lam3", "sin_lam1h", "cos_lam1h",
                                                                            "tanh_lam3h")})
    out["shoe_half_arc"] = rows.arc("half_arc", shoe_arc)
    return out


def _values(designs: Designs, plan: _Plan, friction_at: str, V: np.ndarray | None = None,
            arcs_known: bool = False) -> np.ndarray:
    """The value table V (rows, N) of :class:`_Rows`: every kernel argument of every design
    (``V``: an earlier table of the same plan and N to overwrite — the rows this writes are
    the same every time, the others stay zero; ``arcs_known``: its designs had these designs'
    arcs, the rows of :func:`_arc_values` are left as they are)."""
    N, rows, at = designs.n, plan.rows, plan.value_rows
    V = np.zeros((rows.size, N)) if V is None else V
    dst, src = plan.direct
    # (from_brakes: valid while each value is its row, a view of it — not after a copy or a pickle)
    stacked, views = designs.__dict__.get("_stacked", (None, ()))
    if stacked is None or views[0].base is not stacked or not all(
            designs.values[k] is row for k, row in zip(KEYS, views)):
        stacked = np.stack([designs.values[k] for k in KEYS])
    V[dst] = stacked[src]
    V[rows.one] = 1.0
    surface = 1.0 if friction_at == "surface" else 0.0
    r_c = designs["lining.contact_radius"]
    V[at["offset"]] = surface * (r_c[None, :] - V[at["radius"]])
    V[at["drum_offset"]] = surface * (r_c[None, :] - V[at["drum_radius"]])
    if plan.drum.size:
        V[at["S"]] = at["S_values"]
        section = np.stack([designs[f"drum.{k}"] for k in ("area", "inertia", "radius")])
        if N == 1 or (section == section[:, :1]).all():
            # one drum section (one design, or a study of materials): its modes computed once
            # and remembered (a pure function of A, I, R; sweeps repeat them)
            key = tuple(section[:, 0].tolist())
            XY = plan.memo.get(key)
            if XY is None:
                if len(plan.memo) >= 16:
                    plan.memo.clear()
                XY = plan.memo[key] = _amplitudes(plan.drum_modes, *section[:, :1])
            V[at["X"]], V[at["Y"]] = XY
        else:
            V[at["X"]], V[at["Y"]] = _amplitudes(plan.drum_modes, *section)
        V[at["order"]] = plan.factored.orders.astype(float)[:, None]
        V[at["frequency"]] = plan.factored.frequencies[:, None]
    arcs = _arcs(designs)
    if arcs_known:
        return V
    if N > 1 and (arcs == arcs[:, :1]).all():
        # every design on the same arcs (a study of materials, stiffnesses, radii): what depends
        # on the arcs alone — the λ's and c's, the trigonometric values of the orders and the
        # modes — computed for the first design and copied to the others
        one = V[:, :1].copy()
        _arc_values(one, plan, {shoe: designs[f"{shoe}.half_arc"][:1] for shoe in SHOES}, designs.method)
        V[plan.arc_rows] = one[plan.arc_rows]
    else:
        _arc_values(V, plan, {shoe: designs[f"{shoe}.half_arc"] for shoe in SHOES}, designs.method)
    return V


def _arcs(designs: Designs) -> np.ndarray:
    """What the rows of :func:`_arc_values` are functions of: each shoe's half arc and middle
    (rad), (4, N)."""
    return np.stack([designs[f"{shoe}.{field}"] for shoe in SHOES for field in ("half_arc", "mid")])


def _arc_values(V: np.ndarray, plan: _Plan, half_arcs: dict, method: str) -> None:
    """The rows of V (:data:`_Plan.arc_rows`) that are functions of the shoes' arcs alone (the
    arc rows of half_arc and mid set already): sin/cos of each order times half_arc and mid,
    each flexural coordinate's λ1, λ3, c and sin(λ1h), cos(λ1h), tanh(λ3h). ``half_arcs``: each
    shoe's half arc per design (rad)."""
    N, at = V.shape[1], plan.value_rows
    if plan.drum.size:
        S = plan.factored.orders.astype(float)
        h, mid = V[at["half_arc"]], V[at["mid"]]
        for name, lo in at["order_blocks"]:
            block = V[lo:lo + 2 * S.size].reshape(2, S.size, N)
            fn = np.sin if name.startswith("sin") else np.cos
            fn(np.multiply(S[None, :, None], (h if name.endswith("_h") else mid)[:, None, :], out=block), out=block)
    for family, shoes, modes, targets, pick in plan.families:  # one solve per family: all its modes, both arcs
        h = np.concatenate([half_arcs[name] for name in shoes])
        lam1, lam3 = characteristic_values(2.0 * h, modes, family, method)
        c = shoe_beam.shape_coefficient(lam1, lam3, h[None, :], family)
        # (λ1, λ3, c) × modes × shoes × designs: each coordinate's values, one gather and one write
        V[targets] = np.stack([lam1, lam3, c]).reshape(3, len(modes), len(shoes), N)[pick]
    if plan.shoe_coords.size:  # the moments' per-coordinate values (kinds.py, SHARED): each coordinate on its arc
        h = V[at["shoe_half_arc"]]
        V[at["shoe_sin_lam1h"]] = np.sin(V[at["shoe_lam1"]] * h)
        V[at["shoe_cos_lam1h"]] = np.cos(V[at["shoe_lam1"]] * h)
        V[at["shoe_tanh_lam3h"]] = np.tanh(V[at["shoe_lam3"]] * h)


def _evaluate(call: _Call, table: np.ndarray, lib) -> tuple[np.ndarray, ...]:
    """The kernel's outputs (all of them, in its order; a sequence of (points, N)): the NumPy kernel on
    the arguments gathered from ``table`` = V (rows, N), or (``lib``,
    :mod:`brakegen.block_library`) the compiled one from ``table`` = V.T (N, rows)."""
    if lib is not None:
        return lib.evaluate(call.kind, table, call.index_t)
    return brakegen_blocks.KERNELS[call.kind](*table[call.index])


#: The kernels' back ends: "numpy" (generated/brakegen_blocks), "c" (its compiled twin,
#: :mod:`brakegen.block_library`; ``make blocks``), "auto" (the compiled one if it is built and
#: passes its checks, else NumPy). The matrices are the same to round-off.
BACKENDS = ("auto", "numpy", "c")


def _library(backend: str):
    if backend not in BACKENDS:
        raise InputError(f"backend {backend!r} is not allowed; allowed: {', '.join(BACKENDS)}")
    if backend == "numpy":
        return None
    lib = block_library.library()
    if lib is None and backend == "c":
        raise InputError(f"backend 'c': the compiled block kernels are not available: {block_library.reason()}")
    return lib


# --------------------------------------------------------------------------- assembly


def _factored(plan: _Drum, V: np.ndarray, N: int, out: dict, lib) -> None:
    """A and B entries of every pair with a drum coordinate, written into ``out`` ((n, n, N)
    views of the matrices): A = −∫ g_i g_j and B = ∫ w_i g_j with each drum field one atom
    times its coefficient (:class:`_Drum`)."""
    n_drum, n_atoms = plan.coords.size, 2 * plan.orders.size
    dtype = out["A"].dtype
    gap = np.empty((n_drum, N), dtype)
    slip = np.zeros((n_drum, N), dtype)
    for call, pos, g, w in plan.weights:
        values = _evaluate(call, V, lib)
        gap[pos] = values[g]
        if w is not None:
            slip[pos] = values[w]
    # ∫ cos kφ, ∫ sin kφ summed over both arcs (the drum's coefficients are the same on both)
    K = plan.frequencies.size
    ic, is_ = _evaluate(plan.trig, V, lib)
    half = 0.5 * np.concatenate([ic.reshape(-1, K, N).sum(axis=0), is_.reshape(-1, K, N).sum(axis=0)])
    table = np.concatenate([half[:K], -half[:K], half[K:], -half[K:], np.zeros((1, N))])
    first, second = plan.pair_rows
    pair = table[first]
    pair += table[second]  # ∫ atom_a atom_b over both arcs, per atom pair a·n_atoms + b
    # (each entry below is filled here only: assignments, no read of the zeros)
    neg_gap = -gap
    _product(out["A"], plan.dd, gap[:, None, :], neg_gap[None, :, :], pair[plan.dd_gap])
    _product(out["B"], plan.dd, slip[:, None, :], gap[None, :, :], pair[plan.dd_slip_gap])
    if not plan.shoe_coords.size:
        return
    table = np.zeros((2 * plan.shoe_coords.size * n_atoms, N), dtype)  # the moments ∫ g_i·atom, ∫ w_i·atom
    for call, live, rows in plan.moments:
        values = _evaluate(call, V, lib)
        table[rows] = (values[live] if isinstance(values, np.ndarray) else np.stack([values[k] for k in live])
                       ).reshape(-1, N)
    m_gap, m_slip = table.reshape(2, plan.shoe_coords.size, n_atoms, N)
    a = _product(out["A"], plan.sd, neg_gap[None, :, :], m_gap[:, plan.gap_atom])
    out["A"][plan.ds] = a.transpose(1, 0, 2)
    _product(out["B"], plan.sd, gap[None, :, :], m_slip[:, plan.gap_atom])
    out["B"][plan.ds] = (slip[None, :, :] * m_gap[:, plan.slip_atom]).transpose(1, 0, 2)


def _product(out: np.ndarray, block: tuple, x: np.ndarray, y: np.ndarray, z: np.ndarray | None = None
             ) -> np.ndarray:
    """``out[block] = x * y [* z]`` (NumPy broadcasting), computed in place where the block is
    a view of ``out`` (consecutive coordinates, :func:`_block`): no temporary of its size and
    no second pass to copy it. Returns the block's values."""
    if isinstance(block[0], slice) and isinstance(block[1], slice):
        value = np.multiply(x, y, out=out[block])
        if z is not None:
            value *= z
        return value
    value = x * y
    if z is not None:
        value *= z
    out[block] = value
    return value


class Buffers:
    """Five matrices of ``capacity`` designs of ``layout``'s size, (capacity, n, n) float64 each,
    that :func:`assemble_batch` ``(…, out=buffers)`` writes into instead of new memory — for a
    study that assembles chunk after chunk (``brakegen.studies.ritz_batch``): no page faults on
    fresh memory, and on the fused path only the structurally nonzero entries are written,
    since the zeros are in place (each design's: written once, by the first assembly of that
    layout and supports into these buffers), and none of a matrix the buffers hold already for
    every design of the chunk — its value-table rows (``_Program.output_rows``) bit for bit
    those of the matrix held (a study of materials: M, A and B are the first chunk's; only K
    is written).

    The assembly's System holds read-only views of the first N designs, valid until the next
    assembly into the same buffers (which overwrites them): copy what must outlive it. The
    arrays are never writable from outside (which is what lets the buffers know their
    zeros); one thread at a time. Memory: 5·capacity·n² doubles (zeroed pages, mapped on first
    use)."""

    def __init__(self, layout: DofLayout, capacity: int):
        if not isinstance(layout, DofLayout):
            raise InputError(f"Buffers: layout {layout!r} is not a DofLayout")
        if isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer)) or capacity < 1:
            raise InputError(f"Buffers: capacity {capacity!r} must be an integer >= 1 (designs)")
        self.n, self.capacity = layout.size, int(capacity)
        self._arrays = tuple(np.zeros((self.capacity, self.n, self.n)) for _ in MATRICES)
        for a in self._arrays:
            a.flags.writeable = False  # (its views cannot be made writable either)
        self._program = None  # the fused program whose structural zeros the first `_zeroed` designs hold
        self._zeroed = 0
        self._springs = False  # K_sup's shoe blocks hold per-design springs (set after the program)
        # per matrix: (its value-table rows' values, c) when the first c designs all hold that
        # matrix of those values (of `_program`), or None — a chunk whose every design has those
        # values again (a study of materials: M, A, B) does not copy it out again
        self._holds: list = [None] * len(MATRICES)
        # (plan, N, V (rows, N), V.T's copy (N, rows), (method, arcs) of V's arc rows): reused
        self._tables = (None, 0, None, None, None)
        self._scratch: dict = {}  # the executor's (block_library._Library.run)

    def __repr__(self) -> str:
        return f"Buffers(n={self.n}, capacity={self.capacity})"

    def _check(self, N: int, n: int) -> None:
        if n != self.n:
            raise InputError(f"out: Buffers for {self.n} coordinates, the layout has {n}")
        if N > self.capacity:
            raise InputError(f"out: Buffers for at most {self.capacity} designs, got {N}; assemble in chunks of "
                             f"at most {self.capacity}, or make larger Buffers")

    def _views(self, N: int) -> tuple[np.ndarray, ...]:
        return tuple(a[:N] for a in self._arrays)

    def _table(self, designs: Designs, plan: "_Plan", friction_at: str) -> np.ndarray:
        """The designs' value table, transposed (N, rows) C-contiguous, in memory kept from the
        last chunk of the same plan and size (no fresh pages to fault in, no zeroing); the rows
        that are functions of the arcs alone are kept too when this chunk's arcs (and
        characteristic-value method) are the last one's, bit for bit."""
        last, N, V, VT, arcs = self._tables
        if last is not plan or N != designs.n:
            V, VT, arcs = np.zeros((plan.rows.size, designs.n)), np.empty((designs.n, plan.rows.size)), None
        now = (designs.method, _arcs(designs))  # (the last chunk's arcs again — a study of materials)
        known = arcs is not None and arcs[0] == now[0] and np.array_equal(arcs[1], now[1])
        self._tables = (plan, designs.n, V, VT, None)  # (what V holds is known again once it is written)
        np.copyto(VT, _values(designs, plan, friction_at, V, arcs_known=known).T)
        self._tables = (plan, designs.n, V, VT, now)
        return VT

    def _write(self, mats: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
        """Every entry of the first len(mats[0]) designs from ``mats`` (the NumPy paths)."""
        N = mats[0].shape[0]
        for a, m in zip(self._arrays, mats):
            a.flags.writeable = True
            try:
                a[:N] = m
            finally:
                a.flags.writeable = False
        self._program, self._zeroed = None, 0  # (no program's zeros are trusted after another path's write)
        self._holds = [None] * len(MATRICES)
        return self._views(N)

    def _kept(self, program: "_Program", VT: np.ndarray, known: int) -> np.ndarray:
        """Per matrix, 1 where each of the first ``known`` designs of the value table ``VT``
        (N, rows) has that matrix's rows (``program.output_rows``) bit for bit equal to those of
        the matrix the buffers hold for it — whose copy-out is then skipped."""
        kept = np.zeros(len(MATRICES), np.uint8)
        if not known:
            return kept
        u = VT[:known].view(np.uint64)
        for m, rows in enumerate(program.output_rows):
            held = self._holds[m]
            if held is not None and held[1] >= known:  # (_holds are reset with the program)
                kept[m] = bool(np.all(u[:, rows] == held[0].view(np.uint64)))
        return kept

    def _held(self, program: "_Program", VT: np.ndarray) -> None:
        """After the N designs of ``VT`` were written: which matrices every written design now
        holds of one and the same rows' values (:attr:`_holds`)."""
        N = VT.shape[0]
        u = VT.view(np.uint64)
        same = np.all(u == u[0], axis=0) if N else np.zeros(VT.shape[1], bool)
        for m, rows in enumerate(program.output_rows):
            held = self._holds[m]
            if not (N and np.all(same[rows])):
                self._holds[m] = None
                continue
            values = VT[0, rows].copy()
            again = held is not None and np.array_equal(
                held[0].view(np.uint64), values.view(np.uint64))
            self._holds[m] = (values, max(held[1], N) if again else N)

    def _update(self, name: str, N: int, fill) -> None:
        """``fill(matrix)`` on the writable first N designs of one of the five (``name``)."""
        a = self._arrays[MATRICES.index(name)]
        a.flags.writeable = True
        try:
            fill(a[:N])
        finally:
            a.flags.writeable = False


def _assemble(designs: Designs, layout: DofLayout, friction_at: str, supports, backend: str = "auto",
              fused: bool = True, out: Buffers | None = None, reuse: bool = True) -> tuple[np.ndarray, ...]:
    """M, K, K_sup, A, B of every design, each (N, n, n). With a compiled library that has the
    plan executor, the fused program (:func:`_program`) unless ``fused`` is False (then the
    compiled kernels call by call and NumPy for the rest, :func:`_fill`: the bench's side by
    side). ``out``: :class:`Buffers` to write into (views of them returned). ``reuse`` False: the
    fused path reruns every kernel for every design (the path before the reuse; the bench's
    side by side — the numbers are the same to the bit)."""
    if friction_at not in FRICTION_AT:
        raise InputError(f"friction_at {friction_at!r} is not allowed; allowed: {', '.join(FRICTION_AT)}")
    if not isinstance(layout, DofLayout):
        raise InputError(f"layout {layout!r} is not a DofLayout")
    if out is not None and not isinstance(out, Buffers):
        raise InputError(f"out must be brakegen.ritz_assembly.Buffers (made once, reused for every chunk); "
                         f"got {type(out).__name__}")
    N, n = designs.n, layout.size
    springs, per_design = _batch_springs(supports, N)
    lib = _library(backend)
    if out is not None:
        out._check(N, n)
    if N == 0:  # no design: empty matrices on every path (the NumPy scatter cannot reshape 0)
        return tuple(np.zeros((0, n, n)) for _ in MATRICES) if out is None else out._views(0)
    plan = _plan(layout)
    if lib is not None and lib.executor is not None and fused:
        # the compiled fused path: kernels, products and scatter per design in one C call, each
        # entry written once; each design's matrices contiguous (C order (N, n, n)). Springs of
        # one value per design are not constants of a program: the program then leaves K_sup
        # zero and each shoe's block of it is set after it, vectorised over the designs
        # (_add_springs)
        program = _program(layout, plan, _check_supports(None) if per_design else springs)
        if out is None:
            VT = np.ascontiguousarray(_values(designs, plan, friction_at).T)
            mats = tuple(np.empty((N, n, n)) for _ in MATRICES)
            lib.run(program, VT, mats, reuse=reuse)
            if per_design:
                _add_springs(mats[MATRICES.index("K_sup")], VT, plan, springs, lib)
            return mats
        if out._springs and not per_design:
            # the shoes' K_sup blocks hold the last chunk's own springs where this program has
            # zeros: nothing of it is trusted
            out._program, out._zeroed, out._springs = None, 0, False
        if out._program is not program:
            out._holds = [None] * len(MATRICES)
        # into Buffers: the designs whose zeros are this program's already get their nonzero
        # entries alone (sparse), the others every entry; a matrix the first of them hold
        # already (the same value-table rows: Buffers._kept) is not copied out at all
        VT = out._table(designs, plan, friction_at)
        views = out._views(N)
        known = min(N, out._zeroed) if out._program is program else 0
        if known:
            # (streamed: the widened runs are whole lines, and a line not read before it is written
            # is cheaper past the caches even for a few designs — measured, bench/ritz_assembly.py)
            lib.run(program, VT[:known], tuple(v[:known] for v in views), stream=True, sparse=True, reuse=reuse,
                    scratch=out._scratch, kept=out._kept(program, VT, known) if reuse else None)
        if known < N:
            lib.run(program, VT[known:], tuple(v[known:] for v in views), reuse=reuse, scratch=out._scratch)
        if out._program is not program:
            out._program, out._zeroed = program, N
        out._zeroed = max(out._zeroed, N)
        out._held(program, VT)
        if per_design:
            # set, not added: a sparse run leaves the last chunk's springs in these blocks
            out._update("K_sup", N, lambda K_sup: _add_springs(K_sup, VT, plan, springs, lib, assign=True))
            out._springs = True
            out._holds[MATRICES.index("K_sup")] = None  # (its springs are no program's numbers)
        return views
    # entries first, designs last (n*n, N): each kind's values scatter as whole rows; zeros
    # (calloc): the pages of blocks that stay zero (leading × trailing, M and K off the arcs,
    # K_sup without supports) are never touched
    mats = {m: np.zeros((n * n, N)) for m in ("M", "K", "K_sup", "A", "B")}
    _fill(mats, _values(designs, plan, friction_at), layout, plan, springs, lib)
    # (N, n, n) views of the (n*n, N) arrays: no transposing copy (a design's matrix is then
    # strided in memory; LAPACK copies what it needs anyway)
    result = tuple(mats[m].T.reshape(N, n, n) for m in MATRICES)
    return result if out is None else out._write(result)


_JOIN_BELOW = 16  # designs


def _fill(mats: dict, V: np.ndarray, layout: DofLayout, plan: _Plan, springs: dict, lib) -> None:
    """Write the matrices of the designs whose value table is ``V`` (:func:`_values`) into
    ``mats`` ((n·n, N) contiguous arrays, zero where nothing is written), the kernels evaluated
    by ``lib`` (:func:`_evaluate`). After the kernels every step is a sum or a product of their
    outputs and the spring constants, in the dtype of ``mats`` (:mod:`brakegen.ritz_tangents`
    carries tangents through it as complex numbers)."""
    N, n = mats["M"].shape[1], layout.size
    cube = {m: v.reshape(n, n, N) for m, v in mats.items()}  # (n, n, N) views (mats are contiguous)
    if lib is not None:  # designs first: each compiled call's arguments are one contiguous gather
        V = np.ascontiguousarray(V.T)
    # (the plan's entries: distinct, untouched by anything else). Few designs: the values of
    # every call joined and one assignment per matrix (a fancy assignment costs ~1 µs however
    # small); many: each call's straight into the matrix (no copy through a joined array)
    pieces = {m: [] for m in plan.scatter} if N <= _JOIN_BELOW else None
    for call, routes in plan.arcs:
        values = _evaluate(call, V, lib)
        for name, k, target, sel, mirror in routes:
            if pieces is not None:
                pieces[name].append(values[k])
                if sel is not None:
                    pieces[name].append(values[k][sel])
                continue
            mats[name][target] = values[k]
            if sel is not None:
                mats[name][mirror] = values[k][sel]
    for name, p in (pieces or {}).items():
        if p:
            mats[name][plan.scatter[name]] = np.concatenate(p)
    if plan.factored is not None:
        _factored(plan.factored, V, N, cube, lib)
    extensible = layout.drum == "extensible"
    for call, target in plan.circles:  # drum × drum entries: no arc kind fills M or K there
        m, k_membrane, k_bending = _evaluate(call, V, lib)
        mats["M"][target] = m
        mats["K"][target] = k_bending + k_membrane if extensible else k_bending
    if any(springs[s] for s in SHOES):
        ends = _ends(V, plan, n, N, lib, mats["K_sup"].dtype)
        for name in SHOES:
            idx = plan.shoe[name]
            blk = np.ix_(idx, idx)
            for end, k in springs[name].items():
                u, v = ends[f"u_{end}"][idx], ends[f"v_{end}"][idx]
                cube["K_sup"][blk] += (k["radial"] * u[:, None, :] * u[None, :, :]
                                       + k["tangential"] * v[:, None, :] * v[None, :, :])


def _ends(V: np.ndarray, plan: _Plan, n: int, N: int, lib, dtype=float) -> dict[str, np.ndarray]:
    """The neutral-axis displacements at the shoe ends, {"u_start", "v_start", "u_end",
    "v_end": (n, N)} — of each coordinate (0 off the shoes) for each design — from the end
    kernels on the value table ``V`` (:func:`_evaluate`'s form for ``lib``)."""
    ends = {name: np.zeros((n, N), dtype) for name in ("u_start", "v_start", "u_end", "v_end")}
    for call, coords in plan.ends:
        values = _evaluate(call, V, lib)
        for name, v in zip(brakegen_blocks.SIGNATURES[call.kind]["outputs"], values):
            ends[name][coords] = v
    return ends


def _add_springs(K_sup: np.ndarray, V: np.ndarray, plan: _Plan, springs: dict, lib, assign: bool = False) -> None:
    """Add k_r u_i u_j + k_t v_i v_j of every spring to ``K_sup`` ((N, n, n), designs first: the
    fused path's), each k a number or one per design (N,) — the per-design supports of
    :func:`_batch_springs`, whose constants the fused program cannot hold. Vectorised over the
    designs (a loop over shoes and ends only); the products in :func:`_fill`'s order.
    ``assign``: each shoe's block is first set to zero (K_sup holds nothing else there)."""
    N, n = K_sup.shape[0], K_sup.shape[1]
    ends = _ends(V, plan, n, N, lib)
    for name in SHOES:
        idx = plan.shoe[name]
        if not idx.size:
            continue
        blk = (slice(None),) + np.ix_(idx, idx)
        if assign:
            K_sup[blk] = 0.0
        for end, k in springs[name].items():
            u, v = ends[f"u_{end}"][idx].T, ends[f"v_{end}"][idx].T  # (N, shoe coordinates)
            kr, kt = (np.asarray(k[d], dtype=float).reshape(-1, 1, 1) for d in ("radial", "tangential"))
            K_sup[blk] += kr * u[:, :, None] * u[:, None, :] + kt * v[:, :, None] * v[:, None, :]


def _batch_springs(supports, N: int) -> tuple[dict, bool]:
    """(springs, per_design) of ``supports`` for N designs: the mapping of
    :func:`brakegen.ritz_quadrature.assemble` ({shoe: {end: {"radial", "tangential"}}}, N/m,
    missing entries 0), where each stiffness may also be an array of N values, one per design.
    ``per_design``: some stiffness is such an array (then every value of ``springs`` is a float
    or a float array (N,)); else ``springs`` is :func:`_check_supports`' — the one-dict form,
    whose numbers the fused program holds as constants."""
    arrays = []

    def scalars(tree, path=()):
        if isinstance(tree, Mapping):
            return {k: scalars(v, path + (k,)) for k, v in tree.items()}
        a = np.asarray(tree)
        if a.ndim == 0:
            return tree
        arrays.append((path, a))
        return 0.0

    springs = _check_supports(scalars(supports) if supports is not None else None)  # structure, scalars
    if not arrays:
        return springs, False
    for (shoe, end, direction), a in arrays:
        where = f"supports.{shoe}.{end}.{direction}"
        if a.shape != (N,) or a.dtype.kind not in "iuf":
            raise InputError(f"{where}: a number or an array of N = {N} numbers (one per design), N/m; "
                             f"got shape {a.shape} ({a.dtype})")
        a = a.astype(float)
        bad = ~(np.isfinite(a) & (a >= 0.0))
        if bad.any():
            raise InputError(f"{where} = {float(a[bad][0])!r} (design {int(np.flatnonzero(bad)[0])}) must be a "
                             f"finite number >= 0 (N/m)")
        springs[shoe][end][direction] = a
    return springs, True


# --------------------------------------------------------------------------- the fused program


#: The matrices in the order the fused program writes them (its output m is MATRICES[m]).
MATRICES = ("M", "K", "K_sup", "A", "B")

_ZERO, _TERMS, _OUTER, _COPY = 0, 1, 2, 3  # the executor's operations (src/brakegen/_c/plan_executor.c)
_X, _STAGING = -1, -2  # its targets besides the matrices: x's derived part, the staging buffer


@dataclass(frozen=True)
class _Program:
    """A layout's whole assembly as one index program for the compiled executor
    (``src/brakegen/_c/plan_executor.c``, :meth:`brakegen.block_library._Library.run`), built
    once per layout and supports from its :class:`_Plan` — the steps of :func:`_fill`:

    per design, a scratch vector x = [every call's outputs | derived values | constants];
    ``kinds`` and ``calls`` (points, arguments, offset in ``arguments``, offset in x, offset
    in ``call_rows``, their number) the kernel calls, ``arguments`` the value-table rows of
    every call's arguments (point-major), ``call_rows`` each call's distinct rows (sorted: what
    the executor compares with the last design's to skip a call whose arguments repeat);
    ``operations`` (rows of 10: operation, target, counts, offsets, base, flags, the calls it
    reads; the C file documents each) in order, each on a region — target −1 the derived part of x (the drum
    gaps negated, the half trigonometric integrals, the atom-pair integrals), −2 a matrix's
    part of the staging buffer (``staging`` doubles in all), m ≥ 0 the matrix
    :data:`MATRICES` [m] (n·n): ZERO, runs (first, length) no other operation writes (in the
    staging buffer once per call: they stay zero); TERMS, entries e:
    ``region[dst[e]] = Σ_t (x[f0]·x[f1])·x[f2]`` over the terms ``start[e]`` …
    ``start[e+1] − 1`` of ``factors`` (terms, 3); OUTER, a block of rows p and columns q:
    ``region[r[p] + k[q]] = (x[a[p]]·x[b[q]])·x[c[p, q]]`` (r, a, k, b, c one after the other
    in ``lists``: the drum × drum and shoe × drum products); COPY, a staged matrix to the
    design's output — whole, or (into :class:`Buffers` holding the program's zeros) only the
    runs of written positions listed with it. Each output entry is written at most once per
    design. ``max_inputs``: room for the widest OUTER block's columns (the executor keeps
    every call's gathered arguments besides, ``arguments.size`` doubles; a call whose rows
    are the last design's is not rerun)."""

    kinds: tuple[str, ...]
    calls: np.ndarray
    arguments: np.ndarray
    call_rows: np.ndarray
    max_inputs: int
    x_size: int
    constants: np.ndarray
    constants_at: int
    operations: np.ndarray
    dst: np.ndarray
    start: np.ndarray
    factors: np.ndarray
    lists: np.ndarray
    rows: int  # of the value table it reads
    staging: int  # doubles of the staging region
    #: per matrix of :data:`MATRICES`: the value-table rows its numbers depend on (its calls'
    #: distinct rows): two designs with these rows equal bit for bit have the same matrix
    output_rows: tuple = ()

    def entries(self) -> int:
        """Entries computed per design: TERMS entries (derived values and matrix entries) and
        OUTER block entries (``bench/ritz_assembly.py``)."""
        ops = self.operations
        return int(ops[ops[:, 0] == _TERMS, 2].sum() + (ops[ops[:, 0] == _OUTER, 2] * ops[ops[:, 0] == _OUTER, 3]).sum())


class _Builder:
    """Collects the operations of every region (:func:`_build_program`), in order: ``add``
    (TERMS: arrays, broadcast, of destinations and x indices, one term each; an entry's terms
    are summed in the order they were added) and ``outer`` (one OUTER block)."""

    def __init__(self, constants_at: int):
        self.terms: dict[int, list[np.ndarray]] = {}
        self.blocks: dict[int, list[tuple]] = {}
        self.constants_at = constants_at
        self.constants: dict[float, int] = {}

    def const(self, value: float) -> int:
        """The x index of the constant ``value``."""
        if value not in self.constants:
            self.constants[value] = len(self.constants)
        return self.constants_at + self.constants[value]

    def add(self, target: int, dst, f0, f1=None, f2=None) -> None:
        one = self.const(1.0)
        f1 = one if f1 is None else f1
        f2 = one if f2 is None else f2
        block = np.stack(np.broadcast_arrays(*(np.asarray(v, dtype=np.int64) for v in (dst, f0, f1, f2))))
        self.terms.setdefault(target, []).append(block.reshape(4, -1))

    def outer(self, target: int, r, a, k, b, c) -> None:
        """region[r[p] + k[q]] = (x[a[p]] x[b[q]]) x[c[p, q]] (c (rows, columns))."""
        r, a, k, b = (np.broadcast_to(np.asarray(v, dtype=np.int64), (size,))
                      for v, size in ((r, len(r)), (a, len(r)), (k, len(k)), (b, len(k))))
        c = np.broadcast_to(np.asarray(c, dtype=np.int64), (r.size, k.size))
        if r.size and k.size:
            self.blocks.setdefault(target, []).append((r, a, k, b, c))


def _program(layout: DofLayout, plan: _Plan, springs: dict) -> _Program:
    """The :class:`_Program` of ``layout`` with the support ``springs`` (cached in the plan)."""
    key = tuple((s, e, k["radial"], k["tangential"]) for s in SHOES for e, k in springs[s].items())
    program = plan.programs.get(key)
    if program is None:
        if len(plan.programs) >= 16:
            plan.programs.clear()
        program = plan.programs[key] = _build_program(layout, plan, springs)
    return program


#: The executor's own "kernel" (``brakegen_plan_value_batch``): its one output at each point is its
#: one argument — a value of the table put into x (the stiffness factors of :func:`_stiffness_factor`).
_VALUE = "plan_value"


def _n_outputs(kind: str) -> int:
    return 1 if kind == _VALUE else len(brakegen_blocks.SIGNATURES[kind]["outputs"])


#: The stiffness factors a kernel's outputs may be proportional to: a shoe's E·I, the drum's E.
_FACTORS = (("E", "inertia"), ("drum_E",))


@lru_cache(maxsize=None)
def _stiffness_factor(kind: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """(outputs, arguments) if some outputs of ``kind`` are proportional to the product of the
    arguments (one of :data:`_FACTORS`, all among its arguments) and the other outputs do not
    depend on them, else None — checked on the NumPy kernel at the fixed points of
    ``block_library._check_points``: each factor argument doubled doubles those outputs exactly
    and leaves the others' bits; with every factor argument 1.0, those outputs times the
    product are the kernel's to 1e-14 and the others the same bits. The fused program then
    runs the kernel with those arguments at 1.0 and multiplies the proportional outputs by them,
    so that its call does not rerun for designs that differ in E or I alone (the products
    round apart from the kernel's own by an ulp or two)."""
    names = list(brakegen_blocks.SIGNATURES[kind]["arguments"])
    n_out = len(brakegen_blocks.SIGNATURES[kind]["outputs"])
    for factor in _FACTORS:
        if not all(a in names for a in factor):
            continue
        args = block_library._check_points(kind)
        at = [names.index(a) for a in factor]

        def run(change):
            x = args.copy()
            change(x)
            return [np.broadcast_to(np.asarray(o, float), (x.shape[1],)) for o in brakegen_blocks.KERNELS[kind](*x)]

        base = run(lambda x: None)
        moved = None
        for i in at:
            doubled = run(lambda x: x.__setitem__(i, 2.0 * x[i]))
            these = [k for k in range(n_out) if not np.array_equal(base[k], doubled[k])]
            moved = these if moved is None else moved
            if these != moved or not all(np.array_equal(doubled[k], 2.0 * base[k]) for k in these):
                return None
        unit = run(lambda x: x.__setitem__(at, 1.0))
        scale = np.prod(args[at], axis=0)
        if not moved or not all(np.all(np.abs(unit[k] * scale - base[k]) <= 1e-14 * np.abs(base[k]).max())
                                if k in moved else np.array_equal(unit[k], base[k]) for k in range(n_out)):
            return None
        return tuple(list(brakegen_blocks.SIGNATURES[kind]["outputs"])[k] for k in moved), factor
    return None


def _factored_call(call: _Call, rows: _Rows) -> _Call:
    """``call`` with the arguments of its stiffness factor (:func:`_stiffness_factor`) at the
    value table's row of 1.0."""
    names = list(brakegen_blocks.SIGNATURES[call.kind]["arguments"])
    index = call.index.copy()
    for a in _stiffness_factor(call.kind)[1]:
        index[names.index(a)] = rows.one
    return _Call(call.kind, index, np.ascontiguousarray(index.T))


def _build_program(layout: DofLayout, plan: _Plan, springs: dict) -> _Program:
    """The :class:`_Program` of :func:`_fill`'s steps on ``plan``: the same kernel calls, the same
    products in the same order (gap_p · (−gap_q) · ∫atom atom, k_r · u_i · u_j, …), every entry
    a term or a block entry; asserted: no entry written twice, every index in range."""
    n, f = layout.size, plan.factored
    supported = any(springs[s] for s in SHOES)
    # the stiffness factors taken out of the calls that have one (:func:`_stiffness_factor`):
    # each such call evaluated with its factor arguments at the row of 1.0, and one call of
    # _VALUE that puts the factors' values into x — a study of materials then reruns no kernel
    stiff, factor_rows = {}, [np.zeros(0, np.intp)]  # id(call) -> (the call run, (outputs, arguments))
    for c in [c for c, _ in plan.arcs] + [c for c, _ in plan.circles]:
        factor = _stiffness_factor(c.kind)
        if factor is not None:
            stiff[id(c)] = (_factored_call(c, plan.rows), factor)
            names = list(brakegen_blocks.SIGNATURES[c.kind]["arguments"])
            factor_rows += [c.index[names.index(a)] for a in factor[1]]
    factor_rows = np.unique(np.concatenate(factor_rows))
    value = _Call(_VALUE, factor_rows[None, :], np.ascontiguousarray(factor_rows[:, None]))
    run = lambda c: stiff[id(c)][0] if id(c) in stiff else c  # noqa: E731  (the call the program runs)
    calls = [run(c) for c, _ in plan.arcs] + [run(c) for c, _ in plan.circles] + ([value] if factor_rows.size else [])
    if f is not None:
        calls += [c for c, _, _, _ in f.weights] + [f.trig] + [c for c, _, _ in f.moments]
    if supported:
        calls += [c for c, _ in plan.ends]
    offset, at = {}, 0
    for c in calls:
        offset[id(c)] = at
        at += c.points * _n_outputs(c.kind)

    def output(call: _Call, k: int) -> np.ndarray:
        """The x index of output k of ``call`` (the one the program runs) at each of its points."""
        return offset[id(run(call))] + np.arange(call.points) * _n_outputs(call.kind) + k

    def factors(call: _Call, k: int) -> tuple:
        """The x indices of the stiffness factors (two, None for 1.0) of output k of ``call``
        at each of its points: (None, None) if the program's call has them in."""
        if id(call) not in stiff:
            return None, None
        outputs, arguments = stiff[id(call)][1]
        if list(brakegen_blocks.SIGNATURES[call.kind]["outputs"])[k] not in outputs:
            return None, None
        names = list(brakegen_blocks.SIGNATURES[call.kind]["arguments"])
        got = [output(value, 0)[np.searchsorted(factor_rows, call.index[names.index(a)])] for a in arguments]
        return tuple(got + [None] * (2 - len(got)))

    # derived values: −gap per drum coordinate, the table [½∫cos; −½∫cos; ½∫sin; −½∫sin] (its
    # zero row: no term), the integral of every atom pair (:func:`_factored`)
    n_drum = 0 if f is None else f.coords.size
    K = 0 if f is None else f.frequencies.size
    n_atoms = 0 if f is None else 2 * f.orders.size
    derived_at = at
    table_at, pair_at = n_drum, n_drum + 4 * K
    derived = pair_at + n_atoms * n_atoms
    b = _Builder(derived_at + derived)
    X = _X
    one, zero = b.const(1.0), b.const(0.0)
    targets = {m: k for k, m in enumerate(MATRICES)}
    for call, routes in plan.arcs:
        for name, k, target, sel, mirror in routes:
            src = output(call, k)
            fa, fb = factors(call, k)  # ((output · E) · I where the program's call has E = I = 1)
            b.add(targets[name], target, src, fa, fb)
            if sel is not None:
                b.add(targets[name], mirror, src[sel], None if fa is None else fa[sel], None if fb is None else fb[sel])
    extensible = layout.drum == "extensible"
    for call, target in plan.circles:
        live = _live_outputs(call.kind)
        if "M" in live:
            k = _position(call.kind, "M")
            b.add(targets["M"], target, output(call, k), *factors(call, k))
        for name in ("K_bending",) + (("K_membrane",) if extensible else ()):  # K_bending + K_membrane
            if name in live:
                k = _position(call.kind, name)
                b.add(targets["K"], target, output(call, k), *factors(call, k))
    if f is not None:
        gap = np.zeros(n_drum, np.int64)
        slip = np.full(n_drum, -1, np.int64)  # −1: no slip (the breathing coordinate's is 0)
        for call, pos, g, w in f.weights:
            gap[pos] = output(call, g)
            if w is not None:
                slip[pos] = output(call, w)
        neg_gap = derived_at + np.arange(n_drum)
        b.add(X, np.arange(n_drum), b.const(-1.0), gap)
        # ½ Σ_arcs ∫ cos kφ (the trig call's points: arc-major, then frequency), and its negative
        ic, is_ = output(f.trig, 0), output(f.trig, 1)
        arcs = f.trig.points // K
        for block, (values, sign) in enumerate(((ic, 1.0), (ic, -1.0), (is_, 1.0), (is_, -1.0))):
            for a in range(arcs):
                b.add(X, table_at + block * K + np.arange(K), b.const(0.5 * sign), values[a * K:(a + 1) * K])
        first, second = f.pair_rows  # rows of the table; row 4K is the zero row: no term
        pair_dst = pair_at + np.arange(n_atoms * n_atoms)
        for rows_ in (first, second):
            live = rows_ < 4 * K
            b.add(X, pair_dst[live], derived_at + table_at + rows_[live])
        pair = derived_at + pair_at
        d = f.coords
        b.outer(targets["A"], d * n, gap, d, neg_gap, pair + f.dd_gap)  # (gap_p · −gap_q) · ∫ atom atom
        has = slip >= 0
        b.outer(targets["B"], d[has] * n, slip[has], d, gap, pair + f.dd_slip_gap[has])
        if f.shoe_coords.size:
            moment = np.full(2 * f.shoe_coords.size * n_atoms, zero, np.int64)  # ∫ g_i·atom, ∫ w_i·atom
            for call, live, rows_of in f.moments:
                moment[rows_of] = np.concatenate([output(call, k) for k in live])
            m_gap, m_slip = moment.reshape(2, f.shoe_coords.size, n_atoms)
            s = f.shoe_coords
            b.outer(targets["A"], s * n, one, d, neg_gap, m_gap[:, f.gap_atom])  # (shoe, drum): −gap_q · m
            b.outer(targets["A"], d * n, neg_gap, s, one, m_gap[:, f.gap_atom].T)  # its transpose
            b.outer(targets["B"], s * n, one, d, gap, m_slip[:, f.gap_atom])
            b.outer(targets["B"], d[has] * n, slip[has], s, one, m_gap[:, f.slip_atom[has]].T)
    if supported:
        ends = {name: np.full(n, zero, np.int64) for name in ("u_start", "v_start", "u_end", "v_end")}
        for call, coords in plan.ends:
            for k, name in enumerate(brakegen_blocks.SIGNATURES[call.kind]["outputs"]):
                ends[name][coords] = output(call, k)
        for name in SHOES:
            idx = plan.shoe[name]
            i, j = (v.ravel() for v in np.meshgrid(idx, idx, indexing="ij"))
            for end, k in springs[name].items() if idx.size else ():  # k_r u_i u_j + k_t v_i v_j, per end
                for field, direction in (("u", "radial"), ("v", "tangential")):
                    x = ends[f"{field}_{end}"]
                    b.add(targets["K_sup"], i * n + j, b.const(k[direction]), x[i], x[j])
    # per region: its TERMS (sorted by destination; an entry's terms in order), its blocks, and
    # the runs of positions neither writes set to zero (first: the executor writes in that order)
    sizes = {X: derived, **{t: n * n for t in targets.values()}}
    x_size = derived_at + derived + len(b.constants)
    operations, dsts, starts, factors, lists = [], [], [], [], []
    entries = terms = 0
    listed = [0]

    def listing(*arrays) -> int:
        at = listed[0]
        lists.extend(np.ravel(a) for a in arrays)
        listed[0] += sum(np.size(a) for a in arrays)
        return at

    # which calls each x index reads, directly or through derived values (the executor, with
    # reuse, skips a TERMS or OUTER operation none of whose calls ran): a kernel output its call;
    # a constant none; a derived value the calls of its terms' factors, found entry by entry in
    # the order the executor computes them (until then: every call, which is never wrong)
    reads = np.zeros((x_size, len(calls)), bool)
    for k, c in enumerate(calls):
        reads[offset[id(c)]:offset[id(c)] + c.points * _n_outputs(c.kind), k] = True
    reads[derived_at:derived_at + derived] = True

    def reading(mask: np.ndarray) -> tuple[int, int]:
        """(offset in lists, number) of the calls of ``mask``."""
        calls_read = np.flatnonzero(mask)
        return listing(calls_read), calls_read.size

    always = (0, -1)  # (an operation run for every design)
    staged = 0
    # the calls each matrix reads (the union over its operations: Buffers keep a matrix whose
    # calls' value-table rows are those of the designs it holds already, _Program.output_rows)
    depends = {t: np.zeros(len(calls), bool) for t in targets.values()}
    for target in (X,) + tuple(targets.values()):
        # (each matrix built in its own part of the staging buffer, in cache, and copied out whole)
        region, base = (X, derived_at) if target == X else (_STAGING, staged)
        ops, written = [], []
        blocks = b.terms.get(target, [])
        if blocks:
            block = np.concatenate(blocks, axis=1)
            block = block[:, np.argsort(block[0], kind="stable")]
            dst, first = np.unique(block[0], return_index=True)
            bounds = np.append(first, block.shape[1])
            masks = np.zeros((dst.size, len(calls)), bool)
            for e in range(dst.size):  # (in order: an entry may read derived entries before it)
                masks[e] = reads[block[1:, bounds[e]:bounds[e + 1]].ravel()].any(axis=0)
                if region == X:
                    reads[derived_at + dst[e]] = masks[e]
            # one TERMS operation per set of calls read: in x, per run of consecutive entries
            # (the order the entries read each other in); in the staging buffer, per set (its
            # entries read x only)
            if region == X or not calls:
                change = np.flatnonzero((masks[1:] != masks[:-1]).any(axis=1)) + 1
                groups = np.split(np.arange(dst.size), change)
            else:
                _, key = np.unique(masks, axis=0, return_inverse=True)
                groups = [np.flatnonzero(key.ravel() == g) for g in range(int(key.max()) + 1)] if dst.size else []
            for group in groups:
                lengths = bounds[group + 1] - bounds[group]
                picked = np.concatenate([np.arange(bounds[e], bounds[e + 1]) for e in group])
                ops.append((_TERMS, region, group.size, entries, 0, base, 0, 0, *reading(masks[group[0]])))
                if region == _STAGING:
                    depends[target] |= masks[group[0]]
                dsts.append(dst[group])
                starts.append(terms + np.cumsum(lengths) - lengths)
                factors.append(block[1:, picked].T)
                entries += group.size
                terms += picked.size
            written.append(dst)
        for r, a, k, bb, c in b.blocks.get(target, []):
            assert all(v.min() >= 0 and v.max() < x_size for v in (a, bb, c)), "an x index out of range"
            dense = int(bool((np.diff(k) == 1).all()))
            mask = reads[np.concatenate([a, bb, c.ravel()])].any(axis=0)
            ops.append((_OUTER, region, r.size, k.size, listing(r, a, k, bb, c), base, dense, 0, *reading(mask)))
            if region == _STAGING:
                depends[target] |= mask
            written.append((r[:, None] + k[None, :]).ravel())
        written = np.concatenate(written) if written else np.zeros(0, np.int64)
        assert np.unique(written).size == written.size, f"target {target}: an entry written twice"
        assert written.size == 0 or (written.min() >= 0 and written.max() < sizes[target])
        free = np.ones(sizes[target] + 2, bool)  # (padded: every run has an end)
        free[written + 1] = False
        free[[0, -1]] = False
        edges = np.flatnonzero(np.diff(free.astype(np.int8)))
        first, stop = edges[0::2], edges[1::2]  # runs of free positions [first, stop) (unpadded)
        once = int(region == _STAGING)  # (nothing else writes there: zero for every design)
        operations.append((_ZERO, region, first.size, 0, listing(np.stack([first, stop - first], axis=1)), base, 0,
                           once, *always))
        operations += ops
        if region == _STAGING:
            # the runs of written positions (the rest holds zero for every design): the COPY of
            # an output whose structural zeros are in place already writes only these
            used = np.zeros(sizes[target] + 2, bool)
            used[written + 1] = True
            edges = np.flatnonzero(np.diff(used.astype(np.int8)))
            lo, hi = edges[0::2], edges[1::2]
            operations.append((_COPY, target, sizes[target], staged, listing(np.stack([lo, hi - lo], axis=1)), 0,
                               lo.size, 0, *always))
            staged += sizes[target]
    factors = np.concatenate(factors) if factors else np.zeros((0, 3), np.int64)
    lists = np.concatenate(lists) if lists else np.zeros(0, np.int64)
    assert factors.size == 0 or (factors.min() >= 0 and factors.max() < x_size), "an x index out of range"
    assert max(terms, listed[0], x_size) < 2**31
    constants = np.zeros(len(b.constants))
    for value, k in b.constants.items():
        constants[k] = value
    arguments = [c.index_t.ravel() for c in calls]
    arg_offsets = np.cumsum([0] + [a.size for a in arguments])[:-1]
    distinct = [np.unique(a) for a in arguments]
    row_offsets = np.cumsum([0] + [r.size for r in distinct])[:-1]
    meta = np.array([(c.points, c.index_t.shape[1], o, offset[id(c)], ro, r.size)
                     for c, o, ro, r in zip(calls, arg_offsets, row_offsets, distinct)], dtype=np.int64).reshape(-1, 6)
    i32 = lambda v: np.ascontiguousarray(v, dtype=np.int32)  # noqa: E731
    return _Program(
        kinds=tuple(c.kind for c in calls), calls=meta,
        arguments=i32(np.concatenate(arguments) if arguments else np.zeros(0)),
        call_rows=i32(np.concatenate(distinct) if distinct else np.zeros(0)),
        max_inputs=max([a.size for a in arguments] + [n, 1]), x_size=x_size, constants=constants,
        constants_at=derived_at + derived, operations=np.array(operations, dtype=np.int64).reshape(-1, 10),
        dst=i32(np.concatenate(dsts) if dsts else np.zeros(0)), start=i32(np.concatenate(starts + [[terms]])),
        factors=i32(factors), lists=i32(lists), rows=plan.rows.size, staging=max(staged, 1),
        output_rows=tuple(np.unique(np.concatenate([distinct[c] for c in np.flatnonzero(depends[m])]
                                                   + [np.zeros(0, np.int64)])).astype(np.intp)
                          for m in range(len(MATRICES))))


def assemble(brake: Brake, layout: DofLayout, *, friction_at: str = "surface", supports=None,
             backend: str = "auto") -> System:
    """The :class:`System` of ``brake`` on ``layout`` from the generated block kernels: the same
    arguments and the same matrices as :func:`brakegen.ritz_quadrature.assemble` (to round-off),
    unbatched (n × n; L a float; C None). ``backend``: :data:`BACKENDS`."""
    M, K, K_sup, A, B = _assemble(Designs.from_brakes([brake]), layout, friction_at, supports, backend)
    return System(layout, M[0], K[0], K_sup[0], A[0], B[0], brake.lining.stiffness, None)


def assemble_batch(designs: Designs | Sequence[Brake], layout: DofLayout, *, friction_at: str = "surface",
                   supports=None, backend: str = "auto", out: Buffers | None = None) -> System:
    """The Systems of N designs at once (``designs``: :class:`Designs` or a sequence of brakes):
    M, K, K_sup, A, B of shape (N, n, n), L of shape (N,). With the compiled fused path (module
    docstring) the matrices are C-contiguous, each design's in one piece; with the NumPy
    scatter they are views with the designs innermost in memory (``np.ascontiguousarray(
    system.M[k])`` for one design's own contiguous copy). Memory: 5·N·n² doubles for the
    matrices (NumPy path: plus temporaries of about the size of one (n², N) matrix, the drum ×
    drum products; fused: a few hundred kB of scratch); assemble 10⁴ designs of 77 coordinates
    in chunks of tens to a few hundred (``bench/ritz_assembly.py``). ``backend``:
    :data:`BACKENDS`. ``out``: :class:`Buffers` of at least N designs of this layout's size to
    write into — the matrices are then read-only views of them, valid until their next use;
    the fastest way to assemble chunk after chunk (no fresh memory; on the fused path only the
    structurally nonzero entries are written after the first chunk).

    ``supports``: as :func:`assemble`'s (one mapping for every design), where each stiffness
    (N/m, ≥ 0) may also be an array of N values, one per design (a Monte-Carlo study's scattered
    springs, :func:`brakegen.studies.ritz_batch.supports`); an end or spring given nowhere is
    free. Per-design springs are added to K_sup vectorised over the designs (no loop over them;
    on the fused path after its program, whose constants cannot vary by design)."""
    if not isinstance(designs, Designs):
        designs = Designs.from_brakes(designs)
    M, K, K_sup, A, B = _assemble(designs, layout, friction_at, supports, backend, out=out)
    return System(layout, M, K, K_sup, A, B, designs["lining.stiffness"].copy(), None)


__all__ = ["BACKENDS", "Buffers", "Designs", "KEYS", "assemble", "assemble_batch", "coordinate_type", "arc_kind_name",
           "end_kind_name", "drum_amplitudes", "characteristic_values"]
