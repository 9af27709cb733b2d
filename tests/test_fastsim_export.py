"""``evopt export-fastsim``: import -> export -> import gives the same problem, the exported optima
of the FASTSim-derived presets walk in FASTSim 3.1.0 to evopt's numbers (stored FASTSim runs of
the files in tests/data/fastsim/exported/), and what FASTSim cannot express is refused in one line."""

import csv
import json
import math
import re
import tomllib

import numpy as np
import pytest

from evopt import load_problem, simulate
from evopt.cli import main
from evopt.inputs.fastsim_export import export_text
from evopt.studies.fastsim_validation import CYCLES, DATA

EXPORTED = DATA / "exported"


def _sections(text: str) -> dict:
    data = tomllib.loads(text)
    data.pop("name")
    return data


def _close(a, b, path=""):
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15), (path, a, b)
    else:
        assert a == b, path


@pytest.mark.parametrize("short", ["zoe", "model3", "leaf", "bolt"])
def test_import_export_import_is_the_same_problem(tmp_path, capsys, short):
    first, vehicle, second = tmp_path / "first.toml", tmp_path / "v.yaml", tmp_path / "second.toml"
    assert main(["import-fastsim", str(DATA / f"{short}.to_file.yaml"), "-o", str(first)]) == 0
    assert main(["export-fastsim", str(first), "--as-built", "-o", str(vehicle)]) == 0
    assert main(["import-fastsim", str(vehicle), "-o", str(second)]) == 0
    capsys.readouterr()
    _close(_sections(first.read_text()), _sections(second.read_text()))


def _design(path) -> dict[str, float]:
    line = path.read_text().splitlines()[1]
    return {k: float(v) for k, v in re.findall(r"(\w+) = ([-0-9.e+]+)", line)}


@pytest.mark.parametrize("preset", ["renault_zoe_ze50", "tesla_model3_rwd"])
def test_exported_optimum_walks_in_fastsim_to_evopts_numbers(preset):
    # FASTSim 3.1.0's walk of the exported file (benchmarks/fastsim_reference.py), against evopt's
    # own simulation of the same design: terminal Wh/km and end SoC (FASTSim's: chemical energy
    # over the full capacity) within 1e-6 %
    design = _design(EXPORTED / f"{preset}.yaml")
    with open(EXPORTED / "reference.csv") as fh:
        ref = {(r["problem"], r["cycle"]): r for r in csv.DictReader(fh)}
    for cycle in CYCLES:
        problem = load_problem(preset, {"cycle.name": cycle})
        sim = simulate(problem, design)
        tr = sim.traces
        chem_wh = float(np.sum(tr["p_chem_w"] * np.diff(tr["time_s"], prepend=tr["time_s"][0]))) / 3600
        soc_end = problem.spec.battery.soc_initial - chem_wh / (1000 * design["battery_capacity_kwh"])
        r = ref[(preset, cycle)]
        assert sim.metrics["spec_wh_per_km"] == pytest.approx(float(r["wh_per_km_terminal"]), rel=1e-8)
        assert soc_end == pytest.approx(float(r["soc_end"]), rel=1e-8)


@pytest.mark.parametrize("preset", ["renault_zoe_ze50", "tesla_model3_rwd"])
def test_export_writes_the_stored_file(preset):
    stored = (EXPORTED / f"{preset}.yaml").read_text()
    command = stored.splitlines()[2].removeprefix("# regenerate: ")
    assert export_text(load_problem(preset).spec, _design(EXPORTED / f"{preset}.yaml"), command) == stored


def test_export_from_a_result_record(tmp_path, capsys):
    record = tmp_path / "result.json"
    x = {"battery_capacity_kwh": 60.0, "peak_power_kw": 120.0, "payload_kg": 80.0}
    record.write_text(json.dumps({"problem": {"source": str(DATA.parents[2] / "problems" / "renault_zoe_ze50.toml"),
                                              "overrides": {}}, "x": x}))
    out = tmp_path / "v.yaml"
    assert main(["export-fastsim", str(record), "-o", str(out)]) == 0
    assert _design(out) == x


@pytest.mark.parametrize("problem,overrides,key", [
    ("renault_zoe", [], "powertrain.friction_loss_w"),  # the paper's loss model
    ("renault_zoe_ze50", ["regen.enabled=false"], "regen.enabled"),
    ("renault_zoe_ze50", ["powertrain.inverter_efficiency=0.97"], "powertrain.inverter_efficiency"),
    ("renault_zoe_ze50", ["battery.internal_resistance_ohm=0.1"], "battery.internal_resistance_ohm"),
])
def test_an_option_fastsim_lacks_is_refused_in_one_line(tmp_path, capsys, problem, overrides, key):
    out = tmp_path / "v.yaml"
    sets = [a for o in overrides for a in ("--set", o)]
    assert main(["export-fastsim", problem, *sets, "--as-built", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and "no FASTSim" in err[0]
    assert not out.exists()
