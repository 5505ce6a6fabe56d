"""Test-run wiring shared by tests/ and notebooks/ (pytest reads this file first).

``make test`` runs pytest-xdist with ``--dist loadgroup``: independent tests go to any
worker, while the cells of a notebook under nbval stay together on one worker (they run in
order in one kernel), and so do the book's tests (it is built once). The JupyterLab and
Voilà tests spread over the workers, each worker starting its own server (their
module-scoped fixtures): the two browsers' nine apps each are the longest tests, and one
worker holding all of them would be the run's critical path. Every test keeps its meaning
in a serial run too (``pytest`` without ``-n``)."""

from pathlib import Path

import pytest


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        if path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group(f"notebook-{path.stem}"))
        elif path.name == "test_browser.py" and "book" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("browser-book"))
