"""Independent finite-element check with OpenSeesPy: a corotational beam.

The simply supported beam of a case as ``elasticBeamColumn`` elements with the
``Corotational`` transformation (``linear``: the small-displacement one), ends pinned and
horizontally immovable (``axial_fixed``: every node, the ``local`` model's kinematics);
undamped, no prestress. Static midspan load-deflection, and a moving force as consistent
nodal loads (Newmark average acceleration, Newton). Needs the extra ``[fe]`` (openseespy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi.errors import VbiInputError


def opensees():
    """Import OpenSeesPy, or explain what is missing."""
    try:
        import openseespy.opensees as ops
    except ImportError as exc:  # not installed
        raise VbiInputError("the FE check needs openseespy: pip install 'vbi-workbook[fe]'"
                            ) from exc
    except RuntimeError as exc:  # installed, but its shared library cannot load
        raise VbiInputError("openseespy is installed but cannot load; on Debian/Ubuntu it needs "
                            "the BLAS/LAPACK runtime: apt-get install libblas3 liblapack3") from exc
    return ops


@dataclass(frozen=True)
class FEBeam:
    """The beam to mesh: span L (m), E (Pa), A (m^2), I (m^4), rhoA (kg/m)."""

    L: float
    E: float
    A: float
    I: float  # noqa: E741
    rhoA: float
    elements: int = 40
    axial_fixed: bool = False  #: fix the horizontal displacement at every node
    linear: bool = False  #: small-displacement (Linear) transformation: no stretching

    @classmethod
    def from_beam(cls, beam, **kw) -> FEBeam:
        return cls(L=beam.L, E=beam.E, A=beam.A, I=beam.I, rhoA=beam.rhoA, **kw)

    @property
    def mid_node(self) -> int:
        if self.elements % 2:
            raise VbiInputError(f"elements = {self.elements} must be even (a node at midspan)")
        return self.elements // 2


def _build(ops, fe: FEBeam):
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    h = fe.L / fe.elements
    for k in range(fe.elements + 1):
        ops.node(k, k * h, 0.0)
    ops.fix(0, 1, 1, 0)
    ops.fix(fe.elements, 1, 1, 0)
    if fe.axial_fixed:
        for k in range(1, fe.elements):
            ops.fix(k, 1, 0, 0)
    ops.geomTransf("Linear" if fe.linear else "Corotational", 1)
    for k in range(fe.elements):
        ops.element("elasticBeamColumn", k, k, k + 1, fe.A, fe.E, fe.I, 1, "-mass", fe.rhoA,
                    "-cMass")
    return h


def _solver(ops, tol: float = 1e-10):
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", tol, 50)
    ops.algorithm("Newton")


def static_midspan(fe: FEBeam, loads) -> np.ndarray:
    """Midspan deflection (m, positive up) under downward midspan forces ``loads`` (N),
    applied in sequence by load control."""
    ops = opensees()
    _build(ops, fe)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(fe.mid_node, 0.0, -1.0, 0.0)  # unit force; the load factor is the force
    _solver(ops)
    out, previous = [], 0.0
    for F in loads:
        ops.integrator("LoadControl", float(F) - previous)
        ops.analysis("Static")
        if ops.analyze(1) != 0:
            raise VbiInputError(f"OpenSees static analysis failed at F = {F:g} N")
        previous = float(F)
        out.append(ops.nodeDisp(fe.mid_node, 2))
    ops.wipe()
    return np.array(out)


def _hermite(xi: float, h: float) -> tuple[float, float, float, float]:
    """Consistent nodal loads (v_i, θ_i, v_j, θ_j) of a unit force at local ξ in [0, 1]."""
    return (1 - 3 * xi**2 + 2 * xi**3, h * xi * (1 - xi) ** 2, 3 * xi**2 - 2 * xi**3,
            -h * xi**2 * (1 - xi))


def moving_force_midspan(fe: FEBeam, F: float, V: float, t: np.ndarray) -> np.ndarray:
    """Midspan deflection history (m, positive up) under a downward force ``F`` (N) moving
    at ``V`` (m/s) from x = 0 at t = 0, on the uniform time grid ``t`` (s, from 0)."""
    ops = opensees()
    h = _build(ops, fe)
    dt = float(t[1] - t[0])
    ops.timeSeries("Constant", 1)
    _solver(ops)
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    w = np.zeros(len(t))
    for step in range(1, len(t)):
        x = V * t[step]
        if ops.getPatterns():
            ops.remove("loadPattern", 1)
        if 0.0 <= x <= fe.L:
            e = min(int(x / h), fe.elements - 1)
            vi, ti, vj, tj = _hermite((x - e * h) / h, h)
            ops.pattern("Plain", 1, 1)
            ops.load(e, 0.0, -F * vi, -F * ti)
            ops.load(e + 1, 0.0, -F * vj, -F * tj)
        if ops.analyze(1, dt) != 0:
            raise VbiInputError(f"OpenSees transient analysis failed at t = {t[step]:g} s")
        w[step] = ops.nodeDisp(fe.mid_node, 2)
    ops.wipe()
    return w
