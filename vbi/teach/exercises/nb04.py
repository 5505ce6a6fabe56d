"""Exercises of notebook 04 (time histories of bridge and vehicle, Figs. 7 and 8)."""

from vbi.teach.exercises import Exercise, Mistake, reference, register


def _case():
    from vbi import load_case

    return load_case("table2")


def _axle_shares():
    """The body's weight shared by the rear and front axles (lever rule), N."""
    from vbi import G

    car = _case().vehicle
    return (car.m1 * G * car.e2 / car.wheelbase, car.m1 * G * car.e1 / car.wheelbase)


def _sag(springs=True, tyres=True, axles=True) -> float:
    """The body's static u1 on a rigid road, in cm, from the lever rule and the springs in
    series; the flags drop a part (the mistakes below)."""
    from vbi import G

    car = _case().vehicle
    rear, front = _axle_shares()
    z_rear = -(rear / car.k1) * springs - ((rear + car.m2 * G * axles) / car.k2) * tyres
    z_front = -(front / car.k3) * springs - ((front + car.m3 * G * axles) / car.k4) * tyres
    return 100 * (car.e2 * z_rear + car.e1 * z_front) / car.wheelbase


def _answer_1() -> float:
    # the solver's own static equilibrium of the vehicle on a smooth, rigid road (t = 0,
    # the bridge not yet loaded), in cm -- not the hand formula the student uses
    from vbi.solve.solver import simulate

    r = simulate(_case(), model="local", ics="static", road="none", static=False)
    return 100 * float(r.vehicle("u1")[0])


register(Exercise(
    id="04.1", title="The static sag of the body on its springs and tyres", kind="compute",
    answer=_answer_1, unit="cm",
    rel_tol=0.01,
    tol_reason="a hand calculation with g = 9.81 m/s² and three-digit intermediate values "
               "is good to a few tenths of a per cent; 1 % rejects leaving out any part of "
               "the load path",
    hints=(
        "Stand the vehicle on a rigid road: each axle carries its share of the body's "
        "weight through its suspension spring, and its tyre carries that share plus the "
        "axle's own weight.",
        "Share the body's weight between the axles with the lever rule (the rear axle "
        "carries m1 g e2/ℓ), then add the spring's and the tyre's compression under each "
        "axle (springs in series).",
        "The body's centre of mass lies between the axles: interpolate the two axle-top "
        "displacements with the weights e2/ℓ (rear) and e1/ℓ (front); a sag is a negative u1.",
    ),
    mistakes=(
        Mistake(value=lambda: _sag(tyres=False),
                hint="the tyres are springs too: the load goes through the suspension AND "
                     "the tyre, in series",
                what="suspension springs only, no tyre compression"),
        Mistake(value=lambda: _sag(springs=False),
                hint="the suspension springs compress as well as the tyres",
                what="tyre compression only"),
        Mistake(value=lambda: _sag(axles=False),
                hint="each tyre also carries its axle's weight (m2, m3), not only the body's "
                     "share",
                what="left out the axle masses on the tyres"),
        Mistake(value=lambda: _answer_1() / 100,
                hint="give the sag in cm, not in m",
                what="answered in m"),
    ),
    discussion="The sag is about 40 % of the body's minimum in Fig. 8: most of that "
               "minimum is statics (sag plus the bridge's deflection under the vehicle), not "
               "dynamics. Ask which part the paper's zero initial conditions add (the next "
               "cell: a couple of centimetres), and why the body's rate and acceleration "
               "are dominated by that drop nevertheless.",
))


def _peak(V: float, ics: str = "zero") -> float:
    """The widget's number: the local model's largest midspan deflection, m (positive)."""
    from vbi.solve.solver import simulate

    c = _case().replace(V=V)
    r = simulate(c, model="local", ics=ics, road="B", seed=0, static=False)
    return -float(r.midspan.min())


def _answer_2() -> float:
    return _peak(30.0) / _peak(15.0)


def _body_ratio() -> float:
    """The same ratio read off the body widget (u1's minimum) instead of the beam's."""
    from vbi.solve.solver import simulate

    low = {V: float(simulate(_case().replace(V=V), model="local", road="B", seed=0,
                             static=False).vehicle("u1").min()) for V in (15.0, 30.0)}
    return low[30.0] / low[15.0]


register(Exercise(
    id="04.2", title="Twice the speed: the peak midspan deflection", kind="predict",
    answer=_answer_2, unit="1 (a ratio)",
    rel_tol=0.005,
    tol_reason="the widget prints five digits of each minimum, so the ratio of two readings "
               "is exact to 0.01 %; 0.5 % accepts it rounded to two digits and rejects the "
               "ratio of the body's minima (2 % away)",
    hints=(
        "Read the beam widget's summary line twice: at the V slider's default and at twice "
        "that speed, with every other control at its default.",
        "Use the local model's 'min' (the second entry of the summary), not the linear one; "
        "divide the value at the higher speed by the value at the paper's speed.",
        "Both minima are negative; their ratio is positive. Is it above or below one?",
    ),
    mistakes=(
        Mistake(value=lambda: 1.0 / reference("04.2"),
                hint="the ratio the other way round: divide the 30 m/s value by the 15 m/s one",
                what="inverted the ratio"),
        Mistake(value=lambda: _peak(30.0, "static") / _peak(15.0, "static"),
                hint="that is with static initial conditions; for this number keep the "
                     "widget's default (zero), then compare the two",
                what="switched the initial conditions to static"),
        Mistake(value=_body_ratio,
                hint="that is the body's minimum (the second widget, u1); read the beam "
                     "widget's midspan w",
                what="read the body widget instead of the beam widget"),
        Mistake(value=lambda: 2.0,
                hint="'twice as fast, twice the deflection' is a prediction, not a reading: "
                     "move the V slider and read the summary",
                what="typed the guess that the deflection grows like the speed"),
    ),
    coincidences="cell 11 prints the share of its peak left after 2.5 s, 0.82 %: a percentage of "
                 "another quantity",
    discussion="Most students predict a larger deflection at a higher speed. With the "
               "paper's zero initial conditions it is smaller: the body, dropped onto its "
               "springs at t = 0, bounces, and how hard it pushes when the vehicle is near "
               "midspan depends on how long it takes to get there. With static initial "
               "conditions (switch the widget's 'initial') the deflection does grow from 15 "
               "to 30 m/s. The peak of a single crossing is not monotonic in V either way "
               "(try 10, 20, 25, 40 m/s): ask what a designer should report instead (the "
               "envelope over speeds, notebook 8).",
))


register(Exercise(
    id="04.3", title="Why the nonlinear beam deflects less", kind="explain", answer=None,
    rubric="A full answer: 1) the nonlinear models add the stretching of the mid-plane "
           "(the axial force of the immovable supports), a cubic term K_ijkl q q q; 2) that "
           "force is the gradient of a non-negative quartic energy (EA/8 ∫ w_x^4, or the "
           "integrated form), so it always adds stiffness -- hardening, whatever the sign "
           "of P (notebook 1, docs/MODEL.md section 2.4 point 5); a stiffer beam deflects "
           "less under the same loads; 3) the effect grows like (W/r_g)^2/(1 - P/P_cr): "
           "small here because the deflection is about a third of the radius of gyration; "
           "4) with more compressive prestress the linear beam is softer, it deflects more, "
           "and the relative stiffening of the stretching term is larger, so the gap "
           "between linear and nonlinear widens (the widget at P/P_cr = 0.6); 5) the paper's "
           "'softening' (nonlinear larger) contradicts its own equation.",
    discussion="Ask for the sign argument without any code (energy), then the size "
               "argument (W/r_g). Students who answer 'the nonlinear model is more exact so "
               "it gives less' have not yet said why; push for the stiffness.",
))
