"""The equations of a described vehicle (:mod:`vbi.vehicles`), derived by SymPy from its
energies (docs/MODEL.md section 3.4): :func:`derive_symbolic` writes Lagrange's equations,
:func:`derive_parametric` takes the matrices once per structure, :func:`derive` evaluates them.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vbi.common import G, env_flag

if TYPE_CHECKING:  # a description is read through its fields only
    from vbi.vehicles.description import Vehicle


@dataclass(frozen=True)
class VehicleEquations:
    """``M q̈ + C q̇ + K q = f_g + Bᵀ (k d + c ḋ)`` (tyres included in ``C`` and ``K``),
    numbers in SI units."""

    dofs: tuple[str, ...]  #: names of the independent DOFs q
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f_g: np.ndarray  #: gravity, N (or N m)
    B: np.ndarray  #: tyre map (tyres x DOFs): y = B q
    k_tyre: np.ndarray  #: N/m per tyre
    c_tyre: np.ndarray  #: N s/m per tyre
    symbolic: object = field(repr=False, compare=False, default=None)


@dataclass(frozen=True)
class SymbolicVehicle:
    """The derivation's symbols and expressions (for the derivation notebook)."""

    q: tuple  #: the DOFs as functions of t
    T: object  #: kinetic energy
    U: object  #: potential energy of the springs (tyres with d = 0) and gravity
    D: object  #: Rayleigh dissipation function
    y: tuple  #: tyre point displacements
    equations: tuple  #: Lagrange's equations, each = 0, with d_a(t) under the tyres


def derive_symbolic(v: Vehicle) -> SymbolicVehicle:
    """Lagrange's equations of ``v`` in SymPy: ``d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ = 0`` with
    ``L = T − U``, the tyre springs and dampers acting on ``d_a(t) − y_a``."""
    import sympy as sp

    t = sp.Symbol("t")
    gs = sp.Float(G)
    q, z, th = [], {}, {}
    hitched = {h.rear: h for h in v.hitches}
    for b in v.bodies:
        if b.name not in hitched:
            z[b.name] = sp.Function(f"z_{identifier(b.name)}")(t)
            q.append(z[b.name])
        if b.pitch_inertia > 0:
            th[b.name] = sp.Function(f"theta_{identifier(b.name)}")(t)
            q.append(th[b.name])
    for b in v.bodies:  # a trailing body's bounce follows its hitch point on the leader
        if b.name in hitched:
            h = hitched[b.name]
            lead = z[h.front] + h.front_position * th.get(h.front, 0)
            z[b.name] = lead - h.rear_position * th.get(b.name, 0)
    gz, gth = {}, {}
    for g in v.groups:
        gz[g.name] = sp.Function(f"z_{identifier(g.name)}")(t)
        q.append(gz[g.name])
        if g.pitch_inertia > 0:
            gth[g.name] = sp.Function(f"theta_{identifier(g.name)}")(t)
            q.append(gth[g.name])
    inertia = [(b.mass, z[b.name]) for b in v.bodies]
    inertia += [(b.pitch_inertia, th[b.name]) for b in v.bodies if b.name in th]
    inertia += [(g.mass, gz[g.name]) for g in v.groups]
    inertia += [(g.pitch_inertia, gth[g.name]) for g in v.groups if g.name in gth]
    T = sum(sp.Rational(1, 2) * m * x.diff(t) ** 2 for m, x in inertia)
    U = sum(b.mass * gs * z[b.name] for b in v.bodies)
    U += sum(g.mass * gs * gz[g.name] for g in v.groups)
    D = sp.S.Zero
    for g in v.groups:
        if g.body is None:
            continue
        s = gz[g.name] - (z[g.body] + g.position * th.get(g.body, 0))
        U += sp.Rational(1, 2) * g.stiffness * s ** 2
        D += sp.Rational(1, 2) * g.damping * s.diff(t) ** 2
    y = []
    for g in v.groups:
        for tyre in g.tyres:
            ya = gz[g.name] + tyre.position * gth.get(g.name, 0)
            da = sp.Function(f"d_{len(y) + 1}")(t)
            delta = da - ya
            U += sp.Rational(1, 2) * tyre.stiffness * delta ** 2
            D += sp.Rational(1, 2) * tyre.damping * delta.diff(t) ** 2
            y.append(ya)
    # each DOF's equation from the energy terms that hold it (a term is one part's: a
    # pass over the whole Lagrangian per DOF made a large vehicle's derivation quadratic)
    terms = [(e, 1) for e in sp.Add.make_args(T)] + [(e, -1) for e in sp.Add.make_args(U)]
    terms += [(e, 0) for e in sp.Add.make_args(D)]
    holding = {qi: [] for qi in q}
    for term in terms:
        for qi in term[0].atoms(sp.core.function.AppliedUndef) & holding.keys():
            holding[qi].append(term)
    eqs = tuple(sp.expand(sum((sign * e.diff(qi.diff(t)).diff(t) - sign * e.diff(qi)
                               if sign else e.diff(qi.diff(t))) for e, sign in holding[qi]))
                for qi in q)
    return SymbolicVehicle(tuple(q), T, U, D, tuple(y), eqs)


def identifier(name: str) -> str:
    """The name of a part in the names of its DOFs (``z_rear_axle``)."""
    return "".join(c if c.isalnum() else "_" for c in name)


#: the numbers of each part of a description, in the order the derivation's parameters
#: are numbered (:func:`numbers`)
_FIELDS = {"bodies": ("mass", "pitch_inertia"),
           "groups": ("position", "mass", "pitch_inertia", "stiffness", "damping"),
           "tyres": ("position", "stiffness", "damping"),
           "hitches": ("front_position", "rear_position")}


def _numbered(v: Vehicle):
    """``(part, field name)`` of every number of a description, in the order of
    :func:`numbers`."""
    for b in v.bodies:
        yield from ((b, f) for f in _FIELDS["bodies"])
    for g in v.groups:
        yield from ((g, f) for f in _FIELDS["groups"])
        yield from ((t, f) for t in g.tyres for f in _FIELDS["tyres"])
    for h in v.hitches:
        yield from ((h, f) for f in _FIELDS["hitches"])


def numbers(v: Vehicle) -> list[float]:
    """Every number of a description, in a fixed order: bodies, groups (each followed by
    its tyres), hitches."""
    return [getattr(part, f) for part, f in _numbered(v)]


def _with_numbers(v: Vehicle, values) -> Vehicle:
    """``v`` with its numbers (in the order of :func:`numbers`) replaced by ``values``
    (numbers or SymPy symbols)."""
    it = iter(values)

    def part(x, kind, **extra):
        return replace(x, **{f: next(it) for f in _FIELDS[kind]}, **extra)

    bodies = tuple(part(b, "bodies") for b in v.bodies)
    groups = []
    for g in v.groups:
        head = {f: next(it) for f in _FIELDS["groups"]}
        groups.append(replace(g, **head, tyres=tuple(part(t, "tyres") for t in g.tyres)))
    hitches = tuple(part(h, "hitches") for h in v.hitches)
    return replace(v, name="", description="", source="", bodies=bodies,
                   groups=tuple(groups), hitches=hitches, aliases=(), dof_aliases=())


def structure(v: Vehicle) -> Vehicle:
    """What the form of the equations depends on: the parts, their names and which of
    their numbers are zero (a zero pitch inertia is no pitch DOF, a zero damper no
    damping term); every other number is a parameter of the derivation."""
    return _with_numbers(v, [float(x != 0.0) for x in numbers(v)])


def fingerprint(v: Vehicle) -> str:
    """SHA-256 (16 hex digits) of a description's :func:`structure`: the key of its
    generated equations."""
    return hashlib.sha256(repr(structure(v)).encode()).hexdigest()[:16]


def source_hash() -> str:
    """SHA-256 of this module, whose :func:`derive_symbolic` the generated equations of
    ``vbi/vehicles/_generated.py`` come from."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


@cache
def derive(v: Vehicle) -> VehicleEquations:
    """The numbers of ``M, C, K, f_g`` and the tyre map of ``v``: the equations of its
    structure (:func:`derive_parametric`) evaluated at its numbers, from
    ``vbi/vehicles/_generated.py`` while that file matches this module, else derived in the
    process once per structure (``VBI_DERIVE=1``: always derived)."""
    return _evaluate(v, *_equations(structure(v)))


def derive_numbers(v: Vehicle) -> VehicleEquations:
    """:func:`derive` with the equations derived in this process (the reference path),
    with the SymPy derivation attached (``symbolic``)."""
    return _evaluate(v, *_derived_function(structure(v)), derive_symbolic(v))


def _evaluate(v: Vehicle, dofs, fn, symbolic=None) -> VehicleEquations:
    """The equations ``fn`` of ``v``'s structure at its numbers, read-only."""
    M, C, K, f_g, B = (np.array(a, dtype=float).reshape(np.shape(a)) for a in fn(*numbers(v)))
    k, c = (np.array([getattr(t, f) for t in v.tyres]) for f in ("stiffness", "damping"))
    out = VehicleEquations(dofs, M, C, K, f_g.ravel(), B, k, c, symbolic)
    for a in (out.M, out.C, out.K, out.f_g, out.B, out.k_tyre, out.c_tyre):
        a.setflags(write=False)
    return out


@cache
def _equations(shape: Vehicle):
    """``(dofs, function of the numbers)`` of a structure: generated, or derived."""
    if not env_flag("VBI_DERIVE"):
        try:
            from vbi.vehicles import _generated as gen
        except ImportError:
            gen = None
        key = hashlib.sha256(repr(shape).encode()).hexdigest()[:16]
        if gen is not None and gen.SOURCE_HASH == source_hash() and key in gen.VEHICLES:
            dofs, fn = gen.VEHICLES[key]
            return tuple(dofs), fn
    return _derived_function(shape)


@cache
def _derived_function(shape: Vehicle):
    import sympy as sp

    dofs, params, exprs = derive_parametric(shape)
    return dofs, sp.lambdify(params, exprs, modules="numpy")


def derive_parametric(shape: Vehicle):
    """``(dofs, parameters, [M, C, K, f_g, B])``: the matrices of a structure
    (:func:`structure`) as SymPy expressions of its nonzero numbers ``p0, p1, ...``
    (in the order of :func:`numbers`; a zero stays zero)."""
    import sympy as sp

    flags = numbers(shape)
    params = sp.symbols(f"p0:{len(flags)}", real=True)
    symbols = [p if f else 0.0 for p, f in zip(params, flags, strict=True)]
    # masses, inertias, stiffnesses and dampers are positive: `> 0` tests stay decidable
    positive = {p: sp.Symbol(p.name, positive=True) for p in params}
    symbols = [positive[s] if s != 0.0 and "position" not in f else s
               for s, (_, f) in zip(symbols, _numbered(shape), strict=True)]
    s = derive_symbolic(_with_numbers(shape, symbols))
    t = sp.Symbol("t")
    n = len(s.q)
    acc, vel, pos = (sp.symbols(f"_{c}0:{n}") for c in "avx")
    rep = {qi.diff(t, 2): acc[i] for i, qi in enumerate(s.q)}
    rep |= {qi.diff(t): vel[i] for i, qi in enumerate(s.q)}
    plain = {qi: pos[i] for i, qi in enumerate(s.q)}
    d_funcs = sorted({f for e in s.equations for f in e.atoms(sp.Function)
                      if str(f.func).startswith("d_")}, key=lambda f: int(str(f.func)[2:]))
    d_rep = {f.diff(t): sp.Symbol(f"_dd{k}") for k, f in enumerate(d_funcs)}
    d_plain = {f: sp.Symbol(f"_d{k}") for k, f in enumerate(d_funcs)}
    every = rep | d_rep | plain | d_plain  # xreplace: a derivative is matched before its function
    flat = [sp.expand(e.xreplace(every)) for e in s.equations]

    unknowns = {*acc, *vel, *pos, *d_rep.values(), *d_plain.values()}
    linear = [_linear(e, unknowns) for e in flat]

    def coeffs(syms):
        return sp.Matrix([[row.get(x, sp.S.Zero) for x in syms] for row in linear])

    f_g = -sp.Matrix([row.get(None, sp.S.Zero) for row in linear])
    B = sp.Matrix([[row.get(x, sp.S.Zero) for x in pos]
                   for row in (_linear(sp.expand(ya).xreplace(plain), set(pos)) for ya in s.y)])
    back = {v: k for k, v in positive.items()}
    exprs = [m.xreplace(back) for m in (coeffs(acc), coeffs(vel), coeffs(pos), f_g, B)]
    return tuple(str(qi.func) for qi in s.q), params, exprs


def _linear(e, unknowns) -> dict:
    """The coefficients of an expanded expression linear in ``unknowns``, ``{unknown:
    coefficient}`` (``None``: the term without one), read in one pass over its terms (as
    ``Expr.coeff`` would give them, without a pass per unknown)."""
    import sympy as sp

    out = {}
    for term in sp.Add.make_args(e):
        x = next((f for f in sp.Mul.make_args(term) if f in unknowns), None)
        out[x] = out.get(x, sp.S.Zero) + (term if x is None else term / x)
    return out
