"""The derivation once per machine: the SymPy closed forms as generated NumPy code.

Scope: every function the solver evaluates from the symbolic derivation -- the Galerkin
coefficients of each beam model as functions of the mode indices and the beam constants,
the mode shapes and their derivatives, the paper's half-car coupling blocks (which
notebook 01 and the tests compare with the library's tyre map) -- is printed by
SymPy's ``lambdify`` into ``vbi/model/_generated.py``, a module committed with the package (the
pattern of pydy and sympy.physics code generation). A process then needs no SymPy at all
and no derivation (about 2 s of SymPy per model otherwise).

The file is checked, not trusted:

* its header records the SymPy version that wrote it and the SHA-256 of
  ``vbi/model/symbolic.py``; if the derivation's source has changed since, :func:`functions`
  warns once and derives in the process instead (regenerate with
  ``python -m vbi.model.codegen``);
* ``VBI_DERIVE=1`` forces the derivation in the process (the reference path);
* tests regenerate the file and compare it with the committed one (exactly, with the
  same SymPy version), and evaluate both paths on index grids (to 1e-13, any version).

Nothing here is imported by ``import vbi``; SymPy is imported only to derive or generate.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import os
import sys
import types
import warnings
from functools import cache
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
GENERATED = HERE / "_generated.py"
SYMBOLIC = HERE / "symbolic.py"

#: the Galerkin parts of each model, in the order of GalerkinSystem's arrays
PARTS = {"mass": "mass", "damping": "damping", "stiffness": "stiffness",
         "K3": "cubic_stiffness", "C3": "cubic_damping"}
#: the half-car coupling blocks, in the order of the kernel's flat output
BLOCKS = ("C_bb", "K_bb", "C_bv", "K_bv", "F_b", "C_vb", "K_vb", "M_vv", "C_vv", "K_vv",
          "F_v")


def kdelta(a, b):
    """Kronecker delta over index grids (SymPy's printer writes a scalar ``if``; the
    generated module prints its own copy, so that it imports nothing of vbi)."""
    return np.equal(a, b).astype(float)


_MODULES = [{"kdelta": kdelta}, "numpy"]


def source_hash() -> str:
    """SHA-256 of the derivation's source, ``vbi/model/symbolic.py``."""
    return hashlib.sha256(SYMBOLIC.read_bytes()).hexdigest()


def _definitions() -> tuple[dict[str, tuple[tuple, object]], list]:
    """``name -> (arguments, SymPy expression)`` for every generated function, and the
    half-car block layout ``[(block name, shape), ...]``. Imports SymPy and derives."""
    import sympy as sp

    from vbi.model import symbolic as S
    from vbi.model.options import MODELS

    defs: dict[str, tuple[tuple, object]] = {}
    two = (S.i, S.j, *S.PARAMETERS)
    four = (S.i, S.j, S.k, S.l, *S.PARAMETERS)
    for model in MODELS:
        forms = S.derive(model)
        for part, attr in PARTS.items():
            args = four if part in ("K3", "C3") else two
            expr = sp.sympify(getattr(forms, attr)).replace(sp.KroneckerDelta,
                                                             sp.Function("kdelta"))
            defs[f"{model}_{part}"] = (args, expr)
    phi = S.mode_shape(S.i)
    for order in (0, 1, 2):
        defs[f"mode_d{order}"] = ((S.i, S.x, S.L, S.rhoA), phi.diff(S.x, order))
    b = S.coupled_halfcar_blocks()
    phi_i, phi_j, dphi_j, r, dr = b.contact_symbols
    layout, exprs = [], []
    for name in BLOCKS:
        block = getattr(b, name)
        block = block if isinstance(block, sp.Matrix) else sp.Matrix([[block]])
        layout.append((name, tuple(block.shape)))
        exprs.extend(block)
    defs["halfcar_blocks"] = ((*phi_i, *phi_j, *dphi_j, *r, *dr, S.V,
                               *S.VEHICLE_PARAMETERS), exprs)
    return defs, layout


def _lambdified(defs) -> dict:
    import sympy as sp

    return {name: sp.lambdify(args, expr, modules=_MODULES)
            for name, (args, expr) in defs.items()}


def derive_functions() -> types.SimpleNamespace:
    """Every function derived and lambdified in this process (the reference path)."""
    defs, layout = _definitions()
    return types.SimpleNamespace(**_lambdified(defs), HALFCAR_LAYOUT=layout,
                                 origin="derived in this process")


def render() -> str:
    """The text of ``vbi/model/_generated.py``: each function as lambdify prints it."""
    import sympy as sp

    defs, layout = _definitions()
    functions = _lambdified(defs)
    bodies, names = [], set()
    for name, fn in functions.items():
        source = inspect.getsource(fn).replace("def _lambdifygenerated(", f"def {name}(", 1)
        tree = ast.parse(source)
        args = {a.arg for a in tree.body[0].args.args}
        names |= {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} - args
        bodies.append(source.rstrip() + "\n")
    names.discard("kdelta")
    unknown = sorted(n for n in names if not hasattr(np, n))
    if unknown:
        raise RuntimeError(f"generated code uses names outside NumPy: {unknown}")
    header = [
        '"""Generated by ``python -m vbi.model.codegen`` from vbi/model/symbolic.py: do not edit.',
        "",
        "Each function is SymPy's lambdify of one closed form (docs/MODEL.md sections 2-3);",
        "the argument order is the one of vbi.model.symbolic (mode indices, then PARAMETERS or",
        "the contact symbols, V and VEHICLE_PARAMETERS). vbi.model.codegen checks SOURCE_HASH",
        'against vbi/model/symbolic.py before using this module."""',
        "",
        "# ruff: noqa",
        f"from numpy import {', '.join(sorted(names | {'equal'}))}",
        "",
        "",
        "def kdelta(a, b):",
        '    """Kronecker delta over index grids (as vbi.model.codegen.kdelta)."""',
        "    return equal(a, b).astype(float)",
        "",
        f'SYMPY_VERSION = "{sp.__version__}"',
        f'SOURCE_HASH = "{source_hash()}"',
        f"HALFCAR_LAYOUT = {layout!r}",
        "",
    ]
    return "\n".join(header) + "\n" + "\n\n".join(bodies)


def write(path: Path = GENERATED) -> Path:
    path.write_text(render())
    return path


@cache
def functions() -> types.SimpleNamespace | types.ModuleType:
    """The generated functions if ``vbi/model/_generated.py`` matches the derivation's source;
    otherwise (or with ``VBI_DERIVE=1``) the same functions derived in this process."""
    if os.environ.get("VBI_DERIVE") == "1":
        return derive_functions()
    try:
        from vbi.model import _generated as gen
    except ImportError:
        gen = None
    if gen is not None and getattr(gen, "SOURCE_HASH", None) == source_hash():
        gen.origin = f"generated by SymPy {gen.SYMPY_VERSION} (vbi/model/_generated.py)"
        return gen
    from vbi.errors import VbiWarning

    warnings.warn("vbi/model/_generated.py does not match vbi/model/symbolic.py: deriving "
                  "with SymPy in this process (regenerate it: python -m vbi.model.codegen)",
                  VbiWarning,
                  stacklevel=2)
    return derive_functions()


GENERATED_VEHICLES = HERE.parent / "vehicles" / "_generated.py"


def render_vehicles() -> str:
    """The text of ``vbi/vehicles/_generated.py``: the equations of every library
    vehicle's structure as functions of its numbers (SymPy's lambdify), keyed by
    :func:`fingerprint`, with :func:`source_hash`."""
    import inspect

    import sympy as sp

    from vbi.vehicles.derivation import derive_parametric, fingerprint, structure
    from vbi.vehicles.derivation import source_hash as derivation_hash
    from vbi.vehicles.description import list_vehicles, load_vehicle

    lines = ['"""Generated by ``python -m vbi.model.codegen`` from vbi/vehicles/derivation.py and '
             'data/vehicles:', "do not edit.", "",
             "The matrices M, C, K, f_g and B of each library vehicle's structure as "
             "functions of its", "numbers (vbi.vehicles.derivation.numbers), printed by "
             "SymPy's lambdify, keyed by", 'vbi.vehicles.derivation.fingerprint."""', "",
             "# ruff: noqa", "from numpy import array", "",
             f'SOURCE_HASH = "{derivation_hash()}"', ""]
    table = []
    seen = set()

    for name in list_vehicles():
        v = load_vehicle(name)
        key = fingerprint(v)
        if key in seen:
            continue
        seen.add(key)
        dofs, params, exprs = derive_parametric(structure(v))
        fn = sp.lambdify(params, exprs, modules="numpy")
        text = inspect.getsource(fn).replace("def _lambdifygenerated(", f"def _{key}(", 1)
        lines += [f"# {name}", text.rstrip(), "", ""]
        table.append(f"    {key!r}: ({list(dofs)!r}, _{key}),  # {name}")
    lines += ["VEHICLES = {", *table, "}"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """``python -m vbi.model.codegen [--check]``: write vbi/model/_generated.py and
    vbi/vehicles/_generated.py, or (``--check``) exit 1 if either differs from what the
    derivations print now."""
    argv = sys.argv[1:] if argv is None else argv
    text = render()
    vehicles = render_vehicles()
    if "--check" in argv:
        same = GENERATED.exists() and GENERATED.read_text() == text
        same_v = GENERATED_VEHICLES.exists() and GENERATED_VEHICLES.read_text() == vehicles
        print("vbi/model/_generated.py is up to date" if same else
              "vbi/model/_generated.py differs: run python -m vbi.model.codegen")
        print("vbi/vehicles/_generated.py is up to date" if same_v else
              "vbi/vehicles/_generated.py differs: run python -m vbi.model.codegen")
        return 0 if same and same_v else 1
    GENERATED_VEHICLES.write_text(vehicles)
    GENERATED.write_text(text)
    print(f"wrote {GENERATED} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
