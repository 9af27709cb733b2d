"""Exact cycle results and objective of arrays of designs (the batch model plus the requirements)."""

from __future__ import annotations

import numpy as np

from ..inputs.case import Case
from ..inputs.schema import VARIABLE_NAMES
from .batch import BatchModel
from .requirements import cost_terms, exact_pos, param_values, penalty_terms, violations


class Evaluator:
    """Exact cycle results and objective for arrays of designs of one problem."""

    def __init__(self, problem: Case):
        self.problem = problem
        self.model = BatchModel(problem)

    def full(self, X, prm: dict | None = None) -> np.ndarray:
        """(n, k) decision values -> (n, 3) designs, the fixed variables filled in from ``prm``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        names = self.problem.decision_names
        if X.shape[1] != len(names):
            raise ValueError(f"expected {len(names)} columns ({', '.join(names)}), got {X.shape[1]}")
        prm = prm or param_values(self.problem)
        cols = [X[:, names.index(n)] if n in names else np.full(X.shape[0], prm[n]) for n in VARIABLE_NAMES]
        return np.column_stack(cols)

    def evaluate(self, X, prm: dict | None = None, full: bool = False) -> dict:
        """Exact metrics, costs, penalties, violations and J (``objective_eur``) as arrays."""
        prm = prm or param_values(self.problem)
        X3 = np.atleast_2d(np.asarray(X, dtype=float)) if full else self.full(X, prm)
        x = dict(zip(VARIABLE_NAMES, X3.T))
        metrics = self.model.metrics(X3)
        viol = violations(self.problem, x, metrics, prm)
        pen = penalty_terms(viol, prm, exact_pos)
        costs = cost_terms(x, metrics, prm)
        penalty = sum(pen.values())
        return {
            "x": x, "metrics": metrics, "violations": viol, "penalties": pen, **costs,
            "penalty_eur": penalty, "objective_eur": costs["capex_eur"] + costs["opex_eur"] + penalty,
        }

    def objective(self, X, prm: dict | None = None) -> np.ndarray:
        """The exact J (eq. 23) of each row of X."""
        return self.evaluate(X, prm)["objective_eur"]
