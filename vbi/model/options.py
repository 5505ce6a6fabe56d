"""Solver options (model, damping, initial conditions, modes, time step, road) with
validation.

The physics of each option is in docs/MODEL.md sections 2-5; this module only checks that the
choice exists and the numbers make sense.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace

import numpy as np

from vbi.errors import ParameterError, VbiInputError
from vbi.model.cases import roughness_classes
from vbi.model.params import to_number

#: Beam models of docs/MODEL.md section 2.
MODELS = ("linear", "local", "integrated")
#: Damping models of the beam (see :class:`vbi.model.galerkin.BeamConstants`): the paper's
#: Kelvin-Voigt PDE term (default), a constant modal ratio, and Rayleigh damping.
DAMPING_MODELS = ("kelvin-voigt", "modal", "rayleigh")
#: The two modes at which Rayleigh damping has the given ratio when none are asked for.
DEFAULT_RAYLEIGH_MODES = (1, 2)
#: Initial conditions of docs/MODEL.md section 5.
INITIAL_CONDITIONS = ("zero", "static")
#: Default cap on the time steps of one run (``max_steps``): 1000 s of a crossing at the
#: default 1 ms step, about 0.2 GB of histories for the half-car with 3 modes and 5 s of
#: compiled integration. The paper's longest run (Fig. 12 at 5 m/s) takes 5 279 steps.
MAX_STEPS = 1_000_000
#: Largest number of Galerkin modes accepted. Sine modes to 50 resolve wavelengths of
#: L/25 -- far below anything a vehicle on a beam excites -- and keep the cubic tensor
#: (n^4 entries) under 50 MB.
MAX_MODES = 50


def check_choice(kind: str, value: str, allowed) -> str:
    if value not in allowed:
        raise VbiInputError(f"unknown {kind} '{value}'; allowed: {', '.join(allowed)}")
    return value


def road_names() -> tuple[str, ...]:
    return ("none", *roughness_classes())


def check_damping(damping: object, damping_ratio: object = None,
                  rayleigh_modes: object = None
                  ) -> tuple[str, float | None, tuple[int, int] | None]:
    """Validate a damping model with its parameters; returns them normalised.

    ``damping_ratio`` ζ (dimensionless, in [0, 1)) is required by ``"modal"`` and
    ``"rayleigh"`` and refused by ``"kelvin-voigt"`` (whose damping is set by ``eta``);
    ``rayleigh_modes`` are the two distinct modes (>= 1) where Rayleigh damping has the
    ratio ζ (``None``: :data:`DEFAULT_RAYLEIGH_MODES`), refused by the other models.
    Returns ``(damping, damping_ratio, rayleigh_modes)``: the ratio a float or ``None``, the
    modes a sorted pair of ints or ``None``. Raises :class:`ParameterError`.
    """
    if not isinstance(damping, str) or damping not in DAMPING_MODELS:
        raise ParameterError("damping", damping, "one of " + ", ".join(
            f"'{m}'" for m in DAMPING_MODELS), "the beam's damping model")
    ratio = None
    allowed = "a finite number in [0, 1)"
    if damping == "kelvin-voigt" and damping_ratio is not None:
        raise ParameterError(
            "damping_ratio", damping_ratio, "None (not given) with damping = "
            "'kelvin-voigt'", "the Kelvin-Voigt damping is set by the beam's eta; a "
            "ratio would be ignored: use damping = 'modal' or 'rayleigh' with it")
    if damping != "kelvin-voigt" and damping_ratio is None:
        raise ParameterError("damping_ratio", None, f"{allowed} with damping = '{damping}'",
                             "the modal and Rayleigh models need the damping ratio zeta "
                             "(--zeta on the command line)")
    if damping != "kelvin-voigt":
        try:
            ratio = to_number("damping_ratio", damping_ratio)
        except ParameterError as exc:
            raise ParameterError("damping_ratio", damping_ratio, allowed, exc.reason) from None
        if not 0 <= ratio < 1:
            raise ParameterError("damping_ratio", damping_ratio, allowed,
                                 "a damping ratio of 1 or more is critically damped or "
                                 "overdamped" if ratio >= 1 else "a negative ratio feeds "
                                 "energy into the beam")
    if damping != "rayleigh":
        if rayleigh_modes is not None:
            raise ParameterError("rayleigh_modes", rayleigh_modes, "None (not given) with "
                                 f"damping = '{damping}'", "only Rayleigh damping uses it")
        return damping, ratio, None
    if rayleigh_modes is None:
        return damping, ratio, DEFAULT_RAYLEIGH_MODES
    modes_allowed = "two distinct integers >= 1, e.g. (1, 2)"
    iterable = isinstance(rayleigh_modes, Iterable) and not isinstance(rayleigh_modes,
                                                                        str | bytes)
    try:
        modes = tuple(to_integer("rayleigh_modes", m) for m in rayleigh_modes) if iterable else ()
    except ParameterError:
        modes = ()
    if len(modes) != 2:
        raise ParameterError("rayleigh_modes", rayleigh_modes, modes_allowed)
    if min(modes) < 1 or modes[0] == modes[1]:
        raise ParameterError("rayleigh_modes", rayleigh_modes, modes_allowed,
                             "a Rayleigh fit needs two different modes")
    return damping, ratio, tuple(sorted(modes))


@dataclass(frozen=True)
class SolverOptions:
    """How to integrate a crossing.

    Parameters
    ----------
    model : {"linear", "local", "integrated"} or None
        Beam model (docs/MODEL.md section 2). ``None`` (default) is the case's own:
        ``"local"`` for ``table2`` and ``moving-force``; ``"linear"`` for the validation
        cases ``moving-mass`` and ``moving-oscillator``.
    damping : {"kelvin-voigt", "modal", "rayleigh"}
        The beam's damping model (physics: :class:`vbi.model.galerkin.BeamConstants`);
        ``"kelvin-voigt"`` (default, the paper's) from the case's ``eta``. Only the
        ``table2`` and ``moving-force`` cases take the others.
    damping_ratio : float or None
        Damping ratio ζ (dimensionless, ``0 <= ζ < 1``) of ``"modal"`` and ``"rayleigh"``,
        required by them; ``None`` (default) with ``"kelvin-voigt"``, which refuses it.
    rayleigh_modes : (int, int) or None
        The two distinct modes (>= 1) where Rayleigh damping has the ratio ζ; ``None``
        (default) is ``(1, 2)`` for ``"rayleigh"``; refused by the other models.
    ics : {"zero", "static"}
        Initial conditions (docs/MODEL.md section 5). Default ``"zero"`` as the paper.
    n_modes : int
        Number of sine modes, 1..50. Default 3 as the paper.
    dt : float or None
        Time step in s (> 0); ``None`` picks the case's converged default.
    t_end : float or None
        End time in s (``t = 0`` when the front load reaches the beam; it must be later
        than the start, which is negative with an approach run-in); ``None``: per case.
    road : {None, "none", "A", "B", "C", "D", "E"}
        Road roughness. ``None`` (default): the case's own ``Sn0`` (Table 2: class B, as the
        paper); ``"none"``: a smooth road; a letter: that class of Table 1.
    seed : int
        Seed of the road's random phases (>= 0); the same seed gives the same road.
    unilateral : bool
        Tyres cannot pull: contact force ``max(0, .)``, wheel free while airborne.
    newton_tol : float
        Newton-Raphson tolerance on the relative residual, > 0 and < 1.
    newton_max_iter : int
        Newton-Raphson iteration cap per step, >= 1.
    max_steps : int
        The most time steps one run may take (default :data:`MAX_STEPS`); a longer run is
        refused before it starts, with the steps and memory it would need.
    """

    model: str | None = None
    damping: str = "kelvin-voigt"
    damping_ratio: float | None = None
    rayleigh_modes: tuple[int, int] | None = None
    ics: str = "zero"
    n_modes: int = 3
    dt: float | None = None
    t_end: float | None = None
    road: str | None = None
    seed: int = 0
    unilateral: bool = False
    newton_tol: float = 1e-10
    newton_max_iter: int = 30
    max_steps: int = MAX_STEPS

    def __post_init__(self) -> None:
        if self.model is not None:
            check_choice("model", self.model, MODELS)
        damping, ratio, modes = check_damping(self.damping, self.damping_ratio,
                                              self.rayleigh_modes)
        object.__setattr__(self, "damping_ratio", ratio)
        if self.rayleigh_modes is not None:
            object.__setattr__(self, "rayleigh_modes", modes)
        check_choice("initial conditions", self.ics, INITIAL_CONDITIONS)
        if self.road is not None:
            check_choice("road class", self.road, road_names())
        self._integer("n_modes", 1, f"an integer from 1 to {MAX_MODES}", MAX_MODES)
        self._integer("seed", 0, "an integer >= 0")
        if self.dt is not None:
            dt = to_number("dt", self.dt)
            if dt <= 0:
                raise ParameterError("dt", self.dt, "a finite number of seconds > 0")
            object.__setattr__(self, "dt", dt)
        if self.t_end is not None:
            object.__setattr__(self, "t_end", to_number("t_end", self.t_end))
        if self.dt is not None and self.t_end is not None and 0 < self.t_end <= self.dt:
            raise ParameterError("dt", self.dt, f"smaller than t_end = {self.t_end:g} s")
        tol = to_number("newton_tol", self.newton_tol)
        if not 0 < tol < 1:
            raise ParameterError("newton_tol", self.newton_tol, "a number in (0, 1)")
        object.__setattr__(self, "newton_tol", tol)
        self._integer("newton_max_iter", 1, "an integer >= 1")
        if not isinstance(self.unilateral, bool):
            raise ParameterError("unilateral", self.unilateral, "True or False")
        self._integer("max_steps", 1, "an integer >= 1")

    def _integer(self, name: str, low: int, allowed: str, high: float = math.inf) -> None:
        """Store option ``name`` as an int, or raise unless ``low <= value <= high``."""
        value = to_integer(name, getattr(self, name))
        if not low <= value <= high:
            raise ParameterError(name, getattr(self, name), allowed)
        object.__setattr__(self, name, value)

    def replace(self, **changes) -> SolverOptions:
        """A validated copy with some options changed; an unknown name is an input error."""
        unknown = [k for k in changes if k not in OPTION_FIELDS]
        if unknown:
            raise VbiInputError(f"unknown solver option '{unknown[0]}'; the options are: "
                                f"{', '.join(OPTION_FIELDS)}")
        return replace(self, **changes)

    @classmethod
    def coerce(cls, options: object) -> SolverOptions:
        """``options`` as a :class:`SolverOptions`: itself, ``None`` (the defaults) or a
        mapping of option names to values."""
        if options is None:
            return cls()
        if isinstance(options, cls):
            return options
        if isinstance(options, Mapping):
            return cls().replace(**options)
        raise VbiInputError(f"options must be a SolverOptions, a dict of option names or "
                            f"None, not {type(options).__name__}")


OPTION_FIELDS = tuple(f.name for f in fields(SolverOptions))

#: exact integers in floating point go up to 2**53
_EXACT = 2**53


def to_integer(name: str, raw: object) -> int:
    """An exact integer: a Python or NumPy integer, a string of digits, or a float with an
    integral value below 2**53 (larger floats are not exact integers)."""
    if isinstance(raw, bool):
        raise ParameterError(name, raw, "an integer")
    if isinstance(raw, int | np.integer):
        return int(raw)
    if isinstance(raw, str):
        try:
            return int(raw.strip())
        except ValueError:
            pass
    value = to_number(name, raw)
    if value != math.floor(value) or abs(value) >= _EXACT:
        raise ParameterError(name, raw, "an integer, written as one (e.g. 7)"
                             if isinstance(raw, str) else "an exact integer")
    return int(value)


#: options whose sweep values are names, not numbers
NAMED_OPTIONS = ("model", "ics", "road", "damping")


def parse_values(name: str, text: str) -> list:
    """Parse a sweep's ``--values``: ``"A:B:STEP"`` (inclusive of B) or ``"v1,v2,..."``
    (names for ``model``, ``ics``, ``road`` and ``damping``)."""
    text = text.strip()
    if name in NAMED_OPTIONS:
        values = [v.strip() for v in text.split(",") if v.strip()]
    elif ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise VbiInputError(f"--values for '{name}': expected A:B:STEP, got '{text}'")
        a, b, step = (to_number(name, p) for p in parts)
        if step <= 0 or b < a:
            raise VbiInputError(
                f"--values for '{name}': need STEP > 0 and B >= A, got '{text}'"
            )
        count = math.floor((b - a) / step + 1e-9) + 1
        if count > 100_000:
            raise VbiInputError(f"--values for '{name}': {count} values is too many")
        return [a + i * step for i in range(count)]
    else:
        values = [to_number(name, p) for p in text.split(",") if p.strip()]
    if not values:
        raise VbiInputError(f"--values for '{name}': no values in '{text}'")
    return values
