"""Writing results: special targets (devices, FIFOs, links), write errors, interruptions.

Observable behaviour only: the type of the path after the run (``os.lstat``), the bytes a
reader receives, the exit status and stderr of the command line, and the folder's listing
(no ``.NAME.*.tmp`` left). The reference content is the same sweep printed on stdout.
Several tests need root (mknod, mount, chattr) and skip without it.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from brakegen import fileio
from brakegen.errors import InputError, OutputError
from conftest import assert_usage_error, paper_params

SMALL = ("sweep", "--vary", "friction=0:1:5")


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def temporaries(folder: Path) -> list[str]:
    return [name for name in listing(folder) if name.startswith(".") and name.endswith(".tmp")]


@pytest.fixture(scope="module")
def reference_csv():
    """The small sweep's CSV as printed on stdout (what every file target must receive)."""
    from brakegen.cli import main

    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main([*SMALL]) == 0
    return buffer.getvalue()


def _char_device(path: Path) -> Path:
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # the null device's numbers
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot create a character device here: {exc}")
    return path


def _mount_tmpfs(folder: Path, options: str) -> None:
    folder.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")


def _umount(folder: Path) -> None:
    subprocess.run(["umount", str(folder)], capture_output=True)


# --------------------------------------------------------------------------------------------
# item 8: special targets keep their type


def test_character_device_targets_stay_devices(cli, tmp_path):
    out = _char_device(tmp_path / "null.csv")
    plot = _char_device(tmp_path / "null.png")
    result = cli(*SMALL, "--out", out, "--plot", plot)
    assert result.status == 0, result.stderr
    for path in (out, plot):
        assert stat.S_ISCHR(os.lstat(path).st_mode), path
    assert temporaries(tmp_path) == []


def test_fifo_targets_stay_fifos_and_the_reader_gets_everything(cli, tmp_path, reference_csv):
    received = {}

    def reader(path: Path):
        with open(path, "rb") as handle:  # blocks until brakegen opens the FIFO for writing
            received[path.name] = handle.read()

    out, plot = tmp_path / "grid.csv", tmp_path / "map.png"
    threads = []
    for path in (out, plot):
        os.mkfifo(path)
        threads.append(threading.Thread(target=reader, args=(path,), daemon=True))
        threads[-1].start()
    result = cli(*SMALL, "--out", out, "--plot", plot)
    for thread in threads:
        thread.join(timeout=20)
    assert result.status == 0, result.stderr
    assert received.get("grid.csv", b"").decode() == reference_csv
    assert received.get("map.png", b"")[:8] == b"\x89PNG\r\n\x1a\n"
    for path in (out, plot):
        assert stat.S_ISFIFO(os.lstat(path).st_mode), path
    assert temporaries(tmp_path) == []


def test_symlink_is_followed_and_stays_a_link(cli, tmp_path, reference_csv):
    (tmp_path / "data").mkdir()
    real = tmp_path / "data" / "grid.csv"
    real.write_text("old\n")
    link = tmp_path / "grid.csv"
    link.symlink_to(Path("data") / "grid.csv")  # relative: read against the link's folder
    dangling = tmp_path / "new.csv"
    dangling.symlink_to(tmp_path / "data" / "new.csv")
    assert cli(*SMALL, "--out", link).status == 0
    assert cli(*SMALL, "--out", dangling).status == 0
    assert link.is_symlink() and os.readlink(link) == os.path.join("data", "grid.csv")
    assert dangling.is_symlink()
    assert real.read_text() == reference_csv
    assert (tmp_path / "data" / "new.csv").read_text() == reference_csv
    assert temporaries(tmp_path) == [] and temporaries(tmp_path / "data") == []


def test_dev_stdout_through_a_link_is_written_to_stdout(cli_subprocess, tmp_path, reference_csv):
    link = tmp_path / "out.csv"
    link.symlink_to("/dev/stdout")
    result = cli_subprocess(*SMALL, "--out", link)
    assert result.status == 0, result.stderr
    assert result.stdout == reference_csv
    assert link.is_symlink()
    assert temporaries(tmp_path) == []


def test_a_folder_target_is_an_output_error(tmp_path):
    folder = tmp_path / "report.md"
    folder.mkdir()
    with pytest.raises(OutputError, match=r"^cannot write .*report\.md: Is a directory$"):
        fileio.atomic_write(folder, "text")
    with pytest.raises(InputError, match="report.md"):  # OutputError is an InputError: exit 2
        with fileio.atomic_open(folder) as handle:
            handle.write("text")
    assert listing(tmp_path) == ["report.md"] and listing(folder) == []


def test_a_block_device_is_refused(tmp_path):
    device = tmp_path / "disk"
    try:
        os.mknod(device, stat.S_IFBLK | 0o600, os.makedev(7, 0))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot create a block device here: {exc}")
    with pytest.raises(OutputError, match="block device"):
        fileio.atomic_write(device, "text")
    assert stat.S_ISBLK(os.lstat(device).st_mode)


# --------------------------------------------------------------------------------------------
# item 9: write errors are one line, exit 2, old file untouched, no temporary file left


def test_report_md_being_a_folder(cli, tmp_path):
    # the report folder is replaced whole (report.publish): a folder whose report.md is a folder
    # is no previous report, so it is refused before any work, and kept
    (tmp_path / "report.md").mkdir()
    assert_usage_error(cli("report", "--params", paper_params(), "--out", tmp_path), "report.md", "not a brakegen report")
    assert (tmp_path / "report.md").is_dir()


def test_read_only_file_system(cli, tmp_path):
    ro = tmp_path / "ro"
    _mount_tmpfs(ro, "ro,size=1m")
    try:
        assert_usage_error(cli(*SMALL, "--out", ro / "grid.csv"), "cannot write", "grid.csv",
                           os.strerror(errno.EROFS))
        assert_usage_error(cli(*SMALL, "--plot", ro / "map.png"), "cannot write", "map.png",
                           os.strerror(errno.EROFS))
    finally:
        _umount(ro)


def test_full_disk_keeps_the_old_file(cli, tmp_path):
    full = tmp_path / "full"
    _mount_tmpfs(full, "size=64k")
    try:
        (full / "grid.csv").write_text("old\n")
        result = cli("sweep", "--params", paper_params(), "--vary", "friction=0:1:20000", "--out", full / "grid.csv", "--quiet")
        assert_usage_error(result, "cannot write", "grid.csv", os.strerror(errno.ENOSPC))
        assert listing(full) == ["grid.csv"] and (full / "grid.csv").read_text() == "old\n"
    finally:
        _umount(full)


def test_immutable_file(cli, tmp_path):
    target = tmp_path / "grid.csv"
    target.write_text("old\n")
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(target)]).returncode:
        pytest.skip("chattr +i is not available here")
    try:
        assert_usage_error(cli(*SMALL, "--out", target), "cannot write", "grid.csv",
                           os.strerror(errno.EPERM))
        assert target.read_text() == "old\n" and temporaries(tmp_path) == []
    finally:
        subprocess.run(["chattr", "-i", str(target)])


@pytest.mark.parametrize("code", [errno.EROFS, errno.ENOSPC, errno.EACCES])
def test_replace_failing_is_one_line(cli, tmp_path, monkeypatch, code):
    # The portable version of the tests above: the final rename fails as the OS would make it.
    def failing(src, dst):
        raise OSError(code, os.strerror(code), str(dst))

    monkeypatch.setattr(os, "replace", failing)
    assert_usage_error(cli(*SMALL, "--out", tmp_path / "grid.csv"), "cannot write", "grid.csv",
                       os.strerror(code))
    assert_usage_error(cli(*SMALL, "--plot", tmp_path / "map.png"), "cannot write", "map.png",
                       os.strerror(code))
    assert listing(tmp_path) == []


@pytest.mark.parametrize("path", ["/proc/version", "/sys/kernel/grid.csv"])
def test_pseudo_file_systems(cli, path):
    if not Path(path).parent.is_dir():
        pytest.skip(f"no {Path(path).parent} here")
    assert_usage_error(cli(*SMALL, "--out", path), "cannot write", path)


def test_file_size_limit(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))

    proc = subprocess.run([sys.executable, "-m", "brakegen", "sweep", "--vary", "friction=0:1:20000",
                           "--out", "grid.csv", "--quiet"], cwd=tmp_path, preexec_fn=limit,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [f"brakegen sweep: error: cannot write grid.csv: {os.strerror(errno.EFBIG)}"]
    assert listing(tmp_path) == []


def test_full_stdout(tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "brakegen", "params", "--show"], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [f"brakegen params: error: cannot write stdout: {os.strerror(errno.ENOSPC)}"]


# --------------------------------------------------------------------------------------------
# item 10: interruptions remove the temporary file; one line; 128 + signal number

LONG = ("sweep", "--vary", "friction=0:1:2000000", "--vary", "lining.E=1e8:1e9:5", "--out", "big.csv",
        "--quiet")


_STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _no_sweep_outlives_its_test():
    """A failing test must not leave its sweep running (10 million points: about a minute on
    the paper brake, hours on the embedded Ritz brake — hence --params)."""
    yield
    while _STARTED:
        proc = _STARTED.pop()
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


def _start_long_sweep(folder: Path, **kwargs) -> subprocess.Popen:
    from conftest import paper_params

    env = dict(os.environ, BRAKEGEN_CACHE_DIR=str(folder / "cache"))
    proc = subprocess.Popen([sys.executable, "-m", "brakegen", *LONG, "--params", str(paper_params())], cwd=folder,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)
    _STARTED.append(proc)
    deadline = time.monotonic() + 60
    while not temporaries(folder):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep's temporary file never appeared"
        time.sleep(0.02)
    time.sleep(0.2)  # well inside the streaming loop
    return proc


@pytest.mark.parametrize("signum, message", [
    (signal.SIGTERM, "brakegen sweep: interrupted (SIGTERM)"),
    (signal.SIGHUP, "brakegen sweep: interrupted (SIGHUP)"),
    (signal.SIGINT, "brakegen sweep: interrupted"),
])
def test_interrupted_sweep_leaves_no_temporary_file(tmp_path, signum, message):
    (tmp_path / "big.csv").write_text("old\n")
    proc = _start_long_sweep(tmp_path)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    assert err.splitlines() == [message]
    assert temporaries(tmp_path) == [] and (tmp_path / "big.csv").read_text() == "old\n"


def test_an_ignored_hangup_stays_ignored(tmp_path):
    # nohup: the caller ignores SIGHUP, so the sweep must go on (and SIGTERM still cleans up).
    proc = _start_long_sweep(tmp_path, preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    proc.send_signal(signal.SIGHUP)
    time.sleep(0.5)
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert temporaries(tmp_path) == []


def test_main_restores_the_signal_handlers(cli):
    before = {s: signal.getsignal(s) for s in fileio.INTERRUPT_SIGNALS}
    assert cli(*SMALL).status == 0
    assert {s: signal.getsignal(s) for s in fileio.INTERRUPT_SIGNALS} == before


def test_temporaries_left_by_an_interruption_are_removed(tmp_path):
    # A KeyboardInterrupt inside the block: atomic_open's own clean-up removes the file; and
    # remove_temporaries (the command line's last step) removes any a writer could not.
    with pytest.raises(KeyboardInterrupt):
        with fileio.atomic_open(tmp_path / "grid.csv") as handle:
            handle.write("partial")
            assert len(temporaries(tmp_path)) == 1
            raise KeyboardInterrupt
    assert listing(tmp_path) == []
    fd, tmp = fileio._temporary(tmp_path / "other.csv")
    os.close(fd)
    assert temporaries(tmp_path) == [Path(tmp).name]
    fileio.remove_temporaries()
    assert listing(tmp_path) == []


def test_an_unwritable_kernel_cache_still_falls_back_to_numpy(tmp_path, monkeypatch, capsys):
    # A cache that cannot be written: the C backend steps aside with one notice naming the reason.
    from brakegen import kernels

    if kernels.find_compiler() is None:
        pytest.skip("no C compiler")

    def failing(src, dst):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(dst))

    monkeypatch.setenv("BRAKEGEN_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(os, "replace", failing)
    kernels._reset_c_backend()
    try:
        assert kernels.c_library() is None
    finally:
        kernels._reset_c_backend()
    err = capsys.readouterr().err
    assert "C kernels unavailable" in err and os.strerror(errno.EROFS) in err
    assert len(err.strip().splitlines()) == 1


def test_report_folder_that_cannot_be_created(cli, tmp_path):
    ro = tmp_path / "ro"
    _mount_tmpfs(ro, "ro,size=1m")
    try:
        assert_usage_error(cli("report", "--params", paper_params(), "--out", ro / "report"), "cannot create folder", "report",
                           os.strerror(errno.EROFS))
    finally:
        _umount(ro)
