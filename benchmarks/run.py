"""Benchmarks of the workbook. Run: ``make bench`` (or ``.venv/bin/python benchmarks/run.py``).

Each section times our path and a baseline *in the same process* and reports the ratio;
results go to stdout as a Markdown table (copy them into ``benchmarks/RESULTS.md`` with the
command and the machine). Nothing here is asserted: timings are never tests.
"""

from __future__ import annotations

import argparse
import os
import platform
import time


def _timed(fn, repeat: int = 1) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def symbolic_section() -> list[str]:
    """Time to obtain the Galerkin arrays, cold (derivation + lambdify + evaluation) and
    cached, for n = 3, 10, 20; baseline: SymPy's general ``integrate`` of the local
    tensor's entries one by one (n = 2, the by-parts integrand)."""
    import sympy as sp

    from vbi import load_case
    from vbi import symbolic as S
    from vbi.galerkin import BeamConstants, clear_caches, galerkin_system

    beam = BeamConstants.from_beam(load_case("table2").beam)
    from sympy.core.cache import clear_cache

    other = BeamConstants(L=15.0, rhoA=beam.rhoA, EI=beam.EI, EA=beam.EA, eta=beam.eta)
    rows = ["| model | n | cold (s) | new beam, derivation cached (s) | cached (s) |",
            "|---|---|---|---|---|"]
    for model in ("linear", "local", "integrated"):
        for n in (3, 10, 20):
            clear_caches()
            clear_cache()  # SymPy's own cache too: a truly cold derivation
            cold = _timed(lambda m=model, n=n: galerkin_system(m, n, beam))
            arrays = _timed(lambda m=model, n=n: galerkin_system(m, n, other))
            cached = _timed(lambda m=model, n=n: galerkin_system(m, n, beam), repeat=5)
            rows.append(f"| {model} | {n} | {cold:.3f} | {arrays:.2e} | {cached:.2e} |")

    def direct(n=2):
        dphi = [S.mode_shape(m).diff(S.x) for m in range(1, n + 1)]
        for a in range(n):
            for b in range(n):
                for c in range(n):
                    for d in range(n):
                        sp.integrate(S.EA / 2 * dphi[a] * dphi[b] * dphi[c] * dphi[d],
                                     (S.x, 0, S.L))

    clear_caches()
    clear_cache()
    ours = _timed(lambda: galerkin_system("local", 2, beam))
    base = _timed(direct)
    rows += ["", f"Baseline, local tensor for n = 2: SymPy `integrate` entry by entry "
             f"{base:.2f} s; closed-form derivation + arrays {ours:.2f} s; "
             f"ratio {base / ours:.1f}x."]
    return rows


SECTIONS = {"symbolic": symbolic_section}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("sections", nargs="*", default=list(SECTIONS),
                        help=f"which: {', '.join(SECTIONS)} (default: all)")
    args = parser.parse_args()
    print(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    for name in args.sections:
        print(f"\n## {name}\n")
        print("\n".join(SECTIONS[name]()))


if __name__ == "__main__":
    main()
