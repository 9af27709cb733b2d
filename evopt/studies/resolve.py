"""Parameter studies over one problem, each returning plain result rows (issue 4).

- :func:`evaluate_point`: every reported quantity of one design (exact model);
- :func:`local_sensitivity`: J as each variable moves +-20 % around a point, the others fixed
  (the paper's Figs. 3 and 6), and :func:`sensitivity_ranking` over those rows;
- :func:`objective_grid`: J and range over (E_bat, P_max) at a fixed payload (Figs. 4 and 7);
- :func:`objective_profile`: J and its parts along one variable, the others fixed (Figs. 9, 11);
- :func:`payload_sweep`: the optimum re-solved with the payload fixed at each value;
- :func:`capacity_sweep`: the optimum and the cheapest feasible motor with the battery fixed;
- :func:`cost_sensitivity`: the optimum's shift when each price moves;
- :func:`shadow_prices`: the constrained optimum's multipliers against central finite
  differences of re-solved problems.

Every sweep uses one :class:`~evopt.strategies.Sizer` per problem variant, so each NLP is built
once and re-solved through its parameters; points after the first are warm-started from the
previous optimum with IPOPT alone (:data:`WARM`), and a few are checked against cold
DIRECT -> IPOPT solves. Report code reads these rows; it never re-runs solvers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..inputs.schema import VARIABLE_NAMES
from ..inputs.solvers import IpoptOptions, SolverConfig
from ..model.requirements import PARAM_NAMES, param_values
from ..problem import Problem
from ..solve.result import SizingResult, result_row
from ..solve.sizer import Sizer

# IPOPT alone from a given start, for warm-started re-solves: from a nearby optimum it needs no
# smoothing continuation, only the final width (1 W) that every shipped strategy ends with
WARM = SolverConfig(strategy="ipopt", name="ipopt_warm", ipopt=IpoptOptions(widths_w=(1.0,)))
COLD = "direct_ipopt"
PRICES = ("battery_eur_per_kwh", "motor_eur_per_kw", "electricity_eur_per_kwh", "distance_km")
PRICE_FACTORS = (-0.30, -0.15, 0.15, 0.30)
MODERATE = 0.15  # a "moderate" price change (the paper's Section 5 claim), as a fraction
# each requirement's tightening parameter (objective.PARAM_NAMES): its multiplier is the shadow price
SHADOW_PARAMS = {"range": "range_min_km", "power": "delta_power_kw", "perf": "delta_perf_kw",
                 "c_rate": "delta_c_rate_kw", "soc": "soc_min"}
# finite-difference steps for the shadow prices, in each requirement's parameter units
FD_STEPS = {"range": 1.0, "power": 1.0, "perf": 1.0, "c_rate": 1.0, "soc": 0.01}
SHADOW_REL_TOL = 0.02  # active requirements: |multiplier / FD - 1| <= 2 %
SHADOW_ABS_TOL = 0.01  # inactive requirements: |multiplier - FD| <= 0.01 EUR per unit
CHECK_REL_TOL = 1e-6  # warm-started against cold optima (relative, on the objective)
LABELS = {"battery_capacity_kwh": "E_bat", "peak_power_kw": "P_max", "payload_kg": "payload"}


def _say(progress: bool, text: str) -> None:
    if progress:
        from ..reproduce import say  # reproduce imports this module

        say(True, text)


def decision(problem: Problem, r: SizingResult) -> np.ndarray:
    """A result's decision vector in ``problem``'s order (its warm start)."""
    return np.array([r.x[n] for n in problem.decision_names])


def goal(r: SizingResult) -> float:
    """What the formulation minimises: J (penalty, slack) or CAPEX + OPEX (constrained)."""
    return r.cost_eur if r.formulation == "constrained" else r.objective_eur


def evaluate_point(problem: Problem, x: dict[str, float], prm: dict | None = None) -> dict:
    """Metrics, costs, penalties, violations and J of one design, as floats."""
    ev = problem.evaluator.evaluate(np.array([[x[n] for n in VARIABLE_NAMES]], dtype=float), prm, full=True)
    flat = lambda d: {k: float(np.asarray(v).ravel()[0]) for k, v in d.items()}  # noqa: E731
    return {"x": dict(x), "metrics": flat(ev["metrics"]), "penalties": flat(ev["penalties"]),
            "violations": flat(ev["violations"]),
            **{k: float(np.asarray(ev[k]).ravel()[0]) for k in ("capex_eur", "opex_eur", "penalty_eur", "objective_eur")}}


def reduced_gradient(problem: Problem, x: dict[str, float], h: float = 1e-3) -> dict:
    """Derivatives of J's parts at ``x`` along E_bat and payload with P_max tracking the
    performance requirement (P_max = P_perf(mass)): the motor a design needs, not a fixed one.

    Returns, per variable, d(CAPEX + OPEX)/dx and d((R_min - R)_+^2)/dx, and the range weight
    w* [EUR/km^2] that would make ``x`` stationary in that variable (NaN where undefined).
    """
    ev = problem.evaluator
    prm = param_values(problem)
    out = {}
    for name in ("battery_capacity_kwh", "payload_kg"):
        parts = []
        for sign in (1.0, -1.0):
            X = np.array([[x[n] for n in VARIABLE_NAMES]], dtype=float)
            X[0, VARIABLE_NAMES.index(name)] += sign * h
            perf = float(ev.evaluate(X, prm, full=True)["metrics"]["perf_power_kw"][0])
            X[0, 1] = perf
            e = ev.evaluate(X, prm, full=True)
            shortfall = max(prm["range_min_km"] - float(e["metrics"]["range_km"][0]), 0.0)
            parts.append((float(e["capex_eur"][0] + e["opex_eur"][0]), shortfall**2))
        d_cost = (parts[0][0] - parts[1][0]) / (2 * h)
        d_short2 = (parts[0][1] - parts[1][1]) / (2 * h)
        w_star = -d_cost / d_short2 if d_short2 < 0 else float("nan")
        w = prm["range_eur_per_km2"]
        out[name] = {"d_cost": d_cost, "d_shortfall2": d_short2, "dJ": d_cost + w * d_short2, "w_star": w_star}
    return out


def perf_grade_for(problem: Problem, mass_kg: float, p_kw: float) -> float:
    """The performance-point grade at which a motor of ``p_kw`` exactly meets the requirement."""
    from scipy.optimize import brentq

    from ..model.vehicle import Vehicle

    speed = problem.spec.requirements.perf_speed_kmh

    def gap(g):
        variant = problem.with_overrides([f"requirements.perf_grade={g}", f"requirements.perf_speed_kmh={speed}"])
        return Vehicle(variant).perf_power_w(mass_kg) / 1000 - p_kw

    return float(brentq(gap, 0.0, 0.6, xtol=1e-7))


def range_limited_payload(problem: Problem, limit_kg: float = 5000.0) -> float:
    """The largest payload for which the largest battery within the bounds still reaches
    R_min (range falls with mass): beyond it the range requirement cannot be met. ``inf`` if
    that holds up to ``limit_kg``, NaN if not even an empty vehicle reaches R_min."""
    from scipy.optimize import brentq

    e_hi, p_hi = problem.span("battery_capacity_kwh")[1], problem.span("peak_power_kw")[1]
    r_min = problem.spec.requirements.range_min_km
    ev = problem.evaluator

    def gap(m):
        return float(ev.evaluate(np.array([[e_hi, p_hi, m]], dtype=float), full=True)["metrics"]["range_km"][0]) - r_min

    if gap(0.0) < 0:
        return float("nan")
    if gap(limit_kg) >= 0:
        return float("inf")
    return float(brentq(gap, 0.0, limit_kg, xtol=1e-6))


# -- local studies on the exact objective ----------------------------------------------------------
def local_sensitivity(problem: Problem, x: dict[str, float], span: float = 0.2, n: int = 41,
                      prm: dict | None = None) -> list[dict]:
    """J with each variable scaled by 1 + r, r in [-span, span], the others at ``x``.

    The model is evaluated where the scaling leaves the bounds (e.g. a payload at its lower
    bound scaled by 0.8); such rows carry ``in_bounds = False``.
    """
    ev = problem.evaluator
    base = np.array([x[n] for n in VARIABLE_NAMES], dtype=float)
    j0 = float(ev.evaluate(base[None, :], prm, full=True)["objective_eur"][0])
    rel = np.linspace(-span, span, n)
    bounds = {name: (getattr(problem.spec.variables, name) if name in problem.decision_names else (x[name], x[name]))
              for name in VARIABLE_NAMES}
    rows = []
    for i, name in enumerate(VARIABLE_NAMES):
        X = np.repeat(base[None, :], n, axis=0)
        X[:, i] = base[i] * (1 + rel)
        j = ev.evaluate(X, prm, full=True)["objective_eur"]
        lo, hi = bounds[name]
        for r, v, jv in zip(rel, X[:, i], j):
            rows.append({"variable": name, "rel_change": float(r), "value": float(v), "objective_eur": float(jv),
                         "rel_objective_change": float(jv / j0 - 1), "in_bounds": bool(lo - 1e-9 <= v <= hi + 1e-9)})
    return rows


def sensitivity_ranking(rows: list[dict], side: int = 0) -> list[tuple[str, float]]:
    """Variables by their largest |dJ/J| over the rows, most influential first; ``side`` +1 or -1
    looks only at increases or decreases of the variables."""
    spans = {}
    for row in rows:
        if side * row["rel_change"] < 0:
            continue
        spans[row["variable"]] = max(spans.get(row["variable"], 0.0), abs(row["rel_objective_change"]))
    return sorted(spans.items(), key=lambda kv: -kv[1])


def objective_grid(problem: Problem, payload_kg: float, n_e: int = 200, n_p: int = 200,
                   e_range: tuple[float, float] | None = None, p_range: tuple[float, float] | None = None,
                   prm: dict | None = None) -> dict:
    """J, range, perf power over an (E_bat, P_max) grid at one payload (batch evaluation)."""
    e_lo, e_hi = e_range or problem.span("battery_capacity_kwh")
    p_lo, p_hi = p_range or problem.span("peak_power_kw")
    e_axis, p_axis = np.linspace(e_lo, e_hi, n_e), np.linspace(p_lo, p_hi, n_p)
    E, P = np.meshgrid(e_axis, p_axis)  # (n_p, n_e)
    X = np.column_stack([E.ravel(), P.ravel(), np.full(E.size, payload_kg)])
    ev = problem.evaluator.evaluate(X, prm, full=True)
    shape = E.shape
    return {"e_kwh": e_axis, "p_kw": p_axis, "payload_kg": float(payload_kg),
            "objective_eur": np.asarray(ev["objective_eur"]).reshape(shape),
            "range_km": np.asarray(ev["metrics"]["range_km"]).reshape(shape),
            "perf_power_kw": np.asarray(ev["metrics"]["perf_power_kw"]).reshape(shape)}


def objective_profile(problem: Problem, x: dict[str, float], variable: str = "battery_capacity_kwh",
                      values: Sequence[float] | None = None, n: int = 401, prm: dict | None = None) -> list[dict]:
    """J, CAPEX, OPEX, each penalty and the range along ``variable``, the others at ``x``."""
    if values is None:
        values = np.linspace(*problem.span(variable), n)
    values = np.asarray(values, dtype=float)
    X = np.repeat(np.array([[x[k] for k in VARIABLE_NAMES]], dtype=float), values.size, axis=0)
    X[:, VARIABLE_NAMES.index(variable)] = values
    ev = problem.evaluator.evaluate(X, prm, full=True)
    rows = []
    for i, value in enumerate(values):
        row = {variable: float(value), "objective_eur": float(ev["objective_eur"][i]), "capex_eur": float(ev["capex_eur"][i]),
               "opex_eur": float(ev["opex_eur"][i]), "penalty_eur": float(ev["penalty_eur"][i]),
               "range_km": float(ev["metrics"]["range_km"][i]), "spec_wh_per_km": float(ev["metrics"]["spec_wh_per_km"][i])}
        row.update({f"penalty.{k}": float(np.asarray(v)[i]) for k, v in ev["penalties"].items()})
        rows.append(row)
    return rows


def profile_minimum(rows: list[dict], variable: str = "battery_capacity_kwh") -> float:
    """Where a profile's J is least (the grid point)."""
    return min(rows, key=lambda r: r["objective_eur"])[variable]


# -- sweeps of re-solved optima ---------------------------------------------------------------------
def _fixed_sweep(problem: Problem, variable: str, values: Sequence[float], formulations: Sequence[str],
                 checks: Sequence[float], study: str, progress: bool, **param_changes: float) -> dict:
    """Re-solve with ``variable`` fixed at each value (one NLP per formulation, warm-started)."""
    fixed = problem.with_overrides([f"variables.{variable}={float(values[0])}"])
    cold = Sizer(fixed, COLD)
    warm = cold.with_config(WARM)  # shares the built NLPs
    rows, check_rows = [], []
    for formulation in formulations:
        _say(progress, f"{problem.spec.name}: {study} sweep, {formulation} formulation, {len(values)} points")
        x0 = None
        for value in values:
            changes = {variable: float(value), **param_changes}
            if x0 is None:
                r, start = cold.solve(formulation, **changes), "cold"
            else:
                r, start = warm.solve(formulation, x0=x0, **changes), "warm"
                if not r.success and r.formulation != "constrained":  # a lost warm start: solve afresh
                    r, start = cold.solve(formulation, **changes), "cold (warm start failed)"
            rows.append(result_row(r, problem=problem.spec.name, study=study, variable=variable,
                                   **{f"fixed.{variable}": float(value)}, start=start, goal_eur=goal(r)))
            x0 = decision(fixed, r)
        for value in checks:
            r = cold.solve(formulation, **{variable: float(value)}, **param_changes)
            mine = next(row for row in rows if row["formulation"] == formulation and row[f"fixed.{variable}"] == float(value))
            rel = (mine["goal_eur"] - goal(r)) / abs(goal(r))
            both_ok = bool(mine["success"] and r.success)
            check_rows.append({"problem": problem.spec.name, "study": study, "formulation": formulation,
                               f"fixed.{variable}": float(value), "warm_goal_eur": mine["goal_eur"], "cold_goal_eur": goal(r),
                               "rel_diff": rel, "warm_success": mine["success"], "cold_success": r.success,
                               "agree": bool(both_ok and abs(rel) <= CHECK_REL_TOL) if both_ok else None})
    return {"rows": rows, "checks": check_rows}


def payload_sweep(problem: Problem, payloads: Sequence[float], formulations=("penalty", "constrained"),
                  checks: Sequence[float] = (), progress: bool = False) -> dict:
    """Battery and motor re-optimised with the payload fixed at each value (varying loads)."""
    return _fixed_sweep(problem, "payload_kg", payloads, formulations, checks, "payload", progress)


def capacity_sweep(problem: Problem, capacities: Sequence[float], checks: Sequence[float] = (),
                   progress: bool = False) -> dict:
    """With the battery fixed at each capacity: the penalty optimum (J, range) and the cheapest
    feasible motor, i.e. the constrained optimum with the range requirement released
    (range_min_km = 0), so that P_max is the least one meeting the perf, power and C-rate
    requirements (C-rate caps P_max at C_max eta_inv E_bat: above it no motor is feasible)."""
    penalty = _fixed_sweep(problem, "battery_capacity_kwh", capacities, ("penalty",), checks, "capacity", progress)
    motor = _fixed_sweep(problem, "battery_capacity_kwh", capacities, ("constrained",), checks, "capacity_motor", progress,
                         range_min_km=0.0)
    eta = problem.spec.powertrain.inverter_efficiency
    c_max = problem.spec.requirements.c_rate_max_per_h
    r_min = problem.spec.requirements.range_min_km
    rows = []
    for pen, mot in zip(penalty["rows"], motor["rows"]):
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
    return {"rows": rows, "raw": penalty["rows"] + motor["rows"], "checks": penalty["checks"] + motor["checks"]}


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


def cost_sensitivity(problem: Problem, base: dict[str, SizingResult], prices=PRICES, factors=PRICE_FACTORS,
                     checks: int = 0, sizer: Sizer | None = None, progress: bool = False) -> dict:
    """The optimum (per formulation, ``base`` maps formulation -> result) re-solved with each
    price scaled by 1 + f; shifts relative to the base optimum, elasticities, the active set and
    the local-sensitivity ranking at each shifted penalty optimum. ``checks`` cold solves per
    formulation (at the largest factor of the first prices) verify the warm starts."""
    cold = sizer or Sizer(problem, COLD)
    warm = cold.with_config(WARM)
    prm0 = param_values(problem)
    rows, check_rows = [], []
    for formulation, b in base.items():
        _say(progress, f"{problem.spec.name}: cost sensitivity, {formulation} formulation, "
                       f"{len(prices)} prices x {len(factors)} changes")
        base_active = active_set(problem, b)
        base_rank = _ranking(problem, b.x)
        for price in prices:
            for f in factors:
                value = prm0[price] * (1 + f)
                r = warm.solve(formulation, x0=decision(problem, b), **{price: value})
                row = {"problem": problem.spec.name, "formulation": formulation, "price": price, "factor": f,
                       "base_value": prm0[price], "value": value}
                for n in VARIABLE_NAMES:
                    row[f"x.{n}"] = r.x[n]
                    row[f"shift.{n}"] = r.x[n] - b.x[n]
                    row[f"rel_shift.{n}"] = (r.x[n] - b.x[n]) / b.x[n]
                    row[f"elasticity.{n}"] = row[f"rel_shift.{n}"] / f
                row.update(goal_eur=goal(r), rel_shift_goal=goal(r) / goal(b) - 1, range_km=r.metrics["range_km"],
                           active_set=active_set(problem, r), same_active_set=active_set(problem, r) == base_active,
                           ranking=_ranking(problem, r.x) if formulation == "penalty" else "",
                           success=r.success, status=r.status)
                row["same_ranking"] = row["ranking"] == base_rank if formulation == "penalty" else None
                rows.append(row)
        for price in prices[:checks]:
            f = factors[-1]
            r = cold.solve(formulation, **{price: prm0[price] * (1 + f)})
            mine = next(x for x in rows if x["formulation"] == formulation and x["price"] == price and x["factor"] == f)
            rel = (mine["goal_eur"] - goal(r)) / abs(goal(r))
            check_rows.append({"problem": problem.spec.name, "study": "cost", "formulation": formulation, "price": price,
                               "factor": f, "warm_goal_eur": mine["goal_eur"], "cold_goal_eur": goal(r), "rel_diff": rel,
                               "agree": bool(abs(rel) <= CHECK_REL_TOL)})
    return {"rows": rows, "checks": check_rows,
            "base": {f: {"active_set": active_set(problem, b), "ranking": _ranking(problem, b.x) if f == "penalty" else ""}
                     for f, b in base.items()}}


def _ranking(problem: Problem, x: dict[str, float]) -> str:
    return ">".join(LABELS[n] for n, _ in sensitivity_ranking(local_sensitivity(problem, x, n=9)))


def robustness_verdict(rows: list[dict], moderate: float = MODERATE) -> dict:
    """Does the optimum keep its character under price changes of at most ``moderate``?

    Criteria, for every price change |f| <= moderate and each formulation: (a) the same active
    set (the binding requirements and the variables at a bound), (b) E_bat and P_max move by
    less than the price does (|elasticity| < 1), (c) for the penalty formulation, the same
    local-sensitivity ranking of the variables. Also reported for all changes.
    """
    def check(sub):
        a = all(r["same_active_set"] for r in sub)
        b = all(abs(r[f"elasticity.{n}"]) < 1 for r in sub for n in ("battery_capacity_kwh", "peak_power_kw"))
        c = all(r["same_ranking"] for r in sub if r["same_ranking"] is not None)
        worst = max(sub, key=lambda r: max(abs(r["rel_shift.battery_capacity_kwh"]), abs(r["rel_shift.peak_power_kw"])))
        return {"same_active_set": a, "inelastic": b, "same_ranking": c, "robust": a and b and c,
                "max_rel_shift": max(abs(worst["rel_shift.battery_capacity_kwh"]), abs(worst["rel_shift.peak_power_kw"])),
                "worst": worst}
    moderate_rows = [r for r in rows if abs(r["factor"]) <= moderate + 1e-12]
    return {"moderate": check(moderate_rows), "all": check(rows), "moderate_fraction": moderate}


def shadow_prices(problem: Problem, base: SizingResult, steps: dict[str, float] = FD_STEPS,
                  sizer: Sizer | None = None, progress: bool = False) -> list[dict]:
    """Each requirement's multiplier (EUR per unit of tightening) against the central finite
    difference (C(p + h) - C(p - h)) / 2h of re-solved constrained optima (warm-started)."""
    _say(progress, f"{problem.spec.name}: shadow prices, {2 * len(steps)} re-solves")
    sizer = (sizer or Sizer(problem)).with_config(WARM)
    prm0 = param_values(problem)
    x0 = decision(problem, base)
    rows = []
    for name, h in steps.items():
        param = SHADOW_PARAMS[name]
        plus = sizer.solve("constrained", x0=x0, **{param: prm0[param] + h})
        minus = sizer.solve("constrained", x0=x0, **{param: prm0[param] - h})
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
    sizer = (sizer or Sizer(problem)).with_config(WARM)
    prm0 = param_values(problem)
    x0 = decision(problem, base)
    plus = sizer.solve("penalty", x0=x0, range_min_km=prm0["range_min_km"] + h)
    minus = sizer.solve("penalty", x0=x0, range_min_km=prm0["range_min_km"] - h)
    fd = (plus.objective_eur - minus.objective_eur) / (2 * h)
    shortfall = max(prm0["range_min_km"] - base.metrics["range_km"], 0.0)
    analytic = 2 * prm0["range_eur_per_km2"] * shortfall
    return {"fd_eur_per_km": fd, "envelope_eur_per_km": analytic, "rel_diff": fd / analytic - 1 if analytic else float("nan"),
            "shortfall_km": shortfall}


__all__ = [
    "COLD", "PARAM_NAMES", "PRICES", "PRICE_FACTORS", "WARM", "active_set", "capacity_sweep", "cost_sensitivity",
    "evaluate_point", "local_sensitivity", "objective_grid", "objective_profile", "payload_sweep", "penalty_range_envelope",
    "perf_grade_for", "profile_minimum", "range_limited_payload", "reduced_gradient", "robustness_verdict", "sensitivity_ranking", "shadow_prices",
]
