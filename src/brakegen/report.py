"""The main job: a Markdown report with its figures for one brake (default: the reference).

Sections: the parameters; Table 1 reproduced (three methods against the printed values); the
coupled natural frequencies beside the paper's Table 2, with what can honestly be compared;
the bare-ring ratios; the critical friction per drum order; the mode-coupling diagram; a
stability map over friction and lining modulus; the coupled mode shapes (the paper's
Figs. 2–5); the model's known accuracy limits.

The folder is written as a whole (:func:`publish`): everything is built in a hidden sibling
folder, which then takes the target's place, so ``report.md`` and its figures always come from
one run — an interrupted run (Ctrl-C) leaves the old folder as it was, and of two concurrent runs
into one folder the last to finish wins whole. Because the swap replaces the whole folder, an
existing target is replaced only when it is empty or looks like a brakegen report (see
:func:`check_out_dir`); anything else is refused, so no file of the user's is ever deleted.
``report.md`` ends with a manifest (SHA-256 of each figure) that ties the figures to it.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakegen import analysis, paper
from brakegen.assembly import assemble
from brakegen.errors import InputError
from brakegen.params import Brake

#: The first line of every report.md (how :func:`check_out_dir` recognises a report folder).
REPORT_HEADING = "# brakegen report"

#: Names a report folder holds: report.md and its figures. A folder with anything else in it
#: is not replaced (its other files would be lost).
_REPORT_NAMES = re.compile(r"report\.md|mode_coupling\.png|stability_map\.png|mode_shapes_S\d+\.png")


@dataclass(frozen=True)
class Summary:
    """What ``brakegen report`` prints when it is done."""

    path: Path
    figures: list[Path]
    lines: list[str]
    seconds: float


def _table1_section(out: list[str]) -> list[str]:
    from brakegen.commands.table1 import compare

    result = compare(paper.TABLE1_ARC_DEG)
    out += [
        "## 1. Shoe characteristic values — the paper's Table 1",
        "",
        f"Symmetric modes of a free-free curved beam at an opening angle of {paper.TABLE1_ARC_DEG:g}° "
        "(the arc is not printed; it is the one at which eq. 15 reproduces the printed exact column, "
        "see `brakegen table1 --fit-arc`). Each cell: computed λ1 / λ3 against the printed value; "
        "✓ where the computed value rounds to the printed digits.",
        "",
        "| n | exact (eq. 15) | printed | improved | printed | Okamura (reconstructed) | printed |",
        "|---|---|---|---|---|---|---|",
    ]
    mark = {True: "✓", False: "✗"}
    for row in result["rows"]:
        cells = [str(row["order"])]
        for method in ("exact", "improved", "okamura"):
            l1, l3 = row[method]["lam1"], row[method]["lam3"]
            cells.append(f"{l1['computed']:.4f} {mark[l1['reproduced']]} / {l3['computed']:.4f} {mark[l3['reproduced']]}")
            cells.append(f"{l1['printed']:.2f} / {l3['printed']:.2f}")
        out.append("| " + " | ".join(cells) + " |")
    summary = result["summary"]
    counts = ", ".join(f"{m} {summary[m]['reproduced']}/{summary[m]['entries']}" for m in ("exact", "improved", "okamura"))
    err = result["approximation_error"][0]["improved"]
    out += [
        "",
        f"Printed digits reproduced: {counts}. The improved closed form's own error against the exact "
        f"roots is largest at order 1: λ1 {err['lam1_pct']:+.2f} %, λ3 {err['lam3_pct']:+.3f} %, "
        f"Ω {err['omega_pct']:+.2f} %.",
        "",
        *[f"- {note}" for note in result["notes"]],
        "",
    ]
    return [f"Table 1 at {paper.TABLE1_ARC_DEG:g} deg: printed digits reproduced — {counts}"]


def _modes_section(brake: Brake, out: list[str]):
    orders = analysis.natural_modes(brake)
    shoes = analysis.shoe_frequencies(brake)
    out += [
        "## 2. Coupled natural frequencies at μ = 0",
        "",
        f"Free shoes (own mode, {brake.model.family} order {brake.model.order}): leading "
        f"{shoes['leading']:.1f} Hz, trailing {shoes['trailing']:.1f} Hz.",
        "",
        "| S | bare ring [Hz] | mode | f [Hz] | drum | leading | trailing |",
        "|---|---|---|---|---|---|---|",
    ]
    for o in orders:
        for i, m in enumerate(o.modes):
            ring = f"{o.bare_ring_hz:.1f}" if i == 0 else ""
            S = str(o.S) if i == 0 else ""
            out.append(f"| {S} | {ring} | {i + 1} | {m.frequency_hz:.2f} | {m.shares['drum']:.3f} | "
                       f"{m.shares['leading']:.3f} | {m.shares['trailing']:.3f} |")
    out += ["", "Share of kinetic energy per component in each mode (columns drum, leading, trailing).", ""]

    # Table 2 comparison: the drum-dominated mode of each order nearest the bare ring.
    drum_modes = {o.S: max(o.modes, key=lambda m: m.shares["drum"]) for o in orders}
    out += [
        "### Beside the paper's Table 2",
        "",
        "| paper mode | calculation | measurement | FEM | brakegen (drum-dominated, S) |",
        "|---|---|---|---|---|",
    ]
    t2 = paper.TABLE2
    paper_S = {0: 2, 1: 3, 3: 4}  # modes 1, 2, 4 follow the ring law of S = 2, 3, 4
    for k in range(4):
        S = paper_S.get(k)
        ours = f"{drum_modes[S].frequency_hz:.1f} (S = {S})" if S in drum_modes else "— (shoe-dominated)"
        out.append(f"| {k + 1} | {t2['calculation'][k]} | {t2['measurement'][k]} | {t2['fem'][k]} | {ours} |")
    out += [
        "",
        "What can be compared: the paper gives no drum, shoe or lining data, so the reference brake "
        "is an assumption tuned only so that the bare S = 2 ring mode lies near 935 Hz; the absolute "
        "numbers above therefore agree by construction at S = 2 and are otherwise a plausibility check. "
        "The ratios are the real test: " + paper.TABLE2_NOTE,
        "",
    ]
    base = {o.S: o.bare_ring_hz for o in orders}
    if 2 in base:
        ratios = " : ".join(f"{base[S] / base[2]:.3f}" for S in sorted(base))
        t2r = " : ".join(f"{t2['calculation'][k] / t2['calculation'][0]:.3f}" for k in (0, 1, 3))
        ours = " : ".join(f"{drum_modes[S].frequency_hz / drum_modes[2].frequency_hz:.3f}" for S in sorted(drum_modes))
        out += [
            "### Bare-ring ratios",
            "",
            f"- bare ring, S = {', '.join(map(str, sorted(base)))}: {ratios}",
            f"- paper's calculation, modes 1, 2, 4: {t2r}",
            f"- brakegen's drum-dominated coupled modes: {ours}",
            "",
        ]
    return orders, [f"S = {o.S}: " + ", ".join(f"{m.frequency_hz:.1f}" for m in o.modes) + " Hz" for o in orders]


def _stability_section(brake: Brake, out: list[str], mu_max: float):
    onsets = analysis.critical_friction(brake, mu_max=mu_max)
    out += [
        "## 3. Critical friction per drum order",
        "",
        f"Configured friction μ = {brake.model.friction} ({brake.model.rotation} rotation); search "
        f"range 0 ≤ |μ| ≤ {mu_max}.",
        "",
        "| S | μ_c | onset frequency [Hz] | merging modes (at μ = 0) | σ at configured μ [1/s] |",
        "|---|---|---|---|---|",
    ]
    lines = []
    for o in onsets:
        mu_c = f"{o.mu_critical:.4f}" if o.mu_critical is not None else f"> {mu_max}"
        f = f"{o.frequency_hz:.1f}" if o.frequency_hz is not None else "—"
        merging = " + ".join(o.merging) if o.merging else "—"
        out.append(f"| {o.S} | {mu_c} | {f} | {merging} | {o.growth_rate:.3f} |")
        lines.append(f"S = {o.S}: mu_c = {mu_c}" + (f" at {f} Hz" if o.frequency_hz is not None else ""))
    out += ["", "σ > 0 is a growing (squealing) mode. Per-S decoupling is the paper's approximation (SPEC §5).", ""]
    return onsets, lines


def build(brake: Brake, out_dir: str | Path, source: str = "reference brake", mu_max: float = 1.5) -> Summary:
    """Compute everything and write ``report.md`` with its figures as the folder ``out_dir``.

    The folder appears whole or not at all (:func:`publish`); an existing ``out_dir`` that is
    not a previous report is refused (:func:`check_out_dir`) before anything is computed.
    """
    t0 = time.perf_counter()
    target = check_out_dir(out_dir)
    report, figures, lines = publish(lambda work: _write(brake, work, out_dir, source, mu_max), out_dir)
    return Summary(target / report.name, [target / f.name for f in figures], lines, time.perf_counter() - t0)


def _write(brake: Brake, out_dir: Path, shown_dir, source: str, mu_max: float):
    """Write the report into the (temporary) folder ``out_dir``; ``shown_dir`` is the name shown."""
    from brakegen import plots

    m = brake.model
    md: list[str] = [
        REPORT_HEADING,
        "",
        f"Brake: {source}. Shoe field `{m.field}`, shape family `{m.family}`, shoe mode order {m.order}, "
        f"characteristic values by the `{m.method}` method; drum orders {list(m.drum_orders)}. SI units.",
        "",
        "```",
        brake.summary(),
        "```",
        "",
    ]
    lines = _table1_section(md)
    orders, mode_lines = _modes_section(brake, md)
    lines += mode_lines
    onsets, onset_lines = _stability_section(brake, md, mu_max)
    lines += onset_lines

    figures = []
    coupling = analysis.mode_coupling(brake, np.linspace(0.0, mu_max, 201))
    mu_c = {o.S: o.mu_critical for o in onsets}
    path = out_dir / "mode_coupling.png"
    plots.mode_coupling_grid(path, [
        dict(mu=c.mu, frequency_hz=c.frequency_hz, growth_rate=c.growth_rate, drum_order=c.S,
             mu_critical=mu_c.get(c.S)) for c in coupling
    ], title="Mode coupling: frequency and growth rate against friction")
    figures.append(path)
    md += [
        "## 4. Mode-coupling diagram",
        "",
        "Frequencies and growth rates of the four branches of each drum order against μ; merging "
        "branches are binary flutter. Dashed: μ_c.",
        "",
        f"![mode coupling]({path.name})",
        "",
    ]

    path = _stability_map(brake, out_dir, mu_max)
    figures.append(path)
    md += [
        "## 5. Stability map",
        "",
        "Largest growth rate over the drum orders, against friction and lining modulus "
        "(the σ = 0 contour is μ_c as a function of the lining modulus). Reproduce: "
        f"`brakegen sweep --vary friction=0:{mu_max}:121 --vary lining.E=5e7:1e9:81 --plot map.png`.",
        "",
        f"![stability map]({path.name})",
        "",
    ]

    md += ["## 6. Coupled mode shapes", "",
           "For each drum order, the two drum-dominated modes at μ = 0 (the ring's doublet, split by "
           "the shoes), drawn deformed on the brake's geometry — the paper's Figs. 2–5.", ""]
    for order in orders:
        path = _mode_shape_figure(brake, order, out_dir)
        figures.append(path)
        md += [f"![mode shapes S = {order.S}]({path.name})", ""]

    md += _damping_section(brake, onsets, mu_max)
    models = assemble(brake, [orders[0].S])
    shoes = analysis.shoe_frequencies(brake)
    rayleigh = {name: float(np.sqrt(models[0].K[i, i] / models[0].M[i, i]) / (2 * np.pi))
                for i, name in ((0, "trailing"), (1, "leading"))}
    md += [
        "## 8. Model accuracy",
        "",
        "- The shoe's field equation (eq. 12) neglects tangential inertia, which makes the shoe's "
        "own frequencies 0.5–3 % high for practical arcs (most for the lowest modes and widest arcs). "
        f"Here: eq. 12 gives the leading shoe {shoes['leading']:.1f} Hz; the Rayleigh quotient of the same "
        f"shape with the kinetic energy of both displacements (the `{m.field}` field's k11/m11) gives "
        f"{rayleigh['leading']:.1f} Hz ({100 * (rayleigh['leading'] / shoes['leading'] - 1):+.1f} %).",
        "- The shoes carry one flexural mode each and no rigid-body motion, so the lining also acts as a "
        "spring to ground on the drum: the coupled drum-dominated frequencies lie well above the bare ring's.",
        "- Per-S decoupling: on an arc, drum modes of different S couple and each shoe couples to every "
        "S; the per-order model is exact only for weak lining coupling.",
        "- The reference brake's values are assumptions (SPEC §8), not the paper's brake.",
        "",
        f"_Reproduce: `brakegen report --out {shown_dir}`._",
        "",
        "## Files",
        "",
        f"Written by one run for brake id `{brake_id(brake, mu_max)}` (SHA-256 of the brake's "
        "parameters and μ_max). The SHA-256 of each figure (check with `sha256sum`):",
        "",
        "| file | SHA-256 |",
        "|---|---|",
        *[f"| {f.name} | `{_sha256(f)}` |" for f in figures],
        "",
    ]
    report = out_dir / "report.md"
    report.write_text("\n".join(md), encoding="utf-8")  # the whole folder is published at once
    return report, figures, lines


#: Modal damping ratios for the report's damping comparison (typical orders of magnitude).
DAMPING_EXAMPLE = {"drum": 0.002, "leading": 0.01, "trailing": 0.01}


def _damping_section(brake: Brake, undamped, mu_max: float) -> list[str]:
    """μ_c with a typical set of modal damping ratios beside the configured brake's."""
    damped = brake
    for key, value in DAMPING_EXAMPLE.items():
        damped = damped.with_value(f"model.damping.{key}", value)
    with_damping = analysis.critical_friction(damped, mu_max=mu_max)
    ratios = ", ".join(f"{k} {v:g}" for k, v in DAMPING_EXAMPLE.items())
    out = [
        "## 7. Damping",
        "",
        f"Critical friction with modal damping ratios ({ratios}) beside the configured brake. Unequal "
        "damping of the merging modes can lower μ_c — damping is not always stabilising.",
        "",
        "| S | μ_c as configured | μ_c with damping | onset [Hz] with damping |",
        "|---|---|---|---|",
    ]
    for a, b in zip(undamped, with_damping):
        fmt = lambda o: f"{o.mu_critical:.4f}" if o.mu_critical is not None else f"> {mu_max}"  # noqa: E731
        f = f"{b.frequency_hz:.1f}" if b.frequency_hz is not None else "—"
        out.append(f"| {a.S} | {fmt(a)} | {fmt(b)} | {f} |")
    return out + [""]


def _stability_map(brake: Brake, out_dir: Path, mu_max: float) -> Path:
    from brakegen import plots, sweep

    axes = [sweep.Axis("friction", np.linspace(0.0, mu_max, 121)), sweep.Axis("lining.E", np.linspace(5e7, 1e9, 81))]
    grid = np.empty(121 * 81)
    for chunk in sweep.run(brake, axes):
        grid[chunk.start:chunk.start + chunk.growth_rate.shape[1]] = chunk.growth_rate.max(axis=0)
    path = out_dir / "stability_map.png"
    plots.stability_map(path, axes[0].values, axes[1].values, grid.reshape(121, 81).T,
                        xlabel="friction coefficient μ", ylabel="lining modulus E_l [Pa]",
                        title="Largest growth rate over the drum orders")
    return path


def _mode_shape_figure(brake: Brake, order: analysis.OrderModes, out_dir: Path) -> Path:
    from brakegen import plots
    from brakegen.assembly import characteristic_values
    from brakegen.fields import drum_displacement, shoe_displacement

    pair = sorted(sorted(order.modes, key=lambda m: -m.shares["drum"])[:2], key=lambda m: m.frequency_hz)
    lams = characteristic_values(brake)
    phi = np.linspace(0.0, 2 * np.pi, 721)
    vectors = []
    for mode in pair:
        x = mode.shape
        x = (x * np.exp(-1j * np.angle(x[np.argmax(np.abs(x))]))).real  # μ = 0 modes are real up to phase
        vectors.append(x / np.max(np.abs(x)))
    du, dv = zip(*(drum_displacement(phi, order.S, x[2], x[3]) for x in vectors))
    shoes = []
    for index, name in ((0, "trailing"), (1, "leading")):
        part = getattr(brake, name)
        psi = np.linspace(-part.half_arc, part.half_arc, 181)
        u1, v1 = shoe_displacement(psi, *lams[name], part.half_arc, brake.model.family, brake.model.field)
        shoes.append(dict(name=name, phi=part.mid + psi, radius=part.radius,
                          u=np.array([x[index] * u1 for x in vectors]), v=np.array([x[index] * v1 for x in vectors])))
    path = out_dir / f"mode_shapes_S{order.S}.png"
    plots.mode_shape_pair(path, drum_radius=brake.drum.radius, drum=dict(phi=phi, u=np.array(du), v=np.array(dv)),
                          shoes=shoes, frequency_hz=[m.frequency_hz for m in pair],
                          title=f"Drum order S = {order.S}: mode pair at "
                                + " and ".join(f"{m.frequency_hz:.0f} Hz" for m in pair))
    return path


# --------------------------------------------------------------------------------------------
# the folder as a whole


def check_out_dir(out_dir: str | Path, name: str = "--out") -> Path:
    """The absolute target folder, if a report may be written there; else an InputError.

    Allowed: a folder that does not exist yet, an empty folder, or a previous report — a folder
    whose entries are all files a report writes (``report.md``, ``mode_coupling.png``,
    ``stability_map.png``, ``mode_shapes_S<S>.png``) and whose ``report.md`` starts with
    :data:`REPORT_HEADING`. Refused: a file, a symbolic link, or a folder holding anything else.
    """
    target = Path(os.path.abspath(out_dir))
    if target.is_symlink():
        raise InputError(f"{name} {out_dir}: is a symbolic link; give the folder itself")
    if not target.exists():
        return target
    if not target.is_dir():
        raise InputError(f"{name} {out_dir}: is a file, not a folder")
    entries = sorted(p.name for p in target.iterdir())
    if not entries:
        return target
    foreign = [e for e in entries if not (_REPORT_NAMES.fullmatch(e) and (target / e).is_file())]
    heading = ""
    if "report.md" in entries and not foreign:
        with open(target / "report.md", encoding="utf-8", errors="replace") as handle:
            heading = handle.readline().rstrip("\n")
    if foreign or heading != REPORT_HEADING:
        what = f"it holds {foreign[0]!r}" if foreign else f"its report.md does not start with {REPORT_HEADING!r}"
        raise InputError(f"{name} {out_dir}: the folder exists and is not a brakegen report ({what}); "
                         "the report replaces the whole folder, so give a new or empty folder")
    return target


def _dir_mode() -> int:
    """The mode an ordinary ``mkdir`` would give (mkdtemp's is 0700)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


def publish(build_into, out_dir: str | Path, name: str = "--out"):
    """Call ``build_into(folder)`` on a fresh hidden sibling of ``out_dir``, then swap it in.

    Returns what ``build_into`` returns. On any exception (Ctrl-C included) the sibling is
    removed and ``out_dir`` is as it was. The swap: rename the old folder away (hidden name),
    rename the new one in, delete the old; if another run swaps its folder in meanwhile, this
    one retries, so the final folder is always one run's whole output.
    """
    target = check_out_dir(out_dir, name)
    target.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    try:
        os.chmod(work, _dir_mode())
        result = build_into(work)
        _swap_in(work, target, out_dir, name)
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)  # gone already when the swap succeeded


def _swap_in(work: Path, target: Path, out_dir, name: str) -> None:
    for _ in range(100):
        try:
            os.rename(work, target)  # target missing (or an empty folder): one atomic step
            return
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                raise
        check_out_dir(out_dir, name)  # still a report (not changed into something else meanwhile)
        old = target.parent / f".{target.name}.{uuid.uuid4().hex[:12]}.old"
        try:
            os.rename(target, old)
        except FileNotFoundError:
            continue  # another run moved it away first: try again
        try:
            os.rename(work, target)
        except OSError as exc:
            if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):  # another run's folder came in between
                shutil.rmtree(old, ignore_errors=True)
                continue
            _restore(old, target)
            raise
        except BaseException:
            _restore(old, target)  # e.g. Ctrl-C between the two renames
            raise
        shutil.rmtree(old, ignore_errors=True)
        return
    raise InputError(f"{name} {out_dir}: other runs kept replacing the folder; try again")


def _restore(old: Path, target: Path) -> None:
    try:
        os.rename(old, target)
    except OSError:
        if target.is_dir():  # another run's report took the place: the old one is obsolete
            shutil.rmtree(old, ignore_errors=True)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def brake_id(brake: Brake, mu_max: float) -> str:
    """A short fingerprint of what a report is about: SHA-256 of the brake's TOML and μ_max."""
    return hashlib.sha256(f"{brake.to_toml()}\nmu_max = {mu_max!r}\n".encode()).hexdigest()[:16]
