"""The load models, each as ``M(t) Ẍ + C(t) Ẋ + K(t) X + N(q, q̇) = F(t)``.

:class:`Problem` is the protocol the integrator (:func:`vbi.solve.newmark.newmark`) talks to:
one crossing, the Galerkin beam plus the load. Vehicles on tyres give a tyre map
(:class:`vbi.solve.vehicle_problem.VehiclesProblem`); the validation loads here give their
matrices for an array of times: a moving force (Frýba), a moving mass (Example 1, eq. 36)
and a two-mass oscillator (Example 2, eqs. 37-43). ``X = (q_1..q_n, vehicle DOFs)``; ``N``
is the beam's cubic force. The loads here move at constant speed in +x.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from vbi.model.galerkin import GalerkinSystem
from vbi.model.params import G


class Problem(Protocol):
    """What the integrator (:func:`vbi.solve.newmark.newmark`) and the static crossing read."""

    beam: GalerkinSystem
    t0: float  #: s, start of the run
    t_end: float  #: s, its end
    dt: float  #: s, its time step (the last step is shortened to end at t_end)
    unilateral: bool  #: tyres cannot pull (problems with a tyre map only)
    tyre_map: object  #: a :class:`vbi.solve.coupling.TyreMap`, or ``None``: matrices given

    @property
    def n(self) -> int: ...  #: modes
    @property
    def size(self) -> int: ...  #: unknowns, modes first
    @property
    def blocks(self) -> tuple[int, ...]: ...  #: where each vehicle's DOFs start, then size
    @property
    def static_loads(self) -> tuple[float, ...]: ...

    def initial_state(self, ics: str) -> tuple[np.ndarray, np.ndarray]: ...
    def matrices(self, t: np.ndarray): ...  #: (M, C, K, F) at the times t (no tyre map)
    def grid_inputs(self, t: np.ndarray, dt: float, index): ...  #: tyre map: TyreInputs
    def contact_positions(self, t: np.ndarray) -> np.ndarray: ...
    def on_beam(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(eq=False)
class LoadProblem:
    """A crossing with its matrices as functions of time (the common part of every
    problem); subclasses define :meth:`matrices` and the vehicle outputs."""

    beam: GalerkinSystem
    V: float  #: m/s, the load's speed
    t0: float  #: s, start of the run (t = 0: the front load reaches the beam)
    t_end: float  #: s, its end
    dof_names: tuple[str, ...] = ()
    unilateral: bool = False
    #: s, its time step; ``None`` for a problem only asked for matrices or its static crossing
    dt: float | None = None

    @property
    def n(self) -> int:
        return self.beam.n_modes

    @property
    def size(self) -> int:
        return self.n + len(self.dof_names)

    tyre_map = None  #: no tyres: the matrices of each step are given by :meth:`matrices`
    road = None  #: no road and no library vehicles (a VehiclesProblem has them)
    vehicles = ()
    own_vehicle = False  #: the case's own vehicle (the paper's half-car), not a library run

    @property
    def front_contact(self) -> int:
        """The contact whose deflection the summary reports: the last load point."""
        return len(self.static_loads) - 1

    def travel_positions(self, t: np.ndarray) -> np.ndarray:
        """Distance of every load point from where it entered the beam, m."""
        return self.contact_positions(t)

    @property
    def dof_units(self) -> tuple[str, ...]:
        """The unit of each vehicle DOF (the loads here have displacements only)."""
        return ("m",) * len(self.dof_names)

    @property
    def blocks(self) -> tuple[int, ...]:
        """The extra DOFs form one block coupled to the beam (:mod:`vbi.solve.backends`)."""
        return (self.n, self.size) if self.size > self.n else (self.n,)

    def matrices(self, t: np.ndarray):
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

    def contact_forces(self, t, X, Xd, Xdd) -> np.ndarray:
        raise NotImplementedError

    @property
    def static_loads(self) -> tuple[float, ...]:
        """The static load of each contact point, downward positive (N; per unit ρA for
        the moving mass): what the quasi-static crossing of :mod:`vbi.solve.static` moves."""
        raise NotImplementedError


def _outer(a, b):
    return a[..., :, None] * b[..., None, :]


@dataclass(eq=False)
class MovingForceProblem(LoadProblem):
    """A constant downward force ``F`` at ``x = V t`` (Frýba's problem); or several,
    ``forces[k]`` at ``x = V t − offsets[k]`` (a train of axle loads)."""

    F: float = 0.0
    forces: tuple = ()  #: N, downward; empty: the one force F
    offsets: tuple = ()  #: m behind the first force, one per force

    def _loads(self):
        forces = tuple(self.forces) or (self.F,)
        offsets = tuple(self.offsets) or (0.0,) * len(forces)
        return np.asarray(forces, dtype=float), np.asarray(offsets, dtype=float)

    def contact_positions(self, t):
        return self.V * np.asarray(t, dtype=float)[:, None] - self._loads()[1]

    def matrices(self, t):
        forces, _ = self._loads()
        x = self.contact_positions(t)
        phi = self.on_beam(x)[..., None] * self.beam.phi(x)  # (T, loads, n)
        T, n = len(t), self.n
        M, C, K = (np.broadcast_to(a, (T, n, n))
                   for a in (self.beam.mass, self.beam.damping, self.beam.stiffness))
        return M, C, K, -np.einsum("k,tki->ti", forces, phi)

    def contact_forces(self, t, X, Xd, Xdd):
        return np.tile(self._loads()[0], (len(t), 1))

    @property
    def static_loads(self):
        return tuple(self._loads()[0])


@dataclass(eq=False)
class MovingMassProblem(LoadProblem):
    """A mass crossing the beam, eq. (36): the force on the beam is ``m (g + d²w/dt²)`` at
    ``x = V t`` with ``d²w/dt² = w_tt + 2V w_xt + V² w_xx`` (the convective terms can be
    switched off to show what they do). Equations per unit ``ρA`` (``ρA = 1``)."""

    mass: float = 0.0  # m / ρA, m
    convective: bool = True
    inertia: bool = True  #: False: the mass's weight only, i.e. a moving force m g

    def matrices(self, t):
        phi, dphi, ddphi = self._modes(t)
        m, V = self.mass, self.V
        M = self.beam.mass + (m if self.inertia else 0.0) * _outer(phi, phi)
        C = np.broadcast_to(self.beam.damping, M.shape).copy()
        K = np.broadcast_to(self.beam.stiffness, M.shape).copy()
        if self.convective and self.inertia:
            C += 2.0 * m * V * _outer(phi, dphi)
            K += m * V**2 * _outer(phi, ddphi)
        return M, C, K, -m * G * phi

    def contact_forces(self, t, X, Xd, Xdd):
        """``m (g + d²w/dt²)`` under the mass (per unit ρA, m²/s²)."""
        phi, dphi, ddphi = self._modes(t)
        if not self.inertia:
            return np.full((len(t), 1), self.mass * G)
        acc = np.einsum("ti,ti->t", phi, Xdd)
        if self.convective:
            acc += 2 * self.V * np.einsum("ti,ti->t", dphi, Xd)
            acc += self.V**2 * np.einsum("ti,ti->t", ddphi, X)
        return (self.mass * (G + acc))[:, None]

    @property
    def static_loads(self):
        return (self.mass * G,)


@dataclass(eq=False)
class MovingOscillatorProblem(LoadProblem):
    """Example 2, eqs. (37)-(43): unsprung ``m1`` riding on the beam (``z1 = w(Vt, t)``),
    sprung ``m2`` on spring ``k`` and damper ``c``; extra DOF ``z2`` (positive up, from the
    unstretched spring). Force on the beam ``m1 (g + z̈1) − k(z2 − z1) − c(ż2 − ż1)``."""

    m1: float = 0.0
    m2: float = 1.0
    k: float = 1.0
    c: float = 0.0

    def matrices(self, t):
        phi, dphi, ddphi = self._modes(t)
        n, T = self.n, len(t)
        m1, m2, k, c, V = self.m1, self.m2, self.k, self.c, self.V
        M, C, K = (np.zeros((T, n + 1, n + 1)) for _ in range(3))
        F = np.zeros((T, n + 1))
        M[:, :n, :n] = self.beam.mass + m1 * _outer(phi, phi)
        C[:, :n, :n] = self.beam.damping + 2 * m1 * V * _outer(phi, dphi) + c * _outer(phi, phi)
        K[:, :n, :n] = (self.beam.stiffness + m1 * V**2 * _outer(phi, ddphi)
                        + k * _outer(phi, phi) + c * V * _outer(phi, dphi))
        C[:, :n, n], K[:, :n, n], F[:, :n] = -c * phi, -k * phi, -m1 * G * phi
        M[:, n, n], C[:, n, n], K[:, n, n], F[:, n] = m2, c, k, -m2 * G
        C[:, n, :n], K[:, n, :n] = -c * phi, -(k * phi + c * V * dphi)
        return M, C, K, F

    def initial_state(self, ics):
        X, Xd = super().initial_state(ics)
        if ics == "static":
            X[self.n] = -self.m2 * G / self.k  # the spring carries the sprung weight
        return X, Xd

    def contact_forces(self, t, X, Xd, Xdd):
        phi, dphi, ddphi = self._modes(t)
        q, qd, qdd = X[:, :self.n], Xd[:, :self.n], Xdd[:, :self.n]
        z1 = np.einsum("ti,ti->t", phi, q)
        z1d = np.einsum("ti,ti->t", phi, qd) + self.V * np.einsum("ti,ti->t", dphi, q)
        z1dd = (np.einsum("ti,ti->t", phi, qdd) + 2 * self.V * np.einsum("ti,ti->t", dphi, qd)
                + self.V**2 * np.einsum("ti,ti->t", ddphi, q))
        z2, z2d = X[:, self.n], Xd[:, self.n]
        R = self.m1 * (G + z1dd) - self.k * (z2 - z1) - self.c * (z2d - z1d)
        return R[:, None]

    @property
    def static_loads(self):
        return ((self.m1 + self.m2) * G,)
