"""Sweeps at scale: chunked tasks on a process pool and on Dask, the scheduler's overhead, the
parquet store, and the penalty solve against the per-step one.

    python benchmarks/bench_scale.py [--repeats 3] [--no-dask] [--no-real] [--penalty | --only-penalty] [--big 100000]

Every ratio is measured in one run, against a baseline of the same run (medians of --repeats),
with the machine's load printed beside it (the machine may be shared: the parallel runs suffer
most from other processes' load). Parts:

- pool: 2,000 constrained points of the Zoe (``--vary requirements.range_min_km=200:400:40
  --vary costs.battery_eur_per_kwh=60:200:50``), serial against ``workers=2`` (pool start-up
  included); throughput ratio (target >= 1.7) and whether the rows are equal, bit for bit;
- dask: the same on ``scheduler="local"`` with 2 workers (cluster start-up included, and
  without it; target >= 1.6), and the scheduler's overhead from Dask's own task stream: the
  time a worker waits between two of its chunks, against the time it computes (target <= 2 %);
- real: a ``dask scheduler`` and ``dask worker --nworkers 2`` on 127.0.0.1: the same rows as
  the serial run;
- model: throughput, scheduler load and store write rate for 10^6 points on 100 and 1,000
  workers, from the measured solve time, chunk size and parquet bytes per row;
- penalty (``--penalty``): warm ``direct_ipopt`` penalty solve, condensed against per-step,
  both paper cars (target <= 1/15);
- big (``--big N``, N a multiple of 2,500): N points on ``scheduler="local"`` into a parquet store: time, the peak
  RSS of the client and of the whole process tree (target <= 1 GB), parquet bytes per point.
"""

from __future__ import annotations

import argparse
import os
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from evopt.problem import load_problem  # noqa: E402
from evopt.studies.sweep import read_store, run_sweep  # noqa: E402
from evopt.studies.sweep.chunks import TARGET_S  # noqa: E402
from evopt.studies.sweep.cluster import forked_workers  # noqa: E402

VARY = {"requirements.range_min_km": np.linspace(200, 400, 40), "costs.battery_eur_per_kwh": np.linspace(60, 200, 50)}
FORMS = ["constrained"]


def load() -> str:
    return "load average {:.1f} {:.1f} {:.1f} on {} CPUs".format(*os.getloadavg(), os.cpu_count())


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def pool_part(problem, repeats):
    serial, w2, cpu = [], [], {"serial": [], "w2": []}
    rows = {}
    for _ in range(repeats):  # in turns, so that the machine's load slows both alike
        with TreeCPU() as c:
            t, rows["serial"] = timed(lambda: run_sweep(problem, VARY, FORMS))
        serial.append(t)
        cpu["serial"].append(c.total_s)
        with TreeCPU() as c:
            t, rows["w2"] = timed(lambda: run_sweep(problem, VARY, FORMS, workers=2))
        w2.append(t)
        cpu["w2"].append(c.total_s)
    s, w = statistics.median(serial), statistics.median(w2)
    cs, cw = statistics.median(cpu["serial"]), statistics.median(cpu["w2"])
    n = len(rows["serial"])
    print(f"pool: serial {s:.1f} s ({1e3 * s / n:.2f} ms a point), 2 workers {w:.1f} s: {s / w:.2f}x (target >= 1.7); "
          f"rows equal bit for bit: {rows['w2'] == rows['serial']}; runs {[round(x, 1) for x in serial]} / "
          f"{[round(x, 1) for x in w2]}; {load()}")
    print(f"pool, CPU time (all processes of the run): serial {1e3 * cs / n:.2f} ms a point, 2 workers "
          f"{1e3 * cw / n:.2f} ms a point (the pool's own cost: {100 * (cw / cs - 1):+.1f} %); cores the runs got: "
          f"serial {cs / s:.2f}, 2 workers {cw / w:.2f} (of 2: the rest went to other processes)")
    return rows["serial"], s


def _gaps(stream) -> tuple[float, float, int]:
    """(seconds workers waited between their chunks, seconds they computed, tasks) from a task stream."""
    by_worker: dict = {}
    for task in stream:
        for ss in task["startstops"]:
            if ss["action"] == "compute":
                by_worker.setdefault(task["worker"], []).append((ss["start"], ss["stop"]))
    wait = compute = 0.0
    n = 0
    for spans in by_worker.values():
        spans.sort()
        compute += sum(b - a for a, b in spans)
        wait += sum(max(0.0, spans[i + 1][0] - spans[i][1]) for i in range(len(spans) - 1))
        n += len(spans)
    return wait, compute, n


def dask_part(problem, serial_rows, serial_s, repeats):
    import logging

    import distributed

    t_local, same = [], True
    for _ in range(repeats):
        t, rows = timed(lambda: run_sweep(problem, VARY, FORMS, scheduler="local", workers=2))
        t_local.append(t)
        same &= sorted(rows, key=lambda r: r["point"]) == serial_rows
    t0 = time.perf_counter()
    with forked_workers():  # as scheduler="local" makes it
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                           silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    start_s = time.perf_counter() - t0
    try:
        with distributed.get_task_stream(client) as ts:
            t_warm, rows = timed(lambda: run_sweep(problem, VARY, FORMS, scheduler=client))
        wait, compute, tasks = _gaps(ts.data)
    finally:
        client.close()
        cluster.close()
    loc = statistics.median(t_local)
    print(f"dask local, 2 workers: {loc:.1f} s incl. the cluster's start: {serial_s / loc:.2f}x serial (target >= 1.6);"
          f" on a started cluster ({start_s:.1f} s to start) {t_warm:.1f} s: {serial_s / t_warm:.2f}x; rows equal: "
          f"{same and rows == serial_rows}; {load()}")
    print(f"dask scheduler overhead: {tasks} chunks of {compute / tasks:.2f} s computing on average; workers waited "
          f"{wait:.2f} s between chunks against {compute:.1f} s computing: {100 * wait / compute:.2f} % (target <= 2 %)")
    return compute / tasks, len(serial_rows) / tasks


def real_part(problem, serial_rows, tmp: Path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    py = [sys.executable, "-m", "dask"]
    log = open(tmp / "dask.log", "ab")
    procs = [subprocess.Popen([*py, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=log, stderr=log, start_new_session=True)]
    procs.append(subprocess.Popen([*py, "worker", f"tcp://127.0.0.1:{port}", "--nworkers", "2", "--nthreads", "1",
                                   "--no-dashboard"], stdout=log, stderr=log, start_new_session=True))
    try:
        import distributed

        with distributed.Client(f"tcp://127.0.0.1:{port}", timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
            t, rows = timed(lambda: run_sweep(problem, VARY, FORMS, scheduler=client))
        print(f"real dask scheduler + 2 dask worker processes on 127.0.0.1: {t:.1f} s; rows equal to serial, bit for "
              f"bit: {sorted(rows, key=lambda r: r['point']) == serial_rows}")
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(30)


def store_bytes_per_row(problem, tmp: Path) -> float:
    out = tmp / "probe.parquet"
    rows = run_sweep(problem, {"requirements.range_min_km": np.linspace(200, 400, 200)}, FORMS, out=out, chunk=200)
    return sum(p.stat().st_size for p in out.glob("*.parquet")) / len(rows)


def model(point_s: float, chunk_s: float, bytes_per_row: float) -> None:
    """10^6 points on 100 and 1,000 workers: what each part of the system must sustain."""
    n = 1e6
    for workers in (100, 1000):
        rate = workers / point_s  # points a second
        print(f"model, 10^6 points on {workers} workers: {rate:,.0f} points/s, {n / rate / 60:.1f} min; scheduler "
              f"{workers / chunk_s:,.0f} chunks/s (one per worker-second at {chunk_s:.1f} s a chunk); store "
              f"{rate * bytes_per_row / 1e6:.2f} MB/s in {workers / chunk_s:,.0f} parts/s, {n * bytes_per_row / 1e6:.0f} MB"
              f" in all")


def penalty_part(repeats):
    """The warm penalty solve (DIRECT + IPOPT on a built Sizer), condensed against per step: the
    time ratio, and the counts that do not depend on the machine's load (IPOPT's iterations and
    objective evaluations); the split between the two stages shows what is left of each."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_solve import interleaved, per_step_config

    from evopt.optimize.sizer import Sizer

    for name in ("renault_zoe", "tesla_model3"):
        problem = load_problem(ROOT / "problems" / f"{name}.toml")
        sizers = {"c": Sizer(problem, "direct_ipopt"), "p": Sizer(problem, per_step_config())}
        results = {k: s.solve("penalty") for k, s in sizers.items()}
        evals = {k: s.nlp("penalty").solver.stats()["n_call_nlp_f"] for k, s in sizers.items()}
        t = interleaved({k: (lambda s=s: s.solve("penalty")) for k, s in sizers.items()}, repeats)
        cpu = _cpu_medians({k: (lambda s=s: s.solve("penalty")) for k, s in sizers.items()}, repeats)
        rc, rp = results["c"], results["p"]
        split = "/".join(f"{1e3 * st.wall_s:.1f}" for st in sizers["c"].solve("penalty").stages)  # built: no build time
        print(f"penalty warm direct_ipopt, {name}: condensed {t['c'] * 1e3:.1f} ms (DIRECT/IPOPT {split} ms), per step "
              f"{t['p'] * 1e3:.1f} ms: ratio {t['c'] / t['p']:.3f} (target <= 0.067); IPOPT {rc.iterations} iterations, "
              f"{evals['c']} objective evaluations (per step {rp.iterations}, {evals['p']}); J rel. diff. "
              f"{abs(rc.objective_eur / rp.objective_eur - 1):.1e}; CPU-time ratio {cpu['c'] / cpu['p']:.3f} (less "
              f"sensitive to the load); {load()}")


def _cpu_medians(fns: dict, repeats: int) -> dict:
    """Median CPU seconds of this process for each callable, run in turns."""
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.process_time()
            fn()
            times[k].append(time.process_time() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


class TreeCPU(threading.Thread):
    """CPU seconds (user + system) of this process and of every process started under it while
    the block runs (a pool's workers are grandchildren), sampled so that exited ones count too."""

    def __init__(self, every_s=0.1):
        super().__init__(daemon=True)
        self.every_s, self.seen, self.stop = every_s, {}, threading.Event()
        self.tick = os.sysconf("SC_CLK_TCK")

    def __enter__(self):
        self.own0 = time.process_time()
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join()
        self.total_s = time.process_time() - self.own0 + sum(self.seen.values())

    def run(self):
        me = os.getpid()
        while not self.stop.wait(self.every_s):
            for pid, fields in _tree(me).items():
                if pid != me:
                    self.seen[pid] = max(self.seen.get(pid, 0.0), (int(fields[11]) + int(fields[12])) / self.tick)


def _tree(root: int) -> dict[int, list[str]]:
    """Every live process under ``root`` (and root), by pid: its /proc stat fields after the name."""
    stats = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    stats[int(entry)] = f.read().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
    tree, todo = {}, [root]
    while todo:
        pid = todo.pop()
        if pid in stats and pid not in tree:
            tree[pid] = stats[pid]
            todo += [p for p, fields in stats.items() if int(fields[1]) == pid]
    return tree


class PeakRSS(threading.Thread):
    """The peak resident memory of this process and of its whole process tree, sampled."""

    def __init__(self, every_s=0.25):
        super().__init__(daemon=True)
        self.every_s, self.tree, self.stop = every_s, 0, threading.Event()

    def run(self):
        page = os.sysconf("SC_PAGE_SIZE")
        while not self.stop.wait(self.every_s):
            self.tree = max(self.tree, sum(int(f[21]) * page for f in _tree(os.getpid()).values()))


def big_part(problem, points: int, tmp: Path, limit_min: float):
    vary = {"costs.battery_eur_per_kwh": np.linspace(60, 200, 50),  # 50 x N/2,500 x 50 points
            "costs.electricity_eur_per_kwh": np.linspace(0.1, 0.5, max(1, points // 2500)),
            "requirements.range_min_km": np.linspace(200, 400, 50)}
    n = int(np.prod([len(v) for v in vary.values()]))
    out = tmp / "big.parquet"
    peak = PeakRSS()
    peak.start()
    t0 = time.perf_counter()

    def stop_at_limit(row):  # a time limit: the store's partial folder keeps what was done
        if time.perf_counter() - t0 > 60 * limit_min:
            raise KeyboardInterrupt

    try:
        run_sweep(problem, vary, FORMS, scheduler="local", workers=2, out=out, keep_rows=False, callback=stop_at_limit)
        where = out
    except KeyboardInterrupt:
        where = tmp / ".big.parquet.partial"
    t = time.perf_counter() - t0
    peak.stop.set()
    done = len(read_store(where, ["point"]))
    size = sum(p.stat().st_size for p in where.glob("*.parquet"))
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"big: {done:,} of {n:,} points on scheduler='local' (2 workers) into parquet in {t / 60:.1f} min "
          f"({1e3 * t / done:.2f} ms a point{'' if where == out else ', stopped at the time limit'}); peak RSS: client "
          f"{own:.0f} MB, whole tree {peak.tree / 2**20:.0f} MB (target <= 1 GB); parquet {size / done:.0f} bytes a point "
          f"({size / 2**20:.1f} MB, {len(list(where.glob('*.parquet')))} parts); {load()}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-real", action="store_true", help="skip the real dask scheduler + workers")
    ap.add_argument("--penalty", action="store_true", help="time the penalty solve against the per-step one")
    ap.add_argument("--big", type=int, default=0, metavar="N", help="also N points on a LocalCluster (long)")
    ap.add_argument("--big-minutes", type=float, default=float("inf"), help="stop the big run after this long")
    ap.add_argument("--only-big", action="store_true", help="the big run alone")
    ap.add_argument("--only-penalty", action="store_true", help="the penalty solve alone")
    args = ap.parse_args()
    problem = load_problem(ROOT / "problems" / "renault_zoe.toml")
    tmp = Path(tempfile.mkdtemp(prefix="bench_scale_"))
    print(f"start: {load()}; chunks aim at {TARGET_S} s of solves")
    if args.only_big:
        big_part(problem, args.big or 100_000, tmp, args.big_minutes)
        return 0
    if args.penalty or args.only_penalty:
        penalty_part(max(5, args.repeats))
        if args.only_penalty:
            return 0
    serial_rows, serial_s = pool_part(problem, args.repeats)
    chunk_s, per_chunk = TARGET_S, float("nan")
    if not args.no_dask:
        chunk_s, per_chunk = dask_part(problem, serial_rows, serial_s, args.repeats)
        if not args.no_real:
            real_part(problem, serial_rows, tmp)
    model(serial_s / len(serial_rows), chunk_s, store_bytes_per_row(problem, tmp))
    if args.big:
        big_part(problem, args.big, tmp, args.big_minutes)
    print(f"end: {load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
