"""``python -m brakegen`` is the ``brakegen`` command."""

from brakegen.cli import main

raise SystemExit(main())
