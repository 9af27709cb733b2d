"""evopt.simulate against a FASTSim 3.1.0 walk of the same vehicle and cycle, both in-process and warm.

    python benchmarks/bench_simulate.py --fastsim-python /path/to/fastsim-venv/bin/python [--repeats N] [--out F.csv]

On WLTC class 3b: FASTSim's 2016 Nissan Leaf as its own ``Vehicle.to_file`` wrote it
(tests/data/fastsim/leaf.to_file.yaml) imported without the thermal models (inert at FASTSim's
22 °C), and FASTSim's thermal vehicles (tests/data/fastsim/: the Leaf with a cabin-only HVAC, the
Bolt with a battery thermal model) imported with them, at 22 °C and at -7 °C with the cabin and
the pack starting at ambient (the heater on). FASTSim runs in its own interpreter
(``RUST_BACKTRACE`` unset: with it set FASTSim is about 20 times slower), which times one walk
(``SimDrive(vehicle, cycle).run()`` on a loaded vehicle and cycle at the same ambient, after one
warm-up walk) whenever asked, between evopt's runs, so that both see the same load. evopt, in
this process, after one warm-up: ``simulate(problem, design)`` on a problem loaded once, for the
vehicle as built ("first": with the thermal models' design-free cabin runs forgotten first, so
that everything simulate builds is timed) and then for another design ("second"). Targets: first <= 1.5x FASTSim, second <= 0.5x.
The ratios are medians of this one run (report the load: the machine may be shared), never
asserted by a test.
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
PLAIN = ROOT / "tests" / "data" / "fastsim" / "leaf.to_file.yaml"
CYCLE = "wltc_class3b"
# (label, vehicle key of evopt.studies.thermal_validation.VEHICLES or None for PLAIN, ambient [°C])
CASES = (("Leaf", None, None), ("Leaf thermal, 22 °C", "leaf", 22.0), ("Leaf thermal, -7 °C", "leaf", -7.0),
         ("Bolt thermal, -7 °C", "bolt", -7.0))
_FASTSIM = """
import json, sys, time
sys.path.insert(0, {bench!r})
import fastsim as fsim, fastsim_reference as fr
t, v = fr.read_cycle({cycle!r})
runs = []
for path, temp_c in {cases!r}:
    d = fsim.Vehicle.from_file(path).to_pydict()
    cyc = {{"name": "c", "time_seconds": t.tolist(), "speed_meters_per_second": v.tolist()}}
    if temp_c is not None:  # cabin and pack at ambient, as benchmarks/validate_thermal.py runs them
        kelvin = temp_c + 273.15
        for state in (d["cabin"]["LumpedCabin"]["state"], d["pt_type"]["BEV"]["res"]["thrml"]["RESLumpedThermal"]["state"]):
            state["temperature_kelvin"] = state["temp_prev_kelvin"] = kelvin
        cyc["temp_amb_air_kelvin"] = [kelvin] * len(t)
    veh, cyc = fsim.Vehicle.from_pydict(d), fsim.Cycle.from_dict(cyc, data_fmt="json")
    fsim.SimDrive(veh, cyc).run()  # warm-up
    runs.append((veh, cyc))
print("ready", flush=True)
for line in sys.stdin:  # a case's index: one timed walk of it
    veh, cyc = runs[int(line)]
    t0 = time.perf_counter()
    fsim.SimDrive(veh, cyc).run()
    print(json.dumps(time.perf_counter() - t0), flush=True)
"""


def _vehicle(key):
    from evopt.studies.thermal_validation import VEHICLES

    return PLAIN if key is None else VEHICLES[key]


class FastsimWalks:
    """FASTSim in its own interpreter, timing one walk of a case on request (interleaved with
    evopt's runs, so that both see the same load)."""

    def __init__(self, python: str):
        cases = [(str(_vehicle(key)), temp) for _, key, temp in CASES]
        code = _FASTSIM.format(bench=str(ROOT / "benchmarks"), cycle=CYCLE, cases=cases)
        env = {k: v for k, v in os.environ.items() if k != "RUST_BACKTRACE"}
        self.proc = subprocess.Popen([python, "-W", "ignore", "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env)
        if self.proc.stdout.readline().strip() != "ready":
            raise RuntimeError("FASTSim did not start")

    def walk_s(self, case: int) -> float:
        self.proc.stdin.write(f"{case}\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def evopt_problem(key, temp_c):
    """The case's problem, loaded once."""
    import evopt
    from evopt.inputs.fastsim import import_fastsim

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "vehicle.toml"
        out.write_text(import_fastsim(_vehicle(key), out_dir=tmp, thermal=key is not None).text)
        overrides = {"cycle.name": CYCLE, **({} if temp_c is None else {"ambient.temperature_c": temp_c})}
        return evopt.load_problem(out, overrides)


def case_times_s(fastsim: FastsimWalks, case: int, repeats: int) -> tuple[float, float, float]:
    """Median (FASTSim walk, simulate as built, simulate of another design) of one case, interleaved."""
    import evopt
    from evopt.model import thermal_run

    problem = evopt_problem(*CASES[case][1:])
    other = {"battery_capacity_kwh": 45.0, "peak_power_kw": 95.0, "payload_kg": 150.0}
    evopt.simulate(problem)  # warm-up
    walks, first, second = [], [], []
    for _ in range(repeats):
        walks.append(fastsim.walk_s(case))
        thermal_run.clear_cache()  # a cold start: the design-free cabin run is built again
        t0 = time.perf_counter()
        evopt.simulate(problem)
        t1 = time.perf_counter()
        evopt.simulate(problem, other)
        first.append(t1 - t0)
        second.append(time.perf_counter() - t1)
    return statistics.median(walks), statistics.median(first), statistics.median(second)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fastsim-python", required=True, help="a Python with fastsim 3.1.0 installed")
    parser.add_argument("--repeats", type=int, default=15, help="timed runs of each (default 15)")
    parser.add_argument("--out", help="also write the rows as CSV here")
    args = parser.parse_args()
    fastsim, rows = FastsimWalks(args.fastsim_python), []
    for case, (label, _, _) in enumerate(CASES):
        walk, first, second = case_times_s(fastsim, case, args.repeats)
        rows += [(f"{label}: FASTSim 3.1.0 walk", walk, 1.0, ""),
                 (f"{label}: simulate, as built", first, first / walk, "<= 1.5"),
                 (f"{label}: simulate, another design", second, second / walk, "<= 0.5")]
    fastsim.close()
    print(f"{CYCLE}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'run':<46} {'median [ms]':>11} {'ratio':>7} {'target':>7}")
    for name, t, ratio, target in rows:
        print(f"{name:<46} {1000 * t:>11.3f} {ratio:>7.3f} {target:>7}")
    if args.out:
        import csv

        with open(args.out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["run", "median_ms", "ratio_to_fastsim", "target"])
            w.writerows([(n, f"{1000 * t:.4f}", f"{r:.4f}", tg) for n, t, r, tg in rows])


if __name__ == "__main__":
    sys.exit(main())
