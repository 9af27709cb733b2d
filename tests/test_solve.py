"""The optimisation: every strategy against brute force, derivatives against finite
differences, smooth against exact, penalty against constrained."""

import json

import numpy as np
import pytest

from evopt.cli import main
from evopt.inputs.solvers import IpoptOptions, SolverConfig
from evopt.model.parameters import param_names, param_values
from evopt.optimize.formulations import FORMULATIONS
from evopt.names import FEASIBILITY_TOL
from evopt.optimize.sizer import Sizer

from .conftest import ZOE

REL = 5e-4  # within 0.05 % of the best that grid finds


@pytest.fixture(scope="module")
def grids(zoe, tesla):
    """The brute-force reference: grid with zoom and Nelder-Mead polishing on the exact objective."""
    return {(car, f): Sizer(p, "grid").solve(f) for car, p in (("zoe", zoe), ("tesla", tesla)) for f in FORMULATIONS}


@pytest.mark.parametrize("car", ["zoe", "tesla"])
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_direct_ipopt_matches_grid(car, formulation, grids, request):
    problem = request.getfixturevalue(car)
    r = Sizer(problem, "direct_ipopt").solve(formulation)
    g = grids[(car, formulation)]
    assert r.success and r.status == "optimal" and r.solver_status == "Solve_Succeeded"
    assert r.objective_eur <= g.objective_eur * (1 + REL)
    assert r.objective_eur >= g.objective_eur * (1 - REL)  # grid is a true bound from below only up to its resolution
    if formulation == "constrained":
        for name, c in r.constraints.items():
            assert c.margin >= -FEASIBILITY_TOL * max(1.0, abs(c.limit)), name


@pytest.mark.parametrize("car", ["zoe", "tesla"])
def test_multistart_ipopt_matches_grid(car, grids, request):
    problem = request.getfixturevalue(car)
    cfg = SolverConfig(strategy="ipopt", ipopt=IpoptOptions(starts=4))
    sizer = Sizer(problem, cfg)
    for formulation in FORMULATIONS:
        r = sizer.solve(formulation)
        assert r.success
        assert r.objective_eur == pytest.approx(grids[(car, formulation)].objective_eur, rel=REL)


@pytest.mark.parametrize("car", ["zoe", "tesla"])
def test_direct_alone_is_near_but_not_at_the_optimum(car, grids, request):
    r = Sizer(request.getfixturevalue(car), "direct").solve("penalty")
    best = grids[(car, "penalty")].objective_eur
    assert r.evaluations == 2000
    assert best < r.objective_eur < 1.05 * best  # DIRECT at the paper's kind of budget: within 5 %, not refined
    assert not r.success and r.status == "budget_exhausted"


def test_penalty_and_slack_agree(zoe):
    """The slack formulation is the penalty J reformulated exactly: same optimum."""
    s = Sizer(zoe, "direct_ipopt")
    a, b = s.solve("penalty"), s.solve("slack")
    assert a.objective_eur == pytest.approx(b.objective_eur, rel=2e-5)
    for k in a.x:
        assert a.x[k] == pytest.approx(b.x[k], rel=1e-3, abs=1e-2)


@pytest.mark.parametrize("formulation", ["penalty", "constrained"])
def test_gradient_matches_finite_differences(zoe, formulation):
    nlp = Sizer(zoe).nlp(formulation)
    grad = nlp.solver.get_function("nlp_grad_f")
    f = nlp.solver.get_function("nlp_f")
    prm = param_values(zoe)
    p = [prm[n] for n in param_names()] + [50.0]  # width 50 W
    rng = np.random.default_rng(1)
    for _ in range(5):
        z = rng.uniform(0.05, 0.95, 3)
        _, g = grad(z, p)
        g = np.asarray(g).ravel()
        for i in range(3):
            h = 1e-6
            e = np.zeros(3)
            e[i] = h
            fd = (float(f(z + e, p)) - float(f(z - e, p))) / (2 * h)
            assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_constraint_jacobian_matches_finite_differences(zoe):
    nlp = Sizer(zoe).nlp("constrained")
    jac = nlp.solver.get_function("nlp_jac_g")
    gfun = nlp.solver.get_function("nlp_g")
    prm = param_values(zoe)
    p = [prm[n] for n in param_names()] + [50.0]
    z = np.array([0.3, 0.4, 0.6])
    J = np.asarray(jac(z, p)[1])
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1e-6
        fd = (np.asarray(gfun(z + e, p)) - np.asarray(gfun(z - e, p))).ravel() / 2e-6
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-5, atol=1e-7)


def test_smooth_objective_tends_to_exact(zoe):
    """The smoothed J differs from the exact one by at most O(width) and tends to it."""
    sizer = Sizer(zoe)
    f = sizer.nlp("penalty").solver.get_function("nlp_f")
    prm = param_values(zoe)
    rng = np.random.default_rng(2)
    z = rng.uniform(0, 1, (6, 3))
    x = sizer.nlp("penalty").unscale(z)
    exact = sizer.exact(x, "penalty", prm)
    errors = []
    for width in (1000.0, 100.0, 10.0, 1.0, 0.1):
        smooth = np.array([float(f(zi, [prm[n] for n in param_names()] + [width])) * 1e4 for zi in z])
        errors.append(np.max(np.abs(smooth - exact)))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1.0  # EUR, at a width of 0.1 W
    assert errors[0] / errors[-1] > 1e3  # linear in the width


def test_penalty_tends_to_constrained_as_weight_grows(zoe):
    s = Sizer(zoe, "direct_ipopt")
    c = s.solve("constrained")
    gaps = []
    for w in (1.0, 10.0, 100.0, 1000.0):
        r = s.solve("slack", range_eur_per_km2=w)
        gaps.append(abs(r.x["battery_capacity_kwh"] - c.x["battery_capacity_kwh"]))
        # at the penalty optimum the marginal penalty equals the range's shadow price (KKT)
        shortfall = zoe.spec.requirements.range_min_km - r.metrics["range_km"]
        if w >= 10:
            assert 2 * w * shortfall == pytest.approx(c.constraints["range"].multiplier, rel=0.01)
    assert all(b < a for a, b in zip(gaps, gaps[1:]))
    # shortfall lambda / (2 w) = 85.4 / 2000 = 0.043 km at w = 1000, about 0.01 kWh of battery
    assert gaps[-1] < 0.02  # kWh


def test_fixed_variable_and_param_resolve(zoe):
    """A re-solve with changed parameters equals a fresh problem with the same values."""
    fixed = zoe.with_overrides(["variables.payload_kg=300", "costs.battery_eur_per_kwh=150"])
    fresh = Sizer(fixed, "direct_ipopt").solve("constrained")
    sizer = Sizer(zoe.with_overrides(["variables.payload_kg=100"]), "direct_ipopt")
    resolved = sizer.solve("constrained", payload_kg=300, battery_eur_per_kwh=150)
    assert resolved.x["payload_kg"] == 300
    assert resolved.objective_eur == pytest.approx(fresh.objective_eur, rel=1e-7)


def test_solve_cli_json(capsys):
    assert main(["solve", str(ZOE), "--formulation", "constrained", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("x", "objective_eur", "capex_eur", "opex_eur", "penalty_eur", "metrics", "constraints",
                "formulation", "solver", "success", "status", "stages", "wall_s"):
        assert key in out
    assert set(out["x"]) == {"battery_capacity_kwh", "peak_power_kw", "payload_kg"}
    assert {"value", "limit", "margin", "active", "multiplier"} <= set(out["constraints"]["range"])
    assert out["constraints"]["range"]["multiplier"] > 0
    assert [s["name"] for s in out["stages"]] == ["direct", "ipopt"]


def test_solve_cli_exit_3_when_solver_fails(tmp_path, capsys):
    cfg = tmp_path / "one_iter.toml"
    cfg.write_text('strategy = "ipopt"\n[ipopt]\nmax_iter = 1\n')
    assert main(["solve", str(ZOE), "--solver", str(cfg), "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False
    assert out["status"] == "iteration_limit" and out["solver_status"] == "Maximum_Iterations_Exceeded"
