"""Checked prose: each number a notebook's Markdown states is asserted by the code beside it.

A sentence such as "the convective terms raise the peak by 0.2–1.3 %" is backed by the code
cell next to it::

    claim("the convective terms raise the peak by", rise_pct, between=(0.2, 1.3), unit="%")

which prints one short line (``✓ the convective terms raise the peak by 0.2–1.3 %``) that
nbval compares, and raises :class:`ClaimError` the moment the number leaves the range the
text states. So when the code and the prose part, the notebook fails in CI instead of
teaching the wrong thing. ``tests/test_prose.py`` checks that every number with a unit in
the Markdown is covered by such a line or by printed output beside it.
"""

from __future__ import annotations

import math

import numpy as np


class ClaimError(AssertionError):
    """A number the text states is not what the code computes."""


def _fmt(x: float, digits: int) -> str:
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    text = f"{x:.{digits}g}"
    return text.replace("e+0", "e").replace("e-0", "e-")


def claim(text: str, value, *, between: tuple[float, float] | None = None,
          approx: float | None = None, rel: float = 0.05, unit: str = "",
          digits: int = 3) -> None:
    """Assert that ``value`` (a number or an array of numbers) is what ``text`` says.

    Parameters
    ----------
    text : str
        The words of the sentence, as the Markdown has them (without the number).
    value : float or array_like
        What the code computed. Every element must satisfy the claim.
    between : (lo, hi), optional
        The range the text states, inclusive (for one number: the interval its rounding
        covers, e.g. ``(0.35, 0.45)`` for "0.4").
    approx : float, optional
        The number the text states; the claim holds within ``rel`` (relative) of it.
    unit : str
        The unit, for the printed line ("%", "m/s", "cm", ...).
    digits : int
        Significant digits of the printed value.

    Raises
    ------
    ClaimError
        If any value is outside the stated range (or not finite).
    """
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if (between is None) == (approx is None):
        raise TypeError("claim needs exactly one of between=(lo, hi) or approx=x")
    if between is not None:
        lo, hi = sorted(float(b) for b in between)
    else:
        lo, hi = sorted((approx * (1 - rel), approx * (1 + rel)))
    space = "" if unit in ("", "%") else " "
    unit_text = f"{' ' if unit == '%' else space}{unit}"
    shown = (_fmt(values[0], digits) if values.size == 1 else
             f"{_fmt(values.min(), digits)}–{_fmt(values.max(), digits)}")
    stated = (f"{_fmt(approx, digits)}" if approx is not None else
              f"{_fmt(lo, digits)}–{_fmt(hi, digits)}")
    ok = bool(np.all(np.isfinite(values)) and np.all((values >= lo) & (values <= hi)))
    if not ok:
        raise ClaimError(f"the text says '{text} {stated}{unit_text}' but the code gives "
                         f"{shown}{unit_text}: update the sentence or find what changed")
    print(f"✓ {text} {shown}{unit_text}")


def claim_that(text: str, condition) -> None:
    """Assert a qualitative sentence (``condition`` true, e.g. every IP below linear)."""
    if not bool(np.all(condition)):
        raise ClaimError(f"the text says '{text}' but the code shows otherwise")
    print(f"✓ {text}")
