"""``brakegen shoe``: characteristic values of the free-free curved shoe, optional mode-shape plot."""

from __future__ import annotations

import math

from brakegen.commands._args import add_json_flag, arc_degrees, order_list, output_file, in_limits

HELP = "characteristic values λ1, λ3, α, Ω of a shoe (free-free curved beam) per order"

DESCRIPTION = """\
Characteristic values of a shoe, modelled as a free-free circular curved beam whose radial
displacement obeys Φ'''' + 2Φ'' + (1 − Ω²)Φ = 0 (SPEC.md §2; tangential inertia neglected).

  λ1² = α² + 1 (cos/sin part), λ3² = α² − 1 (cosh/sinh part), Ω = α² = ω/K, K² = E·I/(ρ·A·l⁴)
  symmetric      (λ1h)·tan(λ1h) = −(λ3h)·tanh(λ3h)     (eq. 15)       h = arc/2
  antisymmetric  (λ1h)·cot(λ1h) = +(λ3h)·coth(λ3h)     (eq. 16, sign corrected)

Methods: exact (roots of eq. 15/16, one per branch of tan/cot, so no order is skipped),
improved (the paper's closed form), okamura (Table 1's comparison column, reconstructed; the
antisymmetric family by analogy). For the approximate methods λ1² − λ3² is not exactly 2, and
α² = Ω is taken as (λ1² + λ3²)/2. The exact method has no real λ3 where Ω < 1 (symmetric order
1 above an arc of √2·π rad ≈ 254.56°); that is reported as an error.

Units and conventions: --arc is the shoe's opening angle in degrees (0 < arc < 360); λ, α, Ω
are dimensionless (per radian of the shoe angle ψ, measured from the arc middle). Orders count
the flexible modes of a family from 1. Optional material data (all five together, SI units):
--E Pa, --rho kg/m³, --area m², --inertia m⁴, --radius m (the shoe's neutral radius l); then the
shoe's own natural frequency f = K·Ω/(2π) in Hz is printed too.

--plot FILE.png draws the normalised mode shapes on the arc (radial field: u = Φ outward,
v = −∫Φ dψ + κ with no rigid rotation), exaggerated to 10 % of the radius, one panel per order
(at most 12 orders): grey the undeformed shoe, colour the deformed one.

--json schema (one object):
  {"arc_deg": float, "half_arc_rad": float, "family": str, "method": str,
   "material": null | {"E": Pa, "rho": kg/m³, "area": m², "inertia": m⁴, "radius": m,
                       "K_rad_s": float},
   "modes": [{"order": int, "lam1": float, "lam3": float, "alpha": float, "omega": float,
              "shape_coefficient": float,             c of the normalised shape
              "frequency_hz": float | null}],          null without material data
   "plot": str | null}                                 the PNG written, if any

Examples:
  brakegen shoe --arc 132 --family symmetric --orders 1-5 --method exact
  brakegen shoe --arc 132 --orders 1-3 --plot shoe-modes.png
  brakegen shoe --arc 132 --orders 1 --E 206e9 --rho 7850 --area 330e-6 --inertia 3.5135e-8 \\
      --radius 0.0853 --json
"""

MAX_PLOT_ORDERS = 12
#: Largest drawn displacement as a fraction of the shoe radius (small enough that the wiggles
#: of higher orders do not fold over).
AMPLITUDE = 0.10
MATERIAL = (("E", "Pa"), ("rho", "kg/m³"), ("area", "m²"), ("inertia", "m⁴"), ("radius", "m"))
_METAVAR = {"E": "PA", "rho": "KG/M3", "area": "M2", "inertia": "M4", "radius": "M"}


def add_arguments(parser) -> None:
    from brakegen.shoe import FAMILIES, METHODS

    parser.add_argument("--arc", type=arc_degrees, default=132.0, metavar="DEG",
                        help="shoe opening angle in degrees, 0 < DEG < 360 (default 132)")
    parser.add_argument("--family", choices=FAMILIES, default="symmetric",
                        help="mode family (default symmetric)")
    parser.add_argument("--orders", type=order_list, default=[1, 2, 3, 4, 5], metavar="LIST",
                        help="orders, e.g. 1-5 or 1,3,7-9 (integers >= 1; default 1-5)")
    parser.add_argument("--method", choices=METHODS, default="exact",
                        help="characteristic-value method (default exact)")
    for name, unit in MATERIAL:
        parser.add_argument(f"--{name}", type=in_limits(unit), default=None, metavar=_METAVAR[name],
                            help=f"shoe {name} in {unit} (with the other material flags: print f in Hz)")
    parser.add_argument("--plot", metavar="FILE.png", type=output_file, default=None,
                        help="draw the mode shapes on the arc into a PNG file")
    add_json_flag(parser)


def _material(args):
    from brakegen.errors import InputError

    given = {name: getattr(args, name) for name, _ in MATERIAL}
    if all(v is None for v in given.values()):
        return None
    missing = [f"--{k}" for k, v in given.items() if v is None]
    if missing:
        raise InputError(
            f"material data needs all of --E --rho --area --inertia --radius; missing {' '.join(missing)}"
        )
    return given


def compute(arc_deg: float, family: str, orders, method: str, material=None) -> dict:
    """Characteristic values per order (JSON-ready), with frequencies if ``material`` is given."""
    from brakegen import shoe

    arc = math.radians(arc_deg)
    h = 0.5 * arc
    mat = None
    if material is not None:
        K = float(shoe.stiffness_constant(material["E"], material["rho"], material["area"],
                                          material["inertia"], material["radius"]))
        mat = {**material, "K_rad_s": K}
    modes = []
    for n in orders:
        lam1, lam3 = shoe.characteristic_values(arc, n, family, method)
        omega = float(shoe.frequency_parameter(lam1, lam3))
        modes.append({
            "order": int(n),
            "lam1": lam1,
            "lam3": lam3,
            "alpha": float(shoe.alpha(lam1, lam3)),
            "omega": omega,
            "shape_coefficient": float(shoe.shape_coefficient(lam1, lam3, h, family)),
            "frequency_hz": None if mat is None else mat["K_rad_s"] * omega / (2.0 * math.pi),
        })
    return {"arc_deg": float(arc_deg), "half_arc_rad": h, "family": family, "method": method,
            "material": mat, "modes": modes, "plot": None}


def _format(result: dict) -> str:
    with_f = result["material"] is not None
    lines = [
        f"shoe characteristic values — {result['family']} family, {result['method']} method, "
        f"arc {result['arc_deg']:g}° (h = {result['half_arc_rad']:.6f} rad)",
        f"{'order':>5} {'λ1':>12} {'λ3':>12} {'α':>12} {'Ω':>12}" + (f" {'f (Hz)':>12}" if with_f else ""),
    ]
    for m in result["modes"]:
        line = f"{m['order']:>5} {m['lam1']:12.6f} {m['lam3']:12.6f} {m['alpha']:12.6f} {m['omega']:12.6f}"
        if with_f:
            line += f" {m['frequency_hz']:12.2f}"
        lines.append(line)
    if with_f:
        mat = result["material"]
        lines.append(
            f"material: E = {mat['E']:g} Pa, ρ = {mat['rho']:g} kg/m³, A = {mat['area']:g} m², "
            f"I = {mat['inertia']:g} m⁴, l = {mat['radius']:g} m; K = {mat['K_rad_s']:.6g} rad/s, "
            "f = K·Ω/2π"
        )
    if result["plot"]:
        lines.append(f"plot written: {result['plot']}")
    return "\n".join(lines) + "\n"


def _check_plot_path(path: str, n_orders: int):
    from pathlib import Path

    from brakegen.errors import InputError

    p = Path(path)
    if p.suffix.lower() != ".png":
        raise InputError(f"--plot {path!r}: the file name must end in .png")
    if not (p.parent if str(p.parent) else Path(".")).is_dir():
        raise InputError(f"--plot {path!r}: folder {str(p.parent)!r} does not exist")
    if n_orders > MAX_PLOT_ORDERS:
        raise InputError(f"--plot draws at most {MAX_PLOT_ORDERS} orders; got {n_orders}")
    return p


def plot_modes(path, result: dict) -> None:
    """Draw each order's shape on the arc (engineer's sketch) and write the PNG atomically."""
    import io

    import numpy as np
    from matplotlib.figure import Figure

    from brakegen.fields import shoe_displacement
    from brakegen.fileio import atomic_write

    h = result["half_arc_rad"]
    modes = result["modes"]
    ncols = min(len(modes), 3)
    nrows = math.ceil(len(modes) / ncols)
    fig = Figure(figsize=(4.0 * ncols, 2.6 * nrows + 0.5), dpi=120, layout="constrained")
    fig.suptitle(
        f"Shoe mode shapes — {result['family']}, {result['method']} λ's, arc {result['arc_deg']:g}° "
        "(radial displacement, exaggerated)",
        fontsize=10,
    )
    psi = np.linspace(-h, h, 601)
    mid = 0.5 * math.pi  # draw the shoe with its arc middle at the top
    theta = mid + psi
    for k, m in enumerate(modes):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        u, v = shoe_displacement(psi, m["lam1"], m["lam3"], h, result["family"], "radial")
        scale = AMPLITUDE / max(np.max(np.hypot(u, v)), 1e-300)
        r = 1.0 + scale * u
        t = theta + scale * v
        ax.plot(np.cos(theta), np.sin(theta), color="#a8a8a8", lw=4, solid_capstyle="butt",
                label="undeformed")
        ax.plot(r * np.cos(t), r * np.sin(t), color="#1f77b4", lw=1.8, label="mode")
        # A few material points joined to their displaced positions, as in a sketch.
        for i in np.linspace(0, len(psi) - 1, 13).astype(int):
            ax.plot([np.cos(theta[i]), r[i] * np.cos(t[i])], [np.sin(theta[i]), r[i] * np.sin(t[i])],
                    color="#1f77b4", lw=0.6, alpha=0.6)
        ax.set_title(f"order {m['order']}: λ1 = {m['lam1']:.4f}, λ3 = {m['lam3']:.4f}\n"
                     f"Ω = {m['omega']:.4f}"
                     + (f", f = {m['frequency_hz']:.1f} Hz" if m["frequency_hz"] is not None else ""),
                     fontsize=8)
        ax.set_aspect("equal")
        ax.set_axis_off()
        if k == 0:
            ax.legend(loc="lower center", fontsize=7, frameon=False)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write(path, buf.getvalue())


def run(args) -> int:
    from brakegen.fileio import to_json

    material = _material(args)
    plot_path = _check_plot_path(args.plot, len(args.orders)) if args.plot else None
    result = compute(args.arc, args.family, args.orders, args.method, material)
    if plot_path is not None:
        plot_modes(plot_path, result)
        result["plot"] = str(plot_path)
    print(to_json(result) if args.json else _format(result), end="")
    return 0
