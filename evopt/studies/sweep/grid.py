"""The sweep's points: ``--vary`` specs, the axes (an NLP parameter or a rebuilt problem), the
Cartesian grid, the base problem and the warm-start chains."""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import get_args

import numpy as np

from ...errors import InputError
from ...inputs.overrides import apply_overrides, dotted_key, join_key, lists, split_key
from ...inputs.scenarios import Scenario
from ...inputs.schema import VARIABLE_NAMES, ProblemSpec
from ...inputs.validation import field_info, validate
from ...model.parameters import PARAM_SECTIONS, nlp_parameter, param_names
from ...problem import Problem

DEFAULT_CHAIN = 10  # points per warm-start chain (the first of each is solved cold)
MAX_POINTS = 1_000_000  # points of one sweep (the rows are kept in memory)
SPEC_EXAMPLE = "e.g. variables.payload_kg=0:600:7"


_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")  # plain decimal: no '1_0', 'inf', 'nan', '0x10'


def parse_vary(spec: str, source: str = "--vary") -> tuple[str, np.ndarray]:
    """``'KEY=START:STOP:COUNT'`` -> (KEY, numpy.linspace(START, STOP, COUNT)); the key's syntax
    only (:func:`run_sweep` checks it against the problem). Numbers are plain decimals: ``1_0``
    is refused, not read as 10."""
    if "=" not in spec:
        raise InputError(source, spec, f"expected KEY=START:STOP:COUNT, {SPEC_EXAMPLE}")
    key, rng = (s.strip() for s in spec.split("=", 1))
    if not key:
        raise InputError(source, spec, f"empty key: expected KEY=START:STOP:COUNT, {SPEC_EXAMPLE}")
    key = dotted_key(key, source)
    parts = [p.strip() for p in rng.split(":")]
    if len(parts) != 3:
        raise InputError(source, key, f"expected START:STOP:COUNT after '=', got {rng!r} ({SPEC_EXAMPLE})")
    ends = []
    for what, text in zip(("START", "STOP"), parts[:2]):
        if text.strip("+-").lower() in ("nan", "inf", "infinity"):
            raise InputError(source, key, f"{what} must be finite, got {text!r}")
        if not _NUMBER.fullmatch(text):
            raise InputError(source, key, f"{what} must be a number (a plain decimal), got {text!r}")
        value = float(text)
        if not math.isfinite(value):  # 1e999
            raise InputError(source, key, f"{what} must be finite, got {text!r}")
        ends.append(value)
    if not parts[2].isascii() or not parts[2].isdigit() or int(parts[2]) < 1:
        raise InputError(source, key, f"COUNT must be a positive integer (digits only), got {parts[2]!r}")
    count = int(parts[2])
    if count > MAX_POINTS:
        raise InputError(source, key, f"COUNT is {count:,}: a sweep has at most {MAX_POINTS:,} points")
    return key, np.linspace(ends[0], ends[1], count)


@dataclass(frozen=True)
class Axis:
    key: str  # section.key
    values: tuple[float, ...]
    param: str | None  # the NLP parameter it sets, or None: the point needs its own problem


def axis(problem: Problem, key: str, values, source: str) -> Axis:
    """A varied key (a dotted key, spaces around the dot allowed, a quoted dotted key in
    [variables] or [variable_costs]; or a short name) in its canonical spelling (the CSV
    column), with its values checked."""
    parts = split_key(key) if isinstance(key, str) else []
    if not parts or not all(parts):
        raise InputError(source, str(key), "expected section.key, " + SPEC_EXAMPLE)
    key = dotted_key(join_key(parts), source)  # a short name: its dotted key
    if split_key(key)[0] == "scenarios":
        return _scenario_axis(problem, key, values, source)
    apply_overrides({}, {key: 0.0}, source)  # unknown section or key: InputError with the nearest name
    parts = split_key(key)  # variable_costs."transmission.gear_ratio": two parts
    if len(parts) != 2:
        raise InputError(source, key, "expected section.key, " + SPEC_EXAMPLE)
    section, name = parts
    numeric = _is_number(field_info(ProblemSpec, parts)) or section == "variable_costs" or (
        section == "variables" and name in VARIABLE_NAMES)
    if not numeric:  # by the schema (a number the file leaves out is numeric too)
        holder = getattr(problem.spec, section)
        if holder is None:
            raise InputError(source, key, f"the problem has no [{section}] section: add it to the problem file to vary its keys")
        current = getattr(holder, name, None)
        raise InputError(source, key, f"is not a numeric key (it holds {current!r}); vary a number, {SPEC_EXAMPLE}")
    is_param = section == "variables" or (section in PARAM_SECTIONS and name in param_names())
    return Axis(key, _values(key, values, source), name if is_param else None)


def _scenario_axis(problem: Problem, key: str, values, source: str) -> Axis:
    """A scenario's key (``scenarios.winter.ambient.temperature_c``): a scenario's limit is an NLP
    parameter (``nlp_parameter``), any other key rebuilds the problem at each point."""
    apply_overrides(lists(problem.spec.model_dump(mode="python")), {key: 0.0}, source)  # unknown scenario or key
    parts = split_key(key)
    info = field_info(Scenario, parts[2:]) if len(parts) == 3 else field_info(ProblemSpec, parts[2:])
    if not _is_number(info):
        raise InputError(source, key, f"is not a numeric key; vary a number, {SPEC_EXAMPLE}")
    return Axis(key, _values(key, values, source), nlp_parameter(key, problem))


def _values(key: str, values, source: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in np.asarray(values, dtype=float).ravel())
    except (TypeError, ValueError):
        raise InputError(source, key, f"values must be numbers, got {values!r}") from None
    if not vals:
        raise InputError(source, key, "needs at least one value")
    if not all(math.isfinite(v) for v in vals):
        raise InputError(source, key, "values must be finite")
    return vals


def _is_number(info) -> bool:
    """A schema field that holds a number (also an optional one)."""
    def number(annotation) -> bool:
        return annotation is float or any(number(a) for a in get_args(annotation) if a is not type(None))
    return info is not None and number(info.annotation)


def _check_size(vary) -> None:
    total = math.prod(len(v) for v in vary.values())
    if total > MAX_POINTS:
        raise InputError("--vary", None, f"the grid has {total:,} points: a sweep has at most {MAX_POINTS:,}")


def grid_points(vary: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    """Every combination of the varied values, the last key varying fastest."""
    _check_size(vary)
    keys = list(vary)
    return [dict(zip(keys, map(float, combo))) for combo in itertools.product(*(vary[k] for k in keys))]

# -- warm-start chains ------------------------------------------------------------------------
def warm_start(history: tuple, value: float) -> tuple[float, ...] | None:
    """The warm start of a chain's next point (at ``value`` of the last key) from ``history``,
    the (last key's value, optimum) of the chain's last <= 2 points: the previous optimum,
    moved along the secant through the two before it (None: solve cold)."""
    if not history:
        return None
    v1, x1 = history[-1]
    if len(history) < 2 or history[0][0] == v1:
        return tuple(x1)
    v0, x0 = history[0]
    t = (value - v1) / (v1 - v0)
    return tuple(float(b + t * (b - a)) for a, b in zip(x0, x1))


def advanced(history: tuple, value: float, success: bool, x: tuple[float, ...]) -> tuple:
    """The history after a point: a failed point starts the chain's next point cold."""
    return (*history[-1:], (value, tuple(x))) if success else ()


@dataclass
class Chain:
    points: list[int]
    formulation: str
    pos: int = 0  # the next point not yet handed out
    history: tuple = ()  # (last key's value, optimum) of the last <= 2 points handed back


def base_problem(problem: Problem, axes: list[Axis], points: list[dict], source: str = "--vary", tick=None) -> Problem:
    """Validate every point (``tick()`` after each: a progress bar); fix the varied variables (at
    their first values) so they are parameters."""
    data = lists(problem.spec.model_dump(mode="python"))
    keys = [a.key for a in axes]
    for values in points:
        validate(ProblemSpec, apply_overrides(data, values, source), source, prefer=keys)
        if tick is not None:
            tick()
    fixed = {a.key: a.values[0] for a in axes if a.key.startswith("variables.")}
    if fixed and len(set(problem.decision_names) - {k.split(".", 1)[1] for k in fixed}) == 0:
        raise InputError(source, None, "varies every decision variable; keep at least one of "
                         f"{', '.join(VARIABLE_NAMES)} as [lower, upper] bounds to optimise")
    return problem.with_overrides(fixed, source) if fixed else problem


def chains(axes: list[Axis], n_points: int, formulations: list[str], chain: int) -> list[Chain]:
    """Runs of at most ``chain`` consecutive points along the last key, per formulation."""
    line = len(axes[-1].values)
    starts = [i for i in range(n_points) if (i % line) % chain == 0]
    runs = [list(range(s, min(s + chain, (s // line + 1) * line))) for s in starts]
    return [Chain(run, f) for run in runs for f in formulations]

