"""The tyre map: how vehicles and the beam are coupled (docs/MODEL.md sections 3.2, 3.4).

A :class:`TyreMap` holds what does not change during a run, a :class:`TyreInputs` what
changes under every tyre ``a`` (``φ(x_a)``, ``φ'(x_a)``, ``r_a``, ``r'_a``, ``U_a = ±v_a``,
``v_a``). Tyre ``a`` presses with ``F_a = s_a (k_a δ_a + c_a δ̇_a)``, ``δ_a = φ_a·q + r_a −
B_a q_v``. :func:`assemble` writes the coupled ``M, C, K, F`` of many steps at once (the
NumPy reference of the C kernel's ``assemble``); :func:`contact_flags` decides the active set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class TyreMap:
    """The constant part of the coupling (see the module docstring); SI units."""

    M0: np.ndarray  #: the beam's modal matrices, (n, n) each
    C0: np.ndarray
    K0: np.ndarray
    Mv: np.ndarray  #: the vehicles' own matrices without their tyres, (m, m) each
    Cv: np.ndarray
    Kv: np.ndarray
    fg: np.ndarray  #: gravity on the vehicle DOFs, (m,)
    B: np.ndarray  #: tyre map, (tyres, m)
    k: np.ndarray  #: tyre stiffness, N/m, (tyres,)
    c: np.ndarray  #: tyre damping, N s/m, (tyres,)
    blocks: tuple[int, ...]  #: where each vehicle's DOFs start in X, and the end (N)

    @property
    def n(self) -> int:
        return self.M0.shape[0]

    @property
    def size(self) -> int:
        return self.n + self.Mv.shape[0]

    @property
    def tyres(self) -> int:
        return self.B.shape[0]

    def untyred(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K, F)`` of the coupled system without its tyres: the beam's and the
        vehicles' own matrices on the diagonal, gravity on the vehicle DOFs."""
        n, N = self.n, self.size
        M, C, K, F = np.zeros((N, N)), np.zeros((N, N)), np.zeros((N, N)), np.zeros(N)
        for a, beam, own in ((M, self.M0, self.Mv), (C, self.C0, self.Cv), (K, self.K0, self.Kv)):
            a[:n, :n], a[n:, n:] = beam, own
        F[n:] = self.fg
        return M, C, K, F

    def sparse_B(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``B`` row by row as its nonzeros: ``(row pointers, columns, values)``."""
        rows, cols = np.nonzero(self.B)
        ptr = np.searchsorted(rows, np.arange(self.tyres + 1))
        return ptr.astype(np.intc), cols.astype(np.intc), self.B[rows, cols]


@dataclass(frozen=True, eq=False)
class TyreInputs:
    """What changes under the tyres, at ``T`` instants: ``P, D`` (T, tyres, n); ``R, S,
    U, V`` (T, tyres)."""

    P: np.ndarray
    D: np.ndarray
    R: np.ndarray
    S: np.ndarray
    U: np.ndarray
    V: np.ndarray

    def rows(self, index) -> TyreInputs:
        return TyreInputs(*(np.ascontiguousarray(a[index], dtype=float) for a in
                            (self.P, self.D, self.R, self.S, self.U, self.V)))


def assemble(tm: TyreMap, x: TyreInputs, s=None):
    """``(M, C, K, F)`` of the coupled system at every instant of ``x``, with the tyres'
    contact factors ``s`` (T, tyres; default all in contact)."""
    T, n, N = x.P.shape[0], tm.n, tm.size
    s = np.ones((T, tm.tyres)) if s is None else np.asarray(s, dtype=float)
    sk, sc = s * tm.k, s * tm.c
    P, D, U, B = x.P, x.D, x.U, tm.B
    M, C, K = (np.zeros((T, N, N)) for _ in range(3))
    F = np.zeros((T, N))
    M[:, :n, :n] = tm.M0
    M[:, n:, n:] = tm.Mv
    # sums over tyres as matrix products: (T, n, A) @ (T, A, n) and (A, m) maps
    Pc, Pk, Pu = (np.swapaxes(P * f[..., None], 1, 2) for f in (sc, sk, U * sc))
    C[:, :n, :n] = tm.C0 + Pc @ P
    K[:, :n, :n] = tm.K0 + Pk @ P + Pu @ D
    C[:, :n, n:] = -(Pc @ B)
    K[:, :n, n:] = -(Pk @ B)
    C[:, n:, :n] = np.swapaxes(C[:, :n, n:], 1, 2)
    K[:, n:, :n] = -np.swapaxes(Pk @ B + np.swapaxes(D * (U * sc)[..., None], 1, 2) @ B,
                                1, 2)
    BB = np.einsum("ai,aj->aij", B, B).reshape(tm.tyres, -1)  # B_aᵀ B_a, flattened
    m = N - n
    C[:, n:, n:] = tm.Cv + (sc @ BB).reshape(T, m, m)
    K[:, n:, n:] = tm.Kv + (sk @ BB).reshape(T, m, m)
    push = sk * x.R + x.V * sc * x.S  # the road's part of the tyre forces
    F[:, :n] = -np.einsum("ta,tai->ti", push, P)
    F[:, n:] = tm.fg + push @ B
    return M, C, K, F


def tyre_kinematics(tm: TyreMap, x: TyreInputs, X, Xd=None):
    """Compression ``δ`` (m, positive in contact) of every tyre and, given ``Xd``, its
    rate ``δ̇``; each (T, tyres)."""
    n = tm.n
    delta = np.einsum("tai,ti->ta", x.P, X[:, :n]) + x.R - X[:, n:] @ tm.B.T
    if Xd is None:
        return delta, None
    rate = (np.einsum("tai,ti->ta", x.P, Xd[:, :n])
            + x.U * np.einsum("tai,ti->ta", x.D, X[:, :n]) + x.V * x.S
            - Xd[:, n:] @ tm.B.T)
    return delta, rate


def tyre_forces(tm: TyreMap, x: TyreInputs, X, Xd, s=None):
    """``s (k δ + c δ̇)`` of every tyre, N, up on the vehicle (down on the beam)."""
    delta, rate = tyre_kinematics(tm, x, X, Xd)
    out = tm.k * delta + tm.c * rate
    return out if s is None else out * s


def contact_flags(tm: TyreMap, x: TyreInputs, X, Xd):
    """The active set of unilateral tyres (T, tyres): 1 where a tyre is compressed and its
    spring-damper force pushes, else 0 (it carries ``max(0, ·) = 0``)."""
    delta, rate = tyre_kinematics(tm, x, X, Xd)
    return ((tm.k * delta + tm.c * rate > 0.0) & (delta > 0.0)).astype(float)
