"""The vehicles of a run and how each of them drives, parsed and checked once.

:class:`Traffic` is the one value the API, the command line, sweeps and the studies read;
its queue placement is :meth:`Traffic.starts`. The problem it drives is
:class:`vbi.solve.vehicle_problem.VehiclesProblem`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vbi.errors import ParameterError, VbiInputError, shown
from vbi.model.options import to_integer
from vbi.model.params import SPEED_LIMITS, to_number

#: what each per-vehicle list accepts: (default, allowed values or None, in words)
_PER_VEHICLE = {"directions": (1, (1, -1), "+1 or -1"),
                "seed_offsets": (0, None, "an integer in [0, 2^32)")}


def per_vehicle(name: str, values, count: int) -> list[int]:
    """One integer per vehicle of ``count`` from ``values`` (None: the default for each;
    one value: for all; a list, tuple or array: one each), or a one-line input error."""
    default, allowed, words = _PER_VEHICLE[name]
    if values is None:
        return [default] * count
    if isinstance(values, np.ndarray):
        values = values.ravel().tolist()
    out = []
    for x in _one_each(name, values, count):
        try:
            number = to_integer(name, x)  # written as an integer: not "1e0", "1_0" or "١"
        except ParameterError:
            raise ParameterError(name, x, words) from None
        if not (number in allowed if allowed else 0 <= number < 2**32):
            raise ParameterError(name, x, words)
        out.append(number)
    return out


#: the plural each per-vehicle list of numbers is counted in, in messages
_NOUNS = {"accel": "accelerations", "speeds": "speeds"}


def per_vehicle_numbers(name: str, values, count: int) -> list[float]:
    """One finite number per vehicle of ``count`` from ``values`` (one value, a number or a
    numeric string: for all; a list, tuple or array: one each), or a one-line input error."""
    if isinstance(values, np.ndarray) and values.ndim:
        values = values.ravel().tolist()
    values = values if isinstance(values, list | tuple) else [values]
    return _one_each(name, [to_number(name, x) for x in values], count)


def _one_each(name: str, values, count: int) -> list:
    """``values`` (a list or tuple, else one value) as a list of ``count``: one for all,
    or one each."""
    values = list(values) if isinstance(values, list | tuple) else [values]
    if len(values) == 1:
        values *= count
    if len(values) != count:
        raise VbiInputError(f"{name}: {len(values)} {_NOUNS.get(name, 'values')} for "
                            f"{count} vehicles; give one, or one each")
    return values


#: the largest gap between vehicles, m (at 340 m/s, half a minute)
MAX_SPACING = 10_000.0

#: the most vehicles in one run (a jam on a 200 m span in both directions is ~25 trucks)
MAX_VEHICLES = 40
#: the largest acceleration or deceleration accepted, m/s^2 (1 g bounds any road vehicle)
MAX_ACCEL = 9.81
#: the highest speed a vehicle may reach, m/s (the cases' V too)
MAX_SPEED = SPEED_LIMITS[1]


@dataclass(frozen=True)
class Traffic:
    """The vehicles of a run, front one first, and how each drives (SI units).

    Build it with :meth:`of`, which parses and checks every list once; ``speeds`` empty
    means the case's speed ``V`` for each (:meth:`speeds_at`)."""

    vehicles: tuple  #: vbi.vehicles.Vehicle descriptions
    spacing: float = 0.0  #: m, from one vehicle's last tyre to the next one's first
    accelerations: tuple = ()  #: m/s^2 each (0: constant speed; < 0 brakes to a stop)
    directions: tuple = ()  #: +1 (enters at x = 0) or -1 (enters at x = L) each
    seed_offsets: tuple = ()  #: each vehicle's lane of the road (0: the run's road)
    speeds: tuple = ()  #: m/s each at t = 0; empty: the case's V
    #: the case's own vehicle (the paper's half-car), reported under the case's names
    own: bool = False

    @classmethod
    def of(cls, vehicles, *, spacing=0.0, accel=0.0, directions=None, seed_offsets=None,
           speeds=None, resolve=None) -> Traffic:
        """Parse a run's vehicles (descriptions, or names that ``resolve`` turns into
        descriptions) and their per-vehicle lists, each a value for all or one each."""
        from vbi.vehicles.description import Vehicle

        if not isinstance(vehicles, str | Vehicle | list | tuple):
            raise VbiInputError(f"vehicles: a name, a description or a list of them, not "
                                f"{type(vehicles).__name__} {shown(vehicles, 40)}")
        if resolve is not None and not callable(resolve):
            raise VbiInputError(f"resolve must be a function of a name, not "
                                f"{type(resolve).__name__}")
        vehicles = [vehicles] if isinstance(vehicles, str | Vehicle) else list(vehicles)
        if not vehicles:
            raise VbiInputError("vehicles: give at least one vehicle")
        if len(vehicles) > MAX_VEHICLES:  # counted before any is read
            raise VbiInputError(f"vehicles: {len(vehicles)} vehicles, more than the "
                                f"{MAX_VEHICLES} one run takes (a jam on a 200 m span in "
                                f"both directions holds about 25 trucks)")
        if resolve is None:  # a case's run passes solver.run_vehicle (its own vehicle)
            from vbi.vehicles.description import vehicle_named as resolve
        parts = tuple(v if isinstance(v, Vehicle) else resolve(v) for v in vehicles)
        for name, v in zip(vehicles, parts, strict=True):
            if not isinstance(v, Vehicle):
                raise VbiInputError(f"vehicles: {shown(name, 40)} resolved to "
                                    f"{type(v).__name__}, not a vehicle description")
        named = {}
        for v in parts:
            if named.setdefault(v.name, v) != v:
                raise VbiInputError(f"vehicles: two different vehicles are named '{v.name}' "
                                    f"(a sweep's '{v.name}.part.field' would change both); "
                                    f"rename one")
        spacing = to_number("spacing", spacing)
        if not 0 <= spacing <= MAX_SPACING:
            raise ParameterError("spacing", spacing, f"a gap from 0 to {MAX_SPACING:,.0f} m "
                                 f"between vehicles", "a vehicle further back is not in "
                                 "the same traffic: run it on its own")
        count = len(parts)
        accels = tuple(per_vehicle_numbers("accel", accel, count))
        for a in accels:
            if not abs(a) <= MAX_ACCEL:
                raise VbiInputError(f"accel = {a:g} m/s^2 is outside [-{MAX_ACCEL:g}, "
                                    f"{MAX_ACCEL:g}] m/s^2 (1 g bounds any road vehicle)")
        own = () if speeds is None else tuple(per_vehicle_numbers("speeds", speeds, count))
        for v in own:
            if not SPEED_LIMITS[0] <= v <= MAX_SPEED:
                raise ParameterError("speeds", v, f"a speed from {SPEED_LIMITS[0]:g} to "
                                                  f"{MAX_SPEED:g} m/s")
        return cls(parts, spacing, accels, tuple(per_vehicle("directions", directions, count)),
                   tuple(per_vehicle("seed_offsets", seed_offsets, count)), own)

    def speeds_at(self, V: float) -> tuple[float, ...]:
        """Each vehicle's speed at ``t = 0``: its own, else the case's ``V``."""
        return self.speeds or (float(V),) * len(self.vehicles)

    def starts(self) -> tuple[float, ...]:
        """Each vehicle's front tyre at ``t = 0``, m before its direction's end of the
        beam (<= 0): each direction's vehicles queue behind their own end."""
        out, front = [], {1: 0.0, -1: 0.0}
        for v, d in zip(self.vehicles, self.directions, strict=True):
            out.append(front[d])
            front[d] -= v.length + self.spacing
        return tuple(out)

    def run_in(self, approach: float, V: float) -> float:
        """The start ``t0`` (<= 0, s) at which the front vehicle of each direction is
        ``approach`` m before its end of the beam, driving as it drives (``x = v t + a t²/2``
        before ``t = 0`` too): the earliest over the directions."""
        t0 = 0.0
        for x, v, a in zip(self.starts(), self.speeds_at(V), self.accelerations, strict=True):
            disc = v * v - 2.0 * a * approach
            if x != 0.0:
                continue
            if disc <= 0.0:
                raise VbiInputError(f"accel = {a:g} m/s^2 from {v:g} m/s: the vehicle would "
                                    f"have been standing before its approach of {approach:g} "
                                    f"m (at most {v * v / (2 * a):.4g} m)")
            t0 = min(t0, -2.0 * approach / (v + math.sqrt(disc)))  # v t0 + a t0²/2 = -approach
        return t0

    def clear_time(self, L: float, V: float) -> float:
        """When the last tyre has left a beam of span ``L``, s: each vehicle's rear tyre
        drives its distance behind the entry plus ``L`` as it drives; a vehicle that brakes
        to a stop before that never clears (an input error: give an end time)."""
        out = 0.0
        for v, x, speed, a in zip(self.vehicles, self.starts(), self.speeds_at(V),
                                  self.accelerations, strict=True):
            d, disc = L - x + v.length, speed * speed + 2.0 * a * (L - x + v.length)
            if disc <= 0.0:
                raise VbiInputError(f"vehicle '{v.name}' brakes at {a:g} m/s^2 from "
                                    f"{speed:g} m/s to a stop {speed * speed / -(2 * a):.4g} m "
                                    f"on, before its last tyre leaves the beam ({d:.4g} m): "
                                    f"it never clears; give an end time (--t-end)")
            out = max(out, 2.0 * d / (speed + math.sqrt(disc)))  # speed t + a t²/2 = d
        return out
