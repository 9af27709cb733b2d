"""``evopt reproduce``: the paper's study for both shipped vehicles, number by number, and its
extensions (issue 4).

For each vehicle (in parallel, one process per vehicle) :func:`vehicle_study` solves the penalty
and constrained optima (and DIRECT alone), evaluates the paper's reported point, draws the
paper's Figs. 2-12 and runs the studies of :mod:`evopt.studies` (varying loads and capacities,
cost sensitivity, shadow prices) and the formulation comparison. :func:`reproduce` then writes
the reports from those rows: ``paper_reproduction.md``/``.csv`` (every number the paper reports
beside evopt's, each disagreement explained from computed values), one CSV per study,
``comparison.md``/``.csv``, the figures under ``figures/`` and ``README.md``, an index of
everything written. Only the paper's quoted values are typed in (:data:`PAPER`); every other
number in the reports is computed by the run.
"""

from __future__ import annotations

import math
import os
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from .atomic import write_text
from .inputs.schema import VARIABLE_NAMES
from .inputs.shipped import PROBLEM_DIR
from .model.requirements import param_values
from .model.simulator import Simulator
from .problem import Problem, load_problem
from .report import figures
from .report.comparison import comparison_sections
from .report.tables import write_rows
from .solve.sizer import Sizer
from .studies import resolve as studies
from .studies.extensions import extension_report

VEHICLES = ("renault_zoe", "tesla_model3")
WLTC3_PHASES = {"Low": (0, 589), "Medium": (589, 1022), "High": (1022, 1477), "Extra High": (1477, 1800)}


@dataclass(frozen=True)
class Settings:
    payload_points: int = 25
    capacity_points: int = 21
    grid_points: int = 200
    sensitivity_points: int = 41
    profile_points: int = 401
    payload_checks: tuple[float, ...] = (150.0, 300.0, 450.0, 600.0)
    capacity_checks: tuple[float, ...] = (75.0, 100.0, 125.0, 150.0)
    cost_checks: int = 4  # cold solves per formulation (one per price, at +30 %)


FULL = Settings()
FAST = Settings(payload_points=13, capacity_points=11, grid_points=60, sensitivity_points=21, profile_points=101,
                payload_checks=(300.0, 600.0), capacity_checks=(100.0,), cost_checks=1)


# -- what the paper reports (the only typed-in numbers) ---------------------------------------------
@dataclass(frozen=True)
class Quote:
    section: str
    quantity: str
    text: str  # as printed
    approx: bool = False  # the paper says "approximately" / "about"

    @property
    def value(self) -> float:
        return float(self.text.replace(",", ""))

    @property
    def decimals(self) -> int:
        return len(self.text.split(".")[1]) if "." in self.text else 0


def _q(section, *items):
    return [Quote(section, q, t, approx) for q, t, approx in items]


PAPER = {
    "renault_zoe": {
        "point": {"battery_capacity_kwh": 52.0, "peak_power_kw": 110.0, "payload_kg": 114.0},  # Section 3.1
        "figures": {"speed": 2, "sensitivity": 3, "contours": 4, "cycle": 5, "profile": 9, "soc": 10},
        "ranking": ("battery_capacity_kwh", "peak_power_kw", "payload_kg"),  # Section 3.1, Fig. 3
        "quotes": [
            *_q("3.1", ("battery_capacity_kwh", "52", False), ("peak_power_kw", "110", False), ("payload_kg", "114", False),
                ("objective_eur", "17,246", False), ("spec_wh_per_km", "196", False), ("range_km", "238", False),
                ("peak_out_kw", "49.6", False), ("soc_initial", "0.95", False), ("soc_end", "0.85", False)),
            *_q("3.1 (Fig. 4)", ("range_min_km", "300", False)),
            *_q("3.1 (Fig. 5)", ("max_speed_kmh", "130", True), ("soc_end", "0.85", False)),
            *_q("4", ("battery_capacity_kwh", "52", False), ("peak_power_kw", "110", False), ("payload_kg", "114", True),
                ("range_km", "238", False), ("spec_wh_per_km", "196", False)),
            *_q("4 (Fig. 9)", ("profile_min_kwh", "52", True)),
            *_q("4 (Fig. 10)", ("soc_initial", "0.95", False), ("soc_end", "0.85", True)),
            *_q("4 (Comparative analysis)", ("soc_end", "0.85", False), ("distance_km", "23.26", False),
                ("range_km", "238", False), ("spec_wh_per_km", "195", False)),
        ],
    },
    "tesla_model3": {
        "point": {"battery_capacity_kwh": 131.9, "peak_power_kw": 128.0, "payload_kg": 120.939},  # Section 3.2
        "figures": {"speed": None, "sensitivity": 6, "contours": 7, "cycle": 8, "profile": 11, "soc": 12},
        "figure_notes": {"profile": "the paper's caption of Fig. 11 names the Renault Zoe; its Section 4 text describes the Model 3"},
        "ranking": ("peak_power_kw", "payload_kg", "battery_capacity_kwh"),  # Section 3.2, Fig. 6
        "quotes": [
            *_q("3.2", ("battery_capacity_kwh", "131.9", False), ("peak_power_kw", "128", False), ("payload_kg", "120.939", False),
                ("objective_eur", "27,041", False), ("spec_wh_per_km", "227", False), ("range_km", "523", False),
                ("peak_out_kw", "59.6", False), ("soc_initial", "0.95", False), ("soc_end", "0.91", False)),
            *_q("3.2 (Fig. 7)", ("range_min_km", "550", False)),
            *_q("3.2 (Fig. 8)", ("max_speed_kmh", "130", True), ("soc_end", "0.91", True)),
            *_q("4", ("battery_capacity_kwh", "132", False), ("peak_power_kw", "128", False), ("payload_kg", "121", False),
                ("range_km", "523", False), ("spec_wh_per_km", "227", False)),
            *_q("4 (Fig. 11)", ("profile_min_kwh", "132", True)),
            *_q("4 (Fig. 12)", ("soc_initial", "0.95", False), ("soc_end", "0.90", True)),
            *_q("4 (Comparative analysis)", ("battery_capacity_kwh", "132", True), ("soc_end", "0.91", False),
                ("distance_km", "23.26", False), ("range_km", "523", False), ("spec_wh_per_km", "227", False)),
        ],
    },
}
COMMERCIAL_MODEL3_KWH = (50.0, 82.0)  # Section 4, Comparative analysis: "50-82 kWh ... in commercial versions"

QUANTITIES = {  # label, unit, display decimals
    "battery_capacity_kwh": ("battery capacity E_bat", "kWh", 2), "peak_power_kw": ("peak motor power P_max", "kW", 2),
    "payload_kg": ("payload m_load", "kg", 2), "objective_eur": ("objective J", "EUR", 0),
    "spec_wh_per_km": ("specific consumption", "Wh/km", 2), "range_km": ("range", "km", 1),
    "peak_out_kw": ("peak drivetrain output", "kW", 2), "soc_initial": ("SoC at the start", "-", 3),
    "soc_end": ("SoC at the end of the cycle", "-", 3), "range_min_km": ("range requirement R_min", "km", 0),
    "max_speed_kmh": ("top speed of the cycle", "km/h", 1), "distance_km": ("WLTC distance", "km", 3),
    "profile_min_kwh": ("minimum of J(E_bat), other variables fixed", "kWh", 2),
}
COLUMNS = ("paper_point", "penalty", "constrained", "direct")
COLUMN_TITLES = {"paper_point": "evopt at the paper's point", "penalty": "evopt penalty optimum",
                 "constrained": "evopt constrained optimum", "direct": "evopt DIRECT alone (penalty)"}


_T0 = time.time()  # wall clock, so that the worker processes' lines share the parent's start


def say(progress: bool, text: str) -> None:
    if progress:
        print(f"evopt reproduce: [{time.time() - _T0:5.1f} s] {text}", file=sys.stderr, flush=True)


def merged_quotes(stem: str) -> list[dict]:
    """The paper's quotes of one vehicle, one row per (quantity, printed value), sections joined."""
    rows: dict[tuple, dict] = {}
    for q in PAPER[stem]["quotes"]:
        row = rows.setdefault((q.quantity, q.text), {"quantity": q.quantity, "text": q.text, "value": q.value,
                                                       "decimals": q.decimals, "sections": [], "approx": False})
        row["sections"].append(q.section + (" (approx.)" if q.approx else ""))
        row["approx"] = row["approx"] or q.approx
    return list(rows.values())


# -- one vehicle: every computation ------------------------------------------------------------------
def _design(x: dict) -> tuple[float, float, float]:
    return tuple(float(x[n]) for n in VARIABLE_NAMES)


def vehicle_study(stem: str, out_dir: str, fast: bool = False, progress: bool = True, started: float | None = None) -> dict:
    """All results of one shipped vehicle (rows and scalars, picklable) and its figures;
    ``started`` (time.time() of the run's start) aligns the progress lines' clocks."""
    global _T0
    if started is not None:
        _T0 = started
    t0 = time.perf_counter()
    settings = FAST if fast else FULL
    problem = load_problem(PROBLEM_DIR / f"{stem}.toml")
    name = problem.spec.name
    short = name.split(",")[0]
    paper = PAPER[stem]
    prm = param_values(problem)
    fig_dir = Path(out_dir) / "figures"

    say(progress, f"{short}: penalty and constrained optima (DIRECT -> IPOPT), DIRECT alone, the paper's point")
    sizer = Sizer(problem, studies.COLD)
    pen, con = sizer.solve("penalty"), sizer.solve("constrained")
    direct = sizer.with_config("direct").solve("penalty")
    point = dict(paper["point"])
    at_paper = studies.evaluate_point(problem, point)
    grad_paper = studies.reduced_gradient(problem, point)
    grad_opt = studies.reduced_gradient(problem, pen.x)
    grade_star = studies.perf_grade_for(problem, at_paper["metrics"]["mass_kg"], point["peak_power_kw"])
    designs = {"paper_point": point, "penalty": pen.x, "constrained": con.x, "direct": direct.x}
    sim = Simulator(problem)
    sims = {k: sim.simulate(*_design(x)) for k, x in designs.items()}

    say(progress, f"{short}: local sensitivity, J contours ({settings.grid_points}x{settings.grid_points}), J(E_bat) profiles")
    sens = studies.local_sensitivity(problem, pen.x, n=settings.sensitivity_points)
    sens_paper = studies.local_sensitivity(problem, point, n=settings.sensitivity_points)
    grid = studies.objective_grid(problem, pen.x["payload_kg"], settings.grid_points, settings.grid_points)
    grid["label"] = "the whole bounds"
    p_lo = problem.spec.variables.peak_power_kw[0]
    p_top = max(float(np.max(grid["perf_power_kw"])), con.x["peak_power_kw"]) * 1.15
    zoom = studies.objective_grid(problem, pen.x["payload_kg"], settings.grid_points, settings.grid_points, p_range=(p_lo, p_top))
    zoom["label"] = f"zoom: P_max {p_lo:.0f}-{p_top:.0f} kW"
    grid_min = np.unravel_index(np.argmin(grid["objective_eur"]), grid["objective_eur"].shape)
    profiles = {k: studies.objective_profile(problem, x, n=settings.profile_points) for k, x in designs.items()}
    payload_line = studies.objective_profile(problem, point, "payload_kg", np.linspace(0, 600, 61))
    battery_line = studies.objective_profile(problem, point, "battery_capacity_kwh", np.linspace(50, 150, 101))

    payloads = np.linspace(0.0, 600.0, settings.payload_points)
    payload = studies.payload_sweep(problem, payloads, checks=settings.payload_checks, progress=progress)
    capacities = np.linspace(50.0, 150.0, settings.capacity_points)
    capacity = studies.capacity_sweep(problem, capacities, checks=settings.capacity_checks, progress=progress)
    cost = studies.cost_sensitivity(problem, {"penalty": pen, "constrained": con}, checks=settings.cost_checks,
                                    sizer=sizer, progress=progress)
    verdict = studies.robustness_verdict(cost["rows"])
    shadow = studies.shadow_prices(problem, con, sizer=sizer, progress=progress)
    envelope = studies.penalty_range_envelope(problem, pen, sizer=sizer)

    say(progress, f"{short}: formulation comparison (4 strategies x 3 formulations, penalty-weight study)")
    comparison_md, comparison_rows = comparison_sections(problem)

    say(progress, f"{short}: figures")
    figs = _vehicle_figures(problem, stem, fig_dir, paper, designs, sims, sens, [grid, zoom], profiles, capacity["rows"])
    say(progress, f"{short}: done in {time.perf_counter() - t0:.1f} s")
    return {
        "stem": stem, "name": name, "short": short, "prm": prm, "point": point, "at_paper": at_paper,
        "results": {"penalty": pen, "constrained": con, "direct": direct},
        "metrics": {k: s.metrics for k, s in sims.items()}, "designs": designs,
        "grad_paper": grad_paper, "grad_opt": grad_opt, "grade_star": grade_star,
        "profile_min": {k: studies.profile_minimum(rows) for k, rows in profiles.items()},
        "sens": sens, "sens_paper": sens_paper,
        "ranking": studies.sensitivity_ranking(sens), "ranking_paper": studies.sensitivity_ranking(sens_paper),
        "ranking_sides": {side: studies.sensitivity_ranking(sens, side) for side in (1, -1)},
        "grid_min": {"battery_capacity_kwh": float(grid["e_kwh"][grid_min[1]]), "peak_power_kw": float(grid["p_kw"][grid_min[0]]),
                     "objective_eur": float(grid["objective_eur"][grid_min])},
        "payload_line": payload_line, "battery_line": battery_line,
        "payload": payload, "capacity": capacity, "cost": cost, "verdict": verdict, "shadow": shadow, "envelope": envelope,
        "comparison_md": comparison_md, "comparison_rows": comparison_rows, "figures": figs,
        "max_speed_kmh": problem.cycle.max_speed_kmh, "distance_km": problem.cycle.distance_km,
        "range_min_km": problem.spec.requirements.range_min_km, "soc_initial": problem.spec.battery.soc_initial,
        "range_limited_payload_kg": studies.range_limited_payload(problem),
        "regen_enabled": problem.spec.regen.enabled,
        "perf_grade": problem.spec.requirements.perf_grade, "perf_speed_kmh": problem.spec.requirements.perf_speed_kmh,
        "payload_bounds": tuple(problem.spec.variables.payload_kg),
        "e_bounds": tuple(problem.spec.variables.battery_capacity_kwh),
        "wall_s": time.perf_counter() - t0,
    }


def _fig_name(number, what: str, stem: str) -> str:
    return f"fig{number:02d}_{what}_{stem}.png" if number else f"{what}_{stem}.png"


def _vehicle_figures(problem: Problem, stem, fig_dir: Path, paper, designs, sims, sens, grids, profiles, capacity_rows) -> list[dict]:
    short = problem.spec.name.split(",")[0]
    num = paper["figures"]
    pen, point, con = designs["penalty"], designs["paper_point"], designs["constrained"]
    out = []

    def add(path, caption):
        out.append({"path": f"figures/{Path(path).name}", "caption": caption})

    c = problem.cycle
    phases = WLTC3_PHASES if c.name.startswith("wltc_class3") else None
    p = figures.speed_profile(c.time_s, c.speed_ms * 3.6, f"{short}: {c.name} speed profile ({c.distance_km:.3f} km, "
                              f"{c.duration_s:.0f} s, top speed {c.max_speed_kmh:.1f} km/h)", fig_dir / _fig_name(num["speed"] or 2, "wltc_speed", stem), phases)
    add(p, f"Fig. 2{'' if num['speed'] else ' (the paper draws it for the Zoe only)'}: the drive cycle's speed profile")
    p = figures.local_sensitivity(sens, f"{short}: local sensitivity of J around evopt's penalty optimum "
                                  f"(each variable +-20 %, the others fixed)", fig_dir / _fig_name(num["sensitivity"], "sensitivity", stem))
    add(p, f"Fig. {num['sensitivity']}: relative change of J for each variable varied +-20 % around the penalty optimum")
    points = {"evopt penalty optimum": (pen["battery_capacity_kwh"], pen["peak_power_kw"], {"marker": "o", "color": "yellow", "mec": "k", "ms": 10}),
              "evopt constrained optimum": (con["battery_capacity_kwh"], con["peak_power_kw"], {"marker": "s", "color": "cyan", "mec": "k", "ms": 8}),
              f"paper's point (payload {point['payload_kg']:g} kg)": (point["battery_capacity_kwh"], point["peak_power_kw"],
                                                                      {"marker": "*", "color": "white", "mec": "k", "ms": 14})}
    eta = problem.spec.powertrain.inverter_efficiency
    p = figures.objective_contours(grids, f"{short}: contours of J over E_bat and P_max", fig_dir / _fig_name(num["contours"], "contours", stem),
                                   problem.spec.requirements.range_min_km, points, problem.spec.requirements.c_rate_max_per_h * eta)
    add(p, f"Fig. {num['contours']}: J over (E_bat, P_max) at the optimum payload, the range-limit line and the optima")
    p = figures.cycle_profile(sims["penalty"], f"{short}: WLTC traces at evopt's penalty optimum",
                              fig_dir / _fig_name(num["cycle"], "cycle_profile", stem))
    add(p, f"Fig. {num['cycle']}: speed, output power and SoC over time at the penalty optimum")
    cap = [r for r in capacity_rows if r["penalty.success"]]
    p = figures.objective_profile(
        {f"P_max, payload at evopt's penalty optimum ({pen['peak_power_kw']:.1f} kW, {pen['payload_kg']:.0f} kg)": profiles["penalty"],
         f"P_max, payload at the paper's point ({point['peak_power_kw']:g} kW, {point['payload_kg']:g} kg)": profiles["paper_point"]},
        f"{short}: J against battery capacity", fig_dir / _fig_name(num["profile"], "j_vs_ebat", stem),
        marks={f"evopt penalty optimum {pen['battery_capacity_kwh']:.1f} kWh": pen["battery_capacity_kwh"],
               f"paper's E_bat {point['battery_capacity_kwh']:g} kWh": point["battery_capacity_kwh"]},
        points={"J with P_max and payload re-optimised (capacity sweep)": ([r["battery_capacity_kwh"] for r in cap],
                                                                           [r["penalty.objective_eur"] for r in cap])},
        parts=f"P_max, payload at evopt's penalty optimum ({pen['peak_power_kw']:.1f} kW, {pen['payload_kg']:.0f} kg)",
        zoom=(max(50.0, min(pen["battery_capacity_kwh"], point["battery_capacity_kwh"]) - 15),
              min(150.0, max(pen["battery_capacity_kwh"], point["battery_capacity_kwh"]) + 15)))
    note = paper.get("figure_notes", {}).get("profile")
    add(p, f"Fig. {num['profile']}: J against E_bat with the other variables fixed" + (f" ({note})" if note else ""))
    p = figures.soc_distance({"evopt penalty optimum": sims["penalty"], "evopt constrained optimum": sims["constrained"],
                              "paper's point": sims["paper_point"]}, f"{short}: SoC against driven distance over the WLTC",
                             fig_dir / _fig_name(num["soc"], "soc_distance", stem), problem.spec.requirements.soc_min)
    add(p, f"Fig. {num['soc']}: SoC against distance")
    return out


# -- formatting ---------------------------------------------------------------------------------------
def _f(value, decimals: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:,.{decimals}f}"


def _pct(value, decimals: int = 2) -> str:
    if value is None or not math.isfinite(value):
        return ""
    shown = round(100 * value, decimals) + 0.0  # no "-0.00"
    return f"{shown:+.{decimals}f} %"


def _cell(text: str) -> str:
    """A Markdown table cell: a literal | would end it."""
    return str(text).replace("|", "\\|")


def column_value(v: dict, column: str, quantity: str) -> float:
    if quantity in ("max_speed_kmh", "distance_km", "range_min_km", "soc_initial"):
        return float(v[quantity])
    if quantity == "profile_min_kwh":
        return float(v["profile_min"][column])
    if quantity in VARIABLE_NAMES:
        return float(v["designs"][column][quantity])
    if quantity == "objective_eur":
        return v["at_paper"]["objective_eur"] if column == "paper_point" else v["results"][column].objective_eur
    return float(v["metrics"][column][quantity])


def _agreement(quote: dict, value: float) -> str:
    """How the evopt value at the paper's point compares with the printed one."""
    d, paper = quote["decimals"], quote["value"]
    rel = value / paper - 1
    if round(value, d) == paper:
        return f"agrees to the paper's {d} decimal{'s' if d != 1 else ''}" if d else "agrees to the paper's rounding"
    if math.floor(value * 10**d) / 10**d == paper:
        return f"agrees when truncated to the paper's {d} decimals"
    if abs(rel) <= 0.01:
        return f"within {100 * abs(rel):.2f} %" + (" (the paper says approximately)" if quote["approx"] else "")
    if quote["approx"] and abs(rel) <= 0.02:
        return f"within {100 * abs(rel):.2f} % of the paper's approximate value"
    return f"differs by {100 * rel:+.1f} %"


def explain(v: dict, quote: dict, others: list[dict]) -> str:
    """A computed explanation of the row's (dis)agreements."""
    q = quote["quantity"]
    pen, con, direct = (v["results"][k] for k in ("penalty", "constrained", "direct"))
    prm, point, ev = v["prm"], v["point"], v["at_paper"]
    m = v["metrics"]
    r_min = v["range_min_km"]
    w = prm["range_eur_per_km2"]
    parts = []
    variants = sorted({o["text"] for o in others if o["quantity"] == q} - {quote["text"]})
    if variants:
        parts.append(f"the paper also prints {', '.join(variants)} for this quantity")
    if q == "battery_capacity_kwh":
        g = v["grad_paper"]["battery_capacity_kwh"]
        if quote["value"] != point["battery_capacity_kwh"]:
            parts.append(f"rounds Section 3's {point['battery_capacity_kwh']:g} kWh, the value evaluated")
        parts.append(
            f"with P_max tracking the performance requirement, dJ/dE_bat at the paper's point is {g['dJ']:+,.1f} EUR/kWh under "
            f"the assumed range weight w = {w:g} EUR/km² (battery, the motor its mass needs and energy {g['d_cost']:+,.1f}; "
            f"range penalty {w * g['d_shortfall2']:+,.1f}), so the penalty optimum moves to {pen.x['battery_capacity_kwh']:.2f} kWh; "
            f"the paper's E_bat would be stationary for w = {g['w_star']:.3f} EUR/km² (the paper does not state w). "
            f"Meeting R_min = {r_min:.0f} km takes {con.x['battery_capacity_kwh']:.2f} kWh (constrained)")
    elif q == "peak_power_kw":
        perf_p = ev["metrics"]["perf_power_kw"]
        gap = perf_p - point["peak_power_kw"]
        state = (f"needs {perf_p:.2f} kW at the paper's point, {gap:.2f} kW more than its P_max (a performance penalty of "
                 f"{ev['penalties']['perf']:,.0f} EUR)" if gap > 0 else f"needs {perf_p:.2f} kW at the paper's point, which its P_max covers")
        parts.append(
            f"the performance requirement binds at both optima (P_max = P_perf at their mass: {pen.metrics['perf_power_kw']:.2f} and "
            f"{con.metrics['perf_power_kw']:.2f} kW). Under design.md's assumed climb of {100 * v['perf_grade']:.0f} % at "
            f"{v['perf_speed_kmh']:.0f} km/h it {state}; a grade of {100 * v['grade_star']:.2f} % would make {point['peak_power_kw']:g} kW "
            f"exactly sufficient at the paper's mass of {ev['metrics']['mass_kg']:.0f} kg")
    elif q == "payload_kg":
        gp, go = v["grad_paper"]["payload_kg"], v["grad_opt"]["payload_kg"]
        lo = v["payload_bounds"][0]
        if quote["value"] != point["payload_kg"]:
            parts.append(f"rounds Section 3's {point['payload_kg']:g} kg")
        parts.append(
            f"payload only costs (energy, and the motor its mass needs): with P_max tracking the performance requirement "
            f"dJ/dm_load = {gp['dJ']:+.2f} EUR/kg at the paper's point and {go['dJ']:+.2f} EUR/kg at evopt's optimum, so every "
            f"refined optimum sits at the lower bound {lo:g} kg; the paper's value is DIRECT's unrefined coordinate "
            f"(evopt's DIRECT alone, {direct.evaluations} evaluations, stops at {direct.x['payload_kg']:.2f} kg)")
    elif q == "objective_eur":
        c_bat, c_mot = prm["battery_eur_per_kwh"], prm["motor_eur_per_kw"]
        motor = c_mot * point["peak_power_kw"]
        parts.append(
            f"the stated prices cannot give the paper's J: CAPEX alone at the paper's point is {c_bat:g}·{point['battery_capacity_kwh']:g} + "
            f"{c_mot:g}·{point['peak_power_kw']:g} = {ev['capex_eur']:,.0f} EUR > {quote['value']:,.0f} EUR (the motor term alone, "
            f"{motor:,.0f} EUR, exceeds it), and OPEX ({ev['opex_eur']:,.0f} EUR at the assumed N = {prm['distance_km']:,.0f} km) and "
            f"penalties ({ev['penalty_eur']:,.0f} EUR) only add. evopt's penalty optimum is {ev['objective_eur'] - pen.objective_eur:,.0f} "
            f"EUR below its J at the paper's point")
    elif q in ("spec_wh_per_km", "range_km", "peak_out_kw", "soc_end", "distance_km", "max_speed_kmh"):
        value = column_value(v, "paper_point", q)
        parts.append(f"at the paper's point: {_agreement(quote, value)}")
        if q == "spec_wh_per_km":
            mp, mc, m0 = pen.metrics["mass_kg"], con.metrics["mass_kg"], ev["metrics"]["mass_kg"]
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
            margin = min(v["designs"][k]["peak_power_kw"] - m[k]["peak_power_kw"] for k in COLUMNS)
            parts.append(f"well below P_max at every column (margin at least {margin:.1f} kW): no power penalty")
        elif q == "soc_end":
            parts.append(f"far above SoC_min = {prm['soc_min']:g} in every column")
        elif q == "distance_km":
            parts.append("trapezoid rule of the 1 Hz WLTC class 3b trace (design.md)")
        elif q == "max_speed_kmh":
            parts.append("the cycle's top speed")
    elif q == "soc_initial":
        parts.append("an input (battery.soc_initial of the problem file)")
    elif q == "range_min_km":
        parts.append("an input (requirements.range_min_km of the problem file)")
    elif q == "profile_min_kwh":
        pm = v["profile_min"]
        parts.append(
            f"with P_max and payload at the paper's values, J(E_bat) is least at {pm['paper_point']:.2f} kWh (the unmet performance "
            f"requirement's penalty grows with battery mass); at evopt's penalty optimum the profile's minimum is the optimum's "
            f"own {pen.x['battery_capacity_kwh']:.2f} kWh (grid {pm['penalty']:.2f} kWh)")
    return "; ".join(parts) + "."


def reproduction_rows(v: dict) -> list[dict]:
    quotes = merged_quotes(v["stem"])
    rows = []
    for quote in quotes:
        q = quote["quantity"]
        label, unit, _ = QUANTITIES[q]
        row = {"vehicle": v["short"], "sections": "; ".join(quote["sections"]), "quantity": q, "label": label, "unit": unit,
               "paper_quoted": quote["text"], "paper": quote["value"]}
        for col in COLUMNS:
            row[col] = column_value(v, col, q)
        row["rel_diff_at_paper_point"] = row["paper_point"] / quote["value"] - 1
        row["explanation"] = explain(v, quote, quotes)
        rows.append(row)
    return rows


def reproduction_markdown(v: dict, rows: list[dict]) -> list[str]:
    md = [f"### {v['name']}", "",
          f"The paper's point is its Section {'3.1' if v['stem'] == 'renault_zoe' else '3.2'} optimum "
          f"(E_bat {v['point']['battery_capacity_kwh']:g} kWh, P_max {v['point']['peak_power_kw']:g} kW, payload "
          f"{v['point']['payload_kg']:g} kg), evaluated with evopt's exact model. J is eq. 23 with the problem file's prices and "
          "assumed weights at each column's x; the optima are DIRECT -> IPOPT (verified against a brute-force grid in "
          "comparison.md); 'DIRECT alone' is NLopt's DIRECT with the paper's kind of limited budget and no refinement.", "",
          "| quantity | unit | paper | section | " + " | ".join(COLUMN_TITLES[c] for c in COLUMNS) + " | Δ at the paper's point | explanation |",
          "| --- | --- | --- | --- | " + " | ".join("---" for _ in COLUMNS) + " | --- | --- |"]
    for r in rows:
        dec = QUANTITIES[r["quantity"]][2]
        same_x = r["quantity"] in VARIABLE_NAMES
        vals = [(_f(r[c], dec) + (" (evaluated)" if same_x and c == "paper_point" else "")) for c in COLUMNS]
        md.append(f"| {r['label']} | {r['unit']} | **{r['paper_quoted']}** | {r['sections']} | " + " | ".join(vals) +
                  f" | {_pct(r['rel_diff_at_paper_point'])} | {_cell(r['explanation'])} |")
    md.append("")
    return md


# -- the paper's qualitative claims ---------------------------------------------------------------
LABEL = studies.LABELS


def _rank_text(ranking) -> str:
    return " > ".join(f"{LABEL[n]} ({100 * s:.1f} %)" for n, s in ranking)


def claims(vs: dict[str, dict]) -> list[dict]:
    out = []
    for stem, v in vs.items():
        pen, con = v["results"]["penalty"], v["results"]["constrained"]
        paper_rank = PAPER[stem]["ranking"]
        mine = tuple(n for n, _ in v["ranking"])
        mine_p = tuple(n for n, _ in v["ranking_paper"])
        sides = {side: tuple(n for n, _ in r) for side, r in v["ranking_sides"].items()}
        side_match = [f"{'+' if side > 0 else '-'}20 %" for side, r in sides.items() if r == paper_rank]
        ev = v["at_paper"]
        motor_share = v["prm"]["motor_eur_per_kw"] * v["point"]["peak_power_kw"] / ev["capex_eur"]
        out.append({
            "vehicle": v["short"], "section": "3.1 (Fig. 3)" if stem == "renault_zoe" else "3.2 (Fig. 6)",
            "claim": "influence on J (local sensitivity): " + " > ".join(LABEL[n] for n in paper_rank),
            "evopt": f"largest |ΔJ/J| over ±20 %: at evopt's optimum {_rank_text(v['ranking'])}; at the paper's point "
                     f"{_rank_text(v['ranking_paper'])}. Increases alone (+20 %): {_rank_text(v['ranking_sides'][1])}; "
                     f"decreases alone (-20 %): {_rank_text(v['ranking_sides'][-1])}",
            "verdict": "reproduced" if mine == paper_rank else (
                "reproduced at the paper's point only" if mine_p == paper_rank else (
                    f"reproduced for the {' and '.join(side_match)} side only" if side_match else "not reproduced")),
            "why": f"the motor is {100 * motor_share:.0f} % of the CAPEX at the paper's point ({v['prm']['motor_eur_per_kw']:g} EUR/kW) and "
                   f"a P_max 20 % short of the performance requirement costs {v['prm']['perf_eur_per_kw']:,.0f} EUR/kW of penalty, so P_max "
                   "dominates J under the stated prices and the assumed weights" if mine[0] == "peak_power_kw" else "",
        })
        out.append({
            "vehicle": v["short"], "section": "3.1 (Fig. 4)" if stem == "renault_zoe" else "3.2 (Fig. 7)",
            "claim": f"the optimum lies left of the range line (range < R_min = {v['range_min_km']:.0f} km)",
            "evopt": f"penalty optimum range {pen.metrics['range_km']:.1f} km; constrained {con.metrics['range_km']:.1f} km",
            "verdict": "reproduced (penalty formulation)" if pen.metrics["range_km"] < v["range_min_km"] else "not reproduced",
            "why": "a quadratic penalty trades range against cost; the constrained formulation meets the range by construction",
        })
        peak_ratio = max(v["metrics"][k]["peak_power_kw"] / v["designs"][k]["peak_power_kw"] for k in COLUMNS)
        power_pen = max([ev["penalties"]["power"], pen.penalties["power"], con.penalties["power"]])
        out.append({
            "vehicle": v["short"], "section": "3.1" if stem == "renault_zoe" else "3.2",
            "claim": "the cycle's peak output is well below P_max: no power-limit penalty",
            "evopt": f"peak demand at most {100 * peak_ratio:.0f} % of P_max in every column; power penalty {power_pen:,.0f} EUR",
            "verdict": "reproduced" if peak_ratio < 0.8 and power_pen == 0 else "not reproduced", "why": "",
        })
        soc_min = v["prm"]["soc_min"]
        lowest = min(v["metrics"][k]["soc_end"] for k in COLUMNS)
        out.append({
            "vehicle": v["short"], "section": "3.1, 4 (Fig. 10)" if stem == "renault_zoe" else "3.2, 4 (Fig. 12)",
            "claim": "the SoC stays well above its minimum over the cycle",
            "evopt": f"lowest end SoC {lowest:.3f} against SoC_min = {soc_min:g}",
            "verdict": "reproduced" if lowest > soc_min + 0.3 else "not reproduced", "why": "",
        })
        line = v["payload_line"]
        mass = [r["payload_kg"] for r in line]
        spec = [r["spec_wh_per_km"] for r in line]
        slope, icpt = np.polyfit(mass, spec, 1)
        resid = np.array(spec) - (slope * np.array(mass) + icpt)
        r2 = 1 - float(np.sum(resid**2) / np.sum((np.array(spec) - np.mean(spec)) ** 2))
        bl = v["battery_line"]
        d_spec_bat = bl[-1]["spec_wh_per_km"] - bl[0]["spec_wh_per_km"]
        d_spec_load = slope * 500
        out.append({
            "vehicle": v["short"], "section": "5",
            "claim": "additional load has a linear, but smaller, impact on consumption and range than the battery",
            "evopt": f"at the paper's point Wh/km against payload 0-600 kg: slope {slope * 100:.2f} Wh/km per 100 kg, R² = {r2:.6f}; "
                     f"over the bounds payload 100→600 kg adds {d_spec_load:.1f} Wh/km, battery 50→150 kWh adds {d_spec_bat:.1f} Wh/km",
            "verdict": "reproduced" if r2 > 0.999 and d_spec_load < d_spec_bat else "not reproduced",
            "why": "mass enters every force linearly; only the copper loss is quadratic in the torque, hence R² just below 1",
        })
    zoe, tesla = vs.get("renault_zoe"), vs.get("tesla_model3")
    if zoe and tesla:
        zp, tp = zoe["results"]["penalty"], tesla["results"]["penalty"]
        z_spec = {k: zoe["metrics"][k]["spec_wh_per_km"] for k in ("paper_point", "penalty")}
        t_spec = {k: tesla["metrics"][k]["spec_wh_per_km"] for k in ("paper_point", "penalty")}
        out.append({
            "vehicle": "both", "section": "4 (Comparative analysis)",
            "claim": "the Model 3 consumes more per km than the Zoe (227 against 195 Wh/km)",
            "evopt": f"at the paper's points {t_spec['paper_point']:.1f} against {z_spec['paper_point']:.1f} Wh/km; at evopt's penalty optima "
                     f"{t_spec['penalty']:.1f} against {z_spec['penalty']:.1f} Wh/km",
            "verdict": "reproduced" if all(t_spec[k] > z_spec[k] for k in t_spec) else "not reproduced",
            "why": "the Model 3's larger battery makes it heavier (battery mass proportional to capacity)",
        })
        out.append({
            "vehicle": "both", "section": "4, 5",
            "claim": "unlike the Zoe's, the Model 3's range penalty is not pronounced",
            "evopt": f"range penalty at evopt's penalty optima: Model 3 {tp.penalties['range']:,.0f} EUR ({100 * tp.penalties['range'] / tp.objective_eur:.1f} % "
                     f"of J), Zoe {zp.penalties['range']:,.0f} EUR ({100 * zp.penalties['range'] / zp.objective_eur:.1f} %)",
            "verdict": "reproduced" if tp.penalties["range"] / tp.objective_eur < zp.penalties["range"] / zp.objective_eur else "not reproduced",
            "why": (f"the Model 3's R_min ({tesla['range_min_km']:.0f} km) is further from what its battery buys: its shortfall is "
                    f"{tesla['range_min_km'] - tp.metrics['range_km']:.1f} km against the Zoe's {zoe['range_min_km'] - zp.metrics['range_km']:.1f} km"),
        })
        lo, hi = COMMERCIAL_MODEL3_KWH
        tc = tesla["results"]["constrained"]
        out.append({
            "vehicle": tesla["short"], "section": "4 (Comparative analysis)",
            "claim": f"the optimal battery exceeds the {lo:.0f}-{hi:.0f} kWh of commercial versions",
            "evopt": f"penalty optimum {tp.x['battery_capacity_kwh']:.1f} kWh; constrained {tc.x['battery_capacity_kwh']:.1f} kWh",
            "verdict": "reproduced" if min(tp.x["battery_capacity_kwh"], tc.x["battery_capacity_kwh"]) > hi else "not reproduced",
            "why": "no regeneration and a 550 km range requirement on the WLTC consumption",
        })
    robust = all(v["verdict"]["moderate"]["robust"] for v in vs.values())
    worst = max(vs.values(), key=lambda v: v["verdict"]["moderate"]["max_rel_shift"])
    out.append({
        "vehicle": "both", "section": "5",
        "claim": "the optimisation trends are robust to moderate variations in cost assumptions",
        "evopt": f"with each price moved by ±{100 * studies.MODERATE:.0f} %: the largest shift of optimal E_bat or P_max is "
                 f"{100 * worst['verdict']['moderate']['max_rel_shift']:.2f} % ({worst['short']}); active sets "
                 f"{'unchanged' if all(v['verdict']['moderate']['same_active_set'] for v in vs.values()) else 'change'}; sensitivity rankings "
                 f"{'unchanged' if all(v['verdict']['moderate']['same_ranking'] for v in vs.values()) else 'change'}",
        "verdict": "supported" if robust else "not supported",
        "why": "the active sets (" + "; ".join(f"{v['short']}: {v['cost']['base']['penalty']['active_set']}" for v in vs.values()) +
               ") do not change, and prices only move the point along them; see Cost sensitivity",
    })
    return out


# -- the studies' tables --------------------------------------------------------------------------------
def payload_table(v: dict) -> list[str]:
    limit = v["range_limited_payload_kg"]
    rows = v["payload"]["rows"]
    by = {}
    for r in rows:
        by.setdefault(r["x.payload_kg"], {})[r["formulation"]] = r
    md = ["| payload [kg] | penalty: E_bat [kWh] | P_max [kW] | J [EUR] | range [km] | Wh/km | constrained: E_bat [kWh] | P_max [kW] | "
          "CAPEX+OPEX [EUR] | range [km] | Wh/km | status |", "| " + " | ".join("---" for _ in range(12)) + " |"]
    for m in sorted(by):
        p, c = by[m].get("penalty"), by[m].get("constrained")
        cells = [_f(m, 0)]
        for r, key in ((p, "objective_eur"), (c, "cost_eur")):
            if r["success"]:
                cells += [_f(r["x.battery_capacity_kwh"]), _f(r["x.peak_power_kw"]), _f(r[key], 0), _f(r["metrics.range_km"], 1),
                          _f(r["metrics.spec_wh_per_km"], 1)]
            else:
                cells += ["", "", "", "", ""]
        reason = (f"range below R_min even at E_bat = {v['e_bounds'][1]:g} kWh beyond {limit:.1f} kg" if m > limit
                  else "requirements not met")
        cells.append(c["status"] if c["success"] else f"no feasible design ({c['status']}: {reason})")
        md.append("| " + " | ".join(cells) + " |")
    return md


def payload_trends(v: dict) -> list[str]:
    out = []
    for form in ("penalty", "constrained"):
        sub = [r for r in v["payload"]["rows"] if r["formulation"] == form]
        ok = [r for r in sub if r["success"]]
        m = np.array([r["x.payload_kg"] for r in ok])
        g = np.array([r["goal_eur"] for r in ok])
        e = np.array([r["x.battery_capacity_kwh"] for r in ok])
        p = np.array([r["x.peak_power_kw"] for r in ok])
        mono = bool(np.all(np.diff(g) > 0))
        text = (f"{form}: the optimal {'J' if form == 'penalty' else 'CAPEX + OPEX'} {'increases' if mono else 'does NOT increase'} "
                f"monotonically with payload ({np.polyfit(m, g, 1)[0]:.2f} EUR/kg on a linear fit); per 100 kg the optimal battery grows "
                f"{100 * np.polyfit(m, e, 1)[0]:.2f} kWh and the motor {100 * np.polyfit(m, p, 1)[0]:.2f} kW")
        bad = [r for r in sub if not r["success"]]
        if bad:
            text += (f"; from {bad[0]['x.payload_kg']:.0f} kg on no design within the bounds meets every requirement: even the "
                     f"largest battery ({v['e_bounds'][1]:g} kWh) reaches R_min = {v['range_min_km']:.0f} km only up to "
                     f"{v['range_limited_payload_kg']:.1f} kg of payload (solved for directly); the last feasible sweep point is "
                     f"{ok[-1]['x.payload_kg']:.0f} kg")
        out.append(f"- {text}.")
    return out


def capacity_table(v: dict) -> list[str]:
    md = ["| E_bat [kWh] | J* [EUR] (P_max, payload optimised) | P_max* [kW] | payload* [kg] | range [km] | meets R_min | "
          "least feasible P_max [kW] | perf/power need [kW] | C-rate cap [kW] | CAPEX+OPEX with it [EUR] |",
          "| " + " | ".join("---" for _ in range(10)) + " |"]
    for r in v["capacity"]["rows"]:
        md.append("| " + " | ".join([_f(r["battery_capacity_kwh"], 1), _f(r["penalty.objective_eur"], 0), _f(r["penalty.peak_power_kw"]),
                                     _f(r["penalty.payload_kg"], 1), _f(r["penalty.range_km"], 1), _f(r["motor.meets_range"]),
                                     _f(r["motor.peak_power_kw"]) or "none", _f(r["motor.required_kw"]), _f(r["motor.c_rate_cap_kw"], 1),
                                     _f(r["motor.cost_eur"], 0)]) + " |")
    return md


def capacity_trends(v: dict) -> list[str]:
    rows = v["capacity"]["rows"]
    e = np.array([r["battery_capacity_kwh"] for r in rows])
    j = np.array([r["penalty.objective_eur"] for r in rows])
    rng = np.array([r["penalty.range_km"] for r in rows])
    mot = np.array([r["motor.peak_power_kw"] for r in rows])
    i = int(np.argmin(j))
    r_min = v["range_min_km"]
    reach = float(np.interp(r_min, rng, e)) if rng[0] < r_min <= rng[-1] else float("nan")
    pen = v["results"]["penalty"]
    lines = [f"- J* is least at {e[i]:.1f} kWh among the sweep's capacities (the free optimum: {pen.x['battery_capacity_kwh']:.2f} kWh).",
             f"- The range reaches R_min = {r_min:.0f} km at about {reach:.1f} kWh (interpolated; the constrained optimum: "
             f"{v['results']['constrained'].x['battery_capacity_kwh']:.2f} kWh)." if math.isfinite(reach) else
             f"- The range stays {'below' if rng[-1] < r_min else 'above'} R_min = {r_min:.0f} km over the whole sweep.",
             f"- The cheapest feasible motor grows from {mot[0]:.1f} to {mot[-1]:.1f} kW ({10 * np.polyfit(e, mot, 1)[0]:.2f} kW per 10 kWh): "
             "the performance point's climb power scales with the battery's mass; the C-rate cap (C_max eta E_bat) is never the binding "
             "limit" + (" within the sweep." if all(r["motor.peak_power_kw"] < r["motor.c_rate_cap_kw"] for r in rows) else "... except where shown.")]
    return lines


def cost_table(v: dict) -> list[str]:
    rows = v["cost"]["rows"]
    md = ["| price | change | penalty: ΔE_bat | ΔP_max | Δpayload [kg] | ΔJ | same active set | same ranking | "
          "constrained: ΔE_bat | ΔP_max | ΔCAPEX+OPEX | same active set |", "| " + " | ".join("---" for _ in range(12)) + " |"]
    keys = list(dict.fromkeys((r["price"], r["factor"]) for r in rows))
    for price, f in keys:
        p = next(r for r in rows if r["formulation"] == "penalty" and r["price"] == price and r["factor"] == f)
        c = next(r for r in rows if r["formulation"] == "constrained" and r["price"] == price and r["factor"] == f)
        md.append("| " + " | ".join([price, f"{100 * f:+.0f} %", _pct(p["rel_shift.battery_capacity_kwh"]), _pct(p["rel_shift.peak_power_kw"]),
                                     f"{p['shift.payload_kg']:+.2f}", _pct(p["rel_shift_goal"]), _f(p["same_active_set"]), _f(p["same_ranking"]),
                                     _pct(c["rel_shift.battery_capacity_kwh"]), _pct(c["rel_shift.peak_power_kw"]), _pct(c["rel_shift_goal"]),
                                     _f(c["same_active_set"])]) + " |")
    return md


def shadow_table(vs: dict[str, dict]) -> list[str]:
    md = ["| vehicle | requirement | tightening parameter | active | multiplier [EUR/unit] | central FD [EUR/unit] | FD step | "
          "abs. difference | rel. difference | agree |", "| " + " | ".join("---" for _ in range(10)) + " |"]
    for v in vs.values():
        for r in v["shadow"]:
            unit = f"EUR per {r['unit']}" if r["unit"] != "-" else "EUR per unit SoC"
            md.append("| " + " | ".join([v["short"], r["requirement"], r["parameter"], _f(r["active"]),
                                         f"{r['multiplier_eur_per_unit']:.6g} ({unit})", f"{r['fd_eur_per_unit']:.6g}", f"{r['step']:g}",
                                         f"{r['abs_diff']:.2e}", _pct(r["rel_diff"], 4), _f(r["agree"])]) + " |")
    return md


# -- writing ----------------------------------------------------------------------------------------------
def _assumptions(stem: str, regen_enabled: bool = False) -> list[str]:
    """The problem file's lines marked ASSUMPTION, as key = value (read from the file)."""
    out = []
    section = ""
    for line in (PROBLEM_DIR / f"{stem}.toml").read_text().splitlines():
        s = re.match(r"\s*\[(\w+)\]", line)
        if s:
            section = s.group(1)
        kv = re.match(r"\s*(\w+)\s*=\s*([^#]+?)\s*#\s*ASSUMPTION:?\s*(.*)", line)
        if kv:
            unused = section == "regen" and not regen_enabled
            out.append(f"`{section}.{kv.group(1)} = {kv.group(2)}`" + (f" ({kv.group(3)})" if kv.group(3) else "") +
                       (" [unused: regen.enabled = false]" if unused else ""))
    return out


def _run_vehicles(out: Path, fast: bool, jobs: int, progress: bool) -> dict[str, dict]:
    if jobs <= 1:
        return {stem: vehicle_study(stem, str(out), fast, progress, _T0) for stem in VEHICLES}
    with ProcessPoolExecutor(max_workers=min(jobs, len(VEHICLES)), mp_context=get_context("spawn")) as pool:
        futures = {stem: pool.submit(vehicle_study, stem, str(out), fast, progress, _T0) for stem in VEHICLES}
        return {stem: f.result() for stem, f in futures.items()}


def reproduce(out_dir: str | Path = "results", fast: bool = False, jobs: int | None = None, progress: bool = True) -> list[Path]:
    """Run everything and write the reports; returns the paths written."""
    global _T0
    t0, _T0 = time.perf_counter(), time.time()
    out = Path(out_dir)
    jobs = jobs if jobs is not None else min(2, os.cpu_count() or 1)
    say(progress, f"{'fast' if fast else 'full'} run for {', '.join(VEHICLES)} into {out}/ ({jobs} process{'es' if jobs > 1 else ''})")
    vs = _run_vehicles(out, fast, jobs, progress)

    say(progress, "study figures and reports")
    fig_dir = out / "figures"
    written: list[tuple[Path, str]] = []
    study_figs = {
        "payload": figures.payload_sweep([r for v in vs.values() for r in v["payload"]["rows"]], fig_dir / "payload_sweep.png",
                                         {v["name"]: v["range_limited_payload_kg"] for v in vs.values()}),
        "capacity": figures.capacity_sweep([r for v in vs.values() for r in v["capacity"]["rows"]], fig_dir / "capacity_sweep.png",
                                           {v["name"]: v["range_min_km"] for v in vs.values()}),
        "cost": figures.cost_sensitivity([r for v in vs.values() for r in v["cost"]["rows"]], fig_dir / "cost_sensitivity.png"),
    }

    repro_rows = [r for v in vs.values() for r in reproduction_rows(v)]
    claim_rows = claims(vs)

    def csv(name, rows, what):
        written.append((write_rows(rows, out / name), what))

    csv("paper_reproduction.csv", repro_rows, "every number the paper reports beside evopt's, with the explanation")
    csv("paper_claims.csv", claim_rows, "the paper's qualitative claims, checked")
    csv("payload_sweep.csv", [_payload_csv_row(r) for v in vs.values() for r in v["payload"]["rows"]],
        "varying loads: one row per vehicle, formulation and payload")
    csv("capacity_sweep.csv", [r for v in vs.values() for r in v["capacity"]["rows"]], "varying capacities: one row per vehicle and E_bat")
    csv("cost_sensitivity.csv", [r for v in vs.values() for r in v["cost"]["rows"]], "the optimum under each price change")
    csv("shadow_prices.csv", [r for v in vs.values() for r in v["shadow"]], "multipliers against finite differences")
    csv("local_sensitivity.csv", [{"problem": v["name"], "around": "penalty optimum", **r} for v in vs.values() for r in v["sens"]] +
        [{"problem": v["name"], "around": "paper's point", **r} for v in vs.values() for r in v["sens_paper"]],
        "J for each variable varied ±20 % (Figs. 3, 6)")
    csv("warm_start_checks.csv", [c for v in vs.values() for c in v["payload"]["checks"] + v["capacity"]["checks"] + v["cost"]["checks"]],
        "warm-started sweep points against cold DIRECT -> IPOPT solves")

    comp_md = ["# Formulation comparison", "", "Written by `evopt reproduce` (the same sections as `evopt compare PROBLEM`).", ""]
    for v in vs.values():
        comp_md += v["comparison_md"]
        written.append((write_text(out / f"comparison_{v['stem']}.md", "# Formulation comparison\n\n" + "\n".join(v["comparison_md"]) + "\n"),
                        f"the formulation comparison, {v['short']} only"))
        written.append((write_rows(v["comparison_rows"], out / f"comparison_{v['stem']}.csv"), f"its rows, {v['short']} only"))
    written.append((write_text(out / "comparison.md", "\n".join(comp_md) + "\n"), "formulations x solver strategies, both vehicles"))
    csv("comparison.csv", [{"problem": v["name"], **r} if "problem" not in r else r for v in vs.values() for r in v["comparison_rows"]],
        "the comparison's rows")

    say(progress, "extensions beyond the paper: regeneration, multi-cycle, Pareto fronts, light van")
    ext_md = extension_report(out, fast)
    written.append((write_text(out / "extensions.md", "\n".join(ext_md) + "\n"),
                    "extensions beyond the paper: regeneration, multi-cycle sizing, Pareto fronts, a light van"))
    written += [(p, "a table of extensions.md") for p in sorted(out.glob("ext_*.csv"))]

    wall = time.perf_counter() - t0
    md = _report(vs, repro_rows, claim_rows, study_figs, fast, wall)
    written.insert(0, (write_text(out / "paper_reproduction.md", "\n".join(md) + "\n"), "the report: the paper number by number, "
                                                                                           "its claims, the figures and the studies"))
    figs = [(out / f["path"], f["caption"] + f" ({v['short']})") for v in vs.values() for f in v["figures"]]
    figs += [(study_figs["payload"], "varying loads: optimal E_bat, P_max, J, range and Wh/km against payload"),
             (study_figs["capacity"], "varying capacities: J, range and the cheapest feasible motor against E_bat"),
             (study_figs["cost"], "cost sensitivity: the optimum's shift per price change")]
    figs += [(p, "extension beyond the paper, see extensions.md") for p in sorted(fig_dir.glob("ext_*.png"))]
    readme = _index(written, figs, out, fast, wall, vs)
    written.insert(0, (write_text(out / "README.md", "\n".join(readme) + "\n"), "this index"))
    say(progress, f"wrote {len(written) + len(figs)} files to {out}/ in {time.perf_counter() - t0:.1f} s")
    return [p for p, _ in written] + [p for p, _ in figs]


def _payload_csv_row(r: dict) -> dict:
    first = {"problem": r["problem"], "formulation": r["formulation"], "payload_kg": r["x.payload_kg"],
             "battery_capacity_kwh": r["x.battery_capacity_kwh"], "peak_power_kw": r["x.peak_power_kw"],
             "objective_eur": r["objective_eur"], "cost_eur": r["cost_eur"], "goal_eur": r["goal_eur"],
             "range_km": r["metrics.range_km"], "spec_wh_per_km": r["metrics.spec_wh_per_km"], "success": r["success"],
             "status": r["status"], "start": r["start"]}
    rest = {k: val for k, val in r.items() if k not in first and not k.startswith(("x.", "fixed.")) and k not in ("study", "variable")}
    return {**first, **rest}


def _index(written, figs, out: Path, fast: bool, wall: float, vs: dict) -> list[str]:
    md = ["# evopt reproduce: results", "",
          f"Generated by `evopt reproduce{' --fast' if fast else ''} --out {out}` in {wall:.1f} s "
          f"({'reduced grids and sweeps: a test run' if fast else 'the full study'}). Start with "
          "[paper_reproduction.md](paper_reproduction.md).", "",
          "| file | contents |", "| --- | --- |"]
    md += [f"| [{p.name}]({p.name}) | {what} |" for p, what in written]
    md += [f"| [figures/{Path(p).name}](figures/{Path(p).name}) | {what} |" for p, what in figs]
    md += ["", "Per vehicle: " + "; ".join(f"{v['short']} {v['wall_s']:.1f} s" for v in vs.values()) + " (in parallel where two cores allow)."]
    return md


def _report(vs: dict, repro_rows, claim_rows, study_figs, fast: bool, wall: float) -> list[str]:
    md = ["# The paper, reproduced and extended", "",
          "*Parametric Optimization of Battery Capacity and Electric Motor Power for Electric Vehicles under Varying Loads and "
          "Capacities* (Renault Zoe and Tesla Model 3 on WLTC class 3b), recomputed by `evopt reproduce`"
          f"{' --fast (reduced grids and sweeps)' if fast else ''}. Only the paper's printed values (bold) are typed in; every other "
          "number below comes from this run. Files: [README.md](README.md).", "",
          "Contents: [1 The paper's numbers](#1-the-papers-numbers) · [2 The paper's claims](#2-the-papers-claims) · "
          "[3 Figures](#3-the-papers-figures-recomputed) · [4 Varying loads](#4-varying-loads) · [5 Varying capacities](#5-varying-capacities) · "
          "[6 Cost sensitivity](#6-cost-sensitivity) · [7 Shadow prices](#7-shadow-prices) · [8 Formulations](#8-formulations-and-solvers) · "
          "[Assumptions](#assumptions)", ""]

    md += ["## 1 The paper's numbers", "",
           "Every number of the paper's Sections 3 and 4, with the section that prints it, beside evopt's value at the paper's "
           "reported point and at evopt's own optima. Δ is evopt at the paper's point relative to the paper.", ""]
    for v in vs.values():
        md += reproduction_markdown(v, [r for r in repro_rows if r["vehicle"] == v["short"]])

    md += ["## 2 The paper's claims", "", "| vehicle | section | claim | evopt | verdict | why |", "| --- | --- | --- | --- | --- | --- |"]
    md += ["| " + " | ".join([c["vehicle"], c["section"], _cell(c["claim"]), _cell(c["evopt"]), f"**{c['verdict']}**", _cell(c["why"])]) + " |"
           for c in claim_rows]
    md.append("")

    md += ["## 3 The paper's figures, recomputed", ""]
    for v in vs.values():
        md += [f"### {v['short']}", ""]
        for f in v["figures"]:
            md += [f"**{f['caption']}.**", "", f"![{f['caption']}]({f['path']})", ""]
        gm = v["grid_min"]
        pen = v["results"]["penalty"]
        md += [f"The contour grid's least J is {gm['objective_eur']:,.0f} EUR at E_bat {gm['battery_capacity_kwh']:.2f} kWh, P_max "
               f"{gm['peak_power_kw']:.2f} kW (grid spacing); the refined penalty optimum: {pen.objective_eur:,.0f} EUR at "
               f"{pen.x['battery_capacity_kwh']:.2f} kWh, {pen.x['peak_power_kw']:.2f} kW.", ""]

    md += ["## 4 Varying loads", "",
           "The payload fixed at each value (`variables.payload_kg` fixed, re-solved through its NLP parameter), battery and motor "
           "re-optimised; points after the first warm-started from the previous optimum (IPOPT alone) and checked against cold "
           "DIRECT -> IPOPT solves (warm_start_checks.csv). CSV: payload_sweep.csv.", "",
           f"![payload sweep](figures/{study_figs['payload'].name})", ""]
    for v in vs.values():
        md += [f"### {v['short']}", ""] + payload_trends(v) + [""] + payload_table(v) + [""]
    md += _checks_md(vs, "payload")

    md += ["## 5 Varying capacities", "",
           "The battery fixed at each capacity. J*: the penalty optimum over P_max and payload. The least feasible P_max: the "
           "constrained optimum with the range requirement released, i.e. the cheapest motor that meets the performance, cycle-power "
           "and C-rate requirements with that battery (the C-rate caps P_max at C_max eta_inv E_bat; where the performance power "
           "exceeds that cap no motor is feasible). CSV: capacity_sweep.csv.", "",
           f"![capacity sweep](figures/{study_figs['capacity'].name})", ""]
    for v in vs.values():
        md += [f"### {v['short']}", ""] + capacity_trends(v) + [""] + capacity_table(v) + [""]
    md += _checks_md(vs, "capacity")

    md += ["## 6 Cost sensitivity", "",
           f"Each price moved by {', '.join(f'{100 * f:+.0f} %' for f in studies.PRICE_FACTORS)}, the others at the problem's values; "
           "shifts relative to the base optimum of each formulation (warm-started re-solves). 'Same active set': the same binding "
           "requirements and variables at a bound; 'same ranking': the same local-sensitivity order of the variables. CSV: "
           "cost_sensitivity.csv.", "", f"![cost sensitivity](figures/{study_figs['cost'].name})", ""]
    for v in vs.values():
        ver = v["verdict"]
        w = ver["all"]["worst"]
        md += [f"### {v['short']}", "",
               f"- Base active sets: penalty `{v['cost']['base']['penalty']['active_set']}`, constrained "
               f"`{v['cost']['base']['constrained']['active_set']}`; penalty sensitivity ranking {v['cost']['base']['penalty']['ranking']}.",
               f"- Moderate changes (±{100 * ver['moderate_fraction']:.0f} %): largest shift of E_bat or P_max "
               f"{100 * ver['moderate']['max_rel_shift']:.2f} %; robust by the criteria below: **{_f(ver['moderate']['robust'])}**.",
               f"- All changes (up to ±30 %): largest shift {100 * ver['all']['max_rel_shift']:.2f} % ({w['formulation']}, {w['price']} "
               f"{100 * w['factor']:+.0f} %); robust: **{_f(ver['all']['robust'])}**.", ""] + cost_table(v) + [""]
    robust = all(v["verdict"]["moderate"]["robust"] for v in vs.values())
    md += [f"**Verdict on the paper's Section 5 claim** (\"the overall optimization trends are robust with respect to moderate "
           f"variations in cost assumptions\"): **{'supported' if robust else 'not supported'}**. Criteria (computed, for every "
           f"price change of at most ±{100 * studies.MODERATE:.0f} %, both vehicles and both formulations): the active set is "
           "unchanged, E_bat and P_max move by less than the price does (|elasticity| < 1), and the penalty optimum's "
           "local-sensitivity ranking is unchanged. The paper itself only infers this from local sensitivities; here every "
           "changed problem is re-solved.", ""]
    con_shift = max(abs(r[f"rel_shift.{n}"]) for v in vs.values() for r in v["cost"]["rows"] if r["formulation"] == "constrained"
                    for n in VARIABLE_NAMES)
    if con_shift < 1e-6:
        md += [f"The constrained optimum does not move at all (largest relative shift {con_shift:.1e}): its active set "
               f"({', '.join(sorted({v['cost']['base']['constrained']['active_set'] for v in vs.values()}))}) fixes all three "
               "variables whatever the prices; only the penalty optimum, which trades range shortfall against cost, responds.", ""]
    md += _checks_md(vs, "cost")

    md += ["## 7 Shadow prices", "",
           "The constrained optimum's multipliers (IPOPT's parametric sensitivities: EUR of CAPEX + OPEX per unit of tightening "
           "of each requirement: per km of range, per kW of performance, cycle-power or C-rate tightening, per unit of SoC) "
           "against central finite differences (C(p + h) - C(p - h)) / 2h of re-solved problems (warm-started). Active "
           f"requirements must agree within {100 * studies.SHADOW_REL_TOL:.0f} % (relative), inactive ones within "
           f"{studies.SHADOW_ABS_TOL:g} EUR per unit (absolute). CSV: shadow_prices.csv.", ""] + shadow_table(vs) + [""]
    for v in vs.values():
        e = v["envelope"]
        md.append(f"- {v['short']}, penalty formulation: dJ*/dR_min by finite differences {e['fd_eur_per_km']:.4f} EUR/km against "
                  f"the envelope theorem's 2 w (R_min - R*) = {e['envelope_eur_per_km']:.4f} EUR/km ({_pct(e['rel_diff'], 4)}); "
                  f"the range shortfall {e['shortfall_km']:.2f} km.")
    md.append("")

    md += ["## 8 Formulations and solvers", "",
           "Every formulation (penalty, constrained, slack) with every strategy (DIRECT, multistart IPOPT, DIRECT -> IPOPT, grid), "
           "DIRECT alone against its refinement, and the penalty-weight study: [comparison.md](comparison.md) (CSV: comparison.csv).", ""]
    for v in vs.values():
        pen, con, d = (v["results"][k] for k in ("penalty", "constrained", "direct"))
        for r in (pen, con):
            if not r.success:
                md.append(f"- **{v['short']}: the {r.formulation} optimum did not succeed ({r.status}: {r.message}); its numbers "
                          "above are the solver's last point.**")
        md.append(f"- {v['short']}: penalty optimum J = {pen.objective_eur:,.2f} EUR at E_bat {pen.x['battery_capacity_kwh']:.3f} kWh, "
                  f"P_max {pen.x['peak_power_kw']:.3f} kW, payload {pen.x['payload_kg']:.1f} kg (range {pen.metrics['range_km']:.1f} km); "
                  f"constrained optimum CAPEX + OPEX = {con.cost_eur:,.2f} EUR at {con.x['battery_capacity_kwh']:.3f} kWh, "
                  f"{con.x['peak_power_kw']:.3f} kW, {con.x['payload_kg']:.1f} kg; DIRECT alone ({d.evaluations} evaluations) "
                  f"J = {d.objective_eur:,.2f} EUR ({100 * (d.objective_eur / pen.objective_eur - 1):+.2f} %).")
    md.append("")

    md += ["## Assumptions", "", "Values the paper does not state, read from the problem files' `ASSUMPTION` lines "
           "(design.md section 1):", ""]
    for v in vs.values():
        md += [f"- {v['short']}: " + "; ".join(_assumptions(v["stem"], v["regen_enabled"]))]
    md += ["", f"Run time {wall:.1f} s."]
    return md


def _checks_md(vs: dict, study: str) -> list[str]:
    rows = [c for v in vs.values() for c in v[study]["checks"]]
    if not rows:
        return []
    agree = [c for c in rows if c["agree"]]
    both_fail = [c for c in rows if c["agree"] is None]
    worst = max((abs(c["rel_diff"]) for c in rows if c["agree"] is not None), default=float("nan"))
    text = (f"Warm starts against cold DIRECT -> IPOPT: {len(agree)} of {len(rows)} checked points agree within "
            f"{studies.CHECK_REL_TOL:g} (relative; largest difference {worst:.1e})")
    if both_fail:
        text += f"; at {len(both_fail)} point(s) neither meets the requirements (no feasible design within the bounds)"
    disagree = [c for c in rows if c["agree"] is False]
    if disagree:
        text += "; DISAGREEING: " + ", ".join(f"{c['problem']} {c['formulation']} ({c['rel_diff']:+.2e})" for c in disagree)
    return [text + ".", ""]


__all__ = ["FAST", "FULL", "PAPER", "Quote", "Settings", "reproduce", "vehicle_study"]
