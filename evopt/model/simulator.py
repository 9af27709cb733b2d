"""Exact numeric simulation of one design: per-step traces and cycle results."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import EvoptWarning, InputError
from ..frames import pandas
from ..inputs.case import Case
from .cycle import TRACE_KEYS, expressions
from .mix import metric_keys, mix_expressions
from .ops import Exact
from .vehicle import Vehicle


@dataclass(frozen=True, repr=False)
class Simulation:
    """One design driven over the cycle: numpy traces and the cycle results.

    ``design``: the three variables [kWh, kW, kg]; ``traces``: one array per step and quantity,
    units in the names (``time_s``, ``speed_ms``, ``p_batt_w``, ``soc`` [-], ...); ``metrics``:
    the cycle results (``spec_wh_per_km``, ``range_km``, ``peak_power_kw``, ...).
    ``to_frame()``: the traces as a DataFrame, one row per time step.

    For a mix: ``parts`` holds each cycle's own Simulation; ``traces`` are theirs back to back
    (time and distance continue, the SoC restarts at each cycle; ``cycle_index`` tells the
    cycle of each sample) and ``metrics`` the combined results (model docstring).
    """

    design: dict[str, float]
    traces: dict[str, np.ndarray]
    metrics: dict[str, float]
    parts: tuple["Simulation", ...] = ()

    def to_frame(self):
        """The traces as a ``pandas.DataFrame``: one row per time step, units in the column names."""
        return pandas().DataFrame({k: np.asarray(v) for k, v in self.traces.items()})

    def __repr__(self) -> str:
        m = self.metrics
        design = ", ".join(f"{k} = {v:.4g}" for k, v in self.design.items())
        return (f"Simulation({design})\n  {m['spec_wh_per_km']:.2f} Wh/km, range {m['range_km']:.1f} km, peak demand"
                f" {m['peak_power_kw']:.2f} kW, end SoC {m['soc_end']:.3f}, {self.traces['time_s'].size} steps")

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><td>{k}</td><td>{v:.6g}</td></tr>" for k, v in {**self.design, **self.metrics}.items())
        return f"<table><tr><th>quantity</th><th>value</th></tr>{rows}</table>"


LONG_CYCLE_STEPS = 100_000  # from this many steps on, designs are evaluated numerically, not compiled


class Simulator:
    """Exact numeric evaluation of the model for one problem: a compiled CasADi Function, or for a
    long cycle (``LONG_CYCLE_STEPS`` and more) the same expressions evaluated on numbers, whose
    memory grows linearly with the cycle (no expression graph is built)."""

    def __init__(self, problem: Case):
        self.problem = problem
        self.metric_keys = metric_keys(problem)
        self.parts = tuple(Simulator(sub) for sub in problem.per_cycle()) if problem.is_mix else ()
        self.vehicle = self.parts[0].vehicle if self.parts else Vehicle(problem)  # mass, performance: one per design
        self.numeric = any(c.n_samples >= LONG_CYCLE_STEPS for c in problem.cycles)
        if self.numeric:
            return
        x = ca.SX.sym("x", 3)
        if self.parts:
            me = mix_expressions(problem, x[0], x[1], x[2], Exact)["metrics"]
        else:
            ex = expressions(self.vehicle, x[0], x[1], x[2], Exact)
            self._traces = ca.Function("traces", [x], [ca.vec(ex["traces"][k]) for k in TRACE_KEYS], ["x"], list(TRACE_KEYS))
            me = ex["metrics"]
        names = [f"m{i}" for i in range(len(self.metric_keys))]  # CasADi names cannot hold brackets
        self._metrics = ca.Function("metrics", [x], [ca.vec(me[k]) for k in self.metric_keys], ["x"], names)

    def metrics(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> dict[str, float]:
        check_design(e_bat_kwh, p_max_kw, m_load_kg)
        if self.numeric:
            me = mix_expressions(self.problem, float(e_bat_kwh), float(p_max_kw), float(m_load_kg), Exact)["metrics"]
            return {k: float(me[k]) for k in self.metric_keys}
        out = self._metrics.call([ca.DM([e_bat_kwh, p_max_kw, m_load_kg])])
        return {k: float(v) for k, v in zip(self.metric_keys, out)}

    def simulate(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> Simulation:
        check_design(e_bat_kwh, p_max_kw, m_load_kg)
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
        if self.numeric:
            ex = expressions(self.vehicle, *map(float, x), Exact)
            traces = {k: np.asarray(ex["traces"][k], dtype=float).ravel() for k in TRACE_KEYS}
            return Simulation(design, traces, {k: float(ex["metrics"][k]) for k in self.metric_keys})
        out = self._traces(x=x)
        traces = {k: np.asarray(out[k]).ravel() for k in TRACE_KEYS}
        return Simulation(design, traces, self.metrics(*x))


def check_design(e_bat_kwh, p_max_kw, m_load_kg) -> None:
    """A design's values: finite numbers, battery and motor positive, payload non-negative."""
    for name, value, least in (("e_bat_kwh", e_bat_kwh, 0.0), ("p_max_kw", p_max_kw, 0.0), ("m_load_kg", m_load_kg, None)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise InputError("design", name, f"must be a number, got {value!r}")
        if not math.isfinite(value) or (value <= least if least is not None else value < 0):
            what = "positive" if least is not None else "non-negative"
            raise InputError("design", name, f"must be {what} and finite, got {value!r}")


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
    sim = Simulator(problem).simulate(*x)
    _warn_undefined(sim)
    return sim


def _warn_undefined(sim: Simulation) -> None:
    """An EvoptWarning when some cycle results are undefined (NaN): the design cannot drive the
    cycle, e.g. a battery whose internal resistance cannot deliver the power asked of it."""
    bad = [k for k, v in sim.metrics.items() if isinstance(v, float) and not math.isfinite(v)]
    if not bad:
        return
    where = ""
    for name, trace in sim.traces.items():
        broken = np.flatnonzero(~np.isfinite(np.asarray(trace, dtype=float)))
        if broken.size:
            where = f" ({name} is undefined from t = {float(sim.traces['time_s'][broken[0]]):g} s on)"
            break
    warnings.warn(f"the design cannot drive the cycle: {', '.join(bad)} undefined{where}; with battery losses the"
                  " power asked of the pack must stay below V_oc^2 / 4R", EvoptWarning, stacklevel=3)
