"""The penalty NLP's start: the motor power on its largest limit (the performance kink), and what it saves."""

import numpy as np
import pytest

from evopt import load_problem
from evopt.model.parameters import param_values
from evopt.optimize.sizer import Sizer


@pytest.fixture(scope="module", params=["renault_zoe", "tesla_model3"])
def solved(request):
    problem = load_problem(request.param)
    sizer = Sizer(problem, "direct_ipopt")
    return problem, sizer, sizer.solve("penalty")


def test_the_start_puts_the_motor_on_the_performance_limit(solved):
    problem, sizer, result = solved
    prm = param_values(problem)
    nlp = sizer.nlp("penalty", prm)
    seed = np.array([result.stages[0].x[n] for n in problem.decision_names])  # DIRECT's point
    start = nlp.start(seed, prm, 1.0)
    # expected: the exact model's performance-point power at the seed's mass (the condensed
    # tables' scalar evaluation), plus the requirement's margin; the other variables unmoved
    metrics = sizer.tables(prm).scalar_metrics(*seed)
    assert start[1] == pytest.approx(metrics["perf_power_kw"] + prm["delta_perf_kw"], rel=1e-12)
    assert start[[0, 2]] == pytest.approx(seed[[0, 2]], rel=1e-15)
    assert sizer.scalar_exact("penalty", prm)(start) < sizer.scalar_exact("penalty", prm)(seed)  # it lowers J


def test_from_directs_seed_ipopt_needs_few_iterations(solved):
    problem, sizer, result = solved
    # measured on the shipped cars: 8 and 9 iterations (12 and 17 from the seed itself, with
    # IPOPT's default bound push of 1e-2 and mu_init of 1e-3); the optimum is the constrained one's neighbour on the
    # performance kink, checked against brute force in test_solve
    assert result.success and result.stages[1].iterations <= 10
