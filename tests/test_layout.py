"""The package layout: subpackages by job, in layers, every import pointing down.

``vbi.errors`` and ``vbi.common`` at the bottom; ``vbi.vehicles`` (descriptions and their
derivation); ``vbi.model`` (parameters, cases, the beam's derivation and Galerkin arrays,
roads); ``vbi.solve`` (problems, the tyre map, the integrator and its kernel, the static
crossing, results); ``vbi.studies`` (sweeps, the paper's studies, the FE check);
``vbi.teach`` (apps, drawings, claims, exercises); the command line on top. A module may
import its own layer or a lower one, never a higher one, and no two modules import each
other, directly or round a loop -- imports inside functions included (they are where a
cycle hides: it works until someone imports in another order).
"""

import ast
import importlib
import pathlib
import subprocess
import sys

import pytest

PACKAGE = pathlib.Path(importlib.import_module("vbi").__file__).parent
#: the layer of each top-level part of the package (a module or a subpackage)
LAYERS = {"errors": 0, "common": 0, "vehicles": 1, "model": 2, "solve": 3, "studies": 4,
          "teach": 5, "cli": 6, "reproduce": 6, "__main__": 7, "__init__": 7}
GENERATED = ("_generated.py",)


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(["vbi", *parts])] = path
    return out


MODULES = _modules()


def _nodes(tree):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (never run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                stack += child.orelse
                continue
            stack.append(child)


def _imports(name: str, path: pathlib.Path) -> set[str]:
    """Every vbi module ``name`` imports, anywhere in the file (functions included; a
    typing-only import under ``if TYPE_CHECKING:`` runs never, and does not count)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in _nodes(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "vbi"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "vbi":
                continue
            for a in node.names:  # `from vbi.model import codegen` imports a module
                sub = f"{module}.{a.name}"
                out.add(sub if sub in MODULES else module)
    out.discard(name)
    return out


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(name: str) -> int:
    parts = name.split(".")
    return LAYERS["__init__" if len(parts) == 1 else parts[1]]


def test_every_part_of_the_package_has_a_layer():
    tops = {n.split(".")[1] for n in MODULES if n != "vbi"}
    assert tops <= set(LAYERS), sorted(tops - set(LAYERS))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_imports_a_higher_layer(module):
    up = sorted(d for d in GRAPH[module] if _layer(d) > _layer(module)
                and not module.startswith(d + "."))
    assert not up, f"{module} (layer {_layer(module)}) imports {up}"


def test_no_import_cycle_anywhere_functions_included():
    """Imports of a package's ``__init__`` by its own modules aside (Python runs the
    package first), the import graph has no cycle."""
    graph = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in GRAPH.items()}
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == "open":
                raise AssertionError("import cycle: " + " -> ".join(
                    stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m != "vbi.__main__"))
def test_every_module_imports_on_its_own(module):
    """A fresh interpreter importing a module first, alone (``vbi.__main__`` is the
    command line itself)."""
    if module == "vbi.studies.fe":  # openseespy raises when its BLAS runtime is missing
        try:
            importlib.import_module("openseespy.opensees")
        except (ImportError, RuntimeError) as exc:
            pytest.skip(f"openseespy cannot load: {exc}")
    subprocess.run([sys.executable, "-c", f"import {module}"], check=True,
                   capture_output=True, text=True)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_says_its_job_and_no_function_runs_over_80_lines(module):
    path = MODULES[module]
    tree = ast.parse(path.read_text())
    doc = ast.get_docstring(tree)
    assert doc and doc.strip(), f"{path} has no module docstring"
    if path.name in GENERATED:
        return
    long = [(f.name, f.end_lineno - f.lineno + 1) for f in ast.walk(tree)
            if isinstance(f, ast.FunctionDef | ast.AsyncFunctionDef)
            and f.end_lineno - f.lineno + 1 > 80]
    assert not long, f"{path}: functions over 80 lines: {long}"


def test_the_top_level_api():
    """``vbi.simulate``, ``vbi.sweep`` and ``vbi.load_case`` are the entry points; importing
    vbi imports none of the numerical layers until one is used."""
    import vbi
    from vbi.model.cases import load_case
    from vbi.solve.solver import simulate
    from vbi.studies.sweep import sweep

    assert vbi.simulate is simulate and vbi.sweep is sweep and vbi.load_case is load_case
    out = subprocess.run([sys.executable, "-c", "import sys, vbi; print(sorted(m for m in "
                          "sys.modules if m.startswith('vbi.solve')))"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
