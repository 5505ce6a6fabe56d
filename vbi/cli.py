"""The command line: ``vbi`` / ``python -m vbi``.

Sub-commands: ``cases`` (list or show the paper's cases), ``simulate`` (one crossing),
``sweep`` (a parameter study), ``reproduce`` (execute every notebook, write figures and
the report). Bad input -- an unknown name, a value out of range, a malformed option --
prints one line on stderr and exits with code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from .cases import CASE_TYPES, case_entries, list_cases, load_case, parse_assignments
from .errors import VbiInputError
from .options import INITIAL_CONDITIONS, MODELS, SolverOptions, parse_values, road_names
from .params import to_number

EXIT_OK, EXIT_USAGE = 0, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (exit code 2)."""

    def error(self, message: str):  # noqa: D102 (argparse API)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _case_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", help=f"case name: {', '.join(CASE_TYPES)}")
    p.add_argument("--model", default=None, help=f"beam model: {', '.join(MODELS)} "
                   "(default: local, the paper's nonlinear model, for table2 and "
                   "moving-force; linear for moving-mass and moving-oscillator)")
    p.add_argument("--ics", default="zero", help=f"initial conditions: "
                   f"{', '.join(INITIAL_CONDITIONS)} (default: zero, as the paper)")
    p.add_argument("--modes", default="3", help="number of sine modes, 1-50 (default: 3)")
    p.add_argument("--dt", default=None, help="time step in s (default: the case's converged "
                   "default)")
    p.add_argument("--t-end", default=None, help="duration in s (default: per case; 3 s for "
                   "table2)")
    p.add_argument("--road", default=None, help=f"road class: {', '.join(road_names())} "
                   "(default: the case's Sn0 -- class B for table2, as the paper; none is a "
                   "smooth road; --set Sn0=... gives any S(n0))")
    p.add_argument("--seed", default="0", help="seed of the road's random phases (default: 0)")
    p.add_argument("--approach", default="0", help="run-in distance on the approach road "
                   "before the beam, m (default: 0, the paper's start)")
    p.add_argument("--unilateral", action="store_true",
                   help="tyres cannot pull: contact force max(0, .)")
    p.add_argument("--set", dest="assignments", action="append", nargs="+", default=[],
                   metavar="NAME=VALUE", help="override a case parameter (SPEC section 7 "
                   "names, SI units); may be repeated")
    p.add_argument("--json", action="store_true", help="print one JSON object of results")
    p.add_argument("--csv", metavar="FILE", help="write the time histories to FILE")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="vbi", description="Nonlinear vehicle-bridge interaction "
                     "workbook (Sheng & Wang 2017).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("cases", help="list the paper's cases, or show one's parameters",
                       description="List the cases, or show one with units and sources.")
    p.add_argument("name", nargs="?", help="show this case's parameters")

    p = sub.add_parser("simulate", help="simulate one crossing",
                       description="Simulate one crossing of CASE.")
    _case_options(p)

    p = sub.add_parser("sweep", help="run a parameter study",
                       description="Run CASE for every value (or grid point) of the "
                       "swept parameters.")
    _case_options(p)
    p.add_argument("--param", action="append", default=[], metavar="NAME",
                   help="parameter to sweep (repeat for a grid)")
    p.add_argument("--values", action="append", default=[], metavar="A:B:STEP|v1,v2,...",
                   help="its values, one --values per --param")
    p.add_argument("--seeds", default="1", help="repeat every run over road seeds 0..K-1 "
                   "(default: 1, the --seed given)")

    p = sub.add_parser("reproduce", help="execute every notebook; write figures/ and "
                       "REPORT.md", description="Execute every notebook headlessly (copies "
                       "under build/), write the figures to figures/ and the report.")
    p.add_argument("--notebooks", default="notebooks", help="folder of notebooks")
    p.add_argument("--build", default="build", help="folder for the executed copies")
    p.add_argument("--figures", default="figures", help="folder for the figures")
    p.add_argument("--report", default="REPORT.md", help="the reproduction report")
    p.add_argument("--timeout", default="1800", help="seconds per notebook cell")
    return parser


def _case_and_options(args) -> tuple[object, SolverOptions]:
    assignments = parse_assignments([a for group in args.assignments for a in group])
    case = load_case(args.case, **assignments)
    options = SolverOptions(model=args.model, ics=args.ics, n_modes=args.modes, dt=args.dt,
                            t_end=args.t_end, road=args.road, seed=args.seed,
                            unilateral=args.unilateral)
    return case, options


def _cmd_cases(args) -> int:
    if args.name is None:
        rows = list_cases()
        width = max(len(n) for n, _ in rows)
        for name, description in rows:
            print(f"{name:<{width}}  {description}")
        return EXIT_OK
    load_case(args.name)  # validates the name and the file
    entries = case_entries(args.name, include_derived=True)
    w = max(len(e.name) for e in entries)
    u = max(len(e.unit) for e in entries)
    for e in entries:
        note = " (derived, not an input)" if e.table == "derived" else ""
        print(f"{e.name:<{w}}  {e.value:<12.6g} {e.unit:<{u}}  {e.source}{note}")
    return EXIT_OK


def _cmd_simulate(args) -> int:
    import json

    from .solver import simulate

    case, options = _case_and_options(args)
    result = simulate(case, options, approach=to_number("approach", args.approach))
    if args.csv:
        result.to_csv(args.csv)
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        width = max(len(k) for k in summary)
        for key, value in summary.items():
            text = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {text}")
    return EXIT_OK


def _cmd_sweep(args) -> int:
    import csv
    import json

    from .sweep import sweep

    case, options = _case_and_options(args)
    if not args.param:
        raise VbiInputError("sweep needs at least one --param NAME with its --values")
    if len(args.param) != len(args.values):
        raise VbiInputError(f"sweep: {len(args.param)} --param but {len(args.values)} "
                            "--values; give one --values per --param")
    params = {name: parse_values(name, text)
              for name, text in zip(args.param, args.values, strict=True)}
    seeds = None
    if args.seeds != "1":
        count = to_number("seeds", args.seeds)
        if count < 1 or count != int(count):
            raise VbiInputError(f"--seeds must be a whole number >= 1, got '{args.seeds}'")
        seeds = range(int(count))
    rows = sweep(case, params, options, seeds=seeds, progress=True,
                 approach=to_number("approach", args.approach))
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    if args.json or not args.csv:
        for row in rows:
            print(json.dumps(row))
    return EXIT_OK


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce  # imports nbclient: only when asked

    try:
        timeout = int(args.timeout)
    except ValueError:
        raise VbiInputError(f"--timeout must be a whole number of seconds, got "
                            f"'{args.timeout}'") from None
    return reproduce(args.notebooks, args.build, args.figures, args.report, timeout=timeout)


_COMMANDS = {"cases": _cmd_cases, "simulate": _cmd_simulate, "sweep": _cmd_sweep,
             "reproduce": _cmd_reproduce}


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return _COMMANDS[args.command](args)
    except VbiInputError as exc:
        print(f"vbi {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
