"""Planar vehicles from a description (``data/vehicles/*.toml``), their equations derived
by SymPy from energies (docs/MODEL.md section 3.4).

A vehicle is made of **bodies**, **hitches**, **suspension groups** and **tyres** (section
3.4 says what each is). Longitudinal positions ``ξ`` are in metres, positive forward, each
relative to its parent (the first body's centre of mass at 0). Every matrix comes from
:func:`derive`.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from stat import S_ISREG

import numpy as np

from vbi.common import data_dir, to_number
from vbi.errors import VbiInputError, shown
from vbi.vehicles.derivation import VehicleEquations, derive, identifier


def vehicles_dir() -> Path:
    """Where the library's descriptions live (a built wheel carries a copy in vbi/_data)."""
    return data_dir() / "vehicles"


@dataclass(frozen=True)
class Tyre:
    position: float  #: m, from its group's centre, forward positive
    stiffness: float  #: N/m
    damping: float  #: N s/m


@dataclass(frozen=True)
class Group:
    name: str
    body: str | None  #: the body its suspension attaches to (None: no suspension)
    position: float  #: m: on its body, from the body's centre of mass (or, without a body,
    #: from the first body's reference point)
    mass: float  #: kg
    pitch_inertia: float  #: kg m^2; 0 for a single axle
    stiffness: float  #: N/m, suspension
    damping: float  #: N s/m, suspension
    tyres: tuple[Tyre, ...]


@dataclass(frozen=True)
class Body:
    name: str
    mass: float  #: kg
    pitch_inertia: float  #: kg m^2; 0: no pitch DOF


@dataclass(frozen=True)
class Hitch:
    front: str  #: the leading body
    rear: str  #: the trailing body, resting on the leading one
    front_position: float  #: m on the leading body, from its centre of mass
    rear_position: float  #: m on the trailing body, from its centre of mass


@dataclass(frozen=True)
class Vehicle:
    """A planar vehicle description (see the module docstring)."""

    name: str
    description: str
    source: str
    bodies: tuple[Body, ...]
    groups: tuple[Group, ...]
    hitches: tuple[Hitch, ...] = ()
    #: other names of its numbers, ``(name, path)``: ``path`` as :func:`with_value` takes
    #: it, with a leading ``-`` where the name counts the other way (the paper's ``e1``,
    #: behind the centre of mass, is ``-rear axle.position``)
    aliases: tuple[tuple[str, str], ...] = ()
    #: other names of its DOFs, ``(derived name, alias)``: the paper's ``u1`` is ``z_body``
    dof_aliases: tuple[tuple[str, str], ...] = ()

    def set(self, **values) -> Vehicle:
        """A validated copy with numbers changed by their :attr:`aliases`
        (``half_car.set(m1=2e4)``); an unknown name is an input error."""
        paths, out = dict(self.aliases), self
        for name, value in values.items():
            if name not in paths:
                raise VbiInputError(f"vehicle '{self.name}' has no number named '{name}' "
                                    f"(its names: {', '.join(paths) or 'none'})")
            path = paths[name]
            sign = -1.0 if path.startswith("-") else 1.0
            out = with_value(out, path.lstrip("-"), sign * to_number(name, value))
        return out

    def alias_values(self) -> dict[str, float]:
        """The numbers of the description under their :attr:`aliases`."""
        return {name: _field(self, path) for name, path in self.aliases}

    # ------------------------------------------------------------------ geometry
    def body_positions(self) -> dict[str, float]:
        """ξ of each body's centre of mass, m (the first body at 0; a trailing body from
        its hitch)."""
        if not self.bodies:
            return {}
        at = {self.bodies[0].name: 0.0}
        for h in self.hitches:
            at[h.rear] = at[h.front] + h.front_position - h.rear_position
        return at

    def group_positions(self) -> dict[str, float]:
        bodies = self.body_positions()
        return {g.name: (bodies[g.body] if g.body else 0.0) + g.position for g in self.groups}

    def tyre_positions(self) -> np.ndarray:
        """ξ of every tyre, m, in the order of :attr:`tyres` (groups in file order)."""
        groups = self.group_positions()
        return np.array([groups[g.name] + t.position for g in self.groups for t in g.tyres])

    @property
    def tyres(self) -> tuple[Tyre, ...]:
        return tuple(t for g in self.groups for t in g.tyres)

    @property
    def length(self) -> float:
        """Distance from the first to the last tyre, m."""
        x = self.tyre_positions()
        return float(x.max() - x.min())

    @property
    def total_mass(self) -> float:
        return sum(b.mass for b in self.bodies) + sum(g.mass for g in self.groups)

    # ------------------------------------------------------------------ equations
    def equations(self) -> VehicleEquations:
        """The matrices of this vehicle, from :func:`vbi.vehicles.derivation.derive`."""
        return derive(self)

    def static_tyre_forces(self) -> np.ndarray:
        """Tyre forces at rest on a rigid, flat road, N (up on the vehicle), in the order
        of :attr:`tyres`: ``K q = f_g``, ``F_a = −k_a B_a q``."""
        eq = self.equations()
        q = np.linalg.solve(eq.K, eq.f_g)
        return -eq.k_tyre * (eq.B @ q)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies on a rigid road, Hz, ascending."""
        eq = self.equations()
        w2 = np.linalg.eigvals(np.linalg.solve(eq.M, eq.K)).real
        return np.sort(np.sqrt(np.maximum(w2, 0.0))) / (2.0 * math.pi)


# ---------------------------------------------------------------------- reading

#: every number of a description: ``field: (unit, lowest, highest, zero allowed)``, the
#: range (inclusive, SI units) in which it is a road vehicle's (docs/MODEL.md section 3.4):
#: from a 37.5 kg quarter-car wheel to a 1000 t transporter, from a 1 kN/m seat spring to
#: a rigid 10 GN/m support. A value table's ``unit`` must be the field's unit.
FIELDS = {"mass": ("kg", 1.0, 1e6, False),
          "pitch_inertia": ("kg m^2", 1.0, 1e9, True),
          "stiffness": ("N/m", 1e3, 1e10, False),
          "damping": ("N s/m", 1e-3, 1e8, True),
          "position": ("m", -20.0, 20.0, True),
          "front_position": ("m", -20.0, 20.0, True),
          "rear_position": ("m", -20.0, 20.0, True)}
#: bounds on a description, checked before it is read further or derived: the file's
#: size, and the counts of parts (a derivation of 32 groups of 4 tyres takes seconds)
MAX_BYTES = 1 << 20
MAX_PARTS = {"body": 8, "group": 32, "tyre": 4, "hitch": 7}
#: a name: letters, digits, spaces, "_" and "-", starting with a letter or a digit
#: (a name is a column of a CSV file and a part of a sweep's ``vehicle.part.field``)
MAX_NAME = 40


def _unit(text: str) -> str:
    return "".join(text.replace("²", "^2").replace("·", " ").replace("*", " ").split())


def _number(where: str, name: str, raw, field_name: str | None = None,
            zero: bool | None = None) -> float:
    """``raw`` (a number, or a table ``{value, unit, source}``) as a float in the range of
    ``FIELDS[field_name]`` (``name`` where it is called otherwise; ``zero`` overrides whether
    0 is allowed)."""
    unit, lo, hi, zero_ok = FIELDS[field_name or name]
    if isinstance(raw, np.ndarray) and raw.ndim == 0:
        raw = raw.item()
    if isinstance(raw, dict):
        _table(f"{where}: '{name}'", raw, {"value", "unit", "source"}, {"value"})
        if "unit" in raw and _unit(str(raw["unit"])) != _unit(unit):
            raise VbiInputError(f"{where}: '{name}' has unit {raw['unit']!r}; it is read in "
                                f"{unit} (write the value in {unit})")
        raw = raw["value"]
    zero_ok = zero_ok if zero is None else zero
    allowed = f"from {lo:g} to {hi:g} {unit}" + (", or 0" if zero_ok and lo > 0 else "")
    outside = f"is outside the range of a road vehicle: {allowed}"
    if isinstance(raw, int) and not isinstance(raw, bool) and abs(raw) > 10**18:
        digits = len(str(abs(raw))) if raw.bit_length() < 14_000 else "over 4300"
        raise VbiInputError(f"{where}: '{name}' = a {digits}-digit integer {outside}")
    try:
        if isinstance(raw, str):  # "1000" in a file is text; the command line converts first
            raise VbiInputError(raw)
        value = to_number(f"{where}: {name}", raw)
    except VbiInputError:
        raise VbiInputError(f"{where}: '{name}' must be a number in {unit} (or {{ value = ..., "
                            f"unit = \"{unit}\", source = ... }}), got {shown(raw, 40)}") from None
    if not (lo <= value <= hi or zero_ok and value == 0.0):
        raise VbiInputError(f"{where}: '{name}' = {value:g} {unit} {outside}")
    return value


def _get(where: str, table: dict, key: str, zero: bool | None = None) -> float:
    """The number ``table[key]`` (0 when absent) by :func:`_number`."""
    return _number(where, key, table.get(key, 0.0), key, zero)


def _text(where: str, table: dict, key: str, default: str = "") -> str:
    value = table.get(key, default)
    if not isinstance(value, str):
        raise VbiInputError(f"{where}: '{key}' must be a string (in quotes), got {value!r}")
    return value


def _name(where: str, table: dict) -> str:
    name = _text(where, table, "name")
    if not (0 < len(name) <= MAX_NAME and name[0].isalnum()
            and all(c.isalnum() or c in " _-" for c in name)):
        raise VbiInputError(f"{where}: name {name!r}: a name is 1 to {MAX_NAME} letters, "
                            f"digits, spaces, '_' or '-', starting with a letter or a digit")
    return name


def _table(where: str, raw, allowed: set[str], required: set[str]) -> dict:
    if not isinstance(raw, dict):
        raise VbiInputError(f"{where}: expected a table ({{ key = value, ... }}), got "
                            f"{shown(raw, 40)}")
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise VbiInputError(f"{where}: unknown key '{unknown[0]}' (allowed: "
                            f"{', '.join(sorted(allowed))})")
    missing = sorted(required - set(raw))
    if missing:
        raise VbiInputError(f"{where}: missing '{missing[0]}'")
    return raw


def _parts(where: str, table: dict, key: str) -> list:
    """The tables under ``key`` (``[[key]]``, or one ``[key]`` table), at most
    ``MAX_PARTS[key]`` of them."""
    raw = table.get(key, [])
    raw = [raw] if isinstance(raw, dict) else raw
    if not isinstance(raw, list):
        raise VbiInputError(f"{where}: '{key}' must be tables, written [[{key}]] (one "
                            f"per {key}), got {shown(raw, 40)}")
    if len(raw) > MAX_PARTS[key]:
        raise VbiInputError(f"{where}: {len(raw)} '{key}' tables, more than the "
                            f"{MAX_PARTS[key]} a description may have")
    return raw


def _group(where: str, i: int, raw) -> Group:
    w = f"{where}: group {i + 1}"
    g = _table(w, raw, {"name", "body", "position", "mass", "pitch_inertia", "stiffness",
                        "damping", "tyre"}, {"name", "mass", "tyre"})
    wn = f"{where}: group '{_name(w, g)}'"
    tyres = []
    for j, rt in enumerate(_parts(wn, g, "tyre")):
        wt = f"{wn}, tyre {j + 1}"
        t = _table(wt, rt, {"position", "stiffness", "damping"}, {"stiffness"})
        tyres.append(Tyre(_get(wt, t, "position"), _get(wt, t, "stiffness"),
                          _get(wt, t, "damping")))
    has_body = "body" in g
    if has_body and "stiffness" not in g:
        raise VbiInputError(f"{wn}: a group on a body needs its suspension 'stiffness'")
    return Group(g["name"], _text(wn, g, "body") if has_body else None,
                 _get(wn, g, "position"), _get(wn, g, "mass"), _get(wn, g, "pitch_inertia"),
                 _get(wn, g, "stiffness", None if has_body else True), _get(wn, g, "damping"),
                 tuple(tyres))


def from_dict(data: dict, where: str = "vehicle") -> Vehicle:
    """A :class:`Vehicle` from the parsed contents of a description file; every error is
    one line naming the place and the value."""
    top = _table(where, data, {"name", "description", "source", "body", "group", "hitch",
                               "aliases"}, {"name", "group"})
    name = _name(where, top)
    parts = {key: _parts(where, top, key) for key in ("body", "group", "hitch")}
    tyres = sum(len(_parts(where, g, "tyre")) for g in parts["group"] if isinstance(g, dict))
    if tyres > 2 * MAX_PARTS["group"]:
        raise VbiInputError(f"{where}: {tyres} tyres, more than the "
                            f"{2 * MAX_PARTS['group']} a description may have")
    bodies = []
    for i, raw in enumerate(parts["body"]):
        w = f"{where}: body {i + 1}"
        b = _table(w, raw, {"name", "mass", "pitch_inertia"}, {"name", "mass"})
        bodies.append(Body(_name(w, b), _get(w, b, "mass"), _get(w, b, "pitch_inertia")))
    groups = [_group(where, i, raw) for i, raw in enumerate(parts["group"])]
    hitches = []
    for i, raw in enumerate(parts["hitch"]):
        w = f"{where}: hitch {i + 1}"
        h = _table(w, raw, {"front", "rear", "front_position", "rear_position"},
                   {"front", "rear", "front_position", "rear_position"})
        hitches.append(Hitch(_text(w, h, "front"), _text(w, h, "rear"),
                             _get(w, h, "front_position"), _get(w, h, "rear_position")))
    order = {b.name: i for i, b in enumerate(bodies)}  # the order of the tables is free
    hitches.sort(key=lambda h: order.get(h.rear, -1))
    aliases = _table(f"{where}: aliases", top.get("aliases", {}), {"parameters", "dofs"},
                     set())
    params, dofs = (_table(f"{where}: aliases.{key}", raw, set(raw) if isinstance(raw, dict)
                           else set(), set())
                    for key, raw in ((k, aliases.get(k, {})) for k in ("parameters", "dofs")))
    vehicle = Vehicle(name, _text(where, top, "description"), _text(where, top, "source"),
                      tuple(bodies), tuple(groups), tuple(hitches),
                      tuple((str(k), _text(f"{where}: aliases.parameters", params, k))
                            for k in params),
                      tuple((str(k), _text(f"{where}: aliases.dofs", dofs, k)) for k in dofs))
    validate(vehicle, where)
    for alias, path in vehicle.aliases:
        _field(vehicle, path, f"{where}: alias '{alias}'")
    _check_aliases(vehicle, where)
    return vehicle


def _check_aliases(v: Vehicle, where: str) -> None:
    """The other names are identifiers (CSV columns, ``--set`` names), one per number or DOF,
    and a DOF's alias names one of the vehicle's DOFs."""
    dofs = v.equations().dofs
    for kind, pairs in (("aliases.parameters", [(a, a) for a, _ in v.aliases]),
                        ("aliases.dofs", v.dof_aliases)):
        names = [a for _, a in pairs]
        for key, alias in pairs:
            if kind == "aliases.dofs" and key not in dofs:
                raise VbiInputError(f"{where}: {kind}: '{key}' is not a DOF of the vehicle (its "
                                    f"DOFs: {', '.join(dofs)})")
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]{0,39}", alias):
                raise VbiInputError(f"{where}: {kind}: {alias!r} is not a name (letters, digits "
                                    f"and '_', starting with a letter or '_')")
        others = set(dofs) - {k for k, _ in pairs} if kind == "aliases.dofs" else set()
        if len(set(names)) != len(names) or set(names) & others:
            raise VbiInputError(f"{where}: {kind}: '{_repeated(names + list(dofs))}' names "
                                f"two things; give each its own name")


def _locate(v: Vehicle, path: str):
    """Where ``path`` (``part.field`` or ``group.tyreK.field``, K from 1) points in ``v``:
    ``("bodies" or "groups", index, tyre index or None, field)``, or ``None``."""
    parts = path.split(".")
    field_name = parts[-1]
    bodies, groups = [b.name for b in v.bodies], [g.name for g in v.groups]
    if len(parts) == 2 and parts[0] in bodies and field_name in PART_FIELDS["body"]:
        return "bodies", bodies.index(parts[0]), None, field_name
    if len(parts) == 2 and parts[0] in groups and field_name in PART_FIELDS["group"]:
        return "groups", groups.index(parts[0]), None, field_name
    if (len(parts) == 3 and parts[0] in groups and re.fullmatch(r"tyre[1-9][0-9]*", parts[1])
            and field_name in PART_FIELDS["tyre"]):  # one spelling: tyre1, not tyre01
        g, k = groups.index(parts[0]), int(parts[1][4:]) - 1
        if 0 <= k < len(v.groups[g].tyres):
            return "groups", g, k, field_name
    return None


def _field(v: Vehicle, path: str, where: str | None = None) -> float:
    """The number at ``path`` (a :attr:`Vehicle.aliases` path, ``-`` for the other way)."""
    at = None if path.startswith("--") else _locate(v, path.removeprefix("-"))
    if at is None:
        raise VbiInputError(f"{where or v.name}: '{path}' names no number of the "
                            f"description (part.field, e.g. 'body.mass')")
    kind, i, k, name = at
    part = getattr(v, kind)[i]
    value = getattr(part if k is None else part.tyres[k], name)
    return -value if path.startswith("-") else value


def validate(v: Vehicle, where: str = "vehicle") -> None:
    """Refuse a description that is not a vehicle: names, references, positions within
    their parent, a pitch DOF without the supports to carry it, a mechanism."""
    names = [b.name for b in v.bodies]
    listed = names + [g.name for g in v.groups]
    idents = [identifier(n) for n in listed]  # the names of their DOFs
    if len(set(listed)) != len(listed):
        raise VbiInputError(f"{where}: two parts are named '{_repeated(listed)}'")
    if len(set(idents)) != len(idents):
        same = [n for n in listed if identifier(n) == _repeated(idents)]
        raise VbiInputError(f"{where}: the parts {' and '.join(map(repr, same))} have one "
                            f"name once spaces and '-' are read as '_' (their DOFs would be "
                            f"one): rename one")
    if not v.groups:
        raise VbiInputError(f"{where}: a vehicle needs at least one group with a tyre")
    for g in v.groups:
        _check_group(g, names, where)
    trailing = {h.rear for h in v.hitches}
    for h in v.hitches:
        for name in (h.front, h.rear):
            if name not in names:
                raise VbiInputError(f"{where}: a hitch names body '{name}', which is not "
                                    f"one of the bodies ({', '.join(names)})")
        if h.front == h.rear or names.index(h.front) > names.index(h.rear):
            raise VbiInputError(f"{where}: a hitch joins a leading body to a body behind it "
                                f"(listed later): '{h.front}' -> '{h.rear}'")
    if len(trailing) != len(v.hitches):
        raise VbiInputError(f"{where}: a body rests on two hitches")
    for b in v.bodies[1:]:
        if b.name not in trailing:
            raise VbiInputError(f"{where}: body '{b.name}' is neither the first body nor "
                                f"behind a hitch: it would float")
    for b in v.bodies:
        supports = sum(1 for g in v.groups if g.body == b.name) + \
            sum(1 for h in v.hitches if h.rear == b.name)
        if supports == 0:
            raise VbiInputError(f"{where}: body '{b.name}' rests on no group")
        if b.pitch_inertia > 0 and supports < 2:
            raise VbiInputError(f"{where}: body '{b.name}' has a pitch DOF but one support: "
                                f"it would rotate freely (give it two groups, or "
                                f"pitch_inertia = 0)")
        points = {g.position for g in v.groups if g.body == b.name} | \
            {h.rear_position for h in v.hitches if h.rear == b.name}
        if b.pitch_inertia > 0 and len(points) < 2:
            raise VbiInputError(f"{where}: body '{b.name}' has a pitch DOF but its "
                                f"{supports} supports are all at {points.pop():g} m: it would "
                                f"rotate freely (move one)")
        if b.pitch_inertia == 0 and supports > 1:
            named = [f"group '{g.name}'" for g in v.groups if g.body == b.name] + \
                [f"the hitch to '{h.front}'" for h in v.hitches if h.rear == b.name]
            raise VbiInputError(f"{where}: body '{b.name}' rests on {supports} supports "
                                f"({', '.join(named)}): give it a pitch_inertia > 0")
    for h in v.hitches:  # the hitch point on the leading body must be carried by it
        body = next(b for b in v.bodies if b.name == h.front)
        if body.pitch_inertia == 0 and h.front_position != 0.0:
            raise VbiInputError(f"{where}: hitch on body '{h.front}' at "
                                f"{h.front_position:g} m: a body without pitch carries a "
                                f"hitch only at its centre of mass")
    for b in v.bodies:
        spans = [g.position for g in v.groups if g.body == b.name] + \
            [h.front_position for h in v.hitches if h.front == b.name] + \
            [h.rear_position for h in v.hitches if h.rear == b.name]
        if spans and max(abs(s) for s in spans) > 20.0:
            raise VbiInputError(f"{where}: body '{b.name}': a point {max(map(abs, spans)):g} m "
                                f"from its centre of mass is outside any road vehicle "
                                f"(at most 20 m)")
    _check_statics(v, where)


def _check_group(g: Group, names: list[str], where: str) -> None:
    """A group: on one of the bodies (or none, for a vehicle without bodies), its tyres a
    single axle at its centre or a walking beam with a pitch DOF."""
    at, n = f"{where}: group '{g.name}'", len(g.tyres)
    if g.body is not None and g.body not in names:
        raise VbiInputError(f"{at} is on body '{g.body}', which is not one of the bodies "
                            f"({', '.join(names) or 'none'})")
    if g.body is None and names:
        raise VbiInputError(f"{at} has no body; only a vehicle without bodies (a sprung "
                            f"mass) may have such groups")
    if not n:
        raise VbiInputError(f"{at} has no tyre")
    spread = max(abs(t.position) for t in g.tyres)
    if n == 1 and g.tyres[0].position != 0.0:
        raise VbiInputError(f"{at}: a single tyre sits at the group's centre (position 0), "
                            f"not {g.tyres[0].position:g} m")
    if n > 1 and not g.pitch_inertia > 0:
        raise VbiInputError(f"{at} has {n} tyres on a walking beam: give it a "
                            f"pitch_inertia > 0")
    if n > 1 and spread > 3.0:
        raise VbiInputError(f"{at}: a tyre {spread:g} m from the group's centre is outside "
                            f"a walking beam (at most 3 m)")
    if n > 1 and len({t.position for t in g.tyres}) < 2:
        raise VbiInputError(f"{at}: its {n} tyres are all at {g.tyres[0].position:g} m: a "
                            f"walking beam needs tyres at two positions at least")
    if n == 1 and g.pitch_inertia > 0:
        raise VbiInputError(f"{at} has one tyre and a pitch inertia: a single axle has no "
                            f"pitch DOF (set it to 0)")


def _check_statics(v: Vehicle, where: str) -> None:
    """Refuse a vehicle that cannot stand on a flat road: a stiffness matrix that is
    singular (a mechanism), or a tyre that would not push on the road (a tandem with both
    tyres on one side of its pivot, a body resting on a hitch behind its axles)."""
    if not np.linalg.cond(v.equations().K) < 1e12:
        raise VbiInputError(f"{where}: the vehicle is a mechanism (its stiffness matrix is "
                            f"singular): some part is not held by its springs")
    loads = v.static_tyre_forces()
    if not np.all(loads > 0):
        labels = [f"{g.name} tyre {j + 1}" for g in v.groups for j in range(len(g.tyres))]
        listed = ", ".join(f"{a} {f / 1e3:.3g}" for a, f in zip(labels, loads, strict=True))
        raise VbiInputError(f"{where}: not every tyre pushes on the road at rest (static tyre "
                            f"loads, kN: {listed}): move the tyres or the supports")


#: the fields a sweep may change, per part (``vehicle.part.field``; a tyre is
#: ``group.tyreK``, K from 1)
PART_FIELDS = {"body": ("mass", "pitch_inertia"),
               "group": ("mass", "pitch_inertia", "stiffness", "damping", "position"),
               "tyre": ("stiffness", "damping", "position")}


def with_value(v: Vehicle, path: str, value) -> Vehicle:
    """A validated copy of ``v`` with one number changed: ``path`` is ``part.field``
    (a body or group by name) or ``group.tyreK.field``, e.g. ``axle.stiffness``,
    ``body.mass``, ``rear axle.tyre1.damping``."""
    if not isinstance(v, Vehicle):
        raise VbiInputError(f"with_value: v must be a Vehicle (vbi.vehicles.load_vehicle), not "
                            f"{type(v).__name__} {shown(v, 40)}")
    where = f"vehicle parameter '{v.name}.{path}'"
    at = _locate(v, path) if isinstance(path, str) and path.isascii() else None
    if at is None:
        names = [f"{b.name}.{f}" for b in v.bodies for f in PART_FIELDS["body"]]
        names += [f"{g.name}.{f}" for g in v.groups for f in PART_FIELDS["group"]]
        names += [f"{g.name}.tyre{i + 1}.{f}" for g in v.groups
                  for i in range(len(g.tyres)) for f in PART_FIELDS["tyre"]]
        raise VbiInputError(f"{where}: no such part or field; {v.name} has: "
                            f"{', '.join(names)}")
    kind, i, k, field_name = at
    number = _number(where, field_name, value)
    parts = list(getattr(v, kind))
    if k is None:
        parts[i] = replace(parts[i], **{field_name: number})
    else:
        tyres = list(parts[i].tyres)
        tyres[k] = replace(tyres[k], **{field_name: number})
        parts[i] = replace(parts[i], tyres=tuple(tyres))
    out = replace(v, **{kind: tuple(parts)})
    validate(out, where)
    return out


def _repeated(names):
    return next(n for n in names if names.count(n) > 1)


def load_vehicle(name: str) -> Vehicle:
    """A vehicle of the library by name (``vbi vehicles`` lists them)."""
    path = _library() / f"{name}.toml" if isinstance(name, str) else None
    try:
        if path is None or "/" in name or "\\" in name:
            raise FileNotFoundError(name)
        stat = path.stat()
    except (OSError, ValueError):
        raise VbiInputError(f"unknown vehicle {name!r}; the library has: "
                            f"{', '.join(list_vehicles())}") from None
    vehicle = _read(path.absolute(), stat.st_dev, stat.st_ino, stat.st_mtime_ns, stat.st_size)
    if vehicle.name != name:
        raise VbiInputError(f"library file {path.name} names its vehicle {vehicle.name!r}: "
                            f"a library vehicle's name is its file's name ({name!r})")
    return vehicle


@lru_cache(maxsize=1)
def _library() -> Path:
    return vehicles_dir()


def vehicle_named(name) -> Vehicle:
    """A library vehicle by name, or a description file by its path (``.toml``)."""
    if isinstance(name, str) and name.endswith(".toml"):
        return read_vehicle(name)
    return load_vehicle(name)


def read_vehicle(path) -> Vehicle:
    """A vehicle description from a TOML file (kept while the file's size and time of
    change stay the same: a run reads the case's vehicle every time). Only a regular file
    of at most :data:`MAX_BYTES` is read (not a pipe or a device)."""
    if not isinstance(path, str | os.PathLike):
        raise VbiInputError(f"read_vehicle: path must be a file name (a str or a Path), not "
                            f"{type(path).__name__} {shown(path, 40)}")
    try:
        path = Path(path)
        stat = path.stat()
    except TypeError:  # a path-like object whose __fspath__ gives bytes or no name
        raise VbiInputError(f"read_vehicle: path must be a file name (a str or a Path), not "
                            f"{type(path).__name__} {shown(path, 40)}") from None
    except (OSError, ValueError) as exc:
        raise VbiInputError(f"cannot read vehicle file {path}: "
                            f"{getattr(exc, 'strerror', None) or exc}") from None
    # keyed by the file itself (absolute name, inode), not a relative name another folder
    # may hold too with the same size and time (as cp -p and tar leave them)
    return _read(path.absolute(), stat.st_dev, stat.st_ino, stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=64)
def _read(path: Path, dev: int, ino: int, mtime_ns: int, size: int) -> Vehicle:
    what = f"vehicle file {path}"
    try:
        # O_NONBLOCK: opening a pipe does not wait for its writer (a file ignores it)
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as f:
            if not S_ISREG(os.fstat(f.fileno()).st_mode):
                raise VbiInputError(f"{what} is not a regular file (a pipe, a device or a "
                                    f"folder): give a .toml file")
            raw = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise VbiInputError(f"cannot read {what}: {exc.strerror}") from None
    if len(raw) > MAX_BYTES:
        raise VbiInputError(f"{what} is larger than {MAX_BYTES // 1024} KiB: not a vehicle "
                            f"description")
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise VbiInputError(f"{what}: not UTF-8 text (byte {exc.start}); a description is a "
                            f"TOML file in UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise VbiInputError(f"{what}: not valid TOML ({exc})") from None
    except RecursionError:
        raise VbiInputError(f"{what}: nested too deeply to be a vehicle description") from None
    return from_dict(data, where=path.name)


def alias_entries(name: str) -> list[tuple[str, float, str, str]]:
    """``(alias, value, unit, source)`` of each aliased number of library vehicle
    ``name``, as its file writes them (the table2 case's vehicle parameters)."""
    v = load_vehicle(name)
    data = tomllib.loads((vehicles_dir() / f"{name}.toml").read_text())
    out = []
    for alias, path in v.aliases:
        parts = path.lstrip("-").split(".")
        raw = next((p for kind in ("body", "group") for p in data.get(kind, [])
                    if p.get("name") == parts[0]), {})
        if len(parts) == 3:
            tyres = raw["tyre"] if isinstance(raw["tyre"], list) else [raw["tyre"]]
            raw = tyres[int(parts[1][4:]) - 1]
        raw = raw.get(parts[-1], {})
        raw = raw if isinstance(raw, dict) else {}
        out.append((alias, _field(v, path), str(raw.get("unit", "")),
                    str(raw.get("source", ""))))
    return out


def list_vehicles() -> list[str]:
    """Names of the library's vehicles (the files of ``data/vehicles``)."""
    return sorted(p.stem for p in vehicles_dir().glob("*.toml"))
