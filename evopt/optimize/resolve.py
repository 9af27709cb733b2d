"""Re-solving a problem at nearby parameters: the one warm-then-cold rule of every sweep and study.

A point with a previous optimum ``x0`` is solved warm: IPOPT alone, one start, at the final
smoothing width of the configuration (:func:`warm_config`). If that does not succeed, and did not
prove the requirements infeasible (then a cold solve would only find the same), the point is
solved cold with the full strategy. The start is reported as ``cold``, ``warm`` or
``cold-after-warm``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..inputs.solvers import SolverConfig
from .result import SizingResult
from .sizer import Sizer
from .stages import STRATEGY_STAGES, ipopt

WARM_NAME = "ipopt_warm"


def warm_config(config: SolverConfig) -> SolverConfig | None:
    """IPOPT alone from a given start at ``config``'s final smoothing width; None for strategies
    without an IPOPT stage (their points are all solved cold)."""
    if ipopt not in STRATEGY_STAGES[config.strategy]:
        return None
    one = config.ipopt.model_copy(update={"starts": 1, "widths_w": config.ipopt.widths_w[-1:]})
    return config.model_copy(update={"strategy": next(s for s, stages in STRATEGY_STAGES.items() if stages == (ipopt,)),
                                     "ipopt": one, "name": WARM_NAME})


def resolve(cold: Sizer, warm: Sizer | None, formulation: str, x0: np.ndarray | None,
            changes: Mapping[str, float]) -> tuple[SizingResult, str]:
    """The optimum at ``changes`` and how it was started (module docstring)."""
    if x0 is None or warm is None:
        return cold.solve(formulation, **changes), "cold"
    r = warm.solve(formulation, x0=np.asarray(x0, dtype=float), **changes)
    if r.success or r.status == "infeasible":
        return r, "warm"
    return cold.solve(formulation, **changes), "cold-after-warm"
