"""Exceptions for bad input.

Every error a user can cause by a wrong name or value is a :class:`VbiInputError`; the
command line turns it into one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations


class VbiInputError(ValueError):
    """Bad user input: an unknown name, a value out of range, a malformed option."""


class ParameterError(VbiInputError):
    """A parameter has a value that is not allowed.

    Parameters
    ----------
    name : str
        The parameter's name as the user wrote it (e.g. ``"m1"``).
    value : object
        The offending value, as given.
    allowed : str
        What would have been accepted, in words (e.g. ``"a finite number > 0"``).
    reason : str, optional
        Why, in physical terms, when the rule is not obvious.
    """

    def __init__(self, name: str, value: object, allowed: str, reason: str = ""):
        self.name = name
        self.value = value
        self.allowed = allowed
        self.reason = reason
        msg = f"parameter '{name}' = {value!r} is not allowed: it must be {allowed}"
        if reason:
            msg += f" ({reason})"
        super().__init__(msg)


class ConvergenceError(VbiInputError):
    """Newton–Raphson did not converge within the iteration cap (a time step of
    :func:`vbi.newmark.newmark`, or a static solve of :mod:`vbi.static`).

    A numerical failure, not a wrong input; it derives from :class:`VbiInputError` so that
    the command line reports it in one line, with the message saying what to change.
    """
