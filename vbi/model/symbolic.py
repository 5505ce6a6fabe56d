"""SymPy derivation of the Galerkin equations of the beam and of the half-car.

Scope: docs/MODEL.md sections 2 and 3. :func:`project` puts the sine modes with *symbolic*
indices into the beam PDE of each model and integrates in closed form, so one derivation
serves every number of modes; :func:`halfcar_equations` derives the half-car's matrices.
Signs (section 1): displacements positive upward, ``lhs(w) = f(x, t)`` with ``f = -F δ(x -
x_c)`` for a downward wheel force ``F``; modes ``φ_i(x) = sqrt(2/(ρA L)) sin(iπx/L)``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.simplify.fu import TR7, TR8

# ----------------------------------------------------------------------------- symbols
x, t = sp.symbols("x t", real=True)
xi = sp.Symbol("xi", real=True)  #: integration variable of the integrated model's N(t)
theta = sp.Symbol("theta", real=True)  #: θ = πx/L in the closed-form integration
L, rhoA, EI, EA = sp.symbols("L rhoA EI EA", positive=True)
eta, c_d = sp.symbols("eta c_d", nonnegative=True)
P = sp.Symbol("P", real=True)  #: axial compression (negative = tension)
i, j, k, l = sp.symbols("i j k l", integer=True, positive=True)  # noqa: E741 (paper notation)
w = sp.Function("w")

from vbi.model.options import MODELS, check_choice  # noqa: E402  (the model names live in one place)

# Numerical parameters a derived expression may contain, in the argument order used by
# :mod:`vbi.model.galerkin` (documented there).
PARAMETERS = (L, rhoA, EI, EA, eta, P, c_d)


def check_model(model: str) -> str:
    return check_choice("model", model, MODELS)


def mode_shape(m, var=x):
    """Mass-normalised sine mode ``φ_m(var) = sqrt(2/(ρA L)) sin(mπ var/L)`` (paper eq. 22)."""
    return sp.sqrt(2 / (rhoA * L)) * sp.sin(m * sp.pi * var / L)


# --------------------------------------------------------------------------- the PDE
def axial_force(model: str) -> sp.Expr:
    """Axial force (tension positive) of each beam model (docs/MODEL.md section 2 table):
    ``local``: ``F_N(x,t) = EA w_x²/2 + ηEA w_x w_xt − P`` (paper eq. 14); ``integrated``:
    its span average ``N(t) = (EA/2L)∫w_x² + (ηEA/L)∫w_x w_xt − P``; ``linear``: ``−P``."""
    check_model(model)
    if model == "linear":
        return -P
    if model == "local":
        wx = w(x, t).diff(x)
        return EA * wx**2 / 2 + eta * EA * wx * wx.diff(t) - P
    wxi = w(xi, t).diff(xi)
    return (EA / (2 * L) * sp.Integral(wxi**2, (xi, 0, L))
            + eta * EA / L * sp.Integral(wxi * wxi.diff(t), (xi, 0, L)) - P)


def beam_pde(model: str) -> sp.Expr:
    """Left-hand side of the beam equation ``lhs = f(x, t)`` for ``model``:
    ``ρA w_tt + ρA c_d w_t + EI w_xxxx + ηEI w_xxxxt − ∂/∂x (F_N w_x)`` with ``F_N`` of
    :func:`axial_force` (``−N w_xx`` for the integrated model's uniform ``N(t)``) and
    ``c_d`` the external viscous damping of Example 1, per unit ``ρA``."""
    W = w(x, t)
    linear = (rhoA * W.diff(t, 2) + rhoA * c_d * W.diff(t) + EI * W.diff(x, 4)
              + eta * EI * W.diff(x, 4).diff(t))
    N = axial_force(model)
    if model == "local":
        return linear - (N * W.diff(x)).diff(x)
    return linear - N * W.diff(x, 2)


def paper_eq18() -> sp.Expr:
    """The paper's eq. (18) as written in docs/MODEL.md section 2 (left-hand side), for checking
    that :func:`beam_pde` ("local") is the same equation."""
    W = w(x, t)
    wx, wxx, wxt = W.diff(x), W.diff(x, 2), W.diff(x, t)
    return (rhoA * W.diff(t, 2) + rhoA * c_d * W.diff(t) + EI * W.diff(x, 4)
            + eta * EI * W.diff(x, 4).diff(t) + P * wxx
            - sp.Rational(3, 2) * EA * wx**2 * wxx - 2 * eta * EA * wx * wxx * wxt
            - eta * EA * wx**2 * wxx.diff(t))


# ------------------------------------------------------------ closed-form integration
def integrate_modes(expr: sp.Expr, var: sp.Symbol = x) -> sp.Expr:
    """``∫_0^L expr d(var)`` for sums of products of ``sin``/``cos(mπ var/L)``, ``m`` integer:
    products become cosines (``TR8``) and ``∫_0^L cos(mπ var/L) d(var) = L δ_{m,0}``; a
    leftover ``sin`` raises ``ValueError``."""
    expr = sp.expand(expr.subs(var, L * theta / sp.pi))
    total = sp.S.Zero
    for term in sp.Add.make_args(expr):
        for piece in sp.Add.make_args(_product_to_sum(term)):
            if piece == 0:
                continue
            coeff, trig = piece.as_independent(theta, as_Add=False)
            if trig == 1:
                total += coeff * L
            elif isinstance(trig, sp.cos):
                m = sp.expand(trig.args[0] / theta)
                if m.has(theta):
                    raise ValueError(f"not a mode product: {trig}")
                total += coeff * L * sp.KroneckerDelta(m, 0)
            else:
                raise ValueError(f"cannot integrate {trig} over the span in closed form")
    return total


def _product_to_sum(term: sp.Expr) -> sp.Expr:
    """Rewrite products and powers of sines and cosines as a sum of single cosines and
    sines (TR8: products, TR7: squares), until nothing changes."""
    previous = None
    while term != previous:
        previous = term
        term = sp.expand(TR7(TR8(term)))
    return term


def four_cosine_integral(a, b, c, d) -> sp.Expr:
    """``∫_0^L cos(aπx/L)cos(bπx/L)cos(cπx/L)cos(dπx/L) dx = (L/8)·#{signs: a±b±c±d = 0}``
    (docs/MODEL.md section 2), written as the sum of the eight Kronecker deltas."""
    return L / 8 * sum(sp.KroneckerDelta(a + s1 * b + s2 * c + s3 * d, 0)
                       for s1 in (1, -1) for s2 in (1, -1) for s3 in (1, -1))


def _substitute(expr: sp.Expr, trial: sp.Lambda) -> sp.Expr:
    """Put ``w = trial`` into ``expr``, take the derivatives, and evaluate every integral
    over the span (``Integral(..., (v, 0, L))``, the integrated model's ``N(t)``) in closed
    form. Integrals are done first: SymPy cannot substitute a function inside them."""
    def evaluated(e: sp.Expr) -> sp.Expr:
        return e.subs(w, trial).replace(lambda d: isinstance(d, sp.Derivative),
                                        lambda d: d.doit())

    expr = expr.replace(lambda e: isinstance(e, sp.Integral),
                        lambda e: integrate_modes(evaluated(e.function), e.limits[0][0]))
    return evaluated(expr)


# ------------------------------------------------------------------------ projection
@dataclass(frozen=True)
class ModalForms:
    """Galerkin coefficients of one beam equation, expressions in the mode indices ``i, j,
    k, l`` and the beam parameters: the modal equation of mode ``i`` is ``Σ_j (M_ij q̈_j +
    C_ij q̇_j + K_ij q_j) + Σ_jkl K_ijkl q_j q_k q_l + Σ_jkl C_ijkl q_j q_k q̇_l = Q_i``
    (``K_ijkl`` symmetric in ``j, k, l``, ``C_ijkl`` in ``j, k``)."""

    name: str
    mass: sp.Expr  #: M_ij
    damping: sp.Expr  #: C_ij
    stiffness: sp.Expr  #: K_ij
    cubic_stiffness: sp.Expr  #: K_ijkl, coefficient of q_j q_k q_l
    cubic_damping: sp.Expr  #: C_ijkl, coefficient of q_j q_k q̇_l
    load: sp.Expr  #: Q_i of a unit downward point force at x = x_c (symbol ``x_c``)


x_c = sp.Symbol("x_c", real=True)  #: position of a point force


def project(pde: sp.Expr, name: str = "custom") -> ModalForms:
    """Galerkin projection of the beam equation ``pde = f`` on the sine modes: ``w`` becomes
    ``φ_j q_j + φ_k q_k + φ_l q_l`` (symbolic indices), times ``φ_i``, integrated. The
    coefficient of ``q_j q_k q_l`` is 6 × the symmetric tensor, that of ``q_j q_k q̇_l`` 2 ×
    the tensor symmetric in ``j, k``; a term of any other kind raises ``ValueError``."""
    X, T = sp.symbols("X T", real=True)
    slots = {s: sp.Function(f"q_{s.name}") for s in (j, k, l)}
    trial = sum(mode_shape(s, X) * f(T) for s, f in slots.items())
    expr = _substitute(pde, sp.Lambda((X, T), trial))

    # q, q̇, q̈ of each slot -> plain symbols
    names = {}
    for s, f in slots.items():
        q0, q1, q2 = sp.symbols(f"q{s.name} dq{s.name} ddq{s.name}")
        names[s] = (q0, q1, q2)
        expr = expr.subs({f(t).diff(t, 2): q2, f(t).diff(t): q1}).subs(f(t), q0)
    expr = sp.expand(expr)
    if expr.has(*slots.values()):
        raise ValueError("higher time derivatives of w are not supported")
    (qj, dqj, ddqj), (qk, _, _), (ql, dql, _) = names[j], names[k], names[l]
    all_q = [s for triple in names.values() for s in triple]

    poly = sp.Poly(expr, *all_q)
    for monom in poly.monoms():
        degree = sum(monom)
        if degree == 0:
            raise ValueError("the equation has a term without w (a load): move it to f")
        if degree == 2:
            raise ValueError("quadratic terms in w are not part of these beam models")
        vel = sum(e for q, e in zip(all_q, monom, strict=True)
                  if q.name.startswith("dq") or q.name.startswith("ddq"))
        if degree == 3 and vel > 1:
            raise ValueError("cubic terms with more than one time derivative are not "
                             "supported")
        if degree > 3:
            raise ValueError("terms beyond cubic are not part of these beam models")

    phi_i = mode_shape(i)

    def proj(*factors: sp.Symbol, count: int = 1) -> sp.Expr:
        """``∫ φ_i (coefficient of the monomial prod(factors)) / count``."""
        coefficient = poly.coeff_monomial(tuple(1 if g in factors else 0 for g in all_q))
        if count > 1:
            coefficient = coefficient / count
        return sp.simplify(integrate_modes(sp.expand(phi_i * coefficient)))

    return ModalForms(name, proj(ddqj), proj(dqj), proj(qj), proj(qj, qk, ql, count=6),
                      proj(qj, qk, dql, count=2), -mode_shape(i, x_c))


@cache
def derive(model: str) -> ModalForms:
    """The Galerkin coefficients of ``model`` (cached: one derivation per process)."""
    return project(beam_pde(check_model(model)), model)


# ------------------------------------------------------------- facts of docs/MODEL.md section 2
def local_tensor_by_parts() -> sp.Expr:
    """``(EA/2)∫φ_i'φ_j'φ_k'φ_l' dx``: the local model's cubic tensor after integration by
    parts, in closed form."""
    dphi = [mode_shape(m).diff(x) for m in (i, j, k, l)]
    return sp.simplify(integrate_modes(sp.expand(EA / 2 * sp.Mul(*dphi))))


def integrated_tensor_placement() -> tuple[sp.Expr, sp.Expr]:
    """The integrated model's tensors in the placement of docs/MODEL.md section 2,
    ``K_ijkl = (EA/2L)(∫φ_i'φ_j')(∫φ_k'φ_l')`` and ``C_ijkl = (ηEA/L)(∫φ_i'φ_j')(∫φ_k'φ_l')``
    (``l`` the velocity index)."""
    def bilinear(a, b):
        return integrate_modes(sp.expand(mode_shape(a).diff(x) * mode_shape(b).diff(x)))

    ij, kl = bilinear(i, j), bilinear(k, l)
    return sp.simplify(EA / (2 * L) * ij * kl), sp.simplify(eta * EA / L * ij * kl)


def stretching_energy(model: str, n: int) -> tuple[sp.Expr, sp.Expr, tuple[sp.Symbol, ...]]:
    """``(U, w, q)``: quartic strain energy of ``n`` concrete modes as a polynomial in
    ``q = (q1..qn)``. ``local``: ``U = ∫ EA w_x⁴/8 dx``; ``integrated``:
    ``U = (EA/8L)(∫ w_x² dx)²``."""
    q = sp.symbols(f"q1:{n + 1}")
    wx = sum(mode_shape(m + 1).diff(x) * q[m] for m in range(n))
    if model == "local":
        U = integrate_modes(sp.expand(EA * wx**4 / 8))
    elif model == "integrated":
        U = EA / (8 * L) * integrate_modes(sp.expand(wx**2)) ** 2
    else:
        raise ValueError("only the nonlinear models have a quartic energy")
    return sp.expand(U), wx, q


def tensor_quartic_form(expr: sp.Expr, q) -> sp.Expr:
    """``Σ_ijkl K_ijkl q_i q_j q_k q_l`` for a closed-form tensor ``expr`` and concrete
    ``q``."""
    total = sp.S.Zero
    for a, b, c, d in itertools.product(range(1, len(q) + 1), repeat=4):
        total += expr.subs({i: a, j: b, k: c, l: d}) * q[a-1] * q[b-1] * q[c-1] * q[d-1]
    return sp.expand(total)


# ------------------------------------------------------------------- the half-car
#: vehicle parameters (docs/MODEL.md section 3), in the argument order of the generated functions
m1, I1, e1, e2, m2, m3, k1, k2, k3, k4, c1, c2, c3, c4, g = sp.symbols(
    "m1 I1 e1 e2 m2 m3 k1 k2 k3 k4 c1 c2 c3 c4 g", positive=True)
VEHICLE_PARAMETERS = (m1, I1, e1, e2, m2, m3, k1, k2, k3, k4, c1, c2, c3, c4, g)


@dataclass(frozen=True)
class HalfCarEquations:
    """The half-car of docs/MODEL.md section 3, ``M v̈ + C v̇ + K v = B d + D ḋ + f_g``,
    ``v = (u1, θ, u2, u3)``, ``d_a = w(x_a, t) + r(x_a)`` under the rear and front tyre; the
    tyre forces (up on the axle) are ``F = F_v v + F_vd v̇ + F_d d + F_dd ḋ``."""

    residuals: tuple[sp.Expr, ...]  #: the four equations, each = 0
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    B: sp.Matrix
    D: sp.Matrix
    f_g: sp.Matrix
    F_v: sp.Matrix
    F_vd: sp.Matrix
    F_d: sp.Matrix
    F_dd: sp.Matrix
    tyre_forces: tuple[sp.Expr, sp.Expr]  #: F1, F2 as expressions
    inertial_forces: tuple[sp.Expr, sp.Expr]  #: the paper's eqs. (19)-(20)
    dofs: tuple  #: (u1, θ, u2, u3) as functions of t


@cache
def halfcar_equations() -> HalfCarEquations:
    """Write the free-body forces of docs/MODEL.md section 3 (suspensions, tyres, Newton's
    second law for bounce, pitch and each axle, gravity explicit) and extract the matrices."""
    u1, th, u2, u3 = (sp.Function(n)(t) for n in ("u1", "theta", "u2", "u3"))
    d1, d2 = (sp.Function(n)(t) for n in ("d1", "d2"))
    s_r = u2 - (u1 - e1 * th)
    s_f = u3 - (u1 + e2 * th)
    S_r = k1 * s_r + c1 * s_r.diff(t)
    S_f = k3 * s_f + c3 * s_f.diff(t)
    F1 = k2 * (d1 - u2) + c2 * (d1 - u2).diff(t)
    F2 = k4 * (d2 - u3) + c4 * (d2 - u3).diff(t)
    residuals = (
        m1 * u1.diff(t, 2) - (S_r + S_f - m1 * g),
        I1 * th.diff(t, 2) - (e2 * S_f - e1 * S_r),
        m2 * u2.diff(t, 2) - (-S_r + F1 - m2 * g),
        m3 * u3.diff(t, 2) - (-S_f + F2 - m3 * g),
    )
    dofs = (u1, th, u2, u3)
    v, vd, vdd = _vehicle_state()
    d = sp.Matrix(sp.symbols("d1_ d2_"))
    dd = sp.Matrix(sp.symbols("dd1_ dd2_"))
    rep = {f.diff(t, 2): vdd[n] for n, f in enumerate(dofs)}
    rep |= {f.diff(t): vd[n] for n, f in enumerate(dofs)}
    rep[d1.diff(t)], rep[d2.diff(t)] = dd
    plain = {f: v[n] for n, f in enumerate(dofs)} | {d1: d[0], d2: d[1]}

    def flat(e):
        return sp.expand(e.subs(rep).subs(plain))

    M, C, K, B, D, rest = _linear_parts([flat(r) for r in residuals], vdd, vd, v, d, dd)
    f_g = -sp.Matrix(rest)  # the residual's constant part moved to the right-hand side
    F_v, F_vd, F_d, F_dd, rest_f = _linear_parts([flat(F) for F in (F1, F2)], v, vd, d, dd)
    if any(sp.simplify(e) != 0 for e in rest_f):
        raise AssertionError("tyre forces are not linear in the vehicle state")
    ell = e1 + e2
    inertial = (m2 * (g + u2.diff(t, 2)) + m1 * (g + u1.diff(t, 2)) * e2 / ell
                - I1 * th.diff(t, 2) / ell,
                m3 * (g + u3.diff(t, 2)) + m1 * (g + u1.diff(t, 2)) * e1 / ell
                + I1 * th.diff(t, 2) / ell)
    return HalfCarEquations(residuals, M, C, K, -B, -D, f_g, F_v, F_vd, F_d, F_dd,
                            (F1, F2), inertial, dofs)


def _vehicle_state() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """The half-car's ``v, v̇, v̈`` as plain symbols ``v1..v4, vd1..vd4, vdd1..vdd4``."""
    return tuple(sp.Matrix(sp.symbols(f"{name}1:5")) for name in ("v", "vd", "vdd"))


def _linear_parts(eqs, *symbol_sets) -> tuple:
    """The matrix of coefficients of each set of symbols in turn (each taken out of the
    expressions before the next), then the rest."""
    out = []
    for symbols in symbol_sets:
        A = sp.Matrix([[sp.expand(e).coeff(s) for s in symbols] for e in eqs])
        eqs = [sp.expand(e - sum(A[r, c] * s for c, s in enumerate(symbols)))
               for r, e in enumerate(eqs)]
        out.append(A)
    return (*out, eqs)


# ------------------------------------------------------- the coupled vehicle-beam system
V = sp.Symbol("V", positive=True)  #: vehicle speed


@dataclass(frozen=True)
class CoupledBlocks:
    """Blocks of the coupled equations ``M Ẍ + C Ẋ + K X + N(q, q̇) = F``, ``X = (q_1..q_n,
    u1, θ, u2, u3)`` (docs/MODEL.md section 3), for symbolic beam row ``i`` / column ``j``.

    Symbols at the rear (``a = 1``) and front (``a = 2``) tyre: ``phi_i{a}`` = φ_i(x_a),
    ``phi_j{a}`` = φ_j(x_a), ``dphi_j{a}`` = φ_j'(x_a) (zero off the beam), ``r{a}``,
    ``dr{a}`` = road height and slope. Beam–beam blocks exclude the beam's modal matrices.
    """

    C_bb: sp.Expr  #: (i, j)
    K_bb: sp.Expr  #: (i, j)
    C_bv: sp.Matrix  #: row i, vehicle columns (1 x 4)
    K_bv: sp.Matrix
    F_b: sp.Expr  #: right-hand side of beam row i
    C_vb: sp.Matrix  #: vehicle rows, beam column j (4 x 1)
    K_vb: sp.Matrix
    M_vv: sp.Matrix
    C_vv: sp.Matrix
    K_vv: sp.Matrix
    F_v: sp.Matrix  #: right-hand side of the vehicle rows
    contact_symbols: tuple  #: (phi_i, phi_j, dphi_j, r, dr), each a pair (rear, front)


@cache
def coupled_halfcar_blocks() -> CoupledBlocks:
    """Generate the coupling of the half-car and the beam (see :class:`CoupledBlocks`): the
    beam row ``i`` gains ``+Σ_a φ_i(x_a) F_a``, the tyres see ``d_a = w(x_a) + r(x_a)``."""
    h = halfcar_equations()
    phi_i, phi_j, dphi_j, r, dr = (sp.symbols(f"{name}1 {name}2", real=True)
                                   for name in ("phi_i", "phi_j", "dphi_j", "r", "dr"))
    qj, dqj = sp.symbols("q_j dq_j")
    v, vd, vdd = _vehicle_state()
    d = sp.Matrix([phi_j[a] * qj + r[a] for a in range(2)])
    dd = sp.Matrix([phi_j[a] * dqj + V * dphi_j[a] * qj + V * dr[a] for a in range(2)])
    F = h.F_v * v + h.F_vd * vd + h.F_d * d + h.F_dd * dd
    beam_row = sp.expand(sum(phi_i[a] * F[a] for a in range(2)))
    veh = (h.M * vdd + h.C * vd + h.K * v - h.B * d - h.D * dd - h.f_g).applyfunc(sp.expand)
    state = {qj: 0, dqj: 0} | {s: 0 for s in (*v, *vd, *vdd)}

    def row_coeffs(expr, syms):
        return sp.Matrix([[expr.coeff(s) for s in syms]])

    return CoupledBlocks(
        C_bb=beam_row.coeff(dqj),
        K_bb=beam_row.coeff(qj),
        C_bv=row_coeffs(beam_row, vd),
        K_bv=row_coeffs(beam_row, v),
        F_b=-beam_row.subs(state),
        C_vb=veh.applyfunc(lambda e: e.coeff(dqj)),
        K_vb=veh.applyfunc(lambda e: e.coeff(qj)),
        M_vv=sp.Matrix(4, 4, lambda a, b: veh[a].coeff(vdd[b])),
        C_vv=sp.Matrix(4, 4, lambda a, b: veh[a].coeff(vd[b])),
        K_vv=sp.Matrix(4, 4, lambda a, b: veh[a].coeff(v[b])),
        F_v=-veh.subs(state),
        contact_symbols=(phi_i, phi_j, dphi_j, r, dr),
    )
