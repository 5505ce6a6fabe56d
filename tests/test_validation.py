"""Bad input gets a clear error naming the parameter, its value and what is allowed."""

import math

import pytest

from vbi import ParameterError, Scenario, SolverOptions, VbiInputError, load_case
from vbi.model.cases import CASE_TYPES, parse_assignments
from vbi.model.options import SCENARIO_FIELDS, parse_values
from vbi.model.params import Table2Case


def _leaves(rule):
    for case, cls in CASE_TYPES.items():
        for name, f in cls.leaf_fields().items():
            if f.metadata["rule"] == rule:
                yield case, name


POSITIVE = list(_leaves("positive"))
NONNEGATIVE = list(_leaves("nonnegative"))


def test_every_mass_stiffness_and_length_is_a_positive_parameter():
    positive = {name for _, name in POSITIVE}
    for name in ["L", "E", "A", "I", "rhoA", "m1", "I1", "e1", "e2", "m2", "m3",
                 "k1", "k2", "k3", "k4", "EI_per_rhoA", "EI", "k", "V", "F"]:
        assert name in positive, name
    damping = {name for _, name in NONNEGATIVE}
    for name in ["eta", "c1", "c2", "c3", "c4", "Cd", "c", "zeta_v"]:
        assert name in damping, name


@pytest.mark.parametrize(("case", "name"), POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -5.0])
def test_positive_parameters_reject_zero_and_negative(case, name, bad):
    with pytest.raises(ParameterError) as err:
        load_case(case, **{name: bad})
    assert err.value.name == name
    assert f"'{name}'" in str(err.value) and "> 0" in str(err.value)


@pytest.mark.parametrize(("case", "name"), NONNEGATIVE)
def test_damping_and_other_nonnegative_parameters_reject_negative_accept_zero(case, name):
    with pytest.raises(ParameterError) as err:
        load_case(case, **{name: -1e-3})
    assert err.value.name == name and ">= 0" in str(err.value)
    assert load_case(case, **{name: 0.0}).values()[name] == 0.0


@pytest.mark.parametrize("bad", ["abc", "", "1,5", None, True, [1.0]])
def test_non_numbers_are_rejected(bad):
    with pytest.raises(ParameterError, match="'V'"):
        load_case("table2", V=bad)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "nan", "inf"])
def test_nan_and_inf_are_rejected(bad):
    with pytest.raises(ParameterError, match="finite"):
        load_case("table2", k1=bad)


def test_unknown_parameter_name_lists_the_allowed_ones():
    with pytest.raises(VbiInputError, match=r"unknown parameter 'mass'.*allowed names: L, E"):
        load_case("table2", mass=3.0)
    with pytest.raises(VbiInputError, match="unknown parameter 'F'"):
        load_case("table2").replace(F=1.0)


def test_missing_parameter_is_named():
    values = dict(load_case("table2").values())
    del values["k3"]
    with pytest.raises(VbiInputError, match="missing parameter.*k3"):
        Table2Case.from_values(values)


def test_unknown_case_name():
    with pytest.raises(VbiInputError, match="unknown case 'table3'.*table2"):
        load_case("table3")


@pytest.mark.parametrize("case", ["table2", "moving-force"])
@pytest.mark.parametrize("ratio", [1.0, 1.5])
def test_prestress_at_or_above_buckling_is_rejected(case, ratio):
    with pytest.raises(ParameterError, match="buckl") as err:
        load_case(case, P_ratio=ratio)
    assert err.value.name == "P_ratio"


def test_tension_and_subcritical_compression_are_accepted():
    assert load_case("table2", P_ratio=0.99).beam.P_ratio == 0.99
    assert load_case("table2", P_ratio=-0.5).beam.P < 0  # tension


def test_wheelbase_longer_than_the_span_is_rejected():
    with pytest.raises(ParameterError, match="shorter than the span L = 20 m") as err:
        load_case("table2", e1=10.0, e2=10.5)
    assert err.value.name == "e1+e2"
    with pytest.raises(ParameterError, match="span"):
        load_case("table2", L=4.0)
    assert load_case("table2", L=12.0).beam.L == 12.0  # Fig. 10's shortest span


@pytest.mark.parametrize("zeta", [1.0, -0.01, 2.0])
def test_modal_damping_ratio_must_be_below_critical(zeta):
    with pytest.raises(ParameterError, match="'zeta'"):
        load_case("moving-oscillator", zeta=zeta)


def test_oscillator_unsprung_mass_may_be_zero_but_not_negative():
    assert load_case("moving-oscillator", m1=0).absolute()["m1"] == 0.0
    assert load_case("moving-oscillator", unsprung_ratio=0).absolute()["m1"] == 0.0
    with pytest.raises(ParameterError, match="'m1'"):
        load_case("moving-oscillator", m1=-1)


# ------------------------------------------------------------------ solver options
@pytest.mark.parametrize("dt", [0, -1e-3, "0", math.nan])
def test_time_step_must_be_positive(dt):
    with pytest.raises(ParameterError, match="'dt'"):
        SolverOptions(dt=dt)


def test_time_step_longer_than_the_run_is_rejected():
    with pytest.raises(ParameterError, match="smaller than t_end"):
        SolverOptions(dt=1.0, t_end=0.5)
    with pytest.raises(ParameterError, match="'t_end'"):
        SolverOptions(t_end="soon")


@pytest.mark.parametrize(("field", "value", "match"), [
    ("model", "nonlinear", "unknown model 'nonlinear'; allowed: linear, local, integrated"),
    ("ics", "rest", "unknown initial conditions 'rest'; allowed: zero, static"),
    ("road", "F", "unknown road class 'F'; allowed: none, A, B, C, D, E"),
])
def test_unknown_option_names(field, value, match):
    with pytest.raises(VbiInputError, match=match):
        Scenario(**{field: value})


@pytest.mark.parametrize(("field", "value"), [
    ("n_modes", 0), ("n_modes", 51), ("n_modes", 2.5), ("n_modes", "x"), ("n_modes", True),
    ("seed", -1), ("seed", 1.5), ("newton_tol", 0), ("newton_tol", 1.0),
    ("newton_max_iter", 0), ("unilateral", "yes"),
])
def test_bad_option_values_name_the_option(field, value):
    """Each setting is checked by the class it belongs to (the scenario: seed, unilateral;
    the solver options: the rest), naming it."""
    kind = Scenario if field in SCENARIO_FIELDS else SolverOptions
    with pytest.raises(ParameterError) as err:
        kind(**{field: value})
    assert err.value.name == field


def test_option_strings_from_the_command_line_are_converted():
    opts = SolverOptions(n_modes="5", dt="1e-3", t_end="3")
    assert (opts.n_modes, Scenario(seed="7").seed, opts.dt, opts.t_end) == (5, 7, 1e-3, 3.0)


def test_set_assignments_and_sweep_values_parse():
    assert parse_assignments(["V=25", " m1 = 3e3"]) == {"V": "25", "m1": " 3e3"}
    with pytest.raises(VbiInputError, match="NAME=VALUE"):
        parse_assignments(["V25"])
    assert parse_values("V", "5:85:10") == [5, 15, 25, 35, 45, 55, 65, 75, 85]
    assert parse_values("V", "0.1:0.4:0.1") == pytest.approx([0.1, 0.2, 0.3, 0.4])
    assert parse_values("V", "5, 15") == [5.0, 15.0]
    for bad in ["5:85", "85:5:1", "5:85:0", "", "a,b"]:
        with pytest.raises(VbiInputError):
            parse_values("V", bad)


def test_settings_split_into_the_scenario_and_the_solver_options():
    """What is simulated is the run's Scenario, how it is integrated its SolverOptions:
    each keyword goes to the one that has it, a keyword neither has is refused naming
    both lists, and the integrator's options carry nothing of the scenario."""
    from vbi.solve.solver import simulate

    r = simulate("table2", model="linear", road="none", dt=2e-3, t_end=0.2, static=False)
    assert (r.scenario.model, r.scenario.road, r.options.dt, r.options.t_end) == (
        "linear", "none", 2e-3, 0.2)
    assert not hasattr(r.options, "model") and not hasattr(r.scenario, "dt")
    with pytest.raises(VbiInputError, match="unknown setting 'dtt'.*scenario.*solver options"):
        simulate("table2", dtt=1e-3)
