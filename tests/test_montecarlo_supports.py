"""Scattered support springs (``<shoe>.supports.<end>.<direction>``) in Monte-Carlo studies of
the Ritz model, and per-design supports in :func:`brakegen.ritz_assembly.assemble_batch`.

References: the Gauss–Legendre assembler of the definitions
(:func:`brakegen.ritz_quadrature.assemble`) of each design's own brake and supports, read back
from that design's parameter file (``Brake.with_value``, ``model.ritz.supports_dict``), for the
batched matrices on both kernel back ends; ``brakegen stability --json`` of each design's own
parameter file for the study's onsets (``_same_onsets_as_stability``); the study's in-memory
values for the table's columns (CSV through ``--resume``, Parquet, NetCDF).
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil

import numpy as np
import pytest

from brakegen import block_library, params
from brakegen import ritz_assembly as ra
from brakegen import ritz_quadrature as rq
from brakegen.layout import DofLayout
from brakegen.studies import montecarlo, ritz_batch, table
from conftest import assert_usage_error, worst_relative
from test_montecarlo_ritz import _same_onsets_as_stability

#: The reference file (its supports and comments) on a small basis: n = 29, fast. Its trailing
#: shoe's end (the anchor pin) removed: that end is free in the base file.
_ANCHOR = "end   = { radial = 1e9, tangential = 1e9 }   # anchor pin (312°)"
TEXT = params.reference_text_with(drum_max_order=4, shoe_modes={"symmetric": 2, "antisymmetric": 2})
assert TEXT.count(_ANCHOR) == 1
TEXT = TEXT.replace(_ANCHOR, "")
CC = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


@pytest.fixture(scope="module")
def base():
    brake = params.loads(TEXT)
    assert "end" not in brake.model.ritz.supports_dict["trailing"]
    assert brake.value("leading.supports.end.radial") == 0.0  # absent: free radially
    return brake


def _layout(brake):
    r = brake.model.ritz
    return DofLayout.ritz(drum_orders=r.drum_orders, drum=r.drum, shoe_modes=r.shoe_modes)


_worst = worst_relative


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The compiled kernels with the plan executor (the fused path), or None without a C compiler."""
    if CC is None:
        yield None
        return
    path = block_library.build(tmp_path_factory.mktemp("supports") / "brakegen_blocks.so", CC)
    old = os.environ.get(block_library.LIBRARY_ENV)
    os.environ[block_library.LIBRARY_ENV] = str(path)
    block_library._state.clear()
    lib = block_library.library()
    assert lib is not None and lib.executor is not None
    yield lib
    if old is None:
        del os.environ[block_library.LIBRARY_ENV]
    else:
        os.environ[block_library.LIBRARY_ENV] = old
    block_library._state.clear()


def test_per_design_supports_are_each_designs_own_quadrature(base, compiled):
    """Five designs, their arcs, lining and springs different; the springs a present one
    (leading start, radial), one absent from the file (leading end, radial: 0 in one design) and
    one of an end absent from it (trailing end, tangential): the batch's M, K, K_sup, A, B on
    the NumPy kernels and on the fused compiled path = the quadrature of each design's brake
    with the supports read back from its own file, to 1e-13 of each matrix's largest entry."""
    keys = ["leading.arc", "lining.E", "leading.supports.start.radial", "leading.supports.end.radial",
            "trailing.supports.end.tangential"]
    X = np.array([[132.0, 3e8, 1e9, 0.0, 1e9],
                  [128.0, 2.5e8, 2e8, 5e7, 3e8],
                  [135.0, 3.5e8, 3e9, 2e9, 0.0],
                  [130.0, 3e8, 0.0, 1e8, 1e7],
                  [133.0, 4e8, 7e8, 1e10, 4e9]])
    layout = _layout(base)
    brakes = [ritz_batch.design_brake(base, keys, row) for row in X]
    designs, _, _ = ritz_batch.designs(base, keys, X)
    springs = ritz_batch.supports(base, keys, X)
    assert isinstance(springs["trailing"]["end"]["tangential"], np.ndarray)  # one per design
    want = [[getattr(rq.assemble(b, layout, supports=b.model.ritz.supports_dict), m) for m in ra.MATRICES]
            for b in brakes]
    assert brakes[4].model.ritz.supports_dict["trailing"]["end"] == {"radial": 0.0, "tangential": 4e9}
    backends = ["numpy"] + (["c"] if compiled is not None else [])
    for backend in backends:
        got = ra.assemble_batch(designs, layout, friction_at=base.model.ritz.friction_at, supports=springs,
                                backend=backend)
        for i in range(len(X)):
            assert _worst([getattr(got, m)[i] for m in ra.MATRICES], want[i]) <= 1e-13, (backend, i)
        # the springs act: each design's K_sup is its own, not the base file's
        base_ksup = rq.assemble(base, layout, supports=base.model.ritz.supports_dict).K_sup
        assert all(np.abs(got.K_sup[i] - base_ksup).max() > 1e-3 * np.abs(base_ksup).max() for i in range(len(X)))
    # the one-dict form (every design the same numbers) still works and is the same per design
    one = ra.assemble_batch(brakes[:2], layout, supports=brakes[1].model.ritz.supports_dict, backend=backends[-1])
    assert _worst([getattr(one, m)[1] for m in ra.MATRICES], want[1]) <= 1e-13
    with pytest.raises(Exception, match=r"supports.leading.end.radial = -1.0 \(design 1\) must be"):
        ra.assemble_batch(designs, layout, supports={"leading": {"end": {"radial": np.array([1.0, -1, 0, 0, 0])}}})
    with pytest.raises(Exception, match=r"supports.leading.end.radial: a number or an array of N = 5"):
        ra.assemble_batch(designs, layout, supports={"leading": {"end": {"radial": np.ones(3)}}})


def test_per_design_supports_into_reused_buffers(base, compiled):
    """Chunk after chunk into one ``Buffers`` (the study's way; on the fused path the second
    chunk writes only the nonzero entries, and per-design springs are set after the program): two
    chunks with different per-design springs, then one with no supports at all (the program
    the springs' chunks ran, whose K_sup is zero) and one with the file's springs as one dict —
    each equal to the quadrature of its designs' own brakes. Without setting (not adding) the
    springs and forgetting them before the spring-free chunk, K_sup keeps old springs."""
    keys = ["lining.E", "leading.supports.start.radial", "trailing.supports.end.tangential"]
    chunks = [np.array([[3e8, 1e9, 1e9], [2.5e8, 2e8, 3e8], [3.5e8, 3e9, 0.0]]),
              np.array([[3e8, 5e8, 2e9], [4e8, 0.0, 1e7], [2e8, 7e9, 4e8]])]
    layout = _layout(base)
    for backend in ["numpy"] + (["c"] if compiled is not None else []):
        buffers = ra.Buffers(layout, 3)
        for X in chunks:
            designs, _, _ = ritz_batch.designs(base, keys, X)
            got = ra.assemble_batch(designs, layout, friction_at=base.model.ritz.friction_at,
                                    supports=ritz_batch.supports(base, keys, X), backend=backend, out=buffers)
            for i, row in enumerate(X):
                b = ritz_batch.design_brake(base, keys, row)
                want = [getattr(rq.assemble(b, layout, supports=b.model.ritz.supports_dict), m) for m in ra.MATRICES]
                assert _worst([getattr(got, m)[i] for m in ra.MATRICES], want) <= 1e-13, (backend, i)
        designs, _, _ = ritz_batch.designs(base, keys[:1], chunks[1][:, :1])
        free = ra.assemble_batch(designs, layout, friction_at=base.model.ritz.friction_at, backend=backend,
                                 out=buffers)
        assert np.abs(free.K_sup).max() == 0.0, backend
        fixed = ra.assemble_batch(designs, layout, friction_at=base.model.ritz.friction_at, backend=backend,
                                  supports=base.model.ritz.supports_dict, out=buffers)
        want = rq.assemble(base.with_value("lining.E", 4e8), layout, supports=base.model.ritz.supports_dict)
        assert _worst([getattr(fixed, m)[1] for m in ra.MATRICES], [getattr(want, m) for m in ra.MATRICES]) <= 1e-13


SCATTER = ["leading.supports.end.radial=uniform:0:3e8",  # absent from the file: a free end scattered
           "trailing.supports.start.tangential=lognormal:1e8:40%"]


@pytest.fixture(scope="module")
def study(base):
    return montecarlo.prepare(base, SCATTER + ["friction=uniform:0.3:0.5"], samples=4, seed=7, mu_max=0.8)


def test_scattered_supports_are_each_designs_own_file(cli, tmp_path, base, study):
    """Every design's onsets and growth rate = ``brakegen stability --json`` of its own file (the
    sampled springs written into [leading.supports] / [trailing.supports]); the springs act —
    the same frictions with the base file's springs give other onsets in every design; the CSV
    (through --resume of the study's parts folder: nothing recomputed), Parquet and NetCDF
    tables have a column per key, named by it, holding the sampled values, and the importance
    ranking names the keys."""
    import pandas as pd
    import xarray as xr

    from brakegen.stability.band import NEUTRAL

    out = tmp_path / "designs.csv"
    got = montecarlo.run(study, "synchronous", parts=tmp_path / "designs.csv.parts")
    fixed = ritz_batch.evaluate(base, ["friction"], got["values"][:, 2:], mu_max=study.mu_max)
    moved = 0
    for i in range(study.rows):
        brake = ritz_batch.design_brake(base, study.keys, got["values"][i])
        assert brake.model.ritz.supports_dict["leading"]["end"]["radial"] == got["values"][i][0] > 0
        ref = _same_onsets_as_stability(cli, tmp_path / f"s{i}.toml", base, study, got, i)
        top = max(ref["operating_point"]["modes"], key=lambda m: m["growth_rate"])
        assert got["growth_rate"][i] == pytest.approx(top["growth_rate"], rel=1e-9, abs=1e-9)
        grows = top["growth_rate"] > NEUTRAL * math.hypot(top["growth_rate"], 2 * math.pi * top["frequency_hz"])
        assert bool(got["unstable"][i]) == grows
        have = ~np.isnan(got["onset_mu"][i])
        mine = fixed["onset_mu"][i][~np.isnan(fixed["onset_mu"][i])]
        moved += len(mine) != have.sum() or not np.allclose(mine, got["onset_mu"][i][have], rtol=1e-6)
    assert moved == study.rows
    path = tmp_path / "base.toml"
    path.write_text(TEXT, encoding="utf-8")
    args = [f"--scatter={s}" for s in SCATTER] + ["--mu", "uniform:0.3:0.5", "--samples", "4", "--seed", "7",
                                                  "--mu-max", "0.8", "--out", out, "--json", "--quiet"]
    r = cli("montecarlo", "--params", path, *args, "--resume")
    assert r.status == 0, r.stderr
    summary = json.loads(r.stdout)
    assert [x["key"] for x in summary["importance"]] == study.keys
    assert all(x["rank_correlation_mu_c"] is not None for x in summary["importance"][:2])
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    for j, key in enumerate(study.keys):
        assert [float(row[key]) for row in rows] == got["values"][:, j].tolist(), key
    for ext in (".parquet", ".nc"):
        table.write(tmp_path / f"designs{ext}", study, got)
    frame = pd.read_parquet(tmp_path / "designs.parquet")
    with xr.open_dataset(tmp_path / "designs.nc") as ds:
        for j, key in enumerate(study.keys):
            assert frame[key].tolist() == ds[key].values.tolist() == got["values"][:, j].tolist(), key


def test_bad_supports_scatters_are_one_line_errors(cli, tmp_path):
    """A support key on the paper basis (no supports there), a distribution with mass below
    0 N/m, a misspelt key: exit 2, one line naming the key and what is allowed, before any work."""
    path = tmp_path / "ritz.toml"
    path.write_text(TEXT, encoding="utf-8")
    paper = tmp_path / "paper.toml"
    paper.write_text(TEXT.replace('basis    = "ritz"', 'basis    = "paper"'), encoding="utf-8")
    assert params.load(paper).model.basis == "paper"
    common = ["--samples", "4", "--seed", "1", "--json"]
    assert_usage_error(cli("montecarlo", "--params", paper, "--scatter",
                           "leading.supports.start.radial=normal:1e9:10%", *common),
                       "--scatter leading.supports.start.radial", "Ritz model", "paper model", "no supports")
    assert_usage_error(cli("montecarlo", "--params", path, "--scatter",
                           "trailing.supports.start.tangential=normal:1e8:40%", *common),
                       "trailing.supports.start.tangential=normal:1e8:40%", "0.621 %", "0 <= k <= 1e+15 N/m")
    assert_usage_error(cli("montecarlo", "--params", path, "--scatter",
                           "leading.supports.start.radiall=normal:1e9:10%", *common),
                       "--scatter leading.supports.start.radiall: not a scatterable key",
                       "did you mean leading.supports.start.radial?")
