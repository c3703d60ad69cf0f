"""derive → lower → emit → write: the whole code generator as one function of its inputs.

:func:`generate` returns the text of every generated file (manifest included) without touching
the disk; ``python -m brakegen.codegen --out DIR`` writes it (see :mod:`brakegen.codegen.__main__`).
Inputs are found from the imported packages, never from the current directory: the derivations
package ``derivations`` (importable from the project root), whose ``catalogs()`` returns the
:class:`~brakegen.codegen.spec.Catalog` objects to emit (one generated package each; adding a
package is adding a catalog to that list), and ``templates/`` next to it.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from brakegen.codegen import emit as emit_stage
from brakegen.codegen import write as write_stage
from brakegen.codegen.lower import LoweredKernel, lower
from brakegen.codegen.spec import Catalog


@dataclass
class Generation:
    files: dict[str, str]
    kernels: list[LoweredKernel]
    seconds: dict[str, float] = field(default_factory=dict)


def _package_dir(name: str) -> Path:
    module = importlib.import_module(name)
    return Path(module.__file__).resolve().parent


def default_template_dir() -> Path:
    """``templates/`` of the project the derivations come from."""
    return _package_dir("derivations").parent / "templates"


def _sources(directory: Path, prefix: str, pattern: str) -> dict[str, bytes]:
    out = {}
    for path in sorted(directory.rglob(pattern)):
        if "__pycache__" in path.parts or not path.is_file():
            continue
        out[f"{prefix}/{path.relative_to(directory).as_posix()}"] = path.read_bytes()
    return out


def inputs(template_dir: Path) -> dict[str, bytes]:
    """Every file the output depends on, by relative name: derivations, templates, the generator."""
    found = {}
    found.update(_sources(_package_dir("derivations"), "derivations", "*.py"))
    found.update(_sources(template_dir, "templates", "*.jinja"))
    found.update(_sources(Path(__file__).resolve().parent, "brakegen/codegen", "*.py"))
    return found


def derive() -> list[Catalog]:
    """The catalogs of the derivations package: ``derivations.catalogs()`` (a list, each one
    generated package), or ``[derivations.catalog()]`` for a package that defines only that."""
    module = importlib.import_module("derivations")
    catalogs = list(module.catalogs()) if hasattr(module, "catalogs") else [module.catalog()]
    for c in catalogs:
        if not isinstance(c, Catalog):
            raise TypeError(f"derivations returned {type(c).__name__}, not a Catalog")
    return catalogs


def generate(
    catalog: Catalog | Sequence[Catalog] | None = None,
    template_dir: str | Path | None = None,
    sources: dict[str, bytes] | None = None,
) -> Generation:
    """Run every stage on ``catalog`` — one :class:`Catalog` or a sequence of them, each its own
    package (by default :func:`derive`'s) — and write one manifest for them all.

    The packages must not collide: distinct package names, kernel names unique across all of them
    (the C entry points ``brakegen_<kernel>`` share one namespace when linked together) and at
    most one appendix. ``sources`` (name → bytes) are the inputs the manifest records; by default
    :func:`inputs`.
    """
    seconds = {}
    t0 = time.perf_counter()
    if catalog is None:
        catalogs = derive()
    elif isinstance(catalog, Catalog):
        catalogs = [catalog]
    else:
        catalogs = list(catalog)
    t1 = time.perf_counter()
    seconds["derive"] = t1 - t0
    lowered_per, contexts_per = _lower_all(catalogs)
    t2 = time.perf_counter()
    seconds["lower"] = t2 - t1
    _check_distinct(catalogs, lowered_per)
    template_dir = Path(template_dir) if template_dir is not None else default_template_dir()
    if sources is None:
        sources = inputs(template_dir)
    derivation_names = tuple(n for n in sources if n.startswith("derivations/") and not n.endswith("__init__.py"))
    provenance = emit_stage.Provenance(derivations=derivation_names)
    files: dict[str, str] = {}
    for c, lowered, contexts in zip(catalogs, lowered_per, contexts_per):
        for name, text in emit_stage.emit(lowered, c, provenance, template_dir, contexts).items():
            if name in files:
                raise emit_stage.EmitError(f"package {c.package!r}: {name} is written by another catalog too")
            files[name] = text
    every = [k for lowered in lowered_per for k in lowered]
    files[write_stage.MANIFEST] = write_stage.manifest(
        files, sources, every, provenance.preamble("brakegen.codegen.write")
    )
    seconds["emit"] = time.perf_counter() - t2
    return Generation(files=files, kernels=every, seconds=seconds)


#: Worker processes of the lower stage (lowering and printing each kernel is independent of the
#: others; results are joined in catalog order, so the output does not depend on the number).
WORKERS = 2

# The kernels of the generation being lowered, for forked workers (inherited, not pickled).
_JOBS: list[tuple[Catalog, int]] = []


def _lower_job(index: int) -> tuple[LoweredKernel, dict]:
    catalog, n = _JOBS[index]
    k = lower(catalog.all_kernels[n])
    return k, emit_stage.kernel_context(k, catalog, n)


def _lower_all(catalogs: list[Catalog]) -> tuple[list[list[LoweredKernel]], list[list[dict]]]:
    """Every kernel lowered, with its printed template context, per catalog in order: in
    :data:`WORKERS` forked processes (each kernel one task, the results in task order), or in
    this process where ``fork`` is unavailable."""
    global _JOBS
    jobs = [(c, n) for c in catalogs for n in range(len(c.all_kernels))]
    workers = min(WORKERS, os.cpu_count() or 1, len(jobs))
    if workers > 1 and "fork" in multiprocessing.get_all_start_methods():
        _JOBS = jobs
        try:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                results = pool.map(_lower_job, range(len(jobs)), chunksize=1)
        finally:
            _JOBS = []
    else:
        _JOBS = jobs
        try:
            results = [_lower_job(i) for i in range(len(jobs))]
        finally:
            _JOBS = []
    out_k: list[list[LoweredKernel]] = [[] for _ in catalogs]
    out_c: list[list[dict]] = [[] for _ in catalogs]
    where = {id(c): i for i, c in enumerate(catalogs)}
    for (c, _), (k, context) in zip(jobs, results):
        out_k[where[id(c)]].append(k)
        out_c[where[id(c)]].append(context)
    return out_k, out_c


def _check_distinct(catalogs: list[Catalog], lowered_per: list[list[LoweredKernel]]) -> None:
    packages = [c.package for c in catalogs]
    if len(set(packages)) != len(packages):
        raise emit_stage.EmitError(f"a package is generated twice: {', '.join(packages)}")
    owner: dict[str, str] = {}
    for c, lowered in zip(catalogs, lowered_per):
        for k in lowered:
            if k.name in owner and owner[k.name] != c.package:
                raise emit_stage.EmitError(f"kernel {k.name!r} is in both {owner[k.name]!r} and {c.package!r}")
            owner[k.name] = c.package
    if sum(c.appendix is not None for c in catalogs) > 1:
        raise emit_stage.EmitError("more than one catalog has an appendix (appendix.md is one file)")
