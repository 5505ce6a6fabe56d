"""The paper's parameter studies (Figs. 7-12) as functions returning tidy data, shared by
the notebooks and ``make reproduce``: the Table 2 case with the paper's settings unless told
otherwise (zero initial conditions, class B road, seed 0, n = 3, ``local`` as "nonlinear");
impact factors with ``t_end`` from :func:`until_clear`.
"""

from __future__ import annotations

import heapq
import math
from pathlib import Path

import numpy as np

from vbi.common import reproducing as full_grids
from vbi.errors import ParameterError, VbiInputError, shown
from vbi.model.cases import load_case
from vbi.model.options import split_settings, to_integer
from vbi.model.params import MovingForceCase, Table2Case, to_number
from vbi.studies.sweep import RUNS_LIMIT, _values, sweep

#: where ``make reproduce`` writes the curves (CSV)
REPRODUCED = Path(__file__).resolve().parents[2] / "data" / "reproduced"


def until_clear(case: Table2Case | MovingForceCase) -> float:
    """End time for an impact factor, s: the rear axle leaves the beam at ``(L + ℓ)/V``
    (a moving force: ``ℓ = 0``), plus one period of the beam's first mode."""
    if not isinstance(case, Table2Case | MovingForceCase):
        raise VbiInputError(f"case: an impact factor until the load has left the beam is for "
                            f"the table2 and moving-force cases, not "
                            f"{getattr(case, 'case_name', None) or type(case).__name__}")
    ell = case.vehicle.wheelbase if isinstance(case, Table2Case) else 0.0
    return (case.beam.L + ell) / case.V + 2.0 * math.pi / case.beam.omega(1)


def impact_sweep(param: str, values, models=("linear", "local"), case=None, seeds=None,
                 progress=True, executor=None, simulate_kwargs=None,
                 **opts) -> dict[str, np.ndarray]:
    """Impact factor against one parameter for each model: ``{model: IP array}`` (with
    ``seeds``: shape (len(values), len(seeds))). ``opts`` are scenario settings or solver
    options (e.g. ``damping="modal", damping_ratio=0.05``), ``simulate_kwargs`` go to
    :func:`vbi.solve.solver.simulate` (e.g. ``approach``)."""
    case = case or load_case("table2")
    values = list(_values(f"sweep values of '{param}'", values, RUNS_LIMIT)[0])
    if param in ("damping", "damping_ratio") and param not in opts and values:
        opts[param] = values[0]  # a valid base; every run sets its own value
    out = {}
    scenario, options = split_settings(opts)
    for model in (models,) if isinstance(models, str) else models:  # "linear": one model
        rows = sweep(case, {param: values}, dict(scenario, model=model), options, seeds=seeds,
                     progress=progress, executor=executor, t_end_rule=until_clear,
                     **(simulate_kwargs or {}))
        ip = np.array([r["impact_factor"] for r in rows])
        out[model] = ip.reshape(len(values), -1) if seeds is not None else ip
    return out


def modal_damping_ratios(eta: float, case=None, modes=3) -> np.ndarray:
    """Kelvin-Voigt damping ratios η ω_i0² / (2 ω_i) of the first modes (docs/MODEL.md
    section 2)."""
    beam = (case or load_case("table2")).beam.replace(eta=eta)
    return np.array([eta * (beam.EI * (i * math.pi / beam.L) ** 4 / beam.rhoA)
                     / (2.0 * beam.omega(i)) for i in range(1, modes + 1)])


def write_csv(name: str, columns: dict[str, np.ndarray], settings: str,
              folder: Path | None = None) -> Path | None:
    """Write a reproduced curve to ``data/reproduced/<name>.csv`` under ``make reproduce``
    (or to ``folder``; nothing otherwise), with the settings in a header line."""
    if not full_grids() and folder is None:
        return None
    folder = folder or REPRODUCED
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.csv"
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns.values()])
    with open(path, "w") as fh:
        fh.write(f"# {settings}\n")
        np.savetxt(fh, data, delimiter=",", header=",".join(columns), comments="",
                   fmt="%.8g")
    return path


# ------------------------------------------------------------ Monte Carlo over roads
#: AASHTO LRFD Bridge Design Specifications (9th ed., 2020), Art. 3.6.2.1, Table 3.6.2.1-1: the
#: allowance IM, "all other components, all other limit states": 33 % of the truck's static effect
AASHTO_IM = 0.33
#: the road classes and initial conditions of the Monte Carlo study (notebook 11)
MC_SETTINGS = (("B", "zero"), ("C", "zero"), ("B", "static"), ("C", "static"))


def monte_carlo_grid() -> tuple[np.ndarray, int]:
    """``(speeds in m/s, number of roads)`` of notebook 11: 81 speeds (every m/s) x 400
    roads under ``make reproduce``, 9 speeds x 12 roads otherwise (the nbval run)."""
    if full_grids():
        return np.arange(5.0, 85.01, 1.0), 400
    return np.arange(5.0, 85.01, 10.0), 12


def monte_carlo(speeds, n_roads: int, settings=MC_SETTINGS, models=("linear", "local"),
                executor=None, case=None) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """The impact factor over ``n_roads`` seeded roads (seeds 0, 1, ...) at every speed:
    ``{(road class, ics): {model: IP array of shape (len(speeds), n_roads)}}``. Each run
    lasts until the vehicle has left the beam plus a period (:func:`until_clear`).
    ``executor`` as in :func:`vbi.studies.sweep.sweep` (a process pool, a Dask ``Client``)."""
    speeds, n_roads = _speeds(speeds), to_integer("n_roads", n_roads)
    if n_roads < 1:
        raise ParameterError("n_roads", n_roads, "an integer >= 1")
    try:
        settings = [(road, ics) for road, ics in settings]
    except (TypeError, ValueError):
        raise VbiInputError(f"settings must be (road class, initial conditions) pairs, e.g. "
                            f"{MC_SETTINGS}, not {settings!r}") from None
    if not settings:
        raise VbiInputError(f"settings: give at least one (road class, initial conditions) "
                            f"pair, e.g. {MC_SETTINGS[0]}")
    if case is not None:
        from vbi.solve.solver import as_case

        rough = [road for road, _ in settings if road not in (None, "none")]
        if rough and as_case(case).case_name == "moving-force":  # (the others: below)
            raise VbiInputError(f"settings: case '{as_case(case).case_name}' has no road, so "
                                f"no road class {rough[0]}; give settings=[('none', 'zero')] "
                                f"(and 'static' for static initial conditions)")
    if not isinstance(models, str) and not list(models):
        raise VbiInputError(f"models: give a list of at least one beam model, e.g. "
                            f"('linear', 'local'), not {shown(models, 40)}")
    return {(road, ics): impact_sweep("V", speeds, models=models, case=case, road=road, ics=ics,
                                      seeds=range(n_roads), progress=False, executor=executor)
            for road, ics in settings}


def _speeds(speeds) -> list[float]:
    """A list of speeds as numbers (a scalar or a string is an input error)."""
    return [to_number("speeds", V) for V in _values("speeds", speeds, RUNS_LIMIT)[0]]


def _samples(name: str, values, one_d: bool = False) -> np.ndarray:
    """``values`` as an array of floats with a value or more along its last axis (1-D if
    ``one_d``), or a :class:`ParameterError` naming ``name``."""
    if np.ma.isMaskedArray(values):  # asarray would read the masked values too
        raise ParameterError(name, "a masked array", "an array of numbers (drop the masked "
                             "values first: a.compressed())")
    try:
        out = np.asarray(values)
        if out.dtype.kind in "bcmMSUV":  # bools, complex, times, text: NumPy would read
            raise TypeError  # them as numbers (or drop the imaginary parts)
        out = out.astype(float)
    except (TypeError, ValueError, OverflowError):
        what = f"an array of {values.dtype}" if hasattr(values, "dtype") else \
            type(values).__name__
        raise ParameterError(name, what, "an array of real numbers") from None
    if out.ndim == 0 or not out.shape[-1] or (one_d and out.ndim != 1):
        raise ParameterError(name, f"an array of shape {out.shape}", "a 1-D array of one "
                             "value or more" if one_d else "an array of one road or more "
                             "along its last axis")
    return out


def exceedance(ip: np.ndarray, allowance: float = AASHTO_IM) -> np.ndarray:
    """Fraction of the roads (last axis) whose impact factor exceeds ``allowance``. A NaN
    impact factor (a run that has none) makes its row's fraction NaN, not a fraction of the
    other roads: drop them first (``ip[~np.isnan(ip)]``) to count the rest."""
    ip, allowance = _samples("ip", ip), to_number("allowance", allowance)
    return np.where(np.isnan(ip).any(axis=-1), np.nan, np.mean(ip > allowance, axis=-1))[()]


def running_quantile(samples, q: float = 0.95) -> np.ndarray:
    """The ``q`` quantile of the first ``k`` samples, for ``k = 1 .. len(samples)``
    (NumPy's default, linear interpolation): how an estimate settles as roads are added.
    ``samples`` is 1-D; from a NaN sample on, every quantile is NaN."""
    samples, q = _samples("samples", samples, one_d=True), to_number("q", q)
    if not 0 <= q <= 1:
        raise ParameterError("q", q, "a number from 0 to 1")
    low, high, out = [], [], np.full(samples.size, np.nan)  # two heaps: O(n log n)
    for k, x in enumerate(samples.tolist(), start=1):
        if math.isnan(x):
            break
        heapq.heappush(low, -heapq.heappushpop(high, x))  # low: the k - len(high) least
        h = (k - 1) * q  # NumPy's "linear" method: between order statistics i and i + 1
        i = math.floor(h)
        while len(low) > i + 1:
            heapq.heappush(high, -heapq.heappop(low))
        a = -low[0]
        b = high[0] if high and h > i else a
        t = h - i
        out[k - 1] = b - (b - a) * (1 - t) if t >= 0.5 else a + (b - a) * t  # as NumPy
    return out


# ------------------------------------------------------------ library vehicles (nb 12)
def vehicles_until_clear(case: Table2Case, vehicles=None, spacing: float = 0.0,
                         directions=None, speeds=None, accel=0.0, seed_offsets=None) -> float:
    """End time for an impact factor of library vehicles (``None``: the case's own), s:
    the last tyre leaves the beam (each driving as it drives: ``speeds``, m/s, default the
    case's V, and ``accel``), plus one period of mode 1."""
    from vbi.solve.solver import as_case, traffic_of

    case = as_case(case)
    traffic = traffic_of(case, vehicles,
                         spacing=spacing, directions=directions, speeds=speeds, accel=accel,
                         seed_offsets=seed_offsets)
    if traffic is None:
        return until_clear(case)
    return traffic.clear_time(case.beam.L, case.V) + 2.0 * math.pi / case.beam.omega(1)


def vehicle_impact(vehicles, speeds, case=None, spacing: float = 0.0, **opts) -> np.ndarray:
    """Impact factor of ``vehicles`` (a list crossing together, front one first) at each
    speed; ``opts`` are scenario settings (model, ics, road, seed...) or solver options."""
    from vbi.solve.solver import simulate

    case = case or load_case("table2")
    out = []
    for V in _speeds(speeds):
        c = case.replace(V=V)
        r = simulate(c, vehicles=vehicles, spacing=spacing,
                     t_end=vehicles_until_clear(c, vehicles, spacing), **opts)
        out.append(r.summary()["impact_factor"])
    return np.array(out, dtype=float)
