"""The NLP parameters of every formulation: their names, their values in a problem, and changes to them.

The parameters are the fixed values of the paper's variables and the parameters of every
registered cost term and requirement (:mod:`evopt.model.costs`, :mod:`evopt.model.requirements`):
prices, limits, penalty weights and the requirements' tightenings ``delta_*`` (0 unless changed;
their multipliers are the shadow prices). A re-solve changes them without rebuilding the NLP.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from difflib import get_close_matches

import numpy as np

from ..errors import InputError
from ..inputs.case import Case
from ..inputs.overrides import apply_overrides
from ..inputs.schema import VARIABLE_LIMITS, VARIABLE_NAMES, ProblemSpec
from ..inputs.validation import field_bounds, field_info
from .costs import COST_TERMS
from .param import Param
from .requirements import REQUIREMENTS

PARAM_SECTIONS = ("costs", "requirements", "penalties")  # their keys that a cost term or requirement reads are parameters


def params() -> tuple[Param, ...]:
    """Every registered cost term's and requirement's parameters, in registration order."""
    return tuple(p for reg in (COST_TERMS, REQUIREMENTS) for item in reg.values() for p in item.params)


def param_names() -> tuple[str, ...]:
    """The NLP parameters: the fixed variables' values, then :func:`params`."""
    return VARIABLE_NAMES + tuple(p.name for p in params())


def param_values(problem: Case, changes: Mapping[str, float] | None = None, **aliases: float) -> dict[str, float]:
    """The parameter values a problem file gives, with ``changes`` (dotted problem keys or short
    names, :func:`parameter_changes`) and ``aliases`` (short names as keywords) applied."""
    s = problem.spec
    values: dict[str, float] = {}
    for name in VARIABLE_NAMES:
        v = getattr(s.variables, name)
        values[name] = float(v[0]) if isinstance(v, tuple) else float(v)
    every = params()
    keyed = {p.name for p in every if p.section is not None}
    for section in PARAM_SECTIONS:
        values.update({k: float(v or 0.0) for k, v in getattr(s, section).model_dump().items() if k in keyed})
    values.update({p.name: p.default for p in every if p.section is None})
    new = parameter_changes({**(changes or {}), **aliases})
    for p in every:
        if p.name in new and p.section == "requirements" and getattr(s.requirements, p.name) is None:
            raise InputError(problem.source, p.key, "the problem does not set this requirement: load it with the"
                             " key (load_problem(..., overrides) or Problem.with_overrides)")
    values.update(new)
    return values


# short names accepted beside the dotted problem keys: each parameter's own name, and the
# requirement tightenings (delta_*: the parameters whose multipliers are the shadow prices)
def parameter_changes(changes: Mapping[str, float] | None, source: str = "changes") -> dict[str, float]:
    """``{dotted problem key or short name: value}`` -> ``{NLP parameter: value}``.

    A dotted key (``requirements.range_min_km``, ``costs.battery_eur_per_kwh``,
    ``variables.payload_kg``) names a key of the problem file; a short name (``range_min_km``,
    ``delta_perf_kw``) a parameter itself. Unknown names, keys that change the model (they need
    a rebuilt problem: ``Problem.with_overrides``) and values that are not finite numbers raise
    InputError naming the key (and the nearest valid one)."""
    out: dict[str, float] = {}
    names = param_names()
    for key, value in (changes or {}).items():
        if not isinstance(key, str):
            raise InputError(source, repr(key), "keys are strings such as 'requirements.range_min_km'")
        if "." in key:
            apply_overrides({}, {key: 0.0}, source)  # an unknown key: InputError with the nearest name
            name = nlp_parameter(key)
            if name is None:
                raise InputError(source, key, "changes the model, not a parameter of the built NLP: load the problem"
                                              " with it (load_problem(..., overrides) or Problem.with_overrides)")
        elif key in names:
            name = key
        else:
            near = get_close_matches(key, names, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else " (use a dotted problem key, e.g. 'requirements.range_min_km')"
            raise InputError(source, key, f"unknown parameter{hint}")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
            raise InputError(source, key, f"must be a finite number, got {value!r}")
        lo, lo_open, hi = _range(name)
        if value < lo or (lo_open and value == lo) or value > hi:
            why = " (a negative price or weight would make the cost unbounded)" if value < 0 and lo == 0 else ""
            raise InputError(source, key, f"must be in {'(' if lo_open else '['}{lo:g}, {hi:g}], got {value!r}{why}")
        out[name] = float(value)
    return out


def _range(name: str) -> tuple[float, bool, float]:
    """(lower, lower excluded, upper) of a parameter, as the problem-file schema allows it."""
    if name in VARIABLE_NAMES:
        return 0.0, name != "payload_kg", VARIABLE_LIMITS[name]
    if name in {p.name for p in params() if p.section is None}:  # a tightening: either sign
        return -math.inf, False, math.inf
    for section in PARAM_SECTIONS:
        info = field_info(ProblemSpec, [section, name])
        if info is not None:
            b = field_bounds(info.metadata)
            return (0.0 if b.lo is None else b.lo), b.lo_open, (math.inf if b.hi is None else b.hi)
    raise KeyError(name)


def nlp_parameter(key: str) -> str | None:
    """The NLP parameter a problem key (``section.key``) sets, so that a re-solve with another
    value reuses the built NLP; None for a key that changes the model (a rebuild; so are the
    bounds of a dotted decision variable)."""
    section, _, name = key.partition(".")
    if (section == "variables" and name in VARIABLE_NAMES) or (
            section in PARAM_SECTIONS and name in param_names()):
        return name
    return None
