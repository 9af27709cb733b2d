"""Parameter sweeps over any problem keys: ``evopt sweep`` and :func:`run_sweep` (issues 4-6).

A sweep re-solves one problem over the full grid of one or more varied keys (``section.key``,
e.g. ``variables.payload_kg``, ``costs.battery_eur_per_kwh``, ``vehicle.curb_mass_kg``), in one
or more formulations, and gives one row per (point, formulation): the varied values, the
optimum x, J and its parts (CAPEX, OPEX, each penalty), the metrics, each requirement's margin
and multiplier, the solver facts, ``success`` and ``status`` (:func:`evopt.report.result_row`,
plus the columns ``point``, one per varied key, ``start``, ``penalty.*`` and ``message``).

Points
    The grid is the Cartesian product of the varied values in the order the keys are given, the
    last key varying fastest; ``point`` is the index in that order. A ``--vary`` spec
    ``KEY=START:STOP:COUNT`` gives ``numpy.linspace(START, STOP, COUNT)``. Every point's values
    are validated up front like ``--set`` values (one-line :class:`~evopt.errors.InputError`).

Re-solving, not rebuilding
    Keys that are NLP parameters (``costs.*``, ``penalties.*``, ``requirements.range_min_km``,
    ``requirements.c_rate_max_per_h``, ``requirements.soc_min`` and every ``variables.*``) are
    re-solved on one :class:`~evopt.strategies.Sizer` through ``param_changes``: the NLP is
    built once per formulation (per worker). A varied variable given as bounds in the problem is
    first fixed (at its first grid value, with ``Problem.with_overrides``) so that it becomes a
    parameter; its bounds no longer apply, so ``variables.payload_kg=0:600:7`` is valid. Every
    other numeric key (vehicle physics, powertrain, battery, regen, ``requirements.perf_*``)
    changes the model: such points get their own problem (``Problem.with_overrides``) and Sizer,
    a few of which are kept per worker for reuse.

Warm starts, and why the results do not depend on the workers
    The points of each formulation are cut into *chains*: runs of at most ``chain`` (default
    10) consecutive points along the last varied key (a chain never crosses from the end of one
    line of the grid to the start of the next). The first point of a chain is solved cold, with
    the configured strategy (default ``direct_ipopt``: DIRECT seeds IPOPT). Each further point
    is solved warm: IPOPT alone (one start, the configuration's final smoothing width) from the
    previous point's optimum, moved along the secant through the two optima before it (from the
    third point of a chain on); if that does not succeed, the point is solved cold instead. The
    ``start`` column says which: ``cold``, ``warm`` or ``cold-after-warm``. Strategies without
    an IPOPT stage (``direct``, ``grid``) solve every point cold. Solves keep no other state, so
    every point's result is fixed by the chain structure alone: the serial run, ``workers=N``,
    a Dask cluster and an interrupted-and-resumed run give the same rows, bit for bit (a resumed
    chain warm-starts from the optima read back from the CSV, whose floats round-trip exactly).
    This is why the work is cut into chains of a fixed length rather than into one contiguous
    chunk per worker: those would make the results depend on N. ``chain=1`` solves every point
    cold.

    Measured on the Zoe (warm against ``chain=1``, every point cold; sweeps of the fixed
    payload 0-600 kg, 100 points; the battery price, motor price, range limit, range penalty
    weight, 20-30 points each; curb mass and performance grade (rebuilt problems), 10 points
    each; penalty, constrained and slack): the largest difference in J is 1.7e-8 relative (most
    are below 1e-9), no warm solve failed, and no warm optimum was worse than the cold one by
    more than that. CPU time on the payload sweep: penalty 1.3 s warm against 5.7 s cold,
    constrained 5.8 s against 10.1 s, slack no gain (its slack variables dominate). Warm
    starting can in principle follow one local optimum past the point where another becomes
    better; the cold start of every chain bounds how far.

Parallel runs
    ``workers=N`` runs the solves in N worker processes (``concurrent.futures``; forked from a
    forkserver that has imported evopt, or spawned where there is none); a
    ``scheduler`` (a Dask scheduler address, ``"local"`` for a ``distributed.LocalCluster`` of
    2 worker processes, or a ``distributed.Client``) runs them on a Dask cluster. The unit of
    work is one point; a chain's next point is submitted when its previous one is done (and is
    taken up next, depth first), and each worker keeps its Sizers, so each worker process
    builds each NLP once. A process
    solves one point at a time (IPOPT's linear solvers are not all thread-safe), so run Dask
    workers with one thread each (``dask worker ADDRESS --nthreads 1 --nworkers N``). Dask is
    an optional extra (``pip install evopt[dask]``), imported only when a scheduler is given;
    the workers must be able to import ``evopt``.

The output file
    Without ``resume`` an existing ``out`` is replaced at the start (by an empty file, written
    atomically), so an interrupted run leaves the points it finished, ready for ``resume``.
    Each finished point is appended as one line (flush and fsync) as soon as it is done, in
    completion order. ``resume=True`` reads the file, drops a partially written last line
    (one without its newline: a process killed mid-write), checks that the rows belong to this
    sweep (the same columns, grid values, formulations and solver; else an InputError), keeps
    them and solves only the missing (point, formulation) pairs. At the end the rows are sorted
    by point and formulation (in the order of ``evopt.formulation.FORMULATIONS``) and the file
    is rewritten atomically, so it is identical whatever the order of completion. The rows hold
    no wall times for the same reason. Two sweeps must not write the same file at once.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import io
import itertools
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
import uuid
from collections import OrderedDict, deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_text
from ..errors import InputError
from ..inputs.overrides import apply_overrides, lists
from ..inputs.schema import VARIABLE_NAMES, ProblemSpec
from ..inputs.solvers import SolverConfig, load_solver
from ..inputs.validation import validate
from ..model.requirements import PARAM_NAMES
from ..problem import Problem
from ..report.tables import to_csv
from ..solve.formulations import FORMULATIONS
from ..solve.result import SizingResult

__all__ = ["DEFAULT_CHAIN", "grid_points", "make_row", "parse_vary", "read_rows", "run_sweep", "warm_config"]

DEFAULT_CHAIN = 10  # points per warm-start chain (the first of each is solved cold)
SIZERS_PER_WORKER = 4  # problem variants (rebuild keys) whose Sizers a worker keeps
PARAM_SECTIONS = ("costs", "requirements", "penalties")  # their keys named in PARAM_NAMES are NLP parameters
SPEC_EXAMPLE = "e.g. variables.payload_kg=0:600:7"
_INT_COLUMNS = ("point", "evaluations", "iterations")
_STR_COLUMNS = ("formulation", "start", "solver", "status", "solver_status", "message")


# -- the grid -----------------------------------------------------------------------------------
def parse_vary(spec: str, source: str = "--vary") -> tuple[str, np.ndarray]:
    """``'KEY=START:STOP:COUNT'`` -> (KEY, numpy.linspace(START, STOP, COUNT)); the key's syntax
    only (:func:`run_sweep` checks it against the problem)."""
    if "=" not in spec:
        raise InputError(source, spec, f"expected KEY=START:STOP:COUNT, {SPEC_EXAMPLE}")
    key, rng = (s.strip() for s in spec.split("=", 1))
    if not key:
        raise InputError(source, spec, f"empty key: expected KEY=START:STOP:COUNT, {SPEC_EXAMPLE}")
    parts = [p.strip() for p in rng.split(":")]
    if len(parts) != 3:
        raise InputError(source, key, f"expected START:STOP:COUNT after '=', got {rng!r} ({SPEC_EXAMPLE})")
    ends = []
    for what, text in zip(("START", "STOP"), parts[:2]):
        try:
            value = float(text)
        except ValueError:
            raise InputError(source, key, f"{what} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise InputError(source, key, f"{what} must be finite, got {text!r}")
        ends.append(value)
    try:
        count = int(parts[2])
    except ValueError:
        raise InputError(source, key, f"COUNT must be a positive integer, got {parts[2]!r}") from None
    if count < 1:
        raise InputError(source, key, f"COUNT must be a positive integer, got {parts[2]!r}")
    return key, np.linspace(ends[0], ends[1], count)


@dataclass(frozen=True)
class _Axis:
    key: str  # section.key
    values: tuple[float, ...]
    param: str | None  # the NLP parameter it sets, or None: the point needs its own problem


def _axis(problem: Problem, key: str, values, source: str) -> _Axis:
    apply_overrides({}, {key: 0.0}, source)  # unknown section or key: InputError with the nearest name
    parts = key.split(".")
    if len(parts) != 2:
        raise InputError(source, key, "expected section.key, " + SPEC_EXAMPLE)
    section, name = parts
    current = getattr(getattr(problem.spec, section), name)
    if isinstance(current, bool) or not isinstance(current, (int, float, tuple)):
        raise InputError(source, key, f"is not a numeric key (it holds {current!r}); vary a number, {SPEC_EXAMPLE}")
    try:
        vals = tuple(float(v) for v in np.asarray(values, dtype=float).ravel())
    except (TypeError, ValueError):
        raise InputError(source, key, f"values must be numbers, got {values!r}") from None
    if not vals:
        raise InputError(source, key, "needs at least one value")
    if not all(math.isfinite(v) for v in vals):
        raise InputError(source, key, "values must be finite")
    is_param = section == "variables" or (section in PARAM_SECTIONS and name in PARAM_NAMES)
    return _Axis(key, vals, name if is_param else None)


def grid_points(vary: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    """Every combination of the varied values, the last key varying fastest."""
    keys = list(vary)
    return [dict(zip(keys, map(float, combo))) for combo in itertools.product(*(vary[k] for k in keys))]


# -- solving one point (in the main process or in a worker) --------------------------------------
@dataclass(frozen=True)
class _Task:
    token: str  # this sweep: workers key their Sizers by it
    point: int
    formulation: str
    values: tuple[tuple[str, float], ...]  # the varied keys' values (the row's columns)
    rebuild: tuple[tuple[str, float], ...]  # overrides that need their own problem
    params: tuple[tuple[str, float], ...]  # NLP parameter changes
    x0: tuple[float, ...] | None  # warm start (from the chain's previous optima) or None: solve cold


def warm_config(config: SolverConfig) -> SolverConfig | None:
    """IPOPT alone from a given start at the configuration's final smoothing width (None for
    strategies without an IPOPT stage: their points are all solved cold)."""
    if config.strategy not in ("ipopt", "direct_ipopt"):
        return None
    ipopt = config.ipopt.model_copy(update={"starts": 1, "widths_w": config.ipopt.widths_w[-1:]})
    return config.model_copy(update={"strategy": "ipopt", "ipopt": ipopt, "name": f"{config.label} (warm)"})


class _Worker:
    """One thread's Sizers for one sweep: the base problem's, and a few rebuilt variants'."""

    def __init__(self, token: str, problem: Problem, config: SolverConfig):
        self.token, self.problem, self.config = token, problem, config
        self.warm = warm_config(config)
        self.sizers: OrderedDict = OrderedDict()

    def sizers_for(self, rebuild: tuple):
        from ..solve.sizer import Sizer

        if rebuild in self.sizers:
            self.sizers.move_to_end(rebuild)
            return self.sizers[rebuild]
        problem = self.problem.with_overrides(dict(rebuild)) if rebuild else self.problem
        cold = Sizer(problem, self.config)
        pair = (cold, cold.with_config(self.warm) if self.warm is not None else None)
        self.sizers[rebuild] = pair
        while len(self.sizers) > SIZERS_PER_WORKER:
            self.sizers.popitem(last=False)
        return pair

    def solve(self, task: _Task) -> dict:
        cold, warm = self.sizers_for(task.rebuild)
        params = dict(task.params)
        if task.x0 is not None and warm is not None:
            r, start = warm.solve(task.formulation, x0=np.array(task.x0), **params), "warm"
            if not r.success:
                r, start = cold.solve(task.formulation, **params), "cold-after-warm"
        else:
            r, start = cold.solve(task.formulation, **params), "cold"
        return make_row(r, task.point, dict(task.values), start, self.config.label)


_local = threading.local()  # one _Worker per thread (Dask may run tasks in threads)
_SOLVING = threading.Lock()  # one solve at a time per process: IPOPT's linear solvers are not all thread-safe


def _solve(task: _Task, problem: Problem, config: SolverConfig) -> dict:
    with _SOLVING:
        worker = getattr(_local, "worker", None)
        if worker is None or worker.token != task.token:
            worker = _local.worker = _Worker(task.token, problem, config)
        return worker.solve(task)


_POOL: tuple | None = None  # (problem, config) in a worker process of the process pool


def _pool_init(problem: Problem, config: SolverConfig, main_pid: int) -> None:
    global _POOL
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    _POOL = (problem, config)
    threading.Thread(target=_exit_with, args=(main_pid,), daemon=True).start()


def _exit_with(pid: int, every_s: float = 0.5) -> None:
    """End this worker when the sweep's main process is gone (killed: it cannot shut the pool
    down, and an idle worker would otherwise wait for work for ever)."""
    while _alive(pid):
        time.sleep(every_s)
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    try:  # a killed process stays a zombie until its parent reaps it
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _pool_solve(task: _Task) -> dict:
    return _solve(task, *_POOL)


def make_row(r: SizingResult, point: int, values: dict, start: str, solver: str) -> dict:
    """One sweep row: point, the varied values, formulation and start, then the result's row
    (:func:`evopt.report.result_row`, without its wall time) and each penalty."""
    row = {"point": point, **values, "formulation": r.formulation, "start": start}
    row.update({k: v for k, v in r.to_dict(flat=True).items() if k not in row})
    row["solver"] = solver
    return row


# -- the output file --------------------------------------------------------------------------
def _line(row: dict, columns: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(["" if row.get(k) is None else row[k] for k in columns])
    return buf.getvalue()


def _typed(column: str, text: str):
    if column in _STR_COLUMNS:
        return text
    if text == "":
        return None
    if column in _INT_COLUMNS:
        return int(text)
    if column == "success" or column.endswith(".active"):
        if text not in ("True", "False"):
            raise ValueError(f"{column} is {text!r}")
        return text == "True"
    return float(text)


def read_rows(path: str | Path) -> tuple[list[str], list[dict], bool]:
    """A sweep CSV -> (columns, typed rows, whether a partial last line was dropped)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return [], [], False
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(str(path), None, f"cannot read the sweep file to resume ({err})") from None
    partial = bool(text) and not text.endswith("\n")
    if partial:  # killed mid-write: the line has no newline yet
        text = text[: text.rfind("\n") + 1]
    records = list(csv.reader(io.StringIO(text)))
    if not records:
        return [], [], partial
    columns, rows = records[0], []
    for line_no, rec in enumerate(records[1:], 2):
        if len(rec) != len(columns):
            raise InputError(f"{path}:{line_no}", None, f"has {len(rec)} fields, the header {len(columns)}: "
                             "not a sweep file of this sweep (run without --resume to start over)")
        try:
            rows.append({k: _typed(k, v) for k, v in zip(columns, rec)})
        except ValueError as err:
            raise InputError(f"{path}:{line_no}", None, f"unreadable value ({err}); run without --resume to start over") from None
    return columns, rows, partial


class _Output:
    """The CSV that grows by one flushed line per finished point."""

    def __init__(self, path: Path | None, resume: bool):
        self.path, self.columns, self.file = path, [], None
        self.rows: list[dict] = []
        if path is None:
            return
        if resume:
            self.columns, self.rows, partial = read_rows(path)
            if partial or not self.columns:  # cut the partial line off before appending
                write_text(path, to_csv_text(self.columns, self.rows))
        else:
            write_text(path, "")

    def append(self, row: dict) -> None:
        if self.path is None:
            return
        if not self.columns:
            self.columns = list(row)
            head = _line(dict(zip(self.columns, self.columns)), self.columns)
        else:
            head = ""
            if list(row) != self.columns:
                raise InputError(str(self.path), None, "its columns differ from this sweep's rows "
                                 "(written by another version or sweep); run without --resume to start over")
        if self.file is None:
            self.file = open(self.path, "a", encoding="utf-8", newline="")
        self.file.write(head + _line(row, self.columns))
        self.file.flush()
        os.fsync(self.file.fileno())

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None


def to_csv_text(columns: list[str], rows: list[dict]) -> str:
    if not columns:
        return ""
    return to_csv([{k: row.get(k) for k in columns} for row in rows]) if rows else _line(dict(zip(columns, columns)), columns)


# -- executors ------------------------------------------------------------------------------------
class _Serial:
    capacity = 1

    def __init__(self, problem, config):
        self.problem, self.config = problem, config

    def submit(self, task: _Task):
        fut = cf.Future()
        fut.set_result(_solve(task, self.problem, self.config))
        return fut

    @staticmethod
    def wait(pending):
        return cf.wait(pending, return_when=cf.FIRST_COMPLETED).done

    def close(self, cancel: bool = False):
        if getattr(_local, "worker", None) is not None:
            _local.worker = None  # free the Sizers


class _Processes:
    def __init__(self, problem, config, workers: int):
        self.capacity = 2 * workers  # tasks in flight: a queued one per worker hides the round trip
        self.pool = cf.ProcessPoolExecutor(workers, mp_context=_mp_context(), initializer=_pool_init,
                                           initargs=(problem, config, os.getpid()))

    def submit(self, task: _Task):
        return self.pool.submit(_pool_solve, task)

    @staticmethod
    def wait(pending):
        return cf.wait(pending, return_when=cf.FIRST_COMPLETED).done

    def close(self, cancel: bool = False):
        self.pool.shutdown(wait=True, cancel_futures=cancel)  # a running solve ends within a second


def _mp_context():
    """forkserver where there is one (a clean process that imports evopt once, then forks each
    worker: no inherited threads, no per-worker import), else spawn."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["evopt.sweep", "evopt.strategies"])
        return ctx
    return multiprocessing.get_context("spawn")


class _Dask:
    def __init__(self, problem, config, scheduler, workers: int):
        try:
            import distributed
        except ImportError as err:
            raise InputError("--scheduler", None, f"needs Dask distributed, which is not installed ({err}); "
                             "install it with: pip install 'evopt[dask]'") from None
        self.distributed, self.cluster, self.own_client = distributed, None, True
        if isinstance(scheduler, distributed.Client):
            self.client, self.own_client = scheduler, False
        elif scheduler == "local":
            import logging

            self.cluster = distributed.LocalCluster(n_workers=workers if workers > 1 else 2, threads_per_worker=1,
                                                    processes=True, dashboard_address=None, silence_logs=logging.ERROR)
            self.client = distributed.Client(self.cluster)
        else:
            try:
                self.client = distributed.Client(str(scheduler), timeout="10s")
            except (OSError, TimeoutError, ValueError) as err:
                raise InputError("--scheduler", str(scheduler), f"cannot connect to the Dask scheduler ({err})") from None
        self.capacity = 2 * max(1, sum(self.client.nthreads().values()))  # a queued task per thread
        self.problem = self.client.scatter(problem, broadcast=True, hash=False)
        self.config = config

    def submit(self, task: _Task):
        return self.client.submit(_solve, task, self.problem, self.config, pure=False,
                                  key=f"evopt-sweep-{task.token}-{task.formulation}-{task.point}")

    def wait(self, pending):
        return self.distributed.wait(list(pending), return_when="FIRST_COMPLETED").done

    def close(self, cancel: bool = False):
        if self.own_client:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# -- the sweep --------------------------------------------------------------------------------
@dataclass
class _Chain:
    points: list[int]
    formulation: str
    pos: int = 0
    history: list = field(default_factory=list)  # (last key's value, optimum) of the last <= 2 points

    def start(self, value: float) -> tuple[float, ...] | None:
        """The warm start of the next point (at ``value`` of the last key): the previous
        optimum, moved along the secant through the two before it (None: solve cold)."""
        if not self.history:
            return None
        v1, x1 = self.history[-1]
        if len(self.history) < 2 or self.history[0][0] == v1:
            return tuple(x1)
        v0, x0 = self.history[0]
        t = (value - v1) / (v1 - v0)
        return tuple(float(b + t * (b - a)) for a, b in zip(x0, x1))


def run_sweep(problem: Problem, vary: Mapping[str, Sequence[float]], formulations: Sequence[str] = ("penalty",),
              solver: str | Path | SolverConfig | None = None, workers: int = 1, scheduler=None,
              out: str | Path | None = None, resume: bool = False, progress: bool = False,
              chain: int = DEFAULT_CHAIN) -> list[dict]:
    """Solve ``problem`` at every point of the grid over ``vary`` (``{'section.key': values}``) in
    each formulation; return the rows sorted by (point, formulation) and, with ``out``, write
    them to a CSV as they finish (see the module docstring for warm starts, ``resume`` and the
    parallel runs). ``progress``: a tqdm bar on stderr when stderr is a terminal."""
    if not vary:
        raise InputError("--vary", None, f"give at least one key to vary, {SPEC_EXAMPLE}")
    formulations = list(dict.fromkeys(formulations or ("penalty",)))
    for f in formulations:
        if f not in FORMULATIONS:
            raise InputError("--formulation", f, f"unknown formulation (choose from {', '.join(FORMULATIONS)})")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("--workers", None, f"must be a positive integer, got {workers!r}")
    if isinstance(chain, bool) or not isinstance(chain, int) or chain < 1:
        raise InputError("--chain", None, f"must be a positive integer, got {chain!r}")
    if resume and out is None:
        raise InputError("--resume", None, "needs an output file (--out FILE.csv) to resume")
    config = load_solver(solver)
    axes = [_axis(problem, key, values, "--vary") for key, values in vary.items()]
    points = grid_points({a.key: a.values for a in axes})
    base = _base_problem(problem, axes, points)
    if "slack" in formulations and base.spec.regen.enabled:
        raise InputError("--formulation", "slack", "needs regen.enabled = false; use penalty or constrained")

    token = uuid.uuid4().hex
    keys = [a.key for a in axes]
    params_of = {a.key: a.param for a in axes if a.param is not None}
    tasks_left = {(i, f) for i in range(len(points)) for f in formulations}

    output = _Output(Path(out) if out is not None else None, resume)
    done: dict[tuple[int, str], dict] = {}
    for row in output.rows:
        _check_resumed(row, keys, points, formulations, config.label, output.path)
        done.setdefault((row["point"], row["formulation"]), row)

    chains = _chains(axes, len(points), formulations, chain)
    decision = base.decision_names
    last = keys[-1]  # chains run along the last key

    def next_task(c: _Chain) -> _Task | None:
        while c.pos < len(c.points):
            i = c.points[c.pos]
            if (i, c.formulation) not in done:
                values = points[i]
                return _Task(token, i, c.formulation, tuple(values.items()),
                             tuple((k, v) for k, v in values.items() if k not in params_of),
                             tuple((params_of[k], v) for k, v in values.items() if k in params_of), c.start(values[last]))
            advance(c, done[(i, c.formulation)])
        return None

    def advance(c: _Chain, row: dict) -> None:
        c.pos += 1
        if row["success"]:
            c.history = [*c.history[-1:], (row[last], tuple(float(row[f"x.{n}"]) for n in decision))]
        else:
            c.history = []

    remaining = sum(1 for key in tasks_left if key not in done)
    executor = _executor(base, config, workers, scheduler) if remaining else None
    bar = _progress(progress, len(tasks_left), len(tasks_left) - remaining)
    interrupted = True
    guard = _CtrlC().install()
    try:
        ready = deque(c for c in chains if next_task(c) is not None)
        running: dict = {}
        while ready or running:
            while ready and len(running) < executor.capacity:
                c = ready.popleft()
                running[executor.submit(next_task(c))] = c
            for fut in executor.wait(running):
                c = running.pop(fut)
                row = fut.result()
                guard.check()  # a solve that Ctrl-C cut short is not a result
                done[(row["point"], row["formulation"])] = row
                output.append(row)
                bar.update(1)
                advance(c, row)
                if next_task(c) is not None:
                    ready.appendleft(c)  # depth first: a chain goes on while its Sizer is warm
        interrupted = False
    finally:
        guard.uninstall()
        bar.close()
        output.close()
        if executor is not None:
            executor.close(cancel=interrupted)

    order = {f: FORMULATIONS.index(f) for f in FORMULATIONS}
    rows = sorted((done[k] for k in tasks_left), key=lambda r: (r["point"], order[r["formulation"]]))
    if output.path is not None:
        write_text(output.path, to_csv_text(output.columns or (list(rows[0]) if rows else []), rows))
    return rows


def _base_problem(problem: Problem, axes: list[_Axis], points: list[dict]) -> Problem:
    """Validate every point; fix the varied variables (at their first values) so they are parameters."""
    data = lists(problem.spec.model_dump(mode="python"))
    keys = [a.key for a in axes]
    for values in points:
        validate(ProblemSpec, apply_overrides(data, values, "--vary"), "--vary", prefer=keys)
    fixed = {a.key: a.values[0] for a in axes if a.key.startswith("variables.")}
    if fixed and len(set(problem.decision_names) - {k.split(".", 1)[1] for k in fixed}) == 0:
        raise InputError("--vary", None, "varies every decision variable; keep at least one of "
                         f"{', '.join(VARIABLE_NAMES)} as [lower, upper] bounds to optimise")
    return problem.with_overrides(fixed) if fixed else problem


def _chains(axes: list[_Axis], n_points: int, formulations: list[str], chain: int) -> list[_Chain]:
    """Runs of at most ``chain`` consecutive points along the last key, per formulation."""
    line = len(axes[-1].values)
    starts = [i for i in range(n_points) if (i % line) % chain == 0]
    runs = [list(range(s, min(s + chain, (s // line + 1) * line))) for s in starts]
    return [_Chain(run, f) for run in runs for f in formulations]


def _check_resumed(row: dict, keys: list[str], points: list[dict], formulations: list[str], solver: str, path) -> None:
    start_over = "run without --resume to start over"
    missing = [k for k in ("point", "formulation", "success", "solver", *keys) if k not in row]
    if missing:
        raise InputError(str(path), None, f"has no column {missing[0]!r}: not a file of this sweep; {start_over}")
    i, f = row["point"], row["formulation"]
    if i is None or not 0 <= i < len(points):
        raise InputError(str(path), None, f"has point {i}, outside this sweep's {len(points)} points; {start_over}")
    if f not in formulations:
        raise InputError(str(path), None, f"has rows of formulation {f!r}, which this sweep does not run; {start_over}")
    if row["solver"] != solver:
        raise InputError(str(path), None, f"was solved with {row['solver']!r}, this sweep uses {solver!r}; {start_over}")
    for k in keys:
        want = points[i][k]
        if row[k] is None or not math.isclose(row[k], want, rel_tol=1e-12, abs_tol=1e-12):
            raise InputError(str(path), k, f"point {i} has {row[k]!r} in the file, {want!r} in this sweep's grid; {start_over}")


def _executor(problem: Problem, config: SolverConfig, workers: int, scheduler):
    if scheduler is not None:
        return _Dask(problem, config, scheduler, workers)
    if workers > 1:
        return _Processes(problem, config, workers)
    return _Serial(problem, config)


class _CtrlC:
    """Ctrl-C during a serial sweep. CasADi catches it inside IPOPT and ends that solve with a
    failed status instead of raising; this handler also notes it, so the sweep stops (with
    KeyboardInterrupt) instead of recording the cut-short solve and going on. It is installed
    only over Python's default handler, in the main thread."""

    def __init__(self):
        self.hit, self.previous = False, None

    def install(self) -> "_CtrlC":
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self.previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def _handler(self, signum, frame):
        self.hit = True
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.hit:
            raise KeyboardInterrupt

    def uninstall(self) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            self.previous = None


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(progress: bool, total: int, initial: int):
    if not (progress and sys.stderr.isatty()):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="solve", desc="evopt sweep", file=sys.stderr, dynamic_ncols=True)
