"""brakegen montecarlo's outputs: CSV, Parquet and NetCDF hold the same table; the streamed
(parts-folder) summary and table equal the in-memory ones; --resume knows a study by its
parameters' content, not the path of their file; a missing table library is one line.

References: the study's own in-memory results (``montecarlo.run``, every chunk in memory) for the
values of each file; pandas' CSV reader, pyarrow's Parquet reader and xarray's NetCDF reader
(scipy backend) to read them back; the issue's column names.
"""

from __future__ import annotations

import json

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
    with xr.open_dataset(outs[".nc"], engine="scipy") as ds:
        assert ds.sizes["row"] == 600
        frame = ds.to_dataframe().reset_index(drop=True)
        assert sorted(frame.columns) == sorted(expected)
        _same_table(frame[ds.attrs["columns"].split(" ")], expected)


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


@pytest.mark.parametrize("ext, missing", [(".parquet", "pyarrow"), (".nc", "xarray")])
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
