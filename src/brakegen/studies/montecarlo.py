"""Monte-Carlo studies of squeal under parameter scatter, evaluated in chunks scheduled by Dask.

A :class:`Study` is a base brake, the scattered keys (:mod:`~brakegen.studies.distributions`),
N base points, a seed and a sampler (:mod:`~brakegen.studies.samplers`). It is cut into chunks
of whole seed blocks; :func:`evaluate_chunk` is a pure function of (study, chunk): it draws the
chunk's points from the seed alone, turns them into parameter values and evaluates the brake
model for all of them in one call (:func:`brakegen.studies.paper_batch.evaluate`, or
:func:`brakegen.studies.ritz_batch.evaluate` for ``basis = "ritz"``). So the results — bit for
bit — do not depend on the scheduler, the number of workers or the chunk size.

:func:`run` schedules the chunks with Dask: ``"synchronous"``, ``"threads"`` or
``"processes"`` (the local schedulers, ``num_workers`` = workers), or the address of a
``dask.distributed`` scheduler (``tcp://HOST:PORT``; :func:`connect` checks that it answers
before any work). With a parts folder each finished chunk is written there at once
(atomically: a chunk file is complete or absent) beside a manifest of the study; a study that
was interrupted is resumed from the chunks present, and the folder is removed once the outputs
are written (by the command). With ``collect=False`` no chunk stays in the parent's memory:
the summary and the table are read back from the folder (:class:`Parts`), a few columns or one
chunk at a time.

Per row (a design): the scattered values, every onset (μ_c = |μ| in the design's friction
direction, Hz, family label), μ_c = the smallest onset (NaN: none up to ``mu_max``), and at
the design's own friction the largest growth rate σ (1/s), the frequency of that mode (NaN
unless it grows) and whether it grows beyond the band of :mod:`brakegen.stability.band`.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakegen.errors import InputError
from brakegen.studies import samplers
from brakegen.studies.distributions import Scatter, check_support, parse_scatter

#: Largest number of base points a study accepts.
MAX_SAMPLES = 100_000_000
#: Default base points per chunk: the paper model's batched path (≈ 0.4 ms per design, a few
#: MB per thousand designs), the Ritz path (≈ 1 s per design, assembled 32 at a time).
DEFAULT_CHUNK = {"paper": 4096, "ritz": samplers.BLOCK}
LOCAL_SCHEDULERS = ("synchronous", "threads", "processes")
_GEOMETRY = ("leading.start", "leading.arc", "trailing.start", "trailing.arc")


@dataclass(frozen=True)
class Study:
    """A validated study (build it with :func:`prepare`). ``chunk``: base points per chunk, a
    multiple of :data:`~brakegen.studies.samplers.BLOCK`."""

    brake: object
    scatters: tuple[Scatter, ...]
    samples: int
    seed: int
    sampler: str = "random"
    mu_max: float = 2.0
    chunk: int = 4096
    max_evals: int | None = None  # the Ritz designs' onset scan budget (None: the scan's default)

    @property
    def keys(self) -> list[str]:
        return [s.key for s in self.scatters]

    @property
    def basis(self) -> str:
        return self.brake.model.basis

    @property
    def rows_per_point(self) -> int:
        return samplers.rows_per_point(self.sampler, len(self.scatters))

    @property
    def rows(self) -> int:
        return self.samples * self.rows_per_point

    def chunks(self) -> list[tuple[int, int]]:
        """(start, stop) base points of each chunk, in order."""
        return [(a, min(a + self.chunk, self.samples)) for a in range(0, self.samples, self.chunk)]

    def manifest(self) -> dict:
        """What identifies the study's numbers (the parts folder's ``study.json``)."""
        from brakegen import __version__

        return {"brakegen": __version__, "params_sha256": params_digest(self.brake), "basis": self.basis,
                "scatter": [f"{s.key}={s.text}" for s in self.scatters], "samples": self.samples,
                "seed": self.seed, "sampler": self.sampler, "mu_max": self.mu_max, "chunk": self.chunk, "block": samplers.BLOCK,
                "max_evals": self.max_evals}


def params_digest(brake) -> str:
    """SHA-256 (hex) of the brake's parameters: its file as :meth:`~brakegen.params.Brake.to_toml`
    writes it, without the comment lines (which name the file it came from). The study is
    identified by its numbers, not by the path they were given by: the same file under another
    name (or a copy, or other comments) is the same study; one changed value is not."""
    import hashlib

    lines = brake.to_toml().splitlines()
    body = "\n".join(line for line in lines if not line.lstrip().startswith("#"))
    return hashlib.sha256(body.encode("utf-8")).hexdigest()


def _check_values(brake, scatters) -> None:
    """Every sampled range's ends through the parameter file's checks (and, for the paper
    model, the assembly's: characteristic values, matrix magnitudes); the shoe geometry at the
    corners of its box (overlap is linear in start and arc, so the corners decide)."""
    import itertools

    from brakegen.assembly import assemble

    for s in scatters:
        try:
            brake.value(s.key)
        except InputError as exc:
            raise InputError(f"--scatter {s.key}: {exc}") from None
        for end in s.bounds:
            try:
                b = brake.with_value(s.key, end)
                if brake.model.basis == "paper":
                    assemble(b)
            except InputError as exc:
                raise InputError(f"--scatter {s.key}={s.text} (sampled range end {end:.6g}): {exc}") from None
    geo = [s for s in scatters if s.key in _GEOMETRY]
    if len(geo) > 1:
        for corner in itertools.product(*(s.bounds for s in geo)):
            b = brake
            try:
                for s, v in zip(geo, corner):
                    b = b.with_value(s.key, v)
            except InputError as exc:
                where = ", ".join(f"{s.key}={v:.6g}" for s, v in zip(geo, corner))
                raise InputError(f"--scatter at {where} (a corner of the sampled ranges): {exc}") from None


def prepare(brake, scatter: list[str], samples: int, seed: int, sampler: str = "random",
            mu_max: float = 2.0, chunk: int | None = None, max_evals: int | None = None) -> Study:
    """Parse and validate everything a study needs, before any work (InputError, one line).
    ``max_evals``: the eigen-solve budget of each Ritz design's onset scan (None: the scan's
    default); the paper model's batched scan has a fixed grid and no budget."""
    if not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise InputError(f"--samples {samples}: must be an integer in 1 … {MAX_SAMPLES}")
    if not isinstance(seed, int) or seed < 0:
        raise InputError(f"--seed {seed}: must be an integer >= 0")
    if not (isinstance(mu_max, (int, float)) and math.isfinite(mu_max) and mu_max > 0):
        raise InputError(f"--mu-max {mu_max}: must be a finite number > 0")
    from brakegen.params import SUPPORT_KEYS

    parsed = [parse_scatter(t) for t in scatter]
    seen = set()
    for s in parsed:
        if s.key in seen:
            raise InputError(f"--scatter {s.key}: given twice")
        seen.add(s.key)
        if s.key in SUPPORT_KEYS and brake.model.ritz is None:
            raise InputError(f'--scatter {s.key}: a support spring of the Ritz model (model.basis = "ritz"); '
                             f'the paper model (basis = "paper") has no supports')
        check_support(s)
    samplers.check(sampler, samples, len(parsed))
    _check_values(brake, parsed)
    if chunk is None:
        chunk = DEFAULT_CHUNK[brake.model.basis]
    if not isinstance(chunk, int) or chunk < 1:
        raise InputError(f"--chunk {chunk}: must be a positive integer")
    chunk = -(-chunk // samplers.BLOCK) * samplers.BLOCK  # whole seed blocks
    if max_evals is not None:
        if brake.model.basis != "ritz":
            raise InputError(f"--max-evals {max_evals}: applies to the Ritz model's onset scan "
                             f'(basis = "ritz"); the paper model\'s batched scan has a fixed grid')
        if isinstance(max_evals, bool) or not isinstance(max_evals, int) or max_evals < 1:
            raise InputError(f"--max-evals {max_evals}: must be an integer >= 1")
    return Study(brake, tuple(parsed), samples, seed, sampler, float(mu_max), chunk, max_evals)


def evaluate_chunk(study: Study, start: int, stop: int) -> dict:
    """The rows of base points start … stop − 1: a pure function of its arguments.

    Returns arrays: "start", "stop" (base points), "values" (rows, d), "design" (rows,) int8 —
    0 for A (every row of random/lhs), 1 for B, 2 + i for AB^(i) of the Saltelli design —,
    "onset_mu", "onset_hz" (rows, k), "onset_family" (rows, k) int16 codes into
    "family_labels" (the distinct labels, sorted; code −1: no onset slot), "mu_c",
    "growth_rate", "frequency_hz", "unstable" (rows,); Ritz also "scan_evaluations" and
    "unresolved" (rows,) of each design's onset scan (:func:`brakegen.studies.ritz_batch.evaluate`).
    """
    d = len(study.scatters)
    u = samplers.unit_points(study.sampler, study.seed, d, study.samples, start, stop)
    X = np.empty_like(u)
    for i, s in enumerate(study.scatters):
        X[:, i] = s.sample(u[:, i])
    if study.basis == "ritz":
        from brakegen.studies import ritz_batch

        out = ritz_batch.evaluate(study.brake, study.keys, X, study.mu_max, study.max_evals)
    else:
        from brakegen.studies import paper_batch

        out = paper_batch.evaluate(study.brake, study.keys, X, study.mu_max)
    labels, codes = np.unique(out.pop("onset_family"), return_inverse=True)
    codes = codes.reshape(out["onset_mu"].shape).astype(np.int16)
    if labels.size and labels[0] == "":  # the padding of a Ritz chunk: no onset there
        labels, codes = labels[1:], codes - 1
    out["family_labels"], out["onset_family"] = labels.astype("U32"), codes
    rpp = study.rows_per_point
    out["design"] = np.tile(np.arange(rpp, dtype=np.int8), stop - start)
    out["values"] = X
    with np.errstate(all="ignore"):
        mu = out["onset_mu"]
        out["mu_c"] = np.where(np.all(np.isnan(mu), axis=1), np.nan,
                               np.nanmin(np.where(np.isnan(mu), np.inf, mu), axis=1)) if mu.shape[1] else \
            np.full(len(X), np.nan)
    out["start"], out["stop"] = np.int64(start), np.int64(stop)
    return out


# ---------------------------------------------------------------------------------------------
# parts folder: one file per finished chunk, a manifest, resume


def _chunk_name(start: int, stop: int) -> str:
    return f"chunk-{start:012d}-{stop:012d}.npz"


def _save_chunk(folder: Path, result: dict) -> None:
    from brakegen.fileio import atomic_write

    buffer = io.BytesIO()
    np.savez(buffer, **result)
    atomic_write(folder / _chunk_name(int(result["start"]), int(result["stop"])), buffer.getvalue())


def _load_chunk(path: Path) -> dict | None:
    try:
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, KeyError):  # unreadable: recomputed
        return None


def open_parts(folder, study: Study, resume: bool, load: bool = True) -> dict[tuple[int, int], dict | None]:
    """Prepare the parts folder; return the chunks already finished there (resume): {(start,
    stop): the chunk's results (``load``) or None (only checked readable)}.

    Without ``resume`` an existing folder is an error (an unfinished study is there); with it,
    the folder's manifest must be this study's (the parameters by their digest, not the path
    of the file they came from: :func:`params_digest`).
    """
    from brakegen.fileio import atomic_write, make_folder

    folder = Path(folder)
    manifest = folder / "study.json"
    if folder.exists() and not resume:
        raise InputError(f"{folder}: an unfinished study is there; pass --resume to continue it "
                         f"(or remove the folder to start again)")
    mine = study.manifest()
    if folder.exists():
        try:
            theirs = json.loads(manifest.read_text())
        except (OSError, ValueError):
            raise InputError(f"{manifest}: missing or unreadable; not a study's parts folder") from None
        for key in mine:
            if theirs.get(key) != mine[key]:
                what = "the parameter values (SHA-256 of the file without comments)" if key == "params_sha256" else key
                raise InputError(f"--resume: the study in {folder} differs in {what} "
                                 f"({theirs.get(key)!r} there, {mine[key]!r} now)")
    else:
        make_folder(folder)
        atomic_write(manifest, json.dumps(mine, indent=1) + "\n")
    done = {}
    for a, b in study.chunks():
        path = folder / _chunk_name(a, b)
        if path.exists():
            got = _load_chunk(path)
            if got is not None:
                done[(a, b)] = got if load else None
    return done


class Parts:
    """The finished chunks of a study in its parts folder, read back a few arrays at a time
    (the parent's memory holds one chunk, or one column of the study, never the whole table).

    ``each(*names)`` yields, chunk by chunk in order, {name: array} of those fields
    (:func:`evaluate_chunk`'s); ``width`` (the most onsets of any design) and ``labels`` (every
    onset family, sorted) come from one pass over the files."""

    def __init__(self, folder, study: Study):
        self.folder = Path(folder)
        self.paths = [self.folder / _chunk_name(a, b) for a, b in study.chunks()]
        missing = [p.name for p in self.paths if not p.exists()]
        if missing:
            raise InputError(f"{self.folder}: chunks missing ({', '.join(missing[:3])}…); run the study (--resume)")
        self.width, labels = 0, set()
        for part in self.each("onset_mu", "family_labels"):
            self.width = max(self.width, part["onset_mu"].shape[1])
            labels.update(str(x) for x in part["family_labels"])
        self.labels = sorted(labels)

    def each(self, *names):
        for path in self.paths:
            with np.load(path, allow_pickle=False) as f:
                yield {name: f[name] for name in names}


class InMemory:
    """:class:`Parts`' interface over results already in memory (:func:`run`, :func:`assemble`)."""

    def __init__(self, results: dict):
        self.results = results
        self.width = results["onset_mu"].shape[1]
        self.labels = [str(x) for x in results["family_labels"]]

    def each(self, *names):
        yield {name: self.results[name] for name in names}


def source(results) -> "Parts | InMemory":
    """``results`` (a :class:`Parts` or the dict :func:`run` returns) as a chunk source."""
    return results if isinstance(results, (Parts, InMemory)) else InMemory(results)


# ---------------------------------------------------------------------------------------------
# scheduling


def scheduler_kind(text: str) -> str:
    """"synchronous" | "threads" | "processes" | "address" for a --scheduler value."""
    if text in LOCAL_SCHEDULERS:
        return text
    if "://" in text or (":" in text and text.rsplit(":", 1)[1].isdigit()):
        return "address"
    raise InputError(f"--scheduler {text!r}: allowed: {', '.join(LOCAL_SCHEDULERS)} or the address of a "
                     f"dask.distributed scheduler (tcp://HOST:PORT)")


def connect(address: str, timeout: float = 10.0):
    """A ``distributed.Client`` on the scheduler at ``address``; InputError if it does not answer."""
    import socket
    from urllib.parse import urlsplit

    from distributed import Client

    where = urlsplit(address if "://" in address else f"tcp://{address}")
    try:  # a refused or unroutable address fails here at once, not after the client's retries
        if where.hostname and where.port:
            socket.create_connection((where.hostname, where.port), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot reach a dask scheduler there ({exc})") from None
    try:
        return Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"--scheduler {address}: cannot reach a dask scheduler there ({reason[:160]})") from None


def run(study: Study, scheduler: str = "processes", workers: int | None = None, parts=None,
        resume: bool = False, progress=None, client=None, collect: bool = True) -> dict | None:
    """Evaluate every chunk; return the concatenated results (:func:`assemble`).

    ``scheduler``: a local scheduler's name or a dask.distributed address (``client``: an open
    :func:`connect` client for it). ``parts``: folder for the finished chunks (resume).
    ``progress(done_rows, total_rows)`` after each chunk. ``collect=False`` (needs ``parts``):
    keep no chunk in memory — each is written to ``parts`` the moment it arrives and dropped —
    and return None; read the study back with :class:`Parts`. The parent's memory then does not
    grow with the study.
    """
    import dask

    if not collect and parts is None:
        raise ValueError("run(collect=False) needs a parts folder")
    kind = scheduler_kind(scheduler)
    done = open_parts(parts, study, resume, load=collect) if parts is not None else {}
    todo = [c for c in study.chunks() if c not in done]
    rows = study.rows_per_point
    count = [sum((b - a) * rows for a, b in done)]

    def finished(result):
        key = (int(result["start"]), int(result["stop"]))
        if parts is not None:
            _save_chunk(Path(parts), result)
        done[key] = result if collect else None
        count[0] += (key[1] - key[0]) * rows
        if progress is not None:
            progress(count[0], study.rows)

    if progress is not None:
        progress(count[0], study.rows)
    if todo and kind == "address":
        from distributed import as_completed

        own = client is None
        client = connect(scheduler) if own else client
        try:
            # no list of the futures is kept: each is released (on the cluster too) once handled
            pending = as_completed([client.submit(evaluate_chunk, study, a, b, pure=False) for a, b in todo],
                                   loop=client.loop)
            for future in pending:
                finished(future.result())
                future.release()
                del future
        finally:
            if own:
                client.close()
    elif todo:
        from dask.callbacks import Callback

        class _Saver(Callback):
            def _posttask(self, key, result, dsk, state, worker_id):
                if isinstance(result, dict) and "start" in result:
                    finished(result)
                    if not collect:
                        # handed over (written): emptied in place, or dask's cache would hold
                        # every chunk until compute returns
                        result.clear()

        tasks = [dask.delayed(evaluate_chunk, pure=False)(study, a, b) for a, b in todo]
        options = {"scheduler": kind}
        if kind != "synchronous":
            options["num_workers"] = workers or os.cpu_count() or 1
        if kind == "processes":
            # one chunk per hand-over (dask batches 6 by default): chunks are large already,
            # and each is saved (and counted) the moment it returns
            options["chunksize"] = 1
        with _Saver():
            dask.compute(*tasks, **options)
    if not collect:
        return None
    return assemble([done[c] for c in study.chunks()])


def assemble(parts: list[dict]) -> dict:
    """Concatenate chunk results in order (onset columns padded to the widest chunk)."""
    k = max((p["onset_mu"].shape[1] for p in parts), default=0)

    def pad(a, fill):
        if a.shape[1] == k:
            return a
        out = np.full((a.shape[0], k), fill, dtype=a.dtype)
        out[:, :a.shape[1]] = a
        return out

    scan = ("scan_evaluations", "unresolved") if parts and "unresolved" in parts[0] else ()
    out = {name: np.concatenate([p[name] for p in parts]) for name in
           ("values", "design", "mu_c", "growth_rate", "frequency_hz", "unstable", *scan)}
    out["onset_mu"] = np.concatenate([pad(p["onset_mu"], np.nan) for p in parts])
    out["onset_hz"] = np.concatenate([pad(p["onset_hz"], np.nan) for p in parts])
    labels = sorted({str(x) for p in parts for x in p["family_labels"]})
    index = {label: i for i, label in enumerate(labels)}
    fam = []
    for p in parts:  # each chunk's codes into the study's label list (−1 stays −1)
        remap = np.array([index[str(x)] for x in p["family_labels"]] + [-1], dtype=np.int16)
        fam.append(pad(remap[p["onset_family"]], -1))
    out["onset_family"] = np.concatenate(fam) if fam else np.empty((0, k), dtype=np.int16)
    out["family_labels"] = np.array(labels, dtype="U32")
    return out

