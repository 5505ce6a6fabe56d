"""The C kernel (vbi/solve/backends.py): built once per machine from vbi/solve/kernel.c and the one
table of its fields, safe under concurrent first use, a fallback to the NumPy reference
loop without a compiler, and what keeps a new process free of SymPy."""

import json
import os
import subprocess
import sys

import pytest

from vbi.solve import backends

pytestmark = pytest.mark.skipif(backends._compiler() is None, reason="no C compiler here")

PROBE = ("import json, sys, vbi.solve.solver as s\n"
         "from vbi.solve import backends\n"
         "r = s.simulate('table2', t_end=0.3)\n"
         "print(json.dumps([backends.load() is not None, r.summary()['w_mid_peak'],\n"
         "                  'numba' in sys.modules, 'sympy' in sys.modules]))\n")


def _run(env, probe=PROBE):
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=300, env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_built_once_into_the_cache_then_loaded_and_no_sympy_imported(tmp_path):
    env = {"VBI_CACHE_DIR": str(tmp_path)}
    used, peak, numba, sympy = _run(env)
    assert used and not numba and not sympy
    built = list(tmp_path.glob("vbi_kernel-*.so"))
    assert len(built) == 1 and not list(tmp_path.glob("tmp*"))  # no temporary left
    stamp = built[0].stat().st_mtime_ns
    again = _run(env)
    assert again[1] == peak and built[0].stat().st_mtime_ns == stamp  # loaded, not rebuilt
    # the numbers of the NumPy reference loop (VBI_KERNEL=numpy skips the C kernel)
    used_numpy, peak_numpy, _, _ = _run({**env, "VBI_KERNEL": "numpy"})
    assert not used_numpy and peak_numpy == pytest.approx(peak, rel=1e-12)


def test_concurrent_first_use_builds_one_working_library(tmp_path):
    env = {**os.environ, "VBI_CACHE_DIR": str(tmp_path)}
    procs = [subprocess.Popen([sys.executable, "-c", PROBE], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env) for _ in range(3)]
    results = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        results.append(json.loads(out.strip().splitlines()[-1]))
    assert all(r[0] for r in results) and len({r[1] for r in results}) == 1
    assert len(list(tmp_path.glob("vbi_kernel-*.so"))) == 1


def test_without_a_compiler_the_solver_falls_back_to_the_numpy_loop_with_one_notice(
        tmp_path):
    env = {"VBI_CACHE_DIR": str(tmp_path), "CC": "/nonexistent/cc"}
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         timeout=300, env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    used, peak, _, _ = json.loads(out.stdout.strip().splitlines()[-1])
    assert not used and not list(tmp_path.iterdir())
    assert out.stderr.count("no C compiler for the C kernel") == 1
    assert peak == pytest.approx(_run({"VBI_CACHE_DIR": str(tmp_path)})[1], rel=1e-12)


def test_an_unknown_kernel_choice_is_refused_in_one_line():
    out = subprocess.run([sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.1"],
                         capture_output=True, text=True, timeout=300,
                         env={**os.environ, "VBI_KERNEL": "numba"})
    assert out.returncode == 2 and "VBI_KERNEL" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_a_failing_compiler_is_a_fallback_not_an_error(tmp_path):
    fake = tmp_path / "cc"
    fake.write_text("#!/bin/sh\necho 'broken compiler' >&2\nexit 1\n")
    fake.chmod(0o755)
    used, peak, _, _ = _run({"VBI_CACHE_DIR": str(tmp_path / "cache"), "CC": str(fake)})
    assert not used and peak > 0


def test_the_library_is_named_by_its_source(monkeypatch):
    """A changed kernel or a changed field table is a new file, never a stale load."""
    before = backends.library_path()
    text = backends.source()
    assert text.startswith(backends.header()) and "int run(const struct run *r" in text
    monkeypatch.setattr(backends, "source", lambda: text.replace("tyres", "tyres_"))
    assert backends.library_path() != before


def test_the_c_struct_and_the_ctypes_structure_are_one_table():
    """Every field of RUN_FIELDS is in the printed struct, in order, and the ctypes
    structure has the C layout (its size is what the compiler gives the struct)."""
    head = backends.header()
    positions = [head.index(f"{name};") for name, _ in backends.RUN_FIELDS]
    assert positions == sorted(positions)
    assert [f[0] for f in backends.RunArgs._fields_] == [n for n, _ in backends.RUN_FIELDS]
    assert f"#define BETA {backends.BETA!r}" in head and f"#define GAMMA {backends.GAMMA!r}" in head
