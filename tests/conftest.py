"""Shared fixtures: running the command line in-process and as a real subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_PAPER: list[Path] = []


@pytest.fixture(scope="session", autouse=True)
def _paper_file(tmp_path_factory):
    """The reference brake for the paper model, as a file (the embedded one is a Ritz brake)."""
    from brakegen import params

    path = tmp_path_factory.mktemp("paper") / "paper.toml"
    path.write_text(params.reference_text("paper"), encoding="utf-8")
    _PAPER.append(path)
    yield path


def paper_params() -> Path:
    """Path of the paper-model reference brake file (tests of the paper model's command line)."""
    return _PAPER[0]


@dataclass
class CliResult:
    status: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys):
    """Run ``brakegen ARGS…`` in-process; returns status, stdout and stderr."""
    from brakegen.cli import main

    def run(*args: str) -> CliResult:
        status = main([str(a) for a in args])
        captured = capsys.readouterr()
        return CliResult(status, captured.out, captured.err)

    return run


@pytest.fixture
def cli_subprocess(tmp_path):
    """Run ``python -m brakegen ARGS…`` in a fresh interpreter (cwd: a temporary folder)."""

    def run(*args: str, cwd: Path | None = None) -> CliResult:
        env = dict(os.environ)
        env.setdefault("BRAKEGEN_CACHE_DIR", str(tmp_path / "cache"))
        proc = subprocess.run(
            [sys.executable, "-m", "brakegen", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd or tmp_path,
            env=env,
            timeout=600,
        )
        return CliResult(proc.returncode, proc.stdout, proc.stderr)

    return run


def assert_usage_error(result: CliResult, *fragments: str) -> None:
    """Exit 2, exactly one line on stderr mentioning every fragment, no traceback."""
    assert result.status == 2, (result.status, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def worst_relative(got, want) -> float:
    """max over paired matrices of max |got − want| / max |want| (a matrix that should be zero:
    0 if it is, 1 if it is not) — the assemblers' comparisons with each other and the quadrature."""
    import numpy as np

    worst = 0.0
    for g, w in zip(got, want):
        g, w = np.asarray(g), np.asarray(w)
        scale = np.abs(w).max()
        worst = max(worst, np.abs(g - w).max() / scale if scale else float(np.abs(g).max() > 0))
    return worst


def weakly_held_brake():
    """A 20-coordinate Ritz brake whose leading shoe hangs on a 7 kN/m spring at its end, shoes
    undamped, drum damped: its near-rigid shoe mode (≈ 19 Hz) takes σ ∝ μ from μ ≈ 1e-4 but
    stays inside the stated band (σ ≤ 5e-8·0.01·|s|max, |s|max the basis's top) well past it
    (tests/test_montecarlo_ritz.py, tests/test_ritz_cli.py)."""
    from brakegen import params

    text = params.reference_text_with(drum_max_order=5, shoe_modes={"symmetric": 3, "antisymmetric": 0, "rigid": True},
                                      friction_at="neutral", drum="inextensible")
    b = params.loads(text, "<weakly held>")
    for key, value in {"leading.supports.start.radial": 4e9, "leading.supports.start.tangential": 0.0,
                       "leading.supports.end.radial": 0.0, "leading.supports.end.tangential": 7e3,
                       "trailing.supports.start.radial": 3e9, "trailing.supports.start.tangential": 0.0,
                       "trailing.supports.end.radial": 0.0, "trailing.supports.end.tangential": 3.7e9,
                       "model.damping.drum": 0.017}.items():
        b = b.with_value(key, value)
    return b


def pencil_real_roots(K0, K1, rtol: float = 1e-9):
    """The real μ where det(K0 + μK1) = 0 — the finite, real (|Im| ≤ rtol·|μ|) eigenvalues of the
    pencil K0 x = −μ K1 x (scipy.linalg.eigvals), sorted: where a divergence's root s passes 0,
    whatever M and C are. The divergence tests' independent reference."""
    import numpy as np
    import scipy.linalg

    w = scipy.linalg.eigvals(K0, -K1)
    return np.sort(w[np.isfinite(w) & (np.abs(w.imag) <= rtol * np.abs(w))].real)


def flicker_system():
    """A distilled brakegen/bench/hostile_inputs.py seed 71 fuzz file 26 (19 coordinates on
    5e13 N/m supports): a soft mode (λ = 1) beside stiff damped ones (1e13 … 3e13), friction
    taking the soft one through λ = 0 — det(K0 + μK1) = (1 − μ)·Πd exactly, one divergence at
    μ = 1. Near it the computed s ≈ 0 pair is round-off (√ε·|s|max ≈ 0.08 rad/s), flickering
    between real and complex, and rule 1b (a pair's D = (s1 − s2)² against its prediction)
    failed on every interval there down to 1e-9·μ: 8114 eigen-solves, the budget spent, 52
    intervals unresolved (64 s) before the fix, 239 solves after."""
    import numpy as np

    rng = np.random.default_rng(0)
    n = 6
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    d = np.array([1.0, 1e13, 1.5e13, 2e13, 2.5e13, 3e13])
    E = np.zeros((n, n))
    E[0, 0], E[0, 1], E[2, 0] = -1.0, 1e5, -1e5
    K0, K1 = Q @ np.diag(d) @ Q.T, Q @ E @ Q.T
    z = np.sqrt(d)
    z[0] = 0.0
    C = Q @ np.diag(0.02 * z) @ Q.T
    return np.eye(n), K0, K1, C, d
