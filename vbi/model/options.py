"""What a run simulates (:class:`Scenario`: beam model, damping, initial conditions, road,
tyres) and how it is integrated (:class:`SolverOptions`: modes, time step, end, Newton), with
validation: the physics of each setting is in docs/MODEL.md sections 2-5.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace

import numpy as np

from vbi.errors import ParameterError, VbiInputError, shown
from vbi.model.cases import roughness_classes
from vbi.model.params import to_number

#: Beam models of docs/MODEL.md section 2.
MODELS = ("linear", "local", "integrated")
#: Damping models of the beam (:class:`vbi.model.galerkin.BeamConstants`), the paper's first.
DAMPING_MODELS = ("kelvin-voigt", "modal", "rayleigh")
#: The two modes at which Rayleigh damping has the given ratio when none are asked for.
DEFAULT_RAYLEIGH_MODES = (1, 2)
#: Initial conditions of docs/MODEL.md section 5.
INITIAL_CONDITIONS = ("zero", "static")
#: Default cap on the time steps of one run (``max_steps``): 1000 s of a crossing at the
#: default 1 ms step (the paper's longest run, Fig. 12 at 5 m/s, takes 5 279 steps).
MAX_STEPS = 1_000_000
#: Largest number of Galerkin modes accepted: wavelengths to L/25, far below anything a
#: vehicle excites, and a cubic tensor (n^4 entries) under 50 MB.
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
    """``(damping, damping_ratio, rayleigh_modes)`` validated and normalised (the ratio a
    float or None, the modes a sorted pair or None), else :class:`ParameterError`: ζ in
    [0, 1) is required by "modal" and "rayleigh", refused by "kelvin-voigt" (set by
    ``eta``); the modes (two distinct, >= 1; None: :data:`DEFAULT_RAYLEIGH_MODES`) only
    by "rayleigh"."""
    if not isinstance(damping, str) or damping not in DAMPING_MODELS:
        raise ParameterError("damping", damping, "one of " + ", ".join(
            f"'{m}'" for m in DAMPING_MODELS), "the beam's damping model")
    ratio, allowed = None, "a finite number in [0, 1)"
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
    if max(modes) > MAX_MODES:
        raise ParameterError("rayleigh_modes", shown(rayleigh_modes, 60), f"two modes from 1 "
                             f"to {MAX_MODES}")
    if min(modes) < 1 or modes[0] == modes[1]:
        raise ParameterError("rayleigh_modes", rayleigh_modes, modes_allowed,
                             "a Rayleigh fit needs two different modes")
    return damping, ratio, tuple(sorted(modes))


class _Settings:
    """What :class:`Scenario` and :class:`SolverOptions` share: validated copies."""

    def __new__(cls, *args, **kwargs):
        """Refuse an unknown name or too many values in one line, before the dataclass's
        ``__init__`` would raise its TypeError."""
        names = tuple(f.name for f in fields(cls))
        unknown = [k for k in kwargs if k not in names]
        if unknown:
            raise VbiInputError(f"unknown {cls._KIND} {shown(unknown[0])}; the "
                                f"{cls._KIND}s are: {', '.join(names)}")
        if len(args) > len(names):
            raise VbiInputError(f"{cls.__name__} takes at most {len(names)} values "
                                f"({', '.join(names)}), not {len(args)}")
        return super().__new__(cls)

    def _convert(self, name: str, convert, ok=lambda v: True, allowed: str = "") -> None:
        """Store field ``name`` converted by ``convert``, or raise unless ``ok(value)``."""
        value = convert(name, getattr(self, name))
        if not ok(value):
            raise ParameterError(name, getattr(self, name), allowed)
        object.__setattr__(self, name, value)

    def replace(self, **changes):
        """A validated copy with some fields changed; an unknown name is an input error."""
        return replace(self, **changes)

    @classmethod
    def coerce(cls, value: object):
        """``value`` as this class: itself, ``None`` (the defaults) or a mapping of names."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            return cls().replace(**value)
        raise VbiInputError(f"{cls._ARG} must be a {cls.__name__}, a dict of "
                            f"{cls._KIND} names or None, not {type(value).__name__}")


@dataclass(frozen=True)
class Scenario(_Settings):
    """What is simulated beyond the case's parameters: the beam model and its damping, the
    initial conditions, the road and the tyres (each as its field's comment says)."""

    _KIND, _ARG = "scenario setting", "scenario"
    #: beam model (docs/MODEL.md section 2); None: the case's own ("linear" for the
    #: validation cases moving-mass and moving-oscillator, else "local")
    model: str | None = None
    #: the beam's damping model: "kelvin-voigt" (the paper's, from the case's eta), or
    #: "modal" or "rayleigh" (table2 and moving-force)
    damping: str = "kelvin-voigt"
    damping_ratio: float | None = None  #: ζ in [0, 1) of "modal" and "rayleigh" (only)
    #: the two distinct modes (>= 1) where Rayleigh damping has the ratio ζ; None: (1, 2)
    rayleigh_modes: tuple[int, int] | None = None
    ics: str = "zero"  #: initial conditions "zero" (the paper's) or "static" (MODEL.md sec. 5)
    #: road: None, the case's own Sn0 (table2: class B); "none", smooth; "A".."E", a class
    road: str | None = None
    seed: int = 0  #: seed of the road's random phases (>= 0): the same seed, the same road
    unilateral: bool = False  #: tyres cannot pull: contact force max(0, .), free in the air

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
        self._convert("seed", to_integer, lambda v: 0 <= v < 10**4000,
                      "an integer >= 0 of at most 4000 digits")
        if isinstance(self.unilateral, np.bool_):
            object.__setattr__(self, "unilateral", bool(self.unilateral))
        if not isinstance(self.unilateral, bool):
            raise ParameterError("unilateral", self.unilateral, "True or False")


@dataclass(frozen=True)
class SolverOptions(_Settings):
    """How a crossing is integrated (each option as its field's comment says); what is
    integrated is the case and its :class:`Scenario`."""

    _KIND, _ARG = "solver option", "options"
    n_modes: int = 3  #: number of sine modes, 1..50 (3 as the paper)
    dt: float | None = None  #: time step, s (> 0); None: the case's converged default
    #: end time, s (t = 0: the front load reaches the beam); None: per case
    t_end: float | None = None
    newton_tol: float = 1e-10  #: Newton-Raphson tolerance on the relative residual, in (0, 1)
    newton_max_iter: int = 30  #: Newton-Raphson iteration cap per step, >= 1
    max_steps: int = MAX_STEPS  #: the most steps of one run (a longer one is refused first)

    def __post_init__(self) -> None:
        self._convert("n_modes", to_integer, lambda n: 1 <= n <= MAX_MODES,
                      f"an integer from 1 to {MAX_MODES}")
        if self.dt is not None:
            self._convert("dt", to_number, lambda v: v > 0, "a finite number of seconds > 0")
        if self.t_end is not None:
            self._convert("t_end", to_number)
        if self.dt is not None and self.t_end is not None and 0 < self.t_end <= self.dt:
            raise ParameterError("dt", self.dt, f"smaller than t_end = {self.t_end:g} s")
        self._convert("newton_tol", to_number, lambda v: 0 < v < 1, "a number in (0, 1)")
        self._convert("newton_max_iter", to_integer, lambda v: v >= 1, "an integer >= 1")
        self._convert("max_steps", to_integer, lambda v: v >= 1, "an integer >= 1")


OPTION_FIELDS = tuple(f.name for f in fields(SolverOptions))
SCENARIO_FIELDS = tuple(f.name for f in fields(Scenario))


def split_settings(values: Mapping) -> tuple[dict, dict]:
    """``(scenario changes, option changes)`` of a mapping of names (each name in one of
    :data:`SCENARIO_FIELDS`, :data:`OPTION_FIELDS`); any other name is an input error."""
    unknown = [k for k in values if k not in SCENARIO_FIELDS + OPTION_FIELDS]
    if unknown:
        raise VbiInputError(f"unknown setting '{unknown[0]}'; the scenario's are: "
                            f"{', '.join(SCENARIO_FIELDS)}; the solver options are: "
                            f"{', '.join(OPTION_FIELDS)}")
    return ({k: v for k, v in values.items() if k in SCENARIO_FIELDS},
            {k: v for k, v in values.items() if k in OPTION_FIELDS})


def to_integer(name: str, raw: object) -> int:
    """An exact integer: a Python or NumPy integer, a string written as an integer (``"7"``;
    ``"7.0"`` and ``"1e3"`` are refused like ``"7.5"``), or a float with an integral value
    below 2**53 (larger floats are not exact integers)."""
    if isinstance(raw, bool):
        raise ParameterError(name, raw, "an integer")
    if isinstance(raw, int | np.integer):
        return int(raw)
    if isinstance(raw, str):
        if len(raw.strip()) > 4300:  # Python's limit on the digits int() reads
            raise ParameterError(name, raw, "an integer of at most 4300 digits")
        try:
            if not re.fullmatch(r"\s*[-+]?[0-9]+\s*", raw):  # int() reads '٣', '1_000'
                raise ValueError
            return int(raw.strip())
        except ValueError:
            raise ParameterError(name, raw, "an integer, written as one (e.g. 7)") from None
    value = to_number(name, raw)
    if value != math.floor(value) or abs(value) >= 2**53:
        raise ParameterError(name, raw, "an exact integer")
    return int(value)


#: options whose sweep values are integers, written as one (``3``, not ``3.0``)
INTEGER_OPTIONS = ("seed", "n_modes", "max_steps", "newton_max_iter")

#: the most values ``--values A:B:STEP`` may give (a sweep's runs are capped apart)
MAX_RANGE_VALUES = 100_000

#: options whose sweep values are names, not numbers
NAMED_OPTIONS = ("model", "ics", "road", "damping")


def parse_values(name: str, text: str) -> list:
    """Parse a sweep's ``--values``: ``"A:B:STEP"`` (inclusive of B) or ``"v1,v2,..."``
    (names for ``model``, ``ics``, ``road`` and ``damping``)."""
    text = text.strip()
    items = [v.strip() for v in text.split(",")]
    if "," in text and not all(items):
        raise VbiInputError(f"--values for '{name}': an empty item in '{text}'; give values "
                            f"separated by single commas")
    if name in NAMED_OPTIONS:
        values = [v for v in items if v]
    elif ":" in text:
        if "," in text:
            raise VbiInputError(f"--values for '{name}': '{text}' mixes a range A:B:STEP and a "
                                f"list v1,v2; give one of them (a sweep takes one --values "
                                f"per --param)")
        parts = text.split(":")
        if len(parts) != 3:
            raise VbiInputError(f"--values for '{name}': expected A:B:STEP, got '{text}'")
        convert = to_integer if name in INTEGER_OPTIONS else to_number  # 0.0:3.0:1 no seeds
        a, b, step = (convert(name, p) for p in parts)
        if step <= 0 or b < a:
            raise VbiInputError(f"--values for '{name}': need STEP > 0 and B >= A, got '{text}'")
        span = (b - a) / step  # a tiny STEP: infinitely many values
        count = math.floor(span + 1e-9) + 1 if span < MAX_RANGE_VALUES else MAX_RANGE_VALUES + 1
        if count > MAX_RANGE_VALUES:
            many = f"about {span:.3g}" if span < 1e300 else "more than 10^300"
            raise VbiInputError(f"--values for '{name}': '{text}' gives {many} values, "
                                f"more than the {MAX_RANGE_VALUES:,} a range may give; use a "
                                f"larger STEP")
        values = [a + i * step for i in range(count)]
        return [to_integer(name, v) for v in values] if name in INTEGER_OPTIONS else values
    else:
        # a count is an integer written as one; a seed keeps every digit (above 2^53 too)
        values = [to_integer(name, p) if name in INTEGER_OPTIONS else to_number(name, p)
                  for p in items if p]
    if not values:
        raise VbiInputError(f"--values for '{name}': no values in '{text}'")
    return values
