"""One module per ``brakegen`` command; see :mod:`brakegen.cli` for the protocol."""
