"""Model convergence of the Ritz basis, and the paper's basis against the converged Ritz model.

**The ladder.** A brake is solved on a ladder of Ritz bases, rung k = (drum orders 0 … N_k,
n_k flexural modes per shoe family), all other basis choices (drum extensible or not, shoe rigid-body motion, friction_at, f_max,
supports) as the Ritz brake has them. A brake of basis "paper" is run as a Ritz brake with the
defaults of :mod:`brakegen.ritz_params` (:func:`ritz_variant`: extensible drum, shoe rigid-body
motion, friction at the contact surface, f_max = 10 kHz, free shoes — a paper file has no
supports — and undamped: [model] damping is not carried over, as the paper's onsets it is
compared with below are the undamped per-order model's). Every system comes from
:func:`brakegen.ritz_analysis.system`, the one assembly entry point. The default ladder
(:func:`default_ladder`) is built around the basis whose answers the user reads: for a Ritz
brake with drum orders 0 … N₀ and n₀ modes per family, rungs (N₀ + 3k, n₀ + 2k) for
k = −2, −1, 0, 1 (those with N ≥ 2 and n ≥ 1), so the brake's own basis is judged against one
larger rung; for a paper brake (no Ritz basis of its own) N = 6, 9, 12, 15 with n = 2, 4, 6, 8.

Per rung: the μ = 0 natural frequencies below f_max (Hz) and every onset for 0 ≤ |μ| ≤ mu_max
below f_max (μ_c, frequency in Hz, content), from :mod:`brakegen.ritz_analysis`.

**Matching between rungs** is by frequency and content, never by index (a new rung adds modes
anywhere in the spectrum): a mode of rung k and one of rung k − 1 may be the same when their
frequencies differ by at most :data:`FREQ_WINDOW` (relative) and their contents — the
kinetic-energy shares of drum, each shoe's rigid and flexural parts and each drum order — by at
most :data:`CONTENT_WINDOW` (sum of absolute differences, 0 … 2); onsets in addition need μ_c
within :data:`MU_WINDOW`. Among those candidates the pairing of least total cost (the three
differences over their windows, summed) is chosen (``scipy.optimize.linear_sum_assignment``).
Modes of rung k − 1 up to :data:`BAND_MARGIN` × f_max are candidates, so a mode that sits just
below f_max on one rung and just above it on the other is still found.

**Verdict.** The change of a quantity at rung k is |x_k / x_{k−1} − 1|; a mode or onset of the
last rung is "converged" when it is matched on the last two rungs and its last change is below
:data:`TOLERANCE` (0.1 %) — with the default ladder of a Ritz brake that last change is the one
from the brake's own basis to the next larger rung, an estimate of the error of its answers — for an onset both μ_c and its frequency (a divergence, 0 Hz: μ_c
alone). Modes below :data:`ZERO_HZ` (the free shoes' rotations about the drum centre: 0 Hz up
to round-off) have no relative change and are not judged.

**Paper model vs Ritz model** (:func:`paper_vs_ritz`): the paper's basis — one drum order at a
time, one flexural mode per shoe (the brake's ``[model]`` field, family, order, method,
drum_orders), no rigid-body shoe motion, inextensible drum, friction at the neutral axes —
gives every onset per drum order (:func:`brakegen.stability.flutter_onsets` on each 4 × 4
model, undamped like the Ritz model, below f_max). Each onset, paper or Ritz, has a kind
(:func:`kind`): "drum" when the drum holds at least half of its kinetic energy, else "shoe
rigid" or "shoe flexural" (whichever of the shoes' parts holds more; the paper's shoes are
flexural only), and an order, the drum order holding the largest share of the drum's energy. A
paper onset and a Ritz onset are the same instability when kind and order agree and the
frequencies are within a factor :data:`PAPER_FREQ_FACTOR` (pairs taken nearest in frequency
first). Unpaired Ritz onsets are "missed by the paper", unpaired paper onsets "invented by the
paper".

Units: Hz, 1/s; μ as :mod:`brakegen.ritz_analysis` (searched in the direction of the brake's
signed friction, reported as |μ|).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time
from dataclasses import dataclass

from brakegen.errors import InputError
from brakegen.ritz_params import check_size

#: The default ladder of a paper brake: drum orders 0 … N and flexural modes per shoe family.
DEFAULT_DRUM_ORDERS = (6, 9, 12, 15)
DEFAULT_SHOE_MODES = (2, 4, 6, 8)
#: The default ladder of a Ritz brake: steps in drum order and in modes per family around its
#: own basis, and the rungs taken (k = −2 … 1: two smaller, its own, one larger).
ORDER_STEP, MODE_STEP = 3, 2
AROUND = (-2, -1, 0, 1)
#: A quantity is converged when its change to the previous rung is below this (relative).
TOLERANCE = 1e-3
#: Modes below this (Hz) are rigid-body motions (0 Hz up to round-off): not judged.
ZERO_HZ = 1.0
#: Matching windows between rungs: relative frequency, content (L1 of the shares), relative μ_c.
FREQ_WINDOW = 0.02
CONTENT_WINDOW = 0.3
MU_WINDOW = 0.2
#: Modes of the previous rung up to this × f_max are match candidates.
BAND_MARGIN = 1.2
#: A paper onset and a Ritz onset of the same kind and order pair when their frequencies are
#: within this factor of each other.
PAPER_FREQ_FACTOR = 2.0
#: A drum order named in a label holds at least this share of the drum's kinetic energy.
LABEL_SHARE = 0.25


# --------------------------------------------------------------------------------------------
# content: labels and kinds


def _orders(content: dict) -> list[tuple[int, float]]:
    """(S, share of the mode's energy) by decreasing share."""
    return sorted(((int(S), v) for S, v in content["drum_orders"].items()), key=lambda kv: (-kv[1], kv[0]))


def _order_name(S: int) -> str:
    return "S=0 (breathing)" if S == 0 else f"S={S}"


def kind(content: dict) -> tuple[str, int | None]:
    """(kind, order) of a Ritz mode's content (module docstring): kind "drum", "shoe rigid" or
    "shoe flexural"; order the drum order with the largest share (None: no drum coordinate)."""
    orders = _orders(content)
    S = orders[0][0] if orders and orders[0][1] > 0 else None
    if content["drum"] >= 0.5:
        return "drum", S
    rigid = content["leading_rigid"] + content["trailing_rigid"]
    flexural = content["leading_flexural"] + content["trailing_flexural"]
    return ("shoe rigid" if rigid >= flexural else "shoe flexural"), S


def label(content: dict) -> str:
    """A short name of a Ritz mode's content: "drum S=4 + S=0 (breathing)", "shoes rigid, drum
    S=3", "leading shoe rigid" (drum orders with at least :data:`LABEL_SHARE` of the drum's
    energy; a shoe named alone when it holds over twice the other's share)."""
    drum = content["drum"]
    main = [S for S, v in _orders(content) if drum > 0 and v >= LABEL_SHARE * drum]
    orders = " + ".join(_order_name(S) for S in main)
    if drum >= 0.5:
        return f"drum {orders}"
    k, _ = kind(content)
    lead, trail = content["leading"], content["trailing"]
    who = "leading shoe" if lead > 2 * trail else "trailing shoe" if trail > 2 * lead else "shoes"
    text = f"{who} {k.split()[1]}"
    return text + (f", drum {orders}" if drum >= 0.05 and orders else "")


def _vector(content: dict, orders: list[str]):
    import numpy as np

    parts = [content[k] for k in ("drum", "leading_rigid", "leading_flexural", "trailing_rigid",
                                  "trailing_flexural")]
    return np.array(parts + [content["drum_orders"].get(S, 0.0) for S in orders])


# --------------------------------------------------------------------------------------------
# the ladder


_WHERE = {"surface": "contact surface", "neutral": "neutral axes"}


def ritz_variant(brake):
    """(the brake as a Ritz brake, the sentence saying how). A Ritz brake is returned as it is;
    a paper brake gets ``[model.ritz]`` with the defaults of :class:`~brakegen.ritz_params.RitzModel`
    (drum orders are the ladder's), free shoes and no damping (module docstring)."""
    from brakegen.params import Damping
    from brakegen.ritz_params import RitzModel

    m = brake.model
    if m.basis == "ritz":
        r = m.ritz
        sup = "shoe supports as given" if r.supports else "free shoes (no supports given)"
        return brake, (f"its [model.ritz]: {r.drum} drum, shoe rigid-body motion {'on' if r.rigid else 'off'}, "
                       f"friction at the {_WHERE[r.friction_at]}, f_max = {r.f_max:g} Hz, {sup}")
    r = RitzModel(drum_orders=tuple(range(DEFAULT_DRUM_ORDERS[-1] + 1)))
    damped = (m.damping.drum, m.damping.leading, m.damping.trailing) != (0.0, 0.0, 0.0)
    # The values are a validated brake's and RitzModel's own defaults: nothing to re-validate.
    # (The copy's TOML document is still the paper one's; it is never written.)
    out = dataclasses.replace(brake, model=dataclasses.replace(m, basis="ritz", ritz=r, damping=Damping()))
    return out, ("run as a Ritz brake with the defaults of `[model.ritz]`: "
                 f"{r.drum} drum, shoe rigid-body motion on, friction at the {_WHERE[r.friction_at]}, "
                 f"f_max = {r.f_max:g} Hz, free shoes (no supports given)"
                 + ("; undamped ([model] damping is not used here: the Ritz model has component damping, but "
                    "these rungs are compared with the paper basis's undamped onsets)" if damped else ""))


def with_basis(ritz_brake, drum_max_order: int, shoe_modes: int):
    """The Ritz brake on drum orders 0 … ``drum_max_order`` and ``shoe_modes`` flexural modes per
    family (rigid-body motion, drum kind, friction_at, f_max and supports unchanged)."""
    r = dataclasses.replace(ritz_brake.model.ritz, drum_orders=tuple(range(drum_max_order + 1)),
                            symmetric=shoe_modes, antisymmetric=shoe_modes)
    return dataclasses.replace(ritz_brake, model=dataclasses.replace(ritz_brake.model, ritz=r))


def own_basis(brake) -> tuple[int, int] | None:
    """(N, n) of a Ritz brake whose basis is a ladder rung — drum orders exactly 0 … N and n
    flexural modes in both families — else None (a paper brake, or e.g. drum orders 2, 3, 5)."""
    if brake.model.basis != "ritz":
        return None
    r = brake.model.ritz
    N = max(r.drum_orders)
    if tuple(r.drum_orders) != tuple(range(N + 1)) or r.symmetric != r.antisymmetric:
        return None
    return N, r.symmetric


def default_ladder(brake) -> tuple[list[int], list[int]]:
    """The default (drum orders, shoe modes) lists of ``brake`` (module docstring): around its
    own basis when it has one (:func:`own_basis`), else the fixed paper-brake ladder."""
    from brakegen.ritz_params import MAX_DOF, MAX_ORDER, MAX_SHOE_MODES

    own = own_basis(brake)
    if own is None:
        return list(DEFAULT_DRUM_ORDERS), list(DEFAULT_SHOE_MODES)
    rungs = []
    for k in AROUND:
        N = min(own[0] + ORDER_STEP * k, MAX_ORDER)
        n = min(own[1] + MODE_STEP * k, MAX_SHOE_MODES)
        if N >= 2 and n >= 1 and (N, n) not in rungs and _rung_size(brake, N, n) <= MAX_DOF:
            rungs.append((N, n))
    if len(rungs) < 2:  # a basis at the largest orders and modes: one smaller rung below it
        rungs.insert(0, (max(own[0] - ORDER_STEP, 0), max(own[1] - MODE_STEP, 0)))
    return [N for N, _ in rungs], [n for _, n in rungs]


def _rung_size(ritz_brake, N: int, n: int) -> int:
    """Coordinates of rung N/n of a brake with ``model.ritz`` (drum type and rigid as its own)."""
    from brakegen.ritz_params import coordinate_count

    r = ritz_brake.model.ritz
    return coordinate_count(range(N + 1), r.drum, n, n, r.rigid)


def check_ladder(drum_orders, shoe_modes) -> list[tuple[int, int]]:
    """The rungs [(N, n), …] of two lists (one of them may have a single entry: held fixed).

    Each N an integer 0 … :data:`~brakegen.ritz_params.MAX_ORDER`, each n 0 …
    :data:`~brakegen.ritz_params.MAX_SHOE_MODES`; both non-decreasing, consecutive rungs
    different, at least two rungs. Raises the one-line InputError."""
    from brakegen.ritz_params import MAX_ORDER, MAX_SHOE_MODES

    drum_orders, shoe_modes = list(drum_orders), list(shoe_modes)
    for name, values, hi in (("--drum-orders", drum_orders, MAX_ORDER), ("--shoe-modes", shoe_modes, MAX_SHOE_MODES)):
        if not values:
            raise InputError(f"{name}: an empty list; give integers 0 … {hi}, e.g. {_default(name)}")
        for v in values:
            if not isinstance(v, numbers.Integral) or isinstance(v, bool) or not 0 <= v <= hi:
                raise InputError(f"{name}: {v!r} must be an integer 0 … {hi}")
        if any(b < a for a, b in zip(values, values[1:])):
            raise InputError(f"{name} {','.join(map(str, values))}: must not decrease (a ladder of growing bases)")
    if len(drum_orders) != len(shoe_modes) and 1 not in (len(drum_orders), len(shoe_modes)):
        raise InputError(f"--drum-orders has {len(drum_orders)} rungs, --shoe-modes {len(shoe_modes)}: give "
                         "lists of the same length (or one value to hold fixed)")
    n = max(len(drum_orders), len(shoe_modes))
    rungs = [(int(drum_orders[min(i, len(drum_orders) - 1)]), int(shoe_modes[min(i, len(shoe_modes) - 1)]))
             for i in range(n)]
    if n < 2:
        raise InputError("--drum-orders, --shoe-modes: a ladder needs at least two rungs (e.g. 6,9 and 2,4)")
    for a, b in zip(rungs, rungs[1:]):
        if a == b:
            raise InputError(f"rungs {a[0]}/{a[1]} repeat (drum orders/shoe modes): consecutive rungs must differ")
    return rungs


def _default(name: str) -> str:
    return ",".join(map(str, DEFAULT_DRUM_ORDERS if name == "--drum-orders" else DEFAULT_SHOE_MODES))


@dataclass(frozen=True)
class Rung:
    """One basis of the ladder: drum orders 0 … ``drum_max_order``, ``shoe_modes`` per family;
    ``n`` coordinates; ``modes`` (μ = 0, below BAND_MARGIN × f_max) and ``onsets`` (below f_max)
    of :mod:`brakegen.ritz_analysis`; ``seconds`` to assemble and solve it."""

    drum_max_order: int
    shoe_modes: int
    n: int
    modes: list
    onsets: list
    seconds: float

    @property
    def name(self) -> str:
        return f"{self.drum_max_order}/{self.shoe_modes}"


@dataclass(frozen=True)
class Track:
    """One mode or onset of the last rung followed down the ladder.

    ``values[k]``: (frequency_hz,) for a mode, (mu_c, frequency_hz) for an onset, at rung k
    (None where unmatched: the chain stops there). ``changes[k]``: per value, |x_k/x_{k−1} − 1|
    (None at the first rung, where unmatched, or for a 0 Hz value). ``content``: at the last
    rung. ``converged``: the verdict (None: not judged, a rigid-body mode below ZERO_HZ)."""

    label: str
    content: dict
    values: list
    changes: list
    converged: bool | None
    mechanism: str | None = None


@dataclass(frozen=True)
class Study:
    """The ladder's rungs, the tracked modes and onsets of the last rung, the settings."""

    rungs: list[Rung]
    modes: list[Track]
    onsets: list[Track]
    assumption: str
    f_max: float
    mu_max: float
    tolerance: float
    seconds: float
    brake: object  # the Ritz brake of the last rung
    own: int | None = None  # index of the rung that is the brake's own basis (None: not a rung)

    @property
    def judged(self) -> str:
        """What the verdict is about, in words ("the brake's basis 12/14 against 15/16")."""
        names = [r.name for r in self.rungs]
        if self.own is not None and self.own == len(names) - 2:
            return f"the brake's own basis {names[-2]} against the larger rung {names[-1]}"
        if self.own is not None and self.own == len(names) - 1:
            return f"the brake's own basis {names[-1]} against the smaller rung {names[-2]}"
        return f"rung {names[-1]} against rung {names[-2]}"

    @property
    def converged(self) -> bool:
        """Every judged mode and every onset of the last rung converged."""
        return all(t.converged is not False for t in self.modes + self.onsets)


def _rung(ritz_brake, N: int, n: int, mu_max: float) -> Rung:
    from brakegen import ritz_analysis as ra

    t0 = time.perf_counter()
    rb = with_basis(ritz_brake, N, n)
    sys = ra.system(rb)  # the one assembly entry point (generated kernels speed it up there)
    wide = dataclasses.replace(rb, model=dataclasses.replace(
        rb.model, ritz=dataclasses.replace(rb.model.ritz, f_max=BAND_MARGIN * rb.model.ritz.f_max)))
    modes = ra.natural_modes(wide, sys)
    ons = ra.onsets(rb, mu_max=mu_max, sys=sys)
    return Rung(N, n, sys.n, modes, ons, time.perf_counter() - t0)


def _change(a: float, b: float) -> float | None:
    """|b/a − 1|, None when a is 0 (nothing relative to compare)."""
    return abs(b / a - 1.0) if a != 0 else None


def _match(prev: list, cur: list, onsets: bool) -> dict[int, int]:
    """{index in cur: index in prev} of the least-cost pairing inside the windows."""
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    if not prev or not cur:
        return {}
    orders = sorted({S for x in prev + cur for S in x.content["drum_orders"]}, key=int)
    big = 1e6
    cost = np.full((len(cur), len(prev)), big)
    for i, a in enumerate(cur):
        va = _vector(a.content, orders)
        for j, b in enumerate(prev):
            fa, fb = a.frequency_hz, b.frequency_hz
            df = abs(fa - fb) / max(fa, fb) if max(fa, fb) >= ZERO_HZ else 0.0
            if not onsets and max(fa, fb) < ZERO_HZ:
                # two rigid-body modes (not judged): a double 0 Hz eigenvalue has no unique
                # vectors, so its content is arbitrary within the pair
                dc = 0.0
            else:
                dc = float(np.abs(va - _vector(b.content, orders)).sum())
            dm = abs(a.mu_c - b.mu_c) / max(a.mu_c, b.mu_c) if onsets else 0.0
            if df <= FREQ_WINDOW and dc <= CONTENT_WINDOW and dm <= MU_WINDOW:
                cost[i, j] = df / FREQ_WINDOW + dc / CONTENT_WINDOW + dm / MU_WINDOW
    rows, cols = linear_sum_assignment(cost)
    return {int(i): int(j) for i, j in zip(rows, cols) if cost[i, j] < big}


def _tracks(rungs: list[Rung], attr: str, f_max: float) -> list[Track]:
    onsets = attr == "onsets"
    lists = [getattr(r, attr) for r in rungs]
    links = [None] + [_match(lists[k - 1], lists[k], onsets) for k in range(1, len(rungs))]
    out = []
    for i, last in enumerate(lists[-1]):
        if not onsets and not last.frequency_hz < f_max:
            continue  # the margin above f_max is for matching only
        chain = [None] * len(rungs)
        chain[-1] = i
        for k in range(len(rungs) - 1, 0, -1):
            chain[k - 1] = links[k].get(chain[k]) if chain[k] is not None else None
        values, changes = [], []
        for k, j in enumerate(chain):
            x = None if j is None else lists[k][j]
            v = None if x is None else ((x.mu_c, x.frequency_hz) if onsets else (x.frequency_hz,))
            values.append(v)
            if v is None or k == 0 or values[k - 1] is None:
                changes.append(None)
            else:
                # the frequency (the last value) of a 0 Hz mode or a divergence has no relative change
                changes.append(tuple(None if n == len(v) - 1 and max(p, q) < ZERO_HZ else _change(p, q)
                                     for n, (p, q) in enumerate(zip(values[k - 1], v))))
        if not onsets and last.frequency_hz < ZERO_HZ:
            verdict = None
        else:
            c = changes[-1]
            verdict = c is not None and c[0] is not None and all(x is None or x < TOLERANCE for x in c)
        out.append(Track(label(last.content), last.content, values, changes, verdict,
                         getattr(last, "mechanism", None)))
    return out


def larger_basis(brake):
    """(the brake on the next larger basis, its own basis in words, the larger one in words), or
    None when there is none within the limits of :mod:`brakegen.ritz_params` (a paper brake, a
    basis at the limits).

    A ladder rung (drum orders 0 … N, n modes in both families: :func:`own_basis`) goes to the
    next rung N + 3, n + 2. Any other basis (orders with gaps, or that start above 0, or
    different counts per family) keeps its drum orders and gains the three above its highest,
    and each family gains two modes — the same steps, the orders and a family (0 modes) it
    leaves out left out."""
    from brakegen.ritz_params import MAX_DOF, MAX_ORDER, MAX_SHOE_MODES, coordinate_count

    if brake.model.basis != "ritz":
        return None
    r = brake.model.ritz
    own = own_basis(brake)
    if own is not None:
        N, n = min(own[0] + ORDER_STEP, MAX_ORDER), min(own[1] + MODE_STEP, MAX_SHOE_MODES)
        if (N, n) == own or _rung_size(brake, N, n) > MAX_DOF:
            return None
        return (with_basis(brake, N, n), f"drum orders 0…{own[0]}, {own[1]} flexural modes per family",
                f"drum orders 0…{N} and {n} modes")
    top = max(r.drum_orders)
    orders = tuple(sorted(set(r.drum_orders) | set(range(top + 1, min(top + ORDER_STEP, MAX_ORDER) + 1))))
    # a family left out (0 modes: e.g. a shoe arc where it has no real characteristic values)
    # stays out; the others gain MODE_STEP
    sym = min(r.symmetric + MODE_STEP, MAX_SHOE_MODES) if r.symmetric else 0
    anti = min(r.antisymmetric + MODE_STEP, MAX_SHOE_MODES) if r.antisymmetric else 0
    if (orders, sym, anti) == (tuple(sorted(r.drum_orders)), r.symmetric, r.antisymmetric) \
            or coordinate_count(orders, r.drum, sym, anti, r.rigid) > MAX_DOF:
        return None
    big = dataclasses.replace(r, drum_orders=orders, symmetric=sym, antisymmetric=anti)
    big = dataclasses.replace(brake, model=dataclasses.replace(brake.model, ritz=big))

    def words(o, a, b):
        return f"drum orders {_orders_text(o)}, {a} symmetric and {b} antisymmetric flexural modes"
    return big, words(sorted(r.drum_orders), r.symmetric, r.antisymmetric), words(orders, sym, anti)


def _orders_text(orders) -> str:
    """Drum orders as runs: 0…6, 8 (a sorted list of distinct integers)."""
    runs, out = [], []
    for k in orders:
        if runs and k == runs[-1][1] + 1:
            runs[-1][1] = k
        else:
            runs.append([k, k])
    for a, b in runs:
        out.append(str(a) if a == b else f"{a}, {b}" if b == a + 1 else f"{a}…{b}")
    return ", ".join(out)


def basis_check(brake, sys=None) -> str | None:
    """Whether a Ritz brake's own basis resolves its band: its μ = 0 modes below f_max against
    those of the next larger basis (:func:`larger_basis`: a ladder rung N, n against N + 3,
    n + 2; any other basis against its orders and three more above, two more modes per family),
    matched by frequency and content as :func:`study` matches them. The warning's text when
    some mode moves by more than :data:`TOLERANCE` or the larger basis has a mode below f_max
    the brake's lacks; None when every mode holds. The onsets are not scanned (``brakegen
    convergence`` does that): this costs one assembly and one symmetric eigen-solve of the
    larger basis. ``sys``: the brake's own system if already assembled. (Bases other than ladder
    rungs were not judged before: a 43-coordinate brake with 4 symmetric and 3 antisymmetric
    modes had its S = 2 mode at 1517.5 Hz against 1513.2 Hz converged — 0.28 % — unwarned.)"""
    from brakegen import ritz_analysis as ra

    larger = larger_basis(brake)
    if larger is None:
        return None
    big, own_words, big_words = larger
    f_max = brake.model.ritz.f_max

    def modes(rb, s):
        wide = dataclasses.replace(rb, model=dataclasses.replace(
            rb.model, ritz=dataclasses.replace(rb.model.ritz, f_max=BAND_MARGIN * f_max)))
        return ra.natural_modes(wide, s)

    mine = modes(brake, sys if sys is not None else ra.system(brake))
    try:
        theirs = modes(big, ra.system(big))
    except InputError:  # the larger basis does not exist for this brake (a shoe mode without real λ)
        return None
    rungs = [Rung(0, 0, 0, mine, [], 0.0), Rung(0, 0, 0, theirs, [], 0.0)]
    tracks = [t for t in _tracks(rungs, "modes", f_max) if t.converged is not None]
    bad = [t for t in tracks if t.converged is False]
    if not bad:
        return None
    new = sum(1 for t in bad if t.values[0] is None)
    moved = [t.changes[-1][0] for t in bad if t.changes[-1] is not None and t.changes[-1][0] is not None]
    what = []
    if moved:
        worst = max(moved)
        t = next(t for t in bad if t.changes[-1] is not None and t.changes[-1][0] == worst)
        what.append(f"{len(moved)} of its modes below f_max move by up to {100 * worst:.2g} % "
                    f"({t.values[0][0]:.1f} Hz, {t.label})")
    if new:
        what.append(f"{new} mode(s) below f_max appear that it lacks")
    return (f"model.ritz: the basis ({own_words}) does not "
            f"resolve f_max = {f_max:g} Hz — on {big_words}, " + " and ".join(what) +
            "; its onsets may move more (raise drum_max_order / shoe_modes; `brakegen convergence` shows how)")


def study(brake, drum_orders=None, shoe_modes=None, mu_max: float = 2.0) -> Study:
    """The convergence study of ``brake`` (module docstring) on the ladder of ``drum_orders`` ×
    ``shoe_modes`` (:func:`check_ladder`; None: that list of :func:`default_ladder`), onsets for
    0 ≤ |μ| ≤ ``mu_max``."""
    t0 = time.perf_counter()
    default = default_ladder(brake)
    rungs = check_ladder(default[0] if drum_orders is None else drum_orders,
                         default[1] if shoe_modes is None else shoe_modes)
    own = own_basis(brake)
    rb, assumption = ritz_variant(brake)
    for N, n in rungs:
        check_size("", f"--drum-orders/--shoe-modes rung {N}/{n}", _rung_size(rb, N, n))
    solved = [_rung(rb, N, n, mu_max) for N, n in rungs]
    f_max = rb.model.ritz.f_max
    return Study(solved, _tracks(solved, "modes", f_max), _tracks(solved, "onsets", f_max), assumption,
                 f_max, mu_max, TOLERANCE, time.perf_counter() - t0, with_basis(rb, *rungs[-1]),
                 rungs.index(own) if own in rungs else None)


# --------------------------------------------------------------------------------------------
# paper model vs Ritz model


@dataclass(frozen=True)
class PaperOnset:
    """One onset of the paper's basis: drum order ``S``, ``mu_c`` (|μ|), ``frequency_hz``,
    ``mechanism``, ``shares`` (kinetic energy: drum, leading, trailing) of the mode at μ_c."""

    S: int
    mu_c: float
    frequency_hz: float
    mechanism: str
    shares: dict

    @property
    def kind(self) -> tuple[str, int]:
        return ("drum" if self.shares["drum"] >= 0.5 else "shoe flexural"), self.S

    @property
    def label(self) -> str:
        return f"drum S={self.S}" if self.kind[0] == "drum" else f"shoes flexural, drum S={self.S}"


@dataclass(frozen=True)
class Comparison:
    """``matched``: [(PaperOnset, RitzOnset)]; ``missed``: Ritz onsets the paper's basis does
    not have; ``invented``: paper onsets the Ritz model does not have (module docstring)."""

    matched: list
    missed: list
    invented: list
    paper_basis: str


def paper_onsets(brake, mu_max: float, f_max: float) -> list[PaperOnset]:
    """Every onset of the paper's per-order 4 × 4 models (undamped) for 0 ≤ |μ| ≤ mu_max, in the
    direction of the brake's signed friction, with frequency below ``f_max``; by μ_c."""
    from brakegen.analysis import modes_at
    from brakegen.assembly import assemble
    from brakegen.stability import flutter_onsets

    sign = brake.model.friction_direction
    out = []
    for model in assemble(brake):
        for o in flutter_onsets(model.M, model.lining_stiffness, sign * model.friction_stiffness, p_max=mu_max):
            if not o.frequency_hz < f_max:
                continue
            undamped = dataclasses.replace(model, C=None)
            m = min(modes_at(undamped, sign * o.p), key=lambda md: abs(md.frequency_hz - o.frequency_hz))
            out.append(PaperOnset(model.S, float(o.p), float(o.frequency_hz), o.mechanism, dict(m.shares)))
    return sorted(out, key=lambda o: o.mu_c)


def paper_vs_ritz(brake, ritz_onsets: list, mu_max: float, f_max: float) -> Comparison:
    """The paper's onsets of ``brake`` (its ``[model]`` keys) against ``ritz_onsets`` (module
    docstring for the pairing rule)."""
    paper = paper_onsets(brake, mu_max, f_max)
    pairs = []
    for i, p in enumerate(paper):
        for j, r in enumerate(ritz_onsets):
            if p.kind == kind(r.content) and p.frequency_hz > 0 and r.frequency_hz > 0:
                ratio = abs(math.log(r.frequency_hz / p.frequency_hz))
                if ratio <= math.log(PAPER_FREQ_FACTOR):
                    pairs.append((ratio, i, j))
    used_p, used_r, matched = set(), set(), []
    for _, i, j in sorted(pairs):  # nearest in frequency first
        if i not in used_p and j not in used_r:
            used_p.add(i)
            used_r.add(j)
            matched.append((paper[i], ritz_onsets[j]))
    m = brake.model
    basis = (f"one drum order at a time (S = {', '.join(map(str, m.drum_orders))}), one {m.family} flexural "
             f"mode of order {m.order} per shoe ({m.field} field, {m.method} characteristic values), no "
             "rigid-body shoe motion, inextensible drum, friction at the neutral axes, undamped")
    return Comparison(sorted(matched, key=lambda pr: pr[1].mu_c),
                      [r for j, r in enumerate(ritz_onsets) if j not in used_r],
                      [p for i, p in enumerate(paper) if i not in used_p], basis)


# --------------------------------------------------------------------------------------------
# output: JSON, text, figure


def _ritz_onset_json(o) -> dict:
    return {"mu_c": o.mu_c, "frequency_hz": o.frequency_hz, "mechanism": o.mechanism, "label": label(o.content),
            "kind": kind(o.content)[0], "order": kind(o.content)[1], "content": o.content}


def _paper_onset_json(p: PaperOnset) -> dict:
    return {"S": p.S, "mu_c": p.mu_c, "frequency_hz": p.frequency_hz, "mechanism": p.mechanism,
            "label": p.label, "kind": p.kind[0], "shares": p.shares}


def to_json(s: Study, c: Comparison) -> dict:
    """The ``brakegen convergence --json`` document (keys in :mod:`brakegen.commands.convergence`)."""
    def track(t: Track, onset: bool) -> dict:
        d = {"label": t.label, "converged": t.converged, "content": t.content}
        if onset:
            d["mechanism"] = t.mechanism
            d["mu_c"] = [None if v is None else v[0] for v in t.values]
            d["frequency_hz"] = [None if v is None else v[1] for v in t.values]
            d["change_mu_c"] = [None if ch is None else ch[0] for ch in t.changes]
            d["change_frequency"] = [None if ch is None else ch[1] for ch in t.changes]
        else:
            d["frequency_hz"] = [None if v is None else v[0] for v in t.values]
            d["change"] = [None if ch is None else ch[0] for ch in t.changes]
        return d

    return {
        "assumption": s.assumption, "f_max": s.f_max, "mu_max": s.mu_max, "tolerance": s.tolerance,
        "rungs": [{"drum_max_order": r.drum_max_order, "shoe_modes": r.shoe_modes, "n": r.n,
                   "seconds": r.seconds} for r in s.rungs],
        "own_rung": s.own,
        "modes": [track(t, False) for t in s.modes],
        "onsets": [track(t, True) for t in s.onsets],
        "converged": s.converged,
        "paper_vs_ritz": {
            "paper_basis": c.paper_basis,
            "matched": [{"paper": _paper_onset_json(p), "ritz": _ritz_onset_json(r)} for p, r in c.matched],
            "missed_by_paper": [_ritz_onset_json(r) for r in c.missed],
            "invented_by_paper": [_paper_onset_json(p) for p in c.invented],
        },
        "seconds": s.seconds,
    }


def verdict_text(t: Track) -> str:
    if t.converged is None:
        return "rigid body (0 Hz), not judged"
    if t.converged:
        return f"converged (< {100 * TOLERANCE:g} %)"
    c = t.changes[-1]
    if c is None or c[0] is None:
        return "not converged (not found on the previous rung)"
    return f"not converged ({100 * max(x for x in c if x is not None):.2g} %)"


def _pct(x) -> str:
    return "" if x is None else f"{100 * x:.3f}%"


def _cells(t: Track, k: int, onset: bool) -> str:
    v, ch = t.values[k], t.changes[k]
    if v is None:
        return "—"
    main = f"{v[0]:.5f}" if onset else f"{v[0]:.2f}"
    return main + (f" ({_pct(ch[0])})" if ch is not None and ch[0] is not None else "")


def table_lines(s: Study, c: Comparison, source: str) -> list[str]:
    """The text of ``brakegen convergence``."""
    names = [r.name for r in s.rungs]
    w = max(18, *(len(n) + 2 for n in names))
    lw = max([len(t.label) for t in s.modes + s.onsets] + [10])
    out = [f"Model convergence — {source}, {s.assumption}",
           f"rungs (drum orders 0…N / flexural modes per shoe family); change to the previous rung in ( ); "
           f"converged: last change < {100 * s.tolerance:g} %",
           "  rung " + "".join(f"{n:>{w}}" for n in names),
           "  DOF  " + "".join(f"{r.n:>{w}}" for r in s.rungs),
           "  time " + "".join(f"{r.seconds:>{w - 2}.2f} s" for r in s.rungs),
           "",
           f"Natural frequencies at mu = 0 below {s.f_max:g} Hz [Hz]"]
    for i, t in enumerate(s.modes):
        out.append(f"{i + 1:>4}  {t.label:<{lw}}" + "".join(f"{_cells(t, k, False):>{w}}" for k in range(len(s.rungs)))
                   + f"  {verdict_text(t)}")
    out += ["", f"Onsets for |mu| <= {s.mu_max:g} below {s.f_max:g} Hz: mu_c per rung; f [Hz] at the last rung "
            "(its change)"]
    for i, t in enumerate(s.onsets):
        f = t.values[-1][1]
        fc = t.changes[-1][1] if t.changes[-1] is not None else None
        out.append(f"{i + 1:>4}  {t.label:<{lw}}" + "".join(f"{_cells(t, k, True):>{w}}" for k in range(len(s.rungs)))
                   + f"  {f:9.1f} Hz{' (' + _pct(fc) + ')' if fc is not None else ''}  {verdict_text(t)}")
    if not s.onsets:
        out.append("  (none)")
    out += ["", f"{'Converged' if s.converged else 'NOT converged'} ({s.judged}): "
            f"{sum(t.converged is True for t in s.modes)} of {sum(t.converged is not None for t in s.modes)} modes and "
            f"{sum(t.converged is True for t in s.onsets)} of {len(s.onsets)} onsets changed by less than "
            f"{100 * s.tolerance:g} %; {s.seconds:.1f} s", ""]
    out += paper_lines(c, s)
    return out


def paper_lines(c: Comparison, s: Study) -> list[str]:
    last = s.rungs[-1]
    lp = max([len(p.label) for p, _ in c.matched] + [len(p.label) for p in c.invented] + [6])
    lr = max([len(label(r.content)) for _, r in c.matched] + [len(label(r.content)) for r in c.missed] + [5])
    out = [f"Paper model vs Ritz model (rung {last.name}, n = {last.n}); paper basis: {c.paper_basis}",
           f"  {'paper':<{lp}} {'mu_c':>8} {'f [Hz]':>9}   {'Ritz':<{lr}} {'mu_c':>8} {'f [Hz]':>9}  verdict"]
    rows = [(p, r, "matched") for p, r in c.matched] + [(None, r, "missed by the paper") for r in c.missed] \
        + [(p, None, "invented by the paper") for p in c.invented]
    rows.sort(key=lambda row: (row[1] or row[0]).mu_c)
    for p, r, verdict in rows:
        left = f"{p.label:<{lp}} {p.mu_c:8.4f} {p.frequency_hz:9.1f}" if p else f"{'—':<{lp}} {'':>8} {'':>9}"
        right = f"{label(r.content):<{lr}} {r.mu_c:8.4f} {r.frequency_hz:9.1f}" if r else f"{'—':<{lr}} {'':>8} {'':>9}"
        out.append(f"  {left}   {right}  {verdict}")
    if not rows:
        out.append("  (no onsets in either model)")
    return out


def plot(s: Study, path) -> object:
    """The change to the previous rung against the DOF count: every judged μ = 0 frequency
    (grey) and every onset's μ_c (coloured), log scale, the tolerance dashed. Changes below 1e-9
    are drawn at 1e-9."""
    from brakegen import plots

    dof = [r.n for r in s.rungs]
    floor = 1e-9
    with plots._style():
        fig = plots._new_figure(6.4, 4.0)
        ax = fig.add_subplot()
        named = False
        for t in s.modes:
            pts = [(d, max(ch[0], floor)) for d, ch in zip(dof[1:], t.changes[1:]) if ch is not None and ch[0] is not None]
            if t.converged is None or not pts:
                continue
            ax.plot(*zip(*pts), color="0.7", lw=0.8, marker=".", label=None if named else "μ = 0 frequencies")
            named = True
        for t in s.onsets:
            pts = [(d, max(ch[0], floor)) for d, ch in zip(dof[1:], t.changes[1:]) if ch is not None and ch[0] is not None]
            if pts:
                ax.plot(*zip(*pts), marker="o", lw=1.4, label=f"μ_c {t.values[-1][0]:.4f}: {t.label}")
        ax.axhline(s.tolerance, color="k", ls="--", lw=0.8, label=f"{100 * s.tolerance:g} %")
        ax.set_yscale("log")
        ax.set_xlabel("degrees of freedom of the Ritz basis")
        ax.set_ylabel("change to the previous rung")
        ax.set_xticks(dof[1:], [f"{r.n}\n({r.name})" for r in s.rungs[1:]])
        ax.set_title("Model convergence: drum orders 0…N / shoe modes per family")
        ax.legend(fontsize=7, loc="best")
        return plots._write_figure(fig, path)


# --------------------------------------------------------------------------------------------
# the report's two sections


def _md_cell(t: Track, k: int, onset: bool) -> str:
    return _cells(t, k, onset).replace("%", " %")


def report_sections(brake, out_dir, mu_max: float, number: int, params_args: list[str]):
    """Sections ``number`` ("Model convergence") and ``number + 1`` ("Paper model vs Ritz
    model") of ``brakegen report`` for ``brake`` on the default ladder, the figure
    ``convergence.png`` in ``out_dir``: (Markdown lines, figure path, summary lines)."""
    import shlex

    from pathlib import Path

    s = study(brake, mu_max=mu_max)
    c = paper_vs_ritz(brake, s.rungs[-1].onsets, mu_max, s.f_max)
    path = plot(s, Path(out_dir) / "convergence.png")
    names = [r.name for r in s.rungs]
    command = " ".join(shlex.quote(a) for a in ["brakegen", "convergence", *params_args, "--mu-max", f"{mu_max:g}"])
    judged = [t for t in s.modes if t.converged is not None]
    n_modes = sum(t.converged is True for t in judged)
    n_ons = sum(t.converged is True for t in s.onsets)
    md = [
        f"## {number}. Model convergence",
        "",
        ("Sections 2–8 use the paper's basis. " if brake.model.basis == "paper" else "")
        + "The whole-brake Ritz model (SPEC §10) couples all drum "
        "orders, several flexural modes per shoe and the shoes' rigid-body motion in one system; here is "
        f"how its answers move with the size of its basis, for this brake {s.assumption}. Rungs N/n: drum "
        "orders 0…N, n flexural modes per shoe family. Modes and onsets are matched between rungs by "
        "frequency and content (kinetic-energy shares of drum orders and of the shoes' rigid and flexural "
        "parts), not by index; in parentheses the change to the previous rung; a quantity is converged "
        f"when its last change is below {100 * s.tolerance:g} %. The free shoes' rotations about the drum "
        f"centre (0 Hz) are not judged. Reproduce: `{command}`.",
        "",
        "| rung | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
        "| degrees of freedom | " + " | ".join(str(r.n) for r in s.rungs) + " |",
        "",
        f"Natural frequencies at μ = 0 below {s.f_max:g} Hz [Hz]:",
        "",
        "| mode | content | " + " | ".join(names) + " | verdict |",
        "|---|---|" + "---|" * len(names) + "---|",
    ]
    for i, t in enumerate(s.modes):
        md.append(f"| {i + 1} | {t.label} | " + " | ".join(_md_cell(t, k, False) for k in range(len(names)))
                  + f" | {verdict_text(t)} |")
    md += ["", f"Onsets for 0 ≤ |μ| ≤ {mu_max:g} below {s.f_max:g} Hz: μ_c per rung; frequency at the last rung:",
           "", "| onset | content | " + " | ".join(names) + " | f [Hz] | verdict |",
           "|---|---|" + "---|" * len(names) + "---|---|"]
    for i, t in enumerate(s.onsets):
        fc = t.changes[-1][1] if t.changes[-1] is not None else None
        f = f"{t.values[-1][1]:.1f}" + (f" ({_pct(fc).replace('%', ' %')})" if fc is not None else "")
        md.append(f"| {i + 1} | {t.label} | " + " | ".join(_md_cell(t, k, True) for k in range(len(names)))
                  + f" | {f} | {verdict_text(t)} |")
    if not s.onsets:
        md.append("| — | no onset in the search range | " + " | ".join("—" for _ in names) + " | — | — |")
    verdict = "converged" if s.converged else "not converged"
    md += ["", f"Verdict ({s.judged}; {s.rungs[-1].n} degrees of freedom on the last rung): {verdict} — "
           f"{n_modes} of {len(judged)} judged modes and {n_ons} of {len(s.onsets)} onsets changed by less than "
           f"{100 * s.tolerance:g} % between those rungs. Its cost: {len(s.rungs)} systems assembled and "
           "solved (the time is printed by `brakegen report` and `brakegen convergence`; report.md holds "
           "none, so a rerun writes the same bytes).", "",
           f"![model convergence]({path.name})", "",
           "The change to the previous rung against the basis size: every judged μ = 0 frequency (grey) and "
           "every onset's μ_c (coloured); dashed: the tolerance.", ""]

    last = s.rungs[-1]
    md += [f"## {number + 1}. Paper model vs Ritz model", "",
           f"The onsets of the paper's basis — {c.paper_basis} ("
           + ("section 3's model" if brake.model.basis == "paper" else "its `[model]` keys")
           + f", every onset per order below "
           f"{s.f_max:g} Hz, not only the first) — beside the Ritz model's on rung {last.name} ({last.n} degrees "
           "of freedom). An onset's kind is \"drum\" when the drum holds at least half of its kinetic energy, "
           "else \"shoe rigid\" or \"shoe flexural\" by the larger of the shoes' parts (the paper's shoes are "
           "flexural only), and its order is the drum order holding most of the drum's energy; a paper and a "
           f"Ritz onset are the same instability when kind and order agree and their frequencies are within a "
           f"factor {PAPER_FREQ_FACTOR:g}. The two models also differ in where friction acts (paper: neutral "
           "axes; Ritz: " + ("contact surface" if s.brake.model.ritz.friction_at == "surface" else "neutral axes")
           + "), which moves μ_c too.", "",
           "| paper: content | μ_c | f [Hz] | Ritz: content | μ_c | f [Hz] | verdict |",
           "|---|---|---|---|---|---|---|"]
    rows = [(p, r, "matched") for p, r in c.matched] + [(None, r, "missed by the paper") for r in c.missed] \
        + [(p, None, "invented by the paper") for p in c.invented]
    rows.sort(key=lambda row: (row[1] or row[0]).mu_c)
    for p, r, v in rows:
        left = f"{p.label} | {p.mu_c:.4f} | {p.frequency_hz:.1f}" if p else "— | | "
        right = f"{label(r.content)} | {r.mu_c:.4f} | {r.frequency_hz:.1f}" if r else "— | | "
        md.append(f"| {left} | {right} | {v} |")
    if not rows:
        md.append("| — | | | — | | | no onset in either model |")
    parts = [f"matches {len(c.matched)}"
             + (" (" + "; ".join(f"{p.label}: μ_c {p.mu_c:.4f} against {r.mu_c:.4f}, "
                                 f"{p.frequency_hz:.0f} against {r.frequency_hz:.0f} Hz" for p, r in c.matched) + ")"
                if c.matched else ""),
             f"misses {len(c.missed)}" + (" (" + ", ".join(f"{label(r.content)} at {r.frequency_hz:.0f} Hz"
                                                            for r in c.missed) + ")" if c.missed else ""),
             f"invents {len(c.invented)}" + (" (" + ", ".join(f"{p.label} at {p.frequency_hz:.0f} Hz"
                                                             for p in c.invented) + ")" if c.invented else "")]
    md += ["", f"Of the Ritz model's {len(s.onsets)} onsets the paper's basis " + "; ".join(parts) + ".", ""]
    lines = [f"Ritz convergence ({names[0]} ... {names[-1]}): {verdict}, {n_modes}/{len(judged)} modes, "
             f"{n_ons}/{len(s.onsets)} onsets within {100 * s.tolerance:g} % ({s.seconds:.1f} s: "
             + ", ".join(f"{r.name} {r.n} DOF {r.seconds:.1f} s" for r in s.rungs) + ")",
             f"paper vs Ritz onsets: {len(c.matched)} matched, {len(c.missed)} missed, {len(c.invented)} invented "
             "by the paper"]
    return md, path, lines
