"""The Ritz model against the independent finite-element reference (issue 8, item 6).

For each brake variant — {reference, truck, unequal shoes} × {free, supported (PIN)} ×
{friction at the contact surface, at the neutral axes}, and brakes drawn at random
(:func:`drawn`: arcs, placements, lining, drum wall, shoe inertias, supports and friction
kinematics, a fixed seed; ``drawn`` runs them; :func:`wide`: besides those the drum's size and
materials, the lining's thickness and width, the shoes' T-section and materials and the rotation
direction, its own seed; ``wide`` runs them; :func:`corners`: brakes at the edges a valid file
reaches — a lining near the top or bottom of the plausible moduli, 40–60° and 155–170° unequal
arcs, a 2–4 mm drum wall, supports from near-free to 1e12 N/m — ``corners`` runs them) — the μ = 0 frequencies below 10 kHz
and every onset below 10 kHz for 0 ≤ |μ| ≤ 2 in the brake's friction direction (μ < 0 for
reverse rotation: both models build forward friction and search in
``brake.model.friction_direction``; μ_c is printed as |μ|), side by side:

- **Ritz** (quadrature assembly, :mod:`brakegen.ritz_quadrature`; drum orders 0…24 extensible,
  6 flexural modes per family + rigid per shoe, 14 per family with supports; onsets by
  :func:`brakegen.stability.flutter_onsets`), and its change from a smaller basis (orders
  0…18, same modes) and from more shoe modes (+4 per family) as its convergence check;
- **FE** (:mod:`brakegen.reference.fe`, curved-beam elements, written separately) on the mesh
  sequence 3°, 1.5°, 0.75° (drum and shoes refined together), onsets by its own 4001-point grid
  scan (bisected) on its μ = 0 modes to 80 kHz (higher above a stiff lining: :func:`fe_modal_f_max`), and the Richardson extrapolation of each
  frequency and onset from the two finest meshes with the FE's order p = 2 — the order
  observed on the three meshes is printed per onset (log₂ of the ratio of successive changes).

Why the extrapolation: an onset born of a near-degenerate pair (two modes split by δf ≈ 1 Hz
at 8 kHz) has μ_c ∝ δf, so its relative error is the split's, f/δf ≈ 6000 times the relative
error of the frequencies themselves: the 3° mesh, whose frequencies are within 2e-5 of
converged, is 90 % off in that μ_c. Both models must be converged to the split; the printout
shows they then agree.

Targets (issue 8): frequencies within 0.3 %, every onset μ_c within 2 % and none missing or
extra, onset frequencies within 0.5 %.

Damped (``damped`` [VARIANT …], :data:`DAMPED`): the same comparison with each component damped
in its own modes (:data:`DAMPING`: drum 1 %, leading shoe 2 %, trailing 0.5 %; ``damped drawn``:
the drawn brakes, each with ratios of its own, :func:`drawn_damping`; ``damped wide``: the
wide ones, ratios from seed :data:`WIDE_SEED` + 1; ``damped corners``: seed :data:`CORNERS_SEED` + 1;
``damped "corners 1" "corners 4"``: brakes of one draw, each with the ratios the whole draw gives
it) — Ritz by :func:`brakegen.ritz_analysis.damped`, the FE by its own component damping over all
its modes (:func:`brakegen.reference.fe.component_damping`) and a dense state-space scan
(:func:`brakegen.reference.fe.damped_onsets`, on its modes below 160 kHz or the undamped rule's
cut where that is higher, :func:`damped_modal_f_max`): an independent check of the damping model
too.

Reversed (``reverse`` [VARIANT …], ``damped reverse`` [VARIANT …]): the same variants turning the
other way (:func:`reversed_brake`: ``model.rotation = "reverse"``, nothing else changed; damped
with the same ratios) — the twelve fixed variants by default, ``reverse drawn`` the drawn ones
(the wide draw sets its own rotation and is not reversed). A brake that is its own mirror image
(equal shoes placed symmetrically, free or with mirrored supports) has the forward onsets
reversed, so only the others test anything new: the free reference and truck brakes are such
mirror images (the check then is of the direction's plumbing only); the unequal shoes, the PIN
supports (a pin at each shoe's start, the mirror puts it at the end) and the drawn brakes are not.

Run: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python bench/ritz_vs_fe.py [damped] [reverse] [VARIANT …]``
(VARIANT: a name of :func:`brakes` or a substring of names, e.g. ``unequal``, ``drawn``,
``wide``, ``corners``; ≈ 30 s each undamped — corners 1 and 3, on more FE modes, ≈ 2–5 min — ≈ 4 min damped — corners 1, on its modes below 317 kHz, ≈ 7 min).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

F_MAX = 10_000.0
MU_MAX = 2.0
PIN = {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}}
#: FE mesh sequence: drum elements (3°, 1.5°, 0.75°); the shoes get the same element size.
FE_MESHES = (120, 240, 480)
#: The FE's order of convergence in h (O(h²): the extensible drum's tangential field).
FE_ORDER = 2.0
#: Converged Ritz basis: drum orders 0…RITZ_ORDERS, shoe modes per family (free, supported).
RITZ_ORDERS = 24
RITZ_MODES = {"free": 6, "supported": 14}


def _truck(ref):
    truck = ref
    for key, value in (("drum.braking_radius", 0.2), ("drum.wall", 0.03), ("drum.length", 0.15),
                       ("shoe.radius", 0.2 - 0.008 - 0.012), ("shoe.area", 1.2e-3),
                       ("shoe.inertia", 2.4e-7), ("lining.thickness", 0.008), ("lining.width", 0.15),
                       ("lining.contact_radius", 0.2)):
        truck = truck.with_value(key, value)
    return truck


def brakes():
    """{"<brake>, <free|supported>, <surface|neutral>": (brake, supports, friction_at)}."""
    from brakegen import params

    ref = params.reference("paper")
    unequal = (ref.with_value("leading.arc", 110.0).with_value("trailing.arc", 140.0)
               .with_value("trailing.start", 190.0))
    out = {}
    for name, brake in (("reference", ref), ("truck", _truck(ref)), ("unequal shoes", unequal)):
        for sup, supports in (("free", None), ("supported", {"leading": PIN, "trailing": PIN})):
            for at in ("surface", "neutral"):
                out[f"{name}, {sup}, {at}"] = (brake, supports, at)
    out.update(drawn(ref))
    out.update(wide(ref))
    out.update(corners(ref))
    return out


#: Seed of the drawn brakes (:func:`drawn`), fixed so that their results can be quoted.
DRAWN_SEED = 2026
N_DRAWN = 4


def _drawn_supports(rng) -> dict:
    """Each shoe's springs, log-uniform from ``rng``: radial and tangential at its start
    (1e7…1e10 N/m), tangential at its end (1e6…1e9 N/m)."""
    return {shoe: {"start": {"radial": float(10 ** rng.uniform(7, 10)),
                             "tangential": float(10 ** rng.uniform(7, 10))},
                   "end": {"tangential": float(10 ** rng.uniform(6, 9))}}
            for shoe in ("leading", "trailing")}


def drawn(ref, seed: int = DRAWN_SEED, n: int = N_DRAWN):
    """Brakes no one tuned the basis on: {"drawn K, <free|supported>, <surface|neutral>": …}
    from numpy.random.default_rng(seed) — arcs 90…150° each, the leading shoe starting within
    ±20° of 0 and the trailing one within ±15° of 180° (≥ 5° apart, drawn again otherwise), lining modulus log-uniform
    1e8…3e9 Pa, drum wall ×0.8…1.2, each shoe's second moment ×0.7…1.4; supports free or, at
    each shoe's start, radial and tangential springs log-uniform 1e7…1e10 N/m and at its end a
    tangential one 1e6…1e9 N/m; friction at the surface (odd K) or the neutral axes (even K)."""
    rng = np.random.default_rng(seed)
    out = {}
    for k in range(1, n + 1):
        while True:  # 5° at least between the shoes, either side
            lead, trail = rng.uniform(90.0, 150.0, 2)
            s_lead, s_trail = rng.uniform(-20.0, 20.0), rng.uniform(165.0, 195.0)
            if s_trail >= s_lead + lead + 5.0 and s_trail + trail + 5.0 <= s_lead + 360.0:
                break
        b = (ref.with_value("leading.arc", float(lead)).with_value("trailing.arc", float(trail))
             .with_value("leading.start", float(s_lead)).with_value("trailing.start", float(s_trail))
             .with_value("lining.E", float(10 ** rng.uniform(8.0, np.log10(3e9))))
             .with_value("drum.wall", ref.value("drum.wall") * float(rng.uniform(0.8, 1.2))))
        for shoe in ("leading", "trailing"):
            b = b.with_value(f"{shoe}.inertia", ref.value("shoe.inertia") * float(rng.uniform(0.7, 1.4)))
        supported = rng.uniform() < 0.5
        supports = None
        if supported:
            supports = _drawn_supports(rng)
        at = "surface" if k % 2 else "neutral"
        out[f"drawn {k}, {'supported' if supported else 'free'}, {at}"] = (b, supports, at)
    return out


#: Seed of the wide draw (:func:`wide`), fixed so that its results can be quoted.
WIDE_SEED = 2031
N_WIDE = 4


def t_section(rim_width: float, rim: float, web: float, depth: float) -> tuple[float, float, float]:
    """A shoe's T-section — a rim ``rim_width`` × ``rim`` (axial × radial, its outer face under the
    lining) and a web ``web`` thick, ``depth`` deep radially inward from the rim (m): (area m²,
    second moment about the centroid for in-plane bending m⁴, depth of the centroid below the
    rim face m). The reference shoe (45 × 4 rim, 5 × 30 web) gives 330 mm², 3.5135e-8 m⁴,
    9.727 mm (``data/reference.toml``)."""
    a_r, a_w = rim_width * rim, web * depth
    y_r, y_w = rim / 2, rim + depth / 2           # centroids below the rim face
    area = a_r + a_w
    c = (a_r * y_r + a_w * y_w) / area
    inertia = (rim_width * rim ** 3 / 12 + a_r * (c - y_r) ** 2
               + web * depth ** 3 / 12 + a_w * (y_w - c) ** 2)
    return area, inertia, c


def wide(ref, seed: int = WIDE_SEED, n: int = N_WIDE):
    """Brakes that also vary what :func:`drawn` keeps: {"wide K, <free|supported>,
    <surface|neutral>, <forward|reverse>": …} from numpy.random.default_rng(seed). As
    :func:`drawn`: arcs, starts, lining modulus, supports' springs (ranges of :func:`drawn`).
    Besides: the braking radius r_b uniform 0.10…0.22 m (= the lining's contact radius); the drum
    wall r_b × 0.12…0.28 (reference 0.244, truck 0.15) and its length the lining width × 1…1.5;
    drum E 90…140 GPa, ρ 6900…7400 kg/m³ (grey cast iron); lining thickness 3…12 mm and width
    log-uniform 30…150 mm; the shoes' T-section (:func:`t_section`: rim as wide as the lining,
    3…8 mm thick; web 4…10 mm thick, r_b × 0.15…0.30 deep — area and second moment of one
    section), their E 100…210 GPa and ρ 7000…7900 kg/m³ (cast iron to steel), and their
    neutral radius r_b − lining thickness − the section's centroid depth (as :func:`_truck`).
    The kinematics form an orthogonal array over the 4 brakes — supports at K = 1, 2, friction
    at the surface at odd K, reverse rotation at K = 2, 3 — so that each pair of the three
    choices occurs."""
    rng = np.random.default_rng(seed)
    out = {}
    for k in range(1, n + 1):
        while True:  # 5° at least between the shoes, either side (as drawn)
            lead, trail = rng.uniform(90.0, 150.0, 2)
            s_lead, s_trail = rng.uniform(-20.0, 20.0), rng.uniform(165.0, 195.0)
            if s_trail >= s_lead + lead + 5.0 and s_trail + trail + 5.0 <= s_lead + 360.0:
                break
        r_b = float(rng.uniform(0.10, 0.22))
        h_l = float(rng.uniform(0.003, 0.012))
        width = float(10 ** rng.uniform(np.log10(0.03), np.log10(0.15)))
        area, inertia, c = t_section(width, float(rng.uniform(0.003, 0.008)),
                                     float(rng.uniform(0.004, 0.010)), r_b * float(rng.uniform(0.15, 0.30)))
        values = {
            "leading.arc": lead, "trailing.arc": trail, "leading.start": s_lead, "trailing.start": s_trail,
            "lining.E": 10 ** rng.uniform(8.0, np.log10(3e9)),
            # the radii first, in an order that keeps each intermediate brake valid (the shoe
            # inside the contact radius, the contact radius at the braking surface)
            "drum.braking_radius": r_b, "lining.contact_radius": r_b, "lining.thickness": h_l,
            "shoe.radius": r_b - h_l - c, "lining.width": width,
            "drum.wall": r_b * rng.uniform(0.12, 0.28), "drum.length": width * rng.uniform(1.0, 1.5),
            "drum.E": rng.uniform(90e9, 140e9), "drum.rho": rng.uniform(6900.0, 7400.0),
            "shoe.area": area, "shoe.inertia": inertia,
            "shoe.E": rng.uniform(100e9, 210e9), "shoe.rho": rng.uniform(7000.0, 7900.0),
        }
        b = ref
        for key, value in values.items():
            b = b.with_value(key, float(value))
        reverse = k in (2, 3)
        if reverse:
            b = b.with_value("model.rotation", "reverse")
        supported = k in (1, 2)
        supports = None
        if supported:
            supports = _drawn_supports(rng)
        at = "surface" if k % 2 else "neutral"
        out[f"wide {k}, {'supported' if supported else 'free'}, {at}, {'reverse' if reverse else 'forward'}"] = (
            b, supports, at)
    return out


#: Seed of the corner draw (:func:`corners`; its damping ratios: seed + 1), fixed so that its
#: results can be quoted.
CORNERS_SEED = 2033
#: Lining moduli of the corners, Pa: stiff near the top of ``params``' plausible range (1e10),
#: soft near its bottom (1e7).
STIFF_LINING, SOFT_LINING = (5e9, 1e10), (1e7, 3e7)
#: Support springs of the corners, N/m (log-uniform): near-free (below the lining's stiffness of
#: a shoe's rigid motion by 4–6 decades) and very stiff (a pin of ~1e9 and 100–1000 × that).
NEAR_FREE, VERY_STIFF = (1e3, 1e5), (1e11, 1e12)


def _log_uniform(rng, lo_hi) -> float:
    lo, hi = lo_hi
    return float(10 ** rng.uniform(np.log10(lo), np.log10(hi)))


def corners(ref, seed: int = CORNERS_SEED):
    """Brakes at the edges of what a valid file reaches: {"corners K, <lining>, <arcs>, <wall>,
    <supports>, <surface|neutral>": …} from numpy.random.default_rng(seed), each of the four
    in its own corner of the paper reference brake (everything not named is the reference's):

    1. a very stiff lining (:data:`STIFF_LINING`, log-uniform: a Winkler stiffness E_l b/h_l ≈
       1e11 N/m² against the shoe's bending EI/R⁴ ≈ 1.4e8), long unequal arcs 155…170° each
       (the gaps between them 5° at least), springs :data:`NEAR_FREE` at each shoe's start
       (radial, tangential) and end (tangential), friction at the surface;
    2. a very soft lining (:data:`SOFT_LINING`), short unequal arcs 40…60°, a thin drum wall
       (r_b × 0.02…0.04, 2…4 mm: the drum's order n near 70 n² Hz, a dozen orders below 10 kHz),
       very stiff springs (:data:`VERY_STIFF`) at each shoe's start and end, friction at the
       neutral axes;
    3. a very stiff lining, short arcs, the thin drum wall, free shoes, friction at the surface;
    4. a very soft lining, long arcs, an anchor pin (:data:`VERY_STIFF` radial and tangential
       at each shoe's start) and a soft actuator (:data:`NEAR_FREE` tangential at its end),
       friction at the neutral axes.

    The arcs differ by 3° at least between the shoes; the leading shoe starts within ±10° of 0°,
    the trailing one after it at a gap drawn uniformly in what is left (≥ 5° either side)."""
    rng = np.random.default_rng(seed)
    plan = ((STIFF_LINING, (155.0, 170.0), False, "near-free", "surface"),
            (SOFT_LINING, (40.0, 60.0), True, "very stiff", "neutral"),
            (STIFF_LINING, (40.0, 60.0), True, "free", "surface"),
            (SOFT_LINING, (155.0, 170.0), False, "pin and actuator", "neutral"))
    out = {}
    for k, (lining, arcs, thin, sup, at) in enumerate(plan, start=1):
        while True:  # unequal shoes
            lead, trail = (float(a) for a in rng.uniform(*arcs, 2))
            if abs(lead - trail) >= 3.0:
                break
        s_lead = float(rng.uniform(-10.0, 10.0))
        gap = float(rng.uniform(5.0, 360.0 - lead - trail - 5.0))
        s_trail = s_lead + lead + gap
        b = (ref.with_value("leading.arc", lead).with_value("trailing.arc", trail)
             .with_value("leading.start", s_lead).with_value("trailing.start", s_trail)
             .with_value("lining.E", _log_uniform(rng, lining)))
        r_b = ref.value("drum.braking_radius")
        wall = r_b * float(rng.uniform(0.02, 0.04)) if thin else ref.value("drum.wall") * float(rng.uniform(0.8, 1.2))
        b = b.with_value("drum.wall", wall)
        supports = None
        if sup == "near-free":
            supports = {s: {"start": {"radial": _log_uniform(rng, NEAR_FREE), "tangential": _log_uniform(rng, NEAR_FREE)},
                            "end": {"tangential": _log_uniform(rng, NEAR_FREE)}} for s in ("leading", "trailing")}
        elif sup == "very stiff":
            supports = {s: {e: {"radial": _log_uniform(rng, VERY_STIFF), "tangential": _log_uniform(rng, VERY_STIFF)}
                            for e in ("start", "end")} for s in ("leading", "trailing")}
        elif sup == "pin and actuator":
            supports = {s: {"start": {"radial": _log_uniform(rng, VERY_STIFF), "tangential": _log_uniform(rng, VERY_STIFF)},
                            "end": {"tangential": _log_uniform(rng, NEAR_FREE)}} for s in ("leading", "trailing")}
        names = (("stiff" if lining is STIFF_LINING else "soft") + " lining",
                 ("long" if arcs[0] > 90 else "short") + " arcs", ("thin" if thin else "normal") + " wall", sup, at)
        out[f"corners {k}, " + ", ".join(names)] = (b, supports, at)
    return out


def ritz(brake, supports, friction_at, orders=12, modes=6):
    from brakegen.layout import DofLayout
    from brakegen.ritz_quadrature import assemble

    layout = DofLayout.ritz(drum_orders=range(0, orders + 1),
                            shoe_modes={"symmetric": modes, "antisymmetric": modes, "rigid": True})
    return assemble(brake, layout, friction_at=friction_at, supports=supports)


def ritz_results(system, f_max=F_MAX, damping=None, sign=1.0):
    """(μ = 0 frequencies below ``f_max`` (Hz), [(|μ_c|, onset frequency Hz)] below ``f_max``)
    for μ in the direction ``sign`` (±1: the brake's ``model.friction_direction``; the system's
    K1 is forward rotation's); ``damping`` {"drum", "leading", "trailing": ζ}: C of
    :func:`brakegen.ritz_analysis.damped` (each component in its own modes), the frequencies
    still the undamped ones."""
    import scipy.linalg as sl

    from brakegen import ritz_analysis
    from brakegen.stability import flutter_onsets

    w2 = sl.eigh(system.K0, system.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    C = ritz_analysis.damped(system, damping).C if damping else None
    ons = flutter_onsets(system.M, system.K0, sign * system.K1, C, p_max=MU_MAX, f_max_hz=f_max)
    return f[f < f_max], [(o.p, o.frequency_hz) for o in ons if not damping or o.frequency_hz < f_max]


def fe_results(brake, supports, friction_at, n_drum=None, *, modal_f_max=80e3, n_grid=4001,
               f_max=F_MAX, damping=None):
    """FE (μ = 0 frequencies below ``f_max``, [(|μ_c|, onset frequency)] below ``f_max``) on a
    drum of ``n_drum`` elements (default 3°), shoes at the same element size; onsets by the
    FE's own grid scan of ``n_grid`` points on its modes below ``modal_f_max`` — damped by
    ``damping`` ({"drum", "leading", "trailing": ζ}, the FE's own component damping:
    :func:`brakegen.reference.fe.damped_onsets`, modes growing below 1.2 ``f_max`` counted) —
    μ in the brake's friction direction, which the FE model takes from the brake itself
    (``FEModel.direction``)."""
    from brakegen.reference import fe

    fm = fe.model(brake, friction_at=friction_at, supports=supports,
                  n_drum=n_drum or fe.DEFAULT_DRUM_ELEMENTS)
    lam, Phi = fe.modal_basis(fm, modal_f_max)
    f = np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * math.pi)
    if damping:
        ons = fe.damped_onsets(fm, damping, MU_MAX, f_max_hz=modal_f_max, band_hz=1.2 * f_max, n_grid=n_grid)
    else:
        ons = fe.scan_onsets(lam, Phi.T @ fm.K1 @ Phi, MU_MAX, n_grid=n_grid,  # 801 points miss a window (supported)
                             sign=fm.direction)
    return f[f < f_max], [(abs(o.mu_c), o.frequency_hz) for o in ons if o.frequency_hz < f_max]


def elastic(f):
    """Drop the zero modes (free shoes' rigid rotations, exact zeros in both models)."""
    f = np.asarray(f)
    return f[f > 1.0]


def match(a, b):
    """Pair two onset lists [(μ_c, f)] of equal length by least total relative distance (an
    onset list is sorted by μ_c; two onsets may swap order between models or meshes)."""
    from scipy.optimize import linear_sum_assignment

    if len(a) != len(b):
        raise ValueError(f"different onset counts {len(a)} and {len(b)}")
    if not a:
        return []
    cost = np.array([[abs(x[0] - y[0]) / y[0] + 10 * abs(x[1] - y[1]) / max(y[1], 1.0) for y in b]
                     for x in a])
    i, j = linear_sum_assignment(cost)
    return [(a[r], b[c]) for r, c in sorted(zip(i, j), key=lambda rc: b[rc[1]][0])]


def richardson(coarse, fine, p=FE_ORDER):
    """Extrapolate a quantity computed at h and h/2 with error C·hᵖ: fine + (fine − coarse)/(2ᵖ − 1)."""
    return fine + (fine - coarse) / (2.0 ** p - 1.0)


def observed_order(a1, a2, a3, floor=1e-4):
    """log₂((a1 − a2)/(a2 − a3)) on meshes h, h/2, h/4; None when the quantity is converged
    already on the coarsest mesh (|a1 − a3| < ``floor``·|a3|; 1e-4 for an onset: its changes are
    then at the level of the scan's and the modal truncation's own noise, their ratio
    meaningless); NaN when the changes have opposite signs (not in the asymptotic range)."""
    d1, d2 = a1 - a2, a2 - a3
    if abs(a1 - a3) < floor * abs(a3):
        return None
    if d1 * d2 <= 0:
        return math.nan
    return math.log2(d1 / d2)


def fe_sequence(brake, supports, friction_at, meshes=FE_MESHES, **kw):
    """The FE on a mesh sequence and extrapolated: {"levels": [(n_drum, freqs, onsets, s)],
    "freqs": extrapolated frequencies, "onsets": [(μ_c, f) extrapolated], "order": [observed p
    per onset or None], "order_f": median observed p of the frequencies that move}."""
    levels = []
    for n in meshes:
        t0 = time.perf_counter()
        f, ons = fe_results(brake, supports, friction_at, n, **kw)
        levels.append((n, elastic(f), ons, time.perf_counter() - t0))
    fs = [lv[1] for lv in levels]
    if len({len(f) for f in fs}) != 1:
        raise RuntimeError(f"mode counts below {F_MAX:g} Hz differ between meshes: {[len(f) for f in fs]}")
    fine = levels[-1][2]
    ons = []
    for n, _, level, _ in levels:  # each mesh's onsets in the finest mesh's order
        if len(level) != len(fine):
            raise RuntimeError(f"{len(level)} onsets at {360 / n:g}°, {len(fine)} at the finest mesh")
        ons.append([a for a, _ in match(level, fine)])
    ext_f = richardson(fs[-2], fs[-1])
    ext_on = [(richardson(a[0], b[0]), richardson(a[1], b[1])) for a, b in zip(ons[-2], ons[-1])]
    order = [observed_order(*(o[k][0] for o in ons)) if len(ons) >= 3 else None
             for k in range(len(ons[-1]))]
    p_f = [observed_order(*(f[k] for f in fs), floor=1e-8) for k in range(len(fs[-1]))] if len(fs) >= 3 else []
    p_f = [p for p in p_f if p is not None and not math.isnan(p)]
    return {"levels": levels, "onsets_by_level": ons, "freqs": ext_f, "onsets": ext_on,
            "order": order, "order_f": float(np.median(p_f)) if p_f else None}


def ritz_converged(brake, supports, friction_at, orders=RITZ_ORDERS, modes=None, damping=None):
    """Ritz at the converged basis and its changes: {"n", "freqs", "onsets", "t",
    "d_orders": max relative change of μ_c from orders 0…orders−6, "d_modes": from 4 more
    shoe modes per family}."""
    modes = modes or RITZ_MODES["supported" if supports else "free"]
    sign = brake.model.friction_direction
    t0 = time.perf_counter()
    system = ritz(brake, supports, friction_at, orders=orders, modes=modes)
    f, ons = ritz_results(system, damping=damping, sign=sign)
    t = time.perf_counter() - t0
    out = {"n": system.layout.size, "freqs": elastic(f), "onsets": ons, "t": t}
    for key, (o, m) in (("d_orders", (orders - 6, modes)), ("d_modes", (orders, modes + 4))):
        _, other = ritz_results(ritz(brake, supports, friction_at, orders=o, modes=m), damping=damping, sign=sign)
        try:
            out[key] = max((abs(x[0] - y[0]) / y[0] for x, y in match(other, ons)), default=0.0)
        except ValueError:
            out[key] = math.inf
    return out


def deviations(freqs_r, ons_r, freqs_f, ons_f):
    """(max |Δf|/f of the μ = 0 frequencies, max |Δμ_c|/μ_c, max |Δf|/max(f, 1 Hz) of the onsets)
    — the onset entries None when the counts differ (an onset missing or extra)."""
    n = min(len(freqs_r), len(freqs_f))
    df = float(np.max(np.abs(freqs_r[:n] - freqs_f[:n]) / freqs_f[:n])) if n else 0.0
    if len(ons_r) != len(ons_f) or len(freqs_r) != len(freqs_f):
        return df, None, None
    pairs = match(ons_r, ons_f)
    dmu = max((abs(a[0] - b[0]) / b[0] for a, b in pairs), default=0.0)
    dhz = max((abs(a[1] - b[1]) / max(b[1], 1.0) for a, b in pairs), default=0.0)  # (1 Hz: a divergence)
    return df, dmu, dhz


#: The damped comparisons (``damped``): these variants with :data:`DAMPING`, the FE on its modes
#: below :func:`damped_modal_f_max` on a 2001-point grid, meshes 3° and 1.5° (Richardson from the two).
DAMPED = ("reference, free, surface", "reference, supported, surface", "truck, supported, surface",
          "drawn 2, supported, neutral")
DAMPING = {"drum": 0.01, "leading": 0.02, "trailing": 0.005}
#: The damped FE's modal truncation: damping reaches higher modes than friction does — on its
#: modes below 20 kHz one reference-brake onset was 1.3 % off, below 40 kHz one of drawn 3's
#: 2.3 % (0.9331 against 0.9121 at 80 kHz and 0.9124 at 160 kHz; Ritz 0.9148) and another moved
#: past μ = 2 (2.0006; 1.9975 and 1.9973 at 80 and 160 kHz; Ritz 1.9973).
DAMPED_MODAL_F_MAX = 160e3


def drawn_damping(names, seed: int = DRAWN_SEED + 1) -> dict:
    """For ``damped drawn`` (``damped wide``: seed :data:`WIDE_SEED` + 1): per drawn brake its own ratios, each component's ζ log-uniform
    0.1 … 5 % from numpy.random.default_rng(seed), in the order of ``names``."""
    rng = np.random.default_rng(seed)
    return {n: {c: float(10 ** rng.uniform(-3, np.log10(0.05))) for c in ("drum", "leading", "trailing")}
            for n in names}


#: The FE's modal truncation (undamped) lies at least this many times above the lining's
#: foundation frequencies (:func:`foundation_hz`), and at 80 kHz at least.
FE_CUT_OVER_FOUNDATION = 11.0


def foundation_hz(brake) -> float:
    """The highest of the drum's and the shoes' frequencies on the lining alone, √(k/ρA)/2π with
    k = E_l b_l / h_l (N/m²) — the band where the lining's static response lives: friction
    acts through L·(u_s − u_d), whose modal expansion converges only well above it. On a stiff
    lining (corners 1: 9.5e9 Pa, the shoes' 28.8 kHz) the FE on its modes below 80 kHz put
    the 381 Hz onset at μ_c 1.8912 — 1.1 % above 1.8731/1.8709/1.8705 on its modes below
    160/320/640 kHz (1.5° mesh) and the Ritz model's 1.8704; on the reference brake (5.1 kHz)
    80 kHz is 16 times it."""
    k = brake.lining.E * brake.lining.width / brake.lining.thickness
    return max(math.sqrt(k / (c.rho * c.area)) for c in (brake.drum, brake.leading, brake.trailing)) / (2 * math.pi)


def fe_modal_f_max(brake) -> float:
    """The undamped FE's modal truncation, Hz: max(80 kHz, :data:`FE_CUT_OVER_FOUNDATION` ×
    :func:`foundation_hz`) — 80 kHz for every fixed and drawn brake but drawn 2 (117 kHz) and
    every wide one but wide 1 and 3 (86 and 101 kHz; those three measured at 80 kHz before this
    rule, docs/measurements.md), 317 and 521 kHz for the stiff linings of corners 1 and 3."""
    return max(80e3, FE_CUT_OVER_FOUNDATION * foundation_hz(brake))


def damped_modal_f_max(brake) -> float:
    """The damped FE's modal truncation, Hz: max(:data:`DAMPED_MODAL_F_MAX`,
    :func:`fe_modal_f_max`) — friction above a stiff lining needs the undamped rule's cut with
    damping too: on corners 1's modes below 160 kHz (1.5°) its damped onset at 832 Hz was at
    μ_c 1.8351 and 1.9473 at 3710 Hz, on those below its 317 kHz 1.83294 and 1.94581 (Ritz
    1.83245 and 1.94558; docs/measurements.md)."""
    return max(DAMPED_MODAL_F_MAX, fe_modal_f_max(brake))


def compare(name, brake, supports, friction_at, damping=None):
    r = ritz_converged(brake, supports, friction_at, damping=damping)
    fe_kw = (dict(meshes=FE_MESHES[:2], modal_f_max=damped_modal_f_max(brake), n_grid=2001, damping=damping)
             if damping else dict(modal_f_max=fe_modal_f_max(brake)))
    s = fe_sequence(brake, supports, friction_at, **fe_kw)
    out = {"name": name, "ritz": r, "fe": s}
    out["dev"] = deviations(r["freqs"], r["onsets"], s["freqs"], s["onsets"])
    fe3 = s["levels"][0]
    out["dev_3deg"] = deviations(r["freqs"], r["onsets"], fe3[1], fe3[2])
    return out


def _pct(x):
    return "—" if x is None else ("∞" if x == math.inf else f"{100 * x:.4f} %")


def _order(p):
    return "conv." if p is None else ("—" if math.isnan(p) else f"{p:.2f}")


def report(c) -> list[str]:
    r, s = c["ritz"], c["fe"]
    mesh = ", ".join(f"{360 / n:g}° {t:.1f} s" for n, _, _, t in s["levels"])
    df, dmu, dhz = c["dev"]
    lines = [
        f"{c['name']}: Ritz {r['n']} DOF ({r['t']:.1f} s; μ_c change from orders −6: "
        f"{_pct(r['d_orders'])}, from modes +4: {_pct(r['d_modes'])}); FE {mesh}",
        f"  modes < 10 kHz: Ritz {len(r['freqs'])}, FE {len(s['freqs'])}; max |Δf|/f = {_pct(df)}"
        f" (FE observed order {s['order_f'] if s['order_f'] is None else round(s['order_f'], 2)})",
        f"  onsets < 10 kHz: Ritz {len(r['onsets'])}, FE {len(s['onsets'])}; "
        + (f"max |Δμ_c|/μ_c = {_pct(dmu)}, max |Δf|/f = {_pct(dhz)}" if dmu is not None
           else "DIFFERENT COUNTS")
        + f"   [FE at 3° alone: {_pct(c['dev_3deg'][1])}, {_pct(c['dev_3deg'][2])}]",
        "      Ritz μ_c @ Hz          FE extrapolated    Δμ_c/μ_c | FE μ_c at "
        + " / ".join(f"{360 / n:g}°" for n, *_ in s["levels"]) + "   order",
    ]
    by_level = s["onsets_by_level"]
    try:
        pairs = match(r["onsets"], s["onsets"])
        idx = [s["onsets"].index(b) for _, b in pairs]
    except ValueError:
        pairs = [(a, None) for a in r["onsets"]] + [(None, b) for b in s["onsets"]]
        idx = [None] * len(r["onsets"]) + list(range(len(s["onsets"])))
    for (a, b), k in zip(pairs, idx):
        fa = f"{a[0]:.5f} @ {a[1]:7.1f}" if a else "—"
        fb = f"{b[0]:.5f} @ {b[1]:7.1f}" if b else "—"
        d = f"{100 * (a[0] - b[0]) / b[0]:+7.2f} %" if a and b else ""
        seq = " / ".join(f"{lv[k][0]:.5f}" for lv in by_level) if k is not None else ""
        p = s["order"][k] if k is not None else None
        lines.append(f"    {fa:>20}   {fb:>20}   {d:>9} | {seq}   {_order(p)}")
    return lines


def reversed_brake(brake):
    """The brake turning the other way (``model.rotation = "reverse"``): both models then search
    μ < 0 (``brake.model.friction_direction``); nothing else changes."""
    return brake.with_value("model.rotation", "reverse")


def main(names=()):
    variants = brakes()
    names = list(names)
    damped, reverse = "damped" in names, "reverse" in names
    names = [x for x in names if x not in ("damped", "reverse")]
    # a draw ("drawn", "wide", "corners") or brakes of one draw ("corners 1", "corners 4"): the
    # damped ratios are then drawn over the whole draw, so that a brake has the same ones alone
    draw = next((d for d in ("drawn", "wide", "corners") if names and all(x.startswith(d) for x in names)), None)
    if reverse and any("wide" in x for x in names):
        raise SystemExit("reverse: the wide brakes draw their own rotation (wide 2 and 3 are reverse); "
                         "run them without 'reverse'")
    if damped:
        pool = [n for n in variants if n.startswith(draw)] if draw else DAMPED
    elif reverse:  # the twelve fixed variants; the drawn ones when named (``reverse drawn``)
        pool = [n for n in variants if not n.startswith("wide") and (names or not n.startswith(("drawn", "corners")))]
    else:
        pool = list(variants)
    chosen = [n for n in pool if not names or any(x in n for x in names)]
    if damped:
        seeds = {"drawn": DRAWN_SEED + 1, "wide": WIDE_SEED + 1, "corners": CORNERS_SEED + 1}
        ratios = (drawn_damping([n for n in variants if n.startswith(draw + " ")], seeds[draw]) if draw
                  else dict.fromkeys(chosen, DAMPING))
    if not chosen:
        raise SystemExit(f"no variant matches {names}; variants: {list(variants)}")
    if reverse:  # the same brakes (and damping ratios), turning the other way
        variants = {n: (reversed_brake(b), sup, at) for n, (b, sup, at) in variants.items()}
    summary = []
    for name in chosen:
        damping = ratios[name] if damped else None
        label = name + (", reverse" if reverse else "") + (" (ζ " + "/".join(f"{100 * damping[c]:.2g}" for c in ("drum", "leading", "trailing"))
                        + " %)" if damped else "")
        c = compare(label, *variants[name], damping=damping)
        print("\n".join(report(c)), flush=True)
        summary.append((label, len(c["ritz"]["onsets"]), len(c["fe"]["onsets"]), *c["dev"], c["dev_3deg"][1]))
    print("\nSummary (Ritz vs FE extrapolated; targets 0.3 % / 2 % / 0.5 %):")
    print(f"  {'variant':53s} {'onsets R/FE':>11} {'max Δf':>10} {'max Δμ_c':>10} {'max Δf_c':>10}  {'Δμ_c vs FE 3°':>13}")
    for name, nr, nf, df, dmu, dhz, dmu3 in summary:
        print(f"  {name:53s} {nr:>5}/{nf:<5} {_pct(df):>10} {_pct(dmu):>10} {_pct(dhz):>10}  {_pct(dmu3):>13}")


if __name__ == "__main__":
    main(sys.argv[1:])
