"""Throughput of the exact cycle evaluation: per-design numpy loop, CasADi, and evopt.batch.

Run: ``python benchmarks/bench_evaluation.py [--repeats N] [--problem PATH]``

Prints, for random designs inside the problem's bounds (the Renault Zoe on WLTC 3b by default):

* the per-design cost of a plain per-design numpy loop over the cycle (the baseline, written
  below straight from docs/model.md), of ``Simulator.metrics`` (CasADi, one design per
  call) and of ``BatchModel.metrics`` for 1e3, 1e5 and 1e6 designs, each with its speed-up over
  the baseline (medians of several repeats);
* the peak memory of the 1e6 evaluation, measured in a fresh subprocess (tracemalloc peak of the
  call, and the process's peak resident set size);
* the linear-scaling check: the cost on ten WLTC 3b cycles back to back against one (should be
  at most 12x; the table path does not depend on the cycle's length at all).

Nothing here is timed in the test suite (tests/test_batch.py checks the values).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from evopt import Simulator, load_problem
from evopt.model.batch import BatchModel
from evopt.model.cycle import METRIC_KEYS

ROOT = Path(__file__).resolve().parents[1]
ZOE = ROOT / "problems" / "renault_zoe.toml"
G = 9.81


# ---------------------------------------------------------------- baseline

def baseline_constants(problem):
    """Everything that does not depend on the design, computed once."""
    s, c = problem.spec, problem.cycle
    veh, pt, bat = s.vehicle, s.powertrain, s.battery
    t, v = c.time_s, c.speed_ms
    return {
        "v": v, "a": np.gradient(v, t), "dt": np.gradient(t), "sin_theta": np.sin(np.arctan(c.grade)),
        "aero_n": 0.5 * veh.air_density_kg_m3 * veh.drag_coefficient * veh.frontal_area_m2 * v**2,  # eq. 2
        "omega": v / veh.wheel_radius_m, "distance_km": np.trapezoid(v, t) / 1000,  # eq. 16
        "m0": veh.curb_mass_kg - veh.battery_mass_kg, "kg_per_kwh": veh.battery_mass_kg / veh.battery_capacity_kwh,
        "mu_r": veh.rolling_resistance, "r": veh.wheel_radius_m, "k_fric": pt.friction_loss_w,
        "k_cu": pt.copper_loss_w_per_nm2, "k_fe": pt.iron_loss_w_s2_per_rad2, "eta": pt.inverter_efficiency,
        "aux": pt.aux_power_w, "v_nom": bat.nominal_voltage_v, "f_usable": bat.usable_fraction,
        "soc0": bat.soc_initial,
    }


def baseline_metrics(k, e_bat_kwh, p_max_kw, m_load_kg):
    """One design over the cycle: a plain numpy transcription of eqs. 1-18 (no regeneration)."""
    m = k["m0"] + k["kg_per_kwh"] * e_bat_kwh + m_load_kg
    f = k["mu_r"] * m * G + k["aero_n"] + m * G * k["sin_theta"] + m * k["a"]  # eqs. 1-5
    p_mech = f * k["v"]  # eq. 6
    torque = f * k["r"]  # eq. 7
    p_loss = k["k_fric"] + k["k_cu"] * torque**2 + k["k_fe"] * k["omega"] ** 2  # eq. 8
    demand = p_mech + p_loss
    p_out = np.minimum(demand, 1000 * p_max_kw)  # eq. 9
    p_batt = np.maximum(p_out / k["eta"], 0)  # eqs. 10, 14
    current = (p_batt + k["aux"]) / k["v_nom"]  # eq. 11
    q_ah = e_bat_kwh * k["f_usable"] * 1000 / k["v_nom"]  # eq. 13
    soc = k["soc0"] - np.cumsum(current * k["dt"]) / (3600 * q_ah)  # eq. 12
    energy_wh = np.sum((p_batt + k["aux"]) * k["dt"]) / 3600  # eq. 15
    spec_wh_km = energy_wh / k["distance_km"]  # eq. 17
    return {
        "energy_wh": energy_wh, "spec_wh_per_km": spec_wh_km,
        "range_km": e_bat_kwh * k["f_usable"] * 1000 / spec_wh_km,  # eq. 18
        "peak_power_kw": demand.max() / 1000, "peak_out_kw": p_out.max() / 1000,
        "soc_end": soc[-1], "mass_kg": m,
    }


def baseline_loop(problem, X, constants=None):
    k = constants or baseline_constants(problem)
    return [baseline_metrics(k, *x) for x in X]


# ---------------------------------------------------------------- helpers

def designs(problem, n, seed=0):
    lo, hi = np.array(problem.bounds).T
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 3))


def median_seconds(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def memory_child(problem_path, n):
    """Run in a subprocess: peak memory of one evaluation of n designs."""
    problem = load_problem(problem_path)
    model = BatchModel(problem)
    X = designs(problem, n, seed=3)
    rss_before = _status_mb("VmRSS")
    reset = _reset_peak_rss()
    tracemalloc.start()
    out = model.metrics(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    if reset:
        rss_peak = _status_mb("VmHWM")  # the peak since the reset: during the call
    else:  # no /proc: the process's lifetime peak (ru_maxrss is in KiB on Linux)
        rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    result_mb = sum(v.nbytes for v in out.values()) / 2**20
    print(json.dumps({
        "tracemalloc_peak_mb": peak / 2**20, "outputs_mb": result_mb, "input_mb": X.nbytes / 2**20,
        "rss_before_mb": rss_before, "rss_peak_mb": rss_peak, "peak_reset": reset,
    }))


def _status_mb(field):
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024  # kB
    except OSError:
        pass
    return float("nan")


def _reset_peak_rss():
    """Reset the kernel's peak-RSS mark (Linux: write 5 to /proc/self/clear_refs)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


# ---------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ZOE))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_child:
        memory_child(args.problem, args.memory_child)
        return
    problem = load_problem(args.problem)
    reps = max(1, args.repeats)
    print(f"problem: {problem.spec.name}; cycle {problem.cycle.name}, {problem.cycle.n_samples} steps; "
          f"designs uniform in bounds {problem.bounds}; medians of {reps} repeats")

    sim = Simulator(problem)
    t0 = time.perf_counter()
    model = BatchModel(problem)
    build_s = time.perf_counter() - t0

    # agreement (not timed): baseline and batch against Simulator
    Xc = designs(problem, 50, seed=1)
    ref = [sim.metrics(*x) for x in Xc]
    base = baseline_loop(problem, Xc)
    got = model.metrics(Xc)
    base_err = max(abs(b[k] - r[k]) / abs(r[k]) for b, r in zip(base, ref) for k in b)
    batch_err = max(abs(got[k][i] - r[k]) / max(abs(r[k]), 1e-300) for i, r in enumerate(ref) for k in METRIC_KEYS if r[k] != 0)

    rows = []
    n_base = 2000
    k1 = baseline_constants(problem)
    X_base = designs(problem, n_base)
    t_base = median_seconds(lambda: baseline_loop(problem, X_base, k1), reps) / n_base
    rows.append(("numpy loop, per design (baseline)", n_base, t_base))
    n_sim = 300
    Xs = designs(problem, n_sim)
    t_sim = median_seconds(lambda: [sim.metrics(*x) for x in Xs], reps) / n_sim
    rows.append(("Simulator.metrics (CasADi), per design", n_sim, t_sim))
    fractions = {}
    for n in (10**3, 10**5, 10**6):
        X = designs(problem, n, seed=2)
        fractions[n] = float(model.table_mask(X).mean())
        rows.append((f"BatchModel.metrics ({fractions[n]:.0%} on the table path)", n,
                     median_seconds(lambda: model.metrics(X), reps if n < 10**6 else max(3, reps // 2)) / n))
    Xclip = designs(problem, 2000, seed=4)
    Xclip[:, 1] = np.random.default_rng(5).uniform(10, 40, Xclip.shape[0])  # the clip acts: per-step path
    rows.append(("BatchModel.metrics, clipped designs (per-step path)", Xclip.shape[0],
                 median_seconds(lambda: model.metrics(Xclip), reps) / Xclip.shape[0]))

    print(f"\nagreement with Simulator over 50 designs: baseline {base_err:.1e}, BatchModel {batch_err:.1e} (max relative)")
    print(f"BatchModel construction: {build_s * 1e3:.0f} ms")
    print(f"\n{'evaluation':58s} {'n':>9s} {'per design':>12s} {'vs baseline':>12s}")
    for name, n, sec in rows:
        print(f"{name:58s} {n:9d} {_fmt(sec):>12s} {t_base / sec:11.1f}x")

    # peak memory of the 1e6 evaluation, in a fresh process
    proc = subprocess.run([sys.executable, __file__, "--problem", args.problem, "--memory-child", str(10**6)],
                          capture_output=True, text=True, check=True)
    mem = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"\nmemory, 1e6 designs: tracemalloc peak of the call {mem['tracemalloc_peak_mb']:.0f} MB "
          f"(outputs {mem['outputs_mb']:.0f} MB, input {mem['input_mb']:.0f} MB); process peak RSS "
          f"{mem['rss_peak_mb']:.0f} MB during the call ({mem['rss_before_mb']:.0f} MB before it: Python, numpy, CasADi, the model, X)")

    # linear scaling: ten cycles back to back against one
    long = dataclasses.replace(problem, cycle=problem.cycle.repeated(10))
    t0 = time.perf_counter()
    model10 = BatchModel(long)
    build10_s = time.perf_counter() - t0
    X = designs(problem, 10**5, seed=6)
    scale = []
    for label, m1, m10, XX in (("BatchModel, table path", model, model10, X),
                               ("BatchModel, per-step path", model, model10, Xclip)):
        a = median_seconds(lambda: m1.metrics(XX), reps) / len(XX)
        b = median_seconds(lambda: m10.metrics(XX), reps) / len(XX)
        scale.append((label, a, b))
    n_b = 300
    Xb = designs(problem, n_b, seed=7)
    k10 = baseline_constants(long)
    scale.append(("numpy loop (baseline)", median_seconds(lambda: baseline_loop(problem, Xb, k1), reps) / n_b,
                  median_seconds(lambda: baseline_loop(long, Xb, k10), reps) / n_b))
    print(f"\nscaling, {long.cycle.name} ({long.cycle.n_samples} steps) against {problem.cycle.name} "
          f"({problem.cycle.n_samples} steps); limit 12x")
    print(f"{'evaluation':58s} {'1 cycle':>12s} {'10 cycles':>12s} {'ratio':>8s}")
    for label, a, b in scale:
        print(f"{label:58s} {_fmt(a):>12s} {_fmt(b):>12s} {b / a:7.2f}x")
    print(f"{'BatchModel construction':58s} {_fmt(build_s):>12s} {_fmt(build10_s):>12s} {build10_s / build_s:7.2f}x")


def _fmt(seconds):
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.2f} ms"
    if seconds >= 1e-6:
        return f"{seconds * 1e6:.2f} us"
    return f"{seconds * 1e9:.1f} ns"


if __name__ == "__main__":
    main()
