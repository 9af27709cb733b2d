"""Several cycles (``[cycle] mix``).

:func:`mix_expressions` runs :func:`~evopt.model.cycle.expressions` on each cycle (each from
``battery.soc_initial``) and :func:`combine_cycles` combines the results: the weighted mix of
Wh/km (consumption and OPEX), the binding (smallest) range over the cycles the range requirement
holds on, the largest peak demand and output, the smallest end SoC; the per-cycle results are
kept under ``key[cycle]`` (e.g. ``range_km[udds]``).
"""

from __future__ import annotations

import casadi as ca

from ..inputs.case import Case
from .cycle import METRIC_KEYS, expressions
from .ops import Exact
from .performance import performance_metrics
from .vehicle import Vehicle

# the per-cycle results a mix keeps, as "key[cycle]" (model docstring)
CYCLE_METRIC_KEYS = (
    "distance_km", "energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw", "soc_end", "regen_wh",
)


def cycle_key(key: str, cycle_name: str) -> str:
    """The name of one cycle's result in a mix's metrics: ``range_km[udds]``."""
    return f"{key}[{cycle_name}]"


def metric_keys(problem: Case) -> tuple[str, ...]:
    """The keys of a problem's metrics: METRIC_KEYS, and for a mix the per-cycle results too."""
    if not problem.is_mix:
        return METRIC_KEYS
    return METRIC_KEYS + tuple(cycle_key(k, n) for n in problem.cycle_names for k in CYCLE_METRIC_KEYS)


def weight_key(i: int) -> str:
    """The dotted key of the i-th mix entry's weight (a parameter of a sensitivity build)."""
    return f"cycle.mix[{i}].weight"


def mix_weights(problem: Case, values=None) -> list:
    """The cycles' distance shares, normalised; a weight in ``values`` (by :func:`weight_key`) is
    a symbol."""
    if not any(weight_key(i) in (values or {}) for i in range(len(problem.cycles))):
        return list(problem.cycle_weights)
    raw = [(values or {}).get(weight_key(i), e.weight) for i, e in enumerate(problem.spec.cycle.mix)]
    total = sum(raw[1:], raw[0])
    return [w / total for w in raw]


def combine_cycles(problem: Case, per_cycle: list[dict], largest, weights=None) -> dict:
    """The results of a mix from each cycle's (``per_cycle``, in ``problem.cycles`` order).

    ``largest(values, unit)`` is the elementwise largest of a list of values (CasADi: an ops'
    ``max_all`` of width ``unit`` per W; numpy: ``np.max``). With the cycles' distance shares w_i:

    - ``spec_wh_per_km`` = sum w_i spec_i (consumption and OPEX of the mix);
    - ``distance_km`` = sum w_i d_i, ``energy_wh`` = spec x distance_km and ``regen_wh`` =
      (sum w_i regen_i / d_i) x distance_km: the mix driven over its mean cycle distance;
    - ``range_km``: the smallest range of the cycles the range requirement holds on (the binding one);
    - ``peak_power_kw``, ``peak_out_kw``: the largest over the cycles; ``soc_end``: the smallest;
    - ``mass_kg``, ``perf_power_kw``: the design's, the same on every cycle;
    - ``key[cycle]`` for key in CYCLE_METRIC_KEYS: each cycle's own result.
    """
    w = problem.cycle_weights if weights is None else weights
    first = per_cycle[0]

    def smallest(values, unit):
        return -largest([-v for v in values], unit)

    def weighted(values):
        total = w[0] * values[0]
        for wi, v in zip(w[1:], values[1:]):
            total = total + wi * v
        return total

    spec = weighted([m["spec_wh_per_km"] for m in per_cycle])
    distance = weighted([m["distance_km"] for m in per_cycle])
    regen_per_km = weighted([m["regen_wh"] / m["distance_km"] for m in per_cycle])
    ranges = [per_cycle[i]["range_km"] for i in problem.range_cycles]
    out = {
        "distance_km": distance,
        "energy_wh": spec * distance,
        "spec_wh_per_km": spec,
        "range_km": ranges[0] if len(ranges) == 1 else smallest(ranges, 1e-3),  # km per W of width
        "peak_power_kw": largest([m["peak_power_kw"] for m in per_cycle], 1e-3),
        "peak_out_kw": largest([m["peak_out_kw"] for m in per_cycle], 1e-3),
        "soc_end": smallest([m["soc_end"] for m in per_cycle], 1e-5),
        "mass_kg": first["mass_kg"],
        "perf_power_kw": first["perf_power_kw"],
        "regen_wh": regen_per_km * distance,
    }
    for name, m in zip(problem.cycle_names, per_cycle):
        out.update({cycle_key(k, name): m[k] for k in CYCLE_METRIC_KEYS})
    return out


def mix_expressions(problem: Case, e_bat_kwh, p_max_kw, m_load_kg, ops=Exact, values=None) -> dict:
    """:func:`expressions` on each cycle of the problem (``parts``) and the combined ``metrics``;
    ``values``: dotted key -> expression for the spec values that are symbols (:class:`Vehicle`).

    For a single-cycle problem the metrics are that cycle's own, unchanged.
    """
    parts = [expressions(Vehicle(sub, values or {}), e_bat_kwh, p_max_kw, m_load_kg, ops) for sub in problem.per_cycle()]
    performance = performance_metrics(Vehicle(problem, values or {}), parts[0]["metrics"]["mass_kg"], p_max_kw)
    if not problem.is_mix:
        return {"metrics": {**parts[0]["metrics"], **performance}, "parts": parts}

    def largest(vector, unit):
        return ops.max_all(ca.vertcat(*vector), unit)

    combined = combine_cycles(problem, [p["metrics"] for p in parts], largest, mix_weights(problem, values))
    return {"metrics": {**combined, **performance}, "parts": parts}

