"""The assembler's back ends and plans (brakegen.ritz_assembly, brakegen.block_library).

References: the Gauss–Legendre assembler of the definitions (brakegen.ritz_quadrature) for the
compiled kernels' matrices and for plans reused across designs; the NumPy kernels for the
compiled ones (≤ 1e-13 of each matrix's largest entry: the two round alike); LAPACK's
``eigh`` of the 2×2 ring problem (brakegen.ritz_quadrature.drum_amplitudes) for the closed-form
drum modes; a permuted layout's own permutation for layouts whose blocks are not consecutive
(the fancy-index paths of the scatter). The library is built here, from the generated source,
with the flags of ``make blocks`` (checked to be the Makefile's).
"""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

from brakegen import block_library, params
from brakegen import ritz_assembly as ra
from brakegen import ritz_quadrature as rq
from brakegen.errors import InputError
from brakegen.layout import DofLayout
from conftest import ROOT, worst_relative

MATRICES = ("M", "K", "K_sup", "A", "B")
SUPPORTS = {"leading": {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}},
            "trailing": {"end": {"radial": 3e8, "tangential": 2e8}}}
CC = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="needs a C compiler")


def _reference_layout(**kw):
    return DofLayout.ritz(drum_orders=range(0, 13), shoe_modes={"symmetric": 6, "antisymmetric": 6, "rigid": True},
                          **kw)


def _unequal():
    b = params.reference("paper")
    b = b.with_value("leading.start", 10.0).with_value("leading.arc", 120.0)
    b = b.with_value("trailing.start", 195.0).with_value("trailing.arc", 105.0)
    return b.with_value("trailing.inertia", 2.9e-8).with_value("trailing.radius", 0.0862)


def _worst(new, ref) -> float:
    return worst_relative([getattr(new, m) for m in MATRICES], [getattr(ref, m) for m in MATRICES])


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The compiled block kernels, built from the generated source with block_library.FLAGS."""
    if CC is None:
        pytest.skip("needs a C compiler")
    return block_library.build(tmp_path_factory.mktemp("blocks") / "brakegen_blocks.so", CC)


@pytest.fixture
def compiled(built, monkeypatch):
    """The built library as the one ``backend="c"`` and "auto" use."""
    monkeypatch.setenv(block_library.LIBRARY_ENV, str(built))
    block_library._state.clear()
    yield built
    block_library._state.clear()


def test_makefile_builds_with_the_same_flags():
    recipe = (ROOT / "Makefile").read_text()
    assert " ".join(block_library.FLAGS) in recipe


@needs_cc
@pytest.mark.parametrize("drum", ["extensible", "inextensible"])
@pytest.mark.parametrize("shoe_field", ["radial", "paper"])
def test_compiled_equals_numpy_and_quadrature(compiled, drum, shoe_field):
    """The 77-coordinate reference basis, supported, both friction radii: compiled = NumPy to
    1e-13 and = the quadrature to 1e-12 of each matrix's largest entry; one design and a batch
    of 4 designs with their own arcs and stiffnesses."""
    layout = _reference_layout(drum=drum, shoe_field=shoe_field)
    brakes = [params.reference("paper"), _unequal(),
              params.reference("paper").with_value("leading.arc", 110.0).with_value("drum.E", 1.5e11),
              _unequal().with_value("lining.contact_radius", 0.125)]
    for friction_at in ("surface", "neutral"):
        kw = dict(friction_at=friction_at, supports=SUPPORTS)
        c = ra.assemble(brakes[1], layout, backend="c", **kw)
        assert _worst(c, ra.assemble(brakes[1], layout, backend="numpy", **kw)) <= 1e-13
        assert _worst(c, rq.assemble(brakes[1], layout, **kw)) <= 1e-12
        batch_c = ra.assemble_batch(brakes, layout, backend="c", **kw)
        batch_np = ra.assemble_batch(brakes, layout, backend="numpy", **kw)
        assert _worst(batch_c, batch_np) <= 1e-13
        assert _worst(ra.assemble(brakes[3], layout, backend="c", **kw), rq.assemble(brakes[3], layout, **kw)) <= 1e-12


@needs_cc
def test_auto_uses_the_library_and_falls_back_to_numpy(compiled, monkeypatch):
    layout = DofLayout.ritz(drum_orders=range(0, 4), shoe_modes={"symmetric": 2, "antisymmetric": 1, "rigid": True})
    b = params.reference("paper")
    assert ra._library("auto") is not None
    auto = ra.assemble(b, layout)
    np.testing.assert_array_equal(auto.A, ra.assemble(b, layout, backend="c").A)
    monkeypatch.setenv(block_library.LIBRARY_ENV, "")  # turned off: auto is NumPy, "c" an error
    assert ra._library("auto") is None
    np.testing.assert_array_equal(ra.assemble(b, layout).A, ra.assemble(b, layout, backend="numpy").A)
    with pytest.raises(InputError, match="backend 'c': the compiled block kernels are not available"):
        ra.assemble(b, layout, backend="c")
    with pytest.raises(InputError, match="backend 'fortran' is not allowed; allowed: auto, numpy, c"):
        ra.assemble(b, layout, backend="fortran")


@needs_cc
def test_a_library_with_other_numbers_or_kernels_is_refused(built, tmp_path, monkeypatch, capsys):
    """Built with tanh perturbed by 1e-9 (a kernel whose numbers differ), or with the ABI
    function alone (a build of another catalog), or writable by others (the file, or its
    folder): not loaded (one notice), "auto" assembles with NumPy, "c" is an error."""
    src = block_library.source()
    wrong = tmp_path / "wrong.c"
    wrong.write_text("#include <math.h>\n#define tanh(x) ((1.0 + 1e-9) * tanh(x))\n"
                     f'#include "{src}"\n')
    stale = tmp_path / "stale.c"
    stale.write_text("int brakegen_blocks_abi_version(void) { return 1; }\n")
    libs = {}
    for name, source in (("wrong", wrong), ("stale", stale)):
        libs[name] = tmp_path / f"{name}.so"
        subprocess.run([CC, "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", f"-I{src.parent}",
                        str(source), "-o", str(libs[name]), "-lm"], check=True)
    shared = tmp_path / "shared.so"
    shutil.copy(built, shared)
    os.chmod(shared, 0o666)
    open_folder = tmp_path / "open"
    open_folder.mkdir()
    in_open = open_folder / "brakegen_blocks.so"
    shutil.copy(built, in_open)
    os.chmod(open_folder, 0o777)
    layout = DofLayout.ritz(drum_orders=range(0, 3), shoe_modes={"symmetric": 1, "antisymmetric": 1, "rigid": True})
    b = params.reference("paper")
    want = ra.assemble(b, layout, backend="numpy")
    for path, why in ((libs["wrong"], "differs from the NumPy kernel"), (libs["stale"], "built from an older catalog"),
                      (shared, "writable by others"), (in_open, "writable by others")):
        monkeypatch.setenv(block_library.LIBRARY_ENV, str(path))
        block_library._state.clear()
        capsys.readouterr()
        got = ra.assemble(b, layout)
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and why in err[0] and str(path) in err[0], err
        assert _worst(got, want) == 0.0
        ra.assemble(b, layout)
        assert not capsys.readouterr().err  # once per process
        with pytest.raises(InputError, match="failed its checks"):
            ra.assemble(b, layout, backend="c")
    block_library._state.clear()


@pytest.mark.parametrize("backend", ["numpy", pytest.param("c", marks=needs_cc)])
def test_a_plan_serves_every_design_and_permuted_layouts(backend, request):
    """One layout object for brakes A, B, A (the plan is cached per layout: no design's values
    may stay in it): each = the quadrature; a layout with the components interleaved (no block
    of consecutive coordinates: the fancy-index scatter) = the reference layout permuted."""
    if backend == "c":
        request.getfixturevalue("compiled")
    layout = DofLayout.ritz(drum_orders=range(0, 7), shoe_modes={"symmetric": 3, "antisymmetric": 2, "rigid": True})
    a, b = params.reference("paper"), _unequal()
    first = ra.assemble(a, layout, backend=backend, supports=SUPPORTS)
    other = ra.assemble(b, layout, backend=backend, supports=SUPPORTS)
    again = ra.assemble(a, layout, backend=backend, supports=SUPPORTS)
    for m in MATRICES:
        np.testing.assert_array_equal(getattr(again, m), getattr(first, m))
    assert _worst(first, rq.assemble(a, layout, supports=SUPPORTS)) <= 1e-12
    assert _worst(other, rq.assemble(b, layout, supports=SUPPORTS)) <= 1e-12
    order = np.random.default_rng(5).permutation(layout.size)
    shuffled = layout.reordered(order)
    p = layout.permutation_to(shuffled)
    assert all(isinstance(k, np.ndarray) for k in ra._plan(shuffled).factored.dd)  # not consecutive
    mixed = ra.assemble(b, shuffled, backend=backend, supports=SUPPORTS)
    for m in MATRICES:
        ref = getattr(other, m)
        np.testing.assert_allclose(getattr(mixed, m), ref[np.ix_(p, p)], rtol=0, atol=1e-14 * np.abs(ref).max())
    batch = ra.assemble_batch([a, b], shuffled, backend=backend, supports=SUPPORTS)
    for m in MATRICES:
        np.testing.assert_allclose(getattr(batch, m)[1], getattr(mixed, m), rtol=0,
                                   atol=1e-14 * np.abs(getattr(mixed, m)).max())


def test_closed_form_drum_modes_equal_lapack():
    """(X, Y) of every ring coordinate, orders 1…15, for rings from thin to thick (membrane
    against bending stiffness over 8 decades: both branches of the closed form, and both
    orders of the two eigenvalues' components) = LAPACK's 2×2 eigenvectors of
    ritz_quadrature.drum_amplitudes, same scaling and sign, to 1e-14."""
    from types import SimpleNamespace

    layout = DofLayout.ritz(drum_orders=range(0, 16), shoe_modes={"symmetric": 0, "antisymmetric": 0,
                                                                  "rigid": False})
    rng = np.random.default_rng(11)
    area, inertia = 10 ** rng.uniform(-5, -2, 16), 10 ** rng.uniform(-11, -5, 16)
    designs = ra.Designs.from_brakes([params.reference("paper")] * 16).replace(drum__area=area, drum__inertia=inertia)
    idx = layout.indices(component="drum")
    X, Y = ra.drum_amplitudes(designs, layout, idx)
    branches = set()
    for k in range(16):
        ring = SimpleNamespace(E=designs["drum.E"][k], area=area[k], inertia=inertia[k],
                               radius=designs["drum.radius"][k])
        for r, i in enumerate(idx):
            dof = layout[int(i)]
            x, y = rq.drum_amplitudes(SimpleNamespace(drum=ring), dof, "extensible")
            assert abs(X[r, k] - x) <= 1e-14 and abs(Y[r, k] - y) <= 1e-14, (k, dof, X[r, k], x, Y[r, k], y)
            if dof.order > 1:
                branches.add(ring.inertia * dof.order**2 >= ring.area * ring.radius**2)  # sign of t
    assert branches == {True, False}


def test_designs_changed_after_from_brakes_assemble_what_they_hold():
    """Designs.from_brakes keeps its values as one array for the value table; a value changed in
    place, replaced in the mapping, or changed after a pickle round trip is still what is
    assembled (= the quadrature of the brake with that value)."""
    import pickle

    layout = DofLayout.ritz(drum_orders=range(0, 4), shoe_modes={"symmetric": 1, "antisymmetric": 1, "rigid": True})
    b = params.reference("paper")
    want = rq.assemble(b.with_value("drum.E", 1.5 * b.drum.E), layout)
    in_place = ra.Designs.from_brakes([b])
    in_place.values["drum.E"][0] *= 1.5
    replaced = ra.Designs.from_brakes([b])
    replaced.values["drum.E"] = np.array([1.5 * b.drum.E])
    pickled = pickle.loads(pickle.dumps(ra.Designs.from_brakes([b])))
    pickled.values["drum.E"][0] *= 1.5
    for designs in (in_place, replaced, pickled):
        got = ra.assemble_batch(designs, layout, backend="numpy")
        assert _worst(SimpleSystem(got), want) <= 1e-12


class SimpleSystem:
    """The first design of a batched System, as an unbatched one for _worst."""

    def __init__(self, batch):
        for m in MATRICES:
            setattr(self, m, getattr(batch, m)[0])
