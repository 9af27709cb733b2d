"""The warm constrained solve against a baseline commit of evopt, measured in one run.

Run: python benchmarks/bench_warm.py [--baseline REV] [--rounds N] [--problem NAME] [--profile]

The baseline is the tree of git revision REV (default a3456e1, the last commit before the
formulations, requirements and cost terms became registered objects), exported with ``git
archive`` to a temporary folder. Each round times, in a fresh process for each tree in turn,
one Sizer re-solving the problem 60 times (``requirements.range_min_km`` from 200 to 400 km,
after one warm-up solve) and takes the median solve; the ratio this tree / baseline is the
median of the rounds' ratios (target <= 1.05). The sum of the 60 optima's J is printed for both
trees: the same sum means the same optima. ``--profile`` adds cProfile's top functions of this
tree's warm solves. Prints the machine's load too: the ratio is noisy while others work.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = 1.05

CHILD = """
import json, statistics, sys, time
import numpy as np
import evopt
from evopt import load_problem
from evopt.optimize.sizer import Sizer
root, name, profile = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
assert evopt.__file__.startswith(root), (evopt.__file__, root)
sizer = Sizer(load_problem(name))
sizer.solve(changes={"requirements.range_min_km": 300.0})
ranges = np.linspace(200.0, 400.0, 60)
if profile:
    import cProfile, pstats
    with cProfile.Profile() as prof:
        for r in ranges:
            sizer.solve(changes={"requirements.range_min_km": float(r)})
    pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    sys.exit()
times, total = [], 0.0
for r in ranges:
    t0 = time.perf_counter()
    total += sizer.solve(changes={"requirements.range_min_km": float(r)}).objective_eur
    times.append(time.perf_counter() - t0)
print(json.dumps({"median_s": statistics.median(times), "sum_j_eur": total}))
"""


def export(rev: str, where: Path) -> Path:
    """The tree of ``rev`` in ``where`` (git archive)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev], capture_output=True, check=True)
    path = where / "tar"
    path.write_bytes(archive.stdout)
    with tarfile.open(path) as tar:
        tar.extractall(where / "tree", filter="data")
    return where / "tree"


def timed(tree: Path, problem: str, profile: bool = False) -> dict | None:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", CHILD, str(tree), problem, "1" if profile else "0"],
                         capture_output=not profile, text=True, check=True, env=env, cwd=tempfile.gettempdir())
    return None if profile else json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="a3456e1", help="the git revision to compare with")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--problem", default="renault_zoe")
    ap.add_argument("--profile", action="store_true", help="also print cProfile's top functions of this tree")
    args = ap.parse_args()
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        old = export(args.baseline, Path(tmp))
        rows = []
        for _ in range(args.rounds):
            rows.append((timed(ROOT, args.problem), timed(old, args.problem)))
    ratios = [new["median_s"] / base["median_s"] for new, base in rows]
    new_ms = statistics.median(1e3 * new["median_s"] for new, _ in rows)
    old_ms = statistics.median(1e3 * base["median_s"] for _, base in rows)
    same = {new["sum_j_eur"] for new, _ in rows} == {base["sum_j_eur"] for _, base in rows}
    ratio = statistics.median(ratios)
    print(f"warm constrained solve, {args.problem}, 60 range limits, {args.rounds} rounds "
          f"(load {load[0]:.2f} before, {os.getloadavg()[0]:.2f} after, {os.cpu_count()} cores)")
    print(f"  this tree       {new_ms:7.2f} ms per solve (median of the rounds' medians)")
    print(f"  {args.baseline:15s} {old_ms:7.2f} ms per solve")
    print(f"  ratio this / baseline {ratio:.3f} (rounds: {', '.join(f'{r:.3f}' for r in ratios)}; target <= {TARGET})")
    print(f"  the same optima (sum of J): {same}")
    if args.profile:
        timed(ROOT, args.problem, profile=True)


if __name__ == "__main__":
    main()
