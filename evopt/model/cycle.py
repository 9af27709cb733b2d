"""The vehicle, motor, inverter and battery model of the paper's Section 2, written once in CasADi.

Every numeric evaluation (simulation, DIRECT, batches, plots) and every IPOPT formulation is
built from :func:`expressions`; only the min/max operators differ: :class:`Exact` uses
``fmin``/``fmax``/``mmax``, :class:`Smooth` their smooth approximations of a width in watts.
Conventions: docs/model.md.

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
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .ops import Exact
from .vehicle import G_MS2, Vehicle

TRACE_KEYS = (
    "time_s", "speed_ms", "accel_ms2", "f_roll_n", "f_aero_n", "f_grade_n", "f_inert_n",
    "f_trac_n", "p_mech_w", "torque_nm", "omega_rad_s", "p_loss_w", "demand_w", "p_out_w",
    "p_dc_w", "p_batt_w", "current_a", "soc", "distance_km", "p_regen_w",
)
METRIC_KEYS = (
    "distance_km", "energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw",
    "soc_end", "mass_kg", "perf_power_kw", "regen_wh",
)


def expressions(vehicle: Vehicle, e_bat_kwh, p_max_kw, m_load_kg, ops=Exact) -> dict:
    """Per-step traces (column vectors) and cycle results as CasADi expressions of the design."""
    spec = vehicle.problem.spec
    st = vehicle.steps
    v = ca.DM(st["speed_ms"])
    a = ca.DM(st["accel_ms2"])
    dt = ca.DM(st["dt_s"])
    sin_theta = ca.DM(st["sin_theta"])
    radius = spec.vehicle.wheel_radius_m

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
    chain = power_chain(spec, ops, demand, p_max_kw)
    p_out, p_dc, p_batt, p_regen = chain["p_out_w"], chain["p_dc_w"], chain["p_batt_w"], chain["p_regen_w"]
    aux = spec.powertrain.aux_power_w
    v_nom = spec.battery.nominal_voltage_v
    current = (p_batt + aux) / v_nom  # eq. 11
    q_ah = e_bat_kwh * spec.battery.usable_fraction * 1000 / v_nom  # eq. 13
    soc = spec.battery.soc_initial - ca.cumsum(current * dt) / (3600 * q_ah)  # eq. 12
    energy_wh = ca.dot(p_batt + aux, dt) / 3600  # eq. 15 (with eq. 14's max inside p_batt)
    traces = {
        "time_s": ca.DM(st["time_s"]), "speed_ms": v, "accel_ms2": a, "f_roll_n": f_roll,
        "f_aero_n": f_aero, "f_grade_n": f_grade, "f_inert_n": f_inert, "f_trac_n": f_trac,
        "p_mech_w": p_mech, "torque_nm": torque, "omega_rad_s": omega, "p_loss_w": p_loss,
        "demand_w": demand, "p_out_w": p_out, "p_dc_w": p_dc, "p_batt_w": p_batt,
        "current_a": current, "soc": soc, "p_regen_w": p_regen,
        "distance_km": ca.DM(_cumulative_km(st["speed_ms"], st["time_s"])),
    }
    regen_wh = ca.dot(p_regen, dt) / 3600 if spec.regen.enabled else 0 * e_bat_kwh
    metrics = cycle_metrics(vehicle, e_bat_kwh, m, energy_wh, ops.max_all(demand), ops.max_all(p_out), regen_wh)
    return {"traces": traces, "metrics": metrics}


def power_chain(spec, ops, demand_w, p_max_kw) -> dict:
    """Eqs. 9-14 at every step, from the demand [W]: motor output, DC power, battery power and
    recuperated power [W]. Written once for the CasADi model and the batch evaluator's numpy
    per-step path (``ops``: :class:`~evopt.model.ops.Exact`, ``Smooth``, ... or ``NumpyExact``)."""
    eta = spec.powertrain.inverter_efficiency
    p_out = ops.min(demand_w, 1000 * p_max_kw)  # eq. 9
    p_out_pos = ops.pos(p_out)
    p_dc = p_out_pos / eta + eta * (p_out - p_out_pos)  # eq. 10; braking power passes the inverter the other way
    p_batt = ops.pos(p_dc)  # eq. 14: no regeneration, only discharge
    regen = spec.regen
    if regen.enabled:  # (module docstring)
        generated = ops.min_regen(ops.pos_regen(-p_dc), eta * 1000 * p_max_kw)  # the motor brakes at most at P_max
        p_regen = ops.min_regen(regen.efficiency * generated, 1000 * regen.max_charge_power_kw)
        p_batt = p_batt - p_regen
    else:
        p_regen = 0 * demand_w
    return {"p_out_w": p_out, "p_dc_w": p_dc, "p_batt_w": p_batt, "p_regen_w": p_regen}


def cycle_metrics(vehicle: Vehicle, e_bat_kwh, mass_kg, energy_wh, peak_demand_w, peak_out_w, regen_wh) -> dict:
    """The cycle results (METRIC_KEYS) from the cycle's sums: eqs. 15-18 and the end SoC, for
    CasADi expressions and numpy arrays alike."""
    battery = vehicle.problem.spec.battery
    distance_km = vehicle.problem.cycle.distance_km  # eq. 16
    usable_wh = e_bat_kwh * battery.usable_fraction * 1000
    spec_wh_km = energy_wh / distance_km  # eq. 17
    return {
        "distance_km": distance_km + 0 * e_bat_kwh,
        "energy_wh": energy_wh,
        "spec_wh_per_km": spec_wh_km,
        "range_km": usable_wh / spec_wh_km,  # eq. 18
        "peak_power_kw": peak_demand_w / 1000,
        "peak_out_kw": peak_out_w / 1000,
        "soc_end": battery.soc_initial - energy_wh / usable_wh,  # eqs. 11-13 summed over the cycle
        "mass_kg": mass_kg,
        "perf_power_kw": vehicle.perf_power_w(mass_kg) / 1000,
        "regen_wh": regen_wh,
    }


def _cumulative_km(speed_ms: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """Distance driven by each sample [km] (trapezoid rule, as eq. 16)."""
    return np.concatenate([[0.0], np.cumsum(np.diff(time_s) * (speed_ms[1:] + speed_ms[:-1]) / 2.0)]) / 1000
