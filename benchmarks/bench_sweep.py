"""Sweep wall times: a 100-point payload sweep of the Zoe in two formulations (200 solves).

    python benchmarks/bench_sweep.py [--points 100] [--no-dask] [--cold]

Runs ``evopt.sweep.run_sweep`` over ``variables.payload_kg`` = 0..600 kg with the penalty and
constrained formulations: serially, with 2 worker processes and on a Dask LocalCluster of 2
worker processes (the cluster's start-up is timed apart from the sweep), and prints each wall
time, its ratio to the serial run and whether the rows equal the serial rows. ``--cold`` also
times a serial run without warm starts (``chain=1``: every point DIRECT -> IPOPT) and prints
how far the warm-started optima are from the cold ones. Target: at most 10 s with 2
workers. The parallel times include starting the worker processes (about 1 s) and building
each worker's model and NLPs.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from evopt.problem import load_problem  # noqa: E402
from evopt.studies.sweep import run_sweep  # noqa: E402

FORMULATIONS = ("penalty", "constrained")


def timed(label, fn):
    t0 = time.perf_counter()
    rows = fn()
    wall = time.perf_counter() - t0
    return label, wall, rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100)
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster run")
    ap.add_argument("--cold", action="store_true", help="also time a serial run with every point solved cold")
    args = ap.parse_args()

    problem = load_problem(ROOT / "problems" / "renault_zoe.toml")
    vary = {"variables.payload_kg": np.linspace(0.0, 600.0, args.points)}
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    print(f"{problem.spec.name}: {args.points} payload points x {len(FORMULATIONS)} formulations "
          f"= {args.points * len(FORMULATIONS)} solves; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} "
          "(other processes' load slows the parallel runs most)")

    runs = [timed("serial", lambda: run_sweep(problem, vary, FORMULATIONS, out=tmp / "serial.csv"))]
    runs.append(timed("2 workers", lambda: run_sweep(problem, vary, FORMULATIONS, workers=2, out=tmp / "w2.csv")))
    if args.cold:
        runs.append(timed("serial, all cold", lambda: run_sweep(problem, vary, FORMULATIONS, chain=1)))
    if not args.no_dask:
        try:
            import logging

            import distributed
        except ImportError:
            print("dask: not installed (pip install evopt-sizing[dask]); skipped")
        else:
            t0 = time.perf_counter()
            cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                               dashboard_address=None, silence_logs=logging.ERROR)
            client = distributed.Client(cluster)
            start = time.perf_counter() - t0
            try:
                label, wall, rows = timed("dask, 2 workers", lambda: run_sweep(problem, vary, FORMULATIONS, scheduler=client,
                                                                          out=tmp / "dask.csv"))
            finally:
                client.close()
                cluster.close()
            runs.append((f"{label} (+{start:.1f} s cluster start)", wall, rows))

    serial_wall, serial_rows = runs[0][1], runs[0][2]
    print(f"{'run':<40} {'wall [s]':>9} {'ratio':>7}  same rows as serial")
    for label, wall, rows in runs:
        same = rows == serial_rows
        print(f"{label:<40} {wall:9.2f} {serial_wall / wall:7.2f}  {same}")
    for label, wall, rows in runs:
        if label == "serial, all cold":
            J = np.array([r["objective_eur"] for r in serial_rows])
            J0 = np.array([r["objective_eur"] for r in rows])
            print(f"warm vs cold optima: max |J_warm / J_cold - 1| = {np.max(np.abs(J / J0 - 1)):.1e}; "
                  f"warm better by at most {np.max((J0 - J) / J0):.1e}")
    starts = {}
    for r in serial_rows:
        starts[r["start"]] = starts.get(r["start"], 0) + 1
    print("starts:", ", ".join(f"{k} {v}" for k, v in sorted(starts.items())),
          f"; failed: {sum(not r['success'] for r in serial_rows)}")
    w2 = next(wall for label, wall, _ in runs if label == "2 workers")
    print(f"target: 2 workers <= 10 s: {'met' if w2 <= 10 else 'NOT met'} ({w2:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
