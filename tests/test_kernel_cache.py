"""The C-kernel cache under attack: what is loaded is verified, and what fails is rebuilt.

Each scenario plants something in a temporary cache folder ($BRAKEGEN_CACHE_DIR) and then runs
the C backend in a fresh interpreter, so that a crash inside ``dlopen`` (SIGBUS on a truncated
library) is a failed test, not a dead pytest. The run must then compute with the C kernels (or,
where it says so, fall back to NumPy with one notice), agree with the NumPy kernels at random
points to 1e-13 of the matrix scale, and print nothing else on stderr — no traceback.

Rebuilds go through :func:`memo_cc`, the real compiler memoised on its arguments, so that each
of them costs a file copy rather than a compilation (the runtime cannot tell the difference;
the first-use test compiles for real).
"""

from __future__ import annotations

import hashlib
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, paper_params
from test_kernels import CC

pytestmark = pytest.mark.skipif(CC is None, reason="needs a C compiler")

TESTS = Path(__file__).resolve().parent

# Computes every kernel with backend="c" and with NumPy at 40 random points (other points than
# the runtime's self-check) and prints which backend served them.
CHECK = f"""
import sys
sys.path.insert(0, {str(TESTS)!r})
import numpy as np
from brakegen import kernels
from test_kernels import KEYS, random_points, relative_error
X = random_points(40, seed=77)
for key in KEYS:
    for c, ref in zip(kernels.matrices(*key, X, backend="c"), kernels.matrices(*key, X)):
        assert relative_error(c, ref) <= 1e-13, (key, relative_error(c, ref))
print("c" if kernels.c_library() is not None else "numpy")
"""

# A library with the kernels' ABI number and entry points whose every output is 0.
ZEROS_C = r"""
#include <stddef.h>
#include <string.h>
int brakegen_kernels_abi_version(void) { return 1; }
#define KERNEL(name) \
    void brakegen_matrices_##name(const double *in, double *out) { (void)in; memset(out, 0, 64 * sizeof *out); } \
    void brakegen_matrices_##name##_batch(size_t n, const double *in, double *out) { (void)in; memset(out, 0, 64 * n * sizeof *out); }
KERNEL(paper_symmetric) KERNEL(paper_antisymmetric) KERNEL(radial_symmetric) KERNEL(radial_antisymmetric)
"""

# Some other library: none of the kernels' symbols.
FOREIGN_C = "int some_other_library(void) { return 42; }\n"


MEMO_CC = """#!{python}
import hashlib, shutil, subprocess, sys
from pathlib import Path
args = sys.argv[1:]
at = args.index("-o")
out, rest = args[at + 1], args[:at] + args[at + 2:]
memo = Path({store!r}) / hashlib.sha256("\\0".join(rest).encode()).hexdigest()
if not memo.exists():
    status = subprocess.run([{cc!r}, *args]).returncode
    if status:
        sys.exit(status)
    shutil.copyfile(out, memo)
shutil.copyfile(memo, out)
"""


@pytest.fixture(scope="module")
def memo_cc(tmp_path_factory):
    """A compiler command: the real one, run once per distinct argument list (the output path
    aside), its library copied for every later call with the same arguments."""
    folder = tmp_path_factory.mktemp("memo-cc")
    script = folder / "cc"
    script.write_text(MEMO_CC.format(python=sys.executable, store=str(folder), cc=CC))
    script.chmod(0o755)
    return str(script)


def run_check(cache: Path, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", CHECK],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
        env={**os.environ, "BRAKEGEN_CACHE_DIR": str(cache), **env},
    )  # fmt: skip


def assert_served_by_c(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    assert proc.stderr == ""
    assert proc.stdout.strip() == "c"


def compile_library(tmp_path: Path, source: str, name: str) -> Path:
    c_file = tmp_path / f"{name}.c"
    c_file.write_text(source)
    library = tmp_path / f"{name}.so"
    include = ROOT / "generated" / "brakegen_kernels"
    subprocess.run([CC, "-O1", "-fPIC", "-shared", f"-I{include}", str(c_file), "-o", str(library), "-lm"], check=True)
    return library


def cached_library(cache: Path) -> Path:
    (library,) = cache.glob("brakegen_kernels-*.so")
    return library


def sidecar(library: Path) -> Path:
    return library.with_name(library.name + ".sha256")


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def assert_cache_is_sound(cache: Path) -> None:
    """One library, its sidecar recording its true sha256, no temporary file left behind."""
    library = cached_library(cache)
    assert sidecar(library).read_text().split()[0] == sha256(library)
    assert not list(cache.glob("*.tmp"))


def plant(library: Path, replacement: Path, forge_sidecar: bool) -> None:
    """Put ``replacement`` where ``library`` was; with ``forge_sidecar`` also record its hash."""
    library.write_bytes(replacement.read_bytes())
    if forge_sidecar:
        sidecar(library).write_text(f"{sha256(library)}  {library.name}\n")


@pytest.fixture(scope="module")
def good_cache(tmp_path_factory, memo_cc):
    """A cache folder filled by a normal first use: (folder, library bytes, sidecar text)."""
    cache = tmp_path_factory.mktemp("good") / "cache"
    assert_served_by_c(run_check(cache, CC=memo_cc))
    library = cached_library(cache)
    recorded = sidecar(library).read_text() if sidecar(library).exists() else None  # (None: before the fix)
    return cache, library.name, library.read_bytes(), recorded


@pytest.fixture
def cache(tmp_path, good_cache, memo_cc, monkeypatch):
    """A private copy of the good cache for one test (and $CC the compiler that built it)."""
    monkeypatch.setenv("CC", memo_cc)
    _, name, data, recorded = good_cache
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    (folder / name).write_bytes(data)
    if recorded is not None:
        sidecar(folder / name).write_text(recorded)
    return folder


def test_first_use_records_the_hash_and_creates_a_private_folder(tmp_path):
    old = os.umask(0)  # the folder must be 0700 whatever the umask
    try:
        proc = run_check(tmp_path / "new" / "cache")
    finally:
        os.umask(old)
    assert_served_by_c(proc)
    assert stat.S_IMODE(os.stat(tmp_path / "new" / "cache").st_mode) == 0o700
    assert_cache_is_sound(tmp_path / "new" / "cache")


def truncate_to_half(library: Path) -> int:
    size = library.stat().st_size
    with open(library, "r+b") as handle:
        handle.truncate(size // 2)
    return size


def test_a_truncated_library_is_rebuilt_not_crashed_on(cache):
    library = cached_library(cache)
    size = truncate_to_half(library)
    assert_served_by_c(run_check(cache))  # SIGBUS inside dlopen before (status -7)
    assert library.stat().st_size == size
    assert_cache_is_sound(cache)


def test_the_sweep_command_survives_a_truncated_library(cache, cli_subprocess):
    """The tester's run (exit 135 before): the C backend rebuilds and agrees with NumPy."""
    truncate_to_half(cached_library(cache))
    sweep = ["sweep", "--params", str(paper_params()), "--vary", "friction=0:1:21", "--quiet"]
    c = cli_subprocess(*sweep, "--backend", "c")  # BRAKEGEN_CACHE_DIR: the planted cache
    assert c.status == 0 and c.stderr == "", (c.status, c.stderr)
    assert_cache_is_sound(cache)
    numpy_run = cli_subprocess(*sweep, "--backend", "numpy")
    assert numpy_run.status == 0

    def table(text):
        return np.genfromtxt(text.splitlines(), delimiter=",", names=True)

    a, b = table(c.stdout), table(numpy_run.stdout)
    assert a.dtype.names == b.dtype.names and np.any(b["growth_rate_S5"] > 0)  # some squeal to get right
    for name in a.dtype.names:
        np.testing.assert_allclose(a[name], b[name], rtol=1e-9, atol=1e-9, equal_nan=True)


@pytest.mark.parametrize("forge_sidecar", [False, True], ids=["stale-sidecar", "forged-sidecar"])
def test_a_foreign_library_is_replaced_without_a_traceback(cache, tmp_path, forge_sidecar):
    library = cached_library(cache)
    plant(library, compile_library(tmp_path, FOREIGN_C, "foreign"), forge_sidecar)
    assert_served_by_c(run_check(cache))
    assert_cache_is_sound(cache)


@pytest.mark.parametrize("forge_sidecar", [False, True], ids=["stale-sidecar", "forged-sidecar"])
def test_right_abi_wrong_maths_is_caught_and_rebuilt(cache, tmp_path, forge_sidecar):
    """All outputs 0 (every growth rate 0, as the tester saw): with the old sidecar the hash
    catches it; with a sidecar forged to match, the self-check against NumPy does."""
    library = cached_library(cache)
    plant(library, compile_library(tmp_path, ZEROS_C, "zeros"), forge_sidecar)
    assert_served_by_c(run_check(cache))
    assert_cache_is_sound(cache)
    assert library.read_bytes() != (tmp_path / "zeros.so").read_bytes()


def test_one_altered_coefficient_is_caught_by_the_self_check(cache, tmp_path):
    """The real kernels with one coefficient of one entry (A[0][0] of one kernel) off by 1e-6."""
    source = (ROOT / "generated" / "brakegen_kernels" / "brakegen_kernels.c").read_text()
    assert "out[32] = 4*ss_lam1" in source
    altered = source.replace("out[32] = 4*ss_lam1", "out[32] = 4.000004*ss_lam1", 1)
    library = cached_library(cache)
    plant(library, compile_library(tmp_path, altered, "altered"), forge_sidecar=True)
    assert_served_by_c(run_check(cache))
    assert_cache_is_sound(cache)
    assert library.read_bytes() != (tmp_path / "altered.so").read_bytes()


@pytest.mark.parametrize("source, why", [(ZEROS_C, "disagrees"), (FOREIGN_C, "not the brakegen kernels")],
                         ids=["wrong-maths", "foreign"])
def test_a_compiler_that_builds_the_wrong_library_falls_back_to_numpy_with_one_notice(tmp_path, source, why):
    wrong = tmp_path / "wrong.c"
    wrong.write_text(source)
    fake = tmp_path / "cc-wrong"  # compiles the wrong library, whatever it is asked to compile
    fake.write_text(f'#!/bin/sh\nout=\nwhile [ $# -gt 0 ]; do [ "$1" = -o ] && out=$2; shift; done\n'
                    f'exec {CC} -shared -fPIC {wrong} -o "$out"\n')
    fake.chmod(0o755)
    cache = tmp_path / "cache"
    proc = run_check(cache, CC=str(fake))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "numpy"
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "NumPy" in lines[0] and why in lines[0], proc.stderr
    assert not list(cache.glob("*.so")) and not list(cache.glob("*.tmp"))  # never installed


@pytest.fixture
def in_process(monkeypatch):
    from brakegen import kernels

    def use(cache: Path):
        monkeypatch.setenv("BRAKEGEN_CACHE_DIR", str(cache))
        kernels._reset_c_backend()
        return kernels

    yield use
    kernels._reset_c_backend()


def _assert_refused(kernels, capsys, *fragments):
    from test_kernels import random_points

    assert kernels.c_library() is None
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "NumPy" in lines[0], lines
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    X = random_points(5, seed=4)
    for c, ref in zip(kernels.matrices("paper", "symmetric", X, backend="c"), kernels.matrices("paper", "symmetric", X)):
        np.testing.assert_array_equal(c, ref)


@pytest.mark.parametrize("mode", [0o770, 0o707, 0o777], ids=["group", "world", "both"])
def test_a_cache_folder_others_can_write_is_refused(cache, in_process, capsys, mode):
    """Even holding a valid library with a matching sidecar: someone else could have put it there."""
    kernels = in_process(cache)
    cache.chmod(mode)
    _assert_refused(kernels, capsys, str(cache), f"{mode:04o}", "writable")


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to give the folder away")
def test_a_cache_folder_of_another_user_is_refused(cache, in_process, capsys):
    kernels = in_process(cache)
    os.chown(cache, 65534, 65534)
    _assert_refused(kernels, capsys, str(cache), "uid 65534")


def test_the_library_is_hashed_once_per_process(cache, in_process, monkeypatch):
    from test_kernels import random_points

    kernels = in_process(cache)
    calls = []
    real = kernels._sha256
    monkeypatch.setattr(kernels, "_sha256", lambda path: calls.append(path) or real(path))
    X = random_points(3, seed=2)
    for _ in range(3):
        kernels.matrices("radial", "antisymmetric", X, backend="c")
    assert calls == [cached_library(cache)]


def test_concurrent_first_uses_build_once_and_leave_a_sound_cache(tmp_path, memo_cc):
    log = tmp_path / "calls.log"
    slow = tmp_path / "cc-slow"  # a compiler slow enough that the three first uses overlap
    slow.write_text(f'#!/bin/sh\necho "$@" >> {log}\nsleep 1\nexec {memo_cc} "$@"\n')
    slow.chmod(0o755)
    cache = tmp_path / "cache"
    env = {**os.environ, "BRAKEGEN_CACHE_DIR": str(cache), "CC": str(slow)}
    procs = [subprocess.Popen([sys.executable, "-c", CHECK], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env, cwd=ROOT) for _ in range(2)]  # fmt: skip
    for proc in procs:
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0 and err == "" and out.strip() == "c", (proc.returncode, err)
    assert len(log.read_text().splitlines()) == 1  # the others waited for it, then verified it
    assert_cache_is_sound(cache)
