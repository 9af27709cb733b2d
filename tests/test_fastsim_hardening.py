"""``evopt import-fastsim`` on malformed and adversarial files: one line and exit 2 (never a
traceback or a hang), outputs checked before any work, locked and written atomically, and what
it writes always loads back. A hypothesis test mutates valid FASTSim files at random."""

import gzip
import json
import re
import time
import tomllib

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evopt.atomic import output_lock
from evopt.cli import main
from evopt.inputs.case import Case
from evopt.studies.fastsim_validation import DATA

from .conftest import ZOE

ZOE_FILE = DATA / "zoe.to_file.yaml"
BOLT_FILE = DATA / "bolt.to_file.yaml"


def _run(capsys, *args):
    code = main(["import-fastsim", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err.strip().splitlines()


def _one_line(capsys, *args):
    code, _, err = _run(capsys, *args)
    assert code == 2 and len(err) == 1 and err[0].startswith("evopt: error: "), err
    return err[0]


def _edited(tmp_path, edit, base=ZOE_FILE, name="v.yaml"):
    y = yaml.safe_load(base.read_text())
    edit(y)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(y))
    return path


def _set(y, dotted, value):
    *parents, last = dotted.split(".")
    for p in parents:
        y = y[p]
    y[last] = value


MALFORMED = {
    "powertrain body a list": lambda y: _set(y, "pt_type.BEV", [1, 2]),
    "empty map grid": lambda y: _set(y, "pt_type.BEV.em.eff_interp_achieved.data.grid", [[]]),
    "strings in a grid": lambda y: _set(y, "pt_type.BEV.em.eff_interp_achieved.data.grid", [["a", "b"]]),
    "grid of the wrong length": lambda y: _set(y, "pt_type.BEV.em.eff_interp_achieved.data.values", [0.9, 0.9]),
    "infinite capacity": lambda y: _set(y, "pt_type.BEV.res.energy_capacity_joules", float("inf")),
    "NaN mass": lambda y: _set(y, "mass_kilograms", float("nan")),
    "chassis a string": lambda y: _set(y, "chassis", "round"),
    "unknown pack table": lambda y: _set(y, "pt_type.BEV.res.eff_interp", {"CRateSoc": {}}),
    "efficiency above 1": lambda y: _set(y, "pt_type.BEV.em.eff_interp_achieved.data.values", [1.5] * 11),
    "name a mapping": lambda y: _set(y, "name", {"a": 1}),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_field_is_one_line(tmp_path, capsys, case):
    _one_line(capsys, _edited(tmp_path, MALFORMED[case]))


def test_malformed_pack_map_is_one_line(tmp_path, capsys):
    path = _edited(tmp_path, lambda y: _set(y, "pt_type.BEV.res.eff_interp.CRateTemperature.data.values", [[0.9]]), BOLT_FILE)
    assert "CRateTemperature.data.values" in _one_line(capsys, path)


@pytest.mark.parametrize("text", [
    "a: &x [*x]\n",  # a self-referencing alias
    "[" * 20000 + "]" * 20000 + "\n",  # 20,000-deep nesting
    "x: " + "{a: " * 20000 + "1" + "}" * 20000 + "\n",
    "name: [unclosed\n",
])
def test_hostile_yaml_is_one_line(tmp_path, capsys, text):
    path = tmp_path / "v.yaml"
    path.write_text(text)
    _one_line(capsys, path)


def test_billion_laughs_is_refused_at_once(tmp_path, capsys):
    rows = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    rows += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    path = tmp_path / "laughs.yaml"
    path.write_text("\n".join(rows) + "\nname: *a9\n")
    start = time.perf_counter()
    assert "aliases" in _one_line(capsys, path)
    assert time.perf_counter() - start < 2.0  # refused from the event stream, nothing expanded


def test_binary_and_oversized_files_are_one_line(tmp_path, capsys):
    gz = tmp_path / "v.yaml"
    gz.write_bytes(gzip.compress(ZOE_FILE.read_bytes()))
    assert "UTF-8" in _one_line(capsys, gz)
    big = tmp_path / "big.yaml"
    big.write_text("x: " + "a" * 1_100_000 + "\n")
    assert "at most" in _one_line(capsys, big)
    lone = tmp_path / "v.json"
    lone.write_text(json.dumps({**json.loads((DATA / "zoe.to_file.json").read_text()), "name": "\ud800"}))
    _one_line(capsys, lone)


def test_unknown_keys_are_summarised(tmp_path, capsys):
    y = yaml.safe_load(ZOE_FILE.read_text())
    y["extra"] = {f"key_{i}": i for i in range(5_000)}
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(y))
    code, _, err = _run(capsys, path)
    assert code == 0 and len(err) < 60 and "4,980 more unknown keys" in err[-1]


@pytest.mark.parametrize("name", ["two\nlines", "tab\tand \x07bell", 'quote " and \\ back', "x\u2028y"])
def test_odd_names_load_back(tmp_path, capsys, name):
    out = tmp_path / "p.toml"
    code, _, _ = _run(capsys, _edited(tmp_path, lambda y: y.update(name=name)), "-o", out)
    assert code == 0 and Case.from_file(out).spec.name == name


def test_a_key_with_a_newline_cannot_inject(tmp_path, capsys):
    key = 'x\n[variables]\n"vehicle.drag_coefficient" = [0.2, 0.3]\n#'
    out = tmp_path / "p.toml"
    code, _, _ = _run(capsys, _edited(tmp_path, lambda y: y["chassis"].update({key: 1.0})), "-o", out)
    assert code == 0 and not Case.from_file(out).spec.variables.dotted


def test_a_rejected_import_leaves_the_output_alone(tmp_path, capsys):
    out = tmp_path / "p.toml"
    out.write_text("precious\n")
    _one_line(capsys, _edited(tmp_path, MALFORMED["infinite capacity"]), "-o", out)
    assert out.read_text() == "precious\n" and [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_output_onto_an_input_or_a_locked_file_is_refused(tmp_path, capsys):
    tpl = tmp_path / "t.toml"
    tpl.write_text(ZOE.read_text().replace('name = "wltc_class3b"', f'file = "{ZOE.parents[1] / "evopt/data/cycles/udds.csv"}"'))
    before = tpl.read_text()
    assert "input" in _one_line(capsys, ZOE_FILE, "--template", tpl, "-o", tpl)
    assert "input" in _one_line(capsys, ZOE_FILE, "-o", ZOE_FILE)
    assert tpl.read_text() == before
    out = tmp_path / "p.toml"
    with output_lock(out, what="-o"):
        assert "being written" in _one_line(capsys, ZOE_FILE, "-o", out)
    assert not out.exists()


@pytest.mark.parametrize("text,what", [("[cycle\n", "TOML"), (re.sub(r"\[cycle\][^\[]*", "", ZOE.read_text()), "[cycle]")])
def test_malformed_template_is_one_line(tmp_path, capsys, text, what):
    tpl = tmp_path / "t.toml"
    tpl.write_text(text)
    assert what in _one_line(capsys, ZOE_FILE, "--template", tpl)


# ------------------------------------------------------------------------------ mutations

def _paths(node, prefix=()):
    """Every (path to a value) of nested dicts and lists."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


BASES = {name: yaml.safe_load((DATA / name).read_text()) for name in ("zoe.to_file.yaml", "bolt.to_file.yaml", "2016_Nissan_Leaf_30_kWh.yaml")}
REPLACEMENTS = st.one_of(
    st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True), st.text(max_size=8),
    st.lists(st.floats(-2, 2), max_size=4), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
    st.sampled_from(["Linear", "Nearest", {"Step": "Lower"}, {"Step": "Sideways"}, "Cubic", {"Constant": 0.9}]),
)


@settings(max_examples=60, deadline=None, derandomize=True,  # the same examples on every run (CI)
           suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(base=st.sampled_from(sorted(BASES)), pick=st.integers(0, 10**6), action=st.sampled_from(["replace", "delete", "truncate"]),
       value=REPLACEMENTS)
def test_mutated_files_exit_0_or_2_with_one_line(tmp_path, capsys, base, pick, action, value):
    y = json.loads(json.dumps(BASES[base]))
    paths = [p for p in _paths(y) if p]
    path = paths[pick % len(paths)]
    parent = y
    for part in path[:-1]:
        parent = parent[part]
    target = parent[path[-1]]
    if action == "delete":
        del parent[path[-1]]
    elif action == "truncate" and isinstance(target, list):
        parent[path[-1]] = target[: len(target) // 2]
    else:
        parent[path[-1]] = value
    file = tmp_path / "m.yaml"
    file.write_text(yaml.safe_dump(y))
    code, out, err = _run(capsys, file)
    assert code in (0, 2)
    if code == 2:
        assert len(err) == 1 and err[0].startswith("evopt: error: ")
    else:
        Case.from_dict(tomllib.loads(out), "mutated", tmp_path)  # what it prints loads back


@pytest.mark.parametrize("value", [[], {}, 1.5, None], ids=["list", "mapping", "number", "null"])
def test_an_hvac_source_that_is_not_a_name_is_one_line(tmp_path, capsys, value):
    # found by the mutation test above: a list as the heat source was looked up in a dict (TypeError)
    path = _edited(tmp_path, lambda y: _set(y, "hvac.LumpedCabinAndRES.cabin_heat_source", value), base=BOLT_FILE)
    assert "cabin_heat_source: must be one of ResistanceHeater, HeatPump" in _one_line(capsys, path)
