"""The façade: one call from a case to a :class:`~vbi.solve.result.Result`.

:func:`simulate` resolves the options, builds the :class:`~vbi.solve.problems.Problem` of
the case (:func:`build_problem`), integrates it with :func:`vbi.solve.newmark.newmark` and
adds the static crossing of :mod:`vbi.solve.static` (for the impact factor).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time as _time
import warnings
from collections.abc import Iterable, Mapping, Set

import numpy as np

from vbi.errors import NumericalError, ParameterError, VbiInputError, VbiWarning, shown
from vbi.model.galerkin import BeamConstants, GalerkinSystem, galerkin_system
from vbi.model.options import Scenario, SolverOptions, split_settings
from vbi.model.params import MovingForceCase, Parameters, Table2Case, to_number
from vbi.model.road import RoadProfile
from vbi.solve.newmark import count_steps, newmark
from vbi.solve.problems import (
    MovingForceProblem,
    MovingMassProblem,
    MovingOscillatorProblem,
    Problem,
)
from vbi.solve.result import Result
from vbi.solve.static import static_crossing
from vbi.solve.traffic import Traffic

#: The beam model of each case when none is asked for (see Scenario.model).
DEFAULT_MODEL = {"table2": "local", "moving-force": "local", "moving-mass": "linear",
                 "moving-oscillator": "linear"}


def resolve_scenario(case: Parameters, scenario: Scenario) -> Scenario:
    """Fill in the case's default model and check that the model and the damping model
    fit the case (the validation cases keep their own damping and linear beam)."""
    if scenario.damping != "kelvin-voigt" and case.own_damping:
        raise VbiInputError(f"damping = '{scenario.damping}' applies to the table2 and "
                            f"moving-force cases only: the {case.case_name} case is a "
                            f"validation case with its own beam damping, "
                            f"{case.own_damping}; leave damping at 'kelvin-voigt'")
    if scenario.model is None:
        return scenario.replace(model=DEFAULT_MODEL[case.case_name])
    if scenario.model != "linear" and case.own_damping:
        raise VbiInputError(f"the {case.case_name} case is a linear validation case (the "
                            f"paper gives its beam no axial stiffness EA); use --model "
                            f"linear, not '{scenario.model}'")
    return scenario


def beam_constants(case: Table2Case | MovingForceCase, scenario: Scenario) -> BeamConstants:
    """The beam of a ``table2`` or ``moving-force`` run with the damping model of
    ``scenario`` (``damping``, ``damping_ratio``, ``rayleigh_modes``)."""
    return BeamConstants.from_beam(case.beam, damping=scenario.damping,
                                   damping_ratio=scenario.damping_ratio,
                                   rayleigh_modes=scenario.rayleigh_modes)


def reversed_cubic_sign(beam: GalerkinSystem) -> GalerkinSystem:
    """REPRODUCTION AID ONLY: the beam with the sign of its cubic *stiffness* flipped (a
    softening beam; docs/MODEL.md section 8, point 1), not a physical model. The cubic
    Kelvin-Voigt damping keeps its sign (flipping it too would inject energy)."""
    K3 = -beam.K3
    K3.setflags(write=False)
    return dataclasses.replace(beam, K3=K3)


@dataclasses.dataclass(frozen=True)
class TimeSpan:
    """A run's time grid: from ``t0`` (negative with an approach run-in) to ``t_end`` in
    steps of ``dt``, s; resolved once, by :func:`plan`."""

    t0: float
    t_end: float
    dt: float


def plan(case: Parameters, options: SolverOptions, *, approach: float = 0.0,
         t_end: float | None = None, traffic: Traffic | None = None) -> TimeSpan:
    """The :class:`TimeSpan` of a run, checked before any work: ``t0`` when the front
    vehicle is ``approach`` m before the beam (:meth:`Traffic.run_in`; the case's own
    vehicle at ``V``: ``−approach/V``), ``t_end`` (else ``options.t_end``, else the case's
    default), ``options.dt`` (else the case's default) and the number of steps against
    ``options.max_steps``."""
    if not (math.isfinite(approach) and approach >= 0):
        raise ParameterError("approach", approach, "a finite distance >= 0 m")
    t0 = -approach / case.speed if traffic is None else traffic.run_in(approach, case.speed)
    t_end = options.t_end if t_end is None else t_end
    t_end = case.default_t_end() if t_end is None else t_end
    dt = options.dt or case.default_dt()
    count_steps(t0, t_end, dt, options.max_steps, options.n_modes + case.vehicle_dofs)
    return TimeSpan(t0, t_end, dt)


def build_problem(case: Parameters, scenario: Scenario | None = None,
                  options: SolverOptions | None = None, *, approach: float = 0.0,
                  convective: bool = True, inertia: bool = True, t_end: float | None = None,
                  road: RoadProfile | None = None, reverse_cubic_sign: bool = False,
                  traffic: Traffic | None = None, road_lattice: bool = True) -> Problem:
    """The :class:`~vbi.solve.problems.Problem` of ``case`` in ``scenario`` with the time
    grid and modes of ``options`` (either a mapping, or None for the defaults).

    ``traffic`` (table2 only, from :func:`traffic_of`): the vehicles and how each drives;
    ``None``: the case's own vehicle (the paper's half-car, under the paper's DOF names).
    ``approach`` (m): the integration starts when the front vehicle is that far before the
    beam (:func:`plan`). The other arguments:
    as :func:`simulate`.
    """
    scenario = resolve_scenario(case, Scenario.coerce(scenario))
    options = SolverOptions.coerce(options)
    span = plan(case, options, approach=approach, t_end=t_end, traffic=traffic)
    for name, given in (("road (--road)", scenario.road not in (None, "none")),
                        ("unilateral (--unilateral)", scenario.unilateral),
                        ("vehicles (--vehicles)", traffic is not None)):
        if given and not case.on_road:
            raise VbiInputError(f"{name} applies to the table2 case only, not "
                                f"'{case.case_name}'")
    if reverse_cubic_sign and scenario.model == "linear":
        raise VbiInputError("reverse_cubic_sign needs a nonlinear model (local or integrated)")
    common = {"V": case.speed, "t0": span.t0, "t_end": span.t_end, "dt": span.dt}
    build = _BUILDERS[case.case_name]
    return build(case, scenario, options.n_modes, common, road=road, traffic=traffic,
                 convective=convective, inertia=inertia, reverse_cubic_sign=reverse_cubic_sign,
                 road_lattice=road_lattice)


def _beam(case, scenario, n_modes, reverse):
    beam = galerkin_system(scenario.model, n_modes, beam_constants(case, scenario))
    return reversed_cubic_sign(beam) if reverse else beam


def _table2_problem(case, scenario, n_modes, common, *, road, traffic, reverse_cubic_sign,
                    road_lattice, **_):
    """The vehicles of ``traffic`` (default: the case's own) on the Table 2 beam and road."""
    from vbi.solve.vehicle_problem import VehiclesProblem

    beam = _beam(case, scenario, n_modes, reverse_cubic_sign)
    road = road_for(case, scenario, lattice=road_lattice) if road is None else road
    traffic = traffic or dataclasses.replace(Traffic.of(case_vehicle(case)), own=True)
    own = traffic.vehicles[0]  # the paper's names of its DOFs (u1, theta, u2, u3)
    aliases = dict(own.dof_aliases)
    names = tuple(aliases.get(d, d) for d in own.equations().dofs) if traffic.own else ()
    return VehiclesProblem(beam, **common, unilateral=scenario.unilateral, traffic=traffic,
                           road=road, dof_names=names)


def _moving_force_problem(case, scenario, n_modes, common, *, reverse_cubic_sign, **_):
    return MovingForceProblem(_beam(case, scenario, n_modes, reverse_cubic_sign), **common,
                              F=case.F)


def _moving_mass_problem(case, scenario, n_modes, common, *, convective, inertia, **_):
    beam = galerkin_system(scenario.model, n_modes,
                           BeamConstants(L=case.L, rhoA=1.0, EI=case.EI_per_rhoA, c_d=case.Cd))
    return MovingMassProblem(beam, **common, mass=case.mass_ratio * case.L,
                             convective=convective, inertia=inertia)


def _moving_oscillator_problem(case, scenario, n_modes, common, **_):
    a = case.absolute()
    beam = galerkin_system("linear", n_modes,
                           BeamConstants(L=case.L, rhoA=case.rhoA, EI=case.EI, zeta=case.zeta))
    return MovingOscillatorProblem(beam, **common, dof_names=("z2",), m1=a["m1"],
                                   m2=a["m2"], k=a["k"], c=a["c"])


#: how each case builds its problem
_BUILDERS = {"table2": _table2_problem, "moving-force": _moving_force_problem,
             "moving-mass": _moving_mass_problem,
             "moving-oscillator": _moving_oscillator_problem}


def road_for(case: Table2Case, scenario: Scenario, *,
             lattice: bool = True) -> RoadProfile | None:
    """The road of a table2 run (``None``: smooth; ``lattice``: see
    :class:`~vbi.model.road.RoadProfile`): the case's ``Sn0`` unless ``scenario.road`` names
    a class of Table 1 or ``"none"``; a class and a changed ``Sn0`` together are an error.
    """
    check_road(case, scenario)
    if scenario.road == "none":
        return None
    if scenario.road is None:
        return RoadProfile(case.Sn0, scenario.seed, lattice=lattice) if case.Sn0 > 0 else None
    return RoadProfile.from_class(scenario.road, scenario.seed, lattice=lattice)


def check_road(case: Parameters, scenario: Scenario) -> None:
    """Refuse a road class given together with a changed ``Sn0`` (see :func:`road_for`)."""
    if scenario.road is None or not case.on_road:
        return
    from vbi.model.cases import load_case

    default = load_case(case.case_name).Sn0
    if case.Sn0 != default:
        raise VbiInputError(
            f"both a road class (road = '{scenario.road}') and Sn0 = {case.Sn0:g} m^3 were "
            f"given; give one: a class of Table 1 or 'none' (--road), or any S(n0) "
            f"(--set Sn0=...), which then defines the road")


def simulate(case: Parameters | str, scenario: Scenario | None = None,
             options: SolverOptions | None = None, *,
             approach: float = 0.0, convective: bool = True, inertia: bool = True,
             road_profile: RoadProfile | None = None, static: bool = True,
             reverse_cubic_sign: bool = False, vehicles=None, spacing: float = 0.0,
             accel=0.0, directions=None, seed_offsets=None, speeds=None,
             road_lattice: bool = True, **settings) -> Result:
    """Simulate one crossing: its :class:`~vbi.solve.result.Result`.

    Parameters
    ----------
    case : Parameters or str
        A case object (:func:`vbi.load_case`) or a case name.
    scenario : Scenario, optional
        Beam model, damping, initial conditions, road, tyres (or a dict of them).
    options : SolverOptions, optional
        Modes, time step, end time, Newton's settings (or a dict of them). Keyword
        arguments change single settings of either (``simulate("table2", model="linear",
        n_modes=5)``).
    approach : float
        Run-in distance on the approach road before the beam, m.
    convective : bool
        Moving mass only: keep ``2V w_xt + V² w_xx`` in the mass's acceleration.
    inertia : bool
        Moving mass only: ``False`` drops the mass's inertia (a moving force ``m g``).
    road_profile : RoadProfile, optional
        An explicit road (overrides ``scenario.road``/``seed``), e.g. ``RoadProfile(S_n0)``.
    static : bool
        Also compute the static crossing (for the impact factor).
    vehicles : str, Vehicle or list of them, optional
        ``table2`` only: library vehicles (``vbi vehicles``) or description files instead
        of the case's half-car, front one first (docs/MODEL.md section 3.4).
    spacing : float
        Gap from one vehicle's last tyre to the next one's first tyre, m.
    accel : float or list of float
        Acceleration of every vehicle (or of each), m/s²; negative brakes (to a stop).
        Without ``vehicles`` this and the next three drive the case's own vehicle.
    directions : list of int, optional
        +1 (from ``x = 0``, the default) or −1 (from ``x = L``) each.
    seed_offsets : list of int, optional
        Vehicle ``k`` reads lane ``seed_offsets[k]`` of the road (0: the run's road).
    speeds : float or list of float, optional
        Each vehicle's speed at ``t = 0``, m/s (default: the case's V).
    road_lattice : bool
        :class:`vbi.model.road.RoadProfile`'s ``lattice`` (False: a road crossed once).
    reverse_cubic_sign : bool
        REPRODUCTION AID ONLY (docs/MODEL.md section 8, point 1): flip the sign of the
        cubic stiffness (:func:`reversed_cubic_sign`).
    """
    start = _time.perf_counter()
    _one_value_each(scenario, options, settings)
    case, scenario, options, problem = prepare(
        case, scenario, options, approach=approach, convective=convective, inertia=inertia,
        road_profile=road_profile, static=static, reverse_cubic_sign=reverse_cubic_sign,
        vehicles=vehicles, spacing=spacing, accel=accel, directions=directions,
        seed_offsets=seed_offsets, speeds=speeds, road_lattice=road_lattice, **settings)
    return run(problem, case, scenario, options, static=static, start=start,
               explicit_road=road_profile is not None)


def _one_value_each(scenario, options, settings) -> None:
    """Refuse a keyword that sets a field the given scenario or options already set to
    another value (``simulate(c, Scenario(model="linear"), model="local")``): one of the
    two would be dropped without a word."""
    if not settings:
        return
    for given, kind in ((scenario, Scenario), (options, SolverOptions)):
        if given is None:
            continue
        given, default = kind.coerce(given), kind()
        for name, value in settings.items():
            if name in (f.name for f in dataclasses.fields(kind)):
                there = getattr(given, name)
                try:  # the value as the field keeps it ("0.001" is 0.001)
                    value = getattr(default.replace(**{name: value}), name)
                except VbiInputError:
                    pass
                if there != getattr(default, name) and there != value:
                    raise VbiInputError(
                        f"{name} = {shown(value, 40)} and the {kind.__name__}'s {name} = "
                        f"{shown(there, 40)} both set {name}; give it once")


def prepare(case: Parameters | str, scenario: Scenario | None = None,
            options: SolverOptions | None = None, *,
            approach: float = 0.0, convective: bool = True, inertia: bool = True,
            road_profile: RoadProfile | None = None, static: bool = True,
            reverse_cubic_sign: bool = False, vehicles=None, spacing: float = 0.0,
            accel=0.0, directions=None, seed_offsets=None, speeds=None,
            road_lattice: bool = True, **settings):
    """Everything :func:`simulate` checks and builds before it integrates (its arguments):
    ``(case, scenario, options, problem)``; a sweep builds every run's before the first
    starts (about 0.4 ms a run)."""
    case = as_case(case)
    scenario, options = Scenario.coerce(scenario), SolverOptions.coerce(options)
    if settings:
        changes, option_changes = split_settings(settings)
        scenario, options = scenario.replace(**changes), options.replace(**option_changes)
    convective, inertia, static, reverse_cubic_sign, road_lattice = (
        bool(f) if isinstance(f, np.bool_) else f  # NumPy's booleans are booleans
        for f in (convective, inertia, static, reverse_cubic_sign, road_lattice))
    for name, flag in (("convective", convective), ("inertia", inertia), ("static", static),
                       ("reverse_cubic_sign", reverse_cubic_sign),
                       ("road_lattice", road_lattice)):
        if not isinstance(flag, bool):
            raise ParameterError(name, flag, "True or False")
    if road_profile is not None and not isinstance(road_profile, RoadProfile):
        raise VbiInputError(f"road_profile must be a vbi.model.road.RoadProfile or None, not "
                            f"{type(road_profile).__name__}")
    approach = to_number("approach", approach)
    scenario = resolve_scenario(case, scenario)
    traffic = traffic_of(case, vehicles, spacing=spacing, accel=accel,
                         directions=directions, seed_offsets=seed_offsets, speeds=speeds)
    return case, scenario, options, build_problem(
        case, scenario, options, approach=approach, convective=convective, inertia=inertia,
        road=road_profile, reverse_cubic_sign=reverse_cubic_sign, traffic=traffic,
        road_lattice=road_lattice)


def traffic_of(case: Parameters, vehicles=None, *, spacing=0.0, accel=0.0, directions=None,
               seed_offsets=None, speeds=None) -> Traffic | None:
    """The :class:`~vbi.solve.traffic.Traffic` of a run from ``simulate``'s arguments;
    ``None`` for the case's own vehicle driving as the case says. The case's own vehicle by
    name (``half-car``) has the case's numbers; a name ending in ``.toml`` is a file."""
    how = {"spacing": spacing, "accel": accel, "directions": directions,
           "seed_offsets": seed_offsets, "speeds": speeds}
    plain = (directions is None and seed_offsets is None and speeds is None
             and isinstance(spacing, int | float) and spacing == 0
             and isinstance(accel, int | float) and accel == 0)
    if vehicles is None and plain:
        return None
    if not case.on_road:
        given = next(k for k, v in (("vehicles", vehicles), *how.items()) if v is not None
                     and not (k in ("spacing", "accel") and isinstance(v, int | float) and
                              v == 0))
        flag = {"directions": "direction"}.get(given, given).replace("_", "-")
        raise VbiInputError(f"{given} (--{flag} on the command line): the vehicles on the "
                            f"road and how they drive are for the table2 case only, not "
                            f"'{case.case_name}'")
    own = case_vehicle(case)
    if vehicles is None:
        if spacing:  # not silently ignored
            raise VbiInputError(f"spacing = {spacing} m is the gap between vehicles, and this "
                                f"run has the case's one vehicle: give vehicles (--vehicles "
                                f"a,b), or leave it out")
        return dataclasses.replace(Traffic.of(own, **how), own=True)
    listed = vehicle_list(vehicles)
    if len(listed) == 1 and isinstance(spacing, int | float) and spacing:  # not ignored
        raise VbiInputError(f"spacing = {spacing} m is the gap between vehicles, and this "
                            f"run has one vehicle: give more (--vehicles a,b), or leave it out")
    traffic = Traffic.of(listed, **how, resolve=lambda v: run_vehicle(case, v, own))
    base = _library(own.name).alias_values()
    changed = [k for k, x in own.alias_values().items() if x != base[k]]
    mine = own.alias_values()
    reached = any(v.name == own.name and all(v.alias_values().get(k) == mine[k] for k in changed)
                  for v in traffic.vehicles)
    if changed and not reached:  # not silently ignored
        names = ", ".join(v.name for v in traffic.vehicles)
        raise VbiInputError(f"{', '.join(changed)} set the case's own vehicle '{own.name}', "
                            f"which is not in this run ({names}): change a vehicle of the run "
                            f"by its fields (name.part.field), or run '{own.name}'")
    return traffic


def vehicle_list(vehicles) -> list:
    """``vehicles`` of a run (a name, a file, a :class:`~vbi.vehicles.Vehicle` or a list of
    them) as a list; anything else is an input error."""
    from vbi.vehicles.description import Vehicle

    if isinstance(vehicles, str | Vehicle):
        return [vehicles]
    if isinstance(vehicles, bytes) or not isinstance(vehicles, Iterable):
        raise VbiInputError(f"vehicles must be a vehicle's name, a Vehicle or a list of them, "
                            f"not {type(vehicles).__name__} {shown(vehicles, 60)}")
    if isinstance(vehicles, Set | Mapping):  # no order: the convoy would vary by process
        raise VbiInputError(f"vehicles: a {type(vehicles).__name__} has no order; give a list "
                            f"or a tuple, front vehicle first")
    return list(vehicles)


def case_vehicle(case: Table2Case):
    """The vehicle of a table2 case (``half-car``) with the case's vehicle parameters."""
    from vbi.model.cases import case_vehicle_name
    from vbi.vehicles.description import load_vehicle

    return _with_case_numbers(load_vehicle(case_vehicle_name(case.case_name)), case.vehicle)


@functools.lru_cache(maxsize=128)
def _with_case_numbers(v, numbers):
    """``v`` with the case's vehicle parameters (kept: a sweep asks at every run)."""
    values = {f.name: getattr(numbers, f.name) for f in dataclasses.fields(numbers)}
    return v if values == v.alias_values() else v.set(**values)


def run_vehicle(case: Table2Case, name, own=None):
    """A vehicle of a run of ``case`` by name: the case's own (``half-car``) with the case's
    numbers, else :func:`vbi.vehicles.description.vehicle_named`."""
    own = case_vehicle(case) if own is None else own
    if name == own.name:
        return own
    named = _library(name)
    # the library's file by its path is the case's vehicle too (its numbers reach it)
    return own if named.name == own.name and named == _library(own.name) else named


def _library(name):
    from vbi.vehicles.description import vehicle_named

    return vehicle_named(name)


def as_case(case: object) -> Parameters:
    """A case object from a case name or a case object; anything else is an input error."""
    from vbi.model.cases import load_case

    if isinstance(case, str):
        return load_case(case)
    if isinstance(case, Parameters) and case.case_name:
        return case
    raise VbiInputError(f"case must be a case name (table2, moving-force, moving-mass, "
                        f"moving-oscillator) or a case from vbi.load_case, not "
                        f"{type(case).__name__}")


def run(problem: Problem, case: Parameters, scenario: Scenario, options: SolverOptions, *,
        static: bool = True, start: float | None = None, explicit_road: bool = False) -> Result:
    """Integrate a ready :class:`Problem` (e.g. a limit case built by hand on the beam of
    ``case``) and collect the :class:`Result`."""
    start = _time.perf_counter() if start is None else start
    dt = problem.dt
    _warn_if_coarse(problem, dt)
    try:
        with np.errstate(all="ignore"):  # non-finite values are caught below, not warned
            t, X, Xd, Xdd, iters, flags = newmark(problem, options,
                                                  problem.initial_state(scenario.ics))
            tyres = {} if problem.tyre_map is None else {  # tyres on a road
                "contact_active": flags, "road": problem.road_at_steps(t, dt, np.arange(len(t)))}
            forces = problem.contact_forces(t, X, Xd, Xdd, **tyres)
            static_result = static_crossing(problem, t) if static else None
    except np.linalg.LinAlgError as exc:
        raise NumericalError(f"a linear system of the time integration is singular ({exc}): "
                             f"the parameters make the beam or the vehicle lose all "
                             f"stiffness or mass") from None
    except (FloatingPointError, OverflowError, ZeroDivisionError) as exc:
        raise NumericalError(f"the arithmetic overflowed ({exc}); the parameters are "
                             f"outside what the model can represent") from None
    _check_finite(t, X, Xd, Xdd, forces, static_result, dt)
    result = Result(case, scenario, options, problem, t, X, Xd, Xdd, forces, iters, 0.0,
                    contact_active=flags, static=static_result, explicit_road=explicit_road)
    result.wall_s = _time.perf_counter() - start
    return result


#: steps per period of the first mode (and per crossing) below which a run warns
MIN_STEPS_PER_PERIOD = 20


def _warn_if_coarse(problem: Problem, dt: float) -> None:
    """One warning when ``dt`` does not resolve the beam's first mode or the crossing."""
    omega1 = float(problem.beam.omega[0])
    if omega1 > 0 and dt > 2 * math.pi / omega1 / MIN_STEPS_PER_PERIOD:
        period = 2 * math.pi / omega1
        warnings.warn(f"dt = {dt:g} s does not resolve the beam's first mode (period "
                      f"{period:.4g} s, {period / dt:.3g} steps per period); results may be "
                      f"far from converged: take dt <= {period / MIN_STEPS_PER_PERIOD:.3g} s",
                      VbiWarning, stacklevel=4)
        return
    crossing = problem.beam.beam.L / problem.V
    if dt > crossing / MIN_STEPS_PER_PERIOD:
        warnings.warn(f"dt = {dt:g} s does not resolve the crossing (the load is on the "
                      f"beam for {crossing:.4g} s, {crossing / dt:.3g} steps); take "
                      f"dt <= {crossing / MIN_STEPS_PER_PERIOD:.3g} s", VbiWarning,
                      stacklevel=4)


def _check_finite(t, X, Xd, Xdd, forces, static_result, dt) -> None:
    """A run whose numbers left the finite floats is a numerical failure, never a result."""
    bad = ~(np.isfinite(X).all(axis=1) & np.isfinite(Xd).all(axis=1)
            & np.isfinite(Xdd).all(axis=1) & np.isfinite(forces).all(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise NumericalError(f"the solution became non-finite at t = {t[k]:.6g} s (step {k}); "
                             f"reduce the time step (dt = {dt:g} s) or bring the parameters "
                             f"back towards the paper's")
    if static_result is not None and not np.isfinite(static_result["w_mid"]).all():
        raise NumericalError("the static crossing (the impact factor's reference) is "
                             "non-finite; the parameters are outside what the model can "
                             "represent")
