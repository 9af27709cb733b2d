"""Solver faults and impossible problems end in honest results."""

import json

import numpy as np
import pytest

from evopt import InputError
from evopt.cli import main
from evopt.inputs.solvers import DirectOptions, IpoptOptions, SolverConfig
from evopt.optimize.sizer import Sizer

from .conftest import ZOE


def test_infeasible_range_constrained(zoe, capsys):
    assert main(["solve", str(ZOE), "--formulation", "constrained", "--set", "requirements.range_min_km=2000", "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False and out["status"] == "infeasible"
    assert "range" in out["message"]
    # the least-violating design: the largest battery the bounds allow (150 kWh), within DIRECT's resolution
    assert out["x"]["battery_capacity_kwh"] == pytest.approx(150.0, abs=0.5)
    assert out["constraints"]["range"]["margin"] < -1000


def test_infeasible_range_penalty_reports_unmet(zoe):
    r = Sizer(zoe.with_overrides(["requirements.range_min_km=2000"])).solve("penalty")
    assert r.success  # the penalty problem itself is solved
    assert "range" in r.message and r.constraints["range"].margin < 0


def test_ipopt_iteration_limit_falls_back_to_direct(zoe):
    cfg = SolverConfig(strategy="direct_ipopt", ipopt=IpoptOptions(max_iter=1))
    r = Sizer(zoe, cfg).solve("penalty")
    assert not r.success
    assert r.status == "iteration_limit" and r.solver_status == "Maximum_Iterations_Exceeded"
    assert "DIRECT point" in r.message
    assert r.x == r.stages[0].x  # the verified DIRECT point, not IPOPT's unfinished iterate
    assert r.objective_eur == pytest.approx(r.stages[0].objective_eur, rel=1e-12)


def test_direct_budget_exhausted_is_not_success(zoe):
    r = Sizer(zoe, SolverConfig(strategy="direct", direct=DirectOptions(max_evaluations=50))).solve("penalty")
    assert not r.success and r.status == "budget_exhausted" and r.solver_status == "maxeval_reached"
    assert np.isfinite(r.objective_eur)


def test_nan_during_evaluation(zoe, monkeypatch):
    sizer = Sizer(zoe, "direct")
    monkeypatch.setattr(sizer, "exact", lambda X, f, prm: np.full(len(np.atleast_2d(X)), np.nan))
    monkeypatch.setattr(sizer, "scalar_exact", lambda f, prm: lambda x: float("nan"))  # the one-design path
    monkeypatch.setattr(sizer, "direct_exact", lambda f, prm: lambda x: float("nan"))  # DIRECT's many designs
    r = sizer.solve("penalty")
    assert not r.success and r.status == "numerical_error" and r.solver_status == "no_finite_objective"


def test_nan_parameter_is_an_input_error(zoe):
    with pytest.raises(InputError, match="electricity_eur_per_kwh: must be finite, got nan"):
        Sizer(zoe, "ipopt").solve("penalty", electricity_eur_per_kwh=float("nan"))


def test_a_non_finite_value_inside_ipopt_is_a_numerical_error(zoe):
    # the API refuses such values up front; past that check (here: a parameter set directly on the
    # built NLP) an infinite OPEX stops IPOPT with Invalid_Number_Detected, evopt's numerical_error
    from evopt.model.parameters import param_values
    from evopt.optimize.result import status_of

    prm = {**param_values(zoe), "electricity_eur_per_kwh": 1e308}
    out = Sizer(zoe, "ipopt").nlp("penalty").solve([100.0, 300.0, 350.0], prm, (1.0,))
    assert not out.success
    assert out.solver_status == "Invalid_Number_Detected" and status_of(out.solver_status) == "numerical_error"


@pytest.mark.parametrize("text,key", [
    ('strategy = "grid"\n[grid]\npoints = 3\n', "grid.points"),
    ('strategy = "gird"\n', "strategy"),
    ('strategy = "ipopt"\n[ipopt]\nmax_iter = 0\n', "ipopt.max_iter"),
    ('strategy = "direct"\n[direct]\nalgorithm = "GN_ORIG"\n', "direct.algorithm"),
    ('strategy = "ipopt"\n[ipopt]\ntol = nan\n', "ipopt.tol"),
    ('strategy = "ipopt"\nverbose = true\n', "verbose"),
])
def test_bad_solver_file_exits_2(tmp_path, capsys, text, key):
    f = tmp_path / "solver.toml"
    f.write_text(text)
    assert main(["solve", str(ZOE), "--solver", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{f}" in err[0] and key in err[0], err


def test_bad_design_on_command_line_exits_2(capsys):
    assert main(["simulate", str(ZOE), "--e-bat-kwh", "-5", "--p-max-kw", "110", "--m-load-kg", "114"]) == 2
    assert "--e-bat-kwh" in capsys.readouterr().err
