"""Exact cycle results of many designs at once: :class:`BatchModel`.

``BatchModel(problem).metrics(X)`` returns, for an (n, 3) array of designs
``[E_bat_kWh, P_max_kW, m_load_kg]``, the same keys and values as
``Simulator(problem).metrics(E, P, m)`` (``model.METRIC_KEYS``), to about 1e-12 relative,
at a cost per design that does not grow with the cycle's length.

How (the physics stays in :func:`evopt.model.expressions`):

* Each step's traction force is affine in the total mass m, so its demand is a quadratic
  ``d_k(m) = A_k t^2 + B_k t + C_k`` in ``t = m - m_ref``. The coefficients are read off the
  CasADi model itself (its demand trace and first and second derivatives with respect to the
  mass at ``m_ref``), and construction checks that they reproduce the model's demand trace.
* While the motor clip of eq. 9 does not act (1000 P_max >= the cycle's peak demand, which holds
  everywhere inside the shipped problems' bounds), each step's battery power is a continuous
  piecewise-linear function of its demand alone (eqs. 10-14: ``max(d, 0) / eta_inv``; with
  regeneration also the charge branch and its charge-power limit). The sums over the cycle are
  then piecewise-quadratic in m: they change form only where some ``d_k(m)`` crosses a threshold
  of that function (a root of a quadratic). The roots are sorted once, the per-piece sums are
  accumulated once (in extended precision), and a design needs one table look-up.
* The peak demand ``max_k d_k(m)`` is the upper envelope of convex quadratics; it is computed
  exactly, once, over the mass range that the problem's bounds allow (candidate pruning on
  intervals, then the pairwise crossings of the few survivors), and merged into the same table.
* Designs outside that mass range, designs where the clip acts, and (with regeneration) designs
  whose motor limits the braking power below the charge limit go through an exact vectorised
  per-step evaluation (the same equations, in numpy, in chunks of bounded memory).
* Options that make a step's battery power non-piecewise-linear in its demand, or the demand
  non-quadratic in the mass (a motor map, battery losses, a transmission efficiency below 1,
  thermal models that depend on the design) send every design per step: the wheel force, affine
  in the mass (read off CasADi like the demand), runs through the model's own ``drive_chain`` on
  numpy arrays. Inertia, backward differences, a loss-free gear keep the table; so does a
  cabin-only HVAC (the same power for every design: an auxiliary load step by step).
* Construction checks the numpy power chain against the CasADi traces and the whole evaluator
  against ``Simulator``-equivalent CasADi results at a handful of designs (including clipped
  ones). Should either check fail (the model in ``model.py`` was changed in a way this module
  does not know), it warns and evaluates every design with the CasADi function instead: slower,
  never wrong.
* A multi-cycle problem (``[cycle] mix``) gets one such evaluator per cycle (``parts``); their
  results are combined by :func:`evopt.model.combine_cycles`, the same function the CasADi
  model uses, and construction checks the combination against the CasADi mix model too. The
  keys are then ``model.metric_keys(problem)``: METRIC_KEYS and the per-cycle ``key[cycle]``.

Memory: the outputs (10 float arrays of n) plus bounded per-chunk work space; the call for one
million designs allocates about 80 MB at its peak (benchmarks/bench_evaluation.py measures it).
Ties (a design exactly at a root) need no care: the battery power is continuous in the demand,
so both sides of a breakpoint give the same value.
"""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np

from ..inputs.case import Case
from .cycle import METRIC_KEYS, cycle_metrics, drive_chain, expressions, power_chain
from .envelope import upper_envelope
from .mix import combine_cycles, metric_keys, mix_expressions
from .ops import Exact, NumpyExact
from .thermal import design_reason
from .thermal_run import fixed_hvac_w
from .vehicle import Vehicle

__all__ = ["BatchModel"]

_LD = np.longdouble  # extended precision for the once-only prefix sums (float64 where unsupported)
_SELF_CHECK_RTOL = 1e-10


class BatchModel:
    """Exact batch evaluation of the cycle results (``METRIC_KEYS``) for one problem.

    Parameters
    ----------
    problem:
        The sizing problem (vehicle, powertrain, battery, regen settings and cycle).
    chunk_size:
        Designs evaluated together on the table path (bounds the work space; 16384 keeps it in
        cache).
    fallback_elements:
        Designs x cycle steps held at once on the per-step path (bounds its memory; the default
        2**16 keeps each work array (0.5 MB) in cache).
    mass_range_kg:
        ``(lower, upper)`` total vehicle masses for which the peak-demand envelope is
        precomputed. Default: the masses that the problem's bounds on battery capacity and
        payload allow, widened by 5 % of the span and 1 kg on each side. Designs outside it are
        still evaluated exactly, on the per-step path.
    method:
        ``"auto"`` (the table path where it applies, else the per-step path) or ``"casadi"``
        (every design through the CasADi model, mapped; the slow reference).
    """

    def __init__(
        self,
        problem: Case,
        *,
        chunk_size: int = 16384,
        fallback_elements: int = 2**16,
        mass_range_kg: tuple[float, float] | None = None,
        method: str = "auto",
    ):
        if method not in ("auto", "casadi"):
            raise ValueError(f"method must be 'auto' or 'casadi', got {method!r}")
        if int(chunk_size) < 1 or int(fallback_elements) < 1:
            raise ValueError("chunk_size and fallback_elements must be positive")
        self.problem = problem
        self.metric_keys = metric_keys(problem)
        self.parts: tuple[BatchModel, ...] = ()
        self._thermal = bool(design_reason(problem.spec))  # stepped with the design: on numbers, never as a graph
        if problem.is_mix:
            self._init_mix(chunk_size, fallback_elements, mass_range_kg, method)
            return
        self.vehicle = Vehicle(problem)
        self.chunk_size, self.fallback_elements = int(chunk_size), int(fallback_elements)
        spec = problem.spec
        self._eta = spec.powertrain.inverter_efficiency
        self._aux_w = spec.powertrain.aux_power_w + fixed_hvac_w(problem)  # [W], per step with a cabin-only HVAC
        self._regen, self._regen_eff, self._charge_w = spec.regen.enabled, spec.regen.efficiency, 1000 * spec.regen.max_charge_power_kw
        self._distance_km = problem.cycle.distance_km
        self._dt = np.asarray(self.vehicle.steps["dt_s"], dtype=float)
        self._v = np.asarray(self.vehicle.steps["speed_ms"], dtype=float)
        self._model_path = (spec.motor_map is not None or spec.battery_has_losses or spec.transmission.efficiency != 1
                            or self._thermal)
        self.mass_range_kg = self._mass_range(mass_range_kg)
        self._build_casadi()
        self.method = method
        if method == "auto":
            self._fit_demand()
            if self._model_path:  # (module docstring) every design per step
                self._fast_ok, self._bp = False, np.empty(0)
            else:
                self._build_table()
            failure = self._self_check()
            if failure:
                warnings.warn(
                    f"BatchModel: {failure}; evaluating every design with the CasADi model instead",
                    RuntimeWarning, stacklevel=2,
                )
                self.method = "casadi"

    def _init_mix(self, chunk_size, fallback_elements, mass_range_kg, method):
        """One evaluator per cycle of the mix; the combination checked against the CasADi mix model."""
        self.parts = tuple(
            BatchModel(sub, chunk_size=chunk_size, fallback_elements=fallback_elements, mass_range_kg=mass_range_kg,
                       method=method)
            for sub in self.problem.per_cycle()
        )
        self.vehicle = self.parts[0].vehicle  # mass and performance point: the same on every cycle
        self.mass_range_kg = self.parts[0].mass_range_kg
        self.chunk_size, self.fallback_elements = int(chunk_size), int(fallback_elements)
        if not self._thermal:
            x = ca.MX.sym("x", 3)
            me = mix_expressions(self.problem, x[0], x[1], x[2], Exact)["metrics"]
            self._metrics_fn = ca.Function("metrics", [x], [ca.vertcat(*[me[k] for k in self.metric_keys])])
        self.method = method
        if method == "auto":
            capacity = self.problem.spec.vehicle.battery_capacity_kwh
            lo, hi = self.mass_range_kg
            rng = np.random.default_rng(20240606)
            e = rng.uniform(0.5 * capacity, 2 * capacity, 6)
            X = np.column_stack([e, rng.uniform(20.0, 500.0, 6), rng.uniform(lo, hi, 6) - self.vehicle.mass_kg(e, 0.0)])
            got = self.metrics(X)
            want = {k: np.empty(len(X)) for k in self.metric_keys}
            self._casadi_rows(X, np.arange(len(X)), want)
            bad = [k for k in self.metric_keys
                   if np.any(np.abs(got[k] - want[k]) > _SELF_CHECK_RTOL * np.maximum(np.abs(want[k]), 1e-9))]
            if bad:  # (a part that failed its own check already evaluates with CasADi: still exact)
                warnings.warn(
                    f"BatchModel: the mix result '{bad[0]}' differs from the CasADi model's;"
                    " evaluating every design with the CasADi model instead", RuntimeWarning, stacklevel=3,
                )
                self.method = "casadi"

    # ------------------------------------------------------------------ public

    def metrics(self, X) -> dict[str, np.ndarray]:
        """Cycle results of the (n, 3) designs ``[E_bat_kWh, P_max_kW, m_load_kg]``.

        Returns a dict with one float array of length n per key of ``self.metric_keys``
        (``model.METRIC_KEYS``; for a mix also each cycle's ``key[cycle]``).
        """
        X = self._check(X)
        n = X.shape[0]
        if self.parts and self.method != "casadi":
            per_cycle = [p.metrics(X) for p in self.parts]
            return combine_cycles(self.problem, per_cycle, lambda values, unit: np.max(np.stack(values), axis=0))
        out = {k: np.empty(n) for k in self.metric_keys}
        if self.method == "casadi":
            self._casadi_rows(X, np.arange(n), out)
            return out
        if not self._fast_ok:
            self._per_step_rows(X, np.arange(n), out)
            return out
        slow = []
        for lo in range(0, n, self.chunk_size):
            hi = min(lo + self.chunk_size, n)
            ok = self._table_chunk(X[lo:hi], out, lo, hi)
            if not ok.all():
                slow.append(lo + np.flatnonzero(~ok))
        if slow:
            self._per_step_rows(X, np.concatenate(slow), out)
        return out

    def table_mask(self, X) -> np.ndarray:
        """True for the designs that the table path evaluates (the rest go per step)."""
        X = self._check(X)
        if self.parts:
            masks = [p.table_mask(X) for p in self.parts]
            return np.logical_and.reduce(masks) if self.method != "casadi" else np.zeros(X.shape[0], dtype=bool)
        mask = np.zeros(X.shape[0], dtype=bool)
        if self.method == "casadi" or not self._fast_ok:
            return mask
        for lo in range(0, X.shape[0], self.chunk_size):
            x = X[lo:lo + self.chunk_size]
            t = self.vehicle.mass_kg(x[:, 0], x[:, 2]) - self._m_ref
            _, peak, _ = self._lookup(t)
            mask[lo:lo + len(x)] = self._eligible(t, peak, x[:, 1])
        return mask

    @property
    def demand_coefficients(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """``(m_ref, A, B, C)`` with demand_k = A_k (m - m_ref)^2 + B_k (m - m_ref) + C_k [W]."""
        if self.parts:
            raise ValueError("a mix has one demand fit per cycle: see BatchModel.parts[i].demand_coefficients")
        return self._m_ref, self._A.copy(), self._B.copy(), self._C.copy()

    # ------------------------------------------------------------------ set-up

    def _mass_range(self, given):
        if given is not None:
            lo, hi = map(float, given)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"mass_range_kg must be finite (lower, upper), got {given!r}")
            return lo, hi
        e, load = self.problem.span("battery_capacity_kwh"), self.problem.span("payload_kg")
        lo = self.vehicle.mass_kg(e[0], load[0])
        hi = self.vehicle.mass_kg(e[1], load[1])
        pad = 0.05 * (hi - lo) + 1.0
        return lo - pad, hi + pad

    def _build_casadi(self):
        e, p, load = ca.MX.sym("e"), ca.MX.sym("p"), ca.MX.sym("m_load")  # MX: builds in a third of the time
        ex = expressions(self.vehicle, e, p, load, Exact, with_thermal=not self._thermal)  # stepped: numeric only
        tr, me = ex["traces"], ex["metrics"]
        d, f = tr["demand_w"], tr["f_trac_n"]
        dd = ca.jacobian(d, load)  # d mass / d m_load = 1: derivatives with respect to the mass
        self._coef_fn = ca.Function("demand_coefficients", [e, p, load], [d, dd, ca.jacobian(dd, load), f, ca.jacobian(f, load)])
        self._trace_fn = ca.Function("chain", [e, p, load], [d, tr["p_out_w"], tr["p_batt_w"]])
        x = ca.vertcat(e, p, load)
        self._metrics_fn = ca.Function("metrics", [x], [ca.vertcat(*[me[k] for k in METRIC_KEYS])])

    def _fit_demand(self):
        """Quadratic coefficients of every step's demand in t = m - m_ref, from the CasADi model."""
        lo, hi = self.mass_range_kg
        e0 = self.problem.spec.vehicle.battery_capacity_kwh
        load0 = 0.5 * (lo + hi) - self.vehicle.mass_kg(e0, 0.0)
        self._m_ref = float(self.vehicle.mass_kg(e0, load0))  # the mass CasADi sees at (e0, load0)
        d, dd, ddd, f, df = (np.asarray(v, dtype=float).ravel() for v in self._coef_fn(e0, 1.0, load0))
        self._A, self._B, self._C = 0.5 * ddd, dd, d
        self._Fa, self._Fb = df, f  # wheel force: Fa t + Fb (affine in the mass)
        self._t_lo, self._t_hi = lo - self._m_ref, hi - self._m_ref

    def _regimes(self):
        """The battery power as a continuous piecewise-linear function of the step's demand d.

        Returns thresholds (ascending) and, per regime (between consecutive thresholds), the
        slope and offset of the battery power and of the regenerated power: p = s d + c.
        Valid while the clip does not act and, with regeneration, while eff * eta * P_max >= the
        charge limit (then the charge limit, not the motor, caps the braking power).
        """
        eta = self._eta
        if not self._regen:
            # d <= 0: no battery power (eq. 14); d > 0: d / eta (eq. 10)
            return np.array([0.0]), [(0.0, 0.0, 0.0, 0.0), (1.0 / eta, 0.0, 0.0, 0.0)]
        k = self._regen_eff * eta
        limit = self._charge_w
        return np.array([-limit / k, 0.0]), [
            (0.0, -limit, 0.0, limit),  # braking beyond the charge limit: charge at the limit
            (k, 0.0, -k, 0.0),  # braking: eff * eta * d flows back
            (1.0 / eta, 0.0, 0.0, 0.0),  # driving
        ]

    def _build_table(self):
        A, B, C, dt = self._A, self._B, self._C, self._dt
        self._fast_ok = bool(np.all(A >= 0) and np.all(np.isfinite(A + B + C)))
        if not self._fast_ok:  # not convex in the mass: only the per-step path is exact
            self._bp = np.empty(0)
            return
        thresholds, regimes = self._regimes()
        # per-step channel vectors per regime: energy (a, b, c) and regen (a, b, c) sums, in W s
        ch = []
        for s, c, rs, rc in regimes:
            ch.append(np.stack([s * A * dt, s * B * dt, (s * C + c) * dt,
                                rs * A * dt, rs * B * dt, (rs * C + rc) * dt], axis=1).astype(_LD))
        top = len(thresholds)
        # regime of each step as t -> -inf
        quad = A > 0
        start = np.where(quad, top, np.where(B > 0, 0, np.where(B < 0, top, np.searchsorted(thresholds, C, "left"))))
        state0 = np.zeros(6, dtype=_LD)
        for r in range(top + 1):
            state0 += ch[r][start == r].sum(axis=0)
        locs, deltas = [], []
        steps = np.arange(A.size)
        for j, thr in enumerate(thresholds):  # threshold j separates regimes j (below) and j + 1
            down = ch[j] - ch[j + 1]  # d falls through the threshold
            c = C - thr
            disc = B * B - 4 * A * c
            two = quad & (disc > 0)
            sq = np.sqrt(disc[two])
            b2 = B[two]
            q = -0.5 * (b2 + np.copysign(sq, b2))
            ra, rb = q / A[two], c[two] / q
            k2 = steps[two]
            locs += [np.minimum(ra, rb), np.maximum(ra, rb)]
            deltas += [down[k2], -down[k2]]
            lin = ~quad & (B != 0)
            k1 = steps[lin]
            locs.append(-c[lin] / B[lin])
            deltas.append(np.where((B[lin] < 0)[:, None], down[k1], -down[k1]))
        locs = np.concatenate(locs)
        deltas = np.concatenate(deltas) if locs.size else np.zeros((0, 6), dtype=_LD)
        order = np.argsort(locs, kind="stable")
        locs, deltas = locs[order], deltas[order]
        t_lo, t_hi = self._t_lo, self._t_hi
        before = locs <= t_lo
        state_lo = state0 + deltas[before].sum(axis=0)
        inside = ~before & (locs <= t_hi)
        in_locs = locs[inside]
        e_locs = np.unique(in_locs)
        last = np.searchsorted(in_locs, e_locs, side="right") - 1  # the state after every event there
        e_states = np.vstack([state_lo[None, :], state_lo + np.cumsum(deltas[inside], axis=0)[last]])
        const = np.sum(self._aux_w.astype(_LD) * dt) if np.ndim(self._aux_w) else _LD(self._aux_w) * np.sum(dt.astype(_LD))
        e_states[:, 2] += const
        e_states /= _LD(3600.0)  # W s -> Wh
        # peak demand: exact upper envelope on [t_lo, t_hi]
        p_locs, p_coef = upper_envelope(A, B, C, t_lo, t_hi)
        bp = np.union1d(e_locs, p_locs)
        left = np.concatenate([[t_lo], bp])
        ei = np.searchsorted(e_locs, left, side="right")
        pi = np.searchsorted(p_locs, left, side="right")
        tab = e_states[ei].astype(float)
        self._ea, self._eb, self._ec = (np.ascontiguousarray(tab[:, i]) for i in range(3))
        self._ra, self._rb, self._rc = (np.ascontiguousarray(tab[:, i]) for i in range(3, 6))
        self._pa, self._pb, self._pc = (np.ascontiguousarray(p_coef[pi, i]) for i in range(3))
        self._bp = bp
        # uniform buckets over [t_lo, t_hi] -> first piece; a few compare-and-step passes finish
        n_bp = bp.size
        g = 256
        while g < 4 * (n_bp + 1) and g < 2**18:
            g *= 2
        while True:
            inv_h = g / (t_hi - t_lo)
            jb = np.floor((bp - t_lo) * inv_h).astype(np.intp)
            passes = int(np.bincount(np.clip(jb, 0, g), minlength=g + 1).max()) if n_bp else 0
            if passes <= 1 or g >= 2**20:
                break
            g *= 2
        self._inv_h, self._g, self._passes = inv_h, g, passes
        self._bucket_start = np.searchsorted(np.clip(jb, 0, g), np.arange(g + 1), side="left").astype(np.intp)
        self._bp_pad = np.append(bp, np.inf)

    def _self_check(self) -> str:
        """Compare the numpy paths with CasADi at a few designs; an empty string when they agree."""
        lo, hi = self.mass_range_kg
        capacity = self.problem.spec.vehicle.battery_capacity_kwh
        e_lo, e_hi = 0.5 * capacity, 2 * capacity
        m_mid = 0.5 * (lo + hi)
        peak_kw = float(np.max(self._C)) / 1000
        rng = np.random.default_rng(20240605)
        designs = [
            (e_hi, 5 * peak_kw + 100, m_mid - self.vehicle.mass_kg(e_hi, 0.0)),
            (e_lo, 0.5 * peak_kw, hi - self.vehicle.mass_kg(e_lo, 0.0)),  # the clip acts
            (e_lo, 0.2 * peak_kw, lo - self.vehicle.mass_kg(e_lo, 0.0)),  # clip; regen limited by the motor
        ]
        for _ in range(5):
            e = rng.uniform(e_lo, e_hi)
            designs.append((e, rng.uniform(0.3, 6) * peak_kw + 20, rng.uniform(lo, hi) - self.vehicle.mass_kg(e, 0.0)))
        X = np.array(designs)
        for e, p, load in X[:3]:
            d_ref, out_ref, batt_ref = (np.asarray(v).ravel() for v in self._trace_fn(e, p, load))
            t = self.vehicle.mass_kg(e, load) - self._m_ref
            scale = max(float(np.max(np.abs(d_ref))), 1.0)
            if self._model_path:
                drive = self._drive(np.array([e]), np.array([p]), np.array([t]))
                d, p_out, p_batt = drive["demand_w"][0], drive["p_out_w"], drive["p_batt_w"]
            else:
                d = (self._A * t + self._B) * t + self._C
                p_out, p_batt, _ = self._chain(d[None, :], np.array([[p]]))
            if np.max(np.abs(d - d_ref)) > 1e-12 * scale:
                return "the model's demand is not quadratic in the vehicle mass (or its force not affine)"
            worst = max(np.max(np.abs(p_out[0] - out_ref)), np.max(np.abs(p_batt[0] - batt_ref)))
            if worst > 1e-12 * scale:
                return "the model's power chain (eqs. 9-14) differs from the batch evaluator's"
        got = self.metrics(X)
        want = {k: np.empty(len(X)) for k in METRIC_KEYS}
        self._casadi_rows(X, np.arange(len(X)), want)
        for k in METRIC_KEYS:
            err = np.abs(got[k] - want[k])
            if np.any(err > _SELF_CHECK_RTOL * np.maximum(np.abs(want[k]), 1e-9)):
                return f"the batch result '{k}' differs from the CasADi model's"
        return ""

    # ------------------------------------------------------------------ evaluation

    @staticmethod
    def _check(X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3:
            raise ValueError(f"X must have shape (n, 3) = [E_bat_kWh, P_max_kW, m_load_kg] per row, got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X must be finite")
        return X

    def _lookup(self, t):
        """Piece index of each t; energy and peak demand from the table (valid inside the range)."""
        j = (t - self._t_lo) * self._inv_h
        np.clip(j, 0, self._g, out=j)
        seg = self._bucket_start[j.astype(np.intp)]
        bp = self._bp_pad
        for _ in range(self._passes):
            seg += t >= bp[seg]
        energy = (self._ea[seg] * t + self._eb[seg]) * t + self._ec[seg]
        peak = (self._pa[seg] * t + self._pb[seg]) * t + self._pc[seg]
        return seg, peak, energy

    def _eligible(self, t, peak_w, p_max_kw):
        if not self._fast_ok:
            return np.zeros(t.shape, dtype=bool)
        p_w = 1000 * p_max_kw
        ok = (t >= self._t_lo) & (t <= self._t_hi) & (peak_w <= p_w)  # inside the envelope; no clip
        if self._regen:
            ok &= self._regen_eff * (self._eta * p_w) >= self._charge_w
        return ok

    def _table_chunk(self, X, out, lo, hi):
        e, p, load = np.array(X.T, order="C")  # contiguous columns (a copy: X is never written)
        m = self.vehicle.mass_kg(e, load)
        t = m - self._m_ref
        seg, peak, energy = self._lookup(t)
        ok = self._eligible(t, peak, p)
        regen_wh = (self._ra[seg] * t + self._rb[seg]) * t + self._rc[seg] if self._regen else 0.0
        # the largest output min(d_k, P_max) is min(largest d_k, P_max)
        metrics = cycle_metrics(self.vehicle, e, m, energy, peak, np.minimum(peak, 1000 * p), regen_wh)
        for k in METRIC_KEYS:
            out[k][lo:hi] = metrics[k]
        return ok

    def _chain(self, demand_w, p_max_kw):
        """Eqs. 9-14 step by step (the model's own :func:`power_chain`, on numpy arrays)."""
        chain = power_chain(self.problem.spec, NumpyExact, demand_w, p_max_kw)
        return chain["p_out_w"], chain["p_batt_w"], chain["p_regen_w"]

    def _drive(self, e, p, t):
        """The model's whole drive chain per step from the affine wheel force (the options' path)."""
        f = self._Fa * t[:, None] + self._Fb
        return drive_chain(self.vehicle, NumpyExact, f, self._v, e[:, None], p[:, None])

    def _per_step_rows(self, X, rows, out):
        """Exact evaluation of the given rows over every step, in memory-bounded chunks."""
        n_steps = self._dt.size
        size = max(1, self.fallback_elements // n_steps)
        for lo in range(0, rows.size, size):
            idx = rows[lo:lo + size]
            e, p, load = X[idx, 0], X[idx, 1], X[idx, 2]
            m = self.vehicle.mass_kg(e, load)
            chem = None
            if self._model_path:
                drive = self._drive(e, p, m - self._m_ref)
                d, p_out, p_regen = drive["demand_w"], drive["p_out_w"], drive["p_regen_w"]
                energy = drive["p_term_w"] @ self._dt / 3600  # eq. 15, at the terminals
                chem = drive["p_chem_w"] @ self._dt / 3600 if self.problem.spec.battery_has_losses else None
            else:
                t = (m - self._m_ref)[:, None]
                d = (self._A * t + self._B) * t + self._C
                p_out, p_batt, p_regen = self._chain(d, p[:, None])
                energy = (p_batt + self._aux_w) @ self._dt / 3600  # eq. 15
            regen_wh = p_regen @ self._dt / 3600 if self._regen else 0.0
            metrics = cycle_metrics(self.vehicle, e, m, energy, NumpyExact.max_all(d), NumpyExact.max_all(p_out),
                                    regen_wh, chem)
            for k in METRIC_KEYS:
                out[k][idx] = metrics[k]

    def _casadi_rows(self, X, rows, out, size: int = 256):
        if self._thermal:  # the reference: the model's expressions on numbers, one design at a time
            for i in rows:
                me = mix_expressions(self.problem, *map(float, X[i]), Exact)["metrics"]
                for k in self.metric_keys:
                    out[k][i] = float(me[k])
            return
        size = max(1, min(size, rows.size))
        fn = self._metrics_fn.map(size)
        for lo in range(0, rows.size, size):
            idx = rows[lo:lo + size]
            block = np.zeros((3, size))
            block[:, : idx.size] = X[idx].T
            block[:, idx.size:] = block[:, :1] if idx.size else 1.0
            res = np.asarray(fn(block))
            for i, k in enumerate(self.metric_keys):
                out[k][idx] = res[i, : idx.size]
