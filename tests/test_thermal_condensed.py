"""Thermal models in the condensed NLP: an HVAC that conditions the cabin alone draws the same power
for every design, so the condensed tables (and DIRECT, the grid and the batch evaluator) carry it
as a per-step auxiliary load and stay exact; where the HVAC conditions the pack, whose heat comes
from its own losses, the NLP stays per step and says why."""

import re

import numpy as np
import pytest

from evopt import load_problem, simulate
from evopt.model.batch import BatchModel
from evopt.model.parameters import param_values
from evopt.optimize.condensed import condensed_reason
from evopt.optimize.sizer import Sizer
from evopt.studies.thermal_validation import problem_text

from .conftest import ROOT
from .test_condensed import assert_same_optimum, per_step


def _sections(vehicle: str, names: tuple[str, ...]) -> str:
    """The thermal sections of FASTSim's thermal vehicle as ``evopt import-fastsim`` writes them."""
    text = problem_text(vehicle)
    return "\n".join(f"[{n}]\n" + re.search(rf"^\[{n}\]\n(.*?)(?=^\[|\Z)", text, re.S | re.M).group(1) for n in names)


def winter(tmp_path, name: str, vehicle: str = "leaf", names=("cabin", "hvac"), extra: str = ""):
    """A shipped problem at -7 °C with the cabin and HVAC (and more) of a FASTSim thermal vehicle."""
    path = tmp_path / f"{name}_{vehicle}.toml"
    text = (ROOT / "problems" / f"{name}.toml").read_text()
    path.write_text(text + "\n[ambient]\ntemperature_c = -7.0\n\n" + _sections(vehicle, names) + extra)
    return load_problem(path)


@pytest.mark.parametrize("name,formulation", [
    ("renault_zoe", "constrained"), ("renault_zoe", "penalty"), ("renault_zoe_multicycle", "constrained"),
    pytest.param("renault_zoe_multicycle", "penalty", marks=pytest.mark.slow)])
def test_cabin_only_hvac_is_condensed_and_exact(tmp_path, name, formulation):
    problem = winter(tmp_path, name)
    assert condensed_reason(problem) == ""
    a = Sizer(problem, "direct_ipopt").solve(formulation)
    b = Sizer(problem, per_step()).solve(formulation)
    assert a.nlp == "condensed" and b.nlp.startswith("per_step")
    # the per-step NLP's optimum (the model's own expressions at every step; it smooths the battery
    # power by 1 W, hence the tolerances of tests/test_condensed.py)
    assert_same_optimum(a, b, 1e-7 if formulation == "constrained" else 2e-6)
    # exact, not close: the per-step model's J and the simulation at the condensed optimum
    x = np.array([[a.x[n] for n in problem.decision_names]])
    exact = Sizer(problem, per_step()).exact(x, formulation, param_values(problem))[0]
    assert exact == pytest.approx(a.objective_eur, rel=1e-12)
    sim = simulate(problem, a)
    for k, v in a.metrics.items():
        assert sim.metrics[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    # the heater works (kWh over the cycles), and its energy is the whole gap to the same design at
    # 22 °C (where the HVAC idles): the pack has no losses, so the HVAC's power adds as it is drawn
    warm = simulate(problem.with_overrides({"ambient.temperature_c": 22.0}), a)
    for cold, hot in zip(sim.parts or (sim,), warm.parts or (warm,)):
        assert cold.thermal["hvac_wh"] > 1000 and hot.thermal["hvac_wh"] == 0.0
        assert cold.metrics["energy_wh"] - hot.metrics["energy_wh"] == pytest.approx(cold.thermal["hvac_wh"], rel=1e-10)


def test_cabin_only_hvac_stays_on_the_batch_table(tmp_path):
    # the batch evaluator's table path (HVAC energy a constant of the cycle) against one
    # simulation at a time: the model's per-step equations with the HVAC stepped on numbers
    problem = winter(tmp_path, "renault_zoe")
    X = np.array([[55.0, 120.0, 100.0], [80.0, 160.0, 300.0], [130.0, 300.0, 550.0]])
    model = BatchModel(problem)
    assert model.method == "auto" and model.table_mask(X).all()
    got = model.metrics(X)
    for i, x in enumerate(X):
        want = simulate(problem, *x).metrics
        for k in ("energy_wh", "spec_wh_per_km", "range_km", "soc_end", "peak_power_kw"):
            assert got[k][i] == pytest.approx(want[k], rel=1e-11), k


def test_battery_conditioning_stays_per_step_and_says_why(tmp_path):
    # the Bolt's HVAC also conditions the pack, whose heat comes from its own losses: the reason
    # SizingResult.nlp gives after "per_step: "
    problem = winter(tmp_path, "renault_zoe", "bolt", ("cabin", "hvac", "battery_thermal"))
    reason = condensed_reason(problem)
    assert "conditions the battery" in reason and "design step by step" in reason
    assert Sizer(problem, "ipopt").per_step_reason("constrained", param_values(problem)) == reason


def short_cycle(tmp_path) -> str:
    """A two-minute cycle file (a sine of speed up to 60 km/h)."""
    t = np.arange(121.0)
    rows = "\n".join(f"{a:g},{b:.6f}" for a, b in zip(t, np.clip(60 * np.sin(np.pi * t / 120), 0, None)))
    (tmp_path / "short.csv").write_text("time_s,speed_kmh\n" + rows + "\n")
    return str(tmp_path / "short.csv")


@pytest.mark.parametrize("vehicle", ["bolt", "leaf"])
def test_stepped_thermal_graph_is_the_numeric_model(tmp_path, vehicle):
    # the per-step NLP's graph (one compiled step accumulated over the cycle: the Bolt's whole
    # chain; the Leaf's pack under its cabin-only HVAC, with the Bolt's map read at the pack's
    # temperature) against the model on numbers: the value, and d(Wh/km)/d(E_bat, P_max, payload)
    # against central finite differences
    import casadi as ca

    from evopt.model.cycle import expressions
    from evopt.model.vehicle import Vehicle

    problem = winter(tmp_path, "renault_zoe", vehicle, ("cabin", "hvac", "battery_thermal"), _sections("bolt", ("battery_map",)))
    assert "design step by step" in condensed_reason(problem)
    problem = problem.with_overrides({"cycle.file": short_cycle(tmp_path)})
    x = ca.MX.sym("x", 3)
    wh = expressions(Vehicle(problem), x[0], x[1], x[2])["metrics"]["spec_wh_per_km"]
    value, grad = (np.asarray(v).ravel() for v in ca.Function("f", [x], [wh, ca.gradient(wh, x)])([60.0, 150.0, 100.0]))
    numeric = lambda *d: simulate(problem, *d).metrics["spec_wh_per_km"]  # noqa: E731
    assert value[0] == pytest.approx(numeric(60.0, 150.0, 100.0), rel=1e-12)
    for i, h in enumerate((1e-3, 1e-3, 1e-2)):
        up, down = [60.0, 150.0, 100.0], [60.0, 150.0, 100.0]
        up[i], down[i] = up[i] + h, down[i] - h
        assert grad[i] == pytest.approx((numeric(*up) - numeric(*down)) / (2 * h), rel=1e-5, abs=1e-9)
    assert simulate(problem, 60.0, 150.0, 100.0).traces["p_hvac_w"].max() > 1000  # the heater works


@pytest.mark.slow
def test_battery_conditioning_solve_reports_per_step(tmp_path):
    # a whole solve on a two-minute cycle (the per-step NLP of the thermal chain is large)
    problem = winter(tmp_path, "renault_zoe", "bolt", ("cabin", "hvac", "battery_thermal"))
    problem = problem.with_overrides({"cycle.file": short_cycle(tmp_path), "requirements.range_min_km": 150.0})
    result = Sizer(problem, "ipopt").solve("constrained")
    assert result.success and result.nlp == f"per_step: {condensed_reason(problem)}"
    assert simulate(problem, result).metrics["spec_wh_per_km"] == pytest.approx(result.metrics["spec_wh_per_km"], rel=1e-12)


def test_cabin_only_hvac_with_a_pack_model_on_the_batch_path(tmp_path):
    # FASTSim's Leaf (cabin-only HVAC, a lumped pack, battery losses: per step, the HVAC's power
    # once per cycle, the pack's temperature per design): the batch evaluator and the compiled
    # metrics against one simulation at a time, on a two-minute winter cycle
    short_cycle(tmp_path)
    path = tmp_path / "leaf.toml"
    path.write_text(problem_text("leaf").replace('name = "wltc_class3b"', 'file = "short.csv"'))
    problem = load_problem(path, {"ambient.temperature_c": -7.0})
    X = np.array([[30.0, 80.0, 0.0], [60.0, 150.0, 200.0]])
    got = BatchModel(problem).metrics(X)
    for i, x in enumerate(X):
        sim = simulate(problem, *x)
        assert sim.thermal["hvac_wh"] > 50 and sim.thermal["battery_end_c"] > -7.0  # heated, and warmed by its losses
        for k in ("spec_wh_per_km", "range_km", "soc_end"):
            assert got[k][i] == pytest.approx(sim.metrics[k], rel=1e-10), k
