"""The Ritz System from the generated block kernels (brakegen.ritz_assembly) against references.

References: the Gauss–Legendre assembler of the definitions (brakegen.ritz_quadrature, the
reference of record) on the reference brake and on a brake with unequal shoes — free and
supported shoes, extensible and inextensible drum, both shoe fields, surface and neutral-axis
friction, and partial layouts (no order 0 or 1, drum only, shoes only); today's paper kernels ``matrices_<field>_<family>`` (brakegen_kernels) for the paper
layout; the layout's own permutation (a layout listing the shoes the other way round must give
the same matrices, rows and columns permuted — a literal index would break it); N single
assemblies for the batched form.
"""

from __future__ import annotations

import numpy as np
import pytest

from brakegen import assembly, params
from brakegen import ritz_assembly as ra
from brakegen import ritz_quadrature as rq
from brakegen.errors import InputError
from brakegen.layout import DofLayout

MATRICES = ("M", "K", "K_sup", "A", "B")
PIN = {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}}
SUPPORTS = {"leading": PIN, "trailing": {"end": {"radial": 3e8, "tangential": 2e8}}}


def _unequal():
    b = params.reference("paper")
    b = b.with_value("leading.start", 10.0).with_value("leading.arc", 120.0)
    b = b.with_value("trailing.start", 195.0).with_value("trailing.arc", 105.0)
    return b.with_value("trailing.inertia", 2.9e-8).with_value("trailing.radius", 0.0862)


BRAKES = {"reference": params.reference("paper"), "unequal": _unequal()}


def _assert_close(new, ref, tol, what):
    for m in MATRICES:
        a, b = getattr(new, m), getattr(ref, m)
        scale = np.abs(b).max()
        if scale == 0.0:
            assert not np.abs(a).max(), (what, m)
            continue
        err = np.abs(a - b).max() / scale
        assert err <= tol, f"{what}: {m} differs by {err:.2e} of its largest entry"


@pytest.mark.parametrize("brake", list(BRAKES))
@pytest.mark.parametrize("drum", ["extensible", "inextensible"])
@pytest.mark.parametrize("shoe_field", ["radial", "paper"])
def test_equals_quadrature(brake, drum, shoe_field):
    """≤ 1e-12 of each matrix's largest entry: the converged basis (drum orders 0…12, 6 modes
    per family + rigid per shoe, 77 coordinates extensible), free and supported, both friction
    radii."""
    b = BRAKES[brake]
    layout = DofLayout.ritz(drum_orders=range(0, 13), drum=drum, shoe_field=shoe_field,
                            shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True})
    for supports in (None, SUPPORTS):
        for friction_at in ("surface", "neutral"):
            ref = rq.assemble(b, layout, friction_at=friction_at, supports=supports)
            new = ra.assemble(b, layout, friction_at=friction_at, supports=supports)
            assert new.layout == layout and new.L == b.lining.stiffness and new.C is None
            _assert_close(new, ref, 1e-12, (brake, drum, shoe_field, supports is not None, friction_at))
            if supports is None:
                assert not new.K_sup.any()
            else:
                assert new.K_sup.any()


@pytest.mark.parametrize("kw", [
    dict(drum_orders=range(3, 6), shoe_modes={"symmetric": 1, "antisymmetric": 0, "rigid": False}),
    dict(drum_orders=[2, 7], drum="inextensible", shoe_modes={"symmetric": 0, "antisymmetric": 2, "rigid": True}),
    dict(drum_orders=range(0, 4), shoe_modes={"symmetric": 0, "antisymmetric": 0, "rigid": False}),
    dict(drum_orders=[], shoe_modes={"symmetric": 2, "antisymmetric": 1, "rigid": True}),
], ids=["orders-3-5", "orders-2-7-inextensible", "drum-only", "shoes-only"])
def test_partial_layouts_equal_quadrature(kw):
    """Layouts the factored drum terms must not assume away — no order 0 or 1, gaps in the
    orders, no shoe coordinate, no drum coordinate — = the quadrature to 1e-12, supported."""
    b = BRAKES["unequal"]
    layout = DofLayout.ritz(**kw)
    _assert_close(ra.assemble(b, layout, supports=SUPPORTS), rq.assemble(b, layout, supports=SUPPORTS), 1e-12, kw)


@pytest.mark.parametrize("field", ["radial", "paper"])
@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
def test_paper_layout_equals_todays_kernels(field, family):
    """One inextensible order, one flexural mode per shoe, neutral-axis friction: the 4×4 paper
    model of brakegen_kernels to ≤ 1e-13 relative, S = 2…5 (both fields and families)."""
    brake = params.reference("paper").with_value("model.field", field).with_value("model.family", family)
    for S in range(2, 6):
        old = assembly.assemble(brake, orders=[S])[0]
        new = ra.assemble(brake, DofLayout.paper(S, family=family, shoe_field=field), friction_at="neutral")
        for m in "MKAB":
            a, b = getattr(new, m), getattr(old, m)
            assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max(), (field, family, S, m)
        assert not new.K_sup.any()


def test_swapping_the_shoes_in_the_layout_permutes_the_matrices():
    """The unequal-shoe brake on a layout with leading first and on one with trailing first (and
    on a random reordering of it): the same system, rows and columns permuted as the layouts say."""
    b = BRAKES["unequal"]
    modes = {"symmetric": 2, "antisymmetric": 2, "rigid": True}
    first = DofLayout.ritz(drum_orders=range(0, 6), shoe_modes=modes, shoes=("trailing", "leading"))
    second = DofLayout.ritz(drum_orders=range(0, 6), shoe_modes=modes, shoes=("leading", "trailing"))
    shuffled = first.reordered(np.random.default_rng(3).permutation(first.size))
    a = ra.assemble(b, first, supports=SUPPORTS)
    for other in (second, shuffled):
        p = first.permutation_to(other)
        assert (p != np.arange(first.size)).any()
        o = ra.assemble(b, other, supports=SUPPORTS)
        for m in MATRICES:
            np.testing.assert_allclose(getattr(o, m), getattr(a, m)[np.ix_(p, p)], rtol=0,
                                       atol=1e-14 * np.abs(getattr(a, m)).max(), err_msg=m)
    # and it is not symmetric under swapping the shoes' labels: the shoes differ
    swapped = ra.assemble(b, first.shoes_swapped(), supports=SUPPORTS)
    assert np.abs(swapped.M - a.M).max() > 1e-3 * np.abs(a.M).max()


def test_batched_equals_single_assemblies():
    """N = 5 designs that differ in arcs, stiffnesses, radii and the lining: the batched System
    is the 5 single ones (L per design too); the first also equals the quadrature."""
    ref = params.reference("paper")
    brakes = [ref,
              ref.with_value("leading.arc", 110.0).with_value("trailing.arc", 140.0).with_value("trailing.start", 190.0),
              ref.with_value("drum.E", 1.5e11).with_value("lining.E", 6e8),
              ref.with_value("shoe.inertia", 4e-8).with_value("lining.contact_radius", 0.125),
              _unequal()]
    layout = DofLayout.ritz(drum_orders=range(0, 8), shoe_modes={"symmetric": 3, "antisymmetric": 3, "rigid": True})
    batch = ra.assemble_batch(brakes, layout, supports=SUPPORTS)
    assert batch.M.shape == (5, layout.size, layout.size) and batch.L.shape == (5,)
    for k, b in enumerate(brakes):
        one = ra.assemble(b, layout, supports=SUPPORTS)
        for m in MATRICES:
            np.testing.assert_allclose(getattr(batch, m)[k], getattr(one, m), rtol=0,
                                       atol=1e-14 * np.abs(getattr(one, m)).max(), err_msg=(k, m))
        assert batch.L[k] == b.lining.stiffness
    _assert_close(ra.assemble(brakes[1], layout, supports=SUPPORTS),
                  rq.assemble(brakes[1], layout, supports=SUPPORTS), 1e-12, "design 1")
    # Designs built from arrays give the same
    d = ra.Designs.from_brakes(brakes)
    again = ra.assemble_batch(d, layout, supports=SUPPORTS)
    np.testing.assert_array_equal(again.B, batch.B)


def test_no_design_gives_empty_matrices():
    """A batch of 0 designs (an empty chunk) is (0, n, n) matrices, not a reshape error."""
    layout = DofLayout.ritz(drum_orders=range(0, 4), shoe_modes={"symmetric": 1, "antisymmetric": 1, "rigid": True})
    d = ra.Designs.from_brakes([params.reference("paper")])
    empty = ra.Designs({k: v[:0] for k, v in d.values.items()}, d.method)
    s = ra.assemble_batch(empty, layout, supports=SUPPORTS, backend="numpy")
    for m in MATRICES:
        assert getattr(s, m).shape == (0, layout.size, layout.size), m
    assert s.L.shape == (0,)


def test_designs_from_arrays_vary_one_parameter():
    """Designs.replace: the lining stiffness scales nothing but L; the drum modulus changes K."""
    layout = DofLayout.ritz(drum_orders=range(0, 4), shoe_modes={"symmetric": 1, "antisymmetric": 1, "rigid": True})
    d = ra.Designs.from_brakes([params.reference("paper")] * 3)
    d = d.replace(lining__stiffness=[1e8, 2e8, 3e8], drum__E=[1e11, 1.5e11, 2e11])
    s = ra.assemble_batch(d, layout)
    np.testing.assert_array_equal(s.L, [1e8, 2e8, 3e8])
    np.testing.assert_array_equal(s.A[0], s.A[2])
    b = params.reference("paper").with_value("drum.E", 1.5e11)
    _assert_close(ra.assemble(b, layout), rq.assemble(b, layout), 1e-12, "drum.E")
    np.testing.assert_allclose(s.K[1], ra.assemble(b, layout).K, rtol=0, atol=1e-14 * np.abs(s.K[1]).max())


def test_bad_input():
    layout = DofLayout.paper(2)
    with pytest.raises(InputError, match="friction_at 'rim'"):
        ra.assemble(params.reference("paper"), layout, friction_at="rim")
    with pytest.raises(InputError, match="supports.leading.start.radial"):
        ra.assemble(params.reference("paper"), layout, supports={"leading": {"start": {"radial": -1.0}}})
    with pytest.raises(InputError, match="missing keys"):
        ra.Designs({"drum.E": [1.0]})
    good = ra.Designs.from_brakes([params.reference("paper")])
    with pytest.raises(InputError, match="drum.E = -1.0 must be > 0"):
        good.replace(drum__E=-1.0)
    with pytest.raises(InputError, match="one length N"):
        ra.Designs.from_brakes([params.reference("paper")]).replace(drum__E=[1.0, 2.0])
