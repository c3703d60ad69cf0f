"""The finite-element reference (brakegen.reference.fe) against closed forms and SPEC.md figures.

References: the thin-ring 2 × 2 eigenproblem per order derived here with SymPy from SPEC §10's
energies; the inextensible-ring formula of SPEC §3; SPEC §10's 6th-order inextensional arc values
Ω = ω/K at 132.000°; SPEC §10's statement of another FE's S = 2 pair (952/1129 Hz) and its
near-zero shoe-rotation modes; exact properties (A symmetric ≤ 0; mirror symmetry μ → −μ).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
import sympy as sp

from brakegen.params import reference
from brakegen.reference import fe

BRAKE = reference("paper")


def _block_hz(fm, name, full=False):
    """Frequencies (Hz) of one component alone (its diagonal block)."""
    sl = fm.slices[name] if full else fm.rslices[name]
    K = (fm.K_full if full else fm.K)[sl, sl]
    M = (fm.M_full if full else fm.M)[sl, sl]
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * math.pi)


def _ring_closed_form(E, rho, R, A, I, S):
    """ω² (both roots) of the extensible ring for u = a cos Sφ, v = b sin Sφ, from SPEC §10:
    T = ½ρAR∫(u̇²+v̇²), U = (EA/2R)∫(u+v')² + (EI/2R³)∫(v'−u'')² — integrated and
    differentiated by SymPy here."""
    a, b, phi = sp.symbols("a b phi", real=True)
    s = sp.Integer(S)
    u, v = a * sp.cos(s * phi), b * sp.sin(s * phi)
    U = (sp.Float(E * A) / (2 * sp.Float(R)) * sp.integrate((u + sp.diff(v, phi)) ** 2, (phi, 0, 2 * sp.pi))
         + sp.Float(E * I) / (2 * sp.Float(R) ** 3)
         * sp.integrate((sp.diff(v, phi) - sp.diff(u, phi, 2)) ** 2, (phi, 0, 2 * sp.pi)))
    T = sp.Float(rho * A * R) / 2 * sp.integrate(u**2 + v**2, (phi, 0, 2 * sp.pi))  # amplitudes as rates
    K = np.array(sp.hessian(U, (a, b)).evalf(30), dtype=float)
    M = np.array(sp.hessian(T, (a, b)).evalf(30), dtype=float)
    return scipy.linalg.eigh(K, M, eigvals_only=True)


# ------------------------------------------------------------------------------------------
# 1. Bare ring
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bare():
    """The default mesh without lining: drum (with hub) and shoes uncoupled."""
    return fe.model(BRAKE, lining=False)


def test_bare_ring_matches_the_extensible_ring_closed_form(bare):
    d = BRAKE.drum
    f = _block_hz(bare, "drum")
    # Hub: the three rigid-body motions are gone (the first drum frequency is the S = 2 one).
    assert f[0] > 100.0
    for S in range(2, 7):
        w2 = _ring_closed_form(d.E, d.rho, d.radius, d.area, d.inertia, S)
        flexural, extensional = np.sqrt(w2) / (2 * math.pi)
        # Each order is a doublet (cos/sin): the two nearest FE frequencies. Flexural to 1e-4
        # (measured ≤ 3e-5 at the default 3° mesh, O(h²)).
        near = f[np.argsort(np.abs(f - flexural))[:2]]
        assert np.max(np.abs(near / flexural - 1)) < 1e-4, (S, flexural, near)
        if S == 2:  # the extensional branch converges more slowly (5e-4 here): above 12 kHz
            near = f[np.argsort(np.abs(f - extensional))[:2]]
            assert np.max(np.abs(near / extensional - 1)) < 1e-3, (S, extensional, near)


def test_breathing_and_s1_extensional_modes_are_kept_by_the_hub(bare):
    d = BRAKE.drum
    f = _block_hz(bare, "drum")
    # S = 0 breathing: u = a, U = (EA/2R)·2π a², T = ½ρAR·2π ȧ² → ω² = E/(ρR²).
    breathing = math.sqrt(d.E / d.rho) / d.radius / (2 * math.pi)
    assert np.min(np.abs(f / breathing - 1)) < 1e-4
    # S = 1: the 2 × 2's non-zero root (the zero root is the translation the hub removes).
    w2 = _ring_closed_form(d.E, d.rho, d.radius, d.area, d.inertia, 1)
    assert abs(w2[0]) < 1e-9 * w2[1]
    s1 = math.sqrt(w2[1]) / (2 * math.pi)
    near = f[np.argsort(np.abs(f - s1))[:2]]
    assert np.max(np.abs(near / s1 - 1)) < 1e-3


def test_inextensible_ring_limit():
    d = BRAKE.drum
    K2 = d.E * d.inertia / (d.rho * d.area * d.radius**4)
    f_inf = _block_hz(fe.model(BRAKE, lining=False, drum_ea_factor=math.inf), "drum")
    f_big = _block_hz(fe.model(BRAKE, lining=False, drum_ea_factor=1e6), "drum")
    for S in range(2, 7):
        exact = math.sqrt(K2 * S**2 * (S**2 - 1) ** 2 / (S**2 + 1)) / (2 * math.pi)
        for f in (f_inf, f_big):
            near = f[np.argsort(np.abs(f - exact))[:2]]
            assert np.max(np.abs(near / exact - 1)) < 1e-4, (S, exact, near)


# ------------------------------------------------------------------------------------------
# 2. Shoe alone
# ------------------------------------------------------------------------------------------

# SPEC §10: the 6th-order inextensional free-free arc at 132.000°, Ω = ω/K.
ARC_132 = (3.657702, 10.603575, 21.603327, 36.397161)


@pytest.mark.parametrize("ea_factor", [math.inf, 1e4])
def test_free_shoe_matches_the_inextensional_arc_values(ea_factor, bare):
    s = BRAKE.leading
    assert s.arc == 132.0
    K = math.sqrt(s.E * s.inertia / (s.rho * s.area * s.radius**4))
    fm = bare if math.isinf(ea_factor) else fe.model(BRAKE, lining=False, shoe_ea_factor=ea_factor)
    for name in ("leading", "trailing"):
        omega = 2 * math.pi * _block_hz(fm, name)
        # Three rigid-body zeros (round-off: |ω| ≪ K).
        assert np.all(np.abs(omega[:3]) < 1e-2 * K)
        got = omega[3:7] / K
        assert np.max(np.abs(got / np.array(ARC_132) - 1)) < 5e-4, got
    # E·A × 1e4 is the inextensible limit to 1e-5 (measured ≤ 4e-6; the gap falls as 1/factor).
    f_inf = _block_hz(bare, "leading")[3:7]
    f_1e4 = _block_hz(fm, "leading")[3:7]
    assert np.max(np.abs(f_1e4 / f_inf - 1)) < 1e-5


# ------------------------------------------------------------------------------------------
# 3. The reference brake
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def brake_fm():
    return fe.model(BRAKE)


def test_reference_brake_s2_pair_and_near_zero_shoe_rotations(brake_fm):
    fm = brake_fm
    lam, phi = fe.modal_basis(fm, 10e3)
    f = np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * math.pi)
    # SPEC §10 (another FE, free shoes): two near-zero shoe-rotation modes, the S = 2 pair
    # near 952/1129 Hz. Here the rotation of a concentric shoe about the drum centre leaves
    # u_shoe = 0, so a radial Winkler lining gives it no stiffness at all: the two lowest are
    # zero (modal_basis puts them in exactly, 0 Hz — before, ≤ 2e-3 Hz; the dense solve gives
    # ε·λ_max ≈ 2 Hz at this mesh and ≈ 20 Hz at 1.5° elements — which is what the ≈ 18 Hz of
    # SPEC §10 looks like).
    assert np.all(np.abs(f[:2]) < 0.05)
    for j in range(2):
        c = fe.mode_content(fm, phi[:, j])
        shoe = max(("leading", "trailing"), key=lambda k: c[k])
        assert c[shoe] > 0.99 and c[shoe + "_rigid"] > 0.999
    assert f[2] > 500.0
    assert abs(f[2] / 952.0 - 1) < 0.02 and abs(f[3] / 1129.0 - 1) < 0.02
    for j in (2, 3):
        orders = fe.mode_content(fm, phi[:, j])["drum_orders"]
        assert max(orders, key=orders.get) == 2


def test_modal_basis_zero_modes_are_the_exact_free_shoe_rotations(brake_fm):
    """The free shoes' rotations about the drum centre are exact zero modes (K0 r = 0, and the
    friction's B has a zero column for them), so in the modal basis their λ is 0 and their K1
    column vanishes. Taken from the dense eigensolver, their eigenvectors carried errors that
    leaked into K1 (8.8e-10 of ‖K1‖ here at 3°, 3.3e-8 at 1.5°, 2e-7 at 0.75° — where the
    unequal-shoe brake then showed a spurious flutter onset at 1.5 Hz)."""
    lam, Phi = fe.modal_basis(brake_fm, 10e3)
    R = fe.free_rotations(brake_fm)
    assert R.shape[1] == 2 and np.all(lam[:2] == 0.0)
    np.testing.assert_allclose(R.T @ brake_fm.M @ R, np.eye(2), atol=1e-12)
    # Φ's first two columns span the exact rotations; the rest is M-orthogonal to them.
    assert np.max(np.abs(R.T @ brake_fm.M @ Phi[:, 2:])) < 1e-12
    K1 = Phi.T @ brake_fm.K1 @ Phi
    assert np.max(np.abs(K1[:, :2])) < 1e-12 * np.max(np.abs(K1))
    # A tangential support takes its shoe's rotation out of the free set.
    held = fe.model(BRAKE, n_drum=30, supports={"leading": {"end": {"tangential": 1e5}}})
    r = fe.free_rotations(held)
    assert r.shape[1] == 1 and np.all(r[held.rslices["leading"]] == 0.0)


def test_reference_brake_is_mesh_converged(brake_fm):
    """Halving the default mesh (6° elements) changes the frequencies below 10 kHz by < 0.1 %
    (measured ≤ 3.2e-4); the error is O(h²) (the extensible drum's tangential field), so the
    default's own error is ≈ 1/3 of that — the report's 120 → 240 doubling measures 8e-5."""
    fine = fe.natural_frequencies_hz(brake_fm, f_max_hz=10e3)
    coarse = fe.natural_frequencies_hz(fe.model(BRAKE, n_drum=fe.DEFAULT_DRUM_ELEMENTS // 2), f_max_hz=10e3)
    assert len(coarse) == len(fine) >= 15
    # The two zero modes stay zero; all others agree to < 0.1 %.
    assert np.all(np.abs(fine[:2]) < 0.05) and np.all(np.abs(coarse[:2]) < 0.05)
    assert np.max(np.abs(fine[2:] / coarse[2:] - 1)) < 1e-3


# ------------------------------------------------------------------------------------------
# 4. Symmetries and signs
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("friction_at", ["surface", "neutral"])
def test_lining_matrix_is_symmetric_negative_semidefinite(friction_at):
    fm = fe.model(BRAKE, n_drum=60, friction_at=friction_at)
    A = fm.A_full
    assert np.array_equal(A, A.T)
    w = np.linalg.eigvalsh(A)
    assert w.max() <= 1e-12 * np.abs(w).max()
    # The lining does not see a shoe's rotation about the drum centre (u = 0), nor does friction.
    r = np.zeros(A.shape[0])
    sl = fm.slices["leading"]
    r[sl] = np.tile([0.0, fm.radius["leading"], 1.0], len(fm.node_angles["leading"]))
    assert np.max(np.abs(A @ r)) < 1e-12 * np.abs(A).max() * fm.radius["leading"]
    assert np.max(np.abs(fm.B_full @ r)) < 1e-12 * np.abs(fm.B_full).max() * fm.radius["leading"]


def test_friction_sign_against_a_shoe_pressed_outward():
    """SPEC §1: F = μR acts on the drum along +v and on the shoe along −v. Press the leading
    shoe outward uniformly by δ with the inextensible field (u, v) = (δ, −δ(φ − φ_mid)) (so
    R = Lδ per radian over its arc). The friction's generalised force is μ·L·B q; its work on a
    rigid drum rotation (v = R_d per rad) is the torque δ·g·(R_d + e_d) — the drum is dragged
    toward +φ — and on the shoe's rotation −δ·g·(R_s + e_s), with R + e = r_c at the surface
    and R itself at the neutral axis."""
    lead, r_c = BRAKE.leading, BRAKE.lining.contact_radius
    delta = 1e-6
    for friction_at in ("surface", "neutral"):
        fm = fe.model(BRAKE, n_drum=60, friction_at=friction_at)
        n = fm.A_full.shape[0]
        phi = fm.node_angles["leading"]
        Rs, Rd = fm.radius["leading"], fm.radius["drum"]
        q = np.zeros(n)
        v = -delta * (phi - lead.mid)
        q[fm.slices["leading"]] = np.column_stack([np.full_like(phi, delta), v, v / Rs]).ravel()
        # The lining sees exactly δ: V = (L/2)·δ²·g, i.e. qᵀ A q = −δ² g.
        assert q @ fm.A_full @ q == pytest.approx(-delta**2 * lead.arc_rad, rel=1e-10)
        rot_d, rot_s = np.zeros(n), np.zeros(n)
        rot_d[fm.slices["drum"]] = np.tile([0.0, Rd, 1.0], len(fm.node_angles["drum"]))
        rot_s[fm.slices["leading"]] = np.tile([0.0, Rs, 1.0], len(phi))
        arm_d, arm_s = (r_c, r_c) if friction_at == "surface" else (Rd, Rs)
        assert rot_d @ fm.B_full @ q == pytest.approx(delta * lead.arc_rad * arm_d, rel=1e-10)
        assert rot_s @ fm.B_full @ q == pytest.approx(-delta * lead.arc_rad * arm_s, rel=1e-10)


@pytest.mark.parametrize("friction_at", ["surface", "neutral"])
def test_mirrored_brake_with_reversed_friction_has_the_same_eigenvalues(friction_at):
    # The reference brake is its own mirror image (about the leading shoe's middle, 66°), so
    # use unequal shoes: a 110° leading shoe from 10° (its nodes off the drum's, too).
    base = BRAKE.with_value("leading.arc", 110.0).with_value("leading.start", 10.0)
    lead, trail = base.leading, base.trailing
    # φ → −φ: [start, start + arc] → [−start − arc, −start] (set both at once: one at a time
    # would overlap the other shoe on the way).
    mirrored = dataclasses.replace(
        base, leading=dataclasses.replace(lead, start=-(lead.start + lead.arc)),
        trailing=dataclasses.replace(trail, start=-(trail.start + trail.arc)))
    # A coarse mesh (12° elements): the symmetry is exact on any mesh, and the coarse one keeps
    # the eigen-solver's round-off (≈ ε·λ_max, λ_max ∝ h⁻⁴) far below the tolerance.
    a = fe.model(base, n_drum=30, friction_at=friction_at)
    b = fe.model(mirrored, n_drum=30, friction_at=friction_at)
    cut = (2 * math.pi * 20e3) ** 2  # compare the roots below 20 kHz (the rest is mesh)

    def roots(fm, mu):
        lam = scipy.linalg.eigvals(fm.K0 + mu * fm.K1, fm.M)
        lam = lam[np.abs(lam) < cut]
        return lam[np.lexsort((np.abs(lam.imag), lam.real))]

    for mu in (0.3, 1.1):
        la, lb = roots(a, mu), roots(b, -mu)
        assert len(la) == len(lb) > 10
        # To the non-symmetric solver's round-off (measured ≤ 4e-7 of the floor (2π·1 kHz)²
        # for the two zero modes, ≤ 1e-8 relative elsewhere).
        scale = np.maximum(np.abs(la), (2 * math.pi * 1e3) ** 2)
        assert np.max(np.abs(la.real - lb.real) / scale) < 1e-7
        assert np.max(np.abs(np.abs(la.imag) - np.abs(lb.imag)) / scale) < 1e-7
        assert np.max(np.abs(la.imag) / scale) > 1e-3  # some roots are complex: friction acts
        # The same brake unmirrored with −μ is not the same (friction has a direction).
        lc = roots(a, -mu)
        differ = np.maximum(np.abs(la.real - lc.real), np.abs(np.abs(la.imag) - np.abs(lc.imag)))
        assert np.max(differ / scale) > 1e-5


# ------------------------------------------------------------------------------------------
# 5. Supports
# ------------------------------------------------------------------------------------------


def test_support_springs_add_their_point_energy():
    """SPEC §10: ½k_r u(end)² + ½k_t v(end)² on the neutral-axis displacement of the end."""
    sup = {"leading": {"start": {"radial": 3e6, "tangential": 5e6}},
           "trailing": {"end": {"tangential": 7e6}}}
    fm = fe.model(BRAKE, n_drum=30, supports=sup)
    free = fe.model(BRAKE, n_drum=30)
    rng = np.random.default_rng(1)
    q = rng.standard_normal(fm.n)
    qf = fm.T @ q
    lead = qf[fm.slices["leading"]].reshape(-1, 3)
    trail = qf[fm.slices["trailing"]].reshape(-1, 3)
    expected = 3e6 * lead[0, 0] ** 2 + 5e6 * lead[0, 1] ** 2 + 7e6 * trail[-1, 1] ** 2
    assert q @ fm.K_sup @ q == pytest.approx(expected, rel=1e-12)
    assert np.allclose(fm.K - fm.K_sup, free.K, rtol=0, atol=1e-12 * np.abs(free.K).max())


def test_tangential_support_stiffens_the_shoe_rotation():
    """A free shoe's rotation about the drum centre has no lining stiffness; a tangential spring
    k_t at one end gives it the Rayleigh quotient k_t R²/(m R²) = k_t/m with m = ρ A R g (its
    coupling to the ≥ 950 Hz modes lowers it by < 1 % at 70 Hz)."""
    s = BRAKE.leading
    k_t = 1e5
    fm = fe.model(BRAKE, n_drum=60, supports={"leading": {"end": {"tangential": k_t}}})
    f = fe.natural_frequencies_hz(fm, f_max_hz=500.0)
    rayleigh = math.sqrt(k_t / (s.rho * s.area * s.radius * s.arc_rad)) / (2 * math.pi)
    assert len(f) == 2  # the trailing shoe's rotation (still ≈ 0) and the supported one
    assert abs(f[0]) < 0.05
    assert 0.99 * rayleigh < f[1] < rayleigh * (1 + 1e-6)


# ------------------------------------------------------------------------------------------
# 6. Onsets
# ------------------------------------------------------------------------------------------


def test_scan_onsets_on_the_two_mode_closed_form():
    """q̈ + (diag(k1, k2) + μ c [[0, 1], [−1, 0]]) q = 0: λ = (k1+k2)/2 ± √(((k1−k2)/2)² − μ²c²),
    flutter from μ_c = |k1 − k2|/(2c) at ω² = (k1+k2)/2."""
    k1, k2, c = 4.0e6, 9.0e6, 3.0e6
    found = fe.scan_onsets(np.array([k1, k2]), c * np.array([[0.0, 1.0], [-1.0, 0.0]]), 2.0)
    assert len(found) == 1
    assert found[0].mu_c == pytest.approx((k2 - k1) / (2 * c), rel=1e-8)
    assert found[0].frequency_hz == pytest.approx(math.sqrt((k1 + k2) / 2) / (2 * math.pi), rel=1e-6)
    assert found[0].mechanism == "flutter"


def test_scan_onsets_a_growing_pair_turning_real_is_no_onset():
    """q̈ + (diag(1, 4) + μ [[0, 1], [−1, −4]]) q = 0 (s⁻² units): λ = (5 − 4μ)/2 ± √(((4μ − 3)/2)²
    − μ²) — complex for 0.5 < μ < 1.5 (flutter from μ_c = 0.5 at ω² = 1.5), then two negative
    reals (their mean −0.5 at μ = 1.5): the growing pair's frequency falls to 0 and it grows on
    as two real roots — still two growing modes, no onset — until λ₊ = 0 at μ = 2. The closed
    form has one onset in [0, 1.9]. Before, the scan counted a complex pair once and each
    negative real once, and named a "divergence" at μ = 1.5 (bench/ritz_vs_fe.py corners 1:
    μ = 1.935, where no real λ crosses 0)."""
    found = fe.scan_onsets(np.array([1.0, 4.0]), np.array([[0.0, 1.0], [-1.0, -4.0]]), 1.9)
    assert len(found) == 1, found
    assert found[0].mu_c == pytest.approx(0.5, rel=1e-8)
    assert found[0].frequency_hz == pytest.approx(math.sqrt(1.5) / (2 * math.pi), rel=1e-6)
    assert found[0].mechanism == "flutter"
    lam = np.linalg.eigvals(np.diag([1.0, 4.0]) + 1.6 * np.array([[0.0, 1.0], [-1.0, -4.0]]))
    assert np.all(lam.imag == 0) and np.all(lam.real < 0)  # (the premise: two negative reals)


def test_scan_onsets_names_two_onsets_within_one_grid_step():
    """Two uncoupled two-mode pairs (the closed form above, each block its own) with μ_c = 0.5010
    and 0.5016, within one step of an 801-point grid on [0, 2] (0.0025; the scan's count rises
    by 2 there): both onsets, each at its closed form, also searched reversed (μ < 0, K1 → −K1
    the same brake). One bracket per grid step named only the first (the reversed truck brake
    with PIN supports lost its 7488 Hz onset 2e-4 above one at 4823 Hz, bench/ritz_vs_fe.py)."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    pairs = [(4.0e6, 9.0e6, 5.0e6 / 1.002), (2.0e7, 2.5e7, 5.0e6 / 1.0032)]  # (k1, k2, c): μ_c = (k2 − k1)/(2c)
    lam0 = np.array([k for k1, k2, _ in pairs for k in (k1, k2)])
    K1 = np.zeros((4, 4))
    K1[:2, :2], K1[2:, 2:] = pairs[0][2] * J, pairs[1][2] * J
    expect = sorted(((k2 - k1) / (2 * c), math.sqrt((k1 + k2) / 2) / (2 * math.pi)) for k1, k2, c in pairs)
    assert 0 < expect[1][0] - expect[0][0] < 2.0 / 800 and int(expect[0][0] * 400) == int(expect[1][0] * 400)
    for sign in (1.0, -1.0):
        found = fe.scan_onsets(lam0, sign * K1, 2.0, sign=sign)
        assert len(found) == 2
        for o, (mu_c, f) in zip(sorted(found, key=lambda o: abs(o.mu_c)), expect):
            assert o.mu_c == pytest.approx(sign * mu_c, rel=1e-8)
            assert o.frequency_hz == pytest.approx(f, rel=1e-6)
            assert o.mechanism == "flutter"


def test_reference_brake_s5_onset_seen_by_the_unreduced_model(brake_fm):
    """The first onset below 10 kHz (surface friction; the S = 5 pair at 8.4 kHz) from the
    modal scan is where the full, unreduced FE gains a complex root: none just below μ_c
    (−1 %), one just above (+1 %)."""
    low = [o for o in fe.onsets(brake_fm, 0.2, n_grid=201) if 0 < o.frequency_hz < 10e3]
    o = low[0]
    assert 8.0e3 < o.frequency_hz < 8.8e3

    def complex_roots_below_10k(mu):
        lam = scipy.linalg.eigvals(brake_fm.K0 + mu * brake_fm.K1, brake_fm.M)
        lam = lam[(np.abs(lam) < (2 * math.pi * 10e3) ** 2) & (lam.imag > 0)]
        return lam[lam.imag > 1e-4 * np.abs(lam)]

    assert len(complex_roots_below_10k(0.99 * o.mu_c)) == 0
    above = complex_roots_below_10k(1.01 * o.mu_c)
    assert len(above) == 1
    assert np.sqrt(above[0]).real / (2 * math.pi) == pytest.approx(o.frequency_hz, rel=1e-3)


# ------------------------------------------------------------------------------------------
# 7. The paper's 4 × 4 signs (SPEC §5 table)
# ------------------------------------------------------------------------------------------


def test_lining_and_friction_match_the_spec_table_on_the_paper_coordinates():
    """Project the FE's A and B (neutral-axis friction, the paper's) on X = [q_ss, q_sp, q_d1,
    q_d2] with the paper's fields — drum u = sin Sφ q_d1 − cos Sφ q_d2, v = (cos Sφ q_d1 +
    sin Sφ q_d2)/S; shoe v = Ψ, u = −Ψ' — and compare every entry with SPEC §5's table,
    integrated here by scipy.integrate.quad. Ψ(ψ) = ψ sin ψ (ψ from the arc middle) is an
    inextensional field the shoe elements hold exactly; the table holds for any Ψ."""
    from scipy.integrate import quad

    fm = fe.model(BRAKE, friction_at="neutral")
    S = 2
    n = fm.A_full.shape[0]
    X = np.zeros((n, 4))
    for col, name in enumerate(("trailing", "leading")):
        psi = fm.node_angles[name] - getattr(BRAKE, name).mid
        nodal = np.column_stack([-(np.sin(psi) + psi * np.cos(psi)), psi * np.sin(psi),
                                 2 * np.cos(psi) / fm.radius[name]])  # (u, v, β = (v − u')/R)
        X[fm.slices[name], col] = nodal.ravel()
    phi, Rd = fm.node_angles["drum"], fm.radius["drum"]
    s, c = np.sin(S * phi), np.cos(S * phi)
    X[fm.slices["drum"], 2] = np.column_stack([s, c / S, (c / S - S * c) / Rd]).ravel()
    X[fm.slices["drum"], 3] = np.column_stack([-c, s / S, (s / S - S * s) / Rd]).ravel()
    A4, B4 = X.T @ fm.A_full @ X, X.T @ fm.B_full @ X

    shoes = (BRAKE.trailing, BRAKE.leading)

    def arc(f, shoe):  # ∫ over the shoe's arc of f(φ, ψ) dφ
        return quad(lambda p: f(p, p - shoe.mid), shoe.start_rad, shoe.start_rad + shoe.arc_rad,
                    epsabs=1e-14, epsrel=1e-12, limit=200)[0]

    Psi = lambda p, x: x * np.sin(x)                       # noqa: E731
    dPsi = lambda p, x: np.sin(x) + x * np.cos(x)          # noqa: E731
    a, b = np.zeros((4, 4)), np.zeros((4, 4))
    for j, sh in enumerate(shoes):
        a[j, j] = -arc(lambda p, x: dPsi(p, x) ** 2, sh)
        a[j, 2] = a[2, j] = -arc(lambda p, x: np.sin(S * p) * dPsi(p, x), sh)
        a[j, 3] = a[3, j] = arc(lambda p, x: np.cos(S * p) * dPsi(p, x), sh)
        b[j, j] = (Psi(0, sh.half_arc) ** 2 - Psi(0, -sh.half_arc) ** 2) / 2  # ∫ΨΨ' = [Ψ²/2]
        b[j, 2] = arc(lambda p, x: np.sin(S * p) * Psi(p, x), sh)
        b[j, 3] = -arc(lambda p, x: np.cos(S * p) * Psi(p, x), sh)
    a[2, 2] = -sum(arc(lambda p, x: np.sin(S * p) ** 2, sh) for sh in shoes)
    a[2, 3] = a[3, 2] = sum(arc(lambda p, x: np.sin(S * p) * np.cos(S * p), sh) for sh in shoes)
    a[3, 3] = -sum(arc(lambda p, x: np.cos(S * p) ** 2, sh) for sh in shoes)
    for j in range(2):
        b[2, j], b[3, j] = -a[j, 3] / S, a[j, 2] / S
    b[2, 2], b[2, 3] = -a[2, 3] / S, -a[3, 3] / S
    b[3, 2], b[3, 3] = a[2, 2] / S, a[2, 3] / S
    # The drum's (sin 2φ, cos 2φ / 2) is interpolated by its elements (O(h²): measured 1.1e-5
    # of the largest entry at the default mesh); the shoe field is exact. Signs: every entry.
    assert np.max(np.abs(A4 - a)) < 1e-4 * np.abs(a).max()
    assert np.max(np.abs(B4 - b)) < 1e-4 * np.abs(b).max()
    assert abs(a[0, 2]) > 1e-2 * np.abs(a).max() and abs(b[1, 3]) > 1e-2 * np.abs(b).max()
