"""Section 1 of ``paper_reproduction.md``: every number the paper prints beside evopt's, each
with a computed explanation (from the :class:`.paper_data.Vehicle` record)."""

from __future__ import annotations

import math

from ..inputs.schema import VARIABLE_NAMES
from .format import cell, num, pct
from .paper_data import COLUMN_TITLES, COLUMNS, QUANTITIES, MergedQuote, Vehicle, column_value, merged_quotes


def agreement(quote: MergedQuote, value: float) -> str:
    """How the evopt value at the paper's point compares with the printed one."""
    d, paper = quote.decimals, quote.value
    rel = value / paper - 1
    if round(value, d) == paper:
        return f"agrees to the paper's {d} decimal{'s' if d != 1 else ''}" if d else "agrees to the paper's rounding"
    if math.floor(value * 10**d) / 10**d == paper:
        return f"agrees when truncated to the paper's {d} decimals"
    if abs(rel) <= 0.01:
        return f"within {100 * abs(rel):.2f} %" + (" (the paper says approximately)" if quote.approx else "")
    if quote.approx and abs(rel) <= 0.02:
        return f"within {100 * abs(rel):.2f} % of the paper's approximate value"
    return f"differs by {100 * rel:+.1f} %"


def _battery(v: Vehicle, quote: MergedQuote) -> list[str]:
    pen, con = v.results["penalty"], v.results["constrained"]
    point, w = v.point, v.prm["range_eur_per_km2"]
    g = v.grad_paper["battery_capacity_kwh"]
    parts = []
    if quote.value != point["battery_capacity_kwh"]:
        parts.append(f"rounds Section 3's {point['battery_capacity_kwh']:g} kWh, the value evaluated")
    parts.append(
        f"with P_max tracking the performance requirement, dJ/dE_bat at the paper's point is {g['dJ']:+,.1f} EUR/kWh under "
        f"the assumed range weight w = {w:g} EUR/km² (battery, the motor its mass needs and energy {g['d_cost']:+,.1f}; "
        f"range penalty {w * g['d_shortfall2']:+,.1f}), so the penalty optimum moves to {pen.x['battery_capacity_kwh']:.2f} kWh; "
        f"the paper's E_bat would be stationary for w = {g['w_star']:.3f} EUR/km² (the paper does not state w). "
        f"Meeting R_min = {v.range_min_km:.0f} km takes {con.x['battery_capacity_kwh']:.2f} kWh (constrained)")
    return parts


def _motor(v: Vehicle, quote: MergedQuote) -> list[str]:
    pen, con = v.results["penalty"], v.results["constrained"]
    point, ev = v.point, v.at_paper
    perf_p = ev["metrics"]["perf_power_kw"]
    gap = perf_p - point["peak_power_kw"]
    state = (f"needs {perf_p:.2f} kW at the paper's point, {gap:.2f} kW more than its P_max (a performance penalty of "
             f"{ev['penalties']['perf']:,.0f} EUR)" if gap > 0 else f"needs {perf_p:.2f} kW at the paper's point, which its P_max covers")
    return [f"the performance requirement binds at both optima (P_max = P_perf at their mass: {pen.metrics['perf_power_kw']:.2f} and "
            f"{con.metrics['perf_power_kw']:.2f} kW). Under the assumed climb of {100 * v.perf_grade:.0f} % at "
            f"{v.perf_speed_kmh:.0f} km/h it {state}; a grade of {100 * v.grade_star:.2f} % would make {point['peak_power_kw']:g} kW "
            f"exactly sufficient at the paper's mass of {ev['metrics']['mass_kg']:.0f} kg"]


def _payload(v: Vehicle, quote: MergedQuote) -> list[str]:
    direct, point = v.results["direct"], v.point
    gp, go = v.grad_paper["payload_kg"], v.grad_opt["payload_kg"]
    parts = []
    if quote.value != point["payload_kg"]:
        parts.append(f"rounds Section 3's {point['payload_kg']:g} kg")
    parts.append(
        f"payload only costs (energy, and the motor its mass needs): with P_max tracking the performance requirement "
        f"dJ/dm_load = {gp['dJ']:+.2f} EUR/kg at the paper's point and {go['dJ']:+.2f} EUR/kg at evopt's optimum, so every "
        f"refined optimum sits at the lower bound {v.payload_lower_kg:g} kg; the paper's value is DIRECT's unrefined coordinate "
        f"(evopt's DIRECT alone, {direct.evaluations} evaluations, stops at {direct.x['payload_kg']:.2f} kg)")
    return parts


def _objective(v: Vehicle, quote: MergedQuote) -> list[str]:
    prm, point, ev, pen = v.prm, v.point, v.at_paper, v.results["penalty"]
    c_bat, c_mot = prm["battery_eur_per_kwh"], prm["motor_eur_per_kw"]
    motor = c_mot * point["peak_power_kw"]
    return [f"the stated prices cannot give the paper's J: CAPEX alone at the paper's point is {c_bat:g}·{point['battery_capacity_kwh']:g} + "
            f"{c_mot:g}·{point['peak_power_kw']:g} = {ev['capex_eur']:,.0f} EUR > {quote.value:,.0f} EUR (the motor term alone, "
            f"{motor:,.0f} EUR, exceeds it), and OPEX ({ev['opex_eur']:,.0f} EUR at the assumed N = {prm['distance_km']:,.0f} km) and "
            f"penalties ({ev['penalty_eur']:,.0f} EUR) only add. evopt's penalty optimum is {ev['objective_eur'] - pen.objective_eur:,.0f} "
            f"EUR below its J at the paper's point"]


def _cycle_result(v: Vehicle, quote: MergedQuote) -> list[str]:
    q = quote.quantity
    pen, con = v.results["penalty"], v.results["constrained"]
    r_min, w = v.range_min_km, v.prm["range_eur_per_km2"]
    value = column_value(v, "paper_point", q)
    parts = [f"at the paper's point: {agreement(quote, value)}"]
    if q == "spec_wh_per_km":
        mp, mc, m0 = pen.metrics["mass_kg"], con.metrics["mass_kg"], v.at_paper["metrics"]["mass_kg"]
        parts.append(f"Wh/km follows the mass: {mp:.0f} kg at the penalty optimum ({mp - m0:+.0f} kg against the paper's point, "
                     f"{pen.metrics['spec_wh_per_km'] - value:+.2f} Wh/km) and {mc:.0f} kg at the constrained one ({mc - m0:+.0f} kg, "
                     f"{con.metrics['spec_wh_per_km'] - value:+.2f} Wh/km)")
    elif q == "range_km":
        short = r_min - pen.metrics["range_km"]
        parts.append(f"the penalty optimum leaves {short:.1f} km of R_min = {r_min:.0f} km unmet: it stops where the marginal "
                     f"penalty 2 w (R_min - R) = {2 * w * short:.1f} EUR/km meets the marginal cost of range (the constrained "
                     f"range shadow price is {con.constraints['range'].multiplier:.1f} EUR/km); the constrained optimum meets it "
                     f"({con.metrics['range_km']:.1f} km)")
    elif q == "peak_out_kw":
        margin = min(v.designs[k]["peak_power_kw"] - v.metrics[k]["peak_power_kw"] for k in COLUMNS)
        parts.append(f"well below P_max at every column (margin at least {margin:.1f} kW): no power penalty")
    elif q == "soc_end":
        parts.append(f"far above SoC_min = {v.prm['soc_min']:g} in every column")
    elif q == "distance_km":
        parts.append("trapezoid rule of the 1 Hz WLTC class 3b trace")
    elif q == "max_speed_kmh":
        parts.append("the cycle's top speed")
    return parts


def _profile_min(v: Vehicle, quote: MergedQuote) -> list[str]:
    pm, pen = v.profile_min, v.results["penalty"]
    return [f"with P_max and payload at the paper's values, J(E_bat) is least at {pm['paper_point']:.2f} kWh (the unmet performance "
            f"requirement's penalty grows with battery mass); at evopt's penalty optimum the profile's minimum is the optimum's "
            f"own {pen.x['battery_capacity_kwh']:.2f} kWh (grid {pm['penalty']:.2f} kWh)"]


EXPLAIN = {
    "battery_capacity_kwh": _battery, "peak_power_kw": _motor, "payload_kg": _payload, "objective_eur": _objective,
    **{q: _cycle_result for q in ("spec_wh_per_km", "range_km", "peak_out_kw", "soc_end", "distance_km", "max_speed_kmh")},
    "soc_initial": lambda v, quote: ["an input (battery.soc_initial of the problem file)"],
    "range_min_km": lambda v, quote: ["an input (requirements.range_min_km of the problem file)"],
    "profile_min_kwh": _profile_min,
}


def explain(v: Vehicle, quote: MergedQuote, others: list[MergedQuote]) -> str:
    """A computed explanation of the row's (dis)agreements."""
    parts = []
    variants = sorted({o.text for o in others if o.quantity == quote.quantity} - {quote.text})
    if variants:
        parts.append(f"the paper also prints {', '.join(variants)} for this quantity")
    parts += EXPLAIN[quote.quantity](v, quote)
    return "; ".join(parts) + "."


def reproduction_rows(v: Vehicle) -> list[dict]:
    quotes = merged_quotes(v.stem)
    rows = []
    for quote in quotes:
        q = quote.quantity
        label, unit, _ = QUANTITIES[q]
        row = {"vehicle": v.short, "sections": "; ".join(quote.sections), "quantity": q, "label": label, "unit": unit,
               "paper_quoted": quote.text, "paper": quote.value}
        for col in COLUMNS:
            row[col] = column_value(v, col, q)
        row["rel_diff_at_paper_point"] = row["paper_point"] / quote.value - 1
        row["explanation"] = explain(v, quote, quotes)
        rows.append(row)
    return rows


def reproduction_markdown(v: Vehicle, rows: list[dict]) -> list[str]:
    md = [f"### {v.name}", "",
          f"The paper's point is its Section {'3.1' if v.stem == 'renault_zoe' else '3.2'} optimum "
          f"(E_bat {v.point['battery_capacity_kwh']:g} kWh, P_max {v.point['peak_power_kw']:g} kW, payload "
          f"{v.point['payload_kg']:g} kg), evaluated with evopt's exact model. J is eq. 23 with the problem file's prices and "
          "assumed weights at each column's x; the optima are DIRECT -> IPOPT (verified against a brute-force grid in "
          "comparison.md); 'DIRECT alone' is NLopt's DIRECT with the paper's kind of limited budget and no refinement.", "",
          "| quantity | unit | paper | section | " + " | ".join(COLUMN_TITLES[c] for c in COLUMNS) + " | Δ at the paper's point | explanation |",
          "| --- | --- | --- | --- | " + " | ".join("---" for _ in COLUMNS) + " | --- | --- |"]
    for r in rows:
        dec = QUANTITIES[r["quantity"]][2]
        same_x = r["quantity"] in VARIABLE_NAMES
        vals = [(num(r[c], dec) + (" (evaluated)" if same_x and c == "paper_point" else "")) for c in COLUMNS]
        md.append(f"| {r['label']} | {r['unit']} | **{r['paper_quoted']}** | {r['sections']} | " + " | ".join(vals) +
                  f" | {pct(r['rel_diff_at_paper_point'])} | {cell(r['explanation'])} |")
    md.append("")
    return md
