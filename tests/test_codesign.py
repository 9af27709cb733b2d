"""Co-design: dotted decision variables, the acceleration and top-speed requirements, and the
unchanged paper problems."""

import json
import math

import numpy as np
import pytest

from evopt import load_problem, load_solver
from evopt.errors import InputError
from evopt.optimize.sizer import Sizer

from .conftest import ROOT

CODESIGN = ROOT / "problems" / "renault_zoe_codesign.toml"
SALOON = ROOT / "problems" / "performance_saloon.toml"


def forward_accel_time_s(spec, x: dict, dt_s: float = 1e-3) -> float:
    """0 to accel_speed_kmh by explicit Euler steps of dt_s: the motor's torque is its peak
    P_max / omega_base up to the base speed and P_max / omega above it, through the gear."""
    v_body, pt, t = spec.vehicle, spec.powertrain, spec.transmission
    ratio = x.get("transmission.gear_ratio", t.gear_ratio)
    c_d = x.get("vehicle.drag_coefficient", v_body.drag_coefficient)
    mass = (v_body.curb_mass_kg - v_body.battery_mass_kg + v_body.battery_mass_kg / v_body.battery_capacity_kwh
            * x["battery_capacity_kwh"] + x["payload_kg"])
    r = v_body.wheel_radius_m
    m_eff = mass + (v_body.wheel_inertia_kg_m2 + t.motor_inertia_kg_m2 * ratio**2) / r**2
    p_w, omega_base = 1000 * x["peak_power_kw"], pt.base_speed_rpm * 2 * math.pi / 60
    v_end, v, time_s = spec.requirements.accel_speed_kmh / 3.6, 0.0, 0.0
    while True:
        omega = ratio * v / r
        torque = min(p_w / omega_base, p_w / omega) if omega > 0 else p_w / omega_base
        force = torque * ratio * t.efficiency / r
        road = v_body.rolling_resistance * mass * v_body.gravity_m_s2 + 0.5 * v_body.air_density_kg_m3 * c_d * v_body.frontal_area_m2 * v * v
        v_next = v + dt_s * (force - road) / m_eff
        if v_next >= v_end:
            return time_s + dt_s * (v_end - v) / (v_next - v)
        v, time_s = v_next, time_s + dt_s


@pytest.mark.parametrize("path,design", [
    (CODESIGN, [70.0, 120.0, 8.0, 0.30]),
    (CODESIGN, [55.0, 150.0, 12.0, 0.25]),
    (SALOON, [120.0, 320.0, 9.5]),
    (SALOON, [140.0, 250.0, 6.0]),
])
def test_acceleration_matches_a_1_ms_forward_simulation(path, design):
    problem = load_problem(path)
    model_s = float(problem.evaluator.evaluate(np.array([design])).metrics["accel_time_s"][0])
    x = problem.full_x(design)
    assert model_s == pytest.approx(forward_accel_time_s(problem.spec, x), rel=5e-3)


def test_binding_acceleration_is_met_by_the_constrained_optimum():
    r = Sizer(load_problem(SALOON)).solve("constrained")
    accel = r.constraints["accel"]
    assert r.success and accel.active and accel.multiplier > 1000  # EUR per second
    assert abs(accel.margin) <= 1e-6 * accel.limit
    assert r.metrics["accel_time_s"] <= 4.5 * (1 + 1e-6)


def test_top_speed_requirement_sets_the_motor_when_it_is_demanding():
    problem = load_problem(SALOON, ["requirements.top_speed_kmh=300", "powertrain.max_speed_rpm=30000"])
    r = Sizer(problem).solve("constrained")
    top = r.constraints["top_speed"]
    assert r.success and top.active and top.multiplier > 0
    assert r.x["peak_power_kw"] == pytest.approx(r.metrics["top_speed_power_kw"], rel=1e-6)


def test_result_x_holds_every_decision_variable_by_key():
    problem = load_problem(CODESIGN)
    r = Sizer(problem).solve("constrained")
    assert set(problem.decision_names) <= set(r.x)
    assert 5.0 <= r.x["transmission.gear_ratio"] <= 14.0
    # CAPEX includes the drag coefficient's price: EUR per unit of change from the file's 0.3
    rate = problem.spec.variable_costs.rates["vehicle.drag_coefficient"]
    capex = 120 * r.x["battery_capacity_kwh"] + 570 * r.x["peak_power_kw"] + rate * (r.x["vehicle.drag_coefficient"] - 0.3)
    assert r.capex_eur == pytest.approx(capex, rel=1e-12)


@pytest.mark.parametrize("k", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_one_and_two_variables_solve_in_every_strategy(k):
    fixed = {1: ["variables.battery_capacity_kwh=70", "variables.peak_power_kw=125"], 2: ["variables.peak_power_kw=125"]}[k]
    problem = load_problem(CODESIGN, fixed + ['variables."vehicle.drag_coefficient"=[0.25, 0.32]']
                           if k == 2 else fixed)
    assert len(problem.decision_names) == 1 + k
    values = {s: Sizer(problem, s).solve("penalty").objective_eur for s in ("direct_ipopt", "ipopt", "grid")}
    assert values["direct_ipopt"] == pytest.approx(values["grid"], rel=5e-4)
    assert values["ipopt"] == pytest.approx(values["grid"], rel=5e-4)


@pytest.mark.parametrize("override,key,hint", [
    ('variables."vehicle.drag_coeficient"=[0.2, 0.3]', 'variables."vehicle.drag_coeficient"', "vehicle.drag_coefficient"),
    ('variables."transmission.gear_ratio"=[0.0, 9.0]', 'variables."transmission.gear_ratio"', "positive"),
    ('variables."transmission.gear_ratio"=9.0', 'variables."transmission.gear_ratio"', "[lower, upper]"),
    ('variable_costs."vehicle.frontal_area_m2"=-100.0', 'variable_costs."vehicle.frontal_area_m2"', "not a decision variable"),
    ("powertrain.base_speed_rpm=-1", "powertrain.base_speed_rpm", "positive"),
])
def test_codesign_input_errors_name_the_key(override, key, hint):
    with pytest.raises(InputError) as err:
        load_problem(CODESIGN, [override])
    assert key in str(err.value) and hint in str(err.value) and "\n" not in str(err.value)


def test_acceleration_needs_a_base_speed():
    with pytest.raises(InputError, match="powertrain.base_speed_rpm"):
        load_problem(ROOT / "problems" / "renault_zoe.toml", ["requirements.accel_time_s=9.0"])


def test_shipped_paper_optima_are_unchanged():
    """Problem files without a new key give the optima of the three-variable code, to 1e-12, on
    the per-step NLP they were computed with (the condensed NLP agrees to 1e-7: test_condensed)."""
    stored = json.loads((ROOT / "tests" / "data" / "classic_optima.json").read_text())
    sizers = {}
    for name, ref in stored.items():
        problem_name, formulation = name.split("/")
        if problem_name not in sizers:
            config = load_solver("direct_ipopt")
            per_step = config.model_copy(update={"ipopt": config.ipopt.model_copy(update={"nlp": "per_step"})})
            sizers[problem_name] = Sizer(load_problem(ROOT / "problems" / f"{problem_name}.toml"), per_step)
        r = sizers[problem_name].solve(formulation)
        assert r.objective_eur == pytest.approx(ref["objective_eur"], rel=1e-12, abs=0), name
        for k, v in ref["x"].items():
            assert r.x[k] == pytest.approx(v, rel=1e-12, abs=1e-12), (name, k)
        for k, v in ref["multipliers"].items():
            got = r.constraints[k].multiplier
            assert (got is None and v is None) or got == pytest.approx(v, rel=1e-9, abs=1e-9), (name, k)
        assert set(r.constraints) == set(ref["multipliers"]) and set(r.x) == set(ref["x"])


def _dimension_problem(k: int):
    """The Zoe co-design problem with k = 4, 5 or 6 decision variables."""
    extra = {4: [], 5: ["variables.payload_kg=[100.0, 600.0]"],
             6: ["variables.payload_kg=[100.0, 600.0]", 'variables."vehicle.curb_mass_kg"=[1450.0, 1650.0]',
                 'variable_costs."vehicle.curb_mass_kg"=-30.0']}[k]
    return load_problem(CODESIGN, extra)


@pytest.mark.slow
@pytest.mark.parametrize("k,formulation", [(4, "penalty"), (4, "constrained"), (5, "constrained"), (5, "penalty"), (6, "penalty"),
                                           (6, "slack"), (6, "constrained")])
def test_many_variables_match_grid_and_multistart(k, formulation):
    from evopt.inputs.solvers import IpoptOptions, SolverConfig

    problem = _dimension_problem(k)
    assert len(problem.decision_names) == k
    best = Sizer(problem, "direct_ipopt").solve(formulation)
    grid = Sizer(problem, "grid").solve(formulation)
    multi = Sizer(problem, SolverConfig(strategy="ipopt", ipopt=IpoptOptions(starts=6))).solve(formulation)
    assert best.success and multi.success and grid.success
    assert best.objective_eur == pytest.approx(grid.objective_eur, rel=5e-4)
    assert best.objective_eur == pytest.approx(multi.objective_eur, rel=5e-4)


def test_direct_alone_scales_its_budget_with_the_dimension():
    problem = _dimension_problem(6)
    r = Sizer(problem, "direct").solve("constrained")
    best = Sizer(problem, "direct_ipopt").solve("constrained")
    assert r.evaluations == 2000 * 2**3  # solvers/direct.toml: x2 per variable beyond 3
    assert best.success and best.objective_eur <= r.objective_eur < 1.05 * best.objective_eur
