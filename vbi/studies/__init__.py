"""Studies built from many crossings: parameter sweeps (:mod:`~vbi.studies.sweep`), the
paper's parameter studies and Monte Carlo statistics (:mod:`~vbi.studies.paper`), and the
independent finite-element check (:mod:`~vbi.studies.fe`)."""
