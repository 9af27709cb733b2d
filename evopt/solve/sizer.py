"""Solver strategies over any problem and formulation, all returning one :class:`SizingResult`.

``direct`` (NLopt DIRECT on the exact objective), ``ipopt`` (CasADi/IPOPT from one or several
starts, Halton points), ``direct_ipopt`` (DIRECT's best point seeds IPOPT), ``grid`` (brute force with zoomed
grids, for verification). A :class:`Sizer` builds each formulation's NLP once and re-solves it
for other parameters (prices, limits, fixed variable values), warm-started.
"""

from __future__ import annotations

import copy
import time

import nlopt
import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from ..inputs.solvers import SolverConfig, load_solver
from ..model.requirements import PARAM_NAMES, REQUIREMENT_UNITS, REQUIREMENTS, param_values, requirement_values
from ..problem import Problem
from .formulations import FORMULATIONS, NLP
from .result import Requirement, SizingResult, Stage

# scales that make requirement violations comparable (DIRECT's L1 penalty, feasibility checks)
VIOLATION_SCALE = {"range": 100.0, "power": 100.0, "perf": 100.0, "c_rate": 100.0, "soc": 0.1}
FEASIBILITY_TOL = 1e-6  # relative, on each requirement (issue 3)
ACTIVE_TOL = 1e-4  # relative: a requirement met with less margin than this is active (or unmet)
# shadow price of each requirement: minus the derivative of the optimum w.r.t. this parameter
SHADOW_PARAM = {"range": "range_min_km", "power": "delta_power_kw", "perf": "delta_perf_kw",
                "c_rate": "delta_c_rate_kw", "soc": "soc_min"}
INFEASIBLE_IPOPT = ("Infeasible_Problem_Detected", "Restoration_Failed")


class Sizer:
    """Solves one problem with one solver configuration, in any formulation, many times."""

    def __init__(self, problem: Problem, solver: str | SolverConfig | None = None):
        self.problem = problem
        self.config = load_solver(solver)
        self.evaluator = problem.evaluator
        self._nlps: dict[str, NLP] = {}

    def with_config(self, solver: str | SolverConfig) -> "Sizer":
        """The same problem with another solver configuration, sharing the built NLPs and the
        evaluator (so a warm re-solve with an IPOPT-only configuration builds nothing); the NLPs
        are shared only where the IPOPT options they are built with agree."""
        other = copy.copy(self)
        other.config = load_solver(solver)
        ipopt = lambda c: (c.ipopt.tol, c.ipopt.max_iter, c.ipopt.print_level)  # noqa: E731
        if ipopt(other.config) != ipopt(self.config):
            other._nlps = {}
        return other

    def nlp(self, formulation: str) -> NLP:
        if formulation not in self._nlps:
            opts = {"tol": self.config.ipopt.tol, "max_iter": self.config.ipopt.max_iter,
                    "print_level": self.config.ipopt.print_level}
            self._nlps[formulation] = NLP(self.problem, formulation, opts)
        return self._nlps[formulation]

    def full_x(self, x_dec, prm: dict) -> dict[str, float]:
        """Decision values -> all three variables by name, the fixed ones from ``prm``."""
        return dict(zip(PARAM_NAMES[:3], map(float, self.evaluator.full(np.asarray(x_dec)[None, :], prm)[0])))

    # -- the exact objective of each formulation ---------------------------------------------
    def exact(self, X, formulation: str, prm: dict) -> np.ndarray:
        """J for penalty and slack; CAPEX + OPEX + an L1 violation penalty for constrained."""
        ev = self.evaluator.evaluate(X, prm)
        if formulation == "constrained":
            excess = sum(np.maximum(ev["violations"][r], 0) / VIOLATION_SCALE[r] for r in REQUIREMENTS)
            return ev["capex_eur"] + ev["opex_eur"] + self.config.direct.violation_eur * excess
        return ev["objective_eur"]

    # -- stages ---------------------------------------------------------------------------------
    def _direct(self, formulation: str, prm: dict) -> Stage:
        t0 = time.perf_counter()
        bounds = np.array(self.problem.bounds, dtype=float)
        opt = nlopt.opt(getattr(nlopt, self.config.direct.algorithm), len(bounds))
        opt.set_lower_bounds(bounds[:, 0])
        opt.set_upper_bounds(bounds[:, 1])
        opt.set_maxeval(self.config.direct.max_evaluations)
        count = [0]
        best = {"x": bounds.mean(axis=1), "f": np.inf}

        def f(x, grad):
            count[0] += 1
            value = float(self.exact(x[None, :], formulation, prm)[0])
            if not np.isfinite(value):
                return 1e300
            if value < best["f"]:
                best.update(x=x.copy(), f=value)
            return value

        opt.set_min_objective(f)
        try:
            opt.optimize(bounds.mean(axis=1))
            code = opt.last_optimize_result()
        except (RuntimeError, ValueError) as err:
            code = f"error: {err}"
        status = _NLOPT_STATUS.get(code, str(code)) if np.isfinite(best["f"]) else "no_finite_objective"
        # DIRECT has no convergence test of its own: an exhausted budget is not a verified optimum
        success = isinstance(code, int) and 0 < code < 5 and np.isfinite(best["f"])
        return self._stage("direct", best["x"], formulation, prm, count[0], 0, status, success, t0)

    def _ipopt(self, formulation: str, prm: dict, starts: list[np.ndarray]) -> Stage:
        t0 = time.perf_counter()
        nlp = self.nlp(formulation)
        best, iterations = None, 0
        for x0 in starts:
            out = nlp.solve(x0, prm, self.config.ipopt.widths_w)
            iterations += out.iterations
            value = float(self.exact(out.x_dec[None, :], formulation, prm)[0])
            key = (not out.success, value)
            if best is None or key < best[0]:
                best = (key, out)
        out = best[1]
        self._last_ipopt = out
        return self._stage("ipopt", out.x_dec, formulation, prm, len(starts), iterations, out.status, out.success, t0)

    def _grid(self, formulation: str, prm: dict) -> Stage:
        t0 = time.perf_counter()
        g = self.config.grid
        bounds = np.array(self.problem.bounds, dtype=float)
        lo, hi = bounds[:, 0].copy(), bounds[:, 1].copy()
        best_x, best_f, count = None, np.inf, 0
        for _ in range(g.zoom_levels + 1):
            axes = [np.linspace(a, b, g.points_per_axis) for a, b in zip(lo, hi)]
            X = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
            values = self.exact(X, formulation, prm)
            count += len(X)
            i = int(np.argmin(values))
            if values[i] < best_f:
                best_x, best_f = X[i], values[i]
            cell = (hi - lo) / (g.points_per_axis - 1)
            lo = np.maximum(best_x - 2 * cell, bounds[:, 0])
            hi = np.minimum(best_x + 2 * cell, bounds[:, 1])
        if not np.isfinite(best_f):
            return self._stage("grid", best_x, formulation, prm, count, 0, "no_finite_point", False, t0)
        # local polishing, derivative-free on the same exact objective (independent of IPOPT)
        polish = minimize(lambda x: float(self.exact(x[None, :], formulation, prm)[0]), best_x, method="Nelder-Mead",
                          bounds=bounds, options={"xatol": 1e-7, "fatol": 1e-7, "maxfev": 4000})
        if polish.fun < best_f:
            best_x = polish.x
        return self._stage("grid", best_x, formulation, prm, count + polish.nfev, polish.nit, "grid_polished", True, t0)

    def _stage(self, name, x_dec, formulation, prm, evaluations, iterations, status, success, t0) -> Stage:
        value = float(self.exact(np.asarray(x_dec)[None, :], formulation, prm)[0])
        return Stage(name, self.full_x(x_dec, prm), value, int(evaluations), int(iterations), status, bool(success),
                     time.perf_counter() - t0)

    # -- the strategy ---------------------------------------------------------------------------
    def solve(self, formulation: str = "penalty", x0=None, **param_changes: float) -> SizingResult:
        """Solve in ``formulation``; ``param_changes`` override problem values (objective.PARAM_NAMES)."""
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation '{formulation}' (choose from {', '.join(FORMULATIONS)})")
        t0 = time.perf_counter()
        prm = param_values(self.problem, **param_changes)
        strategy = self.config.strategy
        stages: list[Stage] = []
        self._last_ipopt = None
        if strategy in ("direct", "direct_ipopt"):
            stages.append(self._direct(formulation, prm))
        if strategy == "grid":
            stages.append(self._grid(formulation, prm))
        if strategy in ("ipopt", "direct_ipopt"):
            starts = self._starts(x0, stages)
            stages.append(self._ipopt(formulation, prm, starts))
        return self._result(formulation, prm, stages, time.perf_counter() - t0)

    def _starts(self, x0, stages: list[Stage]) -> list[np.ndarray]:
        bounds = np.array(self.problem.bounds, dtype=float)
        if stages:  # a hybrid: the previous stage's point
            first = np.array([stages[-1].x[n] for n in self.problem.decision_names])
        elif x0 is not None:
            first = np.asarray(x0, dtype=float)
        else:
            first = bounds.mean(axis=1)
        starts = [first]
        extra = self.config.ipopt.starts - 1
        if extra > 0:
            sobol = qmc.Halton(len(bounds), scramble=True, seed=0).random(extra)
            starts += list(qmc.scale(sobol, bounds[:, 0], bounds[:, 1]))
        return starts

    def _result(self, formulation: str, prm: dict, stages: list[Stage], wall_s: float) -> SizingResult:
        final = stages[-1]
        status, success, message = final.status, final.success, ""
        if len(stages) > 1 and not final.success and np.isfinite(stages[0].objective_eur):
            final = stages[0]  # IPOPT failed: fall back to the verified DIRECT point
            message = f"IPOPT ended with {status}; result is the DIRECT point"
        x_dec = np.array([final.x[n] for n in self.problem.decision_names])
        ev = self.evaluator.evaluate(x_dec[None, :], prm)
        scalar = lambda a: float(np.asarray(a).ravel()[0])  # noqa: E731
        x = self.full_x(x_dec, prm)
        metrics = {k: scalar(v) for k, v in ev["metrics"].items()}
        lam = self._last_ipopt.lam_p if (self._last_ipopt and final.name == "ipopt" and formulation == "constrained") else None
        constraints = {}
        for name, (value, limit) in requirement_values(self.problem, x, metrics, prm).items():
            value, limit = scalar(value), scalar(limit)
            margin = value - limit
            mult = None if lam is None else -float(lam[SHADOW_PARAM[name]])  # IPOPT's lam_p is -dJ*/dp
            active = margin <= ACTIVE_TOL * max(1.0, abs(limit))
            constraints[name] = Requirement(value, limit, REQUIREMENT_UNITS[name], margin, bool(active), mult)
        unmet = [n for n, c in constraints.items() if c.margin < -FEASIBILITY_TOL * max(1.0, abs(c.limit))]
        if unmet and formulation == "constrained" and (success or status in INFEASIBLE_IPOPT):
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
            success=bool(success), status=status, message=message, stages=tuple(stages),
            evaluations=sum(s.evaluations for s in stages), iterations=sum(s.iterations for s in stages),
            wall_s=wall_s,
        )


_NLOPT_STATUS = {
    1: "success", 2: "stopval_reached", 3: "ftol_reached", 4: "xtol_reached",
    5: "maxeval_reached", 6: "maxtime_reached", -1: "failure", -2: "invalid_args",
    -3: "out_of_memory", -4: "roundoff_limited", -5: "forced_stop",
}


def solve(problem: Problem, solver: str | SolverConfig | None = None, formulation: str = "penalty",
          x0=None, **param_changes: float) -> SizingResult:
    """Size ``problem``: the one-call form of :class:`Sizer`."""
    return Sizer(problem, solver).solve(formulation, x0=x0, **param_changes)


__all__ = ["PARAM_NAMES", "Sizer", "solve"]
