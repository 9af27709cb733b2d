"""The value of every parameter at an optimum: dJ*/dp for every numeric key of the problem.

By the envelope theorem dJ*/dp = ∂L/∂p at (x*, λ*): IPOPT's parametric sensitivities
(``lam_p``, which CasADi's nlpsol returns as -∂L/∂p) of a *sensitivity build* of the
formulation's NLP, in which every numeric key is an NLP parameter: prices, limits and weights
(:func:`~evopt.model.parameters.param_names`), the fixed paper variables, and every vehicle,
powertrain, battery, transmission and requirement value the model reads (as symbols through
:meth:`~evopt.model.vehicle.Vehicle.value`). The build is solved once more from the optimum x*
(a few iterations) and its multipliers give the derivatives, in EUR per unit of each key.

A scenario's limits are keys ``scenarios.NAME.requirements.KEY``. A mix's cycle weights are keys ``cycle.mix[i].weight`` (the shares are normalised, so a change
of one weight moves all shares). Keys left out: the decision variables' own keys (they are
optimised), optional keys the file leaves out, text and tables (the motor map, the cycles). A ``[variable_costs]`` rate enters J
linearly: its derivative is x* - the file's value. The slack formulation, the penalty J
reformulated exactly, uses the penalty formulation's build (the same J up to its smoothing).
"""

from __future__ import annotations

import numpy as np

from ..inputs.schema import PARAMETER_SECTIONS, VARIABLE_NAMES, key_value, numeric_keys
from ..model.mix import weight_key
from ..model.parameters import PARAM_SECTIONS, param_names
from ..model.requirements import scenario_params
from .nlp import NLP


def parameter_keys(problem) -> dict[str, str]:
    """Every numeric key of the problem that is a parameter at an optimum -> the NLP parameter
    of a sensitivity build that carries it (a parameter's name, or the dotted key itself)."""
    out, names = {}, param_names()
    for key in numeric_keys(PARAMETER_SECTIONS):
        section, _, name = key.partition(".")
        if key in problem.decision_names or key_value(problem.spec, key) is None:
            continue
        in_prm = section in PARAM_SECTIONS and name in names
        out[key] = name if in_prm else key
    for name in VARIABLE_NAMES:
        if name not in problem.decision_names:
            out[f"variables.{name}"] = name
    if problem.is_mix:
        out.update({weight_key(i): weight_key(i) for i in range(len(problem.cycles))})
    out.update({key: key for key in scenario_params(problem)})  # a scenario's own limits (NLP parameters)
    return out



def model_parameters(problem) -> tuple[str, ...]:
    """The dotted keys a sensitivity build adds as NLP parameters (read by the model)."""
    return tuple(p for p in parameter_keys(problem).values() if "." in p and not p.startswith("scenarios."))


def sensitivities(problem, nlp: NLP, x: dict, prm: dict, widths_w) -> dict[str, float]:
    """dJ*/dp [EUR per unit of each key] at the optimum ``x`` (every variable by key), from the
    sensitivity build ``nlp`` (``Sizer.sensitivity_nlp``) solved once more from ``x`` at ``widths_w``."""
    x_dec = np.array([x[n] for n in problem.decision_names], dtype=float)
    out = nlp.solve(x_dec, prm, widths_w)
    result = {key: -float(out.lam_p[name]) for key, name in parameter_keys(problem).items()}
    for key in problem.spec.variable_costs.rates:
        result[f"variable_costs.{key}"] = float(x[key] - problem.reference(key))
    return result


def elasticities(sens: dict[str, float], problem, objective_eur: float) -> dict[str, float]:
    """|dJ/dp p / J| of each key (the relative change of J* per relative change of p)."""
    return {key: abs(d * problem.number(key) / objective_eur) for key, d in sens.items()}
