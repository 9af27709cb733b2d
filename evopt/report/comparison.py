"""``evopt compare``: the formulation x strategy table, DIRECT against its refinement, the
verification against grid and multistart, and the penalty-weight study, as Markdown and CSV."""

from __future__ import annotations

import sys
from pathlib import Path

from ..atomic import write_text
from ..problem import Problem
from ..solve.result import result_row
from ..studies.compare import compare, distance, penalty_weight_study
from .tables import markdown_table, write_rows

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


def comparison_sections(problem: Problem, progress: bool = False) -> tuple[list[str], list[dict]]:
    """Markdown sections and the CSV rows of the comparison for one problem."""
    if progress:
        print(f"evopt compare: {problem.spec.name}: 4 strategies x 3 formulations ...", file=sys.stderr)
    results = compare(problem)
    rows = [result_row(r) for r in results]
    by = {(r.solver, r.formulation): r for r in results}
    md = [f"## {problem.spec.name}: formulations and solver strategies", "",
          "J is the exact, unsmoothed objective of eq. 23 at each x (penalties included); the constrained",
          "formulation minimises CAPEX + OPEX, so its J carries no penalty when every requirement holds.", "",
          markdown_table(rows, COLUMNS), ""]

    direct, refined = by[("direct", "penalty")], by[("direct_ipopt", "penalty")]
    d = distance(direct, refined)
    md += ["### DIRECT alone against the refined optimum (penalty formulation)", "",
           f"DIRECT after {direct.evaluations} evaluations stops at E_bat {direct.x['battery_capacity_kwh']:.3f} kWh, "
           f"P_max {direct.x['peak_power_kw']:.3f} kW, payload {direct.x['payload_kg']:.3f} kg: "
           f"{d['d.battery_capacity_kwh']:+.3f} kWh, {d['d.peak_power_kw']:+.3f} kW, {d['d.payload_kg']:+.3f} kg and "
           f"{d['d.objective_eur']:+,.2f} EUR ({100 * d['d.objective_rel']:+.3f} %) from the DIRECT -> IPOPT optimum "
           f"({refined.evaluations} evaluations, {refined.iterations} IPOPT iterations).", ""]

    md += ["### Verification: DIRECT -> IPOPT against grid and multistart IPOPT", "",
           "| formulation | direct_ipopt J [EUR] | grid J [EUR] | multistart J [EUR] | vs grid | vs multistart |",
           "| --- | --- | --- | --- | --- | --- |"]
    for f in ("penalty", "constrained", "slack"):
        a, g, m = by[("direct_ipopt", f)], by[("grid", f)], by[("ipopt", f)]
        md.append(f"| {f} | {a.objective_eur:,.3f} | {g.objective_eur:,.3f} | {m.objective_eur:,.3f} | "
                  f"{100 * (a.objective_eur / g.objective_eur - 1):+.5f} % | {100 * (a.objective_eur / m.objective_eur - 1):+.5f} % |")
    md.append("")

    if progress:
        print("evopt compare: penalty-weight study ...", file=sys.stderr)
    study = penalty_weight_study(problem)
    c = study["constrained"]
    for row in study["rows"]:
        row["problem"] = problem.spec.name
    md += ["### Penalty weight against the hard constraint", "",
           f"The constrained optimum costs {c.cost_eur:,.2f} EUR (E_bat {c.x['battery_capacity_kwh']:.3f} kWh, "
           f"P_max {c.x['peak_power_kw']:.3f} kW) and meets the range of {problem.spec.requirements.range_min_km:.0f} km. "
           f"Its range multiplier is {study['range_multiplier_eur_per_km']:,.2f} EUR per km of required range: "
           "a penalty optimum stops short of the requirement where the marginal penalty 2 w (R_min - R) "
           "equals the marginal cost of range, so it meets the requirement only as w grows "
           f"(shortfall about {study['range_multiplier_eur_per_km']:.0f} / (2 w) km).", "",
           markdown_table(study["rows"], WEIGHT_COLUMNS), ""]
    return md, rows + [{"problem": problem.spec.name, "study": "penalty_weight", **r} for r in study["rows"]]


def write_comparison(problem: Problem, out_dir: str | Path, progress: bool = False) -> list[Path]:
    out = Path(out_dir)
    stem = Path(problem.source).stem
    md, rows = comparison_sections(problem, progress)
    return [write_text(out / f"comparison_{stem}.md", "# Formulation comparison\n\n" + "\n".join(md) + "\n"),
            write_rows(rows, out / f"comparison_{stem}.csv")]
