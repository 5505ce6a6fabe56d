"""Exercises of notebook 09 (a critical reproduction: where the paper and the physics part)."""

from vbi.teach.exercises import Exercise, Mistake, register


def _case():
    from vbi.model.cases import load_case

    return load_case("table2")


def _peak(model, **kw):
    from vbi.solve.solver import simulate

    return simulate(_case(), model=model, **kw).summary()["w_mid_peak"]


def _change(model, reverse):
    """Per-cent change of the midspan peak against the linear one (Fig. 7 settings)."""
    kw = {"reverse_cubic_sign": True} if reverse else {}
    return 100 * (_peak(model, **kw) / _peak("linear") - 1)


def _answer_1():
    return _change("integrated", reverse=True)


register(Exercise(
    id="09.1", title="What does the reversed sign do to the integrated model?",
    kind="predict", answer=_answer_1, unit="%", rel_tol=0.05,
    tol_reason="to first order in the cubic coefficient the reversed sign mirrors the "
               "derived change; the second-order asymmetry is about 4 % of the change, so "
               "5 % accepts a careful mirror-image prediction and the computed value, and "
               "rejects the local model's",
    hints=("Start from what the derived integrated model does to the peak (docs/MODEL.md, "
           "section 8, point 1, or run it) and ask what flipping the sign of a small cubic "
           "term does to a small change.",
           "The cubic term changes the peak by a few per cent only; to first order the "
           "change is proportional to the cubic coefficient, so its sign flips with it.",
           "Run simulate(case, model=\"integrated\", reverse_cubic_sign=True) and compare "
           "its summary()[\"w_mid_peak\"] with the linear run's, in per cent."),
    mistakes=(
        Mistake(value=lambda: _change("integrated", reverse=False),
                hint="that is the derived (hardening) integrated model; with the reversed "
                     "sign the beam softens",
                what="gave the derived model's change"),
        Mistake(value=lambda: _change("integrated", reverse=True)
                - _change("integrated", reverse=False),
                hint="you measured from the derived integrated run; the exercise asks for "
                     "the difference from the linear run",
                what="took the change from the derived to the reversed-sign peak"),
        Mistake(value=lambda: _change("local", reverse=True),
                hint="that is the local model (the cell above); the exercise asks for "
                     "model=\"integrated\"",
                what="copied the local model's reversed-sign change"),
    ),
    coincidences="the static curve's table has a load of 3.0 MN",
    discussion="The mirror image is a good prediction because the nonlinear change is "
               "small (the deflection is a third of the radius of gyration); ask what "
               "would break the symmetry (deflections of the order of r_g, notebook 9 "
               "section 2).",
))


def _ip(model, ics):
    from vbi.solve.solver import simulate

    return simulate(_case(), model=model, ics=ics).summary()["impact_factor"]


def _ratio(model):
    return _ip(model, "zero") / _ip(model, "static")


def _answer_2():
    return _ratio("linear")


register(Exercise(
    id="09.2", title="Zero against static initial conditions at 15 m/s", kind="compute",
    answer=_answer_2, unit="", rel_tol=0.02,
    tol_reason="a ratio of two computed impact factors; printed to three decimals they "
               "give it within 1 %; 2 % still rejects the local model's ratio",
    hints=("Run the linear model twice at the Table 2 settings, with ics=\"zero\" and with "
           "ics=\"static\", and take the impact factor of each.",
           "The impact factor is summary()[\"impact_factor\"] (eq. 45), not the peak "
           "deflection.",
           "Divide the zero-IC impact factor by the static-IC one."),
    mistakes=(
        Mistake(value=lambda: 1 / _ratio("linear"),
                hint="the ratio is upside down: zero-IC impact factor over static-IC one",
                what="static over zero"),
        Mistake(value=lambda: _ratio("local"),
                hint="that is the local model's ratio (the table above); the exercise asks "
                     "for the linear model",
                what="used the local model"),
        Mistake(value=lambda: _peak("linear", ics="zero") / _peak("linear", ics="static"),
                hint="you divided the peak deflections; the exercise asks for the impact "
                     "factors, (R_d - R_s)/R_s",
                what="ratio of R_d instead of IP"),
    ),
    coincidences="the body's drop of 2.3 cm (cells 9-10) and the damping ratios 0.42-2.3 (cell "
                 "22) are other quantities",
    discussion="The peaks differ by about a fifth, the impact factors by more than a "
               "factor of two: IP subtracts R_s, which is the same for both, so a modest "
               "change of R_d is a large change of IP. Ask which start a real vehicle has.",
))

register(Exercise(
    id="09.3", title="Why is one road realisation not enough?", kind="explain",
    answer=None,
    rubric="A full answer: 1) a class B road is a random process; seed 0 is one sample of "
           "it, and the impact factor of one crossing depends on the particular bumps the "
           "wheels meet near midspan; 2) over 50 roads the impact factor at a given speed "
           "spreads widely (the 5-95 % band, 0.32-0.42 wide from 45 m/s up), more than ten "
           "times the largest linear-nonlinear difference of seed 0; 3) so a difference "
           "between two models or two parameter values read from one realisation can be "
           "an accident of that road; 4) conclusions need the mean (or a characteristic "
           "value such as the 95 % fractile) over many realisations, or the same roads "
           "for both models (paired comparison); 5) the paper's statements about the "
           "nonlinear impact factor being larger by a few per cent rest on one road.",
    discussion="Ask how many roads are needed for the mean IP to be known to +-0.02 "
               "(the standard error falls as 1/sqrt(N)); and why comparing the two models "
               "on the *same* roads is much better than comparing independent samples.",
))
