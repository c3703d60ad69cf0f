"""The ``brakegen`` command line.

One module per command in :mod:`brakegen.commands`; each exposes ``HELP`` (one line),
``DESCRIPTION`` (the ``--help`` text: units and conventions), ``add_arguments(parser)`` and
``run(args) -> int``. Modules keep heavy imports (SciPy, matplotlib) inside ``run`` so that
``brakegen --help`` stays fast.

Bad input — from argparse or an :class:`~brakegen.errors.InputError` raised anywhere below —
prints one line ``brakegen <command>: error: <message>`` on stderr and exits with status 2.
Plausibility warnings (:class:`~brakegen.errors.PlausibilityWarning`, e.g. from ``params.load``)
are held while the command runs and printed one a line, ``brakegen <command>: warning: …``, when
it succeeds — or earlier, once a long command calls :func:`release_warnings` after validating
its input; a command that fails with status 2 prints only its error line.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from brakegen import __version__
from brakegen.errors import InputError, PlausibilityWarning

#: The commands, in the order ``brakegen --help`` lists them.
COMMANDS = (
    "report",
    "table1",
    "shoe",
    "appendix",
    "params",
    "modes",
    "stability",
    "sweep",
)

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (via InputError), never the usage dump."""

    def error(self, message: str):  # noqa: D102 - argparse's hook
        raise InputError(message)


#: (prog, warnings recorded so far) while a command runs under :func:`main`.
_held: list = []


def release_warnings() -> None:
    """Print the plausibility warnings held so far (a command calls this once its input is
    validated, before a long computation). Outside :func:`main` it does nothing."""
    if not _held:
        return
    prog, caught = _held[-1]
    for record in caught:
        if issubclass(record.category, PlausibilityWarning):
            print(f"{prog}: warning: {record.message}", file=sys.stderr)
        else:  # anything else keeps Python's usual form (showwarning is the recorder here)
            sys.stderr.write(warnings.formatwarning(record.message, record.category, record.filename, record.lineno))
    caught.clear()


def _run(args, prog: str) -> int:
    """Run the command with its warnings held: printed after success, dropped on bad input."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        _held.append((prog, caught))
        try:
            status = int(args._run(args) or 0)
            release_warnings()
        except InputError:
            caught.clear()  # bad input: its one error line alone
            raise
        finally:
            _held.pop()
    return status


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="brakegen",
        description=(
            "Drum-brake squeal analysis: a ring (drum) and two curved free-free beams (shoes) "
            "coupled by a Winkler lining with Coulomb friction. SI units; angles in degrees on "
            "the command line. Every command takes --json for machine-readable output and exits "
            "with status 2 and a one-line message on bad input."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"brakegen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        module = importlib.import_module(f"brakegen.commands.{name}")
        command = sub.add_parser(
            name,
            help=module.HELP,
            description=getattr(module, "DESCRIPTION", module.HELP),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    prog = "brakegen"
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        prog = f"brakegen {args.command}"
        return _run(args, prog)
    except InputError as exc:
        # sys.argv may name the command even when parsing failed inside its subparser.
        if prog == "brakegen" and argv and argv[0] in COMMANDS:
            prog = f"brakegen {argv[0]}"
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # `brakegen ... | head` is not an error
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
