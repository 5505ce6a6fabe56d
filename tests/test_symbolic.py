"""The SymPy derivation against independent routes: numerical quadrature of the
projected PDE, the facts of docs/MODEL.md section 2, and docs/MODEL.md section 3 line by line."""

import itertools
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from vbi import load_case
from vbi.model import symbolic as S
from vbi.model.galerkin import BeamConstants, coupled_halfcar_matrices, galerkin_system

# A beam with "random" parameters, so that no coefficient can be right by accident of
# unit values; another with the Table 2 numbers.
ODD = BeamConstants(L=7.3, rhoA=412.0, EI=2.9e6, EA=8.1e8, eta=0.013, P=0.31 * math.pi**2
                    * 2.9e6 / 7.3**2, c_d=0.7)
TABLE2 = BeamConstants.from_beam(load_case("table2").beam)


# --------------------------------------------------------------- quadrature reference
def _phi(beam, m, order):
    """φ_m and its x-derivatives, typed independently of vbi (NumPy)."""
    a = math.sqrt(2.0 / (beam.rhoA * beam.L))
    lam = m * math.pi / beam.L
    table = [lambda x: a * math.sin(lam * x), lambda x: a * lam * math.cos(lam * x),
             lambda x: -a * lam**2 * math.sin(lam * x), lambda x: -a * lam**3 * math.cos(lam * x),
             lambda x: a * lam**4 * math.sin(lam * x)]
    return table[order]


def _integral(beam, *factors):
    """∫_0^L Π φ_m^(order) dx by adaptive Gauss-Kronrod quadrature."""
    fs = [_phi(beam, m, order) for m, order in factors]
    # an absolute floor far below the integrand's scale, for integrals that vanish
    scale = beam.L * math.prod(math.sqrt(2 / (beam.rhoA * beam.L)) * (m * math.pi / beam.L)
                               ** order for m, order in factors)
    value, _ = quad(lambda x: math.prod(f(x) for f in fs), 0.0, beam.L, epsabs=1e-13 * scale,
                    epsrel=1e-13, limit=400)
    return value


def _sym_jkl(T):
    return sum(np.transpose(T, (0, *p)) for p in itertools.permutations((1, 2, 3))) / 6


def _sym_jk(T):
    return 0.5 * (T + np.transpose(T, (0, 2, 1, 3)))


def quadrature_tensors(model, n, beam):
    """Linear matrices and cubic tensors from the PDE of docs/MODEL.md section 2 (not integrated by
    parts), each integral done numerically."""
    idx = range(1, n + 1)
    EA, eta, P = beam.EA, beam.eta, beam.P
    M = np.array([[beam.rhoA * _integral(beam, (a, 0), (b, 0)) for b in idx] for a in idx])
    K = np.array([[_integral(beam, (a, 0), (b, 4)) * beam.EI + P * _integral(beam, (a, 0), (b, 2))
                   for b in idx] for a in idx])
    C = np.array([[eta * beam.EI * _integral(beam, (a, 0), (b, 4))
                   + beam.c_d * beam.rhoA * _integral(beam, (a, 0), (b, 0)) for b in idx]
                  for a in idx])
    K3 = np.zeros((n,) * 4)
    C3 = np.zeros((n,) * 4)
    if model == "local":
        # −(3/2)EA w_x² w_xx: coefficient of q_j q_k q_l is −(3/2)EA ∫φ_i φ_j' φ_k' φ_l''
        # −2ηEA w_x w_xx w_xt − ηEA w_x² w_xxt: of q_j q_k q̇_l,
        #     −2ηEA ∫φ_i φ_j' φ_k'' φ_l' − ηEA ∫φ_i φ_j' φ_k' φ_l''
        for a, b, c, d in itertools.product(idx, repeat=4):
            s = (a - 1, b - 1, c - 1, d - 1)
            K3[s] = -1.5 * EA * _integral(beam, (a, 0), (b, 1), (c, 1), (d, 2))
            C3[s] = (-2 * eta * EA * _integral(beam, (a, 0), (b, 1), (c, 2), (d, 1))
                     - eta * EA * _integral(beam, (a, 0), (b, 1), (c, 1), (d, 2)))
    elif model == "integrated":
        # −N(t) w_xx with N = (EA/2L)∫w_x² + (ηEA/L)∫w_x w_xt
        B = np.array([[_integral(beam, (a, 1), (b, 1)) for b in idx] for a in idx])
        A = np.array([[-_integral(beam, (a, 0), (b, 2)) for b in idx] for a in idx])
        K3 = EA / (2 * beam.L) * np.einsum("ij,kl->ijkl", A, B)
        C3 = eta * EA / beam.L * np.einsum("ij,kl->ijkl", A, B)
    return M, C, K, _sym_jkl(K3), _sym_jk(C3)


def _close(a, b, rel=1e-10):
    scale = max(np.max(np.abs(b)), 1e-300)
    assert np.max(np.abs(a - b)) <= rel * scale, np.max(np.abs(a - b)) / scale


@pytest.mark.parametrize("model", S.MODELS)
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_derived_arrays_match_quadrature_of_the_pde(model, n):
    sys = galerkin_system(model, n, ODD)
    M, C, K, K3, C3 = quadrature_tensors(model, n, ODD)
    _close(sys.mass, M)
    _close(sys.damping, C)
    _close(sys.stiffness, K)
    if model == "linear":
        assert not sys.K3.any() and not sys.C3.any()
    else:
        _close(sys.K3, K3)
        _close(sys.C3, C3)


def test_local_pde_is_the_papers_eq18():
    """−∂/∂x(F_N w_x) with the local axial force expands to the cubic terms of eq. (18)."""
    assert sp.simplify(S.beam_pde("local").doit() - S.paper_eq18()) == 0


def _on_grid(expr, n):
    return {(a, b, c, d): expr.subs({S.i: a, S.j: b, S.k: c, S.l: d})
            for a, b, c, d in itertools.product(range(1, n + 1), repeat=4)}


def test_local_tensor_equals_integration_by_parts_form_exactly():
    """Symmetrised PDE-form coefficient == (EA/2)∫φ_i'φ_j'φ_k'φ_l' for every index set,
    compared as exact SymPy expressions."""
    derived = _on_grid(S.derive("local").cubic_stiffness, 4)
    by_parts = _on_grid(S.local_tensor_by_parts(), 4)
    assert all(sp.simplify(derived[key] - by_parts[key]) == 0 for key in derived)


def test_four_cosine_closed_form():
    prod = sp.Mul(*[sp.cos(m * sp.pi * S.x / S.L) for m in (S.i, S.j, S.k, S.l)])
    closed = S.integrate_modes(prod)
    for key, value in _on_grid(closed, 5).items():
        count = sum(1 for s in itertools.product((1, -1), repeat=3)
                    if key[0] + s[0] * key[1] + s[1] * key[2] + s[2] * key[3] == 0)
        assert sp.simplify(value - S.L * count / 8) == 0
        assert sp.simplify(S.four_cosine_integral(*key) - S.L * count / 8) == 0


def test_integrate_modes_refuses_an_odd_sine_product():
    with pytest.raises(ValueError, match="closed form"):
        S.integrate_modes(sp.sin(S.i * sp.pi * S.x / S.L))


@pytest.mark.parametrize("model", ["local", "integrated"])
def test_cubic_stiffness_is_fully_symmetric(model):
    K3 = galerkin_system(model, 5, ODD).K3
    for p in itertools.permutations(range(4)):
        np.testing.assert_allclose(np.transpose(K3, p), K3, rtol=1e-13, atol=1e-13 * abs(K3).max())


def test_local_damping_tensor_is_2_eta_K():
    sys = galerkin_system("local", 5, ODD)
    np.testing.assert_allclose(sys.C3, 2 * ODD.eta * sys.K3, rtol=1e-13)
    assert sp.simplify(S.derive("local").cubic_damping
                       - 2 * S.eta * S.derive("local").cubic_stiffness) == 0


def test_integrated_placement_sparsity_and_c_equals_2_eta_k():
    K_place, C_place = S.integrated_tensor_placement()
    assert sp.simplify(C_place - 2 * S.eta * K_place) == 0
    expected = S.EA * (S.i * sp.pi / S.L) ** 2 * (S.k * sp.pi / S.L) ** 2 \
        * sp.KroneckerDelta(S.i, S.j) * sp.KroneckerDelta(S.k, S.l) / (2 * S.L * S.rhoA**2)
    n = 4
    expected_grid = _on_grid(expected, n)
    assert all(sp.simplify(v - expected_grid[key]) == 0 for key, v in _on_grid(K_place, n).items())
    Kp = np.zeros((n,) * 4)
    for (a, b, c, d), value in _on_grid(K_place, n).items():
        Kp[a - 1, b - 1, c - 1, d - 1] = float(value.subs(_values(ODD)))
    nonzero = {tuple(int(v) + 1 for v in idx) for idx in zip(*np.nonzero(Kp), strict=True)}
    assert nonzero == {(a, a, c, c) for a in range(1, n + 1) for c in range(1, n + 1)}
    sys = galerkin_system("integrated", n, ODD)
    _close(sys.K3, _sym_jkl(Kp), rel=1e-13)
    _close(sys.C3, _sym_jk(2 * ODD.eta * Kp), rel=1e-13)


def _values(beam):
    return dict(zip(S.PARAMETERS, beam.symbol_values(), strict=True))


def test_one_mode_local_over_integrated_is_three_halves():
    one = {S.i: 1, S.j: 1, S.k: 1, S.l: 1}
    ratio = S.derive("local").cubic_stiffness.subs(one) / \
        S.derive("integrated").cubic_stiffness.subs(one)
    assert sp.simplify(ratio) == sp.Rational(3, 2)
    assert galerkin_system("local", 1, ODD).K3[0, 0, 0, 0] / \
        galerkin_system("integrated", 1, ODD).K3[0, 0, 0, 0] == pytest.approx(1.5, rel=1e-14)


@pytest.mark.parametrize("model", ["local", "integrated"])
def test_quartic_form_is_four_times_the_stretching_energy_symbolically(model):
    U, _, q = S.stretching_energy(model, 3)
    total = S.tensor_quartic_form(S.derive(model).cubic_stiffness, q)
    assert sp.simplify(total - 4 * U) == 0


@pytest.mark.parametrize("model", ["local", "integrated"])
def test_stretching_energy_is_positive_and_matches_quadrature(model):
    """Σ K q q q q = 4U > 0 for random q (hardening), U by quadrature of w_x."""
    rng = np.random.default_rng(20170328)
    n = 5
    sys = galerkin_system(model, n, ODD)
    for _ in range(20):
        q = rng.normal(size=n) * 1e-2
        U = sys.quartic_energy(q)
        assert U > 0

        def wx(x, q=q):
            return sum(q[m] * _phi(ODD, m + 1, 1)(x) for m in range(n))

        if model == "local":
            ref = quad(lambda x, f=wx: ODD.EA * f(x) ** 4 / 8, 0, ODD.L, epsrel=1e-13)[0]
        else:
            s = quad(lambda x, f=wx: f(x) ** 2, 0, ODD.L, epsrel=1e-13)[0]
            ref = ODD.EA / (8 * ODD.L) * s**2
        assert U == pytest.approx(ref, rel=1e-10)


def test_cubic_jacobians_are_the_derivatives_of_the_cubic_force():
    rng = np.random.default_rng(1)
    for model in ("local", "integrated"):
        sys = galerkin_system(model, 4, TABLE2)
        q, qd = rng.normal(size=4) * 1e-2, rng.normal(size=4) * 1e-1
        dq, dqd = sys.cubic_jacobians(q, qd)
        h = 1e-7
        num_q = np.column_stack([(sys.cubic_force(q + h * e, qd) - sys.cubic_force(q - h * e, qd))
                                 / (2 * h) for e in np.eye(4)])
        num_qd = np.column_stack([(sys.cubic_force(q, qd + h * e) - sys.cubic_force(q, qd - h * e))
                                  / (2 * h) for e in np.eye(4)])
        _close(dq, num_q, rel=1e-6)
        _close(dqd, num_qd, rel=1e-6)


def test_frequencies_with_prestress():
    sys = galerkin_system("linear", 4, TABLE2)
    i = np.arange(1, 5)
    omega0 = (i * np.pi / 20.0) ** 2 * math.sqrt(TABLE2.EI / TABLE2.rhoA)
    np.testing.assert_allclose(sys.omega, omega0 * np.sqrt(1 - 0.2 / i**2), rtol=1e-13)
    # Kelvin-Voigt modal damping coefficient η ω_i0² (docs/MODEL.md section 2), not η ω_i²
    np.testing.assert_allclose(np.diag(sys.damping), TABLE2.eta * omega0**2, rtol=1e-13)


def test_modal_damping_ratio_adds_2_zeta_omega():
    beam = BeamConstants(L=20.0, rhoA=1500.0, EI=6.72e8, zeta=0.02)
    sys = galerkin_system("linear", 3, beam)
    np.testing.assert_allclose(np.diag(sys.damping), 2 * 0.02 * sys.omega, rtol=1e-14)


def test_mode_shapes_and_load_vector():
    sys = galerkin_system("linear", 3, TABLE2)
    x = np.array([0.0, 5.0, 10.0, 20.0])
    a = math.sqrt(2 / (1500.0 * 20.0))
    expected = a * np.sin(np.outer(x, [1, 2, 3]) * np.pi / 20.0)
    np.testing.assert_allclose(sys.phi(x), expected, atol=1e-15)
    np.testing.assert_allclose(sys.modal_load(10.0, 2.0), -2.0 * expected[2], atol=1e-15)
    assert not sys.modal_load(-1.0).any() and not sys.modal_load(20.5).any()
    # orthonormality with respect to ρA: ∫ρA φ_i φ_j dx = δ_ij (trapezoid on a fine grid)
    xs = np.linspace(0, 20, 20001)
    P = sys.phi(xs)
    gram = np.trapezoid(1500.0 * P[:, :, None] * P[:, None, :], xs, axis=0)
    np.testing.assert_allclose(gram, np.eye(3), atol=1e-7)


# ------------------------------------------------------------------ the half-car
def _spec_section3():
    """docs/MODEL.md section 3, typed line by line (residual = lhs − rhs)."""
    t = S.t
    u1, th, u2, u3 = (sp.Function(n)(t) for n in ("u1", "theta", "u2", "u3"))
    d1, d2 = sp.Function("d1")(t), sp.Function("d2")(t)
    s_r = u2 - (u1 - S.e1 * th)
    S_r = S.k1 * s_r + S.c1 * sp.diff(s_r, t)
    s_f = u3 - (u1 + S.e2 * th)
    S_f = S.k3 * s_f + S.c3 * sp.diff(s_f, t)
    delta1, delta2 = d1 - u2, d2 - u3
    F1 = S.k2 * delta1 + S.c2 * sp.diff(delta1, t)
    F2 = S.k4 * delta2 + S.c4 * sp.diff(delta2, t)
    return [S.m1 * u1.diff(t, 2) - (S_r + S_f - S.m1 * S.g),
            S.I1 * th.diff(t, 2) - (S.e2 * S_f - S.e1 * S_r),
            S.m2 * u2.diff(t, 2) - (-S_r + F1 - S.m2 * S.g),
            S.m3 * u3.diff(t, 2) - (-S_f + F2 - S.m3 * S.g)], (F1, F2)


def test_halfcar_equations_match_spec_section3_line_by_line():
    h = S.halfcar_equations()
    spec, (F1, F2) = _spec_section3()
    for derived, typed in zip(h.residuals, spec, strict=True):
        assert sp.simplify(derived - typed) == 0
    assert sp.simplify(h.tyre_forces[0] - F1) == 0
    assert sp.simplify(h.tyre_forces[1] - F2) == 0


def test_halfcar_matrices():
    h = S.halfcar_equations()
    assert h.M == sp.diag(S.m1, S.I1, S.m2, S.m3)
    assert h.K == h.K.T and h.C == h.C.T  # reciprocity of a passive linear vehicle
    assert h.K[0, :] == sp.Matrix([[S.k1 + S.k3, S.e2 * S.k3 - S.e1 * S.k1, -S.k1, -S.k3]])
    assert h.B == sp.Matrix([[0, 0], [0, 0], [S.k2, 0], [0, S.k4]])
    assert h.f_g == sp.Matrix([-S.m1 * S.g, 0, -S.m2 * S.g, -S.m3 * S.g])


def test_papers_inertial_contact_force_equals_the_tyre_force():
    """Eqs. (19)-(20) = k δ + c δ̇ whenever the body and axle equations hold: the difference
    is a combination of the equations' residuals."""
    h = S.halfcar_equations()
    r1, r2, r3, r4 = h.residuals
    ell = S.e1 + S.e2
    assert sp.simplify(h.inertial_forces[0] - h.tyre_forces[0]
                       - (r3 + (S.e2 * r1 - r2) / ell)) == 0
    assert sp.simplify(h.inertial_forces[1] - h.tyre_forces[1]
                       - (r4 + (S.e1 * r1 + r2) / ell)) == 0


@pytest.mark.parametrize("positions", [(8.0, 12.27), (-2.0, 2.27), (17.0, 21.27)])
def test_coupled_static_equilibrium_carries_the_static_axle_loads(positions):
    """Vehicle at rest on a linear beam: the coupled matrices are symmetric, and the
    static solution's tyre forces are the lever-rule axle loads (docs/MODEL.md section 6)."""
    case = load_case("table2")
    car, n = case.vehicle, 6
    sys = galerkin_system("linear", n, case.beam)
    cm = coupled_halfcar_matrices(sys, car, 0.0, positions)
    np.testing.assert_allclose(cm.K, cm.K.T, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(cm.C, cm.C.T, rtol=1e-12, atol=1e-9)
    X = np.linalg.solve(cm.K, cm.F)
    q, v = X[:n], X[n:]
    on = [0 <= xa <= 20.0 for xa in positions]
    w = [sys.phi(xa) @ q if o else 0.0 for xa, o in zip(positions, on, strict=True)]
    F1 = car.k2 * (w[0] - v[2])
    F2 = car.k4 * (w[1] - v[3])
    assert (F1, F2) == pytest.approx(car.static_axle_loads, rel=1e-10)
    # the beam carries exactly the loads of the wheels that are on it
    load = -(on[0] * F1 * sys.phi(positions[0]) + on[1] * F2 * sys.phi(positions[1]))
    np.testing.assert_allclose(sys.stiffness @ q, load, rtol=1e-9, atol=1e-12)


def test_coupled_matrices_include_the_convective_tyre_damping_term():
    """With V > 0 the tyre damper sees d/dt w(Vt, t) = w_t + V w_x: the beam-beam stiffness
    gains c V φ_i φ_j' (not symmetric)."""
    case = load_case("table2")
    sys = galerkin_system("linear", 3, case.beam)
    x = (6.0, 10.27)
    still = coupled_halfcar_matrices(sys, case.vehicle, 0.0, x)
    moving = coupled_halfcar_matrices(sys, case.vehicle, 15.0, x)
    car = case.vehicle
    expected = 15.0 * (car.c2 * np.outer(sys.phi(x[0]), sys.dphi(x[0]))
                       + car.c4 * np.outer(sys.phi(x[1]), sys.dphi(x[1])))
    np.testing.assert_allclose(moving.K[:3, :3] - still.K[:3, :3], expected, rtol=0,
                               atol=1e-12 * np.abs(moving.K).max())
