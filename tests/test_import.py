"""`import vbi` is cheap and has no side effects."""

import subprocess
import sys

HEAVY = ["sympy", "scipy", "matplotlib", "ipywidgets", "tqdm", "nbclient", "IPython"]

PROBE = """
import os, socket, sys
def refuse(*a, **k):
    raise AssertionError("import vbi tried to open a network connection")
socket.socket = refuse
socket.create_connection = refuse
backend = os.environ.get("MPLBACKEND")
import vbi
vbi.load_case("table2")            # reading a case is light too
vbi.SolverOptions()
print(",".join(m for m in {heavy!r} if m in sys.modules))
print(os.environ.get("MPLBACKEND") == backend)
"""


def test_import_vbi_loads_no_heavy_module_and_no_network():
    out = subprocess.run([sys.executable, "-c", PROBE.format(heavy=HEAVY)],
                         capture_output=True, text=True, check=True)
    loaded, backend_unchanged = out.stdout.splitlines()
    assert loaded == "", f"import vbi imported {loaded}"
    assert backend_unchanged == "True"


def test_import_vbi_prints_nothing():
    out = subprocess.run([sys.executable, "-c", "import vbi"], capture_output=True,
                         text=True, check=True)
    assert out.stdout == "" and out.stderr == ""
