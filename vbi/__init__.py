"""vbi -- reference workbook for the nonlinear vehicle-bridge interaction of
Sheng & Wang (2017), *The geometrically nonlinear dynamic responses of simply supported
beams under moving loads*, Appl. Math. Model., doi:10.1016/j.apm.2017.03.064.

Importing :mod:`vbi` is cheap: no plotting backend, no network, no SymPy. The entry points
are :func:`vbi.load_case`, :func:`vbi.simulate`, :func:`vbi.sweep`; the layers ``vehicles``
< ``model`` < ``solve`` < ``studies`` < ``teach`` < the command line (tests/test_layout.py).
"""

#: every name, imported on first use: ``import vbi`` loads nothing else (the command line
#: then catches a Ctrl-C during its start-up, :mod:`vbi.__main__`)
_LAZY = {"simulate": "vbi.solve.solver", "sweep": "vbi.studies.sweep",
         **dict.fromkeys(("galerkin_system", "BeamConstants", "GalerkinSystem",
                          "coupled_halfcar_matrices"), "vbi.model.galerkin"),
         **dict.fromkeys(("ParameterError", "VbiInputError"), "vbi.errors"),
         **dict.fromkeys(("case_entries", "list_cases", "load_case", "roughness_classes"),
                         "vbi.model.cases"),
         **dict.fromkeys(("MODELS", "Scenario", "SolverOptions"), "vbi.model.options"),
         **dict.fromkeys(("Beam", "G", "HalfCar", "MovingForceCase", "MovingMassCase",
                          "MovingOscillatorCase", "Table2Case"), "vbi.model.params")}


def __getattr__(name):
    """Numerical names are imported on first use, so that ``import vbi`` stays light (and
    ``__version__``: importlib.metadata costs a new process ~70 ms)."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("vbi-workbook")
        except PackageNotFoundError:  # a source tree that is not installed
            return "0+unknown"
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'vbi' has no attribute {name!r}")


__all__ = [
    "G", "MODELS", "Beam", "BeamConstants", "GalerkinSystem", "HalfCar", "MovingForceCase",
    "MovingMassCase", "MovingOscillatorCase", "ParameterError", "Scenario", "SolverOptions",
    "Table2Case", "VbiInputError", "case_entries", "coupled_halfcar_matrices",
    "galerkin_system", "list_cases", "load_case", "roughness_classes", "simulate", "sweep",
]
