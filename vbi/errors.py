"""Exceptions and warnings of the package: every error a user can cause by a wrong name,
type or value is a :class:`VbiInputError` (the command line: one line, exit code 2), a
numerical failure a :class:`NumericalError` (exit code 1).
"""

from __future__ import annotations


def shown(value: object, width: int = 60) -> str:
    """``repr(value)`` for a message: its ends if it is long (a 400-digit integer, a long
    list), a description if Python will not print it (an integer of over 4300 digits)."""
    try:
        text = repr(value)
    except ValueError:  # int's limit on digits printed (4300)
        return f"a number of more than 4300 digits ({type(value).__name__})"
    if len(text) > width:
        text = f"{text[:width * 2 // 5]}...{text[-width // 5:]} ({len(text)} characters)"
    return text


class VbiInputError(ValueError):
    """Bad user input: an unknown name, a value out of range, a malformed option."""


class ParameterError(VbiInputError):
    """A parameter has a value that is not allowed.

    ``name`` as the user wrote it (``"m1"``), the offending ``value`` as given, what is
    ``allowed`` in words (``"a finite number > 0"``), and why (``reason``, optional, in
    physical terms when the rule is not obvious).
    """

    def __init__(self, name: str, value: object, allowed: str, reason: str = ""):
        self.name, self.value, self.allowed, self.reason = name, value, allowed, reason
        msg = f"parameter '{name}' = {shown(value)} is not allowed: it must be {allowed}"
        if reason:
            msg += f" ({reason})"
        super().__init__(msg)


class WorkLimitError(VbiInputError):
    """A run or a sweep over the work cap (time steps, runs), refused before work starts."""


class NumericalError(RuntimeError):
    """A numerical failure (not a wrong input): Newton did not converge, a linear system
    was singular, the solution left the finite numbers; the message says where and what to
    change."""


class ConvergenceError(NumericalError):
    """Newton–Raphson did not converge within the iteration cap (a time step of
    :func:`vbi.solve.newmark.newmark`, or a static solve of :mod:`vbi.solve.static`)."""


class OutputError(OSError):
    """An output that cannot take what is written (a full disk, a pipe no process reads):
    ``errno`` and ``strerror`` as the system said (the command line: one line, exit 1)."""


class VbiWarning(UserWarning):
    """A result that may be inaccurate (e.g. a time step too coarse for the first mode)."""
