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
    lowered_per = [[lower(k) for k in c.all_kernels] for c in catalogs]
    t2 = time.perf_counter()
    seconds["lower"] = t2 - t1
    _check_distinct(catalogs, lowered_per)
    template_dir = Path(template_dir) if template_dir is not None else default_template_dir()
    if sources is None:
        sources = inputs(template_dir)
    derivation_names = tuple(n for n in sources if n.startswith("derivations/") and not n.endswith("__init__.py"))
    provenance = emit_stage.Provenance(derivations=derivation_names)
    files: dict[str, str] = {}
    for c, lowered in zip(catalogs, lowered_per):
        for name, text in emit_stage.emit(lowered, c, provenance, template_dir).items():
            if name in files:
                raise emit_stage.EmitError(f"package {c.package!r}: {name} is written by another catalog too")
            files[name] = text
    every = [k for lowered in lowered_per for k in lowered]
    files[write_stage.MANIFEST] = write_stage.manifest(
        files, sources, every, provenance.preamble("brakegen.codegen.write")
    )
    seconds["emit"] = time.perf_counter() - t2
    return Generation(files=files, kernels=every, seconds=seconds)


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
