"""Objective and requirements (eqs. 19-23) over the model's cycle results.

The same functions serve the exact numpy evaluation (DIRECT, grids, every reported number) and
the CasADi formulations: ``ops`` supplies (.)_+, and the parameters ``prm`` are floats or
CasADi symbols (so an NLP is built once and re-solved for other prices and limits).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..inputs.case import Case
from ..inputs.overrides import apply_overrides, dotted_key, lists
from ..inputs.schema import VARIABLE_NAMES, ProblemSpec
from ..inputs.validation import validate


@dataclass(frozen=True)
class RequirementSpec:
    """What evopt knows of one requirement; a new requirement is one row of :data:`TABLE`."""

    unit: str  # of its value, limit, margin and violation
    scale: float  # a typical violation [unit]: makes violations comparable (DIRECT's L1 penalty)
    width_per_w: float  # the smoothing width [W] becomes this many units of violation
    penalty_key: str  # its weight in [penalties] (and an NLP parameter)
    shadow_param: str  # the NLP parameter that tightens it: minus dJ*/d(that) is its shadow price
    fd_step: float  # a finite-difference step of ``shadow_param`` for checking the shadow price


TABLE = {
    "range": RequirementSpec("km", 100.0, 1e-3, "range_eur_per_km2", "range_min_km", 1.0),
    "power": RequirementSpec("kW", 100.0, 1e-3, "power_eur_per_kw", "delta_power_kw", 1.0),
    "perf": RequirementSpec("kW", 100.0, 1e-3, "perf_eur_per_kw", "delta_perf_kw", 1.0),
    "c_rate": RequirementSpec("kW", 100.0, 1e-3, "c_rate_eur_per_kw", "delta_c_rate_kw", 1.0),
    "soc": RequirementSpec("-", 0.1, 1e-5, "soc_eur", "soc_min", 0.01),
    "accel": RequirementSpec("s", 1.0, 1e-5, "accel_eur_per_s", "delta_accel_s", 0.1),
    "top_speed": RequirementSpec("kW", 100.0, 1e-3, "top_speed_eur_per_kw", "delta_top_speed_kw", 1.0),
    "motor_speed": RequirementSpec("rpm", 1000.0, 1e-2, "motor_speed_eur_per_rpm", "delta_motor_speed_rpm", 10.0),
}
REQUIREMENTS = tuple(TABLE)

# Parameters of every formulation (re-solves change them without rebuilding the NLP).
# delta_*: a tightening of a requirement in its own units; its multiplier is the shadow price.
PARAM_NAMES = (
    "battery_capacity_kwh", "peak_power_kw", "payload_kg",  # values of the fixed variables
    "battery_eur_per_kwh", "motor_eur_per_kw", "electricity_eur_per_kwh", "distance_km",
    "range_min_km", "c_rate_max_per_h", "soc_min",
    "range_eur_per_km2", "power_eur_per_kw", "perf_eur_per_kw", "c_rate_eur_per_kw", "soc_eur",
    "delta_power_kw", "delta_perf_kw", "delta_c_rate_kw",
    "accel_time_s", "accel_eur_per_s", "top_speed_eur_per_kw", "motor_speed_eur_per_rpm",
    "delta_accel_s", "delta_top_speed_kw", "delta_motor_speed_rpm",
)
DELTAS = ("delta_power_kw", "delta_perf_kw", "delta_c_rate_kw", "delta_accel_s", "delta_top_speed_kw", "delta_motor_speed_rpm")


def param_values(problem: Case, changes: Mapping[str, float] | None = None, **aliases: float) -> dict[str, float]:
    """The parameter values a problem file gives, with ``changes`` and ``aliases`` applied; they
    must all be parameters of ``problem``'s NLP (:func:`split_changes`)."""
    s = problem.spec
    values: dict[str, float] = {}
    for name in VARIABLE_NAMES:
        v = getattr(s.variables, name)
        values[name] = float(v[0]) if isinstance(v, tuple) else float(v)
    for section in (s.costs, s.requirements, s.penalties):
        values.update({k: float(v or 0.0) for k, v in section.model_dump().items() if k in PARAM_NAMES})
    values.update(dict.fromkeys(DELTAS, 0.0))
    rebuild, new = split_changes(problem, {**(changes or {}), **aliases})
    if rebuild:
        key = next(iter(rebuild))
        raise InputError("changes", key, "changes the model, not a parameter of the built NLP: load the problem"
                                         " with it (load_problem(..., overrides) or Problem.with_overrides)")
    values.update(new)
    return values


def split_changes(problem: Case, changes: Mapping[str, Any] | None,
                  source: str = "changes") -> tuple[dict[str, Any], dict[str, float]]:
    """The one rule for a change of a problem key, in every entry point: ``{key: value}`` ->
    (``{dotted key: value}`` that rebuild the problem, ``{NLP parameter: value}``).

    A key is a dotted problem key (``requirements.range_min_km``, ``variables.payload_kg``) or a
    short name (:func:`~evopt.inputs.overrides.dotted_key`); ``delta_*`` (a requirement's tightening) is a parameter
    only. A number for a key that is a parameter of ``problem``'s NLP (:func:`nlp_parameter`:
    prices, limits, weights, the value of a fixed variable) re-solves the built NLP; any other
    change rebuilds the problem with it, exactly as ``load_problem(..., overrides)`` would (so a
    number for a decision variable fixes it). Every change is validated as a problem file would
    be; a bad one is an InputError naming ``source`` and the key (and the nearest valid one)."""
    rebuild: dict[str, Any] = {}
    params: dict[str, float] = {}
    checked: dict[str, Any] = {}
    for key, value in (changes or {}).items():
        if not isinstance(key, str):
            raise InputError(source, repr(key), "keys are strings such as 'requirements.range_min_km'")
        value = value.item() if isinstance(value, np.generic) else value
        if key in DELTAS:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(source, key, f"must be a finite number, got {value!r}")
            params[key] = float(value)
            continue
        dotted = dotted_key(key, source, DELTAS)
        if dotted in checked:
            raise InputError(source, key, f"is given twice (as {dotted})")
        checked[dotted] = value
        name = nlp_parameter(dotted, problem)
        if name is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            params[name] = float(value)
        else:
            rebuild[dotted] = value
    if checked:  # the schema's checks, the cross-key ones too, as for a problem file
        data = apply_overrides(lists(problem.spec.model_dump(mode="python")), checked, source)
        validate(ProblemSpec, data, source, prefer=list(checked))
    return rebuild, params


def _eta_inv(problem: Case, x: dict):
    return x.get("powertrain.inverter_efficiency", problem.spec.powertrain.inverter_efficiency)


def violations(problem: Case, x: dict, metrics: dict, prm: dict) -> dict:
    """Each requirement's violation in its own unit (positive = not met); ``x`` may also hold
    spec values by dotted key (symbols of an NLP)."""
    eta = _eta_inv(problem, x)
    p_kw, e_kwh = x["peak_power_kw"], x["battery_capacity_kwh"]
    out = {
        "range": prm["range_min_km"] - metrics["range_km"],
        "power": metrics["peak_power_kw"] + prm["delta_power_kw"] - p_kw,
        "perf": metrics["perf_power_kw"] + prm["delta_perf_kw"] - p_kw,
        "c_rate": p_kw / eta + prm["delta_c_rate_kw"] - prm["c_rate_max_per_h"] * e_kwh,
        "soc": prm["soc_min"] - metrics["soc_end"],
    }
    if "accel_time_s" in metrics:
        out["accel"] = metrics["accel_time_s"] + prm["delta_accel_s"] - prm["accel_time_s"]
    if "top_speed_power_kw" in metrics:
        out["top_speed"] = metrics["top_speed_power_kw"] + prm["delta_top_speed_kw"] - p_kw
    if "top_speed_motor_rpm" in metrics:
        out["motor_speed"] = metrics["top_speed_motor_rpm"] + prm["delta_motor_speed_rpm"] - _max_rpm(problem, x)
    return out


def _max_rpm(problem: Case, x: dict):
    return x.get("powertrain.max_speed_rpm", problem.spec.powertrain.max_speed_rpm)


def cost_terms(x: dict, metrics: dict, prm: dict, problem: Case | None = None) -> dict:
    """CAPEX (eq. 21, and the ``problem``'s ``[variable_costs]``: EUR per unit of change of a
    dotted variable from the file's value) and OPEX (eq. 22) [EUR]."""
    capex = prm["battery_eur_per_kwh"] * x["battery_capacity_kwh"] + prm["motor_eur_per_kw"] * x["peak_power_kw"]  # eq. 21
    for key, rate in (problem.spec.variable_costs.rates if problem is not None else {}).items():
        capex = capex + rate * (x[key] - problem.reference(key))
    opex = prm["electricity_eur_per_kwh"] * metrics["spec_wh_per_km"] / 1000 * prm["distance_km"]  # eq. 22
    return {"capex_eur": capex, "opex_eur": opex}


def penalty_terms(viol: dict, prm: dict, pos) -> dict:
    """The penalties of Table 1 (quadratic in range, linear in the rest), and of accel and
    top_speed where the problem sets them (linear).

    ``pos(name, violation)`` is (.)_+ for that requirement (exact, or smoothed in the NLPs).
    """
    pen = {"range": prm["range_eur_per_km2"] * pos("range", viol["range"]) ** 2}
    for name in viol:
        if name != "range":
            pen[name] = prm[TABLE[name].penalty_key] * pos(name, viol[name])
    return pen


def exact_pos(name: str, value):
    return np.maximum(value, 0.0)


def requirement_values(problem: Case, x: dict, metrics: dict, prm: dict) -> dict[str, tuple]:
    """(value, limit) of each requirement, in its own unit, with the sense value >= limit."""
    eta = _eta_inv(problem, x)
    out = {
        "range": (metrics["range_km"], prm["range_min_km"]),
        "power": (x["peak_power_kw"], metrics["peak_power_kw"] + prm["delta_power_kw"]),
        "perf": (x["peak_power_kw"], metrics["perf_power_kw"] + prm["delta_perf_kw"]),
        "c_rate": (prm["c_rate_max_per_h"] * x["battery_capacity_kwh"], x["peak_power_kw"] / eta + prm["delta_c_rate_kw"]),
        "soc": (metrics["soc_end"], prm["soc_min"]),
    }
    if "accel_time_s" in metrics:  # the allowed time against the design's (value >= limit is met)
        out["accel"] = (prm["accel_time_s"], metrics["accel_time_s"] + prm["delta_accel_s"])
    if "top_speed_power_kw" in metrics:
        out["top_speed"] = (x["peak_power_kw"], metrics["top_speed_power_kw"] + prm["delta_top_speed_kw"])
    if "top_speed_motor_rpm" in metrics:
        out["motor_speed"] = (_max_rpm(problem, x), metrics["top_speed_motor_rpm"] + prm["delta_motor_speed_rpm"])
    return out


def nlp_parameter(key: str, problem: Case | None = None) -> str | None:
    """The NLP parameter a problem key (``section.key``) sets, so that a re-solve with another
    value reuses the built NLP; None for a key that changes the model (a rebuild; so are the
    bounds of a dotted decision variable). With ``problem``: a variable is a parameter only where
    it is fixed (a number for a decision variable fixes it: a rebuild), and
    ``requirements.accel_time_s`` only where the problem sets it."""
    section, _, name = key.partition(".")
    if section == "variables" and name in VARIABLE_NAMES:
        return name if problem is None or name not in problem.decision_names else None
    if section in ("costs", "requirements", "penalties") and name in PARAM_NAMES:
        if name == "accel_time_s" and problem is not None and problem.spec.requirements.accel_time_s is None:
            return None
        return name
    return None
