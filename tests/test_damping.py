"""The beam's damping models against physics: Kelvin-Voigt (the paper's, unchanged), a
constant modal ratio, Rayleigh damping; their validation, the command line and the summary.

Frequencies and damping ratios are typed here from the closed forms
``ω_i² = (EI λ⁴ − P λ²) / ρA`` (``λ = iπ/L``) and ``ζ = δ / sqrt(4π² + δ²)`` (``δ`` the
logarithmic decrement of a free decay), not read back from the code under test.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from test_solver import FreeBeam  # the unloaded beam of the energy tests

from vbi import Scenario, SolverOptions, VbiInputError, load_case
from vbi.errors import ParameterError
from vbi.model import galerkin as gal
from vbi.model.galerkin import BeamConstants, galerkin_system
from vbi.model.options import parse_values
from vbi.solve.newmark import newmark
from vbi.solve.solver import build_problem, simulate
from vbi.studies.paper import impact_sweep, modal_damping_ratios, until_clear
from vbi.studies.sweep import sweep

TABLE2 = load_case("table2")
#: the Table 2 beam with a stronger prestress, so that ω_i differs clearly from ω_i0
BEAM = TABLE2.beam.replace(P_ratio=0.5)
ZETA = 0.05


def omega(beam, i):
    """Prestressed circular frequency of mode ``i``, rad/s (closed form)."""
    lam = np.asarray(i, dtype=float) * math.pi / beam.L
    return np.sqrt((beam.EI * lam**4 - beam.P * lam**2) / beam.rhoA)


def constants(damping="kelvin-voigt", beam=BEAM, **kw):
    return BeamConstants.from_beam(beam, damping=damping, **kw)


def ratios(sys_):
    """Linear modal damping ratios C_ii / (2 ω_i), ω_i from the closed form."""
    return np.diag(sys_.damping) / (2.0 * omega(sys_.beam, np.arange(1, sys_.n_modes + 1)))


def free_decay_ratio(beam, mode, n=4, periods=8, steps_per_period=400):
    """Damping ratio of mode ``mode`` measured from the logarithmic decrement of the free
    vibration of the linear beam released from a displacement in that mode alone."""
    sys_ = galerkin_system("linear", n, beam)
    T = 2 * math.pi / float(omega(beam, mode))
    problem = FreeBeam(sys_, V=1.0, t0=0.0, t_end=periods * T, dt=T / steps_per_period)
    problem.q0 = np.zeros(n)
    problem.q0[mode - 1] = 1e-3
    _, X, *_ = newmark(problem, SolverOptions(n_modes=n))
    others = np.delete(X, mode - 1, axis=1)
    assert not others.any()  # proportional damping: the modes stay uncoupled
    q = X[:, mode - 1]
    k = np.nonzero((q[1:-1] > q[:-2]) & (q[1:-1] >= q[2:]))[0] + 1
    y0, y1, y2 = q[k - 1], q[k], q[k + 1]
    peaks = y1 - (y0 - y2) ** 2 / (8.0 * (y0 - 2.0 * y1 + y2))  # parabola through 3 points
    assert len(peaks) >= periods - 1
    delta = math.log(peaks[0] / peaks[-1]) / (len(peaks) - 1)
    return delta / math.sqrt(4 * math.pi**2 + delta**2)


# ---------------------------------------------------------------------- modal
@pytest.mark.parametrize("model", ["linear", "local", "integrated"])
def test_modal_damping_matrix_is_diagonal_2_zeta_omega(model):
    sys_ = galerkin_system(model, 5, constants("modal", damping_ratio=ZETA))
    expected = np.diag(2.0 * ZETA * omega(BEAM, np.arange(1, 6)))
    np.testing.assert_allclose(sys_.damping, expected, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(sys_.damping_ratios, ZETA, rtol=1e-12)


@pytest.mark.parametrize("mode", [1, 3])
def test_modal_free_decay_has_the_damping_ratio(mode):
    zeta = free_decay_ratio(constants("modal", damping_ratio=ZETA), mode)
    assert zeta == pytest.approx(ZETA, abs=1e-3)


def test_modal_damping_does_not_use_eta():
    a = galerkin_system("local", 3, constants("modal", beam=BEAM.replace(eta=0.0),
                                              damping_ratio=ZETA))
    b = galerkin_system("local", 3, constants("modal", beam=BEAM.replace(eta=0.05),
                                              damping_ratio=ZETA))
    np.testing.assert_array_equal(a.damping, b.damping)
    np.testing.assert_array_equal(a.C3, b.C3)


def test_zero_modal_ratio_is_an_undamped_beam():
    sys_ = galerkin_system("local", 3, constants("modal", damping_ratio=0.0))
    assert not sys_.damping.any() and not sys_.C3.any() and sys_.K3.any()


# ---------------------------------------------------------------------- Rayleigh
def test_rayleigh_ratio_is_exact_at_the_fitted_modes_below_between_above_outside():
    sys_ = galerkin_system("linear", 6, constants("rayleigh", damping_ratio=ZETA,
                                                  rayleigh_modes=(2, 4)))
    r = ratios(sys_)
    assert r[1] == pytest.approx(ZETA, rel=1e-12) and r[3] == pytest.approx(ZETA, rel=1e-12)
    assert r[2] < ZETA  # between the fitted modes
    assert r[0] > ZETA and r[4] > ZETA and r[5] > ZETA  # outside
    assert r[5] > r[4] > r[3]  # the stiffness-proportional branch grows like ω
    # and it is C = a M + b K with the textbook coefficients
    wi, wj = omega(BEAM, 2), omega(BEAM, 4)
    a, b = 2 * ZETA * wi * wj / (wi + wj), 2 * ZETA / (wi + wj)
    np.testing.assert_allclose(sys_.damping, a * np.eye(6) + b * sys_.stiffness, rtol=1e-12)
    assert not (sys_.damping - np.diag(np.diag(sys_.damping))).any()


def test_rayleigh_default_modes_are_1_and_2():
    sys_ = galerkin_system("linear", 4, constants("rayleigh", damping_ratio=ZETA))
    r = ratios(sys_)
    np.testing.assert_allclose(r[:2], ZETA, rtol=1e-12)
    assert r[3] > r[2] > ZETA
    assert sys_.beam.rayleigh_modes == (1, 2)


def test_rayleigh_fit_uses_the_beam_frequencies_when_fewer_modes_are_kept():
    """One mode kept, fitted at modes 1 and 3: the fit uses ω_3 of the beam, so mode 1
    has the ratio ζ, with the same coefficient as in a system that keeps mode 3."""
    beam = constants("rayleigh", damping_ratio=ZETA, rayleigh_modes=(3, 1))
    one = galerkin_system("linear", 1, beam)
    six = galerkin_system("linear", 6, beam)
    assert ratios(one)[0] == pytest.approx(ZETA, rel=1e-12)
    assert ratios(six)[2] == pytest.approx(ZETA, rel=1e-12)
    assert one.damping[0, 0] == pytest.approx(six.damping[0, 0], rel=1e-14)
    assert beam.rayleigh_modes == (1, 3)


def test_rayleigh_free_decay_of_modes_1_and_3():
    beam = constants("rayleigh", damping_ratio=ZETA)
    assert free_decay_ratio(beam, 1) == pytest.approx(ZETA, abs=1e-3)
    w1, w2, w3 = omega(BEAM, 1), omega(BEAM, 2), omega(BEAM, 3)
    a, b = 2 * ZETA * w1 * w2 / (w1 + w2), 2 * ZETA / (w1 + w2)
    zeta3 = a / (2 * w3) + b * w3 / 2  # on the Rayleigh curve, above ζ
    assert zeta3 > 1.5 * ZETA
    assert free_decay_ratio(beam, 3) == pytest.approx(zeta3, abs=1e-3)


# ---------------------------------------------------------------------- Kelvin-Voigt
def _old_arrays(model, n, beam):
    """The arrays as ``_build`` made them before the damping option: every linear and
    cubic term evaluated from the derivation with the beam's own eta."""
    f = gal._lambdified(model)
    p = (beam.L, beam.rhoA, beam.EI, beam.EA, beam.eta, beam.P, beam.c_d)
    I2, J2 = gal._grid(n, 2)
    I4, J4, K4, L4 = gal._grid(n, 4)
    two = {k: gal._full(f[k](I2, J2, *p), (n, n)) for k in ("mass", "damping", "stiffness")}
    four = {k: gal._full(f[k](I4, J4, K4, L4, *p), (n,) * 4) for k in ("K3", "C3")}
    return {**two, **four}


@pytest.mark.parametrize("model", ["linear", "local", "integrated"])
def test_kelvin_voigt_arrays_are_those_of_before(model):
    old_way = BeamConstants(L=BEAM.L, rhoA=BEAM.rhoA, EI=BEAM.EI, EA=BEAM.EA, eta=BEAM.eta,
                            P=BEAM.P)
    explicit = constants("kelvin-voigt")
    assert explicit == old_way and hash(explicit) == hash(old_way)
    expected = _old_arrays(model, 4, old_way)
    new = galerkin_system(model, 4, explicit)
    for name, array in expected.items():
        np.testing.assert_array_equal(getattr(new, name), array, err_msg=name)
    # the solver's default beam is this one
    case = TABLE2.replace(P_ratio=BEAM.P_ratio)
    assert build_problem(case, Scenario(model=model), SolverOptions(n_modes=4)).beam is new


def test_kelvin_voigt_ratio_is_eta_omega0_squared_over_2_omega():
    sys_ = galerkin_system("linear", 4, constants("kelvin-voigt"))
    i = np.arange(1, 5)
    omega0_sq = BEAM.EI * (i * math.pi / BEAM.L) ** 4 / BEAM.rhoA
    np.testing.assert_allclose(ratios(sys_), BEAM.eta * omega0_sq / (2 * omega(BEAM, i)),
                               rtol=1e-12)
    np.testing.assert_allclose(ratios(sys_), modal_damping_ratios(BEAM.eta, TABLE2.replace(
        P_ratio=0.5), modes=4), rtol=1e-12)
    # the local model's cubic damping is 2 η K3 (docs/MODEL.md section 2)
    local = galerkin_system("local", 3, constants("kelvin-voigt"))
    np.testing.assert_allclose(local.C3, 2 * BEAM.eta * local.K3, rtol=1e-12)


# ---------------------------------------------------------------------- cubic terms
@pytest.mark.parametrize("model", ["local", "integrated"])
@pytest.mark.parametrize("damping", ["modal", "rayleigh"])
def test_modal_models_drop_the_cubic_damping_and_keep_the_cubic_stiffness(model, damping):
    kv = galerkin_system(model, 3, constants("kelvin-voigt"))
    other = galerkin_system(model, 3, constants(damping, damping_ratio=ZETA))
    assert kv.C3.any() and not other.C3.any()
    np.testing.assert_array_equal(other.K3, kv.K3)
    np.testing.assert_array_equal(other.stiffness, kv.stiffness)
    np.testing.assert_array_equal(other.mass, kv.mass)


def test_beam_constants_stay_hashable_cache_keys():
    a = constants("rayleigh", damping_ratio="0.05", rayleigh_modes=[2, 1])
    b = constants("rayleigh", damping_ratio=0.05, rayleigh_modes=(1, 2))
    assert a == b and hash(a) == hash(b)
    assert galerkin_system("local", 3, a) is galerkin_system("local", 3, b)


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(("kwargs", "needles"), [
    ({"damping": "viscous"}, ["'damping'", "'viscous'", "kelvin-voigt", "modal", "rayleigh"]),
    ({"damping": "modal"}, ["'damping_ratio'", "None", "[0, 1)"]),
    ({"damping": "rayleigh"}, ["'damping_ratio'", "[0, 1)"]),
    ({"damping_ratio": 0.05}, ["'damping_ratio'", "0.05", "kelvin-voigt"]),
    ({"damping": "modal", "damping_ratio": 1.0}, ["'damping_ratio'", "1.0", "[0, 1)"]),
    ({"damping": "modal", "damping_ratio": -0.01}, ["'damping_ratio'", "-0.01", "[0, 1)"]),
    ({"damping": "modal", "damping_ratio": float("nan")}, ["'damping_ratio'", "nan",
                                                           "[0, 1)"]),
    ({"damping": "modal", "damping_ratio": "much"}, ["'damping_ratio'", "much", "[0, 1)"]),
    ({"damping": "modal", "damping_ratio": True}, ["'damping_ratio'", "True"]),
    ({"damping": "rayleigh", "damping_ratio": 0.02, "rayleigh_modes": (2, 2)},
     ["'rayleigh_modes'", "(2, 2)", "distinct"]),
    ({"damping": "rayleigh", "damping_ratio": 0.02, "rayleigh_modes": (0, 2)},
     ["'rayleigh_modes'", ">= 1"]),
    ({"damping": "rayleigh", "damping_ratio": 0.02, "rayleigh_modes": (1, 2, 3)},
     ["'rayleigh_modes'", "two"]),
    ({"damping": "rayleigh", "damping_ratio": 0.02, "rayleigh_modes": (1, 2.5)},
     ["'rayleigh_modes'", "integers"]),
    ({"damping": "modal", "damping_ratio": 0.02, "rayleigh_modes": (1, 3)},
     ["'rayleigh_modes'", "modal"]),
])
def test_options_refuse_bad_damping_with_a_clear_message(kwargs, needles):
    for make in (Scenario, lambda **kw: constants(**kw)):
        with pytest.raises(ParameterError) as info:
            make(**kwargs)
        for needle in needles:
            assert needle in str(info.value), (needle, str(info.value))


def test_options_accept_and_normalise_the_damping():
    o = Scenario(damping="rayleigh", damping_ratio="0.03", rayleigh_modes=("3", 1))
    assert (o.damping, o.damping_ratio, o.rayleigh_modes) == ("rayleigh", 0.03, (1, 3))
    o = Scenario()
    assert (o.damping, o.damping_ratio, o.rayleigh_modes) == ("kelvin-voigt", None, None)
    assert Scenario.coerce({"damping": "modal", "damping_ratio": 0}).damping_ratio == 0.0


def test_the_extra_modal_zeta_is_refused_with_another_damping_model():
    with pytest.raises(ParameterError, match="'zeta'"):
        constants("modal", damping_ratio=ZETA, zeta=0.02)


@pytest.mark.parametrize("case", ["moving-mass", "moving-oscillator"])
def test_validation_cases_keep_their_own_damping(case):
    with pytest.raises(VbiInputError, match=f"{case}.*own beam damping"):
        simulate(case, damping="modal", damping_ratio=ZETA)
    with pytest.raises(VbiInputError, match="own beam damping"):
        sweep(case, {"damping_ratio": [0.01, 0.02]}, Scenario(damping="modal",
                                                              damping_ratio=0.0),
              progress=False)


# ---------------------------------------------------------------------- results
def test_summary_records_the_damping_model_next_to_n_modes():
    s = simulate("table2", road="none", t_end=0.5).summary()
    assert (s["damping"], s["damping_ratio"]) == ("kelvin-voigt", None)
    keys = list(s)
    assert keys[keys.index("n_modes") + 1:keys.index("n_modes") + 3] == ["damping",
                                                                        "damping_ratio"]
    s = simulate("table2", road="none", t_end=0.5, damping="rayleigh",
                 damping_ratio=0.03).summary()
    assert (s["damping"], s["damping_ratio"]) == ("rayleigh", 0.03)


def test_simulation_uses_the_chosen_damping():
    """A moving force on the linear beam: a 20 % modal ratio in every mode damps the
    free vibration after the crossing far more than Kelvin-Voigt with eta = 0."""
    case = load_case("moving-force").replace(eta=0.0)
    kw = {"model": "linear", "t_end": 2.0 * case.beam.L / case.V, "static": False}
    free = simulate(case, **kw)
    damped = simulate(case, damping="modal", damping_ratio=0.2, **kw)
    after = free.t > case.beam.L / case.V
    assert np.abs(damped.midspan[after]).max() < 0.5 * np.abs(free.midspan[after]).max()
    assert damped.beam.damping_ratios == pytest.approx(0.2, rel=1e-12)


def test_sweeps_and_studies_vary_the_damping():
    assert parse_values("damping", "modal, rayleigh") == ["modal", "rayleigh"]
    rows = sweep("moving-force", {"damping_ratio": [0.0, 0.1], "damping": ["modal",
                                                                           "rayleigh"]},
                 Scenario(damping="modal", damping_ratio=0.0), SolverOptions(t_end=0.5),
                 progress=False)
    assert [(r["damping"], r["damping_ratio"]) for r in rows] == [
        ("modal", 0.0), ("rayleigh", 0.0), ("modal", 0.1), ("rayleigh", 0.1)]
    ip = impact_sweep("L", [20.0], models=("local",), progress=False, damping="modal",
                      damping_ratio=ZETA)
    direct = simulate("table2", model="local", damping="modal", damping_ratio=ZETA,
                      t_end=until_clear(TABLE2)).impact_factor
    assert ip["local"][0] == pytest.approx(direct, rel=1e-12)
    kv = impact_sweep("L", [20.0], models=("local",), progress=False)
    assert ip["local"][0] != kv["local"][0]
    # the ratio itself swept (no base ratio needed): one finite impact factor per ratio
    by_ratio = impact_sweep("damping_ratio", [0.01, 0.1], models=("local",),
                            progress=False, damping="rayleigh")
    assert np.all(np.isfinite(by_ratio["local"])) and len(set(by_ratio["local"])) == 2


# ---------------------------------------------------------------------- command line
def run(*args):
    return subprocess.run([sys.executable, "-m", "vbi", *args], capture_output=True,
                          text=True, timeout=300)


def test_cli_simulates_with_modal_damping():
    out = run("simulate", "table2", "--damping", "modal", "--zeta", "0.05", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["damping"] == "modal" and summary["damping_ratio"] == 0.05
    out = run("simulate", "moving-force", "--damping", "rayleigh", "--zeta", "0.02",
              "--rayleigh-modes", "1,3", "--t-end", "0.2", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["damping"] == "rayleigh"


@pytest.mark.parametrize(("args", "needle"), [
    (["--damping", "modal"], "--damping modal needs --zeta Z"),
    (["--zeta", "0.05"], "--zeta 0.05 needs --damping modal or --damping rayleigh"),
    (["--damping", "modal", "--zeta", "1.5"], "--zeta 1.5 is not allowed"),
    (["--damping", "modal", "--zeta", "nan"], "--zeta nan is not allowed"),
    (["--damping", "viscous"], "--damping"),
    (["--damping", "rayleigh", "--zeta", "0.02", "--rayleigh-modes", "1"],
     "--rayleigh-modes 1 is not allowed"),
])
def test_cli_bad_damping_exits_2_with_one_line(args, needle):
    out = run("simulate", "table2", *args)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert needle in lines[0] and "Traceback" not in out.stderr


def test_cli_sweeps_the_damping_ratio_without_a_base_zeta():
    out = run("sweep", "moving-force", "--damping", "modal", "--param", "damping_ratio",
              "--values", "0,0.1", "--t-end", "0.3", "--json")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert [(r["damping"], r["damping_ratio"]) for r in rows] == [("modal", 0.0),
                                                                  ("modal", 0.1)]
    assert rows[1]["w_mid_peak"] < rows[0]["w_mid_peak"]  # damping lowers the response


def test_cli_refuses_damping_for_a_validation_case():
    out = run("simulate", "moving-oscillator", "--damping", "modal", "--zeta", "0.05")
    assert out.returncode == 2
    assert "--set zeta" in out.stderr and len(out.stderr.strip().splitlines()) == 1
