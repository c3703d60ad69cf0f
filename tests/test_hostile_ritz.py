"""Hostile but valid-looking Ritz brakes (bench/hostile_inputs.py, bench/ritz_onset_hostile.py).

Each test is a fault those drafts found, checked against an independent reference: the layout
the assembler really builds (the coordinate count), an exact invariance of the eigenproblem
(M, C, K scaled together), and the similarity law of the whole brake (every length ×k with the
same materials: μ_c unchanged, every frequency ×1/k).
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from conftest import assert_usage_error

from brakegen import params, ritz_analysis
from brakegen.layout import DofLayout
from brakegen import ritz_params

MAX_DOF = getattr(ritz_params, "MAX_DOF", 500)  # (getattr: the module imports without the limit, for the before/after check)


def _ritz_text(drum_max_order: int = 4, sym: int = 2, anti: int = 2, rigid: str = "true",
               drum: str = "extensible") -> str:
    return params.reference_text_with(
        drum_max_order=drum_max_order, drum=drum,
        shoe_modes={"symmetric": sym, "antisymmetric": anti, "rigid": rigid == "true"})


@pytest.mark.parametrize("orders,drum,sym,anti,rigid", [
    ((0, 1), "inextensible", 0, 0, True), ((0, 1, 2, 5), "extensible", 0, 3, False),
    (tuple(range(9)), "inextensible", 4, 1, True), ((7,), "extensible", 0, 0, False),
    ((1,), "extensible", 2, 0, True), ((0,), "inextensible", 1, 1, False),
])
def test_coordinate_count_is_the_layouts_size(orders, drum, sym, anti, rigid):
    layout = DofLayout.ritz(drum_orders=orders, drum=drum,
                            shoe_modes={"symmetric": sym, "antisymmetric": anti, "rigid": rigid})
    assert ritz_params.coordinate_count(orders, drum, sym, anti, rigid) == layout.size


def test_a_basis_without_coordinates_is_refused_at_validation(cli, tmp_path):
    """Inextensible orders 0…1 (pure rigid motion the hub removes), no shoe mode, no rigid shoe
    motion: DofLayout.ritz gives no coordinate. Was accepted by `params --check` and failed later
    with "a layout needs at least one coordinate", naming no key."""
    from brakegen.errors import InputError

    with pytest.raises(InputError, match="at least one coordinate"):
        DofLayout.ritz(drum_orders=(0, 1), drum="inextensible",
                       shoe_modes={"symmetric": 0, "antisymmetric": 0, "rigid": False})
    f = tmp_path / "empty_basis.toml"
    f.write_text(_ritz_text(1, 0, 0, "false", "inextensible"))
    for cmd in (("params", "--check"), ("stability", "--params"), ("modes", "--params")):
        assert_usage_error(cli(*cmd, f), "model.ritz", "no coordinate", "rigid = true")


def test_a_huge_basis_is_refused_with_its_size_and_the_limit(cli, tmp_path):
    """Drum orders 0…200 and 50 modes per family were allowed (each within its own limit):
    n = 1005, one `stability` took 273 s and `montecarlo`/`convergence` repeat it."""
    n = DofLayout.ritz(drum_orders=range(201), shoe_modes={"symmetric": 50, "antisymmetric": 50}).size
    assert n > MAX_DOF
    f = tmp_path / "huge.toml"
    f.write_text(_ritz_text(200, 50, 50))
    assert_usage_error(cli("params", "--check", f), "model.ritz", f"n = {n}", f"at most {MAX_DOF}")
    # a ladder rung over the limit: refused before any rung is solved
    small = tmp_path / "small.toml"
    small.write_text(_ritz_text())
    r = cli("convergence", "--params", small, "--drum-orders", "60,120", "--shoe-modes", "10")
    rung_n = DofLayout.ritz(drum_orders=range(121), shoe_modes={"symmetric": 10, "antisymmetric": 10}).size
    assert DofLayout.ritz(drum_orders=range(61), shoe_modes={"symmetric": 10, "antisymmetric": 10}).size <= MAX_DOF
    assert_usage_error(r, "120/10", f"n = {rung_n}", f"at most {MAX_DOF}")


def test_a_large_valid_basis_warns_with_its_size(cli, tmp_path):
    n = DofLayout.ritz(drum_orders=range(61), shoe_modes={"symmetric": 14, "antisymmetric": 14}).size
    assert 250 < n <= MAX_DOF
    f = tmp_path / "large.toml"
    f.write_text(_ritz_text(60, 14, 14))
    r = cli("params", "--check", f)
    assert r.status == 0
    assert f"warning: model.ritz: the Ritz basis has n = {n} coordinates" in r.stderr


@pytest.mark.parametrize("c", [1e-200, 1e200])
def test_onsets_do_not_depend_on_the_units_of_mass(c):
    """M, C, K0, K1 all ×c leave every eigenvalue unchanged. det(M) under- or overflowed (the
    mass check refused c·M as singular for c = 1e-200; c = 1e200 printed numpy's overflow
    warning)."""
    from brakegen.stability import flutter_onsets

    rng = np.random.default_rng(3)
    n = 6
    X = rng.standard_normal((n, n))
    M = X @ X.T + n * np.eye(n)
    Y = rng.standard_normal((n, n))
    K0 = 1e6 * (Y @ Y.T + n * np.eye(n))
    Z = rng.standard_normal((n, n))
    K1 = 1e6 * (Z - Z.T) + 1e5 * (Z + Z.T)
    ref = flutter_onsets(M, K0, K1, None, p_max=5.0)
    assert ref  # the draw has onsets to compare
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = flutter_onsets(c * M, c * K0, c * K1, None, p_max=5.0)
    assert [round(o.p, 10) for o in got] == [round(o.p, 10) for o in ref]
    assert np.allclose([o.frequency_hz for o in got], [o.frequency_hz for o in ref], rtol=1e-10)


def _scaled(b, k: float):
    """Every length ×k, areas ×k², inertias ×k⁴, support springs ×k (N/m on a length): M ×k³,
    K and L ×k, so ω ×1/k and every μ_c unchanged."""
    import dataclasses

    out = b
    for key in ("drum.braking_radius", "drum.wall", "drum.length", "shoe.radius", "lining.thickness",
                "lining.width", "lining.contact_radius"):
        out = out.with_value(key, b.value(key) * k)
    for shoe in ("shoe", "leading", "trailing"):  # [shoe] and each shoe's own overrides
        for key, power in (("area", 2), ("inertia", 4), ("radius", 1)):
            if (shoe == "shoe" and key != "radius") or key in b._doc.get(shoe, {}):
                out = out.with_value(f"{shoe}.{key}", b.value(f"{shoe}.{key}") * k ** power)
    for key in params.SUPPORT_KEYS:
        if b.value(key):
            out = out.with_value(key, b.value(key) * k)
    r = out.model.ritz
    return dataclasses.replace(out, model=dataclasses.replace(out.model, ritz=dataclasses.replace(r, f_max=r.f_max / k)))


def test_a_tiny_brake_has_the_onsets_of_its_full_size_twin():
    """The reference brake at 1/100 scale (a 1 mm drum, 65 coordinates): `stability` refused it,
    "M: the mass matrix must be invertible" (det(M) = 0.0 in floating point; cond(M) ~ 1e6)."""
    b = params.loads(_ritz_text(10, 5, 5), "<small basis>")
    tiny = _scaled(b, 0.01)
    sys_ = ritz_analysis.system(tiny)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.linalg.det(sys_.M) == 0.0  # the case the old check refused
    ref = ritz_analysis.onsets(b, mu_max=1.0)
    got = ritz_analysis.onsets(tiny, mu_max=1.0, sys=sys_)
    assert len(ref) >= 3 and len(got) == len(ref)
    for o, r in zip(got, ref):
        assert o.mu_c == pytest.approx(r.mu_c, rel=1e-6)
        assert o.frequency_hz == pytest.approx(r.frequency_hz / 0.01, rel=1e-6)


def _wide_arc(text: str) -> str:
    text, n = re.subn(r"(?m)^arc\s*=\s*132\.0(.*)$", "arc = 300.0", text, count=1)  # the leading shoe
    assert n == 1
    text, n = re.subn(r"(?m)^start = 180\.0(.*)$", "start = 305.0\narc = 50.0", text)
    text, m = re.subn(r"(?m)^arc\s*=\s*132\.0(.*)$", "", text)  # the trailing shoe's old arc
    assert n == 1 and m == 1
    return text


@pytest.mark.parametrize("basis", ["ritz", "paper"])
def test_an_arc_without_real_shoe_modes_is_refused_naming_the_arc(cli, tmp_path, basis):
    """A 300° leading shoe: `params --check` said OK, then every analysis failed with "order 1 of
    the symmetric family at arc 300° has no real λ3", naming no key (and `convergence` printed a
    warning line before that error). The limit is the exact characteristic values' own."""
    import math

    from brakegen import shoe
    from brakegen.errors import InputError

    with pytest.raises(InputError):
        shoe.characteristic_values(math.radians(300.0), 1, "symmetric", "exact")
    shoe.characteristic_values(math.radians(254.558), 1, "symmetric", "exact")  # the stated limit works
    f = tmp_path / "wide.toml"
    f.write_text(_wide_arc(_ritz_text() if basis == "ritz" else params.reference_text("paper")))
    for cmd in (("params", "--check"), ("modes", "--params"), ("convergence", "--params")):
        assert_usage_error(cli(*cmd, f), "leading.arc = 300", "254.558")
    if basis == "ritz":  # without symmetric shoe modes the arc is fine
        g = tmp_path / "wide_anti.toml"
        g.write_text(_wide_arc(_ritz_text(4, 0, 2)))
        r = cli("modes", "--params", g)
        assert r.status == 0, r.stderr


#: A damped random Ritz brake (bench/ritz_onset_hostile.py, seed 11, brake 9: n = 15, only the
#: leading shoe damped, ζ = 0.0015) on which the dense scan's bisection looped for ever.
_DENSE_LOOP = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.11474918536153944
wall = 0.02802978350826324
length = 0.0631120519488467
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.09785007283334553
area = 0.0004345233928575189
inertia = 6.091698522563174e-08
[leading]
start = 24.697110147965574
arc = 107.44726385791117
area = 0.0003270982412796222
supports = { start = { radial = 0.0, tangential = 187902.42220468994 }, end = { tangential = 3314785368.60401, radial = 0.0 } }
[trailing]
start = 221.60677848999
arc = 157.00360716273335
area = 0.00013380313689145433
inertia = 8.325047995230849e-08
supports = { start = { tangential = 6347188.888594683, radial = 68203150.42829023 }, end = { radial = 1663.7278144262427, tangential = 0.0 } }
[lining]
E = 3804704734.480796
thickness = 0.005737459268076972
width = 0.05163713341269275
contact_radius = 0.11474918536153944
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.0, leading = 0.0014676575816178622, trailing = 0.0 }
basis = "ritz"
ritz = { drum_max_order = 2, drum = "extensible", shoe_modes = { symmetric = 2, antisymmetric = 2, rigid = false }, friction_at = "surface", f_max = 10000.0 }
"""


def test_the_dense_scan_terminates_where_its_sign_test_sees_no_new_mode():
    """The dense reference scan (solvers "dense"): where the band's count rises in a cell but
    the damped sign test (σ above the neutral modes' round-off) sees no new growing mode, it
    repeated the same bisection for ever (a 62 kHz mode, σ/|s| just over the band). Now it
    bisects the band there and terminates. Its first onset (an 8.6 kHz drum mode, ζ = 1.6e-8 at
    μ = 0: neutral by the band, so its onset is the band's edge σ = NEUTRAL·|s|) is where the
    balanced eigenvalues of that branch cross the band (p(1 ∓ 1e-7)), and the tracking solver's."""
    import signal

    from brakegen.stability import solvers
    from brakegen.stability.band import NEUTRAL
    from brakegen.stability.onset import _Problem

    b = params.loads(_DENSE_LOOP, "<dense loop>")
    sys_ = ritz_analysis.system(b)

    def stuck(signum, frame):
        raise TimeoutError("the dense scan did not finish in 120 s")

    old = signal.signal(signal.SIGALRM, stuck)
    signal.alarm(120)
    try:
        ref = solvers.get("dense").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=1.0, f_max_hz=1e4)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert ref
    first = ref[0]
    prob = _Problem(sys_.M, sys_.K0, sys_.K1, sys_.C)

    def growth(p):
        s = prob.s_of(prob.vals(p))
        s = s[s.imag >= 0]
        z = s[np.argmin(np.abs(s.imag / (2 * np.pi) - first.frequency_hz))]
        return z.real / abs(z)

    assert growth(first.p * (1 - 1e-7)) <= NEUTRAL < growth(first.p * (1 + 1e-7))
    got = solvers.get("tracking").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=1.0, f_max_hz=1e4)
    # (an onset on the band's edge is bisected to 1e-9 of p by both solvers: 1e-9 apart was
    # seen with one BLAS thread, closer with two)
    assert got[0].p == pytest.approx(first.p, rel=5e-9)
    assert growth(got[0].p * (1 - 1e-7)) <= NEUTRAL < growth(got[0].p * (1 + 1e-7))
    assert got[0].frequency_hz == pytest.approx(first.frequency_hz, abs=0.1)


def test_onsets_do_not_depend_on_the_units_of_each_coordinate():
    """x = D y (D diagonal, 1e-4 … 1e4) maps (M, C, K0, K1) to D(·)D with the same eigenvalues.
    Raw cond(DMD) ~ 1e16 was refused as "the mass matrix must be invertible" — as was a valid
    brake whose drum coordinates are 1e8 times heavier than its shoes' rotations (a 1.5 mm shoe
    radius in a 12 mm drum: cond(M) 8e14, 41 with its diagonal scaled)."""
    from brakegen.stability import flutter_onsets

    rng = np.random.default_rng(4)
    n = 6
    X = rng.standard_normal((n, n))
    M = X @ X.T + n * np.eye(n)
    Y = rng.standard_normal((n, n))
    K0 = 1e6 * (Y @ Y.T + n * np.eye(n))
    Z = rng.standard_normal((n, n))
    K1 = 1e6 * (Z - Z.T) + 1e5 * (Z + Z.T)
    C = 1e-3 * np.sqrt(1e6) * M
    D = np.diag(np.logspace(-4, 4, n))
    assert np.linalg.cond(D @ M @ D) > 1e14
    for damp in (None, C):
        ref = flutter_onsets(M, K0, K1, damp, p_max=5.0)
        assert ref
        got = flutter_onsets(D @ M @ D, D @ K0 @ D, D @ K1 @ D, None if damp is None else D @ damp @ D, p_max=5.0)
        assert len(got) == len(ref)
        for o, r in zip(got, ref):
            assert o.p == pytest.approx(r.p, rel=1e-7, abs=1e-12)
            assert o.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-7)


#: A damped random Ritz brake (bench/ritz_onset_hostile.py, seed 11, brake 25): the trailing
#: shoe held at its start only (radial 2.2e11, tangential 6.9e3 N/m), free to pivot there.
_PIVOTING_SHOE = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.04273882932753437
wall = 0.01043981383983682
length = 0.0235063561301439
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.03644468193246838
area = 6.027804856550769e-05
inertia = 1.1722775453080486e-09
[leading]
start = 21.9749558493536
arc = 107.76307732145041
supports = { start = { radial = 0.0, tangential = 218367092.31983486 }, end = { tangential = 39614.378699584624, radial = 330967.96036977065 } }
[trailing]
start = 192.71202332174528
arc = 159.25206325425873
area = 3.818690331751363e-05
supports = { start = { tangential = 6936.930710816738, radial = 221629394703.83167 }, end = { radial = 0.0, tangential = 0.0 } }
[lining]
E = 10596959519.013205
thickness = 0.0021369414663767183
width = 0.019232473197390465
contact_radius = 0.04273882932753437
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.21851385322030908, leading = 0.09859606016027808, trailing = 0.01151977597343052 }
basis = "ritz"
ritz = { drum_max_order = 3, drum = "inextensible", shoe_modes = { symmetric = 3, antisymmetric = 1, rigid = true }, friction_at = "neutral", f_max = 10000.0 }
"""


def test_a_rigid_motion_of_a_damped_component_gets_no_damping():
    """block_damping gave the trailing shoe's pivot about its one support (λ = 0 exactly; computed
    +6e-6 of λ_max 1.4e14) the damping 2ζ√λ of its round-off, against its docstring (rigid-body
    modes undamped). The reference: the similarity law — every length ×3 (areas ×9, inertias ×81,
    springs ×3) leaves μ_c unchanged (frequencies ×1/3); the spurious damping broke it by 1.3e-4
    in μ_c of the 41 Hz onset, now 4e-8 (a slow damped crossing: dσ/dμ small)."""
    import scipy.linalg as sl

    from brakegen.stability import block_damping

    b = params.loads(_PIVOTING_SHOE, "<pivoting shoe>")
    sys_ = ritz_analysis.system(b)
    idx = np.array([i for i, d in enumerate(sys_.layout) if d.component == "trailing"])
    Mg = sys_.M[np.ix_(idx, idx)]
    Kg = (sys_.K + sys_.K_sup)[np.ix_(idx, idx)]
    lam, phi = sl.eigh(Kg, Mg)
    assert abs(lam[0]) < 1e-12 * lam[-1]  # the pivot: a zero mode not along any coordinate
    assert np.count_nonzero(np.abs(phi[:, 0]) > 1e-2 * np.linalg.norm(phi[:, 0])) >= 2  # x, y, θ mixed
    Cg = block_damping(Mg, Kg, [np.arange(len(idx))], [b.model.damping.trailing])
    v = phi[:, 0]
    assert abs(v @ Cg @ v) <= 1e-14 * np.abs(Cg).max() * (v @ v)
    ref = ritz_analysis.onsets(b, mu_max=1.0, sys=sys_)
    got = ritz_analysis.onsets(_scaled(b, 3.0), mu_max=1.0)
    assert len(ref) == len(got) >= 1
    for o, r in zip(got, ref):
        assert o.mu_c == pytest.approx(r.mu_c, rel=1e-6)
        assert o.frequency_hz == pytest.approx(r.frequency_hz / 3.0, rel=1e-6)


#: A damped random Ritz brake (bench/ritz_onset_hostile.py, seed 12, brake 5): the leading shoe
#: on a 1.6e3 N/m tangential spring at its start, ζ = 0.28 — a 14 Hz mode at μ = 0.
_SLOW_SHOE = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.06747854341494501
wall = 0.01648298379996862
length = 0.03711319887821976
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.05754097832622606
area = 0.00015026067610628642
inertia = 7.2845504498895335e-09
[leading]
start = 2.786391790180282
arc = 155.1812603976639
E = 106431742635.33104
inertia = 1.053918720777527e-08
supports = { start = { radial = 0.0, tangential = 1577.3327608191282 }, end = { tangential = 0.0, radial = 25160297624.421036 } }
[trailing]
start = 227.99291756745913
arc = 80.78431593477984
area = 8.901516353864141e-05
supports = { start = { tangential = 1421739.2400414192, radial = 0.0 }, end = { radial = 0.0, tangential = 0.0 } }
[lining]
E = 1562821.2802803044
thickness = 0.0033739271707472506
width = 0.030365344536725253
contact_radius = 0.06747854341494501
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.00403050313302157, leading = 0.27835272506472725, trailing = 0.03250210842871807 }
basis = "ritz"
ritz = { drum_max_order = 3, drum = "extensible", shoe_modes = { symmetric = 0, antisymmetric = 5, rigid = true }, friction_at = "neutral", f_max = 10000.0 }
"""


def test_a_near_zero_frequency_damped_onset_is_not_lost():
    """The 14 Hz mode's σ changes sign near μ = 0.849 (its frequency falling to ~0.6 Hz, a
    divergence by 0.9 with σ = +22 1/s). The tracking solver bracketed it, then dropped it as "a
    mode growing already, entering the band from above" (eig and eigvals disagree in the last
    digit at the band's edge) although the mode was inside the band: no onset listed. Reference:
    the state-space eigenvalues [[0, I], [−M⁻¹K, −M⁻¹C]] by numpy, directly."""
    b = params.loads(_SLOW_SHOE, "<slow shoe>")
    sys_ = ritz_analysis.system(b)
    n = sys_.n

    from scipy.optimize import brentq

    def slowest(p):  # the slowest modes (|s| < 2π·20 Hz), from the state matrix
        Minv = np.linalg.inv(sys_.M)
        S = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ (sys_.K0 + p * sys_.K1), -Minv @ sys_.C]])
        s = np.linalg.eigvals(S)
        return s[np.abs(s) < 2 * np.pi * 20]

    def low_sigma(p):
        return float(np.max(slowest(p).real))

    assert low_sigma(0.845) < 0 < low_sigma(0.855)
    assert low_sigma(0.9) > 10.0
    ons = ritz_analysis.onsets(b, mu_max=1.0, sys=sys_)
    slow = [o for o in ons if o.frequency_hz < 20.0]
    assert len(slow) == 1 and 0.845 < slow[0].mu_c < 0.855, [(o.mu_c, o.frequency_hz) for o in ons]
    # the onset is the complex pair's σ = 0 (at ≈ 0.66 Hz), not the point ≈ 0.002 later where the
    # growing pair turns into two real roots (0 Hz) — which was reported until the pre-bisection
    # counted a real new mode on the total
    root = brentq(low_sigma, 0.845, 0.855, xtol=1e-14)
    assert slow[0].mu_c == pytest.approx(root, rel=1e-8)
    # (the reference: the unbalanced state matrix, whose small eigenvalues carry ~1e-5 rad/s here)
    assert slow[0].frequency_hz == pytest.approx(np.max(np.abs(slowest(root).imag)) / (2 * np.pi), rel=1e-4)


_PASSING = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.035616608693875604
wall = 0.008700069005652993
length = 0.01958913478163158
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.03037135073152854
area = 4.186191289013762e-05
inertia = 5.653927267687085e-10
[leading]
start = 4.815570303291814
arc = 159.75609684473204
E = 265497072630.82538
inertia = 7.501625500979117e-10
supports = { start = { radial = 1747.014761798082, tangential = 252814.84503019476 }, end = { tangential = 0.0, radial = 518.3747787751959 } }
[trailing]
start = 191.77073913091658
arc = 132.52191444005535
E = 134985978044.92258
supports = { start = { tangential = 0.0, radial = 892.7578777533818 }, end = { radial = 0.0, tangential = 2066167755.9257925 } }
[lining]
E = 4591372956.88528
thickness = 0.00178083043469378
width = 0.01602747391224402
contact_radius = 0.035616608693875604
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.00492450957856984, leading = 0.00278358834505024, trailing = 0.011075415313551247 }
basis = "ritz"
ritz = { drum_max_order = 5, drum = "extensible", shoe_modes = { symmetric = 1, antisymmetric = 2, rigid = true }, friction_at = "surface", f_max = 28076.788798029316 }
"""


def test_a_damped_onset_beside_a_growing_mode_passing_its_frequency():
    """bench/ritz_onset_hostile.py seed 21, brake 2: between the scan's nodes 0.7656 and 0.7813
    a mode growing since μ = 0.4725 (σ ≈ +4800 1/s) rises 20782 → 20803 Hz while another falls
    21020 → 20800 Hz and crosses σ = 0 near 20816 Hz. The bracket was narrowed on the count of
    growing modes within a window in ω of the new one, which the growing mode drifted into:
    `stability` listed an onset at μ = 0.7726 (20791 Hz, the growing mode, where nothing starts
    to grow: mpmath at 30 digits gives that branch σ = −120 1/s there) instead of 0.7803.
    Reference: the root of σ of the eigenvalue nearest i·2π·20816 Hz of the state matrix
    [[0, I], [−M⁻¹K, −M⁻¹C]] by numpy, directly (mpmath: σ = 2e-10 1/s at 0.78031734274)."""
    from scipy.optimize import brentq

    b = params.loads(_PASSING, "<passing modes>")
    sys_ = ritz_analysis.system(b)
    n = sys_.n
    Minv = np.linalg.inv(sys_.M)

    def eigs(p):
        S = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ (sys_.K0 + p * sys_.K1), -Minv @ sys_.C]])
        return np.linalg.eigvals(S)

    def crossing(p):  # the branch nearest i·2π·20816 Hz in the complex plane: (σ, Hz)
        s = eigs(p)
        k = int(np.argmin(np.abs(s - 2j * np.pi * 20816.0)))
        return float(s[k].real), abs(float(s[k].imag)) / (2 * np.pi)

    def n_growing(p):  # modes with σ > 1 1/s below f_max (none is near the band: σ ≥ 250 or ≤ −90)
        s = eigs(p)
        return int(np.count_nonzero((s.real > 1.0) & (s.imag > 0) & (s.imag < 2 * np.pi * b.model.ritz.f_max)))

    assert crossing(0.775)[0] < 0 < crossing(0.785)[0]
    root = brentq(lambda p: crossing(p)[0], 0.775, 0.785, xtol=1e-14)
    assert n_growing(0.765) == n_growing(0.775) == 3 and n_growing(0.785) == 4
    ons = ritz_analysis.onsets(b, mu_max=1.0, sys=sys_)
    late = [o for o in ons if 0.7 < o.mu_c < 0.9]
    assert len(late) == 1, [(o.mu_c, o.frequency_hz) for o in ons]
    assert late[0].mu_c == pytest.approx(root, rel=1e-7)
    assert late[0].frequency_hz == pytest.approx(crossing(root)[1], rel=1e-6)


_FAST_BRANCH = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.09710117285138344
wall = 0.02371890349240743
length = 0.05340564506826089
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.0828010831255602
area = 0.00031114504638077
inertia = 3.1234737497153244e-08
[leading]
start = -12.478302869567962
arc = 44.74355668904404
supports = { start = { radial = 962235982.1259409, tangential = 0.0 }, end = { tangential = 3805.5474132212244, radial = 19159.544172658025 } }
[trailing]
start = 111.59003534030754
arc = 132.66851342584664
E = 462046243814.97
area = 0.00017831941664327855
supports = { start = { tangential = 40426841969.169785, radial = 0.0 }, end = { radial = 1875699073.8699605, tangential = 1916.6967544948661 } }
[lining]
E = 1568927215.1034756
thickness = 0.004855058642569172
width = 0.043695527783122544
contact_radius = 0.09710117285138344
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.0, leading = 0.0, trailing = 0.11324378876322906 }
basis = "ritz"
ritz = { drum_max_order = 3, drum = "inextensible", shoe_modes = { symmetric = 2, antisymmetric = 1, rigid = true }, friction_at = "surface", f_max = 10298.536780091557 }
"""


def test_a_damped_onset_of_a_branch_moving_fast_in_frequency():
    """bench/ritz_onset_hostile.py seed 23, brake 3: a slow mode crosses σ = 0 at μ ≈ 0.6918 and
    457.6 Hz, then falls to 378 Hz by the scan's node 0.6953 (≈ 2.2e4 Hz per unit μ). The
    bracket was narrowed on the growing modes within 5 % of ω of the branch's end at the node
    (19 Hz), which its onset lies outside: `stability` listed μ_c = 0.69454 at 397.5 Hz, 0.4 %
    late, where that branch grows already (mpmath at 30 digits: σ = +0.665 1/s there, and
    σ = −4e-11 1/s at the onset below). Reference: the root of the largest σ of numpy's
    state-space eigenvalues [[0, I], [−M⁻¹K, −M⁻¹C]] between 300 and 600 Hz (that branch only)."""
    from scipy.optimize import brentq

    b = params.loads(_FAST_BRANCH, "<fast branch>")
    sys_ = ritz_analysis.system(b)
    n = sys_.n
    Minv = np.linalg.inv(sys_.M)

    def branch(p):  # (σ, Hz) of the fastest-growing mode between 300 and 600 Hz
        S = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ (sys_.K0 + p * sys_.K1), -Minv @ sys_.C]])
        s = np.linalg.eigvals(S)
        s = s[(s.imag > 2 * np.pi * 300) & (s.imag < 2 * np.pi * 600)]
        k = int(np.argmax(s.real))
        return float(s[k].real), float(s[k].imag) / (2 * np.pi)

    assert branch(0.690)[0] < 0 < branch(0.694)[0]
    root = brentq(lambda p: branch(p)[0], 0.690, 0.694, xtol=1e-14)
    ons = ritz_analysis.onsets(b, mu_max=1.0, sys=sys_)
    slow = [o for o in ons if 300 < o.frequency_hz < 600]
    assert len(slow) == 1, [(o.mu_c, o.frequency_hz) for o in ons]
    assert slow[0].mu_c == pytest.approx(root, rel=1e-7)
    assert slow[0].frequency_hz == pytest.approx(branch(root)[1], rel=1e-6)


_TWINS = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.03978236558539554
wall = 0.009717638441544567
length = 0.021880301071967544
[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.03392361660563434
area = 5.222700818181208e-05
inertia = 8.800399226684704e-10
[leading]
start = -3.966297919812021
arc = 144.2317255636227
supports = { start = { radial = 0.0, tangential = 13411352.334998485 }, end = { tangential = 0.0, radial = 0.0 } }
[trailing]
start = 176.033702080188
arc = 144.2317255636227
E = 206000000000.0
area = 5.222700818181208e-05
inertia = 8.800399226684704e-10
supports = { start = { tangential = 13411352.334998485, radial = 0.0 }, end = { radial = 0.0, tangential = 0.0 } }
[lining]
E = 2835189.204613576
thickness = 0.001989118279269777
width = 0.01790206451342799
contact_radius = 0.03978236558539554
[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "forward"
damping = { drum = 0.0, leading = 0.02216961397875433, trailing = 0.02216961397875433 }
basis = "ritz"
ritz = { drum_max_order = 6, drum = "inextensible", shoe_modes = { symmetric = 0, antisymmetric = 5, rigid = true }, friction_at = "surface", f_max = 25136.765631833343 }
"""


def test_a_damped_onset_beside_a_growing_twin_drifting_toward_it():
    """bench/ritz_onset_hostile.py 12 72 twins, brake 6: equal shoes 180° apart (near-degenerate
    pairs). Between the scan's nodes 0.9375 and 0.9531 a branch growing since μ = 0.9123 falls
    ≈ 960 → 953 Hz while its twin 10 Hz below, 949 → 943 Hz, starts to grow. The bracket was
    narrowed on the growing modes within half their distance at the interval's start of the new
    branch's path, which the growing twin drifted into: `stability` listed μ_c = 0.94960 at
    954.73 Hz — that twin, growing already (σ = +0.029 1/s, mpmath) — for 0.95260 at 943.28 Hz.
    References: the dense scan (stability.solvers "dense": a 2001-point scan of unbalanced
    state-space eigenvalues, bisected; it shares only the band) and mpmath at 30 digits (the
    onset's branch inside the band at μ_c(1 − 1e-6), beyond it at μ_c(1 + 1e-6))."""
    import mpmath

    from brakegen.stability import solvers
    from brakegen.stability.band import NEUTRAL, normalised_growth

    b = params.loads(_TWINS, "<equal shoes 180 degrees apart>")
    sys_ = ritz_analysis.system(b)
    ons = [o for o in ritz_analysis.onsets(b, mu_max=1.0, sys=sys_) if o.mu_c > 0.93]
    assert len(ons) == 1, [(o.mu_c, o.frequency_hz) for o in ons]
    [o] = ons
    ref = [d for d in solvers.get("dense").onsets(sys_.M, sys_.K0, sys_.K1, sys_.C, p_max=1.0,
                                                  f_max_hz=b.model.ritz.f_max) if d.p > 0.93]
    assert len(ref) == 1
    assert o.mu_c == pytest.approx(ref[0].p, rel=1e-6)
    assert abs(o.frequency_hz - ref[0].frequency_hz) < 0.1

    n = sys_.n
    for f, grows in ((1 - 1e-6, False), (1 + 1e-6, True)):
        with mpmath.workdps(30):
            Mi = mpmath.matrix(sys_.M.tolist()) ** -1
            MK = Mi * mpmath.matrix(sys_.stiffness(o.mu_c * f).tolist())
            MC = Mi * mpmath.matrix(sys_.C.tolist())
            A = mpmath.zeros(2 * n, 2 * n)
            for i in range(n):
                A[i, n + i] = 1
                for j in range(n):
                    A[n + i, j], A[n + i, n + j] = -MK[i, j], -MC[i, j]
            s = np.array([complex(e) for e in mpmath.eig(A, left=False, right=False)])
        k = int(np.argmin(np.abs(s - 2j * np.pi * o.frequency_hz)))
        assert bool(normalised_growth(s)[k] > NEUTRAL) == grows, (f, s[k])


_HANDOFF_DIVERGENCE = """
[drum]
E = 110000000000.0
rho = 7200.0
braking_radius = 0.09599065079984642
wall = 0.023447636270878484
length = 0.05279485793991553

[shoe]
E = 206000000000.0
rho = 7850.0
radius = 0.08185410765655303
area = 0.0003040687663522758
inertia = 2.983016821364009e-08

[leading]
start = -15.104968382665046
arc = 42.97752450457284
supports = { start = { radial = 85648.65101844416, tangential = 17807460.770537827 }, end = { tangential = 30244748.849431075, radial = 0.0 } }

[trailing]
start = 96.73821768402246
arc = 157.39593767398716
area = 0.00012015776261788367
supports = { start = { tangential = 0.0, radial = 54408.57397469614 }, end = { radial = 702568867.6543425, tangential = 281124457.07030684 } }

[lining]
E = 60771473.81562878
thickness = 0.00479953253999232
width = 0.04319579285993088
contact_radius = 0.09599065079984642

[model]
field = "radial"
family = "symmetric"
order = 1
method = "exact"
drum_orders = [2, 3, 4, 5]
friction = 0.4
rotation = "reverse"
damping = { drum = 0.0, leading = 0.0, trailing = 0.0 }
basis = "ritz"
ritz = { drum_max_order = 4, drum = "extensible", shoe_modes = { symmetric = 1, antisymmetric = 1, rigid = true }, friction_at = "surface", f_max = 10417.681218613012 }
"""


def test_an_undamped_divergence_beside_a_pair_restabilising_in_its_interval():
    """bench/ritz_onset_hostile.py 30 83 reverse, brake 15 (n = 25, undamped, turning in
    reverse): in the scan's resolved interval 0.8125 … 0.875 the 2325 Hz pair stops growing
    (≈ 0.85) and the lowest λ of (K0 + μK1) x = λ M x crosses 0 (a divergence). The bracket was
    narrowed on the total count of growing modes — 8 at 0.8125, 6 after the handoff, 7 once the
    root is real: never above 8 — so `stability` listed the divergence at the node 0.875, 0.7 %
    late (the root grows at σ = +886 1/s there). Reference: a divergence is where det(K0 + μ K1)
    = 0 whatever M and C, the real root of the pencil K0 x = −μ K1 x (scipy.linalg.eigvals)."""
    from conftest import pencil_real_roots

    b = params.loads(_HANDOFF_DIVERGENCE, "<divergence beside a restabilising pair>")
    sys_ = ritz_analysis.system(b)
    roots = pencil_real_roots(sys_.K0, b.model.friction_direction * sys_.K1)
    roots = roots[(roots > 0) & (roots <= 1.0)]
    assert len(roots) == 1, roots
    div = [o for o in ritz_analysis.onsets(b, mu_max=1.0, sys=sys_) if o.mechanism == "divergence"]
    assert len(div) == 1, [(o.mu_c, o.frequency_hz) for o in div]
    assert div[0].mu_c == pytest.approx(float(roots[0]), rel=1e-9)
    assert div[0].frequency_hz == 0.0
