"""Property-based tests (hypothesis) of the model over random valid vehicles, cycles and designs.

Vehicles: the Zoe problem with its vehicle, powertrain and battery values drawn from wide
passenger-BEV ranges (RANGES), applied with ``Problem.with_overrides`` so every one is also
validated. Regeneration stays off, as in the paper (eq. 14). Cycles: short random speed traces
written as CSV and read by ``evopt.cycles.parse_cycle_csv``. Designs: battery, motor and payload
within (a little beyond) the paper's bounds.

The smooth model's bound against the exact one (model.Smooth's documented per-operator bounds,
composed through eqs. 9, 10 and 14; w is the width in W, eta the inverter efficiency):

    p_out_s = smin(demand, P)      in [p_out - w/2, p_out]              (smin underestimates)
    g(x) = eta x + (1/eta - eta) pos(x) is p_dc as a function of p_out: increasing, slopes eta, 1/eta
    g_s(x) - g(x) = (1/eta - eta) (spos(x) - pos(x))  in [0, (1/eta - eta) w/2]
    => p_dc_s - p_dc = [g_s(x_s) - g(x_s)] + [g(x_s) - g(x)]  in [-w/(2 eta), (1/eta - eta) w/2]
    p_batt_s - p_batt = [spos(y_s) - pos(y_s)] + [pos(y_s) - pos(y)]   (pos is monotone, 1-Lipschitz)
                      in [-w/(2 eta), w/2 (1 + 1/eta - eta)]
    energy_s - energy = sum_k (p_batt_s - p_batt)_k dt_k / 3600, so per step dt_k/3600 times that.

The difference is NOT one-signed: where the motor runs at exactly P_max, smin takes w/2 off the
output and the smooth energy is below the exact one by w/(2 eta) per second
(test_smooth_lower_bound_is_attained). Both ends are linear in w, so the bound goes to zero with
the width (test_smooth_converges_to_exact_as_width_shrinks).
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from evopt import load_problem, load_shipped, shipped_cycles
from evopt.inputs.cycles import parse_cycle_csv
from evopt.model.cycle import expressions
from evopt.model.ops import Smooth
from evopt.model.simulator import Simulator
from evopt.model.vehicle import G_MS2, Vehicle

from .conftest import ZOE

BASE = load_problem(ZOE)
SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# physical ranges of passenger battery-electric cars, wide on purpose (the Zoe sits inside)
RANGES = {
    "vehicle.curb_mass_kg": (1000.0, 2600.0),
    "vehicle.battery_mass_kg": (150.0, 700.0),
    "vehicle.battery_capacity_kwh": (30.0, 110.0),
    "vehicle.frontal_area_m2": (1.8, 3.2),
    "vehicle.drag_coefficient": (0.2, 0.45),
    "vehicle.rolling_resistance": (0.006, 0.02),
    "vehicle.wheel_radius_m": (0.28, 0.40),
    "vehicle.air_density_kg_m3": (1.1, 1.3),
    "powertrain.friction_loss_w": (0.0, 1000.0),
    "powertrain.copper_loss_w_per_nm2": (0.0, 5e-3),
    "powertrain.iron_loss_w_s2_per_rad2": (0.0, 5e-5),
    "powertrain.inverter_efficiency": (0.85, 1.0),
    "powertrain.aux_power_w": (100.0, 2000.0),  # > 0: every car draws some, and so energy > 0
    "battery.nominal_voltage_v": (200.0, 800.0),
    "battery.usable_fraction": (0.7, 1.0),
    "battery.soc_initial": (0.5, 1.0),
}


def _floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


vehicles = st.fixed_dictionaries({k: _floats(lo, hi) for k, (lo, hi) in RANGES.items()})
designs = st.tuples(_floats(20.0, 150.0), _floats(20.0, 500.0), _floats(0.0, 600.0))  # E [kWh], P [kW], m [kg]


@st.composite
def cycles(draw, max_decel_ms2: float = 3.0, with_grade: bool = True):
    """A short random trace: time steps of 0.2-3 s, accelerations in [-max_decel, 3] m/s^2."""
    n = draw(st.integers(3, 40))
    dts = draw(st.lists(_floats(0.2, 3.0), min_size=n - 1, max_size=n - 1))
    slopes = draw(st.lists(_floats(-max_decel_ms2, 3.0), min_size=n - 1, max_size=n - 1))
    time_s = [float(t) for t in np.concatenate([[0.0], np.cumsum(dts)])]
    speed = [draw(_floats(0.0, 20.0))]  # m/s
    for dt, slope in zip(dts, slopes):
        speed.append(min(max(speed[-1] + slope * dt, 0.0), 45.0))  # clipping keeps slope >= -max_decel
    assume(max(speed) > 0.1)
    assume(float(np.trapezoid(speed, time_s)) >= 1.0)  # evopt needs at least 1 m for a consumption per km
    grade = draw(st.lists(_floats(-0.08, 0.08), min_size=n, max_size=n)) if with_grade and draw(st.booleans()) else None
    header = "time_s,speed_kmh" + (",grade" if grade else "")
    rows = [f"{t!r},{v * 3.6!r}" + (f",{grade[k]!r}" if grade else "") for k, (t, v) in enumerate(zip(time_s, speed))]
    return parse_cycle_csv("\n".join(["# hypothesis", header, *rows]) + "\n", source_name="hypothesis.csv", name="random")


def make_problem(values: dict, cycle=None):
    problem = BASE.with_overrides(values)
    return dataclasses.replace(problem, cycle=cycle) if cycle is not None else problem


def kg_per_kwh(problem) -> float:
    v = problem.spec.vehicle
    return v.battery_mass_kg / v.battery_capacity_kwh


def energy_bound_wh(problem, width_w: float) -> tuple[float, float]:
    """[lower, upper] of smooth - exact energy [Wh] (derivation in the module docstring)."""
    eta = problem.spec.powertrain.inverter_efficiency
    hours = float(np.sum(Vehicle(problem).steps["dt_s"])) / 3600
    return -width_w / (2 * eta) * hours, width_w / 2 * (1 + 1 / eta - eta) * hours


def smooth_metrics(problem, design, width_w: float) -> dict[str, float]:
    ex = expressions(Vehicle(problem), *map(float, design), ops=Smooth(width_w))["metrics"]
    return {k: float(v) for k, v in ex.items()}


@SETTINGS
@given(vehicles, cycles(), designs)
def test_metrics_finite_and_non_negative(values, cycle, design):
    problem = make_problem(values, cycle)
    m = Simulator(problem).metrics(*design)
    aux_wh = problem.spec.powertrain.aux_power_w * float(np.sum(Vehicle(problem).steps["dt_s"])) / 3600
    for key in ("energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw", "soc_end", "perf_power_kw"):
        assert math.isfinite(m[key]), key
    assert m["energy_wh"] >= aux_wh * (1 - 1e-12)  # no regeneration: the battery only discharges
    assert m["spec_wh_per_km"] >= 0
    assert m["range_km"] > 0
    assert m["soc_end"] <= problem.spec.battery.soc_initial
    assert m["peak_out_kw"] <= design[1] * (1 + 1e-12)  # eq. 9 clips at P_max
    assert m["mass_kg"] == pytest.approx(Vehicle(problem).mass_kg(design[0], design[2]), rel=1e-12)


@SETTINGS
@given(vehicles, st.data())
def test_consumption_grows_with_payload_on_gentle_cycles(values, data):
    # A theorem of the model when no deceleration exceeds what rolling resistance gives
    # (a >= -mu g, no grade): then dF/dm = mu g + a >= 0 and F >= 0 at every step, so demand,
    # P_out (eq. 9), P_dc (eq. 10) and the battery power (eq. 14) are non-decreasing in m.
    # Harder braking can make one step's demand fall with mass; the shipped cycles are checked
    # separately below.
    problem = make_problem(values)
    mu = problem.spec.vehicle.rolling_resistance
    cycle = data.draw(cycles(max_decel_ms2=0.95 * mu * G_MS2, with_grade=False))
    e_bat, p_max, m1 = data.draw(designs)
    m2 = m1 + data.draw(_floats(0.5, 300.0))
    sim = Simulator(dataclasses.replace(problem, cycle=cycle))
    lo, hi = sim.metrics(e_bat, p_max, m1), sim.metrics(e_bat, p_max, m2)
    assert hi["spec_wh_per_km"] >= lo["spec_wh_per_km"] * (1 - 1e-12)
    assert hi["mass_kg"] > lo["mass_kg"]


_SHIPPED_SIMULATORS = {name: Simulator(dataclasses.replace(BASE, cycle=load_shipped(name))) for name in shipped_cycles()}


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(shipped_cycles()), designs, _floats(0.5, 300.0))
def test_consumption_grows_with_payload_on_shipped_cycles(name, design, extra_kg):
    e_bat, p_max, m1 = design
    sim = _SHIPPED_SIMULATORS[name]
    lo, hi = sim.metrics(e_bat, p_max, m1), sim.metrics(e_bat, p_max, m1 + extra_kg)
    assert hi["spec_wh_per_km"] > lo["spec_wh_per_km"]
    assert hi["range_km"] < lo["range_km"]


@SETTINGS
@given(vehicles, cycles(), designs, _floats(0.5, 50.0))
def test_range_grows_with_battery_at_fixed_total_mass(values, cycle, design, extra_kwh):
    problem = make_problem(values, cycle)
    e1, p_max, _ = design
    k = kg_per_kwh(problem)
    m1 = extra_kwh * k + design[2]  # enough payload to trade for the extra battery
    e2, m2 = e1 + extra_kwh, m1 - k * extra_kwh
    sim = Simulator(problem)
    a, b = sim.metrics(e1, p_max, m1), sim.metrics(e2, p_max, m2)
    assert b["mass_kg"] == pytest.approx(a["mass_kg"], rel=1e-12)
    # same mass, same traces: the energy per km is unchanged and the range scales with E (eq. 18)
    assert b["spec_wh_per_km"] == pytest.approx(a["spec_wh_per_km"], rel=1e-9)
    assert b["range_km"] > a["range_km"]
    assert b["range_km"] / a["range_km"] == pytest.approx(e2 / e1, rel=1e-9)


@SETTINGS
@given(vehicles, cycles(), designs, st.floats(-2.0, 4.0))
def test_smooth_energy_within_its_bound_of_exact(values, cycle, design, log10_width):
    problem = make_problem(values, cycle)
    width = 10.0**log10_width
    exact = Simulator(problem).metrics(*design)
    smooth = smooth_metrics(problem, design, width)
    lower, upper = energy_bound_wh(problem, width)
    diff = smooth["energy_wh"] - exact["energy_wh"]
    tol = 1e-9 * (1 + abs(exact["energy_wh"]))  # rounding in sqrt(a^2 + w^2)
    assert lower - tol <= diff <= upper + tol
    # the peaks (log-sum-exp over n steps: 0 <= max_all - mmax <= w ln n; smin costs up to w/2)
    ln_n = math.log(cycle.n_samples)
    peak = smooth["peak_power_kw"] - exact["peak_power_kw"]
    assert -tol <= peak <= width * ln_n / 1000 + tol
    peak_out = smooth["peak_out_kw"] - exact["peak_out_kw"]
    assert -width / 2000 - tol <= peak_out <= width * ln_n / 1000 + tol


def test_smooth_lower_bound_is_attained():
    # cruise at constant speed with P_max exactly at the demand: every step sits on the kink of
    # min(demand, P_max), where smin is w/2 low, so the smooth energy is below the exact one
    speed = "\n".join(f"{t},72" for t in range(61))
    problem = dataclasses.replace(BASE, cycle=parse_cycle_csv(f"time_s,speed_kmh\n{speed}\n", "cruise.csv", "cruise"))
    sim = Simulator(problem)
    demand_kw = float(sim.simulate(52, 500, 114).traces["demand_w"][0]) / 1000
    width = 10.0
    design = (52.0, demand_kw, 114.0)
    diff = smooth_metrics(problem, design, width)["energy_wh"] - sim.metrics(*design)["energy_wh"]
    lower, _ = energy_bound_wh(problem, width)
    assert diff < 0
    assert diff == pytest.approx(lower, rel=1e-3)  # spos adds only w^2 / (8 p) on a p of kW


@pytest.mark.parametrize("p_max_kw", [60.0, 110.0, 300.0])  # clipped often, at the paper's optimum, never
def test_smooth_converges_to_exact_as_width_shrinks(zoe, p_max_kw):
    design = (52.0, p_max_kw, 114.0)
    exact = Simulator(zoe).metrics(*design)["energy_wh"]
    diffs = []
    for width in (1e3, 1e2, 1e1, 1.0, 1e-1, 1e-2, 1e-3):
        diff = smooth_metrics(zoe, design, width)["energy_wh"] - exact
        lower, upper = energy_bound_wh(zoe, width)
        assert lower - 1e-9 <= diff <= upper + 1e-9
        diffs.append(abs(diff))
    assert diffs[-1] < 1e-3  # Wh, on about 3 kWh
    assert diffs[-1] < 1e-5 * diffs[0]
