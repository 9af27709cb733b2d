"""The Python API for studies in pandas and notebooks: dotted keys, rows and DataFrames, readable
objects, callbacks and the worked example."""

import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import evopt
from evopt import InputError
from evopt.cli import main

ROOT = Path(__file__).resolve().parents[1]
GRID = {"requirements.range_min_km": [250.0, 300.0]}


@pytest.fixture(scope="module")
def result(zoe):
    return evopt.solve(zoe)


def test_changes_by_dotted_key_equal_the_short_alias(zoe):
    a = evopt.solve(zoe, changes={"requirements.range_min_km": 280.0, "costs.battery_eur_per_kwh": 110.0})
    b = evopt.solve(zoe, range_min_km=280.0, battery_eur_per_kwh=110.0)
    assert a.x == b.x and a.objective_eur == b.objective_eur
    assert a.constraints["range"].limit == 280.0


def test_a_model_key_rebuilds_the_problem(zoe):
    # curb mass is not an NLP parameter: evopt.solve and Sizer.solve rebuild the problem, as
    # load_problem would (the expected value: the optimum of the problem loaded with the key)
    b = evopt.solve(evopt.load_problem(zoe.source, {"vehicle.curb_mass_kg": 1500.0}))
    a = evopt.solve(zoe, changes={"vehicle.curb_mass_kg": 1500.0})
    sizer = evopt.Sizer(zoe)
    c = sizer.solve(changes={"vehicle.curb_mass_kg": 1500.0})
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=1e-12)
    assert c.objective_eur == pytest.approx(b.objective_eur, rel=1e-12)
    assert sizer.rebuilt({"vehicle.curb_mass_kg": 1500.0}) is sizer.rebuilt({"vehicle.curb_mass_kg": 1500.0})


@pytest.mark.parametrize("changes,match", [
    ({"requirements.range_min": 300}, "unknown key 'range_min' (did you mean 'range_min_km'?)"),
    ({"requirement.range_min_km": 300}, "did you mean 'requirements'"),
    ({"range_min": 300}, "changes: range_min: unknown key 'range_min' (did you mean 'range_min_km'?)"),
    ({"efficiency": 0.9}, "is a key of several sections: give one of battery.efficiency, regen.efficiency"),
    ({"requirements.range_min_km": float("nan")}, "changes: requirements.range_min_km: must be finite, got nan"),
    ({"requirements.range_min_km": "300"}, "must be a number, got the string '300' (remove the quotes)"),
    ({"costs.battery_eur_per_kwh": -1.0}, "must be non-negative (>= 0), got -1.0"),
    ({"delta_perf_kw": float("inf")}, "delta_perf_kw: must be a finite number"),
    ({"requirements.soc_min": 0.99}, "must be below battery.soc_initial"),  # a cross-key check, as in a file
    ({"range_min_km": 300, "requirements.range_min_km": 310}, "is given twice"),
])
def test_bad_changes_are_one_input_error(zoe, changes, match):
    with pytest.raises(InputError) as err:
        evopt.solve(zoe, changes=changes)
    assert isinstance(err.value, ValueError) and match in str(err.value) and "\n" not in str(err.value)


def test_bad_arguments_name_the_argument(zoe):
    with pytest.raises(InputError, match=r"x0: needs 3 values"):
        evopt.Sizer(zoe, "ipopt").solve(x0=[60.0, 120.0])
    with pytest.raises(InputError, match="design: battery_capacity_kwh: must be a number"):
        evopt.simulate(zoe, "52", 110, 114)
    with pytest.raises(InputError, match="design: payload_kg: must be non-negative"):
        evopt.simulate(zoe, 52, 110, -1)
    with pytest.raises(InputError, match="design: peak_power: unknown design key .did you mean 'peak_power_kw'"):
        evopt.simulate(zoe, peak_power=110)
    with pytest.raises(InputError, match="design: peak_power_kw: is given twice"):
        evopt.simulate(zoe, 52, 110, p_max_kw=120)
    with pytest.raises(InputError, match="unknown formulation"):
        evopt.solve(zoe, formulation="constraint")


@pytest.mark.parametrize("name", evopt.shipped_problems())
def test_simulate_without_a_design_drives_every_shipped_vehicle_as_built(name):
    problem = evopt.load_problem(name)
    sim = evopt.simulate(problem)
    v, fixed = problem.spec.vehicle, problem.spec.variables.payload_kg
    assert sim.design == {"battery_capacity_kwh": v.battery_capacity_kwh, "peak_power_kw": v.motor_power_kw,
                          "payload_kg": fixed if isinstance(fixed, float) else 0.0}  # the empty car unless fixed
    assert sim.metrics["range_km"] > 0


def test_simulate_takes_a_result_or_its_x(zoe, result):
    # the expected metrics: the solver's own exact evaluation at its optimum (the batch evaluator)
    by_result, by_x = evopt.simulate(zoe, result), evopt.simulate(zoe, dict(result.x))
    by_keywords = evopt.simulate(zoe, **result.x)
    old_names = evopt.simulate(zoe, e_bat_kwh=result.x["battery_capacity_kwh"], p_max_kw=result.x["peak_power_kw"],
                               m_load_kg=result.x["payload_kg"])
    for sim in (by_result, by_x, by_keywords, old_names):
        assert sim.design == result.x
        assert sim.metrics["range_km"] == pytest.approx(result.metrics["range_km"], rel=1e-9)
        assert sim.metrics["spec_wh_per_km"] == pytest.approx(result.metrics["spec_wh_per_km"], rel=1e-9)
    assert evopt.simulate(zoe, result, payload_kg=300.0).design["payload_kg"] == 300.0  # a keyword overrides x


def test_simulate_sets_the_dotted_keys_of_a_co_design_x():
    # expected: the problem loaded with the key set (the x of a co-design optimum holds it by key)
    problem = evopt.load_problem("renault_zoe_codesign")
    x = {"battery_capacity_kwh": 70.0, "peak_power_kw": 120.0, "transmission.gear_ratio": 9.0}
    sim = evopt.simulate(problem, x)
    expected = evopt.simulate(evopt.load_problem("renault_zoe_codesign", {"transmission.gear_ratio": 9.0}),
                              battery_capacity_kwh=70.0, peak_power_kw=120.0)
    assert sim.metrics == expected.metrics
    assert sim.metrics != evopt.simulate(problem, battery_capacity_kwh=70.0, peak_power_kw=120.0).metrics


def test_flat_row_and_one_row_frame(result):
    row = result.to_dict(flat=True)
    assert row["x.battery_capacity_kwh"] == result.x["battery_capacity_kwh"]
    assert row["constraints.range.multiplier"] == result.constraints["range"].multiplier
    assert row["status"] == "optimal" and "message" in row and "wall_s" not in row
    frame = result.to_frame()
    assert frame.shape == (1, len(row)) and list(frame.columns) == list(row)


def test_simulation_frame_has_a_row_per_step(zoe):
    sim = evopt.simulate(zoe, 52, 110, 114)
    frame = sim.to_frame()
    assert len(frame) == zoe.cycle.n_samples == 1801  # WLTC 3b at 1 Hz
    assert {"time_s", "speed_ms", "p_batt_w", "soc"} <= set(frame.columns)
    assert frame["soc"].iloc[-1] == pytest.approx(sim.metrics["soc_end"], rel=1e-9)


def test_readable_objects(zoe, result):
    assert 1 <= len(repr(result).splitlines()) <= 12
    assert "battery_capacity_kwh" in repr(result) and "range" in repr(result)
    assert "<table>" in result._repr_html_() and "<table>" in zoe._repr_html_()
    sim = evopt.simulate(zoe, 52, 110, 114)
    assert len(repr(sim).splitlines()) <= 12 and "<table>" in sim._repr_html_()
    assert "Renault Zoe" in repr(zoe)
    doc = evopt.SizingResult.__doc__
    for field in ("x", "objective_eur", "constraints", "status", "solver_status"):  # numpydoc: "a, b : type"
        assert re.search(rf"^ *(\w+, )*{field}(, \w+)* :", doc, re.M), field
    assert "[kWh]" in doc and "[EUR]" in doc


def test_to_frame_without_pandas_says_how_to_install(result, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"pip install 'evopt-sizing\[pandas\]'"):
        result.to_frame()


def test_callback_per_stage(zoe):
    stages = []
    r = evopt.solve(zoe, callback=stages.append)
    assert [s.name for s in stages] == ["direct", "ipopt"] and stages[-1] == r.stages[-1]


def test_sweep_frame_equals_the_cli_csv(zoe, tmp_path, capsys):
    rows_seen = []
    frame = evopt.sweep(zoe, vary=GRID, formulation="constrained", solver="direct_ipopt", workers=1, progress=False,
                        callback=rows_seen.append)
    out = tmp_path / "s.csv"
    assert main(["sweep", zoe.source, "--vary", "requirements.range_min_km=250:300:2", "--formulation", "constrained",
                 "--out", str(out)]) == 0
    capsys.readouterr()
    with open(out) as f:
        csv_rows = list(csv.DictReader(f))
    assert list(frame.columns) == list(csv_rows[0])
    assert len(frame) == len(csv_rows) == len(rows_seen) == 2
    for i, row in enumerate(csv_rows):
        for key, text in row.items():
            value = frame[key].iloc[i]
            if isinstance(value, (float, np.floating)) and text not in ("", "True", "False"):
                assert float(text) == value, key  # floats round-trip exactly through the CSV
    result_keys = set(evopt.solve(zoe).to_dict(flat=True))
    assert result_keys <= set(frame.columns)
    assert set(frame.columns) - result_keys == {"point", "requirements.range_min_km", "start"}


def test_the_worked_example_runs(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "size_your_own_car.py")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "one more km of range costs" in done.stdout and (tmp_path / "size_your_own_car.png").stat().st_size > 10_000
