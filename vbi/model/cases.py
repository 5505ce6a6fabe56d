"""The paper's cases as data files, and the loader that turns them into parameter objects.

The files are ``data/cases/<name>.toml``; each value is a number or an inline table
``{ value = ..., unit = "...", source = "..." }``. Tables named ``derived`` are
documentation for the reader, not inputs.
"""

from __future__ import annotations

import csv
import tomllib
from dataclasses import dataclass
from functools import cache

from vbi.common import data_dir
from vbi.errors import VbiInputError
from vbi.model.params import (
    MovingForceCase,
    MovingMassCase,
    MovingOscillatorCase,
    Parameters,
    Table2Case,
    to_number,
)

#: case name -> parameter class
CASE_TYPES: dict[str, type[Parameters]] = {
    c.case_name: c for c in (Table2Case, MovingForceCase, MovingMassCase, MovingOscillatorCase)}

_DOC_TABLES = {"derived"}
_META_KEYS = {"case", "description", "load_model", "vehicle"}


def _check_case_name(name: str) -> str:
    if not isinstance(name, str):
        raise VbiInputError(f"a case name must be a string (one of {', '.join(CASE_TYPES)}), "
                            f"not {type(name).__name__}")
    if name not in CASE_TYPES:
        raise VbiInputError(f"unknown case '{name}'; known cases: {', '.join(CASE_TYPES)}")
    return name


@dataclass(frozen=True)
class Entry:
    """One parameter as written in a case file."""

    name: str
    value: float
    unit: str
    source: str
    table: str


@cache
def _read(name: str) -> tuple[dict, tuple[Entry, ...], tuple[Entry, ...]]:
    path = data_dir() / "cases" / f"{_check_case_name(name)}.toml"
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    meta = {k: doc[k] for k in _META_KEYS if k in doc}
    inputs: list[Entry] = []
    documentation: list[Entry] = []
    for table, content in doc.items():
        if table in _META_KEYS:
            continue
        if not isinstance(content, dict):
            raise VbiInputError(f"{path}: top-level key '{table}' must be a table")
        for key, raw in content.items():
            raw = raw if isinstance(raw, dict) else {"value": raw}
            entry = Entry(key, to_number(key, raw.get("value")), raw.get("unit", ""),
                          raw.get("source", ""), table)
            (documentation if table in _DOC_TABLES else inputs).append(entry)
    if "vehicle" in meta:  # the vehicle's numbers, under the names of its aliases
        from vbi.vehicles.description import alias_entries

        inputs += [Entry(*e, "vehicle") for e in alias_entries(str(meta["vehicle"]))]
    return meta, tuple(inputs), tuple(documentation)


def case_entries(name: str, *, include_derived: bool = False) -> list[Entry]:
    """The parameters of case ``name`` with units and sources, as written in its file."""
    if getattr(getattr(include_derived, "dtype", None), "kind", "") == "b":  # NumPy's bool
        include_derived = bool(include_derived)
    if not isinstance(name, str):
        raise VbiInputError(f"case name must be a string, not {type(name).__name__}")
    if not isinstance(include_derived, bool):
        raise VbiInputError(f"include_derived must be True or False, not "
                            f"{type(include_derived).__name__}")
    _, inputs, documentation = _read(name)
    return list(inputs) + (list(documentation) if include_derived else [])


def case_vehicle_name(name: str) -> str:
    """The library vehicle a case file names (``vehicle = "half-car"`` in table2.toml)."""
    meta = _read(name)[0]
    if "vehicle" not in meta:
        raise VbiInputError(f"case '{name}' has no vehicle")
    return str(meta["vehicle"])


def list_cases() -> list[tuple[str, str]]:
    """``[(name, one-line description), ...]`` of every case."""
    return [(name, _read(name)[0].get("description", "")) for name in CASE_TYPES]


def load_case(name: str, **overrides: object) -> Parameters:
    """The parameter object of case ``name`` (``"table2"``, ``"moving-force"``,
    ``"moving-mass"``, ``"moving-oscillator"``), with optional ``overrides`` by their
    docs/MODEL.md section 7 names, in SI units (numbers or numeric strings). An unknown case
    or parameter name, or a value outside its range, raises :class:`~vbi.errors.VbiInputError`.

    >>> load_case("table2", V=25).V
    25.0
    """
    base = _base_case(_check_case_name(name))
    return base.replace(**overrides) if overrides else base


@cache
def _base_case(name: str) -> Parameters:
    """The case of ``data/cases/<name>.toml`` as read and validated once per process (the
    objects are frozen; a sweep asks for its base case at every run)."""
    values = {e.name: e.value for e in case_entries(name)}
    return CASE_TYPES[name].from_values(values, what=f"case file {name}.toml")


def parse_assignments(items: list[str]) -> dict[str, str]:
    """Parse ``["V=25", "m1=3e3"]`` (the command line's ``--set``) into a dict of strings."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise VbiInputError(f"--set expects NAME=VALUE, got '{item}'")
        if name in out and out[name] != value:
            raise VbiInputError(f"--set {name}={out[name]} and --set {item}: {name} is given "
                                f"twice; give it once")
        out[name] = value
    return out


@cache
def roughness_classes() -> dict[str, float]:
    """Table 1: road class letter -> S(n0) in m^3 (n0 = 0.1 cycle/m)."""
    path = data_dir() / "roughness_classes.csv"
    with open(path, newline="") as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        return {row["class"]: float(row["Sn0_m3"]) for row in rows}
