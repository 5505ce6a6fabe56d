"""Binder's environment works: ``binder/requirements.txt`` installed into a fresh virtual
environment runs the notebook Binder opens (00_start_here) under nbval.

The install needs a package index (PyPI, as ``make test`` itself does): where none is
reachable the test is skipped and says so, rather than failing on the network.
"""

import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BINDER = ROOT / "binder"

pytestmark = pytest.mark.binder


def test_binder_files_name_what_the_notebooks_need():
    requirements = (BINDER / "requirements.txt").read_text().split()
    assert "-e" in requirements and ".[app,fe]" in requirements
    assert set((BINDER / "apt.txt").read_text().split()) == {"libblas3", "liblapack3"}
    version = (BINDER / "runtime.txt").read_text().strip()
    assert version.startswith("python-3.") and int(version.split(".")[1]) >= 11


def _index_reachable() -> bool:
    try:
        urllib.request.urlopen("https://pypi.org/simple/pip/", timeout=10)
        return True
    except OSError:
        return False


def test_a_fresh_environment_from_binder_requirements_runs_the_front_page(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    pip = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-compile",
         "-r", str(BINDER / "requirements.txt"), "nbval"],  # no .pyc: 67 s -> 46 s here
        cwd=ROOT, capture_output=True, text=True, timeout=1200)  # from the root, as Binder
    if pip.returncode != 0:
        if not _index_reachable():
            pytest.skip("no package index reachable: binder/requirements.txt not installed")
        pytest.fail("pip install -r binder/requirements.txt failed:\n" + pip.stderr[-3000:])
    run = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "--nbval", "--nbval-current-env", "--nbval-sanitize-with",
         ".ci/nbval-sanitize.cfg", "notebooks/00_start_here.ipynb"],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:]
    assert " passed" in run.stdout and "failed" not in run.stdout
