"""The condensed exact NLP against the per-step one: same optimum, and the fallback where it is not exact."""

import numpy as np
import pytest

from evopt import load_problem
from evopt.inputs.solvers import load_solver
from evopt.model.costs import CAPEX, COST_TERMS, CostTerm
from evopt.model.parameters import param_values
from evopt.optimize.condensed import CompiledObjective, scalar_objective
from evopt.optimize.formulations import FORMULATIONS
from evopt.optimize.resolve import resolve, warm_config
from evopt.optimize.sizer import Sizer

from .conftest import ROOT, ZOE

# the Model 3's seasons file conditions its pack: per step on both paths, minutes a solve (nothing to
# compare here; tests/test_seasons.py checks the study's optima)
PROBLEMS = sorted(p.stem for p in (ROOT / "problems").glob("*.toml") if p.stem != "tesla_model3_rwd_seasons")
SLOW = ("renault_zoe_ze50_ageing", "tesla_model3_rwd_ageing",  # per step with the fade: ~10 s a solve
        "renault_zoe_ze50_winter")  # three thermal scenarios per step: ~5 s a solve
FALLBACK = {"renault_zoe_ze50": "a motor map", "tesla_model3_rwd": "a motor map",  # and battery losses
            "renault_zoe_ze50_ageing": "a motor map", "tesla_model3_rwd_ageing": "a motor map",
            "renault_zoe_ze50_winter": "a motor map",
            "renault_zoe_codesign": "decision variable", "performance_saloon": "decision variable"}  # co-design variables
J_REL = 1e-7


def per_step(solver="direct_ipopt"):
    cfg = load_solver(solver)
    return cfg.model_copy(update={"ipopt": cfg.ipopt.model_copy(update={"nlp": "per_step"})})


def both(problem, formulation, **changes):
    a = Sizer(problem, "direct_ipopt").solve(formulation, **changes)
    b = Sizer(problem, per_step()).solve(formulation, **changes)
    return a, b


def assert_same_optimum(a, b, x_rel):
    assert a.success and b.success
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=J_REL)
    for k in a.x:
        assert a.x[k] == pytest.approx(b.x[k], rel=x_rel, abs=1e-6)


@pytest.mark.parametrize("formulation", ["constrained", "penalty"])
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in PROBLEMS])
def test_shipped_optima_agree(name, formulation):
    problem = load_problem(ROOT / "problems" / f"{name}.toml")
    a, b = both(problem, formulation)
    # the per-step penalty NLP smooths the battery power (1 W): its x is off by that much on a flat J
    assert_same_optimum(a, b, 1e-7 if formulation == "constrained" else 2e-6)
    if name in FALLBACK:
        assert a.nlp.startswith(f"per_step: {FALLBACK[name]}") and a.objective_eur == b.objective_eur
    else:
        assert a.nlp == "condensed" and b.nlp == "per_step: selected (ipopt.nlp = per_step)"
    for k, c in a.constraints.items():  # shadow prices [EUR per unit] (None for the penalty formulation)
        if c.multiplier is not None:
            assert c.multiplier == pytest.approx(b.constraints[k].multiplier, rel=1e-5, abs=1e-3)


def test_condensed_constrained_nlp_is_small_and_its_multipliers_match_finite_differences(zoe):
    sizer = Sizer(zoe)
    nlp = sizer.nlp("constrained")
    assert nlp.path == "condensed" and nlp.ng < 10
    r = sizer.solve("constrained")
    base = r.objective_eur
    up = sizer.solve("constrained", range_min_km=param_values(zoe)["range_min_km"] + 1.0).objective_eur
    assert r.constraints["range"].multiplier == pytest.approx(up - base, rel=2e-3)


@pytest.mark.parametrize("seed", range(4))
def test_random_changes_that_move_the_mass_range(seed):
    """Prices, limits and a fixed payload outside the file's bounds: new tables, the same optimum."""
    rng = np.random.default_rng(seed)
    problem = load_problem(ZOE, ["variables.payload_kg=300"])  # fixed payload
    changes = {"variables.payload_kg": float(rng.uniform(700, 1500)),
               "costs.battery_eur_per_kwh": float(rng.uniform(80, 250)),
               "requirements.range_min_km": float(rng.uniform(250, 450))}
    sizer = Sizer(problem, "direct_ipopt")
    sizer.solve("constrained")
    a = sizer.solve("constrained", changes=changes)
    b = Sizer(problem, per_step()).solve("constrained", changes=changes)
    own, wider = sizer.tables(param_values(problem)), sizer.tables(param_values(problem, changes))  # the file's range, the wider one
    assert a.nlp == "condensed" and wider.mass_range_kg[0] < a.metrics["mass_kg"] < wider.mass_range_kg[1]
    assert a.metrics["mass_kg"] > own.mass_range_kg[1]
    assert_same_optimum(a, b, 1e-7)


@pytest.mark.parametrize("formulation", ["constrained", "penalty"])
@pytest.mark.parametrize("name", ["renault_zoe", "tesla_model3_multicycle"])
def test_regeneration_and_mixed_cycles(name, formulation):
    problem = load_problem(ROOT / "problems" / f"{name}.toml", ["regen.enabled=true"])
    a, b = both(problem, formulation)
    assert a.nlp == "condensed" and a.metrics["regen_wh"] > 0
    assert_same_optimum(a, b, 1e-7 if formulation == "constrained" else 2e-6)


def test_mix_without_the_peak_cycle():
    problem = load_problem(ROOT / "problems" / "renault_zoe_multicycle.toml", ["cycle.range_on=udds"])
    assert_same_optimum(*both(problem, "constrained"), 1e-7)


def test_motor_limited_regeneration_falls_back(zoe):
    """Below charge limit / (eff eta), the motor caps the braking power: the table is not exact there."""
    problem = zoe.with_overrides(["regen.enabled=true", "regen.max_charge_power_kw=400"])
    a, b = both(problem, "constrained")
    assert a.nlp.startswith("per_step: the condensed optimum")
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=J_REL)


def test_clip_at_the_penalty_optimum_falls_back(zoe):
    """A cheap power penalty puts the optimum below the peak demand (the clip acts): per step from there."""
    problem = zoe.with_overrides({"variables.peak_power_kw": [20.0, 500.0]})
    a, b = both(problem, "penalty", power_eur_per_kw=1.0, perf_eur_per_kw=1.0, motor_eur_per_kw=200.0)
    assert a.nlp.startswith("per_step: the condensed optimum is where the motor clips")
    assert a.metrics["peak_out_kw"] < a.metrics["peak_power_kw"]
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=J_REL)


def test_slack_stays_per_step(zoe):
    assert Sizer(zoe, "direct_ipopt").solve("slack").nlp == "per_step: the slack formulation has no condensed form"


@pytest.mark.parametrize("formulation", ["constrained", "penalty"])
@pytest.mark.parametrize("regen", [False, True])
@pytest.mark.parametrize("name", ["light_van", "renault_zoe_multicycle"])
def test_direct_one_design_path_equals_the_batch_evaluator(name, regen, formulation):
    """DIRECT's path, clipped designs included (P_max down to 20 kW), against the batch evaluator."""
    overrides = {"variables.peak_power_kw": [20.0, 500.0], "regen.enabled": regen}
    problem = load_problem(ROOT / "problems" / f"{name}.toml", overrides)
    sizer, prm = Sizer(problem), param_values(problem)
    bounds = np.array(problem.bounds)
    bounds[1, 1] = 150.0  # P_max in [20, 150] kW: many designs below the peak demand
    X = np.random.default_rng(3).uniform(bounds[:, 0], bounds[:, 1], (200, 3))
    f, tables = sizer.direct_exact(formulation, prm), sizer.tables(prm)
    clipped = [x for x in X if (m := tables.scalar_metrics(*x)) is not None and m["peak_power_kw"] > x[1]]
    assert (regen or len(clipped) > 10) and not any(tables.eligible(*x) for x in clipped)  # (regen: few, P_max small)
    np.testing.assert_allclose([f(x) for x in X], sizer.exact(X, formulation, prm), rtol=1e-12)


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("name", ["renault_zoe", "tesla_model3_multicycle"])
def test_compiled_direct_objective_is_the_evaluation_bit_for_bit(name, formulation):
    """DIRECT's compiled objective against the formulation's exact objective of the dict-based
    Evaluation from the same tables (the same operations: equal to the last bit), over designs
    in and out of the tables' exact region (clipped ones fall back to the Evaluation)."""
    problem = load_problem(ROOT / "problems" / f"{name}.toml", {"variables.peak_power_kw": [20.0, 500.0]})
    sizer, prm = Sizer(problem), param_values(problem, range_min_km=330.0)
    tables, form = sizer.tables(prm), FORMULATIONS[formulation]
    violation_eur = sizer.config.direct.violation_eur
    by_evaluation = scalar_objective(problem, tables, lambda ev: form.exact(ev, violation_eur), prm, lambda x: np.nan)
    fallbacks = []
    compiled = CompiledObjective(problem, tables, form.exact, tuple(prm)).bind(
        prm, violation_eur, lambda x: fallbacks.append(x) or by_evaluation(x))
    X = np.random.default_rng(5).uniform(*np.array(problem.bounds).T, (400, 3))
    inside = sum(tables.eligible(*x) for x in X)
    assert [compiled(x) for x in X] == [by_evaluation(x) for x in X]
    assert 100 < inside < len(X) and len(fallbacks) == len(X) - inside  # the clipped ones fall back


def _as_floats(case, x, m, prm):  # np.asarray(symbol, dtype=float) is NaN, silently
    return 10.0 * np.asarray(x["battery_capacity_kwh"], dtype=float)


def _python_max(case, x, m, prm):  # Python's max of a symbol raises
    return 10.0 * max(x["battery_capacity_kwh"] - 60.0, 0.0)


_GRID = np.linspace(0.0, 1.0, 20_000)


def _heavy(case, x, m, prm):  # 20,000 values a design: as SX 20,000 nodes, slower to build than to evaluate in numpy
    return np.sum(np.sin(_GRID * x["battery_capacity_kwh"])) + 0.0 * x["peak_power_kw"]


@pytest.mark.parametrize("expression", [_as_floats, _python_max, _heavy])
def test_a_float_only_cost_term_is_not_compiled(zoe, expression):
    """A registered term written for numbers only (floats and numpy arrays, not CasADi symbols):
    compiled, it would raise or differ from the dict-based objective, so DIRECT keeps that one;
    so it does for a term of heavy arithmetic (its SX graph would not pay)."""
    COST_TERMS.register(CostTerm("float_only", CAPEX, expression))
    try:
        sizer, prm = Sizer(zoe, "direct"), param_values(zoe)
        form, reference = FORMULATIONS["constrained"], sizer.scalar_exact("constrained", prm)
        assert CompiledObjective.checked(zoe, sizer.tables(prm), form.exact, prm, 1e6, reference) is None
        x = np.array([60.0, 120.0, 300.0])
        assert sizer.direct_exact("constrained", prm)(x) == reference(x)
        r = sizer.solve("constrained")  # DIRECT alone, on the dict-based objective
        assert r.costs["float_only"] == pytest.approx(float(expression(zoe, r.x, r.metrics, prm)), rel=1e-12)
    finally:
        COST_TERMS.unregister("float_only")


def test_warm_resolve_uses_the_condensed_nlp(zoe):
    cold = Sizer(zoe, "direct_ipopt")
    first = cold.solve("constrained")
    warm = cold.with_config(warm_config(cold.config))
    x0 = np.array([first.x[n] for n in zoe.decision_names])
    r, start = resolve(cold, warm, "constrained", x0, {"range_min_km": 380.0})
    assert start == "warm" and r.nlp == "condensed"
    b = Sizer(zoe, per_step()).solve("constrained", range_min_km=380.0)
    assert r.objective_eur == pytest.approx(b.objective_eur, rel=J_REL)
