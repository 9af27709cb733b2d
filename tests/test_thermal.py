"""The thermal models (cabin, HVAC, battery) against NREL FASTSim 3.1.0 (stored runs of its three
thermal battery-electric vehicles, benchmarks/validate_thermal.py), their design derivatives,
the batch evaluator on them, and their bad input."""

import numpy as np
import pytest

from evopt import load_problem, simulate
from evopt.cli import main
from evopt.model.batch import BatchModel
from evopt.studies.fastsim_validation import PRESETS
from evopt.studies.thermal_validation import compare_run, problem_text, reference

from .conftest import ZOE

RUNS = {(r["vehicle"], r["cycle"], r["ambient_c"]): r for r in reference()}
# heating with a resistance heater (Leaf: cabin only; Bolt: cabin and battery), a heat pump
# (Model 3), and cooling with each HVAC system
QUICK = [("leaf", "udds", -7.0), ("bolt", "udds", -7.0), ("model3", "udds", -7.0), ("leaf", "hwfet", 35.0),
         ("model3", "hwfet", 35.0)]


def _check(row):
    # FASTSim 3.1.0's own run (stored): the targets are 0.5 %, 0.001 and 0.2 K; the models are
    # FASTSim's step for step, so the agreement is to rounding
    assert abs(row["diff_pct"]) < 1e-6
    assert abs(row["soc_end_diff"]) < 1e-9
    assert row["cabin_max_abs_k"] < 1e-6
    assert row["battery_max_abs_k"] < 1e-6


@pytest.mark.parametrize("key", QUICK)
def test_thermal_runs_match_fastsim(key):
    _check(compare_run(RUNS[key]))


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(RUNS))
def test_every_thermal_run_matches_fastsim(key):
    _check(compare_run(RUNS[key]))


def test_winter_costs_what_fastsim_says():
    # FASTSim 3.1.0 (stored): UDDS terminal Wh/km at -7 and 22 C, cabin and battery at ambient
    # start, 229 / 100 (Leaf), 283 / 88 (Bolt), 199 / 91 (Model 3, heat pump)
    for vehicle, cold, warm in (("leaf", 229, 100), ("bolt", 283, 88), ("model3", 199, 91)):
        assert RUNS[(vehicle, "udds", -7.0)]["wh_per_km_terminal"] == pytest.approx(cold, abs=0.5)
        assert RUNS[(vehicle, "udds", 22.0)]["wh_per_km_terminal"] == pytest.approx(warm, abs=0.5)


def test_thermal_model3_at_22_c_is_the_preset(tmp_path):
    # at FASTSim's 22 C the thermal models draw nothing: the imported thermal Model 3 gives the
    # preset's Wh/km (the preset leaves them out; it matches FASTSim within 1e-6 %)
    path = tmp_path / "m3.toml"
    path.write_text(problem_text("model3"))
    for cycle in ("wltc_class3b", "udds", "hwfet"):
        warm = simulate(load_problem(path, {"cycle.name": cycle})).metrics["spec_wh_per_km"]
        plain = simulate(load_problem(PRESETS["model3"], {"cycle.name": cycle})).metrics["spec_wh_per_km"]
        assert warm == pytest.approx(plain, rel=1e-8)


@pytest.fixture(scope="module")
def short_bolt(tmp_path_factory):
    """The Bolt on a two-minute cycle that carries its own ambient (temp_amb_c from -7 to -3 C)."""
    tmp = tmp_path_factory.mktemp("bolt")
    t = np.arange(121.0)
    v = np.clip(60 * np.sin(np.pi * t / 120), 0, None)
    rows = "\n".join(f"{a:g},{b:.6f},{c:.3f}" for a, b, c in zip(t, v, np.linspace(-7, -3, t.size)))
    (tmp / "short.csv").write_text("time_s,speed_kmh,temp_amb_c\n" + rows + "\n")
    path = tmp / "bolt.toml"
    path.write_text(problem_text("bolt").replace('name = "wltc_class3b"', 'file = "short.csv"'))
    return load_problem(path)


@pytest.mark.slow
def test_design_derivative_of_the_thermal_chain(short_bolt):
    # the CasADi graph (the NLP's) against the numeric model: value, and d(Wh/km)/dE_bat against a
    # central finite difference of the numeric model (the pack's heat comes from its own losses)
    import casadi as ca

    from evopt.model.cycle import expressions
    from evopt.model.vehicle import Vehicle

    x = ca.SX.sym("x", 3)
    wh = expressions(Vehicle(short_bolt), x[0], x[1], x[2])["metrics"]["spec_wh_per_km"]
    f = ca.Function("f", [x], [wh, ca.jacobian(wh, x)])
    design = [60.0, 150.0, 100.0]
    value, grad = (np.asarray(v).ravel() for v in f(design))
    numeric = lambda e: simulate(short_bolt, e, 150.0, 100.0).metrics["spec_wh_per_km"]  # noqa: E731
    assert value[0] == pytest.approx(numeric(60.0), rel=1e-12)
    h = 1e-3
    assert grad[0] == pytest.approx((numeric(60 + h) - numeric(60 - h)) / (2 * h), rel=1e-5)
    assert simulate(short_bolt, 60.0, 150.0, 100.0).traces["p_hvac_w"].max() > 1000  # the heater works


def test_batch_evaluates_the_thermal_chain(short_bolt):
    # the batch evaluator's vectorised per-step path against one design at a time
    X = np.array([[40.0, 120.0, 0.0], [60.0, 150.0, 100.0], [90.0, 200.0, 400.0]])
    got = BatchModel(short_bolt).metrics(X)
    for i, x in enumerate(X):
        want = simulate(short_bolt, *x).metrics
        for k in ("spec_wh_per_km", "range_km", "soc_end"):
            assert got[k][i] == pytest.approx(want[k], rel=1e-10), k


def test_ambient_column_is_the_constant_when_constant(short_bolt, tmp_path):
    # temp_amb_c held at one value is ambient.temperature_c (same model, two inputs)
    text = open(short_bolt.source).read()
    cycle = tmp_path / "flat.csv"
    t = np.arange(121.0)
    v = np.clip(60 * np.sin(np.pi * t / 120), 0, None)
    cycle.write_text("time_s,speed_kmh,temp_amb_c\n" + "\n".join(f"{a:g},{b:.6f},-7" for a, b in zip(t, v)) + "\n")
    plain = tmp_path / "plain.csv"
    plain.write_text("time_s,speed_kmh\n" + "\n".join(f"{a:g},{b:.6f}" for a, b in zip(t, v)) + "\n")
    (tmp_path / "a.toml").write_text(text.replace('file = "short.csv"', f'file = "{cycle}"'))
    (tmp_path / "b.toml").write_text(text.replace('file = "short.csv"', f'file = "{plain}"'))
    a = simulate(load_problem(tmp_path / "a.toml")).metrics
    b = simulate(load_problem(tmp_path / "b.toml", {"ambient.temperature_c": -7.0})).metrics
    assert a == b


@pytest.mark.parametrize("args,key", [
    (["--set", "ambient.temperature_c=-60"], "ambient.temperature_c"),
    (["--set", "ambient.temperature_c=61"], "ambient.temperature_c"),
    (["--set", "hvac.battery_set_point_c=70"], "hvac.battery_set_point_c"),
])
def test_temperatures_outside_range_are_one_line(tmp_path, capsys, args, key):
    path = tmp_path / "bolt.toml"
    path.write_text(problem_text("bolt"))
    assert main(["simulate", str(path), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and "Traceback" not in err[0]


def test_thermal_key_without_its_model_is_one_line(tmp_path, capsys):
    assert main(["simulate", str(ZOE), "--set", "ambient.temperature_c=-7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ambient.temperature_c" in err[0] and "[cabin]" in err[0]
    text = problem_text("leaf")
    start = text.index("[cabin]")
    path = tmp_path / "no_cabin.toml"
    path.write_text(text[:start] + text[text.index("[hvac]"):])
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "hvac" in err[0] and "[cabin]" in err[0]


def test_battery_loop_key_without_the_battery_loop(tmp_path, capsys):
    path = tmp_path / "leaf.toml"
    path.write_text(problem_text("leaf").replace("[hvac]\n", "[hvac]\nbattery_p_w_per_k = 5.0\n"))
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "hvac.battery_p_w_per_k" in err and "hvac.battery_set_point_c" in err


def test_simulate_shows_the_thermal_summary(tmp_path, capsys):
    # the CLI's JSON carries the HVAC energy and end temperatures: the traces' own sums; the Leaf's
    # pack efficiency is constant and its HVAC idle at 22 C, so the HVAC energy is the whole gap
    # between FASTSim's -7 C and 22 C terminal energies (stored runs)
    import json

    path = tmp_path / "leaf.toml"
    path.write_text(problem_text("leaf"))
    assert main(["simulate", str(path), "--set", "ambient.temperature_c=-7", "--set", 'cycle.name="udds"', "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    sim = simulate(load_problem(path, {"ambient.temperature_c": -7.0, "cycle.name": "udds"}))
    dt = np.diff(sim.traces["time_s"], prepend=0.0)
    assert out["thermal"]["hvac_wh"] == pytest.approx(np.sum(sim.traces["p_hvac_w"] * dt) / 3600, rel=1e-12)
    assert out["thermal"]["cabin_end_c"] == pytest.approx(RUNS[("leaf", "udds", -7.0)]["t_cabin_c"][-1], abs=1e-6)
    gap_wh = (RUNS[("leaf", "udds", -7.0)]["wh_per_km_terminal"] - RUNS[("leaf", "udds", 22.0)]["wh_per_km_terminal"]) * out["distance_km"]
    assert out["thermal"]["hvac_wh"] == pytest.approx(gap_wh, rel=1e-6)


def test_ambient_at_its_defaults_leaves_the_paper_model_bit_for_bit():
    # [ambient] spelled out at its defaults, without a [cabin]: the paper's problem, bit for bit
    spelled = simulate(load_problem(ZOE, {"ambient.temperature_c": 22.0, "ambient.solar_load_w": 0.0}), 52, 110, 114)
    plain = simulate(load_problem(ZOE), 52, 110, 114)
    assert spelled.metrics == plain.metrics
    assert spelled.traces.keys() == plain.traces.keys() and all(np.array_equal(spelled.traces[k], v) for k, v in plain.traces.items())
    assert "p_hvac_w" not in spelled.traces and spelled.thermal == {}


def test_batch_evaluates_a_thermal_mix(short_bolt, tmp_path):
    # a [cycle] mix of two short cycles: the batch evaluator against one design at a time
    from pathlib import Path

    source = Path(short_bolt.source)
    base = (source.parent / "short.csv").read_text()
    (tmp_path / "a.csv").write_text(base)
    (tmp_path / "b.csv").write_text(base.replace(",-", ",-1"))  # a colder ambient: -17 to -13 C
    mix = 'mix = [{file = "a.csv", weight = 0.7}, {file = "b.csv", weight = 0.3}]'
    (tmp_path / "mix.toml").write_text(source.read_text().replace('file = "short.csv"', mix))
    problem = load_problem(tmp_path / "mix.toml")
    X = np.array([[50.0, 130.0, 50.0], [80.0, 180.0, 300.0]])
    got = BatchModel(problem).metrics(X)
    for i, x in enumerate(X):
        want = simulate(problem, *x).metrics
        for k in ("spec_wh_per_km", "range_km", "soc_end"):
            assert got[k][i] == pytest.approx(want[k], rel=1e-10), k
