"""Parameter sweeps: one summary row per run, optionally over road seeds, on any
``concurrent.futures.Executor`` (a Dask ``distributed.Client`` provides one).

Each row is :meth:`vbi.result.Result.summary` plus the swept values (and ``seed``). Runs
keep no histories, so a sweep's memory is its rows.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import Executor

from .cases import load_case
from .errors import VbiInputError
from .options import SolverOptions
from .params import Parameters

#: names a sweep may vary besides the case parameters
OPTION_NAMES = ("n_modes", "seed", "model", "ics", "road", "dt")


def _one(job) -> dict:
    from .solver import simulate

    case, options, values, kwargs = job
    case_values = {k: v for k, v in values.items() if k not in OPTION_NAMES}
    option_values = {k: v for k, v in values.items() if k in OPTION_NAMES}
    run_case = case.replace(**case_values) if case_values else case
    run_options = options.replace(**option_values) if option_values else options
    t_end = kwargs.pop("t_end_rule", None)
    if t_end is not None:
        run_options = run_options.replace(t_end=t_end(run_case))
    result = simulate(run_case, run_options, **kwargs)
    row = dict(values)
    row.update(result.summary())
    return row


def grid(params: Mapping[str, Sequence]) -> list[dict]:
    """Every combination of the swept values, as dicts (the last name varies fastest)."""
    names = list(params)
    return [dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(params[n] for n in names))]


def sweep(case: Parameters | str, params: Mapping[str, Sequence], options: SolverOptions |
          None = None, *, seeds: Iterable[int] | None = None, executor: Executor | None = None,
          progress: bool = True, t_end_rule=None, **simulate_kwargs) -> list[dict]:
    """Run ``case`` for every combination of ``params`` (and every seed).

    Parameters
    ----------
    case : Parameters or str
    params : mapping name -> values
        Case parameters (SPEC section 7 names) or solver options (``n_modes``, ``seed``,
        ``model``, ``ics``, ``road``, ``dt``).
    options : SolverOptions
        Everything not swept.
    seeds : iterable of int, optional
        Repeat every combination for these road seeds.
    executor : concurrent.futures.Executor, optional
        Where to run (e.g. ``ProcessPoolExecutor()`` or a Dask ``Client``); serial if None.
    progress : bool
        A tqdm progress bar (terminal or notebook).
    t_end_rule : callable, optional
        ``t_end_rule(case) -> t_end`` per run (e.g. until the vehicle has left the beam).
    **simulate_kwargs
        Passed to :func:`vbi.solver.simulate` (``approach``, ``static``...).

    Returns
    -------
    list of dict
        One summary row per run, in grid order.
    """
    if isinstance(case, str):
        case = load_case(case)
    options = options or SolverOptions()
    if t_end_rule is not None and (options.t_end is not None or "t_end" in params):
        raise VbiInputError("give either a t_end or a t_end_rule for a sweep, not both")
    allowed = set(case.names()) | set(OPTION_NAMES)
    for name in params:
        if name not in allowed:
            raise VbiInputError(f"cannot sweep '{name}': not a parameter of case "
                                f"'{case.case_name}' nor a solver option "
                                f"({', '.join(OPTION_NAMES)})")
    combos = grid(params)
    if seeds is not None:
        combos = [dict(c, seed=int(s)) for c in combos for s in seeds]
    for values in combos:  # validate every run before starting any
        case_values = {k: v for k, v in values.items() if k not in OPTION_NAMES}
        if case_values:
            case.replace(**case_values)
        option_values = {k: v for k, v in values.items() if k in OPTION_NAMES}
        if option_values:
            options.replace(**option_values)
    kwargs = dict(simulate_kwargs)
    if t_end_rule is not None:
        kwargs["t_end_rule"] = t_end_rule
    jobs = [(case, options, values, dict(kwargs)) for values in combos]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(jobs), desc=f"sweep {case.case_name}", leave=False)
    rows = []
    try:
        if executor is None:
            for job in jobs:
                rows.append(_one(job))
                if bar is not None:
                    bar.update()
        else:
            futures = [executor.submit(_one, job) for job in jobs]
            for future in futures:
                rows.append(future.result())
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    return rows
