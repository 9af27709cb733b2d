"""The efficiency tables of the schema: the motor map over the fraction of peak power and the
pack's map over C-rate and temperature (FASTSim 3.1.0's interpolators, optional sections)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from .fields import Fraction, Unit, _Section, doc
from .validation import KeyedError, describe

INTERPOLATIONS = ("linear", "left_nearest", "right_nearest", "nearest")
Axis = Annotated[float, Field(ge=-1e3, le=1e3, strict=True, allow_inf_nan=False)]  # C-rate [1/h], temperature [°C]


def _array(value: Any):
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"must be an array of numbers, got {describe(value)}")
    return tuple(value)


def _increasing(xs, key: str, least: int = 2) -> None:
    if len(xs) < least or any(b <= a for a, b in zip(xs, xs[1:])):
        raise KeyedError(key, f"must hold at least {least} increasing values, got {list(xs)}")


class MotorMap(_Section):
    """Motor + inverter efficiency over the fraction of peak power (FASTSim's em.eff_interp_achieved).

    The table scales with P_max: at output P the efficiency is the table's at P / P_max. It
    replaces nothing else: the eq. 8 losses and inverter_efficiency still apply (set them to 0
    and 1 for a map that holds all motor and inverter losses, as the FASTSim importer does).
    """

    fraction: tuple[Unit, ...] = doc("-", "output power / P_max at the table points: from 0, increasing")
    efficiency: tuple[Fraction, ...] = doc("-", "motor + inverter efficiency at those points (mechanical / electrical)")
    interpolation: Literal["linear", "left_nearest", "right_nearest", "nearest"] = doc(
        "-", "linear between points (held beyond the last); left_nearest: the value of the largest point <= the"
        " fraction (FASTSim's LeftNearest, {Step: Lower}); right_nearest: of the smallest point >= it (RightNearest,"
        " {Step: Upper}); nearest: of the nearest point, a tie going up (FASTSim's Nearest)", "linear")
    regen: Literal["zero_fraction", "same_fraction"] = doc(
        "-", "efficiency while braking: the table's at fraction 0 (FASTSim 3.1.0, which looks up max(P / P_max, 0))"
        " or at |P| / P_max", "zero_fraction")

    @field_validator("fraction", "efficiency", mode="before")
    @classmethod
    def _arrays(cls, value: Any):
        return _array(value)

    @model_validator(mode="after")
    def _table(self):
        xs = self.fraction
        if len(xs) < 2 or len(xs) != len(self.efficiency):
            raise KeyedError("motor_map.efficiency", f"needs one value per fraction (at least 2), got {len(self.efficiency)} for {len(xs)}")
        if xs[0] != 0 or any(b <= a for a, b in zip(xs, xs[1:])):
            raise KeyedError("motor_map.fraction", f"must start at 0 and increase, got {list(xs)}")
        return self


class BatteryMap(_Section):
    """Pack efficiency over C-rate and temperature (FASTSim's res.eff_interp CRateTemperature).

    At each step the efficiency is the table's, bilinear and held beyond its edges, at the C-rate
    terminal power / capacity [1/h] (positive discharging) and ``battery.temperature_c``. It takes
    the place of ``battery.efficiency``: chemical = terminal / efficiency discharging, x efficiency
    charging.
    """

    c_rate: tuple[Axis, ...] = doc("1/h", "C-rate at the table rows (terminal power / capacity; negative charging), increasing")
    temperature_c: tuple[Axis, ...] = doc("°C", "battery temperature at the table columns, increasing")
    efficiency: tuple[tuple[Fraction, ...], ...] = doc(
        "-", "one-way pack efficiency: one row per c_rate, one value per temperature_c")

    @field_validator("c_rate", "temperature_c", mode="before")
    @classmethod
    def _axis(cls, value: Any):
        return _array(value)

    @field_validator("efficiency", mode="before")
    @classmethod
    def _rows(cls, value: Any):
        return tuple(_array(row) for row in _array(value))

    @model_validator(mode="after")
    def _table(self):
        _increasing(self.c_rate, "battery_map.c_rate")
        _increasing(self.temperature_c, "battery_map.temperature_c", least=1)
        shape = [len(row) for row in self.efficiency]
        if len(shape) != len(self.c_rate) or any(n != len(self.temperature_c) for n in shape):
            raise KeyedError("battery_map.efficiency", f"needs {len(self.c_rate)} rows of {len(self.temperature_c)}"
                             f" values (c_rate x temperature_c), got rows of {shape}")
        return self
