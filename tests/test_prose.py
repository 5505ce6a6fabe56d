"""Prose that cannot drift: every number the notebooks' Markdown states with a unit, a
percent sign, or as a "factor"/"times", must be covered by the printed output (a
:func:`vbi.teach.claims.claim` line, or a table) of a code cell beside it.

Covered means: some number printed in the two code cells before or the two after the
Markdown cell rounds to the stated number at the precision it is written with (signs
ignored). What needs no computing -- figure, section, equation and table numbers, the
paper's own parameter values (the case files), and a short reviewed list below -- is
allowed.
"""

import json
import math
import pathlib
import re
import tomllib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

UNITS = (r"%|m/s²|m/s\^2|m/s2|m/s|rad/s|km/h|kN|MN|N|kg/m|kg|GPa|Pa|Hz|mm|cm|km|ms|µs"
         r"|m³|m\^3|m|s|MB|GB|steps|runs|modes|seeds|roads|cycle/m")
NUMBER = r"(?<![\w.])[−-]?\d+(?:\.\d+)?(?:e[−-]?\d+)?"
# a number (or a range a–b) followed by a unit, or after "factor", or before "times"/"x"
QUANTITY = re.compile(
    rf"(?P<a>{NUMBER})(?:\s*(?:–|-|to|and)\s*(?P<b>{NUMBER}))?\s*(?:\\,)?\s*"
    rf"(?P<unit>(?:{UNITS})(?![\w]))"
    rf"|factor(?: of)?\s*(?:about\s*|~\s*)?(?P<f>{NUMBER})"
    rf"|(?P<t>{NUMBER})\s*(?:times|×)(?!\s*\d)")
#: numbers that name things, not quantities: "Fig. 4", "eq. (18)", "section 3", ...
NAMES = re.compile(r"(?:Fig(?:s|ure)?\.?|[Ee]qs?\.|[Ss]ection|Table|[Nn]otebook|Example|"
                   r"ref\.|point|step)\s*\(?\d+(?:[–-]\d+)?\)?")

#: Reviewed numbers that are not computed results (typical values quoted for comparison,
#: grids and settings of the notebooks themselves), by notebook.
ALLOWED: dict[str, set[str]] = {
    "*": {"9.81", "0.1", "0.01", "10", "1", "0", "2", "3"},  # g; n0, n_min, n_max; few modes
    "02_validation_moving_mass": {"9"},  # C_d = 0, 2, 9 1/s: the paper's Fig. 4 levels
    "06_impact_span_damping": {"14", "0.05", "0.07", "0.09"},  # the paper's words and legend
    "09_critical_reproduction": {"0.05", "0.07", "0.09"},  # Fig. 10's legend
    "04_time_histories": {"30"},  # the speed exercise 4.2 asks about
    "10_fe_crosscheck": {"9", "0.15"},  # Galerkin modes used there; exercise 10.1's target
    # quantile levels (5-95 %, a 90 % band), AASHTO's IM = 0.33 (33 %), exercises' 35 m/s
    "11_monte_carlo": {"5", "90", "95", "0.33", "33", "35"},
    # the settings the app's "Things to try" suggests (braking at 7 m/s², gaps of 5 and 40 m);
    # exercise 12.2's deck length (a common semitrailer, 13.6 m); make reproduce's speed
    # step (2.5 m/s), named beside the quick grid's; the meeting speeds exercise 12.3 asks
    # the student to try (10, 20 and 30 m/s)
    "12_vehicle_library": {"7", "5", "40", "13.6", "2.5", "30"},
}


def _case_values() -> set[float]:
    """Every number in the case files, the Table 2 vehicle's description and Table 1 (the
    paper's own parameter values)."""
    values = set()
    for path in [*(ROOT / "data" / "cases").glob("*.toml"),
                 ROOT / "data" / "vehicles" / "half-car.toml"]:
        stack = [tomllib.loads(path.read_text())]
        while stack:  # every table, and the tables in lists ([[body]], [[group.tyre]])
            table = stack.pop()
            for raw in table.values():
                if isinstance(raw, list):
                    stack += [x for x in raw if isinstance(x, dict)]
                elif isinstance(raw, dict) and "value" not in raw:
                    stack.append(raw)
                else:
                    v = raw.get("value") if isinstance(raw, dict) else raw
                    if isinstance(v, int | float) and not isinstance(v, bool):
                        values.update({float(v), float(v) * 1e6, float(v) / 1e3})
    for line in (ROOT / "data" / "roughness_classes.csv").read_text().splitlines():
        for token in re.findall(NUMBER, line):
            values.update({float(token), float(token) * 1e6})
    return values


CASE_VALUES = _case_values()


def _num(text: str) -> float:
    return float(text.replace("−", "-"))


def _decimals(text: str) -> int:
    mantissa = text.split("e")[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def _covered(token: str, printed: tuple[list[float], set[str]]) -> bool:
    """A claim line (``✓ ...``) whose number rounds to the token at the precision it is
    written with, or the very same digits in a printed table."""
    claimed, exact = printed
    x = abs(_num(token))
    if token.lstrip("−-") in exact:
        return True
    if "e" in token:
        return any(math.isclose(abs(y), x, rel_tol=0.05) for y in claimed)
    half = 0.5 * 10.0 ** -_decimals(token)
    return any(abs(abs(y) - x) <= half * (1 + 1e-9) for y in claimed)


def _text(cell) -> str:
    out = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream":
            out.append("".join(o["text"]))
        elif "data" in o and "text/plain" in o["data"]:
            out.append("".join(o["data"]["text/plain"]))
    return "\n".join(out)


def _printed_numbers(cells, i) -> tuple[list[float], set[str]]:
    """Numbers of the claim lines, and the digits printed anywhere, in the two code cells
    before and the two after cell ``i``."""
    codes_before = [c for c in cells[:i] if c["cell_type"] == "code"][-2:]
    codes_after = [c for c in cells[i + 1:] if c["cell_type"] == "code"][:2]
    text = "\n".join(_text(c) for c in codes_before + codes_after)
    claims = "\n".join(line for line in text.splitlines() if line.startswith("✓"))
    claimed = [_num(t) for t in re.findall(NUMBER, claims)]
    exact = {t.lstrip("−-") for t in re.findall(NUMBER, text)}
    return claimed, exact


def _strip(markdown: str) -> str:
    text = re.sub(r"<details>.*?</details>", " ", markdown, flags=re.S)  # solutions
    text = re.sub(r"`[^`]*`", " ", text)  # code
    text = text.replace("$", " ").replace("\\,", " ").replace("\\;", " ")
    text = re.sub(r"\\(?:text|mathrm)\{([^}]*)\}", r" \1 ", text)
    return NAMES.sub(" ", text)


def findings(path: pathlib.Path) -> list[str]:
    nb = json.loads(path.read_text())
    cells = nb["cells"]
    allowed = ALLOWED["*"] | ALLOWED.get(path.stem, set())
    out = []
    for i, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        text = _strip("".join(cell["source"]))
        printed = None
        for m in QUANTITY.finditer(text):
            relative = m.group("unit") == "%" or m.group("unit") is None  # %, factor, times
            for token in (m.group("a"), m.group("b"), m.group("f"), m.group("t")):
                if token is None:
                    continue
                if token.lstrip("−-") in (allowed - ALLOWED["*"] if relative else allowed):
                    continue
                if abs(_num(token)) in CASE_VALUES:
                    continue
                printed = _printed_numbers(cells, i) if printed is None else printed
                if not _covered(token, printed):
                    context = text[max(0, m.start() - 50):m.end() + 10].replace("\n", " ")
                    out.append(f"{path.stem} c{i}: '{token}' in '…{context.strip()}…'")
    return out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_number_in_the_markdown_is_computed_beside_it(path):
    found = findings(path)
    assert not found, "numbers in the text that no output beside them shows:\n" + \
        "\n".join(found)


def test_the_checker_finds_an_unbacked_number(tmp_path):
    """The checker itself: a sentence whose number is not printed is found; the same
    sentence next to a claim line that prints it is not."""
    def notebook(printed):
        return {"cells": [
            {"cell_type": "code", "source": "", "metadata": {}, "outputs": [
                {"output_type": "stream", "name": "stdout", "text": printed}]},
            {"cell_type": "markdown", "source": "The peak rises by 1.3 % at 12.5 m/s.",
             "metadata": {}}], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    bad, good = tmp_path / "bad.ipynb", tmp_path / "good.ipynb"
    bad.write_text(json.dumps(notebook("✓ the peak rises by 0.7 %\n 1.31 12.52\n")))
    good.write_text(json.dumps(notebook("✓ the peak rises by 1.31 % at 12.52 m/s\n")))
    assert [f.split("'")[1] for f in findings(bad)] == ["1.3", "12.5"]
    assert findings(good) == []


def test_the_repository_stands_on_its_own():
    """The model is docs/MODEL.md: no file refers to a specification outside the
    repository (the project's shared SPEC.md)."""
    offenders = []
    for path in ROOT.rglob("*"):
        if any(part in (".git", ".venv", "build", "figures", ".pytest_cache",
                        "__pycache__", ".ruff_cache") for part in path.parts):
            continue
        if path.is_file() and path.suffix in (".py", ".ipynb", ".md", ".toml", ".csv", ""):
            text = path.read_text(errors="ignore")
            if re.search(r"\bSPEC\b", text) and path.name != "test_prose.py":
                offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, f"files citing SPEC instead of docs/MODEL.md: {offenders}"


def test_the_model_document_has_its_sections():
    text = (ROOT / "docs" / "MODEL.md").read_text()
    for n, title in enumerate(["Conventions", "Beam", "Vehicle", "Road roughness",
                               "Numerical method", "Quantities reported", "The paper's cases",
                               "Known problems in the paper"], start=1):
        assert f"## {n}. {title}" in text
    assert "## Nomenclature" in text


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_nbval_marker_is_one_nbval_reads(path):
    """nbval acts on a comment that is exactly its marker (``# NBVAL_IGNORE_OUTPUT``):
    one with words after it is silently no marker (notebook 00's setup check then compared
    this machine's paths)."""
    from nbval.plugin import comment_markers

    for cell in json.loads(path.read_text())["cells"]:
        for line in "".join(cell["source"]).splitlines() if cell["cell_type"] == "code" else ():
            if "NBVAL_" in line:
                assert line.strip().lstrip("#").strip() in comment_markers, line
