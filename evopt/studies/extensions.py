"""Extensions beyond the paper: regenerative braking, several drive cycles, Pareto fronts of
cost against range and payload, and a light commercial van.

:func:`extension_tables` runs every study and returns its tables (CSV rows by file name); the
report layer draws and describes them. It is separate from the paper's study: nothing here
changes a reproduced number.

Conventions of the studies (each stated again in the section it belongs to):

- the problems are the shipped ones (problems/*.toml), changed only through
  ``Problem.with_overrides``, so that every variant is validated like a problem file;
- every optimum is a ``direct_ipopt`` solve (DIRECT seeds IPOPT), except along a front, where
  one NLP per front is built once and re-solved through its parameters (``range_min_km`` or
  ``payload_kg``), each point warm-started from the previous optimum with IPOPT alone, or solved
  cold where that fails (:func:`evopt.optimize.resolve.resolve`); a few points of every front are checked against cold ``direct_ipopt`` solves
  and, unless ``fast``, against the brute-force ``grid`` strategy (objective within
  :data:`CHECK_REL`);
- fronts use the constrained formulation (CAPEX + OPEX with every requirement met), so their
  cost is a cost, not a penalised objective; the battery bounds are widened to
  :data:`FRONT_BATTERY_BOUNDS_KWH` so that the paper's 50-150 kWh box does not cut the fronts
  (its edges are drawn on the figures).
"""

from __future__ import annotations

import numpy as np

from ..inputs.schema import VARIABLE_NAMES
from ..inputs.shipped import PROBLEM_DIR
from ..model.mix import cycle_key
from ..model.simulator import Simulator
from ..names import CONSTRAINED, PENALTY
from ..optimize.resolve import WARM_NAME, resolve
from ..optimize.result import SizingResult, result_row
from ..optimize.sizer import Sizer
from ..problem import Problem, load_problem
from .optima import COLD, decision, sizers
from .paper import PAPER_POINTS
from .progress import QUIET, Progress

CARS = {"zoe": "renault_zoe", "tesla": "tesla_model3"}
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
            point = PAPER_POINTS[stem]  # the paper's reported optima, where the regen comparison is also shown
            sim = Simulator(problem).simulate(*(point[n] for n in VARIABLE_NAMES))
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
        for formulation in (PENALTY, CONSTRAINED):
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
        for formulation in (CONSTRAINED, PENALTY):
            for variant, problem in variants.items():
                r = sizers[variant].solve(formulation)
                m = sim.metrics(*(r.x[n] for n in VARIABLE_NAMES))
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
           "solver": WARM_NAME, "goal_eur": _goal(warm), "cold_goal_eur": _goal(cold),
           "rel_to_cold": (_goal(warm) - _goal(cold)) / abs(_goal(cold))}
    if grid:
        g = cold_sizer.with_config("grid").solve(formulation, **changes)
        row.update(grid_goal_eur=_goal(g), rel_to_grid=(_goal(warm) - _goal(g)) / abs(_goal(g)))
    return row


def front(problem: Problem, param: str, values, formulation: str = CONSTRAINED, check_every: int = 0,
          grid: bool = True, study: str = "", car: str = "", sizer: Sizer | None = None) -> tuple[list[dict], list[dict]]:
    """Re-solve one NLP along ``param`` (a name of ``model.parameters.param_names()``), warm-started.

    The first point is a cold ``direct_ipopt`` solve; the rest start from the previous optimum
    with IPOPT alone, all through one NLP (:func:`evopt.optimize.resolve.resolve`). Every
    ``check_every``-th point (and the last; none for 0) is checked against a cold solve and, with
    ``grid``, the grid strategy. ``sizer``: a ``direct_ipopt`` Sizer of ``problem`` to reuse.
    """
    cold, warm = sizers(problem, sizer)
    rows, checks, x0 = [], [], None
    values = [float(v) for v in values]
    for i, value in enumerate(values):
        r, _ = resolve(cold, warm, formulation, x0, {param: value})
        if r.success:
            x0 = decision(problem, r)
        rows.append(_row(r, car=car, **{param: value}))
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
    for formulation in (CONSTRAINED, PENALTY):
        # grid is for the constrained points: the penalty J's narrow performance valley (P_max
        # tracking P_perf(mass)) can trap its zoomed axis grid a little above the optimum
        r, c = front(fixed, "payload_kg", payloads, formulation=formulation, check_every=100 if fast else 4,
                     grid=not fast and formulation == CONSTRAINED, study="van_payload", car="van", sizer=cold)
        for row in r:
            row["formulation"] = formulation
            row["motor_set_by"] = "performance point" if row["constraints.perf.margin"] <= row["constraints.power.margin"] else "cycle peak"
        rows += r
        checks += c
    return rows, checks


def extension_facts() -> list[dict]:
    """The problem values the extensions' report quotes (key, value rows)."""
    van = _problem("light_van").spec
    rows = [{"key": f"range_min_km.{car}", "value": _problem(stem).spec.requirements.range_min_km} for car, stem in CARS.items()]
    rows.append({"key": "range_min_km.van", "value": van.requirements.range_min_km})
    rows.append({"key": "van.battery_kg_per_kwh", "value": van.vehicle.battery_mass_kg / van.vehicle.battery_capacity_kwh})
    rows += [{"key": "check_rel", "value": CHECK_REL},
             {"key": "front_battery_lower_kwh", "value": FRONT_BATTERY_BOUNDS_KWH[0]},
             {"key": "front_battery_upper_kwh", "value": FRONT_BATTERY_BOUNDS_KWH[1]},
             {"key": "paper_battery_lower_kwh", "value": PAPER_BATTERY_BOUNDS_KWH[0]},
             {"key": "paper_battery_upper_kwh", "value": PAPER_BATTERY_BOUNDS_KWH[1]}]
    return rows


def extension_tables(fast: bool = False, progress: Progress = QUIET) -> dict[str, list[dict]]:
    """Run every study; its tables by file name. ``fast``: coarser fronts and no grid checks."""
    progress.say("extensions beyond the paper: regeneration, multi-cycle, Pareto fronts, light van")
    at_paper, regen = regen_study()
    multi, multi_checks = multicycle_study(fast)
    range_rows, payload_rows, pareto_checks = pareto_study(fast)
    van_rows, van_checks = van_study(fast)
    return {"ext_regen_at_paper.csv": at_paper, "ext_regen_optima.csv": regen, "ext_multicycle.csv": multi,
            "ext_pareto_range.csv": range_rows, "ext_pareto_payload.csv": payload_rows,
            "ext_van_payload.csv": van_rows, "ext_checks.csv": multi_checks + pareto_checks + van_checks,
            "ext_facts.csv": extension_facts()}
