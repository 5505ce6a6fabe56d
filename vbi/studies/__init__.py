"""Studies built from many crossings: :mod:`~vbi.studies.sweep` (parameter sweeps),
:mod:`~vbi.studies.paper` (the paper's studies, Monte Carlo), :mod:`~vbi.studies.fe` (FE check)."""
