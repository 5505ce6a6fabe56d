"""Where notebooks save their figures: :func:`save` writes PNG into ``$VBI_FIGURES_DIR``
(set by ``make reproduce``) and does nothing when it is unset, so an interactive or nbval
run leaves no files behind.
"""

from __future__ import annotations

import os
from pathlib import Path

from vbi.common import reproducing as reproducing  # the notebooks' name


def save(fig, name: str, dpi: int = 150) -> Path | None:
    """Save ``fig`` as ``$VBI_FIGURES_DIR/<name>.png``; return the path (or ``None``)."""
    if not os.environ.get("VBI_FIGURES_DIR"):
        return None
    path = Path(os.environ["VBI_FIGURES_DIR"]) / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def report_row(item: str, paper: str, ours: str, verdict: str, reason: str) -> None:
    """One row of REPORT.md: a paper figure or table, the paper's claim, our number, the
    verdict (agrees / differs / not checkable) and why. Printed (so nbval checks it) and,
    under ``make reproduce``, appended to the rows file the report is built from."""
    row = {"item": item, "paper": paper, "ours": ours, "verdict": verdict, "reason": reason}
    print(f"REPORT | {item} | {verdict} | ours: {ours}")
    path = os.environ.get("VBI_REPORT_ROWS")
    if path:
        import json

        with open(path, "a") as fh:
            fh.write(json.dumps(row) + "\n")
