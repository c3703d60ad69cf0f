"""The per-design table of a study as CSV, Parquet or NetCDF (written atomically, in row order).

Columns: one per scattered key (named by the key, file units), then ``mu_c`` (the smallest
onset |μ|, empty if none up to μ_max), ``unstable`` (0/1 at the design's own friction),
``growth_rate`` (largest σ there, 1/s), ``frequency_hz`` (of that mode, empty unless it grows),
then for j = 1 … k ``onset<j>_mu_c``, ``onset<j>_frequency_hz``, ``onset<j>_family`` (every
onset; paper model: one per drum order in ``model.drum_orders`` order, family "S=<S>"; Ritz:
sorted by μ_c), and under ``--sampler sobol`` a last column ``design``: "A", "B" or
"AB:<key>" (the Saltelli rows; propensity uses the A rows).

Formats, by the extension of the path (:data:`FORMATS`):

- ``.csv`` — floats as Python's shortest round-trip repr, an empty cell for "none";
- ``.parquet`` — through pandas and pyarrow (the optional extra ``brakegen[tables]``), one row
  group per chunk; "none" is a null (NaN in pandas), a missing family the empty string;
- ``.nc`` — NetCDF (classic format, through xarray and scipy's netCDF writer: no HDF5 library)
  with one dimension ``row`` (the row number) and one variable per column (names as above,
  families as strings, NaN for "none", ``unstable`` int8; the global attribute ``columns``
  lists the column order); the table is built in memory first.

CSV and Parquet are written chunk by chunk from the study's chunks
(:class:`~brakegen.studies.montecarlo.Parts`): memory of one chunk, whatever the study's size.
"""

from __future__ import annotations

import importlib.util

import numpy as np

#: Extension → (format name, the Python packages it needs beyond brakegen's own).
FORMATS = {".csv": ("CSV", ()), ".parquet": ("Parquet", ("pandas", "pyarrow")),
           ".nc": ("NetCDF", ("pandas", "xarray"))}


def table_format(path: str) -> str:
    """The extension of ``path`` that selects its format (InputError: another one, or a format
    whose library is not installed — named, with the extra that installs it)."""
    from brakegen.errors import InputError

    ext = next((e for e in FORMATS if str(path).lower().endswith(e)), None)
    if ext is None:
        raise InputError(f"--out {path}: allowed extensions: {', '.join(FORMATS)}")
    name, needs = FORMATS[ext]
    missing = [m for m in needs if importlib.util.find_spec(m) is None]
    if missing:
        raise InputError(f"--out {path}: {name} needs the Python package {' and '.join(missing)}, which is not "
                         f"installed (pip install 'brakegen[tables]')")
    return ext


def columns(study, results) -> list[str]:
    from brakegen.studies.montecarlo import source

    cols = list(study.keys) + ["mu_c", "unstable", "growth_rate", "frequency_hz"]
    for j in range(source(results).width):
        cols += [f"onset{j + 1}_mu_c", f"onset{j + 1}_frequency_hz", f"onset{j + 1}_family"]
    if study.sampler == "sobol":
        cols.append("design")
    return cols


_FIELDS = ("values", "design", "mu_c", "growth_rate", "frequency_hz", "unstable", "onset_mu", "onset_hz",
           "onset_family", "family_labels")


def chunks(study, results):
    """The table chunk by chunk: a list of (column name, array) per chunk, columns in
    :func:`columns` order (floats with NaN for "none", ``unstable`` int8, families and
    ``design`` as str arrays, a missing family "")."""
    from brakegen.studies.montecarlo import source

    src = source(results)
    k = src.width
    labels = np.array(list(src.labels) + [""], dtype=object)  # code −1 (no onset slot): ""
    index = {label: i for i, label in enumerate(src.labels)}
    names = np.array(["A", "B"] + [f"AB:{key}" for key in study.keys], dtype=object)
    for part in src.each(*_FIELDS):
        rows = part["design"].size
        remap = np.array([index[str(x)] for x in part["family_labels"]] + [-1], dtype=np.intp)
        codes = remap[part["onset_family"]]  # this chunk's codes into the study's labels
        cols = [(key, part["values"][:, i]) for i, key in enumerate(study.keys)]
        cols += [("mu_c", part["mu_c"]), ("unstable", part["unstable"].astype(np.int8)),
                 ("growth_rate", part["growth_rate"]), ("frequency_hz", part["frequency_hz"])]
        width = part["onset_mu"].shape[1]
        for j in range(k):
            have = j < width
            cols += [(f"onset{j + 1}_mu_c", part["onset_mu"][:, j] if have else np.full(rows, np.nan)),
                     (f"onset{j + 1}_frequency_hz", part["onset_hz"][:, j] if have else np.full(rows, np.nan)),
                     (f"onset{j + 1}_family", labels[codes[:, j]] if have else np.full(rows, "", dtype=object))]
        if study.sampler == "sobol":
            cols.append(("design", names[part["design"].astype(np.intp)]))
        yield cols


def write(path, study, results) -> None:
    """The table to ``path`` in the format of its extension (atomic: complete or absent). A
    device or FIFO (``/dev/stdout``) is written as CSV."""
    from pathlib import Path

    p = Path(path)
    if p.exists() and not p.is_file():
        return write_csv(path, study, results)
    ext = table_format(path)
    {".csv": write_csv, ".parquet": write_parquet, ".nc": write_netcdf}[ext](path, study, results)


def _num(a) -> list[str]:
    return ["" if x != x else repr(x) for x in np.asarray(a, dtype=float).tolist()]


def write_csv(path, study, results, block: int = 16384) -> None:
    """The table to ``path`` as CSV (atomic: complete or absent)."""
    from brakegen.fileio import atomic_open

    with atomic_open(path) as handle:
        handle.write(",".join(columns(study, results)) + "\n")
        for cols in chunks(study, results):
            total = len(cols[0][1])
            for lo in range(0, total, block):
                sl = slice(lo, min(lo + block, total))
                cells = []
                for name, a in cols:
                    if a.dtype == object:
                        cells.append([str(x) for x in a[sl].tolist()])
                    elif name == "unstable":
                        cells.append([str(int(x)) for x in a[sl].tolist()])
                    else:
                        cells.append(_num(a[sl]))
                handle.write("".join(",".join(row) + "\n" for row in zip(*cells)))


def _frame(cols):
    import pandas as pd

    return pd.DataFrame({name: (a.astype(str) if a.dtype == object else a) for name, a in cols})


def write_parquet(path, study, results) -> None:
    """The table to ``path`` as Parquet (pandas → pyarrow; one row group per chunk)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from brakegen.fileio import atomic_open

    with atomic_open(path) as handle:
        handle.flush()
        out = handle.buffer  # the text handle's byte stream: nothing is written as text
        writer = None
        for cols in chunks(study, results):
            t = pa.Table.from_pandas(_frame(cols), preserve_index=False)
            if writer is None:
                writer = pq.ParquetWriter(out, t.schema)
            writer.write_table(t.cast(writer.schema))
        if writer is not None:
            writer.close()
        out.flush()


def write_netcdf(path, study, results) -> None:
    """The table to ``path`` as NetCDF (pandas → xarray → scipy's netCDF3 writer)."""
    import pandas as pd

    from brakegen.fileio import atomic_write

    frame = pd.concat([_frame(cols) for cols in chunks(study, results)], ignore_index=True)
    frame.index.name = "row"
    ds = frame.to_xarray()
    # the column order (a NetCDF file's variables have none a reader keeps), space-separated
    ds.attrs.update({"title": "brakegen montecarlo: one row per design", "columns": " ".join(frame.columns),
                     "basis": study.basis,
                     "seed": study.seed, "sampler": study.sampler, "mu_max": study.mu_max})
    atomic_write(path, ds.to_netcdf(engine="scipy"))
