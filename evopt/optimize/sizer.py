"""The Sizer: one problem, one solver configuration, any formulation, solved many times.

A strategy (``direct``, ``ipopt``, ``direct_ipopt``, ``grid``; :mod:`evopt.optimize.stages`) runs
its stages in order, each from the previous one's point, and every result is evaluated on the
exact, unsmoothed model. A :class:`Sizer` builds each formulation's NLP once and re-solves it
for other parameters (prices, limits, fixed variable values), warm-started from ``x0``.

Where it is exact (:mod:`evopt.optimize.condensed`), the penalty and constrained NLPs and DIRECT's
objective come from the condensed tables (``ipopt.nlp = "auto"``, the default; ``"per_step"``
keeps the per-step NLP); tables over a wider mass range are built when the fixed values move the
masses out of range. ``SizingResult.nlp`` says which NLP gave the optimum and why not condensed.
"""

from __future__ import annotations

import copy
import dataclasses
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from ..errors import EvoptWarning, InputError
from ..inputs.solvers import SolverConfig, load_solver
from ..model.requirements import TABLE, param_values, requirement_values, split_changes
from ..problem import Problem, load_problem
from .condensed import Condensed, condensed_reason, scalar_objective
from .formulations import FORMULATIONS
from .nlp import NLP
from .result import Requirement, SizingResult, Stage
from .sensitivity import sensitivities as parameter_sensitivities
from .stages import STRATEGY_STAGES, StageRun, check_plan

FEASIBILITY_TOL = 1e-6  # relative, on each requirement
ACTIVE_TOL = 1e-4  # relative: a requirement met with less margin than this is active (or unmet)
INFEASIBLE_IPOPT = ("Infeasible_Problem_Detected", "Restoration_Failed")
_SOLVING = threading.RLock()  # held by every solve (threads sharing a Sizer, or its problem, take turns)


class Sizer:
    """Solves one problem with one solver configuration, in any formulation, many times."""

    def __init__(self, problem: Problem | str | Path, solver: str | SolverConfig | None = None):
        self.problem = problem = _as_problem(problem, "Sizer")
        self.config = load_solver(solver)
        check_plan(self.config, len(problem.decision_names))
        self.evaluator = problem.evaluator
        for key in unread_variables(problem):
            warnings.warn(f'variables."{key}" has no effect: the model never reads {key} (every metric and requirement'
                          " is the same at both bounds); remove it from [variables]", EvoptWarning, stacklevel=2)
        self._nlps: dict[tuple, NLP] = {}  # built NLPs by (formulation, tables' mass range or None)
        self._tables: dict = {}  # condensed tables by Condensed.range_for (shared with with_config)
        self.condensed_reason = condensed_reason(problem)  # why not condensed ('' when it applies)
        self._rebuilt: dict[tuple, Sizer] = {}  # Sizers of this problem with model changes, by the changes

    def with_config(self, solver: str | SolverConfig) -> "Sizer":
        """The same problem with another solver configuration, sharing the built NLPs and the
        evaluator (so a warm re-solve with an IPOPT-only configuration builds nothing); the NLPs
        are shared only where the IPOPT options they are built with agree."""
        other = copy.copy(self)
        other.config = load_solver(solver)
        check_plan(other.config, len(self.problem.decision_names))
        ipopt = lambda c: (c.ipopt.tol, c.ipopt.max_iter, c.ipopt.print_level, c.ipopt.nlp)  # noqa: E731
        if ipopt(other.config) != ipopt(self.config):
            other._nlps = {}
        return other

    def nlp(self, formulation: str, prm: dict | None = None, path: str | None = None) -> NLP:
        """The built NLP of ``formulation``: condensed where exact for ``prm`` (and ``path`` is
        not ``"per_step"``; default: the configuration's ``ipopt.nlp``), else per step."""
        use = (path or self.config.ipopt.nlp) != "per_step" and formulation != "slack"
        tables = self.tables(prm or param_values(self.problem)) if use else None
        key = (formulation, None if tables is None else tables.mass_range_kg)
        if key not in self._nlps:
            opts = {"tol": self.config.ipopt.tol, "max_iter": self.config.ipopt.max_iter,
                    "print_level": self.config.ipopt.print_level}
            self._nlps[key] = NLP(self.problem, formulation, opts, condensed=tables)
        return self._nlps[key]

    def tables(self, prm: dict) -> Condensed | None:
        """Condensed tables covering the masses ``prm`` allows; None where they are not exact."""
        if self.condensed_reason:
            return None
        model = self.evaluator.model
        key = Condensed.range_for(self.problem, prm, model.mass_range_kg)
        if key not in self._tables:
            t = Condensed(self.problem, key, model if key is None else None)
            if t.reason:
                self.condensed_reason = t.reason
                return None
            self._tables[key] = t
        return self._tables[key]

    def scalar_exact(self, formulation: str, prm: dict):
        """``f(x_dec) -> float``: :meth:`exact` of one design, from the condensed tables where exact
        (with ``ipopt.nlp = "per_step"`` always from the batch evaluator, as before the tables)."""
        slow = lambda x: float(self.exact(np.asarray(x, dtype=float)[None, :], formulation, prm)[0])  # noqa: E731
        tables = self.tables(prm) if self.config.ipopt.nlp != "per_step" else None
        if tables is None:
            return slow
        return scalar_objective(self.problem, tables, formulation, prm, self.config.direct.violation_eur, slow)

    def full_x(self, x_dec, prm: dict) -> dict[str, float]:
        """Decision values -> every variable by name, the fixed ones from ``prm``."""
        full = self.evaluator.full(np.asarray(x_dec)[None, :], prm)[0]
        return dict(zip(self.problem.variable_keys, map(float, full)))

    def exact(self, X, formulation: str, prm: dict) -> np.ndarray:
        """J for penalty and slack; CAPEX + OPEX + an L1 violation penalty for constrained."""
        ev = self.evaluator.evaluate(X, prm)
        if formulation == "constrained":
            excess = sum(np.maximum(v, 0) / TABLE[r].scale for r, v in ev["violations"].items())
            return ev["capex_eur"] + ev["opex_eur"] + self.config.direct.violation_eur * excess
        return ev["objective_eur"]

    def solve(self, formulation: str = "constrained", x0=None, changes: Mapping[str, float] | None = None,
              callback: Callable[[Stage], None] | None = None, sensitivities: bool = False,
              **aliases: float) -> SizingResult:
        """Solve in ``formulation`` (``constrained``, ``penalty`` or ``slack``).

        ``changes``: new values of problem keys, by dotted key or short name
        (``{"requirements.range_min_km": 350, "variables.payload_kg": 200}``); ``aliases``: the
        same by short name as keywords (``range_min_km=350``). One rule for every entry point
        (:func:`~evopt.model.requirements.split_changes`): an NLP parameter re-solves the built
        NLP; any other key (a physics key, a number that fixes a decision variable) solves the
        problem rebuilt with it, as ``load_problem(..., overrides)`` would (built once per set of
        such changes). ``x0``: a start for IPOPT, one value per decision variable
        (``problem.decision_names``). ``callback(stage)`` is called after each solver stage.
        ``sensitivities``: also dJ*/dp for every numeric key (:mod:`evopt.optimize.sensitivity`)."""
        if formulation not in FORMULATIONS:
            raise InputError("formulation", None, f"unknown formulation '{formulation}' (choose from {', '.join(FORMULATIONS)})")
        _check_changes(changes)
        with _SOLVING:  # one solve at a time in a process: CasADi's functions and IPOPT are not thread-safe
            return self._solve(formulation, x0, changes, callback, sensitivities, aliases)

    def _solve(self, formulation, x0, changes, callback, sensitivities, aliases) -> SizingResult:
        rebuild, params = split_changes(self.problem, {**(changes or {}), **aliases})
        if rebuild:
            other = self.rebuilt(rebuild)
            return other._solve(formulation, self._start_for(other, x0), params, callback, sensitivities, {})
        t0 = time.perf_counter()
        prm = param_values(self.problem, params)
        runs: list[StageRun] = []
        start = None if x0 is None else self._start(x0)
        for stage in STRATEGY_STAGES[self.config.strategy]:
            runs.append(stage(self, formulation, prm, start))
            start = np.array([runs[-1].stage.x[n] for n in self.problem.decision_names])
            if callback is not None:
                callback(runs[-1].stage)
        result = self._result(formulation, prm, runs, time.perf_counter() - t0)
        if sensitivities and not result.success:  # dJ*/dp means nothing away from an optimum
            note = "sensitivities not computed: the result is not a verified optimum"
            result = dataclasses.replace(result, message="; ".join(filter(None, [result.message, note])))
        elif sensitivities:
            sens = parameter_sensitivities(self, formulation, result.x, prm)
            result = dataclasses.replace(result, sensitivities=sens, wall_s=time.perf_counter() - t0)
        return result

    def rebuilt(self, changes: dict) -> "Sizer":
        """A Sizer of this problem with the model ``changes`` (dotted keys), built once."""
        key = tuple(sorted((k, repr(v)) for k, v in changes.items()))
        if key not in self._rebuilt:
            self._rebuilt[key] = Sizer(self.problem.with_overrides(changes, source="changes"), self.config)
        return self._rebuilt[key]

    def _start_for(self, other: "Sizer", x0):
        """``x0`` (by this problem's decision variables) for ``other``'s, where they name the same."""
        if x0 is None:
            return None
        given = dict(zip(self.problem.decision_names, self._start(x0)))
        names = other.problem.decision_names
        return [given[n] for n in names] if all(n in given for n in names) else None

    def _start(self, x0) -> np.ndarray:
        names = self.problem.decision_names
        try:
            start = np.asarray(x0, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError("x0", None, f"must be numbers, one per decision variable ({', '.join(names)})") from None
        if start.size != len(names):
            raise InputError("x0", None, f"needs {len(names)} values ({', '.join(names)}), got {start.size}")
        if not np.all(np.isfinite(start)):
            raise InputError("x0", None, f"must be finite, got {start.tolist()}")
        return start

    def _result(self, formulation: str, prm: dict, runs: list[StageRun], wall_s: float) -> SizingResult:
        stages = tuple(r.stage for r in runs)
        final = runs[-1]
        solver_status, success, message = final.stage.solver_status, final.stage.success, ""
        status = final.stage.status
        if len(runs) > 1 and not final.stage.success and np.isfinite(stages[0].objective_eur):
            final = runs[0]  # IPOPT failed: fall back to the verified DIRECT point
            message = f"IPOPT ended with {solver_status}; result is the DIRECT point"
        x_dec = np.array([final.stage.x[n] for n in self.problem.decision_names])
        ev = self.evaluator.evaluate(x_dec[None, :], prm)
        scalar = lambda a: float(np.asarray(a).ravel()[0])  # noqa: E731
        x = self.full_x(x_dec, prm)
        metrics = {k: scalar(v) for k, v in ev["metrics"].items()}
        lam = final.lam_p if formulation == "constrained" else None
        constraints = {}
        for name, (value, limit) in requirement_values(self.problem, x, metrics, prm).items():
            value, limit = scalar(value), scalar(limit)
            margin = value - limit
            mult = None if lam is None else -float(lam[TABLE[name].shadow_param])  # IPOPT's lam_p is -dJ*/dp
            active = margin <= ACTIVE_TOL * max(1.0, abs(limit))
            constraints[name] = Requirement(value, limit, TABLE[name].unit, margin, bool(active), mult)
        unmet = [n for n, c in constraints.items() if c.margin < -FEASIBILITY_TOL * max(1.0, abs(c.limit))]
        if unmet and formulation == "constrained" and (success or solver_status in INFEASIBLE_IPOPT):
            success, status = False, "infeasible"
            message = "; ".join(filter(None, [message, f"no design within the bounds met: {', '.join(unmet)} "
                                              "(x is the least-violating design found)"]))
        elif unmet:
            message = "; ".join(filter(None, [message, f"requirements not met (penalised): {', '.join(unmet)}"]))
        return SizingResult(
            x=x, objective_eur=scalar(ev["objective_eur"]), capex_eur=scalar(ev["capex_eur"]),
            opex_eur=scalar(ev["opex_eur"]), penalty_eur=scalar(ev["penalty_eur"]),
            penalties={k: scalar(v) for k, v in ev["penalties"].items()}, metrics=metrics,
            constraints=constraints, formulation=formulation, solver=self.config.label,
            success=bool(success), status=status, solver_status=solver_status, message=message, stages=stages,
            evaluations=sum(s.evaluations for s in stages), iterations=sum(s.iterations for s in stages),
            wall_s=wall_s, nlp=next((r.nlp for r in runs if r.nlp), ""),
        )


def unread_variables(problem: Problem) -> list[str]:
    """The dotted decision variables the model does not read: every metric and every requirement's
    violation is the same at the variable's two bounds (the others at their box centres)."""
    names = problem.decision_names
    dotted = [n for n in names if "." in n]
    if not dotted:
        return []
    bounds = np.array(problem.bounds, dtype=float)
    rows = []
    for n in dotted:
        for side in (0, 1):
            row = bounds.mean(axis=1)
            row[names.index(n)] = bounds[names.index(n), side]
            rows.append(row)
    ev = problem.evaluator.evaluate(np.array(rows))
    outputs = [np.broadcast_to(np.asarray(v, dtype=float), (len(rows),)) for part in ("metrics", "violations")
               for v in ev[part].values()]
    return [n for j, n in enumerate(dotted) if all(np.array_equal(o[2 * j], o[2 * j + 1], equal_nan=True) for o in outputs)]


def _check_changes(changes) -> None:
    if changes is not None and not isinstance(changes, Mapping):
        raise InputError("changes", None, f"must be a mapping of problem keys to values, e.g. {{'requirements.range_min_km':"
                         f" 350}}, got {type(changes).__name__}")


def _as_problem(problem, where: str) -> Problem:
    """A Problem, or one loaded from a problem file or a shipped name."""
    if isinstance(problem, (str, Path)):
        return load_problem(problem)
    if not isinstance(problem, Problem):
        raise InputError(where, "problem", f"expected a Problem, a problem file or a shipped name, got {type(problem).__name__}")
    return problem


def solve(problem: Problem | str | Path, solver: str | SolverConfig | None = None, formulation: str = "constrained",
          x0=None, changes: Mapping[str, float] | None = None, callback: Callable[[Stage], None] | None = None,
          sensitivities: bool = False, **aliases: float) -> SizingResult:
    """Size ``problem`` (a Problem, a problem file or a shipped name): the one-call form of
    :class:`Sizer`; ``changes`` and ``aliases`` as in :meth:`Sizer.solve` (a key that changes the
    model rebuilds the problem first)."""
    _check_changes(changes)
    problem = _as_problem(problem, "solve")
    rebuild, params = split_changes(problem, {**(changes or {}), **aliases})
    if rebuild:
        problem = problem.with_overrides(rebuild, source="changes")
    return Sizer(problem, solver).solve(formulation, x0=x0, changes=params, callback=callback,
                                        sensitivities=sensitivities)
