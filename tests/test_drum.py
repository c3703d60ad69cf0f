"""brakegen.drum against a Rayleigh quotient evaluated by quadrature of the ring energies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakegen.drum import ring_frequencies
from brakegen.errors import InputError

# SPEC §8 reference drum: cast iron, braking radius 100 mm, wall 24.427 mm, length 55 mm.
WALL, LENGTH = 24.427e-3, 55e-3
DRUM = dict(E=110e9, rho=7200.0, radius=0.1 + WALL / 2, area=LENGTH * WALL, inertia=LENGTH * WALL**3 / 12)


def _rayleigh_hz(E, rho, radius, area, inertia, S, n=256):
    """ω² = U/T for u = sin Sφ, v = cos Sφ / S (u = −v'), energies by the periodic trapezoid rule.

    u'' comes from spectral (FFT) differentiation of the samples, not from a formula.
    """
    phi = 2 * np.pi * np.arange(n) / n
    u = np.sin(S * phi)
    v = np.cos(S * phi) / S
    k = np.fft.fftfreq(n, d=1.0 / n)
    u2 = np.real(np.fft.ifft(-(k**2) * np.fft.fft(u)))
    dphi = 2 * np.pi / n
    stiff = E * inertia / radius**3 * np.sum((u2 + u) ** 2) * dphi
    mass = radius * rho * area * np.sum(u**2 + v**2) * dphi
    return math.sqrt(stiff / mass) / (2 * math.pi)


def test_ring_frequencies_match_rayleigh_quotient():
    orders = np.arange(2, 13)
    got = ring_frequencies(orders=orders, **DRUM)
    assert got.shape == orders.shape
    for S, f in zip(orders, got):
        ref = _rayleigh_hz(S=int(S), **DRUM)
        assert abs(f - ref) < 1e-12 * ref


def test_reference_drum_s2_near_935_hz_and_ring_ratios():
    f = ring_frequencies(orders=[2, 3, 4], **DRUM)
    assert abs(f[0] - 935.0) < 5.0  # SPEC §8: the wall is chosen to put S = 2 near 935 Hz
    assert np.allclose(f / f[0], [1.0, 2.828, 5.423], rtol=1e-3)  # SPEC §7 ratios


def test_scalar_and_broadcast():
    f2 = ring_frequencies(orders=2, **DRUM)
    assert isinstance(f2, float)
    E = np.array([100e9, 110e9, 120e9])[:, None]
    out = ring_frequencies(E, DRUM["rho"], DRUM["radius"], DRUM["area"], DRUM["inertia"], [2, 3])
    assert out.shape == (3, 2)
    assert abs(out[1, 0] - f2) < 1e-12 * f2
    assert np.allclose(out[:, 0] / f2, np.sqrt(E[:, 0] / 110e9))


@pytest.mark.parametrize("orders", [1, 0, [2, 1], 2.5, [], "two", float("nan")])
def test_bad_orders(orders):
    with pytest.raises(InputError, match="orders"):
        ring_frequencies(orders=orders, **DRUM)


def test_bad_material():
    with pytest.raises(InputError, match="rho"):
        ring_frequencies(**{**DRUM, "rho": -1.0}, orders=[2])
