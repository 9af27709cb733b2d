"""Battery ageing: evopt's closed-form fade against NREL BLAST-Lite 1.1.1, and the model's own
properties (CasADi against numpy, exact derivatives against finite differences, the schedule)."""

import csv
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import evopt
from evopt.inputs.ageing import CELL_MODELS
from evopt.model.ageing import AgeingModel, hourly_soc
from evopt.model.ageing_cells import CASADI, CELLS, NUMPY

BLAST = Path(__file__).resolve().parent / "data" / "blast"
RUNS = json.loads((BLAST / "profiles.json").read_text())
REFERENCE = list(csv.DictReader(open(BLAST / "reference.csv")))
YEARS = (1, 5, 8, 15)


def model(problem="renault_zoe_ze50", **changes) -> AgeingModel:
    keys = {"ageing.cell_model": "nca_gr_Panasonic3Ah_2018", "ageing.km_per_day": 60.0}
    keys.update({f"ageing.{k}": v for k, v in changes.items()})
    return AgeingModel.from_case(evopt.load_problem(problem, keys))


def test_cell_table_matches_the_schema():
    assert tuple(CELLS) == CELL_MODELS
    assert {c.chemistry for c in CELLS.values()} == {"LFP", "NMC", "NCA"}


def test_no_ageing_section_no_model():
    assert AgeingModel.from_case(evopt.load_problem("renault_zoe")) is None


@pytest.mark.parametrize("i", range(len(RUNS)), ids=[f"{r['cell_model']}-{r['changes']['ageing.km_per_day']:g}" for r in RUNS])
def test_capacity_matches_blast_lite(i):
    # reference: BLAST-Lite 1.1.1's simulate_battery_life fed this run's hourly SoC and
    # temperature for 15 years (benchmarks/validate_blast.py writes tests/data/blast/)
    run = RUNS[i]
    m = AgeingModel.from_case(evopt.load_problem(run["problem"], run["changes"]))
    dod = m.stressors(NUMPY, run["range_km"])["dod"]
    if m.spec.charging == "daily":
        soc = hourly_soc(NUMPY, m.spec.charge_to_soc, dod, m.shape)
        np.testing.assert_allclose(soc, run["soc_hourly"], rtol=0, atol=1e-12)  # the profile BLAST-Lite was fed
    else:  # the days between two charges: each drives the DoD, the last one ends below the threshold
        days = np.reshape(run["soc_hourly"], (-1, 24))
        assert len(days) == 1 + int((m.spec.charge_to_soc - m.spec.charge_below_soc) // dod)
        np.testing.assert_allclose(days[:-1, 0] - days[1:, 0], dod, rtol=1e-12)
    blast = {int(r["years"]): float(r["q"]) for r in REFERENCE if int(r["run"]) == i}
    ours = m.soh(NUMPY, run["range_km"], YEARS)
    for years, q in zip(YEARS, ours):
        # 0.5 percentage points while the pack keeps 30 % of its capacity (far past any end of
        # life); below, the faded swing is clipped at both ends of the SoC window, which BLAST-Lite
        # rescales from each day's first sample and evopt about the day's mean: 1.5 points (two
        # points of the NMC811 cell after 15 years: 7 % SoH at 120 km/day, 22 % with threshold charging)
        tol = 0.005 if blast[years] >= 0.3 else 0.015
        assert abs(q - blast[years]) <= tol, (years, q, blast[years])


def test_design_ranges_of_the_reference():
    # the ranges the reference profiles were derived from: evopt's own simulation of the
    # production vehicles (a change of the vehicle model would invalidate tests/data/blast)
    for name in {r["problem"] for r in RUNS}:
        stored = {r["range_km"] for r in RUNS if r["problem"] == name}
        assert len(stored) == 1
        assert evopt.simulate(evopt.load_problem(name)).metrics["range_km"] == pytest.approx(stored.pop(), rel=1e-12)


@pytest.mark.parametrize("cell", CELL_MODELS)
def test_casadi_equals_numpy_and_derivative_matches_finite_difference(cell):
    m = model(cell_model=cell, ambient_c=[-2.0, 0.0, 4.0, 9.0, 14.0, 18.0, 21.0, 20.0, 16.0, 10.0, 5.0, 1.0],
              battery_offset_c=5.0)
    r = ca.SX.sym("r")
    q = ca.vertcat(*m.soh(CASADI, r, [3.5, 8.0]))
    f = ca.Function("f", [r], [q, ca.jacobian(q, r)])
    value, slope = (np.asarray(v).ravel() for v in f(300.0))
    np.testing.assert_allclose(value, m.soh(NUMPY, 300.0, [3.5, 8.0]), rtol=1e-13)
    h = 1e-3  # central difference of the numpy path: error ~ h^2 q''' ~ 1e-10
    fd = (np.array(m.soh(NUMPY, 300.0 + h, [3.5, 8.0])) - np.array(m.soh(NUMPY, 300.0 - h, [3.5, 8.0]))) / (2 * h)
    np.testing.assert_allclose(slope, fd, rtol=1e-5)


def test_numpy_batch_equals_one_design_at_a_time():
    m = model()
    ranges = np.array([250.0, 320.0, 410.0])
    batch = m.soh(NUMPY, ranges, [8.0])[0]
    np.testing.assert_allclose(batch, [m.soh(NUMPY, r, [8.0])[0] for r in ranges], rtol=1e-14)


def test_years_to_threshold_inverts_the_soh():
    m = model(ambient_c=[-2.0, 0.0, 4.0, 9.0, 14.0, 18.0, 21.0, 20.0, 16.0, 10.0, 5.0, 1.0])
    years = float(m.years_to(NUMPY, 300.0, 0.8))
    assert 1 < years < 40
    assert m.soh(NUMPY, 300.0, [years])[0] == pytest.approx(0.8, abs=1e-12)  # Newton inside the month
    batch = m.years_to(NUMPY, np.array([250.0, 300.0]), 0.8)
    assert batch[1] == years and batch[0] != years
    assert float(m.years_to(NUMPY, 300.0, 0.1, horizon_years=10.0)) == 10.0  # not reached: the horizon


def test_years_to_derivative_matches_finite_difference():
    m = model(cell_model="nmc811_grSi_LGMJ1_4Ah_2020")
    r = ca.SX.sym("r")
    t = m.years_to(CASADI, r, 0.7, horizon_years=20.0)
    f = ca.Function("f", [r], [t, ca.jacobian(t, r)])
    value, slope = (float(v) for v in f(300.0))
    assert value == pytest.approx(float(m.years_to(NUMPY, 300.0, 0.7, horizon_years=20.0)), rel=1e-13)
    h = 1e-3  # central difference of the numpy path: error ~ h^2 x third derivative ~ 1e-10
    fd = (float(m.years_to(NUMPY, 300.0 + h, 0.7, 20.0)) - float(m.years_to(NUMPY, 300.0 - h, 0.7, 20.0))) / (2 * h)
    assert slope == pytest.approx(fd, rel=1e-5)


def test_threshold_charging_with_a_high_threshold_is_daily_charging():
    # a pack that ends every day below the threshold charges every day: the same fade
    daily, high = model(), model(charging="threshold", charge_below_soc=0.89)
    np.testing.assert_allclose(high.soh(NUMPY, 300.0, YEARS), daily.soh(NUMPY, 300.0, YEARS), rtol=1e-14)
    low = model(charging="threshold", charge_below_soc=0.2)  # the NCA cell's calendar fade falls with the SoC
    assert low.soh(NUMPY, 300.0, [8.0])[0] > daily.soh(NUMPY, 300.0, [8.0])[0]


def test_constant_monthly_temperatures_equal_one_temperature():
    a, b = model(ambient_c=12.0), model(ambient_c=[12.0] * 12)
    assert a.soh(NUMPY, 300.0, YEARS) == b.soh(NUMPY, 300.0, YEARS)


def test_trips_that_do_not_fit_the_day_are_an_input_error():
    with pytest.raises(evopt.InputError, match="ageing.km_per_day.*do not fit"):
        model(km_per_day=1500.0).shape


def test_simulate_shows_the_soh_over_the_years(tmp_path, capsys):
    from evopt.cli import main

    sets = ["--set", 'ageing.cell_model="lfp_gr_250AhPrismatic_2019"', "--set", "ageing.km_per_day=80"]
    assert main(["simulate", "tesla_model3_rwd", *sets, "--json", "--plot", str(tmp_path / "m3.png")]) == 0
    out = json.loads(capsys.readouterr().out)["ageing"]
    m = model("tesla_model3_rwd", cell_model="lfp_gr_250AhPrismatic_2019", km_per_day=80.0)
    range_km = evopt.simulate(evopt.load_problem("tesla_model3_rwd")).metrics["range_km"]
    assert out["soh"][out["years"].index(8.0)] == pytest.approx(m.soh(NUMPY, range_km, [8.0])[0], rel=1e-12)
    assert out["stressors"]["dod"] == pytest.approx(80.0 / range_km, rel=1e-12)  # km a day over the range
    assert out["range_at_life_km"] == pytest.approx(out["soh_at_life"] * range_km, rel=1e-12)
    assert out["years_to_eol"] is None and out["replacements"] == pytest.approx(out["life_years"] / 40 - 1, rel=1e-12)
    assert (tmp_path / "m3_soh.png").stat().st_size > 0 and (tmp_path / "m3.png").stat().st_size > 0
    assert main(["simulate", "tesla_model3_rwd", *sets]) == 0
    assert "battery ageing (lfp_gr_250AhPrismatic_2019, LFP)" in capsys.readouterr().out


def test_simulate_without_ageing_has_no_ageing_output(capsys):
    from evopt.cli import main

    assert main(["simulate", "tesla_model3_rwd", "--json"]) == 0
    assert "ageing" not in json.loads(capsys.readouterr().out)


def test_ageing_terms_of_a_design():
    from evopt.model.ageing_terms import eol_range_km, replacements, soh_at, years_to_eol

    case = evopt.load_problem("renault_zoe_ze50", {"ageing.cell_model": "nmc811_grSi_LGMJ1_4Ah_2020",
                                                    "ageing.km_per_day": 60.0})
    m = AgeingModel.from_case(case)
    metrics = {"range_km": 300.0}
    life = 150000.0 / (365 * 60.0)  # costs.distance_km over km a day
    assert m.life_years == pytest.approx(life, rel=1e-15)
    assert eol_range_km(case, metrics) == pytest.approx(300.0 * m.soh(NUMPY, 300.0, [life])[0], rel=1e-14)
    assert soh_at(case, metrics, 8.0) == m.soh(NUMPY, 300.0, [8.0])[0]
    t = float(years_to_eol(case, metrics))
    assert t < life  # this cell reaches 70 % before the car's life ends
    assert float(replacements(case, metrics)) == pytest.approx(life / t - 1, rel=1e-14)
    assert float(replacements(case, metrics, 2 * 150000.0)) == pytest.approx(2 * life / t - 1, rel=1e-14)
    r = ca.MX.sym("r")
    n = replacements(case, {"range_km": r})
    f = ca.Function("f", [r], [n, ca.jacobian(n, r)])
    value, slope = (float(v) for v in f(300.0))
    assert value == pytest.approx(life / t - 1, rel=1e-12)
    h = 1e-3  # central difference of the numpy path
    fd = (float(replacements(case, {"range_km": 300.0 + h})) - float(replacements(case, {"range_km": 300.0 - h}))) / (2 * h)
    assert slope == pytest.approx(fd, rel=1e-5) and slope < 0  # a longer-range pack lasts longer


def test_soh_after_a_symbolic_time():
    m = model(ambient_c=[-2.0, 0.0, 4.0, 9.0, 14.0, 18.0, 21.0, 20.0, 16.0, 10.0, 5.0, 1.0])
    for years in (0.0, 0.3, 6.85, 8.0, 39.99):  # the same month selection and interpolation as soh()
        assert m.soh_after(NUMPY, 300.0, years) == pytest.approx(m.soh(NUMPY, 300.0, [years])[0], rel=1e-14)
    assert m.soh_after(NUMPY, 300.0, 55.0) == m.soh_after(NUMPY, 300.0, 40.0)  # held at the horizon
    r, t = ca.MX.sym("r"), ca.MX.sym("t")
    q = m.soh_after_of(r, t)
    f = ca.Function("f", [r, t], [q, ca.gradient(q, r), ca.gradient(q, t)])
    value, d_r, d_t = (float(v) for v in f(300.0, 6.85))
    assert value == pytest.approx(m.soh_after(NUMPY, 300.0, 6.85), rel=1e-13)
    h = 1e-4  # central differences of the numpy path, inside one month
    assert d_r == pytest.approx((m.soh_after(NUMPY, 300.0 + h, 6.85) - m.soh_after(NUMPY, 300.0 - h, 6.85)) / (2 * h), rel=1e-5)
    assert d_t == pytest.approx((m.soh_after(NUMPY, 300.0, 6.85 + h) - m.soh_after(NUMPY, 300.0, 6.85 - h)) / (2 * h), rel=1e-6)
