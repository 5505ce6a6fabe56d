"""The C kernel (vbi/solve/backends.py): built once per machine from vbi/solve/kernel.c and the one
table of its fields, safe under concurrent first use, a fallback to the NumPy reference
loop without a compiler, and what keeps a new process free of SymPy. Its cache is trusted
only as far as the record of each build: anything else is rebuilt, once, with one line; a
compiler that hangs holds a run for BUILD_TIMEOUT at most."""

import _ctypes
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from vbi.errors import VbiInputError, VbiWarning
from vbi.solve import backends

pytestmark = pytest.mark.skipif(backends.library_path() is None, reason="no C compiler here")
CLI = [sys.executable, "-m", "vbi", "simulate", "table2", "--t-end", "0.2"]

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


@pytest.mark.parametrize("choice", ["numba", "bogus", "C", ""])
def test_an_unknown_kernel_choice_is_refused_in_one_line(choice, monkeypatch):
    out = subprocess.run(CLI, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "VBI_KERNEL": choice})
    assert out.returncode == 2 and "VBI_KERNEL" in out.stderr
    assert "'auto'" in out.stderr and "'numpy'" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    monkeypatch.setenv("VBI_KERNEL", choice)  # every reader checks it, load() too
    with pytest.raises(VbiInputError, match="VBI_KERNEL"):
        backends.load()


def _cli(env, cmd=CLI):
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    return out.stderr.strip().splitlines()


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A cache holding a library built (and recorded) by a run."""
    cache = tmp_path_factory.mktemp("built")
    assert _cli({"VBI_CACHE_DIR": str(cache)}) == []
    return cache


def _spoil(library, how):
    if how == "truncated":  # a bus error when loaded (exit 135, nothing printed)
        library.write_bytes(library.read_bytes()[:4096])
    elif how == "another library":  # 'undefined symbol: run'
        shutil.copyfile(_ctypes.__file__, library)
    elif how == "random bytes":
        library.write_bytes(np.random.default_rng(0).bytes(20000))
    elif how == "empty":
        library.write_bytes(b"")
    else:  # an old cache, or a build interrupted between the two renames
        library.with_suffix(".sha256").unlink()


@pytest.mark.parametrize("how", ["truncated", "another library", "random bytes", "empty",
                                 "no record"])
def test_a_cached_library_unlike_its_record_is_rebuilt_with_one_line(built, tmp_path, how):
    cache = tmp_path / "cache"
    shutil.copytree(built, cache)
    library = next(cache.glob("vbi_kernel-*.so"))
    good = library.read_bytes()
    _spoil(library, how)
    lines = _cli({"VBI_CACHE_DIR": str(cache)})
    assert len(lines) == 1 and "vbi: warning: the cached C kernel" in lines[0], lines
    assert "rebuilt it" in lines[0]
    assert library.read_bytes() == good
    assert library.with_suffix(".sha256").read_text() == backends._digest(library)
    assert _cli({"VBI_CACHE_DIR": str(cache)}) == []  # then trusted: no line, no rebuild
    assert sorted(p.name for p in cache.iterdir()) == sorted(p.name for p in built.iterdir())


def test_a_library_recorded_but_not_the_kernel_is_not_used(built, tmp_path):
    """The record forged too: the exports are checked after loading; that run takes the
    NumPy loop and drops the record, so the next one rebuilds."""
    cache = tmp_path / "cache"
    shutil.copytree(built, cache)
    library = next(cache.glob("vbi_kernel-*.so"))
    _spoil(library, "another library")
    library.with_suffix(".sha256").write_text(backends._digest(library))
    lines = _cli({"VBI_CACHE_DIR": str(cache)})
    assert len(lines) == 1 and "does not load" in lines[0] and "NumPy" in lines[0], lines
    assert "next run rebuilds it" in lines[0]
    lines = _cli({"VBI_CACHE_DIR": str(cache)})  # the record dropped: rebuilt
    assert len(lines) == 1 and "rebuilt it" in lines[0] and backends._verified(library)
    assert _cli({"VBI_CACHE_DIR": str(cache)}) == []


def test_a_hanging_compiler_holds_a_run_for_the_bound_at_most(tmp_path):
    hang = tmp_path / "cc"
    hang.write_text("#!/bin/sh\nsleep 1000\n")
    hang.chmod(0o755)
    env = {"VBI_CACHE_DIR": str(tmp_path / "cache"), "CC": str(hang)}
    probe = ("import sys, vbi.solve.backends as b; b.BUILD_TIMEOUT = 0.5\n"
             "from vbi.cli import main; sys.exit(main(sys.argv[1:]))")
    start = time.monotonic()
    lines = _cli(env, [sys.executable, "-c", probe, *CLI[3:]])
    assert time.monotonic() - start < 10
    assert len(lines) == 1 and "did not build the C kernel within 0.5 s" in lines[0], lines
    assert "python -m vbi.solve.backends" in lines[0] and "NumPy" in lines[0]
    assert not list((tmp_path / "cache").iterdir())
    # `python -m vbi.solve.backends` builds it without the bound (here: a working compiler)
    out = subprocess.run([sys.executable, "-m", "vbi.solve.backends"], capture_output=True,
                         text=True, timeout=300,
                         env={**os.environ, "VBI_CACHE_DIR": str(tmp_path / "cache")})
    assert out.returncode == 0 and out.stdout.strip().endswith(".so"), out.stderr
    assert backends._verified(backends.Path(out.stdout.strip()))


def test_a_compiler_whose_child_holds_stderr_open_is_not_waited_for(tmp_path):
    """A compiler that ends but leaves a child with its stderr (a cache daemon): the build
    is taken when the compiler ends, not when the child lets go (was: the 5 s bound, then
    the NumPy loop)."""
    cc = tmp_path / "cc"
    cc.write_text(f"#!/bin/sh\n(sleep 20) &\nexec {shutil.which('cc')} \"$@\"\n")
    cc.chmod(0o755)
    env = {"VBI_CACHE_DIR": str(tmp_path / "cache"), "CC": str(cc)}
    assert _cli(env) == []  # no warning: built (the old wait ran into BUILD_TIMEOUT)
    assert backends._verified(next((tmp_path / "cache").glob("*.so")))


@pytest.mark.parametrize("name", [".so", ".sha256"])
def test_a_folder_at_the_cache_s_name_is_one_line(tmp_path, name):
    cache = tmp_path / "cache"
    env = {"VBI_CACHE_DIR": str(cache)}
    probe = subprocess.run([sys.executable, "-c", "from vbi.solve.backends import "
                            "library_path; print(library_path())"], capture_output=True,
                           text=True, env={**os.environ, **env}, timeout=60)
    folder = backends.Path(probe.stdout.strip()).with_suffix(name)
    folder.mkdir(parents=True)
    lines = _cli(env)
    assert len(lines) == 1 and "is a folder where the C kernel's cache keeps a file" in \
        lines[0] and "NumPy" in lines[0], lines
    assert folder.is_dir()


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """backends as a new process finds it, in a temporary cache."""
    monkeypatch.setenv("VBI_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(backends, "_NOTICED", False)
    backends._kernel.cache_clear()
    yield monkeypatch
    backends._kernel.cache_clear()


@pytest.mark.parametrize(("cc", "needle"), [
    ("'unterminated", "$CC = \"'unterminated\" is not a command"),
    ("/nonexistent/cc", "no C compiler for the C kernel ('/nonexistent/cc' not found)"),
    ("hang", "did not build the C kernel within 0.3 s"),
    ("false", "failed on the C kernel (exit 1)"),
])
def test_without_a_kernel_compiled_warns_once_and_c_says_why(fresh, tmp_path, cc, needle):
    if cc == "hang":
        (cc := tmp_path / "hang").write_text("#!/bin/sh\nexec sleep 1000\n")
        cc.chmod(0o755)
        fresh.setattr(backends, "BUILD_TIMEOUT", 0.3)
    fresh.setenv("CC", str(cc))
    start = time.monotonic()
    with pytest.warns(VbiWarning, match="NumPy reference loop") as caught:
        assert backends.backend("compiled") is None and backends.backend() is None
    assert len(caught) == 1 and needle in str(caught[0].message)
    with pytest.raises(VbiInputError, match="engine = 'c': no C kernel here") as error:
        backends.backend("c")
    assert needle in str(error.value) and time.monotonic() - start < 5
    fresh.setenv("VBI_KERNEL", "numpy")
    with pytest.raises(VbiInputError, match="VBI_KERNEL=numpy is set"):
        backends.backend("c")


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
