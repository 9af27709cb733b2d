"""The sizing problem as CasADi/IPOPT NLPs, built once per problem and formulation.

- ``penalty``: the paper's J (eq. 23) over the bounds, its min/max smoothed with a width [W]
  that a continuation shrinks;
- ``constrained``: CAPEX + OPEX subject to the five requirements as scaled inequalities
  (range as usable energy >= R_min x consumption, the cycle peak as one constraint per step);
  only the battery's max(P_dc, 0) is smoothed, from above, so a smooth-feasible design is
  exactly feasible. With regeneration the recuperated power is smoothed from below (its (.)_+
  and its two limits), so the battery power stays an upper bound and the property holds;
- ``slack``: the penalty J reformulated exactly: a slack per step for max(P_dc, 0), one per
  penalty for (.)_+, the cycle peak as one constraint per step. It is exact wherever P_max covers
  the cycle's peak demand (the eq. 9 clip inactive), as it is at every optimum of the shipped
  problems, and needs regeneration off (its slacks stand for max(P_dc, 0) and cannot carry the
  recuperated power; it refuses a problem with regen.enabled = true).

Several cycles (``[cycle] mix``, see ``model.combine_cycles``): OPEX uses the weighted mix of the
cycles' Wh/km in every formulation. ``penalty``: the combined (smooth) results, so the range
penalty acts on the binding cycle's shortfall, the power penalty on the largest peak, the SoC
penalty on the smallest end SoC. ``constrained``: one range constraint per cycle it holds on,
one peak constraint per step of every cycle, one SoC constraint per cycle. ``slack``: the slack
chains per cycle, each penalty slack bounding the violation on every cycle.

Decision variables enter IPOPT scaled to [0, 1] over their bounds; the objective is in units of
``J_SCALE_EUR``; every parameter of ``objective.PARAM_NAMES`` is an NLP parameter.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..inputs.schema import VARIABLE_NAMES
from ..model.mix import mix_expressions
from ..model.ops import Exact, Smooth, UpperBattery
from ..model.requirements import PARAM_NAMES, cost_terms, penalty_terms, violations
from ..model.vehicle import Vehicle
from ..problem import Problem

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
            raise InputError(
                problem.source, "regen.enabled",
                "the slack formulation needs regen.enabled = false (its battery-power slacks stand for max(P_dc, 0)"
                " and cannot carry the recuperated power); use the penalty or constrained formulation",
            )
        self.problem, self.formulation = problem, formulation
        self.names = problem.decision_names
        bounds = np.array(problem.bounds, dtype=float).reshape(-1, 2)
        self.lb, self.ub = bounds[:, 0], bounds[:, 1]
        self.vehicles = tuple(Vehicle(sub) for sub in problem.per_cycle())  # one per cycle
        self.vehicle = self.vehicles[0]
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
        metrics = mix_expressions(self.problem, *(x[n] for n in VARIABLE_NAMES), Smooth(width))["metrics"]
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
        ops = UpperBattery(width)
        ex = mix_expressions(self.problem, *(x[n] for n in VARIABLE_NAMES), ops)
        metrics, parts = ex["metrics"], ex["parts"]
        viol = violations(self.problem, x, metrics, prm)
        usable_wh = x["battery_capacity_kwh"] * s.battery.usable_fraction * 1000
        u = self._energy_scale_wh()
        ranges = [(prm["range_min_km"] * parts[i]["metrics"]["spec_wh_per_km"] - usable_wh) / u  # range >= R_min
                  for i in self.problem.range_cycles]
        demands = [pt["traces"]["demand_w"] for pt in parts]
        peaks = [(d / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW for d in demands]  # every step <= P_max
        socs = [(pt["metrics"]["energy_wh"] - (s.battery.soc_initial - prm["soc_min"]) * usable_wh) / u  # SoC_end >= SoC_min
                for pt in parts]
        g = ca.vertcat(*ranges, *peaks, viol["perf"] / P_SCALE_KW, viol["c_rate"] / P_SCALE_KW, *socs)
        n_r, n_p = len(ranges), sum(d.numel() for d in demands)
        self.g_index = {"range": list(range(n_r)), "power": list(range(n_r, n_r + n_p)), "perf": [n_r + n_p],
                        "c_rate": [n_r + n_p + 1], "soc": list(range(n_r + n_p + 2, n_r + n_p + 2 + len(socs)))}
        costs = cost_terms(x, metrics, prm)
        return SYM(0, 1), (costs["capex_eur"] + costs["opex_eur"]) / J_SCALE_EUR, g, np.zeros(0), np.zeros(0)

    def _slack(self, x, prm, width):
        s = self.problem.spec
        problem = self.problem
        ex = mix_expressions(problem, *(x[n] for n in VARIABLE_NAMES), Exact)
        parts = ex["parts"]
        eta = s.powertrain.inverter_efficiency
        usable_wh = x["battery_capacity_kwh"] * s.battery.usable_fraction * 1000
        perf_kw = ex["metrics"]["perf_power_kw"]
        single = len(parts) == 1
        sl = SYM.sym("s", 5)  # range [100 km], power, perf, c_rate [100 kW], soc [-]
        demands, bs, cs, steps_kwh, cycle_metrics = [], [], [], [], []
        for i, (pt, vehicle, cycle) in enumerate(zip(parts, self.vehicles, problem.cycles)):
            demand = pt["traces"]["demand_w"]
            n = demand.numel()
            tag = "" if single else str(i)
            b = SYM.sym("b" + tag, n)  # battery power / B_SCALE_W >= max(P_dc, 0)
            c = SYM.sym("c" + tag, n)  # cumulative battery energy [kWh]: a chain keeps every row sparse
            dt = ca.DM(vehicle.steps["dt_s"])
            step_kwh = (b * B_SCALE_W + s.powertrain.aux_power_w) * dt / 3.6e6
            energy_wh = 1000 * c[-1]
            dist = cycle.distance_km
            demands.append(demand)
            bs.append(b)
            cs.append(c)
            steps_kwh.append(step_kwh)
            cycle_metrics.append({"spec_wh_per_km": energy_wh / dist, "range_km": usable_wh * dist / energy_wh,
                                  "soc_end": s.battery.soc_initial - energy_wh / usable_wh,
                                  "peak_power_kw": 0, "perf_power_kw": perf_kw})
        if single:
            metrics = cycle_metrics[0]
        else:
            w = problem.cycle_weights
            spec_mix = w[0] * cycle_metrics[0]["spec_wh_per_km"]
            for wi, m in zip(w[1:], cycle_metrics[1:]):
                spec_mix = spec_mix + wi * m["spec_wh_per_km"]
            metrics = {**cycle_metrics[0], "spec_wh_per_km": spec_mix}
        viols = [violations(problem, x, m, prm) for m in cycle_metrics]
        viol = viols[0]  # perf and c_rate: the same on every cycle
        range_viols = [viols[i]["range"] / 100 for i in problem.range_cycles]
        soc_viols = [v["soc"] for v in viols]
        g = ca.vertcat(
            *[c - ca.vertcat(0, c[:-1]) - k for c, k in zip(cs, steps_kwh)],  # == 0
            *[(d / eta) / B_SCALE_W - b for d, b in zip(demands, bs)],
            *[(d / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW - sl[1] for d in demands],
            *[r - sl[0] for r in range_viols],
            viol["perf"] / P_SCALE_KW - sl[2],
            viol["c_rate"] / P_SCALE_KW - sl[3],
            *[v - sl[4] for v in soc_viols],
        )
        slack_viol = {"range": 100 * sl[0], "power": P_SCALE_KW * sl[1], "perf": P_SCALE_KW * sl[2],
                      "c_rate": P_SCALE_KW * sl[3], "soc": sl[4]}
        pen = penalty_terms(slack_viol, prm, lambda name, v: v)
        costs = cost_terms(x, metrics, prm)
        f = (costs["capex_eur"] + costs["opex_eur"] + sum(pen.values())) / J_SCALE_EUR
        all_demand = demands[0] if single else ca.vertcat(*demands)
        need = ca.vertcat(range_viols[0] if len(range_viols) == 1 else ca.mmax(ca.vertcat(*range_viols)),
                          (ca.mmax(all_demand) / 1000 + prm["delta_power_kw"] - x["peak_power_kw"]) / P_SCALE_KW,
                          viol["perf"] / P_SCALE_KW, viol["c_rate"] / P_SCALE_KW,
                          soc_viols[0] if single else ca.mmax(ca.vertcat(*soc_viols)))
        bc = ca.vertcat(*[v for b, c in zip(bs, cs) for v in (b, c)])
        self._slack_parts = (bc, bs, demands, need, steps_kwh, eta)
        n_all = sum(d.numel() for d in demands)
        self.lbg = np.concatenate([np.zeros(n_all), np.full(g.numel() - n_all, -np.inf)])
        return ca.vertcat(bc, sl), f, g, np.zeros(2 * n_all + 5), np.full(2 * n_all + 5, np.inf)

    def _guess(self, x, prm):
        """Slack values at z: each slack at the exact value it stands for."""
        bc, bs, demands, need, steps_kwh, eta = self._slack_parts
        guesses = []
        for b, demand, step_kwh in zip(bs, demands, steps_kwh):
            b0 = ca.fmax(demand / eta, 0) / B_SCALE_W
            guesses += [b0, ca.cumsum(ca.substitute(step_kwh, b, b0))]
        bc0 = ca.vertcat(*guesses)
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
