"""The compiled twin of the generated block kernels, optional: ``brakegen_blocks.c`` by ctypes,
with the plan executor that runs a whole assembly in C (``src/brakegen/_c/plan_executor.c``).

:mod:`brakegen.ritz_assembly` evaluates the block kernels of ``generated/brakegen_blocks`` with
NumPy; with this library it calls their C batch entries instead — the same numbers (to
round-off: the C rounds as the NumPy, no fast-math, no FMA contraction; the self-check below
holds them to :data:`CHECK_RTOL`), without NumPy's overhead per operation, which is most of the
time of one small design (each kernel is ~100 operations on arrays of tens of points). The
plan executor (:meth:`_Library.run`) goes further: given the index program the assembler builds
once per layout (``ritz_assembly._Program``), it runs the kernels, the products and the
scatter design by design in one C call, each matrix entry written once (the fused path).

Built by ``make blocks`` into ``build/brakegen_blocks.so`` of the source tree with
:data:`FLAGS` (C99, -O3 -march=native, ``-ffp-contract=off``; never fast-math), or by
:func:`build` into any path. Found at ``$BRAKEGEN_BLOCKS_LIB`` if set (empty: never), else at
``build/brakegen_blocks.so`` beside ``src/`` if present. What is loaded is checked once per
process before it is used, since a shared library runs code when it is opened and a stale
build would give other numbers:

- it must be a regular file of this user that nobody else can write, in a folder of this user
  that nobody else can write (as for the cached paper kernels, :mod:`brakegen.kernels`);
- its ABI version must be :data:`brakegen_blocks.ABI_VERSION` and it must have every kernel of
  :data:`brakegen_blocks.SIGNATURES` (a build of an older catalog lacks some);
- every kernel, at fixed points, must equal the NumPy kernel to :data:`CHECK_RTOL` of each
  output's largest value (≈ 5 ms, once);
- the plan executor, if the library has one, must have :data:`PLAN_ABI_VERSION` and run a
  small program of every operation (two designs, a real kernel) to the same bits as the
  same arithmetic in Python (:func:`_check_executor`); a library without it serves the
  kernels alone (the assembler then does the rest with NumPy).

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

#: Flags of ``make blocks`` and :func:`build`: C99, warnings as errors, -O3 for this machine's
#: instruction set, no FMA contraction and never fast-math — every kernel and every assembled
#: matrix the same to the bit as with the -O2 of the C tests (measured on the 77-coordinate
#: reference basis), 1.6× faster kernels (bench/ritz_assembly.py). A library built here is for
#: this machine (-march=native); :func:`library` checks it before use either way.
FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O3", "-march=native", "-ffp-contract=off",
         "-fPIC", "-shared")

#: Largest difference from the NumPy kernels the self-check accepts, relative to each output's
#: largest absolute value over the check points (the two round alike; 1e-13 leaves room for a
#: libm whose sin/tanh differ from NumPy's in the last bit).
CHECK_RTOL = 1e-13

#: Outputs of one :meth:`_Library.run` larger than this (bytes) are written with non-temporal
#: stores, past the caches (a batch this large evicts its first designs before anyone reads
#: them, and a streamed line is not read before it is written). Measured on the 77-coordinate
#: basis, allocator recycling memory: 250 designs (59 MB) 58 µs/design streamed, 73 not; 32
#: designs (7.6 MB) 68 and 64 — below a few L2s' worth the cached stores win.
STREAM_ABOVE = 16 * 2**20

#: The interface version of the plan executor (``brakegen_plan_abi_version``) this module calls.
PLAN_ABI_VERSION = 4

_SIZE = ctypes.c_size_t
_PTR = ctypes.c_void_p
_lock = threading.Lock()
_state: dict[str, object] = {}  # path -> _Library or None (tried); "notice": shown once


def source() -> Path:
    """The generated C source (its header beside it)."""
    return Path(brakegen_blocks.__file__).resolve().parent / "brakegen_blocks.c"


def executor_source() -> Path:
    """The plan executor's C source (hand-written, generic: ``src/brakegen/_c/plan_executor.c``)."""
    return Path(__file__).resolve().parent / "_c" / "plan_executor.c"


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
    subprocess.run([cc, *FLAGS, f"-I{src.parent}", str(src), str(executor_source()), "-o", str(target), "-lm"],
                   check=True)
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
        self.address = {kind: ctypes.cast(fn, _PTR).value for kind, (fn, _) in self.entries.items()}
        self.executor = None  # the plan executor (src/brakegen/_c/plan_executor.c), if built in
        self._kernel_tables: dict = {}
        if hasattr(self.lib, "brakegen_plan_run") and hasattr(self.lib, "brakegen_plan_abi_version"):
            version = self.lib.brakegen_plan_abi_version
            version.restype, version.argtypes = ctypes.c_int, []
            if version() != PLAN_ABI_VERSION:
                raise RuntimeError(f"plan executor ABI version {version()}, this brakegen's is {PLAN_ABI_VERSION}")
            value = ctypes.cast(self.lib.brakegen_plan_value_batch, _PTR).value  # (ritz_assembly._VALUE)
            self.address["plan_value"] = value
            run = self.lib.brakegen_plan_run
            run.restype = None
            run.argtypes = [_SIZE, _PTR, _SIZE, _SIZE, _PTR, _PTR, _PTR, _PTR, _PTR, _SIZE, _PTR, _PTR, _SIZE, _SIZE,
                            _SIZE, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, ctypes.c_int,
                            ctypes.c_int, ctypes.c_int]
            self.executor = run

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


    def run(self, program, VT: np.ndarray, outputs: tuple[np.ndarray, ...], stream: bool | None = None,
            sparse: bool = False, reuse: bool = True, scratch: dict | None = None,
            kept: np.ndarray | None = None) -> None:
        """Execute ``program`` (:class:`brakegen.ritz_assembly._Program`) for every design of the
        value table ``VT`` ((N, rows), C-contiguous, float64) into ``outputs`` (one C-contiguous
        float64 array (N, ...) per target matrix, each design's entries contiguous): one C call
        (``brakegen_plan_run``) over the designs, design after design, with this call's own
        scratch (re-entrant; ``scratch``: a dict of the caller's to keep it in between calls — one
        thread at a time). ``stream``: write the outputs with non-temporal stores (default: when
        they are larger than :data:`STREAM_ABOVE`). ``sparse``: copy out only the runs of written
        positions (the outputs hold the program's zeros already). ``reuse``: skip a kernel call
        whose value-table rows (``program.call_rows``) are bit for bit the last design's, and
        a TERMS or OUTER operation none of whose calls ran. ``kept``: a flag per output (uint8),
        set where the caller knows that output holds this program's numbers for every design
        already — its COPY is skipped."""
        table = self._kernel_tables.get(program.kinds)
        if table is None:
            table = self._kernel_tables[program.kinds] = np.array([self.address[k] for k in program.kinds],
                                                                  dtype=np.uintp)
        N = VT.shape[0]
        n_inputs = program.arguments.size  # every call's gathered inputs, each in its own part
        scratch = {} if scratch is None else scratch
        inputs, x, staging = (_room(scratch, name, size) for name, size in (
            ("inputs", n_inputs + program.max_inputs), ("x", program.x_size), ("staging", program.staging)))
        ran = scratch.get("ran")  # (a flag per call: whether it ran for the current design)
        if ran is None or ran.size < len(program.kinds):
            ran = scratch["ran"] = np.zeros(max(len(program.kinds), 1), np.uint8)
        if kept is not None:  # (held here until the call returns)
            kept = np.ascontiguousarray(kept, dtype=np.uint8)
            if kept.shape != (len(outputs),):
                raise ValueError(f"kept: one flag per output ({len(outputs)}), got shape {kept.shape}")
        bases = np.array([o.ctypes.data for o in outputs], dtype=np.uintp)
        strides = np.array([o[0].size if N else 0 for o in outputs], dtype=np.int64)
        self.executor(N, VT.ctypes.data, VT.shape[1], len(program.kinds), table.ctypes.data,
                      program.calls.ctypes.data, program.arguments.ctypes.data, program.call_rows.ctypes.data,
                      inputs.ctypes.data, n_inputs,
                      x.ctypes.data, program.constants.ctypes.data, program.constants.size,
                      program.constants_at, program.operations.shape[0], program.operations.ctypes.data,
                      program.dst.ctypes.data, program.start.ctypes.data, program.factors.ctypes.data,
                      program.lists.ctypes.data, staging.ctypes.data, bases.ctypes.data, strides.ctypes.data,
                      ran.ctypes.data, None if kept is None else kept.ctypes.data,
                      int(sum(o.nbytes for o in outputs) > STREAM_ABOVE if stream is None else stream), int(sparse), int(reuse))


def _room(scratch: dict, name: str, size: int) -> np.ndarray:
    """``scratch[name]``, at least ``size`` doubles (replaced by a larger one if smaller)."""
    a = scratch.get(name)
    if a is None or a.size < size:
        a = scratch[name] = np.empty(size)
    return a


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


def _check_executor(library: _Library) -> None:
    """The plan executor on a program of every operation — a real kernel's call, derived
    values (TERMS into x, a sum of two terms), ZERO runs (once: for the first design only),
    TERMS and a sparse and a dense OUTER block into the staging buffer, COPY to two outputs,
    streamed and not, whole and sparse (into outputs holding the zeros), one output kept (its
    COPY skipped), for four designs (the
    third with the second's kernel arguments: the call and the operations that read it skipped,
    with ``reuse``, and not) —
    against the same arithmetic in Python, to the bit (RuntimeError if not)."""
    from types import SimpleNamespace

    kind = "arc_trig_integral"
    P, n_args = 3, len(brakegen_blocks.SIGNATURES[kind]["arguments"])
    args = _check_points(kind, P)  # (arguments, points)
    rows = 2 * n_args * P
    VT = np.random.default_rng(7).uniform(0.5, 1.3, (4, rows))
    index = np.arange(n_args)[None, :] * P + np.arange(P)[:, None]  # (points, arguments) rows
    VT[:, :n_args * P] = args.reshape(-1)
    VT[1:3, :n_args * P] *= 1.1  # designs 1 and 2 the same kernel arguments (2: the kernel not rerun), 3 as 0
    n_out = len(brakegen_blocks.SIGNATURES[kind]["outputs"])
    kernel_x = P * n_out  # x = [kernel outputs (6) | derived (2) | constants (1.0, -0.5, 0.0)]
    one, half, zero = kernel_x + 2, kernel_x + 3, kernel_x + 4
    x_size = kernel_x + 5
    # derived d0 = (−0.5·o0)·o1 + o2, d1 = (o3·o4)·o5; the 3 × 4 staging (flat positions):
    # TERMS 1 = d0·o1, 11 = d1 + o0; a sparse OUTER block, rows at 4 and 8 times columns 0 and 2;
    # a dense one, row 0 times columns 2, 3; ZERO the four positions left
    dst = np.array([0, 1, 1, 11], np.int32)
    start = np.array([0, 2, 3, 4, 6], np.int32)
    factors = np.array([[half, 0, 1], [2, one, one], [3, 4, 5], [kernel_x, 1, one], [kernel_x + 1, one, one],
                        [0, one, one]], np.int32)
    sparse = [4, 8, kernel_x, kernel_x + 1, 0, 2, 1, 5, 0, 1, 2, 3]  # r, a, k, b, c (2 × 2)
    dense = [0, one, 2, 3, 2, 3, 4, 5]  # r, a, k, b, c (1 × 2)
    written = {1, 11, 4, 6, 8, 10, 2, 3}
    left = [i for i in range(12) if i not in written]
    zeros = [v for i in left for v in (i, 1)]
    runs = [1, 3, 6, 1, 8, 1, 10, 2]  # the written positions' runs (first, length): a sparse COPY's
    reads = [0]  # the calls the TERMS and OUTER operations read (with reuse: skipped when it did not run)
    lists = np.array(sparse + dense + zeros + runs + reads, np.int32)
    at = len(sparse) + len(dense) + len(zeros)
    r, always = (at + len(runs), 1), (0, -1)
    ops = np.array([(1, -1, 2, 0, 0, kernel_x, 0, 0, *r), (0, -2, len(left), 0, len(sparse) + len(dense), 0, 0, 1,
                                                           *always),
                    (1, -2, 2, 2, 0, 0, 0, 0, *r), (2, -2, 2, 2, 0, 0, 0, 0, *r), (2, -2, 1, 2, len(sparse), 0, 1, 0, *r),
                    (3, 0, 12, 0, at, 0, 4, 0, *always), (3, 1, 12, 0, at, 0, 4, 0, *always)], np.int64)
    program = SimpleNamespace(kinds=(kind,), calls=np.array([[P, n_args, 0, 0, 0, P * n_args]], np.int64),
                              arguments=np.ascontiguousarray(index.ravel(), np.int32),
                              call_rows=np.unique(index).astype(np.int32), max_inputs=P * n_args,
                              x_size=x_size, constants=np.array([1.0, -0.5, 0.0]), constants_at=one,
                              operations=ops, dst=dst, start=start, factors=factors, lists=lists, staging=12)
    wants = []
    for d in range(4):
        o = library.evaluate(kind, VT[d:d + 1], index)[:, :, 0].T.ravel()  # x's kernel part (point-major)
        x = np.concatenate([o, [0.0, 0.0], program.constants])
        x[kernel_x] = (x[half] * x[0]) * x[1] + x[2]
        x[kernel_x + 1] = (x[3] * x[4]) * x[5]
        want = np.zeros(12)
        want[1] = x[kernel_x] * x[1]
        want[11] = x[kernel_x + 1] + x[0]
        for p, (r, a) in enumerate(((4, kernel_x), (8, kernel_x + 1))):
            for q, (k, b) in enumerate(((0, 1), (2, 5))):
                want[r + k] = (x[a] * x[b]) * x[[0, 1, 2, 3][2 * p + q]]
        for q, (k, b) in enumerate(((2, 2), (3, 3))):
            want[k] = (x[one] * x[b]) * x[[4, 5][q]]
        wants.append(want)
    wants = np.array(wants).reshape(4, 3, 4)
    mask = np.zeros(12, bool)
    mask[sorted(written)] = True
    for stream, zeros_there, reuse in ((False, False, True), (True, False, True), (False, True, True),
                                       (True, True, True), (False, False, False)):
        # sparse: the outputs hold the zeros already (and NaN where the program writes)
        fill = np.where(mask.reshape(3, 4), np.nan, 0.0) if zeros_there else np.full((3, 4), np.nan)
        outputs = (np.repeat(fill[None], 4, axis=0), np.repeat(fill[None], 4, axis=0))
        library.run(program, VT, outputs, stream=stream, sparse=zeros_there, reuse=reuse)
        if not all(np.array_equal(out, wants) for out in outputs):
            raise RuntimeError("its plan executor computes other numbers than its program says")
    # kept: the second output's COPY skipped (it keeps what it holds), the first's made
    outputs = (np.full((4, 3, 4), np.nan), np.full((4, 3, 4), 7.0))
    library.run(program, VT, outputs, kept=np.array([0, 1], np.uint8))
    if not (np.array_equal(outputs[0], wants) and np.all(outputs[1] == 7.0)):
        raise RuntimeError("its plan executor does not skip the copies of the outputs it is told are kept")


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
                if lib.executor is not None:
                    _check_executor(lib)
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
