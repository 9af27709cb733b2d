"""The thermal sections of a FASTSim 3.1.0 vehicle as evopt's [cabin], [hvac] and [battery_thermal].

FASTSim's LumpedCabin, its HVACSystemForLumpedCabin (cabin only) and
HVACSystemForLumpedCabinAndRES (cabin and battery) and the battery's RESLumpedThermal map key by
key; set points go from kelvin to °C. Their state and history are initial values FASTSim
overwrites. Without these models (``import-fastsim --no-thermal``) the sections are listed as
left out: they are inert at FASTSim's default 22 °C ambient.
"""

from __future__ import annotations

from ..errors import InputError
from .fastsim_interp import number

MAPPED = ("cabin.LumpedCabin.*", "hvac.LumpedCabin.*", "hvac.LumpedCabinAndRES.*", "PT.res.thrml.RESLumpedThermal.*")
LEFT_OUT = {"hvac.*": "HVAC model left out (--no-thermal): inert at FASTSim's default 22 °C ambient",
            "cabin.*": "cabin thermal model left out (--no-thermal): inert at 22 °C",
            "PT.res.thrml.*": "battery thermal model left out (--no-thermal): a [battery_map] is read at battery.temperature_c"}
STATE_KEYS = {"save_interval", "state", "history"}


def _get(d: dict, key: str, source: str, full: str):
    if not isinstance(d, dict) or d.get(key) is None:
        raise InputError(source, full, "is missing (FASTSim 3.1.0 cannot simulate the vehicle without it)")
    return number(d[key], full, source)


_HEAT_SOURCES = {"ResistanceHeater": "resistance_heater", "HeatPump": "heat_pump", "None": "none"}


def thermal_sections(y: dict, res: dict, kind: str, source: str) -> dict[str, list[tuple[str, object, str]]]:
    """[cabin], [hvac] and [battery_thermal] from a FASTSim thermal vehicle (none for another)."""
    cab = (y.get("cabin") or {}).get("LumpedCabin") if isinstance(y.get("cabin"), dict) else None
    if not cab:
        return {}
    P, out = f"pt_type.{kind}", {}
    n = lambda d, k, full: _get(d, k, source, full)  # noqa: E731
    out["cabin"] = [(evopt, n(cab, key, f"cabin.LumpedCabin.{key}"), f"cabin.LumpedCabin.{key}") for evopt, key in (
        ("heat_capacity_j_per_k", "heat_capacitance_joules_per_kelvin"),
        ("shell_htc_w_per_m2_k", "cab_shell_htc_to_amb_watts_per_square_meter_kelvin"),
        ("stop_htc_w_per_m2_k", "cab_htc_to_amb_stop_watts_per_square_meter_kelvin"),
        ("length_m", "length_meters"), ("width_m", "width_meters"))]
    hvac = y.get("hvac") if isinstance(y.get("hvac"), dict) else {}
    if "LumpedCabinAndRES" in hvac:
        h, where = hvac["LumpedCabinAndRES"], "hvac.LumpedCabinAndRES"
        keys = {"set_point_c": "te_set_cab_kelvin", "deadband_k": "te_deadband_cab_kelvin", "p_w_per_k": "p_cabin_watts_per_kelvin",
                "i_w_per_k_s": "i_cabin", "i_max_w": "pwr_i_max_cabin_watts", "d_j_per_k": "d_cabin",
                "thermal_max_w": "pwr_thrml_max_watts", "frac_of_ideal_cop": "frac_of_ideal_cop",
                "aux_max_w": "pwr_aux_for_hvac_cab_max_watts", "battery_set_point_c": "te_set_res_kelvin",
                "battery_deadband_k": "te_deadband_res_kelvin", "battery_p_w_per_k": "p_res_watts_per_kelvin",
                "battery_i_w_per_k_s": "i_res", "battery_i_max_w": "pwr_i_max_res_watts", "battery_d_j_per_k": "d_res",
                "battery_aux_max_w": "pwr_aux_for_hvac_res_max_watts"}
        sources = {"heat_source": ("cabin_heat_source", _HEAT_SOURCES),
                   "battery_heat_source": ("res_heat_source", _HEAT_SOURCES),
                   "battery_cooling": ("res_cooling_source", {"HVAC": "hvac", "None": "none"})}
    elif "LumpedCabin" in hvac:
        h, where = hvac["LumpedCabin"], "hvac.LumpedCabin"
        keys = {"set_point_c": "te_set_kelvin", "deadband_k": "te_deadband_kelvin", "p_w_per_k": "p_watts_per_kelvin",
                "i_w_per_k_s": "i", "i_max_w": "pwr_i_max_watts", "d_j_per_k": "d", "thermal_max_w": "pwr_thrml_max_watts",
                "frac_of_ideal_cop": "frac_of_ideal_cop", "aux_max_w": "pwr_aux_for_hvac_max_watts"}
        sources = {"heat_source": ("heat_source", _HEAT_SOURCES)}
    else:
        h = None
    if h is not None:
        rows = []
        for evopt, key in keys.items():
            value = n(h, key, f"{where}.{key}")
            rows.append((evopt, value - 273.15 if key.startswith("te_set") else value,
                         f"{where}.{key}" + (" - 273.15" if key.startswith("te_set") else "")))
        for evopt, (key, names) in sources.items():
            if h.get(key) not in names:
                raise InputError(source, f"{where}.{key}", f"must be one of {', '.join(names)}, got {h.get(key)!r}")
            rows.append((evopt, names[h[key]], f"{where}.{key}"))
        out["hvac"] = rows
    thrml = (res.get("thrml") or {}).get("RESLumpedThermal") if isinstance(res.get("thrml"), dict) else None
    if thrml:
        w = f"{P}.res.thrml.RESLumpedThermal"
        out["battery_thermal"] = [(evopt, n(thrml, key, f"{w}.{key}"), f"{w}.{key}") for evopt, key in (
            ("heat_capacity_j_per_k", "heat_capacitance_joules_per_kelvin"),
            ("conductance_to_ambient_w_per_k", "conductance_to_amb_watts_per_kelvin"),
            ("conductance_to_cabin_w_per_k", "conductance_to_cab_watts_per_kelvin"))]
    return out
