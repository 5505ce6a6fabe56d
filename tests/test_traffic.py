"""Traffic of library vehicles (vbi/solve/traffic.py, docs/MODEL.md section 3.4): vehicles in
the other direction and on their own lanes' roads. A simply supported beam is symmetric
about midspan, so a vehicle driving from x = L is the mirror image of the same vehicle
driving from x = 0 over the same road (mode k changes sign when k is even); two equal
vehicles meeting from both ends excite no antisymmetric mode."""

import dataclasses
import json

import numpy as np
import pytest

from vbi import Scenario, SolverOptions, VbiInputError, load_case
from vbi.solve.solver import simulate
from vbi.studies.paper import vehicles_until_clear

CASE = load_case("table2")


def _parity(n):
    return (-1.0) ** np.arange(n)  # phi_k(L - x) = (-1)^(k+1) phi_k(x), k = 1..n


@pytest.mark.parametrize("model, vehicle, more", [
    (model, vehicle, {}) for model in ("linear", "local", "integrated")
    for vehicle in ("half-car", "quarter-car")] + [
    ("local", "tractor-semitrailer", {"unilateral": True, "ics": "static", "road": "E"}),
    ("local", "half-car", {"accel": -2.0, "approach": 5.0, "ics": "static"})])
def test_a_vehicle_from_the_far_end_is_the_mirror_image(model, vehicle, more):
    """Also a hitched vehicle with unilateral tyres on a class E road from static
    equilibrium, and a braking one (its road interpolated) from an approach."""
    t_end = vehicles_until_clear(CASE, [vehicle])
    kw = {"model": model, "road": "B", "seed": 4, "t_end": t_end, **more}
    a = simulate(CASE, vehicles=[vehicle], **kw)
    b = simulate(CASE, vehicles=[vehicle], directions=[-1], **kw)
    scale = np.max(np.abs(a.q))
    np.testing.assert_allclose(b.q * _parity(a.n), a.q, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(b.X[:, b.n:], a.X[:, a.n:], rtol=0,
                               atol=1e-10 * np.max(np.abs(a.X[:, a.n:])))
    np.testing.assert_allclose(b.contact_force, a.contact_force, rtol=1e-9, atol=1e-6)
    # the positions run the other way, and the crossing is complete at x = 0
    x = b.problem.contact_positions(b.t)
    np.testing.assert_allclose(x, CASE.beam.L - a.problem.contact_positions(a.t), atol=1e-12)
    assert b.crossing_complete == a.crossing_complete
    if a.crossing_complete:
        assert b.summary()["impact_factor"] == pytest.approx(
            a.summary()["impact_factor"], rel=1e-9)
    if more.get("unilateral"):
        assert a.contact_off().any()  # the tyres do leave the road
        np.testing.assert_array_equal(a.contact_active, b.contact_active)


def test_two_equal_vehicles_meeting_excite_no_antisymmetric_mode():
    vehicles = ["half-car", "half-car"]
    t_end = vehicles_until_clear(CASE, vehicles, 0.0, [1, -1])
    r = simulate(CASE, vehicles=vehicles, directions=[1, -1], model="local", road="B",
                 seed=3, t_end=t_end)
    scale = np.max(np.abs(r.q))
    assert np.max(np.abs(r.q[:, 1::2])) < 1e-12 * scale  # q_2, q_4, ...
    m = (r.X.shape[1] - r.n) // 2
    np.testing.assert_allclose(r.X[:, r.n:r.n + m], r.X[:, r.n + m:], rtol=0,
                               atol=1e-12 * np.max(np.abs(r.X[:, r.n:])))
    # both enter at t = 0, one at each end; the summaries say which way each drove
    x0 = r.problem.contact_positions(r.t[:1])[0]
    assert x0[r.problem.owner == 1].min() == CASE.beam.L and x0[r.problem.owner == 0].max() == 0
    assert [v["direction"] for v in r.vehicle_summaries()] == [1, -1]
    assert r.crossing_complete


def test_each_direction_queues_behind_its_own_end():
    r = simulate(CASE, vehicles=["half-car", "quarter-car", "half-car"], spacing=7.0,
                 directions=[1, -1, 1], t_end=0.1)
    p = r.problem
    front = [p.travel_positions(np.array([0.0]))[0][p.owner == i].max() for i in range(3)]
    half = p.vehicles[0].length
    assert front == pytest.approx([0.0, 0.0, -(half + 7.0)])
    clear = vehicles_until_clear(CASE, ["half-car", "quarter-car", "half-car"], 7.0,
                                 [1, -1, 1])
    assert clear == pytest.approx(vehicles_until_clear(CASE, ["half-car", "half-car"], 7.0))


def test_a_seed_offset_is_that_vehicles_own_lane_an_independent_road():
    """Vehicle k reads lane offset_k of the run's road: alone, it is the run on that
    explicit road; a lane is no other seed's road (a sweep over seeds with lanes samples
    independent roads), and in a convoy only the vehicle given the lane reads it."""
    from vbi.model.road import RoadProfile

    t_end = vehicles_until_clear(CASE, ["quarter-car"])
    a = simulate(CASE, vehicles=["quarter-car"], road="B", seed=2, seed_offsets=[5],
                 t_end=t_end)
    b = simulate(CASE, vehicles=["quarter-car"], t_end=t_end,
                 road_profile=RoadProfile(CASE.Sn0, 2, lane=5))
    np.testing.assert_array_equal(a.X, b.X)
    assert a.vehicle_summaries()[0]["seed_offset"] == 5
    lane = RoadProfile(CASE.Sn0, 2, lane=1).phases
    for seed in range(50):  # not the road of any nearby seed, nor of another lane
        assert not np.allclose(RoadProfile(CASE.Sn0, seed).phases, lane)
    assert not np.allclose(RoadProfile(CASE.Sn0, 3, lane=0).phases, lane)
    assert not np.allclose(RoadProfile(CASE.Sn0, 2, lane=2).phases, lane)
    # same seed and lane: the same road, on every machine (NumPy's documented streams)
    np.testing.assert_array_equal(RoadProfile(CASE.Sn0, 2, lane=1).phases, lane)
    same = simulate(CASE, vehicles=["quarter-car", "quarter-car"], spacing=10.0, road="B",
                    t_end=t_end)
    apart = simulate(CASE, vehicles=["quarter-car", "quarter-car"], spacing=10.0, road="B",
                     seed_offsets=[0, 1], t_end=t_end)
    rs, ra = (r.problem.road_at_steps(r.t, r.problem.dt, np.arange(len(r.t)))[0]
              for r in (same, apart))
    np.testing.assert_array_equal(rs[:, 0], ra[:, 0])  # the front vehicle's road: lane 0
    assert np.max(np.abs(rs[:, 1] - ra[:, 1])) > 1e-3  # the second: its own lane
    with pytest.raises(VbiInputError, match="'lane' = -1"):
        RoadProfile(CASE.Sn0, 2, lane=-1)


@pytest.mark.parametrize("kwargs, message", [
    ({"directions": [1, 0]}, "'directions' = 0"),
    ({"directions": [1, -1, 1]}, "directions: 3 values for 2 vehicles"),
    ({"seed_offsets": [0, -1]}, "'seed_offsets' = -1"),
    ({"seed_offsets": [0, 1.5]}, "'seed_offsets' = 1.5"),
    ({"seed_offsets": [0, 1e30]}, "'seed_offsets' = 1e[+]?30"),
])
def test_bad_directions_and_offsets_are_one_line(kwargs, message):
    with pytest.raises(VbiInputError, match=message) as bad:
        simulate(CASE, vehicles=["half-car", "quarter-car"], t_end=0.1, **kwargs)
    assert "\n" not in str(bad.value)
    with pytest.raises(VbiInputError) as own:  # the case's own vehicle: one line too
        simulate(CASE, t_end=0.1, **kwargs)
    assert "\n" not in str(own.value)


def test_directions_are_numbers_however_they_are_written():
    """'+1' and '1' are one direction (the CLI passes strings); arrays are lists."""
    from vbi.solve.traffic import per_vehicle

    assert per_vehicle("directions", ["1", "+1", "-1"], 3) == [1, 1, -1]
    assert per_vehicle("directions", np.array([1, -1]), 2) == [1, -1]
    assert per_vehicle("directions", -1, 3) == [-1, -1, -1]
    names = ["half-car", "half-car"]
    assert vehicles_until_clear(CASE, names, 20.0, ["1", "+1"]) == \
        vehicles_until_clear(CASE, names, 20.0, [1, 1])
    with pytest.raises(VbiInputError, match="directions: 3 values for 2 vehicles"):
        vehicles_until_clear(CASE, names, 0.0, [1, -1, 1])


def test_vbi_sweep_until_clear_with_directions(capsys):
    from vbi.cli import main

    assert main(["sweep", "table2", "--vehicles", "half-car,half-car", "--spacing", "20",
                 "--direction", "1,+1", "--until-clear", "--param", "V", "--values",
                 "20"]) == 0
    row = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert row["crossing_complete"] and row["impact_factor"] is not None
    assert main(["sweep", "table2", "--vehicles", "half-car,half-car", "--direction",
                 "1,-1,1", "--until-clear", "--param", "V", "--values", "20"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "directions: 3 values for 2 vehicles" in err


def test_vbi_simulate_both_directions(capsys):
    from vbi.cli import main

    assert main(["simulate", "table2", "--vehicles", "half-car,half-car", "--direction",
                 "+1,-1", "--seed-offsets", "0,1", "--t-end", "2.1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["crossing_complete"] and out["impact_factor"] > 0
    assert [(v["direction"], v["seed_offset"]) for v in out["vehicles"]] == [(1, 0), (-1, 1)]
    assert main(["simulate", "table2", "--vehicles", "half-car", "--direction", "left"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "direction" in err
    assert main(["simulate", "table2", "--vehicles", "half-car,half-car", "--speeds", "10,25",
                 "--spacing", "2", "--t-end", "3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "would run into vehicle 1" in err
    assert main(["simulate", "table2", "--vehicles", "half-car,half-car", "--speeds", "10,25",
                 "--spacing", "2", "--seed-offsets", "0,1", "--t-end", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [v["speed"] for v in out["vehicles"]] == [10.0, 25.0]


def test_a_run_of_too_many_vehicles_is_refused_in_one_line():
    with pytest.raises(VbiInputError, match="41 vehicles, more than the 40") as bad:
        simulate(CASE, vehicles=["quarter-car"] * 41, t_end=0.1)
    assert "\n" not in str(bad.value)


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_a_large_convoy_reads_its_tyres_in_smaller_blocks_with_the_same_numbers(engine):
    """A block of steps holds at most _BLOCK_NUMBERS numbers per array (the tyres' inputs
    for the C loop, the assembled matrices for the NumPy loop); the block size changes how
    many steps are prepared together, not any step's numbers."""
    from vbi.solve import backends, newmark
    from vbi.solve.solver import build_problem, traffic_of
    from vbi.solve.vehicle_problem import VehiclesProblem

    if engine == "c" and backends.load() is None:
        pytest.skip("no C compiler here")

    scenario, options = Scenario(road="B", model="local"), SolverOptions(t_end=0.6)
    traffic = traffic_of(CASE, ["tractor-semitrailer"] * 3, spacing=2.0)
    sizes = []
    original = VehiclesProblem.grid_inputs

    def recording(self, t, dt, index):
        sizes.append(np.arange(len(t))[index].size)  # index: steps, or a slice of them
        return original(self, t, dt, index)

    mp = pytest.MonkeyPatch()
    mp.setattr(VehiclesProblem, "grid_inputs", recording)
    problem = build_problem(CASE, scenario, options, traffic=traffic)
    per_step = (problem.tyre_map.tyres * (problem.n + 2) if engine == "c"
                else problem.size**2)  # 15 tyres, 27 unknowns
    try:
        a = newmark.newmark(problem, options, engine=engine)
        assert max(sizes) == 600  # the whole run in one block
        sizes.clear()
        mp.setattr(newmark, "_BLOCK_NUMBERS", 7 * per_step)  # 7 steps per block
        b = newmark.newmark(build_problem(CASE, scenario, options, traffic=traffic), options,
                            engine=engine)
        assert max(sizes) == 7
    finally:
        mp.undo()
    np.testing.assert_array_equal(a[1], b[1])


def test_the_deflection_under_the_front_tyre_is_the_first_vehicles_front_tyre():
    """The summary's w_contact_peak is under the front tyre: for the half-car from its
    description the same as the paper's half-car (whose contacts are rear, front)."""
    t_end = vehicles_until_clear(CASE, ["half-car"])
    lib = simulate(CASE, vehicles=["half-car"], road="B", t_end=t_end).summary()
    paper = simulate(CASE, road="B", t_end=t_end).summary()
    assert lib["w_contact_peak"] == pytest.approx(paper["w_contact_peak"], rel=1e-9)
    assert lib["t_w_contact_peak"] == paper["t_w_contact_peak"]


# ------------------------------------------------------------ own speeds, no collisions
def test_a_vehicle_at_its_own_speed_is_the_case_at_that_speed():
    """speeds=[v] for one vehicle equals the case with V = v (road on its grid at v dt)."""
    c20 = CASE.replace(V=20.0)
    t_end = vehicles_until_clear(c20, ["half-car"])
    a = simulate(CASE, vehicles=["half-car"], speeds=[20.0], road="B", model="local",
                 t_end=t_end)
    b = simulate(c20, vehicles=["half-car"], road="B", model="local", t_end=t_end)
    np.testing.assert_array_equal(a.X, b.X)
    assert a.vehicle_summaries()[0]["speed"] == 20.0
    assert vehicles_until_clear(CASE, ["half-car"], speeds=[20.0]) == t_end


def test_a_faster_vehicle_overtakes_only_on_another_lane():
    names = ["half-car", "half-car"]
    t_end = vehicles_until_clear(CASE, names, 2.0, speeds=[10.0, 25.0])
    with pytest.raises(VbiInputError, match=r"vehicle 2 \(half-car\) would run into vehicle 1"
                       ) as bad:
        simulate(CASE, vehicles=names, spacing=2.0, speeds=[10.0, 25.0], t_end=t_end)
    assert "\n" not in str(bad.value)
    r = simulate(CASE, vehicles=names, spacing=2.0, speeds=[10.0, 25.0], t_end=t_end,
                 seed_offsets=[0, 1], road="B")
    x = r.problem.travel_positions(r.t)
    assert x[-1, 2:].max() > x[-1, :2].max()  # the second one is ahead at the end
    assert r.crossing_complete and r.summary()["impact_factor"] is not None
    # bumper to bumper at equal speeds is no collision
    simulate(CASE, vehicles=names, spacing=0.0, t_end=1.0)


def test_a_vehicle_behind_one_braking_to_a_stop_is_refused_before_it_hits():
    """The leader brakes at 7 m/s²; the follower, 10 m behind its rear tyre at 15 m/s,
    reaches it when 3.5 t² = 10, t = 1.69 s (before the leader stands, at 2.14 s): the
    check finds that time, not only that they meet."""
    names = ["half-car", "quarter-car"]
    with pytest.raises(VbiInputError, match=r"vehicle 2 \(quarter-car\) would run into "
                       r"vehicle 1 \(half-car\) ahead of it by t = 1\.69 s"):
        simulate(CASE, vehicles=names, spacing=10.0, accel=[-7.0, 0.0], t_end=4.0)
    # both braking alike keep their gap
    simulate(CASE, vehicles=names, spacing=10.0, accel=[-7.0, -7.0], t_end=4.0)
    # the other way, on lane 0, they pass each other (other lanes in reality)
    simulate(CASE, vehicles=names, directions=[1, -1], accel=[-7.0, 0.0], t_end=4.0)


@pytest.mark.parametrize("speeds, message", [
    ([20.0, 0.0], "'speeds' = 0"), ([20.0, 400.0], "'speeds' = 400"),
    ([1.0, 2.0, 3.0], "speeds: 3 speeds for 2 vehicles")])
def test_bad_speeds_are_one_line(speeds, message):
    with pytest.raises(VbiInputError, match=message):
        simulate(CASE, vehicles=["half-car", "quarter-car"], spacing=50.0, speeds=speeds,
                 t_end=0.5)


# ------------------------------------------------------------------ issue 24, class F
@pytest.mark.parametrize("speeds, accel", [(None, 0.0), (30.0, 0.0), (None, -9.0),
                                           (None, 2.0), ([30.0, 20.0], [1.0, 0.0])])
def test_the_approach_is_the_front_vehicles_distance_before_the_beam(speeds, accel):
    """``approach`` m is where the front tyre is at the start, whatever the speeds and
    accelerations (it was ``approach/V`` s at the case's V: at 30 m/s with V = 15, 60 m;
    braking at 9 m/s², about 300 m for 100)."""
    vehicles = ["half-car", "quarter-car"] if isinstance(speeds, list) else ["half-car"]
    r = simulate(CASE, vehicles=vehicles, speeds=speeds, accel=accel, approach=40.0,
                 t_end=0.01, static=False, spacing=30.0 if len(vehicles) > 1 else 0.0)
    x = r.problem.contact_positions(r.t[:1])[0]
    assert x[r.problem.front_contact] == pytest.approx(-40.0, abs=1e-9)
    v, a = (speeds[0] if isinstance(speeds, list) else speeds or CASE.V,
            accel[0] if isinstance(accel, list) else accel)
    assert v * r.t[0] + a * r.t[0] ** 2 / 2 == pytest.approx(-40.0, rel=1e-12)


def test_an_approach_longer_than_an_accelerating_vehicle_has_driven_is_refused():
    with pytest.raises(VbiInputError, match=r"standing before its approach of 200 m \(at most "
                       r"56\.25 m\)"):
        simulate(CASE, vehicles="half-car", accel=2.0, approach=200.0, t_end=0.1)


@pytest.mark.parametrize("accel", [0.0, -3.0, 2.0])
def test_until_clear_means_the_last_tyre_has_left_the_beam(accel):
    """The rule's end, less one period of mode 1, is when the rear tyre is at x = L,
    braking or not (it assumed a constant speed: braking at 7 m/s², 1.64 s, incomplete)."""
    L, period = CASE.beam.L, 2 * np.pi / CASE.beam.omega(1)
    t_end = vehicles_until_clear(CASE, "half-car", accel=accel)
    r = simulate(CASE, vehicles="half-car", accel=accel, t_end=t_end, static=False)
    x = r.problem.contact_positions(np.array([t_end - period]))[0]
    assert x.min() == pytest.approx(L, abs=1e-9) and r.summary()["crossing_complete"]
    assert vehicles_until_clear(CASE, None, accel=accel) == t_end  # the case's own car


def test_a_vehicle_that_stops_on_the_beam_never_clears():
    with pytest.raises(VbiInputError, match="to a stop 12.5 m on, before its last tyre "
                                            "leaves the beam .* it never clears"):
        vehicles_until_clear(CASE.replace(V=15.0), "half-car", accel=-9.0)


def test_traffic_options_are_refused_where_they_mean_nothing():
    with pytest.raises(VbiInputError, match="spacing = 30.0 m is the gap between vehicles, "
                                            "and this run has the case's one vehicle"):
        simulate(CASE, spacing=30.0, t_end=0.1)
    with pytest.raises(VbiInputError, match="10000 vehicles, more than the 40"):
        simulate(CASE, vehicles=["no-such-car"] * 10_000, t_end=0.1)  # counted, not read


def test_two_different_vehicles_under_one_name_are_refused(tmp_path, monkeypatch):
    import tomllib

    from vbi.vehicles import description, vehicles_dir

    text = (vehicles_dir() / "half-car.toml").read_text()
    data = tomllib.loads(text)
    assert data["body"][0]["mass"]["value"] == 17735.0
    own = tmp_path / "half-car.toml"
    own.write_text(text.replace("17735.0", "9000.0"))
    with pytest.raises(VbiInputError, match="two different vehicles are named 'half-car'"):
        simulate(CASE, vehicles=["half-car", str(own)], spacing=5.0, t_end=0.1)
    impostor = tmp_path / "impostor.toml"  # a library file that calls itself half-car
    impostor.write_text(text)
    monkeypatch.setattr(description, "_library", lambda: tmp_path)
    with pytest.raises(VbiInputError, match="library file impostor.toml names its vehicle "
                                            "'half-car'"):
        description.load_vehicle("impostor")


def test_a_swept_field_of_a_file_vehicle_and_of_the_cases_own_with_its_numbers(tmp_path):
    """A sweep changes a description file's vehicle by its fields, and the case's own
    vehicle keeps the case's numbers (m1) while a field of it is swept: the same runs as
    the case's vehicle built by hand."""
    from vbi import sweep
    from vbi.vehicles import load_vehicle, vehicles_dir, with_value

    text = (vehicles_dir() / "quarter-car.toml").read_text()
    path = tmp_path / "my-car.toml"
    path.write_text(text.replace('name = "quarter-car"', 'name = "my-car"'))
    rows = sweep(CASE, {"my-car.body.mass": [200.0, 400.0]}, progress=False,
                 vehicles=[str(path)], t_end=0.3)
    mine = dataclasses.replace(load_vehicle("quarter-car"), name="my-car")
    by_hand = [simulate(CASE, vehicles=with_value(mine, "body.mass", m), t_end=0.3)
               .summary()["w_mid_peak"] for m in (200.0, 400.0)]
    assert [r["w_mid_peak"] for r in rows] == by_hand and by_hand[0] != by_hand[1]
    heavy = CASE.replace(m1=2e4)
    rows = sweep(heavy, {"half-car.body.pitch_inertia": [2e5]}, progress=False,
                 vehicles=["half-car"], t_end=0.3)
    alone = simulate(heavy.replace(I1=2e5), t_end=0.3).summary()["w_mid_peak"]
    assert rows[0]["w_mid_peak"] == alone
