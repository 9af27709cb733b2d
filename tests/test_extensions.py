"""Beyond the paper: regenerative braking, several drive cycles, Pareto fronts, the light
van and the extensions report.

Expected values come from the model's own traces recombined by hand (the regen energy balance),
from single-cycle Simulator runs combined by hand (the mix), and from the brute-force ``grid``
strategy (optima: the formulation's exact objective within 0.05 %).
"""

import math
import tomllib

import numpy as np
import pytest

from evopt import InputError, Simulator, load_problem
from evopt.model.batch import BatchModel
from evopt.model.cycle import METRIC_KEYS
from evopt.model.mix import CYCLE_METRIC_KEYS, cycle_key
from evopt.model.vehicle import Vehicle
from evopt.optimize.resolve import WARM_NAME
from evopt.names import FEASIBILITY_TOL
from evopt.optimize.sizer import Sizer
from evopt.problem import Problem
from evopt.studies import extensions
from evopt.studies.extensions import front

from .conftest import ROOT, TESLA, ZOE

ZOE_MIX = ROOT / "problems" / "renault_zoe_multicycle.toml"
TESLA_MIX = ROOT / "problems" / "tesla_model3_multicycle.toml"
VAN = ROOT / "problems" / "light_van.toml"
REL = 5e-4  # an optimum within 0.05 % of the best the grid finds


def goal(r):
    """The formulation's own exact objective at the result (constrained: cost + L1 violation)."""
    return r.stages[-1].objective_eur


# ------------------------------------------------------------------------------ regeneration

# designs: the paper's Zoe optimum; a small motor (the clip acts and the motor limits braking);
# a big battery and motor with a low charge limit (the charge limit acts)
REGEN_CASES = [
    (ZOE, [], (52.0, 110.0, 114.0)),
    (ZOE, [], (60.0, 25.0, 300.0)),
    (ZOE, ["regen.max_charge_power_kw=12"], (120.0, 300.0, 500.0)),
    (TESLA, ["regen.efficiency=0.9"], (131.9, 128.0, 120.939)),
]


@pytest.mark.parametrize("path,overrides,design", REGEN_CASES)
def test_regen_energy_balance(path, overrides, design):
    """Battery energy drawn for traction and auxiliaries, minus energy recuperated, equals the SoC
    drop times the usable energy: the left side from the power traces (eqs. 10-11 by hand), the
    right side from the SoC trace (eq. 12), to 1e-9 relative."""
    problem = load_problem(path, ["regen.enabled=true", *overrides])
    s = problem.spec
    e, p, _ = design
    sim = Simulator(problem).simulate(*design)
    tr = sim.traces
    dt = np.gradient(tr["time_s"])
    eta, eff = s.powertrain.inverter_efficiency, s.regen.efficiency
    p_out = tr["p_out_w"]
    p_dc = np.where(p_out > 0, p_out / eta, eta * p_out)  # eq. 10, and run backwards while braking
    drawn_wh = np.sum((np.maximum(p_dc, 0) + s.powertrain.aux_power_w) * dt) / 3600
    recuperated_w = np.minimum(eff * np.minimum(np.maximum(-p_dc, 0), eta * 1000 * p), 1000 * s.regen.max_charge_power_kw)
    recuperated_wh = np.sum(recuperated_w * dt) / 3600
    usable_wh = e * s.battery.usable_fraction * 1000
    soc_drop_wh = (s.battery.soc_initial - tr["soc"][-1]) * usable_wh
    assert recuperated_wh > 0
    assert drawn_wh - recuperated_wh == pytest.approx(soc_drop_wh, rel=1e-9)
    # and the model's own bookkeeping of the same quantities
    np.testing.assert_allclose(tr["p_regen_w"], recuperated_w, rtol=1e-12, atol=1e-9)
    assert sim.metrics["regen_wh"] == pytest.approx(recuperated_wh, rel=1e-9)
    assert sim.metrics["energy_wh"] == pytest.approx(drawn_wh - recuperated_wh, rel=1e-9)
    assert sim.metrics["soc_end"] == pytest.approx(tr["soc"][-1], rel=1e-12)


def test_regen_limits_act_where_designed():
    base = load_problem(ZOE, ["regen.enabled=true"])
    eta = base.spec.powertrain.inverter_efficiency
    small = Simulator(base).simulate(60.0, 25.0, 300.0)  # motor limit: at most eff * eta * P_max
    assert small.traces["p_regen_w"].max() == pytest.approx(0.7 * eta * 25e3, rel=1e-12)
    capped = Simulator(base.with_overrides(["regen.max_charge_power_kw=12"])).simulate(120.0, 300.0, 500.0)
    assert capped.traces["p_regen_w"].max() == pytest.approx(12e3, rel=1e-12)
    assert np.sum(capped.traces["p_regen_w"] >= 12e3 * (1 - 1e-12)) > 10


def test_batch_stays_exact_with_regen_and_a_mix():
    problem = load_problem(ZOE_MIX, ["regen.enabled=true", "regen.max_charge_power_kw=20"])
    model = BatchModel(problem)
    assert model.method == "auto" and len(model.parts) == 3
    rng = np.random.default_rng(7)
    X = np.column_stack([rng.uniform(50, 150, 12), np.r_[rng.uniform(100, 500, 9), 20.0, 30.0, 40.0],
                         rng.uniform(100, 600, 12)])
    got = model.metrics(X)
    sim = Simulator(problem)
    assert set(got) == set(sim.metric_keys)
    for i, x in enumerate(X):
        ref = sim.metrics(*x)
        for k, v in ref.items():
            assert got[k][i] == pytest.approx(v, rel=1e-9, abs=1e-12), k


@pytest.mark.parametrize("formulation", ["penalty", "constrained"])
def test_formulations_with_regen_match_grid(formulation):
    problem = load_problem(ZOE, ["regen.enabled=true", "regen.max_charge_power_kw=15"])
    sizer = Sizer(problem, "direct_ipopt")
    r = sizer.solve(formulation)
    g = sizer.with_config("grid").solve(formulation) if hasattr(sizer, "with_config") else Sizer(problem, "grid").solve(formulation)
    assert r.success
    assert goal(r) <= goal(g) * (1 + REL)
    if formulation == "constrained":  # the conservative smoothing: exactly feasible, and at the grid's cost
        assert goal(r) == pytest.approx(goal(g), rel=REL)
        for name, c in r.constraints.items():
            assert c.margin >= -FEASIBILITY_TOL * max(1.0, abs(c.limit)), name


def test_constrained_regen_smoothing_is_conservative():
    """Smoothed battery power >= exact one at every step: a smooth-feasible design is feasible."""
    import casadi as ca

    from evopt.model.cycle import expressions
    from evopt.model.ops import UpperBattery as _SmoothBattery
    from evopt.model.vehicle import Vehicle

    problem = load_problem(ZOE, ["regen.enabled=true", "regen.max_charge_power_kw=15"])
    vehicle = Vehicle(problem)
    for width in (1000.0, 10.0, 1.0):
        for design in [(52.0, 110.0, 114.0), (60.0, 25.0, 300.0), (120.0, 300.0, 500.0)]:
            exact = np.asarray(expressions(vehicle, *design)["traces"]["p_batt_w"]).ravel()
            smooth_ex = expressions(vehicle, *design, ops=_SmoothBattery(width))
            smooth = np.asarray(ca.evalf(smooth_ex["traces"]["p_batt_w"])).ravel()
            demand = np.asarray(expressions(vehicle, *design)["traces"]["demand_w"]).ravel()
            ok = demand <= 1000 * design[1]  # the constrained formulation's feasible set: no clip
            assert np.all(smooth[ok] >= exact[ok] - 1e-9)
            assert np.max(smooth[ok] - exact[ok]) <= width  # within O(width)


def test_slack_refuses_regen_with_a_clear_message():
    problem = load_problem(ZOE, ["regen.enabled=true"])
    with pytest.raises(InputError) as err:
        Sizer(problem, "ipopt").nlp("slack")
    assert err.value.key == "regen.enabled"
    assert "slack formulation needs regen.enabled = false" in str(err.value)
    assert "penalty or constrained" in str(err.value)


# ------------------------------------------------------------------------------ several cycles

def hand_mix(problem, design):
    """The mix's metrics from single-cycle Simulator runs, combined by hand."""
    weights = [e.weight for e in problem.spec.cycle.mix]
    weights = [w / sum(weights) for w in weights]
    names = [e.name for e in problem.spec.cycle.mix]
    on = problem.spec.cycle.range_on or "all"
    single = {n: Simulator(load_problem(ZOE, [f"cycle.name={n}", *_same(problem)])).metrics(*design) for n in names}
    spec = sum(w * single[n]["spec_wh_per_km"] for w, n in zip(weights, names))
    distance = sum(w * single[n]["distance_km"] for w, n in zip(weights, names))
    out = {
        "spec_wh_per_km": spec, "distance_km": distance, "energy_wh": spec * distance,
        "range_km": min(single[n]["range_km"] for n in (names if on == "all" else [on])),
        "peak_power_kw": max(m["peak_power_kw"] for m in single.values()),
        "peak_out_kw": max(m["peak_out_kw"] for m in single.values()),
        "soc_end": min(m["soc_end"] for m in single.values()),
        "mass_kg": single[names[0]]["mass_kg"], "perf_power_kw": single[names[0]]["perf_power_kw"],
        "regen_wh": distance * sum(w * single[n]["regen_wh"] / single[n]["distance_km"] for w, n in zip(weights, names)),
    }
    for n in names:
        out.update({cycle_key(k, n): single[n][k] for k in CYCLE_METRIC_KEYS})
    return out


def _same(problem):
    return ["regen.enabled=true"] if problem.spec.regen.enabled else []


MIX_VARIANTS = [
    [],
    ["cycle.range_on=udds"],
    ["regen.enabled=true", 'cycle.mix=[{name="udds", weight=2}, {name="hwfet", weight=1}, {name="wltc_class3b", weight=1}]'],
]


@pytest.mark.parametrize("overrides", MIX_VARIANTS, ids=["all", "range_on_udds", "regen_unnormalised"])
def test_mix_metrics_are_the_hand_combination_of_single_cycles(overrides):
    problem = load_problem(ZOE_MIX, overrides)
    sim = Simulator(problem)
    batch = BatchModel(problem)
    for design in [(52.0, 110.0, 114.0), (90.0, 45.0, 400.0), (140.0, 300.0, 600.0)]:
        want = hand_mix(problem, design)
        got = sim.metrics(*design)
        assert set(got) == set(want) == set(METRIC_KEYS) | {cycle_key(k, n) for n in problem.cycle_names for k in CYCLE_METRIC_KEYS}
        for k, v in want.items():
            assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
        fast = batch.metrics(np.array([design]))
        for k, v in want.items():
            assert fast[k][0] == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_mix_simulation_traces_back_to_back():
    problem = load_problem(ZOE_MIX)
    sim = Simulator(problem).simulate(52.0, 110.0, 114.0)
    assert [p.traces["time_s"].size for p in sim.parts] == [c.n_samples for c in problem.mix]
    assert sim.traces["time_s"].size == problem.cycle.n_samples == sum(c.n_samples for c in problem.mix)
    assert np.all(np.diff(sim.traces["time_s"]) > 0)
    starts = np.flatnonzero(np.diff(sim.traces["cycle_index"])) + 1
    assert np.all(sim.traces["soc"][starts] > sim.traces["soc"][starts - 1])  # each cycle from soc_initial
    assert sim.traces["distance_km"][-1] == pytest.approx(sum(c.distance_km for c in problem.mix), rel=1e-12)


@pytest.mark.parametrize("formulation", ["penalty", "constrained", pytest.param("slack", marks=pytest.mark.slow)])
def test_mix_optimum_matches_grid(formulation):
    problem = load_problem(ZOE_MIX)
    r = Sizer(problem, "direct_ipopt").solve(formulation)
    g = Sizer(problem, "grid").solve(formulation)
    assert r.success
    assert goal(r) == pytest.approx(goal(g), rel=REL)
    assert r.metrics["range_km"] == pytest.approx(min(r.metrics[cycle_key("range_km", n)] for n in problem.cycle_names), rel=1e-12)
    if formulation == "constrained":
        assert r.metrics["range_km"] >= problem.spec.requirements.range_min_km * (1 - FEASIBILITY_TOL)


def test_mix_constrained_has_one_range_and_soc_row_per_cycle():
    problem = load_problem(ZOE_MIX)
    nlp = Sizer(problem).nlp("constrained", path="per_step")
    steps = sum(c.n_samples for c in problem.mix)
    assert len(nlp.g_index["range"]) == 3 and len(nlp.g_index["soc"]) == 3
    assert len(nlp.g_index["power"]) == steps
    assert nlp.ng == 3 + steps + 2 + 3
    condensed = Sizer(problem).nlp("constrained")  # one peak row per envelope quadratic of each cycle
    pieces = sum(len(part.envelope) for part in condensed.condensed.parts)
    assert condensed.path == "condensed" and len(condensed.g_index["power"]) == pieces < 10
    assert condensed.ng == 3 + pieces + 2 + 3
    for path in ("per_step", "auto"):
        on_udds = Sizer(problem.with_overrides(["cycle.range_on=udds"])).nlp("constrained", path=path)
        assert len(on_udds.g_index["range"]) == 1


@pytest.mark.slow
@pytest.mark.parametrize("formulation", ["penalty", "constrained"])
@pytest.mark.parametrize("overrides", [[], ["cycle.range_on=udds"], ["regen.enabled=true"]])
def test_tesla_mix_matches_grid(formulation, overrides):
    problem = load_problem(TESLA_MIX, overrides)
    r = Sizer(problem, "direct_ipopt").solve(formulation)
    g = Sizer(problem, "grid").solve(formulation)
    assert goal(r) <= goal(g) * (1 + REL)


# ------------------------------------------------------------------------------ Pareto fronts

def test_range_front_matches_grid():
    problem = load_problem(ZOE, ["variables.battery_capacity_kwh=[20, 250]"])
    rows, checks = front(problem, "range_min_km", [200.0, 300.0, 450.0, 600.0], check_every=1, grid=True,
                         study="pareto_range", car="zoe")
    assert [r["range_min_km"] for r in rows] == [200.0, 300.0, 450.0, 600.0]
    assert all(r["success"] for r in rows)
    assert [r["solver"] for r in rows] == ["direct_ipopt"] + [WARM_NAME] * 3  # one cold start, then warm
    costs = [r["cost_eur"] for r in rows]
    assert all(b > a for a, b in zip(costs, costs[1:]))
    for r in rows:  # range active along the front, met to the feasibility tolerance
        assert r["metrics.range_km"] == pytest.approx(r["range_min_km"], rel=1e-5)
    assert len(checks) == 3
    for c in checks:
        assert abs(c["rel_to_grid"]) <= REL, c
        assert abs(c["rel_to_cold"]) <= 1e-6, c
    # the front at 300 km is the problem file's own constrained optimum (same NLP parameters)
    ref = Sizer(load_problem(ZOE), "grid").solve("constrained")
    assert rows[1]["cost_eur"] == pytest.approx(ref.cost_eur, rel=REL)


def test_payload_front_matches_grid_and_fresh_problems():
    problem = load_problem(ZOE, ["variables.payload_kg=0"])
    rows, checks = front(problem, "payload_kg", [0.0, 250.0, 500.0], check_every=1, grid=True)
    assert [r["x.payload_kg"] for r in rows] == [0.0, 250.0, 500.0]
    for c in checks:
        assert abs(c["rel_to_grid"]) <= REL, c
    fresh = Sizer(load_problem(ZOE, ["variables.payload_kg=500"]), "grid").solve("constrained")
    assert rows[-1]["goal_eur"] == pytest.approx(goal(fresh), rel=REL)


def test_van_payload_sweep_grows_and_meets_its_range():
    van = load_problem(VAN, ["variables.payload_kg=0"])
    rows, checks = front(van, "payload_kg", [0.0, 600.0, 1200.0], check_every=1, grid=True)
    for c in checks:
        assert abs(c["rel_to_grid"]) <= REL, c
    for a, b in zip(rows, rows[1:]):
        assert b["cost_eur"] > a["cost_eur"]
        assert b["x.battery_capacity_kwh"] > a["x.battery_capacity_kwh"]
        assert b["x.peak_power_kw"] > a["x.peak_power_kw"]
    assert all(r["metrics.range_km"] >= 200.0 * (1 - 1e-6) for r in rows)
    # loaded, the performance point (10 % at 80 km/h) sets the motor; empty, the cycle's peak does
    assert rows[-1]["constraints.perf.margin"] <= 1e-3 < rows[-1]["constraints.power.margin"]
    assert rows[0]["constraints.power.margin"] <= 1e-3 < rows[0]["constraints.perf.margin"]


# ------------------------------------------------------------------------------ problem files

def test_shipped_extension_problems_load():
    for path in (ZOE_MIX, TESLA_MIX):
        p = load_problem(path)
        assert p.is_mix and p.cycle_names == ("wltc_class3b", "udds", "hwfet")
        assert p.cycle_weights == pytest.approx((0.5, 0.25, 0.25))
        assert p.range_cycles == (0, 1, 2)
        single = load_problem(str(path).replace("_multicycle", ""))
        assert p.spec.model_dump(exclude={"name", "cycle"}) == single.spec.model_dump(exclude={"name", "cycle"})
    van = load_problem(VAN)
    assert van.bounds == [(40.0, 150.0), (60.0, 300.0), (0.0, 1200.0)]
    text = VAN.read_text()
    body = [ln for ln in text.splitlines() if "=" in ln and not ln.lstrip().startswith("#")]
    assert all("#" in ln for ln in body), "every value of the van is commented"


def zoe_data():
    return tomllib.loads(ZOE.read_text())


def with_cycle(cycle: dict) -> dict:
    data = zoe_data()
    data["cycle"] = cycle
    return data


W = {"name": "wltc_class3b", "weight": 0.5}
BAD_CYCLES = [
    ({"mix": [W, {"name": "udds", "weight": -0.25}]}, "cycle.mix[1].weight", "must be positive (> 0), got -0.25"),
    ({"mix": [W, {"name": "udds", "weight": 0}]}, "cycle.mix[1].weight", "must be positive"),
    ({"mix": [W, {"name": "udds", "weight": math.nan}]}, "cycle.mix[1].weight", "must be finite"),
    ({"mix": [W, {"name": "udds", "weight": "0.5"}]}, "cycle.mix[1].weight", "remove the quotes"),
    ({"mix": [W, {"name": "udds"}]}, "cycle.mix[1].weight", "missing key"),
    ({"mix": [W, {"name": "udsd", "weight": 1}]}, "cycle.mix[1].name", "did you mean 'udds'"),
    ({"mix": [W, {"name": "udds", "file": "x.csv", "weight": 1}]}, "cycle.mix[1]", "both 'name' and 'file'"),
    ({"mix": [W, {"weight": 1}]}, "cycle.mix[1]", "needs 'name'"),
    ({"mix": [W, {"name": "udds", "wieght": 1}]}, "cycle.mix[1].wieght", "did you mean 'weight'"),
    ({"mix": [W, "udds"]}, "cycle.mix[1]", "must be a table"),
    ({"mix": "udds"}, "cycle.mix", "must be an array of tables"),
    ({"mix": []}, "cycle.mix", "at least one cycle"),
    ({"mix": [W, dict(W)]}, "cycle.mix[1]", "already in the mix"),
    ({"mix": [W], "range_on": "udds"}, "cycle.range_on", "must be 'all' or a cycle of the mix (wltc_class3b)"),
    ({"mix": [W], "range_on": "al"}, "cycle.range_on", "did you mean 'all'"),
    ({"mix": [W], "range_on": 1}, "cycle.range_on", "must be a string"),
    ({"mix": [W], "name": "udds"}, "cycle", "both 'name' and 'mix'"),
    ({"mix": [W], "file": "x.csv"}, "cycle", "both 'file' and 'mix'"),
    ({"name": "udds", "range_on": "all"}, "cycle.range_on", "applies to a cycle.mix only"),
    ({}, "cycle", "or 'mix'"),
    ({"mix": [W, {"file": "no_such.csv", "weight": 1}]}, "cycle.mix[1].file", "file not found"),
]


@pytest.mark.parametrize("cycle,key,expected", BAD_CYCLES, ids=[f"{k}:{e[:20]}" for _, k, e in BAD_CYCLES])
def test_bad_cycle_mix_rejected(cycle, key, expected):
    with pytest.raises(InputError) as err:
        Problem.from_dict(with_cycle(cycle), "bad.toml")
    msg = str(err.value)
    assert err.value.key == key, msg
    assert msg.startswith(f"bad.toml: {key}: "), msg
    assert expected in msg, msg
    assert "\n" not in msg


def test_mix_errors_name_the_file_line(tmp_path):
    bad = tmp_path / "bad.toml"
    text = ZOE_MIX.read_text().replace('{ name = "udds", weight = 0.25 }', '{ name = "udds", weight = -0.25 }')
    bad.write_text(text)
    with pytest.raises(InputError) as err:
        load_problem(bad)
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith("mix = ["))
    assert str(err.value).startswith(f"{bad}:{line}: cycle.mix[1].weight: must be positive")


def test_mix_overrides():
    p = load_problem(ZOE, ['cycle.mix=[{name="udds", weight=1}, {name="hwfet", weight=3}]', "cycle.range_on=hwfet"])
    assert p.cycle_names == ("udds", "hwfet") and p.cycle_weights == (0.25, 0.75) and p.range_cycles == (1,)
    single = load_problem(ZOE_MIX, ["cycle.name=udds"])  # name replaces the mix (and its range_on)
    assert not single.is_mix and single.cycle.name == "udds"
    assert load_problem(ZOE_MIX, ["variables.payload_kg=300"]).with_overrides(["cycle.range_on=udds"]).range_cycles == (1,)
    with pytest.raises(InputError) as err:
        load_problem(ZOE_MIX, ["cycle.range_on=nedc"])
    assert err.value.source == "overrides" and err.value.key == "cycle.range_on"
    with pytest.raises(InputError) as err:
        load_problem(ZOE_MIX, ['cycle.mix=[{name="udds", weight=0}]'])
    assert err.value.source == "overrides" and err.value.key == "cycle.mix[0].weight"


def test_mix_from_files_and_per_cycle(tmp_path):
    (tmp_path / "hill.csv").write_text("time_s,speed_kmh,grade\n0,0,0.05\n1,20,0.05\n2,30,0.05\n3,30,0\n4,0,0\n")
    data = with_cycle({"mix": [{"file": "hill.csv", "weight": 1}, {"name": "udds", "weight": 3}], "range_on": "hill"})
    p = Problem.from_dict(data, "x.toml", base_dir=tmp_path)
    assert p.cycle_names == ("hill", "udds") and p.range_cycles == (0,)
    parts = p.per_cycle()
    assert [q.cycle.name for q in parts] == ["hill", "udds"] and not any(q.is_mix for q in parts)
    assert Simulator(p).metrics(52, 110, 114)["range_km"] == pytest.approx(Simulator(parts[0]).metrics(52, 110, 114)["range_km"])
    from evopt.model.vehicle import Vehicle

    assert Vehicle(p).perf_power_w(1700.0) == Vehicle(parts[1]).perf_power_w(1700.0)  # no cycle needed
    with pytest.raises(ValueError, match="per_cycle"):
        Vehicle(p).steps


# ------------------------------------------------------------------------------ the report

@pytest.mark.slow
def test_extension_tables_fast_give_a_full_report(tmp_path):
    """The studies' tables (fast) written and reported: every section, table and figure."""
    from evopt.report import extensions as report
    from evopt.report.tables import write_rows

    for name, rows in extensions.extension_tables(fast=True).items():
        write_rows(rows, tmp_path / name)
    report.write_report(tmp_path, fast=True)
    text = (tmp_path / "extensions.md").read_text()
    for heading in ("### Regenerative braking", "### Several drive cycles", "### Pareto fronts", "### A light commercial van",
                    "### Checks"):
        assert heading in text
    for name in ["ext_regen.png", "ext_multicycle.png", "ext_van_payload.png", "ext_pareto_zoe.png", "ext_pareto_tesla.png"]:
        assert (tmp_path / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"(figures/{name})" in text
    rows = (tmp_path / "ext_checks.csv").read_text().splitlines()
    header = rows[0].split(",")
    rel = header.index("rel_to_cold")
    assert all(abs(float(r.split(",")[rel])) <= REL for r in rows[1:] if r.split(",")[rel])


# the fidelity options: a motor map (linear, left-nearest; braking at fraction 0 or at |P| / P_max),
# a transmission, battery efficiency and internal resistance, backward differences; the last
# two cases make the motor and the charge limit act
ZOE_ZE50 = ROOT / "problems" / "renault_zoe_ze50.toml"
M3_RWD = ROOT / "problems" / "tesla_model3_rwd.toml"
OPTION_REGEN_CASES = [
    (ZOE_ZE50, [], (54.66, 100.0, 0.0)),
    (M3_RWD, ["cycle.name=udds"], (54.0, 239.0, 100.0)),
    (ZOE_ZE50, ['motor_map.regen="same_fraction"', "regen.efficiency=0.8", "regen.max_charge_power_kw=20",
                "battery.internal_resistance_ohm=0.1"], (40.0, 120.0, 300.0)),
    (M3_RWD, ['motor_map.regen="same_fraction"', 'model.acceleration="central"'], (60.0, 15.0, 200.0)),
]


def _map_by_hand(table, fraction):
    xs, ys = np.array(table.fraction), np.array(table.efficiency)
    if table.interpolation == "linear":
        return np.interp(fraction, xs, ys)
    return ys[np.searchsorted(xs, fraction, side="right") - 1]


@pytest.mark.parametrize("path,overrides,design", OPTION_REGEN_CASES)
def test_regen_energy_balance_with_fidelity_options(path, overrides, design):
    """As test_regen_energy_balance, through the map, transmission and battery losses by hand:
    chemical energy drawn equals the SoC drop times the usable energy, to 1e-9 relative."""
    problem = load_problem(path, overrides)
    s = problem.spec
    e, p, _ = design
    sim = Simulator(problem).simulate(*design)
    tr = sim.traces
    dt = Vehicle(problem).steps["dt_s"]
    eta, table, p_w = s.powertrain.inverter_efficiency, s.motor_map, 1000 * p
    p_out = tr["p_out_w"]
    drive = _map_by_hand(table, np.maximum(p_out, 0) / p_w)
    brake = table.efficiency[0] if table.regen == "zero_fraction" else _map_by_hand(table, np.maximum(-p_out, 0) / p_w)
    p_dc = np.where(p_out > 0, p_out / (eta * drive), eta * brake * p_out)
    recuperated_w = np.minimum(s.regen.efficiency * np.minimum(np.maximum(-p_dc, 0), eta * brake * p_w),
                               1000 * s.regen.max_charge_power_kw)
    p_term = np.maximum(p_dc, 0) + s.powertrain.aux_power_w - recuperated_w
    b = s.battery
    p_chem = p_term
    if b.internal_resistance_ohm:
        r = b.internal_resistance_ohm * s.vehicle.battery_capacity_kwh / e
        v = b.open_circuit_voltage_v or b.nominal_voltage_v
        p_chem = v * (v - np.sqrt(v * v - 4 * r * p_term)) / (2 * r)
    p_chem = np.where(p_chem > 0, p_chem / b.efficiency, p_chem * b.efficiency)
    usable_wh = e * b.usable_fraction * 1000
    assert np.sum(recuperated_w * dt) > 0
    np.testing.assert_allclose(tr["p_term_w"], p_term, rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(tr["p_chem_w"], p_chem, rtol=1e-10, atol=1e-8)
    assert np.sum(p_chem * dt) / 3600 == pytest.approx((b.soc_initial - tr["soc"][-1]) * usable_wh, rel=1e-9)
    assert sim.metrics["energy_wh"] == pytest.approx(np.sum(p_term * dt) / 3600, rel=1e-9)
    assert sim.metrics["regen_wh"] == pytest.approx(np.sum(recuperated_w * dt) / 3600, rel=1e-9)
    assert sim.metrics["soc_end"] == pytest.approx(tr["soc"][-1], rel=1e-12)
