"""``evopt import-fastsim``: a FASTSim 3.x battery-electric vehicle file as an evopt problem file.

Every value taken from the YAML is written with its source key in a comment; what does not map
is listed, one line each, on stderr and as comments at the end of the file. FASTSim has no
prices, requirements, penalties or variable bounds: those (and the cycle, the nominal voltage
and the battery's kg per kWh) come from a template problem file, by default the paper's Zoe.
What the mapping rests on (FASTSim 3.1.0's BEV step, equation by equation) is in the module
docstring of :mod:`evopt.model.cycle` and in tests/data/fastsim/README.md.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError

TEMPLATE = Path(__file__).resolve().parents[2] / "problems" / "renault_zoe.toml"
# FASTSim 3.1.0 constants, not in the vehicle file
AIR_DENSITY_KG_M3 = 1.1728476932776806  # Air::get_density(None, None): p(180 m) / (287 x 295.15 K)
GRAVITY_M_S2 = 9.80  # uc.rs: "9.801548... rounded to 3 sig figs"

# Keys read (for the unknown-key report); a trailing ".*" covers a whole subtree.
MAPPED = {
    "name", "mass_kilograms", "pwr_aux_base_watts", "chassis.drag_coef", "chassis.frontal_area_square_meters",
    "chassis.wheel_rr_coef", "chassis.wheel_radius_meters", "chassis.wheel_inertia_kilogram_square_meters",
    "chassis.num_wheels", "PT.res.energy_capacity_joules", "PT.res.eff_interp.*", "PT.res.min_soc", "PT.res.max_soc",
    "PT.res.pwr_out_max_watts", "PT.res.mass_kilograms", "PT.em.pwr_out_max_watts", "PT.em.eff_interp_achieved.*",
    "PT.transmission.eff_interp.*", "cabin.LumpedCabin.*", "hvac.LumpedCabin.*", "hvac.LumpedCabinAndRES.*",
    "PT.res.thrml.RESLumpedThermal.*",
}
# Keys known not to map, each with its one-line reason.
NOT_MAPPED = {
    "hvac.*": "HVAC model not mapped (only LumpedCabin and LumpedCabinAndRES are)",
    "cabin.*": "cabin thermal model not mapped (only LumpedCabin is)",
    "PT.res.thrml.*": "battery thermal model not mapped (only RESLumpedThermal is)",
    "PT.res.specific_energy_joules_per_kilogram": "component mass scaling unused by FASTSim 3.1.0 here; battery kg/kWh from the template",
    "PT.em.eff_interp_at_max_input.*": "rebuilt by FASTSim from eff_interp_achieved at init; used only at the power limits",
    "PT.em.specific_pwr_watts_per_kilogram": "component mass scaling: no motor mass model in evopt",
    "PT.em.mass_kilograms": "component mass: no motor mass model in evopt (FASTSim uses mass_kilograms)",
    "PT.transmission.mass_kilograms": "component mass: no transmission mass model in evopt",
    "PT.mass_kilograms": "component mass: FASTSim simulates the top-level mass_kilograms",
    "chassis.mass_kilograms": "component mass: FASTSim simulates the top-level mass_kilograms",
    "chassis.glider_mass_kilograms": "ignored by FASTSim's simulation too (Chassis::mass() reads only chassis.mass_kilograms)",
    "chassis.cargo_mass_kilograms": "ignored by FASTSim's simulation too; payload is an evopt variable",
    "chassis.tire_code": "alternative to wheel_radius_meters, not parsed",
    "chassis.cg_height_meters": "traction limit (mu f g / (1 +- h mu / L)) not modelled (never binding on these cycles)",
    "chassis.wheel_fric_coef": "traction limit not modelled",
    "chassis.drive_type": "traction limit not modelled",
    "chassis.drive_axle_weight_frac": "traction limit not modelled",
    "chassis.wheel_base_meters": "traction limit not modelled",
    "state.*": "initial state, overwritten at FASTSim's first step",
    "PT.res.state.*": "initial state (SimDrive.run() starts a BEV at max_soc)",
    "PT.em.state.*": "initial state",
    "PT.transmission.state.*": "initial state",
    "save_interval": "FASTSim history setting", "PT.res.save_interval": "FASTSim history setting",
    "PT.em.save_interval": "FASTSim history setting", "PT.transmission.save_interval": "FASTSim history setting",
    "min_fastsim_version": "file metadata", "doc": "file metadata", "year": "file metadata", "make": "file metadata",
    "model": "file metadata", "trim": "file metadata",
}
_SECTIONS_FROM_TEMPLATE = ("cycle", "costs", "requirements", "penalties", "variables")


@dataclass
class Imported:
    """The problem file's text and the one-line notes on what did not map."""

    text: str
    notes: list[str] = field(default_factory=list)


def _flat(data, prefix=""):
    """(dotted key, value) of every leaf of nested dicts (lists are leaves)."""
    if isinstance(data, dict) and data:
        for k, v in data.items():
            yield from _flat(v, f"{prefix}{k}.")
    else:
        yield prefix.rstrip("."), data


def _covered(key: str, patterns) -> str | None:
    for pat in patterns:
        if key == pat or (pat.endswith(".*") and (key == pat[:-2] or key.startswith(pat[:-1]))):
            return pat
    return None


def _num(value, key: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, key, f"must be a number, got {value!r}")
    return float(value)


def _get(y: dict, dotted: str, source: str):
    node = y
    for part in dotted.split("."):
        if not isinstance(node, dict) or node.get(part) is None:
            raise InputError(source, dotted, "is missing (FASTSim 3.1.0 cannot simulate the vehicle without it)")
        node = node[part]
    return node


def _powertrain(y: dict, source: str) -> tuple[str, dict]:
    pt = y.get("pt_type")
    if not isinstance(pt, dict) or len(pt) != 1:
        raise InputError(source, "pt_type", "must hold exactly one powertrain")
    (kind, body), = pt.items()
    if kind not in ("BEV", "BatteryElectricVehicle"):
        raise InputError(source, "pt_type", f"only battery-electric vehicles (BEV) map to evopt, got {kind}")
    return kind, body


def _constant(value, key: str, source: str) -> float:
    if isinstance(value, dict) and set(value) == {"Constant"}:
        value = value["Constant"]
    if isinstance(value, dict):
        raise InputError(source, key, f"only a constant efficiency maps to evopt, got {sorted(value)}")
    return _num(value, key, source)


def _motor_map(em: dict, kind: str, source: str) -> dict:
    key = f"pt_type.{kind}.em.eff_interp_achieved"
    interp = _get(em, "eff_interp_achieved", source)
    try:
        grid = [float(v) for v in interp["data"]["grid"][0]["data"]]
        values = [float(v) for v in interp["data"]["values"]["data"]]
    except (KeyError, IndexError, TypeError):
        raise InputError(source, key, "must be a 1-D interpolator (data.grid[0].data and data.values.data)") from None
    strategy = {"Linear": "linear", "LeftNearest": "left_nearest"}.get(interp.get("strategy"))
    if strategy is None:
        raise InputError(source, f"{key}.strategy", f"must be Linear or LeftNearest, got {interp.get('strategy')!r}")
    if grid[0] != 0:
        raise InputError(source, f"{key}.data.grid", f"must start at 0 (a [-1, 1] grid is not supported), got {grid[0]}")
    return {"fraction": grid, "efficiency": values, "interpolation": strategy}


_HEAT_SOURCES = {"ResistanceHeater": "resistance_heater", "HeatPump": "heat_pump", "None": "none"}
_STATE_KEYS = {"save_interval", "state", "history"}


def _thermal_values(y: dict, res: dict, kind: str, source: str) -> dict[str, list[tuple[str, object, str]]]:
    """[cabin], [hvac] and [battery_thermal] from a FASTSim thermal vehicle (none for another)."""
    cab = (y.get("cabin") or {}).get("LumpedCabin") if isinstance(y.get("cabin"), dict) else None
    if not cab:
        return {}
    P, out = f"pt_type.{kind}", {}
    n = lambda d, k, full: _num(_get(d, k, source), full, source)  # noqa: E731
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
            ("conductance_to_cabin_w_per_k", "conductance_to_cab_watts_per_kelvin"))] + _efficiency_table(res, P, source)
    return out


def _efficiency_table(res: dict, P: str, source: str) -> list[tuple[str, object, str]]:
    """battery_thermal's efficiency table from a CRateTemperature eff_interp (none for a constant)."""
    interp = res.get("eff_interp")
    if not (isinstance(interp, dict) and "CRateTemperature" in interp):
        return []
    key = f"{P}.res.eff_interp.CRateTemperature"
    try:
        data = interp["CRateTemperature"]["data"]
        c_rates, temps = [float(v) for v in data["grid"][0]["data"]], [float(v) for v in data["grid"][1]["data"]]
        flat = [float(v) for v in data["values"]["data"]]
    except (KeyError, IndexError, TypeError):
        raise InputError(source, key, "must be a 2-D interpolator (data.grid[0..1].data and data.values.data)") from None
    if interp["CRateTemperature"].get("strategy") != "Linear" or len(flat) != len(c_rates) * len(temps):
        raise InputError(source, key, "must be a Linear table of one value per C-rate and temperature")
    table = [flat[i * len(temps):(i + 1) * len(temps)] for i in range(len(c_rates))]
    return [("efficiency_c_rate_per_h", c_rates, f"{key}.data.grid[0]"), ("efficiency_temperature_c", temps, f"{key}.data.grid[1]"),
            ("efficiency", table, f"{key}.data.values (row-major: C-rate, temperature)")]


def _lit(v) -> str:
    """A TOML literal (floats round-trip exactly)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_lit(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_lit(x)}" for k, x in v.items()) + "}"
    return repr(float(v))


THERMAL = ("cabin.LumpedCabin.*", "hvac.LumpedCabin.*", "hvac.LumpedCabinAndRES.*", "PT.res.thrml.RESLumpedThermal.*")
LEFT_OUT = {"hvac.*": "HVAC model left out (--no-thermal): inert at FASTSim's default 22 °C ambient",
            "cabin.*": "cabin thermal model left out (--no-thermal): inert at 22 °C",
            "PT.res.thrml.*": "battery thermal model left out (--no-thermal): no effect with a constant battery efficiency at 22 °C"}


def _mapped_values(y: dict, template: dict, source: str, thermal: bool = True) -> dict[str, list[tuple[str, object, str]]]:
    """Section -> [(key, value, comment)] for the sections built from the FASTSim file."""
    kind, pt = _powertrain(y, source)
    res, em, tr, ch = pt.get("res") or {}, pt.get("em") or {}, pt.get("transmission") or {}, y.get("chassis") or {}
    P = f"pt_type.{kind}"
    g = lambda d, k, full: _num(_get(d, k, source), full, source)  # noqa: E731
    capacity_kwh = g(res, "energy_capacity_joules", f"{P}.res.energy_capacity_joules") / 3.6e6
    tv = template["vehicle"]
    if res.get("mass_kilograms") is not None:
        battery_kg, battery_note = _num(res["mass_kilograms"], f"{P}.res.mass_kilograms", source), f"{P}.res.mass_kilograms"
    else:
        battery_kg = tv["battery_mass_kg"] / tv["battery_capacity_kwh"] * capacity_kwh
        battery_note = f"template's kg/kWh x capacity ({P}.res.mass_kilograms is ~)"
    max_soc, min_soc = g(res, "max_soc", f"{P}.res.max_soc"), g(res, "min_soc", f"{P}.res.min_soc")
    inertia = g(ch, "wheel_inertia_kilogram_square_meters", "chassis.wheel_inertia_kilogram_square_meters")
    wheels = g(ch, "num_wheels", "chassis.num_wheels")
    return {
        "vehicle": [
            ("curb_mass_kg", g(y, "mass_kilograms", "mass_kilograms"), "mass_kilograms: the mass FASTSim simulates"),
            ("battery_mass_kg", battery_kg, battery_note),
            ("battery_capacity_kwh", capacity_kwh, f"{P}.res.energy_capacity_joules / 3.6e6"),
            ("frontal_area_m2", g(ch, "frontal_area_square_meters", "chassis.frontal_area_square_meters"), "chassis.frontal_area_square_meters"),
            ("drag_coefficient", g(ch, "drag_coef", "chassis.drag_coef"), "chassis.drag_coef"),
            ("rolling_resistance", g(ch, "wheel_rr_coef", "chassis.wheel_rr_coef"), "chassis.wheel_rr_coef"),
            ("wheel_radius_m", g(ch, "wheel_radius_meters", "chassis.wheel_radius_meters"), "chassis.wheel_radius_meters"),
            ("air_density_kg_m3", AIR_DENSITY_KG_M3, "FASTSim 3.1.0's hard-wired drag air density (not in the file)"),
            ("gravity_m_s2", GRAVITY_M_S2, "FASTSim 3.1.0's g (not in the file)"),
            ("wheel_inertia_kg_m2", inertia * wheels, "chassis.wheel_inertia_kilogram_square_meters x chassis.num_wheels"),
            ("motor_power_kw", g(em, "pwr_out_max_watts", f"{P}.em.pwr_out_max_watts") / 1000, f"{P}.em.pwr_out_max_watts / 1000"),
        ],
        "powertrain": [
            ("friction_loss_w", 0.0, "the motor map holds every motor loss"),
            ("copper_loss_w_per_nm2", 0.0, "the motor map holds every motor loss"),
            ("iron_loss_w_s2_per_rad2", 0.0, "the motor map holds every motor loss"),
            ("inverter_efficiency", 1.0, "FASTSim's em efficiency includes the inverter"),
            ("aux_power_w", g(y, "pwr_aux_base_watts", "pwr_aux_base_watts"), "pwr_aux_base_watts"),
        ],
        "battery": [
            ("nominal_voltage_v", template["battery"]["nominal_voltage_v"], "template (FASTSim has no pack voltage)"),
            ("usable_fraction", max_soc - min_soc, f"{P}.res.max_soc - {P}.res.min_soc"),
            ("soc_initial", max_soc, f"{P}.res.max_soc: SimDrive.run() starts a BEV there"),
        ] + ([] if thermal and _has_table(res) else [
            ("efficiency", _constant(_get(res, "eff_interp", source), f"{P}.res.eff_interp", source), f"{P}.res.eff_interp.Constant")]),
        "regen": [
            ("enabled", True, "FASTSim regenerates every braking power"),
            ("efficiency", 1.0, "no friction-brake blending in FASTSim's BEV"),
            ("max_charge_power_kw", g(res, "pwr_out_max_watts", f"{P}.res.pwr_out_max_watts") / 1000, f"{P}.res.pwr_out_max_watts / 1000"),
        ],
        "transmission": [
            ("gear_ratio", 1.0, "FASTSim has no gear ratio (no torque-based losses with a map)"),
            ("efficiency", _constant(_get(tr, "eff_interp", source), f"{P}.transmission.eff_interp", source), f"{P}.transmission.eff_interp"),
        ],
        "motor_map": [(k, v, f"{P}.em.eff_interp_achieved" + (".strategy" if k == "interpolation" else ""))
                      for k, v in _motor_map(em, kind, source).items()]
                     + [("regen", "zero_fraction", "FASTSim 3.1.0 looks braking up at max(P / P_max, 0) = 0")],
        "model": [("acceleration", "backward", "FASTSim's step (t[i-1], t[i]], interval-mean speed")],
        **(_thermal_values(y, res, kind, source) if thermal else {}),
    }


def _has_table(res: dict) -> bool:
    """A CRateTemperature efficiency that battery_thermal carries (with a battery thermal model)."""
    interp, thrml = res.get("eff_interp"), res.get("thrml")
    return (isinstance(interp, dict) and "CRateTemperature" in interp and isinstance(thrml, dict)
            and "RESLumpedThermal" in thrml)


def _unmapped(y: dict, kind: str, thermal: bool = True) -> list[str]:
    mapped = MAPPED if thermal else MAPPED - set(THERMAL)
    not_mapped = NOT_MAPPED if thermal else {**NOT_MAPPED, **LEFT_OUT}
    notes, seen = [], set()
    for key, value in _flat(y):
        norm = key.replace(f"pt_type.{kind}.", "PT.", 1)
        if set(norm.split(".")) & _STATE_KEYS and _covered(norm, mapped):
            continue  # a thermal model's state or history setting
        if _covered(norm, mapped) or (value in (None, "None") and _covered(norm, not_mapped)):
            continue  # mapped, or a known component that is absent
        pat = _covered(norm, not_mapped)
        if pat is None:
            notes.append(f"{key}: unknown key, not mapped")
        elif pat not in seen:
            seen.add(pat)
            notes.append(f"{pat.replace('PT.', f'pt_type.{kind}.')}: {not_mapped[pat]}")
    return notes


def import_fastsim(path: str | Path, template: str | Path | None = None, command: str | None = None,
                   thermal: bool = True) -> Imported:
    """Read a FASTSim vehicle YAML (PyYAML) and return the evopt problem file's text and notes
    (``thermal=False``: without the cabin, HVAC and battery thermal models)."""
    try:
        import yaml
    except ImportError:  # a core dependency; this only helps a broken install
        raise InputError(str(path), None, "reading FASTSim files needs PyYAML (pip install pyyaml)") from None
    source, template = str(path), Path(template or TEMPLATE)
    try:
        y = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise InputError(source, None, f"cannot read the FASTSim file: {err}") from None
    if not isinstance(y, dict):
        raise InputError(source, None, "not a FASTSim vehicle file (expected a mapping at the top)")
    if not template.is_file():
        raise InputError(str(template), None, "template problem file not found (give one with --template)")
    tpl = tomllib.loads(template.read_text(encoding="utf-8"))
    sections = _mapped_values(y, tpl, source, thermal)
    kind, _ = _powertrain(y, source)
    notes = _unmapped(y, kind, thermal)
    name = y.get("name") or Path(path).stem
    lines = [f"# {name}: imported from FASTSim's {Path(path).name} (FASTSim 3.1.0 semantics).",
             f"# Regenerate (from the repository root): {command or f'evopt import-fastsim {path}'}",
             f"# Prices, requirements, penalties, bounds and the cycle: from the template {template.name}.",
             f"name = {_lit(str(name))}  # name", ""]
    for section, rows in sections.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {_lit(v)}  # {c}" for k, v, c in rows]
        lines.append("")
    for section in _SECTIONS_FROM_TEMPLATE:
        lines.append(f"[{section}]  # template {template.name}")
        lines += [f"{k} = {_lit(v)}" for k, v in tpl[section].items()]
        lines.append("")
    lines.append("# Not mapped from the FASTSim file:")
    lines += [f"#   {n}" for n in notes]
    return Imported("\n".join(lines) + "\n", notes)
