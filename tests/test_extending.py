"""A requirement and a cost term defined here, outside the package, and registered: each is one
object, and with no other edit it reaches the three NLPs, DIRECT and the grid, the result's
constraints and multipliers, its flat row, the command line's JSON and ``evopt keys``."""

import dataclasses
import json

import pytest

from evopt import InputError, load_problem
from evopt.cli import main
from evopt.model.costs import CAPEX, COST_TERMS, CostTerm
from evopt.model.param import Param
from evopt.model.requirements import REQUIREMENTS, Requirement
from evopt.optimize.sizer import Sizer

from .conftest import ZOE

RATIO = 0.075  # kW per kg: above the 0.065 of the file's optimum, so the requirement binds


def _mass_kg(case, x):
    """The vehicle's total mass [kg] (the model's eq. 1 text: m0 + kg/kWh x E_bat + payload)."""
    v = case.spec.vehicle
    return v.curb_mass_kg - v.battery_mass_kg + v.battery_mass_kg / v.battery_capacity_kwh * x["battery_capacity_kwh"] + x["payload_kg"]


POWER_TO_MASS = Requirement(
    "power_to_mass", "kW", 100.0, 1e-3, "power_to_mass_eur_per_kw", "delta_power_to_mass_kw", 1.0,
    lambda case, x, m, prm: (x["peak_power_kw"], prm["power_to_mass_kw_per_kg"] * _mass_kg(case, x)
                             + prm["delta_power_to_mass_kw"]),
    (Param("power_to_mass_kw_per_kg", "requirements", "kW/kg", "least peak power per kg of vehicle", 0.0, 1.0),
     Param("power_to_mass_eur_per_kw", "penalties", "EUR/kW", "penalty per kW below the power-to-mass limit", 5000.0),
     Param("delta_power_to_mass_kw")))
CHARGER = CostTerm(
    "charger", CAPEX, lambda case, x, m, prm: prm["charger_eur_per_kw"] * x["battery_capacity_kwh"] / prm["charge_time_h"],
    (Param("charger_eur_per_kw", "costs", "EUR/kW", "price of the charger that fills the battery in charge_time_h", 0.0, 1e4),
     Param("charge_time_h", "costs", "h", "time in which the charger fills the battery", 8.0, 100.0)))
SET = [f"requirements.power_to_mass_kw_per_kg={RATIO}", "costs.charger_eur_per_kw=150"]


@pytest.fixture(scope="module")
def registered():
    REQUIREMENTS.register(POWER_TO_MASS)
    COST_TERMS.register(CHARGER)
    try:
        yield load_problem(ZOE, SET)
    finally:
        REQUIREMENTS.unregister(POWER_TO_MASS.name)
        COST_TERMS.unregister(CHARGER.name)


def _charger_eur(x):
    return 150.0 * x["battery_capacity_kwh"] / 8.0


def _capex_by_hand(problem, x):
    c = problem.spec.costs  # eq. 21 and the charger, by hand
    return c.battery_eur_per_kwh * x["battery_capacity_kwh"] + c.motor_eur_per_kw * x["peak_power_kw"] + _charger_eur(x)


def test_the_constrained_optimum_binds_it(registered):
    problem = registered
    r = Sizer(problem).solve("constrained")
    c = r.constraints["power_to_mass"]
    assert r.success and c.active and c.multiplier > 0
    # binding: P_max equals the ratio times the mass (computed here from the optimum's x)
    assert r.x["peak_power_kw"] == pytest.approx(RATIO * _mass_kg(problem, r.x), rel=1e-6)
    assert r.capex_eur == pytest.approx(_capex_by_hand(problem, r.x), rel=1e-12)
    assert r.stages[0].name == "direct"  # DIRECT's L1 objective sees it: its point nearly meets it
    assert r.stages[0].x["peak_power_kw"] >= 0.97 * RATIO * _mass_kg(problem, r.stages[0].x)


@pytest.mark.slow
def test_the_constrained_optimum_matches_the_grid(registered):
    r = Sizer(registered).solve("constrained")
    grid = Sizer(registered, "grid").solve("constrained")  # brute force on the exact model, independent of IPOPT
    assert grid.constraints["power_to_mass"].margin >= -1e-6 * grid.constraints["power_to_mass"].limit
    assert r.cost_eur == pytest.approx(grid.cost_eur, rel=2e-4)
    assert r.cost_eur <= grid.cost_eur * (1 + 1e-9)


def test_its_multiplier_is_the_finite_difference(registered):
    sizer = Sizer(registered)
    r = sizer.solve("constrained")
    h = POWER_TO_MASS.fd_step  # kW of tightening; central finite difference of re-solved optima
    plus = sizer.solve("constrained", delta_power_to_mass_kw=h)
    minus = sizer.solve("constrained", delta_power_to_mass_kw=-h)
    fd = (plus.cost_eur - minus.cost_eur) / (2 * h)
    assert r.constraints["power_to_mass"].multiplier == pytest.approx(fd, rel=1e-3)


def _penalised(problem, formulation):
    r = Sizer(problem, "ipopt").solve(formulation)
    assert r.success, formulation
    c = r.constraints["power_to_mass"]
    viol = max(c.limit - c.value, 0.0)
    assert r.penalties["power_to_mass"] == pytest.approx(5000.0 * viol, rel=1e-9, abs=1e-9), formulation
    # a 5000 EUR/kW penalty is worth meeting: the requirement holds at the penalised optimum, to the smoothing
    assert viol <= 1e-3 * c.limit, formulation
    assert r.capex_eur == pytest.approx(_capex_by_hand(problem, r.x), rel=1e-12)
    return r


def test_the_penalty_formulation_counts_its_penalty(registered):
    _penalised(registered, "penalty")
    assert len(Sizer(registered).nlp("constrained").g_index["power_to_mass"]) == 1  # one row of the constrained NLP


@pytest.mark.slow
def test_the_slack_formulation_gives_it_a_slack(registered):
    r = _penalised(registered, "slack")  # per step: the slack formulation has no condensed form
    penalty = Sizer(registered, "ipopt").solve("penalty")
    assert r.objective_eur == pytest.approx(penalty.objective_eur, rel=1e-4)  # the same J, reformulated exactly


def test_it_reaches_the_flat_row_the_json_and_the_key_list(registered, capsys):
    row = Sizer(registered).solve("constrained").to_dict(flat=True)
    assert row["constraints.power_to_mass.limit"] == pytest.approx(RATIO * _mass_kg(registered, {
        k.removeprefix("x."): v for k, v in row.items() if k.startswith("x.")}), rel=1e-12)
    assert row["constraints.power_to_mass.multiplier"] > 0
    x = {k.removeprefix("x."): v for k, v in row.items() if k.startswith("x.")}
    assert row["costs.charger"] == pytest.approx(_charger_eur(x), rel=1e-12)  # its own column, beside the paper's terms
    assert row["capex_eur"] == pytest.approx(row["costs.battery"] + row["costs.motor"] + row["costs.charger"], rel=1e-12)
    assert main(["solve", str(ZOE), *[a for s in SET for a in ("--set", s)], "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["constraints"]["power_to_mass"]["multiplier"] == pytest.approx(row["constraints.power_to_mass.multiplier"],
                                                                              rel=1e-9)
    assert out["capex_eur"] == pytest.approx(row["capex_eur"], rel=1e-12)
    assert out["costs"]["charger"] == pytest.approx(row["costs.charger"], rel=1e-12)
    assert main(["keys", "--json"]) == 0
    keys = {r["key"]: r for r in json.loads(capsys.readouterr().out)}
    for key in ("requirements.power_to_mass_kw_per_kg", "penalties.power_to_mass_eur_per_kw", "costs.charger_eur_per_kw"):
        assert keys[key]["re-solve"] == "parameter", key


def test_unregistering_takes_its_keys_out():
    other = dataclasses.replace(POWER_TO_MASS, name="other", params=(Param("other_kw_per_kg", "requirements", "kW/kg"),))
    REQUIREMENTS.register(other)
    assert load_problem(ZOE, ["requirements.other_kw_per_kg=0.1"]).spec.requirements.other_kw_per_kg == 0.1
    with pytest.raises(ValueError, match="registered already"):
        REQUIREMENTS.register(other)
    REQUIREMENTS.unregister("other")
    with pytest.raises(InputError, match="unknown key"):
        load_problem(ZOE, ["requirements.other_kw_per_kg=0.1"])
