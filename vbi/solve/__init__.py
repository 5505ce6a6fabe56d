"""Solving a crossing: the problems (:mod:`~vbi.solve.problems`, the protocol the integrator
reads), the tyre map that couples every vehicle to the beam (:mod:`~vbi.solve.coupling`),
the traffic of a run, Newmark with Newton-Raphson (:mod:`~vbi.solve.newmark`, the NumPy
reference loop) and its C kernel (:mod:`~vbi.solve.backends`), the static crossing, the
result, and :func:`~vbi.solve.solver.simulate` (docs/MODEL.md sections 3-6)."""
