"""The one result type every solver strategy returns (frozen; the same fields for every solver)."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Requirement:
    """A requirement at the result's x: ``value >= limit`` is met; margin = value - limit."""

    value: float
    limit: float
    unit: str
    margin: float
    active: bool
    multiplier: float | None  # EUR per unit of the requirement (constrained formulations), else None


@dataclass(frozen=True)
class Stage:
    name: str
    x: dict[str, float]
    objective_eur: float  # the exact objective of this stage's formulation at its x
    evaluations: int
    iterations: int
    status: str
    success: bool
    wall_s: float


@dataclass(frozen=True)
class SizingResult:
    x: dict[str, float]
    objective_eur: float  # J of the exact, unsmoothed model at x (eq. 23, penalties included)
    capex_eur: float
    opex_eur: float
    penalty_eur: float
    penalties: dict[str, float]
    metrics: dict[str, float]
    constraints: dict[str, Requirement]
    formulation: str
    solver: str
    success: bool
    status: str
    message: str
    stages: tuple[Stage, ...]
    evaluations: int
    iterations: int
    wall_s: float

    @property
    def cost_eur(self) -> float:
        """CAPEX + OPEX: what the constrained formulations minimise."""
        return self.capex_eur + self.opex_eur

    def to_dict(self) -> dict:
        return asdict(self)
