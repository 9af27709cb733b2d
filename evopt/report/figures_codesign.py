"""Figures of the co-design studies (:mod:`evopt.studies.codesign`), drawn from their rows
with matplotlib's object interface (Figure and the Agg canvas, no pyplot state)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .figures import save


def _save(fig: Figure, path) -> Path:
    FigureCanvasAgg(fig)
    return save(fig, path)  # a path or a FigureFormat target


def accel_figure(rows: list[dict], path: str | Path) -> Path:
    """Least cost and peak motor power against the longest allowed 0-100 km/h time."""
    ok = [r for r in rows if r["success"]]
    t = [r["accel_time_s"] for r in ok]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t, [r["cost_eur"] / 1000 for r in ok], "o-", color="tab:blue", label="CAPEX + OPEX")
    ax.set_xlabel("longest allowed 0-100 km/h time [s]")
    ax.set_ylabel("least cost [kEUR]", color="tab:blue")
    power = ax.twinx()
    power.plot(t, [r["x.peak_power_kw"] for r in ok], "s--", color="tab:red", label="P_max")
    power.set_ylabel("optimal peak motor power [kW]", color="tab:red")
    ax.grid(alpha=0.3)
    ax.set_title("Performance saloon: the cost of acceleration (constrained optimum)", fontsize=10)
    return _save(fig, path)


def gear_figure(rows: list[dict], path: str | Path) -> Path:
    """The optimal gear ratio and battery against the required range."""
    ok = [r for r in rows if r["success"]]
    km = [r["range_min_km"] for r in ok]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(km, [r["x.transmission.gear_ratio"] for r in ok], "o-", color="tab:green")
    ax.set_xlabel("required range [km]")
    ax.set_ylabel("optimal gear ratio [-]", color="tab:green")
    battery = ax.twinx()
    battery.plot(km, [r["x.battery_capacity_kwh"] for r in ok], "s--", color="tab:gray")
    battery.set_ylabel("optimal battery [kWh]", color="tab:gray")
    ax.grid(alpha=0.3)
    ax.set_title("Renault Zoe co-design: the optimum's gear ratio against range", fontsize=10)
    return _save(fig, path)
