"""Problem files: TOML -> validated, typed, immutable objects (design.md section 2)."""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from difflib import get_close_matches
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .cycles import Cycle, load_cycle_file, load_shipped
from .errors import InputError

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]
Unit = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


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
            raise ValueError("battery_mass_kg must be below curb_mass_kg")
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


class CycleRef(_Section):
    name: str | None = None
    file: str | None = None

    @model_validator(mode="after")
    def _exactly_one(self):
        if (self.name is None) == (self.file is None):
            raise ValueError("give exactly one of 'name' (a shipped cycle) or 'file' (a CSV path)")
        return self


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
    battery_capacity_kwh: Bound
    peak_power_kw: Bound
    payload_kg: Bound

    @field_validator("*", mode="before")
    @classmethod
    def _shape(cls, value: Any):
        if isinstance(value, list):
            if len(value) != 2:
                raise ValueError(f"a bound is [lower, upper], got {len(value)} values")
            return tuple(value)
        return value

    @field_validator("*")
    @classmethod
    def _check(cls, value: Bound, info):
        values = value if isinstance(value, tuple) else (value,)
        for v in values:
            if not math.isfinite(v):
                raise ValueError("must be finite")
            if info.field_name == "payload_kg" and v < 0:
                raise ValueError(f"must be non-negative, got {v}")
            if info.field_name != "payload_kg" and v <= 0:
                raise ValueError(f"must be positive, got {v}")
        if isinstance(value, tuple) and value[0] >= value[1]:
            raise ValueError(f"lower bound {value[0]} is not below upper bound {value[1]}")
        return value


class ProblemSpec(_Section):
    name: str
    vehicle: Vehicle
    powertrain: Powertrain
    battery: Battery
    regen: Regen = Regen()
    cycle: CycleRef
    costs: Costs
    requirements: Requirements
    penalties: Penalties
    variables: Variables


VARIABLE_NAMES = ("battery_capacity_kwh", "peak_power_kw", "payload_kg")


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated sizing problem: the spec, its loaded cycle and where it came from."""

    spec: ProblemSpec
    cycle: Cycle
    source: str = "<dict>"

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", base_dir: Path | None = None) -> "Problem":
        spec = _validate(ProblemSpec, data, source)
        cycle = _load_cycle(spec.cycle, source, base_dir or Path.cwd())
        return cls(spec, cycle, source)

    @classmethod
    def from_file(cls, path: str | Path, overrides: list[str] | dict | None = None) -> "Problem":
        path = Path(path)
        data = read_toml(path)
        data = apply_overrides(data, overrides, str(path))
        return cls.from_dict(data, str(path), path.resolve().parent)

    @property
    def decision_names(self) -> tuple[str, ...]:
        """The variables given as [lower, upper] bounds, in the order of x (eq. 20)."""
        return tuple(n for n in VARIABLE_NAMES if isinstance(getattr(self.spec.variables, n), tuple))

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [getattr(self.spec.variables, n) for n in self.decision_names]

    def full_x(self, x_dec) -> dict[str, float]:
        """Decision vector -> all three variables by name (fixed ones filled in)."""
        x_dec = list(x_dec)
        if len(x_dec) != len(self.decision_names):
            raise ValueError(f"expected {len(self.decision_names)} decision values, got {len(x_dec)}")
        out, it = {}, iter(x_dec)
        for n in VARIABLE_NAMES:
            v = getattr(self.spec.variables, n)
            out[n] = float(next(it)) if isinstance(v, tuple) else float(v)
        return out

    def with_overrides(self, overrides: list[str] | dict) -> "Problem":
        data = apply_overrides(self.spec.model_dump(mode="python"), overrides, self.source)
        if self.spec.cycle.file is not None and Path(self.source).is_file():
            base = Path(self.source).resolve().parent
        else:
            base = Path.cwd()
        return Problem.from_dict(_lists(data), self.source, base)


def load_problem(path: str | Path, overrides: list[str] | dict | None = None) -> Problem:
    """Load and validate a problem file; ``overrides`` are ``section.key=value`` strings or a dict."""
    return Problem.from_file(path, overrides)


def read_toml(path: Path) -> dict:
    if not path.is_file():
        raise InputError(str(path), None, "file not found")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise InputError(str(path), None, f"TOML syntax error: {err}") from None
    except UnicodeDecodeError:
        raise InputError(str(path), None, "not a UTF-8 text file") from None


def parse_override(text: str, source: str = "--set") -> tuple[list[str], Any]:
    """'section.key=value' -> (['section', 'key'], value); the value is read as TOML, else a string."""
    if "=" not in text:
        raise InputError(source, text, "expected section.key=value")
    key, raw = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(p.strip() for p in parts) or not raw.strip():
        raise InputError(source, text, "expected section.key=value")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return [p.strip() for p in parts], value


def apply_overrides(data: dict, overrides: list[str] | dict | None, source: str) -> dict:
    if not overrides:
        return data
    data = copy.deepcopy(data)
    items = overrides.items() if isinstance(overrides, dict) else (parse_override(o) for o in overrides)
    for key, value in items:
        parts = key.split(".") if isinstance(key, str) else key
        node = data
        for depth, part in enumerate(parts[:-1]):
            if part not in node or not isinstance(node[part], dict):
                raise InputError("--set", ".".join(parts), _unknown(part, node, "section"))
            node = node[part]
        if parts[-1] not in node and parts[-1] not in _known_keys(parts[:-1]):
            raise InputError("--set", ".".join(parts), _unknown(parts[-1], node, "key"))
        node[parts[-1]] = value
    return data


def _known_keys(section_path: list[str]) -> set[str]:
    model: Any = ProblemSpec
    for part in section_path:
        model = model.model_fields[part].annotation
    return set(getattr(model, "model_fields", {}))


def _unknown(name: str, node: dict, what: str) -> str:
    near = get_close_matches(name, [k for k in node], n=1)
    return f"unknown {what} '{name}'" + (f" (did you mean '{near[0]}'?)" if near else "")


def _lists(data: Any) -> Any:
    """model_dump gives tuples for bounds; TOML data has lists."""
    if isinstance(data, dict):
        return {k: _lists(v) for k, v in data.items() if v is not None}
    return list(data) if isinstance(data, tuple) else data


def _validate(model: type[BaseModel], data: dict, source: str):
    try:
        return model.model_validate(data)
    except ValidationError as err:
        e = err.errors()[0]
        loc = [str(p) for p in e["loc"] if not str(p).isdigit()]
        key = ".".join(loc) or None
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            parent: Any = model
            for part in loc[:-1]:
                parent = parent.model_fields[part].annotation
            near = get_close_matches(loc[-1], list(getattr(parent, "model_fields", {})), n=1)
            msg = "unknown key" + (f" (did you mean '{near[0]}'?)" if near else "")
        elif e["type"] == "missing":
            msg = "missing key"
        elif "input" in e and e["type"] not in ("value_error",) and not isinstance(e["input"], dict):
            msg = f"{msg} (got {e['input']!r})"
        raise InputError(source, key, msg) from None


def _load_cycle(ref: CycleRef, source: str, base_dir: Path) -> Cycle:
    if ref.name is not None:
        try:
            return load_shipped(ref.name)
        except InputError as err:
            raise InputError(source, "cycle.name", err.problem) from None
    path = Path(ref.file)
    return load_cycle_file(path if path.is_absolute() else base_dir / path)
