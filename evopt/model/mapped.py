"""Exact results of many designs through the CasADi model itself, mapped over the designs.

The general exact path: any decision variables (the paper's three and dotted problem keys)
enter :func:`~evopt.model.mix.mix_expressions` as symbols (exact min/max), and one compiled
Function, mapped over chunks of designs, gives every metric. The batch table path
(:class:`~evopt.model.batch.BatchModel`) does not apply to designs whose physics changes with
a dotted variable; this path serves them, and the requirements' performance metrics
(:mod:`evopt.model.performance`) of any design.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..inputs.case import Case
from ..inputs.schema import VARIABLE_NAMES
from .mix import metric_keys, mix_expressions
from .ops import Exact
from .performance import performance_keys, performance_metrics
from .vehicle import Vehicle

CHUNK = 128  # designs per mapped call


class MappedModel:
    """Exact metrics of (n, len(problem.variable_keys)) designs: the cycle results and the
    performance metrics (``cycle=True``), or the performance metrics alone."""

    def __init__(self, problem: Case, cycle: bool = True):
        self.problem = problem
        keys = problem.variable_keys
        x = ca.SX.sym("x", len(keys))
        design = dict(zip(keys, ca.vertsplit(x)))
        values = {k: v for k, v in design.items() if "." in k}
        e, p, m = (design[n] for n in VARIABLE_NAMES)
        if cycle:
            out = mix_expressions(problem, e, p, m, Exact, values)["metrics"]
            self.keys = metric_keys(problem) + performance_keys(problem)
        else:
            vehicle = Vehicle(problem, values)
            out = performance_metrics(vehicle, vehicle.mass_kg(e, m), p)
            self.keys = performance_keys(problem)
        self._f = ca.Function("mapped", [x], [ca.vertcat(*[out[k] for k in self.keys])])
        self._mapped = self._f.map(CHUNK)

    def metrics(self, X) -> dict[str, np.ndarray]:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = X.shape[0]
        out = np.empty((len(self.keys), n))
        full = n - n % CHUNK
        for lo in range(0, full, CHUNK):
            out[:, lo: lo + CHUNK] = np.asarray(self._mapped(X[lo: lo + CHUNK].T))
        for i in range(full, n):  # the rest one by one (DIRECT asks for one design at a time)
            out[:, i] = np.asarray(self._f(X[i])).ravel()
        return dict(zip(self.keys, out))
