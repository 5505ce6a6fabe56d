"""What a user waits for, measured the same way on this checkout and on an older one.

``python benchmarks/crossings.py`` prints one JSON object of timings (s; best of
``--repeat`` warm runs, the road and static crossing already computed, as in a sweep or an
app after its first draw). It uses only what both the current package and older checkouts
have (``simulate`` with ``vehicles=``), so that ``run.py issue23`` can run it for this tree
and, with ``VBI_BENCH_BASELINE=DIR`` (a checkout of an earlier commit, its C kernel built
once), for that one, on the same machine in the same minute, and print the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time


def _simulate():
    try:
        from vbi.solve.solver import simulate
    except ImportError:  # a checkout before the subpackages
        from vbi.solver import simulate
    return simulate


def _best(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def measure(repeat: int) -> dict:
    simulate = _simulate()
    base = {"model": "local", "road": "B", "ics": "static"}
    c_road = {"model": "local", "road": "C", "ics": "static"}
    truck = ["tractor-semitrailer"]
    runs = {
        "paper half-car": dict(base),
        "paper half-car, unilateral": dict(base, unilateral=True),
        "half-car.toml": dict(base, vehicles=["half-car"]),
        "half-car.toml, unilateral": dict(base, vehicles=["half-car"], unilateral=True),
        "tractor-semitrailer": dict(base, vehicles=truck),
        "tractor-semitrailer, unilateral": dict(base, vehicles=truck, unilateral=True),
        "tractor-semitrailer, class C, unilateral": dict(c_road, vehicles=truck,
                                                         unilateral=True),
        "10 tractor-semitrailers 5 m apart": dict(base, vehicles=truck * 10, spacing=5.0,
                                                  t_end=13.3),
    }
    out = {}
    for name, kw in runs.items():
        slow = "10 " in name or "unilateral" in name and "paper" not in name
        out[name] = _best(lambda k=kw: simulate("table2", **k), 1 if slow else repeat)
    return out


def fresh(repeat: int) -> dict:
    """A new process: ``vbi simulate table2 --json`` and ``python -c 'import numpy'``, with
    the bytecode cache written (``PYTHONDONTWRITEBYTECODE`` unset, one run first), as a
    user's installation has it."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}

    def wall(argv):
        subprocess.run(argv, check=True, capture_output=True, env=env)
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True, env=env)
            times.append(time.perf_counter() - start)
        return sorted(times)[len(times) // 2]

    return {"new process: vbi simulate table2 --json":
            wall([sys.executable, "-m", "vbi", "simulate", "table2", "--json"]),
            "new process: python -c 'import numpy'": wall([sys.executable, "-c",
                                                           "import numpy"])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(json.dumps({**measure(args.repeat), **fresh(args.repeat)}))


if __name__ == "__main__":
    main()
