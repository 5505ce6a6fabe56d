"""The history of one crossing and the numbers read from it.

:class:`Result` holds what :mod:`vbi.solve.newmark` integrated with the static crossing of
:mod:`vbi.solve.static`: the deflection anywhere (``w(x)``, a modal sum), a vehicle DOF,
the impact factor (eq. 45), the response factor ``D_d`` (eq. 44), ``summary()`` and
``to_csv()``.
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from vbi.errors import ParameterError, VbiInputError
from vbi.model.galerkin import GalerkinSystem
from vbi.model.options import Scenario, SolverOptions
from vbi.model.params import MovingMassCase, MovingOscillatorCase, Parameters
from vbi.model.road import road_label
from vbi.solve.problems import Problem


@dataclass(eq=False)
class Result:
    """The history of one crossing (each field as its comment says)."""

    case: Parameters
    scenario: Scenario
    options: SolverOptions
    problem: Problem
    t: np.ndarray  #: (T,) times, s (``t = 0``: the front load at ``x = 0``)
    #: (T, n + m) state, its rate and acceleration: the modal coordinates ``q`` (sqrt(kg)
    #: m) first, then the vehicle DOFs ``problem.dof_names``
    X: np.ndarray
    Xd: np.ndarray
    Xdd: np.ndarray
    #: (T, contacts) force of each load point, N, downward positive (on the rigid road off
    #: the beam; per unit ρA, m²/s², for the moving mass)
    contact_force: np.ndarray
    newton_iterations: np.ndarray  #: (T - 1,) linear solves at each step
    wall_s: float
    static: dict | None = None
    contact_active: np.ndarray | None = None  #: (T, 2) tyre in contact (unilateral only)
    explicit_road: bool = False  #: the road was given as a RoadProfile, not by name

    @property
    def beam(self) -> GalerkinSystem:
        return self.problem.beam

    @property
    def n(self) -> int:
        return self.problem.n

    @property
    def q(self) -> np.ndarray:
        return self.X[:, :self.n]

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def w(self, x) -> np.ndarray:
        """Deflection ``w(x, t)`` (m, positive up) at ``0 <= x <= L``; shape (T,) + shape(x)."""
        return self._field(self.X, x)

    def w_t(self, x) -> np.ndarray:
        """Velocity ``w_t(x, t)``, m/s."""
        return self._field(self.Xd, x)

    def w_tt(self, x) -> np.ndarray:
        """Acceleration ``w_tt(x, t)``, m/s²."""
        return self._field(self.Xdd, x)

    def _field(self, A, x):
        L = self.beam.beam.L
        try:
            x = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("x", x, f"a position on the beam, in m, from 0 to {L:g}") \
                from None
        if not (np.all(np.isfinite(x)) and np.all((x >= 0) & (x <= L))):
            raise ParameterError("x", x if x.ndim == 0 else f"array {x.min()}..{x.max()}",
                                 f"a position on the beam, in m, from 0 to {L:g}",
                                 "the modal sum describes the beam only; off it there is "
                                 "no deflection to report")
        return np.einsum("ti,...i->t...", A[:, :self.n], self.beam.phi(x))

    @cached_property
    def midspan(self) -> np.ndarray:
        """``w(L/2, t)``, m."""
        return self.w(self.beam.beam.L / 2)

    def vehicle(self, name: str, derivative: int = 0) -> np.ndarray:
        """A vehicle DOF (``"u1"``, ``"theta"``, ``"u2"``, ``"u3"``, ``"z2"``) or its
        rate (1) / acceleration (2)."""
        names = self.problem.dof_names
        if name not in names:
            raise VbiInputError(f"unknown vehicle DOF '{name}'; this case has: "
                                f"{', '.join(names) or 'none'}")
        col = self.n + names.index(name)
        return (self.X, self.Xd, self.Xdd)[derivative][:, col]

    def contact_deflection(self, contact: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``w(x_c(t), t)`` under a contact (default: the front one, the first vehicle's
        front tyre for library vehicles) and whether it is on the beam at each time."""
        if contact is None:
            contact = self.problem.front_contact
        x = self.problem.contact_positions(self.t)[:, contact]
        on = self.problem.on_beam(x)
        phi = on[:, None] * self.beam.phi(np.clip(x, 0, self.beam.beam.L))
        return np.einsum("ti,ti->t", phi, self.q), on.astype(bool)

    @property
    def crossing_complete(self) -> bool:
        """Whether every load point has left the beam by the end of the run."""
        L = self.beam.beam.L
        return bool(np.all(self.problem.travel_positions(self.t[-1:])[0] >= L * (1 - 1e-9)))

    @property
    def impact_factor(self) -> float | None:
        """``IP = (R_d − R_s)/R_s`` (eq. 45), from the midspan deflection; ``None`` when
        the run ends before the load has left the beam (the maximum may still be ahead)."""
        if not self.static or not self.crossing_complete or not self.static["peak"] > 0:
            return None  # no static response sampled (e.g. a step longer than the crossing)
        Rd = float(np.max(np.abs(self.midspan)))
        return (Rd - self.static["peak"]) / self.static["peak"]

    def dd(self, x) -> np.ndarray:
        """Response factor ``D_d = −w / D_st`` (positive down, eq. 44), oscillator case."""
        if not isinstance(self.case, MovingOscillatorCase):
            raise VbiInputError("D_d is defined for the moving-oscillator case")
        return -self.w(x) / self.case.D_st

    def summary(self) -> dict:
        """The numbers of ``vbi simulate --json`` (SI units; signs as docs/MODEL.md section 1).

        ``damping`` is the beam's damping model and ``damping_ratio`` its ratio ζ (``None``
        for Kelvin-Voigt, whose damping is the case's ``eta``)."""
        mid = self.midspan
        i_peak = int(np.argmax(np.abs(mid)))
        acc = self.w_tt(self.beam.beam.L / 2)
        out = {
            "case": self.case.case_name,
            "model": self.scenario.model,
            "ics": self.scenario.ics,
            "w_mid_min": float(mid.min()),
            "w_mid_max": float(mid.max()),
            "w_mid_peak": float(abs(mid[i_peak])),
            "t_w_mid_peak": float(self.t[i_peak]),
            "a_mid_peak": float(np.max(np.abs(acc))),
        }
        wc, on = self.contact_deflection()
        j = int(np.argmax(np.where(on, np.abs(wc), -1.0))) if on.any() else None
        out["w_contact_peak"] = None if j is None else float(abs(wc[j]))
        out["t_w_contact_peak"] = None if j is None else float(self.t[j])
        if "u1" in self.problem.dof_names:
            out["body_disp_min"] = float(self.vehicle("u1").min())
            out["body_acc_peak"] = float(np.max(np.abs(self.vehicle("u1", 2))))
        out["crossing_complete"] = self.crossing_complete
        if self.static:
            out["static_peak"] = self.static["peak"]
            out["impact_factor"] = self.impact_factor
        if isinstance(self.case, MovingOscillatorCase):
            dd_c = -wc / self.case.D_st
            out["dd_contact_peak"] = float(np.max(dd_c[on])) if on.any() else None
            out["dd_mid_peak"] = float(np.max(self.dd(self.beam.beam.L / 2))) + 0.0
        out["contact_force_min"] = (None if isinstance(self.case, MovingMassCase)
                                    else float(self.contact_force.min()) + 0.0)
        out["tension_at_start"] = bool(self.contact_off()[0].any())
        t_lost = self.first_contact_loss()
        out.update(contact_lost=t_lost is not None, t_contact_lost=t_lost)
        road, Sn0, seed = self.road
        iters = self.newton_iterations
        out.update({
            "road": road, "Sn0": Sn0, "seed": seed, "n_modes": self.n,
            "damping": self.beam.beam.damping, "damping_ratio": self.beam.beam.damping_ratio,
            "dt": self.dt, "t_end": float(self.t[-1]), "steps": int(len(self.t) - 1),
            "newton_iter_max": int(iters.max(initial=0)),
            "newton_iter_mean": float(iters.mean()) if iters.size else 0.0,
            "wall_s": self.wall_s,
        })
        return out

    def vehicle_summaries(self) -> list[dict]:
        """For a run of library vehicles, per vehicle: its name, its tyres' static loads and
        the extremes of their forces (N, up on the vehicle), the largest dynamic tyre load
        ratio ``max F / F_static``, and the peak acceleration of its first DOF, m/s². Empty
        for the case's own vehicle and the other load models."""
        p = self.problem
        if p.own_vehicle:
            return []
        static = np.asarray(p.static_loads)
        out = []
        for i, v in enumerate(p.vehicles):
            tyres = p.owner == i
            forces = self.contact_force[:, tyres]
            first = self.Xdd[:, p.blocks[i]]  # the vehicle's first DOF
            out.append({
                "vehicle": v.name, "position": i + 1,
                "direction": int(p.directions[i]), "seed_offset": int(p.seed_offsets[i]),
                "speed": float(p.speeds[i]), "accel": float(p.accelerations[i]),
                "tyre_static_N": [float(x) for x in static[tyres]],
                "tyre_force_min_N": [float(x) for x in forces.min(axis=0)],
                "tyre_force_max_N": [float(x) for x in forces.max(axis=0)],
                "dynamic_load_ratio_max": float(np.max(forces.max(axis=0) / static[tyres])),
                "first_dof": v.equations().dofs[0],
                "first_dof_acc_peak": float(np.max(np.abs(first))),
            })
        return out

    def contact_off(self) -> np.ndarray:
        """(T, n_contacts) bool: a unilateral tyre in the air, or a bilateral one that
        pulls (negative force)."""
        if self.contact_active is not None:
            return self.contact_active == 0
        return self.contact_force < 0

    def first_contact_loss(self) -> float | None:
        """When a contact first goes from pushing to off during the run, s (``None``: it
        never does). A tyre off at the first instant loses contact only once it has touched
        the road (``summary()["tension_at_start"]`` reports that artefact)."""
        off = self.contact_off()
        times = []
        for a in range(off.shape[1]):
            touched = np.cumsum(~off[:, a]) > 0  # has pushed at some instant so far
            lost = np.nonzero(off[1:, a] & touched[:-1])[0]
            if lost.size:
                times.append(float(self.t[lost[0] + 1]))
        return min(times) if times else None

    @property
    def road(self) -> tuple[str, float, int]:
        """``(road, Sn0, seed)``: the road's class letter, ``"none"`` or ``"custom"``; its
        S(n0) in m^3 (0 for a smooth road); the seed of its phases."""
        return road_label(self.problem.road, self.scenario.seed, self.explicit_road)

    def to_csv(self, path) -> None:
        """Write the time histories (midspan w, w_t, w_tt; vehicle DOFs; contact forces) to
        the file ``path`` or an open text stream."""
        L = self.beam.beam.L
        cols = {"t_s": self.t, "w_mid_m": self.midspan, "w_t_mid_m_s": self.w_t(L / 2),
                "w_tt_mid_m_s2": self.w_tt(L / 2)}
        for name, unit in zip(self.problem.dof_names, self.problem.dof_units, strict=True):
            cols[f"{name}_{unit}"] = self.vehicle(name)
            cols[f"{name}_dot_{unit}_s"] = self.vehicle(name, 1)
            cols[f"{name}_ddot_{unit}_s2"] = self.vehicle(name, 2)
        for a in range(self.contact_force.shape[1]):
            cols[f"contact_force_{a + 1}_N"] = self.contact_force[:, a]
        road = self.problem.road
        road = f"S(n0) {road.Sn0:g} m^3, seed {road.seed}" if road is not None else "smooth"
        header = (f"# vbi {self.case.case_name}, model {self.scenario.model}, ics "
                  f"{self.scenario.ics}, n_modes {self.n}, dt {self.dt:g} s, road {road}\n")
        data = np.column_stack(list(cols.values()))
        # an open text stream (e.g. sys.stdout) is written, not closed
        with nullcontext(path) if hasattr(path, "write") else open(path, "w") as fh:
            fh.write(header)
            np.savetxt(fh, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
