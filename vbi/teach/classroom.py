"""The student edition: the notebooks with every solution replaced by a stub.

The committed notebooks are the instructor edition. Solutions are marked the nbgrader way
-- in code cells between ``### BEGIN SOLUTION`` and ``### END SOLUTION``, and whole
Markdown answer cells with ``metadata.nbgrader.solution = true`` -- so an instructor who
runs nbgrader can use the notebooks as they are. ``make student`` (``vbi student``) writes
``build/student/`` with nbgrader's own ``ClearSolutions`` preprocessor through nbconvert:
code solutions become ``raise NotImplementedError()``, written ones "YOUR ANSWER HERE";
the outputs of the exercise cells are cleared, everything else is kept.

Needs the ``[classroom]`` extra (nbgrader).
"""

from __future__ import annotations

from pathlib import Path

from vbi.errors import VbiInputError


def is_exercise(cell) -> bool:
    """A solution cell in nbgrader's sense (code or Markdown)."""
    return bool(cell.get("metadata", {}).get("nbgrader", {}).get("solution", False))


def solution_metadata(grade_id: str) -> dict:
    """The cell metadata nbgrader expects on an ungraded solution cell."""
    return {"nbgrader": {"solution": True, "grade": False, "locked": False,
                         "grade_id": grade_id, "schema_version": 3}}


def _preprocessors():
    try:
        from nbconvert.preprocessors import Preprocessor
        from nbgrader.preprocessors import ClearSolutions
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise VbiInputError("the student edition needs nbgrader: pip install "
                            "'vbi-workbook[classroom]'") from exc

    class ClearExerciseOutputs(Preprocessor):
        """Clear the outputs of the exercise (solution) cells only."""

        def preprocess_cell(self, cell, resources, index):
            if cell.cell_type == "code" and is_exercise(cell):
                cell.outputs = []
                cell.execution_count = None
            return cell, resources

    return [ClearSolutions(enforce_metadata=True), ClearExerciseOutputs()]


def student_notebook(path: str | Path):
    """The student edition of one notebook (an ``nbformat`` node)."""
    import nbformat

    nb = nbformat.read(str(path), as_version=4)
    resources: dict = {}
    for pre in _preprocessors():
        nb, resources = pre.preprocess(nb, resources)
    return nb


def student_edition(notebooks: str | Path = "notebooks", out: str | Path = "build/student"
                    ) -> list[Path]:
    """Write the student edition of every notebook in ``notebooks`` to ``out``."""
    import nbformat

    notebooks, out = Path(notebooks), Path(out)
    paths = sorted(notebooks.glob("*.ipynb")) if notebooks.is_dir() else []
    if not paths:
        raise VbiInputError(f"--notebooks {notebooks}: no notebooks (*.ipynb) in it")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for path in paths:
        target = out / path.name
        nbformat.write(student_notebook(path), str(target))
        written.append(target)
    return written
