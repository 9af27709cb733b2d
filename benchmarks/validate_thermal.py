"""evopt's thermal models against a live NREL FASTSim 3.1.0 run, and the stored reference for the tests.

Every thermal battery-electric vehicle FASTSim 3.1.0 ships (``Vehicle.list_resources()``: the
Leaf, Bolt and Model 3 "thrml" files, stored in tests/data/fastsim/) is driven over evopt's UDDS,
HWFET and WLTC 3b at -7, 0, 10, 22 and 35 °C ambient, cabin and battery starting at ambient,
by FASTSim (``SimDrive.run()``, in its own virtual environment, through a subprocess) and by
evopt (the file imported with ``evopt import-fastsim``, driven as built with
``ambient.temperature_c``). Printed per run: battery-terminal Wh/km of both and their
difference, end SoC (FASTSim's: max_soc - chemical energy / capacity) and the largest cabin
temperature difference over the steps. Targets: 0.5 %, 0.001 and 0.2 K.

    env -u RUST_BACKTRACE python benchmarks/validate_thermal.py [--fastsim-python PY] [--write] [--out DIR]
    python benchmarks/validate_thermal.py --stored --out DIR

``--out DIR`` also writes thermal_validation.csv, thermal_validation.md (evopt's Wh/km beside
FASTSim's at every ambient, the change against 22 °C, AAA's published range changes as context)
and figures/thermal_validation.png (Wh/km against the ambient) into DIR; ``--stored`` compares with
the stored reference instead of running FASTSim (its numbers are stored at 9 significant digits,
so the differences are then its rounding, about 1e-7 %). ``--write`` stores FASTSim's results as
the tests' reference (tests/data/fastsim_thermal/: ``reference.csv`` and ``traces_CYCLE.csv.gz``,
the cabin and battery temperatures at every step); rerun with the same FASTSim, it writes
byte-identical files.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHILD = r"""
import csv, json, sys
import fastsim as fsim
import numpy as np
vehicles, cycles, temps, root = json.loads(sys.argv[1])
out = []
for short, path in vehicles.items():
    base = fsim.Vehicle.from_file(path).to_pydict()
    for cname in cycles:
        with open(f"{root}/evopt/data/cycles/{cname}.csv") as fh:
            rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
        t = [float(r["time_s"]) for r in rows]
        v = [float(r["speed_kmh"]) / 3.6 for r in rows]
        for temp_c in temps:
            kelvin = temp_c + 273.15
            d = json.loads(json.dumps(base))
            cab = d["cabin"]["LumpedCabin"]["state"]
            th = d["pt_type"]["BEV"]["res"]["thrml"]["RESLumpedThermal"]["state"]
            for state in (cab, th):
                state["temperature_kelvin"] = state["temp_prev_kelvin"] = kelvin
            cyc = fsim.Cycle.from_dict({"name": cname, "time_seconds": t, "speed_meters_per_second": v,
                                        "temp_amb_air_kelvin": [kelvin] * len(t)}, data_fmt="json")
            sd = fsim.SimDrive(fsim.Vehicle.from_pydict(d), cyc)
            sd.run()
            df = sd.to_dataframe()
            res = "veh.pt_type.BEV.res."
            dt = np.diff(np.asarray(t), prepend=t[0])
            km = float(df["veh.history.dist_meters"].iloc[-1]) / 1000
            out.append({
                "vehicle": short, "cycle": cname, "ambient_c": temp_c,
                "wh_per_km_terminal": float(np.sum(df[res + "history.pwr_out_electrical_watts"] * dt)) / 3600 / km,
                "wh_per_km_chemical": float(np.sum(df[res + "history.pwr_out_chemical_watts"] * dt)) / 3600 / km,
                "soc_end": float(df[res + "history.soc"].iloc[-1]),
                "dist_km": km,
                "t_cabin_c": (df["veh.cabin.LumpedCabin.history.temperature_kelvin"] - 273.15).tolist(),
                "t_battery_c": (df[res + "thrml.RESLumpedThermal.history.temperature_kelvin"] - 273.15).tolist(),
            })
json.dump({"fastsim_version": fsim.__version__, "runs": out}, sys.stdout)
"""


def run_fastsim(python: str) -> dict:
    """FASTSim's runs (the CHILD script in FASTSim's interpreter)."""
    from evopt.studies.thermal_validation import AMBIENTS_C, CYCLES, VEHICLES

    args = [{k: str(v) for k, v in VEHICLES.items()}, list(CYCLES), list(AMBIENTS_C), str(ROOT)]
    env = {k: v for k, v in os.environ.items() if k != "RUST_BACKTRACE"}  # with it FASTSim runs ~20x slower
    done = subprocess.run([python, "-W", "ignore", "-c", CHILD, json.dumps(args)], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout)


def main() -> None:
    from evopt.report.thermal_validation import write_validation
    from evopt.studies.thermal_validation import compare, write_reference

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fastsim-python", default=sys.executable, help="a Python with fastsim==3.1.0")
    ap.add_argument("--write", action="store_true", help="store FASTSim's results as the tests' reference")
    ap.add_argument("--stored", action="store_true", help="compare with the stored reference (no FASTSim run)")
    ap.add_argument("--out", help="also write thermal_validation.csv, .md and figures/thermal_validation.png here")
    args = ap.parse_args()
    if args.stored and args.write:
        ap.error("--write stores a live run: leave out --stored")
    live = None if args.stored else run_fastsim(args.fastsim_python)
    if args.write:
        write_reference(live)
    rows = compare(live["runs"] if live else None)
    version = "3.1.0 (stored reference, tests/data/fastsim_thermal/)" if args.stored else f"{live['fastsim_version']} (live)"
    print(f"FASTSim {version} against evopt; cabin and battery start at ambient\n")
    print("| vehicle | cycle | ambient °C | FASTSim Wh/km | evopt Wh/km | diff % | end SoC diff | cabin max |dT| K |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['vehicle']} | {r['cycle']} | {r['ambient_c']:g} | {r['fastsim_wh_per_km']:.3f} | {r['evopt_wh_per_km']:.3f}"
              f" | {r['diff_pct']:+.2e} | {r['soc_end_diff']:+.1e} | {r['cabin_max_abs_k']:.1e} |")
    worst = {k: max(abs(r[k]) for r in rows) for k in ("diff_pct", "soc_end_diff", "cabin_max_abs_k")}
    print(f"\nworst: Wh/km {worst['diff_pct']:.2e} % (target 0.5 %), end SoC {worst['soc_end_diff']:.1e} (target 0.001),"
          f" cabin {worst['cabin_max_abs_k']:.1e} K (target 0.2 K) over {len(rows)} runs")
    if args.out:
        command = ("python benchmarks/validate_thermal.py --stored" if args.stored else
                   "python benchmarks/validate_thermal.py --fastsim-python PY") + f" --out {args.out}"
        source = ("FASTSim's runs: the stored reference (tests/data/fastsim_thermal/, FASTSim 3.1.0's own output, stored at"
                  " 9 significant digits: differences of about 1e-7 % and 5e-8 K are its rounding)."
                  if args.stored else f"FASTSim's runs: live, FASTSim {live['fastsim_version']} in its own interpreter.")
        for path in write_validation(rows, args.out, command, source):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
