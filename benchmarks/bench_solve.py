"""Solve-time benchmark: the condensed NLP against the per-step one, and evopt against scipy's DIRECT + Nelder-Mead.

Run: python benchmarks/bench_solve.py [--repeats N]. Prints medians and ratios measured in one
run on this machine; no figure here is asserted by a test. ``per_step`` below is the
configuration ``ipopt.nlp = "per_step"``: the per-step NLP and DIRECT on the batch evaluator, the
path before the condensed tables. The last table is the measurement behind the condensed NLP's
IPOPT options (evopt.optimize.nlp).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import direct, minimize

from evopt import load_problem
from evopt.inputs.solvers import load_solver
from evopt.model.parameters import param_values
from evopt.optimize.nlp import NLP
from evopt.optimize.resolve import resolve, warm_config
from evopt.optimize.sizer import Sizer

ROOT = Path(__file__).resolve().parents[1]


def median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def scipy_baseline(sizer, target, formulation="penalty"):
    """scipy.optimize.direct then Nelder-Mead on the same exact objective, until within 0.01 % of target."""
    prm = param_values(sizer.problem)

    def f(x):
        return float(sizer.exact(np.asarray(x)[None, :], formulation, prm)[0])

    bounds = sizer.problem.bounds
    res = direct(f, bounds, maxfun=2000, locally_biased=False)
    polished = minimize(f, res.x, method="Nelder-Mead", bounds=bounds,
                        options={"xatol": 1e-8, "fatol": 1e-6, "maxfev": 20000})
    return polished.fun, abs(polished.fun / target - 1) <= 1e-4


def interleaved(fns: dict, repeats: int) -> dict:
    """Median seconds of each callable, run in turns (so that a busy machine slows all alike)."""
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


def per_step_config(solver="direct_ipopt"):
    cfg = load_solver(solver)
    return cfg.model_copy(update={"ipopt": cfg.ipopt.model_copy(update={"nlp": "per_step"})})


def first_solve(path, config, formulation="constrained"):
    """A first solve of a freshly loaded problem: the load and every build included."""
    return Sizer(load_problem(path), config).solve(formulation)


def warm_solve(problem, config, formulation="constrained"):
    sizer = Sizer(problem, config)
    result = sizer.solve(formulation)
    return (lambda: sizer.solve(formulation)), result


def range_sweep(problem, config, points=100):
    """A constrained sweep of range_min_km over 100 points, each warm from the previous optimum."""
    cold = Sizer(problem, config)
    warm = cold.with_config(warm_config(cold.config))
    x0, results = None, []
    for r_min in np.linspace(250.0, 450.0, points):
        r, _ = resolve(cold, warm, "constrained", x0, {"range_min_km": float(r_min)})
        x0 = np.array([r.x[n] for n in problem.decision_names])
        results.append(r)
    return results


def condensed_rows(name, problem, path, repeats):
    """Condensed against per-step: warm, first solve, 10 x the cycle, a 100-point sweep."""
    ps = per_step_config()
    ten = dataclasses.replace(problem, cycle=problem.cycle.repeated(10))
    rows = []
    for formulation in ("constrained", "penalty"):
        (fc, r_c), (fp, r_p) = warm_solve(problem, "direct_ipopt", formulation), warm_solve(problem, ps, formulation)
        t = interleaved({"c": fc, "p": fp}, repeats)
        rel = abs(r_c.objective_eur / r_p.objective_eur - 1)
        rows.append((name, f"warm direct_ipopt, {formulation}: condensed", t["c"],
                     f"per step {t['p']:.4f} s; ratio {t['c'] / t['p']:.3f} (target <= 0.067); J rel. diff. {rel:.1e}; {r_c.nlp}"))
    t = interleaved({"c": lambda: first_solve(path, "direct_ipopt"), "p": lambda: first_solve(path, ps)}, repeats)
    rows.append((name, "first solve incl. every build: condensed", t["c"],
                 f"per step {t['p']:.4f} s; ratio {t['c'] / t['p']:.3f} (target <= 0.333) (incl. a problem load each)"))
    (f1, _), (f10, r10), (f10p, _) = (warm_solve(problem, "direct_ipopt"), warm_solve(ten, "direct_ipopt"),
                                      warm_solve(ten, ps))
    t = interleaved({"one": f1, "ten": f10}, repeats)
    t_ten_p = interleaved({"p": f10p}, max(3, repeats // 2))["p"]
    rows.append((name, "warm condensed on 10 x WLTC 3b", t["ten"],
                 f"ratio to one cycle {t['ten'] / t['one']:.2f} (target <= 1.5); per step on 10 x: {t_ten_p:.4f} s; {r10.nlp}"))
    sweeps = {}
    t = interleaved({k: (lambda k=k, c=c: sweeps.__setitem__(k, range_sweep(problem, c))) for k, c in
                     (("c", "direct_ipopt"), ("p", ps))}, max(1, repeats // 3))
    worst = max(abs(a.objective_eur / b.objective_eur - 1) for a, b in zip(sweeps["c"], sweeps["p"]))
    rows.append((name, "100-point constrained range sweep: condensed", t["c"],
                 f"per step {t['p']:.4f} s; ratio {t['c'] / t['p']:.3f} (target <= 0.2); worst J rel. diff. {worst:.1e}"))
    return rows


def ipopt_option_rows(name, problem, repeats):
    """The condensed NLP from DIRECT's seed with candidate IPOPT options, then with each linear
    solver this IPOPT might ship (the chosen options): time, iterations, J."""
    sizer, prm = Sizer(problem, "direct_ipopt"), param_values(problem)
    tables, rows = sizer.tables(prm), []  # (the penalty and constrained NLPs share them)
    candidates = {"adaptive": {"mu_strategy": "adaptive"}, "monotone": {"mu_strategy": "monotone", "mu_init": 0.1},
                  "monotone, mu_init 1e-3 (chosen)": {"mu_strategy": "monotone", "mu_init": 1e-3}}
    candidates.update({f"linear solver {ls}": {"linear_solver": ls} for ls in ("mumps", "spral", "ma27", "ma57", "pardiso")})
    for formulation in ("constrained", "penalty"):
        seed = sizer.solve(formulation).stages[0].x
        x0 = np.array([seed[n] for n in problem.decision_names])
        nlps = {label: NLP(problem, formulation, {"tol": 1e-9, **opts}, condensed=tables) for label, opts in candidates.items()}
        outs = {label: nlp.solve(x0, prm, (1.0,)) for label, nlp in nlps.items()}  # (also a warm-up)
        for label in [k for k, o in outs.items() if o.solver_status == "Invalid_Option"]:  # not in this IPOPT build
            rows.append((name, f"IPOPT {formulation}: {label}", None, "not available in this IPOPT (Invalid_Option): not timed"))
            del nlps[label], outs[label]
        t = interleaved({label: (lambda nlp=nlp: nlp.solve(x0, prm, (1.0,))) for label, nlp in nlps.items()}, repeats)
        j = {label: float(sizer.exact(o.x_dec[None, :], formulation, prm)[0]) for label, o in outs.items()}
        for label, out in outs.items():
            ref = "linear solver mumps" if label.startswith("linear") else "adaptive"
            rows.append((name, f"IPOPT {formulation}: {label}", t[label],
                         f"{out.solver_status}, {out.iterations} iterations; time / {ref} {t[label] / t[ref]:.2f};"
                         f" J rel. diff. {abs(j[label] / j[ref] - 1):.1e}"))
    return rows


def baseline_rows(name, problem, path, repeats):
    sizer = Sizer(problem, "direct_ipopt")
    sizer.solve("penalty")
    t_built, r = median_time(lambda: sizer.solve("penalty"), repeats)
    t_scipy, (f_scipy, reached) = median_time(lambda: scipy_baseline(sizer, r.objective_eur), max(3, repeats // 2))
    cmd = [sys.executable, "-m", "evopt.cli", "solve", str(path), "--json"]
    t_cmd, _ = median_time(lambda: subprocess.run(cmd, capture_output=True, check=True), 3)
    return [
        (name, "`evopt solve` whole command", t_cmd, ""),
        (name, "scipy direct + Nelder-Mead (baseline)", t_scipy,
         f"J {f_scipy:,.2f} vs {r.objective_eur:,.2f}, within 0.01 %: {reached}; ratio evopt penalty/baseline {t_built / t_scipy:.4f}"),
    ]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = []
    for name in ("renault_zoe", "tesla_model3"):
        path = ROOT / "problems" / f"{name}.toml"
        problem = load_problem(path)
        rows += condensed_rows(name, problem, path, args.repeats)
        rows += baseline_rows(name, problem, path, args.repeats)
        rows += ipopt_option_rows(name, problem, args.repeats)
    print(f"{'problem':14s} {'what':48s} {'median [s]':>11s}  note")
    for name, what, t, note in rows:
        print(f"{name:14s} {what:48s} {'-' if t is None else format(t, '11.4f'):>11s}  {note}")


if __name__ == "__main__":
    main()
