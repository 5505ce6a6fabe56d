"""Newmark–Newton integration of the coupled vehicle–beam equations (SPEC sections 1-6).

Scope: the four load models of the paper's cases on the three beam models. Every problem
is written as ``M(t) Ẍ + C(t) Ẋ + K(t) X + N(q, q̇) = F(t)`` with ``X = (q, vehicle DOFs)``
and ``N`` the beam's cubic force (:class:`vbi.galerkin.GalerkinSystem`); the matrices
come from the generated Galerkin arrays and (half-car) the generated coupling blocks, and
are evaluated for a block of time steps at once, because the speed is constant and the
contact positions are known in advance. Newmark's average acceleration
(``γ = 1/2, β = 1/4``) with Newton–Raphson on the consistent tangent; a linear problem
takes one solve per step.

Limits: constant speed; the load moves in +x; wheels off the beam run on a rigid road.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from .errors import VbiInputError
from .galerkin import BeamConstants, GalerkinSystem, coupled_halfcar_matrices, galerkin_system
from .options import SolverOptions
from .params import (
    G,
    MovingForceCase,
    MovingMassCase,
    MovingOscillatorCase,
    Parameters,
    Table2Case,
)
from .road import RoadProfile

GAMMA, BETA = 0.5, 0.25  #: Newmark average acceleration (SPEC section 5)
_CHUNK = 256  #: time steps whose matrices are evaluated together


class ConvergenceError(VbiInputError):
    """Newton–Raphson did not converge within the iteration cap at some time step."""


# ============================================================================ problems
@dataclass(eq=False)
class Problem:
    """A crossing, ready to integrate: matrices as functions of time.

    Subclasses define :meth:`matrices` (for an array of times) and the vehicle outputs.
    ``beam`` is the Galerkin system; the state is ``X = (q_1..q_n, extra DOFs)``.
    """

    beam: GalerkinSystem
    V: float
    t0: float
    t_end: float
    dof_names: tuple[str, ...] = ()
    unilateral: bool = False

    @property
    def n(self) -> int:
        return self.beam.n_modes

    @property
    def size(self) -> int:
        return self.n + len(self.dof_names)

    def matrices(self, t: np.ndarray, scale=None):
        """``(M, C, K, F)`` at the times ``t`` (arrays with a leading time axis)."""
        raise NotImplementedError

    def initial_state(self, ics: str) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(self.size), np.zeros(self.size)

    def contact_positions(self, t: np.ndarray) -> np.ndarray:
        """Positions of the contact points, shape (len(t), n_contacts), m."""
        return (self.V * np.asarray(t))[:, None]

    def on_beam(self, x: np.ndarray) -> np.ndarray:
        return ((x >= 0.0) & (x <= self.beam.beam.L)).astype(float)

    def _modes(self, t):
        """φ, φ', φ'' at the (first) contact, zero while it is off the beam; (T, n) each."""
        x = self.contact_positions(t)[:, 0]
        on = self.on_beam(x)[:, None]
        return on * self.beam.phi(x), on * self.beam.dphi(x), on * self.beam.ddphi(x)

    # tyre forces for unilateral contact (half-car only)
    def contact_forces(self, t, X, Xd, Xdd, scale=None) -> np.ndarray:
        raise NotImplementedError


def _outer(a, b):
    return a[..., :, None] * b[..., None, :]


@dataclass(eq=False)
class MovingForceProblem(Problem):
    """A constant downward force ``F`` at ``x = V t`` (Frýba's problem)."""

    F: float = 0.0

    def matrices(self, t, scale=None):
        x = self.contact_positions(t)[:, 0]
        phi = self.on_beam(x)[:, None] * self.beam.phi(x)
        T, n = len(t), self.n
        M = np.broadcast_to(self.beam.mass, (T, n, n))
        C = np.broadcast_to(self.beam.damping, (T, n, n))
        K = np.broadcast_to(self.beam.stiffness, (T, n, n))
        return M, C, K, -self.F * phi

    def contact_forces(self, t, X, Xd, Xdd, scale=None):
        return np.full((len(t), 1), self.F)


@dataclass(eq=False)
class MovingMassProblem(Problem):
    """A mass crossing the beam, eq. (36): the force on the beam is ``m (g + d²w/dt²)`` at
    ``x = V t`` with ``d²w/dt² = w_tt + 2V w_xt + V² w_xx`` (the convective terms can be
    switched off to show what they do). Equations per unit ``ρA`` (``ρA = 1``)."""

    mass: float = 0.0  # m / ρA, m
    convective: bool = True
    inertia: bool = True  #: False: the mass's weight only, i.e. a moving force m g

    def matrices(self, t, scale=None):
        phi, dphi, ddphi = self._modes(t)
        m, V = self.mass, self.V
        M = self.beam.mass + (m if self.inertia else 0.0) * _outer(phi, phi)
        C = np.broadcast_to(self.beam.damping, M.shape).copy()
        K = np.broadcast_to(self.beam.stiffness, M.shape).copy()
        if self.convective and self.inertia:
            C += 2.0 * m * V * _outer(phi, dphi)
            K += m * V**2 * _outer(phi, ddphi)
        return M, C, K, -m * G * phi

    def contact_forces(self, t, X, Xd, Xdd, scale=None):
        """``m (g + d²w/dt²)`` under the mass (per unit ρA, m²/s²)."""
        phi, dphi, ddphi = self._modes(t)
        if not self.inertia:
            return np.full((len(t), 1), self.mass * G)
        acc = np.einsum("ti,ti->t", phi, Xdd)
        if self.convective:
            acc += 2 * self.V * np.einsum("ti,ti->t", dphi, Xd)
            acc += self.V**2 * np.einsum("ti,ti->t", ddphi, X)
        return (self.mass * (G + acc))[:, None]


@dataclass(eq=False)
class MovingOscillatorProblem(Problem):
    """Example 2, eqs. (37)-(43): unsprung ``m1`` riding on the beam (``z1 = w(Vt, t)``),
    sprung ``m2`` on spring ``k`` and damper ``c``; extra DOF ``z2`` (positive up, from the
    unstretched spring). Force on the beam ``m1 (g + z̈1) − k(z2 − z1) − c(ż2 − ż1)``."""

    m1: float = 0.0
    m2: float = 1.0
    k: float = 1.0
    c: float = 0.0

    def matrices(self, t, scale=None):
        phi, dphi, ddphi = self._modes(t)
        n, T = self.n, len(t)
        m1, m2, k, c, V = self.m1, self.m2, self.k, self.c, self.V
        M = np.zeros((T, n + 1, n + 1))
        C = np.zeros_like(M)
        K = np.zeros_like(M)
        F = np.zeros((T, n + 1))
        M[:, :n, :n] = self.beam.mass + m1 * _outer(phi, phi)
        C[:, :n, :n] = self.beam.damping + 2 * m1 * V * _outer(phi, dphi) + c * _outer(phi, phi)
        K[:, :n, :n] = (self.beam.stiffness + m1 * V**2 * _outer(phi, ddphi)
                        + k * _outer(phi, phi) + c * V * _outer(phi, dphi))
        C[:, :n, n] = -c * phi
        K[:, :n, n] = -k * phi
        F[:, :n] = -m1 * G * phi
        M[:, n, n] = m2
        C[:, n, n] = c
        K[:, n, n] = k
        C[:, n, :n] = -c * phi
        K[:, n, :n] = -(k * phi + c * V * dphi)
        F[:, n] = -m2 * G
        return M, C, K, F

    def initial_state(self, ics):
        X, Xd = super().initial_state(ics)
        if ics == "static":
            X[self.n] = -self.m2 * G / self.k  # the spring carries the sprung weight
        return X, Xd

    def contact_forces(self, t, X, Xd, Xdd, scale=None):
        phi, dphi, ddphi = self._modes(t)
        q, qd, qdd = X[:, :self.n], Xd[:, :self.n], Xdd[:, :self.n]
        z1 = np.einsum("ti,ti->t", phi, q)
        z1d = np.einsum("ti,ti->t", phi, qd) + self.V * np.einsum("ti,ti->t", dphi, q)
        z1dd = (np.einsum("ti,ti->t", phi, qdd) + 2 * self.V * np.einsum("ti,ti->t", dphi, qd)
                + self.V**2 * np.einsum("ti,ti->t", ddphi, q))
        z2, z2d = X[:, self.n], Xd[:, self.n]
        R = self.m1 * (G + z1dd) - self.k * (z2 - z1) - self.c * (z2d - z1d)
        return R[:, None]


@dataclass(eq=False)
class HalfCarProblem(Problem):
    """Table 2: the 4-DOF half-car of SPEC section 3; rear tyre at ``V t − ℓ``, front at
    ``V t``; a seeded road under both (approach included)."""

    car: object = None
    road: RoadProfile | None = None
    dt: float = 1e-3  #: the step of the grid the road is evaluated on (set by newmark)
    _road_cache: dict = field(default_factory=dict, init=False, repr=False)

    @property
    def wheelbase(self) -> float:
        return self.car.wheelbase

    def contact_positions(self, t):
        x2 = self.V * np.asarray(t)
        return np.stack([x2 - self.wheelbase, x2], axis=-1)

    def road_under_tyres(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Road height and slope under (rear, front), each (len(t), 2); exact on the
        integration grid (chirp z-transform), direct sum elsewhere."""
        t = np.asarray(t, dtype=float)
        if self.road is None or self.road.Sn0 == 0.0:
            zero = np.zeros((len(t), 2))
            return zero, zero
        x = self.contact_positions(t)
        return self.road.height_and_slope(x)

    def _grid_road(self, steps: int):
        key = (self.V, self.t0, self.dt, steps, id(self.road))
        if key not in self._road_cache:
            x0 = self.V * self.t0 + np.array([-self.wheelbase, 0.0])  # rear, front
            r, s = self.road.on_grid(x0, self.V * self.dt, steps + 1)
            self._road_cache[key] = (r.T, s.T)
        return self._road_cache[key]

    def road_at_steps(self, index: np.ndarray, steps: int):
        if self.road is None or self.road.Sn0 == 0.0:
            zero = np.zeros((len(index), 2))
            return zero, zero
        r, s = self._grid_road(steps)
        return r[index], s[index]

    def matrices(self, t, scale=None, road=None):
        x = self.contact_positions(t)
        r, s = road if road is not None else self.road_under_tyres(t)
        scale = (1.0, 1.0) if scale is None else (scale[..., 0], scale[..., 1])
        cm = coupled_halfcar_matrices(self.beam, self.car, self.V, (x[:, 0], x[:, 1]),
                                      (r[:, 0], r[:, 1]), (s[:, 0], s[:, 1]), scale)
        return cm.M, cm.C, cm.K, cm.F

    def tyre_kinematics(self, t, X, Xd=None, road=None):
        """Tyre compression ``δ = w(x_a) + r(x_a) − u_axle`` (m, positive: in contact) and,
        given ``Xd``, its rate ``δ̇ = ẇ + V w_x + V r' − u̇_axle``; each (len(t), 2)."""
        x = self.contact_positions(t)
        r, s = road if road is not None else self.road_under_tyres(t)
        n, V = self.n, self.V
        delta = np.zeros((len(t), 2))
        rate = np.zeros((len(t), 2)) if Xd is not None else None
        for a, dof in enumerate((n + 2, n + 3)):
            on = self.on_beam(x[:, a])[:, None]
            phi = on * self.beam.phi(x[:, a])
            delta[:, a] = np.einsum("ti,ti->t", phi, X[:, :n]) + r[:, a] - X[:, dof]
            if Xd is not None:
                dphi = on * self.beam.dphi(x[:, a])
                rate[:, a] = (np.einsum("ti,ti->t", phi, Xd[:, :n])
                              + V * np.einsum("ti,ti->t", dphi, X[:, :n]) + V * s[:, a]
                              - Xd[:, dof])
        return delta, rate

    def contact_forces(self, t, X, Xd, Xdd, scale=None, road=None):
        """Tyre forces (rear, front), N, up on the axle = down on the beam."""
        delta, rate = self.tyre_kinematics(t, X, Xd, road)
        car = self.car
        out = np.array([car.k2, car.k4]) * delta + np.array([car.c2, car.c4]) * rate
        return out * scale if scale is not None else out

    def tyre_compression(self, t, X, road=None) -> np.ndarray:
        """``δ`` of (rear, front), m (see :meth:`tyre_kinematics`)."""
        return self.tyre_kinematics(t, X, road=road)[0]

    def initial_state(self, ics):
        X, Xd = super().initial_state(ics)
        if ics == "static":
            # static equilibrium at t0 (V = 0: no convective terms), road heights included
            t = np.array([self.t0])
            x = self.contact_positions(t)
            r, _ = self.road_under_tyres(t)
            cm = coupled_halfcar_matrices(self.beam, self.car, 0.0, (x[:, 0], x[:, 1]),
                                          (r[:, 0], r[:, 1]))
            X = np.linalg.solve(cm.K[0], cm.F[0])
            if self.beam.K3.any():
                X = _static_newton(self.beam, cm.K[0], cm.F[0], X)
        return X, Xd


def _static_newton(beam: GalerkinSystem, K, F, X, tol=1e-12, max_iter=50):
    n = beam.n_modes
    for _ in range(max_iter):
        q = X[:n]
        R = K @ X - F
        R[:n] += beam.cubic_force(q, np.zeros(n))
        J = K.copy()
        J[:n, :n] += beam.cubic_jacobians(q, np.zeros(n))[0]
        dX = np.linalg.solve(J, -R)
        X = X + dX
        if np.max(np.abs(dX)) <= tol * max(np.max(np.abs(X)), 1e-300):
            return X
    raise ConvergenceError(f"the nonlinear static initial state did not converge: residual "
                           f"{np.max(np.abs(R)):.3g} after {max_iter} Newton iterations")


def _static_newton_batch(beam: GalerkinSystem, F, q, tol=1e-12, max_iter=50):
    """Solve ``K q + Σ K_ijkl q_j q_k q_l = F`` for many load vectors ``F`` (T, n) at once
    (Newton from the linear solution ``q``)."""
    K = beam.stiffness
    for _ in range(max_iter):
        T2 = np.einsum("ijkl,tk,tl->tij", beam.K3, q, q)
        R = q @ K.T + np.einsum("tij,tj->ti", T2, q) - F
        dq = np.linalg.solve(K + 3.0 * T2, -R[..., None])[..., 0]
        q = q + dq
        if np.max(np.abs(dq)) <= tol * max(np.max(np.abs(q)), 1e-300):
            return q
    worst = int(np.argmax(np.max(np.abs(R), axis=1)))
    raise ConvergenceError(f"the nonlinear static crossing did not converge: residual "
                           f"{np.max(np.abs(R)):.3g} at load position {worst} after "
                           f"{max_iter} Newton iterations")


# ========================================================================= results
@dataclass(eq=False)
class Result:
    """The history of one crossing.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times, s (``t = 0``: front load at ``x = 0``).
    X, Xd, Xdd : ndarray, shape (T, n + m)
        State, its rate and acceleration; the first ``n`` columns are the modal
        coordinates ``q`` (sqrt(kg) m), the rest the vehicle DOFs ``dof_names``.
    contact_force : ndarray, shape (T, n_contacts)
        Force of each load point, N (downward positive): on the beam while on it, on the
        rigid road off it; per unit ρA (m²/s²) for the moving mass.
    newton_iterations : ndarray, shape (T - 1,)
        Newton iterations (linear solves) at each step.
    """

    case: Parameters
    options: SolverOptions
    problem: Problem
    t: np.ndarray
    X: np.ndarray
    Xd: np.ndarray
    Xdd: np.ndarray
    contact_force: np.ndarray
    newton_iterations: np.ndarray
    wall_s: float
    static: dict | None = None
    contact_active: np.ndarray | None = None  #: (T, 2) tyre in contact (unilateral only)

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
        """Deflection ``w(x, t)`` (m, positive up), shape (T,) + shape(x)."""
        return self._field(self.X, x)

    def w_t(self, x) -> np.ndarray:
        """Velocity ``w_t(x, t)``, m/s."""
        return self._field(self.Xd, x)

    def w_tt(self, x) -> np.ndarray:
        """Acceleration ``w_tt(x, t)``, m/s²."""
        return self._field(self.Xdd, x)

    def _field(self, A, x):
        x = np.asarray(x, dtype=float)
        return np.einsum("ti,...i->t...", A[:, :self.n], self.beam.phi(x))

    @property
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

    def contact_deflection(self, contact: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """``w(x_c(t), t)`` under a contact (default: the front one) and whether it is on
        the beam at each time."""
        x = self.problem.contact_positions(self.t)[:, contact]
        on = self.problem.on_beam(x)
        phi = on[:, None] * self.beam.phi(np.clip(x, 0, self.beam.beam.L))
        return np.einsum("ti,ti->t", phi, self.q), on.astype(bool)

    @property
    def crossing_complete(self) -> bool:
        """Whether every load point has left the beam by the end of the run."""
        L = self.beam.beam.L
        return bool(np.all(self.problem.contact_positions(self.t[-1:])[0] >= L * (1 - 1e-9)))

    @property
    def impact_factor(self) -> float | None:
        """``IP = (R_d − R_s)/R_s`` (eq. 45), from the midspan deflection; ``None`` when
        the run ends before the load has left the beam (the maximum may still be ahead)."""
        if not self.static or not self.crossing_complete:
            return None
        Rd = float(np.max(np.abs(self.midspan)))
        return (Rd - self.static["peak"]) / self.static["peak"]

    def dd(self, x) -> np.ndarray:
        """Response factor ``D_d = −w / D_st`` (positive down, eq. 44), oscillator case."""
        if not isinstance(self.case, MovingOscillatorCase):
            raise VbiInputError("D_d is defined for the moving-oscillator case")
        return -self.w(x) / self.case.D_st

    def summary(self) -> dict:
        """The numbers of ``vbi simulate --json`` (SI units; signs as SPEC section 1)."""
        mid = self.midspan
        i_peak = int(np.argmax(np.abs(mid)))
        acc = self.w_tt(self.beam.beam.L / 2)
        out = {
            "case": self.case.case_name,
            "model": self.options.model,
            "ics": self.options.ics,
            "w_mid_min": float(mid.min()),
            "w_mid_max": float(mid.max()),
            "w_mid_peak": float(abs(mid[i_peak])),
            "t_w_mid_peak": float(self.t[i_peak]),
            "a_mid_peak": float(np.max(np.abs(acc))),
        }
        wc, on = self.contact_deflection()
        if on.any():
            j = int(np.argmax(np.where(on, np.abs(wc), -1.0)))
            out["w_contact_peak"] = float(abs(wc[j]))
            out["t_w_contact_peak"] = float(self.t[j])
        else:
            out["w_contact_peak"] = out["t_w_contact_peak"] = None
        if "u1" in self.problem.dof_names:
            out["body_disp_min"] = float(self.vehicle("u1").min())
            out["body_acc_peak"] = float(np.max(np.abs(self.vehicle("u1", 2))))
        out["crossing_complete"] = self.crossing_complete
        if self.static:
            out["static_peak"] = self.static["peak"]
            out["impact_factor"] = self.impact_factor
        if isinstance(self.case, MovingOscillatorCase):
            dd_c = -wc / self.case.D_st
            out["dd_contact_peak"] = float(np.max(np.where(on, dd_c, -np.inf)))
            out["dd_mid_peak"] = float(np.max(self.dd(self.beam.beam.L / 2)))
        forces = self.contact_force
        out["contact_force_min"] = (None if isinstance(self.case, MovingMassCase)
                                    else float(forces.min()) + 0.0)
        if self.contact_active is not None:  # unilateral: a wheel in the air
            lost = np.nonzero((self.contact_active == 0).any(axis=1))[0]
        else:  # bilateral: a tyre that would have to pull
            lost = np.nonzero((forces < 0).any(axis=1))[0]
        out["contact_lost"] = bool(lost.size)
        out["t_contact_lost"] = float(self.t[lost[0]]) if lost.size else None
        out.update({
            "n_modes": self.n,
            "dt": self.dt,
            "steps": int(len(self.t) - 1),
            "newton_iter_max": int(self.newton_iterations.max(initial=0)),
            "newton_iter_mean": float(self.newton_iterations.mean()) if
            self.newton_iterations.size else 0.0,
            "wall_s": self.wall_s,
        })
        return out

    def to_csv(self, path) -> None:
        """Write the time histories (midspan w, w_t, w_tt; vehicle DOFs; contact forces)."""
        L = self.beam.beam.L
        cols = {"t_s": self.t, "w_mid_m": self.midspan, "w_t_mid_m_s": self.w_t(L / 2),
                "w_tt_mid_m_s2": self.w_tt(L / 2)}
        for name in self.problem.dof_names:
            unit = "rad" if name == "theta" else "m"
            cols[f"{name}_{unit}"] = self.vehicle(name)
            cols[f"{name}_dot_{unit}_s"] = self.vehicle(name, 1)
            cols[f"{name}_ddot_{unit}_s2"] = self.vehicle(name, 2)
        for a in range(self.contact_force.shape[1]):
            cols[f"contact_force_{a + 1}_N"] = self.contact_force[:, a]
        road = getattr(self.problem, "road", None)
        road = f"S(n0) {road.Sn0:g} m^3, seed {road.seed}" if road is not None else "smooth"
        header = (f"# vbi {self.case.case_name}, model {self.options.model}, ics "
                  f"{self.options.ics}, n_modes {self.n}, dt {self.dt:g} s, road {road}\n")
        data = np.column_stack(list(cols.values()))
        with open(path, "w") as fh:
            fh.write(header)
            np.savetxt(fh, data, delimiter=",", header=",".join(cols), comments="",
                       fmt="%.10g")


# ======================================================================= integrator
def newmark(problem: Problem, dt: float, options: SolverOptions, engine: str = "compiled"):
    """Integrate ``problem`` from ``t0`` to ``t_end`` with time step ``dt``.

    ``engine="compiled"`` runs the step loop in :mod:`vbi._fast` (numba);
    ``engine="numpy"`` runs :func:`_step`, the reference implementation, step by step
    (always used for unilateral contact, whose active set is decided in Python).

    Returns ``(t, X, Xd, Xdd, newton_iterations, scale)`` where ``scale`` (T, 2) holds
    the tyre contact flags of a unilateral half-car (else ``None``).
    """
    steps = int(round((problem.t_end - problem.t0) / dt))
    if steps < 1:
        raise VbiInputError(f"t_end - t0 = {problem.t_end - problem.t0:g} s is shorter than "
                            f"one time step dt = {dt:g} s")
    t = problem.t0 + dt * np.arange(steps + 1)
    N, n = problem.size, problem.n
    beam = problem.beam
    if isinstance(problem, HalfCarProblem):
        problem.dt = dt  # the road is evaluated on this grid
    nonlinear = not beam.is_linear
    X = np.zeros((steps + 1, N))
    Xd = np.zeros_like(X)
    Xdd = np.zeros_like(X)
    iters = np.zeros(steps, dtype=int)
    half_car = isinstance(problem, HalfCarProblem)
    unilateral = problem.unilateral and half_car
    flags = np.ones((steps + 1, 2)) if unilateral else None

    bdt2, gdt = BETA * dt * dt, GAMMA * dt

    def mats(index, scale=None):
        """(J_lin, C, K, F, M) for the steps ``index``."""
        tt = t[index]
        if half_car:
            road = problem.road_at_steps(index, steps)
            M, C, K, F = problem.matrices(tt, scale, road=road)
        else:
            M, C, K, F = problem.matrices(tt)
        return M + gdt * C + bdt2 * K, C, K, F, M

    x0, v0 = problem.initial_state(options.ics)
    if unilateral:  # a tyre already in tension at t0 (e.g. zero ICs on a rough road) is off
        X[0], Xd[0] = x0, v0
        flags[0] = _contact_flags(problem, t, 0, steps, X, Xd, np.ones(2))
    _, C0, K0, F0, M0 = (a[0] for a in mats(np.array([0]), None if flags is None
                                           else flags[0][None, :]))
    rhs = F0 - C0 @ v0 - K0 @ x0
    if nonlinear:
        rhs[:n] -= beam.cubic_force(x0[:n], v0[:n])
    X[0], Xd[0], Xdd[0] = x0, v0, np.linalg.solve(M0, rhs)

    tol, max_iter = options.newton_tol, options.newton_max_iter
    if engine == "compiled" and not unilateral:
        from ._fast import run_block

        K3, C3 = np.ascontiguousarray(beam.K3), np.ascontiguousarray(beam.C3)
        for start in range(1, steps + 1, _CHUNK):
            index = np.arange(start, min(start + _CHUNK, steps + 1))
            J, C, K, F, _ = (np.ascontiguousarray(a, dtype=float) for a in mats(index))
            k, res = run_block(J, C, K, F, K3, C3, n, nonlinear, X, Xd, Xdd, iters, start,
                               dt, tol, max_iter)
            if k >= 0:
                raise _not_converged(k, t[k], res, tol, max_iter)
        return t, X, Xd, Xdd, iters, flags
    chunk = None
    for s in range(steps):
        k = s + 1
        if chunk is None or k >= chunk[0] + len(chunk[1][0]):
            index = np.arange(k, min(k + _CHUNK, steps + 1))
            chunk = (k, mats(index))
        c = k - chunk[0]
        J, C, K, F, _ = (a[c] for a in chunk[1])
        if unilateral and not np.all(flags[s] == 1.0):
            J, C, K, F, _ = (a[0] for a in mats(np.array([k]), flags[s][None, :]))
        flags_k = flags[s].copy() if unilateral else None
        tried = []
        while True:
            X[k], Xd[k], Xdd[k], iters[s] = _step(
                J, C, K, F, beam, n, nonlinear, X[s], Xd[s], Xdd[s], dt, tol, max_iter, k,
                t[k])
            if not unilateral:
                break
            tried.append(flags_k)
            new = _contact_flags(problem, t, k, steps, X, Xd, flags_k)
            if np.array_equal(new, flags_k):
                break
            if any(np.array_equal(new, f) for f in tried):
                # the active set cycles within the step (a tyre touching the road while its
                # damper would pull): such a tyre carries no force, F = max(0, .) = 0
                flags_k = np.minimum.reduce([*tried, new])
                J, C, K, F, _ = (a[0] for a in mats(np.array([k]), flags_k[None, :]))
                X[k], Xd[k], Xdd[k], iters[s] = _step(
                    J, C, K, F, beam, n, nonlinear, X[s], Xd[s], Xdd[s], dt, tol, max_iter,
                    k, t[k])
                break
            flags_k = new
            J, C, K, F, _ = (a[0] for a in mats(np.array([k]), flags_k[None, :]))
        if unilateral:
            flags[k] = flags_k  # the state stored at k was computed with these flags
    return t, X, Xd, Xdd, iters, flags


def _not_converged(k, tk, res, tol, max_iter) -> ConvergenceError:
    return ConvergenceError(
        f"Newton-Raphson did not converge at time step {k} (t = {tk:.6g} s): relative "
        f"residual {res:.3g} > tolerance {tol:g} after {max_iter} iterations; reduce the "
        f"time step (--dt) or the load")


def _contact_flags(problem, t, k, steps, X, Xd, flags):
    """Active set of a unilateral tyre at step ``k``: the tyre carries its spring-damper
    force ``k δ + c δ̇`` while it touches the road (compression ``δ = w + r − u > 0``) and
    that force pushes; otherwise it carries nothing, ``F = max(0, ·)``."""
    road = problem.road_at_steps(np.array([k]), steps)
    force = problem.contact_forces(t[k:k + 1], X[k:k + 1], Xd[k:k + 1], None, road=road)[0]
    compression = problem.tyre_compression(t[k:k + 1], X[k:k + 1], road=road)[0]
    return ((force > 0.0) & (compression > 0.0)).astype(float)


def _step(J_lin, C, K, F, beam, n, nonlinear, x, v, a, dt, tol, max_iter, k, tk):
    """One Newmark step by Newton–Raphson on the new acceleration; returns the new state
    and the number of linear solves.

    ``X = x + dt v + dt² ((1/2 − β) a + β A)``, ``V = v + dt ((1 − γ) a + γ A)``; the
    unknown is ``A`` (no cancellation of large terms at small ``dt``, unlike solving for
    ``X``). With ``J_lin = M + γ dt C + β dt² K`` the residual is
    ``R = J_lin A + (C v_p + K x_p − F) + N(X, V)``. Convergence: the largest residual
    entry relative to the largest force term (``F``, ``C v_p + K x_p``, ``J_lin A``) is at
    most ``tol``.
    """
    bdt2, gdt = BETA * dt * dt, GAMMA * dt
    xp = x + dt * v + (0.5 - BETA) * dt * dt * a
    vp = v + (1.0 - GAMMA) * dt * a
    elastic = C @ vp + K @ xp
    r0 = elastic - F
    if not nonlinear:  # linear: one solve is exact
        A = np.linalg.solve(J_lin, -r0)
        return xp + bdt2 * A, vp + gdt * A, A, 1
    s0 = max(np.abs(F).max(), np.abs(elastic).max())
    A = a  # starting guess: the previous acceleration
    res = np.inf
    for it in range(max_iter + 1):
        X, Vn = xp + bdt2 * A, vp + gdt * A
        Nq, dq, dqd = beam.cubic_terms(X[:n], Vn[:n])
        JA = J_lin @ A
        R = JA + r0
        R[:n] += Nq
        res = np.abs(R).max() / max(s0, np.abs(JA).max(), 1e-300)
        if res <= tol and it > 0:
            return X, Vn, A, it
        if it == max_iter:
            break
        J = J_lin.copy()
        J[:n, :n] += bdt2 * dq + gdt * dqd
        A = A - np.linalg.solve(J, R)
    raise _not_converged(k, tk, res, tol, max_iter)


# ========================================================================= building
#: The beam model of each case when none is asked for (see SolverOptions.model).
DEFAULT_MODEL = {"table2": "local", "moving-force": "local", "moving-mass": "linear",
                 "moving-oscillator": "linear"}


def resolve_options(case: Parameters, options: SolverOptions) -> SolverOptions:
    """Fill in the case's default model and check that the model fits the case."""
    if options.model is None:
        return options.replace(model=DEFAULT_MODEL[case.case_name])
    if options.model != "linear" and isinstance(case, MovingMassCase | MovingOscillatorCase):
        raise VbiInputError(f"the {case.case_name} case is a linear validation case (the "
                            f"paper gives its beam no axial stiffness EA); use --model "
                            f"linear, not '{options.model}'")
    return options


def default_t_end(case: Parameters) -> float:
    """Default duration, s: 3 s for ``table2`` (Fig. 7); the crossing time ``L/V`` for the
    moving loads (Figs. 4 and 6 end when the load leaves the beam)."""
    if isinstance(case, Table2Case):
        return 3.0
    L, V = _span_speed(case)
    return L / V


def default_dt(case: Parameters) -> float:
    """Default time step, s.

    ``table2``: 1 ms. Measured (class B road and smooth, linear and local, V = 15 m/s):
    against dt = 1/6 ms the peaks of midspan deflection, body displacement and impact
    factor change by less than 5e-5 relative, the midspan acceleration peak by 1e-3
    (``tests/test_solver.py`` checks dt against dt/2). The beam's third mode (23 Hz) has 43
    steps per period.
    Moving loads: 1 ms, or the crossing time L/V / 2000 if shorter (the oscillator at the
    paper's speed crosses the reference beam in 0.38 s).
    """
    if isinstance(case, Table2Case):
        return 1e-3
    L, V = _span_speed(case)
    return min(1e-3, L / V / 2000)


def _span_speed(case) -> tuple[float, float]:
    if isinstance(case, Table2Case | MovingForceCase):
        return case.beam.L, case.V
    if isinstance(case, MovingMassCase):
        return case.L, case.V
    if isinstance(case, MovingOscillatorCase):
        return case.L, case.absolute()["V"]
    raise VbiInputError(f"unsupported case {type(case).__name__}")


def reversed_cubic_sign(beam: GalerkinSystem) -> GalerkinSystem:
    """REPRODUCTION AID ONLY: the beam with the sign of its cubic *stiffness* flipped (a
    softening beam, what the paper's figures would need; SPEC section 8, point 1). Not a
    physical model: the derived coefficients come from a positive quartic energy. The
    cubic Kelvin-Voigt damping keeps its sign (flipping it too would inject energy)."""
    K3 = -beam.K3
    K3.setflags(write=False)
    return dataclasses.replace(beam, K3=K3)


def build_problem(case: Parameters, options: SolverOptions, *, approach: float = 0.0,
                  convective: bool = True, inertia: bool = True, t_end: float | None = None,
                  road: RoadProfile | None = None,
                  reverse_cubic_sign: bool = False) -> Problem:
    """The :class:`Problem` of ``case`` under ``options``.

    ``approach`` (m, >= 0): the load starts this far before the beam (run-in on the
    approach road), i.e. the integration starts at ``t0 = −approach/V``.
    ``reverse_cubic_sign``: see :func:`reversed_cubic_sign` (a labelled reproduction aid).
    """
    if approach < 0 or not math.isfinite(approach):
        raise VbiInputError(f"approach = {approach!r} m is not allowed: it must be >= 0")
    options = resolve_options(case, options)
    n, model = options.n_modes, options.model
    L, V = _span_speed(case)
    t0 = -approach / V
    t_end = options.t_end if t_end is None else t_end
    t_end = default_t_end(case) if t_end is None else t_end
    if t_end <= t0:
        raise VbiInputError(f"t_end = {t_end:g} s must be later than the start t0 = {t0:g} s "
                            "(t = 0 is when the front load reaches the beam; an approach "
                            "run-in starts earlier)")
    if options.road not in (None, "none") and not isinstance(case, Table2Case):
        raise VbiInputError(f"--road applies to the table2 case only, not '{case.case_name}'")
    if options.unilateral and not isinstance(case, Table2Case):
        raise VbiInputError("--unilateral applies to the table2 case only")
    common = {"V": V, "t0": t0, "t_end": t_end}
    if reverse_cubic_sign and model == "linear":
        raise VbiInputError("reverse_cubic_sign needs a nonlinear model (local or integrated)")
    if isinstance(case, Table2Case):
        beam = galerkin_system(model, n, case.beam)
        if reverse_cubic_sign:
            beam = reversed_cubic_sign(beam)
        if road is None:
            road = road_for(case, options)
        return HalfCarProblem(beam, **common, dof_names=("u1", "theta", "u2", "u3"),
                              unilateral=options.unilateral, car=case.vehicle, road=road,
                              dt=options.dt or default_dt(case))
    if isinstance(case, MovingForceCase):
        beam = galerkin_system(model, n, case.beam)
        if reverse_cubic_sign:
            beam = reversed_cubic_sign(beam)
        return MovingForceProblem(beam, **common, F=case.F)
    if isinstance(case, MovingMassCase):
        beam = galerkin_system(model, n, BeamConstants(L=case.L, rhoA=1.0,
                                                       EI=case.EI_per_rhoA, c_d=case.Cd))
        return MovingMassProblem(beam, **common, mass=case.mass_ratio * case.L,
                                 convective=convective, inertia=inertia)
    if isinstance(case, MovingOscillatorCase):
        a = case.absolute()
        beam = galerkin_system("linear", n, BeamConstants(L=case.L, rhoA=case.rhoA,
                                                          EI=case.EI, zeta=case.zeta))
        return MovingOscillatorProblem(beam, **common, dof_names=("z2",), m1=a["m1"],
                                       m2=a["m2"], k=a["k"], c=a["c"])
    raise VbiInputError(f"unsupported case {type(case).__name__}")


def road_for(case: Table2Case, options: SolverOptions) -> RoadProfile | None:
    """The road of a table2 run: the case's ``Sn0`` unless ``options.road`` names a class
    or ``"none"`` (smooth); ``None`` for a smooth road."""
    if options.road == "none":
        return None
    if options.road is None:
        return RoadProfile(case.Sn0, options.seed) if case.Sn0 > 0 else None
    return RoadProfile.from_class(options.road, options.seed)


def static_crossing(problem: Problem, t: np.ndarray) -> dict:
    """Quasi-static crossing (SPEC section 6): the static loads moved along the beam;
    nonlinear static solution for the nonlinear models. Returns the midspan deflection
    history and its largest magnitude ``peak`` (``R_s``), m."""
    beam = problem.beam
    n = beam.n_modes
    x = problem.contact_positions(t)
    if isinstance(problem, HalfCarProblem):
        loads = problem.car.static_axle_loads
    elif isinstance(problem, MovingForceProblem):
        loads = (problem.F,)
    elif isinstance(problem, MovingMassProblem):
        loads = (problem.mass * G,)
    elif isinstance(problem, MovingOscillatorProblem):
        loads = ((problem.m1 + problem.m2) * G,)
    else:  # pragma: no cover
        raise VbiInputError("no static reference for this problem")
    F = np.zeros((len(t), n))
    for a, load in enumerate(loads):
        on = problem.on_beam(x[:, a])[:, None]
        F -= load * on * beam.phi(np.clip(x[:, a], 0, beam.beam.L))
    q = np.linalg.solve(beam.stiffness, F.T).T
    if not beam.is_linear:
        q = _static_newton_batch(beam, F, q)
    w_mid = q @ beam.phi(beam.beam.L / 2)
    return {"w_mid": w_mid, "peak": float(np.max(np.abs(w_mid)))}


def simulate(case: Parameters | str, options: SolverOptions | None = None, *,
             approach: float = 0.0, convective: bool = True, inertia: bool = True,
             road_profile: RoadProfile | None = None, static: bool = True,
             reverse_cubic_sign: bool = False, **option_overrides) -> Result:
    """Simulate one crossing.

    Parameters
    ----------
    case : Parameters or str
        A case object (:func:`vbi.load_case`) or a case name.
    options : SolverOptions, optional
        Model, initial conditions, modes, time step, road...; keyword arguments override
        single options (``simulate("table2", model="linear", n_modes=5)``).
    approach : float
        Run-in distance on the approach road before the beam, m (``table2``: the vehicle
        then enters the beam in its own bouncing state).
    convective : bool
        Moving mass only: keep ``2V w_xt + V² w_xx`` in the mass's acceleration.
    inertia : bool
        Moving mass only: ``False`` drops the mass's inertia (a moving force ``m g``).
    road_profile : RoadProfile, optional
        An explicit road (overrides ``options.road``/``seed``), e.g. ``RoadProfile(S_n0)``.
    static : bool
        Also compute the static crossing (for the impact factor).
    reverse_cubic_sign : bool
        REPRODUCTION AID ONLY (SPEC section 8, point 1): flip the sign of the derived cubic
        terms to see what the paper's "softening" curves would need. Never a default.

    Returns
    -------
    Result
    """
    from .cases import load_case

    if isinstance(case, str):
        case = load_case(case)
    options = options or SolverOptions()
    if option_overrides:
        options = options.replace(**option_overrides)
    options = resolve_options(case, options)
    start = _time.perf_counter()
    problem = build_problem(case, options, approach=approach, convective=convective,
                            inertia=inertia, road=road_profile,
                            reverse_cubic_sign=reverse_cubic_sign)
    return run(problem, case, options, static=static, start=start)


def run(problem: Problem, case: Parameters, options: SolverOptions, *, static: bool = True,
        start: float | None = None) -> Result:
    """Integrate a ready :class:`Problem` (e.g. a limit case built by hand on the beam of
    ``case``) and collect the :class:`Result`."""
    start = _time.perf_counter() if start is None else start
    dt = options.dt or default_dt(case)
    t, X, Xd, Xdd, iters, flags = newmark(problem, dt, options)
    if isinstance(problem, HalfCarProblem):
        road_vals = problem.road_at_steps(np.arange(len(t)), len(t) - 1)
        forces = problem.contact_forces(t, X, Xd, Xdd, scale=flags, road=road_vals)
    else:
        forces = problem.contact_forces(t, X, Xd, Xdd)
    result = Result(case, options, problem, t, X, Xd, Xdd, forces, iters, 0.0,
                    contact_active=flags)
    if static:
        result.static = static_crossing(problem, t)
    result.wall_s = _time.perf_counter() - start
    return result
