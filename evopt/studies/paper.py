"""The paper's study of one shipped vehicle: every computation behind ``paper_reproduction.md``.

:func:`vehicle_study` solves the penalty and constrained optima (and DIRECT alone), evaluates the
paper's reported point, runs the local studies (sensitivity, contours, profiles), the re-solve
studies (varying loads and capacities, cost sensitivity, shadow prices) and the formulation
comparison, and returns them as one :class:`VehicleStudy`: rows and scalar facts, nothing drawn
or formatted. ``evopt reproduce`` writes them to ``results/`` and the report reads them back.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..inputs.schema import VARIABLE_NAMES
from ..inputs.shipped import PROBLEM_DIR
from ..model.parameters import param_values
from ..model.simulator import Simulator
from ..optimize.result import result_row
from ..optimize.sizer import Sizer
from ..problem import Problem, load_problem
from ..rows import flatten
from . import local, optima
from .compare import comparison_rows
from .progress import QUIET, Progress

VEHICLES = ("renault_zoe", "tesla_model3")
# the paper's reported optima (Sections 3.1 and 3.2): the designs evaluated at "the paper's point"
PAPER_POINTS = {
    "renault_zoe": {"battery_capacity_kwh": 52.0, "peak_power_kw": 110.0, "payload_kg": 114.0},
    "tesla_model3": {"battery_capacity_kwh": 131.9, "peak_power_kw": 128.0, "payload_kg": 120.939},
}
TRACE_DESIGNS = ("penalty", "constrained", "paper_point")  # the designs whose cycle traces are drawn
TRACE_KEYS = ("time_s", "speed_ms", "p_out_w", "soc", "distance_km")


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


@dataclass(frozen=True)
class VehicleStudy:
    """Everything computed for one vehicle (picklable: it comes back from a worker process).

    ``facts`` are named scalars (dotted keys); every other field is a list of CSV rows. ``grids``,
    ``profiles`` and ``traces`` only feed figures."""

    stem: str
    name: str
    facts: dict = field(default_factory=dict)
    optima: list = field(default_factory=list)  # result rows, column role: penalty, constrained, direct
    sensitivity: list = field(default_factory=list)
    lines: list = field(default_factory=list)  # J's parts along payload and E_bat at the paper's point
    payload: list = field(default_factory=list)
    capacity: list = field(default_factory=list)
    cost: list = field(default_factory=list)
    shadow: list = field(default_factory=list)
    checks: list = field(default_factory=list)  # warm-started points against cold solves
    comparison: list = field(default_factory=list)
    grids: list = field(default_factory=list)
    profiles: list = field(default_factory=list)
    traces: list = field(default_factory=list)
    wall_s: float = 0.0


def _flat(prefix: str, tree) -> dict:
    """A nested dict of scalars -> ``{'prefix.a.b': value}`` (numpy scalars as Python numbers)."""
    return {k: v.item() if isinstance(v, np.generic) else v for k, v in flatten(tree, prefix).items()}


def _problem_facts(problem: Problem, stem: str) -> dict:
    s, c = problem.spec, problem.cycle
    return {
        "stem": stem, "name": s.name, "short": s.name.split(",")[0],
        "max_speed_kmh": c.max_speed_kmh, "distance_km": c.distance_km, "cycle.name": c.name,
        "cycle.duration_s": c.duration_s, "range_min_km": s.requirements.range_min_km,
        "soc_initial": s.battery.soc_initial, "soc_min": s.requirements.soc_min, "regen_enabled": s.regen.enabled,
        "perf_grade": s.requirements.perf_grade, "perf_speed_kmh": s.requirements.perf_speed_kmh,
        "payload_lower_kg": s.variables.payload_kg[0], "e_upper_kwh": s.variables.battery_capacity_kwh[1],
        "c_rate_kw_per_kwh": s.requirements.c_rate_max_per_h * s.powertrain.inverter_efficiency,
        **_flat("prm", param_values(problem)),
        "check_rel_tol": optima.CHECK_REL_TOL, "shadow_rel_tol": optima.SHADOW_REL_TOL,
        "shadow_abs_tol": optima.SHADOW_ABS_TOL, "moderate": optima.MODERATE,
        **{f"price_factors.{i}": f for i, f in enumerate(optima.PRICE_FACTORS)},
    }


def _optima(problem: Problem, sizer: Sizer, point: dict, progress: Progress) -> tuple[dict, dict]:
    """The three optima and every fact at the paper's point and at the optima."""
    progress.say(f"{problem.spec.name.split(',')[0]}: penalty and constrained optima (DIRECT -> IPOPT), "
                 "DIRECT alone, the paper's point")
    results = {"penalty": sizer.solve("penalty"), "constrained": sizer.solve("constrained")}
    results["direct"] = sizer.with_config("direct").solve("penalty")
    at_paper = local.evaluate_point(problem, point)
    designs = {"paper_point": point, **{k: results[k].x for k in ("penalty", "constrained", "direct")}}
    sim = Simulator(problem)
    sims = {k: sim.simulate(*(float(x[n]) for n in VARIABLE_NAMES)) for k, x in designs.items()}
    facts = {
        **_flat("point", point), **_flat("at_paper", {k: v for k, v in at_paper.items() if k != "x"}),
        **_flat("grad_paper", local.reduced_gradient(problem, point)),
        **_flat("grad_opt", local.reduced_gradient(problem, results["penalty"].x)),
        "grade_star": local.perf_grade_for(problem, at_paper["metrics"]["mass_kg"], point["peak_power_kw"]),
        **_flat("designs", designs), **_flat("metrics", {k: s.metrics for k, s in sims.items()}),
        "range_limited_payload_kg": local.range_limited_payload(problem),
    }
    return results, {"facts": facts, "sims": sims}


def _traces(sims: dict) -> list[dict]:
    rows = []
    for design in TRACE_DESIGNS:
        tr = sims[design].traces
        rows += [{"design": design, **{k: float(tr[k][i]) for k in TRACE_KEYS}} for i in range(tr["time_s"].size)]
    return rows


def _exact_studies(problem: Problem, results: dict, point: dict, settings: Settings, progress: Progress) -> dict:
    """Local sensitivity, J contours and profiles: the exact model, no solver."""
    n = settings.grid_points
    progress.say(f"{problem.spec.name.split(',')[0]}: local sensitivity, J contours ({n}x{n}), J(E_bat) profiles")
    pen, con = results["penalty"].x, results["constrained"].x
    sens = [{"problem": problem.spec.name, "around": "penalty optimum", **r}
            for r in local.local_sensitivity(problem, pen, n=settings.sensitivity_points)]
    sens += [{"problem": problem.spec.name, "around": "paper's point", **r}
             for r in local.local_sensitivity(problem, point, n=settings.sensitivity_points)]
    grid = local.objective_grid(problem, pen["payload_kg"], n, n)
    p_lo = problem.spec.variables.peak_power_kw[0]
    p_top = max(float(np.max(grid["perf_power_kw"])), con["peak_power_kw"]) * 1.15
    zoom = local.objective_grid(problem, pen["payload_kg"], n, n, p_range=(p_lo, p_top))
    g = np.unravel_index(np.argmin(grid["objective_eur"]), grid["objective_eur"].shape)
    designs = {"paper_point": point, "penalty": pen, "constrained": con, "direct": results["direct"].x}
    profiles = {k: local.objective_profile(problem, x, n=settings.profile_points) for k, x in designs.items()}
    lines = [{"line": "payload", **r} for r in local.objective_profile(problem, point, "payload_kg", np.linspace(0, 600, 61))]
    lines += [{"line": "battery", **r}
              for r in local.objective_profile(problem, point, "battery_capacity_kwh", np.linspace(50, 150, 101))]
    facts = {"grid.payload_kg": float(pen["payload_kg"]), "zoom.p_lo": float(p_lo), "zoom.p_top": p_top,
             "grid_min.battery_capacity_kwh": float(grid["e_kwh"][g[1]]), "grid_min.peak_power_kw": float(grid["p_kw"][g[0]]),
             "grid_min.objective_eur": float(grid["objective_eur"][g]),
             **{f"profile_min.{k}": local.profile_minimum(rows) for k, rows in profiles.items()}}
    return {"facts": facts, "sensitivity": sens, "lines": lines, "grids": [grid, zoom],
            "profiles": [{"design": k, **r} for k, rows in profiles.items() for r in rows]}


def _resolve_studies(problem: Problem, sizer: Sizer, results: dict, settings: Settings, progress: Progress) -> dict:
    """Varying loads and capacities, cost sensitivity, shadow prices and the penalty envelope."""
    pen, con = results["penalty"], results["constrained"]
    payload = optima.payload_sweep(problem, np.linspace(0.0, 600.0, settings.payload_points),
                                   checks=settings.payload_checks, progress=progress)
    capacity = optima.capacity_sweep(problem, np.linspace(50.0, 150.0, settings.capacity_points),
                                     checks=settings.capacity_checks, progress=progress)
    cost = optima.cost_sensitivity(problem, {"penalty": pen, "constrained": con}, checks=settings.cost_checks,
                                   sizer=sizer, progress=progress)
    shadow = optima.shadow_prices(problem, con, sizer=sizer, progress=progress)
    facts = {**_flat("verdict", optima.robustness_verdict(cost.rows)),
             **_flat("envelope", optima.penalty_range_envelope(problem, pen, sizer=sizer)),
             **{f"cost_base.{b['formulation']}.{k}": b[k] for b in cost.base for k in ("active_set", "ranking")}}
    return {"facts": facts, "payload": payload.rows, "capacity": capacity.rows, "cost": cost.rows,
            "shadow": shadow, "checks": payload.checks + capacity.checks + cost.checks}


def vehicle_study(stem: str, settings: Settings = FULL, progress: Progress = QUIET) -> VehicleStudy:
    """All results of one shipped vehicle (module docstring)."""
    t0 = time.perf_counter()
    problem = load_problem(PROBLEM_DIR / f"{stem}.toml")
    short = problem.spec.name.split(",")[0]
    point = dict(PAPER_POINTS[stem])
    sizer = Sizer(problem, optima.COLD)
    results, at = _optima(problem, sizer, point, progress)
    exact = _exact_studies(problem, results, point, settings, progress)
    resolved = _resolve_studies(problem, sizer, results, settings, progress)
    progress.say(f"{short}: formulation comparison (4 strategies x 3 formulations, penalty-weight study)")
    comparison = comparison_rows(problem)
    progress.say(f"{short}: done in {time.perf_counter() - t0:.1f} s")
    return VehicleStudy(
        stem=stem, name=problem.spec.name, facts={**_problem_facts(problem, stem), **at["facts"], **exact["facts"],
                                                  **resolved["facts"]},
        optima=[result_row(r, problem=problem.spec.name, role=role) for role, r in results.items()],
        sensitivity=exact["sensitivity"], lines=[{"problem": problem.spec.name, **r} for r in exact["lines"]],
        payload=resolved["payload"], capacity=resolved["capacity"], cost=resolved["cost"], shadow=resolved["shadow"],
        checks=resolved["checks"], comparison=comparison, grids=exact["grids"], profiles=exact["profiles"],
        traces=_traces(at["sims"]), wall_s=time.perf_counter() - t0)
