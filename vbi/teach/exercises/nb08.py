"""Exercises of notebook 08 (impact factor against speed and the critical speed, Fig. 12)."""

import math

import numpy as np

from vbi.teach.exercises import Exercise, Mistake, reference, register

#: the speeds of the notebook's impact widget (m/s)
WIDGET_SPEEDS = (5.0, 15.0, 25.0, 35.0, 45.0, 55.0, 65.0, 75.0, 85.0)
#: a 1 m/s grid around the moving force's maximum (m/s)
FORCE_SPEEDS = np.arange(40.0, 70.01, 1.0)


def _beam():
    from vbi.model.cases import load_case

    return load_case("table2").beam


def _answer_1():
    beam = _beam()
    return beam.omega(1) * beam.L / math.pi


register(Exercise(
    id="08.1", title="The classical critical speed by hand", kind="compute",
    answer=_answer_1, unit="m/s", rel_tol=0.01,
    tol_reason="a hand calculation: rounding pi and the Table 2 values to four digits "
               "stays inside 1 %",
    hints=("The classical critical speed is the speed at which the load crosses the span "
           "in half a period of mode 1: V = omega_1 L / pi.",
           "omega_1 is the first circular frequency *with* the prestress: "
           "omega_10 = (pi/L)^2 sqrt(EI/rhoA), then the factor sqrt(1 - P/P_cr).",
           "Table 2 has P/P_cr = 0.2; multiply omega_1 (rad/s) by L and divide by pi."),
    mistakes=(
        Mistake(value=lambda: _beam().replace(P_ratio=0.0).omega(1) * _beam().L / math.pi,
                hint="the Table 2 beam is compressed (P/P_cr = 0.2): its omega_1 is lower "
                     "than omega_10",
                what="forgot the prestress"),
        Mistake(value=lambda: _answer_1() / (2 * math.pi),
                hint="you used f_1 in Hz; the formula needs the circular frequency in rad/s",
                what="f_1 L / pi"),
        Mistake(value=lambda: _answer_1() / 2,
                hint="that is omega_1 L / (2 pi), the second reading of eq. (46); the "
                     "classical critical speed has pi alone in the denominator",
                what="omega_1 L / (2 pi)"),
    ),
    discussion="The classical critical speed lies above the whole range of Fig. 12; ask "
               "what a highway bridge of this span would need for a truck to reach it.",
))


def _force_ip(V, model="linear"):
    """IP of the moving force of the vehicle's weight, as in the notebook's force_ip."""
    from vbi.model.cases import load_case
    from vbi.solve.solver import simulate

    c = load_case("moving-force").replace(V=V)
    return simulate(c, model=model,
                    t_end=c.beam.L / V + 2 * np.pi / c.beam.omega(1)).impact_factor


def _answer_2():
    beam = _beam()
    ip = [_force_ip(V) for V in FORCE_SPEEDS]
    V_max = FORCE_SPEEDS[int(np.argmax(ip))]
    return math.pi * V_max / (beam.omega(1) * beam.L)


register(Exercise(
    id="08.2", title="The speed parameter of a moving force's largest impact factor",
    kind="compute", answer=_answer_2, unit="", rel_tol=0.08,
    tol_reason="the maximum is flat (IP within 1 % of its peak over about 10 m/s), so "
               "reading it off the notebook's sweep in 5 m/s steps (or 1 m/s in the full "
               "grid), linear or local, moves alpha by up to 6 % from the 1 m/s linear "
               "reference: 8 %",
    hints=("Find, in the table or on the grey curves of the figure, the speed at which "
           "the moving force's impact factor is largest.",
           "The speed parameter is alpha = pi V / (omega_1 L), with omega_1 in rad/s of "
           "the prestressed beam.",
           "The notebook's array `alpha` holds alpha for every speed of `speeds`: index "
           "it with the argmax of `ip_force[\"linear\"]`."),
    mistakes=(
        Mistake(value=lambda: reference("08.2") * 2 * math.pi,
                hint="you used f_1 in Hz; alpha needs the circular frequency omega_1",
                what="alpha = pi V / (f_1 L)"),
        Mistake(value=lambda: reference("08.2") / math.pi,
                hint="alpha has a factor pi: alpha = pi V / (omega_1 L)",
                what="alpha without pi"),
        Mistake(value=lambda: math.pi * _answer_1() / (_beam().omega(1) * _beam().L),
                hint="that is the classical critical speed (alpha = 1); the exercise asks "
                     "where the force's impact factor is actually largest",
                what="gave the resonance alpha = 1"),
    ),
    coincidences="the speed tables and the app print impact factors near 0.55, not speed "
                 "parameters",
    discussion="Compare with alpha of the half-car's maximum (the notebook prints both): "
               "they nearly coincide for this beam, which is the reading of the 55 m/s "
               "peak; the stiffness test of the notebook then shows it is partly a "
               "coincidence.",
))

register(Exercise(
    id="08.3", title="Why is the largest impact factor where it is?", kind="explain",
    answer=None,
    rubric="A full answer: 1) it is not the classical critical speed omega_1 L/pi (about "
           "94 m/s, above the range) nor eq. (46) with the coupled mode nearest the beam's "
           "frequency (about 67 m/s: that mode is the vehicle's pitch) nor the axle-spacing "
           "resonance (about 10 m/s); 2) two readings place it: a single moving force on a "
           "simply supported beam is most amplified near alpha = pi V/(omega_1 L) of about "
           "0.55-0.6 (Fryba), 50-55 m/s for this beam, and eq. (46) with the lower of the "
           "two modes in which beam and body bounce mix (1.35 Hz, 54 m/s); the half-car "
           "peaks at 55 m/s; 3) the half-car's peak is higher than the force's because its "
           "axle loads vary (the drop onto its springs from zero initial conditions, the "
           "road); 4) the stiffness test shows neither reading alone fixes it: on the 2E "
           "beam the force's maximum moves with omega_1 (to 70 m/s) but the half-car's "
           "stays near 57.5 m/s, and eq. (46) with the lowest mode lies 4-4.5 m/s above the "
           "half-car's maximum on the E/2 and 2E beams; 5) with static "
           "initial conditions the maximum moves far lower (notebook 9).",
    discussion="A good discussion point: a 'critical speed' from one formula is a "
               "hypothesis; the notebook tests it by changing the beam and watching which "
               "maximum moves.",
))


def _argmax_speed(ics):
    from vbi.studies.paper import impact_sweep

    ip = impact_sweep("V", WIDGET_SPEEDS, models=("local",), ics=ics, progress=False)
    return WIDGET_SPEEDS[int(np.argmax(ip["local"]))]


def _answer_4():
    return _argmax_speed("static")


register(Exercise(
    id="08.4", title="Where is the maximum with static initial conditions?", kind="predict",
    answer=_answer_4, unit="m/s", rel_tol=0.1,
    tol_reason="the widget's speeds are 10 m/s apart: 10 % accepts the grid point and the "
               "maximum of a finer sweep (notebook 9), and rejects the neighbouring grid "
               "points",
    hints=("Switch the widget's 'initial' control from zero to static and read the speed "
           "of the local model's maximum from its summary line.",
           "With static initial conditions the vehicle does not drop onto its springs: "
           "the part of the impact that came from that drop disappears.",
           "The summary line reads 'local: IP max ... at V = ...': give that V."),
    mistakes=(
        Mistake(value=lambda: _argmax_speed("zero"),
                hint="that is the maximum with zero initial conditions; did you switch "
                     "'initial' to static?",
                what="kept zero initial conditions"),
    ),
    coincidences="35 m/s is one of the nine speeds of the grids every table prints; the tables "
                 "also give other candidate speeds (eq. (46) with mode 2, 33 m/s; the maxima at "
                 "37.5 m/s with a softer beam), and the lab's 35 minutes (cell 0)",
    discussion="The maximum with static initial conditions is at a much lower speed and "
               "is lower: the 55 m/s peak owes much to the drop onto the springs. Link to "
               "notebook 9, section 3.",
))
