"""Co-design studies: which parameters an optimum is most sensitive to, the cost of an
acceleration requirement, and the optimal gear ratio against the required range.

Each study returns plain rows (dicts); :func:`codesign_tables` gathers them for `evopt reproduce`, which writes them, their tables and
figures under a results folder (:mod:`evopt.report.figures_codesign` draws the figures).
"""

from __future__ import annotations

import numpy as np

from ..inputs.shipped import problem_file
from ..optimize.resolve import resolve, warm_config
from ..optimize.sensitivity import elasticities
from ..optimize.sizer import Sizer
from ..problem import load_problem

PAPER_CARS = {"zoe": "renault_zoe", "tesla": "tesla_model3"}
ACCEL_TIMES_S = tuple(np.round(np.arange(3.6, 7.01, 0.2), 2))
RANGES_KM = tuple(range(150, 451, 25))


def sensitivity_ranking(problem, formulation: str = "constrained", top: int = 5) -> list[dict]:
    """The ``top`` keys of the optimum's largest elasticity |dJ*/dp p / J*|, one row each."""
    r = Sizer(problem).solve(formulation, sensitivities=True)
    elastic = elasticities(r.sensitivities, problem, r.objective_eur)
    ranked = sorted(elastic, key=lambda k: -elastic[k])[:top]
    return [{"rank": i + 1, "key": k, "value": problem.number(k), "dj_dp_eur_per_unit": r.sensitivities[k],
             "elasticity": elastic[k],
             "objective_eur": r.objective_eur, "formulation": formulation} for i, k in enumerate(ranked)]


def _sweep(problem, key: str, values, formulation: str) -> list[dict]:
    """The optimum at each value of an NLP parameter, warm-started along the values."""
    cold = Sizer(problem)
    warm = cold.with_config(warm_config(cold.config))
    rows, x0 = [], None
    for value in values:
        r, start = resolve(cold, warm, formulation, x0, {key: float(value)})
        x0 = [r.x[n] for n in problem.decision_names] if r.success else None
        rows.append({key.split(".")[-1]: float(value), **{f"x.{k}": v for k, v in r.x.items()},
                     "objective_eur": r.objective_eur, "cost_eur": r.cost_eur, "success": r.success, "start": start,
                     **{f"multiplier.{n}": c.multiplier for n, c in r.constraints.items()},
                     **{f"metrics.{m}": r.metrics[m] for m in ("accel_time_s", "range_km") if m in r.metrics}})
    return rows


def accel_study(problem, times_s=ACCEL_TIMES_S, formulation: str = "constrained") -> list[dict]:
    """The least cost against the longest allowed 0-100 km/h time."""
    return _sweep(problem, "requirements.accel_time_s", times_s, formulation)


def gear_range_study(problem, ranges_km=RANGES_KM, formulation: str = "constrained") -> list[dict]:
    """The optimum's gear ratio (and the rest of x) against the required range."""
    return _sweep(problem, "requirements.range_min_km", ranges_km, formulation)


def codesign_tables() -> dict[str, list[dict]]:
    """The co-design results by file name under ``results/``: the sensitivity rankings of the paper
    cars, the acceleration study of the performance saloon, the gear ratio against the range."""
    ranking = [{"car": car, **row} for car, name in PAPER_CARS.items()
               for row in sensitivity_ranking(load_problem(problem_file(name)))]
    return {"codesign_sensitivity_top5.csv": ranking,
            "codesign_accel.csv": accel_study(load_problem(problem_file("performance_saloon"))),
            "codesign_gear_range.csv": gear_range_study(load_problem(problem_file("renault_zoe_codesign")))}
