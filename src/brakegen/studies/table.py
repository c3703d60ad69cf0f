"""The per-design table of a study as CSV, Parquet or NetCDF (written atomically, in row order).

Columns: one per scattered key (named by the key, file units), then ``mu_c`` (the smallest
onset |μ|, empty if none up to μ_max), ``unstable`` (0/1 at the design's own friction),
``growth_rate`` (largest σ there, 1/s), ``frequency_hz`` (of that mode, empty unless it grows),
then for j = 1 … k ``onset<j>_mu_c``, ``onset<j>_frequency_hz``, ``onset<j>_family`` (every
onset; paper model: one per drum order in ``model.drum_orders`` order, family "S=<S>"; Ritz:
sorted by μ_c), and under ``--sampler sobol`` a last column ``design``: "A", "B" or
"AB:<key>" (the Saltelli rows; propensity uses the A rows). A Ritz study has ``unresolved``
after ``frequency_hz``: the intervals the design's onset scan left unresolved when its budget
(``--max-evals``) ran out — 0 normally; otherwise an onset of that design may be missing or
misplaced (the paper model's batched scan has a fixed grid and no such column).

Formats, by the extension of the path (:data:`FORMATS`):

- ``.csv`` — floats as Python's shortest round-trip repr, an empty cell for "none";
- ``.parquet`` — through pandas and pyarrow (the optional extra ``brakegen[tables]``), one row
  group per chunk; "none" is a null (NaN in pandas), a missing family the empty string;
- ``.nc`` — NetCDF-4 (HDF5, through h5netcdf and h5py, the extra too; read it with
  ``xarray.open_dataset``) with one dimension ``row`` (coordinate: the row number, int64) and
  one variable per column, created in column order (names as above; floats with
  ``_FillValue`` NaN for "none"; ``unstable`` int8; families and ``design`` as UTF-8
  character arrays over a dimension ``string<n>``, n the longest label in bytes, with
  ``_Encoding = "utf-8"`` — the layout xarray itself gives strings in a NetCDF file, decoded
  back to str); the global attribute ``columns`` lists the column order, and ``title``,
  ``basis``, ``seed``, ``sampler``, ``mu_max`` say what the study was.

Every format is written chunk by chunk from the study's chunks
(:class:`~brakegen.studies.montecarlo.Parts`): memory of one chunk, whatever the study's size
(NetCDF: the dimension is sized to the study's rows up front, each chunk written into its
slice of every variable).
"""

from __future__ import annotations

import importlib.util

import numpy as np

#: Extension → (format name, the Python packages it needs beyond brakegen's own).
FORMATS = {".csv": ("CSV", ()), ".parquet": ("Parquet", ("pandas", "pyarrow")),
           ".nc": ("NetCDF", ("h5netcdf", "h5py"))}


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
    if study.basis == "ritz":
        cols.append("unresolved")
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
    ritz = study.basis == "ritz"
    for part in src.each(*_FIELDS, *(("unresolved",) if ritz else ())):
        rows = part["design"].size
        remap = np.array([index[str(x)] for x in part["family_labels"]] + [-1], dtype=np.intp)
        codes = remap[part["onset_family"]]  # this chunk's codes into the study's labels
        cols = [(key, part["values"][:, i]) for i, key in enumerate(study.keys)]
        cols += [("mu_c", part["mu_c"]), ("unstable", part["unstable"].astype(np.int8)),
                 ("growth_rate", part["growth_rate"]), ("frequency_hz", part["frequency_hz"])]
        if ritz:
            cols.append(("unresolved", part["unresolved"].astype(np.int64)))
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
                    elif name in ("unstable", "unresolved"):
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


def _attrs(study, cols: list[str]) -> dict:
    """The NetCDF file's global attributes (the column order: a reader keeps no variable order)."""
    return {"title": "brakegen montecarlo: one row per design", "columns": " ".join(cols), "basis": study.basis,
            "seed": study.seed, "sampler": study.sampler, "mu_max": study.mu_max}


def _chars(a, width: int) -> np.ndarray:
    """A str array as UTF-8 bytes, (rows, width) of 'S1' (NUL-padded: xarray strips it)."""
    return np.char.encode(a.astype(str), "utf-8").astype(f"S{width}").view("S1").reshape(-1, width)


class _Scratch:
    """A read-write binary file object for HDF5 (h5py's file-object driver) whose methods never
    raise: the first failure (an ``OSError``, or an interruption arriving in one of them) is
    kept in :attr:`error` and from then on writes are dropped.

    HDF5 does not stop at a failed write: it goes on flushing metadata (on every close, of each
    variable and of the file) and calls the driver again with the Python exception still set,
    and h5py then crashed the interpreter (SystemError, segmentation fault; h5netcdf 1.9, h5py
    3.16, a file-size limit hit at the close). With nothing raised here and the writes dropped
    (the file is discarded: :class:`~brakegen.fileio.atomic_open` removes it), every close
    succeeds; the writer raises the kept error itself (:meth:`check`).
    """

    def __init__(self, raw):
        self.raw, self.error, self.dropping = raw, None, False

    def _do(self, op, *args, default=None):
        if self.error is None:
            try:
                return op(*args)
            except BaseException as exc:  # noqa: BLE001 — kept and raised by check()
                self.error = exc
        return default

    def check(self) -> None:
        if self.error is not None:
            raise self.error

    def discard(self) -> None:
        """The file will be removed: drop every further write."""
        self.dropping = True

    def seek(self, offset, whence=0):
        return self._do(self.raw.seek, offset, whence, default=offset)

    def tell(self):
        return self._do(self.raw.tell, default=0)

    def readinto(self, buffer):
        return self._do(self.raw.readinto, buffer, default=0)

    def read(self, size=-1):  # (h5py knows a file object by read and seek)
        return self._do(self.raw.read, size, default=b"")

    def write(self, data):
        n = memoryview(data).nbytes
        return n if self.dropping else self._do(self.raw.write, data, default=n)

    def truncate(self, size=None):
        return size if self.dropping else self._do(self.raw.truncate, size, default=size)

    def flush(self):
        if not self.dropping:
            self._do(self.raw.flush)


def _close(f, scratch: _Scratch) -> None:
    """Close the h5netcdf file; if that fails, once more with the writes dropped, so that its
    close-on-delete does not retry it later (at interpreter exit, on freed objects)."""
    try:
        f.close()
    except BaseException:
        scratch.discard()
        try:
            f.close()
        except Exception:  # noqa: BLE001 — the first error is the one that propagates
            pass
        raise


def _fill(f, scratch: _Scratch, study, results, width: int) -> None:
    """Write the table into the open h5netcdf file ``f``, chunk by chunk in row order."""
    total = study.rows
    f.dimensions = {"row": total}  # preallocated: every chunk goes into its own slice
    f.create_variable("row", ("row",), "i8")
    row = 0
    for part in chunks(study, results):
        if row == 0:  # the variables, in column order, typed by the first chunk
            if any(a.dtype == object for _, a in part):
                f.dimensions[f"string{width}"] = width
            for name, a in part:
                if a.dtype == object:
                    v = f.create_variable(name, ("row", f"string{width}"), "S1")
                    v.attrs["_Encoding"] = "utf-8"
                elif a.dtype.kind == "f":
                    f.create_variable(name, ("row",), "f8", fillvalue=np.nan)
                else:
                    f.create_variable(name, ("row",), a.dtype)
        n = len(part[0][1])
        sl = slice(row, row + n)
        f.variables["row"][sl] = np.arange(row, row + n, dtype=np.int64)
        for name, a in part:
            f.variables[name][sl] = _chars(a, width) if a.dtype == object else a
        scratch.check()  # a failed write (or an interruption inside HDF5) stops here
        row += n
    if row != total:  # the study's chunks are not these results'
        raise ValueError(f"NetCDF table: {row} rows written, the study has {total}")
    f.attrs.update(_attrs(study, columns(study, results)))


def write_netcdf(path, study, results) -> None:
    """The table to ``path`` as NetCDF-4 (h5netcdf over h5py), one chunk at a time.

    The ``row`` dimension is preallocated to the study's rows and each chunk of
    :func:`chunks` is written into its slice of every variable, so memory holds one chunk
    whatever the study's size. Atomic like every brakegen output: HDF5 writes through a
    read-write file object (:class:`_Scratch`) on :class:`~brakegen.fileio.atomic_open`'s
    temporary file (mkstemp's descriptor is read-write: HDF5 reads back what it wrote), which
    replaces ``path`` only when complete; on an error or interruption it is removed.
    """
    import os

    import h5netcdf

    from brakegen.errors import OutputError
    from brakegen.fileio import atomic_open
    from brakegen.studies.montecarlo import source

    # the character dimension, fixed before the first row: the longest string a text column can
    # hold — every family is one of the source's labels (Parts' one pass over the files), every
    # design name one of these
    texts = list(source(results).labels)
    if study.sampler == "sobol":
        texts += ["A", "B"] + [f"AB:{key}" for key in study.keys]
    width = max([1] + [len(t.encode("utf-8")) for t in texts])
    try:
        with atomic_open(path) as handle, open(os.dup(handle.fileno()), "r+b", buffering=0) as raw:
            scratch = _Scratch(raw)
            try:
                f = h5netcdf.File(scratch, "w")
                try:
                    _fill(f, scratch, study, results, width)
                except BaseException:
                    scratch.discard()  # the file is removed: closing it writes nothing
                    raise
                finally:
                    _close(f, scratch)
                scratch.check()
            except BaseException as exc:
                if scratch.error is not None and exc is not scratch.error:
                    raise scratch.error from None  # the cause, not what HDF5 made of it
                raise
    except OSError as exc:  # from the file under HDF5 (atomic_open's own are OutputError already)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
