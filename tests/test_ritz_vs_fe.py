"""The Ritz model (quadrature assembly) against the independent finite-element reference.

bench/ritz_vs_fe.py holds the variants and the full comparison (converged Ritz basis: drum
orders 0…24, 6 modes per family, 14 with supports; FE on 3°/1.5°/0.75° meshes, extrapolated).
Here smaller bases keep the suite fast: on the reference brake orders 0…8, 3 modes per family
(49 DOF) against the 3° FE — it moves nothing below 10 kHz by more than 0.1 %; on the truck and
unequal-shoe brakes the bases of ``OTHER_BRAKES`` against the FE extrapolated from 3° and 1.5°.
Targets (issue 8): μ = 0 frequencies below 10 kHz within 0.3 %; every onset below 10 kHz for
0 ≤ μ ≤ 2 within 2 % in μ_c and 0.5 % in frequency, none missing or extra.
"""

import math

import numpy as np
import pytest

from bench import ritz_vs_fe as rv

VARIANTS = rv.brakes()


def _ritz(name):
    system = rv.ritz(*VARIANTS[name], orders=8, modes=3)
    return rv.ritz_results(system)


def _assert_agrees(fr, ff, onr, onf, n_onsets: int, pairs=zip):
    """Ritz against FE to the issue's tolerances: the same μ = 0 spectrum below 10 kHz (0.3 %),
    the same number of onsets (at least ``n_onsets``: none missing or extra), every μ_c within
    2 % and onset frequency within 0.5 % (``pairs``: how onsets are paired, by order or rv.match)."""
    assert len(fr) == len(ff) >= 15
    np.testing.assert_allclose(fr, ff, rtol=3e-3)
    assert len(onr) == len(onf) >= n_onsets, (onr, onf)
    for (mu_r, f_r), (mu_f, f_f) in pairs(onr, onf):
        assert mu_r == pytest.approx(mu_f, rel=0.02), (mu_r, mu_f, f_f)
        assert f_r == pytest.approx(f_f, rel=0.005)


@pytest.mark.parametrize("name", ["reference, free, surface", "reference, free, neutral",
                                  "reference, supported, surface"])
def test_reference_brake_frequencies_and_every_onset(name):
    fr, onr = _ritz(name)
    ff, onf = rv.fe_results(*VARIANTS[name])
    fr, ff = fr[fr > 1.0], ff[ff > 1.0]  # free shoes' rotations: exact zeros in both
    _assert_agrees(fr, ff, onr, onf, 4)


#: Truck-size and unequal-shoe brakes: (Ritz drum orders 0…N, shoe modes per family), FE drum
#: meshes. Each Ritz basis is within 0.7 % in every μ_c of the bench's converged one (orders 24,
#: 6 modes free / 14 supported); the unequal shoes' first onset needs orders ≥ 21 (12: −4 %).
OTHER_BRAKES = {
    "unequal shoes, free, surface": ((21, 3), (120, 240, 480)),
    "unequal shoes, free, neutral": ((21, 3), (120, 240)),
    "unequal shoes, supported, surface": ((15, 10), (120, 240)),
    "truck, free, surface": ((15, 4), (120, 240)),
    "truck, supported, surface": ((15, 10), (120, 240)),
}

#: FE modal truncation and scan grid in these tests (bench: 80 kHz, 4001 points). Measured on
#: the truck at 3°: onsets below 10 kHz move ≤ 0.16 % between 20 and 80 kHz. A window the
#: coarser grid missed would show as an onset missing against the Ritz solver's.
FE_MODAL_F_MAX = 20e3
FE_GRID = 2001


@pytest.mark.parametrize("name", OTHER_BRAKES)
def test_other_brakes_frequencies_and_every_onset(name):
    """A truck-size brake and one with unequal shoes, free and supported: the μ = 0 spectrum
    below 10 kHz and every onset below 10 kHz for 0 ≤ μ ≤ 2 against the FE extrapolated
    (Richardson, its order 2) from its two finest meshes (3° and 1.5° elements; 1.5° and 0.75°
    where three are run). The unequal shoes' first onset (a pair split by 1.3 Hz at 8.1 kHz:
    μ_c ∝ the split) is 93 % off on the 3° FE mesh alone, whose frequencies are within 2e-5;
    on three meshes the FE shows its order, 2 — and, before the FE's modal basis took the free
    shoes' rotations exactly, the 0.75° mesh showed a spurious onset at 1.5 Hz here."""
    (orders, modes), meshes = OTHER_BRAKES[name]
    brake, supports, friction_at = VARIANTS[name]
    fr, onr = rv.ritz_results(rv.ritz(brake, supports, friction_at, orders=orders, modes=modes))
    fe = rv.fe_sequence(brake, supports, friction_at, meshes=meshes, modal_f_max=FE_MODAL_F_MAX,
                        n_grid=FE_GRID)
    _assert_agrees(rv.elastic(fr), fe["freqs"], onr, fe["onsets"], 6, pairs=rv.match)
    if len(meshes) == 3:
        # Richardson needs the asymptotic range: every onset that moves by more than 1 % over
        # the meshes converges at the FE's order 2 (measured 2.04).
        moved = [k for k, p in enumerate(fe["order"])
                 if abs(fe["onsets_by_level"][0][k][0] / fe["onsets_by_level"][-1][k][0] - 1) > 0.01]
        assert moved, "no ill-conditioned onset here any more: the order check is void"
        for k in moved:
            assert 1.8 <= fe["order"][k] <= 2.3, fe["order"]


def test_readme_ritz_example_prints_the_fe_onsets():
    """The README's Python example of the Ritz model runs and prints the FE reference's onsets."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "DofLayout" in b)
    out = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True, check=True)
    printed = [tuple(map(float, re.findall(r"[\d.]+", line))) for line in out.stdout.splitlines()]
    _, onf = rv.fe_results(*VARIANTS["reference, free, surface"])
    assert len(printed) == len(onf) == 4
    for (mu, f), (mu_f, f_f) in zip(printed, onf):
        assert mu == pytest.approx(mu_f, rel=0.02) and f == pytest.approx(f_f, rel=0.005)


def test_embedded_reference_brake_against_fe():
    """The embedded reference brake as shipped (basis = "ritz": anchor pin and actuator per shoe,
    its own basis of 109 coordinates) against the FE model of the same brake and supports: the
    numbers `brakegen stability` prints are the FE's to the issue's tolerances."""
    from brakegen import params, ritz_analysis

    brake = params.reference()
    r = brake.model.ritz
    assert brake.model.basis == "ritz" and r.supports
    fr, onr = rv.ritz_results(ritz_analysis.system(brake))
    ff, onf = rv.fe_results(brake, r.supports_dict, r.friction_at)
    _assert_agrees(fr, ff, onr, onf, 8)


#: Damping ratios of the damped comparisons (SPEC's [model.damping]: each component in its own modes).
DAMPING = {"drum": 0.01, "leading": 0.02, "trailing": 0.005}


def test_fe_component_damping_damps_each_component_mode_at_its_ratio():
    """The FE's damping on its own. In each component's undamped modes below 10 kHz (its block
    of M and K alone, scipy's eigh of all its modes — not the M-orthogonal complement of the
    exact rigid motions that fe.component_damping solves in) C is diag(2ζω) of that component's
    ζ (the drum to 1e-9 of its largest entry, the stiffer shoes to 1e-4), so each such mode
    alone decays at exactly ζ; blocks between components are zero; and the free shoes' rigid
    motions get no damping: the Rayleigh quotient rᵀCr/rᵀMr of each rigid vector r (built here
    from the node angles) is below 1e-5 1/s (the assembled K's round-off gives those motions
    frequencies of a few rad/s, whose ζω damped them at 0.05–0.35 1/s when C was built from it
    with a tolerance on ω)."""
    import scipy.linalg

    from brakegen.reference import fe

    brake, _, friction_at = VARIANTS["reference, free, surface"]
    fm = fe.model(brake, friction_at=friction_at, lining=False)
    C = fe.component_damping(fm, DAMPING)
    for comp, zeta in DAMPING.items():
        idx = fm.rslices[comp]
        E = np.eye(fm.n)[:, idx]  # the block's stiffness from the FE's strain factors (the
        # assembled K's round-off moves a shoe's first mode by 2.6e-5)
        lam, Phi = scipy.linalg.eigh(fm.stiffness_in(E), fm.M[idx, idx])
        w = np.sqrt(np.clip(lam, 0, None))
        low = (w > 2 * np.pi * 10) & (w < 2 * np.pi * 1e4)
        assert low.sum() >= (9 if comp == "drum" else 1)  # (a shoe alone: one mode, 4.2 kHz)
        P = Phi[:, low]
        D = P.T @ C[idx, idx] @ P
        # (to 1e-4: the shoes' eigenvectors from the dense solve carry ~1e-5 of the elements'
        # top modes, ω up to 4e8 rad/s at 3°, whose 2ζω in C they pick up; the drum's to 1e-9)
        np.testing.assert_allclose(D, np.diag(2 * zeta * w[low]), rtol=0,
                                   atol=(1e-9 if comp == "drum" else 1e-4) * 2 * zeta * w[low].max())
        others = np.ones(fm.n, bool)
        others[idx] = False
        assert not C[idx][:, others].any()
    for shoe in ("leading", "trailing"):  # rigid motions of a free shoe: (u, v, β) per node
        phi, R = fm.node_angles[shoe], fm.radius[shoe]
        for u, v, beta in ((np.cos(phi), -np.sin(phi), 0 * phi), (np.sin(phi), np.cos(phi), 0 * phi),
                           (0 * phi, R + 0 * phi, 1 + 0 * phi)):
            r = np.zeros(fm.n)
            r[fm.rslices[shoe]] = np.column_stack([u, v, beta]).ravel()
            assert abs(r @ C @ r) / (r @ fm.M @ r) < 1e-5  # 1/s (naive, by ω's round-off: 0.05–0.35)


def test_fe_component_damping_of_a_shoe_on_a_stiff_pin_and_a_soft_actuator():
    """A shoe held by a stiff pin at its start (radial and tangential 1e12 N/m) and a soft
    tangential actuator at its end (5e3 N/m) rotates about the pin in its lowest mode, nearly
    rigidly (its flexural modes are ≥ 1 kHz). A rigid arc of radius R, angle α, mass ρA per
    length: polar moment about its end 2ρA R³(α − sin α), the actuator's lever R(1 − cos α), so
    ω² = k_t R²(1 − cos α)² / (2ρA R³(α − sin α)) — 10–20 Hz here. C must damp that motion at ζ:
    the Rayleigh quotient rᵀCr / rᵀMr of the rigid rotation r about the pin (built here from the
    node angles) is 2ζω to 1e-3 (the flexure's share is ~1e-4), on 1.5° elements (λ_max ~
    (270 MHz)²). Before the component's low modes were solved again in their own span, the dense
    solve's round-off ~ n·ε·λ_max put corners 4's (bench/ritz_vs_fe.py) leading shoe's 20.04 Hz
    at 10.5 Hz on this mesh and moved two of its damped onsets by 12 % and 3 % in μ_c."""
    from brakegen.reference import fe

    brake, _, _ = VARIANTS["reference, free, surface"]
    k_pin, k_act, zeta = 1e12, 5e3, 0.01
    sup = {s: {"start": {"radial": k_pin, "tangential": k_pin}, "end": {"tangential": k_act}}
           for s in ("leading", "trailing")}
    fm = fe.model(brake, n_drum=240, supports=sup, lining=False)
    C = fe.component_damping(fm, {"leading": zeta, "trailing": zeta})
    for name in ("leading", "trailing"):
        shoe = getattr(brake, name)
        phi, R, a = fm.node_angles[name], fm.radius[name], shoe.arc_rad
        w = math.sqrt(k_act * R ** 2 * (1 - math.cos(a)) ** 2 / (2 * shoe.rho * shoe.area * R ** 3 * (a - math.sin(a))))
        dx, dy = -(R * np.sin(phi) - R * np.sin(phi[0])), R * np.cos(phi) - R * np.cos(phi[0])
        r = np.zeros(fm.n)
        r[fm.rslices[name]] = np.column_stack([dx * np.cos(phi) + dy * np.sin(phi),     # u (outward)
                                               -dx * np.sin(phi) + dy * np.cos(phi),    # v
                                               np.ones_like(phi)]).ravel()              # β = 1 rad
        assert r @ C @ r / (r @ fm.M @ r) == pytest.approx(2 * zeta * w, rel=1e-3), name


#: Supports that hold some rigid motions of each shoe and leave others free (the damping's rigid
#: motions are then the free combinations only).
PARTIAL = {"leading": {"end": {"tangential": 1e8}}, "trailing": {"start": {"radial": 5e8}}}


@pytest.mark.parametrize("name", ["reference, free, surface", "reference, supported, surface",
                                  "reference, partly supported, surface"])
def test_damped_brake_every_onset_against_the_fe(name):
    """The reference brake damped (drum 1 %, leading shoe 2 %, trailing 0.5 %) — free, pinned,
    and partly supported (a tangential spring at the leading shoe's end, a radial one at the
    trailing shoe's start: some rigid motions held, the others free): every onset below
    10 kHz for 0 ≤ μ ≤ 2 of the Ritz model (quadrature assembly, orders 0…8, 3 modes per family,
    C by stability.block_damping, the tracking solver) against the FE's (its own component
    damping over all its modes, reduced on its modes below 40 kHz, a dense state-space scan:
    fe.damped_onsets) — the issue's tolerances, 2 % in μ_c, 0.5 % in frequency, none missing or
    extra. (Measured: within 0.4 %; on the FE's modes below 20 kHz one μ_c was 1.3 % off — damping
    reaches higher modes than friction does; converged, bench/ritz_vs_fe.py damped: within
    0.004 % on these brakes, the FE on its modes below 160 kHz; partly supported, Ritz orders
    0…16 with 10 modes per family against that FE at 3°: 6 onsets within 0.06 %.)"""
    from brakegen import ritz_analysis
    from brakegen.reference import fe
    from brakegen.stability import flutter_onsets

    if name == "reference, partly supported, surface":
        brake, supports, friction_at = VARIANTS["reference, free, surface"][0], PARTIAL, "surface"
    else:
        brake, supports, friction_at = VARIANTS[name]
    sysr = ritz_analysis.damped(rv.ritz(brake, supports, friction_at, orders=8, modes=3), DAMPING)
    onr = [(o.p, o.frequency_hz) for o in flutter_onsets(sysr.M, sysr.K0, sysr.K1, sysr.C, p_max=rv.MU_MAX,
                                                          f_max_hz=rv.F_MAX) if o.frequency_hz < rv.F_MAX]
    fm = fe.model(brake, friction_at=friction_at, supports=supports)
    onf = [(o.mu_c, o.frequency_hz) for o in fe.damped_onsets(fm, DAMPING, rv.MU_MAX, f_max_hz=40e3,
                                                            band_hz=1.2 * rv.F_MAX) if o.frequency_hz < rv.F_MAX]
    assert len(onr) == len(onf) >= 4, (onr, onf)
    for (mu_r, f_r), (mu_f, f_f) in rv.match(onr, onf):
        assert mu_r == pytest.approx(mu_f, rel=0.02), (mu_r, mu_f, f_f)
        assert f_r == pytest.approx(f_f, rel=0.005)
    undamped = rv.ritz_results(rv.ritz(brake, supports, friction_at, orders=8, modes=3))[1]
    assert min(abs(a[0] / b[0] - 1) for a, b in zip(onr, undamped)) > 0.01  # the damping acts


def test_reverse_rotation_every_onset_against_the_fe():
    """Reverse rotation (μ → −μ, ``model.rotation = "reverse"``) on the reference brake pinned at
    each shoe's start and driven at its end — not its own mirror image, so reversing changes
    every onset: the Ritz onsets in the brake's direction (ritz_analysis.system_onsets with
    ``brake.model.friction_direction``; orders 0…8, 3 modes per family) against the FE's
    (fe.onsets, which takes the direction from the brake itself: ``FEModel.direction``; before,
    it searched μ > 0 whatever the brake and returned the forward brake's onsets) — the issue's
    tolerances, none missing or extra; the FE's μ_c negative."""
    from brakegen import ritz_analysis
    from brakegen.reference import fe

    forward, supports, friction_at = VARIANTS["reference, supported, surface"]
    brake = forward.with_value("model.rotation", "reverse")
    system = rv.ritz(brake, supports, friction_at, orders=8, modes=3)
    onr = [(o.mu_c, o.frequency_hz)
           for o in ritz_analysis.system_onsets(system, brake.model.friction_direction, rv.MU_MAX, rv.F_MAX)]
    fm = fe.model(brake, friction_at=friction_at, supports=supports)
    found = [o for o in fe.onsets(fm, rv.MU_MAX, f_max_hz=80e3, n_grid=4001) if o.frequency_hz < rv.F_MAX]
    assert all(o.mu_c < 0 for o in found)
    onf = [(-o.mu_c, o.frequency_hz) for o in found]
    assert len(onr) == len(onf) >= 4, (onr, onf)
    for (mu_r, f_r), (mu_f, f_f) in rv.match(onr, onf):
        assert mu_r == pytest.approx(mu_f, rel=0.02), (mu_r, mu_f, f_f)
        assert f_r == pytest.approx(f_f, rel=0.005)
    # not void: forward rotation has other onsets — of its 6, 5 have no reverse one within the
    # tolerances above (the first, a drum pair at 8376 Hz, moves by 0.6 % only)
    forward_on = ritz_analysis.system_onsets(system, 1.0, rv.MU_MAX, rv.F_MAX)
    assert sum(not any(abs(o.mu_c / mu - 1) < 0.02 and abs(o.frequency_hz / f - 1) < 0.005 for mu, f in onr)
               for o in forward_on) >= 3


def test_fe_onset_is_the_root_that_starts_to_grow():
    """The wide draw's 4th brake (bench/ritz_vs_fe.py wide: r_b = 0.206 m, free shoes, friction at
    the neutral axes) on the FE's 1.5° mesh (its modes below 80 kHz, 4001 points, as the bench):
    every onset below 10 kHz of the Ritz model (orders 0…18, 6 modes per family) and no other —
    μ_c within 2 %, frequency 0.5 %. The FE counted a pair at 23.3 kHz crossing its growth test
    at μ = 0.0380 but named the onset on np.linalg.eig's eigenvalues, whose round-off differs from
    the count's eigvals: the new root failed the test there and an old one — the 8172 Hz pair,
    growing since 0.0189 — was reported again, an extra onset below 10 kHz."""
    brake, supports, friction_at = next(v for n, v in VARIANTS.items() if n.startswith("wide 4"))
    assert supports is None and friction_at == "neutral"
    fr, onr = rv.ritz_results(rv.ritz(brake, supports, friction_at, orders=18, modes=6))
    ff, onf = rv.fe_results(brake, supports, friction_at, 240)
    _assert_agrees(rv.elastic(fr), rv.elastic(ff), onr, onf, 10, pairs=rv.match)


def test_corners_draw_reaches_its_corners():
    """bench/ritz_vs_fe.py's corner draw (seed 2033) puts each brake where its name says, with a
    valid file that params has no plausibility warning for: the lining modulus within
    STIFF_LINING or SOFT_LINING, both arcs within 40–60° or 155–170° and unequal by 3° at least,
    the shoes 5° apart at least either side, a thin wall 2–4 mm (the reference's 24.4 mm × 0.8–1.2
    otherwise), every support spring within NEAR_FREE or VERY_STIFF as its name says, and each
    draw the same brakes again (its results are quoted)."""
    from brakegen import params

    ref = params.reference("paper")
    drawn = rv.corners(ref)
    assert list(drawn) == list(rv.corners(ref))
    assert [b.lining.E for b, *_ in drawn.values()] == [b.lining.E for b, *_ in rv.corners(ref).values()]
    assert len(drawn) == 4
    for name, (b, supports, at) in drawn.items():
        assert params.plausibility(b) == [], name
        lining, arcs, wall, sup, friction = name.split(", ")[1:]
        lo, hi = rv.STIFF_LINING if lining == "stiff lining" else rv.SOFT_LINING
        assert lo <= b.lining.E <= hi
        a_lo, a_hi = (155.0, 170.0) if arcs == "long arcs" else (40.0, 60.0)
        assert all(a_lo <= s.arc <= a_hi for s in (b.leading, b.trailing))
        assert abs(b.leading.arc - b.trailing.arc) >= 3.0
        gap1 = b.trailing.start - (b.leading.start + b.leading.arc)
        gap2 = b.leading.start + 360.0 - (b.trailing.start + b.trailing.arc)
        assert gap1 >= 5.0 and gap2 >= 5.0
        w = b.drum.wall
        assert (0.002 <= w <= 0.004) if wall == "thin wall" else (0.8 * 0.024427 <= w <= 1.2 * 0.024427)
        assert at == friction
        springs = {"near-free": [rv.NEAR_FREE] * 3, "very stiff": [rv.VERY_STIFF] * 4,
                   "pin and actuator": [rv.VERY_STIFF, rv.VERY_STIFF, rv.NEAR_FREE], "free": []}[sup]
        if not springs:
            assert supports is None
            continue
        for shoe in ("leading", "trailing"):
            ks = [k for end in supports[shoe].values() for k in end.values()]
            assert len(ks) == len(springs)
            assert all(r[0] <= k <= r[1] for k, r in zip(ks, springs)), (name, shoe, ks)
