"""Formulations against solver strategies, and the penalty-weight study: the rows of
``comparison_<problem>.csv`` (the report renders them)."""

from __future__ import annotations

from ..inputs.solvers import STRATEGIES
from ..names import CONSTRAINED, PENALTY, SLACK
from ..optimize.formulations import applicable
from ..optimize.result import SizingResult, result_row
from ..optimize.sizer import Sizer
from ..problem import Problem
from .progress import QUIET, Progress

RANGE_WEIGHTS_EUR_PER_KM2 = (0.01, 0.1, 1.0, 10.0, 100.0, 1000.0)


def compare(problem: Problem, strategies=STRATEGIES, formulations=None) -> list[SizingResult]:
    """Every formulation (that applies to ``problem``) with every strategy (each NLP built once
    per strategy)."""
    formulations = formulations or applicable(problem)
    results = []
    for strategy in strategies:
        sizer = Sizer(problem, strategy)
        results += [sizer.solve(f) for f in formulations]
    return results


def penalty_weight_study(problem: Problem, constrained: SizingResult, weights=RANGE_WEIGHTS_EUR_PER_KM2,
                         solver: str = "direct_ipopt") -> list[dict]:
    """The penalty optimum (slack-reformulated where slack applies) for each range weight against
    ``constrained``, the constrained optimum of the same problem."""
    sizer = Sizer(problem, solver)
    formulation = SLACK if SLACK in applicable(problem) else PENALTY
    rows = []
    for w in weights:
        r = sizer.solve(formulation, range_eur_per_km2=w)
        shortfall = max(problem.spec.requirements.range_min_km - r.metrics["range_km"], 0.0)
        rows.append({
            "problem": problem.spec.name, "study": "penalty_weight",
            "range_weight_eur_per_km2": w, "x.battery_capacity_kwh": r.x["battery_capacity_kwh"],
            "x.peak_power_kw": r.x["peak_power_kw"], "x.payload_kg": r.x["payload_kg"],
            "range_km": r.metrics["range_km"], "range_shortfall_km": shortfall, "cost_eur": r.cost_eur,
            "penalty_eur": r.penalty_eur, "cost_below_constrained_eur": constrained.cost_eur - r.cost_eur,
            # at the penalty optimum the marginal penalty 2 w shortfall equals the marginal cost of range
            "marginal_penalty_eur_per_km": 2 * w * shortfall, "success": r.success,
        })
    return rows


def comparison_rows(problem: Problem, progress: Progress = QUIET) -> list[dict]:
    """One result row per (strategy, formulation), then the penalty-weight rows (``study`` =
    ``penalty_weight``), measured against the DIRECT -> IPOPT constrained optimum."""
    progress.say(f"{problem.spec.name}: {len(STRATEGIES)} strategies x {len(applicable(problem))} formulations")
    results = compare(problem)
    constrained = next(r for r in results if r.solver == "direct_ipopt" and r.formulation == CONSTRAINED)
    progress.say(f"{problem.spec.name}: penalty-weight study")
    return [result_row(r) for r in results] + penalty_weight_study(problem, constrained)
