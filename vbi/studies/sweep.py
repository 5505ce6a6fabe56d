"""Parameter sweeps: one summary row per run (:meth:`vbi.solve.result.Result.summary` plus
the swept values), optionally over road seeds, on any ``concurrent.futures.Executor`` (a Dask
``distributed.Client`` provides one). Runs keep no histories.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence, Sized
from concurrent.futures import Executor
from dataclasses import fields

from vbi.common import one_blas_thread, signals_held
from vbi.errors import ParameterError, VbiInputError, WorkLimitError, shown
from vbi.model.options import Scenario, SolverOptions, split_settings, to_integer
from vbi.model.params import Parameters

#: names a sweep may vary besides the case parameters (scenario settings and solver options)
OPTION_NAMES = ("n_modes", "seed", "model", "ics", "road", "dt", "damping", "damping_ratio")


def _is_vehicle_parameter(name: str) -> bool:
    """``vehicle.part.field`` (a vehicle of the run): ``quarter-car.axle.stiffness``."""
    return "." in name


def _with_vehicle_values(case, kwargs: dict, values: dict) -> dict:
    """``kwargs`` with the run's vehicles (of ``case``: its own with its numbers, files,
    library vehicles) changed by the swept vehicle parameters."""
    from vbi.solve.solver import case_vehicle, run_vehicle, vehicle_list
    from vbi.vehicles.description import Vehicle, with_value

    changes = {k: v for k, v in values.items() if _is_vehicle_parameter(k)}
    if not changes:
        return kwargs
    vehicles = kwargs.get("vehicles")
    if vehicles is None:  # the case's own vehicle, if it has one (table2's half-car)
        parts = [case_vehicle(case)] if hasattr(case, "vehicle") else []
    else:
        parts = [v if isinstance(v, Vehicle) else run_vehicle(case, v)
                 for v in vehicle_list(vehicles)]
    for name, value in changes.items():
        target, path = name.split(".", 1)
        hits = [i for i, v in enumerate(parts) if v.name == target]
        if not hits:
            raise VbiInputError(f"cannot sweep '{name}': no vehicle '{target}' in this run "
                                f"(vehicles: {', '.join(v.name for v in parts) or 'none'})")
        for i in hits:
            parts[i] = with_value(parts[i], path, value)
    return {**kwargs, "vehicles": parts}


def _run_of(case, scenario, options, values: dict):
    """The case, scenario and options of one run: ``values`` split into case parameters,
    scenario settings and solver options (vehicle numbers go to the run's vehicles,
    :func:`_with_vehicle_values`)."""
    case_values = {k: v for k, v in values.items()
                   if k not in OPTION_NAMES and not _is_vehicle_parameter(k)}
    changes, option_changes = split_settings({k: v for k, v in values.items()
                                              if k in OPTION_NAMES})
    return (case.replace(**case_values) if case_values else case,
            scenario.replace(**changes) if changes else scenario,
            options.replace(**option_changes) if option_changes else options)


def _one(job) -> dict:
    """One run of a sweep: ``(case, scenario, options, values, kwargs)`` as
    :func:`_combinations` checked them; its row."""
    from vbi.solve.solver import simulate

    case, scenario, options, values, kwargs = job
    return {**values, **simulate(case, scenario, options, **kwargs).summary()}


def _batch(jobs) -> list[dict]:
    """Several runs in one task on an executor (one road seed's runs, sharing the worker's
    caches), BLAS on one thread: the workers are the parallelism."""
    with one_blas_thread():
        return [_one(job) for job in jobs]


def grid(params: Mapping[str, Sequence]) -> list[dict]:
    """Every combination of the swept values, as dicts (the last name varies fastest)."""
    names = list(params)
    return [dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(params[n] for n in names))]


#: Default cap on the runs of one sweep (``max_runs``), and the most it may be raised to:
#: every run is checked (0.3 ms) and its inputs kept (4 KB) before the first starts
MAX_RUNS, RUNS_LIMIT = 100_000, 1_000_000


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the rows finished so far (``rows``) of ``total`` runs."""

    def __init__(self, rows: list[dict], total: int):
        super().__init__(f"interrupted after {len(rows)} of {total} runs")
        self.rows, self.total = rows, total


def _values(what: str, values, cap: int) -> tuple[Iterable, int]:
    """``(values, how many)`` of a swept list (``what`` names it): a range is counted by
    arithmetic (``len`` of a range overflows above 2**63), an iterator listed up to ``cap``
    values; a string, a scalar, an empty list or an iterator of more than ``cap`` values is
    an input error."""
    if isinstance(values, str | bytes) or not isinstance(values, Iterable) or \
            getattr(values, "ndim", None) == 0:  # a 0-d array is one number, not a list
        raise VbiInputError(f"{what} must be a list of values (e.g. [10, 20, 30]), not "
                            f"{type(values).__name__} {shown(values, 40)}")
    if isinstance(values, range):
        out, count = values, max(0, -(-(values.stop - values.start) // values.step))
    else:
        out = list(values if isinstance(values, Sized) else itertools.islice(values, cap + 1))
        count = len(out)
        if count > cap and not isinstance(values, Sized):
            raise WorkLimitError(f"{what}: more than {cap:,} values, and the cap is max_runs "
                                 f"= {cap:,} runs")
    if not count:
        raise VbiInputError(f"{what}: the list is empty")
    return out, count


def sweep(case: Parameters | str, params: Mapping[str, Sequence],
          scenario: Scenario | None = None, options: SolverOptions | None = None, *,
          seeds: Iterable[int] | None = None, executor: Executor | None = None,
          progress: bool = True, t_end_rule=None, max_runs: int = MAX_RUNS, on_row=None,
          **simulate_kwargs) -> list[dict]:
    """Run ``case`` for every combination of ``params`` (and every seed), every run checked
    before the first one starts; returns one summary row per run, in grid order (with
    ``seeds``: every seed of the first combination, then of the next...).

    ``params`` maps names to lists of values: case parameters (docs/MODEL.md section 7),
    scenario settings or solver options (:data:`OPTION_NAMES`) or, with ``vehicles=[...]``,
    a library vehicle's number as ``vehicle.part.field`` (``quarter-car.axle.stiffness``,
    :func:`vbi.vehicles.with_value`). ``scenario``, ``options``: what is not swept.
    ``seeds``: repeat every combination for these road seeds (integers >= 0). ``executor``:
    where to run (a ``ProcessPoolExecutor()``, a Dask ``Client``; serial if None).
    ``progress``: a tqdm bar. ``t_end_rule(case) -> t_end`` per run (e.g. until the vehicle
    has left the beam).
    ``max_runs``: the cap (:data:`MAX_RUNS`). ``on_row(row)``: called as each row is
    finished, in grid order or, with ``seeds``, seed by seed. ``simulate_kwargs`` go to
    :func:`vbi.solve.solver.simulate` (``approach``, ``static``...). Ctrl-C raises
    :class:`SweepInterrupted` with the rows finished so far (in grid order).
    """
    from vbi.solve.solver import as_case

    case = as_case(case)
    scenario, options = Scenario.coerce(scenario), SolverOptions.coerce(options)
    if not isinstance(progress, bool):
        raise VbiInputError(f"progress must be True or False, not {shown(progress, 40)}")
    if isinstance(params, Mapping):  # a swept name the base also sets, to another value
        for base, kind in ((scenario, Scenario), (options, SolverOptions)):
            for f in fields(kind):
                if f.name in ("damping", "damping_ratio", "rayleigh_modes"):
                    continue  # the base must hold one for the damping model to be valid
                mine = getattr(base, f.name)
                values = params.get(f.name)
                if values is not None and mine != getattr(kind(), f.name) and not any(
                        _same(mine, v) for v in values):
                    raise VbiInputError(
                        f"{f.name} is swept and the {kind.__name__} sets it to "
                        f"{shown(mine, 40)}; give it once (the sweep's values)")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise VbiInputError(f"executor must be a concurrent.futures.Executor (or None: one "
                            f"process), not {type(executor).__name__} {shown(executor, 40)}")
    for what, given in (("on_row", on_row), ("t_end_rule", t_end_rule)):
        if given is not None and not callable(given):
            raise VbiInputError(f"{what} must be a function (or None), not "
                                f"{type(given).__name__} {shown(given, 40)}")
    jobs, n_per = _combinations(case, scenario, options, params, seeds, t_end_rule,
                                max_runs, simulate_kwargs)
    if seeds is not None and len(jobs) == n_per:  # every road crossed once
        for job in jobs:
            job[4].setdefault("road_lattice", False)
    # the order of work: with seeds, seed by seed, one task per seed on an executor
    groups = [list(range(g, len(jobs), n_per)) for g in range(n_per)] if seeds is not None \
        else [[i] for i in range(len(jobs))]
    return _execute(jobs, groups, executor, progress, on_row, case.case_name)


def _same(given, value) -> bool:
    """Whether a swept ``value`` is the base's ``given`` one (``"linear"``, ``0.02``)."""
    try:
        return given == value or float(given) == float(value)
    except (TypeError, ValueError):
        return False


def _combinations(case, scenario, options, params, seeds, t_end_rule, max_runs,
                  simulate_kwargs):
    """Every run of a sweep, each checked before any starts, as ``(case, scenario,
    options, values, simulate's other arguments)`` (``values``: the swept ones, with
    ``seed``); and the seeds per combination."""
    from vbi.solve.solver import prepare

    if not isinstance(params, Mapping):
        raise VbiInputError(f"params must be a mapping of names to lists of values, not "
                            f"{type(params).__name__}")
    if t_end_rule is not None and (options.t_end is not None or "t_end" in params
                                   or simulate_kwargs.get("t_end") is not None):
        raise VbiInputError("give either a t_end or a t_end_rule for a sweep, not both")
    allowed = (*case.names(), *OPTION_NAMES)
    for name in params:
        if not isinstance(name, str):
            raise VbiInputError(f"params: the names are strings (a case parameter, a setting "
                                f"or vehicle.part.field), not {type(name).__name__} "
                                f"{shown(name, 40)}")
        if name not in allowed and not _is_vehicle_parameter(name):
            raise VbiInputError(f"cannot sweep '{name}': not a parameter of case "
                                f"'{case.case_name}' nor a setting of the run; the names are "
                                f"{', '.join(allowed)} and, with vehicles, "
                                f"vehicle.part.field (quarter-car.axle.stiffness)")
    if "V" in params and simulate_kwargs.get("speeds") is not None:
        raise VbiInputError("V is swept, and speeds sets every vehicle's speed: the rows "
                            "would be labelled with a V that did not run; sweep V, or give "
                            "speeds (--speeds), not both")
    if seeds is not None and "seed" in params:
        raise VbiInputError("both a swept 'seed' and seeds are given: give the road seeds "
                            "once, as seeds (vbi sweep: --seed S --seeds K, the seeds S to "
                            "S+K-1) or as --param seed --values ...")
    max_runs = to_integer("max_runs", max_runs)
    if not 1 <= max_runs <= RUNS_LIMIT:
        raise ParameterError("max_runs", max_runs, f"an integer from 1 to {RUNS_LIMIT:,}",
                             "every run is checked, and its inputs kept, before the first "
                             "starts: 4 GB for a million runs")
    counted = {name: _values(f"sweep values of '{name}'", values, max_runs)
               for name, values in params.items()}
    if seeds is not None:
        seeds, n_seeds = _values("seeds", seeds, max_runs)
    total = math.prod(n for _, n in counted.values()) * (1 if seeds is None else n_seeds)
    if total > max_runs:  # counted, not listed
        count = f"{total:,}" if total.bit_length() < 14_000 else \
            f"about 10^{math.log10(total):.0f}"  # Python prints at most 4300 digits
        raise WorkLimitError(f"this sweep has {count} runs; the cap is max_runs = "
                             f"{max_runs:,}: sweep fewer values or seeds, or raise the cap "
                             f"(--max-runs N, or sweep(..., max_runs=N))")
    combos = grid({name: values for name, (values, _) in counted.items()})
    if seeds is not None:
        seeds = [to_integer("seed", s) for s in seeds]
        combos = [dict(c, seed=s) for c in combos for s in seeds]
    runs = []
    for values in combos:  # every run's inputs checked and its problem built before any
        run_case, run_scenario, run_options = _run_of(case, scenario, options, values)
        kwargs = dict(_with_vehicle_values(run_case, simulate_kwargs, values))
        if t_end_rule is not None:
            run_options = run_options.replace(t_end=t_end_rule(run_case))
        prepare(run_case, run_scenario, run_options, **kwargs)
        runs.append((run_case, run_scenario, run_options, values, kwargs))
    return runs, 1 if seeds is None else n_seeds


def _execute(jobs, groups, executor, progress, on_row, name) -> list[dict]:
    """Run ``jobs`` group by group (serially, or a task per group on ``executor``)."""
    bar = None
    if progress:
        from tqdm.auto import tqdm

        # leave=True: leave=False destroys a notebook bar's widget model ("model not found")
        bar = tqdm(total=len(jobs), desc=f"sweep {name}", leave=True)
    finished: dict[int, dict] = {}

    def done(index, row):
        with signals_held():  # recorded and written, or neither
            finished[index] = row
            if on_row is not None:
                on_row(row)
        if bar is not None:
            bar.update()

    futures = []
    try:
        if executor is None:
            for group in groups:
                for index in group:
                    done(index, _one(jobs[index]))
        else:
            futures = [executor.submit(_batch, [jobs[i] for i in group]) for group in groups]
            for group, future in zip(groups, futures, strict=True):
                for index, row in zip(group, future.result(), strict=True):
                    done(index, row)
    except KeyboardInterrupt:
        for future in futures:
            future.cancel()
        raise SweepInterrupted([finished[i] for i in sorted(finished)], len(jobs)) from None
    finally:
        if bar is not None:
            bar.close()
    return [finished[i] for i in range(len(jobs))]
