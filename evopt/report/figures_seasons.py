"""Figures of the seasons: the optimum's shift with the winter temperature, and battery-terminal
Wh/km against the ambient, evopt's beside FASTSim's. Each function takes rows and a path and
writes one figure through :func:`evopt.report.figures.save`."""

from __future__ import annotations

from pathlib import Path

from ..names import CAR_NAMES
from .figures import figure, save

CYCLE_NAMES = {"udds": "UDDS", "hwfet": "HWFET", "wltc_class3b": "WLTC 3b"}
VEHICLE_NAMES = {"leaf": "Nissan Leaf 30 kWh (resistance heater)", "bolt": "Chevrolet Bolt (resistance heater)",
                 "model3": "Tesla Model 3 RWD (heat pump)"}
COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple")


def _by(rows: list[dict], key: str) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return out


def winter_shift(rows: list[dict], path: str | Path) -> Path:
    """The constrained optimum (battery, motor, cost) and the winter range's price against the winter temperature."""
    fig, axes = figure(2, 2, figsize=(11, 7.5))
    panels = (("x.battery_capacity_kwh", "(a) optimal battery E_bat [kWh]"), ("x.peak_power_kw", "(b) optimal motor P_max [kW]"),
              ("cost_eur", "(c) CAPEX + OPEX [EUR]"), ("winter_range_eur_per_km", "(d) price of the winter range [EUR per km]"))
    for (key, title), ax in zip(panels, axes.ravel()):
        for (car, car_rows), color in zip(_by(rows, "car").items(), COLORS):
            ok = sorted((r for r in car_rows if r["success"]), key=lambda r: r["winter_c"])
            ys = [r[key] if r[key] is not None else float("nan") for r in ok]
            ax.plot([r["winter_c"] for r in ok], ys, "o-", color=color, ms=4, label=CAR_NAMES.get(car, car))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("winter ambient [°C]")
        ax.axvline(-7.0, color="gray", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Sized for every season: the optimum against the winter temperature (dotted: the files' -7 °C)", fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def wh_per_km_against_ambient(rows: list[dict], path: str | Path) -> Path:
    """Battery-terminal Wh/km against the ambient: one panel per vehicle, evopt lines, FASTSim markers, one colour a cycle."""
    vehicles = _by(rows, "vehicle")
    fig, axes = figure(1, len(vehicles), figsize=(5 * len(vehicles), 4.4), squeeze=False)
    for ax, (vehicle, v_rows) in zip(axes[0], vehicles.items()):
        for (cycle, c_rows), color in zip(_by(v_rows, "cycle").items(), COLORS):
            c_rows = sorted(c_rows, key=lambda r: r["ambient_c"])
            t = [r["ambient_c"] for r in c_rows]
            ax.plot(t, [r["evopt_wh_per_km"] for r in c_rows], "-", color=color, label=f"{CYCLE_NAMES.get(cycle, cycle)}: evopt")
            ax.plot(t, [r["fastsim_wh_per_km"] for r in c_rows], "o", color=color, mfc="none", ms=7,
                    label=f"{CYCLE_NAMES.get(cycle, cycle)}: FASTSim 3.1.0")
        ax.set_title(VEHICLE_NAMES.get(vehicle, vehicle), fontsize=10)
        ax.set_xlabel("ambient [°C] (cabin and battery start at ambient)")
        ax.set_ylabel("battery-terminal consumption [Wh/km]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Consumption against the ambient temperature with FASTSim's thermal models: evopt (lines) and FASTSim"
                 " (markers)", fontsize=11)
    fig.tight_layout()
    return save(fig, path)
