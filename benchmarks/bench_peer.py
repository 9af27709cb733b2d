"""Peer benchmark: evopt against the way NREL T3CO sizes a vehicle, pymoo's PatternSearch over
FASTSim 3.1.0 simulations, on the Renault Zoe (WLTC class 3b, 300 km of range required).

Run (the optional ``bench`` extra brings fastsim==3.1.0 and pymoo):

    pip install -e ".[bench]"
    python benchmarks/bench_peer.py [--repeats N] [--json]

Without fastsim or pymoo it says which is missing and exits 0. ``--baseline-only`` prints one
PatternSearch run as JSON (what the whole-process timing runs).

What it measures, all on this machine in one run (medians of ``--repeats``; ratios, with the
targets of the condensed NLP where there are any; no test asserts them):
- the baseline: FASTSim's shipped "2022 Renault Zoe ZE50 R135" at each design (E, P, payload),
  solved by pymoo's ``PatternSearch()`` (its defaults, seed 1, as T3CO calls it), and by pymoo's
  ``NelderMead()``, T3CO's other local option: FASTSim runs, ms per run, and the time (and
  evaluation) at which it first reaches its own optimum and comes within 0.01 % of it;
- evopt's ``direct_ipopt`` on ``problems/renault_zoe.toml``, constrained formulation: the first
  solve including every build and a warm re-solve on the same ``Sizer``, on the condensed NLP
  (the default) and on the per-step one (``ipopt.nlp = "per_step"``);
- whole processes: ``evopt solve ... --formulation constrained --json`` against this script
  with ``--baseline-only``.

The baseline, per design:
- Battery ``energy_capacity`` = E and motor ``pwr_out_max`` = P. FASTSim 3 derives a vehicle's
  mass as chassis (glider + cargo) + battery (energy / specific energy) + motor (power /
  specific power) + transmission, and its ``init`` rejects a set mass that disagrees with that
  sum. The preset instead fixes the mass at 1600 kg with no component masses, so alone it keeps
  1600 kg whatever E and P. Here every mass field is set: battery kg/kWh from the problem file
  (326 kg / 52 kWh), motor 0.833 kg/kW (FASTSim 2's default ``mc_pe_kg_per_kw``, which FASTSim
  3 also writes when it exports a vehicle to FASTSim 2), transmission 0 kg, cargo = payload, and
  a glider mass that gives the preset's 1600 kg at its own 54.66 kWh, 100 kW and 136.8 kg cargo.
- Cost = battery_eur_per_kwh E + motor_eur_per_kw P + electricity_eur_per_kwh Wh/km / 1000
  distance_km, the prices of the problem file. Wh/km is the energy FASTSim draws from the cells
  over the cycle per km driven.
- Range = usable_fraction E / Wh/km >= range_min_km.
- P >= the cycle's peak motor demand: the largest per-step tractive power the cycle asks for
  (``pwr_tractive_for_cyc``, the vehicle's history), divided by the transmission efficiency.
- P >= the performance power: FASTSim's tractive demand, over the transmission efficiency, on a
  short cycle that ramps to perf_speed_kmh on the flat and then climbs perf_grade.
- Constraints are relative (<= 0). The bounds are the problem file's.
FASTSim regenerates braking energy (the problem file does not), so its Wh/km and optimum differ
from evopt's: this compares solve times, not the two models.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

os.environ.pop("RUST_BACKTRACE", None)  # FASTSim runs ~20x slower with Rust backtraces enabled

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "renault_zoe.toml"
WLTC = ROOT / "evopt" / "data" / "cycles" / "wltc_class3b.csv"
PRESET = "2022_Renault_Zoe_ZE50_R135.yaml"
MOTOR_KG_PER_KW = 0.833  # FASTSim's default motor specific mass (mc_pe_kg_per_kw)
PERF_RAMP_MS2 = 0.5  # ramp to the performance speed, gentle enough for every design in the bounds


def read_wltc(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """time_s, speed_kmh after the '#' comment lines and the header."""
    rows = [ln.strip() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    assert rows[0].replace(" ", "") == "time_s,speed_kmh", rows[0]
    data = np.array([[float(v) for v in ln.split(",")[:2]] for ln in rows[1:]])
    return data[:, 0], data[:, 1]


class FastsimZoe:
    """The FASTSim Zoe preset sized to a design (E kWh, P kW, payload kg)."""

    def __init__(self, spec: dict):
        import fastsim as fsim

        self.fsim, self.spec = fsim, spec
        veh = fsim.Vehicle.from_resource(PRESET).to_dict()
        bev, chassis = veh["pt_type"]["BEV"], veh["chassis"]
        e0, p0 = bev["res"]["energy_capacity_joules"] / 3.6e6, bev["em"]["pwr_out_max_watts"] / 1e3  # 54.66, 100
        self.eta_trans = float(bev["transmission"]["eff_interp"])
        self.kg_per_kwh = spec["vehicle"]["battery_mass_kg"] / spec["vehicle"]["battery_capacity_kwh"]
        self.glider_kg = (veh["mass_kilograms"] - chassis["cargo_mass_kilograms"] - self.kg_per_kwh * e0
                          - MOTOR_KG_PER_KW * p0)  # the preset's 1600 kg at its own design
        bev["res"]["specific_energy_joules_per_kilogram"] = 3.6e6 / self.kg_per_kwh
        bev["em"]["specific_pwr_watts_per_kilogram"] = 1e3 / MOTOR_KG_PER_KW
        bev["transmission"]["mass_kilograms"] = 0.0
        chassis["glider_mass_kilograms"] = self.glider_kg
        veh["save_interval"] = 1  # the vehicle's own history (the per-step demand), not its parts'
        for part in ("res", "em", "transmission"):
            bev[part]["save_interval"] = None
        self.base = veh
        t, kmh = read_wltc(WLTC)
        self.wltc = fsim.Cycle.from_dict({"time_seconds": t.tolist(), "speed_meters_per_second": (kmh / 3.6).tolist()})
        v = spec["requirements"]["perf_speed_kmh"] / 3.6
        ramp = np.minimum(np.arange(0.0, v / PERF_RAMP_MS2 + 6.0) * PERF_RAMP_MS2, v)
        speed, grade = np.r_[ramp, v], np.r_[np.zeros(ramp.size), spec["requirements"]["perf_grade"]]
        self.perf = fsim.Cycle.from_dict({"time_seconds": np.arange(speed.size, dtype=float).tolist(),
                                          "speed_meters_per_second": speed.tolist(), "grade": grade.tolist()})
        params = fsim.SimParams.default().to_dict()
        params["trace_miss_opts"] = "Allow"  # an undersized motor misses the climb; its demand is still read
        self.allow_miss = fsim.SimParams.from_dict(params)
        self.runs = {"wltc": [], "perf": []}  # seconds per FASTSim run (vehicle build, run, read-out)

    def vehicle(self, e_kwh: float, p_kw: float, payload_kg: float):
        veh = copy.deepcopy(self.base)
        bev = veh["pt_type"]["BEV"]
        m_bat, m_em = self.kg_per_kwh * e_kwh, MOTOR_KG_PER_KW * p_kw
        bev["res"].update(energy_capacity_joules=e_kwh * 3.6e6, mass_kilograms=m_bat)
        bev["em"].update(pwr_out_max_watts=p_kw * 1e3, mass_kilograms=m_em)
        veh["chassis"].update(cargo_mass_kilograms=payload_kg, mass_kilograms=self.glider_kg + payload_kg)
        veh["mass_kilograms"] = self.glider_kg + payload_kg + m_bat + m_em  # init checks it against its own sum
        return self.fsim.Vehicle.from_dict(veh)

    def _run(self, kind: str, veh, cycle, params=None) -> dict:
        t0 = time.perf_counter()
        sd = self.fsim.SimDrive(veh, cycle, params) if params else self.fsim.SimDrive(veh, cycle)
        sd.run()
        out = sd.to_dict()["veh"]
        self.runs[kind].append(time.perf_counter() - t0)
        return out

    def evaluate(self, x) -> dict:
        e, p, m = map(float, x)
        req, costs = self.spec["requirements"], self.spec["costs"]
        try:
            w = self._run("wltc", self.vehicle(e, p, m), self.wltc)
            h = self._run("perf", self.vehicle(e, p, m), self.perf, self.allow_miss)["history"]
        except Exception as err:  # noqa: BLE001  FASTSim refuses the design (a trace miss on the WLTC)
            return {"ok": False, "error": str(err).splitlines()[0], "cost_eur": 1e9, "g": [1.0, 1.0, 1.0]}
        res = w["pt_type"]["BEV"]["res"]["state"]
        wh_per_km = res["energy_out_chemical_joules"] / 3600 / (w["state"]["dist_meters"] / 1000)
        range_km = self.spec["battery"]["usable_fraction"] * e * 1000 / wh_per_km
        peak_kw = max(w["history"]["pwr_tractive_for_cyc_watts"]) / self.eta_trans / 1e3
        on_speed = abs(h["speed_ach_meters_per_second"][-2] - req["perf_speed_kmh"] / 3.6) < 1e-3
        perf_kw = h["pwr_tractive_for_cyc_watts"][-1] / self.eta_trans / 1e3 if on_speed else float("inf")
        cost = (costs["battery_eur_per_kwh"] * e + costs["motor_eur_per_kw"] * p
                + costs["electricity_eur_per_kwh"] * wh_per_km / 1000 * costs["distance_km"])
        return {"ok": True, "cost_eur": cost, "wh_per_km": wh_per_km, "range_km": range_km, "peak_kw": peak_kw,
                "perf_kw": perf_kw, "mass_kg": w["state"]["mass_kilograms"],
                "g": [1 - range_km / req["range_min_km"], perf_kw / p - 1, peak_kw / p - 1]}


def run_baseline(algorithm: str = "pattern") -> dict:
    """One pymoo run over FASTSim, from loading the preset to the optimum; times every evaluation."""
    from pymoo.algorithms.soo.nonconvex.nelder import NelderMead
    from pymoo.algorithms.soo.nonconvex.pattern import PatternSearch
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    t0 = time.perf_counter()
    spec = tomllib.loads(PROBLEM.read_text())
    model = FastsimZoe(spec)
    bounds = np.array([spec["variables"][k] for k in ("battery_capacity_kwh", "peak_power_kw", "payload_kg")], float)
    log = []  # (seconds since t0, cost, feasible) per evaluation

    class Baseline(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=1, n_ieq_constr=3, xl=bounds[:, 0], xu=bounds[:, 1])

        def _evaluate(self, x, out, *args, **kwargs):
            r = model.evaluate(x)
            out["F"], out["G"] = r["cost_eur"], r["g"]
            log.append((time.perf_counter() - t0, r["cost_eur"], r["ok"] and max(r["g"]) <= 0))

    algo = PatternSearch() if algorithm == "pattern" else NelderMead()
    res = minimize(Baseline(), algo, seed=1, verbose=False)
    total = time.perf_counter() - t0
    n_runs = len(model.runs["wltc"]) + len(model.runs["perf"])
    in_fastsim = sum(model.runs["wltc"]) + sum(model.runs["perf"])
    ms = {k: 1e3 * statistics.median(v) for k, v in model.runs.items()}
    best = model.evaluate(res.X)  # the optimum's metrics (not counted, not timed)
    f_final = float(np.ravel(res.F)[0])
    feasible = [(t, f, i + 1) for i, (t, f, ok) in enumerate(log) if ok]
    reached = next(((t, i) for t, f, i in feasible if f <= f_final), (float("nan"), -1))
    within = next(((t, i) for t, f, i in feasible if f <= f_final * (1 + 1e-4)), (float("nan"), -1))
    return {"algorithm": "pymoo " + type(algo).__name__, "x": [float(v) for v in res.X], "cost_eur": f_final,
            "range_km": best["range_km"], "wh_per_km": best["wh_per_km"], "perf_kw": best["perf_kw"],
            "peak_kw": best["peak_kw"], "mass_kg": best["mass_kg"], "feasible": bool(max(best["g"]) <= 1e-9),
            "evaluations": len(log), "fastsim_runs": n_runs,
            "ms_per_wltc_run": ms["wltc"], "ms_per_perf_run": ms["perf"], "fastsim_s": in_fastsim, "time_s": total,
            "time_to_optimum_s": reached[0], "evaluations_to_optimum": reached[1],
            "time_within_0.01pct_s": within[0], "evaluations_within_0.01pct": within[1]}


def evopt_times(repeats: int, nlp: str = "auto") -> dict:
    import evopt
    from evopt.inputs.solvers import load_solver

    cfg = load_solver("direct_ipopt")
    cfg = cfg.model_copy(update={"ipopt": cfg.ipopt.model_copy(update={"nlp": nlp})})
    overrides = ["requirements.range_min_km=300"]
    first = []
    for _ in range(repeats):  # a freshly loaded problem each time: every build is inside solve
        problem = evopt.load_problem(PROBLEM, overrides)
        t0 = time.perf_counter()
        r = evopt.solve(problem, solver=cfg, formulation="constrained")
        first.append(time.perf_counter() - t0)
    sizer = evopt.Sizer(evopt.load_problem(PROBLEM, overrides), cfg)
    sizer.solve("constrained")
    warm = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = sizer.solve("constrained")
        warm.append(time.perf_counter() - t0)
    return {"x": [r.x["battery_capacity_kwh"], r.x["peak_power_kw"], r.x["payload_kg"]], "cost_eur": r.cost_eur,
            "objective_eur": r.objective_eur, "range_km": r.constraints["range"].value,
            "wh_per_km": r.metrics["spec_wh_per_km"], "perf_kw": r.constraints["perf"].limit, "success": r.success,
            "evaluations": r.evaluations, "first_solve_s": statistics.median(first),
            "warm_solve_s": statistics.median(warm), "nlp": r.nlp}


def process_time(cmd: list[str], repeats: int) -> float:
    times = []  # the subprocesses inherit this environment, RUST_BACKTRACE removed
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def evopt_command() -> list[str]:
    script = Path(sys.executable).with_name("evopt")
    head = [str(script)] if script.exists() else [sys.executable, "-m", "evopt.cli"]
    return head + ["solve", str(PROBLEM), "--formulation", "constrained", "--json"]


def table(out: dict) -> str:
    cols, e, r = [*out["baselines"].values()], out["evopt"], out["ratios"]
    rows = [("", *(f"{b['algorithm']} / FASTSim" for b in cols), "evopt direct_ipopt, constrained")]

    def f(v, d=2):
        return f"{v:,.{d}f}"

    def row(label, fmt, ev=""):
        rows.append((label, *(fmt(b) for b in cols), ev))

    row("optimum E [kWh] / P [kW] / payload [kg]", lambda b: " / ".join(f(v) for v in b["x"]), " / ".join(f(v) for v in e["x"]))
    row("cost: CAPEX + OPEX [EUR]", lambda b: f(b["cost_eur"]), f(e["cost_eur"]))
    row("range [km] (required 300)", lambda b: f(b["range_km"]), f(e["range_km"]))
    row("Wh/km / performance power [kW]", lambda b: f"{f(b['wh_per_km'], 1)} / {f(b['perf_kw'])}",
        f"{f(e['wh_per_km'], 1)} / {f(e['perf_kw'])}")
    row("evaluations (evopt: DIRECT points + IPOPT starts)", lambda b: f"{b['evaluations']:,}", f"{e['evaluations']:,}")
    row("FASTSim runs (WLTC + climb)", lambda b: f"{b['fastsim_runs']:,}")
    row("ms per FASTSim run: WLTC / climb", lambda b: f"{f(b['ms_per_wltc_run'])} / {f(b['ms_per_perf_run'])}")
    row("time in FASTSim runs [s]", lambda b: f(b["fastsim_s"], 3))
    row("time [s] (evaluation) to reach its own optimum", lambda b: f"{f(b['time_to_optimum_s'], 3)} ({b['evaluations_to_optimum']})")
    row("time [s] (evaluation) to within 0.01 % of it", lambda b: f"{f(b['time_within_0.01pct_s'], 3)} ({b['evaluations_within_0.01pct']})")
    row("whole solve, in-process [s]", lambda b: f(b["time_s"], 3),
        f"first solve {f(e['first_solve_s'], 4)}, warm {f(e['warm_solve_s'], 4)} ({e['nlp']})")
    p = out["evopt_per_step"]
    row("  the same on the per-step NLP [s]", lambda b: "", f"first solve {f(p['first_solve_s'], 4)}, warm {f(p['warm_solve_s'], 4)}")
    row("whole process [s]", lambda b: f(out["process"][b["algorithm"]], 3) if b["algorithm"] in out["process"] else "",
        f(out["process"]["evopt"], 3))
    widths = [max(len(x[i]) for x in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(x, widths, strict=True))).rstrip() for x in rows]
    lines += ["", f"ratios within this run (medians of {out['repeats']} repeats):"]
    lines += [f"  {k}: {v:,.2f}" for k, v in r.items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of each measurement (medians)")
    ap.add_argument("--json", action="store_true", help="print the results as one JSON object")
    ap.add_argument("--baseline-only", action="store_true", help="one PatternSearch run, printed as JSON")
    args = ap.parse_args(argv)
    missing = [n for n in ("fastsim", "pymoo") if importlib.util.find_spec(n) is None]
    if missing:
        print(f"bench_peer: {' and '.join(missing)} {'is' if len(missing) == 1 else 'are'} not installed; install with: "
              "pip install -e \".[bench]\" (fastsim==3.1.0, pymoo)")
        return 0
    if args.baseline_only:
        print(json.dumps(run_baseline("pattern")))
        return 0
    from importlib.metadata import version

    baselines = {}
    for algorithm in ("pattern", "nelder"):
        runs = [run_baseline(algorithm) for _ in range(args.repeats)]
        baselines[algorithm] = {k: statistics.median(r[k] for r in runs) if k.endswith(("_s", "_run")) else v
                                for k, v in runs[0].items()}
    ev, ev_per_step = evopt_times(args.repeats), evopt_times(args.repeats, "per_step")
    ps = baselines["pattern"]
    process = {"evopt": process_time(evopt_command(), args.repeats),
               ps["algorithm"]: process_time([sys.executable, str(Path(__file__).resolve()), "--baseline-only"], args.repeats)}
    ratios = {"PatternSearch time to its optimum / evopt condensed first solve (target >= 20)":
              ps["time_to_optimum_s"] / ev["first_solve_s"],
              "PatternSearch time to its optimum / evopt per-step first solve":
              ps["time_to_optimum_s"] / ev_per_step["first_solve_s"],
              "PatternSearch process / evopt process (target >= 3)": process[ps["algorithm"]] / process["evopt"],
              "PatternSearch time / evopt first solve": ps["time_s"] / ev["first_solve_s"],
              "PatternSearch time / evopt warm solve": ps["time_s"] / ev["warm_solve_s"],
              "PatternSearch time within 0.01 % / evopt first solve": ps["time_within_0.01pct_s"] / ev["first_solve_s"],
              "NelderMead time / evopt first solve": baselines["nelder"]["time_s"] / ev["first_solve_s"]}
    out = {"repeats": args.repeats, "fastsim": version("fastsim"), "pymoo": version("pymoo"),
           "baselines": baselines, "evopt": ev, "evopt_per_step": ev_per_step, "process": process, "ratios": ratios}
    print(json.dumps(out, indent=2) if args.json else table(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
