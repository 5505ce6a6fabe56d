"""NumPy arrays of the Galerkin system, generated from the SymPy derivation.

Scope: the closed forms of :mod:`vbi.model.symbolic` (NumPy functions from
:mod:`vbi.model.codegen`) evaluated for ``n`` modes and for given contact positions, cached
in memory. Conventions (docs/MODEL.md sections 1-2): displacements positive upward;
mass-normalised modes ``φ_i(x) = sqrt(2/(ρA L)) sin(iπx/L)``; the modal equation of section
2.3, ``K_ijkl`` symmetric in ``j, k, l``, ``C_ijkl`` in ``j, k``. Array index 0 is mode 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from vbi.errors import ParameterError, VbiInputError
from vbi.model.options import MAX_MODES, MODELS, check_choice, check_damping
from vbi.model.params import Beam, G, HalfCar, check_rule, to_number


@dataclass(frozen=True)
class BeamConstants:
    """The numbers a beam equation needs (SI units), with its damping model.

    Damping (docs/MODEL.md section 2.5): ``"kelvin-voigt"`` (default, the paper's) projected
    from the PDE, cubic ``C_ijkl`` included; ``"modal"``, ``C = diag(2 ζ ω_i)``, and
    ``"rayleigh"``, ``C = a M + b K`` fitted on :meth:`omega` at the ``rayleigh_modes``: modal
    assumptions, ``eta`` unused, ``C_ijkl = 0``.
    """

    L: float  #: span, m (> 0)
    #: mass per length, kg/m (> 0); for an equation already divided by ρA (Example 1) use
    #: rhoA = 1 and EI = EI/ρA
    rhoA: float
    EI: float  #: bending stiffness, N m^2 (> 0)
    EA: float = 0.0  #: axial stiffness, N (>= 0; only the nonlinear models use it)
    eta: float = 0.0  #: Kelvin-Voigt constant, s (>= 0)
    P: float = 0.0  #: axial compression, N (< P_cr = π² EI / L²; negative is tension)
    c_d: float = 0.0  #: external viscous damping per unit ρA, 1/s (>= 0): modal coefficient c_d
    #: modal damping ratio of every mode, in [0, 1): modal coefficient 2 ζ ω_i (Example 2),
    #: added to the Kelvin-Voigt and c_d damping; only with damping = "kelvin-voigt"
    zeta: float = 0.0
    damping: str = "kelvin-voigt"  #: "kelvin-voigt", "modal" or "rayleigh"
    #: ζ of "modal" and "rayleigh", in [0, 1), required by them; None for "kelvin-voigt"
    damping_ratio: float | None = None
    #: the two fitted modes of "rayleigh" (distinct, >= 1, stored sorted; None means (1, 2));
    #: None for the other models
    rayleigh_modes: tuple[int, int] | None = None

    def __post_init__(self):
        rules = {"L": "positive", "rhoA": "positive", "EI": "positive", "EA": "nonnegative",
                 "eta": "nonnegative", "P": None, "c_d": "nonnegative", "zeta": "unit_interval"}
        for name, rule in rules.items():
            value = to_number(name, getattr(self, name))
            if rule:
                check_rule(name, value, rule)
            object.__setattr__(self, name, value)
        P_cr = math.pi**2 * self.EI / self.L**2
        if self.P >= P_cr:
            raise ParameterError("P", self.P, f"below the Euler buckling load P_cr = "
                                 f"{P_cr:.6g} N", "the beam has buckled")
        damping, ratio, modes = check_damping(self.damping, self.damping_ratio,
                                              self.rayleigh_modes)
        if damping != "kelvin-voigt" and self.zeta:
            raise ParameterError("zeta", self.zeta, f"0 with damping = '{damping}'",
                                 "the modal ratio is then damping_ratio; two ratios would "
                                 "add up")
        object.__setattr__(self, "damping_ratio", ratio)
        object.__setattr__(self, "rayleigh_modes", modes)

    def omega(self, i) -> np.ndarray:
        """Circular frequency of mode(s) ``i`` with prestress, rad/s:
        ``sqrt((EI λ⁴ − P λ²) / ρA)``, ``λ = iπ/L`` (the diagonal of the linear modal
        stiffness, for any ``i``, kept or not)."""
        lam = np.asarray(i, dtype=float) * math.pi / self.L
        return np.sqrt((self.EI * lam**4 - self.P * lam**2) / self.rhoA)

    def modal_damping(self, stiffness: np.ndarray) -> np.ndarray:
        """The ``"modal"`` or ``"rayleigh"`` damping matrix for the linear modal
        ``stiffness`` (n, n), 1/s; zeros for ``"kelvin-voigt"`` (whose damping is
        projected from the PDE)."""
        n = stiffness.shape[0]
        if self.damping == "modal":
            return np.diag(2.0 * self.damping_ratio * np.sqrt(np.diag(stiffness)))
        if self.damping == "rayleigh":
            a, b = self.rayleigh_coefficients()
            return a * np.eye(n) + b * stiffness
        return np.zeros((n, n))

    def rayleigh_coefficients(self) -> tuple[float, float]:
        """``(a, b)`` of Rayleigh damping ``C = a M + b K``, 1/s and s (``damping =
        "rayleigh"`` only): the ratio ζ at both ``rayleigh_modes``."""
        if self.damping != "rayleigh":
            raise VbiInputError(f"damping = '{self.damping}' has no Rayleigh coefficients")
        wi, wj = (float(self.omega(m)) for m in self.rayleigh_modes)
        return (2.0 * self.damping_ratio * wi * wj / (wi + wj),
                2.0 * self.damping_ratio / (wi + wj))

    @classmethod
    def from_beam(cls, beam: Beam, *, c_d: float = 0.0, zeta: float = 0.0,
                  damping: str = "kelvin-voigt", damping_ratio: float | None = None,
                  rayleigh_modes: tuple[int, int] | None = None) -> BeamConstants:
        """From a :class:`~vbi.model.params.Beam` (Table 2 names) and a damping model."""
        return cls(L=beam.L, rhoA=beam.rhoA, EI=beam.EI, EA=beam.EA, eta=beam.eta, P=beam.P,
                   c_d=c_d, zeta=zeta, damping=damping, damping_ratio=damping_ratio,
                   rayleigh_modes=rayleigh_modes)

    def symbol_values(self) -> tuple[float, ...]:
        """Values in the order of :data:`vbi.model.symbolic.PARAMETERS`
        ``(L, rhoA, EI, EA, eta, P, c_d)``. ``eta`` is 0 unless the damping model is
        Kelvin-Voigt (the other models do not use it)."""
        eta = self.eta if self.damping == "kelvin-voigt" else 0.0
        return (self.L, self.rhoA, self.EI, self.EA, eta, self.P, self.c_d)


def _functions():
    """The generated (or derived) functions of :mod:`vbi.model.codegen`."""
    from vbi.model.codegen import functions

    return functions()


def _lambdified(model: str):
    """The closed forms of ``model``: functions of (i, j[, k, l], parameters)."""
    from vbi.model.codegen import PARTS

    return {part: getattr(_functions(), f"{model}_{part}") for part in PARTS}


def _grid(n: int, dims: int):
    idx = np.arange(1, n + 1, dtype=float)
    return np.meshgrid(*([idx] * dims), indexing="ij")


def _full(value, shape):
    return np.broadcast_to(np.asarray(value, dtype=float), shape).copy()


@dataclass(frozen=True, eq=False)
class GalerkinSystem:
    """Modal matrices and cubic tensors of one beam model with ``n_modes`` sine modes."""

    model: str
    n_modes: int
    beam: BeamConstants
    mass: np.ndarray = field(repr=False)  #: (n, n), the identity
    #: (n, n): the beam's damping model (:class:`BeamConstants`), plus c_d and 2 ζ ω_i
    damping: np.ndarray = field(repr=False)
    stiffness: np.ndarray = field(repr=False)  #: (n, n), ω_i² with prestress
    #: (n, n, n, n): coefficient of q_j q_k q_l in row i; zero for "linear"
    K3: np.ndarray = field(repr=False)
    #: (n, n, n, n): coefficient of q_j q_k q̇_l in row i; zero for "linear" and for the
    #: modal and Rayleigh damping models
    C3: np.ndarray = field(repr=False)

    @property
    def omega(self) -> np.ndarray:
        """Circular frequencies with prestress, rad/s, shape (n,)."""
        return np.sqrt(np.diag(self.stiffness))

    @property
    def damping_ratios(self) -> np.ndarray:
        """Linear modal damping ratios ``C_ii / (2 ω_i)``, dimensionless, shape (n,)."""
        return np.diag(self.damping) / (2.0 * self.omega)

    @property
    def is_linear(self) -> bool:
        return not np.any(self.K3) and not np.any(self.C3)

    # ---------------------------------------------------------------- mode shapes
    def _modes(self, x, order: int) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        i = np.arange(1, self.n_modes + 1, dtype=float)
        f = getattr(_functions(), f"mode_d{order}")  # φ_i and its derivatives, (i, x, L, rhoA)
        return _full(f(i, x[..., None], self.beam.L, self.beam.rhoA), (*x.shape, self.n_modes))

    def phi(self, x) -> np.ndarray:
        """φ_i(x), shape ``x.shape + (n,)``, 1/sqrt(kg)."""
        return self._modes(x, 0)

    def dphi(self, x) -> np.ndarray:
        """φ_i'(x), shape ``x.shape + (n,)``."""
        return self._modes(x, 1)

    def ddphi(self, x) -> np.ndarray:
        """φ_i''(x), shape ``x.shape + (n,)``."""
        return self._modes(x, 2)

    def modal_load(self, x_c: float, force: float = 1.0) -> np.ndarray:
        """Generalised force of a **downward** point force ``force`` (N) at ``x_c``:
        ``−force φ_i(x_c)``, zero off the beam; shape (n,)."""
        if not 0.0 <= x_c <= self.beam.L:
            return np.zeros(self.n_modes)
        return -force * self.phi(x_c)

    # ---------------------------------------------------------------- cubic terms
    def cubic_force(self, q, qd) -> np.ndarray:
        """``Σ K_ijkl q_j q_k q_l + Σ C_ijkl q_j q_k q̇_l``, shape (n,)."""
        return (np.einsum("ijkl,j,k,l->i", self.K3, q, q, q)
                + np.einsum("ijkl,j,k,l->i", self.C3, q, q, qd))

    def cubic_jacobians(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """Consistent tangents ``(∂N/∂q, ∂N/∂q̇)`` of :meth:`cubic_force`, each (n, n)."""
        dq = 3.0 * np.einsum("ijkl,k,l->ij", self.K3, q, q)
        dq += 2.0 * np.einsum("ijkl,k,l->ij", self.C3, q, qd)  # C symmetric in j, k
        return dq, np.einsum("ijkl,j,k->il", self.C3, q, q)

    def cubic_terms(self, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(N, ∂N/∂q, ∂N/∂q̇)`` together, by reshaped matrix products (the solver's hot
        path; the same numbers as :meth:`cubic_force` and :meth:`cubic_jacobians`)."""
        n = self.n_modes
        Kr, Cr, Ct = self._flat
        T2 = ((Kr @ q).reshape(n * n, n) @ q).reshape(n, n)  # Σ_kl K_ijkl q_k q_l
        U2 = ((Cr @ qd).reshape(n * n, n) @ q).reshape(n, n)  # Σ_kl C_ijkl q_k q̇_l
        dqd = ((Ct @ q).reshape(n * n, n) @ q).reshape(n, n)  # Σ_jk C_ijkl q_j q_k
        return T2 @ q + U2 @ q, 3.0 * T2 + 2.0 * U2, dqd

    @cached_property
    def _flat(self):
        """K3 and C3 reshaped for :meth:`cubic_terms` (computed once)."""
        n = self.n_modes
        return (self.K3.reshape(n**3, n), self.C3.reshape(n**3, n),
                np.ascontiguousarray(self.C3.transpose(0, 3, 1, 2)).reshape(n**3, n))

    def quartic_energy(self, q) -> float:
        """Stretching energy ``U = ¼ Σ K_ijkl q_i q_j q_k q_l`` (J), valid because
        ``Σ K q q q q = 4U`` for both nonlinear models (docs/MODEL.md section 2)."""
        return 0.25 * float(np.einsum("ijkl,i,j,k,l->", self.K3, q, q, q, q))


def galerkin_system(model: str, n_modes: int, beam: BeamConstants | Beam, *,
                    c_d: float = 0.0, zeta: float = 0.0) -> GalerkinSystem:
    """Arrays of the Galerkin system of ``model`` with ``n_modes`` modes (cached: the same
    arguments return the same read-only :class:`GalerkinSystem`).

    ``model`` is a beam model of docs/MODEL.md section 2, ``n_modes`` 1..50. ``beam`` is a
    :class:`BeamConstants`, or a :class:`~vbi.model.params.Beam` converted with ``c_d``
    (external viscous damping, 1/s), ``zeta`` (modal damping ratio) and Kelvin-Voigt damping
    (for another model give ``BeamConstants.from_beam(beam, damping=..., ...)``).
    """
    check_choice("model", model, MODELS)
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) \
            or not 1 <= n_modes <= MAX_MODES:
        raise ParameterError("n_modes", n_modes, f"an integer from 1 to {MAX_MODES}")
    if isinstance(beam, Beam):
        beam = BeamConstants.from_beam(beam, c_d=c_d, zeta=zeta)
    if not isinstance(beam, BeamConstants):
        raise VbiInputError(f"beam must be a vbi.model.params.Beam or a BeamConstants, not "
                            f"{type(beam).__name__}")
    return _build(model, int(n_modes), beam)


@lru_cache(maxsize=256)
def _build(model: str, n: int, beam: BeamConstants) -> GalerkinSystem:
    f, p = _lambdified(model), beam.symbol_values()
    I2, J2 = _grid(n, 2)
    I4, J4, K4, L4 = _grid(n, 4)
    # damping from the PDE: Kelvin-Voigt and c_d (eta is 0 in p for modal/rayleigh: C3 = 0)
    mass, stiffness, damping = (_full(f[part](I2, J2, *p), (n, n))
                                for part in ("mass", "stiffness", "damping"))
    if beam.damping != "kelvin-voigt":
        damping += beam.modal_damping(stiffness)
    if beam.zeta:
        damping += np.diag(2.0 * beam.zeta * np.sqrt(np.diag(stiffness)))
    K3, C3 = (_full(f[part](I4, J4, K4, L4, *p), (n,) * 4) for part in ("K3", "C3"))
    for a in (mass, damping, stiffness, K3, C3):
        a.setflags(write=False)
    return GalerkinSystem(model, n, beam, mass, damping, stiffness, K3, C3)


def clear_caches() -> None:
    """Forget every derivation and array (for benchmarks of the cold path)."""
    from vbi.model import codegen
    from vbi.model import symbolic as S

    for fn in (_build, codegen.functions, S.derive, S.halfcar_equations,
               S.coupled_halfcar_blocks):
        fn.cache_clear()


def halfcar_values(car: HalfCar) -> tuple[float, ...]:
    """Vehicle parameters in the order of :data:`vbi.model.symbolic.VEHICLE_PARAMETERS`."""
    return (car.m1, car.I1, car.e1, car.e2, car.m2, car.m3, car.k1, car.k2, car.k3,
            car.k4, car.c1, car.c2, car.c3, car.c4, G)


@dataclass(frozen=True)
class CoupledMatrices:
    """``M Ẍ + C Ẋ + K X + N = F`` with ``X = (q_1..q_n, u1, θ, u2, u3)``; ``N`` is the
    beam's cubic force (:meth:`GalerkinSystem.cubic_force`), not included. Arrays carry
    any leading axes of the inputs (e.g. one per time step): ``M`` is (..., n+4, n+4),
    ``F`` is (..., n+4)."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    F: np.ndarray


def coupled_halfcar_matrices(system: GalerkinSystem, car: HalfCar, V: float,
                             x_contacts, road=(0.0, 0.0), road_slope=(0.0, 0.0),
                             tyre_scale=(1.0, 1.0)) -> CoupledMatrices:
    """Assemble the coupled matrices from the generated blocks.

    ``system``'s linear modal matrices are included, its cubic terms not. ``V``: speed, m/s
    (in the total rate ``ẇ + V w_x`` a tyre sees). ``x_contacts``: rear and front tyre
    positions, m, floats or arrays of one shape (a tyre outside ``[0, L]`` is on the rigid
    approach); ``road``, ``road_slope``: height (m) and slope dr/dx under each tyre, of the
    same shapes; ``tyre_scale``: factor on each tyre's stiffness and damping (0: in the air).
    """
    n = system.n_modes
    x1, x2 = (np.asarray(xa, dtype=float) for xa in x_contacts)
    shape = np.broadcast(x1, x2).shape
    on = [((xa >= 0.0) & (xa <= system.beam.L)).astype(float)[..., None] for xa in (x1, x2)]
    phi = [o * system.phi(xa) for o, xa in zip(on, (x1, x2), strict=True)]
    dphi = [o * system.dphi(xa) for o, xa in zip(on, (x1, x2), strict=True)]
    # every element of every block of vbi.model.symbolic.coupled_halfcar_blocks, in one call
    layout, kernel = _functions().HALFCAR_LAYOUT, _functions().halfcar_blocks
    vals = list(halfcar_values(car))
    s1, s2 = (np.asarray(s, dtype=float)[..., None, None] for s in tyre_scale)
    vals[7], vals[11] = car.k2 * s1, car.c2 * s1  # k2, c2
    vals[9], vals[13] = car.k4 * s2, car.c4 * s2  # k4, c4
    r = [np.asarray(v, dtype=float)[..., None, None] for v in (*road, *road_slope)]
    out = kernel(phi[0][..., :, None], phi[1][..., :, None], phi[0][..., None, :],
                 phi[1][..., None, :], dphi[0][..., None, :], dphi[1][..., None, :],
                 *r, V, *vals)
    # every element broadcast to (*shape, n, n) and stacked once: E[e] is element e of the
    # kernel's flat output (blocks in layout order, each block row-major)
    full = np.empty((*shape, n, n))
    E = np.stack(np.broadcast_arrays(*(np.asarray(e, dtype=float) for e in out), full)[:-1])
    sizes = [rows * cols for _, (rows, cols) in layout]
    at = {name: slice(sum(sizes[:m]), sum(sizes[:m + 1])) for m, (name, _) in enumerate(layout)}
    N = n + 4
    M, C, K = (np.zeros((*shape, N, N)) for _ in range(3))
    F = np.zeros((*shape, N))
    M[..., :n, :n] = system.mass
    F[..., :n] = E[at["F_b"]][0][..., :, 0]
    for name, target, modal in (("C", C, system.damping), ("K", K, system.stiffness)):
        target[..., :n, :n] = modal + E[at[f"{name}_bb"]][0]
        # beam rows, vehicle columns: element m is a column over the modes; vehicle rows,
        # beam columns: a row over the modes
        target[..., :n, n:] = np.moveaxis(E[at[f"{name}_bv"]][..., :, 0], 0, -1)
        target[..., n:, :n] = np.moveaxis(E[at[f"{name}_vb"]][..., 0, :], 0, -2)
    F[..., n:] = np.moveaxis(E[at["F_v"]][..., 0, 0], 0, -1)
    for name, target in (("M_vv", M), ("C_vv", C), ("K_vv", K)):
        target[..., n:, n:] = np.moveaxis(E[at[name]][..., 0, 0], 0, -1).reshape(*shape, 4, 4)
    return CoupledMatrices(M, C, K, F)
