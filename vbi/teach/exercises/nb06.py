"""Exercises of notebook 06 (impact factor against span and damping, Fig. 10)."""

import math

from vbi.teach.exercises import Exercise, Mistake, reference, register

SPAN, ETA = 18.0, 0.05  #: exercise 06.1: the beam case.replace(L=18.0), eta = 0.05 s


def _beam():
    from vbi import load_case

    return load_case("table2").replace(L=SPAN, eta=ETA).beam


def _omega10() -> float:
    """The first circular frequency without prestress, rad/s."""
    beam = _beam()
    return (math.pi / beam.L) ** 2 * math.sqrt(beam.EI / beam.rhoA)


def _answer_1() -> float:
    from vbi import load_case
    from vbi.studies.paper import modal_damping_ratios

    return float(modal_damping_ratios(ETA, load_case("table2").replace(L=SPAN))[0])


register(Exercise(
    id="06.1", title="The Kelvin–Voigt damping ratio of mode 1 by hand", kind="compute",
    answer=_answer_1, unit="1 (a ratio, not in %)",
    rel_tol=0.01,
    tol_reason="a hand calculation with π and two square roots, intermediate values to "
               "three digits: good to a few tenths of a per cent; 1 % still rejects leaving "
               "out the prestress (11 % away)",
    hints=(
        "Kelvin–Voigt damping gives mode i the modal damping coefficient η ω_i0² and so the "
        "ratio ζ_i = η ω_i0² / (2 ω_i): you need two frequencies of mode 1.",
        "ω_10 = (π/L)² sqrt(EI/ρA) is the frequency without prestress; the prestressed one "
        "is ω_1 = ω_10 sqrt(1 - P/P_cr), with P/P_cr of the case.",
        "Insert both into ζ_1 = η ω_10² / (2 ω_1) = η ω_10 / (2 sqrt(1 - P/P_cr)); η in s, "
        "the frequencies in rad/s, and L is the exercise's span, not the case's.",
    ),
    mistakes=(
        Mistake(value=lambda: ETA * _omega10() / 2.0,
                hint="the prestress lowers ω_1 (not the damping coefficient η ω_10²): did "
                     "you leave out sqrt(1 - P/P_cr)?",
                what="no prestress: ζ = η ω_10 / 2"),
        Mistake(value=lambda: ETA * _beam().omega(1) / 2.0,
                hint="the Kelvin–Voigt coefficient is η ω_10², with the frequency WITHOUT "
                     "prestress; only the denominator has the prestressed ω_1",
                what="used the prestressed frequency in both places: ζ = η ω_1 / 2"),
        Mistake(value=lambda: 2.0 * reference("06.1"),
                hint="a damping ratio is c / (2 m ω): did you drop the 2?",
                what="forgot the factor 1/2"),
        Mistake(value=lambda: reference("06.1") / (2.0 * math.pi),
                hint="use circular frequencies (rad/s), not frequencies in Hz",
                what="frequencies in Hz"),
    ),
    coincidences="the damping table (cell 11) holds impact factors near 0.57, not damping ratios",
    discussion="ζ_1 grows like 1/L² at fixed η: compare with the table above (12, 16, 21 m). "
               "A bridge of this size has a few per cent; the legend's η makes it tens of "
               "per cent, and at 12 m more than critical. Ask what a single η would have to "
               "be for 2 % at 20 m, and what that gives at 12 m.",
))


WIDGET_SPANS = [12.0, 15.0, 18.0, 21.0]  #: the widget's spans, np.arange(12, 21.01, 3)


def _ip_short_span(eta: float) -> float:
    """The widget's local impact factor at its shortest span, for ``eta``."""
    from vbi import load_case
    from vbi.studies.paper import impact_sweep

    case = load_case("table2").replace(eta=eta)
    ip = impact_sweep("L", WIDGET_SPANS[:1], models=("local",), case=case, ics="zero",
                      road="B", seed=0, progress=False)
    return float(ip["local"][0])


register(Exercise(
    id="06.2", title="Doubling η", kind="predict",
    answer=lambda: _ip_short_span(2 * 0.05), unit="1 (the impact factor)",
    rel_tol=0.10,
    tol_reason="read off the widget's plot, where the point can be placed to about 0.005 "
               "on an axis ticked every 0.05: 10 %",
    hints=(
        "Set the η slider of the widget to twice its default and wait for the plot to "
        "redraw; read the local curve's left-most point.",
        "The summary line gives only the largest IP; the shortest span's value is on the "
        "plot. Read it against the y axis ticks -- mind the sign.",
        "If the plot is hard to read, impact_sweep('L', [12.0], models=('local',), "
        "case=case.replace(eta=...)) gives the same number.",
    ),
    mistakes=(
        Mistake(value=lambda: _ip_short_span(0.05),
                hint="that is the value at the default η; move the η slider to its doubled "
                     "value and wait for the redraw",
                what="read the plot before changing η"),
        Mistake(value=lambda: _ip_short_span(0.05) / 2.0,
                hint="'twice the damping, half the impact' is the guess; the widget says "
                     "something else -- read it",
                what="typed the prediction that the IP halves"),
    ),
    discussion="Doubling η doubles every ζ_i exactly, but the impact factor is not inversely "
               "proportional to the damping: at the longest span the largest IP happens to "
               "halve, at the shortest it changes sign -- the overdamped beam lags behind the "
               "static response, and with zero ICs the tyres carry less than the weight "
               "(the negative impact factor above).",
))


register(Exercise(
    id="06.3", title="Why no damping model gives the paper's falling trend", kind="explain",
    answer=None,
    rubric="A full answer: 1) the trend at fixed V is set by the speed parameter "
           "α = π V/(ω_1 L): ω_1 ∝ 1/L², so α ∝ L and a longer span is crossed relatively "
           "faster, which raises the dynamic amplification -- even a single moving force's "
           "IP doubles over 12-21 m; 2) Kelvin–Voigt damping (ζ ∝ 1/L²) overdamps the short "
           "spans and makes the rise steeper, but a constant modal ratio or Rayleigh damping "
           "(ζ the same at every span) give the same rising trend, so the damping model is "
           "not its cause; 3) damping lowers the IP at every span (the order of the curves, "
           "which agrees with the paper) but cannot reverse the trend; 4) so the paper's "
           "falling curves need something not in its stated model and values (a different "
           "IP definition, speed, or an error); a good answer says which evidence would "
           "decide it.",
    discussion="Good students notice that the notebook changed only one thing at a time "
               "(damping model, then a moving force); ask what else would have to change to "
               "make the IP fall with L (e.g. sweeping at a fixed α instead of a fixed V).",
))
