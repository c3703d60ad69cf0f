"""Ritz assembly of two revisions side by side, in one run: an older commit against the work tree.

``OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/ritz_assembly_revisions.py [REV] [ROUNDS]``
(REV default ``ecf96a9``, before the value-table assembler and the compiled back end; ROUNDS
default 3). REV's ``src/`` and ``generated/`` are extracted with ``git archive`` into a
temporary folder; then the two trees are measured in alternating subprocesses (old, new, old,
new, …: the machine's load hits both alike), each timing with the same snippet and the
public API only — ``ritz_quadrature.assemble`` (the baseline), ``ritz_assembly.assemble`` on
the reference brake and ``assemble_batch`` over 10⁴ designs in chunks of 250 (the designs of
``bench/ritz_assembly.py``), on its 77-coordinate basis; the work tree with each kernel back
end it has. Printed: per quantity the median over rounds of each run's CPU-time median, and the
ratios against the quadrature.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

SNIPPET = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import ritz_assembly as bench
from brakegen import params, ritz_assembly as ra, ritz_quadrature as rq

def cpu(fn, repeat, per=1):
    out = []
    for _ in range(repeat):
        t = time.process_time(); fn(); out.append(time.process_time() - t)
    return float(np.median(out)) / per

brake, layout = params.reference("paper"), bench._layout()
backends = json.loads(sys.argv[2])
rq.assemble(brake, layout)
res = {"quadrature": cpu(lambda: rq.assemble(brake, layout), 7)}
designs = bench._designs(bench.N_BATCH, seed=1)
chunks = list(bench._chunks(designs, bench.CHUNK))
for b in backends:
    kw = {} if b is None else {"backend": b}
    ra.assemble(brake, layout, **kw)
    res[f"one design [{b}]"] = cpu(lambda: ra.assemble(brake, layout, **kw), 41)
    ra.assemble_batch(chunks[0], layout, **kw)
    def batch():
        for c in chunks:  # (each chunk's System dropped before the next, as bench/ritz_assembly.py)
            ra.assemble_batch(c, layout, **kw)
    res[f"batched [{b}]"] = cpu(batch, 3, bench.N_BATCH)
print(json.dumps(res))
"""


def _extract(rev: str, folder: Path) -> None:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src", "generated", "bench"],
                             check=True, capture_output=True).stdout
    with tempfile.TemporaryFile() as handle:
        handle.write(archive)
        handle.seek(0)
        with tarfile.open(fileobj=handle) as tar:
            tar.extractall(folder, filter="data")


def _run(tree: Path, backends) -> dict:
    env = dict(os.environ, PYTHONPATH=f"{tree / 'src'}{os.pathsep}{tree / 'generated'}", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", SNIPPET, str(tree / "bench"), json.dumps(backends)], env=env,
                         check=True, capture_output=True, text=True, cwd=tree).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    rev = sys.argv[1] if len(sys.argv) > 1 else "ecf96a9"
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    sys.path.insert(0, str(ROOT / "src"))
    sys.path.insert(0, str(ROOT / "generated"))
    from brakegen import block_library

    new_backends = ["numpy"] + (["c"] if block_library.library() is not None else [])
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = Path(tmp)
        _extract(rev, old_tree)
        runs = {"old": [], "new": []}
        for _ in range(rounds):
            runs["old"].append(_run(old_tree, [None]))
            runs["new"].append(_run(ROOT, new_backends))
    med = {k: {q: float(np.median([r[q] for r in v])) for q in v[0]} for k, v in runs.items()}
    print(f"  Ritz assembly, 77 coordinates, CPU-time medians of {rounds} alternated runs per tree "
          f"({rev} = before, work tree = after); ratio = quadrature / this")
    for tree, label in (("old", f"before ({rev})"), ("new", "after (work tree)")):
        q = med[tree]["quadrature"]
        print(f"  {label}: ritz_quadrature.assemble {q * 1e3:.2f} ms")
        for name, t in med[tree].items():
            if name == "quadrature":
                continue
            unit, scale = ("us", 1e6) if name.startswith("batched") else ("ms", 1e3)
            print(f"    {name.replace('[None]', ''):<24} {t * scale:9.2f} {unit}  {q / t:8.1f}x")


if __name__ == "__main__":
    main()
