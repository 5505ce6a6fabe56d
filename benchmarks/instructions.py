"""Instructions per run, counted by valgrind's callgrind: a measure of the code's work that
does not wander with the machine (this 2-core machine's wall times vary 1.5-2x from one
minute to the next, more than the differences between two trees).

``python benchmarks/instructions.py [DIR ...]`` runs each workload under callgrind in a new
process twice, with 2 and with ``2 + N`` runs, and prints the difference per run (millions
of instructions), for this checkout and each checkout ``DIR`` (e.g. one of an older commit,
its C kernel built once). The workloads use only what older checkouts have too:

* ``table2``: the paper's crossing (class B, local, 3 s), warm;
* ``sweep``: notebook 11's workload, per crossing: the impact factor over speeds 20..27 m/s
  and three road seeds (8 x 3 runs) beside a warm-up sweep;
* ``paper until clear`` / ``truck until clear``: the paper's half-car and the
  tractor-semitrailer from the library until they have left the beam (class B, local,
  static ICs), per simulated second.

Instructions are not time (memory and branches), but two trees that run the same
arithmetic compare well on them. Needs ``valgrind`` (Debian: ``apt install valgrind``).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
PYTHON = sys.executable

WORKLOAD = r'''
import sys
n, which = int(sys.argv[1]), sys.argv[2]
try:
    from vbi.solve.solver import simulate
    from vbi import load_case
    from vbi.studies.paper import impact_sweep, vehicles_until_clear
except ImportError:  # a checkout before the subpackages
    from vbi.solver import simulate
    from vbi.cases import load_case
    from vbi.studies import impact_sweep, vehicles_until_clear
import numpy as np
case = load_case("table2")
if which == "sweep":
    impact_sweep("V", np.array([5.0, 6.0]), models=("local",), seeds=range(1), progress=False)
    if n:
        impact_sweep("V", np.arange(20.0, 20.0 + n), models=("local",), seeds=range(3),
                     road="B", progress=False)
    sys.exit()
kw = {}
if which != "table2":
    kw = {"model": "local", "road": "B", "ics": "static"}
    if which == "truck":
        kw["vehicles"] = ["tractor-semitrailer"]
    kw["t_end"] = vehicles_until_clear(case, kw.get("vehicles", ["half-car"]))
for _ in range(2 + n):
    simulate(case, **kw)
print("simulated", kw.get("t_end", 3.0), file=sys.stderr)
'''

#: (label, workload, extra runs, runs per extra run, per simulated second)
RUNS = (("table2", "table2", 10, 1, False), ("sweep, per crossing", "sweep", 8, 3, False),
        ("paper until clear, per simulated s", "paper", 5, 1, True),
        ("truck until clear, per simulated s", "truck", 5, 1, True))


def count(tree: Path, script: Path, n: int, which: str) -> tuple[int, float]:
    """Instructions of one process running the workload, and the seconds it simulates."""
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg",
                              PYTHON, str(script), str(n), which], capture_output=True,
                             text=True, check=True, env={**os.environ, "PYTHONPATH": str(tree),
                                                  "OPENBLAS_NUM_THREADS": "1"})
    total = int(re.search(r"Collected : (\d+)", out.stderr).group(1))
    simulated = re.search(r"simulated (\S+)", out.stderr)
    return total, float(simulated.group(1)) if simulated else 0.0


def main() -> None:
    trees = [HERE.parent] + [Path(d).resolve() for d in sys.argv[1:]]
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(WORKLOAD)
    script = Path(f.name)
    print("| workload | " + " | ".join(str(t) for t in trees) + " |")
    print("|---|" + "---|" * len(trees))
    for label, which, n, per, per_second in RUNS:
        cells = []
        for tree in trees:
            (a, _), (b, seconds) = count(tree, script, 0, which), count(tree, script, n, which)
            per_run = (b - a) / (n * per) / 1e6
            cells.append(f"{per_run / seconds if per_second else per_run:.2f} M")
        print(f"| {label} | " + " | ".join(cells) + " |")
    script.unlink()


if __name__ == "__main__":
    main()
