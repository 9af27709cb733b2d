"""The vehicle, motor, inverter and battery model of the paper's Section 2, written once in CasADi.

Every numeric evaluation (simulation, DIRECT, batches, plots) and every IPOPT formulation is
built from :func:`expressions`; only the min/max operators differ: :class:`Exact` uses
``fmin``/``fmax``/``mmax``, :class:`Smooth` their smooth approximations of a width in watts.
Conventions: design.md section 1.

Regenerative braking (``[regen] enabled = true``; off in the paper, eq. 14). Where the motor
brakes (P_out < 0; the demand already nets the motor losses off the braking power) the DC side
sees ``eta_inv * P_out`` (eq. 10 run backwards). Of that, the motor can generate at most
``eta_inv * P_max`` (``|P_out| <= P_max``, as eq. 9 caps traction), the battery receives the share
``regen.efficiency`` (the rest: blending with the friction brakes, charging and wiring losses),
and at most ``regen.max_charge_power_kw`` (the pack's charge limit, applied to the recuperated
power before the auxiliaries are taken off it). The battery power is then
``max(P_dc, 0) - recuperated`` and the SoC, energy, Wh/km and range follow from it as in eqs.
11-18 (energy and consumption are net of what is recuperated). ``regen_wh`` is the energy
recuperated over the cycle; the trace ``p_regen_w`` the recuperated power.

Several cycles (``[cycle] mix``): :func:`mix_expressions` runs :func:`expressions` on each cycle
(each from ``battery.soc_initial``) and :func:`combine_cycles` combines the results: the weighted
mix of Wh/km (consumption and OPEX), the binding (smallest) range over the cycles the range
requirement holds on, the largest peak demand and output, the smallest end SoC; the per-cycle
results are kept under ``key[cycle]`` (e.g. ``range_km[udds]``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
from scipy.integrate import cumulative_trapezoid

from .problem import Problem

G_MS2 = 9.81  # paper, Section 2.1
TRACE_KEYS = (
    "time_s", "speed_ms", "accel_ms2", "f_roll_n", "f_aero_n", "f_grade_n", "f_inert_n",
    "f_trac_n", "p_mech_w", "torque_nm", "omega_rad_s", "p_loss_w", "demand_w", "p_out_w",
    "p_dc_w", "p_batt_w", "current_a", "soc", "distance_km", "p_regen_w",
)
METRIC_KEYS = (
    "distance_km", "energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw",
    "soc_end", "mass_kg", "perf_power_kw", "regen_wh",
)


class Exact:
    """The model's own min/max: what DIRECT, grids and every reported number use."""

    @staticmethod
    def pos(a):  # (a)_+ = max(a, 0)
        return ca.fmax(a, 0)

    @staticmethod
    def min(a, b):
        return ca.fmin(a, b)

    @staticmethod
    def max_all(v, unit=1.0):
        return ca.mmax(v)

    # the regeneration chain's (.)_+ and min (model.expressions); the same operators here, a
    # formulation that needs a one-sided bound there overrides them
    pos_regen = pos
    min_regen = min


@dataclass(frozen=True)
class Smooth:
    """Smooth min/max of width ``width_w`` [W] (a number or a CasADi symbol).

    Bounds against :class:`Exact`: 0 <= pos - (a)_+ <= w/2, 0 <= min - smin <= w/2,
    0 <= max_all - mmax <= w ln(n)  (max_all(v, unit): of width w * unit, for v in other units).
    """

    width_w: object

    def pos(self, a):
        return 0.5 * (a + ca.sqrt(a * a + self.width_w**2))

    def min(self, a, b):
        d = a - b
        return 0.5 * (a + b - ca.sqrt(d * d + self.width_w**2))

    def max_all(self, v, unit=1.0):
        width = self.width_w * unit
        shift = ca.mmax(v)  # the log-sum-exp's gradient does not depend on the shift
        return shift + width * ca.log(ca.sum1(ca.exp((v - shift) / width)))

    def pos_regen(self, a):
        return self.pos(a)

    def min_regen(self, a, b):
        return self.min(a, b)


@dataclass(frozen=True, eq=False)
class Vehicle:
    """Numeric constants of one problem's physics, derived once from its spec and cycle."""

    problem: Problem

    @cached_property
    def steps(self) -> dict[str, np.ndarray]:
        if self.problem.is_mix:  # the mass and performance point need no cycle; the steps do
            raise ValueError("a mix has one set of steps per cycle: use Vehicle(p) for p in problem.per_cycle()")
        c = self.problem.cycle
        return {
            "time_s": c.time_s,
            "speed_ms": c.speed_ms,
            "accel_ms2": np.gradient(c.speed_ms, c.time_s),  # design.md: central differences
            "dt_s": np.gradient(c.time_s),
            "sin_theta": np.sin(np.arctan(c.grade)),
        }

    @property
    def empty_mass_kg(self) -> float:
        v = self.problem.spec.vehicle
        return v.curb_mass_kg - v.battery_mass_kg

    @property
    def kg_per_kwh(self) -> float:
        v = self.problem.spec.vehicle
        return v.battery_mass_kg / v.battery_capacity_kwh

    def mass_kg(self, e_bat_kwh, m_load_kg):
        return self.empty_mass_kg + self.kg_per_kwh * e_bat_kwh + m_load_kg  # eq. 1 text: m0 + m_bat + m_load

    def motor_loss_w(self, torque_nm, omega_rad_s):
        p = self.problem.spec.powertrain
        return p.friction_loss_w + p.copper_loss_w_per_nm2 * torque_nm**2 + p.iron_loss_w_s2_per_rad2 * omega_rad_s**2  # eq. 8

    def perf_power_w(self, mass_kg):
        """Steady climb at the performance point (design.md section 1)."""
        s, r = self.problem.spec, self.problem.spec.requirements
        theta = np.arctan(r.perf_grade)
        v = r.perf_speed_kmh / 3.6
        f = mass_kg * G_MS2 * (s.vehicle.rolling_resistance * np.cos(theta) + np.sin(theta)) + self.aero_n(v)
        radius = s.vehicle.wheel_radius_m
        return f * v + self.motor_loss_w(f * radius, v / radius)

    def aero_n(self, v_ms):
        v = self.problem.spec.vehicle
        return 0.5 * v.air_density_kg_m3 * v.drag_coefficient * v.frontal_area_m2 * v_ms**2  # eq. 2


def expressions(vehicle: Vehicle, e_bat_kwh, p_max_kw, m_load_kg, ops=Exact) -> dict:
    """Per-step traces (column vectors) and cycle results as CasADi expressions of the design."""
    spec = vehicle.problem.spec
    st = vehicle.steps
    v = ca.DM(st["speed_ms"])
    a = ca.DM(st["accel_ms2"])
    dt = ca.DM(st["dt_s"])
    sin_theta = ca.DM(st["sin_theta"])
    radius = spec.vehicle.wheel_radius_m
    eta = spec.powertrain.inverter_efficiency

    m = vehicle.mass_kg(e_bat_kwh, m_load_kg)
    f_roll = spec.vehicle.rolling_resistance * m * G_MS2 * ca.DM.ones(v.numel())  # eq. 1
    f_aero = ca.DM(vehicle.aero_n(st["speed_ms"]))  # eq. 2
    f_grade = m * G_MS2 * sin_theta  # eq. 3
    f_inert = m * a  # eq. 4
    f_trac = f_roll + f_aero + f_grade + f_inert  # eq. 5
    p_mech = f_trac * v  # eq. 6
    torque = f_trac * radius  # eq. 7, as P_mech / omega (defined at standstill)
    omega = v / radius
    p_loss = vehicle.motor_loss_w(torque, omega)  # eq. 8
    demand = p_mech + p_loss
    p_out = ops.min(demand, 1000 * p_max_kw)  # eq. 9
    p_out_pos = ops.pos(p_out)
    p_dc = p_out_pos / eta + eta * (p_out - p_out_pos)  # eq. 10; braking power passes the inverter the other way
    p_batt = ops.pos(p_dc)  # eq. 14: no regeneration, only discharge
    regen = spec.regen
    if regen.enabled:  # (module docstring)
        generated = ops.min_regen(ops.pos_regen(-p_dc), eta * 1000 * p_max_kw)  # the motor brakes at most at P_max
        p_regen = ops.min_regen(regen.efficiency * generated, 1000 * regen.max_charge_power_kw)
        p_batt = p_batt - p_regen
    else:
        p_regen = ca.DM.zeros(v.numel())
    aux = spec.powertrain.aux_power_w
    v_nom = spec.battery.nominal_voltage_v
    current = (p_batt + aux) / v_nom  # eq. 11
    usable_wh = e_bat_kwh * spec.battery.usable_fraction * 1000
    q_ah = usable_wh / v_nom  # eq. 13
    soc = spec.battery.soc_initial - ca.cumsum(current * dt) / (3600 * q_ah)  # eq. 12
    energy_wh = ca.dot(p_batt + aux, dt) / 3600  # eq. 15 (with eq. 14's max inside p_batt)
    distance_km = vehicle.problem.cycle.distance_km  # eq. 16
    spec_wh_km = energy_wh / distance_km  # eq. 17
    traces = {
        "time_s": ca.DM(st["time_s"]), "speed_ms": v, "accel_ms2": a, "f_roll_n": f_roll,
        "f_aero_n": f_aero, "f_grade_n": f_grade, "f_inert_n": f_inert, "f_trac_n": f_trac,
        "p_mech_w": p_mech, "torque_nm": torque, "omega_rad_s": omega, "p_loss_w": p_loss,
        "demand_w": demand, "p_out_w": p_out, "p_dc_w": p_dc, "p_batt_w": p_batt,
        "current_a": current, "soc": soc, "p_regen_w": p_regen,
        "distance_km": ca.DM(cumulative_trapezoid(st["speed_ms"], st["time_s"], initial=0) / 1000),
    }
    regen_wh = ca.dot(p_regen, dt) / 3600 if regen.enabled else 0 * e_bat_kwh
    metrics = {
        "distance_km": distance_km + 0 * e_bat_kwh,
        "energy_wh": energy_wh,
        "spec_wh_per_km": spec_wh_km,
        "range_km": usable_wh / spec_wh_km,  # eq. 18
        "peak_power_kw": ops.max_all(demand) / 1000,
        "peak_out_kw": ops.max_all(p_out) / 1000,
        "soc_end": spec.battery.soc_initial - energy_wh / usable_wh,  # eqs. 11-13 summed over the cycle
        "mass_kg": m,
        "perf_power_kw": vehicle.perf_power_w(m) / 1000,
        "regen_wh": regen_wh,
    }
    return {"traces": traces, "metrics": metrics}


# the per-cycle results a mix keeps, as "key[cycle]" (model docstring)
CYCLE_METRIC_KEYS = (
    "distance_km", "energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw", "soc_end", "regen_wh",
)


def cycle_key(key: str, cycle_name: str) -> str:
    """The name of one cycle's result in a mix's metrics: ``range_km[udds]``."""
    return f"{key}[{cycle_name}]"


def metric_keys(problem: Problem) -> tuple[str, ...]:
    """The keys of a problem's metrics: METRIC_KEYS, and for a mix the per-cycle results too."""
    if not problem.is_mix:
        return METRIC_KEYS
    return METRIC_KEYS + tuple(cycle_key(k, n) for n in problem.cycle_names for k in CYCLE_METRIC_KEYS)


def combine_cycles(problem: Problem, per_cycle: list[dict], largest) -> dict:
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
    w = problem.cycle_weights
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


def mix_expressions(problem: Problem, e_bat_kwh, p_max_kw, m_load_kg, ops=Exact) -> dict:
    """:func:`expressions` on each cycle of the problem (``parts``) and the combined ``metrics``.

    For a single-cycle problem the metrics are that cycle's own, unchanged.
    """
    parts = [expressions(Vehicle(sub), e_bat_kwh, p_max_kw, m_load_kg, ops) for sub in problem.per_cycle()]
    if not problem.is_mix:
        return {"metrics": parts[0]["metrics"], "parts": parts}

    def largest(values, unit):
        return ops.max_all(ca.vertcat(*values), unit)

    return {"metrics": combine_cycles(problem, [p["metrics"] for p in parts], largest), "parts": parts}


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

    def __init__(self, problem: Problem):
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


def simulate(problem: Problem, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> Simulation:
    """Drive one design over the problem's cycle(s) (exact model)."""
    return Simulator(problem).simulate(e_bat_kwh, p_max_kw, m_load_kg)
