"""The sizing problem as CasADi/IPOPT NLPs, built once per problem and formulation.

- ``penalty``: the paper's J (eq. 23) over the bounds, its min/max smoothed with a width [W]
  that a continuation shrinks;
- ``constrained``: CAPEX + OPEX subject to the five requirements as scaled inequalities
  (range as usable energy >= R_min x consumption, the cycle peak as one constraint per step);
  only the battery's max(P_dc, 0) is smoothed, from above, so a smooth-feasible design is
  exactly feasible;
- ``slack``: the penalty J reformulated exactly: a slack per step for max(P_dc, 0), one per
  penalty for (.)_+, the cycle peak as one constraint per step. It is exact wherever P_max covers
  the cycle's peak demand (the eq. 9 clip inactive), as it is at every optimum of the shipped
  problems, and needs regeneration off.

Decision variables enter IPOPT scaled to [0, 1] over their bounds; the objective is in units of
``J_SCALE_EUR``; every parameter of ``objective.PARAM_NAMES`` is an NLP parameter.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .model import Exact, Smooth, Vehicle, expressions
from .objective import PARAM_NAMES, cost_terms, penalty_terms, violations
from .problem import VARIABLE_NAMES, Problem

FORMULATIONS = ("penalty", "constrained", "slack")
J_SCALE_EUR = 1e4
P_SCALE_KW = 100.0
B_SCALE_W = 1e4  # battery power slacks
# the smoothing width [W] becomes this many units of each requirement's violation
WIDTH_PER_W = {"range": 1e-3, "power": 1e-3, "perf": 1e-3, "c_rate": 1e-3, "soc": 1e-5}
SYM = ca.MX  # vector operations keep the graph small: builds in ~0.02 s (SX: ~0.8 s)
IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class IpoptOutcome:
    x_dec: np.ndarray
    status: str
    success: bool
    iterations: int
    wall_s: float
    lam_p: dict[str, float]  # d(optimal objective)/d(parameter) [EUR per parameter unit]


class NLP:
    """One formulation of one problem, solved by IPOPT with exact CasADi derivatives."""

    def __init__(self, problem: Problem, formulation: str, ipopt_options: dict | None = None):
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation '{formulation}' (choose from {', '.join(FORMULATIONS)})")
        if formulation == "slack" and problem.spec.regen.enabled:
            raise ValueError("the slack formulation needs regen.enabled = false; use penalty or constrained")
        self.problem, self.formulation = problem, formulation
        self.names = problem.decision_names
        bounds = np.array(problem.bounds, dtype=float).reshape(-1, 2)
        self.lb, self.ub = bounds[:, 0], bounds[:, 1]
        self.vehicle = Vehicle(problem)
        t0 = time.perf_counter()
        self._build(ipopt_options or {})
        self.build_s = time.perf_counter() - t0

    # -- building -----------------------------------------------------------------------------
    def _design(self, z, prm):
        x, it = {}, iter(range(len(self.names)))
        for n in VARIABLE_NAMES:
            if n in self.names:
                i = next(it)
                x[n] = self.lb[i] + (self.ub[i] - self.lb[i]) * z[i]
            else:
                x[n] = prm[n]
        return x

    def _build(self, ipopt_options: dict) -> None:
        k = len(self.names)
        z = SYM.sym("z", k)
        p = SYM.sym("p", len(PARAM_NAMES))
        width = SYM.sym("width_w")
        prm = dict(zip(PARAM_NAMES, ca.vertsplit(p)))
        x = self._design(z, prm)
        build = {"penalty": self._penalty, "constrained": self._constrained, "slack": self._slack}[self.formulation]
        extra, f, g, lbw, ubw = build(x, prm, width)
        w = ca.vertcat(z, extra)
        self.n_extra = extra.numel()
        self.lbw = np.concatenate([np.zeros(k), lbw])
        self.ubw = np.concatenate([np.ones(k), ubw])
        self.ng = g.numel()
        if not hasattr(self, "lbg"):
            self.lbg = np.full(self.ng, -np.inf)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-9,
                "ipopt.max_iter": 500, "ipopt.mu_strategy": "adaptive"}
        opts.update({f"ipopt.{key}": value for key, value in ipopt_options.items()})
        nlp = {"x": w, "p": ca.vertcat(p, width), "f": f, "g": g}
        self.solver = ca.nlpsol(f"evopt_{self.formulation}", "ipopt", nlp, opts)
        self._extra_guess = ca.Function("guess", [z, p], [self._guess(x, prm)]) if self.n_extra else None

    def _penalty(self, x, prm, width):
        ex = expressions(self.vehicle, *(x[n] for n in VARIABLE_NAMES), Smooth(width))
        metrics = ex["metrics"]
        smooth = {name: Smooth(width * f) for name, f in WIDTH_PER_W.items()}
        pen = penalty_terms(violations(self.problem, x, metrics, prm), prm, lambda n, v: smooth[n].pos(v))
        costs = cost_terms(x, metrics, prm)
        f = (costs["capex_eur"] + costs["opex_eur"] + sum(pen.values())) / J_SCALE_EUR
        return SYM(0, 1), f, SYM(0, 1), np.zeros(0), np.zeros(0)

    def _energy_scale_wh(self) -> float:
        s = self.problem.spec
        return s.vehicle.battery_capacity_kwh * s.battery.usable_fraction * 1000

    def _constrained(self, x, prm, width):
        s = self.problem.spec
        ops = _SmoothBattery(width)
        ex = expressions(self.vehicle, *(x[n] for n in VARIABLE_NAMES), ops)
        metrics, demand = ex["metrics"], ex["traces"]["demand_w"]
        viol = violations(self.problem, x, metrics, prm)
        usable_wh = x["battery_capacity_kwh"] * s.battery.usable_fraction * 1000
        u = self._energy_scale_wh()
        g = ca.vertcat(
            (prm["range_min_km"] * metrics["spec_wh_per_km"] - usable_wh) / u,  # range >= R_min
            (demand / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW,  # every step <= P_max
            viol["perf"] / P_SCALE_KW,
            viol["c_rate"] / P_SCALE_KW,
            (metrics["energy_wh"] - (s.battery.soc_initial - prm["soc_min"]) * usable_wh) / u,  # SoC_end >= SoC_min
        )
        self.g_index = {"range": [0], "power": list(range(1, 1 + demand.numel())), "perf": [demand.numel() + 1],
                        "c_rate": [demand.numel() + 2], "soc": [demand.numel() + 3]}
        costs = cost_terms(x, metrics, prm)
        return SYM(0, 1), (costs["capex_eur"] + costs["opex_eur"]) / J_SCALE_EUR, g, np.zeros(0), np.zeros(0)

    def _slack(self, x, prm, width):
        s = self.problem.spec
        ex = expressions(self.vehicle, *(x[n] for n in VARIABLE_NAMES), Exact)
        demand = ex["traces"]["demand_w"]
        n = demand.numel()
        b = SYM.sym("b", n)  # battery power / B_SCALE_W >= max(P_dc, 0)
        c = SYM.sym("c", n)  # cumulative battery energy [kWh]: a chain keeps every row sparse
        sl = SYM.sym("s", 5)  # range [100 km], power, perf, c_rate [100 kW], soc [-]
        eta = s.powertrain.inverter_efficiency
        dt = ca.DM(self.vehicle.steps["dt_s"])
        step_kwh = (b * B_SCALE_W + s.powertrain.aux_power_w) * dt / 3.6e6
        energy_wh = 1000 * c[-1]
        dist = self.problem.cycle.distance_km
        usable_wh = x["battery_capacity_kwh"] * s.battery.usable_fraction * 1000
        metrics = {"spec_wh_per_km": energy_wh / dist, "range_km": usable_wh * dist / energy_wh,
                   "soc_end": s.battery.soc_initial - energy_wh / usable_wh,
                   "peak_power_kw": 0, "perf_power_kw": ex["metrics"]["perf_power_kw"]}
        viol = violations(self.problem, x, metrics, prm)
        g = ca.vertcat(
            c - ca.vertcat(0, c[:-1]) - step_kwh,  # == 0
            (demand / eta) / B_SCALE_W - b,
            (demand / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW - sl[1],
            viol["range"] / 100 - sl[0],
            viol["perf"] / P_SCALE_KW - sl[2],
            viol["c_rate"] / P_SCALE_KW - sl[3],
            viol["soc"] - sl[4],
        )
        slack_viol = {"range": 100 * sl[0], "power": P_SCALE_KW * sl[1], "perf": P_SCALE_KW * sl[2],
                      "c_rate": P_SCALE_KW * sl[3], "soc": sl[4]}
        pen = penalty_terms(slack_viol, prm, lambda name, v: v)
        costs = cost_terms(x, metrics, prm)
        f = (costs["capex_eur"] + costs["opex_eur"] + sum(pen.values())) / J_SCALE_EUR
        need = ca.vertcat(viol["range"] / 100, (ca.mmax(demand) / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW,
                          viol["perf"] / P_SCALE_KW, viol["c_rate"] / P_SCALE_KW, viol["soc"])
        self._slack_parts = (ca.vertcat(b, c), demand, need, step_kwh, eta)
        self.lbg = np.concatenate([np.zeros(n), np.full(g.numel() - n, -np.inf)])
        return ca.vertcat(b, c, sl), f, g, np.zeros(2 * n + 5), np.full(2 * n + 5, np.inf)

    def _guess(self, x, prm):
        """Slack values at z: each slack at the exact value it stands for."""
        bc, demand, need, step_kwh, eta = self._slack_parts
        n = demand.numel()
        b0 = ca.fmax(demand / eta, 0) / B_SCALE_W
        bc0 = ca.vertcat(b0, ca.cumsum(ca.substitute(step_kwh, bc[:n], b0)))
        return ca.vertcat(bc0, ca.fmax(ca.substitute(need, bc, bc0), 0))

    # -- solving ------------------------------------------------------------------------------
    def scale(self, x_dec) -> np.ndarray:
        return (np.asarray(x_dec, dtype=float) - self.lb) / (self.ub - self.lb)

    def unscale(self, z) -> np.ndarray:
        return self.lb + (self.ub - self.lb) * np.asarray(z, dtype=float)

    def solve(self, x0_dec, prm: dict, widths_w=(1.0,)) -> IpoptOutcome:
        """IPOPT from ``x0_dec``; for the smoothed formulations one solve per width, warm-started."""
        t0 = time.perf_counter()
        p = [prm[n] for n in PARAM_NAMES]
        z0 = np.clip(self.scale(x0_dec), 0.0, 1.0)
        w0 = np.concatenate([z0, np.asarray(self._extra_guess(z0, p)).ravel()]) if self.n_extra else z0
        lam_x, lam_g = np.zeros(w0.size), np.zeros(self.ng)
        iterations, status, sol = 0, "not_run", None
        for width in (widths_w if self.formulation != "slack" else widths_w[-1:]):
            sol = self.solver(x0=w0, p=p + [width], lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=0, lam_x0=lam_x, lam_g0=lam_g)
            stats = self.solver.stats()
            status = stats["return_status"]
            iterations += int(stats.get("iter_count", 0))
            w0 = np.asarray(sol["x"]).ravel()
            lam_x, lam_g = np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel()
            if status not in IPOPT_OK:
                break
        lam_p = np.asarray(sol["lam_p"]).ravel()[: len(PARAM_NAMES)] * J_SCALE_EUR
        x_dec = self.unscale(np.clip(w0[: len(self.names)], 0.0, 1.0))
        return IpoptOutcome(x_dec, status, status in IPOPT_OK, iterations, time.perf_counter() - t0,
                            dict(zip(PARAM_NAMES, lam_p)))


class _SmoothBattery:
    """The constrained formulation's operators: max(., 0) smoothed from above; the eq. 9 clip is
    the identity on the feasible set (every step's demand <= P_max), so it is left out."""

    def __init__(self, width):
        self.pos = Smooth(width).pos

    @staticmethod
    def min(demand, p_max):
        return demand

    max_all = staticmethod(Exact.max_all)
