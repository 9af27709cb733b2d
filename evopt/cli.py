"""The ``evopt`` command line. Exit codes: 0 success, 2 bad input, 3 the solver did not succeed."""

from __future__ import annotations

import argparse
import json
import math
import sys

from tabulate import tabulate

from .errors import InputError
from .inputs.cycles import load_shipped, shipped_cycles
from .inputs.solvers import load_solver
from .model.simulator import Simulator
from .problem import load_problem
from .report.tables import dumps
from .solve.formulations import FORMULATIONS

EXIT_OK, EXIT_INPUT, EXIT_SOLVER = 0, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, exit 2
        raise InputError("command line", None, message)


def _problem_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", help="problem file (TOML), e.g. problems/renault_zoe.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a problem key (repeatable)")
    p.add_argument("--cycle", help="shipped cycle name (same as --set cycle.name=NAME)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _load(args) -> "Problem":  # noqa: F821
    overrides = list(args.overrides)
    if args.cycle:
        overrides.append(f"cycle.name={args.cycle}")
    return load_problem(args.problem, overrides)


def cmd_cycles(args) -> int:
    rows = []
    for name in shipped_cycles():
        c = load_shipped(name)
        rows.append({"cycle": name, "samples": c.n_samples, "duration_s": c.duration_s,
                     "distance_km": round(c.distance_km, 3), "max_speed_kmh": round(c.max_speed_kmh, 1)})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(tabulate(rows, headers="keys"))
    return EXIT_OK


def cmd_simulate(args) -> int:
    problem = _load(args)
    for flag, value, least in (("--e-bat-kwh", args.e_bat_kwh, 0.0), ("--p-max-kw", args.p_max_kw, 0.0), ("--m-load-kg", args.m_load_kg, None)):
        if not math.isfinite(value) or (value <= least if least is not None else value < 0):
            raise InputError("command line", flag, f"must be {'positive' if least is not None else 'non-negative'} and finite, got {value}")
    sim = Simulator(problem).simulate(args.e_bat_kwh, args.p_max_kw, args.m_load_kg)
    if args.plot:
        from .report.figures import cycle_profile

        cycle_profile(sim, problem.spec.name, args.plot)
    if args.json:
        print(json.dumps({"design": sim.design, **sim.metrics}, indent=2))
    else:
        print(f"{problem.spec.name} on {problem.cycle.name}")
        rows = [(f"design {k}", v) for k, v in sim.design.items()] + list(sim.metrics.items())
        print(tabulate(rows, headers=("quantity", "value"), floatfmt=".4g"))
    return EXIT_OK


def _solve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--solver", default="direct_ipopt",
                   help="solver configuration: a file (solvers/*.toml) or a strategy name (direct, ipopt, direct_ipopt, grid)")


def cmd_solve(args) -> int:
    from .solve.sizer import solve

    problem = _load(args)
    result = solve(problem, load_solver(args.solver), args.formulation)
    if args.json:
        print(dumps(result.to_dict()))
    else:
        print(format_result(problem, result))
    return EXIT_OK if result.success else EXIT_SOLVER


def format_result(problem, r) -> str:
    lines = [f"{problem.spec.name}: {r.formulation} formulation, {r.solver} -> {r.status} ({'success' if r.success else 'FAILED'})"]
    if r.message:
        lines.append(r.message)
    lines.append(tabulate([(k, v) for k, v in r.x.items()], headers=("variable", "optimum"), floatfmt=".4f"))
    costs = [("objective J (exact)", r.objective_eur), ("CAPEX", r.capex_eur), ("OPEX", r.opex_eur), ("penalties", r.penalty_eur)]
    lines.append(tabulate(costs, headers=("cost", "EUR"), floatfmt=",.2f"))
    req = [(n, c.value, c.limit, c.unit, c.margin, "yes" if c.active else "", "" if c.multiplier is None else c.multiplier)
           for n, c in r.constraints.items()]
    lines.append(tabulate(req, headers=("requirement", "value", "limit", "unit", "margin", "active", "EUR per unit"), floatfmt=".4g"))
    stages = [(s.name, s.status, s.objective_eur, s.evaluations, s.iterations, s.wall_s) for s in r.stages]
    lines.append(tabulate(stages, headers=("stage", "status", "J [EUR]", "evaluations", "iterations", "wall [s]"), floatfmt=",.3f"))
    return "\n\n".join(lines)


def cmd_compare(args) -> int:
    from pathlib import Path

    from .atomic import write_text
    from .report.comparison import comparison_markdown
    from .report.reading import read_csv
    from .report.tables import write_rows
    from .studies.compare import comparison_rows
    from .studies.progress import QUIET, Progress

    problem = _load(args)
    stem, out = Path(problem.source).stem, Path(args.out)
    rows = comparison_rows(problem, QUIET if args.json else Progress("evopt compare"))
    table = write_rows(rows, out / f"comparison_{stem}.csv")
    text = comparison_markdown(read_csv(table, ("message", "status", "solver_status")))  # the report reads the CSV
    paths = [write_text(out / f"comparison_{stem}.md", text), table]
    if args.json:
        print(dumps({"written": [str(p) for p in paths]}))
    return EXIT_OK


def cmd_reproduce(args) -> int:
    from .reproduce import report_only, reproduce
    from .studies.progress import Progress

    if args.jobs is not None and args.jobs < 1:
        raise InputError("command line", "--jobs", f"must be at least 1, got {args.jobs}")
    if args.report_only and (args.fast or args.jobs is not None):
        raise InputError("command line", "--report-only", "solves nothing: it takes no --fast or --jobs")
    progress = Progress("evopt reproduce")  # one clock for the whole run, passed down
    if args.report_only:
        paths = report_only(args.out, progress)
    else:
        paths = reproduce(args.out, fast=args.fast, jobs=args.jobs, progress=progress)
    if args.json:
        print(dumps({"written": [str(p) for p in paths]}))
    return EXIT_OK


def cmd_sweep(args) -> int:
    """Re-solve over a grid of problem keys (evopt.sweep): one CSV row per point and formulation."""
    from .inputs.overrides import parse_override
    from .report.tables import to_csv
    from .studies.sweep import parse_vary, run_sweep

    vary = {}
    for spec in args.vary:
        key, values = parse_vary(spec)
        if key in vary:
            raise InputError("--vary", key, "is given twice")
        vary[key] = values
    for text in args.overrides:
        key = ".".join(parse_override(text)[0])
        if key in vary:
            raise InputError("--set", key, "is also varied with --vary: give it once")
    rows = run_sweep(_load(args), vary, args.formulation or ["penalty"], load_solver(args.solver), args.workers,
                     args.scheduler, args.out, args.resume, progress=True, chain=args.chain)
    if args.json:
        print(dumps(rows))
    elif args.out is None:
        print(to_csv(rows), end="")
    else:
        failed = sum(not r["success"] for r in rows)
        print(f"{len(rows)} rows written to {args.out}" + (f"; {failed} did not succeed" if failed else ""))
    return EXIT_OK if all(r["success"] for r in rows) else EXIT_SOLVER


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="evopt", description="Size battery-electric vehicles: battery, motor and payload at least cost.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("cycles", help="list the shipped drive cycles")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_cycles)

    p = sub.add_parser("simulate", help="drive one design over the cycle")
    _problem_args(p)
    p.add_argument("--e-bat-kwh", type=float, required=True, help="battery capacity [kWh]")
    p.add_argument("--p-max-kw", type=float, required=True, help="peak motor power [kW]")
    p.add_argument("--m-load-kg", type=float, required=True, help="payload [kg]")
    p.add_argument("--plot", metavar="FILE.png", help="write speed, output power and SoC over time")
    p.set_defaults(run=cmd_simulate)

    p = sub.add_parser("solve", help="find the least-cost design")
    _problem_args(p)
    _solve_args(p)
    p.add_argument("--formulation", default="penalty", choices=FORMULATIONS)
    p.set_defaults(run=cmd_solve)

    p = sub.add_parser("compare", help="every formulation with every solver strategy, and the penalty-weight study")
    _problem_args(p)
    p.add_argument("--out", default="results", help="folder for the Markdown and CSV files (default results/)")
    p.set_defaults(run=cmd_compare)

    p = sub.add_parser("sweep", help="re-solve over a grid of problem keys, one CSV row per point and formulation")
    _problem_args(p)
    _solve_args(p)
    p.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:COUNT",
                   help="a problem key and numpy.linspace(START, STOP, COUNT) values (repeatable: the full grid)")
    p.add_argument("--formulation", action="append", choices=FORMULATIONS, help="repeatable (default penalty)")
    p.add_argument("--out", metavar="FILE.csv", help="the CSV, appended point by point (default: CSV on stdout)")
    p.add_argument("--workers", type=int, default=1,
                   help="worker processes on this machine (default 1; with --scheduler local: the cluster's, default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS|local",
                   help="run on a Dask cluster: a scheduler address, or local (pip install evopt[dask])")
    p.add_argument("--resume", action="store_true", help="keep the rows already in --out and solve the rest")
    p.add_argument("--chain", type=int, default=10, metavar="N",
                   help="warm-start chains of at most N points, each started cold (default 10; 1: all cold)")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("reproduce", help="the paper's study for both shipped vehicles, number by number, and its extensions")
    p.add_argument("--out", default="results", help="folder for the reports, CSVs and figures/ (default results/)")
    p.add_argument("--fast", action="store_true", help="reduced grids and sweeps (about 20-30 s; for tests)")
    p.add_argument("--jobs", type=int, default=None, help="processes, one vehicle each (default: up to 2, by the CPU count)")
    p.add_argument("--report-only", action="store_true",
                   help="rebuild every report and figure from the CSVs in --out, without solving")
    p.add_argument("--json", action="store_true", help="print the written paths as one JSON object")
    p.set_defaults(run=cmd_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except InputError as err:
        print(f"evopt: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:  # e.g. piped into head
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt:
        print("evopt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
