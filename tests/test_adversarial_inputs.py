"""Adversarial inputs, third pass: extremes that overflow, sweep keys and counts, the API's
arguments, questionable results that warn, and the command line's parsing.

Each case asserts the exit code and the one line (or the exception or warning), never a
traceback. Commands run in-process through ``evopt.cli.main`` unless a real process is needed;
those that do are bounded by a timeout.
"""

import json
import math
import subprocess
import sys
import warnings
from typing import get_args

import pytest

import evopt
from evopt import InputError
from evopt.cli import main
from evopt.errors import EvoptWarning
from evopt.inputs.schema import DESIGN_SECTIONS, ProblemSpec, numeric_keys
from evopt.inputs.solvers import load_solver
from evopt.inputs.validation import field_bounds
from evopt.optimize.stages import MAX_DIRECT_EVALUATIONS, check_plan
from evopt.studies.sweep.grid import parse_vary

from .conftest import ROOT, ZOE

CODESIGN = ROOT / "problems" / "renault_zoe_codesign.toml"
SIMULATE = ["--p-max-kw", "110", "--json"]


def _one_line_error(capsys, *fragments):
    err = capsys.readouterr().err.strip()
    lines = [ln for ln in err.splitlines() if not ln.startswith("evopt: warning:")]
    assert len(lines) == 1 and lines[0].startswith("evopt: error:") and "Traceback" not in err, err
    for f in fragments:
        assert f in lines[0], err
    return lines[0]


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"non-strict JSON token {name}")

    return json.loads(text, parse_constant=refuse)


def _bounds(key: str):
    section, name = key.split(".")
    info = ProblemSpec.model_fields[section].annotation.model_fields[name]
    metadata = list(info.metadata) + [m for a in get_args(info.annotation) for m in getattr(a, "__metadata__", ())]
    return field_bounds(metadata)


# -- extremes, generated from the schema: a new key is covered automatically ------------------
@pytest.mark.parametrize("key", numeric_keys())
def test_every_numeric_key_has_an_upper_limit_that_the_model_survives(capsys, key):
    bounds = _bounds(key)
    assert bounds.hi is not None, f"{key} has no upper limit: give it le= in the schema (the physics must not overflow)"
    design = [] if key == "vehicle.motor_power_kw" else SIMULATE[:2]
    code = main(["simulate", str(ZOE), *design, "--json", "--set", f"{key}={bounds.hi!r}"])
    out = capsys.readouterr()
    assert code in (0, 2) and "Traceback" not in out.err, out.err
    if code == 0:
        _strict(out.out)  # no NaN or Infinity token, whatever overflowed
    assert main(["simulate", str(ZOE), *design, "--json", "--set", f"{key}={bounds.hi * 10 + 1!r}"]) == 2
    _one_line_error(capsys, key, "must be")


@pytest.mark.parametrize("key", [k for k in numeric_keys() if _bounds(k).lo == 0 and _bounds(k).lo_open])
def test_positive_keys_survive_the_smallest_float(capsys, key):
    design = [] if key == "vehicle.motor_power_kw" else SIMULATE[:2]
    code = main(["simulate", str(ZOE), *design, "--json", "--set", f"{key}=5e-324"])
    out = capsys.readouterr()
    assert code in (0, 2) and "Traceback" not in out.err, out.err


@pytest.mark.parametrize("argv,fragment", [
    (["solve", str(CODESIGN), "--set", 'variable_costs."transmission.gear_ratio"=1e308'], "makes a CAPEX term of"),
    (["solve", str(CODESIGN), "--set", 'variable_costs."transmission.gear_ratio"=1e12'], "at most 1e+12"),
    (["solve", str(CODESIGN), "--set", 'variable_costs."vehicle.drag_coefficient"=-1e300'], "makes a CAPEX term of"),
    (["solve", str(ZOE), "--set", "requirements.top_speed_kmh=1e300"], "requirements.top_speed_kmh: must be at most"),
    (["solve", str(ZOE), "--set", "requirements.accel_speed_kmh=1e300"], "must be at most"),
    (["solve", str(ZOE), "--set", "transmission.gear_ratio=1e200"], "transmission.gear_ratio: must be at most"),
    (["simulate", str(ZOE), "--p-max-kw", "110", "--set", "transmission.gear_ratio=1e200"], "must be at most"),
    (["simulate", str(ZOE), "--p-max-kw", "110", "--set", "transmission.motor_inertia_kg_m2=1e300"], "must be at most"),
    (["simulate", str(ZOE), "--p-max-kw", "110", "--set", "vehicle.wheel_inertia_kg_m2=1e300"], "must be at most"),
    (["solve", str(CODESIGN), "--set", 'variables."transmission.gear_ratio"=[5, 1e200]'], "is not a valid"),
    (["simulate", str(ZOE), "--p-max-kw", "1e300"], None),
    (["simulate", str(ZOE), "--e-bat-kwh", "1e308", "--p-max-kw", "110"], None),
])
def test_overflowing_values_are_one_line(capsys, argv, fragment):
    code = main(argv + ["--json"])
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    if fragment is None:  # a design value: a clean result (JSON with nulls) or one line
        assert code in (0, 2, 3), out.err
        if code != 2:
            _strict(out.out)
        return
    assert code == 2, out.err
    lines = [ln for ln in out.err.strip().splitlines() if not ln.startswith("evopt: warning:")]
    assert len(lines) == 1 and fragment in lines[0], out.err
    assert _strict(out.out)["error"] == lines[0].removeprefix("evopt: error: ")  # --json: the error object too


@pytest.mark.parametrize("text,k", [
    # each value within its own limit (max_evaluations <= 1e7, growth <= 10), their product not
    ('strategy = "direct"\n[direct]\nmax_evaluations = 10000000\ngrowth_per_variable = 10.0\n', 6),
    ('strategy = "direct_ipopt"\n[direct]\nmax_evaluations = 2000000\ngrowth_per_variable = 2.0\n', 6),
    ('strategy = "direct"\n[direct]\nmax_evaluations = 300\ngrowth_per_variable = 2.0\n', 22),
])
def test_the_direct_budget_is_checked_as_a_whole(tmp_path, text, k):
    (tmp_path / "s.toml").write_text(text)
    # expected: max_evaluations x growth^(k - 3) (stages.direct_budget) above the limit
    with pytest.raises(InputError, match=r"direct.growth_per_variable: .* plans [\d,]+ DIRECT evaluations for \d+ decision"):
        check_plan(load_solver(tmp_path / "s.toml"), k)


def test_a_huge_but_possible_direct_budget_warns():
    config = load_solver("direct_ipopt")  # 300 x 2^(k - 3): 1,228,800 at k = 15
    with pytest.warns(EvoptWarning, match=r"plans 1,228,800 DIRECT evaluations for 15 decision variables"):
        check_plan(config, 15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_plan(config, 8)  # 9,600: no warning
    assert 300 * 2 ** 19 > MAX_DIRECT_EVALUATIONS  # 22 variables: refused (above)


def _many_variables(n: int) -> list[str]:
    """--set options that give the co-design Zoe n decision variables: dotted ones between 0.9 and
    0.95 of their keys' values (valid values of every such key)."""
    problem = evopt.load_problem(CODESIGN)
    sets = []
    for key in numeric_keys(DESIGN_SECTIONS):
        section, name = key.split(".")
        value = getattr(getattr(problem.spec, section), name)
        if isinstance(value, float) and value > 0 and key not in problem.spec.variables.dotted and key != "vehicle.motor_power_kw":
            sets += ["--set", f'variables."{key}"=[{value * 0.9!r}, {value * 0.95!r}]']
    return sets[: 2 * (n - len(problem.decision_names))]


def test_twenty_two_variables_with_the_default_solver_are_refused_before_any_work(tmp_path, capsys):
    sets = _many_variables(22)
    if len(sets) < 2 * (22 - 4):
        pytest.skip("fewer design keys than needed")
    assert main(["solve", str(CODESIGN), *sets]) == 2
    _one_line_error(capsys, "DIRECT evaluations for 22 decision variables", "--solver ipopt")


# -- sweeps: keys and counts -----------------------------------------------------------------
@pytest.mark.parametrize("spec,fragment", [
    ("'costs.motor_eur_per_kw'=500:600:2", "unknown section"),
    ('"costs.motor_eur_per_kw"=500:600:2', "unknown key"),
    ("motor_map.fraction=0:1:2", "motor_map.fraction"),  # an array key, of a section the problem lacks
    ("motor_map.interpolation=0:1:2", "motor_map.interpolation"),
    ("cost s.motor_eur_per_kw=500:600:2", "unknown section 'cost s'"),
    ("costs..motor_eur_per_kw=500:600:2", "expected section.key"),
    ("costs.motor_eur_per_kw.x=500:600:2", "is a key, not a section"),
    ('variables."vehicle.drag_coefficient"=0.2:0.3:2', None),
    ("costs.motor_eur_per_kw=500:600:1_0", "COUNT must be a positive integer"),
    ("costs.motor_eur_per_kw=500:600:0x2", "COUNT must be a positive integer"),
    ("costs.motor_eur_per_kw=500:600:1e1", "COUNT must be a positive integer"),
    ("costs.motor_eur_per_kw=500:600:²", "COUNT must be a positive integer"),
    ("costs.motor_eur_per_kw=5_00:600:2", "START must be a number"),
    ("costs.motor_eur_per_kw=500:6_00:2", "STOP must be a number"),
    ("costs.motor_eur_per_kw=500:1e999:2", "STOP must be finite"),
    ("costs.motor_eur_per_kw=-inf:600:2", "START must be finite"),
])
def test_bad_vary_specs_are_one_line(capsys, spec, fragment):
    code = main(["sweep", str(ZOE), "--vary", spec, "--solver", "direct"])
    if fragment is None:  # a dotted variable of a problem without it: the key is checked against the file
        assert code == 2
        _one_line_error(capsys, "vehicle.drag_coefficient")
        return
    assert code == 2
    _one_line_error(capsys, fragment)


def test_a_vary_key_with_spaces_is_the_same_key():
    assert parse_vary("costs. motor_eur_per_kw = 500:600:2")[0] == "costs. motor_eur_per_kw"
    rows = evopt.run_sweep(evopt.load_problem(ZOE), {" costs . motor_eur_per_kw ": [500.0]}, ["penalty"], "direct")
    assert "costs.motor_eur_per_kw" in rows[0]  # the canonical column name
    with pytest.raises(InputError, match="given twice"):
        evopt.run_sweep(evopt.load_problem(ZOE), {"costs.motor_eur_per_kw": [1.0], "costs. motor_eur_per_kw": [2.0]})


@pytest.mark.parametrize("vary", [{1: [1.0]}, {None: [1.0]}, {"": [1.0]}, {"costs": [1.0]}])
def test_api_vary_keys_that_are_not_keys(vary):
    with pytest.raises(InputError):
        evopt.run_sweep(evopt.load_problem(ZOE), vary)


# -- the API ---------------------------------------------------------------------------------
@pytest.mark.parametrize("changes", [[("requirements.range_min_km", 350)], ("x",), "requirements.range_min_km=350", 3,
                                     {"requirements.range_min_km"}])
def test_changes_must_be_a_mapping(zoe, changes):
    for call in (lambda: evopt.solve(zoe, changes=changes), lambda: evopt.Sizer(zoe).solve(changes=changes)):
        with pytest.raises(InputError, match="changes: must be a mapping"):
            call()


def test_a_sizer_takes_a_shipped_name_or_a_path_and_refuses_anything_else():
    assert evopt.Sizer("renault_zoe").problem.spec.name == evopt.load_problem(ZOE).spec.name
    assert evopt.Sizer(ZOE).problem.source == str(ZOE)
    for bad in (3, None, ["renault_zoe"]):
        with pytest.raises(InputError, match="expected a Problem, a problem file or a shipped name"):
            evopt.Sizer(bad)
    with pytest.raises(InputError, match="did you mean 'renault_zoe'"):
        evopt.Sizer("renault_zeo")


@pytest.mark.slow
def test_threads_sharing_one_sizer_take_turns():
    # without the lock around the solves this aborts the process (free(): invalid next size)
    code = ("import threading, evopt\n"
            "s = evopt.Sizer('renault_zoe')\n"
            "out = []\n"
            "run = lambda v: out.append(s.solve('constrained', changes={'costs.motor_eur_per_kw': v}, sensitivities=True))\n"
            "ts = [threading.Thread(target=run, args=(500 + 10 * i,)) for i in range(6)]\n"
            "[t.start() for t in ts]; [t.join() for t in ts]\n"
            "print(sum(r.success for r in out))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and done.stdout.strip() == "6", done.stderr[-2000:]


# -- questionable results warn ---------------------------------------------------------------
def test_a_variable_the_model_never_reads_warns(capsys):
    problem = evopt.load_problem(CODESIGN, ['variables."vehicle.motor_power_kw"=[50.0, 200.0]'])
    with pytest.warns(EvoptWarning, match=r'variables."vehicle.motor_power_kw" has no effect'):
        evopt.Sizer(problem, "direct")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evopt.Sizer(evopt.load_problem(CODESIGN), "direct")  # gear ratio and c_d are read: no warning


def test_sensitivities_are_not_reported_for_an_infeasible_result(capsys):
    code = main(["solve", str(ZOE), "--json", "--sensitivities", "--set", "requirements.range_min_km=2000"])
    out = json.loads(capsys.readouterr().out)
    assert code == 3 and out["success"] is False
    assert not out.get("sensitivities") and "sensitivities not computed" in out["message"]


def test_a_battery_that_cannot_deliver_the_cycle_warns(capsys):
    code = main(["simulate", str(ZOE), "--p-max-kw", "110", "--json", "--set", "battery.internal_resistance_ohm=1000"])
    captured = capsys.readouterr()
    assert code == 0 and _strict(captured.out)["range_km"] is None
    warns = [ln for ln in captured.err.splitlines() if ln.startswith("evopt: warning:")]
    assert len(warns) == 1 and "cannot drive the cycle" in warns[0] and "range_km" in warns[0], captured.err


def test_a_large_grid_says_it_is_being_checked(capsys):
    from evopt.studies.sweep.run import CHECK_NOTE_POINTS, _checking

    _checking(False, CHECK_NOTE_POINTS).close()
    assert capsys.readouterr().err == f"evopt sweep: checking {CHECK_NOTE_POINTS:,} points before solving\n"
    _checking(False, 10).close()
    assert capsys.readouterr().err == ""


# -- the command line ------------------------------------------------------------------------
@pytest.mark.parametrize("argv", [
    ["solve", str(ZOE), "--jso"], ["solve", str(ZOE), "--formul", "penalty"], ["simulate", str(ZOE), "--p-max", "110"],
    ["sweep", str(ZOE), "--var", "costs.motor_eur_per_kw=1:2:2"], ["reproduce", "--report"], ["--vers"],
])
def test_abbreviated_options_are_refused(capsys, argv):
    assert main(argv) == 2
    line = _one_line_error(capsys)
    assert "unrecognized arguments" in line or "are required" in line  # the abbreviation is not taken for the option


@pytest.mark.parametrize("argv", [
    ["solve", str(ZOE), "--json", "--set", "vehicle.drag_coeficient=0.3"],
    ["solve", str(ZOE), "--json", "--bogus"],
    ["simulate", "no_such_problem", "--json"],
    ["sweep", str(ZOE), "--json", "--vary", "costs.motor_eur_per_kw=1:2:1_0"],
])
def test_an_input_error_under_json_prints_the_error_object(capsys, argv):
    assert main(argv) == 2
    captured = capsys.readouterr()
    error = _strict(captured.out)
    assert captured.err.strip() == f"evopt: error: {error['error']}" and set(error) == {"error", "key", "source"}


def test_numbers_at_the_float_limits_never_give_non_strict_json(capsys):
    code = main(["simulate", str(ZOE), "--json", "--e-bat-kwh", "1e-300", "--p-max-kw", "1e-300", "--m-load-kg", "0"])
    out = capsys.readouterr()
    assert code in (0, 2) and "Traceback" not in out.err
    if code == 0:
        assert all(v is None or math.isfinite(v) for v in _strict(out.out).values() if isinstance(v, float))
