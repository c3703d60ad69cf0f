"""The write stage: the generated files plus a manifest, written atomically; or compared.

The manifest (``MANIFEST.json``) records the sha256 of every generated file and of every input
that made it (derivation sources, templates, the code generator's own sources), and the
operation count of every kernel. Names in it are relative (``derivations/arc.py``,
``templates/c_source.c.jinja``, ``brakegen/codegen/lower.py``); it carries no timestamps, paths or
versions, so regenerating from the same inputs gives the same bytes.
"""

from __future__ import annotations

import difflib
import hashlib
import json
from pathlib import Path

from brakegen.codegen.lower import LoweredKernel
from brakegen.fileio import atomic_write

MANIFEST = "MANIFEST.json"


def sha256(data: bytes | str) -> str:
    if isinstance(data, str):
        data = data.encode("utf-8")
    return hashlib.sha256(data).hexdigest()


def manifest(
    files: dict[str, str],
    inputs: dict[str, bytes],
    kernels: list[LoweredKernel],
    comment: str,
) -> str:
    """The manifest text: inputs' and outputs' sha256 (sorted by name) and per-kernel op counts."""
    data = {
        "comment": comment,
        "inputs": {name: sha256(inputs[name]) for name in sorted(inputs)},
        "outputs": {name: sha256(files[name]) for name in sorted(files)},
        "kernels": {
            k.name: {
                "inputs": k.n_inputs,
                "outputs": k.n_outputs,
                "temporaries": len(k.temporaries),
                "operations_emitted": k.ops,
                "operations_derived": k.ops_raw,
            }
            for k in kernels
        },
    }
    return json.dumps(data, indent=1, ensure_ascii=False) + "\n"


def _listed(out_dir: Path) -> list[str]:
    """Files the manifest already in ``out_dir`` lists (empty if there is none)."""
    try:
        old = json.loads((out_dir / MANIFEST).read_text(encoding="utf-8"))
        return list(old.get("outputs", {}))
    except (FileNotFoundError, ValueError):
        return []


def write(files: dict[str, str], out_dir: str | Path) -> list[Path]:
    """Write every file under ``out_dir`` (atomically); remove files an older manifest listed.

    ``files`` must contain the manifest. Only files this generator wrote before are ever removed.
    """
    out_dir = Path(out_dir)
    stale = [name for name in _listed(out_dir) if name not in files]
    written = []
    for name, text in files.items():
        path = out_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists() and path.read_bytes() == text.encode("utf-8"):
            written.append(path)  # unchanged: keep the file (and its mtime)
            continue
        written.append(atomic_write(path, text))
    for name in stale:
        (out_dir / name).unlink(missing_ok=True)
    return written


def compare(files: dict[str, str], out_dir: str | Path) -> str:
    """A unified diff of ``out_dir`` against ``files`` ('' when they match, file for file)."""
    out_dir = Path(out_dir)
    chunks = []
    names = sorted(set(files) | set(_listed(out_dir)))
    for name in names:
        path = out_dir / name
        have = path.read_text(encoding="utf-8") if path.exists() else None
        want = files.get(name)
        if have == want:
            continue
        diff = difflib.unified_diff(
            (have or "").splitlines(keepends=True),
            (want or "").splitlines(keepends=True),
            fromfile=f"committed/{name}" if have is not None else "/dev/null",
            tofile=f"regenerated/{name}" if want is not None else "/dev/null",
            n=2,
        )
        chunks.append("".join(diff) or f"{name}: differs\n")
    return "".join(chunks)
