"""Compiled Newmark–Newton loop (numba) over a block of time steps.

The same algorithm, step for step, as :func:`vbi.newmark._step` (the NumPy reference, which
the tests compare it with to 1e-12): Newton on the new acceleration ``A`` with
``X = x_p + β dt² A``, ``V = v_p + γ dt A``. Compiled once per machine (``cache=True``
keeps the machine code next to this file). The loop is where the time goes -- one step
of a small system costs ~50 µs of NumPy call overhead in Python, ~1-2 µs here.
"""

from __future__ import annotations

import numba as nb
import numpy as np

BETA, GAMMA = 0.25, 0.5


@nb.njit(cache=True)
def _cubic(K3, C3, q, qd, N, dq, dqd):
    n = q.shape[0]
    for i in range(n):
        Ni = 0.0
        for j in range(n):
            t2 = 0.0
            u2 = 0.0
            d = 0.0
            for k in range(n):
                for m in range(n):
                    t2 += K3[i, j, k, m] * q[k] * q[m]
                    u2 += C3[i, j, k, m] * q[k] * qd[m]
                    d += C3[i, k, m, j] * q[k] * q[m]
            Ni += (t2 + u2) * q[j]
            dq[i, j] = 3.0 * t2 + 2.0 * u2
            dqd[i, j] = d
        N[i] = Ni


@nb.njit(cache=True)
def run_block(J, C, K, F, K3, C3, n, nonlinear, X, Xd, Xdd, iters, start, dt, tol,
              max_iter):
    """Integrate the steps ``k = start .. start + len(J) - 1`` in place.

    Returns ``(-1, 0.0)`` on success, else ``(k, residual)`` of the step that failed.
    """
    bdt2 = BETA * dt * dt
    gdt = GAMMA * dt
    Nq = np.zeros(n)
    dq = np.zeros((n, n))
    dqd = np.zeros((n, n))
    for c in range(J.shape[0]):
        k = start + c
        x = X[k - 1]
        v = Xd[k - 1]
        a = Xdd[k - 1]
        xp = x + dt * v + (0.5 - BETA) * dt * dt * a
        vp = v + (1.0 - GAMMA) * dt * a
        elastic = C[c] @ vp + K[c] @ xp
        r0 = elastic - F[c]
        if not nonlinear:
            A = np.linalg.solve(J[c], -r0)
            X[k] = xp + bdt2 * A
            Xd[k] = vp + gdt * A
            Xdd[k] = A
            iters[k - 1] = 1
            continue
        s0 = max(np.abs(F[c]).max(), np.abs(elastic).max())
        A = a.copy()
        res = np.inf
        done = False
        for it in range(max_iter + 1):
            Xk = xp + bdt2 * A
            Vk = vp + gdt * A
            _cubic(K3, C3, Xk[:n], Vk[:n], Nq, dq, dqd)
            JA = J[c] @ A
            R = JA + r0
            R[:n] += Nq
            res = np.abs(R).max() / max(s0, np.abs(JA).max(), 1e-300)
            if res <= tol and it > 0:
                X[k] = Xk
                Xd[k] = Vk
                Xdd[k] = A
                iters[k - 1] = it
                done = True
                break
            if it == max_iter:
                break
            Jt = J[c].copy()
            Jt[:n, :n] += bdt2 * dq + gdt * dqd
            A = A - np.linalg.solve(Jt, R)
        if not done:
            return k, res
    return -1, 0.0
