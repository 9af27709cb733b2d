"""Formulations against solver strategies, and the penalty-weight study (issue 3)."""

from __future__ import annotations

import numpy as np

from ..inputs.solvers import STRATEGIES
from ..problem import Problem
from ..solve.formulations import FORMULATIONS
from ..solve.result import SizingResult
from ..solve.sizer import Sizer

RANGE_WEIGHTS_EUR_PER_KM2 = (0.01, 0.1, 1.0, 10.0, 100.0, 1000.0)


def compare(problem: Problem, strategies=STRATEGIES, formulations=FORMULATIONS) -> list[SizingResult]:
    """Every formulation with every strategy (each NLP built once per strategy)."""
    results = []
    for strategy in strategies:
        sizer = Sizer(problem, strategy)
        results += [sizer.solve(f) for f in formulations]
    return results


def penalty_weight_study(problem: Problem, weights=RANGE_WEIGHTS_EUR_PER_KM2, solver: str = "direct_ipopt") -> dict:
    """The penalty optimum for each range weight against the constrained optimum."""
    sizer = Sizer(problem, solver)
    constrained = sizer.solve("constrained")
    rows = []
    for w in weights:
        r = sizer.solve("slack", range_eur_per_km2=w)
        shortfall = max(problem.spec.requirements.range_min_km - r.metrics["range_km"], 0.0)
        rows.append({
            "range_weight_eur_per_km2": w, "x.battery_capacity_kwh": r.x["battery_capacity_kwh"],
            "x.peak_power_kw": r.x["peak_power_kw"], "x.payload_kg": r.x["payload_kg"],
            "range_km": r.metrics["range_km"], "range_shortfall_km": shortfall, "cost_eur": r.cost_eur,
            "penalty_eur": r.penalty_eur, "cost_below_constrained_eur": constrained.cost_eur - r.cost_eur,
            # at the penalty optimum the marginal penalty 2 w shortfall equals the marginal cost of range
            "marginal_penalty_eur_per_km": 2 * w * shortfall, "success": r.success,
        })
    return {"constrained": constrained, "rows": rows,
            "range_multiplier_eur_per_km": constrained.constraints["range"].multiplier}


def distance(a: SizingResult, b: SizingResult) -> dict:
    """How far result ``a`` lies from ``b``: per variable and in EUR of the exact objective."""
    out = {f"d.{k}": a.x[k] - b.x[k] for k in a.x}
    out["d.objective_eur"] = a.objective_eur - b.objective_eur
    out["d.objective_rel"] = (a.objective_eur - b.objective_eur) / abs(b.objective_eur)
    out["d.x_scaled_norm"] = float(np.linalg.norm([(a.x[k] - b.x[k]) / max(abs(b.x[k]), 1.0) for k in a.x]))
    return out
