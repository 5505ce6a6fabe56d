"""Feedback on an exercise's answer without the answer: what a student's ``check`` reads.

In a notebook::

    from vbi.teach.checks import check
    check("08.2", answer)

prints ``correct (within 2 %)`` or ``not yet: too high in size — hint: …``. The hints grow
more specific with every wrong try; a known mistake (e.g. the static deflection under one
axle instead of both) gets its own hint, so do the slips every exercise is checked for (a
unit off by 1000 or 100, a factor of 2 or 2π, the sign). How far off a number is never
shows: at most whether it lies in a higher or lower octave than the answer (a factor of 2).

No answer is in here or in the table this reads (``checks.json``, written by the
instructor's ``python -m vbi.teach.exercises --checks``): per exercise it holds salted,
slow hashes (PBKDF2) of the answer's *bins* — the logarithm of the number cut into pieces a
quarter of the tolerance wide, the pieces whose centre passes the tolerance — and of each
named wrong turn's, so a number is recognised without the number being written down.
What the hashes do not stop is a student who writes a program to hash every bin of every
plausible octave (minutes per exercise): ``check`` is for practice; the grade comes from
nbgrader's hidden tests, which the student edition does not contain (docs/instructor.md).
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
from functools import cache
from pathlib import Path

#: the table of checks (shipped with the student edition; it holds no answer)
TABLE = Path(__file__).with_name("checks.json")
#: PBKDF2 rounds of one hash: ~8 ms here; a check hashes at most 10 numbers
ROUNDS = 20_000
#: bins per tolerance: a number is recognised within the tolerance, give or take 1/8 of it
BINS_PER_TOLERANCE = 4

_attempts: dict[str, int] = {}


def _width(rel_tol: float) -> float:
    """The width of a bin in ln |x|: the tolerance's half-width in the logarithm, over
    :data:`BINS_PER_TOLERANCE` (``math.isclose``'s interval is ``a(1 - tol) .. a/(1 - tol)``,
    symmetric in ln |x| with the half-width ``-ln(1 - tol)``)."""
    return -math.log1p(-rel_tol) / BINS_PER_TOLERANCE


def digest(salt: str, number: float, rel_tol: float) -> str:
    """The salted hash of the bin that holds ``number`` (its sign and ln |x| cut into bins
    of :func:`_width`); 0 has a bin of its own."""
    if number == 0:
        key = "0"
    else:
        key = f"{'+' if number > 0 else '-'}{math.floor(math.log(abs(number)) / _width(rel_tol))}"
    return hashlib.pbkdf2_hmac("sha256", key.encode(), salt.encode(), ROUNDS).hex()[:32]


def bins(salt: str, target: float, rel_tol: float) -> list[str]:
    """The hashes of the bins whose centre ``math.isclose(centre, target, rel_tol)`` accepts
    (for the instructor's table writer): the recognised interval is the tolerance's, give
    or take half a bin."""
    if target == 0:
        return [digest(salt, 0.0, rel_tol)]
    w, sign = _width(rel_tol), math.copysign(1.0, target)
    k0 = math.floor(math.log(abs(target)) / w)
    found = []
    for k in range(k0 - 2 * BINS_PER_TOLERANCE, k0 + 2 * BINS_PER_TOLERANCE + 1):
        centre = sign * math.exp((k + 0.5) * w)
        if math.isclose(centre, target, rel_tol=rel_tol):
            found.append(digest(salt, centre, rel_tol))
    return found


@cache
def table() -> dict[str, dict]:
    """The checks of every exercise, by id."""
    return {entry["id"]: entry for entry in json.loads(TABLE.read_text(encoding="utf-8"))}


def as_number(value) -> float | None:
    """``value`` as a float if it is a real number: Python's, NumPy's (a 0-d array too) or
    SymPy's (``0.0013125*pi**4``); else None (a bool is not a number)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    if getattr(value, "ndim", None) == 0 and getattr(value, "dtype", None) is not None:
        return float(value) if value.dtype.kind in "iuf" else None  # a 0-d NumPy array
    if getattr(value, "is_number", False) and getattr(value, "is_real", False):  # SymPy
        try:
            return float(value)
        except (TypeError, ValueError):
            return None
    return None


def slips(unit: str) -> list[tuple[float, str]]:
    """The slips every numeric exercise diagnoses, in one place: the student's number is
    the answer times ``factor`` (within the tolerance), and ``what`` to check."""
    asked = f" (the answer is asked in {unit})" if unit else ""
    twice = "look for a factor of 2 (two axles, half the span, peak-to-peak against amplitude)"
    found = [(1000.0, f"your number is 1000 times the answer: check the unit{asked}"),
             (0.001, f"your number is a thousandth of the answer: check the unit{asked}"),
             (100.0, f"your number is 100 times the answer: a per cent, or cm for m?{asked}"),
             (0.01, f"your number is a hundredth of the answer: a per cent, or m for cm?"
                    f"{asked}"),
             (-1.0, "the size is right but the sign is not: check the notebook's sign "
                    "convention (up is positive)"),
             (2.0, f"your number is twice the answer: {twice}"),
             (0.5, f"your number is half the answer: {twice}")]
    if unit in ("Hz", "rad/s"):
        found += [(2 * math.pi, f"your number is 2π times the answer: rad/s for Hz?{asked}"),
                  (1 / (2 * math.pi), f"your number is 1/(2π) of the answer: Hz for "
                                      f"rad/s?{asked}")]
    return found


def feedback(exercise_id: str, value, attempt: int = 1) -> tuple[bool, str]:
    """``(correct, message)`` for ``value`` at the ``attempt``-th try (no printing).

    Right; or a named wrong turn of the exercise, or a slip (x or / 1000, 100, 2, 2π for
    a frequency, the sign) with what to check; or "not yet" with a hint that grows more
    specific try by try and at most a direction from the octave ``floor(log2 |value|)``:
    "too high" or "too low" only when ``value`` lies in another octave than the answer,
    so a search that reads the feedback learns the answer to a factor of 2, never closer
    (never a percentage). An unknown id is a KeyError naming the known ones."""
    entry = _entry(exercise_id)
    if entry["kind"] == "explain":
        return False, (f"exercise {exercise_id} is answered in words: compare with a "
                       f"classmate, then with your instructor")
    unit = f" ({entry['unit']})" if entry["unit"] else ""
    if value is None:  # the student edition's stub
        return False, f"not answered yet: replace None in `answer` by your number{unit}"
    number = as_number(value)
    if number is None:
        return False, f"not yet: give your answer as a number{unit}"
    if not math.isfinite(number):
        return False, f"not yet: your answer is {number}; give a finite number{unit}"
    salt, tol = entry["salt"], entry["rel_tol"]
    mine = digest(salt, number, tol)
    if mine in entry["answer"]:
        return True, f"correct (within {100 * tol:g} %)"
    for hint, hashes in entry["mistakes"]:
        if mine in hashes:
            return False, f"not yet — {hint}"
    for factor, what in slips(entry["unit"]):
        if digest(salt, number / factor, tol) in entry["answer"]:
            return False, f"not yet — {what}"
    hint = entry["hints"][min(attempt, len(entry["hints"])) - 1]
    return False, f"not yet{_direction(number, entry)} — hint: {hint}"


def _entry(exercise_id: str) -> dict:
    known = table()
    if not isinstance(exercise_id, str) or exercise_id not in known:
        ids = ", ".join(i for i, e in known.items() if e["kind"] != "explain")
        raise KeyError(f"no exercise {exercise_id!r}: an exercise id looks like '08.2'; "
                       f"those with a check are {ids}")
    return known[exercise_id]


def _direction(value: float, entry: dict) -> str:
    """``": too high"``, ``": too low"`` or ``""``, by octaves (powers of 2 fixed in
    advance, not around the answer): the table holds the answer's sign and octave only."""
    if value == 0 or (value > 0) != (entry["sign"] > 0):
        return ": the sign is wrong" if value else ": too low in size"
    mine = math.floor(math.log2(abs(value)))
    if mine == entry["octave"]:
        return ""
    return ": too high in size" if mine > entry["octave"] else ": too low in size"


def check(exercise_id: str, value) -> None:
    """Print whether ``value`` answers exercise ``exercise_id`` (and a hint if not); the
    answer is never shown. An unknown exercise is one line naming the known ones."""
    try:
        _entry(exercise_id)
    except KeyError as exc:
        print(f"{exercise_id!r}: {exc.args[0]}")
        return
    attempt = _attempts.get(exercise_id, 0) + 1
    ok, message = feedback(exercise_id, value, attempt)
    _attempts[exercise_id] = 0 if ok else attempt
    print(f"{exercise_id}: {message}")


__all__ = ["check", "feedback"]
