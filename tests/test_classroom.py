"""The classroom edition: every notebook states its objectives and key points and has its
exercises; every exercise's check accepts the package's own answer, rejects answers 20 %
off and reaches every hint; the student edition has no solution and runs except in the
exercise cells; the schematic draws every symbol with the documented signs."""

import json
import math
import pathlib
import re

import pytest

from vbi.teach import checks
from vbi.teach import exercises as ex
from vbi.teach.classroom import CODE_STUB

ROOT = pathlib.Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
STUDIED = [p for p in NOTEBOOKS if not p.stem.startswith("00")]
VERBS = {"compute", "predict", "explain", "compare", "derive", "identify", "estimate",
         "interpret", "use", "relate", "reproduce", "judge", "decide", "check", "show",
         "measure", "describe", "evaluate", "recognise", "quantify", "read", "locate",
         "distinguish", "set", "run", "build", "project", "justify", "assess", "test"}
MIN_EXERCISES = {"01": 3}
HEADING = re.compile(r"^### Exercise (\d\d\.\d+) \((compute|predict|derive|explain)\) — (.+)$",
                     re.M)


def _cells(path):
    return json.loads(path.read_text())["cells"]


def _src(cell):
    return "".join(cell["source"])


def _bullets(text, after):
    lines = text[text.index(after):].splitlines()[1:]
    out = []
    for line in lines:
        if re.match(r"^\s*([-*]|\d+\.)\s+", line):
            out.append(re.sub(r"^\s*([-*]|\d+\.)\s+", "", line))
        elif out and line.strip() == "":
            break
        elif out and line.startswith("  "):
            continue
        elif out:
            break
    return out


@pytest.mark.parametrize("path", STUDIED, ids=[p.stem for p in STUDIED])
def test_each_notebook_states_objectives_prerequisites_time_and_key_points(path):
    cells = _cells(path)
    head = "\n".join(_src(c) for c in cells[:3] if c["cell_type"] == "markdown")
    assert "**Learning objectives.**" in head, "no objectives cell at the top"
    objectives = _bullets(head, "**Learning objectives.**")
    assert 3 <= len(objectives) <= 5, objectives
    for line in objectives:
        verb = re.sub(r"[^a-z]", "", line.split()[0].lower())
        assert verb in VERBS, f"objective without an observable verb: {line!r}"
    assert "**Prerequisites.**" in head and "**Time.**" in head
    tail = [c for c in cells[-4:] if c["cell_type"] == "markdown"
            and _src(c).startswith("## Key points")]
    assert tail, "no '## Key points' cell among the last cells"
    points = _bullets(_src(tail[0]), "## Key points")
    assert 3 <= len(points) <= 5, points


def _exercise_cells(path):
    """(id, kind, markdown index, answer cell) of each exercise heading."""
    cells = _cells(path)
    out = []
    for i, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        for m in HEADING.finditer(_src(cell)):
            answer = next((c for c in cells[i + 1:i + 4]
                           if c.get("metadata", {}).get("nbgrader", {}).get("solution")), None)
            out.append((m.group(1), m.group(2), i, answer))
    return out


@pytest.mark.parametrize("path", STUDIED, ids=[p.stem for p in STUDIED])
def test_each_notebook_has_its_exercises_each_with_an_answer_cell(path):
    nb = path.stem[:2]
    found = _exercise_cells(path)
    assert len(found) >= MIN_EXERCISES.get(nb, 2), f"{len(found)} exercises"
    kinds = {kind for _, kind, _, _ in found}
    assert len(kinds) >= 2 or len(found) < 2, "give exercises of mixed kinds"
    for exercise_id, kind, i, answer in found:
        assert exercise_id.startswith(nb + "."), exercise_id
        registered = ex.get(exercise_id)
        assert registered.kind == kind, exercise_id
        assert answer is not None, f"{exercise_id}: no nbgrader solution cell after c{i}"
        text = _src(answer)
        if kind == "explain":
            assert answer["cell_type"] == "markdown", exercise_id
        else:
            assert answer["cell_type"] == "code", exercise_id
            assert "### BEGIN SOLUTION" in text and "### END SOLUTION" in text, exercise_id
            after = text.split("### END SOLUTION", 1)[1]
            assert f'check("{exercise_id}"' in after, f"{exercise_id}: check after the solution"


def test_every_registered_exercise_is_in_its_notebook_and_there_are_enough():
    in_notebooks = {e for p in STUDIED for e, *_ in _exercise_cells(p)}
    registered = {e.id for e in ex.all_exercises()}
    assert registered == in_notebooks
    assert len(registered) >= 25


EXERCISES = [e for e in ex.all_exercises() if e.kind != "explain"] if NOTEBOOKS else []


#: exercises whose answer takes more than ~10 s to compute (10.1 runs the FE beam)
SLOW = {"10.1"}


@pytest.mark.parametrize("exercise", [
    pytest.param(e, marks=pytest.mark.slow) if e.id in SLOW else e for e in EXERCISES],
    ids=[e.id for e in EXERCISES])
def test_check_accepts_the_answer_rejects_20_percent_and_reaches_every_hint(exercise):
    from vbi import VbiInputError

    try:
        ref = ex.reference(exercise.id)
    except VbiInputError as exc:  # the FE exercises need openseespy
        pytest.skip(f"{exercise.id}: {exc}")
    assert math.isfinite(ref)
    ok, message = checks.feedback(exercise.id, ref)
    assert ok, message
    for factor in (0.8, 1.2):
        wrong = ref * factor if ref else factor - 1.0
        ok, message = checks.feedback(exercise.id, wrong)
        assert not ok, f"{exercise.id} accepts {factor} x the answer"
        for digits in (2, 3, 4):  # the answer never appears in the feedback
            assert f"{ref:.{digits}g}" not in message
    far = ref * 1.37 if ref else 1.0
    assert not any(math.isclose(far, m.value(), rel_tol=exercise.rel_tol)
                   for m in exercise.mistakes)
    for attempt, hint in enumerate(exercise.hints, start=1):
        assert hint in checks.feedback(exercise.id, far, attempt)[1]
    for mistake in exercise.mistakes:
        value = float(mistake.value())
        assert not math.isclose(value, ref, rel_tol=exercise.rel_tol), \
            f"{exercise.id}: the mistake {mistake.what!r} is within tolerance of the answer"
        assert mistake.hint in checks.feedback(exercise.id, value)[1]


def test_check_talks_to_the_student(capsys):
    import numpy as np
    import sympy

    first = EXERCISES[0]
    assert "give your answer as a number" in checks.feedback(first.id, "ten")[1]
    assert "finite" in checks.feedback(first.id, float("nan"))[1]
    with pytest.raises(KeyError):
        ex.get("99.9")
    checks.check("99.9", 1.0)  # one line naming the known exercises, not a traceback
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "no exercise '99.9'" in out and first.id in out
    ref = ex.reference(first.id)
    for same in (np.float32(ref), np.array(ref), sympy.Float(ref), sympy.Rational(ref)):
        assert checks.feedback(first.id, same)[0], type(same)  # numbers of NumPy and SymPy


def _nonzero_reference(exercise) -> float:
    """The exercise's answer; the test skipped where it cannot be computed here (the FE
    exercises need openseespy) or is zero (no octave, no factor)."""
    from vbi import VbiInputError

    try:
        ref = ex.reference(exercise.id)
    except VbiInputError as exc:
        pytest.skip(f"{exercise.id}: {exc}")
    if ref == 0:
        pytest.skip("an answer of zero: no octave and no factor")
    return ref


@pytest.mark.parametrize("exercise", [e for e in EXERCISES if e.id not in SLOW],
                         ids=[e.id for e in EXERCISES if e.id not in SLOW])
def test_feedback_tells_a_search_no_more_than_the_octave_of_the_answer(exercise):
    """Two wrong numbers in the same octave (floor(log2 |x|)) that are neither the answer
    nor a named wrong turn or slip get the same words: a bisection or a search on ratios
    that reads the feedback learns the answer to a factor of 2, never closer."""
    ref = _nonzero_reference(exercise)
    named = [float(m.value()) for m in exercise.mistakes]
    factors = [f for f, _ in checks.slips(exercise.unit)]

    def plain(x):
        return not (math.isclose(x, ref, rel_tol=3 * exercise.rel_tol) or any(
            math.isclose(x, v, rel_tol=3 * exercise.rel_tol) for v in named) or any(
            math.isclose(x / f, ref, rel_tol=3 * exercise.rel_tol) for f in factors))

    octave = math.floor(math.log2(abs(ref)))
    for k in range(octave - 8, octave + 9):
        xs = [math.copysign(2.0 ** (k + t), ref) for t in (0.01, 0.23, 0.5, 0.77, 0.99)]
        said = {checks.feedback(exercise.id, x, 1)[1] for x in xs if plain(x)}
        assert len(said) <= 1, (k, said)
        for message in said:
            words = message.split(" — hint:")[0]
            assert "%" not in words and not any(c.isdigit() for c in words), words


def test_the_schematic_draws_every_symbol_with_the_documented_signs():
    import matplotlib

    matplotlib.use("Agg")
    from vbi.teach.schematic import draw_system

    s = draw_system()
    text = " ".join(s.labels)
    for symbol in ("m1", "I1", "m2", "m3", "k1", "k2", "k3", "k4", "c1", "c2", "c3", "c4",
                   "e1", "e2", "u1", "u2", "u3", "θ", "w(x,t)", "x", "V", "P", "r(x)",
                   "x1 = Vt − ℓ", "x2 = Vt"):
        assert symbol in text, symbol
    for up in ("u1", "u2", "u3", "w"):  # displacements positive up
        _, _, dx, dy = s.arrows[up]
        assert dx == 0 and dy > 0, up
    for right in ("x", "V"):
        _, _, dx, dy = s.arrows[right]
        assert dx > 0 and dy == 0, right
    assert s.arrows["P_left"][2] > 0 > s.arrows["P_right"][2]  # compression: inward
    assert s.rotation["theta"] == +1  # nose-up pitch: counter-clockwise


def _solution_texts(cells):
    """The lines of every solution (code between the markers; whole Markdown answers)."""
    lines = []
    for cell in cells:
        if not cell.get("metadata", {}).get("nbgrader", {}).get("solution"):
            continue
        text = _src(cell)
        if cell["cell_type"] == "code":
            inside = False
            for line in text.splitlines():
                if "### BEGIN SOLUTION" in line:
                    inside = True
                elif "### END SOLUTION" in line:
                    inside = False
                elif inside:
                    lines.append(line.strip())
        else:
            lines += [line.strip() for line in text.splitlines()]
    return [line for line in lines if len(line) > 12]  # not 'pass', blank or a bracket


@pytest.fixture(scope="module")
def student(tmp_path_factory):
    pytest.importorskip("nbgrader")
    from vbi.teach.classroom import student_edition

    out = tmp_path_factory.mktemp("student")
    student_edition(ROOT / "notebooks", out)
    return out


def test_the_student_edition_contains_no_solution(student):
    for path in NOTEBOOKS:
        solutions = _solution_texts(_cells(path))
        text = "\n".join(_src(c) for c in _cells(student / path.name))
        assert "BEGIN SOLUTION" not in text
        for line in solutions:
            assert line not in text, f"{path.name}: solution line left: {line!r}"


#: a number as a notebook writes it (not a part of a name or of a longer number)
_NUMBER = re.compile(r"(?<![\w.])[-−]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.]\d)")


def _significant(raw: str) -> int:
    return len(raw.lstrip("-−").lower().split("e")[0].replace(".", "").lstrip("0"))


def _outputs_text(cell) -> str:
    """Everything a cell's outputs show as text: streams, text/plain, HTML and Markdown
    (an image's alt text is in its HTML or Markdown)."""
    parts = []
    for out in cell.get("outputs", ()):
        parts.append("".join(out.get("text", "")))
        parts += ["".join(v) for k, v in out.get("data", {}).items() if k.startswith("text/")]
    return "\n".join(parts)


def _stated(exercise, text: str) -> list[str]:
    """The numbers of ``text`` that answer ``exercise`` (nbgrader's hidden test would pass
    them), written with two significant digits or more: a lone digit (a section's "3.") is
    no statement of an answer of 3."""
    found = []
    for match in _NUMBER.finditer(text):
        raw = match.group()
        if _significant(raw) >= 2 and ex.graded(exercise.id, float(raw.replace("−", "-"))):
            found.append(raw)
    return found


def _tags(cell, kind):
    return {t.split(":", 1)[1] for t in cell["metadata"].get("tags", ()) if t.startswith(kind)}


@pytest.mark.parametrize("exercise", EXERCISES, ids=[e.id for e in EXERCISES])
def test_no_student_notebook_states_an_answer(student, exercise):
    """The student's notebook states no exercise's answer: no output shows a number that
    would pass its check (cells tagged answer:ID are cleared; a cell tagged coincides:ID
    holds other quantities within the tolerance, named in the exercise), and no text above
    or in the exercise's cell does. Every tag is needed: an answer:ID cell's instructor
    output states the answer, a coincides:ID cell a number within the tolerance."""
    from vbi import VbiInputError

    try:
        ex.reference(exercise.id)
    except VbiInputError as exc:  # the FE exercise needs openseespy
        pytest.skip(f"{exercise.id}: {exc}")
    path = next(p for p in NOTEBOOKS if p.name.startswith(exercise.id[:2]))
    mine, theirs = _cells(path), _cells(student / path.name)
    at = next(i for i, c in enumerate(theirs) if f'check("{exercise.id}"' in _src(c))
    for i, (cell, edition) in enumerate(zip(mine, theirs, strict=True)):
        shown = _outputs_text(edition) + ("\n" + _src(edition) if i <= at else "")
        if exercise.id in _tags(cell, "coincides:"):
            assert exercise.coincidences, f"{exercise.id}: cell {i} coincides: say with what"
            assert _stated(exercise, _outputs_text(cell) + _src(cell)), \
                f"{exercise.id}: cell {i} is tagged coincides but holds no such number"
            continue
        assert not _stated(exercise, shown), (
            f"{exercise.id}: cell {i} of the student's {path.name} states the answer")
        if exercise.id in _tags(cell, "answer:"):
            assert edition.get("outputs") == [], f"{exercise.id}: cell {i} not cleared"
            assert _stated(exercise, _outputs_text(cell)), \
                f"{exercise.id}: cell {i} is tagged answer but its output states no answer"


def test_the_student_s_check_table_holds_no_answer_and_is_the_packages():
    """vbi/teach/checks.json (what a student's check reads) is what the package writes,
    and no number in it passes a check (the answers are only hashes of their bins)."""
    from vbi.teach.exercises.__main__ import checks_json

    text = checks.TABLE.read_text(encoding="utf-8")
    assert text == checks_json(), ("vbi/teach/checks.json is stale; run: python -m "
                                   "vbi.teach.exercises --checks vbi/teach/checks.json")
    for entry in json.loads(text):
        if entry["kind"] != "explain":
            words = json.dumps({k: v for k, v in entry.items() if k not in ("answer", "salt")})
            assert not _stated(ex.get(entry["id"]), words), entry["id"]
            assert all(re.fullmatch(r"[0-9a-f]{32}", h) for h in entry["answer"])


def test_the_hashed_check_agrees_with_the_exact_one():
    """check's bins recognise what math.isclose accepts, give or take an eighth of the
    tolerance: every number within 7/8 of it is right, none beyond 9/8 of it."""
    for exercise in EXERCISES[:6]:
        ref = ex.reference(exercise.id)
        half = -math.log1p(-exercise.rel_tol)  # isclose's half-width in ln |x|
        for t in (-7 / 8, -1 / 2, 0.0, 1 / 3, 7 / 8):
            assert checks.feedback(exercise.id, ref * math.exp(t * half))[0], (exercise.id, t)
        for t in (-9 / 8, 9 / 8, 2.0):
            assert not checks.feedback(exercise.id, ref * math.exp(t * half))[0]


def _names(source: str) -> tuple[set[str], set[str]]:
    """``(bound, needed)`` by a cell's code: the names it binds (assignments, loops, defs,
    imports) and those it reads that it does not bind itself (IPython's ``%`` and ``!``
    lines dropped)."""
    import ast

    code = "\n".join(line for line in source.splitlines()
                     if not line.lstrip().startswith(("%", "!")))
    bound, read = set(), set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Name):
            (read if isinstance(node.ctx, ast.Load) else bound).add(node.id)
        elif isinstance(node, ast.FunctionDef | ast.ClassDef):
            bound.add(node.name)
        elif isinstance(node, ast.alias):
            bound.add((node.asname or node.name).split(".")[0])
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
    return bound, read - bound


def _missing_in_student_edition(instructor: list, student: list) -> list[str]:
    """Where a cell of the student edition reads a name that only an exercise's solution
    binds (the stub raises before it): ``"cell i: name (from the exercise in cell j)"``."""
    last = {}  # name -> the index of the exercise cell whose solution alone bound it last
    problems = []
    for i, (mine, theirs) in enumerate(zip(instructor, student, strict=True)):
        if mine["cell_type"] != "code":
            continue
        if mine.get("metadata", {}).get("nbgrader", {}).get("solution"):
            before_stub = _src(theirs).split(CODE_STUB, 1)[0]
            kept, _ = _names(before_stub + "\n" + CODE_STUB)  # the stub binds `answer`
            solved, _ = _names(_src(mine))
            last.update({n: i for n in solved - kept})
            last = {n: j for n, j in last.items() if n not in kept}
            continue
        bound, needed = _names(_src(mine))
        problems += [f"cell {i}: {n} (from the exercise in cell {last[n]})"
                     for n in sorted(needed & set(last))]
        last = {n: j for n, j in last.items() if n not in bound}
    return problems


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_cell_of_the_student_edition_needs_what_only_a_solution_defines(student, path):
    """Every cell outside the exercises runs in the student edition: none reads a name that
    only an exercise's solution binds (static, on every notebook: nbval has already run
    each one with its solutions; the next test executes one student edition for real)."""
    assert _missing_in_student_edition(_cells(path), _cells(student / path.name)) == []


def test_the_static_check_finds_a_cell_that_needs_a_solution():
    """The check above can fail: a cell that reads the exercise's ``span`` is found, one
    that binds it first is not, and a name the stub keeps is no problem."""
    def code(text, solution=False):
        meta = {"nbgrader": {"solution": True}} if solution else {}
        return {"cell_type": "code", "source": text, "metadata": meta}

    instructor = [code("x = 1"), code("kept = 2\n### BEGIN SOLUTION\nspan = 3\nanswer = span"
                                       "\n### END SOLUTION\ncheck(answer)", True),
                  code("print(span, kept, x)"), code("span = 4"), code("print(span)")]
    student = [*instructor]
    student[1] = code(f"kept = 2\n{CODE_STUB}\ncheck(answer)", True)
    assert _missing_in_student_edition(instructor, student) == [
        "cell 2: span (from the exercise in cell 1)"]


@pytest.mark.timeout(900)
def test_the_student_edition_runs_to_the_end_and_says_what_is_unanswered(student):
    """One student edition executed top to bottom with errors allowed (notebook 05, short,
    three exercises between the figures): no cell fails (*Run All* reaches the end), and
    every exercise cell with a check says it is not answered yet."""
    import os

    import nbformat
    from nbclient import NotebookClient

    path = ROOT / "notebooks" / "05_roughness.ipynb"
    nb = nbformat.read(str(student / path.name), as_version=4)
    env_backend = os.environ.pop("MPLBACKEND", None)
    try:
        NotebookClient(nb, timeout=600, kernel_name="python3", allow_errors=True,
                       resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    finally:
        if env_backend is not None:
            os.environ["MPLBACKEND"] = env_backend
    failed = {i for i, c in enumerate(nb.cells) if c.cell_type == "code"
              and any(o.get("output_type") == "error" for o in c.get("outputs", []))}
    exercises = {i for i, c in enumerate(nb.cells) if c.cell_type == "code"
                 and c.get("metadata", {}).get("nbgrader", {}).get("solution")}
    said = {i for i in exercises if "not answered yet" in "".join(
        o.get("text", "") for o in nb.cells[i].get("outputs", []))}
    assert not failed and said == exercises and len(exercises) >= 2, (failed, said, exercises)


def test_the_instructor_guide_quotes_the_packages_answers():
    """docs/instructor.md's exercise section is what `python -m vbi.teach.exercises` generates
    now: the answers it quotes cannot drift from what `check` accepts."""
    from vbi.teach.exercises.__main__ import BEGIN, END, markdown

    text = (ROOT / "docs" / "instructor.md").read_text()
    committed = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert committed == markdown().strip(), \
        "run: python -m vbi.teach.exercises --write docs/instructor.md"


def test_vbi_student_writes_the_edition_and_refuses_a_missing_folder(tmp_path, capsys):
    pytest.importorskip("nbgrader")
    from vbi.cli import main

    assert main(["student", "--notebooks", str(tmp_path / "none"), "--out",
                 str(tmp_path / "s")]) == 2
    assert "no notebooks" in capsys.readouterr().err
    assert main(["student", "--notebooks", str(ROOT / "notebooks"), "--out",
                 str(tmp_path / "s")]) == 0
    assert sorted(p.name for p in (tmp_path / "s").glob("*.ipynb")) == \
        [p.name for p in NOTEBOOKS]


def test_vbi_student_never_writes_into_its_source(tmp_path, capsys):
    """The committed notebooks are the answer key: an output folder that is the source,
    holds it or lies inside it is refused, and so is a file, with nothing written."""
    pytest.importorskip("nbgrader")
    from vbi.cli import main

    src = tmp_path / "course" / "notebooks"
    src.mkdir(parents=True)
    key = src / "01.ipynb"
    key.write_bytes((ROOT / "notebooks" / NOTEBOOKS[0].name).read_bytes())
    before = key.read_bytes()
    (tmp_path / "a-file").write_text("x")
    for out in (src, src / "student", tmp_path / "course", tmp_path, src / ".." / "notebooks",
                tmp_path / "a-file"):
        assert main(["student", "--notebooks", str(src), "--out", str(out)]) == 2, out
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--out" in err and "Traceback" not in err, err
        assert key.read_bytes() == before and not (src / "student").exists()
    assert main(["student", "--notebooks", str(src), "--out", str(tmp_path / "s")]) == 0
    assert key.read_bytes() == before and (tmp_path / "s" / "01.ipynb").exists()


@pytest.mark.parametrize("exercise", [e for e in EXERCISES if e.id not in SLOW],
                         ids=[e.id for e in EXERCISES if e.id not in SLOW])
def test_every_exercise_diagnoses_a_unit_a_factor_of_2_and_the_sign(exercise):
    ref = _nonzero_reference(exercise)
    named = [float(m.value()) for m in exercise.mistakes]
    for factor, words in [(1000, "1000 times"), (1e-3, "a thousandth"), (100, "100 times"),
                          (0.01, "a hundredth"), (-1, "the sign"), (2, "twice"),
                          (0.5, "half")]:
        slipped = ref * factor
        if any(math.isclose(slipped, v, rel_tol=exercise.rel_tol) for v in named):
            continue  # the exercise's own wrong turn says more
        ok, message = checks.feedback(exercise.id, slipped)
        assert not ok and words in message, (factor, message)


def test_the_setup_check_says_which_loop_runs_and_flags_a_slow_update(monkeypatch):
    from vbi.teach import setup

    monkeypatch.setenv("VBI_KERNEL", "numpy")
    monkeypatch.setattr(setup, "WIDGET_BUDGET", 0.0)  # any crossing is then too slow
    said = setup.lines()
    assert said[0].startswith("Python 3.") and "integrator: the NumPy reference loop" in said[2]
    timed = next(line for line in said if line.startswith("one Table 2 crossing"))
    assert "! over 0.0 s" in timed and "troubleshooting" in timed
    assert (ROOT / "docs" / "troubleshooting.md").is_file()


@pytest.mark.timeout(300)
def test_the_student_wheel_has_no_answer_key_and_its_check_still_works(tmp_path):
    """`vbi student --wheel`: the package students install leaves out vbi/teach/exercises;
    run from that wheel alone, check() recognises an answer and the answer key does not
    import."""
    import os
    import subprocess
    import sys
    import zipfile

    pytest.importorskip("hatchling")
    from vbi.teach.classroom import ANSWER_KEY, student_wheel

    wheel = student_wheel(tmp_path / "dist")
    names = zipfile.ZipFile(wheel).namelist()
    assert not [n for n in names if n.startswith(ANSWER_KEY) or "__pycache__" in n]
    assert {"vbi/teach/checks.py", "vbi/teach/checks.json", "vbi/_data/cases/table2.toml"} \
        <= set(names)
    zipfile.ZipFile(wheel).extractall(tmp_path / "site")
    answer = ex.reference("08.1")
    probe = ("import importlib.util, vbi; from vbi.teach.checks import check\n"
             f"check('08.1', {answer!r}); check('08.1', {answer * 1000!r})\n"
             "print(vbi.__file__); print(importlib.util.find_spec('vbi.teach.exercises'))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(tmp_path / "site")})
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("08.1: correct") and "1000 times" in lines[1], lines
    assert lines[2].startswith(str(tmp_path / "site")) and lines[3] == "None", lines


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_the_students_book_has_no_guide_no_solution_and_no_cleared_output():
    """`make student-book`: the book of the student edition, without the instructor's
    guide; no page holds a solution line or a line of an output the edition clears."""
    import html
    import subprocess

    pytest.importorskip("sphinx")
    done = subprocess.run(["make", "-s", "student-book"], cwd=ROOT, capture_output=True,
                          text=True, timeout=800)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    book = ROOT / "build" / "student-book"
    assert not list(book.rglob("instructor*"))
    assert (book / "notebooks" / "docs" / "MODEL.html").is_file()
    for page in book.glob("notebooks/**/*.html"):  # every link of a page lands
        for target in re.findall(r'href="([^"#:?]*)(?:\?[^"#]*)?(?:#([^"]*))?"',
                                 page.read_text()):
            name, fragment = target
            there = (page.parent / name).resolve() if name else page
            assert there.exists(), (page, name)
            if fragment and there.suffix == ".html":
                assert f'id="{fragment}"' in there.read_text(), (page, name, fragment)
    for path in NOTEBOOKS:
        page = html.unescape((book / "notebooks" / f"{path.stem}.html").read_text())
        for line in _solution_texts(_cells(path)):
            assert html.escape(line) not in page and line not in page, (path.name, line)
        for cell in _cells(path):
            if _tags(cell, "answer:"):
                for line in _outputs_text(cell).splitlines():
                    if _NUMBER.search(line) and len(line.strip()) > 12:
                        assert line.strip() not in page, (path.name, line)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_nbgrader_grades_a_lab_with_its_own_gradebook(tmp_path, monkeypatch):
    """A course built with docs/nbgrader_config.py, through nbgrader's API and its SQLite
    gradebook: generate_assignment gives the student edition (the same cells as `vbi
    student`, hidden tests removed); autograding the instructor's solutions gives every
    autograded point, the untouched release none, and one unit slip (02.1 in mm) loses
    exactly that exercise's points; the explain cell waits for the grader's hand."""
    import os
    import shutil
    import sys

    from nbgrader.api import Gradebook
    from nbgrader.apps import NbGraderAPI
    from traitlets.config import Config, PyFileConfigLoader

    monkeypatch.setenv("PATH", f"{os.path.dirname(sys.executable)}{os.pathsep}"
                       f"{os.environ['PATH']}")  # nbgrader runs its venv's `alembic`
    name = "02_validation_moving_mass"
    root = tmp_path / "course"
    (root / "source" / "lab").mkdir(parents=True)
    shutil.copy(ROOT / "notebooks" / f"{name}.ipynb", root / "source" / "lab")
    config = Config(PyFileConfigLoader("nbgrader_config.py", str(ROOT / "docs")).load_config())
    config.CourseDirectory.root = str(root)
    config.CourseDirectory.db_url = db = f"sqlite:///{root / 'gradebook.db'}"
    api = NbGraderAPI(config=config)
    done = api.generate_assignment("lab")
    assert done["success"], done["error"][-2000:]
    release = json.loads((root / "release" / "lab" / f"{name}.ipynb").read_text())

    from vbi.teach.classroom import student_edition

    student_edition(ROOT / "notebooks", tmp_path / "student")
    ours = _cells(tmp_path / "student" / f"{name}.ipynb")
    # the same cells (ours link to the docs/ it carries beside the notebooks)
    assert [_src(c) for c in release["cells"]] == [
        _src(c).replace("](docs/", "](../docs/") for c in ours]
    assert "HIDDEN TESTS" not in json.dumps(release) and "graded(" not in json.dumps(release)

    solved = _cells(ROOT / "notebooks" / f"{name}.ipynb")
    slip = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text())
    for cell in slip["cells"]:
        if cell["metadata"].get("nbgrader", {}).get("grade_id") == "ex-02-1":
            cell["source"] = _src(cell).replace("### END SOLUTION",
                                                "answer = answer * 1000  # in mm\n"
                                                "### END SOLUTION")
    submissions = {"solved": json.dumps({**slip, "cells": solved}), "untouched":
                   json.dumps(release), "slip": json.dumps(slip)}
    for student, text in submissions.items():
        folder = root / "submitted" / student / "lab"
        folder.mkdir(parents=True)
        (folder / f"{name}.ipynb").write_text(text)
        done = api.autograde("lab", student)
        assert done["success"], done["error"][-2000:]
    points = {e.id: ex.POINTS[e.kind] for e in ex.all_exercises() if e.id.startswith("02.")}
    auto = sum(p for i, p in points.items() if ex.get(i).kind != "explain")
    with Gradebook(db) as gradebook:
        scores = {s: gradebook.find_submission_notebook(name, "lab", s) for s in submissions}
        assert scores["solved"].max_score == sum(points.values())
        assert (scores["solved"].code_score, scores["solved"].max_code_score) == (auto, auto)
        assert scores["untouched"].code_score == 0
        assert scores["slip"].code_score == auto - points["02.1"]
        graded = {g.name: g.score for g in scores["slip"].grades}
        assert graded["test-02-1"] == 0 and graded["test-02-3"] == points["02.3"]
        assert scores["solved"].needs_manual_grade  # the explain cell: by hand


@pytest.mark.parametrize("path", STUDIED, ids=[p.stem for p in STUDIED])
def test_every_exercise_is_an_nbgrader_cell_with_its_points(path):
    """A number asked for: its answer cell (solution, not graded), then a locked test cell
    with the kind's points whose hidden test asserts graded(id, answer); an explanation: a
    Markdown answer cell graded by hand with its points. Grade ids follow the exercises."""
    cells = _cells(path)
    seen = set()
    for i, cell in enumerate(cells):
        meta = cell["metadata"].get("nbgrader", {})
        if not meta.get("solution"):
            continue
        if cell["cell_type"] == "markdown":
            exercise_id = HEADING.findall("\n".join(_src(c) for c in cells[:i]))[-1][0]
            exercise = ex.get(exercise_id)
            assert exercise.kind == "explain" and meta["grade"] is True
            assert meta["points"] == ex.POINTS["explain"]
        else:
            exercise = ex.get(re.search(r'check\("(\d\d\.\d+)"', _src(cell)).group(1))
            test = cells[i + 1]
            tmeta = test["metadata"]["nbgrader"]
            assert meta["grade"] is False and tmeta["grade"] and tmeta["locked"]
            assert not tmeta["solution"] and tmeta["points"] == ex.POINTS[exercise.kind]
            hidden = _src(test).split("### BEGIN HIDDEN TESTS", 1)[1]
            assert f'assert graded("{exercise.id}", answer)' in hidden
            assert tmeta["grade_id"] == f"test-{exercise.id.replace('.', '-')}"
        assert meta["grade_id"] == f"ex-{exercise.id.replace('.', '-')}"
        seen.add(exercise.id)
    assert seen == {e.id for e in ex.all_exercises() if e.id[:2] == path.stem[:2]}


def _slug(heading: str) -> str:
    """A heading's anchor, as GitHub, JupyterLab and MyST (myst_heading_anchors) make it."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower().replace(" ", "-"))


def _anchors(path: pathlib.Path) -> set[str]:
    if path.suffix == ".ipynb":
        text = "\n".join(_src(c) for c in _cells(path) if c["cell_type"] == "markdown")
    else:
        text = path.read_text()
    return {_slug(h) for h in re.findall(r"^#{1,6} (.+)$", text, re.M)}


def _broken_links(folder: pathlib.Path) -> list[str]:
    """Every relative link of the notebooks' Markdown in ``folder`` that does not land: a
    missing file, or a #fragment that is no heading of its target."""
    broken, checked = [], 0
    for path in sorted(folder.glob("*.ipynb")):
        for cell in _cells(path):
            if cell["cell_type"] != "markdown":
                continue
            for target in re.findall(r"\]\(([^)\s]+)\)", _src(cell)):
                if re.match(r"[a-z]+:", target):
                    continue  # https:, mailto:
                name, _, fragment = target.partition("#")
                there = (path.parent / name).resolve() if name else path
                checked += 1
                if not there.is_file():
                    broken.append(f"{path.name}: {target} (no such file)")
                elif fragment and fragment not in _anchors(there):
                    broken.append(f"{path.name}: {target} (no such heading)")
    assert checked > 60, f"only {checked} links: the notebooks link to each other and docs/"
    return broken


def test_every_link_of_the_notebooks_lands_in_the_repository_and_the_student_edition(
        student):
    """Links between notebooks, to MODEL.md's sections and to the references, in the
    repository and in the student edition (whose docs/ it carries beside its notebooks);
    the books' links are followed by the book tests."""
    assert _broken_links(ROOT / "notebooks") == []
    assert _broken_links(student) == []
    assert not (student / "docs" / "instructor.md").exists()


def test_the_references_are_one_page_every_notebook_citation_names():
    cited = set()
    for path in NOTEBOOKS:
        text = "\n".join(_src(c) for c in _cells(path))
        cited |= set(re.findall(r"references\.md#([\w-]+)", text))
    entries = _anchors(ROOT / "docs" / "references.md")
    assert cited <= entries and len(cited) >= 6, (cited, entries)


def _minutes() -> dict[str, tuple[int, int]]:
    """Each notebook's own statement of its time, the one source: ``(whole, in the 2-hour
    lab)`` in minutes (the lab's: "about N min here", else the whole)."""
    out = {}
    for path in NOTEBOOKS:
        text = _src(_cells(path)[0])
        whole = int(re.search(r"\*\*Time\.\*\* about (\d+) min", text).group(1))
        lab = re.search(r"2-hour lab \(?about (\d+) min here", text)
        out[path.stem[:2]] = (whole, int(lab.group(1)) if lab else whole)
    return out


def test_the_times_of_the_paths_and_the_lab_plan_are_the_notebooks_own():
    """Notebook 00's paths and the instructor's lab plan give each notebook the time the
    notebook itself states (was: 1.5 h each for 01, 09, 10 against 90, 60, 40 min)."""
    minutes = _minutes()
    start = "\n".join(_src(c) for c in _cells(NOTEBOOKS[0]))
    rows = re.findall(r"^\| \*\*(.+?)\*\* \| ([\d →,]+) \| (.+?) \|", start, re.M)
    assert len(rows) == 3, rows
    for row in rows:
        label, notebooks, time = row
        ids = re.findall(r"\d\d", notebooks)
        if "+" in time:
            stated = [int(x) for x in re.findall(r"\d+", time)]
            lab = "lab" in label
            assert stated == [minutes[i][1 if lab else 0] for i in ids], row
        else:
            hours = int(re.search(r"about (\d+) h", time).group(1))
            assert all(minutes[i][0] == 60 * hours for i in ids), row
    plan = (ROOT / "docs" / "instructor.md").read_text()
    slots = re.findall(r"^\| (\d):(\d\d)–(\d):(\d\d) \| (\d\d) ", plan, re.M)
    assert len(slots) >= 5, slots
    for h0, m0, h1, m1, nb in slots:
        assert 60 * int(h1) + int(m1) - 60 * int(h0) - int(m0) == minutes[nb][1], nb
