"""``brakegen params``: print the reference brake as a file to edit, check a parameter file."""

from __future__ import annotations

import sys

from brakegen.commands._args import add_json_flag

HELP = "print the reference brake as a parameter file (--show) or check one (--check FILE)"

DESCRIPTION = """\
Parameter files: print the embedded reference brake as a TOML file to start from, or validate a
file before any computation.

  brakegen params                  same as --show
  brakegen params --show           the reference brake (SPEC.md §8) as the commented TOML file
  brakegen params --check FILE     validate FILE; print a one-line OK summary
  brakegen params --json           the reference brake's resolved parameters as JSON
  brakegen params --check FILE --json   FILE's resolved parameters as JSON

  brakegen params --show > brake.toml  &&  edit brake.toml  &&  brakegen params --check brake.toml

File format (TOML, SI units: Pa, kg/m³, m, m², m⁴; angles in degrees; every `radius` is the
neutral-axis radius of that ring or shoe):
  [drum]      E, rho and EITHER radius, area, inertia OR braking_radius, wall, length
              (rectangular ring: radius = braking_radius + wall/2, area = length·wall,
              inertia = length·wall³/12) — exactly one complete form
  [shoe]      E, rho, radius, area, inertia — defaults for both shoes
  [leading]   start, arc (degrees; drum angles start … start+arc, counter-clockwise),
  [trailing]  and optional overrides of E, rho, radius, area, inertia
  [lining]    E, thickness, width, contact_radius; stiffness per radian
              L = E·width·contact_radius/thickness (N/m per rad)
  [model]     family = "symmetric"|"antisymmetric", order (integer >= 1),
              method = "exact"|"improved"|"okamura", drum_orders (distinct integers >= 2),
              friction (μ, any finite number), and optionally
              field = "radial"|"paper" (default "radial"),
              rotation = "forward"|"reverse" (default "forward"; reverse is μ -> -μ),
              damping = { drum = ζ, leading = ζ, trailing = ζ } (modal damping ratios,
              0 <= ζ < 1, each default 0)
              basis = "paper"|"ritz" (default "paper": the per-order 4-DOF model).
              With "ritz" the paper-only keys family, order, method, drum_orders, field are
              still required and validated but unused; damping damps each component in its own modes
  [model.ritz]  basis = "ritz" only: drum_orders = [0, 1, 2, …] (distinct integers >= 0) or
              drum_max_order = N (orders 0 … N), exactly one; drum = "extensible"|"inextensible"
              (default "extensible"); shoe_modes = { symmetric = N, antisymmetric = N,
              rigid = true } (defaults 1, 1, true); friction_at = "surface"|"neutral" (default
              "surface"); f_max (Hz, default 10000: modes and onsets are listed below it);
              the basis has 1 … 500 coordinates (2 × (3 + symmetric + antisymmetric) + 4 per
              drum order >= 2, 2 for S = 1, 1 for S = 0; inextensible: 2 per order >= 2)
  [leading.supports], [trailing.supports]  basis = "ritz" only: start = { radial = k,
              tangential = k }, end = { … } (N/m, each default 0; an absent end is free)

Partial files: a file is a complete description of one brake — nothing is filled in from the
reference brake. Every section is required, and every key in it except the [model] defaults
above; [shoe] may be partial or absent only if [leading] and [trailing] both give the missing
keys. Unknown sections and keys are errors (with the nearest valid name), so a typo never falls
back silently to a default. Wrong types are errors (a string, boolean or table for a number, a
float for model.order or a drum order); integers are fine where a float is expected.

Checks: moduli, densities and dimensions positive and finite (inf and nan are rejected); start
in [-360, 360]; 0 < arc < 360 (method "exact" with a symmetric shoe mode: arc < 254.558°, above
which that mode has no real λ3); the shoes must not overlap on the drum (modulo 360°, touching
ends allowed); drum orders distinct integers >= 2; friction finite; damping ratios in [0, 1).
Friction sign (SPEC.md §1): with rotation "forward" the drum turns toward -φ and friction acts
on the drum along +v; a negative friction is the same as the opposite rotation.

Limits (errors; values beyond them overflow the computation): moduli 1e-6 .. 1e13 Pa, densities
1e-3 .. 1e6 kg/m³, lengths 1e-6 .. 1e3 m, areas 1e-12 .. 1e6 m², second moments 1e-24 .. 1e12 m⁴,
arcs >= 0.001°, |friction| <= 1000, model.order <= 100, at most 100 drum orders each <= 1000;
files <= 1 MiB.

Plausibility (warnings, the file stays valid): a value outside the range of real drum brakes, or
a shoe radius above the drum's braking radius, or a contact radius neither the braking radius nor
between the shoes and the drum, prints one line per value on stderr (here and in every command
that loads the file), with the range and the likely unit slip, e.g.
  brakegen params: warning: leading.arc = 1.92 is outside the plausible range [30, 180] degrees;
  an arc in radians?

Errors: exit status 2 and one line naming the file, the dotted key and what is allowed, e.g.
  brakegen params: error: brake.toml: lining.E = -3 must be a positive finite number (Pa)

--json schema (one object; SI units, angles in degrees unless the name ends in _rad, and the
radian values half_arc = arc/2 and mid = start + arc/2):
  {"source": "reference brake" | FILE,
   "drum": {"form": "rectangular"|"explicit", "E", "rho", "radius" (neutral, m), "area",
            "inertia", "braking_radius", "wall", "length" (null for the explicit form)},
   "leading" / "trailing": {"E", "rho", "radius", "area", "inertia", "start", "arc",
            "start_rad", "arc_rad", "half_arc", "mid"},
   "lining": {"E", "thickness", "width", "contact_radius", "stiffness" (L, N/m per rad)},
   "model": {"field", "family", "order", "method", "drum_orders" [ints], "friction",
            "rotation", "signed_friction" (μ of the equations of motion),
            "damping": {"drum", "leading", "trailing"}},
   "warnings": [str] (the plausibility warnings, one line each; [] when none)}
"""


def add_arguments(parser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--show",
        action="store_true",
        help="print the embedded reference brake as a commented TOML file (the default)",
    )
    group.add_argument("--check", metavar="FILE", help="validate a parameter file and print a one-line summary")
    parser.add_argument("--basis", choices=("ritz", "paper"), default=None,
                        help='with --show: the reference brake for the Ritz model (as embedded) or for the '
                             'paper model (without its Ritz tables)')
    add_json_flag(parser)


def run(args) -> int:
    from brakegen import params
    from brakegen.fileio import to_json

    if args.check is not None:
        if args.basis is not None:
            from brakegen.errors import InputError

            raise InputError("--basis: goes with --show (a checked file has its own model.basis)")
        brake = params.load(args.check)  # warns (on stderr, via the CLI) per implausible value
        if args.json:
            sys.stdout.write(to_json({**brake.to_dict(), "warnings": params.plausibility(brake)}))
        else:
            print(f"{args.check}: OK — {brake.summary()}")
        return 0
    if args.json:
        brake = params.reference(args.basis)
        sys.stdout.write(to_json({**brake.to_dict(), "warnings": params.plausibility(brake)}))
    else:
        sys.stdout.write(params.reference_text(args.basis))
    return 0
