"""Exercises of notebook 12 (any vehicle from a description: the vehicle library)."""

import math
from functools import cache

from vbi.teach.exercises import Exercise, Mistake, reference, register

#: exercise 12.4: braking from the Table 2 speed hard enough to stop on the 20 m beam
SPEED, BRAKING = 15.0, -7.0


def _quarter():
    from vbi.vehicles.description import load_vehicle

    return load_vehicle("quarter-car")


def _body_frequency():
    return float(_quarter().natural_frequencies()[0])


def _uncoupled():
    v = _quarter()
    return math.sqrt(v.groups[0].stiffness / v.bodies[0].mass) / (2 * math.pi)


register(Exercise(
    id="12.1", title="The quarter car's body bounce", kind="compute",
    answer=_body_frequency, unit="Hz", rel_tol=0.005,
    tol_reason="the closed form gives it to any precision; 0.5 % is reading it to three "
               "digits, and it tells the coupled answer from the suspension-alone guess "
               "sqrt(k_s/m_s) (4.8 % away)",
    hints=("The quarter car has two DOFs, the body z_s and the axle z_u: "
           "M = diag(m_s, m_u), K = [[k_s, -k_s], [-k_s, k_s + k_t]].",
           "The frequencies solve det(K - ω² M) = 0: m_s m_u ω⁴ - (m_s (k_s + k_t) + "
           "m_u k_s) ω² + k_s k_t = 0; take the smaller root.",
           "Hand in f = ω / (2π) in Hz, not ω in rad/s."),
    mistakes=(
        Mistake(value=lambda: 2 * math.pi * _body_frequency(),
                hint="that is ω in rad/s; the exercise asks for f = ω / 2π in Hz",
                what="rad/s instead of Hz"),
        Mistake(value=_uncoupled,
                hint="sqrt(k_s/m_s) treats the axle as fixed to the road: the tyre is a "
                     "spring in series with the suspension, and the axle moves",
                what="body on its suspension alone"),
        Mistake(value=lambda: float(_quarter().natural_frequencies()[1]),
                hint="that is the higher frequency, the axle hopping on its tyre; the body "
                     "bounce is the lower one",
                what="the wheel-hop frequency"),
    ),
    discussion="Compare with the half-car (1.6 and 2.3 Hz for its body, 12.4 and 12.6 Hz "
               "for its axles): every road vehicle separates a slow body motion from a "
               "fast wheel hop; which one a bridge excites depends on its own frequency.",
))


#: exercise 12.2: the deck of the comparison: a 13.6 m semitrailer (the notebook's is 12 m)
DECK = 13.6


def _semitrailer():
    from vbi.vehicles.description import load_vehicle

    return load_vehicle("tractor-semitrailer").bodies[1]


def _deck_inertia(length=DECK, divisor=12.0):
    return _semitrailer().mass * length**2 / divisor


register(Exercise(
    id="12.2", title="Check a published number: the semitrailer's pitch inertia",
    kind="compute", answer=_deck_inertia, unit="kg m^2", rel_tol=0.01,
    tol_reason="the formula gives it exactly; 1 % is reading the mass to three digits, and "
               "it tells the 13.6 m deck from the notebook's 12 m one (28 % away)",
    hints=("Model the load as spread evenly along the deck: a slender rod of mass m and "
           "length ℓ about its centre has I = m ℓ² / 12.",
           "The mass is the semitrailer's, library['tractor-semitrailer'].bodies[1].mass "
           "(kg); ℓ is the deck length of this exercise, 13.6 m, not the notebook's 12 m.",
           "Hand in I in kg m²; compare with the published 16302 kg m²."),
    mistakes=(
        Mistake(value=lambda: _deck_inertia(12.0),
                hint="that is the notebook's 12 m deck; this exercise's deck is 13.6 m",
                what="the notebook's deck length"),
        Mistake(value=lambda: _deck_inertia(divisor=3.0),
                hint="m ℓ² / 3 is the rod about one end; the pitch inertia is about the "
                     "centre of mass, m ℓ² / 12",
                what="inertia about the end"),
        Mistake(value=lambda: DECK / math.sqrt(12.0),
                hint="that is the radius of gyration r_g (m); the exercise asks for I = m r_g² "
                     "(kg m²)",
                what="the radius of gyration"),
    ),
    discussion="A 13.6 m deck evenly loaded gives about 4.8e5 kg m², thirty times the "
               "published 16302 kg m² (radius of gyration 3.9 m against 0.72 m). The "
               "notebook shows that this number decides the truck's impact factor on the "
               "20 m beam (its pitch frequency against the beam's) but not on the 40 m one: "
               "check a number where the frequency it sets meets the bridge's.",
))


register(Exercise(
    id="12.3", title="Why the gap of a convoy matters", kind="explain", answer=None,
    rubric="A full answer: 1) on a linear beam the static deflection under two vehicles is "
           "the sum of each one's, so the static reference R_s of the impact factor grows "
           "when both are on the beam together, i.e. for small gaps; 2) the dynamic "
           "response adds the vibration the first vehicle left in the beam to the second "
           "one's: whether it adds in phase depends on the time between them, gap / V, "
           "against the beam's period; 3) the impact factor compares two maxima over the "
           "whole run: at a large gap the second vehicle is far from midspan when the "
           "first is there, and what it adds later (on a beam still vibrating) stays below "
           "the first one's peak, so both maxima, and the impact factor, are the single "
           "vehicle's; 4) so the worst gap is not simply the smallest one, and a design "
           "check for traffic needs the gaps too.",
    discussion="Link to codes: lane loads and the dynamic allowance of several vehicles "
               "are calibrated on traffic, not on one truck; ask which gap a jam gives.",
))


@cache
def _peaks():
    from vbi import load_case
    from vbi.solve.solver import simulate

    case = load_case("table2", V=SPEED)
    run = {"zero": simulate(case, vehicles="half-car", model="local", ics="static",
                            road="B", t_end=10.0),
           "brake": simulate(case, vehicles="half-car", model="local", ics="static",
                             road="B", accel=BRAKING, t_end=10.0)}
    return {k: r.summary()["w_mid_peak"] for k, r in run.items()}, run["brake"]


def _ratio():
    peaks, _ = _peaks()
    return peaks["brake"] / peaks["zero"]


def _settled_over_peak():
    peaks, brake = _peaks()
    return abs(float(brake.midspan[-1])) / peaks["zero"]


register(Exercise(
    id="12.4", title="Braking to a stop on the bridge", kind="predict",
    answer=_ratio, unit="", rel_tol=0.01,
    tol_reason="the two runs give it to rounding; 1 % allows reading the peaks off the "
               "printed summary to three digits",
    hints=("Run the half-car at 15 m/s twice on the Table 2 beam (class B, static ICs, "
           "local, t_end = 10 s): at constant speed, and with accel = -7 m/s² (it stops "
           "after 16 m, on the beam).",
           "Take summary()['w_mid_peak'] of each run: the largest midspan deflection "
           "over the whole run.",
           "Hand in braking peak / constant-speed peak."),
    mistakes=(
        Mistake(value=lambda: 1.0 / reference("12.4"),
                hint="the ratio is upside down: braking over constant speed",
                what="constant over braking"),
        Mistake(value=_settled_over_peak,
                hint="that is the deflection once the vehicle stands (the static value "
                     "at its stop); the exercise asks for the largest one over the run",
                what="final deflection instead of the peak"),
    ),
    discussion="In this model braking only changes the speed: the vehicle passes midspan "
               "slower and stops past it (at 16 m), and the dynamic peak is lower. The "
               "horizontal braking forces, and the load they transfer to the front axle "
               "through the body's pitch inertia, are not in this planar vertical model; ask "
               "what they would add, and what a stop right at midspan would do.",
))
