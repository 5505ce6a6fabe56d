"""Exercises of notebook 10 (an independent check: a corotational finite-element beam).

The FE exercise needs OpenSeesPy; :mod:`vbi.studies.fe` is imported inside the answer function,
so this module imports without it.
"""

import numpy as np

from vbi.teach.exercises import Exercise, Mistake, reference, register

#: the load case of the notebook's convergence table: 2 MN crossing at 15 m/s
FORCE, SPEED = 2e6, 15.0
#: the time step of every run of exercise 10.1, and the finest mesh (the reference)
DT, FINEST = 1e-3, 80
#: the meshes of the notebook's convergence table
TABLE_MESHES = (20, 40, 80)
#: the accuracy asked for: 0.15 % of the finest mesh's peak (the coarsest meshes within
#: it and just outside it are 0.134 % and 0.183 % off: a margin either side)
ACCURACY = 1.5e-3


def _beam():
    from vbi.model.cases import load_case

    return load_case("table2").beam.replace(P_ratio=0.0, eta=0.0)


def _smallest_mesh(accuracy):
    """The smallest even number of elements whose peak midspan deflection is within
    ``accuracy`` of the ``FINEST`` mesh's, all on the same time grid."""
    from vbi.studies import fe

    beam = _beam()
    t = np.arange(0.0, beam.L / SPEED + DT / 2, DT)

    def peak(elements):
        w = fe.moving_force_midspan(fe.FEBeam.from_beam(beam, elements=elements), FORCE,
                                    SPEED, t)
        return np.max(np.abs(w))

    finest = peak(FINEST)
    return next(n for n in range(2, FINEST + 1, 2) if abs(peak(n) / finest - 1) <= accuracy)


def _answer_1():
    return _smallest_mesh(ACCURACY)


register(Exercise(
    id="10.1", title="How coarse may the FE mesh be for 0.15 %?", kind="compute",
    answer=_answer_1, unit="elements", rel_tol=0.03,
    tol_reason="an integer count: only the exact number is right, and the neighbouring "
               "even meshes are more than 10 % away; 3 % also rejects the number of nodes",
    hints=("Extend the convergence table to coarser meshes: keep the time step at 1 ms for "
           "every run, including the 80-element reference, so that only the mesh changes.",
           "For each even number of elements n = 2, 4, 6, ... compute the peak |w(L/2)| "
           "with fe.moving_force_midspan and its relative difference from the 80-element "
           "peak.",
           "The error falls roughly like 1/n^2; stop at the first n whose relative "
           "difference is at most 0.0015 (not 0.015)."),
    mistakes=(
        Mistake(value=lambda: float(min(TABLE_MESHES)),
                hint="that is the coarsest mesh of the notebook's table; it is within "
                     "0.15 %, but so are coarser ones: go below it",
                what="read the table's coarsest mesh"),
        Mistake(value=lambda: reference("10.1") + 1,
                hint="count elements, not nodes (n elements have n + 1 nodes)",
                what="gave the number of nodes"),
        Mistake(value=lambda: _smallest_mesh(10 * ACCURACY),
                hint="that mesh is within 1.5 %; the exercise asks for 0.15 %, ten "
                     "times stricter",
                what="used 1.5 % instead of 0.15 %"),
    ),
    discussion="A pitfall to discuss: comparing 1 ms runs with the 0.5 ms reference of the "
               "table mixes the time-step error into the mesh error and can shift the "
               "answer by one mesh. Also: at the vehicle's own weight (0.2 MN) a handful "
               "of elements is enough, because the error comes from the stretching.",
))

register(Exercise(
    id="10.2", title="Which Galerkin model is the beam with immovable ends, and why?",
    kind="explain", answer=None,
    rubric="A full answer: 1) the integrated model; 2) reason from mechanics: without "
           "axial inertia or distributed axial load, axial equilibrium makes the axial "
           "force uniform along the span, N(t); with u(0) = u(L) = 0 the integral of u_x "
           "vanishes and averaging the membrane strain gives N = EA/(2L) * integral of "
           "w_x^2 (minus P); 3) the local model keeps F_N = EA w_x^2/2, which varies along "
           "x and so violates axial equilibrium: it is the beam whose axial displacement "
           "is held at zero at every point; 4) evidence: the corotational FE beam with "
           "immovable ends follows the integrated model to about 0.2 % (static, to two "
           "radii of gyration) and under the moving force, while the FE beam with the "
           "axial displacement fixed at every node follows the local one; 5) the local "
           "model is too stiff (3/2 in the one-mode cubic term, several per cent in "
           "deflection at large loads), but at the paper's loads the difference is small.",
    discussion="Ask why fixing u at every node is unphysical for a bridge (nothing holds "
               "the deck axially between the bearings) and why the two models still agree "
               "at the vehicle's load (deflection well below the radius of gyration).",
))
