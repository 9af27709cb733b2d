"""The condensed exact NLP: the cycle's sums as piecewise quadratics of the mass, whatever the cycle length.

Where it applies (:func:`condensed_reason` is empty), the batch model's table
(:class:`~evopt.model.batch.BatchModel`) holds, over a mass range, everything a formulation needs
of the cycle as functions of t = m - m_ref:

* the cycle energy and the regenerated energy [Wh]: continuous piecewise quadratics; a piece ends
  where some step's demand crosses a threshold of its (piecewise-linear) battery power;
* the peak demand: the upper envelope of the steps' convex quadratics, i.e. the largest of the
  few quadratics ``q_i`` that form it on the range (each q_i is one step's demand, so no q_i
  exceeds the envelope anywhere: their maximum *is* the envelope on the range).

CasADi sees (:meth:`Part.expressions`):

* energy = ``(a(t) t + b(t)) t + c(t)`` with piece coefficients selected by the breakpoints,
  ``a(t) = a_0 + sum_j (a_j - a_(j-1)) [t >= bp_j]``. The comparisons have zero derivative, so
  IPOPT gets the active piece's exact gradient and Hessian; the value is continuous at a
  breakpoint and its slope jumps by one step's share (at most 0.4 % on the shipped problems),
  so Newton steps cross pieces without trouble and converge inside the optimum's piece;
* the peak: one smooth constraint row per envelope quadratic (constrained), or their smooth
  maximum (penalty): no selection at all.

So the NLP has the decision variables and (constrained) about 5-10 rows, for any cycle.

The table is exact while the eq. 9 clip does not act (P_max covers the peak demand) and, with
regeneration, while the charge limit (not the motor) caps the braking power, over the mass range
it was built for. :meth:`Condensed.range_for` gives the range a parameter set needs (a fixed
payload or battery outside the file's bounds: the sizer builds wider tables) and
:meth:`Condensed.eligible` whether a design is inside the exact region (the sizer re-solves per
step when an optimum is not). :meth:`Condensed.scalar_metrics` evaluates one design from the
same table in plain Python floats, DIRECT's objective at a few microseconds; it is exact where
the clip acts too (the steps above P_max taken off per step, about 20 microseconds).
"""

from __future__ import annotations

from bisect import bisect_right

import casadi as ca
import numpy as np

from ..inputs.case import Case
from ..inputs.schema import VARIABLE_NAMES
from ..model.batch import BatchModel
from ..model.cycle import cycle_metrics
from ..model.mix import combine_cycles
from ..model.thermal import design_reason
from ..model.evaluation import evaluate
from ..model.vehicle import Vehicle

CONDENSABLE = ("battery_capacity_kwh", "peak_power_kw", "payload_kg")
_PAD_KG = 1.0
RANGE_STEP_KG = 500.0  # tables beyond the file's masses: to whole steps, shared by nearby fixed values


def condensed_reason(case: Case) -> str:
    """Why the condensed NLP would not be exact for ``case``; empty when it is."""
    s = case.spec
    other = [n for n in case.decision_names if n not in CONDENSABLE]
    if other:
        return f"decision variable {other[0]} is not one of {', '.join(CONDENSABLE)}"
    if design_reason(s):  # a cabin-only HVAC is a per-step auxiliary load: in the tables
        return design_reason(s)
    if s.motor_map is not None:
        return "a motor map makes the battery power non-piecewise-linear in the demand"
    if s.battery_has_losses:
        return "battery losses make the battery power non-piecewise-linear in the demand"
    if s.transmission.efficiency != 1:
        return "a transmission efficiency below 1 makes the demand non-quadratic in the mass"
    if s.requirements.accel_time_s is not None or s.requirements.top_speed_kmh is not None:
        return "the acceleration and top-speed requirements are not in the tables"
    if case.spec.variable_costs.rates:
        return "variable costs apply to decision variables the tables do not cover"
    return ""


def _span(case: Case, prm: dict, name: str) -> tuple[float, float]:
    return case.span(name) if name in case.decision_names else (prm[name], prm[name])


def mass_span_kg(case: Case, prm: dict) -> tuple[float, float]:
    """The total masses the bounds and the fixed values in ``prm`` allow."""
    vehicle = Vehicle(case.per_cycle()[0])
    e, load = _span(case, prm, "battery_capacity_kwh"), _span(case, prm, "payload_kg")
    return float(vehicle.mass_kg(e[0], load[0])), float(vehicle.mass_kg(e[1], load[1]))


class Part:
    """One cycle's table: energy and regen pieces, the envelope quadratics, the mass range (read
    from the batch model's arrays: the table has one owner, :class:`BatchModel`)."""

    def __init__(self, model: BatchModel):
        self.vehicle = model.vehicle
        self.m_ref = model._m_ref
        self.t_lo, self.t_hi = model._t_lo, model._t_hi
        self.bp = np.asarray(model._bp, dtype=float)
        self.energy = np.column_stack([model._ea, model._eb, model._ec])  # [Wh] per piece, in t
        self.regen = np.column_stack([model._ra, model._rb, model._rc]) if model._regen else None
        self.envelope = np.unique(np.column_stack([model._pa, model._pb, model._pc]), axis=0)  # [W]
        self.peak = np.column_stack([model._pa, model._pb, model._pc])  # the envelope's quadratic on each piece
        self._regen_ok = (lambda p_w: model._regen_eff * model._eta * p_w >= model._charge_w) if model._regen else None
        self._lists = (self.bp.tolist(), self.energy.tolist(), self.regen.tolist() if self.regen is not None else None,
                       self.peak.tolist())
        self._demand = (model._A, model._B, model._C, model._dt / (3600 * model._eta))  # for the clip
        self._scalar_constants()

    def expressions(self, e_bat_kwh, p_max_kw, m_load_kg, ops) -> dict:
        """The cycle results (``cycle_metrics``) and, as ``traces.demand_w``, the envelope quadratics."""
        m = self.vehicle.mass_kg(e_bat_kwh, m_load_kg)
        t = m - self.m_ref
        energy_wh = _select(t, self.bp, self.energy)
        regen_wh = _select(t, self.bp, self.regen) if self.regen is not None else 0 * e_bat_kwh
        env = self.envelope
        demand = (ca.DM(env[:, 0]) * t + ca.DM(env[:, 1])) * t + ca.DM(env[:, 2])
        peak = demand if env.shape[0] == 1 else ops.max_all(demand)
        metrics = cycle_metrics(self.vehicle, e_bat_kwh, m, energy_wh, peak, ops.min(peak, 1000 * p_max_kw), regen_wh)
        return {"metrics": metrics, "traces": {"demand_w": demand}}

    def scalar(self, e_bat_kwh: float, p_max_kw: float, m: float) -> dict | None:
        """The exact cycle results of one design (total mass m [kg]) in floats; None outside the
        mass range or where the motor limits regeneration. Where the eq. 9 clip acts (the NLP's
        tables are not exact there), the steps above P_max are taken off per step."""
        t = m - self.m_ref
        p_w = 1000 * p_max_kw
        if not self.scalar_ok or not self.t_lo <= t <= self.t_hi or (self._regen_ok is not None and not self._regen_ok(p_w)):
            return None
        bp, energy, regen, peak = self._lists
        j = bisect_right(bp, t)
        a, b, c = peak[j]
        peak_w = (a * t + b) * t + c
        a, b, c = energy[j]
        energy_wh = (a * t + b) * t + c
        if peak_w > p_w:  # the clip: a step that asks d > P_max draws P_max / eta_inv (eqs. 9-10), not d / eta_inv
            A, B, C, dt_per_eta = self._demand
            energy_wh -= float(np.maximum((A * t + B) * t + C - p_w, 0.0) @ dt_per_eta)
        regen_wh = 0.0
        if regen is not None:
            a, b, c = regen[j]
            regen_wh = (a * t + b) * t + c
        return self._metrics(e_bat_kwh, m, energy_wh, peak_w, min(peak_w, p_w), regen_wh)

    def _scalar_constants(self):
        """``cycle_metrics``' constants and the performance power as a quadratic in the mass (checked)."""
        battery = self.vehicle.problem.spec.battery
        self._distance_km = float(self.vehicle.problem.cycle.distance_km)
        self._usable_wh_per_kwh = battery.usable_fraction * 1000
        self._soc0 = battery.soc_initial
        masses = self.m_ref + np.array([self.t_lo, 0.5 * (self.t_lo + self.t_hi), self.t_hi, self.t_lo + 0.3 * (self.t_hi - self.t_lo)])
        perf = np.array([float(self.vehicle.perf_power_w(m)) for m in masses])
        self._perf = np.polyfit(masses[:3] - self.m_ref, perf[:3], 2).tolist()
        want = cycle_metrics(self.vehicle, 60.0, masses[3], 2345.6, 1e5, 9e4, 12.3)
        got = self._metrics(60.0, masses[3], 2345.6, 1e5, 9e4, 12.3)
        self.scalar_ok = all(abs(got[k] - float(want[k])) <= 1e-10 * max(abs(float(want[k])), 1.0) for k in got)

    def _metrics(self, e_bat_kwh, mass_kg, energy_wh, peak_w, peak_out_w, regen_wh) -> dict:
        """:func:`~evopt.model.cycle.cycle_metrics` in floats (checked against it)."""
        usable_wh = e_bat_kwh * self._usable_wh_per_kwh
        spec = energy_wh / self._distance_km
        a, b, c = self._perf
        t = mass_kg - self.m_ref
        return {"distance_km": self._distance_km, "energy_wh": energy_wh, "spec_wh_per_km": spec,
                "range_km": usable_wh / spec, "peak_power_kw": peak_w / 1000, "peak_out_kw": peak_out_w / 1000,
                "soc_end": self._soc0 - energy_wh / usable_wh, "mass_kg": mass_kg,
                "perf_power_kw": ((a * t + b) * t + c) / 1000, "regen_wh": regen_wh, "chem_energy_wh": energy_wh}


def _select(t, bp, coef):
    """(a(t) t + b(t)) t + c(t) with the piece's coefficients picked by the breakpoints (module docstring)."""
    if bp.size == 0:
        a, b, c = (float(v) for v in coef[0])
    else:
        after = t >= ca.DM(bp)  # 1 past each breakpoint (zero derivative)
        jumps = ca.DM(np.diff(coef, axis=0))  # (n_bp, 3)
        a, b, c = ca.vertsplit(ca.DM(coef[0]) + ca.mtimes(jumps.T, after))
    return (a * t + b) * t + c


class Condensed:
    """The condensed tables of one problem (every cycle of a mix) over a mass range [kg]."""

    def __init__(self, case: Case, mass_range_kg: tuple[float, float] | None, model: BatchModel | None = None):
        self.case = case
        model = model if model is not None else BatchModel(case, mass_range_kg=mass_range_kg)
        self.mass_range_kg = model.mass_range_kg
        parts = model.parts or (model,)
        self.reason = condensed_reason(case) or _table_reason(model, parts)
        self.parts = tuple(Part(p) for p in parts) if not self.reason else ()
        self._m0, self._kg_per_kwh = model.vehicle.empty_mass_kg, model.vehicle.kg_per_kwh

    @staticmethod
    def range_for(case: Case, prm: dict, model_range_kg: tuple[float, float]) -> tuple[float, float] | None:
        """The mass range [kg] of the tables for ``prm``: None for the batch model's own (it
        covers the masses ``prm`` allows), else that range widened to whole RANGE_STEP_KG. A
        function of ``prm`` alone, so that a result does not depend on the solves before it."""
        lo, hi = mass_span_kg(case, prm)
        lo, hi = lo - _PAD_KG, hi + _PAD_KG
        if model_range_kg[0] <= lo and hi <= model_range_kg[1]:
            return None
        step = RANGE_STEP_KG
        return min(model_range_kg[0], np.floor(lo / step) * step), max(model_range_kg[1], np.ceil(hi / step) * step)

    def expressions(self, case: Case, e_bat_kwh, p_max_kw, m_load_kg, ops) -> dict:
        """As :func:`~evopt.model.mix.mix_expressions`, from the tables."""
        parts = [p.expressions(e_bat_kwh, p_max_kw, m_load_kg, ops) for p in self.parts]
        if not case.is_mix:
            return {"metrics": parts[0]["metrics"], "parts": parts}
        metrics = combine_cycles(case, [p["metrics"] for p in parts],
                                 lambda values, unit: ops.max_all(ca.vertcat(*values), unit))
        return {"metrics": metrics, "parts": parts}

    def scalar_metrics(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> dict | None:
        """The exact (combined) cycle results of one design; None outside the mass range or where
        the motor limits regeneration (:meth:`Part.scalar`)."""
        mass_kg = self._m0 + self._kg_per_kwh * e_bat_kwh + m_load_kg  # Vehicle.mass_kg
        per_cycle = []
        for p in self.parts:
            m = p.scalar(e_bat_kwh, p_max_kw, mass_kg)
            if m is None:
                return None
            per_cycle.append(m)
        if not self.case.is_mix:
            return per_cycle[0]
        return combine_cycles(self.case, per_cycle, lambda values, unit: max(values))

    def eligible(self, e_bat_kwh: float, p_max_kw: float, m_load_kg: float) -> bool:
        """True where the NLP's tables are exact: in range, no clip, regeneration not motor-limited."""
        metrics = self.scalar_metrics(e_bat_kwh, p_max_kw, m_load_kg)
        return metrics is not None and metrics["peak_power_kw"] <= p_max_kw


def _table_reason(model: BatchModel, parts) -> str:
    if model.method != "auto" or any(p.method != "auto" for p in parts):
        return "the batch model's self-check failed"
    if not all(p._fast_ok for p in parts):
        return "a step's demand is not convex in the mass"
    return ""


def scalar_objective(case: Case, tables: Condensed, exact, prm: dict, fallback):
    """``f(x_dec) -> float``: ``exact(evaluation)`` (a formulation's exact objective) of one
    design from the tables (plain floats, a few microseconds), ``fallback(x_dec)`` where the
    tables are not exact."""
    names = case.decision_names
    slots = [(names.index(n), 0.0) if n in names else (None, prm[n]) for n in VARIABLE_NAMES]

    def f(x) -> float:
        xs = x.tolist()
        v = [xs[i] if i is not None else fixed for i, fixed in slots]
        metrics = tables.scalar_metrics(*v)
        if metrics is None:
            return fallback(x)
        return exact(evaluate(case, dict(zip(VARIABLE_NAMES, v)), metrics, prm))

    return f
