"""Assembly and the μ = 0 / onset analyses of the reference brake, against independent paths.

References: brute-force quadrature of the integral definitions (brakegen.quadrature), LAPACK's
symmetric generalised eigensolver (scipy.linalg.eigh), the bare-ring closed form, the mirror
symmetry of the model (μ → −μ with mirrored geometry).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from brakegen import analysis, params, quadrature, shoe
from brakegen.assembly import assemble, kernel_args


@pytest.fixture(scope="module")
def reference():
    return params.reference("paper")


def _frequencies(M, K):
    """Hz from the symmetric generalised problem K x = ω² M x (μ = 0), ascending."""
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * math.pi)


@pytest.mark.parametrize("field", ["radial", "paper"])
def test_assembly_matches_quadrature_of_definitions(reference, field):
    brake = reference.with_value("model.field", field) if field != reference.model.field else reference
    for model in assemble(brake):
        M, K, A, B = quadrature.entries(field, brake.model.family, **kernel_args(brake, model.S))
        for ours, ref in ((model.M, M), (model.K, K), (model.A, A), (model.B, B)):
            np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-11 * np.abs(ref).max())
        L = brake.lining.stiffness
        f_ref = _frequencies(M, K - L * A)
        f_ours = [m.frequency_hz for m in analysis.modes_at(model, 0.0)]
        np.testing.assert_allclose(f_ours, f_ref, rtol=1e-9)


def test_natural_modes_are_the_symmetric_eigenproblem(reference):
    """`modes` frequencies (from complex_modes) equal eigh of (K − L·A, M); shares sum to 1."""
    for order, model in zip(analysis.natural_modes(reference), assemble(reference)):
        f_ref = _frequencies(model.M, model.lining_stiffness)
        np.testing.assert_allclose([m.frequency_hz for m in order.modes], f_ref, rtol=1e-12)
        for m in order.modes:
            assert m.growth_rate == pytest.approx(0.0, abs=1e-9 * m.frequency_hz)
            assert sum(m.shares.values()) == pytest.approx(1.0, abs=1e-12)


def test_soft_lining_tends_to_the_bare_ring(reference):
    """As E_l → 0 the drum-dominated modes tend to the inextensional ring's S²(S²−1)²/(S²+1) law,
    linearly in the lining modulus (first-order perturbation: Δf/f ≈ 1.7e-9 per Pa here)."""
    d = reference.drum
    for E_l in (3e3, 3e1, 3e-1):
        soft = reference.with_value("lining.E", E_l)
        for order in analysis.natural_modes(soft):
            S = order.S
            ring = math.sqrt(d.E * d.inertia / (d.rho * d.area * d.radius**4) * S**2 * (S**2 - 1) ** 2 / (S**2 + 1))
            ring /= 2 * math.pi
            assert order.bare_ring_hz == pytest.approx(ring, rel=1e-13)
            drum = sorted((m for m in order.modes if m.shares["drum"] > 0.5), key=lambda m: m.frequency_hz)
            assert len(drum) == 2
            for m in drum:
                assert m.frequency_hz >= ring * (1 - 1e-13)  # the lining only adds stiffness
                assert m.frequency_hz == pytest.approx(ring, rel=1e-8 * E_l)


def _placed(reference, leading, trailing, rotation="forward"):
    """The reference brake with the shoes at (start, arc) degrees, built as a file would be."""
    text = reference.to_toml()
    text = text.replace("[leading]\nstart = 0.0\narc = 132.0", f"[leading]\nstart = {leading[0]}\narc = {leading[1]}")
    text = text.replace("[trailing]\nstart = 180.0\narc = 132.0", f"[trailing]\nstart = {trailing[0]}\narc = {trailing[1]}")
    text = text.replace('rotation = "forward"', f'rotation = "{rotation}"')
    brake = params.loads(text)
    assert (brake.leading.start, brake.trailing.arc, brake.model.rotation) == (leading[0], trailing[1], rotation)
    return brake


def test_reverse_rotation_with_mirrored_geometry_gives_the_same_onset(reference):
    """φ → −φ maps a brake onto its mirror image and flips the sliding direction (μ → −μ).

    An asymmetric layout (the reference brake is its own mirror image up to a rotation)."""
    brake = _placed(reference, (10.0, 120.0), (170.0, 140.0))
    mirrored = _placed(reference, (230.0, 120.0), (50.0, 140.0), rotation="reverse")
    a = analysis.critical_friction(brake, mu_max=1.5)
    b = analysis.critical_friction(mirrored, mu_max=1.5)
    c = analysis.critical_friction(_placed(reference, (10.0, 120.0), (170.0, 140.0), "reverse"), mu_max=1.5)
    assert any(o.mu_critical is not None for o in a)
    for x, y in zip(a, b):
        assert (x.mu_critical is None) == (y.mu_critical is None)
        if x.mu_critical is not None:
            assert y.mu_critical == pytest.approx(x.mu_critical, rel=1e-8)
            assert y.frequency_hz == pytest.approx(x.frequency_hz, rel=1e-8)
    # and the test can fail: without the mirror, reversing the rotation changes the answer
    assert any(x.mu_critical != pytest.approx(z.mu_critical, rel=1e-3) for x, z in zip(a, c) if x.mu_critical and z.mu_critical) \
        or any((x.mu_critical is None) != (z.mu_critical is None) for x, z in zip(a, c))


def test_reverse_rotation_is_negative_friction(reference):
    (model,) = assemble(reference, [5])
    fwd = analysis.modes_at(model, -0.3)
    rev_brake = reference.with_value("model.rotation", "reverse").with_value("model.friction", 0.3)
    assert rev_brake.model.signed_friction == -0.3
    (onset_fwd,) = analysis.critical_friction(reference.with_value("model.friction", -0.3).with_value("model.drum_orders", [5]))
    (onset_rev,) = analysis.critical_friction(rev_brake.with_value("model.drum_orders", [5]))
    assert onset_rev.growth_rate == pytest.approx(onset_fwd.growth_rate, rel=1e-12, abs=1e-9)
    assert max(m.growth_rate for m in fwd) == pytest.approx(onset_fwd.growth_rate, rel=1e-9, abs=1e-9)


def test_continuous_across_the_resonance_S_equals_lambda1(reference):
    """At the arc where λ1 = 2 exactly (S = 2 resonance) frequencies and μ_c are continuous."""
    lam1 = lambda deg: shoe.characteristic_values(math.radians(deg), 1)[0] - 2.0  # noqa: E731
    arc = scipy.optimize.brentq(lam1, 140.0, 150.0, xtol=1e-13)
    assert abs(lam1(arc)) < 1e-12
    results = []
    for delta in (-1e-6, -1e-10, 0.0, 1e-10, 1e-6):
        brake = reference.with_value("leading.arc", arc + delta).with_value("trailing.arc", arc + delta)
        brake = brake.with_value("model.drum_orders", [2])
        (order,) = analysis.natural_modes(brake)
        (onset,) = analysis.critical_friction(brake, mu_max=2.0)
        results.append(([m.frequency_hz for m in order.modes], onset.mu_critical))
    f_mid, mu_mid = results[2]
    assert np.all(np.isfinite(f_mid)) and mu_mid is not None
    for (f, mu), delta in zip(results, (1e-6, 1e-10, 0.0, 1e-10, 1e-6)):
        # a change of 1e-6 degrees moves the answers by O(1e-8) relative; nothing jumps
        np.testing.assert_allclose(f, f_mid, rtol=max(1e-8 * delta / 1e-6, 1e-11))
        assert mu == pytest.approx(mu_mid, rel=max(1e-7 * delta / 1e-6, 1e-9))
