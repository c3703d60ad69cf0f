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


def _umask_mode() -> int:
    """The mode an ordinary ``open()`` would give a new file (mkstemp's is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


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
        os.chmod(tmp, _umask_mode())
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


class atomic_open:
    """``with atomic_open(path) as handle:`` — a text file that appears only when complete.

    For outputs too large to build in memory (sweeps of millions of points): lines are streamed
    to a temporary file beside ``path``, which replaces ``path`` only when the block exits
    without an exception; on an exception the temporary file is removed and ``path`` untouched.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._tmp: str | None = None
        self._handle = None

    def __enter__(self):
        directory = self.path.parent if str(self.path.parent) else Path(".")
        fd, self._tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=directory)
        self._handle = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        return self._handle

    def __exit__(self, exc_type, exc, tb):
        try:
            self._handle.flush()
            if exc_type is None:
                os.fsync(self._handle.fileno())
        finally:
            self._handle.close()
        if exc_type is None:
            os.chmod(self._tmp, _umask_mode())
            os.replace(self._tmp, self.path)
        else:
            try:
                os.unlink(self._tmp)
            except FileNotFoundError:
                pass
        return False
