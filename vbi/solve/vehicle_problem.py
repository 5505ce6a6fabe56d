"""Vehicles of the library (:mod:`vbi.vehicles`) on the beam, one or several, coupled
through the tyre map of :mod:`vbi.solve.coupling` (docs/MODEL.md sections 3.2 and 3.4).

``X = (q_1..q_n, DOFs of vehicle 1, DOFs of vehicle 2, ...)``. Tyre ``a`` has travelled
``ξ_a(t) = x_v + V t − o_a`` (``V t + a t²/2`` changing speed) and is at ``x_a = ξ_a``, or
``L − ξ_a`` driving the other way; ``r_a`` is its lane's road in its direction of travel,
exact at constant speed, interpolated between lattice values for a vehicle changing speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from vbi.common import read_only
from vbi.errors import VbiInputError
from vbi.model.road import RoadProfile
from vbi.solve.coupling import TyreInputs, TyreMap, assemble, tyre_forces, tyre_kinematics
from vbi.solve.problems import LoadProblem
from vbi.solve.static import static_newton
from vbi.solve.traffic import MAX_SPEED, Traffic

#: the most numbers (steps x tyres x modes) of a run's mode values kept whole (32 MB)
WHOLE_GRID = 2**22


@dataclass(eq=False)
class VehiclesProblem(LoadProblem):
    """Any list of library vehicles on the beam (see the module docstring)."""

    traffic: Traffic | None = None  #: the vehicles and how each drives
    road: RoadProfile | None = None  #: the road of the first vehicle's lane
    _road_cache: dict = field(default_factory=dict, init=False, repr=False)
    _lanes: dict = field(default_factory=dict, init=False, repr=False)
    _modes_kept: tuple | None = field(default=None, init=False, repr=False)
    _grid_kept: tuple | None = field(default=None, init=False, repr=False)
    _motion_kept: tuple | None = field(default=None, init=False, repr=False)
    _positions_kept: tuple | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        traffic = self.traffic
        self.vehicles, self.starts = traffic.vehicles, traffic.starts()
        self.seed_offsets, self.directions = traffic.seed_offsets, traffic.directions
        self.accelerations, self.speeds = traffic.accelerations, traffic.speeds_at(self.V)
        parts = _vehicle_parts(self.vehicles)
        self.M_v, self.C_v, self.K_v, self.B, self.f_g, self.k_t, self.c_t, self.offsets, \
            self.owner = (parts[k] for k in ("M", "C", "K", "B", "f_g", "k_tyre", "c_tyre",
                                             "offsets", "owner"))
        # the vehicles' own matrices without their tyres (added per step, with s_a)
        self.tyre_map = TyreMap(self.beam.mass, self.beam.damping, self.beam.stiffness,
                                self.M_v, parts["C_own"], parts["K_own"], self.f_g, self.B,
                                self.k_t, self.c_t, tuple(self.n + parts["starts"]))
        for a, v in zip(self.accelerations, self.speeds, strict=True):
            self._check_kinematics(float(a), float(v))
        self.x_front, self.sign, self.accel, self.v0 = (
            np.asarray(x, dtype=float)[self.owner]
            for x in (self.starts, self.directions, self.accelerations, self.speeds))
        self.steady = not np.any(self.accel)
        self._check_no_collision()
        if not self.dof_names:
            self.dof_names = parts["dof_names"]

    @property
    def own_vehicle(self) -> bool:
        """The case's own vehicle (the paper's half-car, under the paper's DOF names)."""
        return self.traffic.own

    @property
    def dof_units(self) -> tuple[str, ...]:
        """``rad`` for a pitch DOF (the derivation names them ``theta_...``), else ``m``."""
        return tuple("rad" if d.startswith("theta_") else "m"
                     for v in self.vehicles for d in v.equations().dofs)

    @property
    def blocks(self) -> tuple[int, ...]:
        """Where each vehicle's DOFs start in ``X``, then the size (:mod:`vbi.solve.backends`)."""
        return self.tyre_map.blocks

    @property
    def front_contact(self) -> int:
        """Index of the first vehicle's front tyre (tyres are listed vehicle by vehicle)."""
        return int(np.flatnonzero((self.owner == 0) & (self.offsets == 0.0))[0])

    @property
    def n_tyres(self) -> int:
        return self.B.shape[0]

    # ------------------------------------------------------------------ kinematics
    def _check_kinematics(self, a: float, v: float) -> None:
        """Refuse a run in which an accelerating vehicle exceeds the speed limit by
        ``t_end`` or would have been standing before ``t0``."""
        if a > 0 and v + a * (self.t_end - 0.0) > MAX_SPEED:
            raise VbiInputError(f"accel = {a:g} m/s^2 from V = {v:g} m/s reaches "
                                f"{v + a * self.t_end:.0f} m/s by t_end = "
                                f"{self.t_end:g} s, above {MAX_SPEED:g} m/s")
        if a > 0 and v + a * self.t0 <= 0:
            raise VbiInputError(f"accel = {a:g} m/s^2: the vehicle would have been standing "
                                f"before t0 = {self.t0:g} s (a shorter approach, or a "
                                f"smaller acceleration)")

    def _kept(self, slot: str, t, compute):
        """``compute(t)``, arrays made read-only, kept in ``slot`` for the last ``t`` asked."""
        t = np.asarray(t, dtype=float)
        kept = getattr(self, slot)
        if kept is None or kept[0].shape != t.shape or not np.array_equal(kept[0], t):
            kept = (t.copy(), read_only(*compute(t)))
            setattr(self, slot, kept)
        return kept[1]

    def _motion(self, t):
        """Distance travelled since t = 0 and speed of every tyre, (len(t), n_tyres):
        ``V t + a t²/2`` until a braking vehicle stops at ``t = −V/a``, then standing."""
        return self._kept("_motion_kept", t, lambda t: self._travel(t[:, None]))

    def _travel(self, t):
        v0 = self.v0
        if self.steady:
            return v0 * t, np.broadcast_to(v0, (t.shape[0], self.n_tyres)).copy()
        a = self.accel
        with np.errstate(divide="ignore"):
            stop = np.where(a < 0, -v0 / np.where(a < 0, a, -1.0), np.inf)
        tt = np.minimum(t, stop)
        return v0 * tt + 0.5 * a * tt**2, np.maximum(v0 + a * tt, 0.0)

    def _check_no_collision(self) -> None:
        """Refuse a run in which a vehicle reaches the one ahead of it in its lane and
        direction (no overtaking). The smallest gap of a pair is at t0, t_end, a stop, or
        where their speeds are equal (positions are piecewise quadratic in t)."""
        order = {}
        for k in range(len(self.vehicles)):
            order.setdefault((self.directions[k], self.seed_offsets[k]), []).append(k)
        for queue in order.values():
            for lead, follow in zip(queue, queue[1:], strict=False):
                times = [self.t0, self.t_end]
                (vl, al), (vf, af) = ((self.speeds[k], self.accelerations[k])
                                      for k in (lead, follow))
                times += [-v / a for v, a in ((vl, al), (vf, af)) if a < 0]
                if af != al:
                    times.append((vl - vf) / (af - al))
                t = np.unique([x for x in times if self.t0 <= x <= self.t_end])

                def overlap(t, lead=lead, follow=follow):  # > 0: the follower is in it
                    xi = self.travel_positions(np.atleast_1d(t))
                    return (xi[:, self.owner == follow].max(axis=1)
                            - xi[:, self.owner == lead].min(axis=1))

                touch = overlap(t) > 1e-9  # a gap of 0 (bumper to bumper) is allowed
                if np.any(touch):
                    j = int(np.argmax(touch))
                    lo, hi = (t[j - 1], t[j]) if j else (t[0], t[0])
                    for _ in range(60):  # the first contact, between two candidates
                        mid = 0.5 * (lo + hi)
                        lo, hi = (mid, hi) if overlap(mid)[0] <= 1e-9 else (lo, mid)
                    raise VbiInputError(
                        f"vehicle {follow + 1} ({self.vehicles[follow].name}) would run into "
                        f"vehicle {lead + 1} ({self.vehicles[lead].name}) ahead of it by "
                        f"t = {float(hi):.2f} s (same lane and direction; no overtaking here): "
                        f"give it a lane of its own (seed offsets), a larger gap, or another "
                        f"speed or acceleration")

    def travel_positions(self, t):
        """(len(t), n_tyres), m: distance of every tyre from its lane's entry to the beam
        (``x = 0`` for direction +1, ``x = L`` for −1), front vehicle first."""
        return self.x_front + self._motion(t)[0] - self.offsets

    def contact_positions(self, t):
        """(len(t), n_tyres), m: every tyre on the beam's axis, front vehicle first."""
        def positions(t):
            s = self.travel_positions(t)
            return (np.where(self.sign > 0, s, self.beam.beam.L - s),)

        return self._kept("_positions_kept", t, positions)[0]

    def tyre_speeds(self, t):
        """(len(t), n_tyres), m/s (along each vehicle's own direction)."""
        return self._motion(t)[1]

    def modes_under_tyres(self, t):
        """``φ_i`` and ``φ_i'`` under every tyre at the times ``t``, zero off the beam;
        each (len(t), tyres, n), read-only; those of the last times asked for are kept."""
        def modes(t):
            x = self.contact_positions(t)
            on = (x >= 0.0) & (x <= self.beam.beam.L)
            P, D, x = np.zeros((*x.shape, self.n)), np.zeros((*x.shape, self.n)), x[on]
            P[on], D[on] = self.beam.phi(x), self.beam.dphi(x)  # on the beam only
            return P, D

        return self._kept("_modes_kept", t, modes)

    def _rough_lanes(self):
        """``(vehicle, its tyres' columns, its lane's road)`` of each vehicle on a rough
        road: the run's road, or its lane ``k > 0`` (an independent road of the same seed
        and roughness, :class:`RoadProfile`)."""
        if self.road is None or self.road.Sn0 == 0.0:
            return
        for v, lane in enumerate(int(k) for k in self.seed_offsets):
            if lane and lane not in self._lanes:
                self._lanes[lane] = RoadProfile(self.road.Sn0, self.road.seed,
                                                self.road.n_harmonics, lane=lane,
                                                lattice=self.road.lattice)
            yield v, np.flatnonzero(self.owner == v), self._lanes[lane] if lane else self.road

    def road_under_tyres(self, t):
        t = np.asarray(t, dtype=float)
        r, s = (np.zeros((len(t), self.n_tyres)) for _ in range(2))
        x = self.travel_positions(t)
        for _, cols, road in self._rough_lanes():
            # positions on no grid (changing speed): interpolated between lattice points
            read = road.at_points if self.steady else road.interpolated
            r[:, cols], s[:, cols] = read(x[:, cols])
        return r, s

    def road_at_steps(self, t, dt, index):
        """Road height and slope under every tyre at the steps ``index`` of the integration
        grid ``t`` (steps of ``dt`` from ``t0``); the whole grid's values are kept."""
        key = (len(t), float(t[-1]), dt)
        if key not in self._road_cache:
            self._road_cache = {key: self._grid_road(t, dt)}
        r, s = self._road_cache[key]
        return r[index], s[index]

    def _grid_road(self, t, dt):
        """At constant speeds the lattice's values on the uniform part of the grid
        (:meth:`vbi.model.road.RoadProfile.on_grid`), the direct ones at an off-grid end."""
        if not self.steady:
            return self.road_under_tyres(t)
        steps = len(t) - 1
        uniform = steps + 1 if t[-1] == self.t0 + steps * dt else steps
        r, s = (np.zeros((steps + 1, self.n_tyres)) for _ in range(2))
        x0 = self.travel_positions(np.array([self.t0]))[0]
        for v, cols, road in self._rough_lanes():
            rv, sv = road.on_grid(x0[cols], self.speeds[v] * dt, uniform)
            r[:uniform, cols], s[:uniform, cols] = rv.T, sv.T
            if uniform == steps:  # the shortened last step
                r[-1:, cols], s[-1:, cols] = road.at_points(
                    self.travel_positions(t[-1:])[:, cols])
        return r, s

    # ------------------------------------------------------------------ coupling
    def inputs(self, t, road=None, V=None) -> TyreInputs:
        """What the tyres read at the times ``t`` (:class:`vbi.solve.coupling.TyreInputs`);
        ``road`` (r, r') if known, ``V`` overrides their speed (0: at rest)."""
        t = np.asarray(t, dtype=float)
        V = self.tyre_speeds(t) if V is None else np.full((len(t), self.n_tyres), float(V))
        P, D = self.modes_under_tyres(t)
        r, s = road if road is not None else self.road_under_tyres(t)
        return TyreInputs(P, D, r, s, V * self.sign, V)

    def grid_inputs(self, t, dt, index) -> TyreInputs:
        """:meth:`inputs` at the steps ``index`` (indices or a slice) of the integration
        grid ``t``, from the whole grid's (kept) where they take at most :data:`WHOLE_GRID`
        numbers."""
        if len(t) * self.n_tyres * self.n > WHOLE_GRID:
            return self.inputs(t[index], road=self.road_at_steps(t, dt, index))
        key = (len(t), float(t[0]), float(t[-1]), dt)
        if self._grid_kept is None or self._grid_kept[0] != key:
            whole = self.inputs(t, road=self.road_at_steps(t, dt, slice(None)))
            self._grid_kept = (key, whole)
        return self._grid_kept[1].rows(index)

    def matrices(self, t, contact_active=None, road=None, V=None):
        """``(M, C, K, F)`` at the times ``t``; ``contact_active`` (len(t), n_tyres): 1 where
        a tyre is on the road, 0 in the air (default: all on); ``V``: as :meth:`inputs`."""
        return assemble(self.tyre_map, self.inputs(t, road, V), contact_active)

    def contact_forces(self, t, X, Xd, Xdd, contact_active=None, road=None):
        """Tyre forces, N, up on the vehicle (down on the beam); (len(t), n_tyres)."""
        return tyre_forces(self.tyre_map, self.inputs(t, road), X, Xd, contact_active)

    def tyre_compression(self, t, X, road=None):
        """Compression ``δ`` (m, positive in contact) of every tyre; (len(t), n_tyres)."""
        return tyre_kinematics(self.tyre_map, self.inputs(t, road), X)[0]

    @property
    def static_loads(self):
        """Each tyre's load at rest on a rigid road, N (what the static crossing moves)."""
        return _vehicle_parts(self.vehicles)["static_loads"]

    def initial_state(self, ics):
        X, Xd = super().initial_state(ics)
        if ics == "static":
            _, _, K, F = (a[0] for a in self.matrices(np.array([self.t0]), V=0.0))
            X = np.linalg.solve(K, F)
            if self.beam.K3.any():
                X = static_newton(self.beam, K, F, X)
        return X, Xd


@lru_cache(maxsize=64)
def _vehicle_parts(vehicles: tuple) -> dict:
    """A problem's arrays of its vehicles alone, read-only (kept: a sweep builds a problem
    per run): as :class:`VehiclesProblem` names them, ``C_own, K_own`` without the tyres,
    where each vehicle's DOFs start among the vehicles' (then the end), the DOF names and
    static tyre loads."""
    eqs = [v.equations() for v in vehicles]
    out = {k: _block_diagonal([getattr(e, k) for e in eqs]) for k in ("M", "C", "K", "B")}
    out.update({k: np.concatenate([getattr(e, k) for e in eqs])
                for k in ("f_g", "k_tyre", "c_tyre")})
    B, k_t, c_t = out["B"], out["k_tyre"], out["c_tyre"]
    xi = [v.tyre_positions() for v in vehicles]
    out.update(C_own=out["C"] - B.T @ (c_t[:, None] * B),
               K_own=out["K"] - B.T @ (k_t[:, None] * B),
               offsets=np.concatenate([x.max() - x for x in xi]),
               owner=np.repeat(np.arange(len(eqs)), [e.B.shape[0] for e in eqs]),
               starts=np.concatenate([[0], np.cumsum([e.M.shape[0] for e in eqs])]))
    read_only(*out.values())
    out["static_loads"] = tuple(np.concatenate([v.static_tyre_forces() for v in vehicles]))
    out["dof_names"] = tuple(f"{v.name}[{k}].{d}" for k, (v, e)
                             in enumerate(zip(vehicles, eqs, strict=True)) for d in e.dofs)
    return out


def _block_diagonal(blocks):
    """The matrices ``blocks`` (each 2-D) along the diagonal of one zero matrix."""
    out = np.zeros(tuple(sum(b.shape[k] for b in blocks) for k in (0, 1)))
    row = col = 0
    for b in blocks:
        out[row:row + b.shape[0], col:col + b.shape[1]] = b
        row, col = row + b.shape[0], col + b.shape[1]
    return out
