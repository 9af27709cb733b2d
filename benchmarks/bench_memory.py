"""Memory of a long cycle: a cycle CSV of N rows (WLTC 3b repeated) simulated from the command line.

Run: python benchmarks/bench_memory.py [--rows 10000 100000 1000000]. Each size runs
``evopt simulate`` in a fresh process and reads its peak resident memory (ru_maxrss of the child);
the growth per row shows whether memory is linear in the cycle. Target: 1,000,000 rows under 1 GB.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from evopt import load_shipped


def write_cycle(path: Path, rows: int) -> None:
    base = load_shipped("wltc_class3b")
    reps = -(-rows // base.n_samples)
    speed = np.tile(base.speed_ms * 3.6, reps)[:rows]
    time_s = np.arange(rows, dtype=float)
    np.savetxt(path, np.column_stack([time_s, speed]), delimiter=",", header="time_s,speed_kmh", comments="", fmt="%.6g")


def peak_rss_mb(argv: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # the largest child so far, kB
    return max(after, before) / 1024, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    args = ap.parse_args()
    print(f"{'rows':>10} {'CSV [MB]':>9} {'peak RSS [MB]':>14} {'wall [s]':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for rows in sorted(args.rows):  # ascending, so each child's peak is the largest so far
            csv = Path(tmp) / f"cycle_{rows}.csv"
            write_cycle(csv, rows)
            argv = [sys.executable, "-m", "evopt", "simulate", "renault_zoe", "--set", f"cycle.file={csv}",
                    "--e-bat-kwh", "52", "--p-max-kw", "110", "--m-load-kg", "114", "--json"]
            rss, wall = peak_rss_mb(argv)
            print(f"{rows:>10} {csv.stat().st_size / 1e6:>9.1f} {rss:>14.0f} {wall:>9.2f}")


if __name__ == "__main__":
    main()
