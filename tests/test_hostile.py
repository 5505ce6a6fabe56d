"""Hostile input: every failure is one line (exit 2 for bad input, 1 for a numerical
failure), never a traceback, a hang, or a silently wrong or mislabelled number; work is
bounded up front; nothing finished is lost on Ctrl-C or a closed pipe.

The command-line table runs in-process (``vbi.cli.main``), each case bounded in time by
pytest-timeout; the property test drives the Python API with hypothesis.
"""

import functools
import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import vbi
from vbi import ParameterError, Scenario, SolverOptions, VbiInputError, common, load_case
from vbi.cli import main
from vbi.errors import NumericalError, VbiWarning, WorkLimitError
from vbi.model.options import to_integer
from vbi.solve.solver import simulate
from vbi.studies.paper import (
    exceedance,
    impact_sweep,
    monte_carlo,
    running_quantile,
    vehicle_impact,
    vehicles_until_clear,
)
from vbi.studies.sweep import sweep

# ------------------------------------------------------------ the command-line table
#: (arguments, expected exit code, text the single stderr line must contain)
BAD = [
    # work caps (defect 1)
    ("simulate moving-force --set V=1e-3", 2, "'V'"),
    ("simulate moving-force --set V=0.01", 2, "max_steps"),
    ("simulate table2 --dt 1e-9 --t-end 0.1", 2, "max_steps"),
    ("simulate table2 --approach 1e300", 2, "max_steps"),
    ("simulate table2 --t-end 1e300", 2, "max_steps"),
    ("simulate table2 --max-steps 10", 2, "3,000 time steps"),
    ("simulate table2 --max-steps 0", 2, "--max-steps "),
    ("sweep table2 --param V --values 10,20 --seeds 1000000000000000000000000000000", 2,
     "max_runs"),
    ("sweep table2 --param V --values 10:20:1 --max-runs 5", 2, "11 runs"),
    ("sweep moving-force --param V --values 10,0.01", 2, "max_steps"),
    ("sweep table2 --param V --values 0:1e9:1e-3", 2, "more than the 100,000 a range"),
    # ranges where the model stops making sense (defects 2, 12)
    ("simulate table2 --set V=30000 --t-end 0.1", 2, "'V'"),
    ("simulate table2 --set L=1e300", 2, "'L'"),
    ("simulate table2 --set rhoA=1e-300", 2, "'rhoA'"),
    ("simulate table2 --set eta=1e300", 2, "'eta'"),
    ("simulate table2 --set Sn0=1e300", 2, "'Sn0'"),
    ("simulate table2 --set E=1e-300", 2, "'E'"),
    ("simulate table2 --set P_ratio=0.999999999", 2, "'P_ratio'"),
    ("simulate table2 --set P_ratio=1.2", 2, "'P_ratio'"),
    ("simulate table2 --set I=1e10", 2, "'I'"),
    ("simulate table2 --set m1=-5", 2, "'m1'"),
    ("simulate table2 --set k2=0", 2, "'k2'"),
    ("simulate table2 --set c1=-1", 2, "'c1'"),
    ("simulate table2 --set I1=nan", 2, "'I1'"),
    ("simulate table2 --set e1=inf", 2, "'e1'"),
    ("simulate table2 --set e1=15 e2=15", 2, "'e1+e2'"),
    ("simulate table2 --set A=abc", 2, "'A'"),
    ("simulate moving-mass --set mass_ratio=1e9", 2, "'mass_ratio'"),
    ("simulate moving-oscillator --set kappa=0", 2, "'kappa'"),
    ("simulate moving-oscillator --set zeta=1", 2, "'zeta'"),
    ("simulate moving-force --set F=1e300", 2, "'F'"),
    # options
    ("simulate table2 --dt 0", 2, "--dt "),
    ("simulate table2 --dt -1", 2, "--dt "),
    ("simulate table2 --dt nan", 2, "--dt "),
    ("simulate table2 --t-end nan", 2, "--t-end "),
    ("simulate table2 --t-end inf", 2, "--t-end "),
    ("simulate table2 --t-end -1", 2, "t_end"),
    ("simulate table2 --dt 0.5 --t-end 0.3", 2, "--dt "),
    ("simulate table2 --modes 0", 2, "--modes "),
    ("simulate table2 --modes 51", 2, "--modes "),
    ("simulate table2 --modes 2.5", 2, "--modes "),
    ("simulate table2 --seed -1", 2, "--seed "),
    ("simulate table2 --seed 1.5", 2, "--seed "),
    ("simulate table2 --seed abc", 2, "--seed "),
    # a flag's value is named by the flag, not by the field it sets
    ("simulate table2 --damping modal --zeta 1", 2, "--zeta 1 is not allowed"),
    ("simulate table2 --damping rayleigh --zeta -0.1", 2, "--zeta -0.1 is not allowed"),
    ("simulate table2 --damping modal", 2, "--damping modal needs --zeta Z"),
    ("simulate table2 --zeta 0.02", 2, "--zeta 0.02 needs --damping modal or --damping"),
    ("simulate table2 --damping rayleigh --zeta 0.1 --rayleigh-modes 2,2", 2,
     "--rayleigh-modes 2,2 is not allowed"),
    ("sweep table2 --damping modal --param damping_ratio --values 0.1,2", 2,
     "'damping_ratio' = 2.0"),
    ("simulate table2 --approach -1", 2, "--approach -1"),
    ("simulate table2 --approach nan", 2, "--approach nan is not"),
    ("simulate table2 --model softening", 2, "unknown model 'softening'"),
    ("simulate table2 --ics hot", 2, "unknown initial conditions 'hot'"),
    ("simulate table2 --road Z", 2, "unknown road class 'Z'"),
    ("simulate moving-mass --model local", 2, "linear validation case"),
    ("simulate moving-force --road B", 2, "table2 case only"),
    ("simulate moving-force --unilateral", 2, "table2 case only"),
    ("simulate bridge", 2, "unknown case 'bridge'"),
    ("simulate table2 --set wheels=4", 2, "unknown parameter 'wheels'"),
    ("simulate table2 --set V", 2, "NAME=VALUE"),
    # one rule for the road (defect 3)
    ("simulate table2 --road none --set Sn0=1e-3", 2, "Sn0"),
    ("simulate table2 --road B --set Sn0=1e-3", 2, "Sn0"),
    ("sweep table2 --param Sn0 --values 1e-6,1e-3 --road B", 2, "Sn0"),
    # output paths, checked before the work (defect 4)
    ("simulate table2 --csv /proc/x.csv", 2, "/proc/x.csv"),
    ("simulate table2 --csv {tmp}", 2, "is a folder"),
    ("simulate table2 --csv {tmp}/missing/x.csv", 2, "does not exist"),
    ("simulate table2 --csv - --json", 2, "standard output"),
    ("sweep table2 --param V --values 10 --csv /proc/x.csv", 2, "/proc/x.csv"),
    # the reproduce job (defect 5)
    ("reproduce --notebooks {tmp}/notebokos", 2, "notebokos"),
    ("reproduce --notebooks {tmp} --report {tmp}/r.md", 2, "no notebooks"),
    ("reproduce --timeout 0", 2, "--timeout"),
    ("reproduce --timeout abc", 2, "--timeout"),
    # seeds (defect 9)
    ("sweep table2 --param V --values 10 --seeds 0", 2, "--seeds"),
    ("sweep table2 --param V --values 10 --seeds 1.5", 2, "--seeds 1.5 is not"),
    ("sweep table2 --param V --values 10 --seeds 1e30", 2, "--seeds 1e30 is not"),
    ("sweep table2 --param V --values 10 --max-runs 0", 2, "--max-runs 0 is not"),
    # sweep grammar (defect 11)
    ("sweep table2 --param V --values 10 --param V --values 20", 2, "twice"),
    ("sweep table2 --param speed --values 1,2", 2, "cannot sweep 'speed'"),
    ("sweep table2 --param V", 2, "one --values per --param"),
    ("sweep table2 --param V --values=-5:5:5", 2, "'V'"),
    ("sweep table2 --param V --values 1:2", 2, "A:B:STEP"),
    ("sweep table2 --param model --values linear,softening", 2, "softening"),
    ("sweep table2 --param n_modes --values 0,3", 2, "'n_modes'"),
    ("sweep table2", 2, "at least one --param"),
    # sweeps, every run checked before the first (issue 24 G)
    ("sweep table2 --param seed --values 1,2 --seeds 2", 2, "--seed S --seeds K"),
    ("sweep table2 --vehicles half-car --accel 9 --param V --values 10,320", 2, "reaches 347"),
    ("sweep table2 --param V --values 10 --seeds 1.0", 2, "written as one"),
    ("sweep table2 --param V --values 10 --max-runs 1e27", 2, "written as one"),
    ("sweep table2 --param V --values 10 --seeds 100000000000000000000000 --max-runs "
     "1000000000000000000000000000", 2, "from 1 to 1,000,000"),
    ("sweep table2 --vehicles quarter-car --param quarter-car.axle.tyre1.stiffness "
     "--values 1e5,0", 2, "'stiffness' = 0 N/m is outside the range of a road vehicle"),
    ("sweep table2 --param tyre¹ --values 1", 2, "the names are L, E"),
    ("sweep table2 --vehicles quarter-car --param quarter-car.axle.tyre¹.stiffness "
     "--values 1e5", 2, "quarter-car has: body.mass"),
    ("cases table3", 2, "unknown case 'table3'"),
    # argparse
    ("simulate table2 --no-such-flag", 2, "unrecognized arguments"),
    ("simulate", 2, "required"),
    ("launch table2", 2, "invalid choice"),
]


def _main(argv) -> int:
    """``vbi.cli.main`` in-process; argparse's usage errors arrive as SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("line", "code", "needle"), BAD, ids=[b[0] for b in BAD])
def test_every_bad_command_line_is_one_line_with_its_exit_code(line, code, needle, tmp_path,
                                                               capsys):
    got = _main(line.format(tmp=tmp_path).split())
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert got == code, out.err
    assert len(lines) == 1, out.err
    assert "Traceback" not in out.err
    assert needle in lines[0], lines[0]
    assert out.out == ""


@pytest.mark.timeout(120)
def test_the_table_covers_at_least_sixty_lines():
    assert len(BAD) >= 60


@pytest.mark.timeout(120)
def test_a_numerical_failure_exits_1_in_one_line(capsys, monkeypatch):
    """A Newton failure is not bad input: exit code 1, one line saying where and what to
    change (the real failure, forced by a one-iteration cap on a very heavy load)."""
    import vbi.solve.solver as solver

    real = solver.simulate

    def capped(case, scenario, options, **kw):
        return real(case, scenario, options.replace(newton_max_iter=1), **kw)

    monkeypatch.setattr(solver, "simulate", capped)
    code = main("simulate moving-force --set F=1e8 --model local --dt 0.01".split())
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1
    assert "did not converge at time step 1 (t = 0.01 s)" in err[0]
    assert "reduce the time step" in err[0]


# ------------------------------------------------------------- results that are right
def _strict_loads(text):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("line", [
    "simulate moving-oscillator --approach 10 --t-end -0.05 --json",
    "simulate table2 --road none --dt 2 --json",
    "simulate moving-mass --json",
    "simulate table2 --json",
])
def test_json_is_strict_and_a_missing_quantity_is_null(line, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VbiWarning)
        assert main(line.split()) == 0
    data = _strict_loads(capsys.readouterr().out)
    for value in data.values():
        assert value is None or isinstance(value, str | bool | int) or math.isfinite(value)


@pytest.mark.timeout(300)
def test_no_static_response_gives_a_null_impact_factor():
    """dt = 2 s samples the vehicle only off the beam: no static response, so no IP (it
    used to divide by zero); the step also draws one warning."""
    with pytest.warns(VbiWarning, match="does not resolve the beam's first mode"):
        r = simulate("table2", road="none", dt=2.0)
    assert r.static["peak"] == 0.0 and r.impact_factor is None
    assert r.summary()["impact_factor"] is None


@pytest.mark.timeout(300)
def test_the_run_ends_exactly_at_t_end_with_a_shortened_last_step():
    """Before, the step count was round((t_end - t0)/dt): t_end 0.1, dt 0.06 ran to 0.12 s.
    Now the last step is shortened; the full steps are those of the run without it."""
    with pytest.warns(VbiWarning):
        r = simulate("table2", t_end=0.1, dt=0.06)
    np.testing.assert_array_equal(r.t, [0.0, 0.06, 0.1])
    assert r.summary()["t_end"] == 0.1
    short = simulate("table2", t_end=0.3, dt=1e-3)
    longer = simulate("table2", t_end=0.3005, dt=1e-3)
    assert len(longer.t) == len(short.t) + 1 and longer.t[-1] == 0.3005
    np.testing.assert_array_equal(longer.X[:-1], short.X)
    # the road under the tyres at the off-grid end time is the road's direct sum
    problem = longer.problem
    r, s = problem.road_at_steps(longer.t, longer.problem.dt, np.arange(len(longer.t)))
    r_end, s_end = problem.road.height_and_slope(problem.contact_positions(longer.t[-1:]))
    np.testing.assert_allclose(r[-1], r_end[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[-1], s_end[0], rtol=0, atol=1e-10)


@pytest.mark.timeout(300)
def test_the_shortened_step_is_as_accurate_as_the_others():
    """Moving force on an undamped beam against Frýba's series: the error at the exact end
    time (after a half step) is of the size of the error at the full steps."""
    from test_solver import fryba_midspan

    case = load_case("moving-force", eta=0.0, P_ratio=0.0, V=40.0)
    t_end = 0.3 + 0.5e-3
    r = simulate(case, model="linear", t_end=t_end, dt=1e-3, static=False)
    exact = fryba_midspan(case.beam, case.F, case.V, r.t, 3, lambda i: 0.0)
    err = np.abs(r.midspan - exact) / np.max(np.abs(exact))
    assert r.t[-1] == t_end
    assert err[-1] < 3 * err[:-1].max() and err.max() < 1e-3


@pytest.mark.timeout(300)
def test_coarse_steps_warn_once_on_the_command_line(capsys):
    assert main("simulate table2 --dt 1.0 --json".split()) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vbi: warning: dt = 1 s does not resolve")


# ------------------------------------------------------------------------ the road
@pytest.mark.timeout(300)
def test_every_summary_records_road_sn0_and_seed():
    B = vbi.roughness_classes()["B"]
    s = simulate("table2", seed=4).summary()
    assert (s["road"], s["Sn0"], s["seed"]) == ("B", B, 4)
    s = simulate("table2", road="none").summary()
    assert (s["road"], s["Sn0"]) == ("none", 0.0)
    s = simulate(load_case("table2", Sn0=1e-3)).summary()
    assert (s["road"], s["Sn0"]) == ("custom", 1e-3)
    s = simulate("moving-force").summary()
    assert (s["road"], s["Sn0"]) == ("none", 0.0)


@pytest.mark.timeout(300)
def test_an_explicit_sn0_changes_the_result_and_the_label():
    """The old defect: with --road B two rows labelled Sn0 = 1e-6 and 1e-3 were identical.
    Without a class, Sn0 is the road, so the rows differ as the roughness does."""
    rows = sweep("table2", {"Sn0": [1e-6, 1e-3]}, Scenario(model="linear"),
                 progress=False)
    assert [r["Sn0"] for r in rows] == [1e-6, 1e-3]
    assert [r["road"] for r in rows] == ["custom", "custom"]
    assert rows[0]["body_acc_peak"] != rows[1]["body_acc_peak"]
    # linear model, bilateral tyres: the road's part of the response is linear in the
    # road's amplitude sqrt(Sn0) (same seed, same phases), exactly
    u1 = {Sn0: simulate(load_case("table2", Sn0=Sn0), model="linear", ics="static",
                        t_end=1.0, static=False).vehicle("u1") for Sn0 in (0.0, 1e-6, 1e-3)}
    np.testing.assert_allclose(u1[1e-3] - u1[0.0], math.sqrt(1e3) * (u1[1e-6] - u1[0.0]),
                               rtol=1e-7, atol=1e-12)
    with pytest.raises(VbiInputError, match="Sn0"):
        simulate(load_case("table2", Sn0=1e-3), road="B")


# ------------------------------------------------------------------- contact at t0
@pytest.mark.timeout(300)
def test_tension_at_the_first_instant_is_not_a_loss_of_contact():
    """Zero ICs put unstretched tyres on a road with r != 0: a tyre starts in tension. That
    artefact is ``tension_at_start``; ``t_contact_lost`` is a tyre leaving the road after it
    has pushed on it."""
    starts = []
    for seed in range(10):
        r = simulate("table2", seed=seed, model="linear", unilateral=True)
        s = r.summary()
        starts.append(s["tension_at_start"])
        off = r.contact_off()
        assert s["tension_at_start"] == bool(off[0].any())
        if s["t_contact_lost"] is not None:
            k = int(np.searchsorted(r.t, s["t_contact_lost"]))
            assert off[k].any() and s["t_contact_lost"] > r.t[0]
            pushed_before = (~off[:k]).any(axis=0)
            assert (off[k] & pushed_before).any()
    assert sum(starts) >= 5  # the issue found 9 of seeds 0-9
    smooth = simulate("table2", road="none", ics="static").summary()
    assert not smooth["tension_at_start"] and not smooth["contact_lost"]


@pytest.mark.timeout(300)
def test_a_wheel_that_lifts_off_during_the_crossing_is_reported():
    s = simulate(load_case("table2"), road="D", ics="static", unilateral=True).summary()
    assert not s["tension_at_start"]
    assert s["contact_lost"] and 0.0 < s["t_contact_lost"] < 3.0


# ----------------------------------------------------------------- API surprises
@pytest.mark.timeout(120)
@pytest.mark.parametrize(("call", "needle"), [
    (lambda: sweep("table2", {"V": "25"}, progress=False), "list of values"),
    (lambda: sweep("table2", {"V": 25}, progress=False), "list of values"),
    (lambda: sweep("table2", {"V": []}, progress=False), "empty"),
    (lambda: sweep("table2", {"V": [10]}, seeds=[1.7], progress=False), "'seed'"),
    (lambda: sweep("table2", {"V": [10]}, seeds="12", progress=False), "seeds"),
    (lambda: sweep("table2", ["V"], progress=False), "mapping"),
    (lambda: simulate(None), "case must be"),
    (lambda: simulate(5), "case must be"),
    (lambda: simulate(vbi.Beam), "case must be"),
    (lambda: load_case(["table2"]), "must be a string"),
    (lambda: simulate("table2", options=5), "options must be"),
    (lambda: simulate("table2", scenario=5), "scenario must be"),
    (lambda: simulate("table2", options={"modle": "linear"}), "unknown solver option"),
    (lambda: simulate("table2", scenario={"modle": "linear"}), "unknown scenario setting"),
    (lambda: simulate("table2", bogus=1), "unknown setting 'bogus'"),
    (lambda: simulate("table2", static="yes"), "'static'"),
    (lambda: simulate("table2", road_profile="B"), "RoadProfile"),
    (lambda: Scenario(seed=2**53 + 0.5), "'seed'"),
    (lambda: Scenario(seed=1e20), "'seed'"),
    # the dataclasses' own constructors, not only simulate() and replace()
    (lambda: SolverOptions(nosuch=1), "unknown solver option 'nosuch'; the solver options"),
    (lambda: Scenario(nosuch=1), "unknown scenario setting 'nosuch'; the scenario settings"),
    (lambda: SolverOptions(*range(1, 9)), "takes at most 6 values"),
    (lambda: Scenario().replace(**{"x" * 500: 1}), r"unknown scenario setting 'x+\.\.\."),
])
def test_api_surprises_raise_the_packages_error(call, needle):
    with pytest.raises(VbiInputError, match=needle):
        call()


@pytest.mark.timeout(300)
def test_options_may_be_a_dict_and_seeds_are_exact_integers():
    a = simulate("table2", {"model": "linear", "seed": 2**53 + 1}, {"t_end": 0.5})
    b = simulate("table2", scenario={"model": "linear", "seed": 2**53}, t_end=0.5)
    assert a.summary()["seed"] == 2**53 + 1  # not rounded to 2**53 through a float
    assert not np.array_equal(a.X, b.X)  # and a different road
    assert Scenario(seed="9007199254740993").seed == 2**53 + 1


@pytest.mark.timeout(300)
def test_deflection_outside_the_beam_is_refused():
    r = simulate("moving-force", static=False)
    L = r.beam.beam.L
    assert r.w(L).shape == r.t.shape  # the end points are on the beam
    for x in (-0.1, L + 0.1, np.nan, [1.0, 2 * L]):
        with pytest.raises(ParameterError, match="'x'"):
            r.w(x)


@pytest.mark.timeout(300)
def test_seed_and_seeds_mean_seeds_s_to_s_plus_k_minus_1(capsys):
    assert main("sweep table2 --model linear --param V --values 15 --seed 5 --seeds 3 "
                "--t-end 0.2".split()) == 0
    rows = [_strict_loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["seed"] for r in rows] == [5, 6, 7]


@pytest.mark.timeout(300)
def test_csv_dash_is_standard_output(capsys):
    assert main("simulate moving-force --csv -".split()) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("# vbi moving-force") and out[1].startswith("t_s,w_mid_m")


@pytest.mark.timeout(120)
def test_work_is_refused_before_it_starts():
    """The cap is checked before any array is allocated: the message carries the steps and
    the memory, and raising the cap is the way to ask for the run."""
    with pytest.raises(WorkLimitError, match=r"20,000 time steps.*max_steps = 1,000"):
        simulate("table2", dt=1e-4, t_end=2.0, max_steps=1000)
    r = simulate("table2", dt=1e-3, t_end=1.0, max_steps=1000, static=False)
    assert len(r.t) == 1001


# ----------------------------------------------------------- Ctrl-C and closed pipes
def _vbi(*args, **kw):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "vbi", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


@pytest.mark.timeout(240)
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143),
                                       (signal.SIGHUP, 129)])
def test_a_signal_during_a_sweep_keeps_the_finished_rows_in_one_line(tmp_path, sig, code):
    """Ctrl-C exits 130, SIGTERM 143, SIGHUP 129; the rows finished are kept."""
    path = tmp_path / "rows.csv"
    proc = _vbi("sweep", "table2", "--model", "linear", "--param", "V", "--values",
                "5:85:1", "--csv", str(path))
    deadline = time.monotonic() + 200
    while time.monotonic() < deadline:
        if path.exists() and len(path.read_text().splitlines()) >= 3:  # header + 2 rows
            break
        if proc.poll() is not None:
            pytest.fail(f"the sweep ended early: {proc.communicate()}")
        time.sleep(0.05)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    done = int(lines[0].split("interrupted after ")[1].split(" of ")[0])
    assert lines[0].endswith(f"of 81 runs; the finished rows are in {path}")
    rows = path.read_text().splitlines()
    assert len(rows) == 1 + done and done >= 2
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)


@pytest.mark.timeout(240)
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_the_start_up_is_one_line(sig, code):
    """From 0.1 s after the start (the interpreter's own first ~20 ms are before any of
    vbi's code): one line, the signal's exit code, never a traceback."""
    for delay in (0.1, 0.2, 0.3, 0.5):
        proc = _vbi("sweep", "table2", "--model", "linear", "--param", "V", "--values",
                    "5:85:1")
        time.sleep(delay)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == code, (delay, err)
        assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err


@pytest.mark.timeout(240)
def test_a_closed_pipe_ends_the_sweep_quietly():
    proc = _vbi("sweep", "table2", "--model", "linear", "--param", "V", "--values",
                "5:85:1")
    first = proc.stdout.readline()
    assert json.loads(first)["V"] == 5.0
    proc.stdout.close()  # the reader goes away, like `| head -1`
    err = proc.stderr.read()
    proc.wait(timeout=120)
    assert proc.returncode == 141 and err == "", err


# ------------------------------------------------------------ property-based inputs
FINITE_EXTREMES = [0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 1.7976931348623157e308]
NON_NUMBERS = [float("nan"), float("inf"), -float("inf"), None, "abc", "", [1.0], True,
               {"v": 1}]
CASES = ["table2", "moving-force", "moving-mass", "moving-oscillator"]


def _sometimes(draw, good, bad, one_in=12):
    """Mostly a valid value (``good``), one time in ``one_in`` a hostile one (``bad``), so
    that most examples run and every hostile kind still appears."""
    # hypothesis favours the ends of a range: the hostile branch is an inner value
    return draw(bad if draw(st.integers(0, one_in)) == one_in // 2 else good)


def _value(draw, default):
    scale = abs(default) if default else 1.0
    near = st.floats(-1, 1).map(lambda e: (default or scale) * 10.0**e)
    hostile = st.one_of(st.sampled_from(FINITE_EXTREMES), st.sampled_from(NON_NUMBERS),
                        st.floats(allow_nan=True, allow_infinity=True))
    return _sometimes(draw, near, hostile, one_in=4)


@st.composite
def _inputs(draw):
    name = draw(st.sampled_from(CASES))
    case = load_case(name)
    values = {k: v for k, v in case.values().items() if v is not None}
    chosen = draw(st.lists(st.sampled_from(sorted(values)), min_size=0, max_size=3,
                           unique=True))
    overrides = {k: _value(draw, values[k]) for k in chosen}
    linear_only = name in ("moving-mass", "moving-oscillator")
    opts = {
        "model": _sometimes(draw, st.sampled_from(
            ["linear"] if linear_only else [None, "linear", "local", "integrated"]),
            st.sampled_from(["bogus", 3, None, "local"])),
        "ics": _sometimes(draw, st.sampled_from(["zero", "static"]),
                          st.sampled_from(["hot", None, 0])),
        "n_modes": _sometimes(draw, st.integers(1, 5), st.sampled_from([0, -1, 2.5, "x", 51])),
        "dt": _sometimes(draw, st.one_of(st.none(), st.floats(2e-4, 0.05)), st.sampled_from(
            [0.0, -1e-3, 1e-12, 1e300, float("nan"), "fast"])),
        "t_end": _sometimes(draw, st.one_of(st.none(), st.floats(0.05, 4.0)), st.one_of(
            st.floats(-1.0, 0.0), st.sampled_from([1e300, float("inf"), float("nan")]))),
        "seed": _sometimes(draw, st.integers(0, 2**70), st.sampled_from([-1, 1.5, "7", 1e30])),
        "unilateral": _sometimes(draw, st.booleans() if name == "table2" else st.just(False),
                                 st.sampled_from(["yes", True])),
        "max_steps": 20_000,
    }
    if name == "table2":
        opts["road"] = _sometimes(draw, st.sampled_from([None, "none", "A", "C", "E"]),
                                  st.sampled_from(["Q", 5]))
    approach = _sometimes(draw, st.one_of(st.just(0.0), st.floats(0.0, 30.0)),
                          st.sampled_from([-1.0, 1e300, float("nan"), "far"]))
    return name, overrides, opts, approach


@pytest.mark.timeout(600)
@settings(max_examples=250, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(_inputs())
def test_any_input_is_refused_or_gives_finite_or_null_numbers(args):
    """Every parameter of every case and the main options, with finite, extreme,
    non-finite and wrong-typed values: either the package's error (input or numerical),
    or a result whose summary is finite or null, within max_steps."""
    name, overrides, opts, approach = args
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", VbiWarning)
            r = simulate(load_case(name, **overrides), approach=approach, **opts)
    except VbiInputError as exc:
        event(f"refused: {str(exc)[:45]}")
        return
    except NumericalError:
        event("refused: numerical")
        return
    event("ran")
    assert len(r.t) <= 20_001
    for key, value in r.summary().items():
        assert value is None or isinstance(value, str | bool | int) or math.isfinite(value), \
            (key, value)
    assert np.isfinite(r.X).all() and np.isfinite(r.contact_force).all()


def _target_kinds(tmp_path):
    """Output targets of every kind but a device: (name, path, reader) (a FIFO needs one)."""
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    (tmp_path / "link.csv").symlink_to(real)
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    return [("new file", tmp_path / "new.csv"), ("regular file", real),
            ("link", tmp_path / "link.csv"), ("fifo", fifo),
            ("254-byte name", tmp_path / ("n" * 250 + ".csv"))]


@pytest.mark.parametrize("command", [["simulate", "table2", "--t-end", "0.05"],
                                     ["sweep", "table2", "--param", "V", "--values", "10,20",
                                      "--t-end", "0.05"]])
def test_an_output_target_is_written_through_never_replaced(tmp_path, command):
    """A regular file gets the CSV (whole, for simulate); a link still links and its file
    gets the CSV; a FIFO stays a FIFO and its reader gets every line; nothing is left
    beside them. A device or a pipe is never replaced by a file."""
    import stat
    import threading

    for kind, path in _target_kinds(tmp_path):
        got = []
        reader = None
        if kind == "fifo":
            reader = threading.Thread(target=lambda p=path, g=got: g.append(p.read_text()))
            reader.start()
        done = subprocess.run([sys.executable, "-m", "vbi", *command, "--csv", str(path)],
                              capture_output=True, text=True, timeout=120)
        if reader is not None:
            reader.join(timeout=60)
        assert done.returncode == 0, (kind, done.stderr)
        text = got[0] if kind == "fifo" else path.read_text()
        assert ("\nt_s," in text or text.startswith("V,")) and text.count("\n") > 2, kind
        mode = os.lstat(path).st_mode
        expected = {"link": stat.S_ISLNK, "fifo": stat.S_ISFIFO}.get(kind, stat.S_ISREG)
        assert expected(mode), kind
    assert "old" not in (tmp_path / "real.csv").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_full_device_or_a_name_too_long_is_one_line_and_no_device_is_replaced(tmp_path):
    """/dev/full as --csv or as standard output: one line, exit 1, the device intact (only
    run where the check classifies it as a device: a replace there would destroy it); a
    name longer than the folder takes: refused before the run (exit 2)."""
    from vbi.common import check_output

    long = str(tmp_path / ("x" * 300 + ".csv"))
    done = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--csv", long],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "File name too long" in done.stderr
    if not os.path.exists("/dev/full") or check_output("/dev/full").resolve().is_file():
        pytest.skip("no /dev/full device here")
    before = os.stat("/dev/full")
    runs = [(["simulate", "table2", "--t-end", "0.05", "--csv", "/dev/full"], None),
            (["sweep", "table2", "--param", "V", "--values", "10,20", "--t-end", "0.05",
              "--csv", "/dev/full"], None),
            (["simulate", "table2", "--t-end", "0.05", "--json"], "/dev/full"),
            (["sweep", "table2", "--param", "V", "--values", "10", "--t-end", "0.05"],
             "/dev/full")]
    for args, stdout in runs:
        with open(stdout or os.devnull, "w") as out:
            done = subprocess.run([sys.executable, "-m", "vbi", *args], stdout=out,
                                  stderr=subprocess.PIPE, text=True, timeout=120)
        assert done.returncode == 1, (args, done.stderr)
        assert done.stderr.count("\n") == 1 and "No space left" in done.stderr, done.stderr
        after = os.stat("/dev/full")
        assert (after.st_mode, after.st_rdev) == (before.st_mode, before.st_rdev)


# ------------------------------------ the API's helpers and sweeps (issue 24 classes I, G)
@pytest.mark.timeout(120)
@pytest.mark.parametrize(("call", "needle"), [
    (lambda: exceedance([0.1, 0.5], np.nan), "'allowance'"),
    (lambda: exceedance([0.1, 0.5], True), "'allowance'"),
    (lambda: exceedance(0.5), "'ip'"),
    (lambda: exceedance([["a"]]), "'ip'"),
    (lambda: running_quantile(np.ones((3, 4))), "'samples'.*1-D"),
    (lambda: running_quantile([1, 2, 3], 1.5), "'q'"),
    (lambda: monte_carlo([10], 1.9), "'n_roads'"),
    (lambda: monte_carlo([10], np.nan), "'n_roads'"),
    (lambda: monte_carlo([10], 0), "'n_roads'"),
    (lambda: monte_carlo(10, 1), "speeds must be a list"),
    (lambda: monte_carlo(0, 1), "speeds must be a list"),
    (lambda: monte_carlo(["fast"], 1), "'speeds'"),
    (lambda: monte_carlo([10], 1, settings=5), "settings must be"),
    (lambda: monte_carlo([10], 1, models=("linear",), case=load_case("moving-mass")),
     "case: .*not moving-mass"),
    (lambda: vehicles_until_clear(load_case("table2"), []), "vehicles"),
    (lambda: vehicles_until_clear(load_case("table2"), 5), "vehicles must be"),
    (lambda: vehicles_until_clear(load_case("table2"), ["quarter-car"], speeds=[-10]),
     "'speeds'"),
    (lambda: vehicles_until_clear(load_case("table2"), ["quarter-car"], speeds=0), "'speeds'"),
    (lambda: vehicles_until_clear(load_case("table2"), ["quarter-car"] * 2, spacing=-100),
     "'spacing'"),
    (lambda: vehicles_until_clear(None, ["quarter-car"]), "case must be"),
    (lambda: impact_sweep("V", 10), "values of 'V' must be a list"),
    (lambda: vehicle_impact(5, [10]), "vehicles must be"),
    (lambda: vehicle_impact(["quarter-car"], 10), "speeds must be a list"),
    (lambda: simulate("table2", vehicles=5), "vehicles must be"),
    (lambda: vbi.vehicles.read_vehicle(5), "path must be"),
    (lambda: sweep("table2", {"seed": [1, 2]}, seeds=[0, 1], progress=False), "seeds once"),
    (lambda: sweep("table2", {"V": [10]}, max_runs=10**27, progress=False), "'max_runs'"),
    (lambda: sweep("table2", {"V": [10]}, max_runs=0, progress=False), "'max_runs'"),
    (lambda: sweep("table2", {"V": range(10**20)}, progress=False), f"{10**20:,} runs"),
    (lambda: sweep("table2", {"V": itertools.count(10)}, progress=False), "more than 100,000"),
    (lambda: sweep("table2", {"V": [10]}, seeds=range(10**30), progress=False), "runs"),
])
def test_the_api_helpers_name_the_argument(call, needle):
    with pytest.raises(VbiInputError, match=needle):
        call()


@pytest.mark.timeout(120)
def test_a_nan_impact_factor_makes_its_exceedance_nan():
    """NaN is "no number": a fraction over the other roads would pass for one over all."""
    ip = np.array([[0.1, 0.5, 0.4], [0.1, np.nan, 0.5]])
    np.testing.assert_array_equal(exceedance(ip, 0.3), [2 / 3, np.nan])
    assert exceedance([0.1, 0.5]) == 0.5
    assert np.isnan(running_quantile([1.0, np.nan, 2.0])[1:]).all()


@pytest.mark.timeout(120)
@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.one_of(st.integers(1, 10**6).map(str), st.integers(-10, 10**6)),
       st.sampled_from(["{}.0", "{}e0", "{}.5", "0x{}", "{} runs", "1_0{}", "", "nan"]))
def test_a_count_is_an_integer_written_as_one(count, spelling):
    """Counts (seeds, runs, modes, steps) take ``7`` or ``"7"``, never ``"7.0"`` or
    ``"1_0"``: the same message for every spelling that is not an integer's."""
    assert to_integer("seeds", count) == int(count)
    text = spelling.format(count)
    if re.fullmatch(r"[-+]?[0-9]+", text.strip()):  # not "1_0": int() reads it, we don't
        assert to_integer("seeds", text) == int(text)
    else:
        with pytest.raises(ParameterError, match="'seeds'.*written as one"):
            to_integer("seeds", text)


@pytest.mark.timeout(120)
@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(1, 400), st.integers(1, 400), st.integers(1, 10**40))
def test_the_runs_are_counted_before_any_is_listed(n_values, max_runs, n_seeds):
    """Refused iff the count exceeds the cap, whatever the size: never a list of them."""
    call = functools.partial(sweep, "table2", {"V": [10.0 + i for i in range(n_values)]},
                             seeds=range(n_seeds), max_runs=max_runs, progress=False,
                             t_end=0.01, static=False)
    if n_values * n_seeds > max_runs:
        with pytest.raises(WorkLimitError, match=f"{n_values * n_seeds:,} runs"):
            call()
    elif n_values * n_seeds <= 3:
        assert len(call()) == n_values * n_seeds


@pytest.mark.timeout(300)
@pytest.mark.parametrize(("params", "more", "needle"), [
    ({"V": [10.0, 320.0]}, {"vehicles": ["half-car"], "accel": 9.0}, "reaches 347"),
    ({"quarter-car.axle.stiffness": [2e4, 0.0]}, {"vehicles": ["quarter-car"]}, "from 1000 to"),
    ({"quarter-car.body.mass": [300.0, -1.0]}, {"vehicles": ["quarter-car"]}, "from 1 to"),
    ({"V": [5.0, 30.0]}, {"vehicles": ["quarter-car"] * 2, "accel": [-5.0, 0.0],
                          "spacing": 20.0}, "would run into"),
])
def test_a_sweep_refuses_a_bad_run_before_the_first_starts(params, more, needle):
    rows = []
    with pytest.raises(VbiInputError, match=needle):
        sweep("table2", params, progress=False, on_row=rows.append, **more)
    assert rows == []


@pytest.mark.timeout(120)
@pytest.mark.parametrize("value", [np.float32(1000), np.float64(1000), np.int64(1000),
                                   np.array(1000.0), 1000, Fraction(1000), 1000.0])
def test_with_value_takes_any_real_number_but_a_bool(value):
    v = vbi.vehicles.load_vehicle("quarter-car")
    assert vbi.vehicles.with_value(v, "body.mass", value).bodies[0].mass == 1000.0
    for bad in (True, np.bool_(True), "1000", None, np.array([1000.0])):
        with pytest.raises(VbiInputError, match="must be a number"):
            vbi.vehicles.with_value(v, "body.mass", bad)


@settings(max_examples=80, deadline=None)
@given(kind=st.sampled_from(["new", "regular", "link", "link to a new file", "fifo"]),
       name=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="/\0"),
                    min_size=1, max_size=120).filter(lambda n: n not in (".", "..")),
       text=st.text(max_size=200))
def test_any_output_target_gets_what_is_written_and_keeps_its_kind(tmp_path_factory, kind,
                                                                   name, text):
    """The class of output targets (issue 24 A): whatever the name and the kind, the
    target gets exactly what was written, stays what it was (a link a link, a FIFO a
    FIFO), and nothing is left beside it; a name the folder cannot take is refused first."""
    import stat
    import threading

    from vbi.common import check_output, write_output

    folder = tmp_path_factory.mktemp("out")
    path = folder / name
    if len(os.fsencode(name)) > 250:
        with pytest.raises(VbiInputError, match="File name too long"):
            check_output(str(path))
        return
    got, reader = [], None
    if kind == "regular":
        path.write_text("old\n")
    elif kind.startswith("link"):
        (folder / "real").write_text("old\n") if kind == "link" else None
        path.symlink_to(folder / "real")
    elif kind == "fifo":
        os.mkfifo(path)
        reader = threading.Thread(target=lambda: got.append(path.read_bytes()))
        reader.start()
    target = check_output(str(path))
    write_output(target, lambda fh: fh.write(text))
    if reader is not None:
        reader.join(timeout=30)
    mode = os.lstat(path).st_mode
    expected = {"link": stat.S_ISLNK, "link to a new file": stat.S_ISLNK,
                "fifo": stat.S_ISFIFO}.get(kind, stat.S_ISREG)
    assert expected(mode)
    written = got[0] if kind == "fifo" else path.read_bytes()
    assert written == text.encode()
    assert sorted(p.name for p in folder.iterdir()) == sorted({name, "real"} & (
        {name, "real"} if kind.startswith("link") else {name}))


# ------------------------------------------- the new round of hostile inputs (issue 24)
def _vehicles():
    import vbi.vehicles

    return vbi.vehicles


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: vbi.sweep("table2", {"V": [10.0]}, executor=5, progress=False),
     "executor must be a concurrent.futures.Executor"),
    (lambda: _vehicles().with_value("quarter-car", "body.mass", 300.0),
     "with_value: v must be a Vehicle"),
    (lambda: _vehicles().with_value(_vehicles().load_vehicle("quarter-car"),
                                    "axle.tyre01.stiffness", 2e5), "no such part or field"),
    (lambda: _vehicles().with_value(_vehicles().load_vehicle("quarter-car"),
                                    "axle.tyre\u0661.stiffness", 2e5), "no such part or field"),
    (lambda: vbi.simulate(load_case("table2").replace(m1=1e4), vehicles="quarter-car",
                          t_end=0.1),
     "m1 set the case's own vehicle 'half-car', which is not in this run"),
])
def test_the_second_rounds_api_findings_are_one_line(call, needle):
    with pytest.raises(VbiInputError, match=needle) as info:
        call()
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("args", "needle"), [
    ("sweep table2 --vehicles quarter-car --param m1 --values 1e4,3e4 --t-end 0.1",
     "m1 set the case's own vehicle"),
    ("sweep table2 --param V --values 10,,20 --t-end 0.1", "an empty item in '10,,20'"),
    ("simulate table2 --t-end 0.1 --csv ''", "--csv '': give a file name"),
    ("sweep table2 --vehicles quarter-car --param quarter-car.axle.tyre01.stiffness "
     "--values 2e5 --t-end 0.1", "no such part or field"),
])
def test_the_second_rounds_command_lines_are_one_line(args, needle):
    import shlex

    out = subprocess.run([sys.executable, "-m", "vbi", *shlex.split(args)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and needle in out.stderr, \
        out.stderr
    assert out.stdout == ""  # refused before the first row


def test_a_swept_seed_keeps_every_digit():
    from vbi.model.options import parse_values

    assert parse_values("seed", "1152921504606846977,3") == [1152921504606846977, 3]


@pytest.mark.timeout(120)
def test_csv_to_dev_stdout_on_a_pipe_and_to_a_pipe_without_a_reader(tmp_path, monkeypatch):
    """/dev/stdout on a pipe is written through (it resolves to no file); a FIFO that no
    process reads fails in one line after common.PIPE_WAIT s, not a wait forever."""
    from vbi import common

    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.05",
                          "--csv", "/dev/stdout"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.startswith("# vbi table2"), out.stderr
    fifo = tmp_path / "nobody.fifo"
    os.mkfifo(fifo)
    monkeypatch.setattr(common, "PIPE_WAIT", 0.2)
    with pytest.raises(OSError, match="no process reads this pipe"):
        common.write_output(common.check_output(str(fifo)), lambda fh: fh.write("x"))
    assert os.path.exists(fifo) and not os.path.isfile(fifo)


def test_signals_held_deliver_one_signal_at_the_end_and_a_second_at_once():
    from vbi.common import signals_held

    steps = []
    with pytest.raises(KeyboardInterrupt):
        with signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            steps.append("finished")  # the block finishes whole
    assert steps == ["finished"]
    with pytest.raises(KeyboardInterrupt):
        with signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            os.kill(os.getpid(), signal.SIGINT)  # a second one: at once
            time.sleep(0.05)
            steps.append("not reached")
    assert steps == ["finished"] and signal.getsignal(signal.SIGINT) is \
        signal.default_int_handler


# ------------------------------------------------------ issue 24, the third round's findings
def _run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "vbi", *args], capture_output=True,
                          text=True, timeout=120, **kw)


@pytest.mark.timeout(240)
def test_dev_stdout_onto_a_file_appends_through_the_descriptor(tmp_path):
    """``--csv /dev/stdout >> log`` is ``--csv -`` (written through standard output's
    descriptor: the log keeps its lines); with --json it is refused like ``-``."""
    log = tmp_path / "log.txt"
    log.write_text("previous line\n")
    with open(log, "a") as out:
        done = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end",
                               "0.05", "--csv", "/dev/stdout"], stdout=out,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    text = log.read_text()
    assert text.startswith("previous line\n# vbi table2") and "\nt_s,w_mid" in text
    refused = _run("sweep", "table2", "--t-end", "0.05", "--param", "V", "--values", "10",
                   "--json", "--csv", "/dev/stdout")
    assert refused.returncode == 2 and "both want standard output" in refused.stderr


@pytest.mark.timeout(240)
def test_a_replaced_file_keeps_its_mode_and_a_refused_sweep_leaves_it_alone(tmp_path):
    kept = tmp_path / "kept.csv"
    kept.write_text("KEEP\n")
    kept.chmod(0o640)
    assert _run("simulate", "table2", "--t-end", "0.05", "--csv", str(kept)).returncode == 0
    assert kept.read_text().startswith("# vbi table2") and (kept.stat().st_mode & 0o777) == 0o640
    kept.write_text("KEEP\n")
    done = _run("sweep", "table2", "--t-end", "0.05", "--param", "V", "--values", "10,1000",
                "--csv", str(kept))
    assert done.returncode == 2 and kept.read_text() == "KEEP\n", done.stderr


@pytest.mark.parametrize("make", ["loop", "self", "slash", "closed"])
def test_odd_output_names_are_one_line(tmp_path, make):
    """A loop of links, a link to itself, a name ending in / and a closed standard output:
    one line, never an internal error, nothing made."""
    target = tmp_path / "x.csv"
    if make == "loop":
        os.symlink(tmp_path / "y.csv", target)
        os.symlink(target, tmp_path / "y.csv")
    elif make == "self":
        os.symlink(target, target)
    name = f"{tmp_path / 'newdir'}/" if make == "slash" else str(target)
    csv = "" if make == "closed" else f"--csv '{name}'"
    done = subprocess.run(f"{sys.executable} -m vbi simulate table2 --t-end 0.05 {csv}"
                          f"{' >&-' if make == 'closed' else ' > /dev/null'}", shell=True,
                          stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode in (1, 2) and done.stderr.count("\n") == 1, done.stderr
    assert "internal error" not in done.stderr
    assert not (tmp_path / "newdir").exists()


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: common.check_output(5), "give a file name"),
    (lambda: common.check_output(b"/tmp/x.csv"), "give a file name"),
    (lambda: common.check_output("/tmp/x\0y.csv"), "give a file name"),
    (lambda: common.to_number("x", 10**400), "'x'"),
    (lambda: common.to_number("x", Fraction(10**400)), "'x'"),
    (lambda: load_case("table2", V=10**400), "'V'"),
    (lambda: SolverOptions(dt=10**400), "'dt'"),
    (lambda: simulate("table2", approach=10**400), "'approach'"),
    (lambda: simulate("table2", vehicles=["half-car", "quarter-car"], spacing=1e300),
     "'spacing'"),
    (lambda: sweep("table2", {5: [10]}), "the names are strings"),
    (lambda: sweep("table2", {"V": [10]}, on_row="x"), "on_row must be a function"),
    (lambda: sweep("table2", {"V": [10]}, t_end_rule="x"), "t_end_rule must be a function"),
    (lambda: sweep("table2", {"V": [10]}, speeds=20), "V is swept"),
    (lambda: exceedance(np.array([0.2 + 1j, 0.5])), "'ip'"),
    (lambda: to_integer("seeds", "\u0663"), "'seeds'"),
    (lambda: _vehicles().read_vehicle(type("P", (), {"__fspath__": lambda s: b"x"})()),
     "path must be a file name"),
])
def test_the_third_rounds_api_findings_are_one_line(call, needle):
    with pytest.raises(VbiInputError, match=needle) as info:
        call()
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_running_quantile_is_numpys_and_takes_many_samples():
    rng = np.random.default_rng(7)
    for n, q in itertools.product((1, 2, 5, 40), (0.0, 0.05, 0.5, 0.95, 1.0)):
        x = np.round(rng.random(n), 1)  # ties too
        expected = [np.quantile(x[:k], q) for k in range(1, n + 1)]
        assert np.array_equal(running_quantile(x, q), expected)
    many = rng.random(300_000)  # O(n log n): a fraction of a second, not minutes
    assert running_quantile(many)[-1] == np.quantile(many, 0.95)


def test_a_vehicle_list_may_be_an_array_and_traffic_resolves_names_itself():
    from vbi.solve.traffic import Traffic

    assert vehicles_until_clear("table2", vehicles="half-car", speeds=np.array([20.0])) > 0
    assert Traffic.of(["half-car"]).vehicles[0].name == "half-car"


def test_the_case_vehicle_by_its_library_path_takes_the_case_numbers():
    from vbi.common import data_dir

    path = str(data_dir() / "vehicles" / "half-car.toml")
    a = simulate(load_case("table2").replace(m1=2e4), vehicles=[path], t_end=0.2)
    b = simulate(load_case("table2").replace(m1=2e4), t_end=0.2)
    assert a.summary()["w_mid_peak"] == b.summary()["w_mid_peak"]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("make", ["fifo", "record fifo", "zero", "garbled record", "dot"])
def test_a_cached_kernel_that_is_no_file_is_rebuilt_not_read(tmp_path, make):
    cache = tmp_path / "cache"
    env = {**os.environ, "VBI_CACHE_DIR": "." if make == "dot" else str(cache)}
    cache.mkdir()
    first = subprocess.run([sys.executable, "-m", "vbi.solve.backends"], env=env, cwd=cache,
                           capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr
    lib = next(cache.glob("vbi_kernel-*.so"))
    record = lib.with_suffix(".sha256")
    if make in ("fifo", "zero"):
        lib.unlink()
        os.mkfifo(lib) if make == "fifo" else os.symlink("/dev/zero", lib)
    elif make == "record fifo":
        record.unlink()
        os.mkfifo(record)
    elif make == "garbled record":
        record.write_bytes(bytes(range(200, 256)))
    runs = [subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end",
                            "0.05", "--json"], env=env, cwd=cache, capture_output=True,
                           text=True, timeout=60) for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr
    assert runs[1].stderr == ""  # rebuilt once (or never needed), then trusted


@pytest.mark.timeout(240)
def test_a_vehicle_changing_speed_over_a_long_run_reads_the_road_block_by_block():
    """Points spread over more than the lattice's 200 m are read a block at a time: the
    values are the lattice's (the same as read in one piece where that is allowed)."""
    from vbi.model.road import LATTICE_MAX_SPAN, RoadProfile

    road = RoadProfile(6.4e-5, seed=3)
    x = np.linspace(-150.0, 450.0, 2001)  # 600 m
    whole = [road.interpolated(x[(x >= a) & (x < a + LATTICE_MAX_SPAN / 2)])
             for a in (-150.0, 150.0)]
    height, slope = road.interpolated(x)
    for a, (h, s) in zip((-150.0, 150.0), whole, strict=True):
        at = (x >= a) & (x < a + LATTICE_MAX_SPAN / 2)
        assert np.array_equal(height[at], h) and np.array_equal(slope[at], s)
    out = _run("simulate", "table2", "--accel", "1", "--t-end", "10", "--json")
    assert out.returncode == 0 and json.loads(out.stdout)["crossing_complete"], out.stderr


@pytest.mark.timeout(240)
@pytest.mark.parametrize("make", ["not json", "empty", "list", "no cells", "latin-1",
                                  "fifo", "zero", "folder", "out link", "out fifo",
                                  "out folder", "out empty"])
def test_the_student_edition_reads_only_notebooks_and_writes_only_files(tmp_path, make):
    """A notebook that is none, a pipe or a device is refused naming it, before anything is
    written; a link, a pipe or a folder at a target's name is refused (a link in the output
    to the instructor's notebook would have overwritten the answer key)."""
    from vbi.teach.classroom import student_edition

    src, out = tmp_path / "nb", tmp_path / "out"
    src.mkdir()
    (src / "00_a.ipynb").write_text(json.dumps({"cells": [], "metadata": {}, "nbformat": 4,
                                                "nbformat_minor": 5}))
    bad = src / "99_bad.ipynb"
    content = {"not json": b"{not json", "empty": b"", "list": b"[]", "latin-1": b"\xe4\xf6",
               "no cells": b'{"metadata": {}, "nbformat": 4, "nbformat_minor": 5}'}
    if make in content:
        bad.write_bytes(content[make])
    elif make == "fifo":
        os.mkfifo(bad)
    elif make == "zero":
        os.symlink("/dev/zero", bad)
    elif make == "folder":
        bad.mkdir()
    else:
        out.mkdir()
        there = out / "00_a.ipynb"
        if make == "out link":
            os.symlink(src / "00_a.ipynb", there)
        elif make == "out fifo":
            os.mkfifo(there)
        elif make == "out folder":
            there.mkdir()
    key = (src / "00_a.ipynb").read_bytes()
    with pytest.raises(VbiInputError) as info:
        student_edition(src, "" if make == "out empty" else out)
    assert "\n" not in str(info.value)
    assert (src / "00_a.ipynb").read_bytes() == key
    assert not (out / "00_a.ipynb").is_file() or make == "out link"


@pytest.mark.parametrize("make", ["figures file", "build file", "build over notebooks"])
def test_reproduce_refuses_folders_it_cannot_use_before_any_work(tmp_path, make):
    from vbi.reproduce import reproduce

    nb = tmp_path / "same" / "notebooks"
    nb.mkdir(parents=True)
    empty = json.dumps({"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5})
    (nb / "a.ipynb").write_text(empty)
    (tmp_path / "afile").write_text("")
    kw = {"figures file": {"figures": tmp_path / "afile"},
          "build file": {"build": tmp_path / "afile"},
          "build over notebooks": {"build": tmp_path / "same"}}[make]
    with pytest.raises(VbiInputError, match="--figures|--build"):
        reproduce(nb, **{"build": tmp_path / "b", "figures": tmp_path / "f",
                         "report": tmp_path / "r.md", **kw})
    assert (nb / "a.ipynb").read_text() == empty and not (tmp_path / "r.md").exists()


# ------------------------------------------------------ issue 24, the fourth round's findings
_HUGE = 10**5000  # more digits than Python prints (4300)


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: common.to_number("x", _HUGE), "more than 4300 digits"),
    (lambda: common.to_number("x", Fraction(_HUGE, 3)), "more than 4300 digits"),
    (lambda: common.to_number("x", np.timedelta64(5, "s")), "timedelta64"),
    (lambda: load_case("table2", V=_HUGE), "'V'"),
    (lambda: _vehicles().with_value(_vehicles().load_vehicle("half-car"), "body.mass",
                                    _HUGE), "over 4300-digit integer"),
    (lambda: monte_carlo([20], _HUGE), "about 10\\^5000 runs"),
    (lambda: exceedance([10**400, 0.1]), "'ip'"),
    (lambda: exceedance(np.ma.array([0.1, 0.5], mask=[0, 1])), "masked"),
    (lambda: exceedance(np.array([True, False])), "array of bool"),
    (lambda: exceedance(np.array(["2020-01-01"], dtype="datetime64[D]")), "datetime64"),
    (lambda: running_quantile(np.ma.array([1.0, 100.0], mask=[0, 1])), "masked"),
    (lambda: sweep("table2", {"V": np.array(10.0)}), "must be a list"),
    (lambda: sweep("table2", {"V": [10]}, seeds=np.array(0)), "must be a list"),
    (lambda: vbi.solve.traffic.Traffic.of(["x"], resolve=lambda n: "half-car"),
     "not a vehicle description"),
    (lambda: common.write_output(5, lambda fh: fh.write("x")), "a file name and a function"),
    (lambda: common.write_output("/tmp/x.csv", None), "a file name and a function"),
])
def test_the_fourth_rounds_api_findings_are_one_line(call, needle):
    import vbi.solve.traffic  # noqa: F401 (the lambda above reads it)

    with pytest.raises(VbiInputError, match=needle) as info:
        call()
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_output_names_that_are_no_descriptor_or_a_socket_and_a_stray_partial(tmp_path):
    import socket

    huge = _run("simulate", "table2", "--t-end", "0.05", "--csv", "/dev/fd/99999999999999")
    assert huge.returncode in (1, 2) and "internal error" not in huge.stderr, huge.stderr
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "sock"))
    try:
        out = _run("simulate", "table2", "--t-end", "0.05", "--csv", str(tmp_path / "sock"))
    finally:
        sock.close()
    assert out.returncode == 2 and "is a socket" in out.stderr, out.stderr
    (tmp_path / ".vbi-0123456789abcdef.partial").write_text("from a killed run")
    kept = _run("simulate", "table2", "--t-end", "0.05", "--csv", str(tmp_path / "a.csv"))
    assert kept.returncode == 0 and (tmp_path / "a.csv").read_text().startswith("# vbi")
    assert not list(tmp_path.glob(".vbi-*.partial"))[1:]  # only the stray one is left


def test_a_relative_vehicle_file_is_the_one_in_this_folder(tmp_path, monkeypatch):
    """Two folders with a file of one name, size and time (cp -p): each is read as itself."""
    from vbi.common import data_dir
    from vbi.vehicles import read_vehicle

    text = (data_dir() / "vehicles" / "quarter-car.toml").read_text()
    masses = []
    for folder, first in (("a", "Q"), ("b", "X")):  # the same size, another description
        (tmp_path / folder).mkdir()
        path = tmp_path / folder / "twin.toml"
        path.write_text(text.replace('description = "Q', f'description = "{first}', 1))
        os.utime(path, ns=(10**18, 10**18))
        monkeypatch.chdir(tmp_path / folder)
        masses.append(read_vehicle("twin.toml").description[0])
    assert masses == ["Q", "X"]


def test_integer_settings_in_a_sweep_are_integers_written_as_one_and_own_fields_sweep():
    from vbi.model.options import parse_values

    assert parse_values("n_modes", "3,5") == [3, 5]
    for bad in ("3.0", "\u0663"):
        with pytest.raises(VbiInputError, match="n_modes"):
            parse_values("n_modes", bad)
    by_field = sweep("table2", {"half-car.body.mass": [2e4]}, t_end=0.2, progress=False)
    by_alias = sweep("table2", {"m1": [2e4]}, t_end=0.2, progress=False)
    assert by_field[0]["w_mid_peak"] == by_alias[0]["w_mid_peak"]


@pytest.mark.timeout(180)
@pytest.mark.parametrize("compiler", ["fifo", "garbage", "dies at load"])
def test_a_compiler_that_makes_no_library_leaves_one_warning(tmp_path, compiler):
    script = tmp_path / "cc"
    body = {"fifo": 'out=""; while [ $# -gt 0 ]; do [ "$1" = -o ] && out="$2"; shift; done; '
                    'mkfifo "$out"',
            "garbage": "printf '\\xf0\\x28 bad' >&2; exit 1",
            "dies at load": 'exec cc -fsanitize=address "$@"'}[compiler]  # ASan's runtime
    script.write_text(f"#!/bin/bash\n{body}\n")
    script.chmod(0o755)
    env = {**os.environ, "VBI_CACHE_DIR": str(tmp_path / "cache"), "CC": str(script)}
    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.05",
                          "--json"], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and json.loads(out.stdout)["steps"] == 50, out.stderr
    assert out.stderr.count("\n") == 1 and "NumPy reference loop" in out.stderr, out.stderr


@pytest.mark.parametrize("make", ["no end", "nested", "deep"])
def test_a_notebook_with_a_broken_solution_block_is_refused_naming_it(tmp_path, make):
    from vbi.teach.classroom import student_edition

    (tmp_path / "nb").mkdir()
    lines = {"no end": ["### BEGIN SOLUTION\n", "answer = 1\n"],
             "nested": ["### BEGIN SOLUTION\n", "### BEGIN SOLUTION\n", "answer = 1\n",
                        "### END SOLUTION\n"]}.get(make)
    cell = {"cell_type": "code", "execution_count": None, "id": "a1", "outputs": [],
            "metadata": {"nbgrader": {"solution": True, "grade": False, "locked": False,
                                      "schema_version": 3, "grade_id": "x"}},
            "source": lines}
    text = "[" * 100_000 + "]" * 100_000 if make == "deep" else json.dumps(
        {"cells": [cell], "metadata": {}, "nbformat": 4, "nbformat_minor": 5})
    (tmp_path / "nb" / "01.ipynb").write_text(text)
    with pytest.raises(VbiInputError, match="01.ipynb") as info:
        student_edition(tmp_path / "nb", tmp_path / "out")
    assert "\n" not in str(info.value)


def test_a_seed_of_5000_digits_and_a_double_minus_alias_are_refused(tmp_path):
    from vbi.common import data_dir
    from vbi.vehicles import read_vehicle

    with pytest.raises(ParameterError, match="at most 4300 digits"):
        to_integer("seed", "1" * 5000)
    text = (data_dir() / "vehicles" / "half-car.toml").read_text()
    assert 'e1 = "-rear axle.position"' in text
    bad = tmp_path / "hc.toml"
    bad.write_text(text.replace('e1 = "-rear axle.position"', 'e1 = "--rear axle.position"'))
    with pytest.raises(VbiInputError, match="--rear axle.position"):
        read_vehicle(bad)


# ------------------------------------------------------ issue 24, the fifth round's findings
def test_an_output_that_is_an_input_of_the_run_is_refused(tmp_path):
    """--csv onto the run's vehicle file, --report onto a notebook it runs, a name ending
    in /. : refused before any work (the vehicle file and the notebook were replaced)."""
    from vbi.common import data_dir
    from vbi.reproduce import reproduce

    own = tmp_path / "my.toml"
    own.write_text((data_dir() / "vehicles" / "quarter-car.toml").read_text())
    before = own.read_text()
    for command in ("simulate", "sweep"):
        out = _run(command, "table2", "--t-end", "0.05", "--vehicles", str(own), "--csv",
                   str(own), *(["--param", "V", "--values", "10"] if command == "sweep" else []))
        assert out.returncode == 2 and "which this run reads" in out.stderr, out.stderr
    assert own.read_text() == before
    nb = tmp_path / "nb"
    nb.mkdir()
    (nb / "a.ipynb").write_text(json.dumps({"cells": [], "metadata": {}, "nbformat": 4,
                                            "nbformat_minor": 5}))
    with pytest.raises(VbiInputError, match="which this run reads"):
        reproduce(nb, tmp_path / "b", tmp_path / "f", nb / "a.ipynb")
    (tmp_path / "ex.csv").write_text("KEEP")
    out = _run("simulate", "table2", "--t-end", "0.05", "--csv", f"{tmp_path / 'ex.csv'}/.")
    assert out.returncode == 2 and (tmp_path / "ex.csv").read_text() == "KEEP"
    (nb / "b.ipynb").write_text("# not json")
    with pytest.raises(VbiInputError, match="b.ipynb is not a notebook"):
        reproduce(nb, tmp_path / "b", tmp_path / "f", tmp_path / "r.md")


@pytest.mark.timeout(120)
def test_a_sigterm_while_reproduce_runs_a_notebook_is_one_line(tmp_path):
    nb = tmp_path / "nb"
    nb.mkdir()
    cell = {"cell_type": "code", "execution_count": None, "id": "s", "metadata": {},
            "outputs": [], "source": ["import time\n", "time.sleep(30)"]}
    (nb / "slow.ipynb").write_text(json.dumps({"cells": [cell], "metadata": {}, "nbformat": 4,
                                               "nbformat_minor": 5}))
    proc = subprocess.Popen([sys.executable, "-m", "vbi", "reproduce", "--notebooks", str(nb),
                             "--build", str(tmp_path / "b"), "--figures", str(tmp_path / "f"),
                             "--report", str(tmp_path / "r.md")], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(8)  # the kernel is up and running the cell
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    lines = [line for line in err.splitlines() if line.strip() and "notebooks:" not in line]
    assert proc.returncode in (130, 143) and len(lines) == 1 and "interrupted" in lines[0], err


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: vbi.solve.traffic.Traffic.of(None), "a name, a description or a list"),
    (lambda: vbi.solve.traffic.Traffic.of(5), "a name, a description or a list"),
    (lambda: vbi.solve.traffic.Traffic.of(["x"], resolve=5), "resolve must be a function"),
])
def test_the_fifth_rounds_api_findings_are_one_line(call, needle):
    import vbi.solve.traffic  # noqa: F401 (the lambdas read it)

    with pytest.raises(VbiInputError, match=needle):
        call()


# ------------------------------------------------------ issue 24, the sixth round's findings
@pytest.mark.timeout(240)
def test_a_folder_that_is_not_there_and_the_workbooks_data_are_no_output(tmp_path):
    """"nodir/../x" is resolved by the file system (no such folder: refused, as a shell's
    > is), not as text, which replaced x; the workbook's data files (the case's half-car,
    a library vehicle) are inputs of every run, never its output."""
    from vbi.common import data_dir

    own = tmp_path / "w.toml"
    own.write_text((data_dir() / "vehicles" / "quarter-car.toml").read_text())
    (tmp_path / "x.csv").write_text("KEEP")
    library = data_dir() / "vehicles" / "half-car.toml"
    before = library.read_bytes()
    for target, needle in [(f"{tmp_path}/nodir/../w.toml", "does not exist"),
                           (f"{tmp_path}/nodir/../x.csv", "does not exist"),
                           (f"{tmp_path}/x.csv/../y.csv", "does not exist"),
                           (str(library), "which this run reads"),
                           (str(data_dir() / "cases" / "table2.toml"), "which this run reads")]:
        out = _run("simulate", "table2", "--t-end", "0.05", "--vehicles", str(own), "--csv",
                   target)
        assert out.returncode == 2 and needle in out.stderr, (target, out.stderr)
        assert out.stderr.count("\n") == 1
    assert own.read_text().startswith((data_dir() / "vehicles" / "quarter-car.toml")
                                      .read_text()[:20])
    assert (tmp_path / "x.csv").read_text() == "KEEP" and not (tmp_path / "y.csv").exists()
    assert library.read_bytes() == before


@pytest.mark.parametrize("name", ["/dev/fd/9", "/proc/self/fd/8"])
def test_a_descriptor_that_is_not_open_is_refused_before_the_run(name):
    out = _run("simulate", "table2", "--t-end", "0.05", "--csv", name)
    assert out.returncode == 2 and "is not open" in out.stderr and "--csv" in out.stderr


@pytest.mark.timeout(120)
def test_a_device_nothing_reads_is_bounded_and_a_signal_acts_while_it_waits(monkeypatch):
    """--csv /dev/ptmx (a terminal's master nobody reads) blocked forever: a write through
    a device or a pipe that finds no room for PIPE_WAIT s is one line, exit 1; a SIGTERM
    while it waits ends the run at once (143)."""
    if not os.path.exists("/dev/ptmx"):
        pytest.skip("no /dev/ptmx here")
    probe = ("import sys, vbi.common as c; c.PIPE_WAIT = 1.0\n"
             "from vbi.__main__ import console; sys.argv[0] = 'vbi'; sys.exit(console())")
    cmd = [sys.executable, "-c", probe, "simulate", "table2", "--t-end", "0.5", "--csv",
           "/dev/ptmx"]
    start = time.monotonic()
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "nothing reads it" in out.stderr, out.stderr
    assert out.stderr.count("\n") == 1 and time.monotonic() - start < 30
    probe = probe.replace("PIPE_WAIT = 1.0", "PIPE_WAIT = 60.0")
    proc = subprocess.Popen([cmd[0], "-c", probe, *cmd[3:]], stderr=subprocess.PIPE,
                            text=True)
    time.sleep(4)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=30)[1]
    assert proc.returncode == 143 and "interrupted by SIGTERM" in err, err


def test_a_full_disk_keeps_the_sweeps_whole_rows(tmp_path, monkeypatch, capsys):
    """A row that does not fit (ENOSPC on its write) is cut off: the file keeps its whole
    rows and the line says how many (was: half a row left at the end)."""
    import errno

    import vbi.cli as cli

    real, calls = os.write, []

    def full_after_two(fd, data):
        if fd == getattr(full_after_two, "fd", None):
            calls.append(len(data))
            if len(calls) == 3:
                real(fd, data[: len(data) // 3])  # a part of the row reaches the disk
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    opened = cli._RowFile.__init__

    def remember(self, target):
        opened(self, target)
        full_after_two.fd = self.fd

    monkeypatch.setattr(cli._RowFile, "__init__", remember)
    monkeypatch.setattr(cli.os, "write", full_after_two)
    csv = tmp_path / "sw.csv"
    assert main(["sweep", "table2", "--t-end", "0.05", "--param", "V", "--values",
                 "10,20,30,40", "--csv", str(csv)]) == 1
    err = capsys.readouterr().err
    assert "No space left on device after 2 rows" in err and err.count("\n") == 1
    lines = csv.read_text().splitlines()
    assert len(lines) == 3 and {line.count(",") for line in lines} == {lines[0].count(",")}


def test_a_run_larger_than_half_the_memory_is_refused_whatever_the_step_cap():
    out = _run("simulate", "table2", "--json", "--t-end", "1e5", "--dt", "1e-4",
               "--max-steps", "1000000000")
    assert out.returncode == 2 and "more than half of this machine's" in out.stderr


@pytest.mark.parametrize(("args", "needle"), [
    (["simulate", "table2", "--seed", "1_000"], "--seed 1_000 is not allowed"),
    (["simulate", "table2", "--modes", "0_3"], "--modes 0_3 is not allowed"),
    (["sweep", "table2", "--param", "V", "--values", "10", "--seeds", "1_0"],
     "--seeds 1_0 is not allowed"),
    (["sweep", "table2", "--param", "V", "--values", "10", "--max-runs", "2.0"],
     "--max-runs 2.0 is not allowed"),
    (["sweep", "table2", "--param", "seed", "--values", "1_0"], "'seed' = '1_0'"),
    (["simulate", "table2", "--vehicles", "quarter-car,half-car", "--seed-offsets", "1e0,0"],
     "--seed-offsets 1e0 is not allowed"),
    (["simulate", "table2", "--vehicles", "quarter-car,half-car", "--seed-offsets", "٣,0"],
     "--seed-offsets ٣ is not allowed"),
    (["simulate", "table2", "--vehicles", "quarter-car,half-car", "--seed-offsets",
      "4294967296,0"], "--seed-offsets 4294967296 is not allowed"),
    (["simulate", "moving-force", "--speeds", "20"], "speeds (--speeds on the command"),
    (["simulate", "moving-mass", "--accel", "1"], "accel (--accel on the command"),
    (["sweep", "table2", "--param", "V", "--values", "10:20:5,30"], "mixes a range"),
])
def test_integers_written_otherwise_and_flags_named_as_typed(args, needle, capsys):
    assert main([*args, "--t-end", "0.05"]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: simulate("table2", Scenario(model="linear"), t_end=0.1, model="local"),
     "both set model"),
    (lambda: simulate("table2", options=SolverOptions(dt=0.001), dt=0.0005, t_end=0.1),
     "both set dt"),
    (lambda: sweep("table2", {"V": [10]}, t_end=0.05, t_end_rule=lambda c: 0.1,
                   progress=False), "not both"),
    (lambda: simulate("table2", vehicles={"quarter-car", "half-car"}, t_end=0.1),
     "has no order"),
    (lambda: monte_carlo([20.0], 1, models=[]), "at least one beam model"),
    (lambda: monte_carlo([20.0], 1, settings=[]), "at least one"),
])
def test_the_sixth_rounds_api_findings_are_one_line(call, needle):
    with pytest.raises(VbiInputError, match=needle):
        call()


def test_numpy_booleans_and_decimals_are_what_they_say():
    from decimal import Decimal

    assert Scenario(unilateral=np.bool_(True)).unilateral is True
    assert SolverOptions(dt=Decimal("0.001")).dt == 0.001
    same = simulate("table2", Scenario(model="linear"), t_end=0.1, model="linear")
    assert same.summary()["model"] == "linear"  # the same value twice is no conflict
    assert simulate("moving-mass", inertia=np.bool_(False), t_end=0.1).summary()


def test_the_student_edition_refuses_odd_metadata_and_a_loop_of_links(tmp_path, capsys):
    nb = tmp_path / "nb"
    nb.mkdir()
    cell = {"cell_type": "code", "source": "x = 1", "metadata": {"nbgrader": "yes"},
            "outputs": [], "execution_count": None, "id": "a1"}
    (nb / "a.ipynb").write_text(json.dumps({"cells": [cell], "metadata": {}, "nbformat": 4,
                                            "nbformat_minor": 5}))
    assert main(["student", "--notebooks", str(nb), "--out", str(tmp_path / "s")]) == 2
    assert "metadata 'nbgrader' must be a mapping" in capsys.readouterr().err
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    assert main(["student", "--notebooks", str(nb), "--out", str(loop)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "loop of symbolic links" in err


@pytest.mark.timeout(180)
def test_a_spoiled_kernel_that_cannot_be_rebuilt_is_one_warning(tmp_path):
    """A spoiled record in a cache whose folder cannot be written: one line (what is wrong
    and why it stays so), not "rebuilding" and then "cannot build"."""
    from vbi.solve import backends

    cache = tmp_path / "cache"
    env = {**os.environ, "VBI_CACHE_DIR": str(cache)}
    run = [sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.05"]
    assert subprocess.run(run, capture_output=True, env=env, timeout=120).returncode == 0
    record = next(cache.glob("*.sha256"))
    record.write_text("0 spoiled\n")
    fake_cc = tmp_path / "cc"  # the rebuild fails: as a read-only folder makes it fail
    fake_cc.write_text("#!/bin/sh\necho 'Permission denied' >&2\nexit 1\n")
    fake_cc.chmod(0o755)
    lib = next(cache.glob("*.so"))
    env["CC"] = str(fake_cc)
    probe = ("import sys, vbi.solve.backends as b\nb.library_path = lambda cc=None: "
             f"b.Path({str(lib)!r})\nfrom vbi.cli import main; sys.exit(main(sys.argv[1:]))")
    out = subprocess.run([sys.executable, "-c", probe, *run[3:]], capture_output=True,
                         text=True, env=env, timeout=120)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 0 and len(lines) == 1, out.stderr
    assert "rebuilding it failed" in lines[0] and "NumPy" in lines[0]
    assert backends.MAX_LIBRARY_BYTES  # the module the probe patched


# ------------------------------------------------------ issue 24, the seventh round's findings
def test_the_package_s_own_files_are_no_output():
    """--csv onto vbi/vehicles/_generated.py replaced it, and every later command was a
    traceback: a file inside the package is refused (its data files were already)."""
    from vbi.common import data_dir

    package = data_dir().parent / "vbi" if (data_dir().parent / "vbi").is_dir() else \
        __import__("pathlib").Path(vbi.__file__).parent
    for target in (package / "vehicles" / "_generated.py", package / "solve" / "kernel.c",
                   package / "new.csv"):
        before = target.read_bytes() if target.exists() else None
        out = _run("simulate", "table2", "--t-end", "0.05", "--csv", str(target))
        assert out.returncode == 2 and "inside the vbi package" in out.stderr, out.stderr
        assert (target.read_bytes() if target.exists() else None) == before


def test_a_full_disk_behind_a_descriptor_keeps_whole_rows(tmp_path, monkeypatch, capsys):
    """The sweep's rows to an open descriptor (as to standard output) are written whole
    or cut back (a regular file behind it), with the count (was: half a row, no count)."""
    import errno

    import vbi.cli as cli

    real, calls = os.write, []
    opened = cli._RowFile.__init__

    def remember(self, target=None, fd=None):
        opened(self, target, fd)
        calls.append(self.fd)

    def full(fd, data):
        if calls and fd == calls[0]:
            calls.append(len(data))
            if len(calls) == 4:
                real(fd, data[: len(data) // 2])
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(cli._RowFile, "__init__", remember)
    monkeypatch.setattr(cli.os, "write", full)
    path = tmp_path / "fd.csv"
    with open(path, "w") as fh:
        number = fh.fileno()
        code = main(["sweep", "table2", "--t-end", "0.05", "--param", "V", "--values",
                     "10,20,30,40", "--csv", f"/dev/fd/{number}"])
    assert code == 1
    err = capsys.readouterr().err
    assert f"descriptor {number}" in err and "after 2 rows" in err, err
    lines = path.read_text().splitlines()
    assert len(lines) == 3 and len({line.count(",") for line in lines}) == 1


@pytest.mark.parametrize(("args", "needle"), [
    (["--vehicles", "quarter-car,half-car", "--accel", "-2,"], "--accel '-2,': an empty item"),
    (["--vehicles", "quarter-car,half-car", "--direction", "-1,,1"], "an empty item"),
    (["--vehicles", "quarter-car,half-car", "--seed-offsets", "1,"], "--seed-offsets '1,'"),
    (["--vehicles", "half-car", "--speeds", "20", "--set", "V=30"], "both give the speed"),
    (["--set", "V=20", "--set", "V=30"], "V is given twice"),
])
def test_lists_with_an_empty_item_and_two_speeds_are_named(args, needle, capsys):
    assert main(["simulate", "table2", "--t-end", "0.05", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: vbi.model.params.Table2Case(beam="x", vehicle=None, V=20.0, Sn0=1e-6),
     "'beam' = 'x'"),
    (lambda: vbi.model.params.MovingForceCase(beam="beam", F=1e5, V=10.0), "a Beam"),
    (lambda: vbi.model.params.Table2Case(beam=load_case("table2").beam,
                                         vehicle=vbi.vehicles.load_vehicle("quarter-car"),
                                         V=20.0, Sn0=1e-6), "vehicles=\\[...\\]"),
    (lambda: vbi.model.galerkin.galerkin_system("local", 3, "beam"), "beam must be"),
    (lambda: simulate("table2", seed=10**5000, t_end=0.1), "at most 4000 digits"),
    (lambda: Scenario(damping="rayleigh", damping_ratio=0.02, rayleigh_modes=(1, 10**400)),
     "from 1 to 50"),
    (lambda: vbi.case_entries("table2", include_derived="no"), "True or False"),
    (lambda: monte_carlo([20.0], 1, models=["linear"], case="moving-force"), "has no road"),
])
def test_the_seventh_rounds_api_findings_are_one_line(call, needle):
    import vbi.model.galerkin  # noqa: F401 (the lambdas read them)
    import vbi.model.params  # noqa: F401
    import vbi.vehicles  # noqa: F401

    with pytest.raises(VbiInputError, match=needle):
        call()


def test_a_zero_d_array_is_a_number():
    assert SolverOptions(dt=np.array(0.001)).dt == 0.001


@pytest.mark.timeout(180)
def test_a_cached_file_that_does_not_load_is_rebuilt_in_the_same_run(tmp_path):
    """Text under the kernel's name with a record that matches it: one warning, rebuilt
    at once (was: two runs, two warnings, the second with the wrong reason)."""
    from vbi.solve import backends

    env = {**os.environ, "VBI_CACHE_DIR": str(tmp_path)}
    run = [sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.05"]
    assert subprocess.run(run, capture_output=True, env=env, timeout=120).returncode == 0
    library = next(tmp_path.glob("*.so"))
    library.write_text("not a library\n")
    library.with_suffix(".sha256").write_text(backends._digest(library))
    first = subprocess.run(run, capture_output=True, text=True, env=env, timeout=120)
    lines = first.stderr.strip().splitlines()
    assert first.returncode == 0 and len(lines) == 1 and "did not load" in lines[0], lines
    assert "rebuilt it" in lines[0] and backends._verified(library)
    again = subprocess.run(run, capture_output=True, text=True, env=env, timeout=120)
    assert again.returncode == 0 and again.stderr == ""


# ------------------------------------------------------ issue 24, the eighth round's findings
@pytest.mark.parametrize("args", [
    ["simulate", "table2", "--vehicle", "quarter-car", "--vehicles", "half-car"],
    ["simulate", "table2", "--t-end", "0.1", "--t-end", "0.2"],
    ["simulate", "table2", "--csv", "a.csv", "--csv", "b.csv"],
    ["simulate", "table2", "--seed", "1", "--seed", "2"],
    ["sweep", "table2", "--param", "V", "--values", "10", "--max-runs", "5", "--max-runs", "6"],
    ["student", "--out", "o2", "--out", "o3"],
])
def test_an_option_given_twice_is_refused_not_the_last_kept(args, capsys, tmp_path,
                                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(args)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "the option is given twice" in err, err
    assert not list(tmp_path.iterdir())


def test_outputs_onto_what_the_workbook_reads_are_refused(tmp_path, capsys):
    """A new file in the vehicle library (it broke `vbi vehicles`), the cached kernel,
    the student edition inside the package, standard output open on the run's vehicle."""
    from vbi.common import data_dir
    from vbi.solve.backends import library_path

    for target in (data_dir() / "vehicles" / "zz-new.toml", library_path()):
        out = _run("simulate", "table2", "--t-end", "0.05", "--csv", str(target))
        assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert not (data_dir() / "vehicles" / "zz-new.toml").exists()
    assert main(["student", "--notebooks", str(data_dir().parent / "notebooks"), "--out",
                 str(data_dir().parent / "vbi" / "teach" / "stud")]) == 2
    assert "inside the vbi package" in capsys.readouterr().err
    own = tmp_path / "v.toml"
    own.write_text((data_dir() / "vehicles" / "quarter-car.toml").read_text())
    with open(own, "r+") as fh:
        done = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end",
                               "0.05", "--vehicles", str(own), "--csv", "-"], stdout=fh,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 2 and "which this run reads" in done.stderr
    assert own.read_text() == (data_dir() / "vehicles" / "quarter-car.toml").read_text()


@pytest.mark.parametrize(("args", "needle"), [
    (["sweep", "table2", "--param", "V", "--values", "10:11:5e-324"], "more than 10^300"),
    (["sweep", "table2", "--param", "seed", "--values", "0.0:3.0:1"], "'seed' = '0.0'"),
    (["simulate", "table2", "--vehicle", "quarter-car", "--spacing", "5"], "one vehicle"),
])
def test_the_eighth_rounds_command_lines_are_one_line(args, needle, capsys):
    assert main([*args, "--t-end", "0.05"]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


@pytest.mark.parametrize(("call", "needle"), [
    (lambda: sweep("table2", {"model": ["linear"]}, Scenario(model="local"), t_end=0.05,
                   progress=False), "model is swept and the Scenario sets it"),
    (lambda: sweep("table2", {"n_modes": [2]}, options=SolverOptions(n_modes=4),
                   t_end=0.05, progress=False), "n_modes is swept"),
    (lambda: sweep("table2", {"V": [10]}, progress="no"), "progress must be True or False"),
    (lambda: vbi.case_entries(["table2"]), "case name must be a string"),
])
def test_the_eighth_rounds_api_findings_are_one_line(call, needle):
    with pytest.raises(VbiInputError, match=needle):
        call()


def test_a_very_long_cache_folder_is_a_warning_not_an_internal_error(tmp_path):
    env = {**os.environ, "VBI_CACHE_DIR": str(tmp_path / ("d/" * 2000))}
    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end",
                          "0.05"], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0 and "more than a path may be" in out.stderr, out.stderr


@pytest.mark.timeout(120)
def test_a_descriptor_on_a_pipe_nobody_reads_is_bounded_and_a_signal_acts(tmp_path):
    """--csv /dev/fd/3 on a pipe whose reader sleeps: a SIGTERM ends the sweep (143, one
    line) when the row's bounded write gives up (a row is written whole or not at all, so
    the signal waits for it, at most PIPE_WAIT s), not when the reader wakes (was: 45 s)."""
    read, write = os.pipe()
    cmd = [sys.executable, "-m", "vbi", "sweep", "table2", "--t-end", "0.02", "--param", "V",
           "--values", "10:80:0.25", "--csv", f"/dev/fd/{write}"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, pass_fds=(write,))
    os.close(write)
    time.sleep(6)
    start = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    os.close(read)
    assert proc.returncode == 143 and "interrupted" in err
    assert time.monotonic() - start < common.PIPE_WAIT + 5
