"""evopt.simulate against a FASTSim 3.1.0 walk of the same vehicle and cycle, both in-process and warm.

    python benchmarks/bench_simulate.py --fastsim-python /path/to/fastsim-venv/bin/python [--repeats N] [--out F.csv]

The vehicle is FASTSim's 2016 Nissan Leaf as its own ``Vehicle.to_file`` wrote it
(tests/data/fastsim/leaf.to_file.yaml), on WLTC class 3b. FASTSim runs in its own interpreter
(``RUST_BACKTRACE`` unset: with it set FASTSim is about 20 times slower), which times its own walk
(``SimDrive(vehicle, cycle).run()`` on a loaded vehicle and cycle, after one warm-up walk) and
reports the median. evopt, in this process, after one warm-up: ``simulate(problem, design)`` on a
problem loaded once (everything simulate builds is timed), for the vehicle as built ("first") and
for another design ("second"), imported without the thermal models (inert at FASTSim's 22 °C) and
with them (the cabin, HVAC and pack temperatures stepped as FASTSim does). Targets: first <= 1.5x FASTSim, second <= 0.5x. The ratios are
medians of this one run (report the load: the machine may be shared), never asserted by a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = ROOT / "tests" / "data" / "fastsim" / "leaf.to_file.yaml"
CYCLE = "wltc_class3b"
_FASTSIM = """
import json, statistics, sys, time
sys.path.insert(0, {bench!r})
import fastsim as fsim, fastsim_reference as fr
t, v = fr.read_cycle({cycle!r})
cyc = fsim.Cycle.from_dict({{"name": "c", "time_seconds": t.tolist(), "speed_meters_per_second": v.tolist()}}, data_fmt="json")
veh = fsim.Vehicle.from_file({vehicle!r})
times = []
for _ in range({repeats} + 1):
    t0 = time.perf_counter()
    fsim.SimDrive(veh, cyc).run()
    times.append(time.perf_counter() - t0)
print(json.dumps(statistics.median(times[1:])))
"""


def fastsim_walk_s(python: str, repeats: int) -> float:
    code = _FASTSIM.format(bench=str(ROOT / "benchmarks"), cycle=CYCLE, vehicle=str(VEHICLE), repeats=repeats)
    env = {k: v for k, v in os.environ.items() if k != "RUST_BACKTRACE"}
    return json.loads(subprocess.run([python, "-c", code], capture_output=True, text=True, env=env, check=True).stdout)


def evopt_times_s(repeats: int, thermal: bool) -> tuple[float, float]:
    """(vehicle as built, another design) median simulate times, the thermal models in or out."""
    import evopt
    from evopt.inputs.fastsim import import_fastsim

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "leaf.toml"
        out.write_text(import_fastsim(VEHICLE, out_dir=tmp, thermal=thermal).text)
        problem = evopt.load_problem(out, {"cycle.name": CYCLE})
    other = {"battery_capacity_kwh": 45.0, "peak_power_kw": 95.0, "payload_kg": 150.0}
    evopt.simulate(problem)  # warm-up
    first, second = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        evopt.simulate(problem)
        t1 = time.perf_counter()
        evopt.simulate(problem, other)
        first.append(t1 - t0)
        second.append(time.perf_counter() - t1)
    return statistics.median(first), statistics.median(second)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fastsim-python", required=True, help="a Python with fastsim 3.1.0 installed")
    parser.add_argument("--repeats", type=int, default=15, help="timed runs of each (default 15)")
    parser.add_argument("--out", help="also write the rows as CSV here")
    args = parser.parse_args()
    fastsim = fastsim_walk_s(args.fastsim_python, args.repeats)
    first, second = evopt_times_s(args.repeats, thermal=False)
    hot_first, hot_second = evopt_times_s(max(3, args.repeats // 5), thermal=True)
    rows = [("FASTSim 3.1.0 walk (SimDrive.run)", fastsim, 1.0, ""),
            ("evopt.simulate, vehicle as built", first, first / fastsim, "<= 1.5"),
            ("evopt.simulate, another design", second, second / fastsim, "<= 0.5"),
            ("  the same with the thermal models", hot_first, hot_first / fastsim, "<= 1.5"),
            ("  another design, thermal models", hot_second, hot_second / fastsim, "<= 0.5")]
    print(f"Leaf on {CYCLE}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'run':<36} {'median [ms]':>11} {'ratio':>7} {'target':>7}")
    for name, t, ratio, target in rows:
        print(f"{name:<36} {1000 * t:>11.3f} {ratio:>7.3f} {target:>7}")
    if args.out:
        import csv

        with open(args.out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["run", "median_ms", "ratio_to_fastsim", "target"])
            w.writerows([(n, f"{1000 * t:.4f}", f"{r:.4f}", tg) for n, t, r, tg in rows])


if __name__ == "__main__":
    sys.exit(main())
