"""evopt.batch.BatchModel against the CasADi model (Simulator), design by design.

Expected values come from ``Simulator(problem).metrics`` (the model of docs/model.md, in
CasADi); the batch evaluator must agree to 1e-9 relative on every key of METRIC_KEYS, on both of
its paths (the table path and the per-step path) and on any mix of them. Speed is measured in
benchmarks/bench_evaluation.py, not here.
"""

import dataclasses

import numpy as np
import pytest

from evopt import Cycle, Simulator, shipped_cycles
from evopt.model import batch
from evopt.model.batch import BatchModel
from evopt.model.cycle import METRIC_KEYS, power_chain
from evopt.model.envelope import upper_envelope

RTOL = 1e-9


def random_designs(n, seed, e=(50.0, 150.0), p=(100.0, 500.0), load=(100.0, 600.0)):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(*e, n), rng.uniform(*p, n), rng.uniform(*load, n)])


def assert_matches(problem, X, got, sim=None):
    sim = sim or Simulator(problem)
    assert set(got) == set(METRIC_KEYS)
    for k in METRIC_KEYS:
        assert got[k].shape == (len(X),), k
    for i, x in enumerate(X):
        ref = sim.metrics(*x)
        for k in METRIC_KEYS:
            np.testing.assert_allclose(got[k][i], ref[k], rtol=RTOL, atol=0, err_msg=f"{k} at design {x}")


@pytest.fixture(scope="module")
def zoe_sim(zoe):
    return Simulator(zoe)


@pytest.fixture(scope="module")
def zoe_batch(zoe):
    return BatchModel(zoe)


@pytest.mark.parametrize("car", ["zoe", "tesla"])
def test_matches_simulator_inside_bounds(car, request):
    problem = request.getfixturevalue(car)
    X = random_designs(40, seed=1)
    model = BatchModel(problem)
    assert model.table_mask(X).all()  # inside the paper's bounds the clip never acts
    assert_matches(problem, X, model.metrics(X))


def test_demand_fit_reproduces_the_casadi_trace(zoe, zoe_sim, zoe_batch):
    m_ref, A, B, C = zoe_batch.demand_coefficients
    assert np.all(A >= 0)  # convex in the mass: k_Cu (r dF/dm)^2
    for e, p, load in [(52.0, 110.0, 114.0), (150.0, 100.0, 600.0), (50.0, 30.0, 0.0)]:
        sim = zoe_sim.simulate(e, p, load)
        t = sim.metrics["mass_kg"] - m_ref
        demand = sim.traces["demand_w"]
        fit = (A * t + B) * t + C
        assert np.max(np.abs(fit - demand)) <= 1e-12 * np.max(np.abs(demand))


def test_clipped_designs_go_per_step(zoe, zoe_sim, zoe_batch):
    X = random_designs(25, seed=2, p=(5.0, 45.0))  # below the cycle's peak demand (about 50 kW)
    assert not zoe_batch.table_mask(X).any()
    got = zoe_batch.metrics(X)
    assert np.all(got["peak_out_kw"] < got["peak_power_kw"])  # the clip acts
    assert_matches(zoe, X, got, zoe_sim)


def test_outside_the_precomputed_mass_range(zoe, zoe_sim, zoe_batch):
    X = np.array([[150.0, 300.0, 2500.0], [20.0, 300.0, 0.0], [400.0, 450.0, 100.0], [5.0, 150.0, 0.0]])
    m = zoe_batch.vehicle.mass_kg(X[:, 0], X[:, 2])
    lo, hi = zoe_batch.mass_range_kg
    assert np.all((m < lo) | (m > hi))
    assert not zoe_batch.table_mask(X).any()
    assert_matches(zoe, X, zoe_batch.metrics(X), zoe_sim)


def test_regen_enabled(zoe):
    problem = zoe.with_overrides({"regen.enabled": True})
    model = BatchModel(problem)
    X = np.vstack([random_designs(20, seed=3), random_designs(10, seed=4, p=(20.0, 90.0))])
    mask = model.table_mask(X)
    assert mask[:20].all() and not mask[20:].all()  # a motor below 73.6 kW limits braking: per step
    got = model.metrics(X)
    assert np.all(got["regen_wh"] > 0)
    assert_matches(problem, X, got)


def test_mixed_batch_with_a_small_chunk(zoe, zoe_sim, zoe_batch):
    X = np.vstack([random_designs(20, seed=5), random_designs(10, seed=6, p=(5.0, 45.0)),
                   random_designs(5, seed=7, load=(1500.0, 3000.0))])
    X = X[np.random.default_rng(8).permutation(len(X))]
    X_before = X.copy()
    small = BatchModel(zoe, chunk_size=7, fallback_elements=3 * zoe.cycle.n_samples)
    got = small.metrics(X)
    np.testing.assert_array_equal(X, X_before)  # the input is not written
    assert_matches(zoe, X, got, zoe_sim)
    full = zoe_batch.metrics(X)
    for k in METRIC_KEYS:
        np.testing.assert_allclose(got[k], full[k], rtol=1e-14, atol=0, err_msg=k)


def test_empty_and_single(zoe, zoe_sim, zoe_batch):
    none = zoe_batch.metrics(np.empty((0, 3)))
    assert set(none) == set(METRIC_KEYS) and all(v.shape == (0,) for v in none.values())
    assert zoe_batch.table_mask(np.empty((0, 3))).shape == (0,)
    one = [[52.0, 110.0, 114.0]]  # the paper's Zoe optimum (Section 3.1)
    assert_matches(zoe, one, zoe_batch.metrics(one), zoe_sim)


@pytest.mark.parametrize("X", [np.ones(3), np.ones((4, 2)), [[52.0, np.nan, 114.0]], [[np.inf, 100.0, 1.0]]])
def test_rejects_bad_designs(zoe_batch, X):
    with pytest.raises(ValueError):
        zoe_batch.metrics(X)


def test_other_cycles_grades_and_repeats(zoe):
    X = np.vstack([random_designs(6, seed=9), random_designs(2, seed=10, p=(5.0, 45.0))])
    for name in shipped_cycles():
        problem = zoe.with_overrides({"cycle.name": name})
        assert_matches(problem, X, BatchModel(problem).metrics(X))
    c = zoe.cycle
    hilly = Cycle("hilly", c.time_s, c.speed_ms, 0.06 * np.sin(np.linspace(0.0, 25.0, c.n_samples)))
    for cycle in (hilly, c.repeated(2)):  # a graded cycle; identical steps repeated
        problem = dataclasses.replace(zoe, cycle=cycle)
        assert_matches(problem, X, BatchModel(problem).metrics(X))


def _scaled_chain(spec, ops, demand_w, p_max_kw):  # a numpy power chain 1 % off the model's
    out = power_chain(spec, ops, demand_w, p_max_kw)
    return {**out, "p_batt_w": 1.01 * out["p_batt_w"]}


def _scaled_envelope(*args, **kwargs):  # a peak-demand table 1 % off the model's
    locs, coef = upper_envelope(*args, **kwargs)
    return locs, 1.01 * coef


def test_casadi_method(zoe, zoe_sim):
    X = np.vstack([random_designs(3, seed=11), random_designs(2, seed=12, p=(5.0, 45.0))])
    assert_matches(zoe, X, BatchModel(zoe, method="casadi").metrics(X), zoe_sim)
    with pytest.raises(ValueError):
        BatchModel(zoe, method="fast")


@pytest.mark.parametrize("name, wrong, why", [("power_chain", _scaled_chain, "power chain"),
                                              ("upper_envelope", _scaled_envelope, "batch result 'peak_power_kw'")])
def test_the_self_check_catches_a_numpy_path_that_disagrees(zoe, zoe_sim, monkeypatch, name, wrong, why):
    """The model changed in a way the batch evaluator does not know (here: a numpy step 1 % off the
    CasADi model): caught at construction, and every design then goes through CasADi, exactly."""
    X = np.vstack([random_designs(3, seed=11), random_designs(2, seed=12, p=(5.0, 45.0))])
    monkeypatch.setattr(batch, name, wrong)
    with pytest.warns(RuntimeWarning, match=f"{why}.*CasADi model instead"):
        model = BatchModel(zoe)
    assert model.method == "casadi"
    assert_matches(zoe, X, model.metrics(X), zoe_sim)


def test_problem_objective_matches_single_design_path(zoe):
    """Problem.objective (docs/problem-files.md and docs/json.md) against the one-design CasADi path, to 1e-9."""
    from evopt.model.parameters import param_values

    problem = zoe
    X = np.array([[52.0, 110.0, 114.0], [80.0, 60.0, 300.0], [140.0, 400.0, 550.0]])
    J = problem.objective(X)
    prm = param_values(problem)
    sim = Simulator(problem)
    for row, j in zip(X, J):
        m = sim.metrics(*row)
        x = dict(zip(("battery_capacity_kwh", "peak_power_kw", "payload_kg"), row))
        capex = prm["battery_eur_per_kwh"] * x["battery_capacity_kwh"] + prm["motor_eur_per_kw"] * x["peak_power_kw"]  # eq. 21
        opex = prm["electricity_eur_per_kwh"] * m["spec_wh_per_km"] / 1000 * prm["distance_km"]  # eq. 22
        pen = (1.0 * max(300 - m["range_km"], 0) ** 2 + 5000 * max(m["peak_power_kw"] - row[1], 0)
               + 5000 * max(m["perf_power_kw"] - row[1], 0) + 5000 * max(row[1] / 0.97 - 3 * row[0], 0)
               + 1e5 * max(0.2 - m["soc_end"], 0))  # Table 1 with the problem file's weights
        assert j == pytest.approx(capex + opex + pen, rel=1e-9)


def test_problem_pickles_without_its_evaluator():
    """Sweep workers receive problems by pickle: the cached evaluator (~9 MB) stays behind."""
    import pickle

    from evopt import load_problem

    from .conftest import ZOE

    problem = load_problem(ZOE)
    J = problem.objective([[60.0, 120.0, 100.0]])
    data = pickle.dumps(problem)
    assert len(data) < 1_000_000
    assert pickle.loads(data).objective([[60.0, 120.0, 100.0]])[0] == pytest.approx(J[0], rel=1e-12)
