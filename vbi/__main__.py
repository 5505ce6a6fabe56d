"""``python -m vbi`` and the ``vbi`` command: :func:`vbi.cli.main`, with a signal at any
moment one line too: Ctrl-C exits 130, SIGTERM 143, SIGHUP 129 (a sweep keeps its rows)."""

import os
import signal
import sys
import time

_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, ending a run as Ctrl-C does (exit 128 + the signal's number)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.code = 128 + signum


_FIRST: list[float] = []  # when the first signal came


def _terminate(signum, frame):
    """The first signal ends the run (one line, the finished rows closed); another within
    a second of it is the same request and is let go; one after that, while the end still
    waits (a write to a pipe nobody reads), stops the process at once."""
    if not _FIRST:
        _FIRST.append(time.monotonic())
        from vbi.common import SIGNALLED

        SIGNALLED.append(signum)
        raise KeyboardInterrupt if signum == signal.SIGINT else Terminated(signum)
    if time.monotonic() - _FIRST[0] > 1.0:
        os.write(2, b"vbi: interrupted again: stopped at once\n")
        os._exit(130 if signum == signal.SIGINT else 128 + signum)


def _interrupted(signum: int) -> int:
    by = "" if signum == signal.SIGINT else f" by {signal.Signals(signum).name}"
    print(f"vbi: interrupted{by}", file=sys.stderr)
    return 130 if signum == signal.SIGINT else 128 + signum


def console() -> int:
    """The command line, signals included (see the module docstring). A signal during the
    start-up is kept until the command's imports are done (:data:`vbi.cli.PRELOAD`): raised
    inside an import, it can surface as another error (an exception in ``__set_name__``
    becomes a RuntimeError) or make Python kill itself at the exit (one inside a dataclass's
    generated code marks the interrupt unhandled)."""
    pending = []
    for sig in _SIGNALS:
        signal.signal(sig, lambda signum, frame: pending.append(signum))
    import importlib

    from vbi.cli import PRELOAD, main

    for name in PRELOAD.get(sys.argv[1] if len(sys.argv) > 1 else "", ()):
        importlib.import_module(name)
    for sig in _SIGNALS:
        signal.signal(sig, _terminate)
    if pending:
        return _interrupted(pending[0])
    try:
        return main()
    except KeyboardInterrupt as exc:  # before main() catches it (its arguments)
        return _interrupted(signal.SIGINT if not hasattr(exc, "code") else exc.code - 128)


if __name__ == "__main__":
    raise SystemExit(console())
