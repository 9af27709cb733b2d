"""The seasons section of ``extensions.md`` and its figure, from ``seasons_winter.csv``
(:mod:`evopt.studies.seasons` wrote it); absent from a results folder written before the study."""

from __future__ import annotations

from pathlib import Path

from ..names import CAR_NAMES
from . import figures_seasons
from .figures import FigureFormat
from .reading import read_csv
from .tables import markdown_table

TABLE = "seasons_winter.csv"
FIGURE = "ext_seasons.png"
TEXT = ("car", "thermal", "start", "formulation", "solver", "status", "solver_status", "message", "nlp")
PROBLEMS = {"zoe": "renault_zoe_ze50_winter", "tesla": "tesla_model3_rwd_seasons"}
FILE_WINTER_C = -7.0  # the winter scenario's ambient in both files
COLUMNS = {"winter_c": "winter [°C]", "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
           "cost_eur": "CAPEX+OPEX [EUR]", "scenarios.winter.spec_wh_per_km": "winter Wh/km",
           "scenarios.mild.spec_wh_per_km": "mild Wh/km", "scenarios.summer.spec_wh_per_km": "summer Wh/km",
           "scenarios.mild.range_km": "mild range [km]", "scenarios.winter.range_km": "winter range [km]",
           "winter_range_eur_per_km": "winter range [EUR per km]", "start": "start", "success": "success"}


def present(out: Path) -> bool:
    return (Path(out) / TABLE).is_file()


def rows(out: Path) -> list[dict]:
    return read_csv(Path(out) / TABLE, TEXT)


def figure_paths(out: Path, fmt: FigureFormat = FigureFormat()) -> list[Path]:
    return [fmt.target(Path(out) / "figures" / FIGURE).path] if present(out) else []


def section(out: Path, fmt: FigureFormat = FigureFormat()) -> list[str]:
    """Draw the figure and return the section's lines (none without the study's CSV)."""
    if not present(out):
        return []
    t = rows(out)
    figures_seasons.winter_shift(t, fmt.target(Path(out) / "figures" / FIGURE))
    L = ["### Every season: the optimum against the winter temperature", "",
         "problems/renault_zoe_ze50_winter.toml (a cabin and a cabin-only resistance-heater HVAC with FASTSim's Leaf values,"
         " assumptions) and problems/tesla_model3_rwd_seasons.toml (FASTSim's own Model 3 thermal models: cabin, heat-pump"
         " HVAC, lumped battery) weigh three scenarios by their share of the lifetime distance: mild (22 °C; the top-level"
         " requirements), winter (its own range requirement) and summer (35 °C); OPEX is the weighted consumption. The winter"
         " scenario's ambient is moved from 22 °C down to -20 °C and the constrained optimum re-solved at each temperature"
         " (the first point cold, DIRECT -> IPOPT; the next ones IPOPT alone from the previous optimum). The winter range's"
         " price is the multiplier of its own constraint row: what one more km of required winter range costs.", ""]
    for car, car_rows in _cars(t).items():
        name = CAR_NAMES.get(car, car)
        L += [f"{name} ({PROBLEMS.get(car, car)}.toml; thermal models: {car_rows[0]['thermal']}):", "",
              markdown_table(car_rows, COLUMNS), "", "- " + _summary(name, car_rows), ""]
    if any(r["thermal"] != "as the file" for r in t):
        L += ["The Model 3's HVAC also conditions its battery, whose heat comes from the battery's own losses, so with the"
              " battery loop its NLP stays per step and one solve takes minutes; the study leaves the battery loop and the"
              " battery's thermal model out (the cabin and its heat pump kept). With the file's constant pack efficiency"
              " the battery loop only adds HVAC power, so its winter battery is a lower bound.", ""]
    L += [f"![The optimum against the winter temperature](figures/{FIGURE})", ""]
    return L


def _cars(t: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in t:
        out.setdefault(r["car"], []).append(r)
    return {car: sorted(rs, key=lambda r: -r["winter_c"]) for car, rs in out.items()}


def _summary(name: str, car_rows: list[dict]) -> str:
    ok = [r for r in car_rows if r["success"]]
    if len(ok) < 2:
        r = ok[0] if ok else car_rows[0]
        return (f"{name} at {r['winter_c']:g} °C: battery {r['x.battery_capacity_kwh']:.1f} kWh, winter range price "
                f"{(r['winter_range_eur_per_km'] or 0.0):.1f} EUR per km.")
    warm, cold = ok[0], ok[-1]
    binding = [r for r in ok if r["scenarios.winter.range.active"]]
    text = (f"From {warm['winter_c']:g} to {cold['winter_c']:g} °C the optimal battery grows from "
            f"{warm['x.battery_capacity_kwh']:.1f} to {cold['x.battery_capacity_kwh']:.1f} kWh "
            f"({cold['x.battery_capacity_kwh'] / warm['x.battery_capacity_kwh'] - 1:+.0%}), the motor from "
            f"{warm['x.peak_power_kw']:.1f} to {cold['x.peak_power_kw']:.1f} kW" + (" (the performance point of the heavier car)"
            if all(r["constraints.perf.active"] for r in ok) else "") + f" and the cost by {cold['cost_eur'] - warm['cost_eur']:,.0f} EUR; the winter consumption rises from "
            f"{warm['scenarios.winter.spec_wh_per_km']:.0f} to {cold['scenarios.winter.spec_wh_per_km']:.0f} Wh/km.")
    if binding:
        first = binding[0]
        at_file = next((r for r in ok if r["winter_c"] == FILE_WINTER_C), None)
        text += (f" The winter range binds from {first['winter_c']:g} °C down (above, the mild range sizes the battery),"
                 f" at {first['winter_range_eur_per_km']:.1f} to {binding[-1]['winter_range_eur_per_km']:.1f} EUR per km")
        text += (f"; at the file's {FILE_WINTER_C:g} °C {at_file['winter_range_eur_per_km']:.1f} EUR per km." if at_file
                 and at_file["scenarios.winter.range.active"] else ".")
    return text
