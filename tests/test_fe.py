"""The Galerkin models against an independent corotational finite-element beam
(OpenSeesPy). Skipped, with the reason, where openseespy cannot be imported."""

import numpy as np
import pytest

from vbi import VbiInputError, load_case
from vbi.model.galerkin import galerkin_system
from vbi.solve.problems import MovingForceProblem
from vbi.solve.solver import simulate
from vbi.solve.static import static_crossing

try:
    from vbi.studies import fe

    fe.opensees()
except VbiInputError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(f"FE check skipped: {exc}", allow_module_level=True)

BEAM = load_case("table2").beam.replace(P_ratio=0.0, eta=0.0)  # undamped, no prestress
R = BEAM.radius_of_gyration


def _galerkin_static(model, F, n=9):
    problem = MovingForceProblem(galerkin_system(model, n, BEAM), V=1.0, t0=0.0, t_end=1.0,
                                 F=F)
    return -static_crossing(problem, np.array([BEAM.L / 2]))["peak"]


def test_integrated_model_is_the_immovable_end_beam_static():
    """At 2 MN (midspan deflection ~1.4 r) the integrated model and the corotational beam
    with immovable ends agree to 0.5 %; the local model is 6 % stiffer."""
    w_fe = fe.static_midspan(fe.FEBeam.from_beam(BEAM, elements=40), [2e6])[0]
    assert abs(w_fe) > R
    assert _galerkin_static("integrated", 2e6) == pytest.approx(w_fe, rel=5e-3)
    assert abs(_galerkin_static("local", 2e6)) < 0.96 * abs(w_fe)


def test_local_model_is_the_beam_with_axial_displacement_fixed_everywhere():
    w_fixed = fe.static_midspan(fe.FEBeam.from_beam(BEAM, elements=40, axial_fixed=True),
                                [2e6])[0]
    assert _galerkin_static("local", 2e6) == pytest.approx(w_fixed, rel=5e-3)


def test_linear_fe_and_linear_galerkin_agree_under_a_small_load():
    w_fe = fe.static_midspan(fe.FEBeam.from_beam(BEAM, elements=40), [1e3])[0]
    exact = -1e3 * BEAM.L**3 / (48 * BEAM.EI)
    assert w_fe == pytest.approx(exact, rel=1e-4)
    assert _galerkin_static("linear", 1e3, n=25) == pytest.approx(exact, rel=1e-3)


def test_linear_fe_is_the_linear_beam_at_any_load():
    """With OpenSees' small-displacement transformation the FE beam is linear: at 4 MN
    (a deflection of ~4 r, where the corotational beam is half as soft) it still gives
    F L^3/(48 EI), and so does the linear Galerkin model; a 2 MN force crossing at 15 m/s
    gives the same midspan history in both within 1 % of the peak."""
    linear = fe.FEBeam.from_beam(BEAM, elements=40, linear=True)
    w_fe = fe.static_midspan(linear, [4e6])[0]
    exact = -4e6 * BEAM.L**3 / (48 * BEAM.EI)
    assert abs(exact) > 4 * R
    assert w_fe == pytest.approx(exact, rel=1e-4)
    assert _galerkin_static("linear", 4e6, n=25) == pytest.approx(exact, rel=1e-3)
    case = load_case("moving-force", P_ratio=0.0, eta=0.0, F=2e6, V=15.0)
    r = simulate(case, model="linear", n_modes=9, dt=1e-3, static=False)
    w_dyn = fe.moving_force_midspan(linear, case.F, case.V, r.t)
    assert np.max(np.abs(r.midspan - w_dyn)) < 0.01 * np.max(np.abs(w_dyn))


def test_moving_force_history_integrated_vs_fe():
    """A 2 MN force crossing at 15 m/s: the whole midspan history of the integrated model
    is within 1 % (of the peak) of the corotational FE beam; linear Galerkin against the
    FE beam under a small force within 1 % too."""
    case = load_case("moving-force", P_ratio=0.0, eta=0.0, F=2e6, V=15.0)
    r = simulate(case, model="integrated", n_modes=9, dt=1e-3, static=False)
    w_fe = fe.moving_force_midspan(fe.FEBeam.from_beam(case.beam, elements=40), case.F,
                                   case.V, r.t)
    assert np.max(np.abs(r.midspan - w_fe)) < 0.01 * np.max(np.abs(w_fe))
    small = case.replace(F=1e3)
    lin = simulate(small, model="linear", n_modes=9, dt=1e-3, static=False)
    w_small = fe.moving_force_midspan(fe.FEBeam.from_beam(case.beam, elements=40), 1e3,
                                      case.V, lin.t)
    assert np.max(np.abs(lin.midspan - w_small)) < 0.01 * np.max(np.abs(w_small))


def test_fe_inputs():
    with pytest.raises(VbiInputError, match="must be even"):
        fe.static_midspan(fe.FEBeam.from_beam(BEAM, elements=15), [1e3])
