"""FASTSim 3.1.0's interpolators as plain numbers, in every form its reader accepts.

- Arrays: a plain (nested) list, as ``to_file`` writes them, or ndarray's ``{v: 1, dim: [...],
  data: [...]}`` (row-major), as the shipped resources hold them.
- 0-D: a number, or ``{Constant: x}``.
- 1-D: ``{data: {grid: [xs], values: ys}, strategy, extrapolate}`` with the strategies of its
  ninterp 0.11 reader: ``Linear``, ``Nearest``, ``LeftNearest`` = ``{Step: Lower}``,
  ``RightNearest`` = ``{Step: Upper}`` (a direction may also be a one-element list).
- 2-D: the same with two grids and a table of values, ``Linear`` (bilinear) only here.

Every malformed field is one :class:`~evopt.errors.InputError` naming its dotted key.
"""

from __future__ import annotations

import math

from ..errors import InputError
from .validation import describe, show

STRATEGIES_1D = {"Linear": "linear", "Nearest": "nearest", "LeftNearest": "left_nearest", "RightNearest": "right_nearest"}
STEP_DIRECTIONS = {"Lower": "left_nearest", "Upper": "right_nearest"}
MAX_POINTS = 10_000  # per axis: FASTSim's tables hold a few dozen
STRATEGY_NAMES = "Linear, Nearest, LeftNearest, RightNearest, {Step: Lower} or {Step: Upper}"


def number(value, key: str, source: str) -> float:
    """A finite number (an integer is one; a boolean or a string is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, key, f"must be a number, got {describe(value)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise InputError(source, key, f"must be a finite number, got {describe(value)}")
    return out


def _numbers(values, key: str, source: str) -> list[float]:
    if not isinstance(values, list) or not values:
        raise InputError(source, key, f"must be a non-empty list of numbers, got {describe(values)}")
    if len(values) > MAX_POINTS:
        raise InputError(source, key, f"holds {len(values):,} numbers: at most {MAX_POINTS:,} are read")
    return [number(v, f"{key}[{i}]", source) for i, v in enumerate(values)]


def array(value, key: str, source: str, ndim: int) -> list:
    """A 1-D list or a 2-D list of rows of floats, from either array form."""
    if isinstance(value, dict) and "data" in value:
        unknown = set(value) - {"v", "dim", "data"}
        if unknown:
            raise InputError(source, f"{key}.{sorted(unknown)[0]}", "unknown array field (expected v, dim and data)")
        dim = value.get("dim")
        if not isinstance(dim, list) or len(dim) != ndim or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in dim):
            raise InputError(source, f"{key}.dim", f"must be a list of {ndim} positive integers, got {describe(dim)}")
        flat = _numbers(value["data"], f"{key}.data", source)
        if len(flat) != math.prod(dim):
            raise InputError(source, f"{key}.data", f"holds {len(flat)} numbers for dim {dim}")
        return flat if ndim == 1 else [flat[i * dim[1]:(i + 1) * dim[1]] for i in range(dim[0])]
    if ndim == 1:
        return _numbers(value, key, source)
    if not isinstance(value, list) or not value:
        raise InputError(source, key, f"must be a list of rows of numbers, got {describe(value)}")
    rows = [_numbers(row, f"{key}[{i}]", source) for i, row in enumerate(value[:MAX_POINTS + 1])]
    if len({len(r) for r in rows}) != 1:
        raise InputError(source, key, f"rows of different lengths {[len(r) for r in rows]}")
    return rows


def constant(value, key: str, source: str) -> float:
    """A 0-D interpolator: a number or ``{Constant: x}``."""
    if isinstance(value, dict) and set(value) == {"Constant"}:
        return number(value["Constant"], f"{key}.Constant", source)
    if isinstance(value, dict):
        raise InputError(source, key, f"must be a constant efficiency (a number or {{Constant: x}}), got the table {sorted(map(str, value))[:4]}")
    return number(value, key, source)


def strategy_1d(value, key: str, source: str) -> str:
    """evopt's interpolation name for a FASTSim 1-D strategy (or a one-line refusal naming it)."""
    if isinstance(value, str) and value in STRATEGIES_1D:
        return STRATEGIES_1D[value]
    if isinstance(value, dict) and set(value) == {"Step"}:
        direction = value["Step"]
        if isinstance(direction, list) and len(direction) == 1:
            direction = direction[0]
        if isinstance(direction, str) and direction in STEP_DIRECTIONS:
            return STEP_DIRECTIONS[direction]
    raise InputError(source, key, f"strategy {show(value)} is not a 1-D strategy FASTSim 3.1.0 reads ({STRATEGY_NAMES})")


def _grids(node, key: str, source: str, ndim: int) -> tuple[list, object]:
    if not isinstance(node, dict):
        raise InputError(source, key, f"must be an interpolator (data, strategy, extrapolate), got {describe(node)}")
    data = node.get("data")
    if not isinstance(data, dict) or "grid" not in data or "values" not in data:
        raise InputError(source, f"{key}.data", "must hold grid and values")
    grid = data["grid"]
    if not isinstance(grid, list) or len(grid) != ndim:
        raise InputError(source, f"{key}.data.grid", f"must be a list of {ndim} axis(es), got {describe(grid)}")
    axes = [array(g, f"{key}.data.grid[{i}]", source, 1) for i, g in enumerate(grid)]
    for i, xs in enumerate(axes):
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise InputError(source, f"{key}.data.grid[{i}]", f"must increase, got {xs[:8]}")
    return axes, array(data["values"], f"{key}.data.values", source, ndim)


def interp_1d(node, key: str, source: str) -> tuple[list[float], list[float], str]:
    """(grid, values, evopt interpolation) of a 1-D interpolator."""
    (xs,), ys = _grids(node, key, source, 1)
    if len(ys) != len(xs) or len(xs) < 2:
        raise InputError(source, f"{key}.data.values", f"needs one value per grid point (at least 2), got {len(ys)} for {len(xs)}")
    return xs, ys, strategy_1d(node.get("strategy"), f"{key}.strategy", source)


def interp_2d(node, key: str, source: str) -> tuple[list[float], list[float], list[list[float]]]:
    """(grid 0, grid 1, values[i][j]) of a bilinear 2-D interpolator."""
    (xs, ts), table = _grids(node, key, source, 2)
    if len(table) != len(xs) or len(table[0]) != len(ts):
        raise InputError(source, f"{key}.data.values", f"must be {len(xs)} x {len(ts)} (the grids), got {len(table)} x {len(table[0])}")
    if node.get("strategy") != "Linear":
        raise InputError(source, f"{key}.strategy", f"only Linear (bilinear) 2-D tables map to evopt, got {show(node.get('strategy'))}")
    return xs, ts, table
