"""What makes two sweeps the same run: the fingerprint that ``--resume`` checks.

A sweep's fingerprint is the problem (every value after overrides, and a hash of its cycles'
samples), the solver configuration, the formulations, the grid (keys and values) and the chain
length. It is kept in a hidden sidecar beside the output (``.NAME.run.json``); a resumed sweep
whose fingerprint differs is refused with one line that says what differs.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from ...atomic import hidden_sibling, write_text
from ...errors import InputError
from ...inputs.solvers import SolverConfig
from ...problem import Problem


def fingerprint(problem: Problem, config: SolverConfig, formulations: list[str], points_by_key: dict, chain: int) -> dict:
    cycles = hashlib.sha256()
    for c in problem.cycles:
        for a in (c.time_s, c.speed_ms, c.grade):
            cycles.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return {
        "problem": _flat(problem.spec.model_dump(mode="json")), "cycles_sha256": cycles.hexdigest(),
        "solver": _flat(config.model_dump(mode="json")), "formulations": list(formulations),
        "grid": {k: [float(v) for v in vs] for k, vs in points_by_key.items()}, "chain": int(chain),
    }


def _flat(tree, prefix: str = "") -> dict:
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def sidecar(out: Path) -> Path:
    return hidden_sibling(out, ".run.json")


def save(out: Path, fp: dict) -> None:
    write_text(sidecar(out), json.dumps(fp, indent=1, allow_nan=False) + "\n")


def check(out: Path, fp: dict) -> None:
    """Refuse to resume ``out`` unless its sidecar holds the same fingerprint."""
    start_over = "run without --resume to start over"
    path = sidecar(out)
    if not path.is_file():
        raise InputError(str(out), None, f"has no record of the run that wrote it ({path.name}): cannot check that it"
                                         f" belongs to this sweep; {start_over}")
    old = _read_record(path, start_over)
    for part in ("problem", "solver"):
        mine, theirs = fp[part], old[part]
        for key in sorted(set(mine) | set(theirs)):
            if not _same(mine.get(key), theirs.get(key)):
                raise InputError(str(out), f"{part} {key}", f"is {theirs.get(key)!r} in the run that wrote the file,"
                                                            f" {mine.get(key)!r} in this one; {start_over}")
    labels = {"cycles_sha256": "the cycles' samples (hash)", "formulations": "the formulations", "grid": "the grid (--vary)",
              "chain": "the chain length (--chain)"}
    for part, label in labels.items():
        if not _same(fp[part], old.get(part)):
            raise InputError(str(out), None, f"{label} differ: {old.get(part)!r} in the run that wrote the file,"
                                             f" {fp[part]!r} in this one; {start_over}")


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _read_record(path: Path, start_over: str) -> dict:
    """The sidecar's fingerprint, its shape checked (strict JSON: no NaN or Infinity)."""
    try:
        old = json.loads(path.read_text(encoding="utf-8"), parse_constant=_refuse_constant)
    except (OSError, ValueError, RecursionError) as err:
        raise InputError(str(path), None, f"unreadable record of the run ({err}); {start_over}") from None
    shapes = {"problem": dict, "solver": dict, "cycles_sha256": str, "formulations": list, "grid": dict, "chain": int}
    bad = next((k for k, t in shapes.items() if not isinstance(old, dict) or not isinstance(old.get(k), t)), None)
    if bad is not None:
        raise InputError(str(path), None, f"unreadable record of the run (no valid {bad!r}); {start_over}")
    return old


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b
