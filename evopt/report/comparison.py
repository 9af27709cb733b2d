"""The formulation comparison as Markdown, from its rows (``comparison_<problem>.csv``: one
result row per strategy and formulation, then the penalty-weight rows): the formulation x
strategy table, DIRECT against its refinement, the verification against grid and multistart,
and the penalty-weight study."""

from __future__ import annotations

from .reading import result_view
from .tables import markdown_table

COLUMNS = {
    "solver": "strategy", "formulation": "formulation", "x.battery_capacity_kwh": "E_bat [kWh]",
    "x.peak_power_kw": "P_max [kW]", "x.payload_kg": "payload [kg]", "objective_eur": "J [EUR]",
    "capex_eur": "CAPEX [EUR]", "opex_eur": "OPEX [EUR]", "penalty_eur": "penalty [EUR]",
    "metrics.range_km": "range [km]", "constraints.range.margin": "range margin [km]", "constraints.perf.margin": "perf margin [kW]",
    "constraints.power.margin": "power margin [kW]", "constraints.c_rate.margin": "C-rate margin [kW]", "constraints.soc.margin": "SoC margin",
    "status": "status", "evaluations": "evaluations",
}
WEIGHT_COLUMNS = {
    "range_weight_eur_per_km2": "w_range [EUR/km²]", "x.battery_capacity_kwh": "E_bat [kWh]",
    "x.peak_power_kw": "P_max [kW]", "range_km": "range [km]", "range_shortfall_km": "shortfall [km]",
    "cost_eur": "CAPEX+OPEX [EUR]", "penalty_eur": "penalty [EUR]",
    "cost_below_constrained_eur": "saving vs constrained [EUR]", "marginal_penalty_eur_per_km": "2 w shortfall [EUR/km]",
}


def _distance(a, b) -> dict:
    """How far result ``a`` lies from ``b``: per variable and in EUR of the exact objective."""
    out = {f"d.{k}": a.x[k] - b.x[k] for k in a.x}
    out["d.objective_eur"] = a.objective_eur - b.objective_eur
    out["d.objective_rel"] = (a.objective_eur - b.objective_eur) / abs(b.objective_eur)
    return out


def comparison_sections(rows: list[dict]) -> list[str]:
    """The comparison's Markdown sections for one problem, from its rows."""
    results = [r for r in rows if r.get("study") != "penalty_weight"]
    weights = [r for r in rows if r.get("study") == "penalty_weight"]
    by = {(r["solver"], r["formulation"]): result_view(r) for r in results}
    name = weights[0]["problem"]
    md = [f"## {name}: formulations and solver strategies", "",
          "J is the exact, unsmoothed objective of eq. 23 at each x (penalties included); the constrained",
          "formulation minimises CAPEX + OPEX, so its J carries no penalty when every requirement holds.", "",
          markdown_table(results, COLUMNS), ""]
    md += _direct_section(by["direct", "penalty"], by["direct_ipopt", "penalty"])
    md += _verification(by)
    md += _weights(by["direct_ipopt", "constrained"], weights)
    return md


def _direct_section(direct, refined) -> list[str]:
    d = _distance(direct, refined)
    return ["### DIRECT alone against the refined optimum (penalty formulation)", "",
            f"DIRECT after {direct.evaluations} evaluations stops at E_bat {direct.x['battery_capacity_kwh']:.3f} kWh, "
            f"P_max {direct.x['peak_power_kw']:.3f} kW, payload {direct.x['payload_kg']:.3f} kg: "
            f"{d['d.battery_capacity_kwh']:+.3f} kWh, {d['d.peak_power_kw']:+.3f} kW, {d['d.payload_kg']:+.3f} kg and "
            f"{d['d.objective_eur']:+,.2f} EUR ({100 * d['d.objective_rel']:+.3f} %) from the DIRECT -> IPOPT optimum "
            f"({refined.evaluations} evaluations, {refined.iterations} IPOPT iterations).", ""]


def _verification(by: dict) -> list[str]:
    md = ["### Verification: DIRECT -> IPOPT against grid and multistart IPOPT", "",
          "| formulation | direct_ipopt J [EUR] | grid J [EUR] | multistart J [EUR] | vs grid | vs multistart |",
          "| --- | --- | --- | --- | --- | --- |"]
    for f in [f for f in ("penalty", "constrained", "slack") if ("direct_ipopt", f) in by]:  # slack may not apply
        a, g, m = by[("direct_ipopt", f)], by[("grid", f)], by[("ipopt", f)]
        md.append(f"| {f} | {a.objective_eur:,.3f} | {g.objective_eur:,.3f} | {m.objective_eur:,.3f} | "
                  f"{100 * (a.objective_eur / g.objective_eur - 1):+.5f} % | {100 * (a.objective_eur / m.objective_eur - 1):+.5f} % |")
    md.append("")
    return md


def _weights(c, weights: list[dict]) -> list[str]:
    multiplier = c.constraints["range"].multiplier
    return ["### Penalty weight against the hard constraint", "",
            f"The constrained optimum costs {c.cost_eur:,.2f} EUR (E_bat {c.x['battery_capacity_kwh']:.3f} kWh, "
            f"P_max {c.x['peak_power_kw']:.3f} kW) and meets the range of {c.constraints['range'].limit:.0f} km. "
            f"Its range multiplier is {multiplier:,.2f} EUR per km of required range: "
            "a penalty optimum stops short of the requirement where the marginal penalty 2 w (R_min - R) "
            "equals the marginal cost of range, so it meets the requirement only as w grows "
            f"(shortfall about {multiplier:.0f} / (2 w) km).", "",
            markdown_table(weights, WEIGHT_COLUMNS), ""]


def comparison_markdown(rows: list[dict]) -> str:
    """The whole ``comparison_<problem>.md`` of one problem."""
    return "# Formulation comparison\n\n" + "\n".join(comparison_sections(rows)) + "\n"
