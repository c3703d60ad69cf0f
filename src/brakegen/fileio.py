"""Writing results: never half-written.

Every file brakegen writes goes through :func:`atomic_write`: the content is written to a
temporary file in the target's own directory and moved into place with ``os.replace``, so a
reader (or a crash) sees either the old file or the complete new one.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically; return the path."""
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def to_json(obj) -> str:
    """The JSON text every ``--json`` output uses: 2-space indent, keys in insertion order."""
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"
