"""The exercises and their answers: the instructor's material, not the student's.

Every reference answer is **computed by the package** (a function of the same code the
notebook uses, never a typed number), and every tolerance says why it is what it is. The
exercises live in one module per notebook (``vbi.teach.exercises.nb01`` ... ``nb12``), loaded
on first use. ``python -m vbi.teach.exercises`` writes the answer table of
``docs/instructor.md`` and (``--checks``) the hashed table the student's
:func:`vbi.teach.checks.check` reads; :func:`graded` is what nbgrader's hidden tests assert.
Explain-type exercises have no check: they carry a rubric for the instructor instead.
This subpackage is left out of the student edition's wheel (``make student``).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass

KINDS = ("compute", "predict", "derive", "explain")
#: nbgrader's points of an exercise, by kind: a number computed or derived 2 (its hidden
#: test), a prediction 1 (the number that follows it; the prediction itself is discussed),
#: an explanation 2 (graded by hand against its rubric)
POINTS = {"compute": 2, "derive": 2, "predict": 1, "explain": 2}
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
    coincidences : str
        What the other numbers of the notebook within the tolerance of the answer are, in
        the cells tagged ``coincides:ID`` (a speed of the grid, another quantity); cells
        whose output states the answer are tagged ``answer:ID`` and cleared in the
        student edition (tests/test_classroom.py holds both).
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
    coincidences: str = ""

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


def graded(exercise_id: str, value) -> bool:
    """Whether ``value`` answers the exercise within its tolerance: what nbgrader's hidden
    tests assert (the instructor's package; the student's ``check`` reads hashes)."""
    from vbi.teach.checks import as_number

    ex, number = get(exercise_id), as_number(value)
    return number is not None and math.isclose(number, reference(exercise_id),
                                               rel_tol=ex.rel_tol, abs_tol=ex.abs_tol)


def checks_table() -> list[dict]:
    """The table the student's ``check`` reads (:mod:`vbi.teach.checks`): per exercise its
    kind, unit, tolerance, hints, the sign and octave of the answer, and the salted hashes
    of the answer's bins and of each named wrong turn's; no number of an answer."""
    from vbi.teach.checks import bins

    rows = []
    for ex in all_exercises():
        row = {"id": ex.id, "title": ex.title, "kind": ex.kind}
        if ex.answer is not None:
            target, salt = reference(ex.id), f"vbi-workbook:{ex.id}"
            if target == 0 or ex.abs_tol:
                raise ValueError(f"exercise {ex.id}: a check needs a nonzero answer and a "
                                 f"relative tolerance")
            row.update(unit=ex.unit, rel_tol=ex.rel_tol, hints=list(ex.hints), salt=salt,
                       sign=1 if target > 0 else -1, octave=math.floor(math.log2(abs(target))),
                       answer=bins(salt, target, ex.rel_tol),
                       mistakes=[[m.hint, bins(salt, float(m.value()), ex.rel_tol)]
                                 for m in ex.mistakes])
        rows.append(row)
    return rows


__all__ = ["Exercise", "Mistake", "all_exercises", "checks_table", "get", "graded",
           "reference", "register"]
