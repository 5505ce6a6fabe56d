"""``python -m vbi.teach.exercises [--write docs/instructor.md] [--checks FILE]``: the
answer table of the instructor guide, computed by the package, and the hashed table of the
student's checks (``vbi/teach/checks.json``; a test holds both to the package).

Prints the Markdown of every exercise (answer, tolerance and why, expected mistakes and
their hints, graded hints, rubric, discussion); with ``--write FILE`` it replaces the part
of FILE between the ``<!-- exercises:begin -->`` and ``<!-- exercises:end -->`` markers, so
the guide quotes the package's numbers and cannot drift from them (a test regenerates it).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from vbi.teach.exercises import POINTS, all_exercises, checks_table, reference

BEGIN, END = "<!-- exercises:begin -->", "<!-- exercises:end -->"


def _number(x: float) -> str:
    return f"{x:.4g}"


def markdown() -> str:
    lines = []
    notebook = None
    for ex in all_exercises():
        nb = ex.id.split(".")[0]
        if nb != notebook:
            notebook = nb
            mine = [e for e in all_exercises() if e.id.startswith(f"{nb}.")]
            auto = sum(POINTS[e.kind] for e in mine if e.answer is not None)
            hand = sum(POINTS[e.kind] for e in mine if e.answer is None)
            lines += ["", f"### Notebook {nb} ({auto + hand} points: {auto} autograded, "
                          f"{hand} by hand)", ""]
        points = f"{POINTS[ex.kind]} point{'s' * (POINTS[ex.kind] != 1)}"
        lines.append(f"**{ex.id} ({ex.kind}, {points}) — {ex.title}**")
        lines.append("")
        if ex.answer is not None:
            unit = f" {ex.unit}" if ex.unit else ""
            tol = (f"{100 * ex.rel_tol:g} %" if ex.rel_tol else f"{ex.abs_tol:g}{unit}")
            lines.append(f"- Answer: **{_number(reference(ex.id))}{unit}**, accepted within "
                         f"{tol} ({ex.tol_reason}).")
            for m in ex.mistakes:
                lines.append(f"- Expected mistake: {m.what or 'a wrong value'} "
                             f"(gives {_number(float(m.value()))}{unit}) → hint: “{m.hint}”")
            for k, hint in enumerate(ex.hints, start=1):
                lines.append(f"- Hint {k}: “{hint}”")
            if ex.coincidences:
                lines.append(f"- Other numbers of the notebook within its tolerance (cells "
                             f"tagged coincides:{ex.id}): {ex.coincidences}.")
        else:
            lines.append(f"- Rubric: {ex.rubric}")
        if ex.discussion:
            lines.append(f"- Discussion: {ex.discussion}")
        lines.append("")
    return "\n".join(lines).strip() + "\n"


def checks_json() -> str:
    """The student's check table as the text of ``checks.json``."""
    return json.dumps(checks_table(), indent=1, ensure_ascii=False) + "\n"


def write(path: Path) -> None:
    text = path.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{path}: no {BEGIN} ... {END} markers")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n\n{markdown()}\n{END}{tail}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vbi.teach.exercises", description=__doc__)
    parser.add_argument("--write", metavar="FILE", help="update the marked part of FILE")
    parser.add_argument("--checks", metavar="FILE", help="write the student's check table")
    args = parser.parse_args(argv)
    if args.write:
        write(Path(args.write))
    if args.checks:
        Path(args.checks).write_text(checks_json(), encoding="utf-8")
    if not (args.write or args.checks):
        sys.stdout.write(markdown())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
