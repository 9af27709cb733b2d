"""Extensions beyond the paper (issue 7): regenerative braking, several drive cycles, Pareto
fronts of cost against range and payload, and a light commercial van.

:func:`extension_report` runs every study, writes its tables (CSV, in ``out_dir``) and figures
(PNG, in ``out_dir/figures``) and returns the Markdown lines of an "Extensions beyond the
paper" section (figure links relative to ``out_dir``). It is separate from the paper's study:
nothing here changes a reproduced number.

Conventions of the studies (each stated again in the section it belongs to):

- the problems are the shipped ones (problems/*.toml), changed only through
  ``Problem.with_overrides``, so that every variant is validated like a problem file;
- every optimum is a ``direct_ipopt`` solve (DIRECT seeds IPOPT), except along a front, where
  one NLP per front is built once and re-solved through its parameters (``range_min_km`` or
  ``payload_kg``), each point warm-started from the previous optimum with IPOPT alone
  (:data:`WARM`); a few points of every front are checked against cold ``direct_ipopt`` solves
  and, unless ``fast``, against the brute-force ``grid`` strategy (objective within
  :data:`CHECK_REL`);
- fronts use the constrained formulation (CAPEX + OPEX with every requirement met), so their
  cost is a cost, not a penalised objective; the battery bounds are widened to
  :data:`FRONT_BATTERY_BOUNDS_KWH` so that the paper's 50-150 kWh box does not cut the fronts
  (its edges are drawn on the figures).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..inputs.shipped import PROBLEM_DIR
from ..model.mix import cycle_key
from ..model.simulator import Simulator
from ..problem import Problem, load_problem
from ..report.tables import markdown_table, write_rows
from ..solve.result import SizingResult, result_row
from ..solve.sizer import Sizer
from .resolve import COLD, WARM, decision  # WARM: IPOPT alone from the previous optimum, final smoothing width only

CARS = {"zoe": "renault_zoe", "tesla": "tesla_model3"}
CAR_NAMES = {"zoe": "Renault Zoe", "tesla": "Tesla Model 3", "van": "Light van"}
# the paper's reported optima (Sections 3.1 and 3.2), where the regen comparison is also shown
PAPER_DESIGNS = {"zoe": (52.0, 110.0, 114.0), "tesla": (131.9, 128.0, 120.939)}
CHECK_REL = 5e-4  # a warm point against cold direct_ipopt and grid: the objective within 0.05 %
FRONT_BATTERY_BOUNDS_KWH = (20.0, 250.0)
PAPER_BATTERY_BOUNDS_KWH = (50.0, 150.0)
RANGE_FRONTS_KM = {"zoe": (150.0, 600.0), "tesla": (300.0, 800.0)}
CAR_PAYLOADS_KG = (0.0, 600.0)
VAN_PAYLOADS_KG = (0.0, 1200.0)
MIX_CYCLES = ("wltc_class3b", "udds", "hwfet")


def _problem(stem: str, overrides: list[str] | None = None) -> Problem:
    return load_problem(PROBLEM_DIR / f"{stem}.toml", overrides)


def _goal(r: SizingResult) -> float:
    """The formulation's own exact objective at the result (constrained: CAPEX + OPEX + L1 violation)."""
    return r.stages[-1].objective_eur if r.stages else r.objective_eur


def _row(r: SizingResult, **extra) -> dict:
    row = result_row(r, **extra)
    row["goal_eur"] = _goal(r)
    return row


# ---------------------------------------------------------------------------------- regen

def regen_study() -> tuple[list[dict], list[dict]]:
    """Regeneration off and on, both cars on WLTC 3b.

    Returns ``(at_paper, optima)``: the cycle results at the paper's reported designs, and the
    penalty and constrained optima with and without regeneration (with the battery's change).
    """
    at_paper, optima = [], []
    for car, stem in CARS.items():
        off = _problem(stem)
        on = off.with_overrides(["regen.enabled=true"])
        for label, problem in (("off", off), ("on", on)):
            sim = Simulator(problem).simulate(*PAPER_DESIGNS[car])
            m, tr = sim.metrics, sim.traces
            dt = np.gradient(tr["time_s"])
            braking_wh = float(np.sum(np.maximum(-tr["p_mech_w"], 0) * dt)) / 3600  # at the wheels
            at_paper.append({
                "car": car, "regen": label, "x.battery_capacity_kwh": sim.design["battery_capacity_kwh"],
                "x.peak_power_kw": sim.design["peak_power_kw"], "x.payload_kg": sim.design["payload_kg"],
                "spec_wh_per_km": m["spec_wh_per_km"], "range_km": m["range_km"], "soc_end": m["soc_end"],
                "regen_wh_per_km": m["regen_wh"] / m["distance_km"],
                "braking_wh_per_km": braking_wh / m["distance_km"],
                "recuperated_share": m["regen_wh"] / braking_wh,
            })
        sizers = {"off": Sizer(off, COLD), "on": Sizer(on, COLD)}
        for formulation in ("penalty", "constrained"):
            base = None
            for label in ("off", "on"):
                r = sizers[label].solve(formulation)
                row = _row(r, car=car, regen=label)
                row["regen_wh_per_km"] = r.metrics["regen_wh"] / r.metrics["distance_km"]
                if base is None:
                    base = r
                row["d_battery_kwh"] = r.x["battery_capacity_kwh"] - base.x["battery_capacity_kwh"]
                row["d_battery_rel"] = row["d_battery_kwh"] / base.x["battery_capacity_kwh"]
                row["d_cost_eur"] = r.cost_eur - base.cost_eur
                optima.append(row)
    return at_paper, optima


# ----------------------------------------------------------------------------- multi-cycle

def multicycle_study(fast: bool = False) -> tuple[list[dict], list[dict]]:
    """WLTC 3b alone against the WLTC 3b + UDDS + HWFET mix (range on every cycle, or on UDDS).

    Every optimum is also driven over each cycle of the mix, so the per-cycle columns compare
    like with like. Returns ``(rows, checks)``; the checks are grid solves (not when ``fast``).
    """
    rows, checks = [], []
    for car, stem in CARS.items():
        wltc = _problem(stem)
        mix = _problem(f"{stem}_multicycle")
        variants = {"WLTC 3b alone": wltc, "mix, range on all cycles": mix,
                    "mix, range on UDDS": mix.with_overrides(["cycle.range_on=udds"])}
        sim = Simulator(mix)
        sizers = {variant: Sizer(problem, COLD) for variant, problem in variants.items()}
        for formulation in ("constrained", "penalty"):
            for variant, problem in variants.items():
                r = sizers[variant].solve(formulation)
                m = sim.metrics(*(r.x[n] for n in ("battery_capacity_kwh", "peak_power_kw", "payload_kg")))
                row = _row(r, car=car, variant=variant)
                row["mix_spec_wh_per_km"] = m["spec_wh_per_km"]
                for c in MIX_CYCLES:
                    row[f"spec_wh_per_km.{c}"] = m[cycle_key("spec_wh_per_km", c)]
                    row[f"range_km.{c}"] = m[cycle_key("range_km", c)]
                    row[f"peak_power_kw.{c}"] = m[cycle_key("peak_power_kw", c)]
                on = problem.range_cycles if problem.is_mix else (0,)
                names = problem.cycle_names
                row["range_binding_cycle"] = min((names[i] for i in on), key=lambda c: m[cycle_key("range_km", c)])
                row["peak_cycle"] = max(MIX_CYCLES, key=lambda c: m[cycle_key("peak_power_kw", c)])
                rows.append(row)
                if not fast:
                    g = sizers[variant].with_config("grid").solve(formulation)
                    checks.append({"study": "multicycle", "car": car, "variant": variant, "formulation": formulation,
                                   "point": "", "solver": COLD, "goal_eur": _goal(r), "grid_goal_eur": _goal(g),
                                   "rel_to_grid": (_goal(r) - _goal(g)) / abs(_goal(g))})
    return rows, checks


# ---------------------------------------------------------------------------------- fronts

def _check(study, car, cold_sizer, formulation, point_name, value, warm, changes, grid: bool) -> dict:
    cold = cold_sizer.solve(formulation, **changes)
    row = {"study": study, "car": car, "variant": "", "formulation": formulation, "point": f"{point_name}={value:g}",
           "solver": WARM.label, "goal_eur": _goal(warm), "cold_goal_eur": _goal(cold),
           "rel_to_cold": (_goal(warm) - _goal(cold)) / abs(_goal(cold))}
    if grid:
        g = cold_sizer.with_config("grid").solve(formulation, **changes)
        row.update(grid_goal_eur=_goal(g), rel_to_grid=(_goal(warm) - _goal(g)) / abs(_goal(g)))
    return row


def front(problem: Problem, param: str, values, formulation: str = "constrained", check_every: int = 0,
          grid: bool = True, study: str = "", car: str = "", sizer: Sizer | None = None) -> tuple[list[dict], list[dict]]:
    """Re-solve one NLP along ``param`` (an objective.PARAM_NAMES name), warm-started.

    The first point is a cold ``direct_ipopt`` solve; the rest start from the previous optimum
    with IPOPT alone (:data:`WARM`), all through one NLP. Every ``check_every``-th point (and
    the last; none for 0) is checked against a cold solve and, with ``grid``, the grid
    strategy. ``sizer``: a ``direct_ipopt`` Sizer of ``problem`` to reuse.
    """
    cold = sizer or Sizer(problem, COLD)
    warm = cold.with_config(WARM)
    rows, checks, x0 = [], [], None
    values = [float(v) for v in values]
    for i, value in enumerate(values):
        t0 = time.perf_counter()
        r = cold.solve(formulation, **{param: value}) if x0 is None else warm.solve(formulation, x0=x0, **{param: value})
        if r.success:
            x0 = decision(problem, r)
        row = _row(r, car=car, **{param: value})
        row["point_wall_s"] = time.perf_counter() - t0
        rows.append(row)
        if check_every and i > 0 and (i % check_every == 0 or i == len(values) - 1):
            checks.append(_check(study, car, cold, formulation, param, value, r, {param: value}, grid))
    return rows, checks


def pareto_study(fast: bool = False) -> tuple[list[dict], list[dict], list[dict]]:
    """Cost (CAPEX + OPEX, every requirement met) against the required range and the payload."""
    bounds = f"variables.battery_capacity_kwh=[{FRONT_BATTERY_BOUNDS_KWH[0]}, {FRONT_BATTERY_BOUNDS_KWH[1]}]"
    range_rows, payload_rows, checks = [], [], []
    step_km, step_kg = (50.0, 100.0) if fast else (25.0, 50.0)
    every = 100 if fast else 4  # fast: the last point only
    for car, stem in CARS.items():
        problem = _problem(stem, [bounds])
        lo, hi = RANGE_FRONTS_KM[car]
        rows, chk = front(problem, "range_min_km", np.arange(lo, hi + 1e-9, step_km), check_every=every,
                          grid=not fast, study="pareto_range", car=car)
        range_rows += rows
        checks += chk
        payloads = np.arange(CAR_PAYLOADS_KG[0], CAR_PAYLOADS_KG[1] + 1e-9, step_kg)
        fixed = problem.with_overrides([f"variables.payload_kg={payloads[0]:g}"])
        rows, chk = front(fixed, "payload_kg", payloads, check_every=every, grid=not fast, study="pareto_payload", car=car)
        payload_rows += rows
        checks += chk
    return range_rows, payload_rows, checks


def van_study(fast: bool = False) -> tuple[list[dict], list[dict]]:
    """The light van's optimum against its payload (fixed at each value), in both formulations."""
    van = _problem("light_van")
    payloads = np.arange(VAN_PAYLOADS_KG[0], VAN_PAYLOADS_KG[1] + 1e-9, 200.0 if fast else 100.0)
    fixed = van.with_overrides([f"variables.payload_kg={payloads[0]:g}"])
    rows, checks = [], []
    cold = Sizer(fixed, COLD)
    for formulation in ("constrained", "penalty"):
        # grid is for the constrained points: the penalty J's narrow performance valley (P_max
        # tracking P_perf(mass)) can trap its zoomed axis grid a little above the optimum
        r, c = front(fixed, "payload_kg", payloads, formulation=formulation, check_every=100 if fast else 4,
                     grid=not fast and formulation == "constrained", study="van_payload", car="van", sizer=cold)
        for row in r:
            row["formulation"] = formulation
            row["motor_set_by"] = "performance point" if row["constraints.perf.margin"] <= row["constraints.power.margin"] else "cycle peak"
        rows += r
        checks += c
    return rows, checks


# ---------------------------------------------------------------------------------- report

def extension_report(out_dir, fast: bool = False) -> list[str]:
    """Run the studies, write their CSV tables and PNG figures, return the Markdown section.

    Files (in ``out_dir``): ext_regen_at_paper.csv, ext_regen_optima.csv, ext_multicycle.csv,
    ext_pareto_range.csv, ext_pareto_payload.csv, ext_van_payload.csv, ext_checks.csv; in
    ``out_dir/figures``: ext_regen.png, ext_multicycle.png, ext_pareto_zoe.png,
    ext_pareto_tesla.png, ext_van_payload.png. ``fast``: coarser fronts and no grid checks.
    """
    from ..report import figures_ext

    out = Path(out_dir)
    fig_dir = out / "figures"
    t0 = time.perf_counter()
    at_paper, regen = regen_study()
    multi, multi_checks = multicycle_study(fast)
    range_rows, payload_rows, pareto_checks = pareto_study(fast)
    van_rows, van_checks = van_study(fast)
    checks = multi_checks + pareto_checks + van_checks
    tables = {"ext_regen_at_paper.csv": at_paper, "ext_regen_optima.csv": regen, "ext_multicycle.csv": multi,
              "ext_pareto_range.csv": range_rows, "ext_pareto_payload.csv": payload_rows,
              "ext_van_payload.csv": van_rows, "ext_checks.csv": checks}
    for name, rows in tables.items():
        write_rows(rows, out / name)
    figures_ext.regen_comparison(at_paper, regen, fig_dir / "ext_regen.png")
    figures_ext.multicycle_comparison(multi, fig_dir / "ext_multicycle.png")
    for car in CARS:
        figures_ext.pareto_fronts(
            [r for r in range_rows if r["car"] == car], [r for r in payload_rows if r["car"] == car],
            [c for c in checks if c["car"] == car and c["study"].startswith("pareto")],
            f"{CAR_NAMES[car]}: least cost with every requirement met (WLTC 3b, constrained formulation)",
            fig_dir / f"ext_pareto_{car}.png", PAPER_BATTERY_BOUNDS_KWH,
            _problem(CARS[car]).spec.requirements.range_min_km,
        )
    figures_ext.van_payload(van_rows, fig_dir / "ext_van_payload.png", _problem("light_van").spec.requirements.range_min_km)
    wall = time.perf_counter() - t0
    return _markdown(at_paper, regen, multi, range_rows, payload_rows, van_rows, checks, fast, wall)


def _crossing(xs, ys, level):
    """The x where ys (increasing) first reaches ``level`` (linear interpolation), or None."""
    for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:]):
        if y0 <= level < y1 or y0 < level <= y1:
            return x0 + (level - y0) * (x1 - x0) / (y1 - y0)
    return None


def _front_summary(car: str, range_rows: list[dict], payload_rows: list[dict]) -> str:
    ok = [r for r in range_rows if r["success"]]
    active = [r for r in ok if r["constraints.range.margin"] <= 1e-3 * r["range_min_km"]]
    slope = [r["constraints.range.multiplier"] for r in active if r["constraints.range.multiplier"] is not None]
    cap = PAPER_BATTERY_BOUNDS_KWH[1]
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


def _markdown(at_paper, regen, multi, range_rows, payload_rows, van_rows, checks, fast, wall) -> list[str]:
    L: list[str] = []
    add = L.append
    add("## Extensions beyond the paper")
    add("")
    add("Studies the paper does not make (issue 7), with the same model and the same exact objective; "
        "they change no reproduced number. Every optimum is a DIRECT -> IPOPT solve; along a front one NLP is "
        "re-solved through its parameter, warm-started with IPOPT alone, and checked at a few points against cold "
        "DIRECT -> IPOPT solves" + ("" if fast else " and the brute-force grid") + f". Run time {wall:.0f} s"
        + (" (fast mode: coarser fronts, no grid checks)." if fast else "."))
    add("")

    # regen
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
    for car in CARS:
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

    # multicycle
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
    for car in CARS:
        rows = {r["variant"]: r for r in multi if r["car"] == car and r["formulation"] == "constrained"}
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

    # pareto
    add("### Pareto fronts: cost against required range and payload")
    add("")
    add(f"The constrained problem re-solved over `range_min_km` (payload free, it settles at its lower bound) and, at "
        f"the file's range, over the payload (fixed at each value). Battery bounds widened to "
        f"{FRONT_BATTERY_BOUNDS_KWH[0]:g}-{FRONT_BATTERY_BOUNDS_KWH[1]:g} kWh (the paper's 50-150 kWh are marked on "
        "the figures). The range's shadow price (the multiplier, EUR per km) is the front's slope.")
    add("")
    cols = {"range_min_km": "R_min [km]", "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
            "cost_eur": "CAPEX+OPEX [EUR]", "metrics.range_km": "range [km]", "constraints.range.multiplier": "EUR per km",
            "success": "success"}
    pcols = {"payload_kg": "payload [kg]", "x.battery_capacity_kwh": "E_bat [kWh]", "x.peak_power_kw": "P_max [kW]",
             "cost_eur": "CAPEX+OPEX [EUR]", "metrics.spec_wh_per_km": "Wh/km", "success": "success"}
    for car in CARS:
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
        add("- " + _front_summary(car, [r for r in range_rows if r["car"] == car], [r for r in payload_rows if r["car"] == car]))
        add("")
    # the van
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
    vc = [r for r in van_rows if r["formulation"] == "constrained"]
    first, last = vc[0], vc[-1]
    dp = last["payload_kg"] - first["payload_kg"]
    add(f"- With every requirement met, the van's cost rises from {first['cost_eur']:,.0f} to {last['cost_eur']:,.0f} EUR "
        f"({(last['cost_eur'] - first['cost_eur']) / dp:.1f} EUR per kg of payload): the battery grows from "
        f"{first['x.battery_capacity_kwh']:.1f} to {last['x.battery_capacity_kwh']:.1f} kWh to hold 200 km as the "
        f"consumption rises ({first['metrics.spec_wh_per_km']:.0f} -> {last['metrics.spec_wh_per_km']:.0f} Wh/km), and "
        f"the motor from {first['x.peak_power_kw']:.0f} to {last['x.peak_power_kw']:.0f} kW (set by the "
        f"{first['motor_set_by']} when empty, by the {last['motor_set_by']} fully loaded).")
    vp = [r for r in van_rows if r["formulation"] == "penalty"]
    add(f"- The paper's penalty weights (1 EUR/km^2) let the van fall short of its range "
        f"({vp[0]['metrics.range_km']:.0f} km empty, {vp[-1]['metrics.range_km']:.0f} km loaded): the quadratic range "
        "penalty is too weak for a vehicle whose energy costs this much per km.")
    drops = [b for a, b in zip(vp, vp[1:]) if b["x.battery_capacity_kwh"] < a["x.battery_capacity_kwh"]]
    if drops:
        add(f"- In the penalty formulation the battery shrinks at {drops[0]['payload_kg']:,.0f} kg although the load grows: "
            "there the performance point takes over from the cycle peak in setting the motor, so every extra kWh (and its "
            f"{_problem('light_van').spec.vehicle.battery_mass_kg / _problem('light_van').spec.vehicle.battery_capacity_kwh:.1f} kg) "
            "also buys motor power, and the optimum accepts a larger range shortfall (checked against cold "
            "and multi-start solves).")
    add("")
    add("![Light van against payload](figures/ext_van_payload.png)")
    add("")
    # checks
    add("### Checks")
    add("")
    add("Warm-started front points against cold DIRECT -> IPOPT solves" + ("" if fast else " and the grid strategy")
        + f", and the multi-cycle optima against the grid (relative difference of the formulation's exact objective; "
        f"tolerance {CHECK_REL:.2%}):")
    add("")
    add(markdown_table(checks, {"study": "study", "car": "vehicle", "variant": "variant", "formulation": "formulation",
                                "point": "point", "goal_eur": "objective [EUR]", "cold_goal_eur": "cold [EUR]",
                                "rel_to_cold": "vs cold", "grid_goal_eur": "grid [EUR]", "rel_to_grid": "vs grid"},
                       floatfmt=",.6g"))
    add("")
    worst_cold = max((abs(c["rel_to_cold"]) for c in checks if "rel_to_cold" in c), default=float("nan"))
    worst_grid = max((c["rel_to_grid"] for c in checks if "rel_to_grid" in c), default=float("nan"))
    add(f"Largest difference to a cold solve {worst_cold:.1e}" + ("" if fast else
        f"; largest excess over the grid {worst_grid:.1e} (negative: the grid found a worse point)") + ".")
    add("")
    return L
