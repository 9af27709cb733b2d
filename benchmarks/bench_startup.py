"""Start-up benchmark: how long the command line takes to start, against its own dependencies.

Run: python benchmarks/bench_startup.py [--repeats N]. Each command runs as a fresh process,
interleaved with the baseline ``python -c "import numpy, casadi, nlopt, pydantic"`` (what evopt
cannot start without); the ratios are medians within this one run, never asserted by a test.
Targets: ``evopt --help`` at most 1.5x the baseline, ``evopt solve renault_zoe`` at most 2.5x.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

COMMANDS = {
    "baseline: import numpy, casadi, nlopt, pydantic": [sys.executable, "-c", "import numpy, casadi, nlopt, pydantic"],
    "evopt --help": [sys.executable, "-m", "evopt", "--help"],
    "evopt solve renault_zoe": [sys.executable, "-m", "evopt", "solve", "renault_zoe"],
}


def run(argv: list[str], cwd: str) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs of each command (default 7)")
    args = parser.parse_args()
    times = {name: [] for name in COMMANDS}
    with tempfile.TemporaryDirectory() as cwd:  # outside the checkout, as a user runs it
        for _ in range(args.repeats):
            for name, argv in COMMANDS.items():
                times[name].append(run(argv, cwd))
    base = statistics.median(next(iter(times.values())))
    print(f"{'command':<50} {'median [s]':>10} {'ratio':>7}")
    for name, ts in times.items():
        print(f"{name:<50} {statistics.median(ts):>10.3f} {statistics.median(ts) / base:>7.2f}")


if __name__ == "__main__":
    main()
