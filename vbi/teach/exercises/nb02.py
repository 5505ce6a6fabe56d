"""Exercises of notebook 02 (validation 1: a mass crossing a beam, Fig. 4)."""

from __future__ import annotations

import math

from vbi.teach.exercises import Exercise, Mistake, register

#: the damping of exercise 02.1, 1/s
CD_02_1 = 6.0
#: the speed of exercise 02.2, m/s
V_02_2 = 20.0


def _case(**overrides):
    from vbi.model.cases import load_case

    return load_case("moving-mass").replace(**overrides) if overrides else load_case("moving-mass")


def _peak_under_load(case, **options) -> float:
    """Largest deflection under the load, positive down (m), with the notebook's settings."""
    from vbi.solve.solver import simulate

    wc, _ = simulate(case, static=False, **options).contact_deflection()
    return float(-wc.min())


# ------------------------------------------------------ 02.1: the peak at another damping
def _peak_02_1() -> float:
    return _peak_under_load(_case(Cd=CD_02_1), n_modes=3)


def _peak_midspan_02_1() -> float:
    from vbi.solve.solver import simulate

    return float(-simulate(_case(Cd=CD_02_1), n_modes=3, static=False).midspan.min())


def _interpolated_02_1() -> float:
    """Linear interpolation between the table's C_d = 2 and 9 rows."""
    p2, p9 = (_peak_under_load(_case(Cd=cd), n_modes=3) for cd in (2.0, 9.0))
    return p2 + (CD_02_1 - 2.0) / (9.0 - 2.0) * (p9 - p2)


register(Exercise(
    id="02.1", title="the peak under the mass at another damping", kind="compute",
    answer=_peak_02_1, unit="m",
    rel_tol=0.02,
    tol_reason="three modes with the default step and the converged reference differ by "
               "less than 1 % (the table of Fig. 4); the widget prints 4 decimals",
    hints=("Run the moving-mass case with the new C_d (simulate, or the widget's C_d "
           "slider) and look at the deflection *under the mass*, not at midspan.",
           "case.replace(Cd=...) changes the damping; Result.contact_deflection() gives the "
           "deflection at the mass (negative = down).",
           "The answer is the largest downward deflection under the mass during the "
           "crossing: minus the minimum of contact_deflection()[0], in metres."),
    mistakes=(
        Mistake(value=_peak_midspan_02_1,
                hint="that is the midspan deflection; Fig. 4 plots the deflection under the "
                     "moving mass",
                what="took the midspan peak"),
        Mistake(value=_interpolated_02_1,
                hint="the peak does not fall linearly with C_d: run the model instead of "
                     "interpolating the table",
                what="interpolated linearly between the C_d = 2 and 9 rows"),
        Mistake(value=lambda: _peak_under_load(_case(), n_modes=3),
                hint="that is the undamped beam: set C_d first",
                what="kept C_d = 0"),
    ),
    discussion="Plot the peak against the damping ratio C_d/(2 ω_1): the first few tenths "
               "of critical damping cut most of the response. Which real bridge is damped "
               "like that?",
))


# -------------------------------------------- 02.2: what the convective terms do when fast
def _convective_change(V: float = V_02_2, against: str = "no-convective") -> float:
    case = _case(V=V)
    with_terms = _peak_under_load(case, n_modes=3)
    other = (_peak_under_load(case, n_modes=3, convective=False) if against == "no-convective"
             else _peak_under_load(case, n_modes=3, inertia=False))
    return 100.0 * (with_terms / other - 1.0)


def _convective_inverted() -> float:
    """(off − on)/on instead of (on − off)/off, in %."""
    r = 1.0 + _convective_change() / 100.0
    return 100.0 * (1.0 / r - 1.0)


register(Exercise(
    id="02.2", title="the convective terms at a high speed", kind="predict",
    answer=_convective_change, unit="%",
    rel_tol=0.05,
    tol_reason="two peaks read off the widget's summary (4 decimals, on deflections of a few "
               "centimetres) give the change to about ±0.3 points, a few % of it",
    hints=("Set the speed in the widget, note the mass's peak with the convective terms on, "
           "then untick them and note it again.",
           "The change is (peak with the terms − peak without) / peak without, in %; keep "
           "C_d = 0, the paper's mass ratio and three modes.",
           "Compare the moving mass with itself (terms on against off), not with the moving "
           "force shown beside it."),
    mistakes=(
        Mistake(value=_convective_inverted,
                hint="take the run *without* the terms as the base: (on − off) / off",
                what="computed (off − on) / on"),
        Mistake(value=lambda: _convective_change(against="force"),
                hint="that compares the mass with the moving force; switch the convective "
                     "terms off and compare the mass with itself",
                what="compared with the moving-force curve"),
        Mistake(value=lambda: _convective_change(V=_case().V),
                hint="that is the paper's speed; set the speed of the exercise first",
                what="kept the paper's speed"),
    ),
    discussion="The centripetal term V² w_xx grows with the square of the speed: at the "
               "paper's speed it changes the peak by a fraction of a per cent, at a speed "
               "beyond V_cr by about a tenth. Which terms does a moving-force model miss, "
               "and when does that matter for a real (heavier, faster) vehicle?",
))


# ------------------------------------------------------------------ 02.3: the worst speed
def _worst_speed(inertia: bool = True) -> float:
    """V / V_cr of the largest peak under the load (a fine scan, then a bounded search)."""
    import numpy as np
    from scipy.optimize import minimize_scalar

    case = _case()
    V_cr = case.omega1 * case.L / math.pi

    def peak(x):
        return _peak_under_load(case.replace(V=x * V_cr), inertia=inertia)

    grid = np.linspace(0.1, 1.2, 45)
    best = grid[int(np.argmax([peak(x) for x in grid]))]
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda x: -peak(x), bounds=(best - step, best + step),
                          method="bounded", options={"xatol": 1e-4})
    return float(res.x)


register(Exercise(
    id="02.3", title="the worst speed of the moving mass", kind="compute",
    answer=_worst_speed, unit="× V_cr",
    rel_tol=0.05,
    tol_reason="the maximum is flat (the peak changes by less than 0.3 % within ±0.02 V_cr) "
               "and a scan with a step of 0.05 V_cr lands within 5 % of it",
    hints=("Scan the speed (case.replace(V=...)) and record the largest deflection under the "
           "mass for each crossing; keep C_d = 0.",
           "Use a grid of V/V_cr from about 0.1 to 1.2, V_cr = ω_1 L / π, and take the "
           "speed of the largest peak; refine the grid around it.",
           "Give the speed divided by V_cr (a number below 1), for the moving mass, not the "
           "moving force."),
    mistakes=(
        Mistake(value=lambda: _worst_speed(inertia=False),
                hint="that is the worst speed of the moving force (inertia=False); the mass's "
                     "is lower",
                what="gave the moving force's worst speed"),
        Mistake(value=lambda: 1.0,
                hint="the peak is not at V_cr: scan the speed and see",
                what="assumed the resonance speed V_cr"),
        Mistake(value=lambda: _worst_speed() * _case().omega1 * _case().L / math.pi,
                hint="give the speed in units of V_cr, not in m/s",
                what="gave the speed in m/s"),
    ),
    discussion="Compare with the moving force's worst speed and with Frýba's moving-force "
               "result (the largest dynamic amplification comes below V_cr for a single "
               "crossing). Leads to exercise 02.4.",
))


register(Exercise(
    id="02.4", title="why the worst speed is not V_cr", kind="explain", answer=None,
    rubric="A full answer says: 1) V_cr = ω_1 L/π is the speed at which the load's passage "
           "frequency πV/L equals ω_1, a resonance condition for a load that keeps acting; "
           "2) but the load crosses once: at V_cr it is gone after half a forcing period, so "
           "the resonance has no time to build up, and the deflection under a fast load "
           "lags behind it; 3) at a lower speed the quasi-static sag under the load and the "
           "first dynamic overshoot add up while the load is still on the beam, which gives "
           "the largest peak under it (about 0.4 V_cr here); 4) the mass adds its own "
           "inertia, lowers the effective frequency of the loaded beam, and so moves the "
           "worst speed below the force's.",
    discussion="Contrast with the peak anywhere on the beam (or after the load has left), "
               "which behaves differently; and with periodic loads (a train of axles), "
               "which do resonate near V_cr/k.",
))
