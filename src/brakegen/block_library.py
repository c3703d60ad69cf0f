"""The compiled twin of the generated block kernels, optional: ``brakegen_blocks.c`` by ctypes.

:mod:`brakegen.ritz_assembly` evaluates the block kernels of ``generated/brakegen_blocks`` with
NumPy; with this library it calls their C batch entries instead — the same numbers (to
round-off: the C rounds as the NumPy, no fast-math, no FMA contraction; the self-check below
holds them to :data:`CHECK_RTOL`), without NumPy's overhead per operation, which is most of the
time of one small design (each kernel is ~100 operations on arrays of tens of points).

Built by ``make blocks`` into ``build/brakegen_blocks.so`` of the source tree with the flags of
the C tests (:data:`FLAGS`: C99, -O2, ``-ffp-contract=off``; never fast-math), or by
:func:`build` into any path. Found at ``$BRAKEGEN_BLOCKS_LIB`` if set (empty: never), else at
``build/brakegen_blocks.so`` beside ``src/`` if present. What is loaded is checked once per
process before it is used, since a shared library runs code when it is opened and a stale
build would give other numbers:

- it must be a regular file of this user that nobody else can write, in a folder of this user
  that nobody else can write (as for the cached paper kernels, :mod:`brakegen.kernels`);
- its ABI version must be :data:`brakegen_blocks.ABI_VERSION` and it must have every kernel of
  :data:`brakegen_blocks.SIGNATURES` (a build of an older catalog lacks some);
- every kernel, at fixed points, must equal the NumPy kernel to :data:`CHECK_RTOL` of each
  output's largest value (≈ 5 ms, once).

A library that fails is not used: one notice on stderr, and the NumPy kernels (the numbers are
the same either way). Without a library nothing is said: NumPy is the default, C the option.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

import brakegen_blocks

#: The environment variable naming the library ("" turns the compiled kernels off).
LIBRARY_ENV = "BRAKEGEN_BLOCKS_LIB"

#: Flags of ``make blocks`` and :func:`build` — those of the C tests of the block kernels.
FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off", "-fPIC", "-shared")

#: Largest difference from the NumPy kernels the self-check accepts, relative to each output's
#: largest absolute value over the check points (the two round alike; 1e-13 leaves room for a
#: libm whose sin/tanh differ from NumPy's in the last bit).
CHECK_RTOL = 1e-13

_SIZE = ctypes.c_size_t
_PTR = ctypes.c_void_p
_lock = threading.Lock()
_state: dict[str, object] = {}  # path -> _Library or None (tried); "notice": shown once


def source() -> Path:
    """The generated C source (its header beside it)."""
    return Path(brakegen_blocks.__file__).resolve().parent / "brakegen_blocks.c"


_BUILT = Path(__file__).resolve().parents[2] / "build" / "brakegen_blocks.so"


def default_path() -> Path | None:
    """``$BRAKEGEN_BLOCKS_LIB`` (None if set empty), else ``build/brakegen_blocks.so`` of the
    source tree (``make blocks``)."""
    env = os.environ.get(LIBRARY_ENV)
    if env is not None:
        return Path(env) if env else None
    return _BUILT


def build(target: Path, compiler: str | None = None) -> Path:
    """Compile the generated source into ``target`` with :data:`FLAGS` (``$CC``, else cc)."""
    cc = compiler or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise RuntimeError("no C compiler (set CC)")
    src = source()
    target.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([cc, *FLAGS, f"-I{src.parent}", str(src), "-o", str(target), "-lm"], check=True)
    return target


class _Library:
    """The loaded library: :meth:`evaluate` for :func:`brakegen.ritz_assembly._evaluate`."""

    def __init__(self, path: Path):
        self.path = path
        self.lib = ctypes.CDLL(str(path))
        abi = self.lib.brakegen_blocks_abi_version
        abi.restype, abi.argtypes = ctypes.c_int, []
        if abi() != brakegen_blocks.ABI_VERSION:
            raise RuntimeError(f"ABI version {abi()}, the NumPy kernels' is {brakegen_blocks.ABI_VERSION}")
        self.entries = {}
        for kind, sig in brakegen_blocks.SIGNATURES.items():
            try:
                fn = getattr(self.lib, f"brakegen_{kind}_batch")
            except AttributeError:
                raise RuntimeError(f"no kernel {kind} (built from an older catalog)") from None
            fn.restype, fn.argtypes = None, [_SIZE, _PTR, _PTR]
            self.entries[kind] = (fn, len(sig["outputs"]))

    def evaluate(self, kind: str, VT: np.ndarray, index_t: np.ndarray) -> tuple[np.ndarray, ...]:
        """Every output of ``kind`` (its order; an array (outputs, points, N)), at the points whose
        arguments are the rows ``index_t`` ((points, arguments)) of the value table ``VT``
        ((N, rows): designs first): one C call over designs × points, the inputs one gather
        (the batch entry's layout, in[point][argument]), the outputs views of its
        out[point][output]."""
        fn, n_out = self.entries[kind]
        N, P = VT.shape[0], index_t.shape[0]
        inp = VT.take(index_t, axis=1)  # (N, P, arguments), contiguous (VT[:, index_t] is not)
        out = np.empty((N, P, n_out))
        fn(N * P, inp.ctypes.data, out.ctypes.data)
        return out.T  # (outputs, P, N): out.T[k] is output k


def _check_points(kind: str, n: int = 7) -> np.ndarray:
    """Fixed arguments (arguments, n) in the kernels' domain: angles and slot values around the
    reference brake's, equal λ's of two modes (the coincidences), integer orders."""
    names = brakegen_blocks.SIGNATURES[kind]["arguments"]
    rng = np.random.default_rng(20261216)
    rows = []
    for name in names:
        if name in ("S", "S_i", "S_j"):  # a ring's order, >= 1
            v = rng.integers(1, 8, n).astype(float)
        elif name in ("order", "frequency"):
            v = rng.integers(0, 8, n).astype(float)
        elif name in ("half_arc", "mid"):
            v = rng.uniform(0.5, 1.3, n)
        else:
            v = rng.uniform(0.2, 3.0, n)
        rows.append(v)
    out = np.array(rows)
    for stem in ("lam1", "lam3", "c", "X", "Y", "S"):  # i = j at the first two points
        if f"{stem}_i" in names and f"{stem}_j" in names:
            out[names.index(f"{stem}_j"), :2] = out[names.index(f"{stem}_i"), :2]
    return out


def _self_check(library: _Library) -> None:
    """Every kernel at :func:`_check_points` against the NumPy kernel (RuntimeError if not)."""
    for kind in brakegen_blocks.SIGNATURES:
        args = _check_points(kind)
        n_args, n = args.shape
        index = np.arange(n_args)[None, :] * n + np.arange(n)[:, None]  # rows of the flat table
        got = library.evaluate(kind, args.reshape(1, -1), index)
        want = brakegen_blocks.KERNELS[kind](*args)
        for name, g, w in zip(brakegen_blocks.SIGNATURES[kind]["outputs"], got, want):
            w = np.broadcast_to(w, (n,))
            if not np.all(np.abs(g[:, 0] - w) <= CHECK_RTOL * np.abs(w).max()):
                raise RuntimeError(f"its {kind} output {name} differs from the NumPy kernel")


def library(path: Path | None = None) -> _Library | None:
    """The checked library at ``path`` (default :func:`default_path`), or None (no library
    there, or it failed a check: one notice). Loaded and checked once per path."""
    path = default_path() if path is None else Path(path)
    if path is None:
        return None
    key = str(path)
    if key in _state:  # (one dict lookup per assembly: no lock once tried)
        return _state[key]
    with _lock:
        if key in _state:
            return _state[key]
        lib = None
        if path.exists() or os.environ.get(LIBRARY_ENV):
            try:
                from brakegen.kernels import _euid, _private_file

                folder = os.stat(path.parent)
                if not _private_file(path) or (_euid() is not None and (folder.st_uid != _euid()
                                                                         or folder.st_mode & 0o022)):
                    raise RuntimeError("not a regular file of this user in a folder of this user, "
                                       "or writable by others")
                lib = _Library(path)
                _self_check(lib)
            except (OSError, RuntimeError) as exc:
                print(f"brakegen: compiled block kernels {path} not used ({exc}); using the NumPy kernels",
                      file=sys.stderr)
                lib = None
        _state[key] = lib
        return lib


def reason(path: Path | None = None) -> str:
    """Why :func:`library` gives None, for an error message."""
    path = default_path() if path is None else Path(path)
    if path is None:
        return f"${LIBRARY_ENV} is set empty"
    if not path.exists():
        return f"{path} does not exist (run `make blocks`, or set ${LIBRARY_ENV})"
    return f"{path} failed its checks (see the notice above)"
