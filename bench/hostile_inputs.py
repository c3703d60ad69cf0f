"""Hostile inputs to the Ritz brake's commands: every bad input exits 2 with one error line.

Each case is a parameter file (the embedded Ritz reference brake on a small basis, one value
made hostile) or a command line, run in-process through :func:`brakegen.cli.main`. A case is
"bad" (must exit 2 with exactly one stderr line ``brakegen <cmd>: error: …`` naming the key)
or "ok" (must exit 0, no traceback, no NaN/inf in stdout, stderr only warning lines). Anything
else — a traceback, another status, a second line, a time-out, a half-written output — is a
fault and is printed.

Run alone: ``PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/hostile_inputs.py
[CATEGORY …] [SEED]`` (~2 min for every category; SEED: the fuzz files' draw, default 5).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import signal
import sys
import tempfile
import time
import tomllib
from pathlib import Path

TIMEOUT_S = 60


class TimedOut(Exception):
    pass


def _on_alarm(signum, frame):
    raise TimedOut()


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def dumps(doc: dict) -> str:
    """A TOML text of ``doc``: scalar keys of each top-level table, then sub-tables as [a.b]."""
    out = []

    def table(name, d):
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict) or k not in ("ritz", "supports")}
        subs = {k: v for k, v in d.items() if k not in scalars}
        out.append(f"[{name}]")
        for k, v in scalars.items():
            out.append(f"{k} = {toml_value(v)}")
        for k, v in subs.items():
            table(f"{name}.{k}", v)

    for name, d in doc.items():
        if isinstance(d, dict):
            table(name, d)
        else:
            out.insert(0, f"{name} = {toml_value(d)}")
    return "\n".join(out) + "\n"


def base_doc() -> dict:
    """The embedded Ritz brake on a small basis (drum orders 0…4, 2 modes per family)."""
    from brakegen import params

    doc = tomllib.loads(params.reference_text())
    doc["model"]["ritz"]["drum_max_order"] = 4
    doc["model"]["ritz"]["shoe_modes"] = {"symmetric": 2, "antisymmetric": 2, "rigid": True}
    return doc


def setkey(doc: dict, dotted: str, value) -> dict:
    import copy

    doc = copy.deepcopy(doc)
    parts = dotted.split(".")
    d = doc
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    if value is DELETE:
        d.pop(parts[-1], None)
    else:
        d[parts[-1]] = value
    return doc


DELETE = object()


def run(argv: list[str]) -> tuple[int | str, str, str, float]:
    from brakegen import cli

    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(TIMEOUT_S)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = cli.main(argv)
    except TimedOut:
        rc = "timeout"
    except BaseException as exc:  # noqa: BLE001 - a traceback is the fault we look for
        import traceback

        rc = f"traceback {type(exc).__name__}: {exc}"
        err.write(traceback.format_exc())
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return rc, out.getvalue(), err.getvalue(), time.perf_counter() - t0


_NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|NaN|Infinity)(?![A-Za-z_])")


def check(case, expect, argv, cmd, tmp: Path) -> str | None:
    rc, out, err, dt = run(argv)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if expect == "bad":
        errs = [ln for ln in lines if ln.startswith(f"brakegen {cmd}: error: ")]
        if rc != 2 or len(lines) != 1 or len(errs) != 1:
            return f"{case}: expected exit 2 + one error line, got {rc!r} ({dt:.1f} s), stderr {err.strip()[-600:]!r}"
        leftovers = [p for p in tmp.rglob("*") if ".tmp" in p.name or p.name.startswith(".")]
        if leftovers:
            return f"{case}: temporary files left: {leftovers}"
        return None
    if rc != 0:
        return f"{case}: expected exit 0, got {rc!r} ({dt:.1f} s), stderr {err.strip()[-600:]!r}"
    bad_err = [ln for ln in lines if not ln.startswith(f"brakegen {cmd}: warning: ") and "%" not in ln
               and not ln.startswith("\r")]
    if bad_err:
        return f"{case}: stderr not only warnings: {bad_err[:3]!r}"
    if cmd != "sweep" and _NONFINITE.search(out):  # sweep: frequency NaN where nothing grows (documented)
        return f"{case}: non-finite number in output: {out[:400]!r}"
    return None


def file_cases(doc):
    """(category, case, expect, doc) — one hostile value each."""
    nums = [("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf), ("neg", -1.0), ("zero", 0.0),
            ("str", "1e9"), ("bool", True), ("list", [1.0]), ("table", {"a": 1})]
    positive = ["drum.E", "drum.rho", "drum.braking_radius", "drum.wall", "drum.length", "shoe.E", "shoe.rho",
                "shoe.area", "shoe.inertia", "shoe.radius", "lining.E", "lining.thickness", "lining.width",
                "lining.contact_radius", "leading.radius", "trailing.E"]
    for key in positive:
        for name, v in nums:
            yield "positive keys", f"{key}={name}", "bad", setkey(doc, key, v)
    for key in ["leading.arc", "trailing.arc", "leading.start", "trailing.start"]:
        for name, v in nums[:3] + [("str", "90"), ("huge", 1e9)]:
            yield "angles", f"{key}={name}", "bad", setkey(doc, key, v)
    for v in [0.0, -5.0, 360.0, 400.0]:
        yield "angles", f"leading.arc={v}", "bad", setkey(doc, "leading.arc", v)
    yield "angles", "overlap 0+190/180", "bad", setkey(doc, "leading.arc", 190.0)
    yield "angles", "overlap trailing inside leading", "bad", setkey(setkey(doc, "trailing.start", 10.0), "trailing.arc", 20.0)
    yield "angles", "arcs 200+170", "bad", setkey(setkey(setkey(doc, "leading.arc", 200.0), "trailing.start", 200.0),
                                                  "trailing.arc", 170.0)
    yield "angles", "single arc 200 alone-fits", "ok", setkey(setkey(setkey(doc, "leading.arc", 200.0),
                                                               "trailing.start", 210.0), "trailing.arc", 140.0)
    yield "angles", "touching ends", "ok", setkey(doc, "leading.arc", 180.0)
    # [model.ritz]
    R = "model.ritz"
    for v in [-1, 201, 1000, 2.5, "4", True, math.nan, [4]]:
        yield "ritz basis", f"drum_max_order={v!r}", "bad", setkey(doc, f"{R}.drum_max_order", v)
    for v in [[], [0, 0], [-1], [0, 1.5], "0-4", [201], list(range(202)), [True]]:
        d = setkey(setkey(doc, f"{R}.drum_max_order", DELETE), f"{R}.drum_orders", v)
        yield "ritz basis", f"drum_orders={str(v)[:30]}", "bad", d
    yield "ritz basis", "both drum_orders and max", "bad", setkey(doc, f"{R}.drum_orders", [0, 1])
    yield "ritz basis", "neither drum_orders nor max", "bad", setkey(doc, f"{R}.drum_max_order", DELETE)
    for fam in ("symmetric", "antisymmetric"):
        for v in [-1, 51, 1.0, "2", math.inf]:
            yield "ritz basis", f"shoe_modes.{fam}={v!r}", "bad", setkey(doc, f"{R}.shoe_modes.{fam}", v)
    yield "ritz basis", "shoe_modes.rigid=1", "bad", setkey(doc, f"{R}.shoe_modes.rigid", 1)
    yield "ritz basis", "shoe_modes.extra", "bad", setkey(doc, f"{R}.shoe_modes.flexural", 3)
    yield "ritz basis", "shoe_modes=3", "bad", setkey(doc, f"{R}.shoe_modes", 3)
    # zero shoe modes, orders 0 only, single order — valid but small
    yield "ritz basis", "0 shoe modes, rigid", "ok", setkey(doc, f"{R}.shoe_modes", {"symmetric": 0, "antisymmetric": 0})
    yield "ritz basis", "0 shoe modes, no rigid", "ok", setkey(doc, f"{R}.shoe_modes",
                                                              {"symmetric": 0, "antisymmetric": 0, "rigid": False})
    yield "ritz basis", "drum orders [0]", "ok", setkey(doc, f"{R}.drum_max_order", 0)
    yield "ritz basis", "drum orders [7] only", "ok", setkey(setkey(doc, f"{R}.drum_max_order", DELETE),
                                                            f"{R}.drum_orders", [7])
    yield "ritz basis", "inextensible orders [0,1]", "ok", setkey(setkey(setkey(doc, f"{R}.drum_max_order", DELETE),
                                                                 f"{R}.drum_orders", [0, 1]), f"{R}.drum", "inextensible")
    yield "ritz basis", "inextensible, max 1, 0 modes, no rigid", "bad", setkey(setkey(setkey(
        doc, f"{R}.drum_max_order", 1), f"{R}.drum", "inextensible"), f"{R}.shoe_modes",
        {"symmetric": 0, "antisymmetric": 0, "rigid": False})
    # huge bases: must be refused (or run quickly), never hours
    yield "huge basis", "drum_max_order=200 modes 50", "bad-or-fast", setkey(setkey(
        doc, f"{R}.drum_max_order", 200), f"{R}.shoe_modes", {"symmetric": 50, "antisymmetric": 50})
    yield "huge basis", "drum_max_order=200", "bad-or-fast", setkey(doc, f"{R}.drum_max_order", 200)
    yield "huge basis", "shoe modes 50/50", "bad-or-fast", setkey(doc, f"{R}.shoe_modes", {"symmetric": 50, "antisymmetric": 50})
    yield "huge basis", "drum_orders [200]", "bad-or-fast", setkey(setkey(doc, f"{R}.drum_max_order", DELETE),
                                                                   f"{R}.drum_orders", [200])
    for v in ["elastic", 1, None]:
        if v is not None:
            yield "ritz options", f"drum={v!r}", "bad", setkey(doc, f"{R}.drum", v)
    for v in ["contact", 0, True]:
        yield "ritz options", f"friction_at={v!r}", "bad", setkey(doc, f"{R}.friction_at", v)
    for v in [0.0, -1.0, math.nan, math.inf, "1e4", 2e9, True]:
        yield "ritz options", f"f_max={v!r}", "bad", setkey(doc, f"{R}.f_max", v)
    for v in [1.0, 1e-3, 50.0]:
        yield "ritz options", f"f_max tiny={v}", "ok", setkey(doc, f"{R}.f_max", v)
    yield "ritz options", "f_max huge 1e9", "ok", setkey(doc, f"{R}.f_max", 1e9)
    yield "ritz options", "unknown ritz key", "bad", setkey(doc, f"{R}.drum_order", 3)
    yield "ritz options", "model.ritz = 3", "bad", setkey(doc, R, 3)
    # supports
    for shoe in ("leading", "trailing"):
        S = f"{shoe}.supports"
        for v in [math.nan, math.inf, -1.0, 1e16, "1e9", True, [1e9]]:
            yield "supports", f"{S}.start.radial={v!r}", "bad", setkey(doc, f"{S}.start.radial", v)
        yield "supports", f"{S}.middle", "bad", setkey(doc, f"{S}.middle", {"radial": 1.0})
        yield "supports", f"{S}.start.axial", "bad", setkey(doc, f"{S}.start.axial", 1.0)
        yield "supports", f"{S}.start=5", "bad", setkey(doc, f"{S}.start", 5)
        yield "supports", f"{S}=5", "bad", setkey(doc, S, 5)
    for v in [0.0, 1e-30, 1e3, 1e12, 1e15]:
        d = doc
        for shoe in ("leading", "trailing"):
            for end in ("start", "end"):
                d = setkey(d, f"{shoe}.supports.{end}", {"radial": v, "tangential": v})
        yield "supports", f"all supports {v:g}", "ok", d
    d = setkey(setkey(doc, "leading.supports", DELETE), "trailing.supports", DELETE)
    yield "supports", "no supports (free shoes)", "ok", d
    # damping
    for v in [-0.1, 1.0, 1.5, math.nan, math.inf, "0.1", True]:
        yield "damping", f"damping.drum={v!r}", "bad", setkey(doc, "model.damping.drum", v)
    yield "damping", "damping.shoe (unknown)", "bad", setkey(doc, "model.damping.shoe", 0.1)
    yield "damping", "damping=0.1", "bad", setkey(doc, "model.damping", 0.1)
    for v in [0.3, 0.9, 0.999999, 1e-12]:
        yield "damping", f"all damping {v}", "ok", setkey(doc, "model.damping",
                                                         {"drum": v, "leading": v, "trailing": v})
    # friction / rotation
    for v in [math.nan, math.inf, 1e4, "0.4", True]:
        yield "friction", f"friction={v!r}", "bad", setkey(doc, "model.friction", v)
    for v in [0.0, -0.4, 38.0]:
        yield "friction", f"friction={v}", "ok", setkey(doc, "model.friction", v)
    yield "friction", "rotation=backward", "bad", setkey(doc, "model.rotation", "backward")
    # basis / sections
    yield "structure", "basis=fem", "bad", setkey(doc, "model.basis", "fem")
    yield "structure", "no basis with ritz tables", "bad", setkey(doc, "model.basis", DELETE)
    yield "structure", "unknown section", "bad", setkey(doc, "pads", {"E": 1.0})
    yield "structure", "unknown drum key", "bad", setkey(doc, "drum.Young", 1.0)
    yield "structure", "no lining", "bad", setkey(doc, "lining", DELETE)
    yield "structure", "lining = 3", "bad", setkey(doc, "lining", 3)
    yield "structure", "drum both forms", "bad", setkey(doc, "drum.radius", 0.11)
    # unusual but legal sizes: must run (or warn), never crash
    for f in (1e-3, 1e3):
        d = doc
        for k in ("drum.braking_radius", "drum.wall", "drum.length", "shoe.radius", "lining.thickness",
                  "lining.width", "lining.contact_radius"):
            d = setkey(d, k, _get(doc, k) * f)
        for k in ("shoe.area",):
            d = setkey(d, k, _get(doc, k) * f * f)
        for k in ("shoe.inertia",):
            d = setkey(d, k, _get(doc, k) * f ** 4)
        yield "scaled brakes", f"geometry x{f:g}", "ok", d
    for v in [1e-6, 1.0, 1e13]:
        yield "scaled brakes", f"lining.E={v:g}", "ok", setkey(doc, "lining.E", v)


def _get(doc, dotted):
    d = doc
    for p in dotted.split("."):
        d = d[p]
    return d


def unusual_valid(doc):
    """(name, doc): valid Ritz brakes at the edges, run through every command."""
    R = "model.ritz"
    no_sup = setkey(setkey(doc, "leading.supports", DELETE), "trailing.supports", DELETE)
    yield "0 shoe modes", setkey(doc, f"{R}.shoe_modes", {"symmetric": 0, "antisymmetric": 0})
    yield "drum order [7] only", setkey(setkey(doc, f"{R}.drum_max_order", DELETE), f"{R}.drum_orders", [7])
    yield "shoes only (inextensible [0, 1])", setkey(setkey(setkey(doc, f"{R}.drum_max_order", DELETE),
                                                            f"{R}.drum_orders", [0, 1]), f"{R}.drum", "inextensible")
    yield "f_max 1 Hz (nothing listed)", setkey(doc, f"{R}.f_max", 1.0)
    yield "damping 0.9", setkey(doc, "model.damping", {"drum": 0.9, "leading": 0.9, "trailing": 0.9})
    yield "free shoes", no_sup
    yield "free shoes, damped 0.3", setkey(no_sup, "model.damping", {"drum": 0.3, "leading": 0.0, "trailing": 0.3})
    yield "friction 0", setkey(doc, "model.friction", 0.0)
    yield "rigid supports 1e15", setkey(setkey(doc, "leading.supports.end", {"radial": 1e15, "tangential": 1e15}),
                                        "trailing.supports.start", {"radial": 1e15, "tangential": 1e15})
    yield "no rigid shoe motion", setkey(doc, f"{R}.shoe_modes.rigid", False)


def fuzz_docs(doc, n: int = 150, seed: int = 5):
    """``n`` random files each valid by ``params --check`` (drawn, checked, kept): every positive
    key ×10^U(−2, 2), arcs 1…250°, starts anywhere, supports 0 or 10^U(0, 15) N/m, damping
    0…0.99, friction −3…3, a small random basis."""
    import numpy as np

    from brakegen import params
    from brakegen.errors import InputError

    rng = np.random.default_rng(seed)
    keys = ["drum.E", "drum.rho", "drum.braking_radius", "drum.wall", "drum.length", "shoe.E", "shoe.rho",
            "shoe.area", "shoe.inertia", "shoe.radius", "lining.E", "lining.thickness", "lining.width",
            "lining.contact_radius"]
    out = []
    tries = 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        d = doc
        for k in keys:
            if rng.uniform() < 0.5:
                d = setkey(d, k, float(_get(doc, k) * 10 ** rng.uniform(-2, 2)))
        la, ta = rng.uniform(1, 250, 2)
        ls = float(rng.uniform(-360, 360))
        d = setkey(setkey(setkey(d, "leading.arc", float(la)), "leading.start", ls), "trailing.arc", float(ta))
        d = setkey(d, "trailing.start", float((ls + la + rng.uniform(0, max(360 - la - ta, 0))) % 360))
        for shoe in ("leading", "trailing"):
            d = setkey(d, f"{shoe}.supports", {e: {k: (0.0 if rng.uniform() < 0.4 else float(10 ** rng.uniform(0, 15)))
                                                   for k in ("radial", "tangential")} for e in ("start", "end")})
        d = setkey(d, "model.damping", {c: float(rng.choice([0.0, rng.uniform(0, 0.99)])) for c in
                                        ("drum", "leading", "trailing")})
        d = setkey(d, "model.friction", float(rng.uniform(-3, 3)))
        d = setkey(d, "model.ritz.drum_max_order", int(rng.integers(0, 7)))
        d = setkey(d, "model.ritz.shoe_modes", {"symmetric": int(rng.integers(0, 4)),
                                                "antisymmetric": int(rng.integers(0, 4)),
                                                "rigid": bool(rng.uniform() < 0.8)})
        d = setkey(d, "model.ritz.drum", str(rng.choice(["extensible", "inextensible"])))
        d = setkey(d, "model.ritz.friction_at", str(rng.choice(["surface", "neutral"])))
        try:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                params.loads(dumps(d), "<fuzz>")
        except InputError:
            continue
        out.append(d)
    return out


def command_cases(path: str, tmp: Path, tag: str):
    """(case, argv) of every command on one valid file."""
    csv = tmp / "m.csv"
    P = ["--params", path]
    yield "modes", ["modes", *P]
    yield "modes --json", ["modes", *P, "--json"]
    yield "stability --json", ["stability", *P, "--json", "--mu-max", "1"]
    yield "convergence", ["convergence", *P, "--drum-orders", "4,5", "--shoe-modes", "2,3", "--mu-max", "1"]
    yield "sensitivity", ["sensitivity", *P, "--mu-max", "1", "--wrt", "lining.E,leading.arc,drum.wall"]
    yield "sensitivity --json", ["sensitivity", *P, "--mu-max", "1", "--json", "--wrt", "lining.E"]
    yield "fit", ["fit", *P, "--measured", str(csv), "--free", "lining.E"]
    yield "sweep", ["sweep", *P, "--vary", "friction=0:1:5", "--quiet"]
    yield "montecarlo", ["montecarlo", *P, "--scatter", "lining.E=normal:3e8:10%", "--samples", "3",
                         "--scheduler", "synchronous", "--quiet", "--mu-max", "0.5", "--json"]
    yield "report", ["report", *P, "--mu-max", "1", "--out", str(tmp / f"rep_{tag}")]


def option_cases(good: str, tmp: Path):
    """(category, case, expect, argv)."""
    d = tmp / "adir"
    d.mkdir(exist_ok=True)
    ro = tmp / "ro"
    ro.mkdir(exist_ok=True)
    os.chmod(ro, 0o500)
    unreadable = tmp / "unreadable.toml"
    unreadable.write_text("x = 1\n")
    os.chmod(unreadable, 0)
    binary = tmp / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    empty = tmp / "empty.toml"
    empty.write_text("")
    csv = tmp / "m.csv"
    csv.write_text("frequency_hz\n1500\n3000\n")
    for cmd, args in (("fit", ["--measured", str(csv), "--free", "lining.E", "--out"]),
                      ("sweep", ["--vary", "friction=0:1:3", "--quiet", "--out"]),
                      ("sensitivity", ["--wrt", "drum.E", "--plot"]),
                      ("report", ["--out"]),
                      ("montecarlo", ["--scatter", "lining.E=normal:3e8:10%", "--samples", "4", "--scheduler",
                                      "synchronous", "--quiet", "--out"])):
        yield "out paths", f"{cmd} output under a file", "bad", [cmd, "--params", good, *args, str(csv / "x.png")]
        yield "out paths", f"{cmd} output into missing folder", "bad-or-ok" if cmd == "report" else "bad", [cmd, "--params", good, *args,
                                                                       str(tmp / "missing" / "sub" / "x.png")]
    P = ["--params", good]
    if os.geteuid() == 0:  # root writes into a read-only folder: use a path under a file instead
        ro = csv
    for cmd in ("modes", "stability", "convergence", "sensitivity", "report"):
        for name, path in (("missing", str(tmp / "nope.toml")), ("directory", str(d)), ("unreadable", str(unreadable)),
                           ("binary", str(binary)), ("empty", str(empty)), ("dev/null", "/dev/null")):
            yield "paths", f"{cmd} --params {name}", "bad", [cmd, "--params", path]
    for cmd in ("stability", "convergence", "sensitivity"):
        for v in ["0", "-1", "nan", "inf", "abc", "1e400", "2000"]:
            yield "mu-max", f"{cmd} --mu-max {v}", "bad", [cmd, *P, "--mu-max", v]
    for cmd, extra in (("stability", []), ("sweep", ["--vary", "friction=0:1:3", "--quiet"]),
                       ("report", ["--out", str(tmp / "repb")]),
                       ("montecarlo", ["--scatter", "lining.E=normal:3e8:10%", "--samples", "2", "--quiet"])):
        for v in ["0", "-5", "1.5", "nan", "abc", "", "100000001"]:
            yield "max-evals", f"{cmd} --max-evals {v!r}", "bad", [cmd, *P, *extra, "--max-evals", v]
    yield "max-evals", "stability --max-evals 1 (exhausted: a warning, exit 0)", "ok", ["stability", *P, "--max-evals", "1"]
    for v in ["-1", "201", "a", "5,4", "", "3,,4", "1e3"]:
        yield "convergence", f"--drum-orders {v!r}", "bad", ["convergence", *P, "--drum-orders", v, "--shoe-modes", "2"]
    for v in ["-1", "51", "x", "1.5"]:
        yield "convergence", f"--shoe-modes {v!r}", "bad", ["convergence", *P, "--drum-orders", "3", "--shoe-modes", v]
    yield "convergence", "--shoe-modes 0", "ok", ["convergence", *P, "--drum-orders", "2,3", "--shoe-modes", "0,0"]
    yield "convergence", "mismatched ladder lengths", "bad", ["convergence", *P, "--drum-orders", "2,3,4", "--shoe-modes", "1,2"]
    yield "convergence", "huge ladder", "bad-or-fast", ["convergence", *P, "--drum-orders", "200", "--shoe-modes", "50"]
    for v in ["nope", "drum.E,nope", "model.ritz.f_max", "leading.supports.start.radial", "friction", ""]:
        yield "sensitivity", f"--wrt {v!r}", "bad-or-ok", ["sensitivity", *P, "--wrt", v]
    yield "sensitivity", "--plot into missing folder", "bad", ["sensitivity", *P, "--wrt", "drum.E", "--plot",
                                                               str(tmp / "no" / "t.png")]
    yield "sensitivity", "--plot .txt", "bad", ["sensitivity", *P, "--wrt", "drum.E", "--plot", str(tmp / "t.txt")]
    yield "report", "--out existing file", "bad", ["report", *P, "--out", str(csv)]
    yield "report", "--out read-only", "bad", ["report", *P, "--out", str(ro / "r")]
    yield "report", "--out non-empty foreign dir", "bad", ["report", *P, "--out", str(tmp)]
    yield "report", "--mu-max 0", "bad", ["report", *P, "--mu-max", "0", "--out", str(tmp / "rep0")]
    yield "fit", "--measured missing", "bad", ["fit", *P, "--measured", str(tmp / "no.csv"), "--free", "lining.E"]
    yield "fit", "--measured directory", "bad", ["fit", *P, "--measured", str(d), "--free", "lining.E"]
    yield "fit", "--free unknown", "bad", ["fit", *P, "--measured", str(csv), "--free", "nope"]
    yield "fit", "--free bounds reversed", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E=1e9:1e8"]
    yield "fit", "--free bounds exclude start", "bad-or-ok", ["fit", *P, "--measured", str(csv), "--free", "lining.E=1e9:2e9"]
    yield "fit", "--free nan bound", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E=nan:1e9"]
    yield "fit", "--free neg bound", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E=-1:1e9"]
    yield "fit", "--out directory", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E", "--out", str(d)]
    yield "fit", "--out read-only", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E", "--out", str(ro / "f.toml")]
    yield "fit", "--out missing folder", "bad", ["fit", *P, "--measured", str(csv), "--free", "lining.E", "--out",
                                                 str(tmp / "no" / "f.toml")]
    for name, text in (("empty", ""), ("header only", "frequency_hz\n"), ("neg", "frequency_hz\n-5\n"),
                       ("zero", "frequency_hz\n0\n"), ("nan", "frequency_hz\nnan\n"), ("text", "frequency_hz\nabc\n"),
                       ("no column", "hz\n100\n"), ("weight neg", "frequency_hz,weight\n1500,-1\n"),
                       ("component bad", "frequency_hz,component\n1500,pad\n"),
                       ("drum_order bad", "frequency_hz,drum_order\n1500,-2\n"),
                       ("drum_order not in basis", "frequency_hz,drum_order\n1500,40\n"),
                       ("too many rows", "frequency_hz\n" + "".join(f"{100 + 37 * i}\n" for i in range(300)))):
        f = tmp / f"meas_{abs(hash(name))}.csv"
        f.write_text(text)
        yield "fit", f"--measured {name}", "bad", ["fit", *P, "--measured", str(f), "--free", "lining.E"]
    M = ["montecarlo", *P, "--samples", "4", "--scheduler", "synchronous", "--quiet", "--mu-max", "0.5"]
    for v in ["0", "-1", "x", "1e20"]:
        yield "montecarlo", f"--samples {v}", "bad", [*M[:3], "--samples", v, "--scheduler", "synchronous",
                                                     "--scatter", "lining.E=normal:3e8:10%"]
    for v in ["lining.E=normal:3e8:-1", "lining.E=normal:nan:1", "nope=normal:1:1", "lining.E=cauchy:1:1",
              "lining.E=uniform:2:1", "lining.E=normal:3e8", "model.ritz.f_max=uniform:1:2",
              "leading.supports.start.radial=uniform:-1:1", "model.damping.drum=uniform:0:1.5",
              "lining.E=normal:3e8:200%", "drum.E=lognormal:-1:1"]:
        yield "montecarlo", f"--scatter {v}", "bad", [*M, "--scatter", v]
    yield "montecarlo", "--out directory", "bad", [*M, "--scatter", "lining.E=normal:3e8:10%", "--out", str(d)]
    yield "montecarlo", "--out read-only", "bad", [*M, "--scatter", "lining.E=normal:3e8:10%", "--out", str(ro / "x.csv")]
    yield "montecarlo", "--out .xlsx", "bad", [*M, "--scatter", "lining.E=normal:3e8:10%", "--out", str(tmp / "x.xlsx")]
    yield "montecarlo", "--mu-max 0", "bad", [*M[:-2], "--mu-max", "0", "--scatter", "lining.E=normal:3e8:10%"]
    yield "montecarlo", "--mu nan", "bad", [*M, "--mu", "normal:nan:0.1"]
    # support springs scatter on the Ritz basis (since the per-design springs; this case
    # expected the earlier refusal), but not below 0 N/m
    yield "montecarlo", "supports scatter ok", "ok", [*M, "--scatter", "leading.supports.start.radial=uniform:1e8:1e9"]
    yield "montecarlo", "supports scatter < 0", "bad", [*M, "--scatter", "leading.supports.start.radial=uniform:-1e9:1e9"]
    yield "montecarlo", "damping scatter ok", "ok", [*M, "--scatter", "model.damping.drum=uniform:0:0.3"]
    S = ["sweep", *P, "--quiet"]
    for v in ["friction=0:1:0", "friction=nan:1:3", "lining.E=-1:1e9:3", "model.ritz.f_max=1:2:3",
              "leading.supports.start.radial=-1:1:3", "model.damping.drum=0:1:3", "nope=0:1:3", "friction=0:1:1e9"]:
        yield "sweep", f"--vary {v}", "bad", [*S, "--vary", v]
    yield "sweep", "--out directory", "bad", [*S, "--vary", "friction=0:1:3", "--out", str(d)]
    yield "sweep", "--out read-only", "bad", [*S, "--vary", "friction=0:1:3", "--out", str(ro / "g.csv")]
    yield "sweep", "supports axis ok", "ok", [*S, "--vary", "leading.supports.start.radial=0:1e9:3"]
    yield "sweep", "damping axis ok", "ok", [*S, "--vary", "model.damping.drum=0:0.3:3"]


def interrupt_cases(good: str, tmp: Path):
    """(case, argv, out path): a command killed by SIGTERM/SIGINT after a second must exit
    128 + signum, print one line, and leave neither its output's temporary file nor a partial one."""
    yield "report SIGTERM", ["report", "--params", good, "--out", str(tmp / "rep_int")], tmp / "rep_int"
    yield "sweep SIGINT", ["sweep", "--params", good, "--vary", "lining.E=1e8:1e9:400", "--quiet", "--out",
                           str(tmp / "int.csv")], tmp / "int.csv"
    yield "montecarlo SIGTERM", ["montecarlo", "--params", good, "--scatter", "lining.E=normal:3e8:10%",
                                 "--samples", "200", "--scheduler", "synchronous", "--quiet", "--out",
                                 str(tmp / "mc_int.csv")], tmp / "mc_int.csv"
    yield "fit SIGINT", ["fit", "--params", good, "--measured", str(tmp / "m.csv"), "--free",
                         "lining.E,drum.E", "--out", str(tmp / "fit_int.toml")], tmp / "fit_int.toml"


def run_interrupts(good: str, tmp: Path, faults: list) -> int:
    import subprocess

    n = 0
    for i, (case, argv, out) in enumerate(interrupt_cases(good, tmp)):
        sig = signal.SIGINT if "SIGINT" in case else signal.SIGTERM
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        p = subprocess.Popen([sys.executable, "-m", "brakegen", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=env)
        time.sleep(2.5)
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
        n += 1
        lines = [ln for ln in err.splitlines() if ln.strip() and "warning" not in ln]
        stray = [q for q in out.parent.iterdir() if (q.name.startswith((out.name + ".", "." + out.name)) or
                 (q.name.startswith(".") and "tmp" in q.name)) and not q.name.endswith(".parts")]  # parts: --resume
        if p.returncode == 0:
            continue  # finished before the signal: nothing to judge
        if p.returncode != 128 + sig or len(lines) != 1 or "interrupted" not in lines[0] or stray or \
                (out.exists() and out.is_file() and out.stat().st_size == 0):
            faults.append(f"[interrupt] {case}: status {p.returncode}, stderr {err.strip()[-300:]!r}, left {stray}")
            print("FAULT", faults[-1], flush=True)
    return n


def main(categories: list[str], seed: int = 5) -> int:
    from brakegen import cli  # noqa: F401 - import once, before the timed cases

    tmp = Path(tempfile.mkdtemp(prefix="hostile-"))
    doc = base_doc()
    good = tmp / "good.toml"
    good.write_text(dumps(doc))
    counts: dict[str, int] = {}
    faults = []
    cases = []
    for i, (cat, case, expect, d) in enumerate(file_cases(doc)):
        f = tmp / f"case{i}.toml"
        f.write_text(dumps(d))
        for cmd in (("stability",) if expect != "bad" else ("modes",)):
            cases.append((cat, f"{case} [{cmd}]", expect, [cmd, "--params", str(f)], cmd))
        if expect == "bad":
            cases.append((cat, f"{case} [params --check]", "bad", ["params", "--check", str(f)], "params"))
    for j, (name, d) in enumerate(unusual_valid(doc)):
        f = tmp / f"valid{j}.toml"
        f.write_text(dumps(d))
        for case, argv in command_cases(str(f), tmp, str(j)):
            # nothing below f_max: no mode to fit the measured rows to (exit 2 is right)
            expect = "bad" if name.startswith("f_max 1 Hz") and case == "fit" else "ok"
            cases.append(("unusual valid x commands", f"{name}: {case}", expect, argv, argv[0]))
    if not categories or "fuzz" in categories:
        for j, d in enumerate(fuzz_docs(doc, seed=seed)):
            f = tmp / f"fuzz{j}.toml"
            f.write_text(dumps(d))
            cases.append(("fuzz", f"fuzz file {j} ({f})", "ok", ["stability", "--params", str(f), "--json",
                                                                  "--mu-max", "2"], "stability"))
    for cat, case, expect, argv in option_cases(str(good), tmp):
        cases.append((cat, case, expect, argv, argv[0]))
    for cat, case, expect, argv, cmd in cases:
        if categories and cat not in categories:
            continue
        counts[cat] = counts.get(cat, 0) + 1
        t0 = time.perf_counter()
        if expect == "bad-or-fast" or expect == "bad-or-ok":
            rc, out, err, dt = run(argv)
            lines = [ln for ln in err.splitlines() if ln.strip()]
            ok = (rc == 2 and len(lines) == 1 and lines[0].startswith(f"brakegen {cmd}: error: ")) or \
                 (rc == 0 and not any("Traceback" in ln for ln in lines) and
                  (expect == "bad-or-ok" or dt < 30))
            msg = None if ok else f"{case}: got {rc!r} in {dt:.1f} s, stderr {err.strip()[-400:]!r}"
        else:
            msg = check(case, expect, argv, cmd, tmp)
            dt = time.perf_counter() - t0
        if msg:
            faults.append(f"[{cat}] {msg}")
            print("FAULT", faults[-1], flush=True)
        elif os.environ.get("VERBOSE"):
            print(f"ok {cat}: {case} ({dt:.1f} s)", flush=True)
    if not categories or "interrupt" in categories:
        counts["interrupt"] = run_interrupts(str(good), tmp, faults)
    os.chmod(tmp / "ro", 0o700)
    print("cases per category: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f"; total {sum(counts.values())}")
    print(f"faults: {len(faults)}")
    return 1 if faults else 0


if __name__ == "__main__":
    # a number among the arguments: the fuzz files' seed (default 5)
    sys.exit(main([a for a in sys.argv[1:] if not a.isdigit()],
                  *[int(a) for a in sys.argv[1:] if a.isdigit()][:1]))
