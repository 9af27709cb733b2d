"""Reference results of NREL FASTSim 3.1.0 for two of its battery-electric presets on evopt's cycles.

FASTSim is not an evopt dependency: run this in a virtual environment of its own, with
RUST_BACKTRACE unset (with it set, FASTSim runs about 20 times slower)::

    python -m venv ~/fastsim-venv
    ~/fastsim-venv/bin/pip install fastsim==3.1.0 pyyaml numpy
    env -u RUST_BACKTRACE ~/fastsim-venv/bin/python benchmarks/fastsim_reference.py

It writes into tests/data/fastsim/ (see the README there; the script is deterministic, so a rerun
with the same FASTSim leaves every file byte-identical):

* the two preset vehicle files, cut verbatim out of the resources embedded in FASTSim's compiled
  extension module, and checked to load into the same vehicle as ``Vehicle.from_resource``;
* ``<vehicle>_<cycle>.csv.gz``: one per-step trace per run, columns named as FASTSim's
  ``SimDrive.to_dataframe()`` names them;
* ``reference.csv``: one row of cycle totals per run;
* ``FASTSIM_LICENSE`` and ``FASTSIM_NOTICE``: FASTSim's license files, as its wheel ships them.

Each cycle is evopt's own CSV (evopt/data/cycles/), passed to FASTSim as arrays (time, speed;
level road, FASTSim's default 22 C ambient), so both tools drive exactly the same trace. Every run
uses ``SimDrive.run()``, FASTSim's standard entry point, which for a BEV starts at SoC = max_soc.
FASTSim's value at step i covers the interval (t[i-1], t[i]]: energy = sum_i P[i] * (t[i] - t[i-1]).
"""

from __future__ import annotations

import csv
import gzip
import importlib.metadata
import io
import re
from pathlib import Path

import fastsim as fsim
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CYCLES = ROOT / "evopt" / "data" / "cycles"
OUT = ROOT / "tests" / "data" / "fastsim"
# short name -> (FASTSim resource name, file name written here)
VEHICLES = {
    "zoe": ("2022_Renault_Zoe_ZE50_R135.yaml", "2022_Renault_Zoe_ZE50_R135.yaml"),
    "model3": ("2022 Tesla Model 3 RWD thrml.yaml", "2022_Tesla_Model_3_RWD.yaml"),
    "leaf": ("2016 Nissan Leaf 30 kWh thrml.yaml", "2016_Nissan_Leaf_30_kWh.yaml"),
    "bolt": ("2020 Chevrolet Bolt EV thrml.yaml", "2020_Chevrolet_Bolt_EV.yaml"),
}
TO_FILE = ("yaml", "json")  # each vehicle is also written by FASTSim's own Vehicle.to_file: <short>.to_file.<fmt>
HELD_HEAT_CAPACITANCE_J_PER_K = 1e300  # the pack's thermal model held at its 22 C start ("thermal models off")
CYCLE_NAMES = ("wltc_class3b", "udds", "hwfet")

BEV = "veh.pt_type.BEV."
TRACE_COLUMNS = [
    "veh.history.time_seconds",
    "cyc.speed_meters_per_second",
    "veh.history.speed_ach_meters_per_second",
    "veh.history.dist_meters",
    "veh.history.cyc_met",
    "veh.history.mass_kilograms",
    "veh.history.air_density_kilograms_per_cubic_meter",
    "veh.history.pwr_tractive_watts",
    "veh.history.pwr_drag_watts",
    "veh.history.pwr_rr_watts",
    "veh.history.pwr_accel_watts",
    "veh.history.pwr_whl_inertia_watts",
    "veh.history.pwr_ascent_watts",
    "veh.history.pwr_brake_watts",
    "veh.history.pwr_aux_watts",
    BEV + "transmission.history.eff",
    BEV + "transmission.history.pwr_out_watts",
    BEV + "transmission.history.pwr_in_watts",
    BEV + "transmission.history.pwr_loss_watts",
    BEV + "em.history.eff",
    BEV + "em.history.pwr_out_req_watts",
    BEV + "em.history.pwr_mech_prop_out_watts",
    BEV + "em.history.pwr_mech_dyn_brake_watts",
    BEV + "em.history.pwr_elec_prop_in_watts",
    BEV + "em.history.pwr_elec_dyn_brake_watts",
    BEV + "em.history.pwr_loss_watts",
    BEV + "em.history.pwr_mech_fwd_out_max_watts",
    BEV + "em.history.pwr_mech_regen_max_watts",
    BEV + "res.history.soc",
    BEV + "res.history.eff",
    BEV + "res.history.pwr_out_prop_watts",
    BEV + "res.history.pwr_aux_watts",
    BEV + "res.history.pwr_out_electrical_watts",
    BEV + "res.history.pwr_out_chemical_watts",
    BEV + "res.history.pwr_loss_watts",
    BEV + "res.history.pwr_charge_max_watts",
    BEV + "res.history.pwr_regen_max_watts",
]
# present only for a vehicle with thermal models (the Model 3 preset)
THERMAL_COLUMNS = [
    "veh.hvac.LumpedCabinAndRES.history.pwr_aux_for_cab_hvac_watts",
    "veh.hvac.LumpedCabinAndRES.history.pwr_aux_for_res_hvac_watts",
    "veh.cabin.LumpedCabin.history.temperature_kelvin",
    BEV + "res.thrml.RESLumpedThermal.history.temperature_kelvin",
]


def read_cycle(name: str) -> tuple[np.ndarray, np.ndarray]:
    """evopt cycle CSV -> (time s, speed m/s)."""
    with open(CYCLES / f"{name}.csv") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    t = np.array([float(r["time_s"]) for r in rows])
    v = np.array([float(r["speed_kmh"]) for r in rows]) / 3.6
    return t, v


def embedded_resource(name: str) -> bytes:
    """The vehicle file ``name`` exactly as compiled into FASTSim's extension module.

    The module stores each resource as its path followed by its bytes; the file ends where the
    path of the next resource begins.
    """
    blob = Path(fsim.fastsim.__file__).read_bytes()
    match = re.search(re.escape(b"vehicles/" + name.encode()) + b"(?=---)", blob)
    assert match, f"{name} not found in {fsim.fastsim.__file__}"
    start = match.end()
    names = [f"vehicles/{p}" for p in fsim.Vehicle.list_resources()]
    names += [f"cycles/{p}" for p in fsim.Cycle.list_resources()]
    ends = [blob.find(n.encode(), start) for n in names]
    text = blob[start : min(e for e in ends if e > 0)]
    reloaded = fsim.Vehicle.from_yaml(text.decode())
    assert reloaded.to_yaml() == fsim.Vehicle.from_resource(name).to_yaml(), name
    return text


def fmt(x) -> str:
    if isinstance(x, (bool, np.bool_)):
        return str(int(x))
    return f"{float(x):.10g}"


def write_trace(path: Path, cols: dict[str, np.ndarray]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    w.writerows(zip(*[[fmt(x) for x in c] for c in cols.values()]))
    with open(path, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", filename="", mtime=0) as gz:
        gz.write(buf.getvalue().encode())


def summarize(h: dict[str, np.ndarray], t: np.ndarray, v: np.ndarray) -> dict[str, float]:
    """Cycle totals from the per-step trace (rectangle rule over (t[i-1], t[i]])."""
    dt = np.diff(t, prepend=t[0])  # dt[0] = 0: row 0 is FASTSim's initial state

    def wh(p):
        return float(np.sum(p * dt)) / 3600.0

    pos, neg = (lambda p: np.maximum(p, 0.0)), (lambda p: np.minimum(p, 0.0))
    term = h[BEV + "res.history.pwr_out_electrical_watts"]
    chem = h[BEV + "res.history.pwr_out_chemical_watts"]
    prop = h[BEV + "res.history.pwr_out_prop_watts"]
    aux = h["veh.history.pwr_aux_watts"]
    wheel = h["veh.history.pwr_tractive_watts"]
    em_elec = h[BEV + "em.history.pwr_elec_prop_in_watts"]
    km = h["veh.history.dist_meters"][-1] / 1000.0
    soc = h[BEV + "res.history.soc"]
    return {
        "mass_kg": h["veh.history.mass_kilograms"][-1],
        "dist_km_fastsim": km,
        "dist_km_trapezoid": float(np.sum(np.diff(t) * (v[1:] + v[:-1]) / 2)) / 1000.0,
        "wh_per_km_terminal": wh(term) / km,
        "wh_per_km_chemical": wh(chem) / km,
        "wh_per_km_terminal_pos": wh(pos(term)) / km,
        "wh_per_km_chemical_pos": wh(pos(chem)) / km,
        "wh_per_km_terminal_prop_pos_plus_aux": (wh(pos(prop)) + wh(aux)) / km,
        "energy_terminal_wh": wh(term),
        "energy_chemical_wh": wh(chem),
        "energy_aux_wh": wh(aux),
        "energy_wheel_net_wh": wh(wheel),
        "energy_wheel_pos_wh": wh(pos(wheel)),
        "energy_wheel_neg_wh": wh(neg(wheel)),
        "energy_regen_elec_wh": -wh(neg(em_elec)),
        "energy_regen_terminal_wh": -wh(neg(term)),
        "energy_friction_brake_wh": wh(h[BEV + "em.history.pwr_mech_dyn_brake_watts"]),
        "drivetrain_eff_traction": wh(pos(wheel)) / wh(pos(em_elec)),
        "drivetrain_eff_regen": wh(neg(em_elec)) / wh(neg(wheel)),
        "soc_start": soc[0],
        "soc_end": soc[-1],
        "fastsim_energy_out_electrical_wh": h[BEV + "res.history.energy_out_electrical_joules"][-1]
        / 3600.0,
        "fastsim_energy_out_chemical_wh": h[BEV + "res.history.energy_out_chemical_joules"][-1]
        / 3600.0,
        "cyc_met_all": int(np.all(h["veh.history.cyc_met"])),
    }


def held_at_22c(vehicle_yaml: str) -> str:
    """The vehicle with its pack's lumped thermal model (if any) held at its start, 22 C: a heat
    capacitance of 1e300 J/K. FASTSim cannot run a CRateTemperature pack without a thermal model,
    so this is its thermal model switched off; cabin and HVAC stay (0 W at the 22 C ambient)."""
    import yaml

    veh = yaml.safe_load(vehicle_yaml)
    res = next(iter(veh["pt_type"].values())).get("res") or {}
    thrml = res.get("thrml")
    if not isinstance(thrml, dict) or "RESLumpedThermal" not in thrml:
        return vehicle_yaml
    thrml["RESLumpedThermal"]["heat_capacitance_joules_per_kelvin"] = HELD_HEAT_CAPACITANCE_J_PER_K
    return fsim.Vehicle.from_yaml(yaml.safe_dump(veh)).to_yaml()


def run(vehicle_yaml: str, name: str, t: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray]:
    """FASTSim's walk of the vehicle (its pack thermal model held at 22 C) over the cycle."""
    vehicle_yaml = held_at_22c(vehicle_yaml)
    cyc = fsim.Cycle.from_dict(
        {"name": name, "time_seconds": t.tolist(), "speed_meters_per_second": v.tolist()},
        data_fmt="json",
    )
    veh = fsim.Vehicle.from_yaml(vehicle_yaml)
    veh.set_save_interval(1)
    sd = fsim.SimDrive(veh, cyc)
    sd.run()
    df = sd.to_dataframe()
    return {c: df[c].to_numpy() for c in df.columns}


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for f in importlib.metadata.distribution("fastsim").files or []:
        if f.name in ("LICENSE", "NOTICE"):
            (OUT / f"FASTSIM_{f.name}").write_bytes(Path(f.locate()).read_bytes())
    rows = []
    for short, (resource, fname) in VEHICLES.items():
        text = embedded_resource(resource)
        (OUT / fname).write_bytes(text)
        for fmt in TO_FILE:
            fsim.Vehicle.from_resource(resource).to_file(str(OUT / f"{short}.to_file.{fmt}"))
        for cname in CYCLE_NAMES:
            t, v = read_cycle(cname)
            h = run(text.decode(), cname, t, v)
            assert np.array_equal(h["veh.history.time_seconds"], t)
            assert np.allclose(h["cyc.speed_meters_per_second"], v, rtol=0, atol=1e-12)
            cols = TRACE_COLUMNS + [c for c in THERMAL_COLUMNS if c in h]
            write_trace(OUT / f"{short}_{cname}.csv.gz", {c: h[c] for c in cols})
            s = summarize(h, t, v)
            rows.append({"vehicle": short, "vehicle_file": fname, "cycle": cname, **s})
            print(f"{short:7s} {cname:13s} {s['wh_per_km_terminal']:7.2f} Wh/km terminal, "
                  f"{s['wh_per_km_terminal_pos']:7.2f} positive-only")
    write_rows(OUT / "reference.csv", rows)
    exported = []
    for path in sorted((OUT / "exported").glob("*.yaml")):  # evopt's exported optima (evopt export-fastsim)
        for cname in CYCLE_NAMES:
            t, v = read_cycle(cname)
            s = summarize(run(path.read_text(), cname, t, v), t, v)
            exported.append({"problem": path.stem, "cycle": cname, **s})
            print(f"{path.stem:17s} {cname:13s} {s['wh_per_km_terminal']:7.2f} Wh/km terminal, end SoC {s['soc_end']:.6f}")
    write_rows(OUT / "exported" / "reference.csv", exported)


def write_rows(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["fastsim_version", *rows[0]], lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({"fastsim_version": fsim.__version__,
                        **{k: x if isinstance(x, str) else f"{float(x):.15g}" for k, x in r.items()}})


if __name__ == "__main__":
    main()
