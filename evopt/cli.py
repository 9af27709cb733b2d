"""The ``evopt`` command line.

Exit codes: 0 success; 2 bad input (one line on stderr; with ``--json`` also an error object on
stdout); 3 the solver did not succeed (the result is still printed); 130 interrupted (Ctrl-C);
143 terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import warnings

from .errors import EvoptWarning, InputError

EXIT_OK, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 2, 3, 130, 143
FORMULATION_CHOICES = ("penalty", "constrained", "slack")  # evopt.optimize.formulations.FORMULATIONS
DEFAULT_FORMULATION = "constrained"  # its optimum meets every requirement (or says it cannot)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, exit 2
        raise InputError("command line", None, message)


def dumps(obj) -> str:
    """Strict JSON: a non-finite number becomes null."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(obj), indent=2, default=float, allow_nan=False)


def _problem_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", help="a problem file (TOML) or the name of a shipped problem (evopt problems lists them)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a problem key (repeatable; evopt keys lists them)")
    p.add_argument("--cycle", help="a shipped cycle, the same as --set cycle.name=NAME")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _load(args):
    from .problem import load_problem

    overrides = list(args.overrides)
    if args.cycle:
        overrides.append(f"cycle.name={args.cycle}")
    return load_problem(args.problem, overrides)


def problem_header(problem, overrides: list[str]) -> dict:
    """What a JSON output says of its problem: name, source file, evopt version, every --set."""
    from .inputs.overrides import parse_override

    changed = {".".join(key): value for key, value in (parse_override(o) for o in overrides)}
    from . import __version__

    return {"evopt_version": __version__, "problem": {"name": problem.spec.name, "source": problem.source,
                                                    "overrides": changed}}


def cmd_cycles(args) -> int:
    from .inputs.cycles import load_shipped, shipped_cycles

    rows = []
    for name in shipped_cycles():
        c = load_shipped(name)
        rows.append({"cycle": name, "samples": c.n_samples, "duration_s": c.duration_s,
                     "distance_km": round(c.distance_km, 3), "max_speed_kmh": round(c.max_speed_kmh, 1)})
    _print_rows(rows, args.json)
    return EXIT_OK


def cmd_problems(args) -> int:
    from .inputs.shipped import PROBLEM_DIR, shipped_problems
    from .inputs.toml import read_toml

    rows = []
    for name in shipped_problems():
        path = PROBLEM_DIR / f"{name}.toml"
        first = next((ln.lstrip("# ").strip() for ln in path.read_text().splitlines() if ln.startswith("#")), "")
        rows.append({"problem": name, "name": read_toml(path).get("name", ""), "description": first})
    _print_rows(rows, args.json)
    return EXIT_OK


def cmd_keys(args) -> int:
    from .inputs.reference import key_rows, value_of
    from .model.requirements import nlp_parameter

    problem = _load(args) if args.problem else None
    rows = []
    for r in key_rows():
        row = {"key": r["key"], "unit": r["unit"]}
        if problem is not None:
            row["value"] = value_of(problem.spec, r["key"])
        row["re-solve"] = "parameter" if nlp_parameter(r["key"]) else "rebuild"
        row.update(default=r["default"], range=r["range"], meaning=r["meaning"])
        rows.append(row)
    if args.markdown:
        from .inputs.reference import markdown

        print(markdown(), end="")
    else:
        _print_rows(rows, args.json)
    return EXIT_OK


def _print_rows(rows: list[dict], as_json: bool) -> None:
    if as_json:
        print(dumps(rows))
    else:
        from tabulate import tabulate

        print(tabulate(rows, headers="keys", disable_numparse=True))


def cmd_simulate(args) -> int:
    from .model.simulator import simulate

    problem = _load(args)
    plot = _plot_path(args.plot, problem) if args.plot else None
    if plot is not None:  # checked before the work
        from .report.figures import CYCLE_PROFILE_IN, FigureFormat, cycle_profile

        fmt = FigureFormat(plot.suffix[1:].lower(), args.dpi, CYCLE_PROFILE_IN[0] * CYCLE_PROFILE_IN[1])
    given = {"--e-bat-kwh": args.e_bat_kwh, "--p-max-kw": args.p_max_kw, "--m-load-kg": args.m_load_kg}
    for flag, value in given.items():
        least = None if flag == "--m-load-kg" else 0.0
        if value is not None and (not math.isfinite(value) or (value <= least if least is not None else value < 0)):
            raise InputError("command line", flag, f"must be {'positive' if least is not None else 'non-negative'} and finite, got {value}")
    sim = simulate(problem, *given.values())  # values not given: the vehicle as built
    if plot is not None:
        cycle_profile(sim, problem.spec.name, fmt.target(plot))
    if args.json:
        print(dumps({**problem_header(problem, args.overrides), "design": sim.design, **sim.metrics}))
    else:
        from tabulate import tabulate

        print(f"{problem.spec.name} on {problem.cycle.name}")
        rows = [(f"design {k}", v) for k, v in sim.design.items()] + list(sim.metrics.items())
        print(tabulate(rows, headers=("quantity", "value"), floatfmt=".4g"))
    return EXIT_OK


def _plot_path(given: str, problem):
    from pathlib import Path

    from .atomic import check_output

    if Path(given).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise InputError("--plot", given, "a figure is written as .png, .svg or .pdf: name the file with one of them")
    return check_output(given, inputs=problem.input_files(), what="--plot")


def cmd_import_fastsim(args) -> int:
    from .inputs.case import Case
    from .inputs.fastsim import import_fastsim

    command = "evopt import-fastsim " + shlex.join(args.argv)
    imported = import_fastsim(args.vehicle, args.template, command)
    for note in imported.notes:
        print(f"evopt: not mapped: {note}", file=sys.stderr)
    if args.out:
        from .atomic import check_output, write_text

        inputs = [args.vehicle] + ([args.template] if args.template else [])
        write_text(check_output(args.out, inputs=inputs, what="-o"), imported.text)
        Case.from_file(args.out)  # the written file loads and validates
    else:
        print(imported.text, end="")
    return EXIT_OK


def cmd_solve(args) -> int:
    from .optimize.sizer import solve

    problem = _load(args)
    result = solve(problem, args.solver, args.formulation, sensitivities=args.sensitivities)
    if args.json:
        print(dumps({**problem_header(problem, args.overrides), **result.to_dict()}))
    else:
        print(format_result(problem, result))
    unmet = [n for n, c in result.constraints.items() if c.margin < -1e-6 * max(1.0, abs(c.limit))]
    if result.success and unmet:
        print(f"evopt: warning: the {result.formulation} optimum does not meet {', '.join(unmet)} (penalised, not"
              " required); --formulation constrained meets every requirement", file=sys.stderr)
    return EXIT_OK if result.success else EXIT_SOLVER


def format_result(problem, r) -> str:
    from tabulate import tabulate

    lines = [f"{problem.spec.name}: {r.formulation} formulation, {r.solver} -> {r.status} ({'success' if r.success else 'FAILED'})"]
    if r.message:
        lines.append(r.message)
    lines.append(tabulate([(k, v) for k, v in r.x.items()], headers=("variable", "optimum"), floatfmt=".4f"))
    costs = [("objective J (exact)", r.objective_eur), ("CAPEX", r.capex_eur), ("OPEX", r.opex_eur), ("penalties", r.penalty_eur)]
    lines.append(tabulate(costs, headers=("cost", "EUR"), floatfmt=",.2f"))
    req = [(n, c.value, c.limit, c.unit, c.margin, "yes" if c.active else "", "" if c.multiplier is None else c.multiplier)
           for n, c in r.constraints.items()]
    lines.append(tabulate(req, headers=("requirement", "value", "limit", "unit", "margin", "active", "EUR per unit"), floatfmt=".4g"))
    if r.sensitivities:
        sens = sorted(r.sensitivities.items(), key=lambda kv: -abs(kv[1]))
        lines.append(tabulate(sens, headers=("parameter", "dJ*/dp [EUR per unit]"), floatfmt=".6g"))
    stages = [(s.name, s.status, s.solver_status, s.objective_eur, s.evaluations, s.iterations, s.wall_s) for s in r.stages]
    lines.append(tabulate(stages, headers=("stage", "status", "solver status", "J [EUR]", "evaluations", "iterations", "wall [s]"),
                          floatfmt=",.3f"))
    return "\n\n".join(lines)


def cmd_compare(args) -> int:
    from pathlib import Path

    from .atomic import check_output, output_lock, write_text
    from .report.comparison import comparison_markdown
    from .report.reading import read_csv
    from .report.tables import write_rows
    from .studies.compare import comparison_rows
    from .studies.progress import QUIET, Progress

    problem = _load(args)
    stem, out = Path(problem.source).stem, check_output(args.out, inputs=problem.input_files(), folder=True)
    with output_lock(out, folder=True):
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
    from .atomic import check_output, output_lock
    from .report.figures import FigureFormat

    fmt = FigureFormat(args.format, args.dpi)
    out = check_output(args.out, folder=True)
    progress = Progress("evopt reproduce")  # one clock for the whole run, passed down
    with output_lock(out, folder=True):
        if args.report_only:
            paths = report_only(out, progress, fmt)
        else:
            paths = reproduce(out, fast=args.fast, jobs=args.jobs, progress=progress, fmt=fmt)
    if args.json:
        print(dumps({"written": [str(p) for p in paths]}))
    return EXIT_OK


def cmd_sweep(args) -> int:
    """Re-solve over a grid of problem keys: one CSV row per point and formulation."""
    from .inputs.overrides import parse_override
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
    problem = _load(args)
    rows = run_sweep(problem, vary, args.formulation or [DEFAULT_FORMULATION], args.solver, args.workers,
                     args.scheduler, args.out, args.resume, progress=sys.stderr.isatty(), chain=args.chain)
    if args.json:
        print(dumps({**problem_header(problem, args.overrides), "rows": [nested_row(r, list(vary)) for r in rows]}))
    elif args.out is None:
        from .rows import to_csv

        print(to_csv(rows), end="")
    else:
        failed = sum(not r["success"] for r in rows)
        print(f"{len(rows)} rows written to {args.out}" + (f"; {failed} did not succeed" if failed else ""))
    return EXIT_OK if all(r["success"] for r in rows) else EXIT_SOLVER


def nested_row(row: dict, varied: list[str]) -> dict:
    """A flat sweep row (dotted columns) as the nested object of ``solve --json``, the varied
    problem keys under ``values``: flattening it with dots gives the CSV columns back."""
    out: dict = {}
    for key, value in row.items():
        if key in varied:
            out.setdefault("values", {})[key] = value
            continue
        node, parts = out, key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


_FORMAT = argparse.ArgumentDefaultsHelpFormatter


def _add(sub, name: str, help_text: str, run, problem: bool = True) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help_text, description=help_text, formatter_class=_FORMAT, allow_abbrev=False)
    if problem:
        _problem_args(p)
    p.set_defaults(run=run)
    return p


def _solver_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--solver", default="direct_ipopt",
                   help="a solver configuration: a TOML file or a shipped name (direct, ipopt, direct_ipopt, grid)")


def _add_listings(sub) -> None:
    p = _add(sub, "cycles", "list the shipped drive cycles", cmd_cycles, problem=False)
    p.add_argument("--json", action="store_true", help="print JSON")
    p = _add(sub, "problems", "list the shipped problem files", cmd_problems, problem=False)
    p.add_argument("--json", action="store_true", help="print JSON")
    p = _add(sub, "keys", "the problem-file reference: every key, its unit, its value in PROBLEM, and whether a re-solve"
             " reuses the built NLP for it", cmd_keys, problem=False)
    p.add_argument("problem", nargs="?", help="a problem file or shipped name whose values to show")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a problem key (repeatable)")
    p.add_argument("--cycle", help="a shipped cycle, the same as --set cycle.name=NAME")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--markdown", action="store_true", help="print the reference as Markdown (docs/problem-files.md)")


def _add_solving(sub) -> None:
    p = _add(sub, "simulate", "drive one design over the cycle", cmd_simulate)
    p.add_argument("--e-bat-kwh", type=float, help="battery capacity [kWh] (default vehicle.battery_capacity_kwh)")
    p.add_argument("--p-max-kw", type=float, help="peak motor power [kW] (default vehicle.motor_power_kw)")
    p.add_argument("--m-load-kg", type=float, help="payload [kg] (default 0, or variables.payload_kg when fixed)")
    p.add_argument("--plot", metavar="FILE.png", help="write speed, output power and SoC over time (.png, .svg or .pdf)")
    p.add_argument("--dpi", type=int, default=120, help="resolution of a PNG figure")

    p = _add(sub, "import-fastsim", "a FASTSim 3.x BEV vehicle file as an evopt problem file", cmd_import_fastsim,
             problem=False)
    p.add_argument("vehicle", help="FASTSim vehicle YAML, e.g. tests/data/fastsim/2022_Renault_Zoe_ZE50_R135.yaml")
    p.add_argument("-o", "--out", metavar="PROBLEM.toml", help="write the problem file here (default: stdout)")
    p.add_argument("--template", metavar="PROBLEM.toml",
                   help="prices, requirements, penalties, bounds and cycle from this file (default: the paper's Zoe)")

    p = _add(sub, "solve", "find the least-cost design", cmd_solve)
    _solver_arg(p)
    p.add_argument("--formulation", default=DEFAULT_FORMULATION, choices=FORMULATION_CHOICES,
                   help="constrained: every requirement met; penalty: the paper's penalised J; slack: its exact reformulation")
    p.add_argument("--sensitivities", action="store_true",
                   help="also dJ*/dp for every numeric key of the problem [EUR per unit of the key]")

    p = _add(sub, "compare", "every formulation with every solver strategy, and the penalty-weight study", cmd_compare)
    p.add_argument("--out", default="results", help="folder for the Markdown and CSV files")


def _add_studies(sub) -> None:
    p = _add(sub, "sweep", "re-solve over a grid of problem keys, one CSV row per point and formulation", cmd_sweep)
    _solver_arg(p)
    p.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:COUNT",
                   help="a problem key and numpy.linspace(START, STOP, COUNT) values (repeatable: the full grid)")
    p.add_argument("--formulation", action="append", choices=FORMULATION_CHOICES,
                   help=f"repeatable (default: {DEFAULT_FORMULATION})")
    p.add_argument("--out", metavar="FILE.csv", help="the CSV, appended point by point (default: CSV on stdout)")
    p.add_argument("--workers", type=int, default=1,
                   help="worker processes on this machine (with --scheduler local: the cluster's workers)")
    p.add_argument("--scheduler", metavar="ADDRESS|local",
                   help="run on a Dask cluster: a scheduler address, or local (pip install evopt[dask])")
    p.add_argument("--resume", action="store_true", help="keep the rows already in --out and solve the rest")
    p.add_argument("--chain", type=int, default=10, metavar="N",
                   help="warm-start chains of at most N points, each started cold (1: every point cold)")

    p = _add(sub, "reproduce", "the paper's study for both shipped vehicles, number by number, and its extensions",
             cmd_reproduce, problem=False)
    p.add_argument("--out", default="results", help="folder for the reports, CSVs and figures/")
    p.add_argument("--fast", action="store_true", help="reduced grids and sweeps (a test run)")
    p.add_argument("--jobs", type=int, default=None, help="processes, one vehicle each (default: up to 2, by the CPU count)")
    p.add_argument("--report-only", action="store_true",
                   help="rebuild every report and figure from the CSVs in --out, without solving")
    p.add_argument("--format", default="png", choices=("png", "svg", "pdf"), help="file format of the figures")
    p.add_argument("--dpi", type=int, default=120, help="resolution of PNG figures")
    p.add_argument("--json", action="store_true", help="print the written paths as one JSON object")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="evopt", description="Size battery-electric vehicles: battery, motor and payload at least cost.",
                     formatter_class=_FORMAT, allow_abbrev=False)  # --jso is not --json
    from . import __version__

    parser.add_argument("--version", action="version", version=f"evopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    _add_listings(sub)
    _add_solving(sub)
    _add_studies(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is (so that the same clean-up as for Ctrl-C runs)."""

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.args == self.args

    def __hash__(self) -> int:
        return hash((type(self), self.args))


def _terminate(signum, frame):
    raise Terminated


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    handlers = _install_signals()
    shown = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        args = build_parser().parse_args(argv)
        args.argv = argv[1:]
        code = args.run(args)
        if handlers.get("interrupted"):  # CasADi ended a solve on Ctrl-C instead of raising
            raise KeyboardInterrupt
        return code
    except InputError as err:
        print(f"evopt: error: {err}", file=sys.stderr)
        if "--json" in argv:
            try:
                print(dumps({"error": str(err), "key": err.key, "source": err.source}))
            except BrokenPipeError:
                sys.stderr.close()
        return EXIT_INPUT
    except BrokenPipeError:  # e.g. piped into head
        sys.stderr.close()
        return EXIT_OK
    except OSError as err:  # a file the system refuses (a path too long, a permission): one line
        from .atomic import short

        where = f"{short(err.filename)}: " if err.filename else ""
        print(f"evopt: error: {where}{err.strerror or err}", file=sys.stderr)
        return EXIT_INPUT
    except Terminated:
        print("evopt: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("evopt: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        warnings.showwarning = shown
        _restore_signals(handlers)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """An EvoptWarning as one ``evopt: warning:`` line; other warnings as Python shows them."""
    if issubclass(category, EvoptWarning):
        print("evopt: warning: " + " ".join(str(message).splitlines()), file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _install_signals() -> dict:
    """SIGTERM raises Terminated; Ctrl-C is noted as well as raised (CasADi may swallow it)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    state: dict = {}

    def interrupt(signum, frame):
        state["interrupted"] = True
        raise KeyboardInterrupt

    state["previous"] = (signal.signal(signal.SIGINT, interrupt), signal.signal(signal.SIGTERM, _terminate))
    return state


def _restore_signals(state: dict) -> None:
    import signal

    if "previous" in state:
        signal.signal(signal.SIGINT, state["previous"][0])
        signal.signal(signal.SIGTERM, state["previous"][1])


if __name__ == "__main__":
    sys.exit(main())
