"""Exercises with feedback that guides without giving the answer away.

In a notebook::

    from vbi.teach.exercises import check
    check("08.2", my_answer)

prints ``correct (within 2 %)`` or ``not yet: too high in size — hint: …``. The hints grow
more specific with every wrong attempt, a known mistake (e.g. the static deflection under
one axle instead of both) gets its own hint, so do the slips every exercise is checked
for (a unit off by 1000 or 100, a factor of 2 or 2π, the sign), and the reference number
is never printed, nor how far off a number is: at most whether it is in a higher or lower
octave than the answer (a factor of 2).

Every reference answer is **computed by the package** (a function of the same code the
notebook uses, never a typed number), and every tolerance says why it is what it is. The
exercises live in one module per notebook (``vbi.teach.exercises.nb01`` ... ``nb12``), loaded on
first use; ``python -m vbi.teach.exercises`` writes the answer table of ``docs/instructor.md``.
Explain-type exercises have no ``check``: they carry a rubric for the instructor instead.
"""

from __future__ import annotations

import importlib
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass

KINDS = ("compute", "predict", "derive", "explain")
NOTEBOOKS = ("00", "01", "02", "03", "04", "05", "06", "07", "08", "09", "10", "11",
             "12")


@dataclass(frozen=True)
class Mistake:
    """A wrong answer students are expected to give, and the hint it deserves."""

    value: Callable[[], float]  #: computes the wrong answer from the package
    hint: str
    what: str = ""  #: for the instructor: what the student did


@dataclass(frozen=True)
class Exercise:
    """One exercise of a notebook.

    Parameters
    ----------
    id : str
        ``"NN.k"``: notebook NN, exercise k.
    title : str
        One line, as in the notebook.
    kind : {"compute", "predict", "derive", "explain"}
    answer : callable or None
        Computes the reference answer from the package (None for explain-type).
    unit : str
        The answer's unit, as the student should give it.
    rel_tol : float
        Relative tolerance of ``check``.
    tol_reason : str
        Why this tolerance (reading a graph, rounding in a hand derivation, ...).
    hints : tuple of str
        Graded hints, from gentle to specific, one more per wrong attempt.
    mistakes : tuple of Mistake
        Expected wrong answers with their own hints.
    rubric : str
        For explain-type exercises: what a full answer contains (instructor guide).
    abs_tol : float
        Absolute tolerance, for answers near zero.
    discussion : str
        For the instructor guide: a discussion prompt, or what to say after the exercise.
    """

    id: str
    title: str
    kind: str
    answer: Callable[[], float] | None
    unit: str = ""
    rel_tol: float = 0.02
    tol_reason: str = ""
    hints: tuple[str, ...] = ()
    mistakes: tuple[Mistake, ...] = ()
    rubric: str = ""
    abs_tol: float = 0.0
    discussion: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"exercise {self.id}: kind must be one of {KINDS}")
        if (self.answer is None) != (self.kind == "explain"):
            raise ValueError(f"exercise {self.id}: an answer function exactly when the "
                             f"exercise is not explain-type")
        if self.kind == "explain" and not self.rubric:
            raise ValueError(f"exercise {self.id}: an explain-type exercise needs a rubric")
        if self.answer is not None and not (self.hints and self.tol_reason):
            raise ValueError(f"exercise {self.id}: give hints and the tolerance's reason")


_REGISTRY: dict[str, Exercise] = {}
_ANSWERS: dict[str, float] = {}
_attempts: dict[str, int] = {}


def register(exercise: Exercise) -> Exercise:
    """Add an exercise (called by the per-notebook modules)."""
    if exercise.id in _REGISTRY:
        raise ValueError(f"exercise {exercise.id} is registered twice")
    _REGISTRY[exercise.id] = exercise
    return exercise


def _load(notebook: str) -> None:
    try:
        importlib.import_module(f"vbi.teach.exercises.nb{notebook}")
    except ModuleNotFoundError as exc:
        if exc.name != f"vbi.teach.exercises.nb{notebook}":
            raise


def get(exercise_id: str) -> Exercise:
    """The exercise ``"NN.k"`` (a KeyError naming the known ones if there is none)."""
    if isinstance(exercise_id, str) and exercise_id.split(".")[0] in NOTEBOOKS:
        _load(exercise_id.split(".")[0])
    if not isinstance(exercise_id, str) or exercise_id not in _REGISTRY:
        known = ", ".join(e.id for e in all_exercises() if e.answer is not None)
        raise KeyError(f"no exercise {exercise_id!r}: an exercise id looks like '08.2'; "
                       f"those with a check are {known}")
    return _REGISTRY[exercise_id]


def all_exercises() -> list[Exercise]:
    """Every exercise of every notebook, in order."""
    for nb in NOTEBOOKS:
        _load(nb)
    return sorted(_REGISTRY.values(), key=lambda e: tuple(int(p) for p in e.id.split(".")))


def reference(exercise_id: str) -> float:
    """The reference answer, computed by the package (cached per process)."""
    ex = get(exercise_id)
    if ex.answer is None:
        raise ValueError(f"exercise {exercise_id} is explain-type: see its rubric")
    if exercise_id not in _ANSWERS:
        _ANSWERS[exercise_id] = float(ex.answer())
    return _ANSWERS[exercise_id]


def _close(value: float, target: float, ex: Exercise) -> bool:
    return math.isclose(value, target, rel_tol=ex.rel_tol, abs_tol=ex.abs_tol)


def _as_number(value) -> float | None:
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


def _slips(ex: Exercise) -> list[tuple[float, str]]:
    """The slips every numeric exercise diagnoses, in one place: the student's number is
    the answer times ``factor`` (within the tolerance), and ``what`` to check."""
    unit = f" (the answer is asked in {ex.unit})" if ex.unit else ""
    slips = [(1000.0, f"your number is 1000 times the answer: check the unit{unit}"),
             (0.001, f"your number is a thousandth of the answer: check the unit{unit}"),
             (100.0, f"your number is 100 times the answer: a per cent, or cm for m?{unit}"),
             (0.01, f"your number is a hundredth of the answer: a per cent, or m for cm?"
                    f"{unit}"),
             (-1.0, "the size is right but the sign is not: check the notebook's sign "
                    "convention (up is positive)"),
             (2.0, "your number is twice the answer: look for a factor of 2 (two axles, "
                   "half the span, peak-to-peak against amplitude)"),
             (0.5, "your number is half the answer: look for a factor of 2 (two axles, "
                   "half the span, peak-to-peak against amplitude)")]
    if ex.unit in ("Hz", "rad/s"):
        slips += [(2 * math.pi, f"your number is 2π times the answer: rad/s for Hz?{unit}"),
                  (1 / (2 * math.pi), f"your number is 1/(2π) of the answer: Hz for "
                                      f"rad/s?{unit}")]
    return slips


def feedback(exercise_id: str, value, attempt: int = 1) -> tuple[bool, str]:
    """``(correct, message)`` for ``value`` at the ``attempt``-th try (no printing).

    Right; or a named wrong turn of the exercise, or a slip every exercise diagnoses (x or
    / 1000, 100, 2, 2π for a frequency, the sign) with what to check; or "not yet" with a
    hint that grows more specific try by try and at most a direction from the octave
    ``floor(log2 |value|)``: "too high" or "too low" only when ``value`` lies in another
    octave than the answer, so a search that reads the feedback learns the answer to a
    factor of 2, never closer (never a percentage)."""
    ex = get(exercise_id)
    if ex.answer is None:
        return False, (f"exercise {exercise_id} is answered in words: compare with a "
                       f"classmate, then with your instructor")
    unit = f" ({ex.unit})" if ex.unit else ""
    if value is None:  # the student edition's stub
        return False, f"not answered yet: replace None in `answer` by your number{unit}"
    number = _as_number(value)
    if number is None:
        return False, f"not yet: give your answer as a number{unit}"
    if not math.isfinite(number):
        return False, f"not yet: your answer is {number}; give a finite number{unit}"
    target = reference(exercise_id)
    if _close(number, target, ex):
        within = (f"within {100 * ex.rel_tol:g} %" if ex.rel_tol else
                  f"within {ex.abs_tol:g}{' ' + ex.unit if ex.unit else ''}")
        return True, f"correct ({within})"
    for mistake in ex.mistakes:
        if _close(number, float(mistake.value()), ex):
            return False, f"not yet — {mistake.hint}"
    for factor, what in _slips(ex) if target != 0 else ():
        if _close(number / factor, target, ex):
            return False, f"not yet — {what}"
    hint = ex.hints[min(attempt, len(ex.hints)) - 1]
    return False, f"not yet{_direction(number, target, ex)} — hint: {hint}"


def _direction(value: float, target: float, ex: Exercise) -> str:
    """``": too high"``, ``": too low"`` or ``""``: by octaves (powers of 2 fixed in advance,
    not around the answer), or for an answer of zero by its absolute tolerance."""
    if target == 0:
        return ": too large" if abs(value) > ex.abs_tol else ""
    if value == 0 or (value > 0) != (target > 0):
        return ": the sign is wrong" if value else ": too low in size"
    mine, right = math.floor(math.log2(abs(value))), math.floor(math.log2(abs(target)))
    if mine == right:
        return ""
    return ": too high in size" if mine > right else ": too low in size"


def check(exercise_id: str, value) -> None:
    """Print whether ``value`` answers exercise ``exercise_id`` (and a hint if not). The
    reference number is never shown; :func:`feedback` returns the verdict instead. An
    unknown exercise is one line naming the known ones."""
    try:
        get(exercise_id)
    except KeyError as exc:
        print(f"{exercise_id!r}: {exc.args[0]}")
        return
    attempt = _attempts.get(exercise_id, 0) + 1
    ok, message = feedback(exercise_id, value, attempt)
    _attempts[exercise_id] = 0 if ok else attempt
    print(f"{exercise_id}: {message}")


__all__ = ["Exercise", "Mistake", "all_exercises", "check", "feedback", "get", "reference",
           "register"]
