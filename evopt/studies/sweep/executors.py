"""Solving the sweep's points: one task per point, run serially, in a process pool or on a Dask
cluster; each worker keeps its Sizers, so each worker process builds each NLP once."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

from ...errors import InputError
from ...inputs.solvers import SolverConfig
from ...optimize.resolve import resolve, warm_config
from ...optimize.result import SizingResult
from ...optimize.sizer import Sizer
from ...problem import Problem

SIZERS_PER_WORKER = 4  # problem variants (rebuild keys) whose Sizers a worker keeps


@dataclass(frozen=True)
class Task:
    token: str  # this sweep: workers key their Sizers by it
    point: int
    formulation: str
    values: tuple[tuple[str, float], ...]  # the varied keys' values (the row's columns)
    rebuild: tuple[tuple[str, float], ...]  # overrides that need their own problem
    params: tuple[tuple[str, float], ...]  # NLP parameter changes
    x0: tuple[float, ...] | None  # warm start (from the chain's previous optima) or None: solve cold


def make_row(r: SizingResult, point: int, values: dict, start: str, solver: str) -> dict:
    """One sweep row: point, the varied values, formulation and start, then the result's flat
    row (:meth:`SizingResult.to_dict`, which holds no wall time)."""
    row = {"point": point, **values, "formulation": r.formulation, "start": start}
    row.update({k: v for k, v in r.to_dict(flat=True).items() if k not in row})
    row["solver"] = solver
    return row


class Worker:
    """One thread's Sizers for one sweep: the base problem's, and a few rebuilt variants'."""

    def __init__(self, token: str, problem: Problem, config: SolverConfig):
        self.token, self.problem, self.config = token, problem, config
        self.warm = warm_config(config)
        self.sizers: OrderedDict = OrderedDict()

    def sizers_for(self, rebuild: tuple) -> tuple[Sizer, Sizer | None]:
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

    def solve(self, task: Task) -> dict:
        """The point's optimum by the one warm-then-cold rule (:func:`evopt.optimize.resolve.resolve`)."""
        cold, warm = self.sizers_for(task.rebuild)
        r, start = resolve(cold, warm, task.formulation, task.x0, dict(task.params))
        return make_row(r, task.point, dict(task.values), start, self.config.label)


class _ProcessState:
    """The one piece of per-process state of the sweep machinery, and why it exists.

    A worker process (of the process pool, or a Dask worker) is handed one point at a time, but
    building a problem's NLPs costs more than solving a point, so the process keeps its
    :class:`Worker` (the Sizers of the sweep it works on, keyed by the sweep's token) between
    points. It holds that Worker per thread (Dask may run tasks in threads), a lock (one solve at
    a time per process: IPOPT's linear solvers are not all thread-safe) and, in a process-pool
    worker, the (problem, config) its initializer received.
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.threads = threading.local()
        self.pool_args: tuple[Problem, SolverConfig] | None = None

    def solve(self, task: Task, problem: Problem, config: SolverConfig) -> dict:
        with self.lock:
            worker = getattr(self.threads, "worker", None)
            if worker is None or worker.token != task.token:
                worker = self.threads.worker = Worker(task.token, problem, config)
            return worker.solve(task)

    def forget(self) -> None:
        self.threads.worker = None  # free the Sizers


_STATE = _ProcessState()


def solve_task(task: Task, problem: Problem, config: SolverConfig) -> dict:
    """Solve one task in this process (the Dask task function)."""
    return _STATE.solve(task, problem, config)


def _pool_init(problem: Problem, config: SolverConfig, main_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    _STATE.pool_args = (problem, config)
    threading.Thread(target=_exit_with, args=(main_pid,), daemon=True).start()


def _pool_solve(task: Task) -> dict:
    return _STATE.solve(task, *_STATE.pool_args)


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


# -- executors ------------------------------------------------------------------------------------
class _Serial:
    capacity = 1

    def __init__(self, problem, config):
        self.problem, self.config = problem, config

    def submit(self, task: Task):
        fut = cf.Future()
        fut.set_result(solve_task(task, self.problem, self.config))
        return fut

    @staticmethod
    def wait(pending):
        return cf.wait(pending, return_when=cf.FIRST_COMPLETED).done

    def close(self, cancel: bool = False):
        _STATE.forget()


class _Processes:
    def __init__(self, problem, config, workers: int):
        self.capacity = 2 * workers  # tasks in flight: a queued one per worker hides the round trip
        self.pool = cf.ProcessPoolExecutor(workers, mp_context=_mp_context(), initializer=_pool_init,
                                           initargs=(problem, config, os.getpid()))

    def submit(self, task: Task):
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
        ctx.set_forkserver_preload(["evopt.studies.sweep.executors"])
        return ctx
    return multiprocessing.get_context("spawn")


class _Dask:
    def __init__(self, problem, config, scheduler, workers: int):
        try:
            import distributed
        except ImportError as err:
            raise InputError("--scheduler", None, f"needs Dask distributed, which is not installed ({err}); "
                             "install it with: pip install 'evopt-sizing[dask]'") from None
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

    def submit(self, task: Task):
        return self.client.submit(solve_task, task, self.problem, self.config, pure=False,
                                  key=f"evopt-sweep-{task.token}-{task.formulation}-{task.point}")

    def wait(self, pending):
        return self.distributed.wait(list(pending), return_when="FIRST_COMPLETED").done

    def close(self, cancel: bool = False):
        if self.own_client:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def executor(problem: Problem, config: SolverConfig, workers: int, scheduler):
    if scheduler is not None:
        return _Dask(problem, config, scheduler, workers)
    if workers > 1:
        return _Processes(problem, config, workers)
    return _Serial(problem, config)

