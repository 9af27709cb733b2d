"""Solve-time benchmark: evopt's direct_ipopt against scipy's DIRECT + Nelder-Mead.

Run: python benchmarks/bench_solve.py [--repeats N]. Prints medians and ratios measured in one
run on this machine; no figure here is asserted by a test.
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
from evopt.model.requirements import param_values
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = []
    for name in ("renault_zoe", "tesla_model3"):
        problem = load_problem(ROOT / "problems" / f"{name}.toml")

        def first():
            return Sizer(problem, "direct_ipopt").solve("penalty")

        t_first, r = median_time(first, args.repeats)
        sizer = Sizer(problem, "direct_ipopt")
        sizer.solve("penalty")
        t_built, r = median_time(lambda: sizer.solve("penalty"), args.repeats)
        t_scipy, (f_scipy, reached) = median_time(lambda: scipy_baseline(sizer, r.objective_eur), max(3, args.repeats // 2))
        cmd = [sys.executable, "-m", "evopt.cli", "solve", str(ROOT / "problems" / f"{name}.toml"), "--json"]
        t_cmd, _ = median_time(lambda: subprocess.run(cmd, capture_output=True, check=True), 3)
        rows += [
            (name, "direct_ipopt, NLP built", t_built, 0.3, ""),
            (name, "direct_ipopt, first solve incl. build", t_first, 1.0, ""),
            (name, "`evopt solve` whole command", t_cmd, 3.0, ""),
            (name, "scipy direct + Nelder-Mead (baseline)", t_scipy, None,
             f"J {f_scipy:,.2f} vs {r.objective_eur:,.2f}, within 0.01 %: {reached}; ratio evopt/baseline {t_built / t_scipy:.3f} (target <= 0.333)"),
        ]
        # linear scaling with cycle length: ten WLTC 3b cycles end to end against one
        ten = dataclasses.replace(problem, cycle=problem.cycle.repeated(10))
        s10 = Sizer(ten, "direct_ipopt")
        s10.solve("penalty")
        t_ten, _ = median_time(lambda: s10.solve("penalty"), max(3, args.repeats // 2))
        rows.append((name, "direct_ipopt on 10 x WLTC 3b, NLP built", t_ten, None, f"ratio to one cycle {t_ten / t_built:.2f} (target <= 12)"))
    print(f"{'problem':14s} {'what':42s} {'median [s]':>11s} {'target [s]':>11s}  note")
    for name, what, t, target, note in rows:
        print(f"{name:14s} {what:42s} {t:11.4f} {'' if target is None else f'{target:11.2f}':>11s}  {note}")


if __name__ == "__main__":
    main()
