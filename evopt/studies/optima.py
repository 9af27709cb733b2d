"""Re-solve studies: the optimum as one thing changes at a time.

- :func:`payload_sweep`: the optimum re-solved with the payload fixed at each value;
- :func:`capacity_sweep`: the optimum and the cheapest feasible motor with the battery fixed;
- :func:`cost_sensitivity`: the optimum's shift when each price moves, and
  :func:`robustness_verdict` over its rows;
- :func:`shadow_prices`: the constrained optimum's multipliers against central finite
  differences of re-solved problems; :func:`penalty_range_envelope` likewise for the penalty J.

Every re-solve goes through :func:`evopt.optimize.resolve.resolve`: one Sizer per problem variant
(each NLP built once, re-solved through its parameters), each point after the first
warm-started from the previous optimum with IPOPT alone (:func:`~evopt.optimize.resolve.warm_config`),
a cold DIRECT -> IPOPT solve where that fails; a few points are checked against cold solves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..inputs.schema import VARIABLE_NAMES
from ..inputs.solvers import load_solver
from ..model.parameters import param_values
from ..model.requirements import REQUIREMENTS, requirement_of, shadow_param
from ..names import CONSTRAINED, PENALTY
from ..optimize.formulations import FORMULATIONS
from ..optimize.resolve import resolve, warm_config
from ..optimize.result import SizingResult, result_row
from ..optimize.sizer import Sizer
from ..problem import Problem
from .local import LABELS, ranking_text
from .progress import QUIET, Progress

COLD = "direct_ipopt"
PRICES = ("battery_eur_per_kwh", "motor_eur_per_kw", "electricity_eur_per_kwh", "distance_km")
PRICE_FACTORS = (-0.30, -0.15, 0.15, 0.30)
MODERATE = 0.15  # a "moderate" price change (the paper's Section 5 claim), as a fraction
SHADOW_REL_TOL = 0.02  # active requirements: |multiplier / FD - 1| <= 2 %
SHADOW_ABS_TOL = 0.01  # inactive requirements: |multiplier - FD| <= 0.01 EUR per unit
CHECK_REL_TOL = 1e-6  # warm-started against cold optima (relative, on the objective)


@dataclass(frozen=True)
class StudyRows:
    """A re-solve study's CSV rows, its warm-against-cold checks and (cost sensitivity) the
    base optima's active sets and rankings."""

    rows: list
    checks: list
    base: list = field(default_factory=list)


def sizers(problem: Problem, sizer: Sizer | None = None) -> tuple[Sizer, Sizer]:
    """A cold ``direct_ipopt`` Sizer of ``problem`` (or ``sizer``) and its warm twin, sharing the NLPs."""
    cold = sizer or Sizer(problem, COLD)
    return cold, cold.with_config(warm_config(load_solver(COLD)))


def decision(problem: Problem, r: SizingResult) -> np.ndarray:
    """A result's decision vector in ``problem``'s order (its warm start)."""
    return np.array([r.x[n] for n in problem.decision_names])


def goal(r: SizingResult) -> float:
    """What the formulation minimises: J (penalty, slack) or CAPEX + OPEX (constrained)."""
    return FORMULATIONS[r.formulation].goal(r)


def _check_row(mine: dict, cold: SizingResult, **keys) -> dict:
    rel = (mine["goal_eur"] - goal(cold)) / abs(goal(cold))
    both_ok = bool(mine["success"] and cold.success)
    return {**keys, "warm_goal_eur": mine["goal_eur"], "cold_goal_eur": goal(cold), "rel_diff": rel,
            "warm_success": mine["success"], "cold_success": cold.success,
            "agree": bool(both_ok and abs(rel) <= CHECK_REL_TOL) if both_ok else None}


def _fixed_sweep(problem: Problem, variable: str, values: Sequence[float], formulations: Sequence[str],
                 checks: Sequence[float], study: str, progress: Progress, **param_changes: float) -> StudyRows:
    """Re-solve with ``variable`` fixed at each value (one NLP per formulation, warm-started)."""
    fixed = problem.with_overrides([f"variables.{variable}={float(values[0])}"])
    cold, warm = sizers(fixed)
    rows, check_rows = [], []
    for formulation in formulations:
        progress.say(f"{problem.spec.name}: {study} sweep, {formulation} formulation, {len(values)} points")
        x0 = None
        for value in values:
            r, start = resolve(cold, warm, formulation, x0, {variable: float(value), **param_changes})
            rows.append(result_row(r, problem=problem.spec.name, study=study, variable=variable,
                                   **{f"fixed.{variable}": float(value)}, start=start, goal_eur=goal(r)))
            x0 = decision(fixed, r)
        for value in checks:
            r = cold.solve(formulation, **{variable: float(value)}, **param_changes)
            mine = next(row for row in rows if row["formulation"] == formulation and row[f"fixed.{variable}"] == float(value))
            check_rows.append(_check_row(mine, r, problem=problem.spec.name, study=study, formulation=formulation,
                                         **{f"fixed.{variable}": float(value)}))
    return StudyRows(rows, check_rows)


def payload_sweep(problem: Problem, payloads: Sequence[float], formulations=(PENALTY, CONSTRAINED),
                  checks: Sequence[float] = (), progress: Progress = QUIET) -> StudyRows:
    """Battery and motor re-optimised with the payload fixed at each value (varying loads)."""
    return _fixed_sweep(problem, "payload_kg", payloads, formulations, checks, "payload", progress)


def capacity_sweep(problem: Problem, capacities: Sequence[float], checks: Sequence[float] = (),
                   progress: Progress = QUIET) -> StudyRows:
    """With the battery fixed at each capacity: the penalty optimum (J, range) and the cheapest
    feasible motor, i.e. the constrained optimum with the range requirement released
    (range_min_km = 0), so that P_max is the least one meeting the perf, power and C-rate
    requirements (C-rate caps P_max at C_max eta_inv E_bat: above it no motor is feasible)."""
    penalty = _fixed_sweep(problem, "battery_capacity_kwh", capacities, (PENALTY,), checks, "capacity", progress)
    motor = _fixed_sweep(problem, "battery_capacity_kwh", capacities, (CONSTRAINED,), checks, "capacity_motor", progress,
                         range_min_km=0.0)
    eta = problem.spec.powertrain.inverter_efficiency
    c_max = problem.spec.requirements.c_rate_max_per_h
    r_min = problem.spec.requirements.range_min_km
    rows = []
    for pen, mot in zip(penalty.rows, motor.rows):
        e = pen["fixed.battery_capacity_kwh"]
        need = max(mot["metrics.perf_power_kw"], mot["metrics.peak_power_kw"])
        rows.append({
            "problem": problem.spec.name, "battery_capacity_kwh": e,
            "penalty.objective_eur": pen["objective_eur"], "penalty.peak_power_kw": pen["x.peak_power_kw"],
            "penalty.payload_kg": pen["x.payload_kg"], "penalty.range_km": pen["metrics.range_km"],
            "penalty.spec_wh_per_km": pen["metrics.spec_wh_per_km"], "penalty.success": pen["success"],
            "motor.peak_power_kw": mot["x.peak_power_kw"] if mot["success"] else float("nan"),
            "motor.required_kw": need, "motor.c_rate_cap_kw": c_max * eta * e,
            "motor.payload_kg": mot["x.payload_kg"], "motor.cost_eur": mot["cost_eur"],
            "motor.range_km": mot["metrics.range_km"], "motor.meets_range": bool(mot["metrics.range_km"] >= r_min - 1e-6),
            "motor.success": mot["success"], "motor.status": mot["status"],
        })
    return StudyRows(rows, penalty.checks + motor.checks)


def active_set(problem: Problem, r: SizingResult) -> str:
    """The requirements met with no margin (or unmet) and the variables at a bound."""
    names = [n for n, c in r.constraints.items() if c.active]
    for n, (lo, hi) in zip(problem.decision_names, problem.bounds):
        tol = 1e-6 * max(1.0, abs(hi - lo))
        if r.x[n] <= lo + tol:
            names.append(f"{LABELS[n]}@lower")
        elif r.x[n] >= hi - tol:
            names.append(f"{LABELS[n]}@upper")
    return ",".join(names)


def _shift_row(p: Problem, b: SizingResult, r: SizingResult, base_active: str, base_rank: str, keys: dict) -> dict:
    row = dict(keys)
    for n in VARIABLE_NAMES:
        row[f"x.{n}"] = r.x[n]
        row[f"shift.{n}"] = r.x[n] - b.x[n]
        row[f"rel_shift.{n}"] = (r.x[n] - b.x[n]) / b.x[n]
        row[f"elasticity.{n}"] = row[f"rel_shift.{n}"] / keys["factor"]
    penalty = r.formulation == PENALTY
    row.update(goal_eur=goal(r), rel_shift_goal=goal(r) / goal(b) - 1, range_km=r.metrics["range_km"],
               active_set=active_set(p, r), same_active_set=active_set(p, r) == base_active,
               ranking=ranking_text(p, r.x) if penalty else "", success=r.success, status=r.status)
    row["same_ranking"] = row["ranking"] == base_rank if penalty else None
    return row


def cost_sensitivity(problem: Problem, base: dict[str, SizingResult], prices=PRICES, factors=PRICE_FACTORS,
                     checks: int = 0, sizer: Sizer | None = None, progress: Progress = QUIET) -> StudyRows:
    """The optimum (per formulation, ``base`` maps formulation -> result) re-solved with each
    price scaled by 1 + f; shifts relative to the base optimum, elasticities, the active set and
    the local-sensitivity ranking at each shifted penalty optimum. ``checks`` cold solves per
    formulation (at the largest factor of the first prices) verify the warm starts."""
    cold, warm = sizers(problem, sizer)
    prm0 = param_values(problem)
    rows, check_rows = [], []
    for formulation, b in base.items():
        progress.say(f"{problem.spec.name}: cost sensitivity, {formulation} formulation, "
                     f"{len(prices)} prices x {len(factors)} changes")
        base_active, base_rank = active_set(problem, b), ranking_text(problem, b.x)
        for price in prices:
            for f in factors:
                value = prm0[price] * (1 + f)
                r, _ = resolve(cold, warm, formulation, decision(problem, b), {price: value})
                keys = {"problem": problem.spec.name, "formulation": formulation, "price": price, "factor": f,
                        "base_value": prm0[price], "value": value}
                rows.append(_shift_row(problem, b, r, base_active, base_rank, keys))
        for price in prices[:checks]:
            f = factors[-1]
            r = cold.solve(formulation, **{price: prm0[price] * (1 + f)})
            mine = next(x for x in rows if x["formulation"] == formulation and x["price"] == price and x["factor"] == f)
            rel = (mine["goal_eur"] - goal(r)) / abs(goal(r))
            check_rows.append({"problem": problem.spec.name, "study": "cost", "formulation": formulation, "price": price,
                               "factor": f, "warm_goal_eur": mine["goal_eur"], "cold_goal_eur": goal(r), "rel_diff": rel,
                               "agree": bool(abs(rel) <= CHECK_REL_TOL)})
    base_rows = [{"problem": problem.spec.name, "formulation": f, "active_set": active_set(problem, b),
                  "ranking": ranking_text(problem, b.x) if f == PENALTY else ""} for f, b in base.items()]
    return StudyRows(rows, check_rows, base_rows)


def robustness_verdict(rows: list[dict], moderate: float = MODERATE) -> dict:
    """Does the optimum keep its character under price changes of at most ``moderate``?

    Criteria, for every price change |f| <= moderate and each formulation: (a) the same active
    set (the binding requirements and the variables at a bound), (b) E_bat and P_max move by
    less than the price does (|elasticity| < 1), (c) for the penalty formulation, the same
    local-sensitivity ranking of the variables. Also reported for all changes.
    """
    def shift(r):
        return max(abs(r["rel_shift.battery_capacity_kwh"]), abs(r["rel_shift.peak_power_kw"]))

    def check(sub):
        a = all(r["same_active_set"] for r in sub)
        b = all(abs(r[f"elasticity.{n}"]) < 1 for r in sub for n in ("battery_capacity_kwh", "peak_power_kw"))
        c = all(r["same_ranking"] for r in sub if r["same_ranking"] is not None)
        worst = max(sub, key=shift)
        return {"same_active_set": a, "inelastic": b, "same_ranking": c, "robust": a and b and c,
                "max_rel_shift": shift(worst), "worst": {k: worst[k] for k in ("formulation", "price", "factor")}}
    moderate_rows = [r for r in rows if abs(r["factor"]) <= moderate + 1e-12]
    return {"moderate": check(moderate_rows), "all": check(rows), "moderate_fraction": moderate}


def shadow_prices(problem: Problem, base: SizingResult, sizer: Sizer | None = None,
                  progress: Progress = QUIET) -> list[dict]:
    """Each requirement's multiplier (EUR per unit of tightening) against the central finite
    difference (C(p + h) - C(p - h)) / 2h of re-solved constrained optima (warm-started); the
    parameter and the step h of each requirement come from ``model.requirements.REQUIREMENTS``
    (a scenario's requirement: its own parameter, ``scenarios.NAME.requirements.range_min_km``)."""
    names = [n for n in base.constraints if n.rpartition(".")[2] in REQUIREMENTS]  # the requirements the problem sets
    progress.say(f"{problem.spec.name}: shadow prices, {2 * len(names)} re-solves")
    cold, warm = sizers(problem, sizer)
    prm0 = param_values(problem)
    x0 = decision(problem, base)
    rows = []
    for name in names:
        param, h = shadow_param(name), requirement_of(name).fd_step
        plus, _ = resolve(cold, warm, CONSTRAINED, x0, {param: prm0[param] + h})
        minus, _ = resolve(cold, warm, CONSTRAINED, x0, {param: prm0[param] - h})
        fd = (plus.cost_eur - minus.cost_eur) / (2 * h)
        c = base.constraints[name]
        mult = c.multiplier if c.multiplier is not None else float("nan")
        rel = mult / fd - 1 if c.active and fd != 0 else float("nan")
        agree = abs(rel) <= SHADOW_REL_TOL if c.active else abs(mult - fd) <= SHADOW_ABS_TOL
        rows.append({"problem": problem.spec.name, "requirement": name, "parameter": param, "unit": c.unit,
                     "step": h, "active": c.active, "margin": c.margin, "multiplier_eur_per_unit": mult,
                     "fd_eur_per_unit": fd, "abs_diff": mult - fd, "rel_diff": rel, "agree": bool(agree),
                     "success": bool(plus.success and minus.success)})
    return rows


def penalty_range_envelope(problem: Problem, base: SizingResult, h: float = 1.0, sizer: Sizer | None = None) -> dict:
    """The penalty optimum's dJ*/dR_min by finite differences against the envelope theorem's
    2 w (R_min - R*)_+ (the only place R_min enters J)."""
    cold, warm = sizers(problem, sizer)
    prm0 = param_values(problem)
    x0 = decision(problem, base)
    plus, _ = resolve(cold, warm, PENALTY, x0, {"range_min_km": prm0["range_min_km"] + h})
    minus, _ = resolve(cold, warm, PENALTY, x0, {"range_min_km": prm0["range_min_km"] - h})
    fd = (plus.objective_eur - minus.objective_eur) / (2 * h)
    shortfall = max(prm0["range_min_km"] - base.metrics["range_km"], 0.0)
    analytic = 2 * prm0["range_eur_per_km2"] * shortfall
    return {"fd_eur_per_km": fd, "envelope_eur_per_km": analytic, "rel_diff": fd / analytic - 1 if analytic else float("nan"),
            "shortfall_km": shortfall}
