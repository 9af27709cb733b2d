import tomllib

import pytest

from evopt import InputError, load_problem
from evopt.problem import Problem

from .conftest import ZOE


def zoe_data():
    return tomllib.loads(ZOE.read_text())


def test_loads_typed(zoe):
    assert zoe.spec.vehicle.curb_mass_kg == 1577.0
    assert zoe.decision_names == ("battery_capacity_kwh", "peak_power_kw", "payload_kg")
    assert zoe.bounds[2] == (100.0, 600.0)


def test_set_override_and_fixed_variable():
    p = load_problem(ZOE, ["variables.payload_kg=450", "cycle.name=udds", "costs.motor_eur_per_kw=300"])
    assert p.decision_names == ("battery_capacity_kwh", "peak_power_kw")
    assert p.full_x([60, 120]) == {"battery_capacity_kwh": 60.0, "peak_power_kw": 120.0, "payload_kg": 450.0}
    assert p.cycle.name == "udds"
    assert p.spec.costs.motor_eur_per_kw == 300.0


def test_cycle_file_relative_to_problem(tmp_path):
    (tmp_path / "c.csv").write_text("time_s,speed_kmh\n0,0\n1,10\n2,10\n")
    data = zoe_data()
    data["cycle"] = {"file": "c.csv"}
    p = Problem.from_dict(data, "x.toml", base_dir=tmp_path)
    assert p.cycle.n_samples == 3


def _set(data, key, value):
    section, name = key.split(".")
    if value is None:
        del data[section][name]
    else:
        data[section][name] = value
    return data


# (key, value or None to delete, expected words in the message)
BAD = [
    ("vehicle.curb_mass_kg", -5.0, "must be positive (> 0), got -5.0"),
    ("vehicle.frontal_area_m2", 0.0, "must be positive (> 0), got 0.0"),
    ("battery.nominal_voltage_v", -350.0, "must be positive (> 0)"),
    ("powertrain.inverter_efficiency", 1.2, "must be in (0, 1], got 1.2"),
    ("powertrain.inverter_efficiency", 0.0, "must be in (0, 1], got 0.0"),
    ("battery.usable_fraction", 1.5, "must be in (0, 1]"),
    ("vehicle.curb_mass_kg", "heavy", "must be a number, got the string 'heavy'"),
    ("vehicle.curb_mass_kg", None, "missing key"),
    ("vehicle.curb_mas_kg", 1.0, "did you mean 'curb_mass_kg'"),
    ("variables.payload_kg", [600.0, 100.0], "not below upper bound"),
    ("variables.battery_capacity_kwh", [50.0, 50.0], "not below upper bound"),
    ("variables.peak_power_kw", -10.0, "must be positive"),
    ("requirements.soc_min", 1.5, "must be in [0, 1]"),
]


@pytest.mark.parametrize("key,value,expected", BAD, ids=[f"{k}={v}" for k, v, _ in BAD])
def test_bad_problem_rejected(tmp_path, key, value, expected):
    data = _set(zoe_data(), key, value)
    with pytest.raises(InputError) as err:
        Problem.from_dict(data, "bad.toml")
    msg = str(err.value)
    assert msg.startswith(f"bad.toml: {key}"), msg
    assert expected in msg, msg
    assert "\n" not in msg


def test_bad_set_rejected():
    with pytest.raises(InputError, match="unknown section 'vehicel'"):
        load_problem(ZOE, ["vehicel.curb_mass_kg=3"])
    with pytest.raises(InputError, match="expected section.key=value"):
        load_problem(ZOE, ["vehicle.curb_mass_kg"])


def test_toml_syntax_error(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text('name = "x"\n[vehicle\n')
    with pytest.raises(InputError, match=r"broken.toml:2: TOML syntax error: .*column 9"):
        load_problem(f)
