"""Solving the sweep's chunks: serially, in a process pool (kept for a whole run with
:func:`shared_pool`) or on a Dask cluster; each worker keeps its Sizers, so each worker process
builds each NLP once per problem variant."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from collections import OrderedDict
from contextlib import contextmanager

from ...inputs.solvers import SolverConfig
from ...optimize.resolve import resolve, warm_config
from ...optimize.result import SizingResult
from ...optimize.sizer import Sizer
from ...problem import Problem
from .chunks import Chunk, ChunkResult
from .grid import advanced, warm_start

SIZERS_PER_WORKER = 4  # problem variants (rebuild keys) whose Sizers a worker keeps
CHUNKS_PER_WORKER = 2  # chunks in flight per worker: a queued one hides the round trip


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
        self.solved: set = set()  # (rebuild, formulation) solved once here: its NLP is built

    def sizers_for(self, rebuild: tuple) -> tuple[Sizer, Sizer | None]:
        if rebuild in self.sizers:
            self.sizers.move_to_end(rebuild)
            return self.sizers[rebuild]
        problem = self.problem.with_overrides(dict(rebuild)) if rebuild else self.problem
        cold = Sizer(problem, self.config)
        pair = (cold, cold.with_config(self.warm) if self.warm is not None else None)
        self.sizers[rebuild] = pair
        while len(self.sizers) > SIZERS_PER_WORKER:
            gone, _ = self.sizers.popitem(last=False)
            self.solved = {k for k in self.solved if k[0] != gone}
        return pair

    def solve(self, chunk: Chunk) -> ChunkResult:
        """Every point of the chunk in order, each by the one warm-then-cold rule
        (:func:`evopt.optimize.resolve.resolve`) from its chain's history."""
        rows, histories, solve_s, timed = [], [], 0.0, 0
        names = self.problem.decision_names
        for seg in chunk.segments:
            history = seg.history
            for it in seg.items:
                value = dict(it.values)[chunk.last]
                if it.known is not None:
                    success, x = it.known
                else:
                    cold, warm = self.sizers_for(it.rebuild)
                    t0 = time.perf_counter()
                    r, start = resolve(cold, warm, seg.formulation, warm_start(history, value), dict(it.params))
                    if (it.rebuild, seg.formulation) in self.solved:  # a first solve builds its NLP: not timed
                        solve_s += time.perf_counter() - t0
                        timed += 1
                    self.solved.add((it.rebuild, seg.formulation))
                    rows.append(make_row(r, it.point, dict(it.values), start, self.config.label))
                    success, x = rows[-1]["success"], tuple(float(rows[-1][f"x.{n}"]) for n in names)
                history = advanced(history, value, success, x)
            histories.append(history)
        return ChunkResult(chunk.index, rows, tuple(histories), solve_s, timed)


class _ProcessState:
    """The one piece of per-process state of the sweep machinery, and why it exists.

    A worker process (of the process pool, or a Dask worker) is handed one chunk at a time, but
    building a problem's NLPs costs more than solving a chunk, so the process keeps its
    :class:`Worker` (the Sizers of the sweep it works on, keyed by the sweep's token) between
    chunks. It holds that Worker per thread (Dask may run tasks in threads) and a lock (one
    solve at a time per process: IPOPT's linear solvers are not all thread-safe).
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.threads = threading.local()

    def solve(self, chunk: Chunk, problem: Problem, config: SolverConfig) -> ChunkResult:
        with self.lock:
            worker = getattr(self.threads, "worker", None)
            if worker is None or worker.token != chunk.token:
                worker = self.threads.worker = Worker(chunk.token, problem, config)
            return worker.solve(chunk)

    def forget(self) -> None:
        self.threads.worker = None  # free the Sizers


_STATE = _ProcessState()


def solve_chunk(chunk: Chunk, problem: Problem, config: SolverConfig) -> ChunkResult:
    """Solve one chunk in this process (the task function of every executor)."""
    return _STATE.solve(chunk, problem, config)


def _pool_init(main_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})  # (held while the pool started)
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


HELD = (signal.SIGINT, signal.SIGTERM)  # held back while worker processes start


@contextmanager
def quiet_sigint():
    """Hold Ctrl-C and SIGTERM back while worker processes start: they inherit the signals
    blocked (so none can die of one half-started, with a traceback), and this process notes them
    and raises them (through the handlers that were there) only when the block ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list = []
    previous = {sig: signal.signal(sig, lambda signum, frame: held.append(signum)) for sig in HELD}
    signal.pthread_sigmask(signal.SIG_BLOCK, set(HELD))
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, set(HELD))
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    for sig in dict.fromkeys(held):
        if callable(previous[sig]):
            previous[sig](sig, None)
        raise KeyboardInterrupt


# -- executors ------------------------------------------------------------------------------------
class Serial:
    capacity = 1

    def __init__(self, problem, config):
        self.problem, self.config = problem, config

    def submit(self, chunk: Chunk):
        fut = cf.Future()
        fut.set_result(solve_chunk(chunk, self.problem, self.config))
        return fut

    @staticmethod
    def wait(pending):
        return cf.wait(pending, return_when=cf.FIRST_COMPLETED).done

    @staticmethod
    def result(fut) -> ChunkResult:
        return fut.result()

    def close(self, cancel: bool = False):
        _STATE.forget()


class _Shared:
    """The process pool of :func:`shared_pool`, if one is open."""

    pool: cf.ProcessPoolExecutor | None = None
    workers = 0


def _new_pool(workers: int) -> cf.ProcessPoolExecutor:
    with quiet_sigint():  # (its queues start multiprocessing's resource tracker)
        return cf.ProcessPoolExecutor(workers, mp_context=_mp_context(), initializer=_pool_init, initargs=(os.getpid(),))


@contextmanager
def shared_pool(workers: int):
    """One process pool of ``workers`` processes for every sweep and study run inside the block
    (the sweeps that ask for as many workers use it instead of starting their own)."""
    if _Shared.pool is not None or workers < 2:
        yield _Shared.pool
        return
    _Shared.pool, _Shared.workers = _new_pool(workers), workers
    try:
        yield _Shared.pool
    except BaseException:  # interrupted: the workers go at once, not after their running task
        _terminate(_Shared.pool)
        raise
    finally:
        pool, _Shared.pool, _Shared.workers = _Shared.pool, None, 0
        pool.shutdown(wait=True, cancel_futures=True)


def _terminate(pool: cf.ProcessPoolExecutor) -> None:
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.kill()  # (SIGKILL: one still starting has SIGTERM blocked)


class Processes:
    def __init__(self, problem, config, workers: int):
        self.capacity = CHUNKS_PER_WORKER * workers
        self.problem, self.config = problem, config
        self.own = not (_Shared.pool is not None and _Shared.workers == workers)
        self.pool = _new_pool(workers) if self.own else _Shared.pool

    def submit(self, chunk: Chunk):
        with quiet_sigint():  # a submit may start a worker process
            return self.pool.submit(solve_chunk, chunk, self.problem, self.config)

    @staticmethod
    def wait(pending):
        return cf.wait(pending, return_when=cf.FIRST_COMPLETED).done

    @staticmethod
    def result(fut) -> ChunkResult:
        return fut.result()

    def close(self, cancel: bool = False):
        if cancel:  # interrupted: the workers go at once (one still starting would die noisily later)
            _terminate(self.pool)
        if self.own or cancel:
            self.pool.shutdown(wait=True, cancel_futures=cancel)


def _mp_context():
    """forkserver where there is one (a clean process that imports evopt once, then forks each
    worker: no inherited threads, no per-worker import), else spawn."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["evopt.studies.sweep.executors"])
        return ctx
    return multiprocessing.get_context("spawn")

