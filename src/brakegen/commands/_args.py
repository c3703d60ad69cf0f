"""Argument types and flags shared by the commands.

Each type raises ``argparse.ArgumentTypeError`` with what is allowed, so argparse's one-line
error names the argument ("argument --arc: ...").
"""

from __future__ import annotations

import argparse
import math


def finite_float(text: str) -> float:
    """A finite real number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not finite")
    return value


def positive_float(text: str) -> float:
    """A finite real number > 0."""
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text} must be > 0")
    return value


def in_limits(unit: str):
    """The argument type of a positive quantity in ``unit`` ("Pa", "kg/m³", "m", "m²", "m⁴"):
    finite, > 0 and within the parameter files' limits for that unit (beyond them the
    computation overflows; see :mod:`brakegen.params`)."""
    from brakegen.params import _LIMITS

    lo, hi = _LIMITS[unit]

    def check(text: str) -> float:
        value = positive_float(text)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(
                f"{text} must be between {lo:g} and {hi:g} {unit} (the computation overflows outside)"
            )
        return value

    check.__name__ = f"number in {unit}"  # argparse names the type in some messages
    return check


def count(most: int, least: int = 0):
    """The argument type of a whole number ``least`` … ``most``."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (allowed: {least} … {most})") from None
        if not least <= value <= most:
            raise argparse.ArgumentTypeError(f"{text} must be between {least} and {most}")
        return value

    check.__name__ = "whole number"
    return check


def mu_max(text: str) -> float:
    """The friction range of an onset search: 0 < MU <= the parameter files' |friction| limit."""
    from brakegen.params import MAX_FRICTION

    value = positive_float(text)
    if value > MAX_FRICTION:
        raise argparse.ArgumentTypeError(f"{text} must be <= {MAX_FRICTION:g} (|friction| limit)")
    return value


#: The largest eigen-solve budget of one onset scan the command line accepts (--max-evals).
MAX_EVALS_LIMIT = 100_000_000


#: An onset scan's eigen-solve budget: a whole number 1 … :data:`MAX_EVALS_LIMIT`.
max_evals = count(MAX_EVALS_LIMIT, least=1)


def add_max_evals_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--max-evals", type=max_evals, default=None, metavar="N",
                        help="eigen-solve budget of each onset scan (default 8000; the paper basis, which "
                             "stops at each order's first onset, 4000); past it a warning says how many "
                             "intervals were left unresolved")


def warn_unresolved(unresolved: int, evaluations: int, budget, what: str = "the onset scan") -> bool:
    """A :class:`~brakegen.errors.ScanWarning` (one line, printed on stderr as ``brakegen <cmd>:
    warning: …`` after the output) when ``unresolved`` > 0; whether it was issued. ``what``
    names the scan(s); ``budget`` the --max-evals each had."""
    import warnings

    from brakegen.errors import ScanWarning

    if not unresolved:
        return False
    warnings.warn(ScanWarning(unresolved_sentence(unresolved, evaluations, budget, what)), stacklevel=2)
    return True


def unresolved_sentence(unresolved: int, evaluations: int, budget, what: str = "the onset scan") -> str:
    """What :func:`warn_unresolved` says (the report prints it too)."""
    return (f"{what} left {unresolved} interval(s) unresolved after {evaluations} eigen-solves (budget "
            f"--max-evals {budget} per scan): an onset in them may be missing or misplaced; raise --max-evals "
            f"(e.g. {min(10 * int(budget), MAX_EVALS_LIMIT)}) to resolve them")


def unresolved_orders(onsets) -> tuple[int, int, object, str] | None:
    """(unresolved, eigen-solves, budget, what) of the paper basis's per-order scans
    (``analysis.Onset`` items) that left intervals unresolved, or None."""
    bad = [o for o in onsets if o.unresolved]
    if not bad:
        return None
    orders = ", ".join(str(o.S) for o in bad)
    what = f"the onset scan of drum order S = {orders}" if len(bad) == 1 else \
        f"the onset scans of drum orders S = {orders}"
    return sum(o.unresolved for o in bad), sum(o.evaluations for o in bad), bad[0].max_evals, what


def warn_unresolved_orders(onsets) -> bool:
    """:func:`warn_unresolved` for the paper basis's per-order scans (``analysis.Onset`` items)."""
    got = unresolved_orders(onsets)
    return warn_unresolved(*got) if got else False


def scan_json(scan) -> dict:
    """The ``"scan"`` object of the --json outputs: eigen-solves, unresolved intervals, budget
    (an :class:`~brakegen.stability.Onsets` or an ``analysis.Onset``)."""
    return {"evaluations": int(scan.evaluations), "unresolved": int(scan.unresolved), "max_evals": scan.max_evals}


def drum_orders(text: str) -> list[int]:
    """Drum orders as an order list (see :func:`order_list`), each an integer >= 2 and at most
    the parameter files' limits (:data:`~brakegen.params.MAX_DRUM_ORDER`, that many orders)."""
    from brakegen.params import MAX_DRUM_ORDER, MAX_DRUM_ORDERS

    orders = order_list(text, largest=MAX_DRUM_ORDER, most=MAX_DRUM_ORDERS)
    if min(orders) < 2:
        raise argparse.ArgumentTypeError(f"{text!r}: drum orders must be integers >= 2")
    return orders


def arc_degrees(text: str) -> float:
    """A shoe opening angle in degrees, MIN_ARC (1e-3) <= arc < 360."""
    from brakegen.params import MIN_ARC

    value = finite_float(text)
    if not 0.0 < value < 360.0:
        raise argparse.ArgumentTypeError(f"{text} is outside the allowed range 0 < arc < 360 degrees")
    if value < MIN_ARC:
        raise argparse.ArgumentTypeError(f"{text} must be at least {MIN_ARC:g} degrees "
                                         "(narrower arcs overflow the characteristic values)")
    return value


def order_list(text: str, largest: int | None = None, most: int | None = None) -> list[int]:
    """Orders as ``N``, ``A-B`` or a comma list of those, each an integer >= 1 ("1-5", "1,3,7-9"),
    at most ``largest`` each and ``most`` in all (default: the shoe's limits, 100 and 100) —
    checked before a range is expanded, so "1-1000000000" is refused at once."""
    from brakegen.params import MAX_SHOE_ORDER

    largest = MAX_SHOE_ORDER if largest is None else largest
    most = MAX_SHOE_ORDER if most is None else most
    orders: list[int] = []
    for part in text.split(","):
        part = part.strip()
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not an order list (integers >= 1, e.g. 1-5 or 1,3,7-9)"
            ) from None
        if a < 1 or b < 1:
            raise argparse.ArgumentTypeError(f"{text!r}: orders must be integers >= 1")
        if b < a:
            raise argparse.ArgumentTypeError(f"{text!r}: range {a}-{b} is empty")
        if b > largest:
            raise argparse.ArgumentTypeError(f"{text!r}: orders must be <= {largest}")
        if len(orders) + (b - a + 1) > most:
            raise argparse.ArgumentTypeError(f"{text!r}: at most {most} orders")
        orders.extend(range(a, b + 1))
    return orders


def output_file(text: str) -> str:
    """A file to write: its folder must exist and it must not be a folder itself.

    Checked before any computation, so a long run never ends in an unwritable path.
    """
    from pathlib import Path

    path = Path(text)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder, not a file")
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"folder {str(folder)!r} of {text} does not exist")
    return text


def output_dir(text: str) -> str:
    """A folder to write into (created if missing): it must not be an existing file."""
    from pathlib import Path

    path = Path(text)
    for part in (path, *path.parents):
        if part.exists() and not part.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: {part} is a file, not a folder")
    return text


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")


def add_params_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--params",
        metavar="FILE.toml",
        default=None,
        help="parameter file (TOML, SI units, angles in degrees); default: the embedded "
        "reference brake (`brakegen params --show` prints it)",
    )
