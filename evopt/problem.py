"""The sizing problem: a validated case of inputs with its exact evaluator above it.

``Problem`` is an :class:`~evopt.inputs.case.Case` (spec, cycle(s), source) that also knows the
exact objective of many designs at once (``Problem.objective(X)``), through one batch evaluator
built on first use and kept out of pickles.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .inputs.case import Case
from .inputs.schema import VARIABLE_NAMES
from .model.evaluator import Evaluator


@dataclass(frozen=True, eq=False)
class Problem(Case):
    """A validated sizing problem and its exact objective.

    A :class:`~evopt.inputs.case.Case` (``spec``: the validated problem file; ``cycle`` or
    ``cycles``; ``source``) with the batch evaluator of its exact J. Made by
    :func:`load_problem`; ``with_overrides`` gives a changed copy.

    Attributes
    ----------
    decision_names : tuple of str
        The decision variables, in the order of ``bounds`` and of an ``x0``.
    bounds : tuple of (float, float)
        Their lower and upper bounds.
    evaluator : Evaluator
        The exact batch evaluator, built on first use (``objective(X)`` calls it).

    Examples
    --------
    >>> problem = evopt.load_problem("renault_zoe")  # doctest: +SKIP
    >>> problem.objective([[52.0, 110.0, 114.0]])  # doctest: +SKIP
    array([...])
    """

    def objective(self, X) -> np.ndarray:
        """The exact J (eq. 23) of each row of an (n, k) array of decision values, k the number
        of decision variables (``decision_names``); fast and memory-bounded for any n."""
        return self.evaluator.objective(X)

    @cached_property
    def evaluator(self) -> Evaluator:
        """The exact batch evaluator of this problem, built once (about 0.08 s) and shared."""
        return Evaluator(self)

    def __repr__(self) -> str:
        variables = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in zip(self.decision_names, self.bounds))
        fixed = ", ".join(f"{n} = {self.span(n)[0]:g}" for n in VARIABLE_NAMES if n not in self.decision_names)
        cycles = " + ".join(self.cycle_names)
        scenarios = ", ".join(f"{s.name} ({s.weight:.3g})" for s in self.scenarios)
        return (f"Problem({self.spec.name!r}, {self.source})\n  cycle: {cycles}; decision: {variables or 'none'}"
                + (f"; fixed: {fixed}" if fixed else "") + (f"; scenarios: {scenarios}" if scenarios else ""))

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><td>{n}</td><td>{lo:g}</td><td>{hi:g}</td></tr>" for n, (lo, hi) in
                       ((n, self.span(n)) for n in self.variable_keys))
        return (f"<p><b>{self.spec.name}</b> ({self.source}), cycle {' + '.join(self.cycle_names)}</p>"
                f"<table><tr><th>variable</th><th>lower</th><th>upper</th></tr>{rows}</table>")

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("evaluator", None)  # rebuilt where needed: pickles to sweep workers stay small
        return state


def load_problem(path: str | Path, overrides: list[str] | dict | None = None) -> Problem:
    """Load and validate a problem file.

    Parameters
    ----------
    path : str or Path
        A problem file (TOML) or the name of a shipped problem (``evopt problems`` lists them).
    overrides : list of str or dict, optional
        Changes of problem keys: ``["section.key=value", ...]`` (as ``--set``) or
        ``{"vehicle.drag_coefficient": 0.27}``; a short name stands for the one key of that name.

    Returns
    -------
    Problem

    Raises
    ------
    InputError
        A missing or malformed file, an unknown key (with the nearest valid one), or a value
        out of its range: one line naming the file, line and key.

    Examples
    --------
    >>> problem = evopt.load_problem("renault_zoe", {"vehicle.drag_coefficient": 0.27})  # doctest: +SKIP
    >>> problem.decision_names  # doctest: +SKIP
    ('battery_capacity_kwh', 'peak_power_kw', 'payload_kg')
    """
    return Problem.from_file(path, overrides)
