"""The case files carry the paper's numbers, and the parameter objects derive the right
physical quantities from them.

The literal tables below are typed from docs/MODEL.md section 7 / the paper's Table 1-2,
independently of data/cases/*.toml, so a typo in either place fails a test.
"""

import math

import pytest

import vbi
from vbi import G, load_case, roughness_classes

# docs/MODEL.md section 7, "Table 2 (main system)"
TABLE2 = {
    "L": 20.0, "E": 35e9, "A": 0.36, "I": 0.0192, "rhoA": 1500.0, "eta": 0.02,
    "P_ratio": 0.2,
    "m1": 17735.0, "I1": 1.47e5, "e1": 2.05, "e2": 2.22, "m2": 1000.0, "m3": 1500.0,
    "k1": 2.47e6, "k2": 3.74e6, "k3": 4.23e6, "k4": 4.60e6,
    "c1": 4.00e4, "c2": 4.30e3, "c3": 3.00e4, "c4": 3.90e3,
    "V": 15.0, "Sn0": 64e-6,
}
# docs/MODEL.md section 7, Example 1
MOVING_MASS = {"L": 6.0, "EI_per_rhoA": 275.4408, "mass_ratio": 0.2, "V": 6.0, "Cd": 0.0}
# docs/MODEL.md section 7, Example 2 (the reading of docs/MODEL.md section 7 of the groups)
OSCILLATOR_GROUPS = {"mu": 0.3, "alpha": 0.5, "unsprung_ratio": 0.25, "kappa": 0.5,
                     "zeta_v": 0.125, "zeta": 0.02}
# docs/MODEL.md section 4 / paper Table 1
TABLE1 = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6, "E": 4096e-6}


def test_list_cases_names_the_four_cases():
    names = [name for name, _ in vbi.list_cases()]
    assert names == ["table2", "moving-force", "moving-mass", "moving-oscillator"]
    assert all(description for _, description in vbi.list_cases())


def test_table2_file_matches_spec_exactly():
    assert load_case("table2").values() == pytest.approx(TABLE2, rel=1e-15, abs=0)
    assert set(load_case("table2").values()) == set(TABLE2)


def test_table2_wheelbase_is_the_papers_4_27_m():
    assert load_case("table2").vehicle.wheelbase == pytest.approx(4.27, rel=1e-12)


def test_moving_force_uses_table2_beam_and_total_vehicle_weight():
    case = load_case("moving-force")
    beam_names = ["L", "E", "A", "I", "rhoA", "eta", "P_ratio"]
    assert {n: case.values()[n] for n in beam_names} == {n: TABLE2[n] for n in beam_names}
    total_mass = TABLE2["m1"] + TABLE2["m2"] + TABLE2["m3"]
    assert case.F == pytest.approx(total_mass * G, rel=1e-12)
    assert case.V == TABLE2["V"]


def test_moving_mass_file_matches_spec():
    assert load_case("moving-mass").values() == pytest.approx(MOVING_MASS, rel=1e-15)


def test_oscillator_groups_match_spec_and_absolute_values_are_unset():
    values = load_case("moving-oscillator").values()
    assert {k: values[k] for k in OSCILLATOR_GROUPS} == pytest.approx(OSCILLATOR_GROUPS)
    assert all(values[k] is None for k in ("m1", "m2", "k", "c", "V"))


def test_oscillator_derived_values_reproduce_the_groups():
    """The absolute values are a consistent reading: recomputing every group from them
    gives back the groups, and the individual definitions hold."""
    case = load_case("moving-oscillator")
    a = case.absolute()
    omega1 = math.pi**2 * math.sqrt(case.EI / (case.rhoA * case.L**4))
    omega_v = math.sqrt(a["k"] / a["m2"])
    assert (a["m1"] + a["m2"]) / (case.rhoA * case.L) == pytest.approx(0.3, rel=1e-12)
    assert a["m1"] / a["m2"] == pytest.approx(0.25, rel=1e-12)
    assert omega_v / omega1 == pytest.approx(0.5, rel=1e-12)
    assert a["c"] / (2 * a["m2"] * omega_v) == pytest.approx(0.125, rel=1e-12)
    assert math.pi * a["V"] / (omega1 * case.L) == pytest.approx(0.5, rel=1e-12)
    assert case.effective_groups() == pytest.approx(OSCILLATOR_GROUPS, rel=1e-12)


def test_oscillator_file_documents_the_derived_values():
    """The [derived] table printed for readers agrees with what the loader derives."""
    documented = {e.name: e.value for e in vbi.case_entries("moving-oscillator",
                                                              include_derived=True)
                  if e.table == "derived"}
    assert documented == pytest.approx(load_case("moving-oscillator").derived(), rel=1e-5)


def test_oscillator_absolute_override_wins_and_changes_effective_groups():
    case = load_case("moving-oscillator", m1=0)
    assert case.absolute()["m1"] == 0.0
    assert case.effective_groups()["unsprung_ratio"] == 0.0
    assert case.effective_groups()["mu"] == pytest.approx(0.3 / 1.25)
    fast = load_case("moving-oscillator", V=2 * case.derived()["V"])
    assert fast.effective_groups()["alpha"] == pytest.approx(1.0)


def test_oscillator_is_dimensionless_in_the_reference_beam():
    """Two reference beams with the same groups give the same groups back and the same
    D_st / L scaling law (D_st = mu rhoA L g L^3 / (48 EI))."""
    a = load_case("moving-oscillator")
    b = load_case("moving-oscillator", L=7.0, EI=3.0e6, rhoA=250.0)
    assert a.effective_groups() == pytest.approx(b.effective_groups(), rel=1e-12)
    for case in (a, b):
        expected = 0.3 * case.rhoA * case.L * G * case.L**3 / (48 * case.EI)
        assert case.D_st == pytest.approx(expected, rel=1e-12)


def test_roughness_classes_are_table1_and_grow_by_four_per_class():
    classes = roughness_classes()
    assert classes == pytest.approx(TABLE1, rel=1e-15)
    values = list(classes.values())
    # ISO 8608: consecutive classes differ by a factor 4 in displacement PSD
    assert [b / a for a, b in zip(values, values[1:], strict=False)] == pytest.approx([4.0] * 4)
    assert load_case("table2").Sn0 == classes["B"]


def test_beam_derived_quantities():
    beam = load_case("table2").beam
    EI = 35e9 * 0.0192
    assert beam.EI == pytest.approx(6.72e8, rel=1e-14)
    assert beam.EA == pytest.approx(35e9 * 0.36, rel=1e-14)
    assert beam.P_cr == pytest.approx(math.pi**2 * EI / 20.0**2, rel=1e-14)
    assert beam.P == pytest.approx(0.2 * beam.P_cr, rel=1e-14)
    # compression softens every mode by the same Euler factor: omega_1^2 = omega_10^2 (1 - P/P_cr)
    omega10 = (math.pi / 20.0) ** 2 * math.sqrt(EI / 1500.0)
    assert beam.omega(1) == pytest.approx(omega10 * math.sqrt(0.8), rel=1e-13)
    # higher modes: factor (1 - P/(i^2 P_cr))
    omega30 = (3 * math.pi / 20.0) ** 2 * math.sqrt(EI / 1500.0)
    assert beam.omega(3) == pytest.approx(omega30 * math.sqrt(1 - 0.2 / 9), rel=1e-13)
    assert beam.radius_of_gyration == pytest.approx(math.sqrt(0.0192 / 0.36))


def test_static_axle_loads_balance_the_vehicle_weight_and_moment():
    car = load_case("table2").vehicle
    F1s, F2s = car.static_axle_loads
    assert F1s + F2s == pytest.approx(car.total_mass * G, rel=1e-14)
    # body load shared by the lever rule: moments about the centre of mass cancel
    assert (F1s - car.m2 * G) * car.e1 == pytest.approx((F2s - car.m3 * G) * car.e2, rel=1e-14)


def test_overrides_return_new_validated_objects_without_touching_the_original():
    base = load_case("table2")
    fast = base.replace(V=25)
    assert fast.V == 25.0 and base.V == 15.0
    assert load_case("table2", V="25").V == 25.0  # numeric strings, as from --set
    assert fast.beam == base.beam


def test_parameter_names_are_unique_and_carry_units():
    for name, cls in vbi.model.cases.CASE_TYPES.items():
        leaves = cls.leaf_fields()  # raises on a duplicated name
        assert all(f.metadata["unit"] for f in leaves.values()), name
        assert set(cls.required_names()) == {e.name for e in vbi.case_entries(name)}
