"""Parameter studies and sweeps: the settings the notebooks rely on are converged, sweeps
are the same whichever way they run, the CSV files say what they contain."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from vbi import VbiInputError, load_case
from vbi.solve.solver import simulate
from vbi.studies.paper import impact_sweep, modal_damping_ratios, until_clear, write_csv
from vbi.studies.sweep import grid, sweep


@pytest.mark.parametrize("overrides", [{"V": 85.0}, {"V": 5.0}, {"L": 12.0, "eta": 0.05},
                                       {"P_ratio": 0.4}])
def test_impact_factor_is_converged_at_the_ends_of_the_sweeps(overrides):
    case = load_case("table2", **overrides)
    t_end = until_clear(case)
    ip = simulate(case, t_end=t_end).impact_factor
    assert abs(simulate(case, t_end=t_end, dt=5e-4).impact_factor - ip) < 1e-4
    assert abs(simulate(case, t_end=t_end, n_modes=5).impact_factor - ip) < 1.5e-3


def test_until_clear_covers_the_crossing_and_a_period():
    case = load_case("table2", V=20.0)
    expected = (20.0 + 4.27) / 20.0 + 2 * np.pi / case.beam.omega(1)
    assert until_clear(case) == pytest.approx(expected)


def test_modal_damping_ratio_of_table2():
    z = modal_damping_ratios(0.02)
    omega10 = (np.pi / 20) ** 2 * np.sqrt(6.72e8 / 1500)
    assert z[0] == pytest.approx(0.02 * omega10**2 / (2 * omega10 * np.sqrt(0.8)))


def test_sweep_rows_follow_the_grid_and_seeds():
    rows = sweep("table2", {"V": [10.0, 20.0], "model": ["linear", "local"]}, seeds=[0, 1],
                 progress=False, static=False)
    assert [(r["V"], r["model"], r["seed"]) for r in rows] == [
        (v, m, s) for v in (10.0, 20.0) for m in ("linear", "local") for s in (0, 1)]
    assert grid({"a": [1, 2], "b": [3]}) == [{"a": 1, "b": 3}, {"a": 2, "b": 3}]


def test_sweep_on_an_executor_equals_the_serial_sweep():
    params = {"V": [12.0, 30.0, 60.0]}
    serial = sweep("table2", params, progress=False)
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = sweep("table2", params, progress=False, executor=pool)
    for a, b in zip(serial, parallel, strict=True):
        for key in ("w_mid_peak", "impact_factor", "body_acc_peak"):
            assert a[key] == b[key]


def test_a_sweep_that_crosses_each_road_once_reads_it_off_the_lattice(monkeypatch):
    """Seeds only (one run per road): each road on its run's own grid (no lattice block of
    98 m for one crossing), the same numbers as a single run on the lattice to rounding;
    with two speeds per road, the shared lattice."""
    from vbi.model import road as R

    seen = []
    monkeypatch.setattr(R.RoadProfile, "on_grid", lambda self, *a, _f=R.RoadProfile.on_grid:
                        seen.append(self.lattice) or _f(self, *a))
    case = load_case("table2", V=20.0)
    rows = sweep(case, {"V": [20.0]}, seeds=[3, 4], road="C", progress=False)
    assert seen == [False, False]
    for row in rows:
        one = simulate(case, road="C", seed=row["seed"])
        for key in ("w_mid_peak", "impact_factor", "body_acc_peak"):
            assert row[key] == pytest.approx(one.summary()[key], rel=1e-10, abs=1e-15)
    seen.clear()
    sweep(case, {"V": [20.0, 21.0]}, seeds=[3], road="C", progress=False, static=False)
    assert seen == [True, True]


def test_sweep_validates_every_value_before_running():
    with pytest.raises(VbiInputError, match="cannot sweep 'speed'"):
        sweep("table2", {"speed": [1.0]}, progress=False)
    with pytest.raises(VbiInputError, match="'V'"):
        sweep("table2", {"V": [10.0, -1.0]}, progress=False)


def test_impact_sweep_shapes():
    ip = impact_sweep("V", [10.0, 20.0], models=("linear",), seeds=[0, 1, 2], progress=False)
    assert ip["linear"].shape == (2, 3)


def test_write_csv_names_units_and_settings(tmp_path):
    path = write_csv("demo", {"V_m_s": np.array([1.0, 2.0]), "IP": np.array([0.1, 0.2])},
                     "a setting", folder=tmp_path)
    lines = path.read_text().splitlines()
    assert lines[0] == "# a setting"
    assert lines[1] == "V_m_s,IP"
    assert np.loadtxt(path, delimiter=",", skiprows=2).shape == (2, 2)


def test_sweep_on_a_dask_cluster_equals_the_serial_sweep():
    """A Dask distributed Client is a concurrent.futures.Executor: the same code runs a
    sweep on a real cluster given its scheduler address (Client("tcp://host:8786"))."""
    distributed = pytest.importorskip("distributed")
    params = {"kappa": [0.5, 1.0, 2.0]}
    serial = sweep("moving-oscillator", params, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        executor = client.get_executor()
        on_cluster = sweep("moving-oscillator", params, progress=False, executor=executor)
    for a, b in zip(serial, on_cluster, strict=True):
        assert a["dd_mid_peak"] == b["dd_mid_peak"] and a["kappa"] == b["kappa"]


def test_sweep_accepts_named_options_and_refuses_two_end_times():
    from vbi.model.options import parse_values

    assert parse_values("model", "linear, local") == ["linear", "local"]
    with pytest.raises(VbiInputError, match="not both"):
        sweep("table2", {"V": [10.0]}, options=vbi_options(t_end=2.0), progress=False,
              t_end_rule=until_clear)


def vbi_options(**kw):
    from vbi import SolverOptions

    return SolverOptions(**kw)


def test_until_clear_covers_the_crossing_and_one_period():
    """The rear axle (or the force) leaves the beam at (L + l)/V; one period of mode 1 more."""
    import math

    from vbi.studies.paper import until_clear

    car = load_case("table2", V=20.0)
    T1 = 2 * math.pi / car.beam.omega(1)
    assert until_clear(car) == pytest.approx((20.0 + car.vehicle.wheelbase) / 20.0 + T1)
    force = load_case("moving-force", V=20.0)
    assert until_clear(force) == pytest.approx(20.0 / 20.0 + T1)


def test_a_notebook_progress_bar_is_left_in_place_so_saved_pages_can_show_it(monkeypatch):
    """tqdm's notebook bar closed with leave=False destroys its widget model; Voilà and a
    saved notebook then show "Error displaying widget: model not found". The sweep's bar
    stays (leave=True), counts every run and is closed once."""
    import tqdm.auto

    made = []

    class Bar:
        def __init__(self, total, desc, leave):
            self.total, self.leave, self.n, self.closed = total, leave, 0, 0
            made.append(self)

        def update(self):
            self.n += 1

        def close(self):
            self.closed += 1

    monkeypatch.setattr(tqdm.auto, "tqdm", Bar)
    rows = sweep("moving-force", {"V": [20.0, 40.0]}, progress=True)
    (bar,) = made
    assert bar.leave is True and bar.total == bar.n == len(rows) == 2 and bar.closed == 1


def test_monte_carlo_rows_are_the_seeded_single_road_runs():
    """Each entry of the Monte Carlo table is the impact factor of one seeded road, the
    same number a single run with that seed gives; exceedance and the running quantile
    are what their definitions say."""
    from vbi.studies.paper import exceedance, monte_carlo, running_quantile

    table = monte_carlo([20.0, 50.0], 3, settings=(("C", "static"),), models=("local",))
    ip = table[("C", "static")]["local"]
    assert ip.shape == (2, 3)
    case = load_case("table2", V=50.0)
    one = simulate(case, road="C", seed=2, ics="static", t_end=until_clear(case))
    assert ip[1, 2] == pytest.approx(one.impact_factor, rel=1e-12)
    assert len({round(v, 9) for v in ip[1]}) == 3  # three different roads
    np.testing.assert_array_equal(exceedance([[0.1, 0.4, 0.5, 0.2]], 0.33), [0.5])
    np.testing.assert_allclose(running_quantile([1.0, 3.0, 2.0], 0.5), [1.0, 2.0, 2.0])
