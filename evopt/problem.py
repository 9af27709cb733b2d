"""Problem files: TOML -> validated, typed, immutable objects (design.md section 2).

Everything is checked before any work starts. A bad value raises :class:`InputError` whose text
is one line: the source (the file, with the line where it can be found; ``--set`` for a
command-line override), the key as ``section.key`` and what is wrong, with a did-you-mean hint
for a misspelt key or section.

Numbers are strict: an integer is accepted where a float is expected, but a boolean or a
string (even ``"1577"``) is not, because TOML keeps those types apart and a quoted number in a
problem file is almost always a mistake. NaN and infinities are rejected everywhere.

Overrides (``--set section.key=value``): the value is read as a TOML value, falling back to the
raw text (so ``cycle.name=udds`` needs no quotes); for a string key the raw text is always used.
``cycle.name`` and ``cycle.file`` are alternatives, so overriding one of them drops the other
from the file (overriding both is an error). A relative ``cycle.file``, also one given with
``--set``, is read relative to the problem file's folder; the error for a missing one shows the
path that was tried.

Several cycles: ``[cycle] mix = [{name = "wltc_class3b", weight = 0.5}, {name = "udds", weight =
0.25}, {file = "route.csv", weight = 0.25}]`` with an optional ``range_on = "all"`` (the default)
or the name of one cycle of the mix (a file's cycle is named by its stem). The weights are shares
of the distance driven: positive, normalised to sum to 1. Each cycle appears once; ``mix`` is an
alternative to ``name`` and ``file`` (``--set cycle.name=...`` on a mix drops the mix and its
``range_on``; ``--set 'cycle.mix=[{name="udds", weight=1}]'`` replaces a single cycle). Errors
name the entry from 0: ``cycle.mix[1].weight``. What the model makes of a mix:
``evopt.model.combine_cycles``.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass
from functools import cached_property
from datetime import date, datetime, time
from difflib import get_close_matches
from pathlib import Path
from collections.abc import Iterable
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .cycles import Cycle, load_cycle_file, load_shipped, shipped_cycles
from .errors import InputError

# strict: an int is accepted for a float, a bool or a numeric string is not
Positive = Annotated[float, Field(gt=0, strict=True, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, strict=True, allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, le=1, strict=True, allow_inf_nan=False)]
Unit = Annotated[float, Field(ge=0, le=1, strict=True, allow_inf_nan=False)]
Text = Annotated[str, Field(min_length=1, strict=True)]


class _KeyedError(ValueError):
    """A model validator's error about one named key (pydantic would only name the section)."""

    def __init__(self, key: str, problem: str, other: tuple[str, str] | None = None):
        super().__init__(problem)
        self.key, self.problem = key, problem
        self.other = other  # (key, problem): the same error told from the other key's side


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
            raise _KeyedError(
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
            raise ValueError(f"must be an array of tables like {{name = \"udds\", weight = 0.5}}, got {_describe(value)}")
        for i, entry in enumerate(value):
            if not isinstance(entry, dict):
                raise _KeyedError(f"cycle.mix[{i}]", f"must be a table like {{name = \"udds\", weight = 0.5}}, got {_describe(entry)}")
        return tuple(value)

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [k for k in ("name", "file", "mix") if getattr(self, k) is not None]
        if len(given) > 1:
            if given[:2] == ["name", "file"]:
                problem = "gives both 'name' and 'file': keep one, name (a shipped cycle) or file (a CSV path)"
            else:
                problem = f"gives both '{given[0]}' and 'mix': keep one, {given[0]} (one cycle) or mix (several, with weights)"
            raise _KeyedError("cycle", problem)
        if not given:
            raise _KeyedError(
                "cycle", f"needs 'name' (a shipped cycle: {', '.join(shipped_cycles())}) or 'file' (a CSV path)"
                " or 'mix' (several cycles with weights)"
            )
        if self.mix is None:
            if self.range_on is not None:
                raise _KeyedError("cycle.range_on", "applies to a cycle.mix only (one cycle carries the range requirement itself)")
            return self
        if not self.mix:
            raise _KeyedError("cycle.mix", "must name at least one cycle, e.g. mix = [{name = \"wltc_class3b\", weight = 1.0}]")
        labels = [e.label for e in self.mix]
        for i, label in enumerate(labels):
            if label in labels[:i]:
                raise _KeyedError(f"cycle.mix[{i}]", f"cycle '{label}' is already in the mix (each cycle once; weights add up)")
        if self.range_on is not None and self.range_on != "all" and self.range_on not in labels:
            near = get_close_matches(self.range_on, labels + ["all"], n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise _KeyedError(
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
            raise ValueError(f"must be a number (fixed) or [lower, upper] (a decision variable), got {_describe(value)}")
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"bounds must be numbers, got {_describe(v)}")
            if not math.isfinite(v):
                raise ValueError(f"must be finite, got {_show(v)}")
            if can_be_zero and v < 0:
                raise ValueError(f"must be non-negative (>= 0), got {_show(v)}")
            if not can_be_zero and v <= 0:
                raise ValueError(f"must be positive (> 0), got {_show(v)}")
        if len(values) == 2:
            if values[0] >= values[1]:
                raise ValueError(f"lower bound {_show(values[0])} is not below upper bound {_show(values[1])}")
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
            raise _KeyedError(
                "requirements.soc_min",
                f"must be below battery.soc_initial ({self.battery.soc_initial:g}), where the cycle starts;"
                f" got {self.requirements.soc_min:g}",
                ("battery.soc_initial",
                 f"must be above requirements.soc_min ({self.requirements.soc_min:g}), or the SoC requirement"
                 f" can never be met; got {self.battery.soc_initial:g}"),
            )
        return self


VARIABLE_NAMES = ("battery_capacity_kwh", "peak_power_kw", "payload_kg")


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated sizing problem: the spec, its loaded cycle(s) and where it came from.

    A multi-cycle problem (``[cycle] mix``) keeps its cycles in ``mix`` (in the file's order);
    its ``cycle`` is then the cycles back to back (for plots and names only: the physics runs on
    each cycle of ``per_cycle()`` separately, each from ``battery.soc_initial``).
    """

    spec: ProblemSpec
    cycle: Cycle
    source: str = "<dict>"
    mix: tuple[Cycle, ...] = ()

    @property
    def is_mix(self) -> bool:
        """True for a ``[cycle] mix`` (even of one cycle)."""
        return bool(self.mix)

    @property
    def cycles(self) -> tuple[Cycle, ...]:
        return self.mix or (self.cycle,)

    @property
    def cycle_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.cycles)

    @property
    def cycle_weights(self) -> tuple[float, ...]:
        """Each cycle's share of the distance driven (normalised: they sum to 1)."""
        if not self.mix:
            return (1.0,)
        w = [e.weight for e in self.spec.cycle.mix]
        total = math.fsum(w)
        return tuple(v / total for v in w)

    @property
    def range_cycles(self) -> tuple[int, ...]:
        """Indices (into ``cycles``) of the cycles on which the range requirement holds."""
        on = self.spec.cycle.range_on
        if not self.mix or on is None or on == "all":
            return tuple(range(len(self.cycles)))
        return (self.cycle_names.index(on),)

    def per_cycle(self) -> tuple["Problem", ...]:
        """One single-cycle problem per cycle of the mix (``(self,)`` for a single cycle)."""
        if not self.mix:
            return (self,)
        out = []
        for entry, cycle in zip(self.spec.cycle.mix, self.mix):
            ref = CycleRef(name=entry.name) if entry.name is not None else CycleRef(file=entry.file)
            out.append(Problem(self.spec.model_copy(update={"cycle": ref}), cycle, self.source))
        return tuple(out)

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", base_dir: Path | None = None) -> "Problem":
        return _build(data, source, base_dir or Path.cwd())

    @classmethod
    def from_file(cls, path: str | Path, overrides: list[str] | dict | None = None) -> "Problem":
        path = Path(path)
        text = read_text(path)
        data = parse_toml(text, str(path))
        data, keys = _apply_overrides(data, overrides)
        return _build(data, str(path), path.parent, text=text, overridden=keys)

    @property
    def decision_names(self) -> tuple[str, ...]:
        """The variables given as [lower, upper] bounds, in the order of x (eq. 20)."""
        return tuple(n for n in VARIABLE_NAMES if isinstance(getattr(self.spec.variables, n), tuple))

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [getattr(self.spec.variables, n) for n in self.decision_names]

    def span(self, name: str) -> tuple[float, float]:
        """A variable's (lower, upper) bounds; (value, value) for a fixed one."""
        v = getattr(self.spec.variables, name)
        return (float(v[0]), float(v[1])) if isinstance(v, tuple) else (float(v), float(v))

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

    def objective(self, X) -> np.ndarray:
        """The exact J (eq. 23) of each row of an (n, k) array of decision values, k the number
        of decision variables (``decision_names``); fast and memory-bounded for any n."""
        return self.evaluator.objective(X)

    @cached_property
    def evaluator(self):
        """The exact batch evaluator of this problem, built once (about 0.08 s) and shared."""
        from .objective import Evaluator  # objective builds on this module

        return Evaluator(self)

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("evaluator", None)  # rebuilt where needed: pickles to sweep workers stay small
        return state

    def with_overrides(self, overrides: list[str] | dict) -> "Problem":
        data, keys = _apply_overrides(lists(self.spec.model_dump(mode="python")), overrides)
        if Path(self.source).is_file():
            base = Path(self.source).parent
        else:
            base = Path.cwd()
        return _build(data, self.source, base, overridden=keys)


def load_problem(path: str | Path, overrides: list[str] | dict | None = None) -> Problem:
    """Load and validate a problem file; ``overrides`` are ``section.key=value`` strings or a dict."""
    return Problem.from_file(path, overrides)


def read_text(path: Path) -> str:
    if not path.is_file():
        raise InputError(str(path), None, "problem file not found" if not path.is_dir() else "is a directory, not a problem file")
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(str(path), None, "not a UTF-8 text file") from None
    except OSError as err:
        raise InputError(str(path), None, f"cannot read the file ({err.strerror})") from None


def parse_toml(text: str, source: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(*_syntax_error(str(err), text, source)) from None


def _syntax_error(msg: str, text: str, source: str) -> tuple[str, None, str]:
    """tomllib's message -> (``file:line``, None, a plainer message with a hint where one helps)."""
    lines = text.splitlines()
    where = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
    if where:
        line_no, col = int(where[1]), int(where[2])
        msg, at = msg[: where.start()], f" (column {col})"
    elif msg.endswith("(at end of document)"):
        line_no, col = len(lines), None
        msg, at = msg.removesuffix(" (at end of document)"), " (at the end of the file)"
    else:
        return source, None, f"TOML syntax error: {msg}"
    # ('costs',) -> [costs]
    msg = re.sub(r"\(((?:'[^']*',?\s*)+)\)", lambda m: "[" + ".".join(re.findall(r"'([^']*)'", m[1])) + "]", msg)
    hint = ""
    if msg == "Cannot overwrite a value":
        hint = ": a key is given twice"
    elif msg == "Invalid value" and col is not None and 0 < line_no <= len(lines):
        rest = lines[line_no - 1][col - 1 :].strip()
        if not rest or rest.startswith("#"):
            hint = ": the key has no value"
        elif rest[0].isalpha() and rest.split()[0] not in ("true", "false", "nan", "inf"):
            hint = ": a string needs quotes"
    return f"{source}:{line_no}", None, f"TOML syntax error: {msg}{hint}{at}"


def read_toml(path: Path) -> dict:
    return parse_toml(read_text(path), str(path))


def parse_override(text: str, source: str = "--set") -> tuple[list[str], Any]:
    """'section.key=value' -> (['section', 'key'], value); the value is read as TOML, else a string."""
    if "=" not in text:
        raise InputError(source, text, "expected section.key=value, e.g. variables.payload_kg=450")
    key, raw = text.split("=", 1)
    parts = [p.strip() for p in key.strip().split(".")]
    if not key.strip():
        raise InputError(source, text, "empty key: expected section.key=value, e.g. variables.payload_kg=450")
    if not all(parts):
        raise InputError(source, text, "malformed key: expected section.key=value, e.g. variables.payload_kg=450")
    raw = raw.strip()
    if not raw:
        raise InputError(source, ".".join(parts), "empty value: expected section.key=value, e.g. variables.payload_kg=450")
    info = _field(parts)
    if info is not None and _is_string(info.annotation):
        quoted = len(raw) > 1 and raw[0] == raw[-1] and raw[0] in "\"'"
        return parts, raw[1:-1] if quoted else raw  # a string key takes the text as it is
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return parts, value


def apply_overrides(data: dict, overrides: list[str] | dict | None, source: str = "--set") -> dict:
    """``data`` with the overrides applied; unknown sections and keys are rejected."""
    return _apply_overrides(data, overrides, source)[0]


def _apply_overrides(data: dict, overrides, source: str = "--set") -> tuple[dict, list[str]]:
    if not overrides:
        return data, []
    data = copy.deepcopy(data)
    items = overrides.items() if isinstance(overrides, dict) else (parse_override(o, source) for o in overrides)
    keys = []
    for key, value in items:
        parts = key.split(".") if isinstance(key, str) else list(key)
        dotted = ".".join(parts)
        if not all(p.strip() for p in parts):
            raise InputError(source, dotted or repr(key), "malformed key: expected section.key")
        model: Any = ProblemSpec
        node = data
        for depth, part in enumerate(parts):
            fields = model.model_fields
            last = depth == len(parts) - 1
            if part not in fields:
                raise InputError(source, dotted, _unknown(part, model, parts[:depth], section=not last))
            annotation = fields[part].annotation
            if last:
                if _is_section(annotation):
                    example = next(iter(annotation.model_fields))
                    raise InputError(source, dotted, f"[{part}] is a section: set one of its keys, e.g. {part}.{example}=...")
                node[part] = value
            else:
                if not _is_section(annotation):
                    raise InputError(source, dotted, f"'{'.'.join(parts[: depth + 1])}' is a key, not a section")
                if not isinstance(node.get(part), dict):
                    node[part] = {}
                node, model = node[part], annotation
        keys.append(dotted)
    # name, file and mix are alternatives: setting one replaces the others (setting two is an
    # error); leaving a mix also drops its range_on
    alternatives = ("cycle.name", "cycle.file", "cycle.mix")
    chosen = {k for k in keys if k in alternatives}
    if len(chosen) == 1 and isinstance(data.get("cycle"), dict):
        for other in set(alternatives) - chosen:
            data["cycle"].pop(other.split(".")[1], None)
        if chosen != {"cycle.mix"} and "cycle.range_on" not in keys:
            data["cycle"].pop("range_on", None)
    return data, keys


def _build(data: dict, source: str, base_dir: Path, text: str | None = None, overridden: Iterable[str] = ()) -> Problem:
    overridden = list(overridden)
    try:
        spec = validate(ProblemSpec, data, source, prefer=overridden)
        if spec.cycle.mix is not None:
            mix = tuple(_load_cycle(entry, source, base_dir, f"cycle.mix[{i}]") for i, entry in enumerate(spec.cycle.mix))
            return Problem(spec, _back_to_back(mix), source, mix)
        cycle = _load_cycle(spec.cycle, source, base_dir)
    except InputError as err:
        raise _relocate(err, source, text, overridden) from None
    return Problem(spec, cycle, source)


def _back_to_back(cycles: tuple[Cycle, ...]) -> Cycle:
    """The cycles of a mix one after the other (each shifted to start one step after the last)."""
    times, t_end = [], None
    for c in cycles:
        first_step = c.time_s[1] - c.time_s[0]
        shift = 0.0 if t_end is None else t_end + first_step - c.time_s[0]
        times.append(c.time_s + shift)
        t_end = times[-1][-1]
    return Cycle(
        "+".join(c.name for c in cycles), np.concatenate(times), np.concatenate([c.speed_ms for c in cycles]),
        np.concatenate([c.grade for c in cycles]), "mix of " + ", ".join(c.name for c in cycles),
    )


def _relocate(err: InputError, source: str, text: str | None, overridden: list[str]) -> InputError:
    """Blame --set for a value it gave; otherwise add the file's line number where it is found."""
    if err.source != source or not err.key:
        return err
    plain = _INDEX.sub("", err.key)  # cycle.mix[1].weight -> cycle.mix.weight
    if any(plain == k or plain.startswith(k + ".") or k.startswith(plain + ".") for k in overridden):
        return InputError("--set", err.key, err.problem)
    line = _locate(text, plain.split(".")) if text is not None else None
    return InputError(f"{source}:{line}", err.key, err.problem) if line else err


_INDEX = re.compile(r"\[\d+\]")
_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-.\s\"']+?)\s*=")


def _locate(text: str, path: list[str]) -> int | None:
    """Line of ``path`` (a key, else its closest enclosing table header) in TOML ``text``."""
    table: list[str] | None = []
    found: dict[tuple, int] = {}
    for line_no, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("[["):
            table = None  # arrays of tables are not part of a problem file
            continue
        m = _HEADER.match(line)
        if m:
            table = [p.strip().strip("\"'") for p in m[1].split(".")]
            found.setdefault(tuple(table), line_no)
            continue
        m = _KEY.match(line)
        if m and table is not None:
            key = [p.strip().strip("\"'") for p in m[1].split(".")]
            full = tuple(table + key)
            for i in range(1, len(full) + 1):  # dotted keys also define their tables
                found.setdefault(full[:i], line_no)
    for i in range(len(path), 0, -1):
        if tuple(path[:i]) in found:
            return found[tuple(path[:i])]
    return None


def _field(path: list[str]):
    """The pydantic FieldInfo at ``path`` in ProblemSpec, or None (array indices are skipped)."""
    model: Any = ProblemSpec
    info = None
    for part in path:
        if str(part).isdigit():
            continue
        fields = getattr(model, "model_fields", None) if _is_section(model) else None
        if not fields or part not in fields:
            return None
        info = fields[part]
        model = _inner_model(info.annotation)
    return info


def _inner_model(annotation: Any) -> Any:
    """The section model in an annotation (also inside Optional and tuple[Model, ...]), else itself."""
    if _is_section(annotation):
        return annotation
    for arg in get_args(annotation):
        inner = _inner_model(arg)
        if _is_section(inner):
            return inner
    return annotation


def _dotted(loc: list[str]) -> str:
    """('cycle', 'mix', '1', 'weight') -> 'cycle.mix[1].weight'."""
    out = ""
    for part in loc:
        out += f"[{part}]" if part.isdigit() else (f".{part}" if out else part)
    return out


def _is_section(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _is_string(annotation: Any) -> bool:
    """str, Annotated[str, ...] or an Optional of them."""
    if annotation is str:
        return True
    args = [a for a in get_args(annotation) if a is not type(None)]
    if get_origin(annotation) is Annotated:
        return _is_string(args[0])
    return bool(args) and get_origin(annotation) in (Union, UnionType) and all(_is_string(a) for a in args)


def _sections() -> dict[str, list[str]]:
    return {n: list(f.annotation.model_fields) for n, f in ProblemSpec.model_fields.items() if _is_section(f.annotation)}


def _unknown(name: str, model: Any, parent: list[str], section: bool) -> str:
    """'unknown key' with where it belongs, or the nearest valid name, or the valid names."""
    what = "section" if section else "key"
    fields = model.model_fields
    valid = [n for n, f in fields.items() if _is_section(f.annotation) == section] or list(fields)
    if not section:
        homes = [s for s, keys in _sections().items() if name in keys and [s] != parent]
        if homes:
            return f"unknown {what} '{name}' here (it belongs in [{homes[0]}])"
    near = get_close_matches(name, valid, n=1)
    if near:
        return f"unknown {what} '{name}' (did you mean '{near[0]}'?)"
    if not section and not parent:
        return f"unknown key '{name}' (the top level holds only 'name' and the sections)"
    where = f" in [{'.'.join(parent)}]" if parent else ""
    return f"unknown {what} '{name}' (valid {what}s{where}: {', '.join(valid)})"


def lists(data: Any) -> Any:
    """A spec's ``model_dump`` as problem-file data: tuples (bounds) as lists, None values dropped."""
    if isinstance(data, dict):
        return {k: lists(v) for k, v in data.items() if v is not None}
    return list(data) if isinstance(data, tuple) else data


_TYPE_WANTED = {
    "float_type": "a number", "int_type": "an integer", "string_type": "a string",
    "bool_type": "true or false", "model_type": "a section", "dict_type": "a section",
}


def validate(model: type[BaseModel], data: Any, source: str, prefer: Iterable[str] = ()):
    """``model`` from ``data``, or an InputError about its first error (a cross-key error is told
    from the side of a key in ``prefer``, the overridden ones, where it can be)."""
    if not isinstance(data, dict):
        raise InputError(source, None, f"expected a table of sections, got {_describe(data)}")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        errors = err.errors()
    # a misspelt key shows up as unknown and missing: report it as unknown, with its suggestion
    errors.sort(key=lambda e: (e["type"] != "extra_forbidden", e["type"] == "missing"))
    e = errors[0]
    loc = [str(p) for p in e["loc"]]
    key = _dotted(loc) or None
    kind, value = e["type"], e.get("input")
    info = _field(loc) if model is ProblemSpec else None
    error = e.get("ctx", {}).get("error")
    if isinstance(error, _KeyedError):
        key, msg = error.key, error.problem
        if error.other and key not in prefer and error.other[0] in prefer:
            key, msg = error.other
    elif kind == "extra_forbidden":
        parent: Any = model
        for part in loc[:-1]:
            if not part.isdigit():
                parent = _inner_model(parent.model_fields[part].annotation)
        msg = _unknown(loc[-1], parent, [p for p in loc[:-1] if not p.isdigit()], section=isinstance(value, dict))
        msg = msg.replace(f" '{loc[-1]}'", "", 1)  # the key is already named
    elif kind == "missing":
        msg = f"missing section [{loc[-1]}]" if info is not None and _is_section(info.annotation) else "missing key"
    elif kind in _TYPE_WANTED:
        wanted = _TYPE_WANTED[kind]
        if kind in ("model_type", "dict_type"):
            wanted = f"a section [{loc[-1]}] of keys"
        msg = f"must be {wanted}, got {_describe(value)}"
        if kind == "float_type" and isinstance(value, str) and _is_number(value):
            msg += " (remove the quotes)"
    elif kind == "finite_number":
        msg = f"must be finite, got {_show(value)}"
    elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        msg = f"must be {_range_text(info)}, got {_show(value)}"
        if kind == "less_than_equal" and e.get("ctx", {}).get("le") == 1 and 5 <= value <= 100:
            msg += f" (a fraction: {value / 100:g} for {value:g} %)"
    elif kind == "string_too_short":
        msg = "must not be empty"
    else:
        msg = e["msg"].removeprefix("Value error, ")
        if kind != "value_error" and "input" in e and not isinstance(value, dict):
            msg = f"{msg}, got {_show(value)}"
    raise InputError(source, key, msg)


def _range_text(info) -> str:
    lo = hi = None
    for m in getattr(info, "metadata", ()):
        if getattr(m, "gt", None) is not None:
            lo = ("(", m.gt)
        if getattr(m, "ge", None) is not None:
            lo = ("[", m.ge)
        if getattr(m, "lt", None) is not None:
            hi = (m.lt, ")")
        if getattr(m, "le", None) is not None:
            hi = (m.le, "]")
    if lo and hi:
        return f"in {lo[0]}{lo[1]:g}, {hi[0]:g}{hi[1]}"
    if lo == ("(", 0):
        return "positive (> 0)"
    if lo == ("[", 0):
        return "non-negative (>= 0)"
    if lo:
        return f"{'>' if lo[0] == '(' else '>='} {lo[1]:g}"
    if hi:
        return f"{'<' if hi[1] == ')' else '<='} {hi[0]:g}"
    return "in range"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _show(value: Any, limit: int = 40) -> str:
    """A value as TOML would write it, shortened."""
    if isinstance(value, bool):
        out = "true" if value else "false"
    elif isinstance(value, float):
        out = "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    elif isinstance(value, str):
        out = repr(value)
    elif isinstance(value, (list, tuple)):
        out = "[" + ", ".join(_show(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        out = "{" + ", ".join(value) + "}"
    else:
        out = str(value)
    return out if len(out) <= limit else out[: limit - 3] + "..."


def _describe(value: Any) -> str:
    """'the string 'heavy'', 'the boolean true', 'an array [1, 2]', ..."""
    if isinstance(value, bool):
        kind = "the boolean"
    elif isinstance(value, str):
        kind = "the string"
    elif isinstance(value, int):
        kind = "the integer"
    elif isinstance(value, float):
        kind = "the float"
    elif isinstance(value, (list, tuple)):
        kind = "the array"
    elif isinstance(value, dict):
        return "a table"
    elif isinstance(value, (datetime, date, time)):
        kind = "the date/time"
    else:
        kind = "the value"
    return f"{kind} {_show(value)}"


def _load_cycle(ref: CycleRef | MixEntry, source: str, base_dir: Path, key: str = "cycle") -> Cycle:
    if ref.name is not None:
        try:
            return load_shipped(ref.name)
        except InputError as err:
            raise InputError(source, f"{key}.name", err.problem) from None
    path = Path(ref.file)
    full = path if path.is_absolute() else base_dir / path
    if not full.is_file():
        what = "is a directory, not a CSV file" if full.is_dir() else "file not found"
        raise InputError(source, f"{key}.file", f"{what}: {full}")
    return load_cycle_file(full)
