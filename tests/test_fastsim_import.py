"""The FASTSim importer on every BEV file FASTSim 3.1.0 ships or writes (both interpolator forms,
YAML and JSON, every 1-D strategy spelling of its reader), the pack's CRateTemperature map
against FASTSim's own walk, and the template read through the shipped-file locator."""

import tomllib

import numpy as np
import pytest
import yaml

from evopt import load_problem, simulate
from evopt.cli import main
from evopt.inputs.fastsim import import_fastsim
from evopt.inputs.maps import MotorMap
from evopt.model.ops import NumpyExact
from evopt.model.tables import map_efficiency
from evopt.studies.fastsim_validation import DATA, trace

RESOURCES = {"zoe": "2022_Renault_Zoe_ZE50_R135.yaml", "model3": "2022_Tesla_Model_3_RWD.yaml",
             "leaf": "2016_Nissan_Leaf_30_kWh.yaml", "bolt": "2020_Chevrolet_Bolt_EV.yaml"}
BEV = "veh.pt_type.BEV."


def _body(text: str) -> list[str]:
    """The problem's keys and values: no comments (they name the file's own spelling, BEV or
    BatteryElectricVehicle), no notes (in the file's key order)."""
    return [ln.split("  # ")[0] for ln in text.splitlines()[3:] if not ln.startswith("#")]


@pytest.mark.parametrize("short", sorted(RESOURCES))
def test_every_form_fastsim_writes_imports_to_the_same_problem(short):
    # the resource ({v, dim, data} arrays) and FASTSim's own to_file output (plain lists), YAML and JSON
    shipped = _body(import_fastsim(DATA / RESOURCES[short]).text)
    for fmt in ("yaml", "json"):
        assert _body(import_fastsim(DATA / f"{short}.to_file.{fmt}").text) == shipped, fmt


def _with_strategy(tmp_path, strategy):
    y = yaml.safe_load((DATA / "leaf.to_file.yaml").read_text())
    y["pt_type"]["BEV"]["em"]["eff_interp_achieved"]["strategy"] = strategy
    path = tmp_path / "leaf.yaml"
    path.write_text(yaml.safe_dump(y))
    return path


# every 1-D spelling FASTSim 3.1.0 reads (each was loaded by Vehicle.from_yaml and written back)
SPELLINGS = [("Linear", "linear"), ("Nearest", "nearest"), ("LeftNearest", "left_nearest"),
             ("RightNearest", "right_nearest"), ({"Step": "Lower"}, "left_nearest"), ({"Step": "Upper"}, "right_nearest"),
             ({"Step": ["Lower"]}, "left_nearest"), ({"Step": ["Upper"]}, "right_nearest")]


@pytest.mark.parametrize("strategy,name", SPELLINGS)
def test_every_strategy_spelling(tmp_path, strategy, name):
    text = import_fastsim(_with_strategy(tmp_path, strategy)).text
    assert tomllib.loads(text)["motor_map"]["interpolation"] == name


@pytest.mark.parametrize("strategy", ["Cubic", {"Step": "LeftNearest"}, "linear", {"Step": ["Lower", "Upper"]}, 3])
def test_a_strategy_fastsim_does_not_read_is_one_line(tmp_path, capsys, strategy):
    # FASTSim 3.1.0's Vehicle.from_yaml refuses each of these too
    assert main(["import-fastsim", str(_with_strategy(tmp_path, strategy))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "eff_interp_achieved.strategy" in err[0] and "{Step: Lower}" in err[0]


@pytest.mark.parametrize("kind", ["left_nearest", "right_nearest", "nearest", "linear"])
def test_map_tables_follow_fastsims_rules(kind):
    # brute force from ninterp's definitions (FASTSim 3.1.0's interpolators): the value at the
    # largest grid point <= x (left), the smallest >= x (right), the nearer one with ties going
    # right (nearest), or linear between points
    xs, ys = (0.0, 0.1, 0.4, 1.0), (0.8, 0.9, 0.95, 0.93)
    table = MotorMap(fraction=xs, efficiency=ys, interpolation=kind)
    f = np.concatenate([np.linspace(0, 1, 1001), xs, [0.05, 0.25, 0.7]])
    got = map_efficiency(table, NumpyExact, f, 1.0)  # P_max = 1 W: the fraction's own arithmetic
    g = np.asarray(xs)
    lo = np.searchsorted(g, f, side="right") - 1
    hi = np.minimum(np.searchsorted(g, f, side="left"), len(g) - 1)
    want = {"left_nearest": np.take(ys, lo), "right_nearest": np.take(ys, hi), "linear": np.interp(f, xs, ys),
            "nearest": np.where(f - g[lo] < g[np.minimum(lo + 1, 3)] - f, np.take(ys, lo), np.take(ys, np.minimum(lo + 1, 3)))}[kind]
    assert np.allclose(got, want, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def bolt(tmp_path_factory):
    out = tmp_path_factory.mktemp("bolt") / "bolt.toml"
    # the reference holds the pack at 22 C (its thermal model off): imported without the thermal models
    assert main(["import-fastsim", str(DATA / "bolt.to_file.yaml"), "-o", str(out), "--no-thermal"]) == 0
    return out


@pytest.mark.parametrize("cycle", ["wltc_class3b", "udds", "hwfet"])
def test_bolt_pack_map_matches_fastsim(bolt, cycle):
    # FASTSim 3.1.0's walk of the Bolt (its CRateTemperature pack held at 22 C), stored by
    # benchmarks/fastsim_reference.py: terminal Wh/km and the whole SoC trajectory within 1e-6 %
    sim = simulate(load_problem(bolt, {"cycle.name": cycle}))
    tr = trace("bolt", cycle)
    km = tr["veh.history.dist_meters"][-1] / 1000
    dt = np.diff(tr["veh.history.time_seconds"], prepend=0.0)
    want_wh_km = np.sum(tr[BEV + "res.history.pwr_out_electrical_watts"] * dt) / 3600 / km
    assert sim.metrics["spec_wh_per_km"] == pytest.approx(want_wh_km, rel=1e-8)
    assert np.allclose(sim.traces["soc"], tr[BEV + "res.history.soc"], rtol=1e-8, atol=0)
    assert np.allclose(sim.traces["p_chem_w"][1:], tr[BEV + "res.history.pwr_out_chemical_watts"][1:], rtol=1e-6, atol=1e-6)


def test_pack_temperature_is_a_parameter(bolt):
    # the map's temperature axis (0, 23, 30 ... C): a colder pack loses more (FASTSim's table)
    warm, cold = (simulate(load_problem(bolt, {"battery.temperature_c": t})).metrics["soc_end"] for t in (22.0, 0.0))
    assert cold < warm
    with pytest.raises(ValueError, match="battery.efficiency"):
        load_problem(bolt, {"battery.efficiency": 0.95})


def test_template_by_shipped_name_with_dotted_variables(tmp_path):
    out = tmp_path / "zoe_codesign.toml"
    assert main(["import-fastsim", str(DATA / "zoe.to_file.yaml"), "--template", "renault_zoe_codesign", "-o", str(out)]) == 0
    problem = load_problem(out)
    assert "transmission.gear_ratio" in problem.spec.variables.dotted


def test_template_relative_cycle_file_is_rebased(tmp_path):
    (tmp_path / "tpl").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "tpl" / "cyc.csv").write_text("time_s,speed_kmh\n0,0\n1,10\n2,20\n3,0\n")
    tpl = tomllib.loads((DATA.parents[2] / "problems" / "renault_zoe.toml").read_text())
    lines = (DATA.parents[2] / "problems" / "renault_zoe.toml").read_text().replace(
        f'name = "{tpl["cycle"]["name"]}"', 'file = "cyc.csv"', 1)
    (tmp_path / "tpl" / "t.toml").write_text(lines)
    out = tmp_path / "out" / "p.toml"
    assert main(["import-fastsim", str(DATA / "zoe.to_file.yaml"), "--template", str(tmp_path / "tpl" / "t.toml"), "-o", str(out)]) == 0
    assert tomllib.loads(out.read_text())["cycle"]["file"] == "../tpl/cyc.csv"
    assert load_problem(out).cycle.time_s[-1] == 3.0
