"""Exercises of notebook 05 (road roughness, Table 1 and Fig. 9)."""

from vbi.teach.exercises import Exercise, Mistake, register


def _span() -> float:
    from vbi import load_case

    return load_case("table2").beam.L


def _sigma_mm(road_class: str = "C", n_min: float | None = None, n0_squared=True) -> float:
    """Standard deviation of the profile's cosines with n >= n_min (default 1/L), in mm,
    summed from the generator's own amplitudes: each cosine carries a_k^2/2."""
    import numpy as np

    from vbi import roughness_classes
    from vbi.model.road import N0, RoadProfile

    road = RoadProfile(roughness_classes()[road_class])
    n_min = 1.0 / _span() if n_min is None else n_min
    keep = road.frequencies >= n_min
    variance = float(np.sum(road.amplitudes[keep] ** 2) / 2.0)
    return 1000.0 * np.sqrt(variance / (1.0 if n0_squared else N0**2))


register(Exercise(
    id="05.1", title="The roughness a span sees",
    kind="compute", answer=lambda: _sigma_mm(), unit="mm",
    rel_tol=0.01,
    tol_reason="a closed-form integral, so the only rounding is the student's; the "
               "reference sums the generator's own cosines, which reproduce the integral "
               "to better than 0.1 %",
    hints=(
        "σ² is the area under the PSD over the band that is kept: integrate "
        "S(n) = S(n0)(n/n0)^-2 from the new n_min to n_max.",
        "The waves shorter than the span have n >= 1/L: that is the new lower limit. "
        "The integral of n^-2 is -1/n.",
        "σ² = S(n0) n0² (1/n_min - 1/n_max) with n_min = 1/L; take class C's S(n0) from "
        "Table 1, the square root, and convert m to mm.",
    ),
    mistakes=(
        Mistake(value=lambda: _sigma_mm(n_min=0.01),
                hint="that is the whole band, the σ of the notebook's table; keep only the "
                     "waves shorter than the span: which n_min is that?",
                what="kept the full band n_min = 0.01 cycle/m"),
        Mistake(value=lambda: _sigma_mm(n0_squared=False),
                hint="S(n) = S(n0)(n/n0)^-2 = S(n0) n0² n^-2: did you drop the n0²?",
                what="left out n0² in the integral"),
        Mistake(value=lambda: _sigma_mm() ** 2,
                hint="that is the variance σ² (in mm²); take its square root",
                what="gave the variance"),
        Mistake(value=lambda: _sigma_mm() / 1000,
                hint="give σ in mm, not in m",
                what="answered in m"),
        Mistake(value=lambda: _sigma_mm("B"),
                hint="check the class: the exercise is about a class C road",
                what="used class B's S(n0)"),
    ),
    discussion="Removing the waves longer than the span removes more than half of σ: the "
               "variance of an ISO road sits in its longest waves (1/n_min dominates the "
               "bracket). Those long waves lift the vehicle and the bridge's approach "
               "together and hardly excite the beam; what loads a 20 m span is the short-"
               "wave part. This is also why one 100 m realisation's σ wanders (the longest "
               "waves are barely sampled).",
))


register(Exercise(
    id="05.2", title="Why a tyre is in tension at t = 0", kind="explain", answer=None,
    rubric="A full answer: 1) zero initial conditions set every displacement and velocity "
           "to zero: body, axles and beam at rest in their unloaded positions, the tyres "
           "unstretched and carrying no weight; 2) the tyre's compression is then the road "
           "height under it, δ = r(x_a), and its rate V r'(x_a), so the first force is "
           "k r + c V r' and has the road's sign: where the road lies below the wheel (r < 0, "
           "the rear tyre on the approach road here) the tyre pulls; 3) with one seed the "
           "classes are the same profile scaled by sqrt(S(n0)): S(n0) is four times larger "
           "from class to class, the heights and so the force at t = 0 twice as large; "
           "4) with static initial conditions the tyres start compressed by the static axle "
           "loads (tens of kN), far more than k r of a few millimetres of road, so nothing "
           "pulls; 5) it is an artefact of the start, not a loss of contact caused by the "
           "road -- the package reports it separately (tension_at_start).",
    discussion="Ask what a real tyre would do at t = 0 (it cannot pull: the wheel is in the "
               "air until gravity brings it down -- the unilateral model below), and whether "
               "the artefact matters for the beam (it is over before the vehicle is far on "
               "the span, but it sets the vehicle bouncing).",
))


def _first_lifting_class(ics: str = "static"):
    """The first class of Table 1 on which a unilateral tyre leaves the road during the
    run, at the paper's 15 m/s, seed 0."""
    from vbi import load_case, roughness_classes
    from vbi.solve.solver import simulate

    case = load_case("table2")
    for name in roughness_classes():
        s = simulate(case, road=name, ics=ics, unilateral=True, static=False).summary()
        if s["contact_lost"]:
            return name
    raise RuntimeError("no class of Table 1 lifts a wheel")


def _answer_3() -> float:
    from vbi import roughness_classes

    return roughness_classes()[_first_lifting_class("static")]


def _neighbour(step: int) -> float:
    """S(n0) of the class ``step`` rows from the answer's in Table 1 (from the cached
    reference answer: no new runs)."""
    from vbi import roughness_classes
    from vbi.teach.exercises import reference

    values = list(roughness_classes().values())
    k = min(range(len(values)), key=lambda i: abs(values[i] - reference("05.3")))
    return values[k + step]


def _index() -> float:
    """The answer's row in Table 1, counted from 1 (A = 1)."""
    from vbi import roughness_classes
    from vbi.teach.exercises import reference

    values = list(roughness_classes().values())
    return 1.0 + min(range(len(values)), key=lambda i: abs(values[i] - reference("05.3")))


register(Exercise(
    id="05.3", title="The first road class that lifts a wheel",
    kind="predict", answer=_answer_3, unit="m³ (the class's S(n0))",
    rel_tol=0.01,
    tol_reason="Table 1's values are exact; 1 % accepts a rounded S(n0) and nothing of a "
               "neighbouring class, a factor of four away",
    hints=(
        "With static initial conditions only the road can lift a wheel. In the widget: "
        "initial = static, tick 'unilateral tyres', and try the classes in turn.",
        "Start at class A and go up; read the end of the summary line: 'contact lost "
        "during the crossing' or 'no loss of contact'.",
        "Hand in the S(n0) of the first class that loses contact, from Table 1 "
        "(vbi.roughness_classes()[letter], in m³).",
    ),
    mistakes=(
        Mistake(value=lambda: _neighbour(-1),
                hint="on that class the tyre pulls only with zero initial conditions (the "
                     "start sets the vehicle bouncing); with static ones it stays loaded -- "
                     "set the widget's 'initial' to static",
                what="took the class that loses contact with zero ICs (the bilateral table)"),
        Mistake(value=lambda: _neighbour(+1),
                hint="a wheel already leaves the road on a smoother class; try the classes "
                     "below this one",
                what="one class too rough"),
        Mistake(value=lambda: 1e6 * _neighbour(0),
                hint="give S(n0) in m³: Table 1 lists it in units of 1e-6 m³",
                what="gave S(n0) in 1e-6 m^3"),
        Mistake(value=_index,
                hint="give the class's S(n0) in m³, not its position in Table 1",
                what="gave the class's index"),
    ),
    discussion="The naive prediction from the zero-IC table is class C; with static ICs the "
               "class C tyres stay loaded at 15 m/s, and the first lift-off is one class "
               "rougher. At 30 m/s class C lifts too: the answer depends on the speed (and "
               "on the seed -- notebook 9). Ask why the bilateral model hides all of this "
               "(it lets the tyre pull).",
))

