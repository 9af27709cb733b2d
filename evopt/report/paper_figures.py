"""The paper's Figs. 2-12 and the study figures, drawn from the CSVs under ``results/`` (the
figure-only arrays under ``results/data/``)."""

from __future__ import annotations

from pathlib import Path
import numpy as np

from ..model.simulator import Simulation
from ..names import PENALTY
from . import figures
from .figures import FigureFormat
from .paper_data import PAPER, Vehicle
from .reading import read_csv

WLTC3_PHASES = {"Low": (0, 589), "Medium": (589, 1022), "High": (1022, 1477), "Extra High": (1477, 1800)}
TRACE_KEYS = ("time_s", "speed_ms", "p_out_w", "soc", "distance_km")


def fig_name(number, what: str, stem: str) -> str:
    return f"fig{number:02d}_{what}_{stem}.png" if number else f"{what}_{stem}.png"


def read_grids(path: Path) -> list[dict]:
    """``data/contours_<stem>.csv`` -> the contour grids (axes and fields as arrays)."""
    grids: dict[int, dict] = {}
    for row in read_csv(path):
        values = [float(row[k]) for k in row if k.startswith("v") and row[k] is not None]
        grids.setdefault(row["grid"], {}).setdefault(row["field"], []).append(values)
    out = []
    for g in sorted(grids):
        d = grids[g]
        out.append({"e_kwh": np.array(d["e_kwh"][0]), "p_kw": np.array(d["p_kw"][0]),
                    "perf_power_kw": np.array(d["perf_power_kw"]), "objective_eur": np.array(d["objective_eur"]),
                    "range_km": np.array(d["range_km"])})
    return out


def read_simulations(path: Path, v: Vehicle) -> dict[str, Simulation]:
    """``data/traces_<stem>.csv`` -> per design, the Simulation the study drove (the traces it wrote)."""
    rows = read_csv(path)
    sims = {}
    for design in dict.fromkeys(r["design"] for r in rows):
        sub = [r for r in rows if r["design"] == design]
        traces = {k: np.array([r[k] for r in sub], dtype=float) for k in TRACE_KEYS}
        sims[design] = Simulation(design=dict(v.designs[design]), traces=traces, metrics=dict(v.metrics[design]))
    return sims


def _contours(v: Vehicle, grids: list[dict], path: Path) -> Path:
    pen, con, point = (v.designs[k] for k in ("penalty", "constrained", "paper_point"))
    labels = ("the whole bounds", f"zoom: P_max {v.zoom['p_lo']:.0f}-{v.zoom['p_top']:.0f} kW")
    grids = [{**g, "label": label, "payload_kg": v.grid["payload_kg"]} for g, label in zip(grids, labels, strict=True)]
    points = {"evopt penalty optimum": (pen["battery_capacity_kwh"], pen["peak_power_kw"], {"marker": "o", "color": "yellow", "mec": "k", "ms": 10}),
              "evopt constrained optimum": (con["battery_capacity_kwh"], con["peak_power_kw"], {"marker": "s", "color": "cyan", "mec": "k", "ms": 8}),
              f"paper's point (payload {point['payload_kg']:g} kg)": (point["battery_capacity_kwh"], point["peak_power_kw"],
                                                                      {"marker": "*", "color": "white", "mec": "k", "ms": 14})}
    return figures.objective_contours(grids, f"{v.short}: contours of J over E_bat and P_max", path, v.range_min_km, points,
                                      v.c_rate_kw_per_kwh)


def _profile(v: Vehicle, profiles: list[dict], path: Path) -> Path:
    pen, point = v.designs["penalty"], v.designs["paper_point"]
    cap = [r for r in v.capacity.rows if r["penalty.success"]]
    at_pen = f"P_max, payload at evopt's penalty optimum ({pen['peak_power_kw']:.1f} kW, {pen['payload_kg']:.0f} kg)"
    curves = {at_pen: [r for r in profiles if r["design"] == PENALTY],
              f"P_max, payload at the paper's point ({point['peak_power_kw']:g} kW, {point['payload_kg']:g} kg)":
                  [r for r in profiles if r["design"] == "paper_point"]}
    e_pen, e_paper = pen["battery_capacity_kwh"], point["battery_capacity_kwh"]
    return figures.objective_profile(
        curves, f"{v.short}: J against battery capacity", path,
        marks={f"evopt penalty optimum {e_pen:.1f} kWh": e_pen, f"paper's E_bat {e_paper:g} kWh": e_paper},
        points={"J with P_max and payload re-optimised (capacity sweep)": ([r["battery_capacity_kwh"] for r in cap],
                                                                           [r["penalty.objective_eur"] for r in cap])},
        parts=at_pen, zoom=(max(50.0, min(e_pen, e_paper) - 15), min(150.0, max(e_pen, e_paper) + 15)))


def vehicle_figures(v: Vehicle, out: Path, fmt: FigureFormat = FigureFormat()) -> list[dict]:
    """The paper's figures of one vehicle; returns their paths (relative to ``out``) and captions."""
    stem, short, num = v.stem, v.short, PAPER[v.stem]["figures"]
    fig_dir, data = out / "figures", out / "data"
    sims = read_simulations(data / f"traces_{stem}.csv", v)
    figs = []

    def add(path, caption):
        figs.append({"path": f"figures/{Path(path).name}", "caption": caption})

    def at(name: str):
        return fmt.target(fig_dir / name)

    c, tr = v.cycle, sims["penalty"].traces
    phases = WLTC3_PHASES if c["name"].startswith("wltc_class3") else None
    add(figures.speed_profile(tr["time_s"], tr["speed_ms"] * 3.6, f"{short}: {c['name']} speed profile ({v.distance_km:.3f} km, "
                              f"{c['duration_s']:.0f} s, top speed {v.max_speed_kmh:.1f} km/h)",
                              at(fig_name(num["speed"] or 2, "wltc_speed", stem)), phases),
        f"Fig. 2{'' if num['speed'] else ' (the paper draws it for the Zoe only)'}: the drive cycle's speed profile")
    add(figures.local_sensitivity(v.sens, f"{short}: local sensitivity of J around evopt's penalty optimum "
                                  f"(each variable +-20 %, the others fixed)", at(fig_name(num["sensitivity"], "sensitivity", stem))),
        f"Fig. {num['sensitivity']}: relative change of J for each variable varied +-20 % around the penalty optimum")
    add(_contours(v, read_grids(data / f"contours_{stem}.csv"), at(fig_name(num["contours"], "contours", stem))),
        f"Fig. {num['contours']}: J over (E_bat, P_max) at the optimum payload, the range-limit line and the optima")
    add(figures.cycle_profile(sims["penalty"], f"{short}: WLTC traces at evopt's penalty optimum",
                              at(fig_name(num["cycle"], "cycle_profile", stem))),
        f"Fig. {num['cycle']}: speed, output power and SoC over time at the penalty optimum")
    add(_profile(v, read_csv(data / f"profiles_{stem}.csv"), at(fig_name(num["profile"], "j_vs_ebat", stem))),
        f"Fig. {num['profile']}: J against E_bat with the other variables fixed"
        + (f" ({note})" if (note := PAPER[stem].get("figure_notes", {}).get("profile")) else ""))
    add(figures.soc_distance({"evopt penalty optimum": sims["penalty"], "evopt constrained optimum": sims["constrained"],
                              "paper's point": sims["paper_point"]}, f"{short}: SoC against driven distance over the WLTC",
                             at(fig_name(num["soc"], "soc_distance", stem)), v.prm["soc_min"]),
        f"Fig. {num['soc']}: SoC against distance")
    return figs


def study_figures(vs: dict[str, Vehicle], out: Path, fmt: FigureFormat = FigureFormat()) -> dict[str, Path]:
    """Varying loads, varying capacities and cost sensitivity, both vehicles in each."""
    fig_dir = out / "figures"
    payload = [{**r, "fixed.payload_kg": r["payload_kg"], "x.battery_capacity_kwh": r["battery_capacity_kwh"],
                "x.peak_power_kw": r["peak_power_kw"]} for v in vs.values() for r in v.payload.rows]
    return {
        "payload": figures.payload_sweep(payload, fmt.target(fig_dir / "payload_sweep.png"),
                                         {v.name: v.range_limited_payload_kg for v in vs.values()}),
        "capacity": figures.capacity_sweep([r for v in vs.values() for r in v.capacity.rows], fmt.target(fig_dir / "capacity_sweep.png"),
                                           {v.name: v.range_min_km for v in vs.values()}),
        "cost": figures.cost_sensitivity([r for v in vs.values() for r in v.cost.rows], fmt.target(fig_dir / "cost_sensitivity.png")),
    }
