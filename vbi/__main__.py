"""``python -m vbi``: the command line (see :mod:`vbi.cli`)."""

from .cli import main

raise SystemExit(main())
