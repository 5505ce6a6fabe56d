"""Exercises with feedback that guides without giving the answer away.

In a notebook::

    from vbi.teach.exercises import check
    check("08.2", my_answer)

prints ``correct (within 2 %)`` or ``not yet: about 30 % high — hint: …``. The hints grow
more specific with every wrong attempt, a known mistake (e.g. the static deflection under
one axle instead of both) gets its own hint, and the reference number is never printed.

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
    """The exercise ``"NN.k"``."""
    if not isinstance(exercise_id, str) or "." not in exercise_id:
        raise KeyError(f"an exercise id looks like '08.2', not {exercise_id!r}")
    _load(exercise_id.split(".")[0])
    if exercise_id not in _REGISTRY:
        raise KeyError(f"no exercise {exercise_id!r}")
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


def feedback(exercise_id: str, value, attempt: int = 1) -> tuple[bool, str]:
    """``(correct, message)`` for ``value`` at the ``attempt``-th try (no printing)."""
    ex = get(exercise_id)
    if ex.answer is None:
        return False, (f"exercise {exercise_id} is answered in words: compare with a "
                       f"classmate, then with your instructor")
    unit = f" ({ex.unit})" if ex.unit else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False, f"not yet: give your answer as a number{unit}"
    value = float(value)
    if not math.isfinite(value):
        return False, f"not yet: your answer is {value}; give a finite number{unit}"
    target = reference(exercise_id)
    if _close(value, target, ex):
        within = (f"within {100 * ex.rel_tol:g} %" if ex.rel_tol else
                  f"within {ex.abs_tol:g}{' ' + ex.unit if ex.unit else ''}")
        return True, f"correct ({within})"
    for mistake in ex.mistakes:
        if _close(value, float(mistake.value()), ex):
            return False, f"not yet — {mistake.hint}"
    if target != 0 and value != 0 and (value > 0) != (target > 0):
        how = "the sign is wrong"
    elif target == 0:
        how = "too large" if abs(value) > ex.abs_tol else "close"
    else:
        ratio = value / target
        if 0.5 <= ratio <= 2.0:
            pct = round(100 * abs(ratio - 1) / 5) * 5 or 5
            how = f"about {pct:g} % {'high' if ratio > 1 else 'low'}"
        else:
            how = "far too high (more than twice)" if ratio > 1 else "far too low (less than half)"
    hint = ex.hints[min(attempt, len(ex.hints)) - 1]
    return False, f"not yet: {how} — hint: {hint}"


def check(exercise_id: str, value) -> None:
    """Print whether ``value`` answers exercise ``exercise_id`` (and a hint if not). The
    reference number is never shown; :func:`feedback` returns the verdict instead."""
    attempt = _attempts.get(exercise_id, 0) + 1
    ok, message = feedback(exercise_id, value, attempt)
    _attempts[exercise_id] = 0 if ok else attempt
    print(f"{exercise_id}: {message}")


__all__ = ["Exercise", "Mistake", "all_exercises", "check", "feedback", "get", "reference",
           "register"]
