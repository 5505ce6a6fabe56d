"""Exceptions and warnings of the package.

Every error a user can cause by a wrong name, type or value is a :class:`VbiInputError`;
the command line turns it into one line on stderr and exit code 2, never a traceback. A
numerical failure is a :class:`NumericalError` (exit code 1).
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


class WorkLimitError(VbiInputError):
    """A run or a sweep would exceed the work cap (time steps, runs): refused before any
    work starts; the message says how much was asked for and how to raise the cap."""


class NumericalError(RuntimeError):
    """A numerical failure (not a wrong input): Newton did not converge, a linear system
    was singular, the solution left the finite numbers. The message says where it happened
    and what to change; the command line prints it in one line and exits with code 1."""


class ConvergenceError(NumericalError):
    """Newton–Raphson did not converge within the iteration cap (a time step of
    :func:`vbi.solve.newmark.newmark`, or a static solve of :mod:`vbi.solve.static`)."""


class VbiWarning(UserWarning):
    """A result that is computed but may be inaccurate (e.g. a time step too coarse for the
    beam's first mode); the command line prints it as one line on stderr."""
