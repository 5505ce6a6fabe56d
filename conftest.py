"""Test-run wiring shared by tests/ and notebooks/ (pytest reads this file first).

``make test`` runs pytest-xdist with ``--dist loadgroup``: independent tests go to any
worker, while the items that share a kernel or a server stay together on one worker -- the
cells of a notebook under nbval (they run in order in one kernel), the browser tests of one
server (JupyterLab, Voilà, the book: each started once) and the Binder test. Every test keeps
its meaning in a serial run too (``pytest`` without ``-n``)."""

from pathlib import Path

import pytest

#: the browser tests' servers: the tests that use one stay on one worker, so that each
#: server (and its execution of the widget notebooks) starts once
SERVERS = ("lab", "voila", "book")


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        if path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group(f"notebook-{path.stem}"))
        elif path.name == "test_browser.py":
            server = next((s for s in SERVERS if s in getattr(item, "fixturenames", ())),
                          "static")
            item.add_marker(pytest.mark.xdist_group(f"browser-{server}"))
        elif path.name == "test_binder.py":
            item.add_marker(pytest.mark.xdist_group(path.stem))
