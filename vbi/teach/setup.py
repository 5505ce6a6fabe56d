"""Check your setup: what a student or an instructor reads before a lab starts (the first
code cell of ``00_start_here``, and ``python -m vbi.teach.setup``).

One line each: Python, where vbi is imported from, which loop integrates (the C kernel or
the NumPy reference loop, and why), one Table 2 crossing timed (what a widget update
computes), whether the widgets and OpenSeesPy (notebook 10) are there. A line starting
with ``!`` says what to do; docs/troubleshooting.md has the rest.
"""

from __future__ import annotations

import sys
import time
from importlib import metadata

#: a widget update should answer within this, s (docs/troubleshooting.md)
WIDGET_BUDGET = 0.5


def lines() -> list[str]:
    """The setup, one line a fact (``!`` in front of what needs doing)."""
    import vbi
    from vbi.solve import backends
    from vbi.solve.solver import simulate

    out = [f"Python {sys.version.split()[0]}"
           + ("" if sys.version_info >= (3, 10) else " ! vbi needs Python 3.10 or newer"),
           f"vbi {vbi.__version__} from {vbi.__path__[0]}"]
    lib, why = (None, "VBI_KERNEL=numpy") if backends.kernel_choice() == "numpy" else \
        backends._kernel()
    out.append("integrator: the C kernel" if lib is not None else
               f"integrator: the NumPy reference loop (the same numbers, slower): {why}")
    simulate("table2", t_end=0.05)  # the first run loads what every run shares
    start = time.perf_counter()
    simulate("table2")
    took = time.perf_counter() - start
    out.append(f"one Table 2 crossing (a widget update): {took:.2f} s"
               + ("" if took < WIDGET_BUDGET else
                  f" ! over {WIDGET_BUDGET} s: the apps will lag; see docs/troubleshooting.md"))
    try:
        out.append(f"ipywidgets {metadata.version('ipywidgets')} (the apps)")
    except metadata.PackageNotFoundError:
        out.append("ipywidgets missing ! the apps will not run: make install")
    from vbi.errors import VbiInputError
    from vbi.studies.fe import opensees

    try:
        opensees()
        out.append(f"openseespy {metadata.version('openseespy')} (notebook 10's FE beam)")
    except VbiInputError as exc:
        out.append(f"openseespy ! {exc} (notebook 10's FE beam only)")
    return out


def check_setup() -> None:
    """Print :func:`lines`."""
    print("\n".join(lines()))


if __name__ == "__main__":
    check_setup()
