"""Test-run wiring shared by tests/ and notebooks/ (pytest reads this file first).

``make test`` runs pytest-xdist with ``--dist loadgroup``: independent tests go to any
worker, while the items that share a kernel or a server stay together on one worker -- the
cells of a notebook under nbval (they run in order in one kernel), the browser tests (one
JupyterLab, one Voilà, one book server per module) and the Binder test. Every test keeps
its meaning in a serial run too (``pytest`` without ``-n``)."""

from pathlib import Path

import pytest


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        if path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group(f"notebook-{path.stem}"))
        elif path.name in ("test_browser.py", "test_binder.py"):
            item.add_marker(pytest.mark.xdist_group(path.stem))
