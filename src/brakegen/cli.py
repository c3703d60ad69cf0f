"""The ``brakegen`` command line.

One module per command in :mod:`brakegen.commands`; each exposes ``HELP`` (one line),
``DESCRIPTION`` (the ``--help`` text: units and conventions), ``add_arguments(parser)`` and
``run(args) -> int``. Modules keep heavy imports (SciPy, matplotlib) inside ``run`` so that
``brakegen --help`` stays fast.

Bad input — from argparse or an :class:`~brakegen.errors.InputError` raised anywhere below —
prints one line ``brakegen <command>: error: <message>`` on stderr and exits with status 2; so
does a result that cannot be written (:class:`~brakegen.errors.OutputError`).
Plausibility warnings (:class:`~brakegen.errors.PlausibilityWarning`, e.g. from ``params.load``)
are held while the command runs and printed one a line, ``brakegen <command>: warning: …``, when
it succeeds — or earlier, once a long command calls :func:`release_warnings` after validating
its input; a command that fails with status 2 prints only its error line.

Interruptions: SIGINT (Ctrl-C), SIGTERM, SIGHUP and the other signals of
:data:`brakegen.fileio.INTERRUPT_SIGNALS` raise :class:`Interrupted` wherever the command is, so
every writer's own clean-up runs; then any temporary file still in flight is removed, one line
``brakegen <command>: interrupted`` goes to stderr and the status is 128 + the signal number
(130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP). A signal the caller ignores (``nohup``,
background jobs) stays ignored.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
import warnings

#: BLAS threads of the command line, unless the caller sets them: brakegen's matrices are small
#: (n ≤ a few hundred), so threads inside one eigen-solve gain nothing, and on a busy machine
#: they spin against each other — the reference brake's ``brakegen stability`` took 42.9 s wall
#: (13.9 s CPU) with two OpenBLAS threads against 9.6 s (1.7 s CPU) with one, at load 5 on two
#: cores. Parallelism is over designs (``montecarlo``'s worker processes inherit this). Set
#: before NumPy is first imported (nothing above imports it), which is when BLAS reads them.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
for _name in BLAS_THREAD_VARIABLES:
    os.environ.setdefault(_name, "1")

from brakegen import __version__, fileio  # noqa: E402  (after the BLAS threads are set)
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
    "convergence",
    "sweep",
    "sensitivity",
    "fit",
    "montecarlo",
)

EXIT_USAGE = 2


class Interrupted(KeyboardInterrupt):
    """A signal (:data:`brakegen.fileio.INTERRUPT_SIGNALS`) arrived: unwind and exit 128 + signum."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _on_signal(signum, frame):
    # Raise once; a repeat while unwinding would cut the clean-up short, so it is dropped.
    if not _unwinding:
        _unwinding.append(signum)
        raise Interrupted(signum)


_unwinding: list[int] = []  # non-empty once main is on its way out: signals are dropped


def _install_signal_handlers() -> dict:
    """Handle the interrupt signals still at their defaults; return the handlers replaced."""
    if threading.current_thread() is not threading.main_thread():
        return {}  # signal handlers can only be set from the main thread
    _unwinding.clear()
    previous = {}
    for signum in fileio.INTERRUPT_SIGNALS:
        handler = signal.getsignal(signum)
        if handler in (signal.SIG_DFL, signal.default_int_handler):
            previous[signum] = signal.signal(signum, _on_signal)
    if hasattr(signal, "SIGXFSZ") and signal.getsignal(signal.SIGXFSZ) == signal.SIG_DFL:
        # Past the file-size limit (ulimit -f) a write then fails with EFBIG (an OutputError)
        # instead of the signal killing the process with its temporary file left behind.
        previous[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    return previous


def _interrupted_message(signum: int) -> str:
    return "interrupted" if signum == signal.SIGINT else f"interrupted ({signal.Signals(signum).name})"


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
    # sys.argv may name the command even when parsing fails inside its subparser.
    prog = f"brakegen {argv[0]}" if argv and argv[0] in COMMANDS else "brakegen"
    previous = _install_signal_handlers()
    stdout = sys.stdout
    sys.stdout = fileio.guarded(stdout)  # a full disk or a closed pipe on stdout: one line
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        prog = f"brakegen {args.command}"
        status = _run(args, prog)
        # Now, not at exit: a full disk is reported (OutputError via fileio.guarded) and a
        # closed pipe is the BrokenPipeError below.
        sys.stdout.flush()
        return status
    except InputError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # `brakegen ... | head` is not an error
        fileio.drop(stdout)
        return 0
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"{prog}: {_interrupted_message(signum)}", file=sys.stderr)
        return 128 + signum
    finally:
        sys.stdout = stdout
        _unwinding.append(0)
        fileio.remove_temporaries()
        for signum, handler in previous.items():
            signal.signal(signum, handler)


if __name__ == "__main__":
    raise SystemExit(main())
