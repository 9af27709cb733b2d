"""The ageing study: the optimal battery with and without capacity fade, against the distance
driven a day and against the climate, the cost of ignoring the fade, and the SoH over the years.

The problems are the paper's Renault Zoe (an NMC622 cell) and Tesla Model 3 (the LFP cell), each
given the usage of the shipped ``*_ageing`` problems (50 km a day, charged to 90 % (NMC) or 100 %
(LFP) each night, the pack 5 °C above ambient) and the end-of-life range requirement that holds
the new car's range requirement to the end of its life. At each point:

- *without ageing*: the paper's optimum (the fade plays no part in it);
- *with ageing*: the constrained optimum with the end-of-life range requirement;
- *the cost of ignoring ageing*: in the penalty formulation, where the end-of-life range
  shortfall is priced as the paper prices the range's (``penalties.range_eol_eur_per_km2`` =
  ``range_eur_per_km2``), J of the no-ageing penalty optimum evaluated with the fade, less J of
  the ageing-aware penalty optimum (>= 0: the latter minimises that J).

A point changes the model (km a day, the climate): each is its own problem, solved cold.
"""

from __future__ import annotations

import numpy as np

from ..inputs.shipped import problem_file
from ..model.ageing_terms import ageing_result, model_of
from ..model.parameters import param_values
from ..optimize.sizer import Sizer
from ..problem import load_problem
from .progress import QUIET, Progress

CARS = {"zoe": ("renault_zoe", "nmc622_gr_DENSO50Ah_2021", 0.9), "tesla": ("tesla_model3", "lfp_gr_250AhPrismatic_2019", 1.0)}
PARIS_C = [5.0, 5.6, 8.8, 11.6, 15.2, 18.3, 20.5, 20.3, 16.9, 13.0, 8.3, 5.5]  # the shipped *_ageing problems' climate
KM_PER_DAY = {False: (20.0, 35.0, 50.0, 100.0, 160.0), True: (120.0,)}  # by fast
MEAN_C = {False: (-5.0, 5.0, 15.0, 22.0, 30.0), True: (30.0,)}


def usage(car: str, km_per_day: float = 50.0, ambient_c=None) -> dict:
    """The [ageing] section and the end-of-life range requirement of ``car`` as problem changes."""
    name, cell, top = CARS[car]
    spec = load_problem(problem_file(name)).spec
    return {"ageing.cell_model": cell, "ageing.km_per_day": km_per_day, "ageing.charge_to_soc": top,
            "ageing.ambient_c": PARIS_C if ambient_c is None else ambient_c, "ageing.battery_offset_c": 5.0,
            "requirements.range_eol_min_km": spec.requirements.range_min_km,
            "penalties.range_eol_eur_per_km2": spec.penalties.range_eur_per_km2}


def _aged(sizer: Sizer, x: dict) -> dict:
    """A design's ageing results and exact penalty-formulation J on ``sizer``'s (ageing) problem."""
    names = sizer.problem.decision_names
    X = np.array([[x[n] for n in names]])
    prm = param_values(sizer.problem)
    j = float(sizer.exact(X, "penalty", prm)[0])
    ev = sizer.evaluator.evaluate(X, prm)
    a = ageing_result(sizer.problem, {"range_km": float(ev.metrics["range_km"][0])}, prm)
    return {"penalty_j_eur": j, **{k: a[k] for k in ("soh_at_life", "range_at_life_km", "life_years")}}


def point(car: str, plain: dict, changes: dict, **values) -> dict:
    """One point of a sweep: the optimum with ageing against the no-ageing one (``plain``)."""
    sizer = Sizer(load_problem(problem_file(CARS[car][0]), changes))
    con, pen = sizer.solve("constrained"), sizer.solve("penalty")
    ignored, aged = _aged(sizer, plain["penalty"].x), _aged(sizer, plain["constrained"].x)
    eol = con.constraints["range_eol"]
    return {"car": car, **values, "e_plain_kwh": plain["constrained"].x["battery_capacity_kwh"],
            "e_ageing_kwh": con.x["battery_capacity_kwh"], "cost_plain_eur": plain["constrained"].cost_eur,
            "cost_ageing_eur": con.cost_eur, "eol_multiplier_eur_per_km": eol.multiplier, "eol_active": eol.active,
            "life_years": con.ageing["life_years"], "soh_at_life_ageing": con.ageing["soh_at_life"],
            "soh_at_life_plain": aged["soh_at_life"], "eol_range_plain_km": aged["range_at_life_km"],
            "eol_range_min_km": eol.limit,
            "penalty_j_plain_aged_eur": ignored["penalty_j_eur"], "penalty_j_ageing_eur": pen.objective_eur,
            "cost_of_ignoring_eur": ignored["penalty_j_eur"] - pen.objective_eur,
            "success": bool(con.success and pen.success)}


def soh_curves(car: str, plain: dict) -> list[dict]:
    """The SoH every quarter year of the no-ageing and the ageing optimum (base usage)."""
    problem = load_problem(problem_file(CARS[car][0]), usage(car))
    r = Sizer(problem).solve("constrained")
    model, rows = model_of(problem), []
    for label, result in (("without ageing", plain["constrained"]), ("with ageing", r)):
        s = model.summary(_range(problem, result.x))
        rows += [{"car": car, "optimum": label, "e_kwh": result.x["battery_capacity_kwh"], "years": y, "soh": q,
                  "life_years": s["life_years"], "eol_soh": s["eol_soh"]} for y, q in zip(s["years"], s["soh"])]
    return rows


def _range(problem, x: dict) -> float:
    X = np.array([[x[n] for n in problem.decision_names]])
    return float(problem.evaluator.evaluate(X, param_values(problem)).metrics["range_km"][0])


def ageing_tables(fast: bool = False, progress: Progress = QUIET) -> dict[str, list[dict]]:
    """The study's rows by file name under ``results/``: the Zoe against km a day and against
    the climate (a constant mean ambient), both cars' SoH over the years."""
    progress.say(f"ageing: the Zoe against km a day ({len(KM_PER_DAY[fast])}) and climate ({len(MEAN_C[fast])}), SoH curves")
    plain = {car: {f: Sizer(load_problem(problem_file(name))).solve(f) for f in ("constrained", "penalty")}
             for car, (name, _, _) in CARS.items()}
    km = [point("zoe", plain["zoe"], usage("zoe", k), km_per_day=k) for k in KM_PER_DAY[fast]]
    climate = [point("zoe", plain["zoe"], usage("zoe", ambient_c=t), mean_c=t) for t in MEAN_C[fast]]
    curves = [row for car in CARS for row in soh_curves(car, plain[car])]
    return {"ageing_km_per_day.csv": km, "ageing_climate.csv": climate, "data/ageing_soh.csv": curves}
