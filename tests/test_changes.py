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


def test_the_sweep_bar_is_shown_only_on_a_terminal(zoe, capsys):
    # tqdm's convention (disable=None): stderr here is captured, not a terminal, so no bar
    evopt.run_sweep(zoe, {"range_min_km": [300.0]}, ["constrained"], "ipopt", progress=True)
    assert "evopt sweep" not in capsys.readouterr().err


@pytest.mark.slow
def test_compare_says_what_it_wrote_into_a_folder_named_after_the_problem(zoe, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["compare", zoe.source, "--cycle", "udds"]) == 0
    out = capsys.readouterr().out.splitlines()
    written = [line.removeprefix("written: ") for line in out if line.startswith("written: ")]
    assert sorted(written) == ["comparison_renault_zoe/comparison_renault_zoe.csv",
                               "comparison_renault_zoe/comparison_renault_zoe.md"]
    assert all((tmp_path / w).is_file() for w in written) and "with cycle.name=udds" in out
