"""evopt's thermal models against NREL FASTSim 3.1.0 on its three thermal battery-electric vehicles.

Each vehicle file (tests/data/fastsim/) is imported with its cabin, HVAC and battery thermal
models and driven as built over a cycle at an ambient temperature, cabin and battery starting at
ambient, and set beside FASTSim's run of the same (stored in tests/data/fastsim_thermal/ by
benchmarks/validate_thermal.py, or a live run's rows):

- ``diff_pct``: battery-terminal Wh/km (HVAC included), evopt against FASTSim;
- ``soc_end_diff``: end SoC in FASTSim's terms (max_soc - chemical energy / capacity);
- ``cabin_max_abs_k``: the largest cabin temperature difference over the steps.
"""

from __future__ import annotations

import csv
import gzip
import io
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..inputs.fastsim import import_fastsim
from ..model.simulator import simulate
from ..problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
FASTSIM_DATA = ROOT / "tests" / "data" / "fastsim"
DATA = ROOT / "tests" / "data" / "fastsim_thermal"
VEHICLES = {"leaf": FASTSIM_DATA / "2016_Nissan_Leaf_30_kWh.yaml", "bolt": FASTSIM_DATA / "2020_Chevrolet_Bolt_EV.yaml",
            "model3": FASTSIM_DATA / "2022_Tesla_Model_3_RWD.yaml"}
CYCLES = ("udds", "hwfet", "wltc_class3b")
AMBIENTS_C = (-7.0, 0.0, 10.0, 22.0, 35.0)
SUMMARY = ("wh_per_km_terminal", "wh_per_km_chemical", "soc_end", "dist_km")


def _fmt(x: float) -> str:
    return f"{x:.9g}"


def write_reference(live: dict) -> None:
    """Store a live FASTSim run's rows (benchmarks/validate_thermal.py --write)."""
    DATA.mkdir(parents=True, exist_ok=True)
    with open(DATA / "reference.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["fastsim_version", "vehicle", "cycle", "ambient_c", *SUMMARY])
        for r in live["runs"]:
            w.writerow([live["fastsim_version"], r["vehicle"], r["cycle"], _fmt(r["ambient_c"]), *(_fmt(r[k]) for k in SUMMARY)])
    for cycle in CYCLES:  # one file per cycle: a column per vehicle, ambient and temperature
        runs = [r for r in live["runs"] if r["cycle"] == cycle]
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow([_column(r, part) for r in runs for part in ("cabin", "battery")])
        w.writerows(zip(*[[_fmt(x) for x in r[f"t_{part}_c"]] for r in runs for part in ("cabin", "battery")]))
        with open(DATA / f"traces_{cycle}.csv.gz", "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", filename="", mtime=0) as gz:
            gz.write(buf.getvalue().encode())


def _column(run: dict, part: str) -> str:
    return f"{run['vehicle']}_{run['ambient_c']:g}_{part}_c"


def reference() -> list[dict]:
    """FASTSim's stored runs: the summary and the cabin and battery temperature traces."""
    with open(DATA / "reference.csv") as fh:
        runs = {(r["vehicle"], r["cycle"], float(r["ambient_c"])): {
            "vehicle": r["vehicle"], "cycle": r["cycle"], "ambient_c": float(r["ambient_c"]),
            **{k: float(r[k]) for k in SUMMARY}, "t_cabin_c": [], "t_battery_c": []} for r in csv.DictReader(fh)}
    for cycle in CYCLES:
        with gzip.open(DATA / f"traces_{cycle}.csv.gz", "rt") as fh:
            rows = list(csv.reader(fh))
        columns = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
        for run in runs.values():
            if run["cycle"] == cycle:
                for part in ("cabin", "battery"):
                    run[f"t_{part}_c"] = columns[_column(run, part)]
    return list(runs.values())


@lru_cache(maxsize=None)
def problem_text(vehicle: str) -> str:
    """The vehicle's FASTSim file imported with its thermal models."""
    with tempfile.TemporaryDirectory() as tmp:
        return import_fastsim(VEHICLES[vehicle], out_dir=tmp).text


def evopt_run(vehicle: str, cycle: str, ambient_c: float):
    """evopt's simulation of the imported vehicle as built on ``cycle`` at ``ambient_c``."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{vehicle}.toml"
        path.write_text(problem_text(vehicle))
        return simulate(load_problem(path, {"cycle.name": cycle, "ambient.temperature_c": float(ambient_c)}))


def compare_run(run: dict) -> dict:
    """One FASTSim run (a :func:`reference` row or a live one) beside evopt's."""
    sim = evopt_run(run["vehicle"], run["cycle"], run["ambient_c"])
    tr, problem_soc = sim.traces, load_problem_soc(run["vehicle"])
    dt = np.diff(tr["time_s"], prepend=tr["time_s"][0])
    chem_wh = float(np.sum(tr["p_chem_w"] * dt)) / 3600
    soc_end = problem_soc[0] - chem_wh / (1000 * problem_soc[1])
    ours = sim.metrics["spec_wh_per_km"]
    return {
        "vehicle": run["vehicle"], "cycle": run["cycle"], "ambient_c": run["ambient_c"],
        "fastsim_wh_per_km": run["wh_per_km_terminal"], "evopt_wh_per_km": ours,
        "diff_pct": 100 * (ours / run["wh_per_km_terminal"] - 1),
        "fastsim_soc_end": run["soc_end"], "evopt_soc_end": soc_end, "soc_end_diff": soc_end - run["soc_end"],
        "cabin_max_abs_k": float(np.max(np.abs(tr["t_cabin_c"] - np.asarray(run["t_cabin_c"])))),
        "battery_max_abs_k": float(np.max(np.abs(tr["t_battery_c"] - np.asarray(run["t_battery_c"])))),
        "hvac_wh": float(np.sum(tr["p_hvac_w"] * dt)) / 3600,
        "hvac_wh_per_km": float(np.sum(tr["p_hvac_w"] * dt)) / 3600 / sim.metrics["distance_km"],
    }


@lru_cache(maxsize=None)
def load_problem_soc(vehicle: str) -> tuple[float, float]:
    """(start SoC, capacity [kWh]) of the imported vehicle: FASTSim's max_soc and energy_capacity."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{vehicle}.toml"
        path.write_text(problem_text(vehicle))
        spec = load_problem(path).spec
    return spec.battery.soc_initial, spec.vehicle.battery_capacity_kwh


def compare(runs: list[dict] | None = None) -> list[dict]:
    """Every run (default: the stored reference) beside evopt's."""
    return [compare_run(r) for r in (runs if runs is not None else reference())]
