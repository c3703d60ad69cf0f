"""The one error type the command line turns into exit status 2.

Library code raises :class:`InputError` (a ``ValueError``) for bad user input: a value outside
its allowed range, an unknown key, a wrong type. The message is one line that names the
offending argument or key and says what is allowed; the command line prints it and exits 2,
never with a traceback. Anything else that escapes is a bug and keeps its traceback.
"""


class InputError(ValueError):
    """Bad input: the message names the key or value and what is allowed (one line)."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))
