"""The compiled fused assembly (brakegen.ritz_assembly's plan program, run by the C plan executor
src/brakegen/_c/plan_executor.c through brakegen.block_library).

References: the Gauss–Legendre assembler of the definitions (brakegen.ritz_quadrature) and the
NumPy assembler (backend="numpy": the generated NumPy kernels and NumPy products and scatter),
both to ≤ 1e-14 of each matrix's largest entry; the kernel-by-kernel compiled path
(``fused=False``) for a library without the executor; the same arithmetic in Python for the
executor's load-time check (a perturbed executor must be refused). The library is built here in
a temporary folder with block_library.FLAGS (skipped without a C compiler).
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
from brakegen.layout import DofLayout
from conftest import worst_relative

MATRICES = ra.MATRICES
SUPPORTS = {"leading": {"start": {"radial": 1e9, "tangential": 1e9}, "end": {"tangential": 1e8}},
            "trailing": {"end": {"radial": 3e8, "tangential": 2e8}}}
CC = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="needs a C compiler")
TOL = 1e-14


def _unequal():
    b = params.reference("paper")
    b = b.with_value("leading.start", 10.0).with_value("leading.arc", 120.0)
    b = b.with_value("trailing.start", 195.0).with_value("trailing.arc", 105.0)
    return b.with_value("trailing.inertia", 2.9e-8).with_value("trailing.radius", 0.0862)


BRAKES = [params.reference("paper"), _unequal(),
          params.reference("paper").with_value("leading.arc", 110.0).with_value("drum.E", 1.5e11),
          _unequal().with_value("lining.contact_radius", 0.125)]


_worst = worst_relative


def _mats(system):
    return tuple(getattr(system, m) for m in MATRICES)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return block_library.build(tmp_path_factory.mktemp("fused") / "brakegen_blocks.so", CC)


@pytest.fixture
def compiled(built, monkeypatch):
    monkeypatch.setenv(block_library.LIBRARY_ENV, str(built))
    block_library._state.clear()
    lib = block_library.library()
    assert lib is not None and lib.executor is not None
    yield lib
    block_library._state.clear()


def _layouts():
    modes = {"symmetric": 6, "antisymmetric": 6, "rigid": True}
    small = {"symmetric": 3, "antisymmetric": 2, "rigid": True}
    reference = DofLayout.ritz(drum_orders=range(0, 13), shoe_modes=modes)
    seven = DofLayout.ritz(drum_orders=range(0, 7), shoe_modes=small)
    return {
        "reference 77, extensible": reference,
        "inextensible, paper shoe field": DofLayout.ritz(drum_orders=range(0, 13), shoe_modes=modes,
                                                         drum="inextensible", shoe_field="paper"),
        "leading first": DofLayout.ritz(drum_orders=range(0, 7), shoe_modes=small, shoes=("leading", "trailing")),
        "permuted (no consecutive blocks)": seven.reordered(np.random.default_rng(5).permutation(seven.size)),
        "drum only": DofLayout.ritz(drum_orders=range(0, 5), shoe_modes={"symmetric": 0, "antisymmetric": 0,
                                                                         "rigid": False}),
        "shoes only": DofLayout(tuple(d for d in DofLayout.ritz(drum_orders=range(0, 3), shoe_modes=small)
                                      if d.component != "drum"), drum="extensible", shoe_field="radial"),
    }


LAYOUTS = _layouts()


#: The fused = quadrature bound per layout: 1e-14 of each matrix's largest entry, except on the
#: small bases, where the quadrature's own round-off (the same for the NumPy assembler: 1e-14 to
#: 3e-14 on A and B, measured, and it grows with more nodes) is larger than that; there the fused
#: matrices must be as close to the quadrature as the NumPy ones (within 1e-15) and ≤ 4e-14.
QUAD_TOL = {name: 1e-14 for name in LAYOUTS} | {"leading first": 4e-14, "permuted (no consecutive blocks)": 4e-14,
                                                "shoes only": 4e-14}


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_fused_equals_numpy_and_quadrature(compiled, name):
    """Each layout, free and supported shoes, friction at the surface and at the neutral axes:
    the fused matrices of one design and of a batch of 4 (their own arcs, radii, stiffnesses)
    = the NumPy assembler ≤ 1e-14 and = the quadrature of each design (:data:`QUAD_TOL`) of
    each matrix's largest entry; every entry written (finite: the outputs are np.empty)."""
    layout = LAYOUTS[name]
    for supports in (None, SUPPORTS):
        for friction_at in ("surface", "neutral"):
            kw = dict(friction_at=friction_at, supports=supports)
            one = _mats(ra.assemble(BRAKES[1], layout, backend="c", **kw))
            numpy = _mats(ra.assemble(BRAKES[1], layout, backend="numpy", **kw))
            quad = _mats(rq.assemble(BRAKES[1], layout, **kw))
            assert _worst(one, numpy) <= TOL
            assert _worst(one, quad) <= min(QUAD_TOL[name], max(TOL, _worst(numpy, quad) + 1e-15)), kw
            batch = _mats(ra.assemble_batch(BRAKES, layout, backend="c", **kw))
            assert all(np.isfinite(m).all() for m in batch)
            assert _worst(batch, _mats(ra.assemble_batch(BRAKES, layout, backend="numpy", **kw))) <= TOL
            if supports is not None and friction_at == "surface":
                for k, brake in enumerate(BRAKES):
                    want = _mats(rq.assemble(brake, layout, **kw))
                    assert _worst(tuple(m[k] for m in batch), want) <= QUAD_TOL[name], (k, name)


def test_fused_is_the_default_and_writes_each_design_whole(compiled):
    """"auto" takes the fused path; outputs dirty from an earlier, different assembly (the heap
    reuses them) do not leak into a new one: 3 designs assembled after 5 others = NumPy; streamed
    (non-temporal) and cached stores give the same bits."""
    layout = LAYOUTS["reference 77, extensible"]
    plan = ra._plan(layout)
    program = ra._program(layout, plan, ra._check_supports(SUPPORTS))
    auto = ra.assemble_batch(BRAKES[:3], layout, supports=SUPPORTS)
    assert auto.M.flags.c_contiguous  # the fused path's layout (NumPy's is designs-innermost)
    VT = np.ascontiguousarray(ra._values(ra.Designs.from_brakes(BRAKES[:3]), plan, "surface").T)
    for stream in (False, True):
        out = tuple(np.full((3, layout.size, layout.size), np.nan) for _ in MATRICES)
        compiled.run(program, VT, out, stream=stream)
        for got, want in zip(out, _mats(auto)):
            np.testing.assert_array_equal(got, want)
    want = ra.assemble_batch(BRAKES[:3], layout, supports=SUPPORTS, backend="numpy")
    ra.assemble_batch(BRAKES + [BRAKES[0]], layout, supports=SUPPORTS)
    assert _worst(_mats(ra.assemble_batch(BRAKES[:3], layout, supports=SUPPORTS)), _mats(want)) <= TOL


def test_kernel_by_kernel_path_and_a_library_without_the_executor(compiled, tmp_path, monkeypatch):
    """The compiled kernels without the executor (fused=False, and a library built from the
    generated source alone): the same matrices as the fused path to ≤ 1e-14."""
    layout = LAYOUTS["leading first"]
    fused = ra._assemble(ra.Designs.from_brakes(BRAKES), layout, "surface", SUPPORTS, "c")
    unfused = ra._assemble(ra.Designs.from_brakes(BRAKES), layout, "surface", SUPPORTS, "c", fused=False)
    assert _worst(fused, unfused) <= TOL
    src = block_library.source()
    kernels_only = tmp_path / "kernels_only.so"
    subprocess.run([CC, *block_library.FLAGS, f"-I{src.parent}", str(src), "-o", str(kernels_only), "-lm"],
                   check=True)
    monkeypatch.setenv(block_library.LIBRARY_ENV, str(kernels_only))
    block_library._state.clear()
    lib = block_library.library()
    assert lib is not None and lib.executor is None
    got = ra.assemble_batch(BRAKES, layout, supports=SUPPORTS, backend="c")
    assert not got.M.flags.c_contiguous  # (the NumPy scatter's layout: not the fused path)
    assert _worst(_mats(got), fused) <= TOL
    block_library._state.clear()


def test_an_executor_with_other_numbers_is_refused(tmp_path, monkeypatch, capsys):
    """The executor built with its outer products scaled by (1 + 1e-12): its load-time check
    (the same arithmetic in Python, to the bit) refuses the library — one notice, "auto"
    assembles with NumPy."""
    wrong = tmp_path / "wrong_executor.c"
    text = block_library.executor_source().read_text()
    assert "row[q] = (xa * xb[q]) * x[cp[q]];" in text
    wrong.write_text(text.replace("row[q] = (xa * xb[q]) * x[cp[q]];",
                                  "row[q] = (xa * xb[q]) * x[cp[q]] * (1.0 + 1e-12);"))
    src = block_library.source()
    lib = tmp_path / "wrong.so"
    subprocess.run([CC, *block_library.FLAGS, f"-I{src.parent}", str(src), str(wrong), "-o", str(lib), "-lm"],
                   check=True)
    monkeypatch.setenv(block_library.LIBRARY_ENV, str(lib))
    block_library._state.clear()
    capsys.readouterr()
    layout = LAYOUTS["drum only"]
    got = ra.assemble(BRAKES[0], layout)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plan executor" in err[0] and str(lib) in err[0], err
    assert _worst(_mats(got), _mats(ra.assemble(BRAKES[0], layout, backend="numpy"))) == 0.0
    block_library._state.clear()


def test_damped_system_from_fused_matrices(compiled):
    """C (ritz_analysis.with_damping: modal damping per component from M and K + K_sup, after the
    assembly — the assembler itself has none) from the fused matrices = from the NumPy ones."""
    from brakegen.ritz_analysis import with_damping

    brake = BRAKES[1].with_value("model.damping.drum", 0.01).with_value("model.damping.leading", 0.02)
    layout = LAYOUTS["leading first"]
    fused = with_damping(brake, ra.assemble(brake, layout, supports=SUPPORTS))
    ref = with_damping(brake, ra.assemble(brake, layout, supports=SUPPORTS, backend="numpy"))
    assert fused.C is not None and np.abs(fused.C).max() > 0
    assert np.abs(fused.C - ref.C).max() <= TOL * np.abs(ref.C).max() * 10


# ----------------------------------------------------------------------------- Buffers, reuse

#: fused = NumPy bound of the Buffers and reuse paths (relative to each matrix's largest entry):
#: their arithmetic is the fused path's (the same bits, asserted), whose sums of several terms
#: (K_sup's springs of both ends) are added in another order than NumPy's: a few units of the
#: last place (5.2e-16 the worst seen).
EXACT_TOL = 1e-15


def _designs_of(brakes, start=0, stop=None):
    return ra.Designs.from_brakes(brakes[start:stop])


def _varied(count: int, seed: int):
    """``count`` brakes around the unequal one: each design one key off the last (some kernel
    calls' arguments repeat from one design to the next, some not), the last equal to the first."""
    rng = np.random.default_rng(seed)
    keys = ("lining.E", "leading.E", "trailing.inertia", "drum.E", "leading.arc", "lining.contact_radius")
    out, b = [], _unequal()
    for k in range(count - 1):
        key = keys[k % len(keys)]
        value = b
        for part in key.split("."):
            value = getattr(value, part)
        b = b.with_value(key, float(value) * rng.uniform(0.9, 1.1))
        out.append(b)
    return out + [out[0]]


@pytest.mark.parametrize("name", ["reference 77, extensible", "inextensible, paper shoe field",
                                  "permuted (no consecutive blocks)", "shoes only", "drum only"])
def test_buffers_across_chunks_equal_numpy_and_quadrature(compiled, name):
    """One Buffers of 4 designs reused for chunks of 4, 2, 4 different designs (free and
    supported shoes, both friction kinematics; after the first chunk of each program only the
    nonzero runs are written): every chunk = the NumPy assembler of its designs to EXACT_TOL
    (and the fused path into fresh memory to the bit), the second chunk's first design = the
    quadrature (QUAD_TOL); the matrices are read-only views of the buffers."""
    layout = LAYOUTS[name]
    brakes = _varied(10, seed=3)
    buffers = ra.Buffers(layout, 4)
    for supports in (None, SUPPORTS):
        for friction_at in ("surface", "neutral"):
            kw = dict(friction_at=friction_at, supports=supports)
            for lo, hi in ((0, 4), (4, 6), (6, 10)):
                got = ra.assemble_batch(_designs_of(brakes, lo, hi), layout, out=buffers, **kw)
                assert all(not m.flags.writeable and m.shape == (hi - lo, layout.size, layout.size)
                           for m in _mats(got))
                want = ra.assemble_batch(_designs_of(brakes, lo, hi), layout, backend="numpy", **kw)
                assert _worst(_mats(got), _mats(want)) <= EXACT_TOL, (lo, kw)
                fresh = ra.assemble_batch(_designs_of(brakes, lo, hi), layout, backend="c", **kw)
                assert all(np.array_equal(a, b) for a, b in zip(_mats(got), _mats(fresh))), (lo, kw)
                if lo == 4:
                    quad = _mats(rq.assemble(brakes[lo], layout, **kw))
                    assert _worst(tuple(m[0] for m in _mats(got)), quad) <= QUAD_TOL[name], kw


def test_stale_entries_of_another_program_are_overwritten(compiled):
    """Buffers filled by one program (supported shoes: K_sup nonzero; then a permuted layout of
    the same size, whose nonzeros sit elsewhere) and then used by another: every entry the new
    program leaves zero is zero again (= the NumPy assembler, to EXACT_TOL). The control: the
    executor told that the zeros are in place (sparse) leaves the old entries — what the test
    would see if the Buffers trusted the wrong zeros."""
    base = LAYOUTS["permuted (no consecutive blocks)"]
    plain = DofLayout.ritz(drum_orders=range(0, 7), shoe_modes={"symmetric": 3, "antisymmetric": 2, "rigid": True})
    assert plain.size == base.size
    designs = _designs_of(BRAKES)
    buffers = ra.Buffers(plain, 4)
    sequence = ((plain, SUPPORTS), (plain, None), (base, None), (plain, SUPPORTS), (base, SUPPORTS), (plain, None))
    for layout, supports in sequence:
        got = ra.assemble_batch(designs, layout, supports=supports, out=buffers)
        want = ra.assemble_batch(designs, layout, supports=supports, backend="numpy")
        assert _worst(_mats(got), _mats(want)) <= EXACT_TOL, (layout is base, supports is None)
    # the control: plain's program into outputs holding base's entries, told the zeros are there
    plan = ra._plan(plain)
    program = ra._program(plain, plan, ra._check_supports(None))
    stale = tuple(np.ascontiguousarray(m) for m in _mats(ra.assemble_batch(designs, base, supports=SUPPORTS)))
    VT = np.ascontiguousarray(ra._values(designs, plan, "surface").T)
    compiled.run(program, VT, stale, sparse=True)
    want = _mats(ra.assemble_batch(designs, plain, backend="numpy"))
    assert _worst(stale, want) > 1e-3


def test_reused_kernel_calls_and_other_paths_into_buffers(compiled):
    """Designs that repeat some kernel arguments from one to the next (and come back to the
    first): the fused path with its calls reused = the NumPy assembler per design to EXACT_TOL
    and = the fused path rerunning every call to the bit; the NumPy and the kernel-by-kernel
    paths into the same Buffers = their own fresh matrices to the bit, and the fused path after
    them = NumPy again."""
    layout = LAYOUTS["reference 77, extensible"]
    designs = _designs_of(_varied(9, seed=5))
    for supports in (None, SUPPORTS):
        reused = ra._assemble(designs, layout, "neutral", supports, "c")
        every = ra._assemble(designs, layout, "neutral", supports, "c", reuse=False)
        numpy = ra._assemble(designs, layout, "neutral", supports, "numpy")
        assert all(np.array_equal(a, b) for a, b in zip(reused, every))
        assert _worst(reused, numpy) <= EXACT_TOL
    buffers = ra.Buffers(layout, 9)
    ra.assemble_batch(designs, layout, out=buffers)
    for kw in (dict(backend="numpy"), dict(backend="c", fused=False)):
        got = ra._assemble(designs, layout, "surface", SUPPORTS, out=buffers, **kw)
        fresh = ra._assemble(designs, layout, "surface", SUPPORTS, **kw)
        assert all(np.array_equal(a, b) for a, b in zip(got, fresh)), kw
        got = ra.assemble_batch(designs, layout, out=buffers)
        assert _worst(_mats(got), _mats(ra.assemble_batch(designs, layout, backend="numpy"))) <= EXACT_TOL, kw


def test_wrong_out_is_refused(compiled):
    """``out`` other than Buffers (a tuple of arrays, an array), Buffers of another size or too
    few designs, a bad capacity: InputError naming what is allowed; the views cannot be made
    writable."""
    from brakegen.errors import InputError

    layout = LAYOUTS["leading first"]
    designs = _designs_of(BRAKES)
    n = layout.size
    for out in ((np.zeros((4, n, n)),) * 5, np.zeros((5, 4, n, n)), ra.Buffers(LAYOUTS["drum only"], 4),
                ra.Buffers(layout, 3)):
        with pytest.raises(InputError, match="out"):
            ra.assemble_batch(designs, layout, out=out)
    for capacity in (0, -1, 2.0, "4", True):
        with pytest.raises(InputError, match="capacity"):
            ra.Buffers(layout, capacity)
    with pytest.raises(InputError, match="layout"):
        ra.Buffers(n, 4)
    got = ra.assemble_batch(designs, layout, out=ra.Buffers(layout, 4))
    with pytest.raises(ValueError):
        got.M[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        got.M.flags.writeable = True



#: The Brake keys of every parameter the assembler reads (ra.KEYS, with the arcs as opening angle
#: and start, degrees, the drum by its section, and the lining stiffness by the lining's E).
EVERY = tuple(f"drum.{f}" for f in ("E", "rho", "braking_radius", "wall", "length")) + tuple(
    f"{s}.{f}" for s in ("leading", "trailing") for f in ("E", "rho", "area", "inertia", "radius", "arc", "start")
) + ("lining.contact_radius", "lining.E")


def _spread(count: int, seed: int, keys):
    """``count`` brakes around the unequal one with ``keys`` spread ±5 % (each design its own
    values of those keys: the kernel calls that read them rerun, the others reused)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        b = _unequal()
        for key in keys:
            value = b
            for part in key.split("."):
                value = getattr(value, part)
            b = b.with_value(key, float(value) * rng.uniform(0.95, 1.05))
        out.append(b)
    return out


@pytest.mark.parametrize("keys", [("drum.E", "leading.E", "trailing.E", "leading.inertia", "trailing.inertia",
                                   "lining.E"), ("trailing.inertia",), EVERY],
                         ids=["materials", "one parameter", "every parameter"])
def test_chunks_of_odd_sizes_into_buffers(compiled, keys):
    """The reference 77-coordinate basis, 21 designs with some parameters spread (the bench's
    materials; one parameter only: one kernel call of 30 rerun; every parameter), into one
    Buffers of 13 in chunks of 13, 5, 1 and 2 (not multiples of 8; N = 1): every chunk = the
    NumPy assembler of its designs to EXACT_TOL and = the fused path rerunning every kernel
    call to the bit (a call wrongly skipped, or an entry of the last chunk left, would differ),
    the first and the last design of each chunk = the quadrature (QUAD_TOL; designs on the same
    arcs share the values of the arcs, computed once per chunk)."""
    layout = LAYOUTS["reference 77, extensible"]
    brakes = _spread(21, seed=11, keys=keys)
    buffers = ra.Buffers(layout, 13)
    for lo, hi in ((0, 13), (13, 18), (18, 19), (19, 21)):
        part = _designs_of(brakes, lo, hi)
        got = ra.assemble_batch(part, layout, out=buffers)
        assert _worst(_mats(got), _mats(ra.assemble_batch(part, layout, backend="numpy"))) <= EXACT_TOL, lo
        every = ra._assemble(part, layout, "surface", None, "c", reuse=False)
        assert all(np.array_equal(a, b) for a, b in zip(_mats(got), every)), lo
        for k in {0, hi - lo - 1}:  # (the last: with shared arcs, its arc values are the first design's copied)
            quad = _mats(rq.assemble(brakes[lo + k], layout))
            assert _worst(tuple(m[k] for m in _mats(got)), quad) <= QUAD_TOL["reference 77, extensible"], (lo, k)


@pytest.mark.parametrize("name", ["reference 77, extensible", "permuted (no consecutive blocks)"])
def test_each_parameter_alone_reruns_the_calls_that_read_it(compiled, name):
    """For each of the assembler's parameters (ra.KEYS) alone, 3 designs that differ only in it
    (into Buffers, supported shoes: every kind of kernel call): = the fused path rerunning every
    kernel call to the bit — a call whose rows the executor compares missed the one that changed
    would keep the first design's outputs — and = NumPy to EXACT_TOL."""
    layout = LAYOUTS[name]
    base = ra.Designs.from_brakes([_unequal()])
    buffers = ra.Buffers(layout, 3)
    for key in ra.KEYS:
        values = {k: np.repeat(v, 3) for k, v in base.values.items()}
        values[key] = values[key] + np.array([0.0, 0.02, 0.05]) * (1.0 if key.endswith(".mid") else values[key])
        designs = ra.Designs(values, base.method)
        got = ra._assemble(designs, layout, "surface", SUPPORTS, "c", out=buffers)
        every = ra._assemble(designs, layout, "surface", SUPPORTS, "c", reuse=False)
        assert all(np.array_equal(a, b) for a, b in zip(got, every)), key
        assert _worst(got, ra._assemble(designs, layout, "surface", SUPPORTS, "numpy")) <= EXACT_TOL, key


def test_stiffness_factors_taken_out_of_the_kernels(monkeypatch):
    """The kinds whose proportional outputs the fused program multiplies by their stiffness
    factor (ra._stiffness_factor; the flexural × flexural K by E·I, the ring's K by the drum's E
    among them): at 20 other points (the check's scaled by 0.9–1.1) output(E, I) = E·I ·
    output(1, 1) to 1e-14 of the largest and every other output the same bits (the NumPy
    kernels). Refused: a kind with an output E·I + half_arc (not proportional) and one whose
    other output is proportional to I alone (monkeypatched kinds)."""
    import brakegen_blocks

    rng = np.random.default_rng(17)
    found = {k: ra._stiffness_factor(k) for k in brakegen_blocks.SIGNATURES}
    found = {k: v for k, v in found.items() if v is not None}
    assert found["arc_flexural_symmetric__flexural_symmetric__radial"] == (("K",), ("E", "inertia"))
    assert found["circle_ring_sin"][1] == ("drum_E",)
    for kind, (outputs, factor) in found.items():
        names = list(brakegen_blocks.SIGNATURES[kind]["arguments"])
        x = block_library._check_points(kind, 20)
        real = [i for i, a in enumerate(names) if a not in ("S", "S_i", "S_j", "order", "frequency")]
        x[real] *= rng.uniform(0.9, 1.1, (len(real), 20))
        at = [names.index(a) for a in factor]
        unit = x.copy()
        unit[at] = 1.0
        got, one = (brakegen_blocks.KERNELS[kind](*v) for v in (x, unit))
        for name, g, u in zip(brakegen_blocks.SIGNATURES[kind]["outputs"], got, one):
            g, u = np.broadcast_to(g, (20,)), np.broadcast_to(u, (20,))
            if name in outputs:
                assert np.all(np.abs(u * np.prod(x[at], axis=0) - g) <= 1e-14 * np.abs(g).max()), (kind, name)
            else:
                assert np.array_equal(g, u), (kind, name)
    fakes = {"fake_affine": lambda h, E, I: (h, E * I + h), "fake_other": lambda h, E, I: (I * h, E * I * h),
             "fake_good": lambda h, E, I: (h, E * I * np.sin(h))}
    for name, fn in fakes.items():
        monkeypatch.setitem(brakegen_blocks.SIGNATURES, name, {"arguments": ("half_arc", "E", "inertia"),
                                                               "outputs": {"M": (), "K": ()}, "zero": ()})
        monkeypatch.setitem(brakegen_blocks.KERNELS, name, fn)
    try:
        assert ra._stiffness_factor("fake_affine") is None
        assert ra._stiffness_factor("fake_other") is None
        assert ra._stiffness_factor("fake_good") == (("K",), ("E", "inertia"))
    finally:
        ra._stiffness_factor.cache_clear()


def test_chunks_on_the_last_chunks_arcs_into_buffers(compiled):
    """Chunks of 4 into one Buffers of 4: on one pair of arcs (materials spread: the arcs' values
    of the value table kept from the last chunk), then other arcs, then the first arcs again,
    then the first arcs with the "improved" characteristic values: each chunk = the fused path
    into fresh memory (its own value table) to the bit and = NumPy to EXACT_TOL, its last design
    = the quadrature (QUAD_TOL) — a chunk given the last chunk's λ's or arc trigonometry would
    differ."""
    layout = LAYOUTS["reference 77, extensible"]
    keys = ("drum.E", "leading.E", "trailing.inertia")
    first = _spread(8, seed=21, keys=keys)
    other = [b.with_value("leading.arc", 112.0).with_value("trailing.start", 190.0) for b in _spread(4, 22, keys)]
    improved = [b.with_value("model.method", "improved") for b in first[:4]]
    buffers = ra.Buffers(layout, 4)
    for brakes in (first[:4], first[4:], other, first[4:], improved):
        part = _designs_of(brakes)
        got = ra.assemble_batch(part, layout, out=buffers)
        fresh = ra.assemble_batch(part, layout, backend="c")
        assert all(np.array_equal(a, b) for a, b in zip(_mats(got), _mats(fresh)))
        assert _worst(_mats(got), _mats(ra.assemble_batch(part, layout, backend="numpy"))) <= EXACT_TOL
        quad = _mats(rq.assemble(brakes[-1], layout))
        assert _worst(tuple(m[-1] for m in _mats(got)), quad) <= QUAD_TOL["reference 77, extensible"]


def test_matrices_the_buffers_hold_already_are_not_copied_again(compiled, monkeypatch):
    """Chunks into one Buffers of 6 whose designs share M, A and B (materials spread: only K
    changes) copy K alone after the first (Buffers._kept: the rows each matrix reads are those
    of the matrix held), and every other sequence copies what changed: a chunk smaller than the
    last then a larger one (slots beyond the smaller still hold the same M), the drum wall
    changed for the whole chunk (M copied again), a wall spread within the chunk (nothing is
    known after it: three copies of its first design then copy M again), per-design support springs twice (K_sup never kept) — every chunk = the
    fused path into fresh memory to the bit and = NumPy to EXACT_TOL. The control: told that
    every matrix is held, the chunk with the other wall keeps a stale M, which the comparison
    catches."""
    layout = LAYOUTS["reference 77, extensible"]
    materials = ("drum.E", "leading.E", "trailing.inertia", "lining.E")
    base = _spread(6, seed=31, keys=materials)
    walled = [b.with_value("drum.wall", b.drum.wall * 1.05) for b in _spread(6, seed=32, keys=materials)]
    spread_wall = _spread(3, seed=33, keys=materials + ("drum.wall",))
    springs = {"leading": {"start": {"radial": np.array([1e9, 2e9, 3e9]), "tangential": 1e9}},
               "trailing": {"end": {"tangential": np.array([1e8, 5e7, 2e8])}}}
    chunks = [(base, None), (base[:4], None), (_spread(6, seed=34, keys=materials), None), (walled, None),
              (spread_wall, None), (spread_wall[:1] * 3, None), (walled, None), (base[:3], springs),
              (base[3:], springs),
              (base[:3], None)]
    buffers = ra.Buffers(layout, 6)
    seen = []
    real = ra.Buffers._kept
    monkeypatch.setattr(ra.Buffers, "_kept", lambda self, *a: seen.append(real(self, *a)) or seen[-1])
    for k, (brakes, supports) in enumerate(chunks):
        part = _designs_of(brakes)
        got = ra.assemble_batch(part, layout, out=buffers, supports=supports)
        fresh = ra.assemble_batch(part, layout, backend="c", supports=supports)
        assert all(np.array_equal(a, b) for a, b in zip(_mats(got), _mats(fresh))), k
        want = ra.assemble_batch(part, layout, backend="numpy", supports=supports)
        assert _worst(_mats(got), _mats(want)) <= EXACT_TOL, k
    kept = {name: [int(s[i]) for s in seen] for i, name in enumerate(MATRICES)}
    # chunks 1–8 (0 and 9, after per-design springs, write every entry: no _kept call): M kept
    # on the base again (2: slots 4, 5 hold chunk 0's), not on the other wall (3), the spread
    # (4), after the spread (5), where fewer slots hold it than are asked (6: 3 of 6), on the
    # base after the wall (7); again at 8. K changes every chunk; the spring-free K_sup (no
    # rows: zero) is kept until per-design springs are set into it (8)
    assert kept["M"] == [1, 1, 0, 0, 0, 0, 0, 1] and kept["A"] == kept["B"] == kept["M"], kept
    assert kept["K"] == [0] * 8 and kept["K_sup"] == [1] * 7 + [0], kept
    # the control: every matrix claimed held while the wall changes
    monkeypatch.setattr(ra.Buffers, "_kept", lambda self, program, VT, known: np.ones(len(MATRICES), np.uint8))
    ra.assemble_batch(_designs_of(base), layout, out=buffers)
    got = ra.assemble_batch(_designs_of(walled), layout, out=buffers)
    fresh = ra.assemble_batch(_designs_of(walled), layout, backend="c")
    assert not np.array_equal(got.M, fresh.M)
