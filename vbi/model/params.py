"""Parameter objects of the paper's cases, with validation.

Scope: the four cases of docs/MODEL.md section 7 as frozen dataclasses. Every leaf parameter
has a unique name (the keys of ``data/cases/*.toml``, of ``--set NAME=VALUE`` and of keyword
overrides), an SI unit, a rule and a supported range; a value outside them raises
:class:`ParameterError` naming the parameter, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from vbi.common import G, to_number
from vbi.errors import ParameterError, VbiInputError

# --------------------------------------------------------------------------- rules
# A rule is (test, words for the error message).
_RULES: dict[str, tuple[Any, str]] = {
    "positive": (lambda v: v > 0, "a finite number > 0"),
    "nonnegative": (lambda v: v >= 0, "a finite number >= 0"),
    "below_one": (lambda v: v < 1, "a finite number < 1"),
    "unit_interval": (lambda v: 0 <= v < 1, "a finite number in [0, 1)"),
}

_RULE_REASONS = {
    "P_ratio": "the axial compression P = P_ratio * P_cr must stay below the Euler "
    "buckling load P_cr = pi^2 EI / L^2: at P_ratio >= 1 the beam has buckled, and the "
    "linear static deflection grows like 1/(1 - P_ratio), 100 times that of the unstressed "
    "beam at 0.99; negative values mean tension, down to -100",
    "zeta": "a modal damping ratio of 1 or more is critically damped or overdamped",
    "mass_ratio": "m / (rhoA L); a massless load is the moving-force case",
}


#: m/s: the speeds of every case and every vehicle of a run (to the speed of sound)
SPEED_LIMITS = (0.01, 340.0)

#: Why a value outside a parameter's supported range is refused.
RANGE_REASON = ("the supported range of the workbook's model (a slender road bridge and a "
                "road vehicle); outside it the model is not meaningful or the arithmetic "
                "overflows")


def param(unit: str, rule: str, doc: str, *, limits: tuple[float, float],
          optional: bool = False) -> Any:
    """A dataclass field for a physical parameter (SI ``unit``, validation ``rule``, and the
    supported range ``limits = (lo, hi)``, inclusive, in which the model is meaningful)."""
    meta = {"unit": unit, "rule": rule, "doc": doc, "optional": optional, "limits": limits}
    return field(default=None, metadata=meta) if optional else field(metadata=meta)


def check_rule(name: str, value: float, rule: str) -> None:
    """Raise :class:`ParameterError` unless ``value`` satisfies ``rule``."""
    test, words = _RULES[rule]
    if not test(value):
        raise ParameterError(name, value, words, _RULE_REASONS.get(name, ""))


def check_limits(name: str, value: float, limits: tuple[float, float], unit: str) -> None:
    """Raise :class:`ParameterError` unless ``lo <= value <= hi``."""
    lo, hi = limits
    if not lo <= value <= hi:
        unit = "" if unit == "1" else f" {unit}"
        raise ParameterError(name, value, f"from {lo:g} to {hi:g}{unit}",
                             _RULE_REASONS.get(name, RANGE_REASON))


class Parameters:
    """Base of the validated parameter groups: frozen dataclasses whose fields are leaf
    parameters (:func:`param`, names unique across the tree) or nested groups."""

    #: the case name of a case class ("table2", ...); empty for a component group
    case_name: ClassVar[str] = ""

    @classmethod
    def label(cls) -> str:
        """How error messages name this group."""
        return f"case '{cls.case_name}'" if cls.case_name else cls.__name__

    def __post_init__(self) -> None:
        for f in fields(self):
            raw = getattr(self, f.name)
            group = _group_type(f)
            if group is not None and not isinstance(raw, group):  # Table2Case(beam="x")
                hint = ("; a library vehicle goes to simulate(..., vehicles=[...])" if
                        type(raw).__name__ == "Vehicle" else "")
                raise ParameterError(f.name, raw, f"a {group.__name__} (vbi.model.params)",
                                     f"got {type(raw).__name__}{hint}")
            if "rule" not in f.metadata or (raw is None and f.metadata["optional"]):
                continue
            value = to_number(f.name, raw)
            check_rule(f.name, value, f.metadata["rule"])
            check_limits(f.name, value, f.metadata["limits"], f.metadata["unit"])
            object.__setattr__(self, f.name, value)
        self.check_relations()

    def check_relations(self) -> None:
        """Checks that involve more than one parameter (override in subclasses)."""

    # ---------------------------------------------------------------- introspection
    @classmethod
    def leaf_fields(cls) -> dict[str, dataclasses.Field]:
        """All leaf parameter fields of the tree, by name (in declaration order)."""
        out: dict[str, dataclasses.Field] = {}
        for f in fields(cls):
            sub = _group_type(f)
            items = sub.leaf_fields().items() if sub else [(f.name, f)]
            for name, leaf in items:
                if name in out:  # a programming error, caught by the test suite
                    raise TypeError(f"parameter name {name!r} is used twice in {cls.__name__}")
                out[name] = leaf
        return out

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The flat parameter names of this group, in declaration order."""
        return tuple(cls.leaf_fields())

    @classmethod
    def required_names(cls) -> tuple[str, ...]:
        return tuple(n for n, f in cls.leaf_fields().items() if not f.metadata["optional"])

    def values(self) -> dict[str, float | None]:
        """Flat ``{name: value}`` of every leaf parameter (SI units)."""
        out: dict[str, float | None] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out.update(v.values() if isinstance(v, Parameters) else {f.name: v})
        return out

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_values(cls, values: Mapping[str, object], *, what: str = ""):
        """Build from a flat ``{name: value}`` mapping; unknown or missing names raise."""
        what = what or cls.label()
        cls._check_names(values, what)
        missing = [k for k in cls.required_names() if k not in values]
        if missing:
            raise VbiInputError(f"{what}: missing parameter(s) {', '.join(missing)}; every one "
                                f"of {', '.join(cls.required_names())} must be given")
        return cls._build(values)

    @classmethod
    def _build(cls, values: Mapping[str, object]):
        kwargs = {}
        for f in fields(cls):
            if (sub := _group_type(f)) is not None:
                kwargs[f.name] = sub._build(values)
            elif f.name in values:
                kwargs[f.name] = values[f.name]
        return cls(**kwargs)

    def replace(self, **overrides: object):
        """A validated copy with some parameters changed, by flat name
        (``load_case("table2").replace(V=25.0)``)."""
        self._check_names(overrides, self.label())
        return type(self)._build({**self.values(), **overrides})

    @classmethod
    def _check_names(cls, names, what: str) -> None:
        allowed = cls.names()
        for k in names:
            if k not in allowed:
                raise VbiInputError(f"unknown parameter '{k}' for {what}; allowed names: "
                                    f"{', '.join(allowed)}")


def _group_type(f: dataclasses.Field) -> type[Parameters] | None:
    t = f.type if isinstance(f.type, type) else _GROUPS.get(str(f.type))
    return t if isinstance(t, type) and issubclass(t, Parameters) else None


# --------------------------------------------------------------------------- groups
@dataclass(frozen=True)
class Beam(Parameters):
    """Simply supported Euler-Bernoulli beam of docs/MODEL.md section 2 (Table 2 names)."""

    L: float = param("m", "positive", "span", limits=(1.0, 1000.0))
    E: float = param("Pa", "positive", "Young's modulus", limits=(1e6, 1e13))
    A: float = param("m^2", "positive", "cross-section area", limits=(1e-4, 1e3))
    I: float = param("m^4", "positive", "second moment of area", limits=(1e-8, 1e4))  # noqa: E741
    rhoA: float = param("kg/m", "positive", "mass per unit length", limits=(1.0, 1e6))
    eta: float = param("s", "nonnegative", "Kelvin-Voigt internal damping constant",
                       limits=(0.0, 1.0))
    P_ratio: float = param("1", "below_one", "axial compression P / P_cr", limits=(-100.0, 0.99))

    @property
    def EI(self) -> float:
        """Bending stiffness, N m^2."""
        return self.E * self.I

    @property
    def EA(self) -> float:
        """Axial stiffness, N."""
        return self.E * self.A

    @property
    def P_cr(self) -> float:
        """Euler buckling load pi^2 EI / L^2, N."""
        return math.pi**2 * self.EI / self.L**2

    @property
    def P(self) -> float:
        """Axial compressive prestress, N (negative = tension)."""
        return self.P_ratio * self.P_cr

    @property
    def radius_of_gyration(self) -> float:
        """sqrt(I / A), m: the deflection scale at which stretching matters."""
        return math.sqrt(self.I / self.A)

    def omega(self, i: int = 1) -> float:
        """Circular frequency of mode ``i`` with prestress, rad/s (docs/MODEL.md section 2)."""
        lam = i * math.pi / self.L
        return math.sqrt((self.EI * lam**4 - self.P * lam**2) / self.rhoA)


@dataclass(frozen=True)
class HalfCar(Parameters):
    """4-DOF half-car of docs/MODEL.md section 3 (paper Fig. 1, Table 2)."""

    m1: float = param("kg", "positive", "body mass", limits=(1.0, 1e6))
    I1: float = param("kg m^2", "positive", "body pitch inertia", limits=(1.0, 1e8))
    e1: float = param("m", "positive", "rear axle distance behind the centre of mass",
                      limits=(0.05, 50.0))
    e2: float = param("m", "positive", "front axle distance ahead of the centre of mass",
                      limits=(0.05, 50.0))
    m2: float = param("kg", "positive", "rear axle mass", limits=(1.0, 1e6))
    m3: float = param("kg", "positive", "front axle mass", limits=(1.0, 1e6))
    k1: float = param("N/m", "positive", "rear suspension stiffness", limits=(1e2, 1e10))
    k2: float = param("N/m", "positive", "rear tyre stiffness", limits=(1e2, 1e10))
    k3: float = param("N/m", "positive", "front suspension stiffness", limits=(1e2, 1e10))
    k4: float = param("N/m", "positive", "front tyre stiffness", limits=(1e2, 1e10))
    c1: float = param("N s/m", "nonnegative", "rear suspension damping", limits=(0.0, 1e8))
    c2: float = param("N s/m", "nonnegative", "rear tyre damping", limits=(0.0, 1e8))
    c3: float = param("N s/m", "nonnegative", "front suspension damping", limits=(0.0, 1e8))
    c4: float = param("N s/m", "nonnegative", "front tyre damping", limits=(0.0, 1e8))

    @property
    def wheelbase(self) -> float:
        """Axle spacing e1 + e2, m."""
        return self.e1 + self.e2

    @property
    def total_mass(self) -> float:
        return self.m1 + self.m2 + self.m3

    @property
    def static_axle_loads(self) -> tuple[float, float]:
        """Static (rear, front) axle loads F1s, F2s in N (docs/MODEL.md section 6)."""
        ell = self.wheelbase
        return (self.m2 * G + self.m1 * G * self.e2 / ell,
                self.m3 * G + self.m1 * G * self.e1 / ell)


_GROUPS: dict[str, type[Parameters]] = {"Beam": Beam, "HalfCar": HalfCar}


# --------------------------------------------------------------------------- cases
class MovingLoad:
    """What the cases share; for a moving load a run lasts the crossing ``L/V`` (Figs. 4 and
    6 end when the load leaves the beam) in steps of 1 ms, or ``L/V / 2000`` if shorter."""

    vehicle_dofs: ClassVar[int] = 0
    #: a validation case keeps its beam linear and its own damping (named here); ``None``:
    #: any beam model and damping model
    own_damping: ClassVar[str | None] = None
    #: vehicles on tyres on a rough road (roads, unilateral tyres, library vehicles)
    on_road: ClassVar[bool] = False

    @property
    def span(self) -> float:
        """The beam's span, m (``L``, or the ``beam``'s)."""
        return self.beam.L if hasattr(self, "beam") else self.L

    @property
    def speed(self) -> float:
        return self.V

    def default_t_end(self) -> float:
        return self.span / self.speed

    def default_dt(self) -> float:
        return min(1e-3, self.span / self.speed / 2000)


@dataclass(frozen=True)
class Table2Case(MovingLoad, Parameters):
    """Table 2: the half-car crossing the prestressed Kelvin-Voigt beam (Figs. 7-12)."""

    case_name: ClassVar[str] = "table2"

    beam: Beam
    vehicle: HalfCar
    V: float = param("m/s", "positive", "vehicle speed", limits=SPEED_LIMITS)
    Sn0: float = param("m^3", "nonnegative", "road roughness PSD S(n0) at n0 = 0.1 cycle/m",
                       limits=(0.0, 1.0))

    #: the DOFs its vehicle adds to the beam's modes (for the memory estimate of a run)
    vehicle_dofs: ClassVar[int] = 4
    on_road: ClassVar[bool] = True  #: as MovingLoad.on_road

    def default_t_end(self) -> float:
        """3 s, the duration of Fig. 7."""
        return 3.0

    def default_dt(self) -> float:
        """1 ms, converged (``tests/test_solver.py`` checks dt against dt/2); the beam's
        third mode (23 Hz) has 43 steps per period."""
        return 1e-3

    def check_relations(self) -> None:
        ell, L = self.vehicle.wheelbase, self.beam.L
        if ell >= L:
            raise ParameterError("e1+e2", ell, f"shorter than the span L = {L:g} m",
                                 "the paper's half-car has both axles on the beam together; "
                                 "a wheelbase as long as the span is two separate crossings")


@dataclass(frozen=True)
class MovingForceCase(MovingLoad, Parameters):
    """A constant downward force crossing the Table 2 beam (analytical and FE checks)."""

    case_name: ClassVar[str] = "moving-force"

    beam: Beam
    F: float = param("N", "positive", "downward force", limits=(1.0, 1e8))
    V: float = param("m/s", "positive", "speed", limits=SPEED_LIMITS)


@dataclass(frozen=True)
class MovingMassCase(MovingLoad, Parameters):
    """Example 1 (Fig. 4): a mass crossing a viscously damped beam, eq. (36)."""

    case_name: ClassVar[str] = "moving-mass"
    own_damping: ClassVar[str] = "its external viscous damping Cd (--set Cd=...)"

    L: float = param("m", "positive", "span", limits=(1.0, 1000.0))
    EI_per_rhoA: float = param("m^4/s^2", "positive", "EI / rhoA", limits=(1e-2, 1e8))
    Cd: float = param("1/s", "nonnegative", "external viscous damping C_d = D / rhoA",
                      limits=(0.0, 1e3))
    mass_ratio: float = param("1", "positive", "m / (rhoA L)", limits=(1e-6, 100.0))
    V: float = param("m/s", "positive", "speed", limits=SPEED_LIMITS)

    @property
    def omega1(self) -> float:
        """First circular frequency of the beam, rad/s."""
        return (math.pi / self.L) ** 2 * math.sqrt(self.EI_per_rhoA)


_ABSOLUTE = ("m1", "m2", "k", "c", "V")


@dataclass(frozen=True)
class MovingOscillatorCase(MovingLoad, Parameters):
    """Example 2 (Fig. 6): two-mass oscillator on a linear beam with modal damping, defined
    by the dimensionless groups of docs/MODEL.md section 7 on a reference beam ``L, EI,
    rhoA``; ``m1, m2, k, c, V`` given explicitly replace the derived ones (:meth:`absolute`)."""

    case_name: ClassVar[str] = "moving-oscillator"
    own_damping: ClassVar[str] = "its modal damping ratio zeta (--set zeta=...)"

    mu: float = param("1", "positive", "(m1 + m2) / (rhoA L)", limits=(1e-6, 100.0))
    alpha: float = param("1", "positive", "speed parameter pi V / (omega1 L)", limits=(1e-4, 10.0))
    unsprung_ratio: float = param("1", "nonnegative", "m1 / m2 (0: classical sprung mass)",
                                  limits=(0.0, 100.0))
    kappa: float = param("1", "positive", "frequency ratio omega_v / omega1", limits=(1e-3, 1e3))
    zeta_v: float = param("1", "nonnegative", "oscillator damping ratio c / (2 m2 omega_v)",
                          limits=(0.0, 10.0))
    zeta: float = param("1", "unit_interval", "beam modal damping ratio (every mode)",
                        limits=(0.0, 1.0))
    L: float = param("m", "positive", "span of the reference beam", limits=(1.0, 1000.0))
    EI: float = param("N m^2", "positive", "bending stiffness of the reference beam",
                      limits=(1e2, 1e14))
    rhoA: float = param("kg/m", "positive", "mass per length of the reference beam",
                        limits=(1.0, 1e6))
    m1: float | None = param("kg", "nonnegative", "unsprung mass (overrides mu)", limits=(0.0, 1e7),
                             optional=True)
    m2: float | None = param("kg", "positive", "sprung mass (overrides mu)", limits=(1e-3, 1e7),
                             optional=True)
    k: float | None = param("N/m", "positive", "suspension stiffness (overrides kappa)",
                            limits=(1e-3, 1e12), optional=True)
    c: float | None = param("N s/m", "nonnegative", "suspension damping (overrides zeta_v)",
                            limits=(0.0, 1e10), optional=True)
    V: float | None = param("m/s", "positive", "speed (overrides alpha)",
                            limits=(0.01, 340.0), optional=True)

    vehicle_dofs: ClassVar[int] = 1

    @property
    def omega1(self) -> float:
        """First circular frequency b1 = pi^2 sqrt(EI / (rhoA L^4)) of the beam, rad/s."""
        return math.pi**2 * math.sqrt(self.EI / (self.rhoA * self.L**4))

    @property
    def speed(self) -> float:
        return self.absolute()["V"]

    def derived(self) -> dict[str, float]:
        """``m1, m2, k, c, V`` as the dimensionless groups give them on the reference beam."""
        total = self.mu * self.rhoA * self.L
        m2 = total / (1.0 + self.unsprung_ratio)
        omega_v = self.kappa * self.omega1
        return {"m1": total - m2, "m2": m2, "k": m2 * omega_v**2,
                "c": 2.0 * self.zeta_v * m2 * omega_v,
                "V": self.alpha * self.omega1 * self.L / math.pi}

    def absolute(self) -> dict[str, float]:
        """The values the simulation uses: derived ones, replaced by any given explicitly."""
        given = {name: getattr(self, name) for name in _ABSOLUTE}
        return self.derived() | {k: v for k, v in given.items() if v is not None}

    def effective_groups(self) -> dict[str, float]:
        """The dimensionless groups of :meth:`absolute` (they differ from the inputs when an
        absolute value was overridden)."""
        a = self.absolute()
        omega_v = math.sqrt(a["k"] / a["m2"])
        return {"mu": (a["m1"] + a["m2"]) / (self.rhoA * self.L),
                "alpha": math.pi * a["V"] / (self.omega1 * self.L),
                "unsprung_ratio": a["m1"] / a["m2"], "kappa": omega_v / self.omega1,
                "zeta_v": a["c"] / (2.0 * a["m2"] * omega_v), "zeta": self.zeta}

    @property
    def D_st(self) -> float:
        """Static midspan deflection (m1 + m2) g L^3 / (48 EI) of eq. (44), m."""
        a = self.absolute()
        return (a["m1"] + a["m2"]) * G * self.L**3 / (48.0 * self.EI)
