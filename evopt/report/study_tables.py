"""The studies' tables and trend lines in ``paper_reproduction.md``: varying loads and
capacities, cost sensitivity, shadow prices and the warm-start checks (from the vehicles' views)."""

from __future__ import annotations

import math

import numpy as np

from ..names import CONSTRAINED, PENALTY
from .format import num, pct, small
from .paper_data import Vehicle

FLAT = 1e-6  # EUR per unit: a derivative of the cost below it is a flat direction (rounding noise)


def payload_table(v: Vehicle) -> list[str]:
    limit = v.range_limited_payload_kg
    rows = v.payload.rows
    by = {}
    for r in rows:
        by.setdefault(r["payload_kg"], {})[r["formulation"]] = r
    md = ["| payload [kg] | penalty: E_bat [kWh] | P_max [kW] | J [EUR] | range [km] | Wh/km | constrained: E_bat [kWh] | P_max [kW] | "
          "CAPEX+OPEX [EUR] | range [km] | Wh/km | status |", "| " + " | ".join("---" for _ in range(12)) + " |"]
    for m in sorted(by):
        p, c = by[m].get("penalty"), by[m].get("constrained")
        cells = [num(m, 0)]
        for r, key in ((p, "objective_eur"), (c, "cost_eur")):
            if r["success"]:
                cells += [num(r["battery_capacity_kwh"]), num(r["peak_power_kw"]), num(r[key], 0), num(r["range_km"], 1),
                          num(r["spec_wh_per_km"], 1)]
            else:
                cells += ["", "", "", "", ""]
        reason = (f"range below R_min even at E_bat = {v.e_upper_kwh:g} kWh beyond {limit:.1f} kg" if m > limit
                  else "requirements not met")
        cells.append(c["status"] if c["success"] else f"no feasible design ({c['status']}: {reason})")
        md.append("| " + " | ".join(cells) + " |")
    return md


def payload_trends(v: Vehicle) -> list[str]:
    out = []
    for form in (PENALTY, CONSTRAINED):
        sub = [r for r in v.payload.rows if r["formulation"] == form]
        ok = [r for r in sub if r["success"]]
        m = np.array([r["payload_kg"] for r in ok])
        g = np.array([r["goal_eur"] for r in ok])
        e = np.array([r["battery_capacity_kwh"] for r in ok])
        p = np.array([r["peak_power_kw"] for r in ok])
        mono = bool(np.all(np.diff(g) > 0))
        text = (f"{form}: the optimal {'J' if form == PENALTY else 'CAPEX + OPEX'} {'increases' if mono else 'does NOT increase'} "
                f"monotonically with payload ({np.polyfit(m, g, 1)[0]:.2f} EUR/kg on a linear fit); per 100 kg the optimal battery grows "
                f"{100 * np.polyfit(m, e, 1)[0]:.2f} kWh and the motor {100 * np.polyfit(m, p, 1)[0]:.2f} kW")
        bad = [r for r in sub if not r["success"]]
        if bad:
            text += (f"; from {bad[0]['payload_kg']:.0f} kg on no design within the bounds meets every requirement: even the "
                     f"largest battery ({v.e_upper_kwh:g} kWh) reaches R_min = {v.range_min_km:.0f} km only up to "
                     f"{v.range_limited_payload_kg:.1f} kg of payload (solved for directly); the last feasible sweep point is "
                     f"{ok[-1]['payload_kg']:.0f} kg")
        out.append(f"- {text}.")
    return out


def capacity_table(v: Vehicle) -> list[str]:
    md = ["| E_bat [kWh] | J* [EUR] (P_max, payload optimised) | P_max* [kW] | payload* [kg] | range [km] | meets R_min | "
          "least feasible P_max [kW] | perf/power need [kW] | C-rate cap [kW] | CAPEX+OPEX with it [EUR] |",
          "| " + " | ".join("---" for _ in range(10)) + " |"]
    for r in v.capacity.rows:
        md.append("| " + " | ".join([num(r["battery_capacity_kwh"], 1), num(r["penalty.objective_eur"], 0), num(r["penalty.peak_power_kw"]),
                                     num(r["penalty.payload_kg"], 1), num(r["penalty.range_km"], 1), num(r["motor.meets_range"]),
                                     num(r["motor.peak_power_kw"]) or "none", num(r["motor.required_kw"]), num(r["motor.c_rate_cap_kw"], 1),
                                     num(r["motor.cost_eur"], 0)]) + " |")
    return md


def capacity_trends(v: Vehicle) -> list[str]:
    rows = v.capacity.rows
    e = np.array([r["battery_capacity_kwh"] for r in rows])
    j = np.array([r["penalty.objective_eur"] for r in rows])
    rng = np.array([r["penalty.range_km"] for r in rows])
    mot = np.array([r["motor.peak_power_kw"] for r in rows])
    i = int(np.argmin(j))
    r_min = v.range_min_km
    reach = float(np.interp(r_min, rng, e)) if rng[0] < r_min <= rng[-1] else float("nan")
    pen = v.results["penalty"]
    lines = [f"- J* is least at {e[i]:.1f} kWh among the sweep's capacities (the free optimum: {pen.x['battery_capacity_kwh']:.2f} kWh).",
             f"- The range reaches R_min = {r_min:.0f} km at about {reach:.1f} kWh (interpolated; the constrained optimum: "
             f"{v.results['constrained'].x['battery_capacity_kwh']:.2f} kWh)." if math.isfinite(reach) else
             f"- The range stays {'below' if rng[-1] < r_min else 'above'} R_min = {r_min:.0f} km over the whole sweep.",
             f"- The cheapest feasible motor grows from {mot[0]:.1f} to {mot[-1]:.1f} kW ({10 * np.polyfit(e, mot, 1)[0]:.2f} kW per 10 kWh): "
             "the performance point's climb power scales with the battery's mass; the C-rate cap (C_max eta E_bat) is never the binding "
             "limit" + (" within the sweep." if all(r["motor.peak_power_kw"] < r["motor.c_rate_cap_kw"] for r in rows) else "... except where shown.")]
    return lines


def cost_table(v: Vehicle) -> list[str]:
    rows = v.cost.rows
    md = ["| price | change | penalty: ΔE_bat | ΔP_max | Δpayload [kg] | ΔJ | same active set | same ranking | "
          "constrained: ΔE_bat | ΔP_max | ΔCAPEX+OPEX | same active set |", "| " + " | ".join("---" for _ in range(12)) + " |"]
    keys = list(dict.fromkeys((r["price"], r["factor"]) for r in rows))
    for price, f in keys:
        p = next(r for r in rows if r["formulation"] == PENALTY and r["price"] == price and r["factor"] == f)
        c = next(r for r in rows if r["formulation"] == CONSTRAINED and r["price"] == price and r["factor"] == f)
        md.append("| " + " | ".join([price, f"{100 * f:+.0f} %", pct(p["rel_shift.battery_capacity_kwh"]), pct(p["rel_shift.peak_power_kw"]),
                                     f"{p['shift.payload_kg']:+.2f}", pct(p["rel_shift_goal"]), num(p["same_active_set"]), num(p["same_ranking"]),
                                     pct(c["rel_shift.battery_capacity_kwh"]), pct(c["rel_shift.peak_power_kw"]), pct(c["rel_shift_goal"]),
                                     num(c["same_active_set"])]) + " |")
    return md


def shadow_table(vs: dict[str, Vehicle]) -> list[str]:
    md = ["| vehicle | requirement | tightening parameter | active | multiplier [EUR/unit] | central FD [EUR/unit] | FD step | "
          "abs. difference | rel. difference | agree |", "| " + " | ".join("---" for _ in range(10)) + " |"]
    for v in vs.values():
        for r in v.shadow:
            unit = f"EUR per {r['unit']}" if r["unit"] != "-" else "EUR per unit SoC"
            md.append("| " + " | ".join([v.short, r["requirement"], r["parameter"], num(r["active"]),
                                         f"{small(r['multiplier_eur_per_unit'], FLAT, '.6g')} ({unit})",
                                         small(r["fd_eur_per_unit"], FLAT, ".6g"), f"{r['step']:g}", small(r["abs_diff"], FLAT, ".2e"),
                                         pct(r["rel_diff"], 4), num(r["agree"])]) + " |")
    return md


def checks_md(vs: dict[str, Vehicle], study: str, tolerance: float) -> list[str]:
    rows = [c for v in vs.values() for c in getattr(v, study).checks]
    if not rows:
        return []
    agree = [c for c in rows if c["agree"]]
    both_fail = [c for c in rows if c["agree"] is None]
    worst = max((abs(c["rel_diff"]) for c in rows if c["agree"] is not None), default=float("nan"))
    text = (f"Warm starts against cold DIRECT -> IPOPT: {len(agree)} of {len(rows)} checked points agree within "
            f"{tolerance:g} (relative; largest difference {small(worst)})")
    if both_fail:
        text += f"; at {len(both_fail)} point(s) neither meets the requirements (no feasible design within the bounds)"
    disagree = [c for c in rows if c["agree"] is False]
    if disagree:
        text += "; DISAGREEING: " + ", ".join(f"{c['problem']} {c['formulation']} ({c['rel_diff']:+.2e})" for c in disagree)
    return [text + ".", ""]
