"""Exercises of notebook 03 (validation 2: a moving oscillator, Fig. 6)."""

from __future__ import annotations

from vbi.teach.exercises import Exercise, Mistake, register

#: the second beam of notebook 3 ("the curves are dimensionless"): L (m), EI (N m^2), rhoA (kg/m)
OTHER_BEAM = {"L": 7.0, "EI": 3.1e6, "rhoA": 210.0}
#: the speed parameter of exercise 03.2
ALPHA_03_2 = 1.0


def _case(**overrides):
    from vbi.model.cases import load_case

    return load_case("moving-oscillator", **overrides)


def _peaks(case, ics: str = "zero") -> tuple[float, float]:
    """(peak D_d at the contact point, peak D_d at midspan) of one crossing."""
    import numpy as np

    from vbi.solve.solver import simulate
    from vbi.teach.apps import response_factors

    _, dd_c, dd_m = response_factors(simulate(case, ics=ics, static=False), case)
    return float(np.nanmax(dd_c)), float(np.max(dd_m))


# ------------------------------------------- 03.1: from D_d back to millimetres, another beam
def _other_peak_mm() -> float:
    from vbi.solve.solver import simulate

    other = _case(**OTHER_BEAM)
    return float(-simulate(other, static=False).midspan.min()) * 1000.0


def _other_D_st_mm() -> float:
    return _case(**OTHER_BEAM).D_st * 1000.0


register(Exercise(
    id="03.1", title="the midspan deflection of the second beam, in millimetres",
    kind="compute", answer=_other_peak_mm, unit="mm",
    rel_tol=0.01,
    tol_reason="D_d is printed to 3 decimals and D_st is a closed form: the product is "
               "exact to well below 1 %",
    hints=("The curves are dimensionless: the second beam has the same D_d(tV/L) as the "
           "reference beam, so you need no new run.",
           "Deflection = D_d × D_st, with D_st = (m1 + m2) g L³ / (48 EI) of the *second* "
           "beam (its m1, m2 are printed above).",
           "Use the peak midspan D_d of the paper's case (zero ICs) from the table of Fig. 6, "
           "and give the result in millimetres."),
    mistakes=(
        Mistake(value=_other_D_st_mm,
                hint="that is D_st, the static deflection; the peak is D_d times it",
                what="gave D_st alone"),
        Mistake(value=lambda: _peaks(_case())[1] * _case().D_st * 1000.0,
                hint="that is the reference (20 m) beam; use D_st of the second beam",
                what="used the reference beam's D_st"),
        Mistake(value=lambda: _peaks(_case(), "static")[1] * _other_D_st_mm(),
                hint="the paper's curve (and the second beam's run) uses zero ICs",
                what="used the static-IC peak"),
        Mistake(value=lambda: _peaks(_case())[0] * _other_D_st_mm(),
                hint="that is the peak at the contact point; the exercise asks for midspan",
                what="used the contact-point peak"),
    ),
    discussion="Dimensional analysis at work: one run serves every beam with the same "
               "groups. Ask which of the six groups a footbridge designer could change, and "
               "which are fixed by the pedestrian or vehicle.",
))


# ----------------------------------------------- 03.2: predict, then check: ICs at high speed
def _ic_change(alpha: float = ALPHA_03_2, where: int = 1, inverted: bool = False) -> float:
    case = _case(alpha=alpha)
    zero, static = _peaks(case, "zero")[where], _peaks(case, "static")[where]
    return 100.0 * ((zero / static if inverted else static / zero) - 1.0)


register(Exercise(
    id="03.2", title="initial conditions at twice the speed", kind="predict",
    answer=_ic_change, unit="%",
    rel_tol=0.02,
    tol_reason="two peaks read off the widget's summary (3 decimals) give the change to "
               "about ±0.2 points, well inside 2 %",
    hints=("In the widget set α, note the midspan peak with 'initial' = zero, switch to "
           "static and note it again.",
           "The change is (peak with static ICs − peak with zero ICs) / peak with zero ICs, "
           "in %; keep every other group at the paper's value.",
           "Use the midspan peak (the second number of the summary), not the contact-point "
           "one, at the α of the exercise."),
    mistakes=(
        Mistake(value=lambda: _ic_change(inverted=True),
                hint="take the zero-IC peak as the base: (static − zero) / zero",
                what="computed (zero − static) / static"),
        Mistake(value=lambda: _ic_change(alpha=_case().alpha),
                hint="that is the paper's speed (α = 0.5); set α to the exercise's value",
                what="kept the paper's α"),
    ),
    discussion="At the paper's speed zero ICs overstate the midspan peak; at twice the speed "
               "they understate it: the crossing is over before the sprung mass has dropped "
               "onto its spring, so the beam never carries the full weight. Neither choice is "
               "'conservative' in general — the reason the workbook shows both.",
))


# -------------------------------------------------- 03.3: the most dangerous suspension
def _largest_over_kappa(ics: str = "zero") -> float:
    """The largest midspan D_d over κ (a scan, then a bounded search around its maximum)."""
    import numpy as np
    from scipy.optimize import minimize_scalar

    case = _case()

    def peak(kappa):
        return _peaks(case.replace(kappa=kappa), ics)[1]

    grid = np.linspace(0.1, 2.0, 39)
    values = [peak(k) for k in grid]
    best = grid[int(np.argmax(values))]
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda k: -peak(k), bounds=(max(0.05, best - step), best + step),
                          method="bounded", options={"xatol": 1e-3})
    return max(float(-res.fun), max(values))


register(Exercise(
    id="03.3", title="the most dangerous suspension", kind="compute",
    answer=_largest_over_kappa, unit="",
    rel_tol=0.01,
    tol_reason="the maximum over κ is flat: a scan with a step of 0.1 in κ finds a peak "
               "within 0.3 % of it",
    hints=("Keep the paper's groups and its zero ICs, vary κ (case.replace(kappa=...) or the "
           "widget's κ slider) and record the peak midspan D_d of each run.",
           "Scan κ from about 0.1 to 2 in steps of 0.1 or finer; the largest peak is an "
           "interior maximum, not at an end of the range.",
           "Hand in the largest peak midspan D_d itself (not κ), with zero ICs."),
    mistakes=(
        Mistake(value=lambda: _peaks(_case())[1],
                hint="that is the paper's κ = 0.5; scan κ",
                what="gave the paper's value without scanning"),
        Mistake(value=lambda: _peaks(_case(kappa=100.0), "static")[1],
                hint="that is the rigid (k → ∞) limit, the largest response with static ICs; "
                     "the exercise asks for zero ICs",
                what="scanned with static ICs (or took the moving-mass limit)"),
    ),
    discussion="With zero ICs the peak comes near κ ≈ 0.85: the drop onto the unstretched "
               "spring sets the sprung mass bouncing close to the beam's frequency. With "
               "static ICs the same κ gives the *smallest* response. Leads to exercise 03.4.",
))


register(Exercise(
    id="03.4", title="why the worst suspension depends on the initial conditions",
    kind="explain", answer=None,
    rubric="A full answer says: 1) with zero ICs the sprung mass starts on an unstretched "
           "spring and drops as it enters: that sets it bouncing at ω_v, and the force it "
           "passes to the beam oscillates at ω_v; 2) near κ = ω_v/ω_1 ≈ 1 (the maximum is "
           "at about 0.85) that bounce resonates with the beam's first mode, so zero ICs "
           "give the largest response there; 3) with static ICs there is no drop, and near "
           "κ ≈ 1 the oscillator gives the *smallest* response; it is not a tuned-mass "
           "damper (the crossing lasts one beam period, and without its damper the peak is "
           "lower still): the sprung mass follows the sagging beam late, so the beam "
           "carries less than the weight up to the peak; 4) with static ICs "
           "the worst case is the stiff limit κ → ∞, the moving rigid mass; 5) so the 'most "
           "dangerous suspension' is a property of the initial conditions as much as of the "
           "vehicle.",
    discussion="Ask which ICs describe a real vehicle entering a bridge from an approach "
               "road (static, plus whatever the road excites) and when zero ICs are "
               "nevertheless used (comparisons with published curves).",
))
