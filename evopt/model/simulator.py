"""Exact numeric simulation of one design: per-step traces and cycle results."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..inputs.case import Case
from .cycle import TRACE_KEYS, expressions
from .mix import metric_keys, mix_expressions
from .ops import Exact
from .vehicle import Vehicle


@dataclass(frozen=True)
class Simulation:
    """One design driven over the cycle: numpy traces and the cycle results.

    For a mix: ``parts`` holds each cycle's own Simulation; ``traces`` are theirs back to back
    (time and distance continue, the SoC restarts at each cycle; ``cycle_index`` tells the
    cycle of each sample) and ``metrics`` the combined results (model docstring).
    """

    design: dict[str, float]
    traces: dict[str, np.ndarray]
    metrics: dict[str, float]
    parts: tuple["Simulation", ...] = ()


class Simulator:
    """Exact numeric evaluation of the model for one problem (a compiled CasADi Function)."""

    def __init__(self, problem: Case):
        self.problem = problem
        self.metric_keys = metric_keys(problem)
        x = ca.SX.sym("x", 3)
        if problem.is_mix:
            self.parts = tuple(Simulator(sub) for sub in problem.per_cycle())
            self.vehicle = self.parts[0].vehicle  # the mass and performance point: the same on every cycle
            me = mix_expressions(problem, x[0], x[1], x[2], Exact)["metrics"]
        else:
            self.parts = ()
            self.vehicle = Vehicle(problem)
            ex = expressions(self.vehicle, x[0], x[1], x[2], Exact)
            self._traces = ca.Function("traces", [x], [ca.vec(ex["traces"][k]) for k in TRACE_KEYS], ["x"], list(TRACE_KEYS))
            me = ex["metrics"]
        names = [f"m{i}" for i in range(len(self.metric_keys))]  # CasADi names cannot hold brackets
        self._metrics = ca.Function("metrics", [x], [ca.vec(me[k]) for k in self.metric_keys], ["x"], names)

    def metrics(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> dict[str, float]:
        out = self._metrics.call([ca.DM([e_bat_kwh, p_max_kw, m_load_kg])])
        return {k: float(v) for k, v in zip(self.metric_keys, out)}

    def simulate(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> Simulation:
        x = [e_bat_kwh, p_max_kw, m_load_kg]
        design = dict(zip(("battery_capacity_kwh", "peak_power_kw", "payload_kg"), map(float, x)))
        if self.parts:
            parts = tuple(p.simulate(*x) for p in self.parts)
            traces = {k: np.concatenate([p.traces[k] for p in parts]) for k in TRACE_KEYS}
            traces["time_s"] = self.problem.cycle.time_s.copy()
            offsets = np.cumsum([0.0] + [p.traces["distance_km"][-1] for p in parts[:-1]])
            traces["distance_km"] = np.concatenate([p.traces["distance_km"] + o for p, o in zip(parts, offsets)])
            traces["cycle_index"] = np.concatenate([np.full(p.traces["time_s"].size, i) for i, p in enumerate(parts)])
            return Simulation(design, traces, self.metrics(*x), parts)
        out = self._traces(x=x)
        traces = {k: np.asarray(out[k]).ravel() for k in TRACE_KEYS}
        return Simulation(design, traces, self.metrics(*x))


def production_design(problem: Case) -> tuple[float | None, float | None, float]:
    """The vehicle as built: ``vehicle.battery_capacity_kwh``, ``vehicle.motor_power_kw`` (None
    when the file has none) and the payload: ``variables.payload_kg`` when fixed, else 0."""
    v = problem.spec.vehicle
    load = problem.spec.variables.payload_kg
    return v.battery_capacity_kwh, v.motor_power_kw, load if isinstance(load, float) else 0.0


def simulate(problem: Case, e_bat_kwh: float | None = None, p_max_kw: float | None = None,
             m_load_kg: float | None = None) -> Simulation:
    """Drive one design over the problem's cycle(s) (exact model); values not given are the
    vehicle as built (:func:`production_design`)."""
    built = production_design(problem)
    x = [b if v is None else v for v, b in zip((e_bat_kwh, p_max_kw, m_load_kg), built)]
    if x[1] is None:
        raise InputError(problem.source, "vehicle.motor_power_kw",
                         "is not given: pass the peak motor power (p_max_kw, --p-max-kw) or set the key")
    return Simulator(problem).simulate(*x)
