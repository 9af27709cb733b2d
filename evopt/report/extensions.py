"""``extensions.md`` and the extension figures, from the ``ext_*.csv`` tables that the
extension studies wrote (:mod:`evopt.studies.extensions`).

Conventions of the studies, stated again in the section each belongs to: every optimum is a
DIRECT -> IPOPT solve, except along a front, where one NLP is re-solved through its parameter,
warm-started; fronts use the constrained formulation with the battery bounds widened to
``front_battery_*`` of ``ext_facts.csv`` (the paper's box, ``paper_battery_*``, is drawn on the
figures). The tolerance of the checks is ``check_rel`` of the same file.
"""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_text
from ..names import CAR_NAMES, CONSTRAINED, PENALTY
from . import figures_ext, seasons
from .figures import FigureFormat
from .format import small
from .reading import read_csv
from .tables import markdown_table

TABLES = ("ext_regen_at_paper.csv", "ext_regen_optima.csv", "ext_multicycle.csv", "ext_pareto_range.csv",
          "ext_pareto_payload.csv", "ext_van_payload.csv", "ext_checks.csv", "ext_facts.csv")
TEXT = ("car", "regen", "variant", "formulation", "point", "study", "motor_set_by", "range_binding_cycle", "peak_cycle",
        "status", "solver_status", "message", "solver", "key")


def cars(rows: list[dict]) -> list[str]:
    """The cars in a table, in its order."""
    return list(dict.fromkeys(r["car"] for r in rows))


def missing_files(out: Path) -> list[str]:
    return [n for n in TABLES if not (Path(out) / n).is_file()]


def figure_paths(out: Path, fmt: FigureFormat = FigureFormat()) -> list[Path]:
    names = ["ext_regen.png", "ext_multicycle.png", "ext_van_payload.png"]
    names += [f"ext_pareto_{car}.png" for car in cars(read_csv(Path(out) / "ext_pareto_range.csv", TEXT))]
    return sorted([fmt.target(Path(out) / "figures" / n).path for n in names] + seasons.figure_paths(out, fmt))


def read_tables(out: Path) -> dict[str, list[dict]]:
    return {name.removesuffix(".csv").removeprefix("ext_"): read_csv(Path(out) / name, TEXT) for name in TABLES}


def draw(t: dict[str, list[dict]], facts: dict, fig_dir: Path, fmt: FigureFormat = FigureFormat()) -> None:
    figures_ext.regen_comparison(t["regen_at_paper"], t["regen_optima"], fmt.target(fig_dir / "ext_regen.png"))
    figures_ext.multicycle_comparison(t["multicycle"], fmt.target(fig_dir / "ext_multicycle.png"))
    for car in cars(t["pareto_range"]):
        figures_ext.pareto_fronts(
            [r for r in t["pareto_range"] if r["car"] == car], [r for r in t["pareto_payload"] if r["car"] == car],
            [c for c in t["checks"] if c["car"] == car and c["study"].startswith("pareto")],
            f"{CAR_NAMES[car]}: least cost with every requirement met (WLTC 3b, constrained formulation)",
            fmt.target(fig_dir / f"ext_pareto_{car}.png"), (facts["paper_battery_lower_kwh"], facts["paper_battery_upper_kwh"]),
            facts[f"range_min_km.{car}"])
    figures_ext.van_payload(t["van_payload"], fmt.target(fig_dir / "ext_van_payload.png"), facts["range_min_km.van"])


def write_report(out: Path, fast: bool, fmt: FigureFormat = FigureFormat()) -> list[Path]:
    """Draw the figures and write ``extensions.md`` (a section, figure links relative to ``out``)."""
    t = read_tables(out)
    facts = {r["key"]: r["value"] for r in t["facts"]}
    draw(t, facts, Path(out) / "figures", fmt)
    md = markdown(t, facts, fast) + seasons.section(Path(out), fmt)
    return [write_text(Path(out) / "extensions.md", fmt.links("\n".join(md) + "\n"))]


def markdown(t: dict[str, list[dict]], facts: dict, fast: bool) -> list[str]:
    return (_intro(fast) + _regen(t["regen_at_paper"], t["regen_optima"]) + _multicycle(t["multicycle"])
            + _pareto(t["pareto_range"], t["pareto_payload"], facts) + _van(t["van_payload"], facts)
            + _checks(t["checks"], fast, facts["check_rel"]))


def _intro(fast: bool) -> list[str]:
    L: list[str] = []
    add = L.append

    add("## Extensions beyond the paper")
    add("")
    add("Studies the paper does not make, with the same model and the same exact objective; "
        "they change no reproduced number. Every optimum is a DIRECT -> IPOPT solve; along a front one NLP is "
        "re-solved through its parameter, warm-started with IPOPT alone, and checked at a few points against cold "
        "DIRECT -> IPOPT solves" + ("" if fast else " and the brute-force grid")
        + (" (fast mode: coarser fronts, no grid checks)." if fast else "."))
    add("")
    return L


def _regen(at_paper: list[dict], regen: list[dict]) -> list[str]:
    L: list[str] = []
    add = L.append
    add("### Regenerative braking (WLTC 3b)")
    add("")
    add("With `[regen] enabled = true` the braking DC power is inverter_efficiency x P_out; the motor generates at "
        "most P_max, and the battery receives `regen.efficiency` (0.7, an assumption) of it, at most "
        "`regen.max_charge_power_kw` (50 kW, an assumption). The paper leaves regeneration out (eq. 14) and "
        "expects it to shrink the optimal battery (Sections 2.3 and 4).")
    add("")
    add("At the paper's reported designs:")
    add("")
    add(markdown_table(at_paper, {"car": "car", "regen": "regen", "spec_wh_per_km": "Wh/km", "range_km": "range [km]",
                                  "soc_end": "end SoC", "braking_wh_per_km": "braking at wheels [Wh/km]",
                                  "regen_wh_per_km": "recuperated [Wh/km]", "recuperated_share": "recuperated share"},
                       floatfmt=",.3f"))
    add("")
    add("The optima with and without regeneration (paper bounds; the battery change is against regen off):")
    add("")
    add(markdown_table(regen, {"car": "car", "formulation": "formulation", "regen": "regen",
                               "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
                               "x.payload_kg": "payload [kg]", "objective_eur": "J [EUR]", "cost_eur": "CAPEX+OPEX [EUR]",
                               "metrics.spec_wh_per_km": "Wh/km", "metrics.range_km": "range [km]",
                               "d_battery_kwh": "dE_bat [kWh]", "d_battery_rel": "dE_bat [-]"}))
    add("")
    for car in cars(regen):
        c = {r["formulation"]: r for r in regen if r["car"] == car and r["regen"] == "on"}
        p = {r["regen"]: r for r in at_paper if r["car"] == car}
        add(f"- {CAR_NAMES[car]}: regeneration cuts the WLTC consumption at the paper's design from "
            f"{p['off']['spec_wh_per_km']:.1f} to {p['on']['spec_wh_per_km']:.1f} Wh/km "
            f"({p['on']['recuperated_share']:.0%} of the braking energy at the wheels comes back); the optimal battery "
            f"shrinks by {-c['constrained']['d_battery_kwh']:.1f} kWh ({-c['constrained']['d_battery_rel']:.1%}) with every "
            f"requirement met and by {-c['penalty']['d_battery_kwh']:.1f} kWh ({-c['penalty']['d_battery_rel']:.1%}) in the "
            f"paper's penalty formulation, saving {-c['constrained']['d_cost_eur']:,.0f} EUR of CAPEX + OPEX (constrained).")
    add("")
    add("![Regeneration](figures/ext_regen.png)")
    add("")
    return L


def _multicycle(multi: list[dict]) -> list[str]:
    L: list[str] = []
    add = L.append
    add("### Several drive cycles (WLTC 3b + UDDS + HWFET)")
    add("")
    add("problems/*_multicycle.toml weigh WLTC 3b 0.5, UDDS 0.25 and HWFET 0.25 (shares of the distance, "
        "assumptions). OPEX uses the weighted Wh/km; the range requirement holds on every cycle (or, as a variant, on "
        "UDDS only); the peak-power requirement on the most demanding cycle; the end-SoC requirement on every cycle. "
        "Every optimum is driven over each cycle of the mix:")
    add("")
    add(markdown_table(multi, {"car": "car", "formulation": "formulation", "variant": "variant",
                               "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
                               "cost_eur": "CAPEX+OPEX [EUR]", "objective_eur": "J [EUR]",
                               "mix_spec_wh_per_km": "mix Wh/km", "spec_wh_per_km.wltc_class3b": "WLTC Wh/km",
                               "spec_wh_per_km.udds": "UDDS Wh/km", "spec_wh_per_km.hwfet": "HWFET Wh/km",
                               "range_km.wltc_class3b": "WLTC range", "range_km.udds": "UDDS range",
                               "range_km.hwfet": "HWFET range", "range_binding_cycle": "range binds on",
                               "peak_cycle": "peak on"}))
    add("")
    for car in cars(multi):
        rows = {r["variant"]: r for r in multi if r["car"] == car and r["formulation"] == CONSTRAINED}
        a, b, u = rows["WLTC 3b alone"], rows["mix, range on all cycles"], rows["mix, range on UDDS"]
        add(f"- {CAR_NAMES[car]} (constrained): WLTC 3b is the most demanding cycle for range and peak power, so with "
            f"the range on every cycle the mix leaves the battery at {b['x.battery_capacity_kwh']:.1f} kWh "
            f"(WLTC alone: {a['x.battery_capacity_kwh']:.1f}) and only lowers the consumption ({a['metrics.spec_wh_per_km']:.1f} "
            f"-> {b['mix_spec_wh_per_km']:.1f} Wh/km) and the cost by {a['cost_eur'] - b['cost_eur']:,.0f} EUR; with the range "
            f"required on UDDS only the battery falls to {u['x.battery_capacity_kwh']:.1f} kWh "
            f"(cost {a['cost_eur'] - u['cost_eur']:,.0f} EUR below WLTC alone; WLTC range then {u['range_km.wltc_class3b']:.0f} km).")
    add("")
    add("![Multi-cycle](figures/ext_multicycle.png)")
    add("")
    return L


def _crossing(xs, ys, level):
    """The x where ys (increasing) first reaches ``level`` (linear interpolation), or None."""
    for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:]):
        if y0 <= level < y1 or y0 < level <= y1:
            return x0 + (level - y0) * (x1 - x0) / (y1 - y0)
    return None


def _front_summary(car: str, range_rows: list[dict], payload_rows: list[dict], cap: float) -> str:
    ok = [r for r in range_rows if r["success"]]
    active = [r for r in ok if r["constraints.range.margin"] <= 1e-3 * r["range_min_km"]]
    slope = [r["constraints.range.multiplier"] for r in active if r["constraints.range.multiplier"] is not None]
    r_cap = _crossing([r["range_min_km"] for r in ok], [r["x.battery_capacity_kwh"] for r in ok], cap)
    p_ok = [r for r in payload_rows if r["success"]]
    m_cap = _crossing([r["payload_kg"] for r in p_ok], [r["x.battery_capacity_kwh"] for r in p_ok], cap)
    per_kg = (p_ok[-1]["cost_eur"] - p_ok[0]["cost_eur"]) / (p_ok[-1]["payload_kg"] - p_ok[0]["payload_kg"])
    text = (f"{CAR_NAMES[car]}: each km of required range costs {min(slope):.0f} to {max(slope):.0f} EUR (the range's "
            f"multiplier, rising with the range as the heavier battery raises the consumption), each kg of payload "
            f"{per_kg:.0f} EUR (heavier means a bigger motor for the performance point as well as a bigger battery).")
    inactive = [r for r in ok if r not in active]
    if inactive:
        text += f" Up to {max(r['range_min_km'] for r in inactive):g} km the range does not bind"
        if all(r["constraints.c_rate.margin"] <= 1e-6 * max(1.0, r["x.peak_power_kw"]) for r in inactive):
            text += ": the C-rate limit (P_max / eta_inv <= C_max E_bat) sizes the battery."
        else:
            text += "."
    if r_cap is not None:
        text += f" Within the paper's {cap:g} kWh bound the range tops out at about {r_cap:.0f} km"
        text += f"; at the file's range the payload at about {m_cap:.0f} kg." if m_cap is not None else "."
    return text


def _pareto(range_rows: list[dict], payload_rows: list[dict], facts: dict) -> list[str]:
    L: list[str] = []
    add = L.append
    add("### Pareto fronts: cost against required range and payload")
    add("")
    add(f"The constrained problem re-solved over `range_min_km` (payload free, it settles at its lower bound) and, at "
        f"the file's range, over the payload (fixed at each value). Battery bounds widened to "
        f"{facts['front_battery_lower_kwh']:g}-{facts['front_battery_upper_kwh']:g} kWh (the paper's 50-150 kWh are marked on "
        "the figures). The range's shadow price (the multiplier, EUR per km) is the front's slope.")
    add("")
    cols = {"range_min_km": "R_min [km]", "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
            "cost_eur": "CAPEX+OPEX [EUR]", "metrics.range_km": "range [km]", "constraints.range.multiplier": "EUR per km",
            "success": "success"}
    pcols = {"payload_kg": "payload [kg]", "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
             "cost_eur": "CAPEX+OPEX [EUR]", "metrics.spec_wh_per_km": "Wh/km", "success": "success"}
    for car in cars(range_rows):
        add(f"{CAR_NAMES[car]}, against the required range (every 50 km; all points in ext_pareto_range.csv):")
        add("")
        add(markdown_table([r for r in range_rows if r["car"] == car and r["range_min_km"] % 50 == 0], cols))
        add("")
        add(f"{CAR_NAMES[car]}, against the payload (every 100 kg; ext_pareto_payload.csv):")
        add("")
        add(markdown_table([r for r in payload_rows if r["car"] == car and r["payload_kg"] % 100 == 0], pcols))
        add("")
        add(f"![Pareto fronts, {CAR_NAMES[car]}](figures/ext_pareto_{car}.png)")
        add("")
        add("- " + _front_summary(car, [r for r in range_rows if r["car"] == car], [r for r in payload_rows if r["car"] == car],
                                  facts["paper_battery_upper_kwh"]))
        add("")
    return L


def _van(van_rows: list[dict], facts: dict) -> list[str]:
    L: list[str] = []
    add = L.append
    add("### A light commercial van: payload 0-1,200 kg")
    add("")
    add("problems/light_van.toml: a generic 3.5 t class electric panel van (2,050 kg curb, 3.9 m2, Cd 0.34, 75 kWh "
        "production pack at 6.5 kg/kWh, 800 W auxiliaries; 200 km on WLTC 3b; performance point 10 % at 80 km/h, "
        "fully loaded; 200,000 km; every value an assumption, commented in the file). The payload is fixed at each "
        "value and the battery and motor re-optimised:")
    add("")
    add(markdown_table(van_rows, {"formulation": "formulation", "payload_kg": "payload [kg]",
                                  "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
                                  "cost_eur": "CAPEX+OPEX [EUR]", "objective_eur": "J [EUR]",
                                  "metrics.spec_wh_per_km": "Wh/km", "metrics.range_km": "range [km]",
                                  "motor_set_by": "motor set by"}))
    add("")
    vc = [r for r in van_rows if r["formulation"] == CONSTRAINED]
    first, last = vc[0], vc[-1]
    dp = last["payload_kg"] - first["payload_kg"]
    add(f"- With every requirement met, the van's cost rises from {first['cost_eur']:,.0f} to {last['cost_eur']:,.0f} EUR "
        f"({(last['cost_eur'] - first['cost_eur']) / dp:.1f} EUR per kg of payload): the battery grows from "
        f"{first['x.battery_capacity_kwh']:.1f} to {last['x.battery_capacity_kwh']:.1f} kWh to hold 200 km as the "
        f"consumption rises ({first['metrics.spec_wh_per_km']:.0f} -> {last['metrics.spec_wh_per_km']:.0f} Wh/km), and "
        f"the motor from {first['x.peak_power_kw']:.0f} to {last['x.peak_power_kw']:.0f} kW (set by the "
        f"{first['motor_set_by']} when empty, by the {last['motor_set_by']} fully loaded).")
    vp = [r for r in van_rows if r["formulation"] == PENALTY]
    add(f"- The paper's penalty weights (1 EUR/km^2) let the van fall short of its range "
        f"({vp[0]['metrics.range_km']:.0f} km empty, {vp[-1]['metrics.range_km']:.0f} km loaded): the quadratic range "
        "penalty is too weak for a vehicle whose energy costs this much per km.")
    drops = [b for a, b in zip(vp, vp[1:]) if b["x.battery_capacity_kwh"] < a["x.battery_capacity_kwh"]]
    if drops:
        add(f"- In the penalty formulation the battery shrinks at {drops[0]['payload_kg']:,.0f} kg although the load grows: "
            "there the performance point takes over from the cycle peak in setting the motor, so every extra kWh (and its "
            f"{facts['van.battery_kg_per_kwh']:.1f} kg) "
            "also buys motor power, and the optimum accepts a larger range shortfall (checked against cold "
            "and multi-start solves).")
    add("")
    add("![Light van against payload](figures/ext_van_payload.png)")
    add("")
    return L


def _checks(checks: list[dict], fast: bool, check_rel: float) -> list[str]:
    L: list[str] = []
    add = L.append
    add("### Checks")
    add("")
    add("Warm-started front points against cold DIRECT -> IPOPT solves" + ("" if fast else " and the grid strategy")
        + f", and the multi-cycle optima against the grid (relative difference of the formulation's exact objective; "
        f"tolerance {check_rel:.2%}):")
    add("")
    add(markdown_table(checks, {"study": "study", "car": "vehicle", "variant": "variant", "formulation": "formulation",
                                "point": "point", "goal_eur": "objective [EUR]", "cold_goal_eur": "cold [EUR]",
                                "rel_to_cold": "vs cold", "grid_goal_eur": "grid [EUR]", "rel_to_grid": "vs grid"},
                       floatfmt=",.6g"))
    add("")
    worst_cold = max((abs(c["rel_to_cold"]) for c in checks if c.get("rel_to_cold") is not None), default=float("nan"))
    worst_grid = max((c["rel_to_grid"] for c in checks if c.get("rel_to_grid") is not None), default=float("nan"))
    add(f"Largest difference to a cold solve {small(worst_cold)}" + ("" if fast else
        f"; largest excess over the grid {small(worst_grid)} (negative: the grid found a worse point)") + ".")
    add("")
    return L
