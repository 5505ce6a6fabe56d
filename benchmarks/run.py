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


def _ivp(problem, t, method, rtol):
    """solve_ivp on the first-order form of ``problem`` (same generated matrices)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    n, N, beam = problem.n, problem.size, problem.beam

    def rhs(tt, y):
        x, v = y[:N], y[N:]
        M, C, K, F = (a[0] for a in problem.matrices(np.array([tt])))
        f = F - C @ v - K @ x
        f[:n] -= beam.cubic_force(x[:n], v[:n])
        return np.concatenate([v, np.linalg.solve(M, f)])

    return solve_ivp(rhs, (t[0], t[-1]), np.zeros(2 * N), method=method, t_eval=t, rtol=rtol,
                     atol=rtol * 1e-2)


def symbolic_section() -> list[str]:
    """Time to obtain the Galerkin arrays, cold (derivation + lambdify + evaluation) and
    cached, for n = 3, 10, 20; baseline: SymPy's general ``integrate`` of the local
    tensor's entries one by one (n = 2, the by-parts integrand)."""
    import sympy as sp

    from vbi import load_case
    from vbi.model import symbolic as S
    from vbi.model.galerkin import BeamConstants, clear_caches, galerkin_system

    beam = BeamConstants.from_beam(load_case("table2").beam)
    from sympy.core.cache import clear_cache

    other = BeamConstants(L=15.0, rhoA=beam.rhoA, EI=beam.EI, EA=beam.EA, eta=beam.eta)
    rows = ["| model | n | cold (s) | new beam, derivation cached (s) | cached (s) |",
            "|---|---|---|---|---|"]
    rows[0] = rows[0].replace("| cold (s) |", "| cold, derived (s) | cold, generated (s) |")
    rows[1] += "---|"
    for model in ("linear", "local", "integrated"):
        for n in (3, 10, 20):
            os.environ["VBI_DERIVE"] = "1"  # the derivation in this process (reference)
            clear_caches()
            clear_cache()  # SymPy's own cache too: a truly cold derivation
            cold = _timed(lambda m=model, n=n: galerkin_system(m, n, beam))
            del os.environ["VBI_DERIVE"]
            clear_caches()  # vbi/model/_generated.py (what every run uses)
            generated = _timed(lambda m=model, n=n: galerkin_system(m, n, beam))
            arrays = _timed(lambda m=model, n=n: galerkin_system(m, n, other))
            cached = _timed(lambda m=model, n=n: galerkin_system(m, n, beam), repeat=5)
            rows.append(f"| {model} | {n} | {cold:.3f} | {generated:.2e} | {arrays:.2e} "
                        f"| {cached:.2e} |")

    def direct(n=2):
        dphi = [S.mode_shape(m).diff(S.x) for m in range(1, n + 1)]
        for a in range(n):
            for b in range(n):
                for c in range(n):
                    for d in range(n):
                        sp.integrate(S.EA / 2 * dphi[a] * dphi[b] * dphi[c] * dphi[d],
                                     (S.x, 0, S.L))

    os.environ["VBI_DERIVE"] = "1"
    clear_caches()
    clear_cache()
    ours = _timed(lambda: galerkin_system("local", 2, beam))
    del os.environ["VBI_DERIVE"]
    clear_caches()
    base = _timed(direct)
    rows += ["", f"Baseline, local tensor for n = 2: SymPy `integrate` entry by entry "
             f"{base:.2f} s; closed-form derivation + arrays {ours:.2f} s; "
             f"ratio {base / ours:.1f}x."]
    return rows


def crossing_section() -> list[str]:
    """One table2 crossing (local, n = 3, smooth road, zero ICs, t in [0, 3] s): our
    Newmark-Newton at the default dt vs scipy's solve_ivp (LSODA, Radau) on the same
    equations, each at the loosest tolerance that is at least as accurate as ours.
    Accuracy: the largest midspan-deflection error over the run, relative to its peak,
    against a reference Newmark run with dt/16 (second order: 256x smaller error)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from vbi import Scenario, SolverOptions, load_case
    from vbi.solve.newmark import newmark
    from vbi.solve.solver import build_problem

    case = load_case("table2")
    scenario, options = Scenario(model="local", road="none"), SolverOptions(n_modes=3)
    problem = build_problem(case, scenario, options)
    dt = problem.dt
    L = case.beam.L
    fine = build_problem(case, scenario, options.replace(dt=dt / 16))

    def run(step):
        return newmark(problem if step == dt else fine, options)

    run(dt)  # warm: derivation and lambdify happen once per process
    ours = _timed(lambda: run(dt), repeat=5)
    t, X, *_ , iters, _flags = run(dt)
    tr, Xr, *_ = run(dt / 16)
    phi_mid = problem.beam.phi(L / 2)
    w_ref = Xr[::16, :3] @ phi_mid
    peak = np.max(np.abs(w_ref))
    err_ours = np.max(np.abs(X[:, :3] @ phi_mid - w_ref)) / peak

    n, N = problem.n, problem.size
    beam = problem.beam

    assembly = [0.0]

    def rhs(tt, y):
        x, v = y[:N], y[N:]
        start = time.perf_counter()
        M, C, K, F = (a[0] for a in problem.matrices(np.array([tt])))
        assembly[0] += time.perf_counter() - start
        f = F - C @ v - K @ x
        f[:n] -= beam.cubic_force(x[:n], v[:n])
        return np.concatenate([v, np.linalg.solve(M, f)])

    rows = ["| integrator | tolerance | max error / peak | wall time (s) | RHS evaluations "
            "| ratio to ours | ratio, matrix assembly not counted |",
            "|---|---|---|---|---|---|---|",
            f"| Newmark-Newton (compiled loop), dt = {dt:g} s | Newton 1e-10 | "
            f"{err_ours:.2e} | {ours:.4f} | {len(t) - 1} steps, "
            f"{ours / (len(t) - 1) * 1e6:.1f} us/step, Newton max {iters.max()} mean "
            f"{iters.mean():.2f} | 1 | 1 |"]
    numpy_loop = _timed(lambda: newmark(problem, options, engine="numpy"))
    rows.append(f"| Newmark-Newton (NumPy reference loop) | same | same | {numpy_loop:.3f} | "
                f"same | {numpy_loop / ours:.0f}x slower | |")
    y0 = np.zeros(2 * N)
    for method in ("LSODA", "Radau"):
        chosen = None
        for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
            assembly[0] = 0.0
            start = time.perf_counter()
            sol = solve_ivp(rhs, (t[0], t[-1]), y0, method=method, t_eval=t, rtol=rtol,
                            atol=rtol * 1e-2)
            wall = time.perf_counter() - start
            err = np.max(np.abs(sol.y[:3].T @ phi_mid - w_ref)) / peak
            chosen = (rtol, err, wall, sol.nfev, assembly[0])
            if err <= err_ours:
                break
        rtol, err, wall, nfev, asm = chosen
        note = "" if err <= err_ours else " (did not reach our accuracy)"
        rows.append(f"| solve_ivp {method} | rtol {rtol:g}, atol {rtol * 1e-2:g} | {err:.2e}"
                    f"{note} | {wall:.3f} | {nfev} | {wall / ours:.0f}x slower | "
                    f"{(wall - asm) / ours:.0f}x slower |")
    return rows


def sweep_section() -> list[str]:
    """The Fig. 12 sweep: 81 speeds x (linear, local), class B road seed 0, n = 3, default
    dt, each run until the vehicle has left the beam plus a period (vbi.studies.paper), static
    crossing and impact factor included; serial and on a 2-process pool. Peak resident
    memory of this process (ru_maxrss) after the sweeps."""
    import resource
    from concurrent.futures import ProcessPoolExecutor

    import numpy as np

    from vbi.studies.paper import impact_sweep

    speeds = np.arange(5.0, 85.01, 1.0)
    impact_sweep("V", speeds[:2], progress=False)  # warm: derivation, compiled loop
    serial = _timed(lambda: impact_sweep("V", speeds, progress=False))
    with ProcessPoolExecutor(max_workers=2) as pool:
        impact_sweep("V", speeds[:4], progress=False, executor=pool)  # warm the workers
        pooled = _timed(lambda: impact_sweep("V", speeds, progress=False, executor=pool))
    runs = 2 * speeds.size
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB -> MB (Linux)
    # solve_ivp (Radau at the tolerance that matched our accuracy in the crossing section,
    # smooth road as there) on every 10th speed of the sweep, local model, against ours
    from vbi import Scenario, SolverOptions, load_case
    from vbi.solve.newmark import newmark
    from vbi.solve.solver import build_problem
    from vbi.studies.paper import until_clear

    ours = ivp = 0.0
    for V in speeds[::10]:
        case = load_case("table2", V=float(V))
        options = SolverOptions(t_end=until_clear(case))
        problem = build_problem(case, Scenario(model="local", road="none"), options)
        ours += _timed(lambda p=problem, o=options: newmark(p, o))
        t = newmark(problem, options)[0]
        ivp += _timed(lambda p=problem, t=t: _ivp(p, t, "Radau", 1e-3))
    return ["| how | runs | wall time (s) | crossings per second |", "|---|---|---|---|",
            f"| serial | {runs} | {serial:.2f} | {runs / serial:.0f} |",
            f"| ProcessPoolExecutor, 2 workers | {runs} | {pooled:.2f} | {runs / pooled:.0f} |",
            "", f"Peak resident memory of the benchmark process: {rss:.0f} MB (summaries only; "
            "no histories are kept).", "",
            f"solve_ivp (Radau, rtol 1e-3) on {speeds[::10].size} of the sweep's speeds "
            f"(local, smooth road): {ivp:.2f} s against {ours:.3f} s for our integrator on the "
            f"same runs: {ivp / ours:.0f}x."]


def fresh_section() -> list[str]:
    """What a user waits for: ``vbi simulate table2 --json`` in a new process (median of 5),
    with the generated module against ``VBI_DERIVE=1`` (the derivation redone in every
    process, as before vbi/model/_generated.py); the floor is ``python -c "import numpy"``.
    Then, in this process, one class-B table2 crossing, and the road on its grid by our
    Bluestein transform against scipy.signal.CZT."""
    import statistics
    import subprocess
    import sys

    import numpy as np

    def wall(argv, env=None, repeat=5):
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True,
                           env={**os.environ, **(env or {})})
            times.append(time.perf_counter() - start)
        return statistics.median(times)

    cmd = [sys.executable, "-m", "vbi", "simulate", "table2", "--json"]
    wall(cmd, repeat=1)  # the first call ever: the C kernel is built
    generated = wall(cmd)
    on_numpy = wall(cmd, {"VBI_KERNEL": "numpy"})
    derived = wall(cmd, {"VBI_DERIVE": "1"})
    floor = wall([sys.executable, "-c", "import numpy"])
    rows = ["| a new process | wall (s) |", "|---|---|",
            f"| `vbi simulate table2 --json` (generated module, C kernel) | {generated:.3f} |",
            f"| the same on the NumPy reference loop (`VBI_KERNEL=numpy`: no compiler) | "
            f"{on_numpy:.3f} |",
            f"| the derivation in the process (`VBI_DERIVE=1`) | {derived:.3f} |",
            f"| `python -c 'import numpy'` (floor) | {floor:.3f} |",
            "", f"Ratio: {generated / floor:.2f}x the floor; {derived / generated:.1f}x faster "
            f"than deriving in the process."]
    from scipy.signal import CZT

    from vbi import load_case
    from vbi.model.road import RoadProfile, _czt
    from vbi.solve.solver import simulate

    case = load_case("table2")
    simulate(case)
    crossing = _timed(lambda: simulate(case), repeat=5)
    road = RoadProfile.from_class("B", 0)
    n, dn, h, count = road.frequencies, road.frequencies[1] - road.frequencies[0], \
        case.V * 1e-3, 3001
    c = np.exp(1j * road.phases)[None, :].repeat(4, axis=0)
    ours = _timed(lambda: _czt(c, count, dn * h), repeat=5)
    transform = CZT(n.size, m=count, w=np.exp(2j * np.pi * dn * h), a=1.0)
    theirs = _timed(lambda: transform(c, axis=-1), repeat=5)
    rows += ["", f"One class-B table2 crossing in this process (3 s, dt 1 ms, n = 3, local, "
             f"static crossing included): {crossing * 1e3:.1f} ms.",
             f"The road on its grid (4 rows x {n.size} harmonics -> {count} points): "
             f"ours {ours * 1e3:.1f} ms, scipy.signal.CZT {theirs * 1e3:.1f} ms "
             f"(ratio {theirs / ours:.2f})."]
    return rows


def _clear_run_caches():
    """Forget the roads on their grids and the static crossings (a crossing then pays for
    both, as the first run on a new road and speed does)."""
    from vbi.model import road
    from vbi.solve import static

    road._GRIDS.clear()
    static._STATIC.clear()


def _crossing(case, scenario, engine, cold):
    """One crossing as :func:`vbi.solve.solver.simulate` runs it (problem, integration on
    ``engine``, tyre forces, static crossing), caches cleared first when ``cold``."""
    import numpy as np

    from vbi.solve.newmark import newmark
    from vbi.solve.solver import build_problem
    from vbi.solve.static import static_crossing

    if cold:
        _clear_run_caches()
    problem = build_problem(case, scenario)
    t, X, Xd, Xdd, _, flags = newmark(problem, engine=engine)
    road = problem.road_at_steps(t, problem.dt, np.arange(len(t)))
    problem.contact_forces(t, X, Xd, Xdd, contact_active=flags, road=road)
    return static_crossing(problem, t)


def targets_section() -> list[str]:
    """Issue 16's per-crossing targets, each against a baseline in this process: a table2
    crossing (class B, 3 s, dt 1 ms, n = 3, local) on the C loop vs the NumPy reference
    loop, cold (road and static crossing computed) and warm; the integration per step; a
    unilateral crossing vs a bilateral one (class C, V = 20 m/s, linear)."""
    from vbi import Scenario, load_case
    from vbi.solve.newmark import newmark
    from vbi.solve.solver import build_problem

    case = load_case("table2")
    scenario = Scenario(model="local", road="B")
    rows = ["| what | ours (ms) | baseline (ms) | ratio |", "|---|---|---|---|"]
    for cold in (True, False):
        _crossing(case, scenario, "compiled", cold)  # warm the compiled code
        ours = _timed(lambda c=cold: _crossing(case, scenario, "compiled", c), repeat=7)
        base = _timed(lambda c=cold: _crossing(case, scenario, "numpy", c), repeat=2)
        what = ("cold: road and static crossing computed" if cold else
                "warm: road and static crossing cached")
        rows.append(f"| table2 crossing, class B, {what} | {ours * 1e3:.1f} | "
                    f"{base * 1e3:.1f} (NumPy reference loop) | {base / ours:.1f}x |")
    problem = build_problem(case, Scenario(model="local", road="none"))
    newmark(problem)
    steps = int(round(3.0 / problem.dt))
    ours = _timed(lambda: newmark(problem), repeat=7)
    base = _timed(lambda: newmark(problem, engine="numpy"), repeat=2)
    rows.append(f"| integration alone, n = 3 local, smooth road ({steps} steps) | "
                f"{ours * 1e3:.2f} ({ours / steps * 1e6:.2f} us/step) | {base * 1e3:.1f} "
                f"({base / steps * 1e6:.1f} us/step, NumPy) | {base / ours:.0f}x |")
    c20 = load_case("table2", V=20.0)
    bil = Scenario(model="linear", road="C", seed=3)
    uni = bil.replace(unilateral=True)
    for o in (bil, uni):
        _crossing(c20, o, "compiled", False)
    t_bil = _timed(lambda: _crossing(c20, bil, "compiled", False), repeat=7)
    t_uni = _timed(lambda: _crossing(c20, uni, "compiled", False), repeat=7)
    off = int((newmark(build_problem(c20, uni))[5] == 0).sum())
    rows.append(f"| unilateral crossing (class C, 20 m/s, a tyre off the road at {off} "
                f"steps) | {t_uni * 1e3:.1f} | bilateral {t_bil * 1e3:.1f} | "
                f"{t_uni / t_bil:.2f}x the bilateral |")
    return rows


def montecarlo_section() -> list[str]:
    """Issue 16's Monte Carlo target: 81 speeds (5..85 m/s) x 1000 class-B roads, local
    model, zero ICs, each run until clear with its static crossing (81 000 crossings), on a
    2-process pool; peak resident memory of this process and of the largest worker.
    Baseline: the same runs for 10 roads serially in this process, scaled to 1000."""
    import resource
    from concurrent.futures import ProcessPoolExecutor

    import numpy as np

    from vbi.studies.paper import impact_sweep

    speeds = np.arange(5.0, 85.01, 1.0)
    roads = int(os.environ.get("VBI_BENCH_ROADS", "1000"))
    impact_sweep("V", speeds[:2], models=("local",), seeds=range(1), progress=False)
    serial = _timed(lambda: impact_sweep("V", speeds, models=("local",), seeds=range(10),
                                         road="B", progress=False))
    with ProcessPoolExecutor(max_workers=2) as pool:
        impact_sweep("V", speeds[:2], models=("local",), seeds=range(2), progress=False,
                     executor=pool)
        start = time.perf_counter()
        ip = impact_sweep("V", speeds, models=("local",), seeds=range(roads), road="B",
                          progress=False, executor=pool)["local"]
        pooled = time.perf_counter() - start
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    workers = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    runs = speeds.size * roads
    return ["| how | runs | wall time (s) | crossings per second |", "|---|---|---|---|",
            f"| serial, 10 roads (scaled to {roads}: {serial * roads / 10:.0f} s) | "
            f"{speeds.size * 10} | {serial:.1f} | {speeds.size * 10 / serial:.0f} |",
            f"| ProcessPoolExecutor, 2 workers, {roads} roads | {runs} | {pooled:.1f} | "
            f"{runs / pooled:.0f} |", "",
            f"Ratio: {serial * roads / 10 / pooled:.2f}x the serial rate. Peak resident "
            f"memory: this process {own:.0f} MB, the largest worker {workers:.0f} MB. "
            f"Mean IP over the roads at 20 m/s: {ip[15].mean():.4f}, 95 % quantile "
            f"{np.quantile(ip[15], 0.95):.4f}."]


def _warm(fn, repeat):
    fn()
    return _timed(fn, repeat=repeat)


def vehicles_section() -> list[str]:
    """Issue 23: every vehicle on the one compiled loop, warm (road and static crossing
    cached, as in a sweep or the app after its first draw): each library vehicle alone on
    the Table 2 beam (class B, local, static ICs, until clear), bilateral and unilateral, a
    pair meeting and a convoy of ten trucks; per simulated second against the paper's
    half-car in the same process."""
    from vbi import load_case
    from vbi.solve.solver import simulate
    from vbi.studies.paper import vehicles_until_clear
    from vbi.vehicles import list_vehicles

    case = load_case("table2")
    opts = {"model": "local", "road": "B", "ics": "static"}
    t_half = vehicles_until_clear(case, ["half-car"])
    base = _warm(lambda: simulate(case, t_end=t_half, **opts), 7)
    rows = ["| run | DOFs | steps | bilateral (ms) | unilateral (ms) | unilateral / "
            "bilateral | per simulated second, to the paper's half-car |",
            "|---|---|---|---|---|---|---|"]
    runs = [([name], [1], 0.0) for name in list_vehicles()]
    runs += [(["tractor-semitrailer", "half-car"], [1, -1], 0.0),
             (["tractor-semitrailer"] * 10, [1] * 10, 5.0)]
    for names, dirs, gap in runs:
        t_end = vehicles_until_clear(case, names, gap, dirs)
        kw = {"vehicles": names, "directions": dirs, "spacing": gap, "t_end": t_end, **opts}
        r = simulate(case, **kw)
        repeat = 3 if len(names) > 2 else 7
        bil = _warm(lambda k=kw: simulate(case, **k), repeat)
        uni = _warm(lambda k=kw: simulate(case, unilateral=True, **k), repeat)
        label = (f"{len(names)} x {names[0]}, gap {gap:g} m" if len(names) > 2 else
                 " meeting ".join(names) if -1 in dirs else names[0])
        rows.append(f"| {label} | {r.X.shape[1]} | {len(r.t) - 1} | {bil * 1e3:.1f} | "
                    f"{uni * 1e3:.1f} | {uni / bil:.2f} | {bil / base * t_half / t_end:.2f}x |")
    rows += ["", f"Baseline: the paper's half-car (table2), {t_half:.2f} s simulated, "
             f"{base * 1e3:.1f} ms."]
    return rows


def trucks_section() -> list[str]:
    """Issue 23: 1,000 class-C crossings of the tractor-semitrailer with unilateral tyres
    (one speed, 1,000 roads, local, static ICs, until clear) on a 2-process pool; baseline:
    10 of them serially in this process, scaled."""
    from concurrent.futures import ProcessPoolExecutor

    from vbi import Scenario, SolverOptions, load_case
    from vbi.studies.paper import vehicles_until_clear
    from vbi.studies.sweep import sweep

    case = load_case("table2", V=20.0)
    names = ["tractor-semitrailer"]
    scenario = Scenario(model="local", road="C", ics="static", unilateral=True)
    options = SolverOptions(t_end=vehicles_until_clear(case, names))
    roads = int(os.environ.get("VBI_BENCH_ROADS", "1000"))
    kw = {"vehicles": names, "progress": False}
    sweep(case, {"V": [20.0]}, scenario, options, seeds=range(2), **kw)
    serial = _timed(lambda: sweep(case, {"V": [20.0]}, scenario, options, seeds=range(10), **kw))
    with ProcessPoolExecutor(max_workers=2) as pool:
        sweep(case, {"V": [20.0]}, scenario, options, seeds=range(2), executor=pool, **kw)
        start = time.perf_counter()
        rows = sweep(case, {"V": [20.0]}, scenario, options, seeds=range(roads),
                     executor=pool, **kw)
        pooled = time.perf_counter() - start
    lost = sum(r["contact_lost"] for r in rows)
    return [f"{roads} crossings on 2 processes: {pooled:.1f} s ({roads / pooled:.0f} per "
            f"second); 10 serially in this process: {serial:.2f} s (scaled: "
            f"{serial * roads / 10:.0f} s). A tyre left the road in {lost} of them."]


def issue23_section() -> list[str]:
    """Issue 23's targets, measured by benchmarks/crossings.py in a new process for this
    checkout and, with ``VBI_BENCH_BASELINE=DIR`` (a checkout of the commit before issue
    23), for that one, one after the other on the same machine: ratios, not seconds."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent

    def run(tree, env=None):
        out = subprocess.run([sys.executable, str(here / "crossings.py")], cwd=tree,
                             capture_output=True, text=True, check=True,
                             env={**os.environ, **(env or {})})
        return json.loads(out.stdout.strip().splitlines()[-1])

    ours = run(here.parent)
    old_tree = os.environ.get("VBI_BENCH_BASELINE")
    old = run(old_tree, {"PYTHONPATH": old_tree}) if old_tree else {}
    rows = ["| run (3 s simulated unless said; class B, local, static ICs) | now (ms) | "
            "before (ms) | before / now |", "|---|---|---|---|"]
    for name, t in ours.items():
        b = old.get(name)
        rows.append(f"| {name} | {t * 1e3:.1f} | " + (f"{b * 1e3:.1f} | {b / t:.1f}x |"
                                                       if b else "| |"))
    paper, truck = ours["paper half-car"], ours["tractor-semitrailer"]
    fresh, floor = (f"new process: {c}" for c in ("vbi simulate table2 --json",
                                                  "python -c 'import numpy'"))
    rows += ["", "Ratios now: unilateral / bilateral, the half-car "
             f"{ours['half-car.toml, unilateral'] / ours['half-car.toml']:.2f}, the truck "
             f"{ours['tractor-semitrailer, unilateral'] / truck:.2f}; the truck / the "
             f"paper's half-car per simulated second {truck / paper:.2f}; a new process / "
             f"import numpy {ours[fresh] / ours[floor]:.2f}."]
    return rows


SECTIONS = {"symbolic": symbolic_section, "fresh": fresh_section, "crossing": crossing_section,
            "sweep": sweep_section, "targets": targets_section,
            "montecarlo": montecarlo_section, "vehicles": vehicles_section,
            "trucks": trucks_section, "issue23": issue23_section}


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
