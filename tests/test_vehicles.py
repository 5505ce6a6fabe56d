"""Vehicles from descriptions (vbi/vehicles/, docs/MODEL.md section 3.4): the equations
SymPy derives from energies reproduce the paper's half-car exactly, carry the weight as
hand statics say, oscillate at the closed-form frequencies and conserve energy, and a bad
description is one clear line."""

import math

import numpy as np
import pytest

from vbi import G, Scenario, SolverOptions, VbiInputError, load_case
from vbi.vehicles import from_dict, list_vehicles, load_vehicle

LIBRARY = list_vehicles()


def _tyre(k=1e6, c=0.0, position=None):
    t = {"stiffness": k, "damping": c}
    if position is not None:
        t["position"] = position
    return t


def articulated(hitch_at=-1.0, trailer_axle=-5.0):
    """A tractor (steer axle, drive axle) and a semitrailer on its fifth wheel (one axle)."""
    return {
        "name": "test-artic",
        "body": [{"name": "tractor", "mass": 6000.0, "pitch_inertia": 2e4},
                 {"name": "trailer", "mass": 20000.0, "pitch_inertia": 3e5}],
        "hitch": [{"front": "tractor", "rear": "trailer", "front_position": hitch_at,
                   "rear_position": 4.0}],
        "group": [
            {"name": "steer", "body": "tractor", "position": 2.0, "mass": 500.0,
             "stiffness": 1e6, "damping": 1e4, "tyre": [_tyre(2e6, 1e3)]},
            {"name": "drive", "body": "tractor", "position": -1.5, "mass": 900.0,
             "stiffness": 2e6, "damping": 2e4, "tyre": [_tyre(4e6, 2e3)]},
            {"name": "trailer axle", "body": "trailer", "position": trailer_axle,
             "mass": 800.0, "stiffness": 2e6, "damping": 2e4, "tyre": [_tyre(4e6, 2e3)]},
        ],
    }


def test_the_half_car_derived_from_its_description_is_the_papers_half_car():
    from vbi.model.galerkin import halfcar_values
    from vbi.model.symbolic import VEHICLE_PARAMETERS, halfcar_equations

    eq = load_vehicle("half-car").equations()
    car = load_case("table2").vehicle
    h = halfcar_equations()
    values = dict(zip(VEHICLE_PARAMETERS, halfcar_values(car), strict=True))
    for name in ("M", "C", "K"):
        ref = np.array(getattr(h, name).subs(values), dtype=float)
        np.testing.assert_allclose(getattr(eq, name), ref, rtol=1e-12, atol=0)
    np.testing.assert_allclose(eq.f_g, np.array(h.f_g.subs(values), dtype=float).ravel(),
                               rtol=1e-12)
    # the tyres act on the axles: rear tyre on u2, front on u3 (B d and D ḋ of the paper)
    np.testing.assert_array_equal(eq.B, [[0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(eq.k_tyre, [car.k2, car.k4])
    np.testing.assert_allclose(eq.c_tyre, [car.c2, car.c4])
    np.testing.assert_allclose(load_vehicle("half-car").static_tyre_forces(),
                               car.static_axle_loads, rtol=1e-12)


@pytest.mark.parametrize("name", LIBRARY)
def test_every_library_vehicle_is_symmetric_positive_and_carries_its_weight(name):
    v = load_vehicle(name)
    eq = v.equations()
    for m in (eq.M, eq.C, eq.K):
        np.testing.assert_allclose(m, m.T, atol=1e-9 * np.abs(m).max())
    assert np.all(np.linalg.eigvalsh(eq.M) > 0) and np.all(np.linalg.eigvalsh(eq.K) > 0)
    assert np.all(np.linalg.eigvalsh(eq.C) >= -1e-9 * np.abs(eq.C).max())  # PSD
    forces = v.static_tyre_forces()
    assert np.all(forces > 0)
    assert forces.sum() == pytest.approx(v.total_mass * G, rel=1e-12)
    assert v.source and v.description


def test_quarter_car_frequencies_are_the_roots_of_its_characteristic_equation():
    """m_s m_u ω⁴ − (m_s (k_s + k_t) + m_u k_s) ω² + k_s k_t = 0."""
    v = load_vehicle("quarter-car")
    ms, g = v.bodies[0].mass, v.groups[0]
    mu, ks, kt = g.mass, g.stiffness, g.tyres[0].stiffness
    b = ms * (ks + kt) + mu * ks
    disc = math.sqrt(b * b - 4 * ms * mu * ks * kt)
    w2 = sorted([(b - disc) / (2 * ms * mu), (b + disc) / (2 * ms * mu)])
    np.testing.assert_allclose(v.natural_frequencies(),
                               np.sqrt(w2) / (2 * math.pi), rtol=1e-12)
    # the sprung mass: sqrt(k/m)
    s = load_vehicle("sprung-mass")
    assert s.natural_frequencies()[0] == pytest.approx(
        math.sqrt(s.groups[0].tyres[0].stiffness / s.groups[0].mass) / (2 * math.pi),
        rel=1e-12)


@pytest.mark.parametrize("name", [*LIBRARY, "articulated"])
def test_undamped_free_vibration_conserves_energy(name):
    """Damping removed, a vehicle released from a displaced state on a rigid road keeps
    T + U (the exact solution by modal superposition, sampled over several periods)."""
    from scipy.linalg import eigh

    eq = from_dict(articulated()).equations() if name == "articulated" else \
        load_vehicle(name).equations()
    w2, modes = eigh(eq.K, eq.M)
    rng = np.random.default_rng(1)
    q0, v0 = rng.normal(size=w2.size) * 1e-3, rng.normal(size=w2.size) * 1e-2
    a0, b0 = modes.T @ eq.M @ q0, modes.T @ eq.M @ v0  # modal coordinates (M-normalised)
    w = np.sqrt(w2)
    energies = []
    for t in np.linspace(0, 10 * 2 * np.pi / w[0], 200):
        eta = a0 * np.cos(w * t) + b0 / w * np.sin(w * t)
        etad = -a0 * w * np.sin(w * t) + b0 * np.cos(w * t)
        q, qd = modes @ eta, modes @ etad
        energies.append(0.5 * qd @ eq.M @ qd + 0.5 * q @ eq.K @ q)
    energies = np.array(energies)
    assert np.ptp(energies) <= 1e-10 * energies.mean()


def test_an_articulated_vehicle_carries_its_weight_as_a_hand_moment_balance_says():
    """Trailer: moments about its axle give the fifth-wheel load H; tractor: its weight
    and H shared between steer and drive axles by moments; axle masses on their tyres."""
    data = articulated(hitch_at=-1.0, trailer_axle=-5.0)
    v = from_dict(data)
    F = v.static_tyre_forces()
    # positions from the tractor's centre of mass
    xi_trailer = -1.0 - 4.0  # its centre of mass: hitch point minus 4 m
    x_h, x_a = -1.0, xi_trailer - 5.0
    H = 20000.0 * G * (xi_trailer - x_a) / (x_h - x_a)
    trailer_axle = 20000.0 * G - H + 800.0 * G
    x_s, x_d = 2.0, -1.5
    # tractor: weight at 0 and H at x_h, on supports x_s and x_d
    steer = (6000.0 * G * (0 - x_d) + H * (x_h - x_d)) / (x_s - x_d) + 500.0 * G
    drive = 6000.0 * G + H - (steer - 500.0 * G) + 900.0 * G
    np.testing.assert_allclose(F, [steer, drive, trailer_axle], rtol=1e-10)
    assert F.sum() == pytest.approx(v.total_mass * G, rel=1e-12)
    assert v.equations().dofs[:3] == ("z_tractor", "theta_tractor", "theta_trailer")


def test_the_tractor_semitrailer_statics_by_the_displacement_method():
    """Five axles on two bodies are statically indeterminate: the loads follow from the
    supports' stiffnesses. Direct equilibrium (not Lagrange): each axle is a spring k_s in
    series with its tyre k_t under the body point (the axle's own weight sinks the axle by
    m_a g / k_t); unknowns z_tractor, θ_tractor, θ_trailer, the trailer's bounce from the
    fifth wheel; K u = f by virtual work."""
    v = load_vehicle("tractor-semitrailer")
    tractor, trailer = v.bodies
    h = v.hitches[0]
    def point(body, xi):  # body-point displacement y = a . (z1, th1, th2)
        if body == "tractor":
            return np.array([1.0, xi, 0.0])
        return np.array([1.0, h.front_position, xi - h.rear_position])  # z2 = z1 + ..

    K, f = np.zeros((3, 3)), np.zeros(3)
    for g in v.groups:
        (t,) = g.tyres
        k = g.stiffness * t.stiffness / (g.stiffness + t.stiffness)
        a = point(g.body, g.position)
        K += k * np.outer(a, a)
        f -= k * (g.mass * G / t.stiffness) * a  # the axle's weight sinks it on its tyre
    f -= tractor.mass * G * point("tractor", 0.0) + trailer.mass * G * point("trailer", 0.0)
    u = np.linalg.solve(K, f)
    hand = []
    for g in v.groups:
        (t,) = g.tyres
        k = g.stiffness * t.stiffness / (g.stiffness + t.stiffness)
        spring = -k * (point(g.body, g.position) @ u + g.mass * G / t.stiffness)
        hand.append(spring + g.mass * G)
    np.testing.assert_allclose(v.static_tyre_forces(), hand, rtol=1e-10)
    assert sum(hand) == pytest.approx(40000.0 * G, rel=1e-12)
    assert np.round(np.array(hand) / 1e3, 1).tolist() == [55.2, 105.3, 78.3, 77.3, 76.4]


def test_a_walking_beam_tandem_shares_its_load_between_its_tyres():
    data = articulated()
    data["group"][2] = {"name": "tandem", "body": "trailer", "position": -5.0, "mass": 1600.0,
                        "pitch_inertia": 400.0, "stiffness": 4e6, "damping": 2e4,
                        "tyre": [_tyre(4e6, 2e3, 0.65), _tyre(4e6, 2e3, -0.65)]}
    v = from_dict(data)
    F = v.static_tyre_forces()
    assert F[2] == pytest.approx(F[3], rel=1e-12)  # symmetric beam: equal shares
    assert F.sum() == pytest.approx(v.total_mass * G, rel=1e-12)
    assert v.tyre_positions()[2] - v.tyre_positions()[3] == pytest.approx(1.3)


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d["group"][0]["tyre"][0].update(position=1.0), "single tyre sits at"),
    (lambda d: d["group"][2].update(tyre=[_tyre(position=4.0), _tyre(position=-4.0)],
                                    pitch_inertia=100.0), "outside a walking beam"),
    (lambda d: d["group"][2].update(tyre=[_tyre(position=0.6), _tyre(position=-0.6)]),
     "pitch_inertia > 0"),
    (lambda d: d["hitch"][0].update(rear="semi"), "body 'semi'"),
    (lambda d: d["hitch"][0].update(front_position=40.0),
     "'front_position' = 40 m is outside the range of a road vehicle: from -20 to 20 m"),
    (lambda d: d["body"][0].update(mass=-6000.0), "'mass' = -6000 kg is outside"),
    (lambda d: d["group"][1].update(mass="heavy"), "'mass' must be a number"),
    (lambda d: d["group"][1].update(body="cab"), "not one of the bodies"),
    (lambda d: d["group"].pop(1), "rotate freely"),
    (lambda d: d.pop("hitch"), "would float"),
    (lambda d: d["group"][0].update(spring=1e6), "unknown key 'spring'"),
    (lambda d: d["group"][0].pop("stiffness"), "suspension 'stiffness'"),
    (lambda d: d["group"][1].update(name="steer"), "two parts are named 'steer'"),
])
def test_a_bad_description_is_one_clear_line(change, message):
    data = articulated()
    change(data)
    with pytest.raises(VbiInputError) as info:
        from_dict(data, where="test.toml")
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith("test.toml")


def test_unknown_vehicle_names_the_library():
    with pytest.raises(VbiInputError, match="the library has: .*half-car"):
        load_vehicle("tank")


def test_vbi_vehicles_lists_the_library_and_shows_one(capsys):
    from vbi.cli import main

    assert main(["vehicles"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[1:]] == LIBRARY
    half = next(line for line in lines if line.startswith("half-car"))
    f = load_vehicle("half-car").natural_frequencies()
    assert half.endswith(", ".join(f"{x:.2f}" for x in f))
    assert main(["vehicles", "half-car"]) == 0
    out = capsys.readouterr().out
    loads = load_vehicle("half-car").static_tyre_forces() / 1000
    assert f"static tyre loads (kN): {loads[0]:.2f}, {loads[1]:.2f}" in out
    assert main(["vehicles", "tank"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown vehicle 'tank'" in err


# ------------------------------------------------------------ vehicles on the beam
@pytest.mark.parametrize(("model", "road", "ics"), [
    ("linear", "B", "zero"), ("local", "D", "static"), ("integrated", "none", "static"),
])
def test_the_paper_case_on_its_description_is_the_crossing_of_the_papers_equations(model,
                                                                                 road, ics):
    """Two formulations of one crossing: the paper's half-car as it runs (its description,
    coupled through the tyre map, matrices assembled in the compiled loop) and the paper's
    equations 26-29 coupled by SymPy's blocks (vbi.model.galerkin.coupled_halfcar_matrices),
    integrated by the same Newmark loop with the matrices given: every state, tyre force
    and the impact factor agree to 1e-12."""
    from vbi.model.galerkin import coupled_halfcar_matrices
    from vbi.solve.problems import LoadProblem
    from vbi.solve.solver import run, simulate

    a = simulate("table2", model=model, road=road, ics=ics, approach=3.0)
    p, car = a.problem, a.case.vehicle

    class PaperHalfCar(LoadProblem):
        def matrices(self, t):
            r, s = p.road_at_steps(a.t, p.dt, np.searchsorted(a.t, t))
            x = p.contact_positions(t)
            cm = coupled_halfcar_matrices(p.beam, car, p.V, (x[:, 0], x[:, 1]),
                                          (r[:, 0], r[:, 1]), (s[:, 0], s[:, 1]))
            return cm.M, cm.C, cm.K, cm.F

        def initial_state(self, ics):
            return p.initial_state(ics)

        def contact_forces(self, t, X, Xd, Xdd):
            return p.contact_forces(t, X, Xd, Xdd, road=p.road_at_steps(a.t, p.dt,
                                                                        np.arange(len(t))))

        def contact_positions(self, t):
            return p.contact_positions(t)

        @property
        def static_loads(self):
            return car.static_axle_loads

    paper = PaperHalfCar(p.beam, p.V, p.t0, p.t_end, dof_names=p.dof_names, dt=p.dt)
    b = run(paper, a.case, a.scenario, a.options)
    scale = np.maximum(np.abs(a.X).max(axis=0), 1e-300)
    assert np.all(np.abs(a.X - b.X) <= 1e-12 * scale)
    np.testing.assert_allclose(b.contact_force, a.contact_force, rtol=0,
                               atol=1e-12 * np.abs(a.contact_force).max())
    assert b.impact_factor == pytest.approx(a.impact_factor, rel=1e-12)


def test_the_cases_vehicle_parameters_change_the_vehicle_that_runs(capsys):
    """``--set m1=...`` (the paper's names, aliases of the description's numbers) changes
    the half-car of the paper case and of ``--vehicles half-car`` alike, and a sweep over
    m1 gives one row per value of a changed vehicle."""
    from vbi.cli import main
    from vbi.solve.solver import simulate
    from vbi.studies.sweep import sweep

    heavy = load_case("table2", m1=3e4, e1=1.5)
    a = simulate(heavy, model="linear", t_end=1.0)
    b = simulate(heavy, model="linear", t_end=1.0, vehicles="half-car")
    base = simulate("table2", model="linear", t_end=1.0)
    np.testing.assert_allclose(a.X, b.X, rtol=0, atol=1e-12 * np.abs(a.X).max())
    assert a.problem.vehicles[0].bodies[0].mass == 3e4
    assert a.problem.vehicles[0].groups[0].position == -1.5
    assert a.summary()["w_mid_peak"] > 1.1 * base.summary()["w_mid_peak"]
    rows = sweep("table2", {"m1": [1e4, 3e4]}, Scenario(model="linear"),
                 progress=False)
    assert rows[1]["w_mid_peak"] > 1.5 * rows[0]["w_mid_peak"]
    assert main(["simulate", "table2", "--vehicles", "half-car", "--set", "m1=3e4",
                 "--set", "e1=1.5", "--model", "linear", "--t-end", "1", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["w_mid_peak"] == pytest.approx(b.summary()["w_mid_peak"], rel=1e-12)


def test_a_library_vehicles_pitch_columns_are_in_radians(tmp_path):
    """Units come from the description's DOF kinds, not from a column's name."""
    from vbi.solve.solver import simulate

    r = simulate("table2", vehicles="tractor-semitrailer", t_end=0.3)
    path = tmp_path / "truck.csv"
    r.to_csv(path)
    header = path.read_text().splitlines()[1].split(",")
    assert "tractor-semitrailer[0].theta_tractor_rad" in header
    assert "tractor-semitrailer[0].theta_tractor_dot_rad_s" in header
    assert "tractor-semitrailer[0].z_tractor_m" in header
    paper = simulate("table2", t_end=0.3)
    paper.to_csv(path)
    header = path.read_text().splitlines()[1].split(",")
    assert "theta_rad" in header and "u1_m" in header


def test_a_description_file_is_accepted_wherever_a_library_name_is(tmp_path, capsys):
    from vbi.cli import main
    from vbi.solve.solver import simulate

    path = tmp_path / "my-car.toml"
    from vbi.vehicles import vehicles_dir

    path.write_text((vehicles_dir() / "quarter-car.toml").read_text().replace(
        'name = "quarter-car"', 'name = "my-car"'))
    r = simulate("table2", vehicles=[str(path), "half-car"], spacing=5.0, t_end=0.5)
    assert [v.name for v in r.problem.vehicles] == ["my-car", "half-car"]
    assert main(["simulate", "table2", "--vehicles", f"{path},half-car", "--t-end", "0.5",
                 "--json"]) == 0
    capsys.readouterr()


def test_the_tridem_on_a_walking_beam_shares_its_load_as_hand_statics_say():
    """VBI-2D's Vehicle_2A3_G_1_1_3: the semitrailer rests on the fifth wheel 6.15 m ahead
    of its centre of mass and on the tridem 1.9 m behind it; the tridem's equal tyres,
    symmetric about the group's centre, carry a third each of (its share of the
    semitrailer + the group's own weight)."""
    v = load_vehicle("tractor-semitrailer-tridem")
    forces = v.static_tyre_forces()
    share = 31450.0 * G * 6.15 / (6.15 + 1.9)
    np.testing.assert_allclose(forces[2:], (share + 2250.0 * G) / 3, rtol=1e-12)
    assert forces.sum() == pytest.approx(v.total_mass * G, rel=1e-12)
    assert "theta_tridem" in v.equations().dofs


def test_a_second_vehicle_still_on_the_approach_changes_nothing_on_the_beam():
    """Until the second vehicle's first tyre reaches the beam, the beam and the first
    vehicle move exactly as with the first vehicle alone (the second bounces on the rigid
    approach, coupled to nothing)."""
    from vbi.solve.solver import simulate

    one = simulate("table2", model="local", road="B", vehicles=["half-car"], t_end=3.5)
    two = simulate("table2", model="local", road="B", vehicles=["half-car", "quarter-car"],
                   spacing=30.0, t_end=3.5)
    arrive = 30.0 / one.case.V + 4.27 / one.case.V  # the quarter car's tyre reaches x = 0
    before = two.t < arrive - 1e-9
    n = one.n
    np.testing.assert_allclose(two.X[before, :n + 4], one.X[before], rtol=0,
                               atol=1e-12 * np.abs(one.X).max())
    assert np.abs(two.X[~before, :n] - one.X[~before, :n]).max() > 1e-6 * np.abs(
        one.X[:, :n]).max()  # and once it is on the beam, it does change the response
    assert two.contact_force.shape[1] == 3


def test_a_convoy_static_crossing_moves_every_tyre_load():
    from vbi.solve.solver import simulate

    r = simulate("table2", model="linear", road="none", vehicles=["half-car", "half-car"],
                 spacing=10.0, t_end=4.0)
    loads = r.problem.static_loads
    assert len(loads) == 4 and sum(loads) == pytest.approx(2 * 20235.0 * G, rel=1e-12)
    single = simulate("table2", model="linear", road="none", t_end=4.0)
    assert r.static["peak"] > single.static["peak"]
    assert r.summary()["crossing_complete"]


def test_bad_vehicle_lists_are_one_line():
    from vbi.solve.solver import simulate

    with pytest.raises(VbiInputError, match="unknown vehicle 'tank'"):
        simulate("table2", vehicles=["half-car", "tank"])
    with pytest.raises(VbiInputError, match="'spacing'"):
        simulate("table2", vehicles=["half-car", "half-car"], spacing=-3.0)
    with pytest.raises(VbiInputError, match="at least one vehicle"):
        simulate("table2", vehicles=[])
    with pytest.raises(VbiInputError, match="table2 case only"):
        simulate("moving-force", vehicles=["half-car"])


def test_vbi_simulate_with_library_vehicles(capsys):
    from vbi.cli import main

    assert main(["simulate", "table2", "--vehicles", "quarter-car,half-car", "--spacing",
                 "30", "--t-end", "5", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["crossing_complete"] and out["impact_factor"] is not None
    assert main(["simulate", "table2", "--vehicles", "half-car,", "--t-end", "1"]) == 2
    assert "names separated by commas" in capsys.readouterr().err
    assert main(["simulate", "table2", "--vehicle", "half-car", "--accel", "-7", "--t-end",
                 "4", "--json"]) == 0  # brakes to a stop on the beam
    out = json.loads(capsys.readouterr().out)
    assert not out["crossing_complete"] and out["impact_factor"] is None
    # without --vehicles the options drive the case's own vehicle, the paper's half-car
    assert main(["simulate", "table2", "--accel", "-7", "--t-end", "4", "--json"]) == 0
    own = json.loads(capsys.readouterr().out)
    assert own["body_disp_min"] < 0 and own["w_mid_peak"] == pytest.approx(
        out["w_mid_peak"], rel=1e-12)


# ------------------------------------------------------------ changing speed
def test_zero_acceleration_is_the_constant_speed_run_exactly():
    from vbi.solve.solver import simulate

    a = simulate("table2", model="local", road="B", vehicles=["half-car", "quarter-car"],
                 spacing=5.0)
    b = simulate("table2", model="local", road="B", vehicles=["half-car", "quarter-car"],
                 spacing=5.0, accel=[0.0, 0.0])
    np.testing.assert_array_equal(a.X, b.X)


def test_a_braking_vehicle_follows_its_kinematics_and_comes_to_rest_on_the_beam():
    """x = V t + a t²/2 until t = V/|a|, then standing (no reversal); standing, the beam
    settles to the static deflection under the vehicle at its stop (the static axle loads
    of a two-axle vehicle do not depend on the beam's deflection)."""
    from vbi.solve.solver import simulate

    V, a = 15.0, -7.0
    r = simulate("table2", model="local", road="none", vehicles="half-car", accel=a,
                 t_end=10.0)
    front = int(np.argmin(r.problem.offsets))  # tyres are listed in file order
    x = r.problem.contact_positions(r.t)[:, front]
    v = r.problem.tyre_speeds(r.t)[:, front]
    t_stop = V / -a
    moving = r.t < t_stop
    np.testing.assert_allclose(x[moving], V * r.t[moving] + 0.5 * a * r.t[moving] ** 2,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(x[~moving], V**2 / (2 * -a), rtol=1e-12)
    assert np.all(np.diff(x) >= 0) and v[~moving].max() == 0.0
    assert v[moving].min() > 0 and v.max() == V
    s = r.summary()
    assert not s["crossing_complete"] and s["impact_factor"] is None
    settle = np.abs(r.midspan - r.static["w_mid"]) / abs(r.static["w_mid"][-1])
    assert settle[-1] < 2e-3  # the vibration has decayed
    assert settle[-1] < 0.1 * settle[np.searchsorted(r.t, t_stop + 1.0)]


def test_an_accelerating_vehicle_on_a_rough_road_reads_the_interpolated_road():
    from vbi.solve.solver import simulate

    r = simulate("table2", model="linear", road="C", vehicles="quarter-car", accel=2.0,
                 t_end=2.0)
    t = r.t[::97]
    x = r.problem.contact_positions(t)
    road, slope = r.problem.road_at_steps(r.t, r.problem.dt, np.arange(0, len(r.t), 97))
    direct, direct_slope = r.problem.road.height_and_slope(x)
    assert np.abs(road - direct).max() < 1e-8 * np.abs(direct).max()
    assert np.abs(slope - direct_slope).max() < 1e-5 * np.abs(direct_slope).max()
    assert r.summary()["crossing_complete"]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"vehicles": "half-car", "accel": -12.0}, "outside \\[-9.81, 9.81\\]"),
    ({"vehicles": "half-car", "accel": 9.0, "t_end": 40.0}, "above 340 m/s"),
    ({"vehicles": ["half-car", "half-car"], "accel": [1.0, 2.0, 3.0]}, "3 accelerations"),
    ({"accel": 12.0}, "outside \\[-9.81, 9.81\\]"),  # the case's own vehicle
])
def test_bad_kinematics_are_one_line(kwargs, message):
    from vbi.solve.solver import simulate

    with pytest.raises(VbiInputError, match=message):
        simulate("table2", **kwargs)


def test_per_vehicle_summaries_of_a_convoy():
    """One entry per vehicle, its own tyres; a vehicle at rest on a smooth road at the end
    of a long run carries its static loads."""
    from vbi.solve.solver import simulate

    r = simulate("table2", model="linear", road="none", ics="static",
                 vehicles=["quarter-car", "half-car"], spacing=15.0, t_end=3.0)
    rows = r.vehicle_summaries()
    assert [v["vehicle"] for v in rows] == ["quarter-car", "half-car"]
    assert len(rows[0]["tyre_static_N"]) == 1 and len(rows[1]["tyre_static_N"]) == 2
    np.testing.assert_allclose(rows[1]["tyre_static_N"],
                               load_vehicle("half-car").static_tyre_forces(), rtol=1e-12)
    for v in rows:  # static ICs: every tyre starts at its static load
        assert all(lo <= s <= hi for lo, s, hi in zip(v["tyre_force_min_N"], v["tyre_static_N"],
                                                      v["tyre_force_max_N"], strict=True))
        assert v["dynamic_load_ratio_max"] >= 1.0
    assert rows[1]["first_dof"] == "z_body"
    assert simulate("table2", t_end=0.5).vehicle_summaries() == []


@pytest.mark.parametrize("name", LIBRARY)
def test_the_generated_equations_are_the_derivation(name):
    """vbi/vehicles/_generated.py (no SymPy in a run) holds what the derivation gives now,
    for the library's numbers and for others of the same structure."""
    from vbi.vehicles import _generated as gen
    from vbi.vehicles import derive, derive_numbers, fingerprint, with_value

    v = load_vehicle(name)
    assert fingerprint(v) in gen.VEHICLES, "regenerate: python -m vbi.model.codegen"
    body = v.bodies[0].name if v.bodies else None
    other = with_value(v, f"{body}.mass", 1.7 * v.bodies[0].mass) if body else \
        with_value(v, f"{v.groups[0].name}.mass", 2.0 * v.groups[0].mass)
    for x in (v, other):
        got, ref = derive(x), derive_numbers(x)
        assert got.dofs == ref.dofs and ref.symbolic is not None
        for k in ("M", "C", "K", "f_g", "B", "k_tyre", "c_tyre"):
            np.testing.assert_allclose(getattr(got, k), getattr(ref, k), rtol=1e-14, atol=0)


def test_a_new_structure_is_derived_and_a_changed_number_plugged_in():
    """A description whose structure the library lacks (a damped tyre on the quarter car)
    is derived in the process; the same structure with other numbers gives the matrices
    of those numbers (here: the suspension stiffness, exactly where it enters K)."""
    from vbi.vehicles import _generated as gen
    from vbi.vehicles import fingerprint

    data = {"name": "quarter-car-damped", "body": [{"name": "body", "mass": 250.0}],
            "group": [{"name": "axle", "body": "body", "mass": 37.5, "stiffness": 3e4,
                       "damping": 1500.0, "tyre": [{"stiffness": 163250.0,
                                                    "damping": 200.0}]}]}
    v = from_dict(data)
    assert fingerprint(v) not in gen.VEHICLES
    K = v.equations().K
    np.testing.assert_allclose(K, [[3e4, -3e4], [-3e4, 3e4 + 163250.0]], rtol=1e-15)
    data["group"][0]["stiffness"] = 5e4
    np.testing.assert_allclose(from_dict(data).equations().K,
                               [[5e4, -5e4], [-5e4, 5e4 + 163250.0]], rtol=1e-15)
    assert from_dict(data).equations().C[1, 1] == pytest.approx(1700.0, rel=1e-15)


def test_a_run_of_library_vehicles_in_a_new_process_needs_no_sympy():
    import subprocess
    import sys

    code = ("import sys; from vbi.solve.solver import simulate; "
            "simulate('table2', vehicles=['quarter-car', 'half-car'], spacing=10, t_end=1.0); "
            "print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "False"


# ------------------------------------------------------------ sweeps over vehicle numbers
def test_with_value_changes_exactly_one_number_and_validates():
    from vbi.vehicles import with_value

    q = load_vehicle("quarter-car")
    stiff = with_value(q, "axle.tyre1.stiffness", 2 * q.groups[0].tyres[0].stiffness)
    assert stiff.groups[0].tyres[0].stiffness == 2 * q.groups[0].tyres[0].stiffness
    assert stiff.groups[0].stiffness == q.groups[0].stiffness and stiff.bodies == q.bodies
    # the wheel hops on suspension + tyre in parallel (m_u ω² ≈ k_s + k_t); the body bounces
    # on them in series (m_s ω² ≈ k_s k_t / (k_s + k_t)): the two one-DOF estimates, ~1 %
    f0, f1 = q.natural_frequencies(), stiff.natural_frequencies()
    ks, kt = q.groups[0].stiffness, q.groups[0].tyres[0].stiffness
    assert f1[1] / f0[1] == pytest.approx(math.sqrt((ks + 2 * kt) / (ks + kt)), rel=0.01)
    series = (ks * 2 * kt / (ks + 2 * kt)) / (ks * kt / (ks + kt))
    assert f1[0] / f0[0] == pytest.approx(math.sqrt(series), rel=0.01)
    with pytest.raises(VbiInputError, match="no such part or field; quarter-car has: body.mass"):
        with_value(q, "axle.spring", 1.0)
    with pytest.raises(VbiInputError, match="mass. = 0 kg is outside the range"):
        with_value(q, "body.mass", 0.0)
    with pytest.raises(VbiInputError, match="tyre"):
        with_value(q, "axle.tyre2.stiffness", 1e5)


def test_a_sweep_over_a_vehicle_number_equals_single_runs_of_the_changed_vehicle():
    from vbi.solve.solver import simulate
    from vbi.studies.sweep import sweep
    from vbi.vehicles import with_value

    values = [1.0e4, 4.0e4]
    rows = sweep("table2", {"quarter-car.axle.stiffness": values},
                 Scenario(model="linear"), SolverOptions(t_end=2.0), vehicles=["quarter-car"],
                 progress=False)
    q = load_vehicle("quarter-car")
    for row, k in zip(rows, values, strict=True):
        single = simulate("table2", vehicles=[with_value(q, "axle.stiffness", k)],
                          t_end=2.0, model="linear").summary()
        assert row["quarter-car.axle.stiffness"] == k
        assert row["impact_factor"] == single["impact_factor"]
    assert rows[0]["impact_factor"] != rows[1]["impact_factor"]
    with pytest.raises(VbiInputError, match="no vehicle 'quarter-car' in this run"):
        sweep("table2", {"quarter-car.axle.stiffness": values}, progress=False)


def test_two_moving_forces_far_apart_on_a_linear_beam_are_the_sum_of_the_single_runs():
    """A linear beam is linear in its loads: two forces 30 m apart give, at every instant,
    the sum of the responses to each force alone (the second one's run shifted by its
    offset); the static crossing of the pair is the sum too."""
    from vbi.solve.newmark import newmark
    from vbi.solve.problems import MovingForceProblem
    from vbi.solve.solver import build_problem

    case = load_case("moving-force")
    options = SolverOptions(t_end=4.0)
    base = build_problem(case, Scenario(model="linear"), options)
    kw = {"V": base.V, "t0": base.t0, "t_end": 4.0, "dt": 1e-3}
    pair = MovingForceProblem(base.beam, **kw, forces=(2e5, 1e5), offsets=(0.0, 30.0))
    first = MovingForceProblem(base.beam, **kw, forces=(2e5,), offsets=(0.0,))
    second = MovingForceProblem(base.beam, **kw, forces=(1e5,), offsets=(30.0,))
    X2, X0, X1 = (newmark(p, options)[1] for p in (pair, first, second))
    np.testing.assert_allclose(X2, X0 + X1, rtol=0, atol=1e-12 * np.abs(X2).max())
    assert np.abs(X1).max() > 0.1 * np.abs(X0).max()  # the second force does act
    from vbi.solve.static import static_crossing

    t = newmark(pair, options)[0]
    np.testing.assert_allclose(static_crossing(pair, t)["w_mid"],
                               static_crossing(first, t)["w_mid"]
                               + static_crossing(second, t)["w_mid"], rtol=0, atol=1e-15)
