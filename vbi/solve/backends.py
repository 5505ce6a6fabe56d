"""Where the step loop runs: the C kernel, or the NumPy reference (docs/MODEL.md section 5).

One table, :data:`RUN_FIELDS`, is printed as the C ``struct run`` that ``vbi/solve/kernel.c``
reads and becomes the :mod:`ctypes` structure this module fills; Newmark's constants
(:data:`GAMMA`, :data:`BETA`) are printed into the C source from here too.

* The library is built on first use into ``$VBI_CACHE_DIR`` (default: ``__pycache__`` next
  to this file if writable, else ``~/.cache/vbi``), named by the SHA-256 of its source and
  the compiler command, and renamed into place; then its size and SHA-256 are recorded
  beside it (``.sha256``, renamed in after it). Flags keep IEEE arithmetic
  (``-O2 -ffp-contract=off``: no fused multiply-adds, no fast-math).
* A cached library is loaded only if it matches its record, and used only if it exports
  ``run`` and ``static_crossing``; any other file there (truncated, another library, random
  bytes, no record) is rebuilt once, with one warning.
* Without a kernel -- no C compiler (``$CC``, else ``cc``), a ``$CC`` that is not a command
  line, a compiler that fails or takes more than :data:`BUILD_TIMEOUT` (``python -m
  vbi.solve.backends`` builds without that bound) -- the NumPy reference loop of
  :mod:`vbi.solve.newmark` runs instead (the same numbers, slower), with one notice per
  process saying why; the engine ``"c"`` is then an error saying why. ``$VBI_KERNEL`` is
  ``auto`` (or unset) or ``numpy`` (the reference loop, no notice), anything else refused
  (:func:`kernel_choice`, its one reader).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import warnings
from functools import cache
from pathlib import Path

import numpy as np

from vbi.errors import VbiInputError, VbiWarning

GAMMA, BETA = 0.5, 0.25  #: Newmark average acceleration (docs/MODEL.md section 5)
#: the residual the kernel returns for a singular linear system
SINGULAR = -2.0
#: the loops :func:`vbi.solve.newmark.newmark` can run on: ``"compiled"`` the C kernel where it
#: can be built (else the NumPy loop), ``"c"`` the C kernel or an error, ``"numpy"``
ENGINES = ("compiled", "c", "numpy")
HERE = Path(__file__).resolve().parent
SOURCE = HERE / "kernel.c"
FLAGS = ("-O2", "-ffp-contract=off", "-std=c99", "-fPIC", "-shared")

#: every field of ``struct run``: (name, C type). ``K0`` the beam's modal stiffness (n x
#: n); ``Mb, Cb, Kb, Fb`` the coupled system's matrices without its tyres (N x N, N);
#: ``Bptr, Bcol, Bval`` the tyre map ``B`` row by row (its nonzeros); ``kt, ct`` the tyres'
#: stiffness and damping; ``P, D`` (count, tyres, n) mode values and slopes under the
#: tyres, ``R, S, U, V`` (count, tyres) road height, slope, the tyre's velocity along x
#: and its speed; ``J, C, K, F`` the matrices of each step of a problem without tyres;
#: ``h`` the step ending at each k; ``X, Xd, Xdd, iters, flags`` the histories written.
RUN_FIELDS = (
    ("N", "int"), ("n", "int"), ("nblocks", "int"), ("blocks", "const int *"),
    ("tyres", "int"), ("coupled", "int"), ("nonlinear", "int"), ("unilateral", "int"),
    ("start", "int"), ("count", "int"), ("max_iter", "int"), ("tol", "double"),
    ("K0", "const double *"), ("Mb", "const double *"), ("Cb", "const double *"),
    ("Kb", "const double *"), ("Fb", "const double *"), ("Bptr", "const int *"),
    ("Bcol", "const int *"),
    ("Bval", "const double *"), ("kt", "const double *"), ("ct", "const double *"),
    ("P", "const double *"), ("D", "const double *"), ("R", "const double *"),
    ("S", "const double *"), ("U", "const double *"), ("V", "const double *"),
    ("J", "const double *"), ("C", "const double *"), ("K", "const double *"),
    ("F", "const double *"), ("K3", "const double *"), ("C3", "const double *"),
    ("h", "const double *"), ("X", "double *"), ("Xd", "double *"), ("Xdd", "double *"),
    ("iters", "int64_t *"), ("flags", "double *"),
)
_SCALARS = {"int": ctypes.c_int, "double": ctypes.c_double, "int64_t": ctypes.c_int64}
_NUMPY = {"int": np.intc, "double": np.float64, "int64_t": np.int64}
#: the ctypes type of each C type of RUN_FIELDS (any pointer an address: ctypes checks none)
_CTYPES = {kind: ctypes.c_void_p if kind.endswith("*") else _SCALARS[kind]
           for _, kind in RUN_FIELDS}


class RunArgs(ctypes.Structure):
    """``struct run`` of ``vbi/solve/kernel.c`` (from :data:`RUN_FIELDS`)."""

    _fields_ = [(name, _CTYPES[kind]) for name, kind in RUN_FIELDS]


def header() -> str:
    """The C definitions ``vbi/solve/kernel.c`` reads: the constants and ``struct run``."""
    fields = "\n".join(f"    {kind}{'' if kind.endswith('*') else ' '}{name};"
                       for name, kind in RUN_FIELDS)
    return (f"#include <stdint.h>\n#define BETA {BETA!r}\n#define GAMMA {GAMMA!r}\n"
            f"#define SINGULAR_RES ({SINGULAR!r})\nstruct run {{\n{fields}\n}};\n")


def source() -> str:
    """The C source compiled: :func:`header`, then ``vbi/solve/kernel.c``."""
    return header() + SOURCE.read_text()


#: per field: the C type a pointer points to (None: a number), whether C writes it
_FILL = {name: (kind.replace("const ", "").rstrip(" *") if kind.endswith("*") else None,
                not kind.startswith("const") and kind.endswith("*"))
         for name, kind in RUN_FIELDS}


def fill(**values) -> tuple[RunArgs, list]:
    """A :class:`RunArgs` from NumPy arrays and numbers (missing pointers are NULL); the
    list keeps the arrays (C-contiguous copies where needed) alive while C runs."""
    if unknown := set(values) - _FILL.keys():
        raise ValueError(f"unknown kernel fields: {sorted(unknown)}")
    args, keep = RunArgs(), []
    for name, value in values.items():
        if value is None:
            continue
        base, written = _FILL[name]
        if base is not None:
            array = np.ascontiguousarray(value, dtype=_NUMPY[base])
            if written and array is not value:
                raise ValueError(f"{name}: the kernel writes it in place; pass a "
                                 f"C-contiguous {base} array")
            keep.append(array)
            value = array.ctypes.data
        setattr(args, name, value)
    return args, keep


#: the values of ``$VBI_KERNEL``: ``auto`` (or unset) the C kernel where it can be built,
#: ``numpy`` the reference loop
KERNELS = ("auto", "numpy")
#: seconds a run waits for the compiler: a build of kernel.c takes 0.22-0.25 s here (cc -O2,
#: gcc 12), five at once on 2 cores 0.63 s; past this bound the NumPy loop runs instead
BUILD_TIMEOUT = 5.0


def kernel_choice() -> str:
    """``$VBI_KERNEL``, checked (one of :data:`KERNELS`): every reader goes through here."""
    choice = os.environ.get("VBI_KERNEL", "auto")
    if choice not in KERNELS:
        raise VbiInputError(f"VBI_KERNEL = {choice!r}: 'auto' (the C kernel where it can "
                            f"be built) or 'numpy' (the reference loop), or unset")
    return choice


class _NoKernel(Exception):
    """Why there is no C kernel here, in words for the notice or the error."""


def _compiler() -> list[str]:
    value = os.environ.get("CC", "") or "cc"
    try:
        cc = shlex.split(value)
    except ValueError as exc:
        raise _NoKernel(f"$CC = {value!r} is not a command ({exc}); set $CC to a C "
                        f"compiler") from None
    if not cc or shutil.which(cc[0]) is None:
        raise _NoKernel(f"no C compiler for the C kernel ({value!r} not found); install a "
                        f"C compiler (cc, or set $CC)")
    return cc


def _cache_dir() -> Path:
    if env := os.environ.get("VBI_CACHE_DIR"):
        if len(os.fsencode(env)) > 3000:  # the system's path limit is 4096 bytes
            raise _NoKernel(f"VBI_CACHE_DIR is {len(env):,} characters long, more than a "
                            f"path may be; give a shorter folder")
        return Path(env).absolute()  # dlopen reads a bare name as a library to search for
    local = HERE / "__pycache__"
    try:
        local.mkdir(exist_ok=True)
        if os.access(local, os.W_OK):
            return local
    except OSError:
        pass
    return Path.home() / ".cache" / "vbi"


def library_path(cc: list[str] | None = None) -> Path | None:
    """Where the library for this source and compiler lives (built or not); ``None``
    without a compiler."""
    try:
        cc = cc or _compiler()
        folder = _cache_dir()
    except _NoKernel:
        return None
    digest = hashlib.sha256("\0".join([source(), *cc, *FLAGS]).encode()).hexdigest()[:16]
    return folder / f"vbi_kernel-{digest}.so"


#: a library larger than this is not the kernel (it is about 30 kB)
MAX_LIBRARY_BYTES = 16 * 2**20


def _digest(path: Path) -> str:
    """What the record beside a library holds: its size and SHA-256 (read in pieces, at
    most :data:`MAX_LIBRARY_BYTES`: a larger file gets a record no library matches)."""
    sha, size = hashlib.sha256(), 0
    with open(path, "rb") as f:
        while (piece := f.read(2**20)) and size <= MAX_LIBRARY_BYTES:
            sha.update(piece)
            size += len(piece)
    return f"{size} {sha.hexdigest()}\n" if size <= MAX_LIBRARY_BYTES else "too large\n"


def _build(path: Path, cc: list[str]) -> None:
    name = f"the C compiler {shlex.join(cc)!r}"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            src, out = Path(tmp) / "vbi_kernel.c", Path(tmp) / path.name
            src.write_text(source())
            # stderr to a file, not a pipe: a child the compiler leaves behind (a cache
            # daemon) may hold the pipe open long after the compiler has ended
            with open(Path(tmp) / "stderr", "w+", errors="replace") as log:
                proc = subprocess.Popen([*cc, *FLAGS, "-o", str(out), str(src), "-lm"],
                                        stdout=subprocess.DEVNULL, stderr=log,
                                        start_new_session=True)
                try:
                    proc.wait(timeout=BUILD_TIMEOUT)
                finally:
                    if proc.poll() is None:  # timed out or interrupted: its children too
                        os.killpg(proc.pid, signal.SIGKILL) if hasattr(os, "killpg") else \
                            proc.kill()
                        proc.wait()
                log.seek(0)
                err = log.read(4096)
            if proc.returncode != 0 or not out.is_file() or out.is_symlink():
                first = (err.strip().splitlines() or [""])[0][:200]
                raise _NoKernel(f"{name} failed on the C kernel (exit {proc.returncode}"
                                f"{': ' + first if first else ''})")
            _loads_elsewhere(out, name)
            record = out.with_suffix(".sha256")
            record.write_text(_digest(out))
            # atomic: another process sees the old file or the new one; the record last
            os.replace(out, path)
            os.replace(record, path.with_suffix(".sha256"))
    except subprocess.TimeoutExpired:
        raise _NoKernel(f"{name} did not build the C kernel within {BUILD_TIMEOUT:g} s; "
                        f"`python -m vbi.solve.backends` builds it without a time "
                        f"limit") from None
    except OSError as exc:
        raise _NoKernel(f"cannot build the C kernel into {path.parent} with {name}: "
                        f"{exc.strerror or exc}") from None


def _loads_elsewhere(lib: Path, name: str) -> None:
    """A new library is loaded first in a child process, with its functions looked up: a
    library that kills the process that loads it (a sanitizer's runtime, a wrong
    architecture) then costs a warning, not this run."""
    probe = ("import ctypes, sys; lib = ctypes.CDLL(sys.argv[1]); lib.run; "
             "lib.static_crossing")
    try:
        done = subprocess.run([sys.executable, "-c", probe, str(lib)], capture_output=True,
                              text=True, errors="replace", timeout=BUILD_TIMEOUT)
    except subprocess.TimeoutExpired:
        raise _NoKernel(f"the C kernel built by {name} does not load within "
                        f"{BUILD_TIMEOUT:g} s") from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or [""])[-1][:200]
        raise _NoKernel(f"the C kernel built by {name} does not load (exit "
                        f"{done.returncode}{': ' + last if last else ''})")


def _verified(path: Path) -> bool:
    """Whether ``path`` is the library this process (or another) built: its size and
    SHA-256 are those recorded beside it after the build."""
    try:
        record, lib = path.with_suffix(".sha256"), os.stat(path)
        if not (stat.S_ISREG(lib.st_mode) and stat.S_ISREG(os.stat(record).st_mode)
                and os.stat(record).st_size < 256):  # not a pipe, a device, a huge file
            return False
        size, _, _ = record.read_bytes().partition(b" ")
        return size == str(lib.st_size).encode() and record.read_text() == _digest(path)
    except (OSError, UnicodeDecodeError):
        return False


@cache
def _kernel() -> tuple[ctypes.CDLL | None, str]:
    """The kernel, or ``None`` and why not. A cached file is loaded only if it matches its
    record; else (truncated, another library, random bytes, no record) it is rebuilt, once."""
    try:
        _cache_dir()  # its own refusal, if any, said here
        path = library_path(cc := _compiler())
        record = path.with_suffix(".sha256")
        if not _verified(path):
            for name in (path, record):
                if os.path.isdir(name) and not os.path.islink(name):  # os.replace cannot
                    raise _NoKernel(f"{name} is a folder where the C kernel's cache keeps a "
                                    f"file: remove it, or set VBI_CACHE_DIR to another folder")
            stale, recorded = os.path.lexists(path), os.path.lexists(record)
            try:
                _build(path, cc)
            except _NoKernel as exc:  # one line: what was wrong and why it stays so
                if stale:
                    raise _NoKernel(f"the cached C kernel {path} is not the library recorded "
                                    f"at its build, and rebuilding it failed: {exc}") from None
                raise
            if stale:
                why = (f"was not the library recorded at its build (size and SHA-256 in "
                       f"{record.name})" if recorded else "had no record of its build (a "
                       "run found it would not load)")
                warnings.warn(f"the cached C kernel {path} {why}: rebuilt it", VbiWarning,
                              stacklevel=4)
            built = True
        else:
            built = False
        try:
            lib = _load(path)
        except OSError as exc:  # a forged record over no library at all: rebuilt at once
            if built:
                raise _NoKernel(f"the C kernel {path} does not load ({exc})") from None
            path.unlink(missing_ok=True)
            record.unlink(missing_ok=True)
            _build(path, cc)
            lib = _load(path)
            warnings.warn(f"the cached C kernel {path} did not load ({exc}): rebuilt it",
                          VbiWarning, stacklevel=4)
        except AttributeError as exc:  # another library loaded under the name: next run
            record.unlink(missing_ok=True)
            raise _NoKernel(f"the C kernel {path} does not load ({exc}); the next run "
                            f"rebuilds it") from None
    except _NoKernel as exc:
        return None, str(exc)
    lib.run.argtypes = [ctypes.POINTER(RunArgs), ctypes.POINTER(ctypes.c_double)]
    lib.static_crossing.argtypes = [ctypes.POINTER(RunArgs)]
    return lib, ""


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.run.restype = lib.static_crossing.restype = ctypes.c_int
    return lib


def load():
    """The kernel as a :class:`ctypes.CDLL` with typed functions, or ``None`` when it
    cannot be built here or ``VBI_KERNEL=numpy`` asks for the reference loop."""
    return None if kernel_choice() == "numpy" else _kernel()[0]


_NOTICED = False


def backend(engine: str = "compiled"):
    """The C library for ``engine`` (see :data:`ENGINES`), or ``None`` for the NumPy
    reference loop (one notice per process when ``"compiled"`` finds no kernel)."""
    global _NOTICED
    choice = kernel_choice()
    if engine not in ENGINES:
        raise VbiInputError(f"engine = {engine!r}: one of {', '.join(map(repr, ENGINES))}")
    if engine == "numpy":
        return None
    lib = load()
    if lib is None and engine == "c":
        why = "VBI_KERNEL=numpy is set" if choice == "numpy" else _kernel()[1]
        raise VbiInputError(f"engine = 'c': no C kernel here: {why}")
    if lib is None and not _NOTICED and choice != "numpy":
        warnings.warn(f"{_kernel()[1]}: the NumPy reference loop integrates instead (the "
                      f"same numbers, several times slower)", VbiWarning, stacklevel=3)
        _NOTICED = True
    return lib


def run(lib, **values) -> tuple[int, float]:
    """Run the kernel's loop on the given fields; ``(-1, 0)`` or ``(failing step,
    residual)`` (``SINGULAR`` for a singular linear system)."""
    args, _keep = fill(**values)
    res = ctypes.c_double(0.0)
    k = lib.run(ctypes.byref(args), ctypes.byref(res))
    return k, res.value


def static_crossing(lib, K, K3, F, q, tol=1e-12, max_iter=50) -> int:
    """``K q + Σ K3_ijkl q_j q_k q_l = F[t]`` at every load position, in place in ``q``
    (linear solutions on entry); -1, or the first position that failed."""
    args, _keep = fill(n=q.shape[1], count=q.shape[0], K0=K, K3=K3, F=F, X=q, tol=tol,
                       max_iter=max_iter)
    return lib.static_crossing(ctypes.byref(args))


if __name__ == "__main__":  # python -m vbi.solve.backends: build the kernel, no time limit
    BUILD_TIMEOUT = None
    raise SystemExit(print(library_path()) if _kernel()[0] else f"no C kernel: {_kernel()[1]}")
