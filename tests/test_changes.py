"""A change of a problem key means the same thing in every entry point: ``solve(changes=)``,
its short-name keywords, ``Sizer.solve``, ``sweep(vary=)``, ``load_problem(overrides)`` and
``--set``."""

import json

import pytest

import evopt
from evopt.cli import main


@pytest.mark.parametrize("key,value", [("variables.payload_kg", 200.0), ("variables.battery_capacity_kwh", 70.0)])
def test_a_number_for_a_decision_variable_fixes_it_in_every_entry_point(zoe, key, value, capsys):
    # the expected optimum is the one of the problem file with the variable fixed (load_problem's
    # overrides, which always fixed it); solve(changes=) used to return the unchanged optimum
    fixed = evopt.solve(evopt.load_problem(zoe.source, {key: value}))
    name = key.split(".")[1]
    assert fixed.x[name] == value and name not in evopt.load_problem(zoe.source, {key: value}).decision_names
    results = [evopt.solve(zoe, changes={key: value}), evopt.solve(zoe, **{name: value}),
               evopt.Sizer(zoe).solve(changes={key: value})]
    row = evopt.run_sweep(zoe, {key: [value]}, ["constrained"], "direct_ipopt")[0]
    assert main(["solve", zoe.source, "--set", f"{key}={value}", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    for r in results:
        assert r.x[name] == value
        assert r.objective_eur == pytest.approx(fixed.objective_eur, rel=1e-12)
    assert row[f"x.{name}"] == value and row["objective_eur"] == pytest.approx(fixed.objective_eur, rel=1e-8)
    assert cli["x"][name] == value and cli["objective_eur"] == pytest.approx(fixed.objective_eur, rel=1e-12)
    assert fixed.objective_eur > evopt.solve(zoe).objective_eur  # the change took effect: J moved


def test_a_fixed_variable_stays_a_parameter_of_the_built_nlp(zoe):
    # where the variable is already fixed, a new value re-solves the same NLP (no rebuild); the
    # expected optimum: the problem loaded with that value
    fixed = evopt.load_problem(zoe.source, {"variables.payload_kg": 200.0})
    sizer = evopt.Sizer(fixed)
    r = sizer.solve(payload_kg=300.0)
    assert not sizer._rebuilt and r.x["payload_kg"] == 300.0
    expected = evopt.solve(evopt.load_problem(zoe.source, {"variables.payload_kg": 300.0}))
    assert r.objective_eur == pytest.approx(expected.objective_eur, rel=1e-9)
