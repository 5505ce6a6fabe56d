"""What every layer of the package shares: gravity, numbers from input, output files
written whole (never replacing a device, a link or a pipe), where the data files are
(``data/`` of the repository -- cases, vehicles, roughness classes -- or the copy a built
wheel carries in ``vbi/_data``), whether ``make reproduce`` is running, read-only arrays
and BLAS on one thread."""

from __future__ import annotations

import decimal
import errno
import io
import math
import numbers
import os
import re
import signal
import stat
import tempfile
import threading
import time
from contextlib import contextmanager, suppress
from functools import cache
from pathlib import Path

from vbi.errors import OutputError, ParameterError, VbiInputError

#: Gravitational acceleration used throughout, m/s^2. The paper does not state its value;
#: 9.81 is the usual engineering value (the standard 9.80665 differs by 0.03 %).
G = 9.81


def to_number(name: str, raw: object) -> float:
    """Convert ``raw`` (a number or a numeric string) to a finite float, or raise
    :class:`ParameterError` (booleans, NaN and infinity are not numbers here)."""
    if type(raw).__name__ == "ndarray" and raw.shape == () and raw.dtype.kind in "iuf":
        raw = raw.item()  # a 0-d NumPy array of a number
    if isinstance(raw, bool):
        raise ParameterError(name, raw, "a finite number", "got a boolean")
    if isinstance(raw, numbers.Real | decimal.Decimal):  # Python and NumPy numbers, fractions
        try:
            value = float(raw)
        except OverflowError:
            value = math.inf  # a 400-digit integer: refused below as out of the floats
        except (TypeError, ValueError):  # a NumPy timedelta64 says it is a number
            raise ParameterError(name, raw, "a finite number",
                                 f"got {type(raw).__name__}") from None
    elif isinstance(raw, str):
        try:
            value = float(raw.strip())
        except ValueError:
            raise ParameterError(name, raw, "a finite number", "this is not a number") from None
    else:
        raise ParameterError(name, raw, "a finite number", f"got {type(raw).__name__}")
    if not math.isfinite(value):
        raise ParameterError(name, raw, "a finite number", "NaN and infinity are not values")
    return value


def data_dir() -> Path:
    """The folder holding ``cases/``, ``vehicles/`` and ``roughness_classes.csv``."""
    packaged = Path(__file__).parent / "_data"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / "data"


def env_flag(name: str) -> bool:
    """Whether the environment variable ``name`` is ``1`` (unset, empty or ``0``: no);
    any other value is an input error rather than silently "no"."""
    value = os.environ.get(name, "")
    if value not in ("", "0", "1"):
        raise VbiInputError(f"environment variable {name} = {value!r}: allowed are 1 (yes) "
                            f"and 0 or unset (no)")
    return value == "1"


def reproducing() -> bool:
    """True under ``make reproduce`` (``VBI_REPRODUCE=1``): the full-resolution grids."""
    return env_flag("VBI_REPRODUCE")


def read_only(*arrays):
    """``arrays``, made read-only."""
    for a in arrays:
        a.setflags(write=False)
    return arrays


@cache
def _threadpools():
    from threadpoolctl import ThreadpoolController  # on first use: it inspects the process

    return ThreadpoolController()


def one_blas_thread():
    """A context in which BLAS runs on one thread: in a pool's workers (they are the
    parallelism), and for products too small to gain from threads (which then spin)."""
    return _threadpools().limit(limits=1, user_api="blas")


# ---------------------------------------------------------------------- output files
_DESCRIPTOR = re.compile(r"/dev/(stdout|stderr)|/dev/fd/(0|[1-9][0-9]*)|/proc/(?:self|"
                         rf"thread-self|{os.getpid()})/fd/(0|[1-9][0-9]*)")


def _descriptor(target: Path) -> int | None:
    """The open descriptor ``target`` names (``/dev/stdout``, ``/dev/fd/3``, a link to one;
    or the very file standard output is), else None: written through it, never replaced."""
    path = os.fspath(target)
    for _ in range(40):  # the kernel's limit of links followed
        m = _DESCRIPTOR.fullmatch(os.path.normpath(path))
        if m:
            fd = {"stdout": 1, "stderr": 2}[m[1]] if m[1] else int(m[2] or m[3])
            return fd if fd < 2**31 else None  # no such descriptor: a name like any other
        try:
            path = os.path.join(os.path.dirname(path), os.readlink(path))
        except OSError:
            break
    try:
        here, out = os.stat(target), os.fstat(1)
        return 1 if (here.st_dev, here.st_ino) == (out.st_dev, out.st_ino) else None
    except (OSError, ValueError):
        return None


def descriptor_of(target: Path) -> int | None:
    """The open descriptor ``target`` names (``/dev/fd/3``, ``/dev/stdout``...), or None."""
    return _descriptor(target)


def writes_through(target: Path) -> bool:
    """Whether ``target`` is something to write through (a device, a pipe, a socket, an
    open descriptor: it exists and is not a regular file, or it names a descriptor)."""
    try:
        return _descriptor(target) is not None or not stat.S_ISREG(os.stat(target).st_mode)
    except (OSError, ValueError):
        return False


def _resolved(target: Path, option: str) -> Path:
    try:
        return target.resolve()
    except RuntimeError:  # Python 3.11's word for a loop of symbolic links
        raise VbiInputError(f"{option} {target}: is a loop of symbolic links") from None


def check_output(path, option: str = "--csv", inputs=()) -> Path | None:
    """Check before any work that ``path`` (given as ``option``) can be written (``-`` and
    standard output's own descriptor, e.g. ``/dev/stdout``: standard output, None), and is
    none of the run's ``inputs`` (files it reads: a notebook, a vehicle description).
    A symbolic link stands for the file it names; a device or a pipe is written through."""
    if path == "-":
        _not_an_input(1, option, path, inputs)
        return None
    if not isinstance(path, str | os.PathLike) or not isinstance(os.fspath(path), str):
        raise VbiInputError(f"{option} {path!r}: give a file name (a str or a path)")
    path = os.fspath(path)
    if not path or "\0" in path:
        raise VbiInputError(f"{option} {path!r}: give a file name (or - for standard output)")
    target = Path(path)
    try:
        if path.endswith(os.sep) and target.exists() and not target.is_dir():
            raise VbiInputError(f"{option} {path}: a name ending in / names a folder, and "
                                f"{path.rstrip(os.sep)} is a file; give the file's name")
        if target.is_dir() or path.endswith(os.sep) or os.path.basename(path) in (".", ".."):
            raise VbiInputError(f"{option} {path}: is a folder; give a file name")
        folder = os.path.dirname(path) or "."  # by the file system: "nodir/.." is no folder
        if not os.path.isdir(folder):
            raise VbiInputError(f"{option} {path}: the folder {folder}/ does not exist (or "
                                f"is not a folder)")
        fd = _descriptor(target)
        if fd is not None and fd != 1:
            _check_descriptor(fd, option, path)
            _not_an_input(fd, option, path, inputs)
            if _same_file(fd, 1):  # --csv /dev/fd/3 3>&1: standard output under a name
                return None
        for given in inputs:
            if target.exists() and os.path.exists(given) and os.path.samefile(target, given):
                raise VbiInputError(f"{option} {path}: is {given}, which this run reads; "
                                    f"write the output elsewhere")
        if _descriptor(target) == 1:
            return None
        if target.exists() and stat.S_ISSOCK(os.stat(target).st_mode):
            raise VbiInputError(f"{option} {path}: is a socket, which vbi does not write to; "
                                f"give a file name (or - and a pipe)")
        if writes_through(target):
            return target  # a device or a pipe: written through, never replaced
        real = _resolved(target, option)
        if not real.parent.is_dir():
            raise VbiInputError(f"{option} {path}: the folder {real.parent}/ does not exist"
                                + (f" (the link {path} points into it)" if
                                   target.is_symlink() else ""))
        check_folder(real.parent, option, path)
        if len(os.fsencode(real.name)) > os.pathconf(real.parent, "PC_NAME_MAX"):
            raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG))
        if real.exists() and not _may_replace(real):
            raise VbiInputError(f"{option} {path}: cannot replace it: it belongs to another "
                                f"user, in a folder where only a file's owner may replace it "
                                f"(the sticky bit, as /tmp)")
        # a real write beside it: os.access says yes for root where it fails
        fd, tmp = _partial(real)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):  # a full disk is no bad input: exit 1
            raise OutputError(exc.errno, f"{path}: {exc.strerror}") from None
        raise VbiInputError(f"{option} {path}: cannot write there ({exc.strerror})") from None
    return target


def check_folder(folder, option: str, path=None) -> None:
    """Refuse an output in (or at) a folder the workbook reads: the vbi package, or the
    data's cases/ and vehicles/ (a new file there is read as a case or a vehicle)."""
    real = Path(folder).resolve()
    package = Path(__file__).resolve().parent
    for kept, what in ((package, "the vbi package"),
                       (data_dir().resolve() / "cases", "the workbook's cases"),
                       (data_dir().resolve() / "vehicles", "the workbook's vehicle library")):
        if real == kept or kept in real.parents:
            raise VbiInputError(f"{option} {path or folder}: is inside {what} ({kept}), "
                                f"whose files every run reads; write the output elsewhere")


def _same_file(fd: int, other: int) -> bool:
    try:
        a, b = os.fstat(fd), os.fstat(other)
        return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)
    except OSError:
        return False


def _not_an_input(fd: int, option: str, path: str, inputs) -> None:
    """Refuse a descriptor (standard output: ``--csv - 1<>v.toml``) open on an input."""
    try:
        here = os.fstat(fd)
    except OSError:
        return
    for given in inputs:
        with suppress(OSError):
            there = os.stat(given)
            if (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino):
                raise VbiInputError(f"{option} {path}: is {given}, which this run reads; "
                                    f"write the output elsewhere")


def _check_descriptor(fd: int, option: str, path: str) -> None:
    """Refuse a descriptor that is not open for writing, before any work."""
    import fcntl

    try:
        mode = fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE
    except OSError:
        raise VbiInputError(f"{option} {path}: descriptor {fd} is not open (a shell opens it "
                            f"with {fd}> FILE)") from None
    if mode == os.O_RDONLY:
        raise VbiInputError(f"{option} {path}: descriptor {fd} is open for reading only")


def _may_replace(real: Path) -> bool:
    """Whether this process may move a file onto ``real``: not where the folder's sticky
    bit keeps another user's file (without the capability CAP_FOWNER, bit 3 on Linux)."""
    folder, mine = os.stat(real.parent), os.geteuid()
    owner = os.stat(real).st_uid
    if not folder.st_mode & stat.S_ISVTX or mine in (owner, folder.st_uid):
        return True
    try:
        caps = next(line for line in Path("/proc/self/status").read_text().splitlines()
                    if line.startswith("CapEff:"))
        return bool(int(caps.split()[1], 16) & 1 << 3)
    except (OSError, StopIteration, ValueError):
        return mine == 0


#: how long a write to a pipe waits for a process to read it, s
PIPE_WAIT = 10.0


def open_through(target: Path):
    """``target`` (a device, a pipe or an open descriptor) opened for writing (a descriptor
    as it is: appending where it appends); a pipe that no process reads within
    :data:`PIPE_WAIT` s is an :class:`OutputError` (``ENXIO``), not a wait forever."""
    fd = _descriptor(target)
    if fd is not None:
        try:
            return os.fdopen(os.dup(fd), "w", newline="")
        except OSError as exc:
            raise OutputError(exc.errno, f"descriptor {fd}: {exc.strerror}") from None
    deadline = time.monotonic() + PIPE_WAIT
    while True:
        try:
            fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK | os.O_NOCTTY)
            break
        except OSError as exc:
            pipe = exc.errno == errno.ENXIO and _is_fifo(target)
            if not pipe or time.monotonic() > deadline:
                why = ("no process reads this pipe" if pipe else "no terminal here"
                       if exc.errno == errno.ENXIO else exc.strerror)
                raise OutputError(exc.errno, f"{target}: {why}") from None
            time.sleep(0.05)
    raw = _Bounded(fd, target)
    return io.TextIOWrapper(io.BufferedWriter(raw), newline="", write_through=False)


def _is_fifo(target: Path) -> bool:
    try:
        return stat.S_ISFIFO(os.stat(target).st_mode)
    except OSError:
        return False


class _Bounded(io.RawIOBase):
    """A device or a pipe opened by name, written without blocking: a write that finds no
    room for :data:`PIPE_WAIT` s (nothing reads the pipe or the terminal) is an
    :class:`OutputError`, not a wait forever; a signal acts while it waits."""

    def __init__(self, fd: int, target: Path):
        self.fd, self.target, self.stuck = fd, target, False

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        import select

        if self.stuck is None:  # interrupted: the rest goes nowhere (no second wait)
            return len(data)
        deadline = time.monotonic() + (0 if self.stuck else PIPE_WAIT)  # once, not per flush
        while True:
            try:
                return os.write(self.fd, data)
            except BlockingIOError:
                if time.monotonic() > deadline:
                    self.stuck = True
                    raise OutputError(errno.EAGAIN, f"{self.target}: nothing reads it (no "
                                      f"room for {PIPE_WAIT:g} s)") from None
                try:
                    select.select([], [self.fd], [], 0.2)
                except BaseException:  # a signal while it waits: acted on now
                    self.stuck = None
                    raise

    def close(self) -> None:
        if not self.closed:
            super().close()
            os.close(self.fd)


def _partial(real: Path) -> tuple[int, Path]:
    """A new temporary file beside ``real``, open: its descriptor and name (a short name,
    since ``real``'s may take the limit; a new one each time, so that a run killed before
    it moved its file leaves a stray ``.vbi-*.partial`` that blocks nothing)."""
    fd, name = tempfile.mkstemp(prefix=".vbi-", suffix=".partial", dir=real.parent)
    return fd, Path(name)


def write_output(target: Path, write) -> None:
    """``write(fh)`` into ``target``: a regular file whole or not at all (written beside it,
    then moved onto it with the old file's permissions; a link: onto the file it names); a
    device, a pipe or a descriptor directly. A failed write is an :class:`OutputError`."""
    if not isinstance(target, str | os.PathLike) or not callable(write):
        raise VbiInputError(f"write_output: a file name and a function that writes, not "
                            f"{type(target).__name__} and {type(write).__name__}")
    try:
        if writes_through(target):
            with open_through(target) as fh:
                write(fh)
            return
        real = _resolved(Path(target), "output")
        fd, tmp = _partial(real)
        try:
            with os.fdopen(fd, "w", newline="") as fh:
                write(fh)
            with suppress(OSError):  # a new file gets the umask's mode, as open() gives
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
            with suppress(OSError):  # a replaced one keeps its own
                old = os.stat(real)
                os.chmod(tmp, stat.S_IMODE(old.st_mode))
                if os.geteuid() == 0:
                    os.chown(tmp, old.st_uid, old.st_gid)
            os.replace(tmp, real)
        finally:
            tmp.unlink(missing_ok=True)
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(exc.errno, f"{target}: {exc.strerror or exc}") from None


#: the signals the command line was asked to stop by, first first (vbi.__main__ records
#: them): where a library turns the interrupt into its own error (nbclient's event loop)
SIGNALLED: list[int] = []


def interruption() -> KeyboardInterrupt:
    """The interrupt of the first signal in :data:`SIGNALLED`, as the command line reports
    it (``code``: 128 + the signal's number, for all but Ctrl-C)."""
    signum = SIGNALLED[0]
    exc = KeyboardInterrupt(signal.Signals(signum).name)
    if signum != signal.SIGINT:
        exc.code = 128 + signum
    return exc


@contextmanager
def signals_held():
    """A block that finishes whole: Ctrl-C, SIGTERM or SIGHUP arriving inside it acts at
    its end (a sweep's row is recorded and written, or neither). In the main thread only
    (elsewhere Python delivers no signal)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending, old = [], {}

    def deliver(signum, frame):
        for sig, handler in old.items():
            signal.signal(sig, handler)
        if callable(old[signum]):
            old[signum](signum, frame)
        elif old[signum] == signal.SIG_DFL:
            signal.raise_signal(signum)

    def hold(signum, frame):  # a second signal acts at once (a write that blocks)
        deliver(signum, frame) if pending else pending.append((signum, frame))

    old.update((sig, signal.signal(sig, hold))
               for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP))
    try:
        yield
    finally:
        if pending:
            deliver(*pending[0])
        for sig, handler in old.items():
            signal.signal(sig, handler)
