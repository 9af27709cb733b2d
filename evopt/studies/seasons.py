"""Sizing for every season: the optimum against the winter temperature, and the price of the
winter range.

The shipped seasons problems (:data:`SEASON_PROBLEMS`) weigh three scenarios (mild 22 °C, winter,
summer 35 °C) and hold a range requirement in winter of their own. :func:`winter_study` moves the
winter scenario's ambient (``scenarios.winter.ambient.temperature_c``) from 22 °C down to -20 °C
and re-solves the constrained optimum at each temperature: a new problem each time (the ambient
changes the thermal models), the first point a cold DIRECT -> IPOPT solve, each later one IPOPT
alone from the previous optimum, cold where that fails (:func:`evopt.optimize.resolve.resolve`).
Each row is the optimum's result row with, first, the winter temperature and the winter range's
shadow price (EUR per km of required winter range: the multiplier of its own constraint row).

The Model 3's HVAC also conditions its battery, whose heat comes from its own losses: with the
battery loop its NLP stays per step (minutes a solve, for each of three scenarios), so the study
drives it with the battery loop and the battery's thermal model left out (:data:`CABIN_ONLY`, its
cabin and heat pump kept) and says so in every row (``thermal``).
"""

from __future__ import annotations

from ..inputs.case import build
from ..inputs.shipped import PROBLEM_DIR
from ..inputs.validation import lists
from ..names import CONSTRAINED
from ..optimize.resolve import resolve
from ..optimize.result import SizingResult, result_row
from ..problem import Problem, load_problem
from .optima import sizers
from .progress import QUIET, Progress

SEASON_PROBLEMS = {"zoe": "renault_zoe_ze50_winter", "tesla": "tesla_model3_rwd_seasons"}
WINTER_KEY = "scenarios.winter.ambient.temperature_c"
WINTER_ROW = "scenarios.winter.range"  # the winter range's own constraint row
WINTER_TEMPERATURES_C = (22.0, 16.0, 10.0, 4.0, -2.0, -7.0, -13.0, -20.0)  # the chain runs from mild to cold
FAST_TEMPERATURES_C = (-7.0,)
FAST_CARS = ("zoe",)
CABIN_ONLY = {"tesla"}  # (module docstring) the battery loop left out for the solve time
THERMAL = {True: "cabin and HVAC (battery loop left out)", False: "as the file"}


def cabin_only(problem: Problem) -> Problem:
    """``problem`` without the HVAC's battery loop and the battery's thermal model (its cabin, its
    HVAC's cabin loop and its scenarios unchanged)."""
    data = lists(problem.spec.model_dump(mode="python"))
    data["battery_thermal"] = None
    data["hvac"] = {k: v for k, v in data["hvac"].items() if not k.startswith("battery_")}
    return build(type(problem), data, problem.source, problem.base_dir)


def season_problem(car: str) -> Problem:
    """The study's problem of ``car`` (a key of :data:`SEASON_PROBLEMS`)."""
    problem = load_problem(PROBLEM_DIR / f"{SEASON_PROBLEMS[car]}.toml")
    return cabin_only(problem) if car in CABIN_ONLY else problem


def winter_row(r: SizingResult, car: str, winter_c: float, start: str) -> dict:
    """One study row: the temperature and the winter range's price first, then the result row."""
    c = r.constraints.get(WINTER_ROW)
    return result_row(r, car=car, winter_c=winter_c, thermal=THERMAL[car in CABIN_ONLY],
                      winter_range_eur_per_km=c.multiplier if c is not None else None, start=start)


def winter_study(car: str, temperatures_c=WINTER_TEMPERATURES_C, problem: Problem | None = None) -> list[dict]:
    """The constrained optimum of ``car``'s seasons problem at each winter temperature, warm-started along them."""
    base = problem or season_problem(car)
    rows, x0 = [], None
    for t_c in temperatures_c:
        cold, warm = sizers(base.with_overrides({WINTER_KEY: float(t_c)}))
        r, start = resolve(cold, warm, CONSTRAINED, x0, {})
        if r.success:
            x0 = [r.x[n] for n in base.decision_names]
        rows.append(winter_row(r, car, float(t_c), start))
    return rows


def season_tables(fast: bool = False, progress: Progress = QUIET) -> dict[str, list[dict]]:
    """The study's rows by file name under ``results/`` (``fast``: the Zoe at -7 °C only)."""
    progress.say("seasons: the optimum against the winter temperature, and the winter range's price")
    cars = FAST_CARS if fast else tuple(SEASON_PROBLEMS)
    temps = FAST_TEMPERATURES_C if fast else WINTER_TEMPERATURES_C
    return {"seasons_winter.csv": [row for car in cars for row in winter_study(car, temps)]}
