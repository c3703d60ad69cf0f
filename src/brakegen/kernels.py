"""The generated kernels at run time: M, K, A, B for any array of parameter points.

:func:`matrices` evaluates one kernel ``matrices_<field>_<family>`` of the generated package
:mod:`brakegen_kernels` (``generated/``, NumPy only) or of its C twin, compiled on first use.
No SymPy here: this is the numeric path.

Arguments of every kernel, in order (SI units; angles in radians): :data:`ARGUMENTS` —
``S`` (drum order, integer >= 2), drum ``E, rho, area, inertia, radius`` (neutral radius), then
for the trailing shoe (``ss_``) and the leading shoe (``sp_``) ``E, rho, area, inertia, radius``
(neutral radius l), ``half_arc`` (h), ``mid`` (P, drum angle of the arc middle), ``lam1``, ``lam3``.
Outputs: M, K, A (without the lining stiffness L), B (without L and the friction coefficient μ),
each ``(..., 4, 4)`` for X = [q_ss, q_sp, q_d1, q_d2].

The C backend: ``brakegen_kernels.c`` (shipped inside the package) is compiled with the system C
compiler (``$CC``, else ``cc``, ``gcc`` or ``clang``; ``-O3 -std=c99 -fPIC -shared
-ffp-contract=off``, plus ``-march=native`` where the compiler takes it; never fast-math) into
the cache folder — ``$BRAKEGEN_CACHE_DIR``, else ``$XDG_CACHE_HOME/brakegen``, else
``~/.cache/brakegen`` — under a name made from the sha256 of the source, header, compiler and
flags (and of the CPU, with ``-march=native``), so a changed kernel is rebuilt and an unchanged
one reused. If no compiler is found (or it fails), one notice goes to stderr and the NumPy
kernels are used; the numbers are the same either way.

What is loaded is verified, since a shared library runs code the moment it is opened:

- the cache folder must be this user's and writable by nobody else (it is created 0700); a
  folder that is group- or world-writable or owned by another user is refused — one notice,
  NumPy kernels — like a missing compiler (``$BRAKEGEN_CACHE_DIR`` chooses the folder as ``$CC``
  chooses the compiler, and neither is an error when unusable);
- each library ``NAME.so`` has a sidecar ``NAME.so.sha256`` (``sha256sum`` format) written after
  it; before ``dlopen`` the file is hashed and compared, and a library that is missing its
  sidecar, truncated, foreign or otherwise changed is never opened but rebuilt;
- builds go to a temporary file in the cache folder that is moved into place with
  ``os.replace`` (then the sidecar), under an advisory lock on ``.lock`` so that concurrent first
  uses build once; a reader sees no library, an old complete one or the new complete one;
- after loading, a self-check evaluates every kernel (batch and scalar entry) at fixed points
  and compares with the NumPy module to :data:`CHECK_RTOL` of each matrix's scale; a library
  with the right symbols but the wrong numbers is discarded and rebuilt once, and if the new
  build fails too (or lacks the symbols), one notice and the NumPy kernels.

A freshly built library is loaded and checked under its temporary name before it is installed,
so a bad build never enters the cache. All of this runs once per process (hash ≈ 0.05 ms,
self-check ≈ 1 ms); the result is kept.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import platform
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from brakegen.errors import InputError, OutputError

FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")
BACKENDS = ("numpy", "c")

#: Flags for the C backend. No -ffast-math; no FMA contraction, so C and NumPy round alike.
#: -O3 (not fast-math) so that GCC vectorises the block loops of the batch kernels whose trip
#: count is only known at run time (its -O2 cost model leaves them scalar); vectorised IEEE
#: arithmetic rounds exactly as the scalar one.
C_FLAGS = ("-O3", "-std=c99", "-fPIC", "-shared", "-ffp-contract=off")

#: Added when the compiler accepts it: code for the CPU the library is built on — which is the
#: user's, at first use; the cache key then includes that CPU (:func:`host_cpu`), so a cache
#: folder shared between machines never hands one machine another's library. The numbers do not
#: change: with -ffp-contract=off no FMA is formed, wider vectors round elementwise as scalars do,
#: and libm is the same library (the tests compare the two builds bit for bit).
C_NATIVE_FLAGS = ("-march=native",)

#: The environment variable that chooses the cache folder (see :func:`cache_dir`).
CACHE_ENV = "BRAKEGEN_CACHE_DIR"

_lock = threading.Lock()
_c_state: dict[str, object] = {}  # "lib": CDLL or None once tried; "notice": reason shown


def _package():
    try:
        import brakegen_kernels
    except ImportError as exc:  # a broken install, not bad input
        raise ImportError(
            "the generated package brakegen_kernels is not importable (generated/ missing from "
            "the install or PYTHONPATH; `make regenerate` writes it)"
        ) from exc
    return brakegen_kernels


def arguments() -> tuple[str, ...]:
    """The 24 argument names, in kernel order."""
    return tuple(_package().ARGUMENTS)


ARGUMENTS = (
    "S",
    "drum_E", "drum_rho", "drum_area", "drum_inertia", "drum_radius",
    "ss_E", "ss_rho", "ss_area", "ss_inertia", "ss_radius", "ss_half_arc", "ss_mid", "ss_lam1", "ss_lam3",
    "sp_E", "sp_rho", "sp_area", "sp_inertia", "sp_radius", "sp_half_arc", "sp_mid", "sp_lam1", "sp_lam3",
)  # fmt: skip  (the kernel contract; checked against the generated package in the tests)


def _check_choice(what: str, value, allowed) -> str:
    if value not in allowed:
        raise InputError(f"{what} {value!r} is not one of: {', '.join(allowed)}")
    return value


def _columns(args) -> list[np.ndarray]:
    """The 24 argument arrays, in kernel order, from a mapping or an (..., 24) array."""
    names = arguments()
    if isinstance(args, Mapping):
        unknown = [k for k in args if k not in names]
        if unknown:
            raise InputError(
                f"unknown kernel argument(s) {', '.join(map(str, unknown))}; the arguments are: {', '.join(names)}"
            )
        missing = [n for n in names if n not in args]
        if missing:
            raise InputError(f"missing kernel argument(s): {', '.join(missing)}")
        columns = [np.asarray(args[n], dtype=np.float64) for n in names]
    else:
        array = np.asarray(args, dtype=np.float64)
        if array.ndim < 1 or array.shape[-1] != len(names):
            raise InputError(
                f"kernel arguments: an array must have shape (..., {len(names)}) "
                f"(got {array.shape}), or pass a mapping name -> values"
            )
        columns = [array[..., k] for k in range(len(names))]
    try:
        np.broadcast_shapes(*(c.shape for c in columns))
    except ValueError:
        shapes = ", ".join(f"{n}{c.shape}" for n, c in zip(names, columns))
        raise InputError(f"kernel arguments do not broadcast together: {shapes}") from None
    return columns


def matrices(field: str, family: str, args, backend: str = "numpy"):
    """(M, K, A, B) of kernel ``matrices_<field>_<family>``, each ``broadcast_shape + (4, 4)``.

    ``args``: a mapping of all 24 :data:`ARGUMENTS` names to numbers or arrays (broadcast
    together), or one array of shape ``(..., 24)`` in that order. ``backend``: ``"numpy"``
    (default) or ``"c"`` (falls back to NumPy, with one notice on stderr, without a compiler).
    """
    _check_choice("field", field, FIELDS)
    _check_choice("family", family, FAMILIES)
    _check_choice("backend", backend, BACKENDS)
    columns = _columns(args)
    if backend == "c":
        lib = c_library()
        if lib is not None:
            return _matrices_c(lib, field, family, columns)
    function = _package().KERNELS[(field, family)]
    return function(*columns)


def _matrices_c(lib, field: str, family: str, columns: list[np.ndarray]):
    shape = np.broadcast_shapes(*(c.shape for c in columns))
    n = int(np.prod(shape, dtype=np.int64))
    points = np.empty((n, len(columns)), dtype=np.float64)
    for k, c in enumerate(columns):
        points[:, k] = np.broadcast_to(c, shape).reshape(n)
    out = np.empty((n, 64), dtype=np.float64)
    batch = getattr(lib, f"brakegen_matrices_{field}_{family}_batch")
    batch(n, points.ctypes.data_as(_DOUBLE_P), out.ctypes.data_as(_DOUBLE_P))
    blocks = out.reshape(shape + (4, 4, 4))
    return tuple(np.ascontiguousarray(blocks[..., b, :, :]) for b in range(4))


_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def cache_dir() -> Path:
    """Where compiled kernels live: $BRAKEGEN_CACHE_DIR, $XDG_CACHE_HOME/brakegen, ~/.cache/brakegen."""
    explicit = os.environ.get(CACHE_ENV)
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        return Path(xdg) / "brakegen"
    return Path.home() / ".cache" / "brakegen"


def c_sources() -> tuple[Path, Path]:
    """The generated C source and header shipped inside :mod:`brakegen_kernels`."""
    folder = Path(_package().__file__).resolve().parent
    return folder / "brakegen_kernels.c", folder / "brakegen_kernels.h"


def find_compiler() -> list[str] | None:
    """The C compiler command: ``$CC`` if set, else the first of cc, gcc, clang on PATH."""
    cc = os.environ.get("CC")
    if cc:
        command = shlex.split(cc)
        return command if command and shutil.which(command[0]) else None
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return [path]
    return None


def _notice(reason: str) -> None:
    print(f"brakegen: C kernels unavailable ({reason}); using the NumPy kernels", file=sys.stderr)


def host_cpu() -> str:
    """What ``-march=native`` resolves to, as far as the cache key needs it: the machine type and,
    on Linux, the first processor's identity and feature flags from /proc/cpuinfo."""
    parts = [platform.machine(), platform.processor()]
    try:
        first = Path("/proc/cpuinfo").read_text(errors="replace").strip().split("\n\n")[0]
    except OSError:
        first = ""
    for line in first.splitlines():
        key, _, value = line.partition(":")
        if key.strip() in _CPUINFO_KEYS:
            parts.append(f"{key.strip()}={value.strip()}")
    return "\n".join(parts)


_CPUINFO_KEYS = frozenset(
    {"vendor_id", "cpu family", "model", "model name", "stepping", "flags",  # x86
     "CPU implementer", "CPU architecture", "CPU variant", "CPU part", "CPU revision", "Features"}  # arm
)


def _library_path(compiler: list[str], flags: tuple[str, ...], target_dir: Path) -> Path:
    source, header = c_sources()
    digest = hashlib.sha256()
    parts = [source.read_bytes(), header.read_bytes(), " ".join(compiler).encode(), " ".join(flags).encode()]
    if C_NATIVE_FLAGS[0] in flags:
        parts.append(host_cpu().encode())
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    return target_dir / f"brakegen_kernels-{digest.hexdigest()[:20]}.so"


def _sidecar(library: Path) -> Path:
    """The file beside ``library`` that records its sha256 (``sha256sum`` format)."""
    return library.with_name(library.name + ".sha256")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _euid() -> int | None:
    """This process's user, or None where files have no POSIX owner and mode (Windows)."""
    return os.geteuid() if os.name == "posix" else None


def _private_folder(folder: Path) -> None:
    """Create ``folder`` mode 0700 if missing; raise RuntimeError if others could write into it.

    Whoever can write into the folder can plant code that :func:`c_library` would load, so a
    folder that is group- or world-writable, or owned by another user, is refused.
    """
    try:
        folder.mkdir(mode=0o700, parents=True)
        os.chmod(folder, 0o700)  # mkdir's mode is filtered by the umask
    except FileExistsError:
        pass
    except OSError as exc:
        raise RuntimeError(f"cannot create the cache folder {folder}: {exc.strerror or exc}") from None
    st = os.stat(folder)
    if not stat.S_ISDIR(st.st_mode):
        raise RuntimeError(f"the cache folder {folder} is not a folder")
    euid = _euid()
    if euid is None:
        return
    if st.st_uid != euid:
        raise RuntimeError(
            f"the cache folder {folder} is owned by uid {st.st_uid}, not by this user (uid {euid}): "
            f"refusing to load code from it; set {CACHE_ENV} to a folder of your own"
        )
    if st.st_mode & 0o022:
        raise RuntimeError(
            f"the cache folder {folder} is group- or world-writable (mode {stat.S_IMODE(st.st_mode):04o}): "
            f"refusing to load code from it; run chmod go-w on it or set {CACHE_ENV} to a private folder"
        )


def _private_file(path: Path) -> bool:
    """A regular file (not a symlink) of this user that nobody else can write."""
    st = os.lstat(path)
    euid = _euid()
    return stat.S_ISREG(st.st_mode) and (euid is None or (st.st_uid == euid and not st.st_mode & 0o022))


def _verified(library: Path) -> bool:
    """Whether ``library`` is exactly what was built: its sha256 equals the one in its sidecar."""
    try:
        if not (_private_file(library) and _private_file(_sidecar(library))):
            return False
        recorded = _sidecar(library).read_text(encoding="ascii").split()
        return bool(recorded) and recorded[0] == _sha256(library)
    except (OSError, UnicodeDecodeError):  # missing, unreadable or garbled: not verified
        return False


def _discard(library: Path) -> None:
    for path in (library, _sidecar(library)):
        try:
            path.unlink()
        except FileNotFoundError:
            pass


@contextlib.contextmanager
def _folder_lock(folder: Path, timeout: float = 120.0):
    """Serialise check-build-install between processes sharing ``folder`` (an advisory flock).

    Not needed for correctness — libraries appear by ``os.replace`` and are verified before
    ``dlopen`` — but it spares concurrent first uses a build each. A peer that holds the lock
    longer than ``timeout`` seconds (stopped, hung compiler) is not waited for.
    """
    try:
        import fcntl
    except ImportError:  # no flock (Windows)
        yield
        return
    fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o600)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    break
                time.sleep(0.05)
        yield
    finally:
        os.close(fd)  # releases the lock


def _build(compiler: list[str], flags: tuple[str, ...], library: Path, accept=None):
    """Compile into a temporary file beside ``library``, then move it into place and record its
    sha256 in the sidecar (written last: a library without a matching sidecar is rebuilt).

    ``accept(path, label)``, if given, loads and checks the new library under its temporary name
    before it is installed (a library that fails is never installed); its result is returned,
    else the installed path. Loading under a fresh name also means that the dynamic loader cannot
    hand back a library this process opened earlier under ``library``'s name.
    """
    source, _ = c_sources()
    fd, name = tempfile.mkstemp(prefix=f".{library.name}.", suffix=".tmp", dir=library.parent)
    os.close(fd)
    built = Path(name)
    try:
        command = [*compiler, *flags, f"-I{source.parent}", str(source), "-o", str(built), "-lm"]
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            first = (proc.stderr.strip().splitlines() or ["no message"])[0]
            raise RuntimeError(f"{Path(compiler[0]).name} failed: {first}")
        os.chmod(built, 0o644)  # never group-writable, whatever the umask (see _private_file)
        digest = _sha256(built)
        result = accept(built, f"the new build {library.name}") if accept is not None else library
        os.replace(built, library)
        _write_sidecar(library, digest)
        return result
    finally:
        built.unlink(missing_ok=True)  # gone already once installed


def _write_sidecar(library: Path, digest: str) -> None:
    """Write the sidecar by temporary file and ``os.replace`` (not :func:`fileio.atomic_write`:
    its mode would follow the umask, and a group-writable sidecar does not verify)."""
    fd, name = tempfile.mkstemp(prefix=f".{library.name}.", suffix=".tmp", dir=library.parent)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as handle:
            handle.write(f"{digest}  {library.name}\n")
        os.chmod(name, 0o644)
        os.replace(name, _sidecar(library))
    finally:
        Path(name).unlink(missing_ok=True)


def _candidates(compiler: list[str], folder: Path) -> tuple[tuple[tuple[str, ...], Path], ...]:
    """(flags, library path) to try, in order: native code first, then portable."""
    return tuple((flags, _library_path(compiler, flags, folder)) for flags in (C_FLAGS + C_NATIVE_FLAGS, C_FLAGS))


def _cached(compiler: list[str], folder: Path) -> Path | None:
    """A verified library of the cache, or None; unverified ones (truncated, foreign, without
    sidecar) are removed, never opened."""
    for _, library in _candidates(compiler, folder):
        if _verified(library):
            return library
        if os.path.lexists(library) or os.path.lexists(_sidecar(library)):
            _discard(library)
    return None


def _build_any(compiler: list[str], folder: Path, accept=None):
    """Build with the native flags, else (compiler refusal, or ``accept`` rejecting the result)
    with the portable ones; raises the last RuntimeError if neither works."""
    failure: RuntimeError | None = None
    for flags, library in _candidates(compiler, folder):
        try:
            return _build(compiler, flags, library, accept)
        except RuntimeError as exc:
            failure = exc
    raise failure


def compile_c(compiler: list[str], target_dir: Path | None = None) -> Path:
    """Compile the generated C into the cache (once per content hash); return the library path.

    First with :data:`C_FLAGS` + :data:`C_NATIVE_FLAGS` (the key then includes :func:`host_cpu`),
    and if the compiler refuses that, with :data:`C_FLAGS` alone; a library already built either
    way is reused (the native one first) if its sha256 matches its sidecar, else rebuilt. Raises
    RuntimeError (with the compiler's message, or why the folder is refused) if it cannot.
    """
    target_dir = cache_dir() if target_dir is None else Path(target_dir)
    _private_folder(target_dir)
    with _folder_lock(target_dir):
        return _cached(compiler, target_dir) or _build_any(compiler, target_dir)


class _Rejected(RuntimeError):
    """A library that loads but is not the kernels: foreign symbols, other ABI, other numbers."""


def _load(path: Path, label: str):
    """The library at ``path`` opened and typed; ``label`` names it in the messages."""
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        raise _Rejected(f"{label} does not load: {str(exc).rpartition(': ')[2]}") from None

    def entry(name: str, restype, argtypes):
        try:
            function = getattr(lib, name)
        except AttributeError:  # some other library
            raise _Rejected(f"{label} is not the brakegen kernels (no symbol {name})") from None
        function.restype, function.argtypes = restype, argtypes
        return function

    version = entry("brakegen_kernels_abi_version", ctypes.c_int, [])()
    if version != _package().ABI_VERSION:
        raise _Rejected(f"ABI version {version} of {label} != {_package().ABI_VERSION}")
    for field in FIELDS:
        for family in FAMILIES:
            name = f"brakegen_matrices_{field}_{family}"
            entry(name, None, [_DOUBLE_P, _DOUBLE_P])
            entry(f"{name}_batch", None, [ctypes.c_size_t, _DOUBLE_P, _DOUBLE_P])
    return lib


#: Relative tolerance (of each matrix's largest entry) of the self-check against NumPy; the two
#: backends agree to ~1e-15, so this catches wrong maths, not rounding.
CHECK_RTOL = 1e-12


def _check_points() -> np.ndarray:
    """The fixed (65, 24) points of the self-check: a realistic brake (S = 2…8, non-resonant),
    one batch block of 64 points and a tail, so both code paths of the batch kernels run."""
    lam1, lam1_sp = 2.2, 3.9
    base = np.array([
        3, 1.1e11, 7200.0, 1.2e-3, 2.5e-8, 0.12,
        2.0e11, 7850.0, 3.0e-4, 2.0e-8, 0.11, 1.2, 1.7, lam1, np.sqrt(lam1**2 - 2),
        1.9e11, 7800.0, 3.5e-4, 2.5e-8, 0.105, 1.1, -1.4, lam1_sp, np.sqrt(lam1_sp**2 - 2),
    ])  # fmt: skip
    k = np.arange(65)
    points = np.tile(base, (len(k), 1))
    points[:, 0] = 2 + k % 7
    points[:, 11] += 0.004 * k
    points[:, 12] += 0.09 * k
    points[:, 21] -= 0.07 * k
    return points


def _self_check(lib, name: str) -> None:
    """Raise _Rejected unless the library's kernels (batch and scalar entry) agree with the NumPy
    module at :func:`_check_points` to :data:`CHECK_RTOL` of each matrix's scale. ~1 ms."""
    points = _check_points()
    n = len(points)
    for field in FIELDS:
        for family in FAMILIES:
            ref = np.stack(_package().KERNELS[(field, family)](*points.T), axis=1)  # (n, 4, 4, 4)
            out = np.full((n, 64), np.nan)
            getattr(lib, f"brakegen_matrices_{field}_{family}_batch")(n, points.ctypes.data_as(_DOUBLE_P), out.ctypes.data_as(_DOUBLE_P))
            one = np.full(64, np.nan)
            getattr(lib, f"brakegen_matrices_{field}_{family}")(points[0].ctypes.data_as(_DOUBLE_P), one.ctypes.data_as(_DOUBLE_P))
            got = np.concatenate([out, one[None]]).reshape(n + 1, 4, 4, 4)
            ref = np.concatenate([ref, ref[:1]])
            scale = np.max(np.abs(ref), axis=(-2, -1), keepdims=True)
            if not np.all(np.abs(got - ref) <= CHECK_RTOL * scale):  # NaN fails too
                with np.errstate(all="ignore"):
                    worst = np.nanmax(np.abs(got - ref) / scale)
                raise _Rejected(
                    f"{name} disagrees with the NumPy kernels (matrices_{field}_{family}: error "
                    f"{worst:.1e} of the matrix scale > {CHECK_RTOL:.0e})"
                )


def _load_checked(path: Path, label: str | None = None):
    label = path.name if label is None else label
    lib = _load(path, label)
    _self_check(lib, label)
    return lib


def _open_kernels(compiler: list[str], folder: Path):
    """The verified, self-checked kernels from ``folder``, built (or rebuilt once) if need be."""
    _private_folder(folder)
    with _folder_lock(folder):
        library = _cached(compiler, folder)
        if library is not None:
            try:
                return _load_checked(library)
            except _Rejected:
                _discard(library)  # matched its sidecar yet is wrong: rebuild, once
        return _build_any(compiler, folder, accept=_load_checked)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def c_library():
    """The compiled kernels (ctypes.CDLL), or None — after one notice on stderr — if they cannot
    be had: no compiler, a compiler failure, a refused cache folder, or a library that fails its
    checks even when freshly built."""
    with _lock:
        if "lib" in _c_state:
            return _c_state["lib"]
        lib = None
        reason = "no C compiler found: set CC or install cc/gcc"
        try:
            compiler = find_compiler()
        except ValueError as exc:  # a $CC that shlex cannot split (an unbalanced quote)
            compiler, reason = None, f"CC={os.environ.get('CC', '')!r} cannot be parsed: {exc}"
        if compiler is None:
            _notice(reason)
        else:
            try:
                lib = _open_kernels(compiler, cache_dir())
            except (RuntimeError, OSError, OutputError) as exc:  # OutputError: cache not writable
                _notice(_one_line(exc))
        _c_state["lib"] = lib
        return lib


def _reset_c_backend() -> None:
    """Forget the loaded library (tests use it to exercise the first-use path again)."""
    with _lock:
        _c_state.clear()
