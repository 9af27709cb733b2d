"""A change of a problem key means the same thing in every entry point: ``solve(changes=)``,
its short-name keywords, ``Sizer.solve``, ``sweep(vary=)``, ``load_problem(overrides)`` and
``--set``."""

import json
from pathlib import Path

import pytest

import evopt
from evopt.cli import main
from evopt.model.parameters import nlp_parameter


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
    assert nlp_parameter("variables.payload_kg", fixed) and r.x["payload_kg"] == 300.0  # a parameter: no rebuild
    expected = evopt.solve(evopt.load_problem(zoe.source, {"variables.payload_kg": 300.0}))
    assert r.objective_eur == pytest.approx(expected.objective_eur, rel=1e-9)


def test_a_short_name_means_its_dotted_key_in_every_entry_point(zoe, capsys):
    # the dotted key's problem is the expected one: a short name names the one key of that name
    for short, dotted, value in (("range_min_km", "requirements.range_min_km", 350.0),
                                 ("drag_coefficient", "vehicle.drag_coefficient", 0.25)):
        expected = evopt.load_problem(zoe.source, {dotted: value}).spec
        assert evopt.load_problem(zoe.source, {short: value}).spec == expected
        assert evopt.load_problem(zoe.source, [f"{short}={value}"]).spec == expected
        assert zoe.with_overrides({short: value}).spec == expected
        assert main(["keys", zoe.source, "--set", f"{short}={value}", "--json"]) == 0
        row = next(r for r in json.loads(capsys.readouterr().out) if r["key"] == dotted)
        assert row["value"] == value
    a = evopt.solve(zoe, "ipopt", changes={"drag_coefficient": 0.25})
    b = evopt.solve(evopt.load_problem(zoe.source, {"vehicle.drag_coefficient": 0.25}), "ipopt")
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=1e-12)
    row = evopt.run_sweep(zoe, {"range_min_km": [350.0]}, ["constrained"], "ipopt")[0]
    assert row["requirements.range_min_km"] == 350.0 and row["constraints.range.limit"] == 350.0


@pytest.mark.parametrize("call,source", [
    (lambda p: evopt.solve(p, changes={"vehicle.drag_coeficient": 0.25}), "changes"),
    (lambda p: evopt.solve(p, drag_coeficient=0.25), "changes"),
    (lambda p: evopt.Sizer(p).solve(changes={"vehicle.drag_coeficient": 0.25}), "changes"),
    (lambda p: evopt.load_problem(p.source, {"vehicle.drag_coeficient": 0.25}), "overrides"),
    (lambda p: p.with_overrides({"drag_coeficient": 0.25}), "overrides"),
    (lambda p: evopt.run_sweep(p, {"vehicle.drag_coeficient": [0.25]}), "vary"),
])
def test_an_error_names_the_entry_point_that_was_used(zoe, call, source):
    with pytest.raises(evopt.InputError) as err:
        call(zoe)
    assert err.value.source == source and "did you mean 'drag_coefficient'?" in str(err.value)


@pytest.mark.parametrize("args,flag", [(["solve"], "--set"), (["sweep", "--vary", "range_min_km=300:310:2"], "--vary")])
def test_a_command_line_error_names_its_flag(zoe, capsys, args, flag):
    typo = ["--set", "drag_coeficient=0.25"] if flag == "--set" else []
    argv = [args[0], zoe.source, *args[1:], *typo]
    if flag == "--vary":
        argv[3] = "range_mn_km=300:310:2"
    assert main(argv) == 2
    assert capsys.readouterr().err.startswith(f"evopt: error: {flag}: ")


def test_the_cycle_option_is_in_the_run_record(zoe, capsys):
    argv = ["simulate", zoe.source, "--cycle", "udds", "--set", "drag_coefficient=0.25", "--peak-power-kw", "110"]
    assert main([*argv, "--json"]) == 0
    record = json.loads(capsys.readouterr().out)["problem"]["overrides"]
    assert record == {"vehicle.drag_coefficient": 0.25, "cycle.name": "udds"}
    assert main(argv) == 0
    header = capsys.readouterr().out.splitlines()[:2]
    assert header == ["Renault Zoe, paper baseline on udds", "with vehicle.drag_coefficient=0.25, cycle.name=udds"]


@pytest.mark.slow
def test_compare_says_what_it_wrote_into_a_folder_named_after_the_problem(zoe, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["compare", zoe.source, "--cycle", "udds"]) == 0
    out = capsys.readouterr().out.splitlines()
    written = [line.removeprefix("written: ") for line in out if line.startswith("written: ")]
    assert sorted(written) == ["comparison_renault_zoe/comparison_renault_zoe.csv",
                               "comparison_renault_zoe/comparison_renault_zoe.md"]
    assert all((tmp_path / w).is_file() for w in written) and "with cycle.name=udds" in out


# -- every key of the reference, changed in each of the five entry points ----------------------
# The change of each key is generated from the schema (evopt keys' rows): a number moved inside
# its allowed range, the other value of a boolean or a choice, another shipped cycle, a fixed
# value for a variable. Placeholders take a concrete key: the co-design problem's gear ratio for
# the quoted dotted keys, the first cycle of a mix for cycle.mix[i]. The expected outcome is the
# same in all five: the same optimum (x, J and status) or the same refusal (key and message);
# only a sweep refuses a value that is not a number (it varies numbers).
SENSIBLE = {  # values where the file leaves a key out or at 0 (the schema gives no scale)
    "powertrain.base_speed_rpm": 4000.0, "powertrain.max_speed_rpm": 12000.0, "requirements.top_speed_kmh": 150.0,
    "requirements.accel_time_s": 10.0, "battery.open_circuit_voltage_v": 400.0, "battery.internal_resistance_ohm": 0.05}
SAMPLE = ("variables.payload_kg", "requirements.range_min_km", "cycle.name")  # solved in the default run
CHEAP = {"strategy": "direct_ipopt", "direct": {"max_evaluations": 300}}  # a short DIRECT seed, then IPOPT


def _changed(problem, key: str, info):
    from typing import Literal, get_args, get_origin

    from evopt.inputs.reference import value_of
    from evopt.inputs.schema import VARIABLE_NAMES
    from evopt.inputs.validation import field_bounds, is_string

    section, _, name = key.partition(".")
    current = value_of(problem.spec, key)
    if section == "variables" and name in VARIABLE_NAMES:
        lo, hi = problem.span(name)
        return lo + (hi - lo) / 5  # a number fixes the variable
    if key in SENSIBLE and not current:
        return SENSIBLE[key]
    choices = [a for a in get_args(info.annotation) if get_origin(a) is Literal] + [info.annotation]
    options = [o for c in choices if get_origin(c) is Literal for o in get_args(c)]
    if options:
        return next(o for o in options if o != current)
    if isinstance(current, bool):
        return not current
    if name == "name" and section == "cycle" or name == "range_on":
        return "udds"
    if isinstance(current, str) or name in ("name", "file") or is_string(info.annotation):
        cycle = str(Path(evopt.__file__).parent / "data" / "cycles" / "udds.csv")
        return cycle if name == "file" else "renamed"
    b = field_bounds(info.metadata)
    start = current if isinstance(current, (int, float)) and current else (b.lo or 0.0) + 1.0
    value = start + 0.1 * abs(start)
    return start - 0.1 * abs(start) if b.hi is not None and value > b.hi else value


def _cases() -> list:
    from evopt.inputs.reference import key_rows
    from evopt.inputs.schema import ProblemSpec
    from evopt.inputs.validation import field_info

    zoe, codesign = evopt.load_problem("renault_zoe"), "renault_zoe_codesign"
    cases = []
    for row in key_rows():
        key = row["key"]
        if key == 'variables."section.key"':
            cases.append((codesign, 'variables."transmission.gear_ratio"', [6.0, 12.0]))
        elif key == 'variable_costs."section.key"':
            cases.append((codesign, 'variable_costs."transmission.gear_ratio"', 100.0))
        elif key.startswith("cycle.mix["):
            cases.append(("renault_zoe_multicycle", key.replace("[i]", "[0]"), 0.4 if key.endswith("weight") else "udds"))
        elif key == "cycle.mix":
            cases.append(("renault_zoe", key, [{"name": "udds", "weight": 1.0}]))
        elif key == "cycle.range_on":
            cases.append(("renault_zoe_multicycle", key, "udds"))
        elif key == "scenarios" or key.startswith("scenarios.NAME."):
            cases.append(_scenario_case(key))
        elif key == "motor_map":
            cases.append(("renault_zoe", key, {}))  # a section: refused as a key everywhere
        else:
            cases.append(("renault_zoe", key, _changed(zoe, key, field_info(ProblemSpec, key.split(".")))))
    return cases


SCENARIOS = str(Path(__file__).resolve().parent / "bad_inputs" / "scenarios_base.toml")  # a valid scenarios problem
SCENARIO_CHANGES = {  # a scenario's key: its winter scenario's (thermal sections without [cabin]: refused)
    "name": "cold", "weight": 0.5, "requirements": {"range_min_km": 250.0}, "ambient": {"temperature_c": -7.0},
    "cycle": {"name": "udds"}, "vehicle": {"curb_mass_kg": 1700.0}, "powertrain": {"aux_power_w": 3000.0},
    "battery": {"usable_fraction": 0.85}, "regen": {"enabled": True}, "transmission": {"efficiency": 0.97},
    "cabin": {"length_m": 5.0}, "hvac": {"set_point_c": 20.0}, "battery_thermal": {"heat_capacity_j_per_k": 1e5}}


def _scenario_case(key: str) -> tuple:
    if key == "scenarios":
        return ("renault_zoe", key, [{"name": "mild", "weight": 1.0}])
    field = key.removeprefix("scenarios.NAME.")
    if field == "SECTION.KEY":
        return (SCENARIOS, "scenarios.winter.powertrain.aux_power_w", 3000.0)
    return (SCENARIOS, f"scenarios.winter.{field}", SCENARIO_CHANGES[field])


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v) if not isinstance(v, str) else json.dumps(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _outcome(call):
    try:
        return call()
    except evopt.InputError as err:
        return ("refused", err.key, err.problem, err.source)


def _of_result(r):
    return ("solved", r.status, dict(r.x), r.objective_eur)


def _five(name: str, key: str, value, solver, capsys) -> dict:
    problem = evopt.load_problem(name)
    out = {
        "solve(changes=)": _outcome(lambda: _of_result(evopt.solve(problem, solver, changes={key: value}))),
        "Sizer.solve": _outcome(lambda: _of_result(evopt.Sizer(problem, solver).solve(changes={key: value}))),
        "load_problem": _outcome(lambda: _of_result(evopt.solve(evopt.load_problem(name, {key: value}), solver))),
    }

    def swept():
        row = evopt.sweep(problem, {key: [value]}, solver=solver, progress=False).iloc[0].to_dict()
        return ("solved", row["status"], {k[2:]: v for k, v in row.items() if k.startswith("x.")}, row["objective_eur"])

    out["sweep(vary=)"] = _outcome(swept)
    code = main(["solve", name, "--solver", str(solver), "--set", f"{key}={_toml(value)}", "--json"])
    text, err = capsys.readouterr()
    if code == 2:
        out["--set"] = ("refused line", err.strip())
    else:
        r = json.loads(text)
        out["--set"] = ("solved", r["status"], r["x"], r["objective_eur"])
    return out


def _same(a, b) -> bool:
    if a[0] != b[0] or a[0] == "refused":
        return a[:3] == b[:3]  # the same refusal; its source names the entry point
    return a[1] == b[1] and a[2].keys() == b[2].keys() and all(
        a[2][k] == pytest.approx(b[2][k], rel=1e-9, abs=1e-9) for k in a[2]) and a[3] == pytest.approx(b[3], rel=1e-9)


@pytest.mark.parametrize("name,key,value", [
    pytest.param(*c, marks=() if c[1] in SAMPLE else pytest.mark.slow, id=c[1]) for c in _cases()])
def test_every_key_changed_in_every_entry_point_gives_the_same_outcome(name, key, value, tmp_path, capsys):
    pytest.importorskip("pandas")
    solver = tmp_path / "cheap.toml"
    solver.write_text('strategy = "direct_ipopt"\n[direct]\nmax_evaluations = 300\n')
    out = _five(name, key, value, solver, capsys)
    reference = out["load_problem"]
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    for entry in ("solve(changes=)", "Sizer.solve") + (("sweep(vary=)",) if numeric else ()):
        assert _same(out[entry], reference), (entry, out[entry], reference)
    if not numeric:  # a sweep varies numbers: the key itself refused, or its values
        assert out["sweep(vary=)"][0] == "refused"
    if reference[0] == "refused":
        assert reference[3] == "overrides", reference  # blamed on the change, not on the file
        assert out["--set"] == ("refused line", f"evopt: error: --set: {reference[1]}: {reference[2]}")
    else:
        assert _same(out["--set"], reference), (out["--set"], reference)
        assert reference[1] != "numerical_error"
