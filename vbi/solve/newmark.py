"""Newmark's average-acceleration method with Newton–Raphson (docs/MODEL.md section 5).

:func:`newmark` integrates a :class:`vbi.solve.problems.Problem` from ``t0`` to ``t_end``
(``γ = 1/2, β = 1/4``; Newton on the new acceleration with the consistent tangent of the
cubic force). Problems with tyres have their matrices and unilateral active set decided
step by step, others give their matrices for blocks of steps. This module is the NumPy
reference of the loop (:func:`_reference_loop`); the C kernel runs the same algorithm.
"""

from __future__ import annotations

import math
import os

import numpy as np

from vbi.errors import ConvergenceError, VbiInputError, WorkLimitError
from vbi.model.options import SolverOptions
from vbi.solve import backends
from vbi.solve.backends import BETA, GAMMA
from vbi.solve.coupling import assemble, contact_flags
from vbi.solve.problems import Problem

#: the time steps evaluated together are bounded so that one block's matrices (or the
#: tyre inputs) stay below this many numbers per array (8 MB)
_BLOCK_NUMBERS = 2**20


def _block(problem: Problem, compiled: bool) -> int:
    """Time steps per block for ``problem``: its matrices assembled here, or (the C
    kernel, with a tyre map) the tyres' inputs."""
    tm = problem.tyre_map
    per_step = (tm.tyres * (problem.n + 2) if compiled and tm is not None
                else problem.size**2)
    return max(1, _BLOCK_NUMBERS // per_step)


def count_steps(t0: float, t_end: float, dt: float, max_steps: int,
                size: int = 10) -> tuple[int, bool]:
    """``(full, partial)``: the whole steps of ``dt`` from ``t0`` to ``t_end`` and whether a
    shortened last step follows. Refuses a run of more than ``max_steps`` steps, saying
    how much memory (``size`` unknowns) it would take."""
    span = t_end - t0
    if not span > 0:  # NaN included; an infinite span is refused by the cap below
        raise VbiInputError(f"t_end = {t_end:g} s must be later than the start t0 = {t0 + 0.0:g} s "
                            "(t = 0 is when the front load reaches the beam; an approach "
                            "run-in starts earlier)")
    ratio = span / dt
    if ratio > max_steps:
        steps = math.ceil(ratio) if ratio < 1e15 else ratio
        count = f"{steps:,}" if ratio < 1e15 else f"{ratio:.3g}"
        raise WorkLimitError(
            f"this run needs {count} time steps (t_end - t0 = {span:g} s at dt = {dt:g} s), "
            f"about {_memory(steps, size)} of memory; the cap is max_steps = {max_steps:,}: "
            f"shorten the run (t_end), take a larger dt, or raise the cap (--max-steps N, or "
            f"SolverOptions(max_steps=N))")
    need = (ratio + 2) * 8.0 * (3 * size + 16)
    if need > memory_cap():
        raise WorkLimitError(
            f"this run needs {math.ceil(ratio):,} time steps, about {_memory(ratio, size)} of "
            f"memory, more than half of this machine's {memory_cap() * 2 / 1e9:.1f} GB "
            f"whatever the cap on steps: shorten the run (t_end) or take a larger dt")
    full = math.floor(ratio + 1e-9)
    if full < 1:
        raise VbiInputError(f"t_end - t0 = {span:g} s is shorter than one time step "
                            f"dt = {dt:g} s")
    return full, ratio - full > 1e-9


def time_grid(t0: float, t_end: float, dt: float, max_steps: int, size: int = 10) -> np.ndarray:
    """The integration times from ``t0`` to exactly ``t_end``: steps of ``dt``, the last one
    shortened when ``t_end - t0`` is not a whole number of steps (:func:`count_steps`)."""
    full, partial = count_steps(t0, t_end, dt, max_steps, size)
    t = t0 + dt * np.arange(full + 1)
    if partial:  # a last, shorter step ends the run at t_end
        t = np.append(t, t_end)
    return t


def memory_cap() -> float:
    """The most memory, bytes, a run's histories may take: half of the machine's."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2
    except (ValueError, OSError, AttributeError):  # not a POSIX system: 4 GB
        return 4e9


def _memory(steps: float, size: int) -> str:
    """Rough memory of a run's histories (state, rate, acceleration, forces, road)."""
    mb = (steps + 1) * 8.0 * (3 * size + 16) / 1e6
    if mb >= 1e6:
        return f"{mb / 1e6:.3g} TB"
    return f"{mb / 1000:.1f} GB" if mb >= 1000 else f"{mb:.0f} MB"


def newmark(problem: Problem, options: SolverOptions | None = None, initial=None,
            engine: str = "compiled"):
    """Integrate ``problem`` over :func:`time_grid` from ``initial = (X0, Xd0)`` (default:
    the problem at rest, ``problem.initial_state("zero")``); ``options``: Newton's tolerance
    and cap, the step cap; ``engine``: one of :data:`vbi.solve.backends.ENGINES`.
    Returns ``(t, X, Xd, Xdd, newton_iterations, contact_active)``; ``contact_active`` (T,
    tyres): 1 where a unilateral tyre is on the road, 0 in the air, else ``None``."""
    options = SolverOptions() if options is None else options
    lib = backends.backend(engine)
    dt = problem.dt
    if dt is None:
        raise VbiInputError("this problem has no time step: give it one (dt=..., s), or "
                            "build it with vbi.solve.solver.build_problem")
    t = time_grid(problem.t0, problem.t_end, dt, options.max_steps, problem.size)
    steps = len(t) - 1
    h = np.full(steps + 1, dt)  # h[k]: the step that ends at t[k]
    if t[-1] != t[0] + dt * steps:  # a shortened last step (not dt's rounding of t[-2])
        h[-1] = t[-1] - t[-2]
    X, Xd, Xdd = (np.zeros((steps + 1, problem.size)) for _ in range(3))
    iters = np.zeros(steps, dtype=np.int64)
    X[0], Xd[0] = problem.initial_state("zero") if initial is None else initial
    tm = problem.tyre_map
    flags = None
    if tm is not None and problem.unilateral:
        flags = np.ones((steps + 1, tm.tyres))
        # a tyre already in tension at t0 (e.g. zero ICs on a rough road) is off
        flags[0] = contact_flags(tm, problem.grid_inputs(t, dt, [0]), X[:1], Xd[:1])[0]
    M, C, K, F = _matrices(problem, t, dt, h, np.array([0]),
                           None if flags is None else flags[:1])[1:]
    Xdd[0] = _initial_acceleration(problem.beam, M[0], C[0], K[0], F[0], X[0], Xd[0])
    beam = problem.beam
    common = {"N": problem.size, "n": problem.n, "nonlinear": int(not beam.is_linear),
              "K3": beam.K3, "C3": beam.C3, "tol": options.newton_tol,
              "max_iter": options.newton_max_iter, "h": h, "X": X, "Xd": Xd, "Xdd": Xdd,
              "iters": iters, "blocks": np.array(problem.blocks, dtype=np.intc),
              "nblocks": len(problem.blocks) - 1}
    if tm is not None:
        (Bptr, Bcol, Bval), (Mb, Cb, Kb, Fb) = tm.sparse_B(), tm.untyred()
        common.update(coupled=1, tyres=tm.tyres, unilateral=int(flags is not None),
                      flags=flags, Mb=Mb, Cb=Cb, Kb=Kb, Fb=Fb, Bptr=Bptr, Bcol=Bcol,
                      Bval=Bval, kt=tm.k, ct=tm.c)
    chunk = _block(problem, lib is not None)
    for start in range(1, steps + 1, chunk):
        index = np.arange(start, min(start + chunk, steps + 1))
        if lib is None:
            _reference_loop(problem, t, dt, h, index, X, Xd, Xdd, iters, flags, options)
            continue
        if tm is not None:
            x = problem.grid_inputs(t, dt, slice(start, index[-1] + 1))  # views, no copy
            given = {"P": x.P, "D": x.D, "R": x.R, "S": x.S, "U": x.U, "V": x.V}
        else:
            J, _, C, K, F = _matrices(problem, t, dt, h, index)
            given = {"J": J, "C": C, "K": K, "F": F}
        k, res = backends.run(lib, **common, **given, start=int(start), count=len(index))
        if k >= 0:
            if res == backends.SINGULAR:
                raise np.linalg.LinAlgError(f"singular matrix at time step {k} "
                                            f"(t = {t[k]:.6g} s)")
            raise _not_converged(k, t[k], res, options.newton_tol, options.newton_max_iter)
    return t, X, Xd, Xdd, iters, flags


def _matrices(problem, t, dt, h, index, s=None, inputs=None):
    """``(J, M, C, K, F)`` at the steps ``index``: ``J = M + γ h C + β h² K``; a problem
    with tyres is assembled with the contact factors ``s`` (one row per step)."""
    if problem.tyre_map is None:
        M, C, K, F = problem.matrices(t[index])
    else:
        inputs = problem.grid_inputs(t, dt, index) if inputs is None else inputs
        M, C, K, F = assemble(problem.tyre_map, inputs, s)
    hk = h[index][:, None, None]
    return M + GAMMA * hk * C + BETA * hk * hk * K, M, C, K, F


def _reference_loop(problem, t, dt, h, index, X, Xd, Xdd, iters, flags, options):
    """The NumPy reference of the kernel's loop over the steps ``index``: a step is
    repeated with its tyres' active set until the set no longer changes (a set that cycles:
    a tyre off in one of its sets carries no force; docs/MODEL.md section 3.3)."""
    tm, beam, n = problem.tyre_map, problem.beam, problem.n
    inputs = None if tm is None else problem.grid_inputs(t, dt, index)
    J, _, C, K, F = _matrices(problem, t, dt, h, index, inputs=inputs)
    tol, max_iter = options.newton_tol, options.newton_max_iter
    for c, k in enumerate(index):
        s = k - 1
        Jk, Ck, Kk, Fk = J[c], C[c], K[c], F[c]
        if flags is None:
            X[k], Xd[k], Xdd[k], iters[s] = _step(Jk, Ck, Kk, Fk, beam, n, X[s], Xd[s],
                                                   Xdd[s], h[k], tol, max_iter, k, t[k])
            continue
        row = inputs.rows([c])
        set_k, tried, last = flags[s].copy(), [], False
        while True:
            if not np.all(set_k == 1.0):
                Jk, _, Ck, Kk, Fk = (a[0] for a in _matrices(
                    problem, t, dt, h, np.array([k]), set_k[None, :], inputs=row))
            X[k], Xd[k], Xdd[k], iters[s] = _step(Jk, Ck, Kk, Fk, beam, n, X[s], Xd[s],
                                                   Xdd[s], h[k], tol, max_iter, k, t[k])
            if last:
                break
            tried.append(set_k)
            new = contact_flags(tm, row, X[k:k + 1], Xd[k:k + 1])[0]
            if np.array_equal(new, set_k):
                break
            last = any(np.array_equal(new, f) for f in tried) or len(tried) == 8
            set_k = np.minimum.reduce([*tried, new]) if last else new
            Jk, Ck, Kk, Fk = J[c], C[c], K[c], F[c]
        flags[k] = set_k  # the state stored at k was computed with these flags


def _initial_acceleration(beam, M, C, K, F, x0, v0):
    """``A0`` from the equations of motion at ``t0``: ``M A0 = F − C v0 − K x0 − N``."""
    rhs = F - C @ v0 - K @ x0
    if not beam.is_linear:
        n = beam.n_modes
        rhs[:n] -= beam.cubic_force(x0[:n], v0[:n])
    return np.linalg.solve(M, rhs)


def _not_converged(k, tk, res, tol, max_iter) -> ConvergenceError:
    return ConvergenceError(
        f"Newton-Raphson did not converge at time step {k} (t = {tk:.6g} s): relative "
        f"residual {res:.3g} > tolerance {tol:g} after {max_iter} iterations; reduce the "
        f"time step (--dt) or the load")


def _step(J_lin, C, K, F, beam, n, x, v, a, dt, tol, max_iter, k, tk):
    """One Newmark step by Newton–Raphson on the new acceleration ``A``; returns the new
    state and the number of linear solves. With ``J_lin = M + γ dt C + β dt² K`` the
    residual is ``R = J_lin A + (C v_p + K x_p − F) + N(X, V)``, converged when its largest
    entry is at most ``tol`` times the largest force term (docs/MODEL.md section 5)."""
    bdt2, gdt = BETA * dt * dt, GAMMA * dt
    xp = x + dt * v + (0.5 - BETA) * dt * dt * a
    vp = v + (1.0 - GAMMA) * dt * a
    elastic = C @ vp + K @ xp
    r0 = elastic - F
    if beam.is_linear:  # linear: one solve is exact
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
