"""Checked prose: each number a notebook's Markdown states is asserted by the code beside it.

``claim("the convective terms raise the peak by", rise_pct, between=(0.2, 1.3), unit="%")``
prints one line (``✓ the convective terms raise the peak by 0.2–1.3 %``) that nbval
compares, and raises :class:`ClaimError` when the number leaves the range the text states.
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

    ``text``: the sentence's words, as the Markdown has them (without the number); every
    element of ``value`` must lie in ``between`` (the stated range, inclusive: for one number
    the interval its rounding covers, ``(0.35, 0.45)`` for "0.4") or within ``rel``
    (relative) of ``approx``. ``unit`` ("%", "m/s", ...) and ``digits`` (significant) are for
    the printed line. Raises :class:`ClaimError` if any value is outside (or not finite).
    """
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if (between is None) == (approx is None):
        raise TypeError("claim needs exactly one of between=(lo, hi) or approx=x")
    if between is not None:
        lo, hi = sorted(float(b) for b in between)
    else:
        lo, hi = sorted((approx * (1 - rel), approx * (1 + rel)))
    unit_text = f" {unit}" if unit else ""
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
