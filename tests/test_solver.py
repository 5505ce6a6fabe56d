"""The solver against physics: Frýba's analytical moving force, energy, convergence,
identities between formulations, dimensionless invariance, hardening, bad input."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from vbi import G, Scenario, SolverOptions, VbiInputError, load_case
from vbi.errors import ConvergenceError, VbiWarning
from vbi.model.galerkin import BeamConstants, galerkin_system
from vbi.solve.newmark import BETA, GAMMA, newmark
from vbi.solve.problems import LoadProblem, MovingForceProblem
from vbi.solve.solver import simulate
from vbi.solve.static import static_crossing

TABLE2 = load_case("table2")


# ------------------------------------------------------------------ Frýba's solution
def fryba_midspan(beam, F, V, t, n, c_modal):
    """Midspan deflection of a simply supported beam under a constant downward force F at
    x = Vt, as the modal series of Frýba (1972): for each mode
    q̈ + c q̇ + ω² q = −F a sin(Ω t), a = sqrt(2/(ρA L)), Ω = iπV/L, q(0) = q̇(0) = 0,
    solved in closed form (particular + homogeneous parts; valid for under- and
    overdamped modes and at resonance when c > 0). Typed independently of vbi."""
    L, rhoA, EI, P = beam.L, beam.rhoA, beam.EI, beam.P
    a = math.sqrt(2.0 / (rhoA * L))
    w = np.zeros_like(t)
    for i in range(1, n + 1):
        lam = i * math.pi / L
        om2 = (EI * lam**4 - P * lam**2) / rhoA
        c = c_modal(i)
        Om = i * math.pi * V / L
        P0 = -F * a
        if c == 0 and abs(om2 - Om**2) < 1e-12 * om2:  # undamped resonance
            om = math.sqrt(om2)
            q = P0 / (2 * om2) * (np.sin(om * t) - om * t * np.cos(om * t))
        else:
            D = (om2 - Om**2) ** 2 + (c * Om) ** 2
            A, B = P0 * (om2 - Om**2) / D, -P0 * c * Om / D
            s1, s2 = np.roots([1.0, c, om2]).astype(complex)
            # homogeneous part C1 e^{s1 t} + C2 e^{s2 t} with q(0) = -B, q'(0) = -A Om
            C1, C2 = np.linalg.solve(np.array([[1, 1], [s1, s2]], dtype=complex),
                                     np.array([-B, -A * Om], dtype=complex))
            q = A * np.sin(Om * t) + B * np.cos(Om * t) + (C1 * np.exp(s1 * t)
                                                              + C2 * np.exp(s2 * t)).real
        w += a * math.sin(i * math.pi / 2) * q
    return w


def _force_run(beam, F, V, n, dt):
    sys_ = galerkin_system("linear", n, beam)
    problem = MovingForceProblem(sys_, V=V, t0=0.0, t_end=beam.L / V, F=F, dt=dt)
    t, X, *_ = newmark(problem, SolverOptions(n_modes=n))
    return t, X[:, :n] @ sys_.phi(beam.L / 2)


UNDAMPED = BeamConstants.from_beam(TABLE2.beam.replace(eta=0.0, P_ratio=0.0))
KELVIN_VOIGT = BeamConstants.from_beam(TABLE2.beam.replace(eta=0.002))
OMEGA1 = UNDAMPED.L and math.pi**2 / UNDAMPED.L**2 * math.sqrt(UNDAMPED.EI / UNDAMPED.rhoA)
V_CRIT = OMEGA1 * UNDAMPED.L / math.pi  # Ω_1 = ω_1: the classical critical speed, 105 m/s


@pytest.mark.parametrize("V", [15.0, 50.0, V_CRIT, 150.0])
@pytest.mark.parametrize("beam", [UNDAMPED, KELVIN_VOIGT], ids=["undamped", "kelvin-voigt"])
def test_moving_force_matches_frybas_series(beam, V):
    n, F = 3, 198505.35
    def c_modal(i):  # Kelvin-Voigt: η ω_i0²
        return beam.eta * beam.EI * (i * math.pi / beam.L) ** 4 / beam.rhoA

    T = beam.L / V
    dt = T / 20000
    t, w = _force_run(beam, F, V, n, dt)
    exact = fryba_midspan(beam, F, V, t, n, c_modal)
    err = np.max(np.abs(w - exact)) / np.max(np.abs(exact))
    assert err < 1e-4, err


def test_newmark_converges_at_second_order_on_frybas_problem():
    beam, n, F, V = UNDAMPED, 3, 1e5, 40.0
    errors = []
    for steps in (500, 1000, 2000):
        t, w = _force_run(beam, F, V, n, beam.L / V / steps)
        exact = fryba_midspan(beam, F, V, t, n, lambda i: 0.0)
        errors.append(np.max(np.abs(w - exact)))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.9) and np.all(rates < 2.1), rates


# --------------------------------------------------------------------------- energy
class FreeBeam(LoadProblem):
    """No load: the beam released from an initial modal displacement."""

    def matrices(self, t):
        n, T = self.n, len(t)
        return (np.broadcast_to(self.beam.mass, (T, n, n)),
                np.broadcast_to(self.beam.damping, (T, n, n)),
                np.broadcast_to(self.beam.stiffness, (T, n, n)), np.zeros((T, n)))

    def initial_state(self, ics):
        X = np.zeros(self.n)
        X[: self.n] = self.q0
        return X, np.zeros(self.n)


def _energy(sys_, X, Xd):
    """Kinetic + bending + prestress (in the modal stiffness) + quartic stretching."""
    kin = 0.5 * np.einsum("ti,ij,tj->t", Xd, sys_.mass, Xd)
    lin = 0.5 * np.einsum("ti,ij,tj->t", X, sys_.stiffness, X)
    quartic = np.array([sys_.quartic_energy(q) for q in X])
    return kin + lin + quartic


def _free_run(model, eta, q0, periods, steps_per_period):
    beam = BeamConstants.from_beam(TABLE2.beam.replace(eta=eta))
    sys_ = galerkin_system(model, 3, beam)
    T1 = 2 * math.pi / sys_.omega[0]
    problem = FreeBeam(sys_, V=1.0, t0=0.0, t_end=periods * T1, dt=T1 / steps_per_period)
    problem.q0 = q0
    t, X, Xd, *_ = newmark(problem, SolverOptions(newton_tol=1e-11))
    return t, _energy(sys_, X, Xd)


# midspan amplitude about 2.5 radii of gyration: strongly nonlinear
Q0 = np.array([0.55 / galerkin_system("linear", 1, TABLE2.beam).phi(10.0)[0] * 1.0, 3e-2, 1e-2])


@pytest.mark.parametrize("model", ["local", "integrated"])
def test_free_nonlinear_beam_conserves_energy(model):
    t, E = _free_run(model, 0.0, Q0, periods=30, steps_per_period=400)
    drift = np.max(np.abs(E - E[0])) / E[0]
    assert drift < 1e-3, drift
    # the stretching energy is not small here: the test is about the nonlinear terms
    sys_ = galerkin_system(model, 3, TABLE2.beam)
    assert sys_.quartic_energy(Q0) > 0.3 * E[0]


@pytest.mark.parametrize("model", ["local", "integrated"])
def test_energy_error_falls_with_the_time_step(model):
    drifts = []
    for steps in (200, 400):
        _, E = _free_run(model, 0.0, Q0, periods=10, steps_per_period=steps)
        drifts.append(np.max(np.abs(E - E[0])) / E[0])
    assert drifts[1] < drifts[0] / 3, drifts


@pytest.mark.parametrize("model", ["linear", "local", "integrated"])
def test_damped_beam_energy_never_increases(model):
    _, E = _free_run(model, 0.001, Q0, periods=10, steps_per_period=200)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.5 * E[0]


def test_vehicle_alone_on_a_rigid_smooth_road_conserves_its_energy():
    """The whole run on the approach (the beam never reached), no damping: kinetic +
    spring + gravity energy is constant (average acceleration is exactly conservative for
    a linear system)."""
    case = TABLE2.replace(c1=0.0, c2=0.0, c3=0.0, c4=0.0)
    r = simulate(case, model="linear", road="none", t_end=0.0, dt=1e-3, approach=2 * 15.0,
                 static=False)
    n = r.n
    car = case.vehicle
    M = np.diag([car.m1, car.I1, car.m2, car.m3])
    v, vd = r.X[:, n:], r.Xd[:, n:]
    x_axle = v[:, 2:]  # tyre compression: road and beam are zero here
    s_r = v[:, 2] - (v[:, 0] - car.e1 * v[:, 1])
    s_f = v[:, 3] - (v[:, 0] + car.e2 * v[:, 1])
    E = (0.5 * np.einsum("ti,ij,tj->t", vd, M, vd) + 0.5 * car.k1 * s_r**2
         + 0.5 * car.k3 * s_f**2 + 0.5 * car.k2 * x_axle[:, 0] ** 2
         + 0.5 * car.k4 * x_axle[:, 1] ** 2
         + G * (car.m1 * v[:, 0] + car.m2 * v[:, 2] + car.m3 * v[:, 3]))
    assert np.all(r.q == 0)
    assert np.max(np.abs(E - E[0])) < 1e-9 * car.total_mass * G * 0.1


# ---------------------------------------------------------------------- convergence
@pytest.mark.parametrize("model", ["linear", "local"])
@pytest.mark.parametrize("road", [None, "none"])  # the case's class B road, and smooth
def test_table2_defaults_are_converged_in_dt(model, road):
    base = simulate("table2", model=model, road=road).summary()
    fine = simulate("table2", model=model, road=road, dt=base["dt"] / 2).summary()
    for key, tol in (("w_mid_peak", 2e-3), ("body_disp_min", 2e-3), ("impact_factor", 1e-2)):
        assert abs(fine[key] - base[key]) <= tol * abs(fine[key]), (key, base[key], fine[key])


def test_table2_modes_converge():
    peaks = [simulate("table2", model="local", n_modes=n).summary()["w_mid_peak"]
             for n in (3, 5, 7)]
    assert abs(peaks[1] - peaks[0]) < 0.01 * peaks[1]  # n = 3 within 1 % of n = 5
    assert abs(peaks[2] - peaks[1]) < abs(peaks[1] - peaks[0]) + 1e-6 * peaks[1]


def test_moving_mass_defaults_are_converged():
    a = simulate("moving-mass").summary()
    b = simulate("moving-mass", dt=a["dt"] / 2).summary()
    assert abs(a["w_contact_peak"] - b["w_contact_peak"]) < 1e-3 * b["w_contact_peak"]


def test_oscillator_defaults_are_converged():
    a = simulate("moving-oscillator").summary()
    b = simulate("moving-oscillator", dt=a["dt"] / 2).summary()
    assert abs(a["dd_mid_peak"] - b["dd_mid_peak"]) < 1e-3 * b["dd_mid_peak"]


# ------------------------------------------------------- identities of formulations
@pytest.mark.parametrize("model", ["linear", "local"])
def test_papers_inertial_contact_force_equals_the_tyre_force(model):
    """Eqs. (19)-(20): F1 = m2(g+ü2) + m1(g+ü1)e2/ℓ − I1θ̈/ℓ equals the tyre force along a
    computed history (class B road)."""
    r = simulate("table2", model=model, road="B", seed=4)
    car = TABLE2.vehicle
    ell = car.wheelbase
    u1dd, thdd = r.vehicle("u1", 2), r.vehicle("theta", 2)
    body = car.m1 * (G + u1dd)
    F1 = car.m2 * (G + r.vehicle("u2", 2)) + body * car.e2 / ell - car.I1 * thdd / ell
    F2 = car.m3 * (G + r.vehicle("u3", 2)) + body * car.e1 / ell + car.I1 * thdd / ell
    scale = car.total_mass * G
    assert np.max(np.abs(F1 - r.contact_force[:, 0])) < 1e-8 * scale
    assert np.max(np.abs(F2 - r.contact_force[:, 1])) < 1e-8 * scale


def test_moving_oscillator_force_equals_papers_eq40():
    """f = (m1 + m2) g + m1 z̈1 + m2 z̈2 (eq. 40) along a computed history."""
    r = simulate("moving-oscillator")
    a = r.case.absolute()
    problem = r.problem
    phi, dphi, ddphi = problem._modes(r.t)
    z1dd = (np.einsum("ti,ti->t", phi, r.Xdd[:, :r.n])
            + 2 * problem.V * np.einsum("ti,ti->t", dphi, r.Xd[:, :r.n])
            + problem.V**2 * np.einsum("ti,ti->t", ddphi, r.X[:, :r.n]))
    f = (a["m1"] + a["m2"]) * G + a["m1"] * z1dd + a["m2"] * r.vehicle("z2", 2)
    np.testing.assert_allclose(r.contact_force[:, 0], f, atol=1e-8 * (a["m1"] + a["m2"]) * G)


def test_zero_mass_oscillator_is_the_sprung_mass():
    """m1 = 0: the beam feels only the spring and damper, f = −k(z2 − z1) − c(ż2 − ż1)."""
    res = simulate(load_case("moving-oscillator", m1=0))
    a = res.case.absolute()
    assert a["m1"] == 0
    wc, on = res.contact_deflection()
    z2 = res.vehicle("z2")
    # while on the beam the force is the spring-damper force; it equals m2 (g + z̈2)
    np.testing.assert_allclose(res.contact_force[:, 0], a["m2"] * (G + res.vehicle("z2", 2)),
                               atol=1e-8 * a["m2"] * G)
    assert np.isfinite(res.summary()["dd_mid_peak"]) and z2.min() < 0


def test_static_ics_keep_a_parked_oscillator_at_rest_before_it_enters():
    """static ICs: the sprung mass sits on its compressed spring; with the beam at rest
    and the oscillator at x = 0, nothing moves until the load enters."""
    r = simulate("moving-oscillator", ics="static", t_end=1e-3, dt=1e-5)
    a = r.case.absolute()
    np.testing.assert_allclose(r.vehicle("z2"), -a["m2"] * G / a["k"], rtol=1e-6)


def test_static_ics_halfcar_starts_in_equilibrium_on_the_approach():
    r = simulate("table2", model="linear", road="none", ics="static", t_end=-0.5,
                 approach=15.0)
    assert np.max(np.abs(r.Xdd[:, r.n:])) < 1e-9
    F1s, F2s = TABLE2.vehicle.static_axle_loads
    np.testing.assert_allclose(r.contact_force[-1], [F1s, F2s], rtol=1e-10)


# ------------------------------------------------------- dimensionless invariance
def test_oscillator_response_is_dimensionless():
    a = simulate("moving-oscillator")
    b = simulate(load_case("moving-oscillator", L=7.0, EI=3.1e6, rhoA=210.0))
    tau_a = a.t * a.problem.V / a.case.L
    tau_b = b.t * b.problem.V / b.case.L
    np.testing.assert_allclose(tau_a, tau_b, rtol=1e-12, atol=1e-12)
    L_a, L_b = a.case.L, b.case.L
    diff_mid = np.max(np.abs(a.dd(L_a / 2) - b.dd(L_b / 2)))
    assert diff_mid < 1e-9 * np.max(np.abs(a.dd(L_a / 2)))


# ------------------------------------------------------------------------ hardening
def test_nonlinear_static_deflection_is_smaller_and_local_is_stiffer():
    """A large static load (10x the vehicle) at midspan: |w_local| < |w_integrated| <
    |w_linear| -- hardening, and the local model is the stiffer one."""
    peaks = {}
    for model in ("linear", "integrated", "local"):
        sys_ = galerkin_system(model, 5, TABLE2.beam)
        problem = MovingForceProblem(sys_, V=1.0, t0=0.0, t_end=20.0, F=2e6)
        peaks[model] = static_crossing(problem, np.array([10.0]))["peak"]
    assert peaks["local"] < peaks["integrated"] < peaks["linear"]
    assert peaks["linear"] > 2 * TABLE2.beam.radius_of_gyration  # really nonlinear


def test_nonlinear_dynamic_peak_is_smaller_than_linear_under_a_heavy_force():
    heavy = load_case("moving-force", F=2e6, V=15.0)
    peaks = {m: simulate(heavy, model=m).summary()["w_mid_peak"]
             for m in ("linear", "integrated", "local")}
    assert peaks["local"] < peaks["integrated"] < peaks["linear"]


def test_static_crossing_of_the_linear_model_is_the_influence_line():
    """One force F moving quasi-statically: midspan deflection with n modes vs the exact
    beam formula with the prestress amplification for one sine term."""
    beam = TABLE2.beam.replace(P_ratio=0.0)
    sys_ = galerkin_system("linear", 15, beam)
    problem = MovingForceProblem(sys_, V=1.0, t0=0.0, t_end=20.0, F=1e5)
    x = np.linspace(0, 20, 41)
    w = static_crossing(problem, x)["w_mid"]
    a = np.minimum(x, 20 - x)  # distance to the nearer support
    exact = -1e5 * a * (3 * 20**2 - 4 * a**2) / (48 * beam.EI)
    # 15 modes: the modal series of a point load converges like n^-3 at midspan
    np.testing.assert_allclose(w, exact, atol=1e-4 * np.abs(exact).max())


# ------------------------------------------------------------------------ contact
def test_unilateral_contact_never_pulls_and_reports_flight():
    r = simulate(load_case("table2", V=30.0), model="linear", road="E", seed=2,
                 unilateral=True, ics="static")
    assert np.all(r.contact_force >= 0.0)
    s = r.summary()
    bilateral = simulate(load_case("table2", V=30.0), model="linear", road="E", seed=2,
                         ics="static").summary()
    assert bilateral["contact_force_min"] < 0  # the same road makes a bilateral tyre pull
    assert s["contact_lost"] and s["t_contact_lost"] is not None


def test_smooth_road_static_ics_keep_contact():
    s = simulate("table2", model="linear", road="none", ics="static").summary()
    assert not s["contact_lost"] and s["contact_force_min"] > 0


# ---------------------------------------------------------------------- bad input
def test_newton_failure_names_step_time_and_residual():
    heavy = load_case("moving-force", F=1e8)  # the largest force in the supported range
    with pytest.raises(ConvergenceError, match=r"time step \d+ \(t = .* s\): relative "
                       r"residual .* reduce the time step"):
        with pytest.warns(VbiWarning, match="first mode"):  # dt is coarse on purpose
            simulate(heavy, model="local", dt=0.05, newton_max_iter=3)


def test_bad_solver_inputs():
    with pytest.raises(VbiInputError, match="approach"):
        simulate("table2", approach=-1.0)
    with pytest.raises(VbiInputError, match="linear validation case"):
        simulate("moving-mass", model="local")
    with pytest.raises(VbiInputError, match="table2 case only"):
        simulate("moving-force", road="B")
    with pytest.raises(VbiInputError, match="unknown vehicle DOF"):
        simulate("moving-force", model="linear").vehicle("u1")


def test_newmark_constants_are_average_acceleration():
    assert (GAMMA, BETA) == (0.5, 0.25)


# ------------------------------------------------------------------- command line
def test_simulate_json_has_the_documented_fields():
    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--model",
                          "linear", "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    for key in ("w_mid_min", "w_mid_max", "w_mid_peak", "t_w_mid_peak", "a_mid_peak",
                "w_contact_peak", "t_w_contact_peak", "body_disp_min", "body_acc_peak",
                "static_peak", "impact_factor", "contact_force_min", "contact_lost",
                "n_modes", "dt", "steps", "newton_iter_max", "wall_s"):
        assert key in data, key
    assert data["w_mid_min"] < 0  # positive up: the beam deflects down
    assert data["impact_factor"] == pytest.approx(
        (data["w_mid_peak"] - data["static_peak"]) / data["static_peak"])


def test_simulate_oscillator_fields_and_csv(tmp_path):
    path = tmp_path / "run.csv"
    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "moving-oscillator",
                          "--set", "kappa=1.0", "--json", "--csv", str(path)],
                         capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["dd_mid_peak"] > 0 and data["dd_contact_peak"] > 0
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# vbi moving-oscillator")
    assert lines[1].split(",")[:2] == ["t_s", "w_mid_m"]
    assert len(lines) == data["steps"] + 3


# --------------------------------------------------------- compiled vs reference loop
def _engine_available(engine):
    from vbi.solve.backends import backend

    try:
        return backend(engine) is not None
    except VbiInputError:
        return False


COMPILED = [pytest.param("c", marks=pytest.mark.skipif(not _engine_available("c"),
                                                       reason="no C compiler here"))]


@pytest.mark.parametrize("engine", COMPILED)
@pytest.mark.parametrize(("case", "model", "road", "unilateral"), [
    ("table2", "local", "B", False), ("table2", "integrated", "none", False),
    ("table2", "linear", "C", False), ("table2", "linear", "C", True),
    ("table2", "local", "E", True), ("moving-mass", "linear", "none", False),
    ("moving-oscillator", "linear", "none", False), ("moving-force", "local", "none", False),
])
def test_compiled_loop_equals_the_numpy_reference(case, model, road, unilateral, engine):
    """The C loop (with tyres, it assembles the matrices and decides the tyres' active set
    inside the loop) against the NumPy reference, step by step."""
    from vbi.solve.solver import build_problem

    c = load_case(case)
    scenario = Scenario(model=model, road=road, seed=3, unilateral=unilateral)
    out = {}
    for name in (engine, "numpy"):
        problem = build_problem(c, scenario)
        out[name] = newmark(problem, engine=name)
    for a, b in zip(out[engine][1:4], out["numpy"][1:4], strict=True):
        scale = np.max(np.abs(b), axis=0)
        assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(scale, 1e-300)), \
            np.max(np.abs(a - b) / np.maximum(scale, 1e-300))
    np.testing.assert_array_equal(out[engine][4], out["numpy"][4])
    if unilateral:  # the same active set at every step, and the tyres did leave the road
        np.testing.assert_array_equal(out[engine][5], out["numpy"][5])
        assert (out["numpy"][5] == 0).sum() > 100


@pytest.mark.parametrize("engine", COMPILED)
def test_compiled_halfcar_loop_equals_the_reference_with_approach_and_a_short_last_step(
        engine):
    """A run-in on the approach (tyres off the beam: mode values zero) and a ``t_end`` that
    is not a whole number of steps (the last, shorter step has its own Newmark matrix)."""
    from vbi.solve.solver import build_problem

    c = load_case("table2")
    scenario = Scenario(model="local", road="C", seed=1, unilateral=True)
    options = SolverOptions(t_end=1.2345)
    out = {}
    for name in (engine, "numpy"):
        problem = build_problem(c, scenario, options, approach=5.0)
        out[name] = newmark(problem, options, engine=name)
    t = out["numpy"][0]
    assert t[0] < 0 and t[-1] == pytest.approx(1.2345) and t[-1] - t[-2] < 1e-3 - 1e-9
    for a, b in zip(out[engine][1:4], out["numpy"][1:4], strict=True):
        scale = np.max(np.abs(b), axis=0)
        assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(scale, 1e-300))
    np.testing.assert_array_equal(out[engine][5], out["numpy"][5])


@pytest.mark.parametrize("engine", COMPILED)
def test_a_convoy_with_lifting_tyres_on_the_c_loop_equals_the_numpy_reference(engine):
    """Several vehicles (blocks of the step's linear system), a walking beam, both
    directions and unilateral tyres on a rough road: the C loop's assembly, block
    elimination and active set against the reference's."""
    from vbi.solve.solver import build_problem, traffic_of

    c = load_case("table2", V=20.0)
    scenario = Scenario(model="integrated", road="E", seed=2, unilateral=True, ics="static")
    options = SolverOptions(t_end=1.5)
    out = {}
    for name in (engine, "numpy"):
        traffic = traffic_of(c, ["tractor-semitrailer", "half-car", "quarter-car"],
                             directions=[1, -1, 1], seed_offsets=[0, 1, 0], spacing=3.0)
        problem = build_problem(c, scenario, options, traffic=traffic)
        out[name] = newmark(problem, options, problem.initial_state("static"), engine=name)
    for a, b in zip(out[engine][1:4], out["numpy"][1:4], strict=True):
        scale = np.max(np.abs(b), axis=0)
        assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(scale, 1e-300))
    np.testing.assert_array_equal(out[engine][5], out["numpy"][5])
    assert (out["numpy"][5] == 0).sum() > 50


def test_the_tyre_map_of_the_half_car_description_gives_the_papers_coupled_matrices():
    """The paper's half-car runs on its description (data/vehicles/half-car.toml) through
    the tyre map; its coupled matrices equal those of the paper's equations 26-29 coupled
    by vbi.model.galerkin.coupled_halfcar_matrices (SymPy's blocks) to 1e-12, at tyres on and
    off the beam, on a rough road, with either tyre in the air."""
    from vbi.model.galerkin import coupled_halfcar_matrices
    from vbi.solve.solver import build_problem

    c = load_case("table2")
    problem = build_problem(c, Scenario(model="local"), SolverOptions(n_modes=4))
    beam, car = problem.beam, c.vehicle
    rng = np.random.default_rng(11)
    t = np.array([-0.1, 0.3, 1.2, 1.5])  # rear off / both on / front off the beam
    x = problem.contact_positions(t)
    R, S = rng.normal(0, 0.01, (4, 2)), rng.normal(0, 0.02, (4, 2))
    for flags in ([1.0, 1.0], [0.0, 1.0], [1.0, 0.0]):
        s = np.tile(flags, (4, 1))
        M, C, K, F = problem.matrices(t, s, road=(R, S))
        for k in range(4):
            ref = coupled_halfcar_matrices(beam, car, c.V, x[k], R[k], S[k], tuple(flags))
            for got, want in ((M[k], ref.M), (C[k], ref.C), (K[k], ref.K), (F[k], ref.F)):
                np.testing.assert_allclose(got, want, rtol=1e-12,
                                           atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("engine", COMPILED)
def test_compiled_static_crossing_equals_the_batch_newton(engine):
    """The position-by-position compiled Newton solves the same static problem."""
    from vbi.solve import backends
    from vbi.solve.static import static_newton_batch

    lib = backends.backend(engine)

    c = load_case("table2")
    beam = galerkin_system("local", 5, c.beam)
    x = np.linspace(0, c.beam.L, 301)
    F = -4e5 * beam.phi(x)  # heavy: the cubic term matters
    q = np.linalg.solve(beam.stiffness, F.T).T
    ref = static_newton_batch(beam, F, q)
    out = q.copy()
    assert backends.static_crossing(lib, beam.stiffness, beam.K3, F, out) == -1
    assert np.abs(ref - q).max() > 1e-3 * np.abs(q).max()  # nonlinear enough to tell
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())


def test_reversed_sign_aid_softens_and_refuses_the_linear_model():
    """The labelled reproduction aid (docs/MODEL.md section 8, point 1) flips only the sign of the
    cubic terms: the beam softens, so the deflection exceeds the linear one."""
    heavy = load_case("moving-force", F=3e5)  # ~0.4 r: a softening beam does not snap yet
    lin = simulate(heavy, model="linear").summary()["w_mid_peak"]
    hard = simulate(heavy, model="integrated").summary()["w_mid_peak"]
    soft = simulate(heavy, model="integrated", reverse_cubic_sign=True).summary()["w_mid_peak"]
    assert hard < lin < soft
    with pytest.raises(VbiInputError, match="nonlinear model"):
        simulate(heavy, model="linear", reverse_cubic_sign=True)
    # the cached, derived system is untouched
    assert galerkin_system("integrated", 3, heavy.beam).K3[0, 0, 0, 0] > 0


def test_unilateral_tyres_never_pull_even_at_the_first_step():
    """Zero ICs on a rough road pre-load the tyres by k r(x0): a tyre that starts in
    tension must start in the air (reviewer finding)."""
    for seed in range(4):
        r = simulate("table2", model="linear", road="C", seed=seed, unilateral=True)
        assert np.all(r.contact_force >= 0.0), seed
        # where a tyre is in the air its compression is not positive or it would push
        comp = r.problem.tyre_compression(r.t, r.X, r.problem.road_at_steps(
            r.t, r.problem.dt, np.arange(len(r.t))))
        active = r.contact_active > 0
        assert np.all(comp[active] > 0)


def test_impact_factor_needs_a_complete_crossing():
    slow = simulate(load_case("table2", V=3.0), model="linear")  # 3 s: front at 9 m
    s = slow.summary()
    assert not s["crossing_complete"] and s["impact_factor"] is None
    assert simulate("table2", model="linear").summary()["crossing_complete"]
