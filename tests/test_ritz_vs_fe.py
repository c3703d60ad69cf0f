"""The Ritz model (quadrature assembly) against the independent finite-element reference.

bench/ritz_vs_fe.py holds the variants and the full comparison (converged Ritz basis: drum
orders 0…12, 6 modes per family). Here a smaller basis (orders 0…8, 3 modes per family, 49 DOF)
keeps the suite fast; on the reference brake it moves nothing below 10 kHz by more than 0.1 %.
Targets (issue 8): μ = 0 frequencies below 10 kHz within 0.3 %; every onset below 10 kHz for
0 ≤ μ ≤ 2 within 2 % in μ_c and 0.5 % in frequency, none missing or extra.
"""

import numpy as np
import pytest

from bench import ritz_vs_fe as rv

VARIANTS = rv.brakes()


def _ritz(name):
    system = rv.ritz(*VARIANTS[name], orders=8, modes=3)
    return rv.ritz_results(system)


@pytest.mark.parametrize("name", ["reference, free, surface", "reference, free, neutral",
                                  "reference, supported, surface"])
def test_reference_brake_frequencies_and_every_onset(name):
    fr, onr = _ritz(name)
    ff, onf = rv.fe_results(*VARIANTS[name])
    fr, ff = fr[fr > 1.0], ff[ff > 1.0]  # free shoes' rotations: exact zeros in both
    assert len(fr) == len(ff) >= 15
    np.testing.assert_allclose(fr, ff, rtol=3e-3)
    assert len(onr) == len(onf) >= 4, (onr, onf)
    for (mu_r, f_r), (mu_f, f_f) in zip(onr, onf):
        assert mu_r == pytest.approx(mu_f, rel=0.02)
        assert f_r == pytest.approx(f_f, rel=0.005)


@pytest.mark.parametrize("name", ["unequal shoes, free, surface", "truck, free, surface"])
def test_other_brakes_frequencies(name):
    """Unequal shoes and a truck-size brake: the μ = 0 spectra below 10 kHz agree. (Their onset
    lists differ by branches from pairs split by ~1 Hz at 8 kHz, whose μ_c needs both models
    converged to that split — see the closing note of issue 8; not asserted here.)"""
    from brakegen.reference import fe
    import scipy.linalg as sl

    system = rv.ritz(*VARIANTS[name])  # the converged basis: the truck has 33 modes below 10 kHz
    w2 = sl.eigh(system.K0, system.M, eigvals_only=True)
    fr = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    ff = fe.natural_frequencies_hz(fe.model(VARIANTS[name][0], friction_at="surface"), f_max_hz=rv.F_MAX)
    fr, ff = fr[(fr > 1.0) & (fr < rv.F_MAX)], ff[ff > 1.0]
    n = min(len(fr), len(ff))
    assert n >= 15 and len(fr) == len(ff)
    np.testing.assert_allclose(fr[:n], ff[:n], rtol=3e-3)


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
    assert len(fr) == len(ff) >= 15
    np.testing.assert_allclose(fr, ff, rtol=3e-3)
    assert len(onr) == len(onf) >= 8, (onr, onf)
    for (mu_r, f_r), (mu_f, f_f) in zip(onr, onf):
        assert mu_r == pytest.approx(mu_f, rel=0.02)
        assert f_r == pytest.approx(f_f, rel=0.005)
