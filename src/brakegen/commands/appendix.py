"""``brakegen appendix``: the closed-form matrix entries (m11 … b44), as derived.

The forms are read from ``appendix.json`` inside the generated package (written by
``make regenerate`` from the derivations), so this command needs neither SymPy nor the
derivations at run time.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from brakegen.commands._args import add_json_flag
from brakegen.errors import InputError
from brakegen.fileio import to_json

FORMATS = ("text", "latex", "python", "c")
FIELDS = ("paper", "radial")
FAMILIES = ("symmetric", "antisymmetric")

HELP = "print the derived closed forms of the matrix entries m11 … b44"

DESCRIPTION = """\
Print the closed form of matrix entries, as derived by SymPy from the energies (the paper's
appendix, re-derived). Entries are named m11 … m44 (mass), k11 … k44 (stiffness), a11 … a44
(lining, without the stiffness L) and b11 … b44 (friction, without L and μ); indices 1-4 are the
coordinates X = [q_ss, q_sp, q_d1, q_d2] (trailing shoe, leading shoe, drum doublet).

  brakegen appendix                         every entry, radial field, symmetric family
  brakegen appendix a13 b31 --format c      two entries as C expressions
  brakegen appendix m11 --field paper       the printed appendix's field (v = Φ, u = −Φ′)

Symbols are the kernel argument names (SI units, angles in radians): S (drum order);
drum_E, drum_rho, drum_area, drum_inertia, drum_radius; for the trailing (ss_) and leading (sp_)
shoe E, rho, area, inertia, radius (neutral radius l), half_arc (h), mid (P, drum angle of the
arc middle), lam1, lam3 (λ1, λ3). sinc(x) = sin(x)/x with sinc(0) = 1 carries the resonant
factor, so the forms are exact at S = λ1.

Formats: text (SymPy syntax), latex (the derivation's symbols), python (NumPy code, with
brakegen_kernels.sinc), c (C99, with brakegen_sinc from brakegen_kernels.c). Text and python print
"name = form" lines, c prints "name = form;" statements, latex prints "name: form" lines.

--json schema: one object mapping each requested entry name ("m11" …) to its form (a string in
the chosen --format), in the order m11 … b44.

An unknown entry name is an error (exit status 2) that lists the valid names."""


def add_arguments(parser) -> None:
    parser.add_argument("entries", nargs="*", metavar="ENTRY", help="entry names, e.g. m11 a13 b44 (default: all)")
    parser.add_argument("--format", choices=FORMATS, default="text", help="output format (default: text)")
    parser.add_argument("--field", choices=FIELDS, default="radial", help="shoe field (default: radial)")
    parser.add_argument(
        "--family", choices=FAMILIES, default="symmetric", help="shoe shape family (default: symmetric)"
    )
    add_json_flag(parser)


def load() -> dict:
    """The appendix data shipped with the generated package."""
    import brakegen_kernels

    path = Path(brakegen_kernels.__file__).resolve().parent / "appendix.json"
    return json.loads(path.read_text(encoding="utf-8"))


def forms(names: list[str], field: str, family: str, fmt: str) -> dict[str, str]:
    """{entry name: form in ``fmt``} for the named entries (all when ``names`` is empty)."""
    data = load()
    entries = data["fields"][field][family]
    valid = [n for n in data["names"] if n in entries]
    wanted = [n.lower() for n in names] or valid
    unknown = [n for n, w in zip(names, wanted) if w not in entries]
    if unknown:
        raise InputError(
            f"unknown entry {', '.join(unknown)}: the entries are {', '.join(valid)}"
        )
    return {name: entries[name][fmt] for name in wanted}


def run(args) -> int:
    result = forms(list(args.entries), args.field, args.family, args.format)
    if args.json:
        sys.stdout.write(to_json(result))
        return 0
    for name, form in result.items():
        if args.format == "latex":
            print(f"{name}: {form}")
        elif args.format == "c":
            print(f"{name} = {form};")
        else:
            print(f"{name} = {form}")
    return 0
