"""What every layer of the package shares: gravity, where the data files are
(``data/`` of the repository -- cases, vehicles, roughness classes -- or the copy a built
wheel carries in ``vbi/_data``), whether ``make reproduce`` is running, read-only arrays
and BLAS on one thread."""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

#: Gravitational acceleration used throughout, m/s^2. The paper does not state its value;
#: 9.81 is the usual engineering value (the standard 9.80665 differs by 0.03 %).
G = 9.81


def data_dir() -> Path:
    """The folder holding ``cases/``, ``vehicles/`` and ``roughness_classes.csv``."""
    packaged = Path(__file__).parent / "_data"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / "data"


def reproducing() -> bool:
    """True under ``make reproduce`` (``VBI_REPRODUCE=1``): the full-resolution grids."""
    return os.environ.get("VBI_REPRODUCE") == "1"


def read_only(*arrays):
    """``arrays``, made read-only."""
    for a in arrays:
        a.setflags(write=False)
    return arrays


@cache
def _threadpools():
    from threadpoolctl import ThreadpoolController  # on first use: it inspects the process

    return ThreadpoolController()


def one_blas_thread():
    """A context in which BLAS runs on one thread: in a pool's workers (they are the
    parallelism), and for products too small to gain from threads (which then spin)."""
    return _threadpools().limit(limits=1, user_api="blas")
