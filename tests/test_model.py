import math

import numpy as np
import pytest

from evopt import Simulator, load_problem

from .conftest import TESLA, ZOE

# The paper's reported optima and cycle results: Section 3.1 (Zoe), Section 3.2 (Model 3).
PAPER = {
    "zoe": (ZOE, (52.0, 110.0, 114.0), {"spec_wh_per_km": 196, "range_km": 238, "peak_out_kw": 49.6, "soc_end": 0.85}),
    "tesla": (TESLA, (131.9, 128.0, 120.939), {"spec_wh_per_km": 227, "range_km": 523, "peak_out_kw": 59.6, "soc_end": 0.91}),
}


@pytest.mark.parametrize("car", sorted(PAPER))
def test_reproduces_paper_within_2_percent(car):
    path, x, expected = PAPER[car]
    m = Simulator(load_problem(path)).metrics(*x)
    for key, value in expected.items():
        assert m[key] == pytest.approx(value, rel=0.02), key
    assert m["distance_km"] == pytest.approx(23.26, rel=0.002)  # paper, Section 4


def test_hand_computed_steps(zoe):
    """Eqs. 1-13 by hand at single steps, for the Zoe at E 60 kWh, P 30 kW (so the clip acts), 200 kg."""
    e, p, load = 60.0, 30.0, 200.0
    sim = Simulator(zoe).simulate(e, p, load)
    tr = sim.traces
    mass = 1577 - 326 + 326 / 52 * e + load
    v = tr["speed_ms"]
    for k in (30, 1000, 1570):
        a = (v[k + 1] - v[k - 1]) / 2.0  # central difference at 1 Hz
        f = 0.012 * mass * 9.81 + 0.5 * 1.295 * 0.3 * 2.79 * v[k] ** 2 + mass * a
        torque = f * 0.33
        demand = f * v[k] + 400 + 2e-3 * torque**2 + 2e-5 * (v[k] / 0.33) ** 2
        p_out = min(demand, 1000 * p)
        p_batt = max(p_out / 0.97, 0.0)
        assert tr["accel_ms2"][k] == pytest.approx(a, rel=1e-12)
        assert tr["f_trac_n"][k] == pytest.approx(f, rel=1e-12)
        assert tr["demand_w"][k] == pytest.approx(demand, rel=1e-12)
        assert tr["p_out_w"][k] == pytest.approx(p_out, rel=1e-12)
        assert tr["p_batt_w"][k] == pytest.approx(p_batt, rel=1e-12, abs=1e-9)
        assert tr["current_a"][k] == pytest.approx((p_batt + 500) / 350, rel=1e-12)
    assert tr["p_out_w"].max() == pytest.approx(30e3, rel=1e-12)  # the clip of eq. 9 acts
    assert sim.metrics["mass_kg"] == pytest.approx(mass, rel=1e-12)
    q_ah = e * 0.9 * 1000 / 350  # eq. 13
    soc_end = 0.95 - np.sum(tr["current_a"] * np.gradient(tr["time_s"])) / (3600 * q_ah)  # eq. 12 summed
    assert sim.metrics["soc_end"] == pytest.approx(soc_end, rel=1e-12)
    assert tr["soc"][-1] == pytest.approx(soc_end, rel=1e-12)
    energy = np.sum((tr["p_batt_w"] + 500) * np.gradient(tr["time_s"])) / 3600  # eq. 15
    assert sim.metrics["spec_wh_per_km"] == pytest.approx(energy / zoe.cycle.distance_km, rel=1e-12)
    assert sim.metrics["range_km"] == pytest.approx(e * 0.9 * 1000 / (energy / zoe.cycle.distance_km), rel=1e-12)


def test_performance_point_by_hand(zoe):
    mass = 1691.0
    theta = math.atan(0.15)
    v = 120 / 3.6
    f = mass * 9.81 * (0.012 * math.cos(theta) + math.sin(theta)) + 0.5 * 1.295 * 0.3 * 2.79 * v**2
    p = f * v + 400 + 2e-3 * (f * 0.33) ** 2 + 2e-5 * (v / 0.33) ** 2
    m = Simulator(zoe).metrics(52, 110, 114)
    assert m["perf_power_kw"] == pytest.approx(p / 1000, rel=1e-12)
    assert m["perf_power_kw"] == pytest.approx(110, rel=0.02)  # the assumed performance point gives the paper's ~110 kW


def test_regen_raises_soc_while_braking(zoe):
    on = zoe.with_overrides(["regen.enabled=true"])
    off_m = Simulator(zoe).metrics(52, 110, 114)
    sim = Simulator(on).simulate(52, 110, 114)
    assert sim.metrics["spec_wh_per_km"] < off_m["spec_wh_per_km"]
    assert np.any(np.diff(sim.traces["soc"]) > 0)
    assert sim.traces["p_batt_w"].min() >= -50e3 - 1e-9  # the charge power limit
