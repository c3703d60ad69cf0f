"""Writing results: never half-written, never over something that is not a file.

Every file brakegen writes goes through :func:`atomic_write` (content in memory) or
:class:`atomic_open` (content streamed). What happens depends on what the path names:

- a regular file, or nothing yet: the content goes to a hidden temporary file
  ``.NAME.XXXXXXXX.tmp`` in the target's own folder and is moved into place with ``os.replace``,
  so a reader (or a crash) sees either the old file or the complete new one;
- a symbolic link: it is followed (a chain of links too) and the file it ends at is written as
  above, in *that* file's folder; the link stays a link;
- a character device, FIFO or socket (``/dev/null``, ``/dev/stdout``, a named pipe): written
  directly, opened for appending — no temporary file, no ``os.replace`` that would swap the
  device for a regular file. A stream cannot be written atomically; a reader may see a prefix.
  Paths through ``/proc/PID/fd`` (``/dev/stdout``, ``/dev/fd/N``) name an open descriptor and
  are written directly too, whatever it is open on, so a shell's ``>>`` keeps its content;
- a folder or a block device: refused, :class:`~brakegen.errors.OutputError`.

Any ``OSError`` while writing (read-only file system, full disk, file-size limit, an immutable
file, no permission) becomes :class:`~brakegen.errors.OutputError` ``cannot write PATH: reason``
— the command line's exit status 2 and one line, not a traceback; the old file is untouched and
the temporary file removed.

Temporary files in flight are recorded; :func:`remove_temporaries` removes any that an
interruption left behind (the command line calls it on the way out, after turning SIGINT,
SIGTERM, SIGHUP … into an exception that unwinds through the writers' own clean-up).
"""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from brakegen.errors import OutputError

#: Signals the command line turns into a clean exit (those that exist on this platform). They
#: are held back while a temporary file is created and recorded, so none can arrive in between.
INTERRUPT_SIGNALS = tuple(
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGXCPU")
    if hasattr(signal, name)
)

#: Temporary files created and not yet moved into place or removed.
_TEMPORARIES: set[str] = set()

_MAX_LINKS = 40  # as the kernel's own limit on a chain of symbolic links (ELOOP)


def _umask_mode() -> int:
    """The mode an ordinary ``open()`` would give a new file (mkstemp's is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _fail(path, exc: OSError, target: Path | None = None) -> OutputError:
    reason = exc.strerror or str(exc)
    followed = target is not None and str(target) != os.path.abspath(path)
    via = f" (link to {target})" if followed else ""
    return OutputError(f"cannot write {path}{via}: {reason}")


def _descriptor(path: Path) -> bool:
    """``/proc/PID/fd/N`` (what ``/dev/stdout`` and ``/dev/fd/N`` lead to): an open descriptor."""
    parts = path.parts
    return len(parts) == 5 and parts[:2] == ("/", "proc") and parts[3] == "fd"


def _resolve(path: Path) -> tuple[Path, bool]:
    """Follow symbolic links from ``path``: (the path they end at, whether to write it directly).

    Only the links themselves are followed, one at a time (not ``os.path.realpath``, which would
    turn ``/dev/stdout`` into ``/proc/PID/fd/pipe:[…]``); the folders on the way are resolved so
    that a relative link is read against its own folder.
    """
    current = Path(os.path.abspath(path))
    for _ in range(_MAX_LINKS):
        current = Path(os.path.realpath(current.parent)) / current.name
        if _descriptor(current):
            return current, True
        if not current.is_symlink():
            return current, False
        current = current.parent / os.readlink(current)
    raise OSError(errno.ELOOP, os.strerror(errno.ELOOP))


def _target(path: Path) -> tuple[Path, bool]:
    """Where to write for ``path`` and whether directly (a stream) or via a temporary file."""
    try:
        target, direct = _resolve(path)
    except OSError as exc:
        raise _fail(path, exc) from None
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target, False  # a new file (possibly at the end of a dangling link)
    except OSError as exc:
        raise _fail(path, exc, target) from None
    if stat.S_ISDIR(mode):
        raise _fail(path, IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR)), target)
    if stat.S_ISBLK(mode):
        raise OutputError(f"cannot write {path}: a block device (brakegen writes files, character "
                          "devices and FIFOs, never a disk)")
    return target, direct or not stat.S_ISREG(mode)


@contextmanager
def _signals_held():
    """Hold back :data:`INTERRUPT_SIGNALS` for the block (delivered when it ends)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPT_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _temporary(target: Path) -> tuple[int, str]:
    with _signals_held():
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        _TEMPORARIES.add(tmp)
    return fd, tmp


def _discard(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass
    except OSError:
        return  # keep it recorded: remove_temporaries tries again
    _TEMPORARIES.discard(tmp)


def _commit(tmp: str, target: Path) -> None:
    os.chmod(tmp, _umask_mode())
    os.replace(tmp, target)
    _TEMPORARIES.discard(tmp)


def remove_temporaries() -> None:
    """Remove every temporary file still in flight (left by an interrupted write)."""
    for tmp in list(_TEMPORARIES):
        _discard(tmp)


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically; return ``path``.

    Raises :class:`~brakegen.errors.OutputError` if it cannot be written (see the module notes).
    """
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    target, direct = _target(path)
    if direct:
        try:
            with open(target, "ab") as handle:
                handle.write(payload)
        except OSError as exc:
            raise _fail(path, exc, target) from None
        return path
    tmp = None
    try:
        fd, tmp = _temporary(target)
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        _commit(tmp, target)
    except BaseException as exc:
        if tmp is not None:
            _discard(tmp)
        if isinstance(exc, OSError):
            raise _fail(path, exc, target) from None
        raise
    return path


def make_folder(path: str | os.PathLike) -> Path:
    """``mkdir -p path``; an ``OSError`` becomes ``OutputError`` ``cannot create folder PATH: reason``."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create folder {path}: {exc.strerror or exc}") from None
    return path


def to_json(obj) -> str:
    """The JSON text every ``--json`` output uses: 2-space indent, keys in insertion order."""
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


class _Guarded:
    """A text handle whose write errors are :class:`OutputError` naming the path."""

    def __init__(self, handle, name, target=None, pipe_ok=False):
        self._handle, self._name, self._target, self._pipe_ok = handle, name, target, pipe_ok

    def write(self, text: str) -> int:
        try:
            return self._handle.write(text)
        except OSError as exc:
            raise self._failed(exc) from None

    def flush(self) -> None:  # print(..., flush=True) calls it
        try:
            self._handle.flush()
        except OSError as exc:
            raise self._failed(exc) from None

    def _failed(self, exc: OSError) -> Exception:
        if self._pipe_ok:
            drop(self._handle)
            if isinstance(exc, BrokenPipeError):
                return exc
        return _fail(self._name, exc, self._target)

    def __getattr__(self, name):
        return getattr(self._handle, name)


def guarded(handle, name: str = "stdout"):
    """``handle`` (an open text file, e.g. ``sys.stdout``) with write errors as ``cannot write NAME``.

    A closed pipe stays ``BrokenPipeError``: the command line treats ``brakegen … | head`` as
    success. After either, the handle's descriptor is dropped (see :func:`drop`).
    """
    return _Guarded(handle, name, pipe_ok=True)


def drop(handle) -> None:
    """Point ``handle``'s descriptor at the null device: after a failed write to stdout, the
    interpreter's own flush at exit would fail again (and print an "Exception ignored" trace)."""
    try:
        fd = handle.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (captured in tests)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


class atomic_open:
    """``with atomic_open(path) as handle:`` — a text file that appears only when complete.

    For outputs too large to build in memory (sweeps of millions of points): lines are streamed
    to a temporary file beside the target, which replaces it only when the block exits without
    an exception; on an exception the temporary file is removed and the target untouched. A
    device or FIFO is written directly (see the module notes). Write errors, in the block or
    when the file is completed, are :class:`~brakegen.errors.OutputError`.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._target: Path | None = None
        self._tmp: str | None = None
        self._handle = None

    def __enter__(self):
        self._target, direct = _target(self.path)
        try:
            if direct:
                self._handle = open(self._target, "a", encoding="utf-8", newline="\n")
            else:
                fd, self._tmp = _temporary(self._target)
                self._handle = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        except BaseException as exc:
            if self._tmp is not None:
                _discard(self._tmp)
            if isinstance(exc, OSError):
                raise _fail(self.path, exc, self._target) from None
            raise
        return _Guarded(self._handle, self.path, self._target)

    def __exit__(self, exc_type, exc, tb):
        try:
            try:
                self._handle.flush()
                if exc_type is None and self._tmp is not None:
                    os.fsync(self._handle.fileno())
            finally:
                self._handle.close()
            if exc_type is None and self._tmp is not None:
                _commit(self._tmp, self._target)
        except BaseException as error:
            if self._tmp is not None:
                _discard(self._tmp)
            if isinstance(error, OSError):
                if exc_type is None:
                    raise _fail(self.path, error, self._target) from None
                return False  # the block's own exception says more than a failed flush
            raise
        if exc_type is not None and self._tmp is not None:
            _discard(self._tmp)
        return False
