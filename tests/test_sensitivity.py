"""dJ*/dp from the sensitivity build against central finite differences of re-solved problems."""

import pytest

from evopt import load_problem
from evopt.inputs.schema import key_value
from evopt.model.parameters import nlp_parameter
from evopt.optimize.sizer import Sizer

from .conftest import ROOT, TESLA, ZOE

KEYS = (
    "costs.battery_eur_per_kwh", "costs.motor_eur_per_kw", "costs.electricity_eur_per_kwh", "costs.distance_km",
    "requirements.range_min_km", "requirements.perf_grade", "requirements.perf_speed_kmh", "vehicle.curb_mass_kg",
    "vehicle.drag_coefficient", "vehicle.frontal_area_m2", "vehicle.rolling_resistance", "vehicle.air_density_kg_m3",
    "powertrain.copper_loss_w_per_nm2", "powertrain.iron_loss_w_s2_per_rad2", "powertrain.inverter_efficiency",
    "powertrain.aux_power_w", "battery.usable_fraction", "requirements.soc_min",
)
CODESIGN_KEYS = ("requirements.range_min_km", "vehicle.curb_mass_kg", "powertrain.iron_loss_w_s2_per_rad2",
                 "transmission.efficiency", "requirements.perf_grade", "vehicle.rolling_resistance")
REL_STEP = 1e-4


def central_difference(problem, formulation: str, key: str, x0) -> float:
    value = key_value(problem.spec, key)
    h = REL_STEP * abs(value)
    sizer = Sizer(problem)

    def optimum(v):
        if nlp_parameter(key) is not None:
            return sizer.solve(formulation, x0=x0, changes={key: v}).objective_eur
        return Sizer(problem.with_overrides({key: v})).solve(formulation).objective_eur

    return (optimum(value + h) - optimum(value - h)) / (2 * h)


def check(path, formulation, keys):
    problem = load_problem(path)
    r = Sizer(problem).solve(formulation, sensitivities=True)
    x0 = [r.x[n] for n in problem.decision_names]
    worst = 0.0
    for key in keys:
        fd = central_difference(problem, formulation, key, x0)
        assert abs(r.sensitivities[key] - fd) <= max(0.01 * abs(fd), 1e-3), key
        worst = max(worst, abs(r.sensitivities[key] - fd) / abs(fd)) if abs(fd) > 1e-3 else worst
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("path", [ZOE, TESLA])
@pytest.mark.parametrize("formulation", ["constrained", "penalty"])
def test_sensitivities_match_finite_differences(path, formulation):
    assert check(path, formulation, KEYS) < 0.01


@pytest.mark.slow
def test_codesign_sensitivities_match_finite_differences():
    assert check(ROOT / "problems" / "renault_zoe_codesign.toml", "constrained", CODESIGN_KEYS) < 0.01


def test_every_numeric_key_has_a_sensitivity(zoe):
    r = Sizer(zoe).solve("constrained", sensitivities=True)
    assert len(r.sensitivities) >= 40
    # the multiplier is the condensed NLP's, the sensitivities the per-step build's: they agree to ~1e-6
    assert r.sensitivities["requirements.range_min_km"] == pytest.approx(r.constraints["range"].multiplier, rel=1e-5)
    assert r.sensitivities["costs.battery_eur_per_kwh"] == pytest.approx(r.x["battery_capacity_kwh"], rel=1e-6)
    assert "variables.payload_kg" not in r.sensitivities  # a decision variable is optimised, not a parameter


@pytest.mark.slow
def test_cycle_weight_sensitivities_match_finite_differences():
    problem = load_problem(ROOT / "problems" / "renault_zoe_multicycle.toml")
    r = Sizer(problem).solve("constrained", sensitivities=True)
    mix = [e.model_dump(exclude_none=True) for e in problem.spec.cycle.mix]
    for i in range(len(mix)):
        def optimum(step):
            changed = [dict(e) for e in mix]
            changed[i]["weight"] += step
            return Sizer(problem.with_overrides({"cycle.mix": changed})).solve("constrained").objective_eur

        fd = (optimum(1e-4) - optimum(-1e-4)) / 2e-4
        assert r.sensitivities[f"cycle.mix[{i}].weight"] == pytest.approx(fd, rel=1e-2)
