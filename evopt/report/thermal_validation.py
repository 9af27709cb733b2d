"""``thermal_validation.md``, its CSV and figure: evopt's thermal models beside FASTSim 3.1.0's,
from the rows of :func:`evopt.studies.thermal_validation.compare` (benchmarks/validate_thermal.py
``--out DIR`` writes them)."""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_text
from .figures import FigureFormat
from .figures_seasons import CYCLE_NAMES, VEHICLE_NAMES, wh_per_km_against_ambient
from .tables import markdown_table, write_rows

REFERENCE_C = 22.0  # the changes are against this ambient
# AAA, "Electric Vehicle Range Testing" (2019): five EVs on a dynamometer, combined city/highway
# cycle, against 75 °F (24 °C); with the heater on at 20 °F (-7 °C) and the A/C on at 95 °F (35 °C)
AAA_RANGE_CHANGE = {-7.0: -0.41, 35.0: -0.17}
COLUMNS = {"ambient_c": "ambient [°C]", "fastsim_wh_per_km": "FASTSim Wh/km", "evopt_wh_per_km": "evopt Wh/km",
           "diff_pct": "diff [%]", "fastsim_change_pct": "FASTSim vs 22 °C [%]", "evopt_change_pct": "evopt vs 22 °C [%]",
           "range_change_pct": "range vs 22 °C [%]", "hvac_wh_per_km": "HVAC [Wh/km]", "soc_end_diff": "end SoC diff",
           "cabin_max_abs_k": "cabin max |dT| [K]", "battery_max_abs_k": "battery max |dT| [K]"}


def with_changes(rows: list[dict]) -> list[dict]:
    """Each row with its Wh/km change against the same vehicle and cycle at 22 °C (evopt's and
    FASTSim's), the range change that evopt's implies and the HVAC's Wh/km."""
    at_ref = {(r["vehicle"], r["cycle"]): r for r in rows if r["ambient_c"] == REFERENCE_C}
    out = []
    for r in rows:
        ref = at_ref[(r["vehicle"], r["cycle"])]
        out.append({**r, "fastsim_change_pct": 100 * (r["fastsim_wh_per_km"] / ref["fastsim_wh_per_km"] - 1),
                    "evopt_change_pct": 100 * (r["evopt_wh_per_km"] / ref["evopt_wh_per_km"] - 1),
                    "range_change_pct": 100 * (ref["evopt_wh_per_km"] / r["evopt_wh_per_km"] - 1)})
    return out


def _context(rows: list[dict]) -> str:
    """The range change at AAA's two temperatures, per vehicle and cycle, and AAA's."""
    table = []
    for vehicle in dict.fromkeys(r["vehicle"] for r in rows):
        for cycle in dict.fromkeys(r["cycle"] for r in rows if r["vehicle"] == vehicle):
            at = {r["ambient_c"]: r for r in rows if r["vehicle"] == vehicle and r["cycle"] == cycle}
            table.append({"who": f"{VEHICLE_NAMES.get(vehicle, vehicle)}, {CYCLE_NAMES.get(cycle, cycle)}",
                          **{f"t{t:g}": at[t]["range_change_pct"] if t in at else None for t in AAA_RANGE_CHANGE}})
    table.append({"who": "AAA 2019, five EVs (heater / A/C on)", **{f"t{t:g}": 100 * v for t, v in AAA_RANGE_CHANGE.items()}})
    return markdown_table(table, {"who": "vehicle, cycle", **{f"t{t:g}": f"range at {t:g} °C vs 22 °C [%]" for t in AAA_RANGE_CHANGE}},
                          floatfmt="+.0f")


def markdown(rows: list[dict], command: str, source: str) -> str:
    """The report: the summary, AAA's figures as context, one table per vehicle and cycle."""
    worst = {k: max(abs(r[k]) for r in rows) for k in ("diff_pct", "soc_end_diff", "cabin_max_abs_k")}
    aaa = ", ".join(f"{100 * v:+.0f} % at {t:g} °C" for t, v in AAA_RANGE_CHANGE.items())
    L = ["# evopt's thermal models against NREL FASTSim 3.1.0", "", f"Written by `{command}`. {source}", "",
         "Every thermal battery-electric vehicle FASTSim 3.1.0 ships (its Leaf, Bolt and Model 3 \"thrml\" files,"
         " imported with `evopt import-fastsim`: the lumped cabin, the HVAC and the lumped battery) driven as built over"
         " UDDS, HWFET and WLTC 3b at each ambient, the cabin and the battery starting at ambient. Wh/km at the battery"
         " terminals, the HVAC's auxiliary power included; the changes are against the same vehicle and cycle at 22 °C;"
         " the range change is the one evopt's Wh/km implies for the same usable energy.", "",
         f"Largest differences over {len(rows)} runs: Wh/km {worst['diff_pct']:.1e} % (target 0.5 %), end SoC"
         f" {worst['soc_end_diff']:.1e} (target 0.001), cabin temperature {worst['cabin_max_abs_k']:.1e} K at any step"
         " (target 0.2 K).", "",
         f"For context, AAA's 2019 range tests of five EVs (a combined city and highway dynamometer cycle, against 24 °C)"
         f" measured {aaa}, with the heater or the A/C on; the range change evopt's Wh/km implies (FASTSim's agrees to"
         " the digits shown):", "", _context(rows), ""]
    for vehicle in dict.fromkeys(r["vehicle"] for r in rows):
        for cycle in dict.fromkeys(r["cycle"] for r in rows if r["vehicle"] == vehicle):
            mine = sorted((r for r in rows if r["vehicle"] == vehicle and r["cycle"] == cycle), key=lambda r: r["ambient_c"])
            L += [f"## {VEHICLE_NAMES.get(vehicle, vehicle)}, {CYCLE_NAMES.get(cycle, cycle)}", "",
                  markdown_table(mine, COLUMNS, floatfmt=".4g"), ""]
    L += ["![Wh/km against the ambient](figures/thermal_validation.png)", ""]
    return "\n".join(L)


def write_validation(rows: list[dict], out: str | Path, command: str, source: str,
                     fmt: FigureFormat = FigureFormat()) -> list[Path]:
    """``thermal_validation.csv``, ``thermal_validation.md`` and the figure under ``out``."""
    out = Path(out)
    rows = with_changes(rows)
    csv_rows = [{k: v for k, v in r.items() if not isinstance(v, (list, tuple))} for r in rows]
    figure = wh_per_km_against_ambient(rows, fmt.target(out / "figures" / "thermal_validation.png"))
    return [write_rows(csv_rows, out / "thermal_validation.csv"),
            write_text(out / "thermal_validation.md", markdown(rows, command, source)), figure]
