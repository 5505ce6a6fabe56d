"""Planar vehicles from a description (``data/vehicles/*.toml``), their equations derived
by SymPy from energies (docs/MODEL.md section 3.4).

A vehicle is made of **bodies**, **hitches**, **suspension groups** and **tyres** (section
3.4 says what each is). Longitudinal positions ``ξ`` are in metres, positive forward, each
relative to its parent (the first body's centre of mass at 0). Every matrix comes from
:func:`derive`.
"""

from __future__ import annotations

import math
import numbers
import os
import tomllib
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from vbi.common import data_dir
from vbi.errors import VbiInputError
from vbi.vehicles.derivation import VehicleEquations, derive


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
            out = with_value(out, path.lstrip("-"), sign * _number(self.name, name, value))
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

def _number(where: str, name: str, raw, rule: str = "finite") -> float:
    value = raw.get("value") if isinstance(raw, dict) else raw
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise VbiInputError(f"{where}: '{name}' must be a number (or {{ value = ..., unit = "
                            f"..., source = ... }}), got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise VbiInputError(f"{where}: '{name}' = {value} is not a finite number")
    if rule == "positive" and not value > 0:
        raise VbiInputError(f"{where}: '{name}' = {value:g} must be > 0")
    if rule == "nonnegative" and value < 0:
        raise VbiInputError(f"{where}: '{name}' = {value:g} must be >= 0")
    return value


def _get(where: str, table: dict, key: str, rule: str = "finite") -> float:
    """The number ``table[key]`` (0 when absent) by :func:`_number`."""
    return _number(where, key, table.get(key, 0.0), rule)


def _table(where: str, raw, allowed: set[str], required: set[str]) -> dict:
    if not isinstance(raw, dict):
        raise VbiInputError(f"{where}: expected a table, got {type(raw).__name__}")
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise VbiInputError(f"{where}: unknown key '{unknown[0]}' (allowed: "
                            f"{', '.join(sorted(allowed))})")
    missing = sorted(required - set(raw))
    if missing:
        raise VbiInputError(f"{where}: missing '{missing[0]}'")
    return raw


def from_dict(data: dict, where: str = "vehicle") -> Vehicle:
    """A :class:`Vehicle` from the parsed contents of a description file; every error is
    one line naming the place and the value."""
    top = _table(where, data, {"name", "description", "source", "body", "group", "hitch",
                               "aliases"}, {"name", "group"})
    bodies = []
    for i, raw in enumerate(top.get("body", [])):
        w = f"{where}: body {i + 1}"
        b = _table(w, raw, {"name", "mass", "pitch_inertia"}, {"name", "mass"})
        bodies.append(Body(str(b["name"]), _get(w, b, "mass", "positive"),
                           _get(w, b, "pitch_inertia", "nonnegative")))
    groups = []
    for i, raw in enumerate(top["group"]):
        w = f"{where}: group {i + 1}"
        g = _table(w, raw, {"name", "body", "position", "mass", "pitch_inertia", "stiffness",
                            "damping", "tyre"}, {"name", "mass", "tyre"})
        wn = f"{where}: group '{g['name']}'"
        tyres = []
        for j, rt in enumerate(g["tyre"] if isinstance(g["tyre"], list) else [g["tyre"]]):
            wt = f"{wn}, tyre {j + 1}"
            t = _table(wt, rt, {"position", "stiffness", "damping"}, {"stiffness"})
            tyres.append(Tyre(_get(wt, t, "position"), _get(wt, t, "stiffness", "positive"),
                              _get(wt, t, "damping", "nonnegative")))
        has_body = "body" in g
        if has_body and "stiffness" not in g:
            raise VbiInputError(f"{wn}: a group on a body needs its suspension 'stiffness'")
        groups.append(Group(
            str(g["name"]), str(g["body"]) if has_body else None, _get(wn, g, "position"),
            _get(wn, g, "mass", "positive"), _get(wn, g, "pitch_inertia", "nonnegative"),
            _get(wn, g, "stiffness", "positive" if has_body else "nonnegative"),
            _get(wn, g, "damping", "nonnegative"), tuple(tyres)))
    hitches = []
    for i, raw in enumerate(top.get("hitch", [])):
        w = f"{where}: hitch {i + 1}"
        h = _table(w, raw, {"front", "rear", "front_position", "rear_position"},
                   {"front", "rear", "front_position", "rear_position"})
        hitches.append(Hitch(str(h["front"]), str(h["rear"]), _get(w, h, "front_position"),
                             _get(w, h, "rear_position")))
    aliases = _table(f"{where}: aliases", top.get("aliases", {}), {"parameters", "dofs"},
                     set())
    params, dofs = (_table(f"{where}: aliases.{key}", aliases.get(key, {}),
                           set(aliases.get(key, {})), set()) for key in ("parameters", "dofs"))
    vehicle = Vehicle(str(top["name"]), str(top.get("description", "")),
                      str(top.get("source", "")), tuple(bodies), tuple(groups),
                      tuple(hitches), tuple((str(k), str(p)) for k, p in params.items()),
                      tuple((str(k), str(a)) for k, a in dofs.items()))
    validate(vehicle, where)
    for name, path in vehicle.aliases:
        _field(vehicle, path, f"{where}: alias '{name}'")
    return vehicle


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
    if (len(parts) == 3 and parts[0] in groups and parts[1].startswith("tyre")
            and parts[1][4:].isdecimal() and field_name in PART_FIELDS["tyre"]):
        g, k = groups.index(parts[0]), int(parts[1][4:]) - 1
        if 0 <= k < len(v.groups[g].tyres):
            return "groups", g, k, field_name
    return None


def _field(v: Vehicle, path: str, where: str | None = None) -> float:
    """The number at ``path`` (a :attr:`Vehicle.aliases` path, ``-`` for the other way)."""
    at = _locate(v, path.lstrip("-"))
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
    for kind, listed in (("bodies", names), ("groups", [g.name for g in v.groups])):
        if len(set(listed)) != len(listed):
            raise VbiInputError(f"{where}: two {kind} are named '{_repeated(listed)}'")
    if not v.groups:
        raise VbiInputError(f"{where}: a vehicle needs at least one group with a tyre")
    for g in v.groups:
        at, n = f"{where}: group '{g.name}'", len(g.tyres)
        if g.body is not None and g.body not in names:
            raise VbiInputError(f"{at} is on body '{g.body}', which is not one of the bodies "
                                f"({', '.join(names) or 'none'})")
        if g.body is None and v.bodies:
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
        if n == 1 and g.pitch_inertia > 0:
            raise VbiInputError(f"{at} has one tyre and a pitch inertia: a single axle has no "
                                f"pitch DOF (set it to 0)")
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
        if b.pitch_inertia == 0 and supports > 1:
            raise VbiInputError(f"{where}: body '{b.name}' rests on {supports} supports: give "
                                f"it a pitch_inertia > 0")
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


#: the fields a sweep may change, per part (``vehicle.part.field``; a tyre is
#: ``group.tyreK``, K from 1)
PART_FIELDS = {"body": ("mass", "pitch_inertia"),
               "group": ("mass", "pitch_inertia", "stiffness", "damping", "position"),
               "tyre": ("stiffness", "damping", "position")}


def with_value(v: Vehicle, path: str, value) -> Vehicle:
    """A validated copy of ``v`` with one number changed: ``path`` is ``part.field``
    (a body or group by name) or ``group.tyreK.field``, e.g. ``axle.stiffness``,
    ``body.mass``, ``rear axle.tyre1.damping``."""
    where = f"vehicle parameter '{v.name}.{path}'"
    field_name = path.split(".")[-1]
    at = _locate(v, path)
    if at is None:
        names = [f"{b.name}.{f}" for b in v.bodies for f in PART_FIELDS["body"]]
        names += [f"{g.name}.{f}" for g in v.groups for f in PART_FIELDS["group"]]
        names += [f"{g.name}.tyre{i + 1}.{f}" for g in v.groups
                  for i in range(len(g.tyres)) for f in PART_FIELDS["tyre"]]
        raise VbiInputError(f"{where}: no such part or field; {v.name} has: "
                            f"{', '.join(names)}")
    kind, i, k, _ = at
    parts = list(getattr(v, kind))
    raw = value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value
    try:  # NumPy scalars, 0-d arrays and fractions are numbers (a bool is not)
        raw = float(raw) if isinstance(raw, numbers.Real) and not isinstance(raw, bool) else raw
    except OverflowError:
        raw = math.inf
    positive = field_name == "mass" or (field_name == "stiffness"  # as from_dict's rules
                                        and (k is not None or parts[i].body is not None))
    number = _number(where, field_name, raw, "finite" if field_name == "position"
                     else "positive" if positive else "nonnegative")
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
    except OSError:
        raise VbiInputError(f"unknown vehicle {name!r}; the library has: "
                            f"{', '.join(list_vehicles())}") from None
    return _read(path, stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=1)
def _library() -> Path:
    return vehicles_dir()


def read_vehicle(path) -> Vehicle:
    """A vehicle description from a TOML file (kept while the file's size and time of
    change stay the same: a run reads the case's vehicle every time)."""
    if not isinstance(path, str | os.PathLike):
        raise VbiInputError(f"read_vehicle: path must be a file name (a str or a Path), not "
                            f"{type(path).__name__} {path!r}")
    path = Path(path)
    try:
        stat = path.stat()
    except OSError as exc:
        raise VbiInputError(f"cannot read vehicle file {path}: {exc.strerror}") from None
    return _read(path, stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=64)
def _read(path: Path, mtime_ns: int, size: int) -> Vehicle:
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise VbiInputError(f"cannot read vehicle file {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise VbiInputError(f"vehicle file {path}: not valid TOML ({exc})") from None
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
