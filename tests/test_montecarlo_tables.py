"""brakegen montecarlo's outputs: CSV, Parquet and NetCDF hold the same table; the streamed
(parts-folder) summary and table equal the in-memory ones; --resume knows a study by its
parameters' content, not the path of their file; a missing table library is one line.

References: the study's own in-memory results (``montecarlo.run``, every chunk in memory) for the
values of each file; pandas' CSV reader, pyarrow's Parquet reader and xarray's NetCDF reader
(``xarray.open_dataset``, its own choice of engine) to read them back; the issue's column names;
for the NetCDF writer's memory, tracemalloc's peak over a synthetic parts folder of N and 4N rows
whose every cell the test itself chose.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import paper_params

from brakegen import params
from brakegen.studies import montecarlo, summary, table

SCATTER = ["lining.E=normal:3e8:10%", "friction=normal:0.33:0.06"]
ARGS = ["--scatter", SCATTER[0], "--scatter", SCATTER[1], "--samples", "600", "--seed", "3", "--chunk", "256",
        "--scheduler", "synchronous", "--mu-max", "1.2", "--quiet"]


@pytest.fixture(scope="module")
def study():
    return montecarlo.prepare(params.load(paper_params()), SCATTER, samples=600, seed=3, mu_max=1.2, chunk=256)


@pytest.fixture(scope="module")
def in_memory(study):
    return montecarlo.run(study, "synchronous")


def _expected(study, res):
    """The table's columns from the in-memory results: name → values (floats, NaN for none;
    strings, "" for none)."""
    labels = np.array([str(x) for x in res["family_labels"]] + [""], dtype=object)
    cols = {k: res["values"][:, i] for i, k in enumerate(study.keys)}
    cols.update(mu_c=res["mu_c"], unstable=res["unstable"].astype(float), growth_rate=res["growth_rate"],
                frequency_hz=res["frequency_hz"])
    for j in range(res["onset_mu"].shape[1]):
        cols[f"onset{j + 1}_mu_c"] = res["onset_mu"][:, j]
        cols[f"onset{j + 1}_frequency_hz"] = res["onset_hz"][:, j]
        cols[f"onset{j + 1}_family"] = labels[res["onset_family"][:, j]]
    return cols


def _same_table(frame, expected):
    assert list(frame.columns) == list(expected)
    assert list(frame.columns)[:6] == ["lining.E", "friction", "mu_c", "unstable", "growth_rate", "frequency_hz"]
    for name, want in expected.items():
        got = frame[name].to_numpy()
        if want.dtype == object:
            got = np.array(["" if (x is None or x != x) else str(x) for x in got], dtype=object)
            assert got.tolist() == want.tolist(), name
        else:
            np.testing.assert_array_equal(got.astype(float), want, err_msg=name)  # NaN where NaN


def test_csv_parquet_netcdf_hold_the_same_table(cli, tmp_path, study, in_memory):
    import pandas as pd
    import xarray as xr

    expected = _expected(study, in_memory)
    assert np.isnan(in_memory["onset_mu"]).any() and in_memory["unstable"].any() and not in_memory["unstable"].all()
    outs = {ext: tmp_path / f"designs{ext}" for ext in (".csv", ".parquet", ".nc")}
    summaries = []
    for ext, path in outs.items():
        r = cli("montecarlo", "--params", paper_params(), *ARGS, "--out", path, "--json")
        assert r.status == 0, r.stderr
        summaries.append(json.loads(r.stdout))
        assert not (tmp_path / f"designs{ext}.parts").exists()
    assert summaries[0] == summaries[1] == summaries[2]
    assert summaries[0] == json.loads(json.dumps(summary.summarise(study, in_memory)))
    _same_table(pd.read_csv(outs[".csv"], keep_default_na=False, na_values=[""]), expected)
    _same_table(pd.read_parquet(outs[".parquet"]), expected)
    with xr.open_dataset(outs[".nc"]) as ds:
        assert ds.sizes["row"] == 600 and ds["row"].values.tolist() == list(range(600))
        assert list(ds.data_vars) == list(expected) == ds.attrs["columns"].split(" ")  # column order
        assert ds.attrs["basis"] == "paper" and ds.attrs["seed"] == 3 and ds.attrs["mu_max"] == 1.2
        assert ds["unstable"].dtype == np.int8
        frame = ds.to_dataframe().reset_index(drop=True)
        _same_table(frame, expected)
    # and cell by cell the CSV's table, as pandas reads it (NaN where the CSV cell is empty)
    csv = pd.read_csv(outs[".csv"], keep_default_na=False, na_values=[""])
    for name in expected:
        if expected[name].dtype == object:
            assert frame[name].tolist() == csv[name].astype(str).tolist(), name
        else:
            np.testing.assert_array_equal(frame[name].to_numpy(float), csv[name].to_numpy(float), err_msg=name)


def test_streamed_summary_and_table_equal_the_in_memory_ones(tmp_path, study, in_memory):
    parts = tmp_path / "p"
    assert montecarlo.run(study, "processes", workers=2, parts=parts, collect=False) is None
    stored = montecarlo.Parts(parts, study)
    assert len(stored.paths) == 3
    assert summary.summarise(study, stored) == summary.summarise(study, in_memory)
    table.write_csv(tmp_path / "a.csv", study, stored)
    table.write_csv(tmp_path / "b.csv", study, in_memory)
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def test_resume_knows_the_study_by_content_not_path(cli, tmp_path, study):
    text = paper_params().read_text()
    first, copy = tmp_path / "first.toml", tmp_path / "elsewhere" / "copy.toml"
    copy.parent.mkdir()
    first.write_text(text)
    copy.write_text("# the same brake, another file and comment\n" + text)
    out = tmp_path / "designs.csv"
    parts = tmp_path / "designs.csv.parts"
    s = montecarlo.prepare(params.load(first), SCATTER, samples=600, seed=3, mu_max=1.2, chunk=256)

    def stop(done, total):
        if len(list(parts.glob("chunk-*"))) == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        montecarlo.run(s, "synchronous", parts=parts, progress=stop)
    changed = tmp_path / "changed.toml"
    changed.write_text(params.load(first).with_value("lining.width", 0.046).to_toml())
    r = cli("montecarlo", "--params", changed, *ARGS, "--out", out, "--resume")
    assert r.status == 2 and len(r.stderr.strip().splitlines()) == 1 and "parameter values" in r.stderr, r.stderr
    r = cli("montecarlo", "--params", copy, *ARGS, "--out", out, "--resume")
    assert r.status == 0, r.stderr
    whole = tmp_path / "whole.csv"
    assert cli("montecarlo", "--params", first, *ARGS, "--out", whole).status == 0
    assert out.read_text() == whole.read_text()


@pytest.mark.parametrize("ext, missing", [(".parquet", "pyarrow"), (".nc", "h5netcdf"), (".nc", "h5py")])
def test_missing_table_library_is_one_line_before_any_work(cli, monkeypatch, tmp_path, ext, missing):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == missing else real(name, *a))
    called = []
    monkeypatch.setattr(montecarlo, "evaluate_chunk", lambda *a: called.append(a))
    r = cli("montecarlo", "--params", paper_params(), *ARGS, "--out", tmp_path / f"x{ext}")
    assert r.status == 2 and not called
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("brakegen montecarlo: error:") and missing in lines[0], r.stderr
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------- NetCDF, one chunk at a time

# synthetic onset families (one not ASCII: the character dimension counts UTF-8 bytes)
_FAMILIES = ["drum S=3", "leading flexural", "trailing rigid", "S=é2"]


def _synthetic_parts(folder, study, seed=0):
    """Write a parts folder of made-up chunk results for ``study`` (every cell chosen here:
    onset widths and family subsets differ between chunks, NaN and no-onset slots throughout);
    return the table they stand for, column name → values (NaN / "" for none)."""
    from brakegen.fileio import make_folder

    rng = np.random.default_rng(seed)
    make_folder(folder)
    rows_pp, d = study.rows_per_point, len(study.keys)
    truth = {key: [] for key in study.keys}
    for name in ("mu_c", "unstable", "growth_rate", "frequency_hz"):
        truth[name] = []
    k_all = 3
    for j in range(k_all):
        for f in ("mu_c", "frequency_hz", "family"):
            truth[f"onset{j + 1}_{f}"] = []
    if study.sampler == "sobol":
        truth["design"] = []
    design_names = ["A", "B"] + [f"AB:{key}" for key in study.keys]
    for c, (a, b) in enumerate(study.chunks()):
        n = (b - a) * rows_pp
        k = k_all if c % 2 == 0 else 2  # some chunks are narrower: padded with "none"
        mine = sorted(rng.choice(_FAMILIES, size=3, replace=False).tolist())  # this chunk's labels
        mu = rng.uniform(0.05, 1.0, (n, k))
        codes = rng.integers(0, len(mine), (n, k)).astype(np.int16)
        empty = rng.random((n, k)) < 0.3
        mu[empty] = np.nan
        codes[empty] = -1
        hz = np.where(empty, np.nan, rng.uniform(1e3, 1e4, (n, k)))
        values = rng.normal(size=(n, d))
        unstable = rng.random(n) < 0.5
        growth = np.where(unstable, rng.uniform(1, 100, n), 0.0)
        freq = np.where(unstable, rng.uniform(1e3, 1e4, n), np.nan)
        mu_c = np.nanmin(np.where(np.isnan(mu), np.inf, mu), axis=1)
        mu_c[np.isinf(mu_c)] = np.nan
        design = np.tile(np.arange(rows_pp, dtype=np.int8), b - a)
        montecarlo._save_chunk(folder, {
            "start": np.int64(a), "stop": np.int64(b), "values": values, "design": design, "mu_c": mu_c,
            "growth_rate": growth, "frequency_hz": freq, "unstable": unstable, "onset_mu": mu, "onset_hz": hz,
            "onset_family": codes, "family_labels": np.array(mine, dtype="U32")})
        for i, key in enumerate(study.keys):
            truth[key] += values[:, i].tolist()
        truth["mu_c"] += mu_c.tolist()
        truth["unstable"] += unstable.astype(float).tolist()
        truth["growth_rate"] += growth.tolist()
        truth["frequency_hz"] += freq.tolist()
        for j in range(k_all):
            have = j < k
            truth[f"onset{j + 1}_mu_c"] += mu[:, j].tolist() if have else [math.nan] * n
            truth[f"onset{j + 1}_frequency_hz"] += hz[:, j].tolist() if have else [math.nan] * n
            truth[f"onset{j + 1}_family"] += [mine[x] if x >= 0 else "" for x in codes[:, j]] if have else [""] * n
        if study.sampler == "sobol":
            truth["design"] += [design_names[x] for x in design]
    return {name: np.array(v, dtype=object if name.endswith("family") or name == "design" else float)
            for name, v in truth.items()}


def _synthetic_study(samples, chunk, sampler="random"):
    return montecarlo.prepare(params.load(paper_params()), SCATTER, samples=samples, seed=0, sampler=sampler,
                              chunk=chunk)


@pytest.mark.parametrize("sampler", ["random", "sobol"])
def test_netcdf_of_a_parts_folder_holds_every_cell_in_row_order(tmp_path, sampler):
    import xarray as xr

    study = _synthetic_study(1024, 256, sampler)
    expected = _synthetic_parts(tmp_path / "parts", study, seed=1)
    out = tmp_path / "t.nc"
    table.write_netcdf(out, study, montecarlo.Parts(tmp_path / "parts", study))
    with xr.open_dataset(out) as ds:
        assert list(ds.data_vars) == list(expected) == ds.attrs["columns"].split(" ")
        assert ds.sizes["row"] == study.rows and ds.attrs["sampler"] == sampler
        _same_table(ds.to_dataframe().reset_index(drop=True), expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["parts", "t.nc"]  # no temporary file left


def test_netcdf_is_written_in_bounded_memory(tmp_path):
    """The writer's Python-heap peak (tracemalloc: NumPy's buffers included) for 4× the rows
    grows far less than 4×: one chunk at a time. Building the table in memory (the former
    writer: pandas → xarray → a netCDF3 byte string) made it grow with the rows."""
    import tracemalloc

    import h5netcdf  # noqa: F401  (imported before tracing: its import is not the writer's memory)

    peaks, sizes = {}, {}
    for n_chunks in (1, 2, 8):  # 1: a warm-up (first-call caches), not compared
        study = _synthetic_study(n_chunks * 2048, 2048)
        folder = tmp_path / f"parts{n_chunks}"
        _synthetic_parts(folder, study)
        parts = montecarlo.Parts(folder, study)
        out = tmp_path / f"t{n_chunks}.nc"
        tracemalloc.start()
        try:
            table.write_netcdf(out, study, parts)
            peaks[n_chunks] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        sizes[n_chunks] = out.stat().st_size
    assert sizes[8] > 3.5 * sizes[2]  # the table did grow 4×
    assert peaks[8] < 1.5 * peaks[2], peaks
    assert peaks[8] < 0.5 * sizes[8], (peaks, sizes)  # less than the table itself


def test_interrupted_netcdf_write_leaves_the_old_file_and_resume_completes_it(cli, tmp_path, study, in_memory,
                                                                             monkeypatch):
    import xarray as xr

    out = tmp_path / "designs.nc"
    out.write_bytes(b"an older file")
    parts = tmp_path / "designs.nc.parts"

    def stop(done, total):
        if len(list(parts.glob("chunk-*"))) == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        montecarlo.run(study, "synchronous", parts=parts, progress=stop)
    assert out.read_bytes() == b"an older file"
    # interrupted while the table is written (after its first chunk): the old file stays, no
    # temporary file is left, the parts folder is kept for --resume
    real = table.chunks

    def interrupted(*a):
        for i, part in enumerate(real(*a)):
            if i == 1:
                raise KeyboardInterrupt
            yield part

    monkeypatch.setattr(table, "chunks", interrupted)
    r = cli("montecarlo", "--params", paper_params(), *ARGS, "--out", out, "--resume")
    assert r.status == 130 and len(r.stderr.strip().splitlines()) == 1, (r.status, r.stderr)  # 128 + SIGINT
    assert out.read_bytes() == b"an older file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["designs.nc", "designs.nc.parts"]
    assert len(list(parts.glob("chunk-*"))) == 3
    monkeypatch.setattr(table, "chunks", real)
    r = cli("montecarlo", "--params", paper_params(), *ARGS, "--out", out, "--resume")
    assert r.status == 0, r.stderr
    assert not parts.exists()
    with xr.open_dataset(out) as ds:
        _same_table(ds.to_dataframe().reset_index(drop=True), _expected(study, in_memory))


class _Flaky:
    """A file whose ``fail_at``-th write raises ``error`` (what an interruption or a full disk
    does under HDF5)."""

    def __init__(self, raw, fail_at, error):
        self.raw, self.fail_at, self.error, self.writes = raw, fail_at, error, 0

    def write(self, data):
        self.writes += 1
        if self.writes == self.fail_at:
            raise self.error
        return self.raw.write(data)

    def __getattr__(self, name):
        return getattr(self.raw, name)


@pytest.mark.parametrize("fail_at", [1, 4, 40, -1])
@pytest.mark.parametrize("error", [KeyboardInterrupt, OSError(28, "No space left on device")])
def test_a_failed_netcdf_write_leaves_the_old_file(tmp_path, study, in_memory, monkeypatch, fail_at, error):
    """Interrupted or failing at the first, an early, a middle or the very last write HDF5
    makes (its closing flush): the exception itself propagates (a failure of the file as
    OutputError, the command line's one line), the old file is untouched, no temporary file."""
    from brakegen.errors import OutputError

    out = tmp_path / "designs.nc"
    out.write_bytes(b"an older file")
    real = table._Scratch.__init__
    counted = []

    def count(self, raw):
        real(self, _Flaky(raw, 0, None))
        counted.append(self)

    monkeypatch.setattr(table._Scratch, "__init__", count)
    table.write_netcdf(tmp_path / "count.nc", study, in_memory)  # how many writes a whole file takes
    writes = counted[0].raw.writes
    assert writes > 40
    (tmp_path / "count.nc").unlink()
    at = writes if fail_at == -1 else fail_at
    monkeypatch.setattr(table._Scratch, "__init__", lambda self, raw: real(self, _Flaky(raw, at, error)))
    with pytest.raises(OutputError if isinstance(error, OSError) else KeyboardInterrupt) as caught:
        table.write_netcdf(out, study, in_memory)
    if isinstance(error, OSError):
        assert str(caught.value) == f"cannot write {out}: No space left on device"
    assert out.read_bytes() == b"an older file"
    assert [p.name for p in tmp_path.iterdir()] == ["designs.nc"]


_FULL_DISK = """
import resource, sys
from brakegen import params
from brakegen.cli import main
from brakegen.studies import montecarlo
paper, limit, args = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
study = montecarlo.prepare(params.load(paper), {scatter!r}, samples=600, seed=3, mu_max=1.2, chunk=256)
montecarlo.run(study, "synchronous", parts="designs.nc.parts", collect=False)
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
sys.exit(main(["montecarlo", "--params", paper, *args, "--out", "designs.nc", "--resume"]))
"""


def test_netcdf_on_a_full_disk_is_one_line_and_a_clean_exit(tmp_path, study, in_memory):
    """A file-size limit (what a full disk looks like to the writer) hit early and at HDF5's
    last write, in a fresh interpreter: exit 2 and one line — not a crash at exit (HDF5 goes on
    flushing a failed file; see table._Scratch) — no file, no temporary, the parts kept."""
    import subprocess
    import sys

    pytest.importorskip("resource")
    table.write_netcdf(tmp_path / "whole.nc", study, in_memory)
    size = (tmp_path / "whole.nc").stat().st_size
    for limit in (size // 4, size - 1):
        folder = tmp_path / f"limit{limit}"
        folder.mkdir()
        proc = subprocess.run([sys.executable, "-c", _FULL_DISK.format(scatter=SCATTER), str(paper_params()),
                               str(limit), *ARGS], cwd=folder, capture_output=True, text=True, timeout=300)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, (limit, proc.returncode, proc.stderr[-2000:])
        assert lines[0] == "brakegen montecarlo: error: cannot write designs.nc: File too large"
        assert sorted(p.name for p in folder.iterdir()) == ["designs.nc.parts"]
