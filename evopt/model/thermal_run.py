"""The thermal models (:mod:`evopt.model.thermal`) driven over a cycle, for numbers and for expressions.

:func:`chain` is what the model calls. Numbers (one design, or many) step in plain Python floats
(:func:`run_floats`: the same equations as :func:`~evopt.model.thermal.advance`, with only the
branch taken computed, tens of times faster than the generic code on numbers); expressions of the
design step through :func:`~evopt.model.thermal.run`, the graph the NLP differentiates. An HVAC
without a battery loop does not see the pack, so the cabin's run is the same for every design: it
is computed once per plant and cycle (:func:`design_free_run`) and only the pack's temperature,
where it is modelled, is stepped per design after it (:func:`pack_run`).
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import replace

import casadi as ca
import numpy as np

from .thermal import (AIR_K, AIR_MU, AIR_PR, AIR_T_C, COP_MIN_DELTA_K, KELVIN, MPH_2_MS, OUTPUT_KEYS, RE_CRITICAL,
                      TRACE_KEYS, Controller, Plant, air_density_kg_m3, efficiency_function, plant, run)


def _interp_floats(xs, ys):
    """np.interp of one float through (xs, ys), held beyond the ends, in plain Python."""
    slopes = [(ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j]) for j in range(len(xs) - 1)]
    lo, hi, inner, first, last = xs[0], xs[-1], list(xs[1:-1]), ys[0], ys[-1]

    def f(x: float) -> float:
        if x <= lo:
            return first
        if x >= hi:
            return last
        j = bisect_right(inner, x)  # xs[j] <= x < xs[j + 1]
        return slopes[j] * (x - xs[j]) + ys[j]
    return f


def _cell(xs, x: float) -> tuple[int, float]:
    """The interval of x in xs and x's fraction along it, held at the ends."""
    if x <= xs[0]:
        return 0, 0.0
    if x >= xs[-1]:
        return len(xs) - 2, 1.0
    j = bisect_right(xs, x) - 1
    return j, (x - xs[j]) / (xs[j + 1] - xs[j])


def float_efficiency(table, eta: float, e_bat_kwh: float):
    """The pack's efficiency of (terminal power [W], temperature [°C]) in plain floats: the
    [battery_map] bilinear at C-rate p / (1000 e_bat_kwh) (as :func:`pack_efficiency`), else ``eta``."""
    if table is None:
        return lambda p_w, t_c: eta
    rates, temps, z = list(table.c_rate), list(table.temperature_c), table.efficiency
    per_w = 1.0 / (1000 * e_bat_kwh)

    def f(p_w: float, t_c: float) -> float:
        i, u = _cell(rates, p_w * per_w)
        j, w = _cell(temps, t_c)
        lo = z[i][j] + (z[i][j + 1] - z[i][j]) * w
        hi = z[i + 1][j] + (z[i + 1][j + 1] - z[i + 1][j]) * w
        return lo + (hi - lo) * u
    return f


def _pid_floats(loop: Controller, t_c, t_prev_c, i_prev_w, heating, dt, rule: str):
    """:func:`_pid` in plain floats."""
    e = t_c - loop.set_c
    step = -loop.i_w_per_k_s * e * dt
    i_max = loop.i_max_w
    if rule == "cabin":
        i_new = i_prev_w + step
        i_new = -i_max if i_new < -i_max else (i_max if i_new > i_max else i_new)
        if (i_prev_w < 0) if heating else (i_prev_w > 0):
            i_new = 0.0
    else:
        i_new = i_prev_w + (-i_max if step < -i_max else (i_max if step > i_max else step))
        if rule == "battery" and ((i_prev_w < 0) if heating else (i_prev_w > 0)):
            i_new = 0.0
        if (i_new < 0) if heating else (i_new > 0):
            i_new = 0.0
    return -loop.p_w_per_k * e + i_new + -loop.d_j_per_k * (t_c - t_prev_c) / dt, i_new


def _power_floats(thermal_max_w, loop: Controller, asked_w, heating, cop, cabin_only: bool):
    """:func:`_loop_power` in plain floats: (heat [W], auxiliary power [W])."""
    if heating:
        heat = thermal_max_w if asked_w > thermal_max_w else asked_w
    else:
        heat = -thermal_max_w if asked_w < -thermal_max_w else asked_w
    resistance = loop.heat_source == "resistance_heater"
    per_w = 1.0 if resistance else 1.0 / cop
    aux = heat * per_w if heating else -heat / cop
    if cabin_only:
        capped = (aux > loop.aux_max_w and not resistance) if heating else -heat * cop > loop.aux_max_w
    else:
        capped = aux > loop.aux_max_w
    if capped:
        return (loop.aux_max_w / per_w if heating else -loop.aux_max_w * cop), loop.aux_max_w
    return heat, aux


def _hvac_floats(plant: Plant, t_cab, t_cab_prev, t_bat, t_bat_prev, i_cab, i_bat, t_amb_c, dt) -> tuple:
    """:func:`hvac_step` in plain floats: (q_cab, aux_cab, i_cab, q_bat, aux_bat, i_bat)."""
    cab, bat = plant.cabin, plant.battery
    d_cab_amb, d_bat_amb, e_cab = t_cab - t_amb_c, t_bat - t_amb_c, t_cab - cab.set_c
    cab_on, cab_heat = abs(e_cab) > cab.deadband_k, e_cab <= 0
    cab_vcs = cab_on and (cab.heat_source == "heat_pump" if cab_heat else True)
    ref_bat, bat_on = False, False
    if bat is not None:
        e_bat = t_bat - bat.set_c
        bat_heat = e_bat <= 0
        bat_on = abs(e_bat) > bat.deadband_k and (bat.heat_source != "none" if bat_heat else bat.cooling)
        bat_vcs = bat_on and (bat.heat_source == "heat_pump" if bat_heat else True)
        compare = (cab_vcs and bat_vcs) or (bat_vcs and bat_heat and not cab_on and cab_heat)
        ref_bat = abs(d_bat_amb) > abs(d_cab_amb) if compare else bat_vcs
    delta_set, delta_amb = (t_bat - bat.set_c, d_bat_amb) if ref_bat else (e_cab, d_cab_amb)
    small = -delta_amb < COP_MIN_DELTA_K if delta_set > 0 else delta_amb < COP_MIN_DELTA_K
    cop = plant.frac_of_ideal_cop * ((t_bat if ref_bat else t_cab) + KELVIN) / (COP_MIN_DELTA_K if small else abs(delta_amb))
    q_cab = aux_cab = i_cab_new = q_bat = aux_bat = i_bat_new = 0.0
    if cab_on:
        asked, i_cab_new = _pid_floats(cab, t_cab, t_cab_prev, i_cab, cab_heat, dt, "cabin" if bat else "cabin_only")
        q_cab, aux_cab = _power_floats(plant.thermal_max_w, cab, asked, cab_heat, cop, bat is None)
    if bat_on:
        asked, i_bat_new = _pid_floats(bat, t_bat, t_bat_prev, i_bat, bat_heat, dt, "battery")
        q_bat, aux_bat = _power_floats(plant.thermal_max_w, bat, asked, bat_heat, cop, False)
    return q_cab, aux_cab, i_cab_new, q_bat, aux_bat, i_bat_new


def run_floats(plant: Plant, time_s, speed_ms, p_base_w, efficiency) -> dict:
    """:func:`run` of one design in plain Python floats (the same steps, far faster than numbers
    through the generic code): per-sample numpy arrays by OUTPUT_KEYS; ``efficiency`` of floats
    (:func:`float_efficiency`)."""
    t, v, p_base = np.asarray(time_s, float).tolist(), np.asarray(speed_ms, float).tolist(), list(map(float, p_base_w))
    amb, sun = np.asarray(plant.ambient_c, float).tolist(), np.asarray(plant.solar_w, float).tolist()
    area, length, shell = plant.cabin_length_m * plant.cabin_width_m, plant.cabin_length_m, plant.cabin_shell_htc_w_m2k
    standing = area / (1 / plant.cabin_stop_htc_w_m2k + 1 / shell)
    rho_t = air_density_kg_m3(1.0, plant.elevation_m)  # x 1 / T_film [K]
    pr, mu, k = (_interp_floats(AIR_T_C, ys) for ys in (AIR_PR, AIR_MU, AIR_K))
    c_cab, c_bat, hvac = plant.cabin_heat_capacity_j_per_k, plant.battery_heat_capacity_j_per_k, plant.cabin is not None
    g_cab, g_amb, exchange = plant.battery_to_cabin_w_per_k, plant.battery_to_ambient_w_per_k, plant.battery is not None
    t_cab = t_cab_prev = plant.cabin_initial_c
    t_bat = t_bat_prev = plant.battery_initial_c
    i_cab = i_bat = to_bat = loss = 0.0
    rows = [(t_cab, t_bat, 0.0, 0.0, efficiency(p_base[0], t_bat))]
    for i in range(1, len(t)):
        dt, t_amb, speed = t[i] - t[i - 1], amb[i], v[i - 1]
        q_cab = q_bat = aux = 0.0
        if hvac:
            q_cab, aux_cab, i_cab_new, q_bat, aux_bat, i_bat = _hvac_floats(
                plant, t_cab, t_cab_prev, t_bat, t_bat_prev, i_cab, i_bat, t_amb, dt)
            aux, i_cab = aux_cab + aux_bat, i_cab_new
        delta = t_amb - t_cab
        if speed <= MPH_2_MS:
            q_amb = standing * delta
        else:
            film = 0.5 * (t_cab + t_amb)
            re = rho_t / (film + KELVIN) * speed * length / mu(film)
            nu = 0.664 * re**0.5 * pr(film) ** (1 / 3) if re < RE_CRITICAL else (0.037 * re**0.8 - 871.0) * pr(film)
            q_amb = area * (1 / (length / (nu * k(film)) + 1 / shell)) * delta
        t_cab_new = t_cab + (q_cab + q_amb + sun[i] - (to_bat if exchange else 0.0)) / c_cab * dt
        t_bat_new, to_bat = t_bat, 0.0
        if c_bat is not None:
            to_bat = g_cab * (t_cab_new - t_bat)
            t_bat_new = t_bat + (q_bat + loss + to_bat + g_amb * (t_amb - t_bat)) / c_bat * dt
        p_term = p_base[i] + aux
        eta = efficiency(p_term, t_bat_new)
        loss = abs(p_term) * (1 - eta)
        t_cab_prev, t_cab, t_bat_prev, t_bat = t_cab, t_cab_new, t_bat, t_bat_new
        rows.append((t_cab, t_bat, aux, q_cab, eta))
    return dict(zip(OUTPUT_KEYS, np.array(rows).T))


_FIXED: dict = {}  # the design-free runs, by plant and cycle (a few problems' worth)


def design_free_run(plant: Plant, time_s, speed_ms) -> dict:
    """The cabin and HVAC chain of a plant without a battery thermal model (:func:`stepped`),
    computed once per plant and cycle: per-sample arrays by OUTPUT_KEYS but ``eta_battery``."""
    constants = replace(plant, ambient_c=None, solar_w=None)  # hashable
    key = (constants, *(np.ascontiguousarray(a, dtype=float).tobytes() for a in (time_s, speed_ms, plant.ambient_c,
                                                                                plant.solar_w)))
    if key not in _FIXED:
        if len(_FIXED) >= 32:
            _FIXED.pop(next(iter(_FIXED)))
        out = run_floats(plant, time_s, speed_ms, np.zeros(len(time_s)), lambda p_w, t_c: 1.0)
        _FIXED[key] = {k: v for k, v in out.items() if k != "eta_battery"}
    return _FIXED[key]


def clear_cache() -> None:
    """Forget the design-free runs (a benchmark's cold start)."""
    _FIXED.clear()


def pack_run(plant: Plant, time_s, t_cabin_c, p_term_w, efficiency) -> tuple[list, list]:
    """The lumped pack's temperature and efficiency per sample (steps 3-4 of the module docstring)
    under a cabin that does not see it (an HVAC without a battery loop): ``t_cabin_c`` the cabin's
    trace, ``p_term_w`` the terminal power per sample, as floats, numpy columns (one value per
    design) or expressions alike."""
    dts, amb = np.diff(time_s).tolist(), np.asarray(plant.ambient_c, float).tolist()
    t_cab = np.asarray(t_cabin_c, float).tolist()
    c, g_cab, g_amb = plant.battery_heat_capacity_j_per_k, plant.battery_to_cabin_w_per_k, plant.battery_to_ambient_w_per_k
    t_bat, loss = plant.battery_initial_c, 0.0
    temps, etas = [t_bat], [efficiency(p_term_w[0], t_bat)]
    for i in range(1, len(t_cab)):
        t_bat = t_bat + (loss + g_cab * (t_cab[i] - t_bat) + g_amb * (amb[i] - t_bat)) / c * dts[i - 1]
        eta = efficiency(p_term_w[i], t_bat)
        loss = abs(p_term_w[i]) * (1 - eta)
        temps.append(t_bat)
        etas.append(eta)
    return temps, etas


def _cabin_only(vehicle, ops, pl: Plant, p_base_w, e_bat_kwh) -> dict:
    """:func:`chain` where the HVAC does not see the pack: the cabin's run once per plant and cycle
    (:func:`design_free_run`), the pack's temperature per design after it (:func:`pack_run`)."""
    time_s, n = vehicle.problem.cycle.time_s, vehicle.problem.cycle.n_samples
    cab = design_free_run(pl, time_s, vehicle.problem.cycle.speed_ms)
    t0, modelled = pl.battery_initial_c, pl.battery_heat_capacity_j_per_k is not None

    def one(p_base, efficiency) -> dict:  # one design on floats
        p_term = (p_base + cab["p_hvac_w"]).tolist()
        temps, etas = pack_run(pl, time_s, cab["t_cabin_c"], p_term, efficiency) if modelled else (
            [t0] * n, [efficiency(p, t0) for p in p_term])
        return {**cab, "t_battery_c": np.array(temps), "eta_battery": np.array(etas)}

    if isinstance(p_base_w, (np.ndarray, ca.DM)):
        return _per_design(vehicle, p_base_w, e_bat_kwh, one)
    p_term = p_base_w + ca.DM(cab["p_hvac_w"])  # an expression of the design
    efficiency = efficiency_function(vehicle, ops, e_bat_kwh)
    if modelled:
        temps, etas = pack_run(pl, time_s, cab["t_cabin_c"], [p_term[i] for i in range(n)], efficiency)
        t_bat, eta = ca.vertcat(*temps), ca.vertcat(*etas)
    else:
        t_bat, eta = ca.DM.ones(n) * t0, efficiency(p_term, t0) + 0 * p_term
    return {"t_cabin_c": ca.DM(cab["t_cabin_c"]), "p_hvac_w": ca.DM(cab["p_hvac_w"]), "t_battery_c": t_bat, "eta_battery": eta}


def _per_design(vehicle, p_base_w, e_bat_kwh, one) -> dict:
    """``one(p_base_w of one design, its efficiency of floats)`` (per-sample arrays) for each design of
    numbers ``p_base_w`` (a numpy array of samples or designs x samples, or a CasADi column), TRACE_KEYS
    in its kind."""
    spec = vehicle.problem.spec
    table, eta = spec.battery_map, 1.0 if spec.battery_map is not None else float(vehicle.value("battery.efficiency"))
    p = np.asarray(p_base_w, dtype=float)
    numpy = isinstance(p_base_w, np.ndarray)
    rows = p.reshape(-1, p.shape[-1]) if numpy else p.reshape(1, -1)
    e = np.broadcast_to(np.ravel(e_bat_kwh), rows.shape[:1])
    runs = [one(r, float_efficiency(table, eta, float(ej))) for r, ej in zip(rows, e)]
    out = {k: np.stack([r[k] for r in runs]) for k in TRACE_KEYS}
    return {k: v.reshape(p.shape) for k, v in out.items()} if numpy else {k: ca.DM(v.ravel()) for k, v in out.items()}


def chain(vehicle, ops, p_base_w, e_bat_kwh) -> dict:
    """The thermal models on a vehicle's cycle from the battery-terminal power without HVAC:
    TRACE_KEYS alike (the HVAC's auxiliary power, the temperatures and the pack's efficiency at
    each step), in the kind of ``p_base_w``: a CasADi column (numbers or an expression), a numpy
    array of one design's samples, or of designs x samples (``e_bat_kwh`` one per design)."""
    spec, cycle = vehicle.problem.spec, vehicle.problem.cycle
    pl = plant(spec, cycle)
    if pl.battery is None:
        return _cabin_only(vehicle, ops, pl, p_base_w, e_bat_kwh)
    if isinstance(p_base_w, (np.ndarray, ca.DM)):
        return _per_design(vehicle, p_base_w, e_bat_kwh,
                           lambda p, efficiency: run_floats(pl, cycle.time_s, cycle.speed_ms, p, efficiency))
    out = run(pl, cycle.time_s, cycle.speed_ms, p_base_w, efficiency_function(vehicle, ops, e_bat_kwh))
    return {k: ca.vertcat(*out[k]) for k in TRACE_KEYS}
