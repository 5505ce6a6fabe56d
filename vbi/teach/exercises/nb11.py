"""Exercises of notebook 11 (the impact factor over many roads: a Monte Carlo study)."""

from functools import cache

import numpy as np

from vbi.teach.exercises import Exercise, Mistake, reference, register

#: the speed of exercises 11.1-11.2 (m/s): where the static-IC impact factor is largest
SPEED = 35.0


@cache
def _ip(road, ics, model="local"):
    """The notebook's row at SPEED: IP over its roads (as many as the notebook uses); one
    sweep per setting in a process, shared by the answers and the expected mistakes."""
    from vbi.studies.paper import monte_carlo, monte_carlo_grid

    _, n_roads = monte_carlo_grid()
    return monte_carlo([SPEED], n_roads, settings=((road, ics),),
                       models=(model,))[(road, ics)][model][0]


def _answer_1():
    return float(np.mean(_ip("B", "static")))


register(Exercise(
    id="11.1", title="The mean impact factor over the roads", kind="compute",
    answer=_answer_1, unit="", rel_tol=0.02,
    tol_reason="computed from the notebook's array (or its printed table to three "
               "digits): 2 % covers the rounding, not another row of the table",
    hints=("The table `mc` is indexed by (road class, initial conditions), then by model; "
           "each array has one row per speed of `speeds` and one column per road.",
           "Pick the row of 35 m/s: `i = list(speeds).index(35.0)`, in the class B, "
           "static-IC, local array.",
           "Average that row over the roads (np.mean): every road counts once."),
    mistakes=(
        Mistake(value=lambda: float(np.mean(_ip("B", "zero"))),
                hint="that is the zero-IC table: the exercise asks for the vehicle "
                     "starting in equilibrium (static ICs)",
                what="used the zero-IC table"),
        Mistake(value=lambda: float(_ip("B", "static")[0]),
                hint="that is one road (seed 0, the first column); average over every "
                     "road of the row",
                what="one road instead of the mean"),
    ),
    discussion="Ask how far the paper's single road (seed 0) is from the mean, and "
               "whether a second single road would have told the same story.",
))


def _q95_ratio():
    return float(np.quantile(_ip("C", "static"), 0.95) / np.quantile(_ip("B", "static"),
                                                                     0.95))


register(Exercise(
    id="11.2", title="A rougher road: the mean or the tail?", kind="predict",
    answer=_q95_ratio, unit="", rel_tol=0.03,
    tol_reason="np.quantile of the notebook's rows gives the answer exactly; 3 % allows "
               "reading the two quantiles off the printed table to three digits",
    hints=("A 95 % quantile is the value 95 % of the roads stay below: "
           "np.quantile(row, 0.95).",
           "Take the 35 m/s row of the class C and of the class B table (static ICs, "
           "local) and compute each row's 95 % quantile.",
           "Hand in quantile(C) / quantile(B), a pure number."),
    mistakes=(
        Mistake(value=lambda: float(np.mean(_ip("C", "static")) / np.mean(_ip("B", "static"))),
                hint="that is the ratio of the means; the exercise asks for the 95 % "
                     "quantiles, the tail that a design allowance is about",
                what="ratio of the means"),
        Mistake(value=lambda: float(np.quantile(_ip("C", "static"), 0.05)
                                    / np.quantile(_ip("B", "static"), 0.05)),
                hint="that is the ratio of the 5 % quantiles (the low tail); use 0.95",
                what="5 % quantiles"),
        Mistake(value=lambda: 1.0 / reference("11.2"),
                hint="the ratio is upside down: class C over class B",
                what="B over C"),
    ),
    discussion="The rougher class barely moves the mean at this speed but widens the "
               "spread: the exceedance of an allowance is a property of the tail, which "
               "one road cannot show.",
))

register(Exercise(
    id="11.3", title="What one road cannot tell a designer", kind="explain", answer=None,
    rubric="A full answer: 1) the paper's figures use one random road (one seed), i.e. one "
           "sample of a random impact factor; a second seed gives a different curve, so "
           "one road gives neither the mean nor the spread; 2) a design allowance such as "
           "AASHTO's IM = 0.33 is a statement about the tail: how often IP exceeds it, "
           "which needs the distribution over many roads (the exceedance probability, the "
           "95 % quantile); 3) the number of roads needed is set by how fast the 95 % "
           "quantile settles (the convergence plot): tens of roads at least, more for "
           "rarer events; 4) with zero initial conditions the vehicle's drop onto its "
           "springs dominates: almost every road exceeds the allowance at middle speeds, an "
           "artefact; the static (equilibrium) start is the one to judge an allowance with.",
    discussion="Link to design codes: an allowance is calibrated on measured and simulated "
               "distributions, for vehicles in equilibrium on an approach; ask what else "
               "(approach roughness, several vehicles) a real calibration includes.",
))
