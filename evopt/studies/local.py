"""Local studies on the exact objective: no solver, only the exact (unsmoothed) model.

- :func:`evaluate_point`: every reported quantity of one design;
- :func:`reduced_gradient`: J's parts along E_bat and payload with P_max tracking the
  performance requirement;
- :func:`local_sensitivity`: J as each variable moves +-20 % around a point, the others fixed
  (the paper's Figs. 3 and 6), and :func:`sensitivity_ranking` over those rows;
- :func:`objective_grid`: J and range over (E_bat, P_max) at a fixed payload (Figs. 4 and 7);
- :func:`objective_profile`: J and its parts along one variable, the others fixed (Figs. 9, 11);
- :func:`perf_grade_for`, :func:`range_limited_payload`: where a requirement is exactly met.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..inputs.schema import VARIABLE_NAMES
from ..model.parameters import param_values
from ..names import VARIABLE_LABELS as LABELS
from ..problem import Problem
from ..rows import sensitivity_ranking



def design_row(x: dict[str, float]) -> np.ndarray:
    """One design as a (1, 3) array in the model's variable order (by name)."""
    return np.array([[x[n] for n in VARIABLE_NAMES]], dtype=float)


def _first(a) -> float:
    return float(np.asarray(a).ravel()[0])


def evaluate_point(problem: Problem, x: dict[str, float], prm: dict | None = None) -> dict:
    """Metrics, costs, penalties, violations and J of one design, as floats."""
    ev = problem.evaluator.evaluate(design_row(x), prm, full=True)
    flat = lambda d: {k: _first(v) for k, v in d.items()}  # noqa: E731
    return {"x": dict(x), "metrics": flat(ev.metrics), "penalties": flat(ev.penalties), "violations": flat(ev.violations),
            "capex_eur": _first(ev.capex_eur), "opex_eur": _first(ev.opex_eur), "penalty_eur": _first(ev.penalty_eur),
            "objective_eur": _first(ev.total)}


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
            moved = {**x, name: x[name] + sign * h}
            perf = _first(ev.evaluate(design_row(moved), prm, full=True).metrics["perf_power_kw"])
            e = ev.evaluate(design_row({**moved, "peak_power_kw": perf}), prm, full=True)
            shortfall = max(prm["range_min_km"] - _first(e.metrics["range_km"]), 0.0)
            parts.append((_first(e.cost_eur), shortfall**2))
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

    top = {"battery_capacity_kwh": problem.span("battery_capacity_kwh")[1], "peak_power_kw": problem.span("peak_power_kw")[1]}
    r_min = problem.spec.requirements.range_min_km
    ev = problem.evaluator

    def gap(m):
        return _first(ev.evaluate(design_row({**top, "payload_kg": m}), full=True).metrics["range_km"]) - r_min

    if gap(0.0) < 0:
        return float("nan")
    if gap(limit_kg) >= 0:
        return float("inf")
    return float(brentq(gap, 0.0, limit_kg, xtol=1e-6))


def local_sensitivity(problem: Problem, x: dict[str, float], span: float = 0.2, n: int = 41,
                      prm: dict | None = None) -> list[dict]:
    """J with each variable scaled by 1 + r, r in [-span, span], the others at ``x``.

    The model is evaluated where the scaling leaves the bounds (e.g. a payload at its lower
    bound scaled by 0.8); such rows carry ``in_bounds = False``.
    """
    ev = problem.evaluator
    base = design_row(x)[0]
    j0 = _first(ev.evaluate(base[None, :], prm, full=True).total)
    rel = np.linspace(-span, span, n)
    rows = []
    for i, name in enumerate(VARIABLE_NAMES):
        X = np.repeat(base[None, :], n, axis=0)
        X[:, i] = base[i] * (1 + rel)
        j = ev.evaluate(X, prm, full=True).total
        lo, hi = getattr(problem.spec.variables, name) if name in problem.decision_names else (x[name], x[name])
        for r, v, jv in zip(rel, X[:, i], j):
            rows.append({"variable": name, "rel_change": float(r), "value": float(v), "objective_eur": float(jv),
                         "rel_objective_change": float(jv / j0 - 1), "in_bounds": bool(lo - 1e-9 <= v <= hi + 1e-9)})
    return rows


def ranking_text(problem: Problem, x: dict[str, float]) -> str:
    """The local-sensitivity order of the variables at ``x`` (9 points per variable), as 'E_bat>P_max>payload'."""
    return ">".join(LABELS[n] for n, _ in sensitivity_ranking(local_sensitivity(problem, x, n=9)))


def objective_grid(problem: Problem, payload_kg: float, n_e: int = 200, n_p: int = 200,
                   e_range: tuple[float, float] | None = None, p_range: tuple[float, float] | None = None,
                   prm: dict | None = None) -> dict:
    """J, range, perf power over an (E_bat, P_max) grid at one payload (batch evaluation)."""
    e_lo, e_hi = e_range or problem.span("battery_capacity_kwh")
    p_lo, p_hi = p_range or problem.span("peak_power_kw")
    e_axis, p_axis = np.linspace(e_lo, e_hi, n_e), np.linspace(p_lo, p_hi, n_p)
    E, P = np.meshgrid(e_axis, p_axis)  # (n_p, n_e)
    columns = {"battery_capacity_kwh": E.ravel(), "peak_power_kw": P.ravel(), "payload_kg": np.full(E.size, payload_kg)}
    X = np.column_stack([columns[n] for n in VARIABLE_NAMES])
    ev = problem.evaluator.evaluate(X, prm, full=True)
    shape = E.shape
    return {"e_kwh": e_axis, "p_kw": p_axis, "payload_kg": float(payload_kg),
            "objective_eur": np.asarray(ev.total).reshape(shape),
            "range_km": np.asarray(ev.metrics["range_km"]).reshape(shape),
            "perf_power_kw": np.asarray(ev.metrics["perf_power_kw"]).reshape(shape)}


def objective_profile(problem: Problem, x: dict[str, float], variable: str = "battery_capacity_kwh",
                      values: Sequence[float] | None = None, n: int = 401, prm: dict | None = None) -> list[dict]:
    """J, CAPEX, OPEX, each penalty and the range along ``variable``, the others at ``x``."""
    if values is None:
        values = np.linspace(*problem.span(variable), n)
    values = np.asarray(values, dtype=float)
    X = np.repeat(design_row(x), values.size, axis=0)
    X[:, VARIABLE_NAMES.index(variable)] = values
    ev = problem.evaluator.evaluate(X, prm, full=True)
    rows = []
    for i, value in enumerate(values):
        row = {variable: float(value), "objective_eur": float(ev.total[i]), "capex_eur": float(ev.capex_eur[i]),
               "opex_eur": float(ev.opex_eur[i]), "penalty_eur": float(ev.penalty_eur[i]),
               "range_km": float(ev.metrics["range_km"][i]), "spec_wh_per_km": float(ev.metrics["spec_wh_per_km"][i])}
        row.update({f"penalty.{k}": float(np.asarray(v)[i]) for k, v in ev.penalties.items()})
        rows.append(row)
    return rows


def profile_minimum(rows: list[dict], variable: str = "battery_capacity_kwh") -> float:
    """Where a profile's J is least (the grid point)."""
    return min(rows, key=lambda r: r["objective_eur"])[variable]
