"""``python -m vbi``: the command line (see :mod:`vbi.cli`)."""

from vbi.cli import main

raise SystemExit(main())
