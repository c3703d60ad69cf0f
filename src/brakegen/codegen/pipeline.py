"""derive → lower → emit → write: the whole code generator as one function of its inputs.

:func:`generate` returns the text of every generated file (manifest included) without touching
the disk; ``python -m brakegen.codegen --out DIR`` writes it (see :mod:`brakegen.codegen.__main__`).
Inputs are found from the imported packages, never from the current directory: the derivations
package ``derivations`` (importable from the project root), whose ``catalog()`` returns the
:class:`~brakegen.codegen.spec.Catalog` to emit, and ``templates/`` next to it.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass, field
from pathlib import Path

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


def derive() -> Catalog:
    """The catalog of the derivations package: ``derivations.catalog()``."""
    catalog = importlib.import_module("derivations").catalog()
    if not isinstance(catalog, Catalog):
        raise TypeError(f"derivations.catalog() returned {type(catalog).__name__}, not a Catalog")
    return catalog


def generate(
    catalog: Catalog | None = None,
    template_dir: str | Path | None = None,
    sources: dict[str, bytes] | None = None,
) -> Generation:
    """Run every stage on ``catalog`` (by default ``derivations.catalog()``).

    ``sources`` (name → bytes) are the inputs the manifest records; by default :func:`inputs`.
    """
    seconds = {}
    t0 = time.perf_counter()
    if catalog is None:
        catalog = derive()
    t1 = time.perf_counter()
    seconds["derive"] = t1 - t0
    lowered = [lower(k) for k in catalog.all_kernels]
    t2 = time.perf_counter()
    seconds["lower"] = t2 - t1
    template_dir = Path(template_dir) if template_dir is not None else default_template_dir()
    if sources is None:
        sources = inputs(template_dir)
    derivation_names = tuple(n for n in sources if n.startswith("derivations/") and not n.endswith("__init__.py"))
    provenance = emit_stage.Provenance(derivations=derivation_names)
    files = emit_stage.emit(lowered, catalog, provenance, template_dir)
    files[write_stage.MANIFEST] = write_stage.manifest(
        files, sources, lowered, provenance.preamble("brakegen.codegen.write")
    )
    seconds["emit"] = time.perf_counter() - t2
    return Generation(files=files, kernels=lowered, seconds=seconds)
