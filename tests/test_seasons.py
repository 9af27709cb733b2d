"""The shipped seasons problems and the study of the optimum against the winter temperature
(evopt.studies.seasons): the files' thermal sections are FASTSim's own, the study's warm-started
rows are the independent cold optimum and the brute-force grid's, and the winter range's price is
the finite difference of re-solves."""

from pathlib import Path

import pytest

from evopt import Sizer, load_problem
from evopt.inputs.fastsim import import_fastsim
from evopt.report.seasons import section
from evopt.report.tables import write_rows
from evopt.report.thermal_validation import with_changes, write_validation
from evopt.studies.seasons import WINTER_ROW, cabin_only, season_problem, winter_study
from evopt.studies.thermal_validation import compare, reference

ROOT = Path(__file__).resolve().parents[1]
FASTSIM = ROOT / "tests" / "data" / "fastsim"
LIMIT_KEY = "scenarios.winter.requirements.range_min_km"


def _imported(name: str, tmp_path: Path):
    path = tmp_path / f"{name}.toml"
    path.write_text(import_fastsim(FASTSIM / f"{name}.yaml", out_dir=tmp_path).text)
    return load_problem(path).spec


@pytest.mark.parametrize("stem, limit_km", [("renault_zoe_ze50_winter", 220.0), ("tesla_model3_rwd_seasons", 400.0)])
def test_seasons_problems_weigh_three_scenarios(stem, limit_km):
    # the files' own values: mild 0.6 (22 °C, the top-level requirements), winter 0.25 at -7 °C, summer 0.15 at 35 °C
    p = load_problem(stem)
    s = {sc.name: sc for sc in p.scenarios}
    assert list(s) == ["mild", "winter", "summer"]
    assert [sc.weight for sc in p.scenarios] == pytest.approx([0.6, 0.25, 0.15], rel=1e-15)
    assert [sc.case.spec.ambient.temperature_c for sc in p.scenarios] == [22.0, -7.0, 35.0]
    assert s["winter"].case.spec.requirements.range_min_km == limit_km
    assert s["winter"].requirement_keys == ("range_min_km",)


def test_the_thermal_sections_are_fastsims(tmp_path):
    # the Model 3: its own FASTSim thermal file; the Zoe (FASTSim has no thermal Zoe): the Leaf's cabin and HVAC
    model3, leaf = _imported("2022_Tesla_Model_3_RWD", tmp_path), _imported("2016_Nissan_Leaf_30_kWh", tmp_path)
    m3, zoe = load_problem("tesla_model3_rwd_seasons").spec, load_problem("renault_zoe_ze50_winter").spec
    for section_name in ("cabin", "hvac", "battery_thermal", "battery_map"):
        assert getattr(m3, section_name) == getattr(model3, section_name)
    assert zoe.cabin == leaf.cabin and zoe.hvac == leaf.hvac and zoe.battery_thermal is None
    base = load_problem("renault_zoe_ze50").spec  # the rest of the Zoe is the FASTSim-imported preset's
    assert zoe.vehicle == base.vehicle and zoe.motor_map == base.motor_map and zoe.battery == base.battery


def test_cabin_only_leaves_out_the_battery_loop_alone():
    full = load_problem("tesla_model3_rwd_seasons")
    cab = cabin_only(full)
    assert cab.spec.battery_thermal is None and cab.spec.hvac.battery_set_point_c is None
    assert all(s.case.spec.battery_thermal is None and s.case.spec.hvac.battery_set_point_c is None for s in cab.scenarios)
    assert cab.spec.cabin == full.spec.cabin and cab.spec.hvac.heat_source == full.spec.hvac.heat_source == "heat_pump"
    assert [(s.name, s.weight) for s in cab.scenarios] == [(s.name, s.weight) for s in full.scenarios]
    assert season_problem("tesla").spec.battery_thermal is None and season_problem("zoe").spec == load_problem(
        "renault_zoe_ze50_winter").spec


@pytest.fixture(scope="module")
def zoe_chain():
    return winter_study("zoe", (-7.0, -13.0))


@pytest.mark.slow
def test_warm_started_rows_are_the_cold_optima(zoe_chain):
    # the -13 °C point was started from the -7 °C optimum; an independent cold DIRECT -> IPOPT solve
    # of the same problem agrees within 1e-7 on the cost (both IPOPT optima at tol 1e-9)
    row = zoe_chain[1]
    assert row["start"] == "warm" and row["success"]
    p = season_problem("zoe").with_overrides({"scenarios.winter.ambient.temperature_c": -13.0})
    cold = Sizer(p).solve("constrained")
    assert row["cost_eur"] == pytest.approx(cold.cost_eur, rel=1e-7)
    assert row["x.battery_capacity_kwh"] == pytest.approx(cold.x["battery_capacity_kwh"], rel=1e-5)


@pytest.mark.slow
def test_the_files_winter_optimum_matches_the_grid(zoe_chain):
    # brute force on the exact model (the grid strategy, independent of IPOPT), the relative tolerance 1e-4
    row = zoe_chain[0]
    assert row[f"{WINTER_ROW}.active"]  # at -7 °C the winter range sizes the battery
    grid = Sizer(season_problem("zoe"), "grid").solve("constrained")
    assert grid.constraints[WINTER_ROW].margin >= -1e-6 * 220.0
    assert row["cost_eur"] == pytest.approx(grid.cost_eur, rel=1e-4)
    assert row["x.battery_capacity_kwh"] == pytest.approx(grid.x["battery_capacity_kwh"], rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("car", ["zoe", "tesla"])
def test_the_winter_range_price_is_the_finite_difference(car):
    # the multiplier of the winter range row against a central difference of re-solves (+-2 km) of
    # the same NLP: within 1 % (the cost is smooth in the limit while the same rows bind)
    row = winter_study(car, (-7.0,))[0]
    sizer = Sizer(season_problem(car), "ipopt")
    x0 = [row[f"x.{k}"] for k in ("battery_capacity_kwh", "peak_power_kw", "payload_kg")]
    limit = row[f"{WINTER_ROW}.limit"]
    up, down = (sizer.solve("constrained", x0=x0, changes={LIMIT_KEY: limit + d}) for d in (2.0, -2.0))
    assert up.success and down.success
    fd = (up.cost_eur - down.cost_eur) / 4.0
    assert row["winter_range_eur_per_km"] == pytest.approx(fd, rel=1e-2)


@pytest.mark.slow
def test_the_section_reads_the_rows_back(zoe_chain, tmp_path):
    write_rows(zoe_chain, tmp_path / "seasons_winter.csv")
    text = "\n".join(section(tmp_path))
    assert "figures/ext_seasons.png" in text and (tmp_path / "figures" / "ext_seasons.png").is_file()
    assert f"{zoe_chain[0]['winter_range_eur_per_km']:.1f} EUR per km" in text


def test_the_thermal_validation_report(tmp_path):
    # the Leaf on UDDS at every ambient against FASTSim 3.1.0's stored runs: evopt's change against
    # 22 °C is FASTSim's (to 1e-5 percentage points: the reference is stored at 9 digits)
    runs = [r for r in reference() if r["vehicle"] == "leaf" and r["cycle"] == "udds"]
    written = write_validation(compare(runs), tmp_path, "pytest", "stored")
    assert [p.name for p in written] == ["thermal_validation.csv", "thermal_validation.md", "thermal_validation.png"]
    rows = {r["ambient_c"]: r for r in with_changes(compare(runs))}
    assert sorted(rows) == [-7.0, 0.0, 10.0, 22.0, 35.0]
    for r in rows.values():
        assert r["evopt_change_pct"] == pytest.approx(r["fastsim_change_pct"], abs=1e-5)
    assert rows[-7.0]["fastsim_change_pct"] > 100  # FASTSim's own Leaf more than doubles its UDDS Wh/km at -7 °C
    text = (tmp_path / "thermal_validation.md").read_text()
    assert "| AAA 2019, five EVs (heater / A/C on)" in text and f"{rows[-7.0]['fastsim_wh_per_km']:.4g}" in text
