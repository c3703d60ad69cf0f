"""The one error type the command line turns into exit status 2.

Library code raises :class:`InputError` (a ``ValueError``) for bad user input: a value outside
its allowed range, an unknown key, a wrong type. The message is one line that names the
offending argument or key and says what is allowed; the command line prints it and exits 2,
never with a traceback. Its subclass :class:`OutputError` is a result that cannot be written
(``cannot write PATH: reason``), reported the same way. Anything else that escapes is a bug and
keeps its traceback.

:class:`PlausibilityWarning` is the other kind of feedback on input: a legal value that is
probably a slip (an arc in radians, a modulus in MPa). It is a Python warning, so library users
see it the usual way; the command line prints each as ``brakegen <cmd>: warning: <message>``,
once the command's input has all passed validation (a command that fails on bad input prints its
one error line alone).
"""


class InputError(ValueError):
    """Bad input: the message names the key or value and what is allowed (one line)."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class OutputError(InputError):
    """A result that cannot be written: ``cannot write PATH: reason`` (the operating system's).

    Read-only file system, full disk, a folder or an immutable file in the way: not a bug, and
    the path is the user's to change, so it is reported (exit 2) like bad input.
    """


class PlausibilityWarning(UserWarning):
    """A legal but implausible input value: the message names the key, the plausible range
    with its unit, and the likely slip (one line)."""


class BasisWarning(PlausibilityWarning):
    """A Ritz basis too small for its band: the μ = 0 frequencies below f_max move by more than
    the convergence tolerance on the next larger basis (:func:`brakegen.convergence.basis_check`)
    — legal, and the answers are those of that basis, but not the brake's."""



class ScanWarning(PlausibilityWarning):
    """An onset scan that ran out of its eigen-solve budget (``max_evals``) and accepted
    intervals it could not resolve (:attr:`brakegen.stability.Onsets.unresolved`): an onset in
    them may be missing or misplaced — the answer stands, but without the scan's guarantee.
    The command line prints it as a warning line naming the option that raises the budget."""
