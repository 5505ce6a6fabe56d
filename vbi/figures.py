"""Where notebooks save their figures.

:func:`save` writes a Matplotlib figure as PNG into ``$VBI_FIGURES_DIR`` (set by
``make reproduce``) and does nothing when the variable is unset, so an interactive or
nbval run of a notebook leaves no files behind.
"""

from __future__ import annotations

import os
from pathlib import Path


def figures_dir() -> Path | None:
    """The folder figures go to, or ``None`` when not reproducing."""
    value = os.environ.get("VBI_FIGURES_DIR")
    return Path(value) if value else None


def save(fig, name: str, dpi: int = 150) -> Path | None:
    """Save ``fig`` as ``<figures_dir>/<name>.png``; return the path (or ``None``)."""
    folder = figures_dir()
    if folder is None:
        return None
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def reproducing() -> bool:
    """True under ``make reproduce``: notebooks run their full-resolution grids."""
    return os.environ.get("VBI_REPRODUCE") == "1"
