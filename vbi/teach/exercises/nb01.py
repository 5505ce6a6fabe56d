"""Exercises of notebook 01 (deriving the equations: from the beam PDE to the modal
equations)."""

from __future__ import annotations

import math

from vbi.teach.exercises import Exercise, Mistake, register

#: the span of exercise 01.2, m
SPAN_01_2 = 30.0
#: the midspan amplitude of exercise 01.3, m
W_01_3 = 0.10
#: the Winkler foundation modulus of exercise 01.5, N/m per metre of beam (N/m^2)
K_F_01_5 = 2.0e5


def _beam():
    from vbi.model.cases import load_case

    return load_case("table2").beam


def _system(model: str, n_modes: int = 1, beam=None):
    from vbi.model.galerkin import galerkin_system

    return galerkin_system(model, n_modes, _beam() if beam is None else beam)


# ------------------------------------------------------------------ 01.1: K_1111 by hand
def _k1111(model: str = "local") -> float:
    return float(_system(model).K3[0, 0, 0, 0])


def _k1111_wrong_cos4(integral_over_L: float) -> float:
    """K_1111 (local) with ∫cos⁴ = integral_over_L * L instead of 3L/8."""
    return _k1111() * integral_over_L / (3 / 8)


register(Exercise(
    id="01.1", title="the one-mode Duffing coefficient K1111 by hand", kind="derive",
    answer=_k1111, unit="1/(kg m^2 s^2)",
    rel_tol=0.01,
    tol_reason="a closed form evaluated by hand: only the rounding of pi and of the "
               "beam's constants, well below 1 %",
    hints=("Start from the weak form of section 1.2: K_ijkl = (EA/2) ∫ φ_i' φ_j' φ_k' φ_l' dx, "
           "with all four indices equal to 1.",
           "Differentiate the mass-normalised mode: φ_1' = sqrt(2/(ρA L)) (π/L) cos(πx/L); "
           "its fourth power brings (2/(ρA L))² (π/L)⁴.",
           "∫_0^L cos⁴(πx/L) dx is L/8 times the number of sign patterns with "
           "1 ± 1 ± 1 ± 1 = 0 (the table of section 1.3); use EA, ρA and L of Table 2."),
    mistakes=(
        Mistake(value=lambda: _k1111("integrated"),
                hint="that is the integrated model's coefficient, (EA/2L)(∫φ_1'²)²; the "
                     "local model keeps ∫φ_1'⁴, the integral of a fourth power",
                what="used the integrated (immovable-ends) model"),
        Mistake(value=lambda: _k1111_wrong_cos4(0.5),
                hint="∫cos⁴ is not L/2 (that is ∫cos²): count the sign patterns of "
                     "1 ± 1 ± 1 ± 1 = 0",
                what="took ∫cos⁴ = L/2"),
        Mistake(value=lambda: 2 * _k1111(),
                hint="the stretching force is ½ EA w_x²: did you drop the ½?",
                what="dropped the factor 1/2 of the axial force"),
    ),
    discussion="The number is tiny because q is in kg^1/2 m: compare K_1111 q² with ω_1² at "
               "the vehicle's static deflection (section 1.6). Then ask why the integrated "
               "model gives two thirds of it: (∫cos²)² = L²/4 against L ∫cos⁴ = 3L²/8.",
))


# ----------------------------------------------------- 01.2: Kelvin-Voigt ζ_1 at another span
def _zeta1(span: float = SPAN_01_2) -> float:
    beam = _beam().replace(L=span)
    return float(_system("linear", 1, beam).damping_ratios[0])


def _zeta1_parts(span: float = SPAN_01_2) -> tuple[float, float, float]:
    """(η, ω_10, ω_1) of the first mode at ``span`` (same section, same P/P_cr)."""
    beam = _beam().replace(L=span)
    omega10 = (math.pi / span) ** 2 * math.sqrt(beam.EI / beam.rhoA)
    return beam.eta, omega10, float(_system("linear", 1, beam).omega[0])


register(Exercise(
    id="01.2", title="the Kelvin–Voigt damping ratio of mode 1 on a longer span",
    kind="compute", answer=_zeta1, unit="",
    rel_tol=0.02,
    tol_reason="a formula evaluated by hand: the rounding of ω_10 and of sqrt(0.8) stays "
               "below 2 %",
    hints=("The Kelvin–Voigt term projects to the modal coefficient η ω_i0², and a modal "
           "coefficient C_ii means a damping ratio C_ii / (2 ω_i).",
           "ω_10 = (π/L)² sqrt(EI/ρA) has no prestress; ω_1 = ω_10 sqrt(1 − P/P_cr) has. "
           "Only L changes here.",
           "ζ_1 = η ω_10² / (2 ω_1) = η ω_10 / (2 sqrt(1 − P/P_cr)); at fixed section it "
           "falls like 1/L², so you can also scale the value printed in section 1.4."),
    mistakes=(
        Mistake(value=lambda: _zeta1(_beam().L) * _beam().L / SPAN_01_2,
                hint="the ratio does not scale like 1/L: ω_10 carries (π/L)²",
                what="scaled the Table 2 ratio by 1/L instead of 1/L²"),
        Mistake(value=lambda: (lambda e, w0, w1: e * w0 / 2)(*_zeta1_parts()),
                hint="you used η ω_10 / 2, the ratio without prestress: the prestress "
                     "lowers ω_1 but not the Kelvin–Voigt coefficient η ω_10²",
                what="ignored the prestress (ζ = η ω_10 / 2)"),
        Mistake(value=lambda: (lambda e, w0, w1: e * w1 / 2)(*_zeta1_parts()),
                hint="the Kelvin–Voigt coefficient is η ω_10², with the frequency "
                     "*without* prestress: prestress is not a viscoelastic stress",
                what="used η ω_1² / (2 ω_1) = η ω_1 / 2 with the prestressed frequency"),
        Mistake(value=lambda: 2 * _zeta1(),
                hint="a modal damping coefficient C means 2 ζ ω: did you forget the 2?",
                what="took ζ = C_11 / ω_1"),
        Mistake(value=lambda: 100 * _zeta1(),
                hint="give the ratio itself, not in per cent",
                what="gave the ratio in %"),
    ),
    discussion="With the same η the 30 m beam is damped much less than the 20 m one: η "
               "cannot stand for one material's damping over a range of spans (docs/MODEL.md "
               "section 8, point 5). Ask which bridges the paper's η suits.",
))


# ------------------------------------------------------- 01.3: the one-mode backbone
def _rise(model: str = "local", prestressed: bool = True, three_quarters: float = 0.75,
          amplitude: float = W_01_3) -> float:
    beam = _beam()
    s = _system(model, 1, beam)
    w2 = float(s.stiffness[0, 0]) if prestressed else (math.pi / beam.L) ** 4 * beam.EI / beam.rhoA
    A = amplitude / float(s.phi(beam.L / 2)[0])
    return 100.0 * (math.sqrt(1.0 + three_quarters * float(s.K3[0, 0, 0, 0]) * A**2 / w2) - 1.0)


def _rise_squared() -> float:
    """The rise of ω² instead of ω, in %."""
    return 100.0 * ((1.0 + _rise() / 100.0) ** 2 - 1.0)


register(Exercise(
    id="01.3", title="the frequency rise of the one-mode backbone", kind="compute",
    answer=_rise, unit="%",
    rel_tol=0.02,
    tol_reason="harmonic balance evaluated by hand or with the package: the rounding of "
               "φ_1(L/2) and of K_1111 stays below 2 % of the rise",
    hints=("Harmonic balance: ω²(A) = ω_1² + (3/4) K_1111 A², with A the amplitude of the "
           "modal coordinate q, not of the deflection.",
           "Convert the midspan amplitude: W = φ_1(L/2) A, φ_1(L/2) = sqrt(2/(ρA L)); use the "
           "prestressed ω_1² (the linear stiffness K_11 of the Table 2 beam).",
           "The answer is 100 (ω(A)/ω_1 − 1): take the square root of ω²(A)/ω_1² before "
           "subtracting 1."),
    mistakes=(
        Mistake(value=lambda: _rise("integrated"),
                hint="that is the integrated model; the exercise asks for the local one "
                     "(its K_1111 is 3/2 times larger)",
                what="used the integrated model's K_1111"),
        Mistake(value=lambda: _rise(three_quarters=1.0),
                hint="harmonic balance of q³ = A³ sin³ keeps only 3/4 of it in the first "
                     "harmonic",
                what="dropped the 3/4 of harmonic balance"),
        Mistake(value=_rise_squared,
                hint="that is the rise of ω², not of ω: take the square root",
                what="reported the rise of ω² (about twice the rise of ω)"),
        Mistake(value=lambda: _rise(prestressed=False),
                hint="the cubic term competes with the stiffness the beam really has: use "
                     "the prestressed ω_1², not ω_10²",
                what="used the frequency without prestress"),
    ),
    discussion="The rise grows like W²: compare with the table of section 1.6 (W/r) and "
               "with the vehicle's static deflection, where it is about 1 %. At which "
               "amplitude would the hardening double the frequency?",
))


# ----------------------------------------------- 01.4: the non-symmetric tyre-damper term
register(Exercise(
    id="01.4", title="why a moving damper adds a non-symmetric stiffness", kind="explain",
    answer=None,
    rubric="A full answer says: 1) the tyre damper acts on the total rate of the beam "
           "under the moving tyre, d/dt w(Vt, t) = w_t + V w_x; 2) the V w_x part is "
           "proportional to the modal displacements q_j (through the slope φ_j'), not to "
           "their rates, so it lands in the stiffness matrix, as c V φ_i(x_a) φ_j'(x_a); "
           "3) it is not symmetric because φ_i φ_j' ≠ φ_j φ_i' (the force is projected "
           "with the mode shape, the displacement enters through the slope): it has no "
           "potential energy, it is a non-conservative, circulatory term; 4) it vanishes "
           "for a standing vehicle (V = 0) or a tyre without damping (c = 0); it comes "
           "from the same total derivative along the moving contact that gives the moving "
           "mass of notebook 2 its terms 2V w_xt and V² w_xx.",
    discussion="Link to notebook 2: the moving mass has the same kind of terms, 2mVφφ'ᵀ "
               "and mV²φφ''ᵀ. Ask what a non-symmetric K means for energy: the contact can "
               "feed or drain energy, so the system is no longer conservative.",
))


# ------------------------------------------------------- 01.5: a Winkler foundation
def _parameters(beam) -> dict:
    from vbi.model import symbolic as S

    return dict(zip(S.PARAMETERS, (beam.L, beam.rhoA, beam.EI, beam.EA, beam.eta, beam.P,
                                   0.0), strict=True))


def _foundation_omega1(k_f: float = K_F_01_5) -> float:
    import sympy as sp

    from vbi.model import symbolic as S

    beam = _beam()
    kf = sp.Symbol("k_f", positive=True)
    forms = S.project(S.beam_pde("local") + kf * S.w(S.x, S.t), "local + foundation")
    K11 = forms.stiffness.subs({S.i: 1, S.j: 1}).subs(_parameters(beam)).subs(kf, k_f)
    return float(sp.sqrt(K11))


def _omega1(prestressed: bool = True) -> float:
    beam = _beam()
    if prestressed:
        return float(_system("linear", 1, beam).omega[0])
    return (math.pi / beam.L) ** 2 * math.sqrt(beam.EI / beam.rhoA)


register(Exercise(
    id="01.5", title="a Winkler foundation under the beam", kind="derive",
    answer=_foundation_omega1, unit="rad/s",
    rel_tol=0.01,
    tol_reason="a closed form evaluated by hand: only rounding, well below 1 %",
    hints=("Add k_f w to the left-hand side of the PDE and project it like the other "
           "terms: which power of q does it carry, and which coefficient does that feed?",
           "With mass-normalised modes ∫ φ_i k_f φ_j dx = (k_f/ρA) δ_ij: the foundation adds "
           "the same k_f/ρA to every ω_i².",
           "ω_1,new = sqrt(ω_1² + k_f/ρA), with the prestressed ω_1 of the Table 2 beam "
           "(S.project(S.beam_pde('local') + k_f S.w(S.x, S.t)) checks the projection)."),
    mistakes=(
        Mistake(value=lambda: _omega1() + K_F_01_5 / _beam().rhoA,
                hint="the foundation adds to the stiffness, i.e. to ω², not to ω",
                what="added k_f/ρA to ω_1 instead of ω_1²"),
        Mistake(value=lambda: math.sqrt(_omega1(False) ** 2 + K_F_01_5 / _beam().rhoA),
                hint="the Table 2 beam is prestressed: start from its ω_1, not from ω_10",
                what="forgot the prestress"),
        Mistake(value=lambda: math.sqrt(_omega1() ** 2 + K_F_01_5 / (_beam().rhoA * _beam().L)),
                hint="the modes are normalised by mass: ∫ρA φ_1² dx = 1, so ∫k_f φ_1² dx = "
                     "k_f/ρA, without a 1/L",
                what="divided k_f by the beam's total mass ρA L"),
        Mistake(value=lambda: math.sqrt(_omega1() ** 2 + K_F_01_5),
                hint="the modal equation is per unit modal mass: divide k_f by ρA",
                what="added k_f itself to ω_1²"),
    ),
    discussion="Only K_ij changes; the cubic tensors do not, because the foundation does "
               "not stretch the beam. The low modes feel it most relative to ω_i². Ask "
               "what a tensionless foundation (one that cannot pull) would do instead.",
))
