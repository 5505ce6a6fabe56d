"""The package layout: one job per module, no import cycles, the old public names kept.

The solver was split into ``problems`` (load models), ``newmark`` (integrator), ``static``
(static crossing and equilibria), ``result`` and ``solver`` (the façade). Code written
against ``vbi.solver`` before the split must keep working, with the very same objects.
"""

import ast
import importlib
import pathlib
import subprocess
import sys

import pytest

PACKAGE = pathlib.Path(importlib.import_module("vbi").__file__).parent
MODULES = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__",
                                                                          "__main__"))

#: names that users, the README and the notebooks import from vbi.solver, and their homes
MOVED = {
    "Problem": "vbi.problems", "MovingForceProblem": "vbi.problems",
    "MovingMassProblem": "vbi.problems", "MovingOscillatorProblem": "vbi.problems",
    "HalfCarProblem": "vbi.problems", "newmark": "vbi.newmark", "GAMMA": "vbi.newmark",
    "BETA": "vbi.newmark", "Result": "vbi.result", "static_crossing": "vbi.static",
    "ConvergenceError": "vbi.errors",
}


@pytest.mark.parametrize("name", sorted(MOVED))
def test_vbi_solver_still_exports_what_it_exported_before_the_split(name):
    solver = importlib.import_module("vbi.solver")
    home = importlib.import_module(MOVED[name])
    assert getattr(solver, name) is getattr(home, name)
    assert name in solver.__all__


@pytest.mark.parametrize("module", MODULES)
def test_every_module_imports_on_its_own(module):
    """A fresh interpreter importing a module first, alone: an import cycle would fail
    here for at least one of the modules in it."""
    if module == "fe":  # openseespy raises RuntimeError when its BLAS runtime is missing
        try:
            importlib.import_module("openseespy.opensees")
        except (ImportError, RuntimeError) as exc:
            pytest.skip(f"openseespy cannot load: {exc}")
    subprocess.run([sys.executable, "-c", f"import vbi.{module}"], check=True,
                   capture_output=True, text=True)


@pytest.mark.parametrize("module", MODULES)
def test_every_module_says_its_job_and_stays_small(module):
    source = (PACKAGE / f"{module}.py").read_text()
    doc = ast.get_docstring(ast.parse(source))
    assert doc and len(doc.splitlines()) >= 2, f"vbi/{module}.py has no module docstring"
    lines = source.count("\n")
    assert lines <= 500, f"vbi/{module}.py has {lines} lines: split it by job"


def test_the_integrator_does_not_depend_on_the_facade():
    """problems -> static, newmark -> problems, result -> problems; none of them imports
    the façade (vbi.solver), which imports them all."""
    for module in ("problems", "newmark", "static", "result", "galerkin", "road"):
        tree = ast.parse((PACKAGE / f"{module}.py").read_text())
        imported = {node.module for node in ast.walk(tree)
                    if isinstance(node, ast.ImportFrom) and node.module}
        assert "solver" not in imported, f"vbi/{module}.py imports the façade"
