"""Static solutions: the reference ``R_s`` of the impact factor, and static equilibria.

The quasi-static crossing (docs/MODEL.md section 6) moves each load point's static load
along the beam and solves ``K q + N(q) = F`` position by position; the Newton solvers here
also give the static initial state (``ics="static"``). Newton starts from the linear
solution; it fails (``ConvergenceError``) near buckling.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np

from vbi.errors import ConvergenceError
from vbi.model.galerkin import GalerkinSystem
from vbi.solve import backends

if TYPE_CHECKING:  # problems.py imports this module (the static initial state)
    from vbi.solve.problems import Problem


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
    raise ConvergenceError(f"the nonlinear static initial state (ics='static') did not "
                           f"converge: residual {np.max(np.abs(R)):.3g} after {max_iter} "
                           f"Newton iterations; the vehicle is too heavy for the beam (or "
                           f"P_ratio too close to 1): use ics='zero' or a lighter load")


def static_newton_batch(beam: GalerkinSystem, F, q, tol=1e-12, max_iter=50, positions=None,
                        block=2048):
    """Solve ``K q + Σ K_ijkl q_j q_k q_l = F`` for many load vectors ``F`` (T, n), Newton
    from the linear solution ``q``, ``block`` load positions at a time; ``positions`` (m,
    one per row) name the place of a failure."""
    out = np.empty_like(q)
    for start in range(0, len(q), block):
        part = slice(start, start + block)
        out[part] = _newton_block(beam, F[part], q[part], tol, max_iter, start, positions)
    return out


def _newton_block(beam, F, q, tol, max_iter, offset, positions):
    K = beam.stiffness
    with np.errstate(all="ignore"):  # a diverging iterate is reported below, not warned
        for _ in range(max_iter):
            T2 = np.einsum("ijkl,tk,tl->tij", beam.K3, q, q)
            R = q @ K.T + np.einsum("tij,tj->ti", T2, q) - F
            try:
                dq = np.linalg.solve(K + 3.0 * T2, -R[..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
            q = q + dq
            if not np.all(np.isfinite(q)):
                break
            if np.max(np.abs(dq)) <= tol * max(np.max(np.abs(q)), 1e-300):
                return q
    R = np.where(np.isfinite(R), R, np.inf)
    worst = int(np.argmax(np.max(np.abs(R), axis=1)))
    where = (f"with the load at x = {positions[offset + worst]:.3f} m" if positions is not
             None else f"at load position {offset + worst}")
    raise ConvergenceError(
        f"the nonlinear static crossing did not converge {where} (residual "
        f"{np.max(np.abs(R[worst])):.3g} after {max_iter} Newton iterations): the static "
        f"deflection is far beyond the beam's radius of gyration; a prestress close to "
        f"buckling (P_ratio near 1), a very soft beam or a very heavy load does this")


def _nonlinear_static(beam, F, q, positions):
    """:func:`static_newton_batch`, or the same Newton in the C kernel (a failure is then
    reported by the batch solver, which names the load position)."""
    if (lib := backends.backend()) is not None:
        out = np.ascontiguousarray(q, dtype=float).copy()
        with np.errstate(all="ignore"):
            failed = backends.static_crossing(lib, beam.stiffness, beam.K3, F, out)
        if failed < 0:
            return out
    return static_newton_batch(beam, F, q, positions=positions)  # after a failure: raises


#: static crossings kept in a process (the runs of a study over roads share them)
_STATIC_CACHE_SIZE = 256
_STATIC: OrderedDict = OrderedDict()


def static_crossing(problem: Problem, t: np.ndarray) -> dict:
    """Quasi-static crossing (docs/MODEL.md section 6): the midspan deflection history
    ``w_mid`` (read-only) and its largest magnitude ``peak`` (``R_s``), m. Kept, keyed by
    the beam's arrays, the static loads and the load positions (not the road)."""
    beam, x, loads = problem.beam, problem.contact_positions(t), problem.static_loads
    digest = hashlib.blake2b(digest_size=20)
    for part in (beam.stiffness, beam.K3, beam.phi(beam.beam.L / 2), x):
        digest.update(np.ascontiguousarray(part, dtype=float).tobytes())
    key = (digest.digest(), tuple(float(v) for v in loads), beam.beam.L, x.shape)
    if key in _STATIC:
        _STATIC.move_to_end(key)
        return dict(_STATIC[key])
    out = _static_crossing(problem, beam, x, loads)
    out["w_mid"].setflags(write=False)
    _STATIC[key] = out
    while len(_STATIC) > _STATIC_CACHE_SIZE:
        _STATIC.popitem(last=False)
    return dict(out)


def _static_crossing(problem, beam, x, loads) -> dict:
    F = np.zeros((len(x), beam.n_modes))
    for a, load in enumerate(loads):
        on = problem.on_beam(x[:, a])[:, None]
        F -= load * on * beam.phi(np.clip(x[:, a], 0, beam.beam.L))
    q = np.linalg.solve(beam.stiffness, F.T).T
    if not beam.is_linear:
        q = _nonlinear_static(beam, F, q, positions=x[:, -1])
    w_mid = q @ beam.phi(beam.beam.L / 2)
    return {"w_mid": w_mid, "peak": float(np.max(np.abs(w_mid)))}
