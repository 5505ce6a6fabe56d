"""Where the package's data files are: ``data/`` of the repository (cases, vehicles,
roughness classes), or the copy a built wheel carries in ``vbi/_data``."""

from __future__ import annotations

from pathlib import Path


def data_dir() -> Path:
    """The folder holding ``cases/``, ``vehicles/`` and ``roughness_classes.csv``."""
    packaged = Path(__file__).parent / "_data"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / "data"
