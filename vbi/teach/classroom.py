"""The student edition: the notebooks with every solution replaced by a stub.

The committed notebooks are the instructor edition, solutions marked the nbgrader way;
``vbi student`` runs nbgrader's ``ClearSolutions`` (a code solution becomes
:data:`CODE_STUB`), ``ClearHiddenTests`` (the graded tests' hidden part) and ``LockCells``,
and clears the outputs of the exercise cells and of the cells whose
output states an answer (tagged ``answer:ID``); ``--wheel`` builds the package without the
answer key. Needs the
``[classroom]`` extra (nbgrader).
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from vbi.common import check_folder, write_output
from vbi.errors import VbiInputError

#: what replaces an exercise's solution code: its ``check`` then says "not answered yet",
#: and *Run All* goes on to the end (no cell outside the exercises needs a solution's name)
CODE_STUB = "answer = None  # YOUR ANSWER HERE: replace None by your number (or its code)"


def _preprocessors():
    try:
        from nbconvert.preprocessors import Preprocessor
        from nbgrader.preprocessors import ClearHiddenTests, ClearSolutions, LockCells
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise VbiInputError("the student edition needs nbgrader: pip install "
                            "'vbi-workbook[classroom]'") from exc

    class ClearExerciseOutputs(Preprocessor):
        """Clear the outputs of the exercise (solution) cells and of the cells tagged
        ``answer:ID``, whose output states an exercise's answer (a student who runs the
        notebook sees them again, after the exercise)."""

        def preprocess_cell(self, cell, resources, index):
            tagged = any(t.startswith(ANSWER_TAG) for t in cell.metadata.get("tags", ()))
            if cell.cell_type == "code" and (tagged or cell.metadata.get("nbgrader", {}).get(
                    "solution")):
                cell.outputs = []
                cell.execution_count = None
            return cell, resources

    return [ClearSolutions(enforce_metadata=True, code_stub={"python": CODE_STUB}),
            ClearHiddenTests(enforce_metadata=True), LockCells(), ClearExerciseOutputs()]


#: the documents of docs/ the notebooks link to that the student edition carries (in its
#: own docs/ folder; the instructor's guide stays out)
STUDENT_DOCS = ("MODEL.md", "references.md", "troubleshooting.md")

#: the tag of a cell whose output states the answer of exercise ID (``answer:ID``)
ANSWER_TAG = "answer:"

#: the largest notebook read, bytes (the largest committed one is under 1 MB)
MAX_NOTEBOOK_BYTES = 50 * 2**20


def student_edition(notebooks: str | Path = "notebooks", out: str | Path = "build/student"
                    ) -> list[Path]:
    """Write the student edition of every notebook in ``notebooks`` to ``out``: every
    notebook is read and checked, and every target checked, before any is written."""
    if not str(out):
        raise VbiInputError("--out '': give a folder for the student edition")
    notebooks, out = Path(notebooks), Path(out)
    paths = sorted(notebooks.glob("*.ipynb")) if notebooks.is_dir() else []
    if not paths:
        raise VbiInputError(f"--notebooks {notebooks}: no notebooks (*.ipynb) in it")
    source, target = _real(notebooks, "--notebooks"), _real(out, "--out")
    check_folder(target, "--out", out)
    if target == source or source in target.parents or target in source.parents:
        raise VbiInputError(f"--out {out}: it is, holds or lies inside --notebooks "
                            f"{notebooks}, whose notebooks (the answer key) it would "
                            f"overwrite; give a folder outside it")
    if out.exists() and not out.is_dir():
        raise VbiInputError(f"--out {out}: not a folder")
    editions = [_edition(path) for path in paths]
    for path in paths:  # only regular files are replaced: never through a link or a pipe
        there = out / path.name
        if there.is_symlink() or (there.exists() and not there.is_file()):
            raise VbiInputError(f"--out {out}: {there} is not a regular file (a link, a "
                                f"pipe or a folder): remove it, the edition writes files")
    try:
        out.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=out).close()  # a folder this process may write in
    except OSError as exc:
        raise VbiInputError(f"--out {out}: cannot write there ({exc.strerror})") from None
    for path, text in zip(paths, editions, strict=True):
        write_output(out / path.name, lambda fh, text=text: fh.write(text))
    docs = [notebooks.parent / "docs" / name for name in STUDENT_DOCS]
    if all(d.is_file() for d in docs):  # the documents the notebooks link to, beside them
        (out / "docs").mkdir(exist_ok=True)
        for d in docs:
            write_output(out / "docs" / d.name, lambda fh, d=d: fh.write(d.read_text()))
    return [out / path.name for path in paths]


def _real(path: Path, option: str) -> Path:
    try:
        return path.resolve()
    except (RuntimeError, OSError):  # Python 3.11's word for a loop of symbolic links
        raise VbiInputError(f"{option} {path}: a loop of symbolic links") from None


def _edition(path: Path) -> str:
    """The student edition of the notebook ``path``, as text."""
    import nbformat

    nb = read_notebook(path)
    for i, cell in enumerate(nb.cells):  # nbgrader reads these as mappings of lists
        meta = cell.get("metadata", {})
        if not isinstance(meta.get("nbgrader", {}), dict) or not isinstance(
                meta.get("tags", []), list):
            raise VbiInputError(f"--notebooks: {path}: cell {i}'s metadata 'nbgrader' must be "
                                f"a mapping and 'tags' a list")
    resources = {}
    try:
        for pre in _preprocessors():
            nb, resources = pre.preprocess(nb, resources)
    except RuntimeError as exc:  # nbgrader: a BEGIN SOLUTION without its END, or nested
        raise VbiInputError(f"--notebooks: {path}: {exc}") from None
    for cell in nb.cells:  # its docs/ sits beside the notebooks, not one folder up
        if cell.cell_type == "markdown":
            cell.source = cell.source.replace("](../docs/", "](docs/")
    text = nbformat.writes(nb)
    return text if text.endswith("\n") else text + "\n"  # as nbformat.write ends a file


def read_notebook(path: Path):
    """The notebook ``path`` (a regular file of at most :data:`MAX_NOTEBOOK_BYTES`, valid
    JSON in UTF-8, a valid notebook), or an input error naming it."""
    import nbformat

    try:
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise VbiInputError(f"--notebooks: {path} is not a notebook file (a pipe, a "
                                    f"device or a folder)")
            raw = f.read(MAX_NOTEBOOK_BYTES + 1)
        if len(raw) > MAX_NOTEBOOK_BYTES:
            raise VbiInputError(f"--notebooks: {path} is larger than "
                                f"{MAX_NOTEBOOK_BYTES // 2**20} MiB")
        nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
        nbformat.validate(nb)
    except VbiInputError:
        raise
    except OSError as exc:
        raise VbiInputError(f"--notebooks: cannot read {path} ({exc.strerror})") from None
    except (UnicodeDecodeError, ValueError, AttributeError, TypeError, KeyError,
            RecursionError, nbformat.ValidationError) as exc:  # NotJSONError: a ValueError
        raise VbiInputError(f"--notebooks: {path} is not a notebook "
                            f"({str(exc).splitlines()[0][:120]})") from None
    return nb


#: what the student's package leaves out: the exercises' answers and the instructor's tools
ANSWER_KEY = "vbi/teach/exercises"


def student_wheel(out: str | Path) -> Path:
    """Build the wheel students install: the package of this source checkout without
    :data:`ANSWER_KEY` (their ``check`` reads the hashed ``checks.json``). Built by
    hatchling, the project's own build backend, with one exclusion added."""
    import tomllib

    root = Path(__file__).resolve().parents[2]
    if not (root / "pyproject.toml").is_file() or not (root / ANSWER_KEY).is_dir():
        raise VbiInputError(f"--wheel: {root} is not the workbook's source checkout (no "
                            f"pyproject.toml beside vbi/): build the student wheel from one")
    try:
        from hatchling.builders.wheel import WheelBuilder
    except ImportError:  # pragma: no cover - depends on the installation
        raise VbiInputError("--wheel needs hatchling: pip install "
                            "'vbi-workbook[classroom]'") from None
    config = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    wheel = config["tool"]["hatch"]["build"]["targets"]["wheel"]
    wheel["exclude"] = [*wheel.get("exclude", []), ANSWER_KEY, "**/__pycache__"]
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        built = WheelBuilder(str(root), config=config).build(directory=str(out),
                                                             versions=["standard"])
        return Path(next(iter(built)))
    except OSError as exc:
        raise VbiInputError(f"--wheel: cannot write into {out} ({exc.strerror})") from None

