"""evopt against NREL FASTSim 3.1.0 on the two imported presets and three cycles.

For each vehicle and cycle, the preset (regeneration on, as FASTSim models it) and the same with
``regen.enabled = false`` are driven as built (production battery and motor, no payload) and set
beside FASTSim's stored results (tests/data/fastsim/reference.csv), or a live FASTSim run:

- ``regen``: battery-terminal Wh/km with the auxiliaries, against FASTSim's terminal energy;
- ``off``: the same with regeneration off, against FASTSim's sum of pos(propulsion power) plus
  the auxiliary energy (evopt's regeneration-off battery draws the auxiliaries at every step; the
  reference's other reading, pos(terminal), is printed beside it);
- ``corr``: the Pearson correlation of evopt's per-step terminal power with FASTSim's, both on
  FASTSim's intervals (t[i-1], t[i]] (the presets use ``model.acceleration = "backward"``, whose
  step i is exactly that interval; step 0, FASTSim's initial state, is left out).
"""

from __future__ import annotations

import csv
import gzip
import json
import os
import subprocess
from pathlib import Path

import numpy as np

from ..model.simulator import simulate
from ..problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fastsim"
PRESETS = {"zoe": ROOT / "problems" / "renault_zoe_ze50.toml", "model3": ROOT / "problems" / "tesla_model3_rwd.toml"}
YAMLS = {"zoe": "2022_Renault_Zoe_ZE50_R135.yaml", "model3": "2022_Tesla_Model_3_RWD.yaml"}
CYCLES = ("wltc_class3b", "udds", "hwfet")
BEV = "veh.pt_type.BEV."
REF_KEYS = {"regen": "wh_per_km_terminal", "off": "wh_per_km_terminal_prop_pos_plus_aux"}


def reference() -> dict[tuple[str, str], dict[str, float]]:
    """FASTSim's stored cycle totals, by (vehicle, cycle)."""
    with open(DATA / "reference.csv") as fh:
        return {(r["vehicle"], r["cycle"]): {k: _float(v) for k, v in r.items()} for r in csv.DictReader(fh)}


def _float(v: str):
    try:
        return float(v)
    except ValueError:
        return v


def trace(vehicle: str, cycle: str) -> dict[str, np.ndarray]:
    """FASTSim's stored per-step trace (row 0: its initial state)."""
    with gzip.open(DATA / f"{vehicle}_{cycle}.csv.gz", "rt") as fh:
        rows = list(csv.reader(fh))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def fastsim_powers(tr: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """FASTSim's terminal power with its regeneration, and pos(propulsion) + aux (regeneration off) [W]."""
    return {"regen": tr[BEV + "res.history.pwr_out_electrical_watts"],
            "off": np.maximum(tr[BEV + "res.history.pwr_out_prop_watts"], 0) + tr[BEV + "res.history.pwr_aux_watts"]}


def evopt_run(vehicle: str, cycle: str, mode: str):
    """The preset driven as built on the cycle, regeneration on (``regen``) or off (``off``)."""
    overrides = [f"cycle.name={cycle}"] + (["regen.enabled=false"] if mode == "off" else [])
    return simulate(load_problem(PRESETS[vehicle], overrides))


def compare(live: dict | None = None) -> list[dict]:
    """One row per vehicle, cycle and mode: evopt, FASTSim (stored; live if given), % and correlation."""
    ref, rows = reference(), []
    for vehicle in PRESETS:
        for cycle in CYCLES:
            fs = fastsim_powers(trace(vehicle, cycle))
            r = ref[(vehicle, cycle)]
            for mode in ("regen", "off"):
                sim = evopt_run(vehicle, cycle, mode)
                tr = sim.traces
                km = sim.metrics["distance_km"]
                wh_km = sim.metrics["spec_wh_per_km"]
                chem_wh_km = float(np.sum(tr["p_chem_w"] * np.diff(tr["time_s"], prepend=tr["time_s"][0]))) / 3600 / km
                want = r[REF_KEYS[mode]]
                row = {"vehicle": vehicle, "cycle": cycle, "mode": mode, "evopt_wh_per_km": wh_km,
                       "fastsim_wh_per_km": want, "diff_pct": 100 * (wh_km / want - 1),
                       "corr": float(np.corrcoef(tr["p_term_w"][1:], fs[mode][1:])[0, 1]),
                       "evopt_chem_wh_per_km": chem_wh_km,
                       "fastsim_chem_wh_per_km": r["wh_per_km_chemical"] if mode == "regen" else r["wh_per_km_chemical_pos"],
                       "fastsim_pos_terminal_wh_per_km": r["wh_per_km_terminal_pos"]}
                if live:
                    row["fastsim_live_wh_per_km"] = live[(vehicle, cycle)][REF_KEYS[mode]]
                rows.append(row)
    return rows


_LIVE = """
import json, sys
sys.path.insert(0, {bench!r})
import fastsim_reference as fr
out = {{}}
for vehicle, name in {yamls!r}.items():
    text = open({data!r} + "/" + name).read()
    for cycle in {cycles!r}:
        t, v = fr.read_cycle(cycle)
        out[vehicle + "/" + cycle] = fr.summarize(fr.run(text, cycle, t, v), t, v)
print(json.dumps(out, default=float))
"""


def run_live(python: str) -> dict:
    """FASTSim's totals, run now with the interpreter ``python`` (which has FASTSim installed)."""
    code = _LIVE.format(bench=str(ROOT / "benchmarks"), yamls=YAMLS, data=str(DATA), cycles=CYCLES)
    env = {k: v for k, v in os.environ.items() if k != "RUST_BACKTRACE"}  # with it set FASTSim is 20x slower
    out = subprocess.run([python, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    return {tuple(k.split("/")): v for k, v in json.loads(out).items()}
