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
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from brakegen.errors import InputError
from brakegen.fileio import atomic_write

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
    explicit = os.environ.get("BRAKEGEN_CACHE_DIR")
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


def _build(compiler: list[str], flags: tuple[str, ...], library: Path) -> None:
    source, _ = c_sources()
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="brakegen-cc-") as scratch:
        built = Path(scratch) / "brakegen_kernels.so"
        command = [*compiler, *flags, f"-I{source.parent}", str(source), "-o", str(built), "-lm"]
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            first = (proc.stderr.strip().splitlines() or ["no message"])[0]
            raise RuntimeError(f"{Path(compiler[0]).name} failed: {first}")
        atomic_write(library, built.read_bytes())  # readers see the old state or the whole library


def compile_c(compiler: list[str], target_dir: Path | None = None) -> Path:
    """Compile the generated C into the cache (once per content hash); return the library path.

    First with :data:`C_FLAGS` + :data:`C_NATIVE_FLAGS` (the key then includes :func:`host_cpu`),
    and if the compiler refuses that, with :data:`C_FLAGS` alone; a library already built either
    way is reused (the native one first). Raises RuntimeError (with the compiler's message) if
    compilation fails.
    """
    target_dir = cache_dir() if target_dir is None else Path(target_dir)
    native = _library_path(compiler, C_FLAGS + C_NATIVE_FLAGS, target_dir)
    plain = _library_path(compiler, C_FLAGS, target_dir)
    for library in (native, plain):
        if library.exists():
            return library
    try:
        _build(compiler, C_FLAGS + C_NATIVE_FLAGS, native)
        return native
    except RuntimeError:
        _build(compiler, C_FLAGS, plain)
        return plain


def _load(path: Path):
    lib = ctypes.CDLL(str(path))
    lib.brakegen_kernels_abi_version.restype = ctypes.c_int
    lib.brakegen_kernels_abi_version.argtypes = []
    version = lib.brakegen_kernels_abi_version()
    if version != _package().ABI_VERSION:
        raise RuntimeError(f"ABI version {version} of {path.name} != {_package().ABI_VERSION}")
    for field in FIELDS:
        for family in FAMILIES:
            name = f"brakegen_matrices_{field}_{family}"
            scalar = getattr(lib, name)
            scalar.restype = None
            scalar.argtypes = [_DOUBLE_P, _DOUBLE_P]
            batch = getattr(lib, f"{name}_batch")
            batch.restype = None
            batch.argtypes = [ctypes.c_size_t, _DOUBLE_P, _DOUBLE_P]
    return lib


def c_library():
    """The compiled kernels (ctypes.CDLL), or None — after one notice on stderr — without a compiler."""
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
                lib = _load(compile_c(compiler))
            except (RuntimeError, OSError) as exc:
                _notice(str(exc))
        _c_state["lib"] = lib
        return lib


def _reset_c_backend() -> None:
    """Forget the loaded library (tests use it to exercise the first-use path again)."""
    with _lock:
        _c_state.clear()
