"""Static solutions: the reference ``R_s`` of the impact factor, and static equilibria.

The quasi-static crossing (SPEC section 6; the paper's eq. 45 divides by its peak) moves
each load point's static load along the beam and solves ``K q + N(q) = F`` position by
position, nonlinear for the nonlinear beam models. The Newton solvers here also give the
static initial state of a vehicle standing on the beam (``ics="static"``).
Inputs: a :class:`vbi.problems.Problem` (its ``static_loads``), or the Galerkin arrays.
Limits: Newton from the linear solution; it fails (``ConvergenceError``) near buckling.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .errors import ConvergenceError
from .galerkin import GalerkinSystem

if TYPE_CHECKING:  # problems.py imports this module (the static initial state)
    from .problems import Problem


def static_newton(beam: GalerkinSystem, K, F, X, tol=1e-12, max_iter=50):
    """Solve ``K X + N(q) = F`` for one coupled state ``X = (q, vehicle DOFs)`` (``K``:
    the coupled stiffness at rest; ``N`` the beam's cubic force), Newton from ``X``."""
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


def static_newton_batch(beam: GalerkinSystem, F, q, tol=1e-12, max_iter=50):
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


def static_crossing(problem: Problem, t: np.ndarray) -> dict:
    """Quasi-static crossing (SPEC section 6): the static loads moved along the beam;
    nonlinear static solution for the nonlinear models. Returns the midspan deflection
    history and its largest magnitude ``peak`` (``R_s``), m."""
    beam = problem.beam
    n = beam.n_modes
    x = problem.contact_positions(t)
    loads = problem.static_loads
    F = np.zeros((len(t), n))
    for a, load in enumerate(loads):
        on = problem.on_beam(x[:, a])[:, None]
        F -= load * on * beam.phi(np.clip(x[:, a], 0, beam.beam.L))
    q = np.linalg.solve(beam.stiffness, F.T).T
    if not beam.is_linear:
        q = static_newton_batch(beam, F, q)
    w_mid = q @ beam.phi(beam.beam.L / 2)
    return {"w_mid": w_mid, "peak": float(np.max(np.abs(w_mid)))}
