"""The problem-file schema: every section and key, typed, with its allowed range.

Numbers are strict: an integer is accepted where a float is expected, but a boolean or a
string (even ``"1577"``) is not, because TOML keeps those types apart and a quoted number in a
problem file is almost always a mistake. NaN and infinities are rejected everywhere.
"""

from __future__ import annotations

import math
from difflib import get_close_matches
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .cycles import shipped_cycles
from .validation import KeyedError, describe, show

# strict: an int is accepted for a float, a bool or a numeric string is not
Positive = Annotated[float, Field(gt=0, strict=True, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, strict=True, allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, le=1, strict=True, allow_inf_nan=False)]
Unit = Annotated[float, Field(ge=0, le=1, strict=True, allow_inf_nan=False)]
Text = Annotated[str, Field(min_length=1, strict=True)]



class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Vehicle(_Section):
    curb_mass_kg: Positive
    battery_mass_kg: Positive
    battery_capacity_kwh: Positive
    frontal_area_m2: Positive
    drag_coefficient: Positive
    rolling_resistance: Positive
    wheel_radius_m: Positive
    air_density_kg_m3: Positive

    @model_validator(mode="after")
    def _pack_lighter_than_car(self):
        if self.battery_mass_kg >= self.curb_mass_kg:
            raise KeyedError(
                "vehicle.battery_mass_kg",
                f"must be below vehicle.curb_mass_kg ({self.curb_mass_kg:g}), got {self.battery_mass_kg:g}",
                ("vehicle.curb_mass_kg",
                 f"must be above vehicle.battery_mass_kg ({self.battery_mass_kg:g}), got {self.curb_mass_kg:g}"),
            )
        return self


class Powertrain(_Section):
    friction_loss_w: NonNegative
    copper_loss_w_per_nm2: NonNegative
    iron_loss_w_s2_per_rad2: NonNegative
    inverter_efficiency: Fraction
    aux_power_w: NonNegative


class Battery(_Section):
    nominal_voltage_v: Positive
    usable_fraction: Fraction
    soc_initial: Unit


class Regen(_Section):
    enabled: bool = False
    efficiency: Fraction = 0.7
    max_charge_power_kw: Positive = 50.0


class MixEntry(_Section):
    """One cycle of a ``[cycle] mix``: a shipped ``name`` or a CSV ``file``, and its ``weight``."""

    name: Text | None = None
    file: Text | None = None
    weight: Positive  # a share of the distance driven (normalised over the mix)

    @model_validator(mode="after")
    def _exactly_one(self):
        if self.name is not None and self.file is not None:
            raise ValueError("gives both 'name' and 'file': keep one, name (a shipped cycle) or file (a CSV path)")
        if self.name is None and self.file is None:
            raise ValueError("needs 'name' (a shipped cycle) or 'file' (a CSV path), and 'weight'")
        return self

    @property
    def label(self) -> str:
        """The cycle's name in results: the shipped name, or the file's stem (as its Cycle.name)."""
        return self.name if self.name is not None else Path(self.file).stem


class CycleRef(_Section):
    """One cycle (``name`` or ``file``), or several with weights (``mix``, and ``range_on``).

    A mix is an array of tables ``{name = "udds", weight = 0.25}`` (or ``file = ...``); the
    weights are shares of the distance driven and are normalised to sum to 1. ``range_on`` is
    ``"all"`` (the default: the range requirement holds on every cycle of the mix) or the name
    of one cycle of the mix. Entries are numbered from 0 in messages: ``cycle.mix[1].weight``.
    """

    name: Text | None = None
    file: Text | None = None
    mix: tuple[MixEntry, ...] | None = None
    range_on: Text | None = None

    @field_validator("mix", mode="before")
    @classmethod
    def _mix_array(cls, value: Any):
        if value is None:
            return value
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"must be an array of tables like {{name = \"udds\", weight = 0.5}}, got {describe(value)}")
        for i, entry in enumerate(value):
            if not isinstance(entry, dict):
                raise KeyedError(f"cycle.mix[{i}]", f"must be a table like {{name = \"udds\", weight = 0.5}}, got {describe(entry)}")
        return tuple(value)

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [k for k in ("name", "file", "mix") if getattr(self, k) is not None]
        if len(given) > 1:
            if given[:2] == ["name", "file"]:
                problem = "gives both 'name' and 'file': keep one, name (a shipped cycle) or file (a CSV path)"
            else:
                problem = f"gives both '{given[0]}' and 'mix': keep one, {given[0]} (one cycle) or mix (several, with weights)"
            raise KeyedError("cycle", problem)
        if not given:
            raise KeyedError(
                "cycle", f"needs 'name' (a shipped cycle: {', '.join(shipped_cycles())}) or 'file' (a CSV path)"
                " or 'mix' (several cycles with weights)"
            )
        if self.mix is None:
            if self.range_on is not None:
                raise KeyedError("cycle.range_on", "applies to a cycle.mix only (one cycle carries the range requirement itself)")
            return self
        if not self.mix:
            raise KeyedError("cycle.mix", "must name at least one cycle, e.g. mix = [{name = \"wltc_class3b\", weight = 1.0}]")
        labels = [e.label for e in self.mix]
        for i, label in enumerate(labels):
            if label in labels[:i]:
                raise KeyedError(f"cycle.mix[{i}]", f"cycle '{label}' is already in the mix (each cycle once; weights add up)")
        if self.range_on is not None and self.range_on != "all" and self.range_on not in labels:
            near = get_close_matches(self.range_on, labels + ["all"], n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise KeyedError(
                "cycle.range_on",
                f"must be 'all' or a cycle of the mix ({', '.join(labels)}), got '{self.range_on}'{hint}",
            )
        return self

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(e.label for e in self.mix) if self.mix is not None else ()


class Costs(_Section):
    battery_eur_per_kwh: NonNegative
    motor_eur_per_kw: NonNegative
    electricity_eur_per_kwh: NonNegative
    distance_km: NonNegative


class Requirements(_Section):
    range_min_km: NonNegative
    perf_grade: NonNegative
    perf_speed_kmh: NonNegative
    c_rate_max_per_h: Positive
    soc_min: Unit


class Penalties(_Section):
    range_eur_per_km2: NonNegative
    power_eur_per_kw: NonNegative
    perf_eur_per_kw: NonNegative
    c_rate_eur_per_kw: NonNegative
    soc_eur: NonNegative


Bound = float | tuple[float, float]


class Variables(_Section):
    """A number fixes a variable; ``[lower, upper]`` makes it a decision variable."""

    battery_capacity_kwh: Bound
    peak_power_kw: Bound
    payload_kg: Bound

    @field_validator("*", mode="before")
    @classmethod
    def _check(cls, value: Any, info):
        # checked by hand, before pydantic's union of float and tuple, for one clear message
        can_be_zero = info.field_name == "payload_kg"
        if isinstance(value, (list, tuple)):
            if len(value) != 2:
                raise ValueError(f"a bound is [lower, upper]: expected 2 values, got {len(value)}")
            values = list(value)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            values = [value]
        else:
            raise ValueError(f"must be a number (fixed) or [lower, upper] (a decision variable), got {describe(value)}")
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"bounds must be numbers, got {describe(v)}")
            if not math.isfinite(v):
                raise ValueError(f"must be finite, got {show(v)}")
            if can_be_zero and v < 0:
                raise ValueError(f"must be non-negative (>= 0), got {show(v)}")
            if not can_be_zero and v <= 0:
                raise ValueError(f"must be positive (> 0), got {show(v)}")
        if len(values) == 2:
            if values[0] >= values[1]:
                raise ValueError(f"lower bound {show(values[0])} is not below upper bound {show(values[1])}")
            return (float(values[0]), float(values[1]))
        return float(values[0])


class ProblemSpec(_Section):
    name: Text
    vehicle: Vehicle
    powertrain: Powertrain
    battery: Battery
    regen: Regen = Regen()
    cycle: CycleRef
    costs: Costs
    requirements: Requirements
    penalties: Penalties
    variables: Variables

    @model_validator(mode="after")
    def _reachable_soc(self):
        if self.requirements.soc_min >= self.battery.soc_initial:
            raise KeyedError(
                "requirements.soc_min",
                f"must be below battery.soc_initial ({self.battery.soc_initial:g}), where the cycle starts;"
                f" got {self.requirements.soc_min:g}",
                ("battery.soc_initial",
                 f"must be above requirements.soc_min ({self.requirements.soc_min:g}), or the SoC requirement"
                 f" can never be met; got {self.battery.soc_initial:g}"),
            )
        return self


VARIABLE_NAMES = ("battery_capacity_kwh", "peak_power_kw", "payload_kg")
