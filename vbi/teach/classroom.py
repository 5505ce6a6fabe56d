"""The student edition: the notebooks with every solution replaced by a stub.

The committed notebooks are the instructor edition, solutions marked the nbgrader way;
``vbi student`` runs nbgrader's ``ClearSolutions`` and clears the outputs of the exercise
cells. Needs the ``[classroom]`` extra (nbgrader).
"""

from __future__ import annotations

from pathlib import Path

from vbi.errors import VbiInputError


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
            if cell.cell_type == "code" and cell.metadata.get("nbgrader", {}).get("solution"):
                cell.outputs = []
                cell.execution_count = None
            return cell, resources

    return [ClearSolutions(enforce_metadata=True), ClearExerciseOutputs()]


def student_edition(notebooks: str | Path = "notebooks", out: str | Path = "build/student"
                    ) -> list[Path]:
    """Write the student edition of every notebook in ``notebooks`` to ``out``."""
    import nbformat

    notebooks, out = Path(notebooks), Path(out)
    paths = sorted(notebooks.glob("*.ipynb")) if notebooks.is_dir() else []
    if not paths:
        raise VbiInputError(f"--notebooks {notebooks}: no notebooks (*.ipynb) in it")
    source, target = notebooks.resolve(), out.resolve()
    if target == source or source in target.parents or target in source.parents:
        raise VbiInputError(f"--out {out}: it is, holds or lies inside --notebooks "
                            f"{notebooks}, whose notebooks (the answer key) it would "
                            f"overwrite; give a folder outside it")
    if out.exists() and not out.is_dir():
        raise VbiInputError(f"--out {out}: not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise VbiInputError(f"--out {out}: cannot create the folder ({exc.strerror})") from None
    for path in paths:
        nb, resources = nbformat.read(str(path), as_version=4), {}
        for pre in _preprocessors():
            nb, resources = pre.preprocess(nb, resources)
        nbformat.write(nb, str(out / path.name))
    return [out / path.name for path in paths]
