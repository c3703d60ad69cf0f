"""Ritz mode shapes on the brake (brakegen.ritz_fields) against the independent FE model.

Reference: :mod:`brakegen.reference.fe` — its nodal radial and circumferential displacements
of the same brake's modes (3° elements; written apart from the Ritz code). The Ritz fields are
evaluated at the FE's node angles, drum and both shoes stacked, and compared by the modal
assurance criterion MAC = |aᴴb|²/(aᴴa·bᴴb) (1: the same shape up to a complex factor), the
correlation NVH engineers compare measured and computed shapes by. The frequencies of the two
models agree to 0.3 % here (tests/test_ritz_vs_fe.py), so each Ritz mode is paired with the FE
mode nearest in frequency; the report's figures are fed exactly these fields.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl

from test_ritz_cli import FE_ONSETS, PIN, RITZ, SUPPORTS, ritz_text


RITZ_SUPPORTED = RITZ.replace("symmetric = 2, antisymmetric = 2", "symmetric = 8, antisymmetric = 8")


def _brake(tmp_path, extra=RITZ):
    from brakegen import params

    path = tmp_path / "ritz.toml"
    path.write_text(ritz_text(extra), encoding="utf-8")
    return params.load(path)


def _vectors(brake, sys, fm):
    """(Ritz coordinates → stacked field at the FE nodes, FE coordinates → stacked nodal u, v)."""
    from brakegen import ritz_fields

    def ritz(x):
        out = list(ritz_fields.drum(brake, sys.layout, x, fm.node_angles["drum"]))
        for name in ("leading", "trailing"):
            psi = fm.node_angles[name] - getattr(brake, name).mid
            out += list(ritz_fields.shoe(brake, sys.layout, name, x, psi))
        return np.concatenate(out)

    def fe(q):
        full = fm.T @ q
        out = []
        for name in ("drum", "leading", "trailing"):
            seg = full[fm.slices[name]]
            out += [seg[0::3], seg[1::3]]  # node DOFs (u, v, β)
        return np.concatenate(out)

    return ritz, fe


def mac(a, b) -> float:
    return float(abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


@pytest.mark.parametrize("supported", [False, True], ids=["free", "supported"])
def test_natural_mode_shapes_are_the_fe_shapes(tmp_path, supported):
    """Every μ = 0 mode below 9 kHz (17 of them free; the drum's orders, the shoes' rigid and
    flexural motion): MAC ≥ 0.9999 with the FE mode of nearest frequency (measured ≥ 0.99996);
    with the shoes pinned on a basis converged for supports (8 flexural modes per family:
    2 leave a mode 0.36 % off), likewise.
    A sign slip in one shoe's rigid shapes, a shoe placed at its start instead of its arc
    middle, or the drum's v without its 1/S would each fail it."""
    from brakegen import ritz_analysis as ra
    from brakegen.reference import fe

    brake = _brake(tmp_path, RITZ_SUPPORTED + SUPPORTS if supported else RITZ)
    sys = ra.system(brake)
    fm = fe.model(brake, friction_at=brake.model.ritz.friction_at,
                  supports={"leading": PIN, "trailing": PIN} if supported else None)
    ritz, nodal = _vectors(brake, sys, fm)
    lam, V = sl.eigh(sys.K0, sys.M)
    lam_fe, V_fe = sl.eigh(fm.K0, fm.M)
    f, f_fe = (np.sqrt(np.clip(x, 0, None)) / (2 * np.pi) for x in (lam, lam_fe))
    checked, worst = 0, 1.0
    for k in np.flatnonzero((f > 1.0) & (f < 9000.0)):
        j = int(np.argmin(np.abs(f_fe - f[k])))
        assert abs(f_fe[j] / f[k] - 1) < 3e-3, (f[k], f_fe[j])
        worst = min(worst, mac(ritz(V[:, k]), nodal(V_fe[:, j])))
        checked += 1
    print(f"worst MAC {worst:.6f} of {checked} modes")
    assert worst >= 0.9999
    assert checked >= 15


def test_growing_mode_of_each_onset_is_the_fes_and_is_what_the_report_draws(tmp_path, monkeypatch):
    """The report draws each onset's growing mode just past it (report_ritz.onset_mode) from
    :func:`brakegen.ritz_fields.shape_rows`: the complex shape it is given (real and imaginary
    rows, drum and shoes, as passed to the plot) has MAC ≥ 0.999 with the FE's growing mode at
    the same μ (its own complex eigenvector, the growing one nearest the onset's frequency) —
    for each of the four onsets (measured ≥ 0.99996)."""
    from brakegen import plots, ritz_analysis as ra, ritz_fields, report_ritz
    from brakegen.reference import fe
    from brakegen.stability import complex_modes

    brake = _brake(tmp_path)
    sys = ra.system(brake)
    onsets = ra.onsets(brake, mu_max=1.5, sys=sys)
    assert [o.mu_c for o in onsets] == pytest.approx(FE_ONSETS, rel=2e-3)
    drawn = []
    monkeypatch.setattr(plots, "mode_shape_pair", lambda path, **kw: (drawn.append(kw), path)[1])
    md, figures = report_ritz._onset_shapes(brake, sys, onsets, tmp_path)
    assert [p.name for p in figures] == [f"onset_mode_{k}.png" for k in range(1, 5)] and len(drawn) == 4
    assert all(f"![onset {k}: " in "\n".join(md) for k in range(1, 5))
    fm = fe.model(brake, friction_at=brake.model.ritz.friction_at)
    ritz, nodal = _vectors(brake, sys, fm)
    node_phi = np.round(np.degrees(fm.node_angles["drum"]) * 2).astype(int)  # 3° nodes on the 0.5° grid
    n_drum = len(fm.node_angles["drum"])
    for o, kw in zip(onsets, drawn):
        mu = (1 + report_ritz.SHAPE_PAST) * o.mu_c
        cm = complex_modes(fm.M, fm.K0 + mu * fm.K1, None)
        near = np.where((cm.sigma > 0) & (np.abs(cm.frequency_hz / o.frequency_hz - 1) < 0.01), cm.sigma, -np.inf)
        j = int(np.argmax(near))
        want = nodal(cm.shapes[:, j])
        ring, shoes = kw["drum"], kw["shoes"]
        assert kw["frequency_hz"] == pytest.approx(cm.frequency_hz[j], rel=2e-3)
        # the drum's drawn points at the FE's nodes (the shoes' FE nodes are not on the drawn
        # grid: each shoe is compared through the fields of the drawn mode's coordinates)
        assert np.allclose(np.degrees(ring["phi"][node_phi]) % 360, np.degrees(fm.node_angles["drum"]) % 360)
        u = ring["u"][0, node_phi] + 1j * ring["u"][1, node_phi]
        v = ring["v"][0, node_phi] + 1j * ring["v"][1, node_phi]
        assert mac(np.concatenate([u, v]), want[:2 * n_drum]) >= 0.999, o
        x = report_ritz.onset_mode(brake, sys, o)[2]
        for shoe, name in zip(shoes, ("leading", "trailing")):
            assert shoe["name"] == name and shoe["radius"] == getattr(brake, name).radius
            su, sv = ritz_fields.shoe(brake, sys.layout, name, x, shoe["phi"] - getattr(brake, name).mid)
            np.testing.assert_allclose(shoe["u"], [su.real, su.imag], atol=1e-12 * np.abs(su).max())
            np.testing.assert_allclose(shoe["v"], [sv.real, sv.imag], atol=1e-12 * np.abs(sv).max())
        # and the whole Ritz shape, drum and shoes at the FE's nodes
        assert mac(ritz(x), want) >= 0.999, o
