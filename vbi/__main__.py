"""``python -m vbi`` and the ``vbi`` command: :func:`vbi.cli.main`, with a signal at any
moment one line too: Ctrl-C exits 130, SIGTERM 143, SIGHUP 129 (a sweep keeps its rows)."""

import signal
import sys


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, ending a run as Ctrl-C does (exit 128 + the signal's number)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.code = 128 + signum


def _terminate(signum, frame):
    raise Terminated(signum)


def console() -> int:
    """The command line, signals included (see the module docstring)."""
    try:
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, _terminate)
        from vbi.cli import main

        return main()
    except KeyboardInterrupt as exc:  # during the start-up, before main() catches it
        print(f"vbi: interrupted{f' by {exc}' if hasattr(exc, 'code') else ''}",
              file=sys.stderr)
        return getattr(exc, "code", 130)


if __name__ == "__main__":
    raise SystemExit(console())
