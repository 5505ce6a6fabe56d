"""A vehicle description is hostile input (issue 24, classes C, D, E): the reader bounds it
before reading or deriving, refuses what is not a vehicle in one line naming the part, and
whatever it accepts stands on a flat road with every tyre pushing.

The class tests are Hypothesis properties over mutations of the library's descriptions:
any value put anywhere is either a vehicle that stands (positive static tyre loads,
finite frequencies) or one line of :class:`VbiInputError` -- never another exception."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vbi import G, VbiInputError
from vbi.vehicles import from_dict, list_vehicles, read_vehicle, vehicles_dir
from vbi.vehicles.description import MAX_BYTES, MAX_PARTS

LIBRARY = {name: tomllib.loads((vehicles_dir() / f"{name}.toml").read_text())
           for name in list_vehicles()}


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    assert text and "\n" not in text and "Traceback" not in text
    return text


def _refused(data, *needles: str) -> str:
    with pytest.raises(VbiInputError) as info:
        from_dict(data, where="test.toml")
    text = _one_line(info.value)
    for needle in needles:
        assert needle in text, text
    return text


def _stands(v) -> None:
    """The invariants of an accepted vehicle: it stands on every tyre and weighs what
    its parts weigh; its frequencies are those of a road vehicle."""
    loads = v.static_tyre_forces()
    assert np.all(loads > 0)
    assert loads.sum() == pytest.approx(v.total_mass * G, rel=1e-9)
    f = v.natural_frequencies()
    assert np.all(np.isfinite(f)) and f.max() < 1e5


def half_car():
    return copy.deepcopy(LIBRARY["half-car"])


def truck():
    return copy.deepcopy(LIBRARY["tractor-semitrailer"])


# ------------------------------------------------------------------ the class tests
def _leaves(node, path=()):
    """Every place of a parsed description: (path, value)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    if path:
        yield path, node


def _put(data, path, value):
    node = data
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value


HOSTILE = st.one_of(
    st.integers(min_value=-10**400, max_value=10**400), st.booleans(), st.none().map(str),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(
        [0, 0.0, -0.0, 1e-300, 1e300, 1e308, -1.0, 5e-324, "1e3", "", "axle", "x" * 300,
         "rear_axle", "rear-axle", "body", "x,y", "a.b", "¹"]),
    st.text(max_size=8), st.lists(st.integers(), max_size=3),
    st.dictionaries(st.sampled_from(["value", "unit", "source", "a"]),
                    st.one_of(st.floats(), st.sampled_from(["kg", "lb", "N/m", "m"])),
                    max_size=3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(LIBRARY)), where=st.integers(0, 10**6), value=HOSTILE)
def test_any_value_anywhere_is_a_vehicle_that_stands_or_one_line(name, where, value):
    data = copy.deepcopy(LIBRARY[name])
    places = list(_leaves(data))
    path, _ = places[where % len(places)]
    _put(data, path, value)
    try:
        v = from_dict(data, where="test.toml")
    except VbiInputError as exc:
        _one_line(exc)
    else:
        _stands(v)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(LIBRARY)), data=st.data())
def test_the_order_of_the_tables_does_not_matter(name, data):
    """Bodies must come leading first (the first body is the reference); the groups'
    order is the tyres' order; the hitches' order is free."""
    raw = copy.deepcopy(LIBRARY[name])
    ref = from_dict(raw)
    if "hitch" in raw:
        raw["hitch"] = data.draw(st.permutations(raw["hitch"]))
    v = from_dict(raw)
    assert v.hitches == ref.hitches and v.body_positions() == ref.body_positions()
    np.testing.assert_array_equal(v.static_tyre_forces(), ref.static_tyre_forces())


def test_a_three_body_vehicle_with_its_hitches_listed_rear_first():
    data = truck()
    data["body"].append({"name": "dolly", "mass": 3000.0, "pitch_inertia": 4000.0})
    data["hitch"].insert(0, {"front": "semitrailer", "rear": "dolly",
                             "front_position": -6.0, "rear_position": 1.0})
    data["group"].append({"name": "dolly axle", "body": "dolly", "position": -1.0,
                          "mass": 700.0, "stiffness": 1e6, "damping": 1e4,
                          "tyre": [{"stiffness": 2e6, "damping": 1e3}]})
    v = from_dict(data)
    assert [h.rear for h in v.hitches] == ["semitrailer", "dolly"]
    _stands(v)


# ------------------------------------------------------------------ C: the reader
@pytest.mark.parametrize(("change", "needles"), [
    (lambda d: d.update(group=5), ("'group' must be tables, written [[group]]",)),
    (lambda d: d.update(body=5), ("'body' must be tables",)),
    (lambda d: d["body"][0].update(mass=10**400), ("'mass' = a 401-digit integer is outside",)),
    (lambda d: d.update(group=[d["group"][0]] * 40), ("40 'group' tables, more than the 32",)),
    (lambda d: d["group"][0].update(tyre=[{"stiffness": 1e6, "position": p}
                                          for p in (-1, 0, 1, 2, 3)]),
     ("5 'tyre' tables, more than the 4",)),
])
def test_the_reader_refuses_shapes_and_sizes_in_one_line(change, needles):
    data = half_car()
    change(data)
    _refused(data, *needles)


def test_one_group_table_is_one_group():
    """``[group]`` written as one table (not ``[[group]]``) is the vehicle's one group."""
    data = copy.deepcopy(LIBRARY["sprung-mass"])
    data["group"] = data["group"][0]
    assert from_dict(data).groups == from_dict(LIBRARY["sprung-mass"]).groups


@pytest.mark.parametrize(("content", "needle"), [
    ("name = 'x'\n".encode("latin-1") + "source = 'Müller'\n".encode("latin-1"),
     "not UTF-8 text"),
    (bytes(range(256)), "not UTF-8 text"),
    (b"x = " + b"[" * 100_000, "nested too deeply"),
    (b"# " + b"x" * MAX_BYTES + b"\n", "larger than 1024 KiB"),
    (b"name = ", "not valid TOML"),
])
def test_the_file_is_read_as_bounded_utf8_toml(tmp_path, content, needle):
    path = tmp_path / "v.toml"
    path.write_bytes(content)
    with pytest.raises(VbiInputError, match=needle) as info:
        read_vehicle(path)
    _one_line(info.value)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("kind", ["fifo", "zero", "folder"])
def test_a_pipe_a_device_or_a_folder_is_refused_at_once(tmp_path, kind):
    """``vbi vehicles FIFO`` used to wait for a writer forever, and a link to /dev/zero
    read until memory ran out."""
    path = tmp_path / "v.toml"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "zero":
        path.symlink_to("/dev/zero")
    else:
        path.mkdir()
    start = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "vbi", "vehicles", str(path)],
                         capture_output=True, text=True, timeout=50)
    assert out.returncode == 2 and time.monotonic() - start < 30
    line = _one_line(out.stderr.strip())
    assert "not a regular file" in line or "Is a directory" in line


@pytest.mark.timeout(120)
def test_the_largest_description_allowed_is_derived_in_seconds():
    """32 single axles under one body (33 DOFs): the derivation reads each equation's
    coefficients in one pass (it used to take a pass per DOF: 30 axles, 47 s)."""
    data = {"name": "crane", "body": [{"name": "body", "mass": 5e4, "pitch_inertia": 1e6}],
            "group": [{"name": f"axle {i}", "body": "body", "position": -8.0 + i * 0.5,
                       "mass": 800.0, "stiffness": 2e6, "damping": 1e4,
                       "tyre": {"stiffness": 4e6, "damping": 1e3}}
                      for i in range(MAX_PARTS["group"])]}
    start = time.monotonic()
    v = from_dict(data)
    assert time.monotonic() - start < 60  # a bound against a hang, not a benchmark
    _stands(v)
    assert len(v.equations().dofs) == 2 + MAX_PARTS["group"]


# ------------------------------------------------------------------ D: degenerate geometry
@pytest.mark.parametrize(("change", "needles"), [
    (lambda d: d["group"][1].update(position=-2.05),
     ("body 'body' has a pitch DOF but its 2 supports are all at -2.05 m",)),
    (lambda d: d["group"][0].update(pitch_inertia=100.0, tyre=[
        {"stiffness": 1e6, "position": 0.5}, {"stiffness": 1e6, "position": 0.5}]),
     ("group 'rear axle'", "tyres are all at 0.5 m")),
    (lambda d: d["group"][0]["tyre"][0].update(stiffness=1e-300),
     ("'stiffness' = 1e-300 N/m is outside",)),
    (lambda d: d["group"][1].update(name="rear_axle"),
     ("'rear axle' and 'rear_axle' have one name",)),
    (lambda d: d["group"][1].update(name="body"), ("two parts are named 'body'",)),
    (lambda d: d["group"][1].update(name=""), ("name '': a name is 1 to 40",)),
    (lambda d: d["group"][1].update(name="x+1"), ("name 'x+1'",)),
    (lambda d: d["group"][1].update(name="a,b"), ("name 'a,b'",)),
    (lambda d: d["group"][1].update(name="a.b"), ("name 'a.b'",)),
    (lambda d: d.update(name="half.car"), ("name 'half.car'",)),
])
def test_degenerate_geometry_and_colliding_names_are_refused_naming_the_parts(change, needles):
    data = half_car()
    change(data)
    _refused(data, *needles)


def test_a_hitch_at_the_trailers_axle_is_refused():
    data = truck()
    trailer_groups = [g for g in data["group"] if g["body"] == "semitrailer"]
    for g in trailer_groups:
        g["position"] = next(h["rear_position"] for h in data["hitch"])
    _refused(data, "body 'semitrailer' has a pitch DOF but its", "supports are all at")


# ------------------------------------------------------------------ E: numbers and units
@pytest.mark.parametrize(("change", "needles"), [
    (lambda d: d["body"][0]["mass"].update(unit="lb"),
     ("'mass' has unit 'lb'; it is read in kg",)),
    (lambda d: d["body"][0]["mass"].update(note="x"), ("unknown key 'note'",)),
    (lambda d: d.update(name={"a": 1}), ("'name' must be a string",)),
    (lambda d: d["body"][0].update(mass=1e308), ("'mass' = 1e+308 kg is outside",)),
    (lambda d: d["body"][0].update(mass=1e-300), ("'mass' = 1e-300 kg is outside",)),
    (lambda d: d["group"][0].update(stiffness=1e300), ("'stiffness' = 1e+300 N/m",)),
    (lambda d: d["group"][0].update(damping=-1.0), ("from 0.001 to 1e+08 N s/m, or 0",)),
])
def test_numbers_have_ranges_and_units_are_read(change, needles):
    data = half_car()
    change(data)
    _refused(data, *needles)


def test_equivalent_spellings_of_a_unit_are_the_unit():
    data = half_car()
    data["body"][0]["pitch_inertia"]["unit"] = "kg·m²"
    data["group"][0]["damping"]["unit"] = "N*s/m"
    assert from_dict(data) == from_dict(half_car())


def test_a_tandem_with_both_tyres_on_one_side_of_its_pivot_is_refused_with_its_loads():
    data = half_car()
    data["group"][0].update(pitch_inertia=100.0, tyre=[
        {"stiffness": 2e6, "position": 0.3}, {"stiffness": 2e6, "position": 1.2}])
    text = _refused(data, "not every tyre pushes on the road at rest",
                    "static tyre loads, kN: rear axle tyre 1")
    loads = [float(x.split()[-1]) for x in text.split("kN: ")[1].split("):")[0].split(", ")]
    assert min(loads) < 0 < max(loads)


@pytest.mark.parametrize(("dofs", "needle"), [
    ({"z_nothing": "u1"}, "'z_nothing' is not a DOF of the vehicle (its DOFs: z_body"),
    ({"z_body": "u", "theta_body": "u"}, "'u' names two things"),
    ({"z_body": "a,b"}, "'a,b' is not a name"),
    ({"z_body": "z_rear_axle"}, "'z_rear_axle' names two things"),
])
def test_dof_aliases_name_real_dofs_once_each(dofs, needle):
    data = half_car()
    data["aliases"]["dofs"] = dofs
    _refused(data, needle)
