"""Numeric constants of one case's physics: masses, the drive shaft, drag, the performance point."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..inputs.case import Case

G_MS2 = 9.81  # paper, Section 2.1 (the default of vehicle.gravity_m_s2)


@dataclass(frozen=True, eq=False)
class Vehicle:
    """Numeric constants of one problem's physics, derived once from its spec and cycle."""

    problem: Case

    @cached_property
    def steps(self) -> dict[str, np.ndarray]:
        """Per-step speed, acceleration, duration and grade (model.acceleration)."""
        if self.problem.is_mix:  # the mass and performance point need no cycle; the steps do
            raise ValueError("a mix has one set of steps per cycle: use Vehicle(p) for p in problem.per_cycle()")
        c = self.problem.cycle
        if self.problem.spec.model.acceleration == "backward":  # FASTSim: step i covers (t[i-1], t[i]]
            dt = np.diff(c.time_s)
            return {
                "time_s": c.time_s,
                "speed_ms": np.concatenate([c.speed_ms[:1], 0.5 * (c.speed_ms[:-1] + c.speed_ms[1:])]),
                "accel_ms2": np.concatenate([[0.0], np.diff(c.speed_ms) / dt]),
                "dt_s": np.concatenate([[0.0], dt]),  # sample 0 starts the cycle: an empty step
                "sin_theta": np.sin(np.arctan(c.grade)),
            }
        return {
            "time_s": c.time_s,
            "speed_ms": c.speed_ms,
            "accel_ms2": np.gradient(c.speed_ms, c.time_s),  # central differences (docs/model.md)
            "dt_s": np.gradient(c.time_s),
            "sin_theta": np.sin(np.arctan(c.grade)),
        }

    @property
    def gravity_m_s2(self) -> float:
        return self.problem.spec.vehicle.gravity_m_s2

    @property
    def empty_mass_kg(self) -> float:
        v = self.problem.spec.vehicle
        return v.curb_mass_kg - v.battery_mass_kg

    @property
    def kg_per_kwh(self) -> float:
        v = self.problem.spec.vehicle
        return v.battery_mass_kg / v.battery_capacity_kwh

    @property
    def rotating_mass_kg(self) -> float:
        """Equivalent mass of the wheels and the rotor (through the gear ratio): I / r²."""
        s = self.problem.spec
        t = s.transmission
        inertia = s.vehicle.wheel_inertia_kg_m2 + t.motor_inertia_kg_m2 * t.gear_ratio**2
        return inertia / s.vehicle.wheel_radius_m**2

    def mass_kg(self, e_bat_kwh, m_load_kg):
        return self.empty_mass_kg + self.kg_per_kwh * e_bat_kwh + m_load_kg  # eq. 1 text: m0 + m_bat + m_load

    def motor_loss_w(self, torque_nm, omega_rad_s):
        p = self.problem.spec.powertrain
        return p.friction_loss_w + p.copper_loss_w_per_nm2 * torque_nm**2 + p.iron_loss_w_s2_per_rad2 * omega_rad_s**2  # eq. 8

    def shaft(self, f_wheel_n, v_ms, pos) -> dict:
        """Wheel force [N] and speed [m/s] -> wheel power, motor-shaft torque, speed and power, the
        eq. 8 losses at the shaft and the demand (shaft power + losses) [W]. ``pos`` is (.)_+.

        Through a transmission (gear ratio G, efficiency eta_t, both directions as FASTSim): the
        shaft force is f / eta_t driving and f eta_t braking, torque = shaft force x r / G (defined
        at standstill), omega = G v / r."""
        s = self.problem.spec
        radius = s.vehicle.wheel_radius_m
        p_wheel = f_wheel_n * v_ms  # eq. 6
        t = s.transmission
        if not t.active:  # the paper: the motor drives the wheels directly
            torque, omega, p_shaft = f_wheel_n * radius, v_ms / radius, p_wheel  # eq. 7, as P_mech / omega
        else:
            f_pos = pos(f_wheel_n)
            f_shaft = f_pos / t.efficiency + t.efficiency * (f_wheel_n - f_pos)
            torque, omega, p_shaft = f_shaft * radius / t.gear_ratio, t.gear_ratio * v_ms / radius, f_shaft * v_ms
        p_loss = self.motor_loss_w(torque, omega)  # eq. 8
        return {"p_mech_w": p_wheel, "p_shaft_w": p_shaft, "torque_nm": torque, "omega_rad_s": omega,
                "p_loss_w": p_loss, "demand_w": p_shaft + p_loss}

    def perf_power_w(self, mass_kg):
        """Steady climb at the performance point: the demand at the motor (the paper's convention)."""
        s, r = self.problem.spec, self.problem.spec.requirements
        theta = np.arctan(r.perf_grade)
        v = r.perf_speed_kmh / 3.6
        f = mass_kg * self.gravity_m_s2 * (s.vehicle.rolling_resistance * np.cos(theta) + np.sin(theta)) + self.aero_n(v)
        return self.shaft(f, v, lambda a: a)["demand_w"]  # climbing: the force is positive

    def aero_n(self, v_ms):
        v = self.problem.spec.vehicle
        return 0.5 * v.air_density_kg_m3 * v.drag_coefficient * v.frontal_area_m2 * v_ms**2  # eq. 2
