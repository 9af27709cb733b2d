"""Solve-time cost of battery ageing: an ageing-aware warm solve against the plain warm solve.

Run: python benchmarks/bench_ageing.py [--repeats N]. The plain problem is the paper's Renault
Zoe (condensed NLP); the ageing one adds an [ageing] section (NMC622 cell, 50 km a day) and a
binding end-of-life range requirement, so that the condensed NLP carries the fade through the
design's range. Two warm solves, each timed in turns with the plain one (medians of one run, as
ratios; no figure is asserted by a test):

- the warm re-solve of a sweep (:func:`evopt.optimize.resolve.resolve`): IPOPT alone from the
  previous optimum, at a nearby range requirement;
- a full re-solve on a built ``Sizer`` (DIRECT then IPOPT, every NLP built).

Also the end-of-life range's shadow price (EUR per km) of the ageing optimum.

Measured (3 runs of 21 repeats, load 2.7 on 2 cores): the warm re-solve 1.85x the plain one
(runs 1.81-1.86; target <= 2), the full re-solve 2.7x; both take the same 5 IPOPT iterations, and
the extra time is IPOPT's Hessian and Jacobian of the fade (about 2.4 and 1.1 ms of the solve's
8 ms against 3.6 ms plain: ``print_timing_statistics``). Before the fade over a symbolic time
picked stretches of one rate rather than months and shared its common subexpressions: 2.39-2.62x
and 4.1-5.0x in the same session (the Hessian and Jacobian then 4.2 and 1.9 ms).
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from bench_solve import interleaved

from evopt import load_problem
from evopt.optimize.resolve import resolve, warm_config
from evopt.optimize.sizer import Sizer

AGEING = {"ageing.cell_model": "nmc622_gr_DENSO50Ah_2021", "ageing.km_per_day": 50.0,
          "requirements.range_eol_min_km": 285.0}  # above the plain optimum's 278 km at end of life: binding


def sizers(changes: dict) -> tuple[Sizer, Sizer, np.ndarray]:
    """(cold sizer, warm sizer, the optimum's x) of the Zoe with ``changes``, every NLP built."""
    cold = Sizer(load_problem("renault_zoe", changes))
    warm = cold.with_config(warm_config(cold.config))
    r = cold.solve()
    x0 = np.array([r.x[n] for n in cold.problem.decision_names])
    resolve(cold, warm, "constrained", x0, {"range_min_km": 301.0})  # builds the warm NLP
    return cold, warm, x0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=21)
    args = ap.parse_args()
    (pc, pw, px), (ac, aw, ax) = sizers({}), sizers(AGEING)
    r = ac.solve()
    eol = r.constraints["range_eol"]
    print(f"ageing optimum: E_bat {r.x['battery_capacity_kwh']:.3f} kWh, range_eol {eol.value:.2f} km"
          f" (active {eol.active}), multiplier {eol.multiplier:.2f} EUR/km; {r.nlp}")
    warm = interleaved({"plain": lambda: resolve(pc, pw, "constrained", px, {"range_min_km": 301.0}),
                        "ageing": lambda: resolve(ac, aw, "constrained", ax, {"range_min_km": 301.0})}, args.repeats)
    full = interleaved({"plain": lambda: pc.solve(), "ageing": lambda: ac.solve()}, args.repeats)
    print(f"warm re-solve (IPOPT from the last optimum): plain {1e3 * warm['plain']:.2f} ms, ageing"
          f" {1e3 * warm['ageing']:.2f} ms: ratio {warm['ageing'] / warm['plain']:.2f} (target <= 2)")
    print(f"full re-solve on a built Sizer (DIRECT + IPOPT): plain {1e3 * full['plain']:.2f} ms, ageing"
          f" {1e3 * full['ageing']:.2f} ms: ratio {full['ageing'] / full['plain']:.2f}")
    print(f"load average {os.getloadavg()[0]:.2f} over 1 min")


if __name__ == "__main__":
    main()
