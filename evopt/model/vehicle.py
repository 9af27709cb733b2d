"""Numeric constants of one case's physics: masses, motor losses, drag, the performance point."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..inputs.case import Case

G_MS2 = 9.81  # paper, Section 2.1


@dataclass(frozen=True, eq=False)
class Vehicle:
    """Numeric constants of one problem's physics, derived once from its spec and cycle."""

    problem: Case

    @cached_property
    def steps(self) -> dict[str, np.ndarray]:
        if self.problem.is_mix:  # the mass and performance point need no cycle; the steps do
            raise ValueError("a mix has one set of steps per cycle: use Vehicle(p) for p in problem.per_cycle()")
        c = self.problem.cycle
        return {
            "time_s": c.time_s,
            "speed_ms": c.speed_ms,
            "accel_ms2": np.gradient(c.speed_ms, c.time_s),  # central differences (docs/model.md)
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
        """Steady climb at the performance point."""
        s, r = self.problem.spec, self.problem.spec.requirements
        theta = np.arctan(r.perf_grade)
        v = r.perf_speed_kmh / 3.6
        f = mass_kg * G_MS2 * (s.vehicle.rolling_resistance * np.cos(theta) + np.sin(theta)) + self.aero_n(v)
        radius = s.vehicle.wheel_radius_m
        return f * v + self.motor_loss_w(f * radius, v / radius)

    def aero_n(self, v_ms):
        v = self.problem.spec.vehicle
        return 0.5 * v.air_density_kg_m3 * v.drag_coefficient * v.frontal_area_m2 * v_ms**2  # eq. 2

