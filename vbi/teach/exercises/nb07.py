"""Exercises of notebook 07 (impact factor against prestress, Fig. 11)."""

import math

from vbi.teach.exercises import Exercise, Mistake, register

#: the prestress of exercise 07.1 and the two ends of the widget change of exercise 07.2
P_RATIO_1 = 0.5
P_RATIO_2 = (0.0, 0.6)


def _table2(**changes):
    from vbi.model.cases import load_case

    case = load_case("table2")
    return case.replace(**changes) if changes else case


def _omega1(P_ratio):
    return _table2(P_ratio=P_ratio).beam.omega(1)


def _answer_1():
    # omega_1 = omega_10 sqrt(1 - P/P_cr), the package's own beam frequency
    return _omega1(P_RATIO_1)


register(Exercise(
    id="07.1", title="The first frequency of a compressed beam", kind="compute",
    answer=_answer_1, unit="rad/s", rel_tol=0.01,
    tol_reason="a hand calculation from E, I, rhoA and L: rounding pi and the inputs to four "
               "digits stays well inside 1 %",
    hints=("Start from the frequency of the beam without prestress, "
           "omega_10 = (pi/L)^2 sqrt(EI/rhoA), with EI = E I of Table 2.",
           "Compression lowers the squared frequency: omega_1^2 = omega_10^2 (1 - P/P_cr).",
           "Take the square root of (1 - P/P_cr) and multiply omega_10 by it; the answer is "
           "in rad/s, not Hz."),
    mistakes=(
        Mistake(value=lambda: _omega1(0.0) * (1 - P_RATIO_1),
                hint="the factor (1 - P/P_cr) multiplies the *squared* frequency: take its "
                     "square root",
                what="omega_10 (1 - P/P_cr), no square root"),
        Mistake(value=lambda: _omega1(0.2) * math.sqrt(1 - P_RATIO_1),
                hint="the Table 2 beam's omega_1 already contains its own prestress, "
                     "P/P_cr = 0.2: start from the beam *without* prestress",
                what="scaled the prestressed omega_1 of Table 2 instead of omega_10"),
        Mistake(value=lambda: _omega1(0.0),
                hint="that is the beam without any prestress: apply the factor of the "
                     "compression",
                what="forgot the prestress"),
        Mistake(value=lambda: _omega1(P_RATIO_1) / (2 * math.pi),
                hint="that is a frequency in Hz; the exercise asks for the circular "
                     "frequency in rad/s",
                what="gave f_1 in Hz"),
    ),
    discussion="Compression lowers every frequency, mode 1 the most (the factor is "
               "1 - P/(i^2 P_cr)). Ask why the Kelvin-Voigt damping ratio then *rises* "
               "with P (it scales with omega_10^2/omega_1, docs/MODEL.md section 2.5).",
))


def _widget_peak(P_ratio, model):
    """The widget's 'min' of the midspan deflection (m): the same run as the app's."""
    from vbi.solve.solver import simulate

    return simulate(_table2(P_ratio=P_ratio), model=model, static=False).midspan.min()


def _growth(model):
    lo, hi = P_RATIO_2
    return _widget_peak(hi, model) / _widget_peak(lo, model)


def _answer_2():
    return _growth("linear")


register(Exercise(
    id="07.2", title="How much deeper does a compressed beam deflect?", kind="predict",
    answer=_answer_2, unit="", rel_tol=0.003,
    tol_reason="the widget prints five decimals, so the ratio of two readings is good to "
               "about 1e-4; 0.3 % rejects the one-mode static prediction 1/(1 - P/P_cr), "
               "0.8 % away, so the answer has to come from the widget",
    hints=("What does the compression do to the beam's stiffness for the first mode?",
           "The first-mode stiffness is multiplied by (1 - P/P_cr); a linear deflection "
           "is load divided by stiffness.",
           "Now check your prediction: read the linear 'min' of the widget at both "
           "settings and divide the second by the first."),
    mistakes=(
        Mistake(value=lambda: (1 - P_RATIO_2[0]) / (1 - P_RATIO_2[1]),
                hint="that is the one-mode static prediction — a good one; now read the "
                     "widget at both settings: the dynamic, three-mode answer differs a "
                     "little",
                what="gave the prediction 1/(1 - P/P_cr) without reading the widget"),
        Mistake(value=lambda: 1 / math.sqrt(1 - P_RATIO_2[1]),
                hint="you scaled with the frequency; a static-like deflection scales with "
                     "the stiffness, i.e. with the frequency squared",
                what="used 1/sqrt(1 - P/P_cr)"),
        Mistake(value=lambda: _growth("local"),
                hint="that is the nonlinear (local) line of the widget; the exercise asks "
                     "for the linear one — compare the two afterwards",
                what="read the local model's minimum"),
        Mistake(value=lambda: 1 - P_RATIO_2[1],
                hint="the compression makes the beam softer, so the deflection grows",
                what="multiplied by (1 - P/P_cr)"),
    ),
    discussion="The linear peaks, static and dynamic, both scale nearly as 1/(1 - P/P_cr), "
               "which is why the linear IP hardly changes (the table of the notebook). "
               "The local line grows less: hardening acts on the larger deflection, "
               "which leads to exercise 07.3.",
))

register(Exercise(
    id="07.3", title="Why does the nonlinear impact factor fall with the prestress?",
    kind="explain", answer=None,
    rubric="A full answer says: 1) the compression lowers the linear stiffness (the "
           "frequencies), so both peaks, R_s and R_d, grow nearly as 1/(1 - P/P_cr) and "
           "their ratio, the linear IP, stays almost flat; 2) the cubic stretching term "
           "does not depend on P and is always hardening (it comes from a non-negative "
           "quartic energy, notebook 1), and it grows faster than linearly with the "
           "deflection (its stiffness goes as w^2); 3) the dynamic peak R_d is the larger "
           "deflection, so hardening lowers it by more per cent than the static R_s, and "
           "more so as P raises both; 4) hence R_d/R_s, and IP = R_d/R_s - 1, falls with "
           "P; 5) the paper's reading (a softened beam makes the nonlinearity softening) "
           "confuses the softer linear stiffness with the sign of the cubic term.",
    discussion="Ask the students to quote the table of the notebook (the per-cent "
               "reductions of R_s and R_d) as evidence, and to say what a reversed cubic "
               "sign would have to do to give the paper's curves (notebook 9).",
))
