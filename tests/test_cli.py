"""The command line's process-wide defaults (brakegen.cli)."""

from __future__ import annotations

import os
import subprocess
import sys


def _env_after_import(**preset: str) -> list[str]:
    """The BLAS thread variables a fresh interpreter sees after importing the command line and
    then NumPy (the order the ``brakegen`` script imports them), starting from ``preset``."""
    from brakegen.cli import BLAS_THREAD_VARIABLES

    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    env.update(preset)
    code = ("import os, sys, brakegen.cli; assert 'numpy' not in sys.modules; import numpy; "
            f"print(' '.join(os.environ.get(k, '-') for k in {BLAS_THREAD_VARIABLES!r}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_blas_runs_single_threaded_unless_the_caller_says_otherwise():
    """Unset, the BLAS thread variables are 1 before NumPy (hence BLAS) is first imported —
    brakegen's small eigen-solves gain nothing from threads and lose much on a busy machine
    (the figures in brakegen.cli); a caller's own setting is kept."""
    assert _env_after_import() == ["1", "1", "1"]
    assert _env_after_import(OPENBLAS_NUM_THREADS="3", MKL_NUM_THREADS="2") == ["3", "1", "2"]
