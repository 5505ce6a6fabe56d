"""The command line: ``vbi`` / ``python -m vbi`` (``cases``, ``vehicles``, ``simulate``,
``sweep``, ``reproduce``, ``student``).

Every failure and warning is one line on stderr, never a traceback: bad input exits with
code 2, a numerical failure with 1, Ctrl-C with 130 (SIGTERM 143, SIGHUP 129: see
:mod:`vbi.__main__`; a sweep keeps the rows it finished),
and a closed output pipe (``vbi sweep ... | head``) ends quietly with 141.
"""

from __future__ import annotations

import argparse
import errno
import functools
import io
import json
import math
import os
import re
import stat
import sys
import time
import warnings
from contextlib import suppress
from pathlib import Path

from vbi.common import check_output, data_dir, open_through, write_output, writes_through
from vbi.errors import NumericalError, OutputError, ParameterError, VbiInputError, shown
from vbi.model.cases import CASE_TYPES, case_entries, list_cases, load_case, parse_assignments
from vbi.model.options import (
    DAMPING_MODELS,
    INITIAL_CONDITIONS,
    MAX_STEPS,
    MODELS,
    Scenario,
    SolverOptions,
    parse_values,
    road_names,
    to_integer,
)
from vbi.model.params import to_number

EXIT_OK, EXIT_NUMERICAL, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_PIPE = 0, 1, 2, 130, 141


#: a value that starts like a negative number (``-2,-2``, ``-1e0``, ``-inf``, ``-2,``: a
#: list with an empty item, which its parser then names): no option of ours looks so
_NUMBERS = re.compile(r"^-(\d|\.\d|inf|nan)\S*$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (exit code 2) and reads a negative
    number or list of numbers after an option as its value (argparse's own test takes
    only ``-2`` or ``-2.5``, so ``--accel -2,-2`` was "expected one argument")."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)  # --vehic is no --vehicles
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NUMBERS  # no option of ours looks like a number

    def add_argument(self, *args, **kwargs):  # noqa: D102 (argparse API)
        if args and args[0].startswith("-") and "action" not in kwargs:
            kwargs["action"] = _Once  # an option given twice is refused, not the last kept
        return super().add_argument(*args, **kwargs)

    def error(self, message: str):  # noqa: D102 (argparse API)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Once(argparse._StoreAction):
    """An option's value, given once: ``--csv a --csv b`` wrote only b."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = namespace.__dict__.setdefault("_given", {})
        if self.dest in seen:
            parser.error(f"{seen[self.dest]} {getattr(namespace, self.dest)} and "
                         f"{option_string} {values}: the option is given twice; give it once")
        seen[self.dest] = option_string
        super().__call__(parser, namespace, values, option_string)


def _case_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", help=f"case name: {', '.join(CASE_TYPES)}")
    p.add_argument("--model", help=f"beam model: {', '.join(MODELS)} (default: local, the "
                   "paper's nonlinear model, for table2 and moving-force; linear for moving-mass "
                   "and moving-oscillator)")
    p.add_argument("--damping", default="kelvin-voigt", choices=DAMPING_MODELS, help="beam "
                   "damping model: kelvin-voigt (default: the paper's eta terms, linear and "
                   "cubic), modal (the ratio --zeta in every mode) or rayleigh (a M + b K with the "
                   "ratio --zeta at --rayleigh-modes); modal and rayleigh ignore eta and have no "
                   "cubic damping; table2 and moving-force only")
    p.add_argument("--zeta", dest="damping_ratio", metavar="Z", help="damping ratio of --damping "
                   "modal or rayleigh, 0 <= Z < 1 (required by them; the moving-oscillator's own "
                   "ratio is --set zeta=Z)")
    p.add_argument("--rayleigh-modes", metavar="I,J", help="the two modes where --damping "
                   "rayleigh has the ratio --zeta (default: 1,2)")
    p.add_argument("--ics", default="zero", help=f"initial conditions: "
                   f"{', '.join(INITIAL_CONDITIONS)} (default: zero, as the paper)")
    p.add_argument("--modes", default="3", help="number of sine modes, 1-50 (default: 3)")
    p.add_argument("--dt", help="time step in s (default: the case's converged default)")
    p.add_argument("--t-end", help="duration in s (default: per case; 3 s for table2)")
    p.add_argument("--road", help=f"road class: {', '.join(road_names())} (default: the case's "
                   "Sn0 -- class B for table2, as the paper; none is a smooth road; --set "
                   "Sn0=... gives any S(n0))")
    p.add_argument("--seed", default="0", help="seed of the road's random phases, an integer "
                   ">= 0 (default: 0)")
    p.add_argument("--approach", default="0", help="run-in distance on the approach road "
                   "before the beam, m (default: 0, the paper's start)")
    p.add_argument("--unilateral", action="store_true",
                   help="tyres cannot pull: contact force max(0, .)")
    p.add_argument("--vehicle", "--vehicles", dest="vehicles", metavar="NAME[,NAME...]",
                   help="table2 only: vehicles of the library (vbi vehicles) or description files "
                   "(PATH.toml) instead of the case's half-car, front one first, e.g. "
                   "quarter-car,half-car; --spacing, --accel, --direction, --speeds and "
                   "--seed-offsets drive them, or, without --vehicles, the case's half-car")
    p.add_argument("--spacing", default="0", metavar="M", help="gap from one vehicle's last "
                   "tyre to the next one's first tyre, m (default: 0)")
    p.add_argument("--accel", default="0", metavar="A[,A...]", help="acceleration of every "
                   "vehicle (or of each), m/s^2; negative brakes, to a stop (default: 0)")
    p.add_argument("--direction", "--directions", dest="directions", metavar="D[,D...]",
                   help="+1 (from x = 0, the default) or -1 (from x = L) for every vehicle (or "
                   "each); each direction queues behind its own end of the beam")
    p.add_argument("--speeds", metavar="V[,V...]", help="each vehicle's speed at t = 0, m/s "
                   "(default: the case's V for all)")
    p.add_argument("--seed-offsets", metavar="K[,K...]", help="vehicle k reads lane K of the "
                   "road (0, the default: the run's road; K > 0: an independent road of the same "
                   "seed and class)")
    p.add_argument("--set", dest="assignments", action="append", nargs="+", default=[],
                   metavar="NAME=VALUE", help="override a case parameter (docs/MODEL.md section 7 "
                   "names, SI units); may be repeated")
    p.add_argument("--max-steps", default=str(MAX_STEPS), metavar="N",
                   help=f"refuse a run of more than N time steps (default: {MAX_STEPS:,}; "
                   "the message of a refused run says how many it needs)")
    p.add_argument("--json", action="store_true", help="print results as strict JSON "
                   "(a quantity that does not exist is null)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="vbi", description="Nonlinear vehicle-bridge interaction "
                     "workbook (Sheng & Wang 2017).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("cases", help="list the paper's cases, or show one's parameters",
                       description="List the cases, or show one with units and sources.")
    p.add_argument("name", nargs="?", help="show this case's parameters")

    p = sub.add_parser("vehicles", help="list the vehicle library, or show one vehicle",
                       description="List the vehicles of data/vehicles (DOFs, mass, "
                       "length, natural frequencies), or show one's parts and static "
                       "tyre loads; a path to a .toml file shows that description.")
    p.add_argument("name", nargs="?", help="a library vehicle, or a description file")

    p = sub.add_parser("simulate", help="simulate one crossing",
                       description="Simulate one crossing of CASE.")
    _case_options(p)
    p.add_argument("--csv", metavar="FILE", help="write the time histories to FILE (- for "
                   "standard output); checked before the run, written when it is done")

    p = sub.add_parser("sweep", help="run a parameter study", description="Run CASE for every "
                       "value (or grid point) of the swept parameters.")
    _case_options(p)
    p.add_argument("--param", action="append", default=[], metavar="NAME",
                   help="parameter to sweep (repeat for a grid)")
    p.add_argument("--values", action="append", default=[], metavar="A:B:STEP|v1,v2,...",
                   help="its values, one --values per --param")
    p.add_argument("--seeds", metavar="K", help="repeat every run over the K "
                   "road seeds S, S+1, ..., S+K-1, S the --seed (default: the --seed alone)")
    p.add_argument("--until-clear", action="store_true", help="end each run when the rear "
                   "axle has left the beam plus one period of mode 1 (the impact-factor "
                   "studies of the notebooks, vbi.studies.paper.until_clear); not with --t-end")
    p.add_argument("--max-runs", metavar="N", help="refuse a sweep of more "
                   "than N runs (default: 100,000)")
    p.add_argument("--csv", metavar="FILE", help="write the rows to FILE as they finish (- "
                   "for standard output)")

    p = sub.add_parser("reproduce", help="execute every notebook; write figures/ and "
                       "REPORT.md", description="Execute every notebook headlessly (copies "
                       "under build/), write the figures to figures/ and the report.")
    p.add_argument("--notebooks", default="notebooks", help="folder of notebooks")
    p.add_argument("--build", default="build", help="folder for the executed copies")
    p.add_argument("--figures", default="figures", help="folder for the figures")
    p.add_argument("--report", default="REPORT.md", help="the reproduction report")
    p.add_argument("--timeout", default="1800", help="seconds per notebook cell")

    p = sub.add_parser("student", help="write the student edition of the notebooks",
                       description="Write the student edition: every solution replaced by "
                       "a stub (nbgrader's ClearSolutions), hidden tests removed, and the "
                       "outputs that state an answer cleared; --wheel also builds the package "
                       "without the answer key.")
    p.add_argument("--notebooks", default="notebooks", help="folder of notebooks")
    p.add_argument("--out", default="build/student", help="folder for the student edition")
    p.add_argument("--wheel", action="store_true", help="also build the package students "
                   "install, without the answer key, into OUT/dist/ (from a source checkout)")
    return parser


#: the scenario's and options' fields that a flag of the command line gives
_FLAGS = {"damping_ratio": ("--zeta", "damping_ratio"), "seed": ("--seed", "seed"),
          "rayleigh_modes": ("--rayleigh-modes", "rayleigh_modes"), "dt": ("--dt", "dt"),
          "n_modes": ("--modes", "modes"), "t_end": ("--t-end", "t_end"),
          "max_steps": ("--max-steps", "max_steps")}


def _case_and_options(args, swept=None) -> tuple[object, Scenario, SolverOptions]:
    """The case, scenario and options of the command line; a swept (``swept``: parsed
    values) ``damping`` or ``damping_ratio`` takes its first value in the base scenario."""
    given = [a for group in args.assignments for a in group]
    assigned = parse_assignments(given)
    if "V" in assigned and getattr(args, "speeds", None) is not None:
        raise VbiInputError(f"--set V={assigned['V']} and --speeds {args.speeds} both give "
                            f"the speed, and --speeds wins: give one")
    case = load_case(args.case, **assigned)
    modes = (None if args.rayleigh_modes is None
             else tuple(m.strip() for m in args.rayleigh_modes.split(",")))
    damping = {"damping": args.damping, "damping_ratio": args.damping_ratio}
    damping.update({k: v[0] for k, v in (swept or {}).items() if k in damping and v})
    if damping["damping"] == "kelvin-voigt" and args.damping_ratio is not None:
        raise VbiInputError(f"--zeta {args.damping_ratio} needs --damping modal or --damping "
                            "rayleigh: the default Kelvin-Voigt damping is set by the case's "
                            "eta (--set eta=...)")
    flagged = {f: flag for f, flag in _FLAGS.items() if f not in (swept or {})}
    try:
        scenario = Scenario(model=args.model, **damping, rayleigh_modes=modes, ics=args.ics,
                            road=args.road, seed=args.seed, unilateral=args.unilateral)
        options = SolverOptions(n_modes=args.modes, dt=args.dt, t_end=args.t_end,
                                max_steps=args.max_steps)
    except ParameterError as exc:
        if exc.name not in flagged:
            raise
        flag, dest = flagged[exc.name]
        given = getattr(args, dest)
        if given is None and exc.name == "damping_ratio":
            raise VbiInputError(f"--damping {damping['damping']} needs {flag} Z, the damping "
                                "ratio of every mode it damps, 0 <= Z < 1") from None
        raise VbiInputError(_not_allowed(flag, given, exc)) from None
    if args.road is not None and any(a.partition("=")[0].strip() == "Sn0" for a in given):
        raise VbiInputError(f"--road {args.road} and --set Sn0=... both give the road; give one: "
                            "--road names a class of Table 1 (or none), --set Sn0 any S(n0)")
    return case, scenario, options


def _strict(value):
    """``value`` with every non-finite float replaced by ``None`` (strict JSON's null)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_strict(v) for v in value]
    return value


def _json(value) -> str:
    return json.dumps(_strict(value), allow_nan=False)


def _cmd_cases(args) -> int:
    if args.name is None:
        rows = list_cases()
        width = max(len(n) for n, _ in rows)
        for name, description in rows:
            print(f"{name:<{width}}  {description}")
        return EXIT_OK
    load_case(args.name)  # validates the name and the file
    entries = case_entries(args.name, include_derived=True)
    w, u = max(len(e.name) for e in entries), max(len(e.unit) for e in entries)
    for e in entries:
        note = " (derived, not an input)" if e.table == "derived" else ""
        print(f"{e.name:<{w}}  {e.value:<12.6g} {e.unit:<{u}}  {e.source}{note}")
    return EXIT_OK


def _cmd_vehicles(args) -> int:
    from vbi.vehicles.description import list_vehicles, load_vehicle, read_vehicle

    if args.name is None:
        names = list_vehicles()
        width = max(len(n) for n in names)
        print(f"{'vehicle':<{width}}  DOFs  mass (t)  length (m)  frequencies (Hz)")
        for name in names:
            v = load_vehicle(name)
            f = ", ".join(f"{x:.2f}" for x in v.natural_frequencies())
            print(f"{name:<{width}}  {len(v.equations().dofs):>4}  {v.total_mass / 1000:8.2f}"
                  f"  {v.length:10.2f}  {f}")
        return EXIT_OK
    v = read_vehicle(args.name) if args.name.endswith(".toml") else load_vehicle(args.name)
    print(f"{v.name}: {v.description}")
    print(f"source: {v.source}")
    print(f"DOFs: {', '.join(v.equations().dofs)}")
    print(f"total mass {v.total_mass:g} kg; tyres from the first: "
          f"{', '.join(f'{x:.3f}' for x in v.tyre_positions().max() - v.tyre_positions())} m")
    print("static tyre loads (kN): " + ", ".join(f"{x / 1000:.2f}"
                                                for x in v.static_tyre_forces()))
    print("natural frequencies on a rigid road (Hz): "
          + ", ".join(f"{x:.3f}" for x in v.natural_frequencies()))
    return EXIT_OK


def _traffic(args) -> dict:
    """spacing, accel, directions, seed offsets and speeds of ``--vehicles`` runs, as given."""
    def listed(raw, flag):
        if raw is None:
            return None
        items = [x.strip() for x in str(raw).split(",")]
        if not all(items):
            raise VbiInputError(f"{flag} '{raw}': an empty item; give values separated by "
                                f"single commas")
        return items

    accel = [to_number("accel", a) for a in listed(args.accel, "--accel")]  # 0 = none
    return {"spacing": to_number("spacing", args.spacing),
            "accel": accel if len(accel) > 1 else accel[0],
            "directions": listed(args.directions, "--direction"),
            "seed_offsets": listed(args.seed_offsets, "--seed-offsets"),
            "speeds": listed(args.speeds, "--speeds")}


def _cmd_simulate(args) -> int:
    from vbi.solve.solver import simulate

    target, to_stdout = _csv_target(args)
    case, scenario, options = _case_and_options(args)
    result = simulate(case, scenario, options, approach=to_number("approach", args.approach),
                      vehicles=_vehicle_list(args.vehicles), **_traffic(args))
    if to_stdout:
        result.to_csv(sys.stdout)
        return EXIT_OK
    if target is not None:
        write_output(target, result.to_csv)
    summary = result.summary()
    per_vehicle = result.vehicle_summaries()
    if args.json:
        print(_json({**summary, "vehicles": per_vehicle} if per_vehicle else summary))
    else:
        width = max(len(k) for k in summary)
        for key, value in summary.items():
            text = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {text}")
        for v in per_vehicle:
            loads = ", ".join(f"{a / 1000:.1f}-{b / 1000:.1f}" for a, b in
                              zip(v["tyre_force_min_N"], v["tyre_force_max_N"], strict=True))
            way = ", from x = L" if v["direction"] < 0 else ""
            lane = f", road lane {v['seed_offset']}" if v["seed_offset"] else ""
            print(f"vehicle {v['position']} ({v['vehicle']}{way}{lane}): tyre forces "
                  f"{loads} kN, largest dynamic/static {v['dynamic_load_ratio_max']:.3f}, "
                  f"{v['first_dof']} acceleration peak {v['first_dof_acc_peak']:.3f}")
    return EXIT_OK


def _csv_target(args) -> tuple[Path | None, bool]:
    """``--csv``'s target checked before any work, and whether it is standard output (``-``,
    ``/dev/stdout``), which ``--json`` cannot share."""
    files = [v for v in _vehicle_list(getattr(args, "vehicles", None)) or ()
             if v.endswith(".toml")]  # the run reads them: not its output, nor the data's
    files += [str(f) for f in sorted(data_dir().rglob("*")) if f.is_file()]
    from vbi.solve.backends import library_path  # the kernel cache: read by every run

    if (library := library_path()) is not None:
        files += [str(library), str(library.with_suffix(".sha256"))]
    target = check_output(args.csv, inputs=files) if args.csv is not None else None
    to_stdout = args.csv is not None and target is None
    if to_stdout and args.json:
        raise VbiInputError(f"--csv {args.csv} and --json both want standard output; write "
                            f"the CSV to a file, or leave out --json")
    return target, to_stdout


def _vehicle_list(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise VbiInputError(f"--vehicles '{text}': give names separated by commas, e.g. "
                            f"quarter-car,half-car")
    return names


def _cmd_sweep(args) -> int:
    import csv

    from vbi.studies.sweep import MAX_RUNS, SweepInterrupted, sweep

    if not args.param:
        raise VbiInputError("sweep needs at least one --param NAME with its --values")
    if len(args.param) != len(args.values):
        raise VbiInputError(f"sweep: {len(args.param)} --param but {len(args.values)} "
                            "--values; give one --values per --param")
    repeated = [n for n in args.param if args.param.count(n) > 1]
    if repeated:
        raise VbiInputError(f"sweep: --param {repeated[0]} is given twice; give each "
                            f"parameter once, with all its values")
    target, to_stdout = _csv_target(args)
    params = {name: parse_values(name, text)
              for name, text in zip(args.param, args.values, strict=True)}
    case, scenario, options = _case_and_options(args, params)
    seeds = None
    if args.seeds is not None:
        count = to_integer("seeds", args.seeds)
        if count < 1:
            raise VbiInputError(f"--seeds must be a whole number >= 1, got '{args.seeds}'")
        seeds = range(scenario.seed, scenario.seed + count)
    max_runs = MAX_RUNS if args.max_runs is None else args.max_runs  # checked by sweep

    writer = fh = lines = None
    text = io.StringIO()  # each row as text first: a file gets it whole or not at all

    def on_row(row):  # the file opened at the first row: a refused sweep leaves it as it was
        nonlocal writer, fh, lines
        if to_stdout or target is not None:
            if writer is None:
                fh = _rows_to(target, to_stdout)
                writer = csv.DictWriter(text, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(_strict(row))
            fh.write(text.getvalue())
            fh.flush()
            text.seek(0)
            text.truncate()
        if args.json or fh is None:
            if lines is None:
                lines = _RowFile(stream=sys.stdout)
            lines.write(_json(row) + "\n")

    rule = None
    if args.until_clear:
        if args.t_end is not None:
            raise VbiInputError("--until-clear and --t-end both set the end of a run; give one")
        if case.case_name not in ("table2", "moving-force"):
            raise VbiInputError(f"--until-clear is for table2 and moving-force (a load that "
                                f"leaves the beam), not {case.case_name}")
        from vbi.studies.paper import until_clear as rule
    try:
        more = {"vehicles": _vehicle_list(args.vehicles), **_traffic(args)}
        if rule is not None and case.on_road:  # each run's traffic, as it drives
            from vbi.studies.paper import vehicles_until_clear

            rule = functools.partial(vehicles_until_clear, **more)
        sweep(case, params, scenario, options, seeds=seeds, progress=sys.stderr.isatty(),
              approach=to_number("approach", args.approach), max_runs=max_runs,
              on_row=on_row, t_end_rule=rule, **more)
    except SweepInterrupted as exc:
        where = f"; the finished rows are in {args.csv}" if target is not None else ""
        print(f"vbi sweep: interrupted after {len(exc.rows)} of {exc.total} runs{where}",
              file=sys.stderr)
        return getattr(exc.__context__, "code", EXIT_INTERRUPTED)
    finally:
        for out in (fh, lines):
            if out is not None:
                with suppress(OSError):  # a device's last words: its error is reported
                    out.close()
    return EXIT_OK


def _room(fd: int) -> None:
    """Wait until ``fd`` takes a write of up to 4096 bytes (PIPE_BUF: a pipe takes it
    whole), at most PIPE_WAIT s (then an OSError), a signal acting while it waits."""
    import select

    from vbi.common import PIPE_WAIT

    deadline = time.monotonic() + PIPE_WAIT
    while not select.select([], [fd], [], 0.2)[1]:
        if time.monotonic() > deadline:
            raise OSError(errno.EAGAIN, f"nothing reads it (no room for {PIPE_WAIT:g} s)")


def _rows_to(target, to_stdout: bool):
    """Where a sweep's CSV rows go: standard output or an open descriptor (unbuffered, as
    a file), a device or a pipe by name (bounded waits), or a regular file."""
    from vbi.common import descriptor_of

    if to_stdout:
        return _RowFile(stream=sys.stdout)
    fd = descriptor_of(target)
    if fd is not None:
        return _RowFile(fd=fd)
    return open_through(target) if writes_through(target) else _RowFile(target)


class _RowFile:
    """A sweep's rows (CSV or JSON lines) into a file or a descriptor (standard output, an
    open one), written row by row without a buffer: a row that does not fit (a full disk)
    is cut off a regular file, which keeps whole rows only, and the error says how many."""

    def __init__(self, target=None, fd: int | None = None, stream=None):
        """A file ``target`` (created or emptied), an open descriptor ``fd``, or a text
        ``stream`` (standard output: written through it, so a caller's capture sees it)."""
        self.stream = stream
        if stream is not None:
            self.fd = None
            with suppress(OSError, ValueError, AttributeError, io.UnsupportedOperation):
                self.fd = stream.fileno()
                if stat.S_ISREG(os.fstat(self.fd).st_mode):  # a file: written whole, or cut
                    stream.flush()
                    self.stream, self.fd = None, os.dup(self.fd)
        else:
            self.fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666) \
                if fd is None else os.dup(fd)
        self.rows = 0
        self.target = target if target is not None else "standard output" if \
            stream is not None or fd == 1 else f"descriptor {fd}"

    def write(self, text: str) -> None:
        data, done, size = text.encode(), 0, None
        with suppress(OSError, TypeError):  # a regular file: cut back to its size before
            here = os.fstat(self.fd)
            size = here.st_size if stat.S_ISREG(here.st_mode) else None
        try:
            if self.stream is not None:
                self.stream.write(text)
                self.stream.flush()
            while self.stream is None and done < len(data):
                if size is None:  # a pipe or a device: no wait past the bound, signals act
                    _room(self.fd)
                done += os.write(self.fd, data[done:done + 4096] if size is None else
                                 data[done:])
        except BrokenPipeError:
            raise  # the reader went away (| head): the command's quiet exit
        except OSError as exc:
            if size is not None:
                with suppress(OSError):
                    os.ftruncate(self.fd, size)
            raise OutputError(exc.errno, f"{self.target}: {exc.strerror} after {self.rows} "
                              f"rows (a file keeps those whole rows, not a part of the "
                              f"next)") from None
        self.rows += 1  # a CSV's header goes with its first row

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self.stream is None:
            os.close(self.fd)


def _cmd_reproduce(args) -> int:
    from vbi.reproduce import reproduce  # imports nbclient: only when asked

    try:
        timeout = int(args.timeout)
    except ValueError:
        timeout = 0
    if timeout < 1:
        raise VbiInputError(f"--timeout must be a whole number of seconds >= 1, got "
                            f"'{args.timeout}'")
    return reproduce(args.notebooks, args.build, args.figures, args.report, timeout=timeout)


def _cmd_student(args) -> int:
    from vbi.teach.classroom import student_edition

    written = student_edition(args.notebooks, args.out)
    print(f"vbi student: {len(written)} notebook(s) in {args.out}/ (solutions replaced by stubs)")
    if args.wheel:
        from vbi.teach.classroom import student_wheel

        wheel = student_wheel(Path(args.out) / "dist")
        print(f"vbi student: {wheel} (the package without the answer key, "
              f"vbi/teach/exercises/)")
    return EXIT_OK


#: the modules each command imports, loaded by :func:`vbi.__main__.console` before a signal
#: may interrupt (an interrupt inside an import can surface as another error)
_RUN = ("numpy.fft", "numpy.random", "threadpoolctl", "csv", "vbi.model.codegen",
        "vbi.model._generated", "vbi.vehicles.description", "vbi.vehicles.derivation",
        "vbi.vehicles._generated", "vbi.solve.solver", "vbi.solve.vehicle_problem")
PRELOAD = {"simulate": _RUN, "sweep": (*_RUN, "vbi.studies.sweep", "vbi.studies.paper",
                                       "tqdm.auto"),
           "vehicles": ("vbi.vehicles.description", "vbi.vehicles.derivation",
                        "vbi.vehicles._generated")}

_COMMANDS = {"cases": _cmd_cases, "vehicles": _cmd_vehicles, "simulate": _cmd_simulate,
             "sweep": _cmd_sweep, "reproduce": _cmd_reproduce, "student": _cmd_student}


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"vbi: warning: {message}", file=sys.stderr)


#: the names of the command line's own options in messages of the layers below
_OPTION_NAMES = {"seed_offsets": "--seed-offsets", "directions": "--direction",
                 "speeds": "--speeds", "accel": "--accel", "spacing": "--spacing",
                 "approach": "--approach", "seeds": "--seeds", "max_runs": "--max-runs"}


def _flagged(exc: VbiInputError) -> str:
    """The message of ``exc``, a value of one of the command line's own options named by
    its flag (``--max-runs 2.0``), not by the parameter below it (``'max_runs'``)."""
    if not isinstance(exc, ParameterError) or exc.name not in _OPTION_NAMES:
        return str(exc)
    return _not_allowed(_OPTION_NAMES[exc.name], exc.value, exc)


def _not_allowed(flag: str, given, exc: ParameterError) -> str:
    """``--flag VALUE is not allowed: it must be ...`` (the value as typed when short)."""
    if not (isinstance(given, str) and given.isprintable() and len(given) <= 40):
        given = shown(given)
    reason = f" ({exc.reason})" if exc.reason else ""
    return f"{flag} {given} is not allowed: it must be {exc.allowed}{reason}"


def _quiet_stdout() -> None:
    """Standard output to /dev/null, so that the final flush at the exit says nothing more
    (not where standard output is no descriptor: a test's capture)."""
    with suppress(OSError, ValueError, io.UnsupportedOperation):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # the list on standard output, the error on standard error
        parser.print_help()
        print("vbi: error: give a command (cases, vehicles, simulate, sweep, reproduce, "
              "student); vbi COMMAND --help tells its options", file=sys.stderr)
        return EXIT_USAGE
    name = f"vbi {args.command}"
    if sys.stdout is None:  # started with standard output closed (`vbi ... >&-`)
        print(f"{name}: error: cannot write the output: standard output is closed",
              file=sys.stderr or open(os.devnull, "w"))
        return EXIT_NUMERICAL
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        code = _COMMANDS[args.command](args)
        sys.stdout.flush()  # here, where a full disk is one line, not at the exit
        return code
    except VbiInputError as exc:
        print(f"{name}: error: {_flagged(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except NumericalError as exc:
        print(f"{name}: numerical failure: {exc}", file=sys.stderr)
        return EXIT_NUMERICAL
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM / SIGHUP (vbi.__main__)
        print(f"{name}: interrupted{f' by {exc}' if hasattr(exc, 'code') else ''}",
              file=sys.stderr)
        return getattr(exc, "code", EXIT_INTERRUPTED)
    except BrokenPipeError:
        # the reader went away (`vbi sweep ... | head`): stdout to /dev/null for the final flush
        _quiet_stdout()
        return EXIT_PIPE
    except OSError as exc:  # the output cannot take it (a full disk, /dev/full)
        print(f"{name}: error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
        _quiet_stdout()
        return EXIT_NUMERICAL
    except MemoryError:
        print(f"{name}: out of memory; shorten the run or lower --max-steps", file=sys.stderr)
        return EXIT_NUMERICAL
    except Exception as exc:  # a bug: still one line, with what to report
        if os.environ.get("VBI_DEBUG"):
            raise
        print(f"{name}: internal error: {type(exc).__name__}: {exc} (please report it; "
              f"VBI_DEBUG=1 shows the traceback)", file=sys.stderr)
        return EXIT_NUMERICAL
    finally:
        warnings.showwarning = shown
