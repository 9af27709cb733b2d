"""The sizing problem's three formulations, one builder class each, as CasADi expressions.

- :class:`Penalty`: the paper's J (eq. 23) over the bounds, its min/max smoothed with a width [W]
  that a continuation shrinks;
- :class:`Constrained`: CAPEX + OPEX subject to the requirements as scaled inequalities
  (range as usable energy >= R_min x consumption, the cycle peak as one constraint per step);
  only the battery's max(P_dc, 0) is smoothed, from above, so a smooth-feasible design is
  exactly feasible. With regeneration the recuperated power is smoothed from below (its (.)_+
  and its two limits), so the battery power stays an upper bound and the property holds
  (:class:`~evopt.model.ops.UpperBattery`). A motor map or battery losses (the fidelity options)
  put non-monotone smooth terms in the chain, so the one-sided bound is no longer guaranteed
  there; range and end SoC count the chemical energy. Every reported number, and the feasibility
  verdict, stays the exact model's;
- :class:`Slack`: the penalty J reformulated exactly: a slack per step for max(P_dc, 0), one per
  penalty for (.)_+, the cycle peak as one constraint per step. It is exact wherever P_max covers
  the cycle's peak demand (the eq. 9 clip inactive), as it is at every optimum of the shipped
  problems, and needs regeneration off (its slacks stand for max(P_dc, 0) and cannot carry the
  recuperated power; it refuses a problem with regen.enabled = true).

Several cycles (``[cycle] mix``, see :func:`~evopt.model.mix.combine_cycles`): OPEX uses the
weighted mix of the cycles' Wh/km in every formulation. Penalty: the combined (smooth) results,
so the range penalty acts on the binding cycle's shortfall, the power penalty on the largest
peak, the SoC penalty on the smallest end SoC. Constrained: one range constraint per cycle it
holds on, one peak constraint per step of every cycle, one SoC constraint per cycle. Slack: the
slack chains per cycle, each penalty slack bounding the violation on every cycle.

Scenarios (``[[scenarios]]``, :mod:`evopt.model.scenarios`): OPEX uses the scenarios' Wh/km
weighted by their shares; each scenario requirement (``scenarios.NAME.REQUIREMENT``) is built as
its requirement is, on the scenario's own problem, parts and limits: its own rows (constrained,
with its own multiplier), its own penalty (penalty) and its own slack, on chains of its own
cycles (slack).

The acceleration, top-speed and motor-speed requirements (where a problem sets them) are one
scaled row each in the constrained formulation, one linear penalty each in the others. Decision
variables by dotted key, and a sensitivity build's parameters, reach the model as symbols
(:func:`model_values`).

Each formulation is one object (:class:`Formulation`) in the registry :data:`FORMULATIONS`: its
name, its build, its exact objective on an :class:`~evopt.model.evaluation.Evaluation` (DIRECT,
the grid and the reports use it), whether it has a condensed form and multipliers, what it
refuses, what a study calls its goal, and the formulation whose build gives its sensitivities.
Nothing else compares a formulation's name. A requirement's rows and slack come from the
requirement (:mod:`evopt.model.requirements`).

A :meth:`Formulation.build` returns a :class:`Built` and changes nothing: the NLP
(:mod:`evopt.optimize.nlp`) adds the scaled decision variables and calls IPOPT. Penalty and
Constrained take the cycle's expressions from ``model``: per step (:func:`mix_expressions`, the
default) or condensed (:meth:`evopt.optimize.condensed.Condensed.expressions`: the same results from
the batch model's tables, and the envelope quadratics for the per-step peak rows).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import names
from ..errors import InputError
from ..inputs.case import Case
from ..inputs.scenarios import scenario_key
from ..inputs.schema import VARIABLE_NAMES
from ..model.costs import capex_opex, cost_terms
from ..model.evaluation import Evaluation, evaluate
from ..model.mix import mix_weights
from ..model.ops import Exact, Smooth, UpperBattery
from ..model.performance import performance_keys
from ..model.requirements import (REQUIREMENTS, RowContext, SlackContext, exact_pos, held, penalty_terms, requirement_of,
                                  requirement_values, scenario_prm, scenario_values, violations)
from ..model.scenarios import same_as_base, scenario_expressions
from ..model.vehicle import Vehicle
from ..objective import total_eur

J_SCALE_EUR = 1e4
B_SCALE_W = 1e4  # battery power slacks
SYM = ca.MX  # vector operations keep the graph small: builds in ~0.02 s (SX: ~0.8 s)


@dataclass(frozen=True)
class Built:
    """One formulation's NLP in the design ``x`` (expressions of the scaled variables z) and the
    parameters: extra variables, objective [J_SCALE_EUR], constraints g <= 0 (or bounds)."""

    f: object
    g: object = field(default_factory=lambda: SYM(0, 1))
    lbg: np.ndarray | None = None  # default: -inf (every row g <= 0)
    extra: object = field(default_factory=lambda: SYM(0, 1))  # variables beyond z (slacks)
    lbw: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ubw: np.ndarray = field(default_factory=lambda: np.zeros(0))
    guess: object | None = None  # the extra variables' start, an expression of z and the parameters
    g_index: dict[str, list[int]] = field(default_factory=dict)  # the rows of each requirement
    smoothed: bool = True  # False: exact; one solve at the last width suffices
    start: dict = field(default_factory=dict)  # decision values of a better start by key, expressions of the design


def _scaled(case, x, metrics, prm, penalty=0):
    capex, opex = capex_opex(cost_terms(case, x, metrics, prm))
    return total_eur(capex, opex, penalty) / J_SCALE_EUR


def _energy_scale_wh(case: Case) -> float:
    s = case.spec
    return s.vehicle.battery_capacity_kwh * s.battery.usable_fraction * 1000


def model_values(x: dict) -> dict:
    """The spec values that are symbols of the NLP: the entries of x by dotted key."""
    return {k: v for k, v in x.items() if "." in k}


def _expressions(case: Case, x: dict, ops, model=None) -> dict:
    """The cycle's expressions: per step (scenario_expressions: a cycle, a mix, scenarios), or
    from ``model`` (the condensed tables, which cover the three classic variables only)."""
    if model is not None:
        return model(case, *(x[n] for n in VARIABLE_NAMES), ops)
    return scenario_expressions(case, *(x[n] for n in VARIABLE_NAMES), ops, model_values(x))


def _row_context(case: Case, x: dict, prm: dict, viol: dict, parts: list) -> RowContext:
    value = Vehicle(case, model_values(x)).value
    usable_wh = x["battery_capacity_kwh"] * value("battery.usable_fraction") * 1000
    return RowContext(case, x, prm, viol, parts, value, usable_wh, _energy_scale_wh(case))


def _constrained_rows(case: Case, x: dict, prm: dict, ex: dict) -> dict[str, list]:
    """Each requirement's rows, then each scenario's own (``scenarios.NAME.REQUIREMENT``: on its
    problem, parts and limits)."""
    viol = violations(case, x, ex["metrics"], prm)
    base = {n: v for n, v in viol.items() if n in REQUIREMENTS}
    ctx = _row_context(case, x, prm, base, ex["parts"])
    rows = {name: REQUIREMENTS[name].constrained_rows(ctx) for name in base}
    for s in case.scenarios:
        own = {n: viol[scenario_key(s.name, n)] for n in held(s) if scenario_key(s.name, n) in viol}
        sctx = _row_context(s.case, x, scenario_prm(s, prm), own, ex["scenarios"][s.name]["parts"])
        rows.update({scenario_key(s.name, n): REQUIREMENTS[n].constrained_rows(sctx) for n in own})
    return rows


class Formulation:
    """One formulation of the sizing problem (module docstring)."""

    name = ""
    condensable = True  # has a condensed NLP (evopt.optimize.condensed) where the tables are exact
    has_multipliers = False  # its IPOPT multipliers are the requirements' shadow prices
    enforces_requirements = False  # an optimum that misses a requirement is infeasible, not penalised
    widen_on_failure = False  # a failed IPOPT solve is retried through a wider smoothing first
    sensitivity_build = ""  # the formulation whose NLP gives dJ*/dp (evopt.optimize.sensitivity)
    ipopt_options: dict = {}  # IPOPT options of its NLPs (evopt.optimize.nlp.casadi_options)

    def build(self, case: Case, x: dict, prm: dict, width, model=None) -> Built:
        """The NLP in ``x`` and ``prm`` (symbols) at smoothing ``width`` [W], the cycle from
        ``model`` (the condensed tables) or per step."""
        raise NotImplementedError

    def exact(self, ev: Evaluation, violation_eur: float):
        """What it minimises, on the exact model (DIRECT, the grid, the stages' objective)."""
        return ev.total

    def refuses(self, case: Case) -> InputError | None:
        """Why it cannot solve ``case`` (an error naming the key), or None."""
        return None

    def goal(self, result) -> float:
        """What a study calls its goal at a result: J here."""
        return result.objective_eur


class Penalty(Formulation):
    name = names.PENALTY
    widen_on_failure = True  # a sharp penalty kink
    sensitivity_build = names.PENALTY
    ipopt_options = {"bound_push": 1e-9, "bound_frac": 1e-9, "mu_init": 1e-6}  # measured: evopt.optimize.nlp

    def build(self, case: Case, x: dict, prm: dict, width, model=None) -> Built:
        metrics = _expressions(case, x, Smooth(width), model)["metrics"]
        smooth = {name: Smooth(width * req.width_per_w) for name, req in REQUIREMENTS.items()}
        ev = evaluate(case, x, metrics, prm, lambda n, v: smooth[n].pos(v))
        return Built(f=ev.total / J_SCALE_EUR, start=_motor_on_limit(case, x, metrics, prm))


class Constrained(Formulation):
    name = names.CONSTRAINED
    has_multipliers = True
    enforces_requirements = True
    sensitivity_build = names.CONSTRAINED

    def build(self, case: Case, x: dict, prm: dict, width, model=None) -> Built:
        ex = _expressions(case, x, UpperBattery(width), model)
        rows = _constrained_rows(case, x, prm, ex)
        g_index, start = {}, 0
        for name, block in rows.items():
            size = sum(r.numel() for r in block)
            g_index[name] = list(range(start, start + size))
            start += size
        g = ca.vertcat(*[r for block in rows.values() for r in block])
        return Built(f=_scaled(case, x, ex["metrics"], prm), g=g, g_index=g_index)

    def exact(self, ev: Evaluation, violation_eur: float):
        """CAPEX + OPEX + ``violation_eur`` per scaled unit of violation (an exact L1 penalty)."""
        excess = sum(exact_pos(r, v) / requirement_of(r).scale for r, v in ev.violations.items())
        return total_eur(ev.capex_eur, ev.opex_eur, violation_eur * excess)

    def goal(self, result) -> float:
        """CAPEX + OPEX."""
        return result.cost_eur


class Slack(Formulation):
    name = names.SLACK
    condensable = False
    sensitivity_build = names.PENALTY  # the penalty J reformulated exactly: the same J up to its smoothing

    def build(self, case: Case, x: dict, prm: dict, width, model=None) -> Built:
        """The cycle always per step (``model`` is not used); a scenario's cycles get their own
        chains, and its requirements their own slacks."""
        refusal = self.refuses(case)
        if refusal is not None:
            raise refusal
        ex = _expressions(case, x, Exact)
        chains = _Chains(x)
        per_cycle = chains.add(case, ex["parts"], ex["metrics"], "")
        viols = [violations(case, x, m, prm, with_scenarios=False) for m in per_cycle]
        names_ = list(viols[0])  # the requirements the problem sets, in registry order
        base_demands = list(chains.demands)
        contexts = {n: SlackContext(case, x, prm, viols, base_demands) for n in names_}
        spec = 0 if case.scenarios else _mixed(case, x, per_cycle)  # OPEX's Wh/km: the scenarios' weighted
        for s in case.scenarios:
            head = scenario_key(s.name, "") + "."
            own = {k[len(head):]: v for k, v in ex["metrics"].items() if k.startswith(head)}
            first = len(chains.demands)
            same = same_as_base(case, s)  # its chains: the base conditions'
            sub = per_cycle if same else chains.add(s.case, ex["scenarios"][s.name]["parts"], own, s.name)
            spec = spec + s.weight * _mixed(s.case, x, sub)
            sviols = [{n: lim - val for n, (val, lim) in scenario_values(s, x, m, prm).items()} for m in sub]
            sctx = SlackContext(s.case, x, scenario_prm(s, prm), sviols, base_demands if same else chains.demands[first:])
            contexts.update({scenario_key(s.name, n): sctx for n in sviols[0]})
            names_ += [scenario_key(s.name, n) for n in sviols[0]]
        reqs = {n: requirement_of(n) for n in names_}
        scale = {n: r.scale if r.slack_scale is None else r.slack_scale for n, r in reqs.items()}
        s_all = SYM.sym("s", len(names_))
        sl = dict(zip(names_, ca.vertsplit(s_all)))  # each violation / its scale
        blocks, needs = {}, []
        for n, r in reqs.items():
            blocks[n], need = r.slack_rows(contexts[n], scale[n])
            needs.append(need if need is not None else blocks[n][0] if len(blocks[n]) == 1 else ca.mmax(ca.vertcat(*blocks[n])))
        first = sorted(names_, key=lambda n: not reqs[n].slack_first)  # the per-step peaks first
        rows = [row - sl[n] for n in first for row in blocks[n]]
        g = ca.vertcat(*chains.rows(), *rows)
        pen = penalty_terms({n: scale[n] * sl[n] for n in names_}, prm, lambda name, v: v)
        n_all, n_s = sum(d.numel() for d in chains.demands), len(names_)
        return Built(
            f=_scaled(case, x, {**per_cycle[0], "spec_wh_per_km": spec}, prm, sum(pen.values())), g=g,
            lbg=np.concatenate([np.zeros(n_all), np.full(g.numel() - n_all, -np.inf)]),
            extra=ca.vertcat(chains.bc(), s_all), lbw=np.zeros(2 * n_all + n_s), ubw=np.full(2 * n_all + n_s, np.inf),
            guess=_slack_guess(chains.bc(), chains.bs, chains.demands, ca.vertcat(*needs), chains.steps_kwh, chains.etas),
            smoothed=False,
        )

    def refuses(self, case: Case) -> InputError | None:
        """Its battery-power slacks stand for max(demand / eta_inv, 0): no regeneration, motor map,
        battery losses or thermal models; and each requirement the problem sets must have a slack."""
        s = case.spec
        if s.regen.enabled:
            return InputError(
                case.source, "regen.enabled",
                "the slack formulation needs regen.enabled = false (its battery-power slacks stand for max(P_dc, 0)"
                " and cannot carry the recuperated power); use the penalty or constrained formulation")
        if s.motor_map is not None or s.battery_has_losses or s.thermal:
            key = "motor_map" if s.motor_map is not None else "battery.efficiency" if s.battery_has_losses else "cabin"
            return InputError(case.source, key, "the slack formulation's battery-power slacks stand for max(demand / eta_inv,"
                              " 0): no motor map, battery losses or thermal models; use the penalty or constrained formulation")
        for req in REQUIREMENTS.values():
            if not req.slack_ok and _sets(case, req):
                return InputError(case.source, f"penalties.{req.penalty_key}", f"the slack formulation has no slack for the"
                                  f" {req.name} requirement; use the penalty or constrained formulation")
        return None


def _motor_on_limit(case: Case, x: dict, metrics: dict, prm: dict) -> dict:
    """The motor power at the largest limit of the requirements it is the value of (cycle peak,
    performance point, top speed): the penalty's kinks. From a start off them (DIRECT's seed lies
    0.4 kW above the performance limit) IPOPT's Newton steps see no curvature in P_max and
    backtrack for 3-5 iterations before they reach the kink."""
    key = "peak_power_kw"
    if key not in case.decision_names:
        return {}
    limits = [limit for value, limit in requirement_values(case, x, metrics, prm).values() if value is x[key]]
    return {key: ca.mmax(ca.vertcat(*limits))} if limits else {}


class _Chains:
    """The slack formulation's chains, one per cycle (of the base conditions and of each
    scenario): battery-power slacks b (>= max(P_dc, 0) / B_SCALE_W) and cumulative energies c."""

    def __init__(self, x: dict):
        self.x = x
        self.demands, self.bs, self.cs, self.steps_kwh, self.etas = [], [], [], [], []

    def add(self, case: Case, parts: list, metrics: dict, tag: str) -> list[dict]:
        """The chains of ``case``'s cycles (``parts``: their expressions); each cycle's metrics."""
        value = Vehicle(case, model_values(self.x)).value
        usable_wh = self.x["battery_capacity_kwh"] * value("battery.usable_fraction") * 1000
        perf = {k: metrics[k] for k in ("perf_power_kw",) + performance_keys(case)}
        out = []
        for i, (pt, sub) in enumerate(zip(parts, case.per_cycle())):
            demand = pt["traces"]["demand_w"]
            name = tag + ("" if len(parts) == 1 and not self.bs else str(len(self.bs)))
            b = SYM.sym("b" + name, demand.numel())  # battery power / B_SCALE_W >= max(P_dc, 0)
            c = SYM.sym("c" + name, demand.numel())  # cumulative battery energy [kWh]: a chain keeps every row sparse
            dt = ca.DM(Vehicle(sub).steps["dt_s"])
            self.steps_kwh.append((b * B_SCALE_W + value("powertrain.aux_power_w")) * dt / 3.6e6)
            energy_wh, dist = 1000 * c[-1], sub.cycle.distance_km
            self.demands.append(demand)
            self.etas.append(value("powertrain.inverter_efficiency"))
            self.bs.append(b)
            self.cs.append(c)
            out.append({"spec_wh_per_km": energy_wh / dist, "range_km": usable_wh * dist / energy_wh,
                        "soc_end": value("battery.soc_initial") - energy_wh / usable_wh, "peak_power_kw": 0, **perf})
        return out

    def rows(self) -> list:
        """The chains' equalities (== 0), then b >= demand / eta_inv (<= 0)."""
        return ([c - ca.vertcat(0, c[:-1]) - k for c, k in zip(self.cs, self.steps_kwh)]
                + [(d / eta) / B_SCALE_W - b for d, b, eta in zip(self.demands, self.bs, self.etas)])

    def bc(self):
        return ca.vertcat(*[v for b, c in zip(self.bs, self.cs) for v in (b, c)])


def _mixed(case: Case, x: dict, per_cycle: list[dict]):
    """The Wh/km of a case's cycles, weighted by their shares (one cycle: its own)."""
    if len(per_cycle) == 1:
        return per_cycle[0]["spec_wh_per_km"]
    return sum(w * m["spec_wh_per_km"] for w, m in zip(mix_weights(case, model_values(x)), per_cycle))


def _sets(case: Case, req) -> bool:
    """Whether the problem sets ``req``: none of its [requirements] keys is absent."""
    return all(getattr(case.spec.requirements, p.name) is not None for p in req.params if p.section == "requirements")


def _slack_guess(bc, bs, demands, need, steps_kwh, etas):
    """Slack values at z: each slack at the exact value it stands for."""
    guesses = []
    for b, demand, step_kwh, eta in zip(bs, demands, steps_kwh, etas):
        b0 = ca.fmax(demand / eta, 0) / B_SCALE_W
        guesses += [b0, ca.cumsum(ca.substitute(step_kwh, b, b0))]
    bc0 = ca.vertcat(*guesses)
    return ca.vertcat(bc0, ca.fmax(ca.substitute(need, bc, bc0), 0))


FORMULATIONS: dict[str, Formulation] = {f.name: f for f in (Penalty(), Constrained(), Slack())}
assert tuple(FORMULATIONS) == names.FORMULATIONS


def formulation(name: str) -> Formulation:
    """The registered formulation called ``name``; an InputError naming the choices otherwise."""
    if name not in FORMULATIONS:
        raise InputError("formulation", None, f"unknown formulation '{name}' (choose from {', '.join(FORMULATIONS)})")
    return FORMULATIONS[name]


def applicable(case: Case) -> tuple[str, ...]:
    """The formulations that can solve ``case`` (slack refuses some model options)."""
    return tuple(name for name, f in FORMULATIONS.items() if f.refuses(case) is None)
