"""The assembled derivative matrices of :func:`brakegen.ritz_tangents.tangents` (generated
derivative kernels, implicit λ derivatives, product rules) against an independent reference:
Richardson central differences of the Gauss–Legendre QUADRATURE assembler
:func:`brakegen.ritz_quadrature.assemble` — which integrates the definitions and solves the
characteristic equation itself, sharing no kernel with the path under test — on brakes changed
through ``Brake.with_value`` (file keys) or changed support springs.

Variants: extensible and inextensible drum, radial and paper shoe field, friction at the
surface and at the neutral axes, small bases (drum orders 0 … 3, two modes per family).
"""

from __future__ import annotations

import numpy as np
import pytest

from brakegen import params, ritz_quadrature
from brakegen.layout import DofLayout
from brakegen.ritz_assembly import Designs
from brakegen.ritz_tangents import SUPPORT_KEYS, tangents
from brakegen.sensitivity import ritz
from test_sensitivity_ritz import _explicit_drum_and_own_shoes, small

MATRICES = ("M", "K", "K_sup", "A", "B")


def _quadrature(brake, layout, friction_at, supports):
    s = ritz_quadrature.assemble(brake, layout, friction_at=friction_at, supports=supports)
    return {m: getattr(s, m) for m in MATRICES}


def _richardson(f, h):
    """(4·D(h/2) − D(h))/3 of the central differences D of f (a dict of matrices) at step h."""
    def central(step):
        plus, minus = f(step), f(-step)
        return {m: (plus[m] - minus[m]) / (2.0 * step) for m in MATRICES}

    d1, d2 = central(h), central(h / 2.0)
    return {m: (4.0 * d2[m] - d1[m]) / 3.0 for m in MATRICES}


def _assert_close(got, want, what, values=None, p=1.0):
    """≤ 1e-7 of the largest entry; a derivative below 1e-9 of the matrix's largest entry per
    relative change of the parameter (|dX|·|p| ≤ 1e-9·max|X|) counts as zero and must be so in both."""
    for m in MATRICES:
        scale = max(np.abs(want[m]).max(), np.abs(got[m]).max())
        if values is not None and scale * abs(p) <= 1e-9 * np.abs(values[m]).max():
            continue  # zero on both sides, to 1e-9 of the matrix
        if scale == 0.0:
            continue
        err = np.abs(got[m] - want[m]).max() / scale
        assert err <= 1e-7, (what, m, err)


@pytest.mark.parametrize("drum, field, friction_at", [
    ("extensible", "radial", "surface"),
    ("inextensible", "paper", "neutral"),
])
def test_file_key_directions_match_richardson_differences_of_the_quadrature_assembler(drum, field, friction_at):
    """dM, dK, dK_sup, dA, dB along the design direction of every key (explicit drum, per-shoe
    E, both shoes' start and arc, the contact radius) within 1e-7 of the largest entry."""
    _, text = small(3, 2)
    brake = params.loads(_explicit_drum_and_own_shoes(text).replace('drum           = "extensible"',
                                                                     f'drum           = "{drum}"'))
    r = brake.model.ritz
    layout = DofLayout.ritz(drum_orders=r.drum_orders, drum=drum, shoe_modes=r.shoe_modes, shoe_field=field)
    supports = r.supports_dict or None
    keys = ["drum.E", "drum.rho", "drum.radius", "drum.area", "drum.inertia", "leading.E", "trailing.rho",
            "leading.area", "trailing.inertia", "leading.radius", "trailing.radius", "leading.start",
            "trailing.arc", "leading.arc", "lining.contact_radius"]
    dirs = {}
    for m, key in enumerate(keys):
        for dkey, coef in ritz.design_direction(brake, key)[0].items():
            dirs.setdefault(dkey, np.zeros(len(keys)))[m] += coef
    got = tangents(Designs.from_brakes([brake]), layout, dirs, friction_at=friction_at, supports=supports)
    values = _quadrature(brake, layout, friction_at, supports)
    for m, key in enumerate(keys):
        p = float(brake.value(key))
        h = 1e-3 * abs(p) if p else 0.05
        want = _richardson(lambda t: _quadrature(brake.with_value(key, p + t), layout, friction_at, supports), h)
        _assert_close({name: got[name][m] for name in MATRICES}, want, key, values, p if p else 1.0)


def test_support_spring_directions_match_differences_and_are_linear():
    """d K_sup / d k of every support spring (start and end, radial and tangential, both shoes —
    free ends included): the quadrature assembler's K_sup is linear in k, so one difference is
    exact up to round-off; nothing else moves."""
    brake, _ = small(2, 2)
    r = brake.model.ritz
    layout = DofLayout.ritz(drum_orders=r.drum_orders, drum=r.drum, shoe_modes=r.shoe_modes)
    base = {s: {e: dict(r.supports_dict.get(s, {}).get(e, {})) for e in ("start", "end")} for s in ("leading", "trailing")}

    dirs = {k: np.eye(len(SUPPORT_KEYS))[m] for m, k in enumerate(SUPPORT_KEYS)}
    got = tangents(Designs.from_brakes([brake]), layout, dirs, friction_at=r.friction_at, supports=base)
    for m, key in enumerate(SUPPORT_KEYS):
        _, shoe, end, comp = key.split(".")

        def changed(t):
            s = {a: {b: dict(c) for b, c in v.items()} for a, v in base.items()}
            s[shoe][end][comp] = s[shoe][end].get(comp, 0.0) + t
            return _quadrature(brake, layout, r.friction_at, s)

        h = 1e6
        plus, minus = changed(h), changed(-h) if base[shoe][end].get(comp, 0.0) >= h else None
        ref = changed(0.0)
        want = {name: (plus[name] - (minus[name] if minus else ref[name])) / (2 * h if minus else h) for name in MATRICES}
        _assert_close({name: got[name][m] for name in MATRICES}, want, key)
        assert not any(np.any(got[name][m]) for name in ("M", "K", "A", "B")), key
