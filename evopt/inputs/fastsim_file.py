"""Reading a FASTSim 3.1.0 vehicle file as plain data, whatever ``to_file`` wrote: YAML, JSON or
TOML, within the limits of a problem file (size, nesting), with one-line errors and no hang.

YAML is read by an event scan first: an alias or anchor (which FASTSim never writes; a
"billion laughs" file expands them exponentially) and nesting beyond the limit are refused
before any node is built. Numbers follow YAML 1.2 (``1e-5`` is a float, as FASTSim's reader has it).
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

from ..errors import InputError
from .toml import MAX_FILE_BYTES, depth

MAX_VEHICLE_NESTING = 16  # FASTSim's own files nest 8 deep
FORMATS = {".yaml": "yaml", ".yml": "yaml", ".json": "json", ".toml": "toml"}
_FLOAT_12 = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$")


def read_vehicle(path: str | Path) -> dict:
    """The vehicle file's top-level mapping (format from the suffix; YAML for any other)."""
    path, source = Path(path), str(path)
    suffix = path.suffix.lower()
    if suffix in (".msgpack", ".gz"):
        raise InputError(source, None, "is a binary file: write the vehicle as YAML, JSON or TOML (FASTSim's to_file)")
    if not path.is_file():
        raise InputError(source, None, "FASTSim vehicle file not found" if not path.is_dir() else "is a directory")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise InputError(source, None, f"is {size:,} bytes: a vehicle file is at most {MAX_FILE_BYTES:,}")
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(source, None, "not a UTF-8 text file (FASTSim writes YAML, JSON or TOML)") from None
    except OSError as err:
        raise InputError(source, None, f"cannot read the file ({err.strerror})") from None
    if "\x00" in text:
        raise InputError(source, None, "not a text file (it holds NUL bytes)")
    kind = FORMATS.get(suffix, "yaml")
    data = {"yaml": _yaml, "json": _json, "toml": _toml}[kind](text, source)
    if not isinstance(data, dict):
        raise InputError(source, None, "not a FASTSim vehicle file (expected a mapping at the top)")
    if depth(data, MAX_VEHICLE_NESTING + 1) > MAX_VEHICLE_NESTING:
        raise InputError(source, None, f"mappings or lists nested more than {MAX_VEHICLE_NESTING} deep")
    return data


def _json(text: str, source: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{source}:{err.lineno}", None, f"JSON syntax error: {err.msg} (column {err.colno})") from None
    except RecursionError:
        raise InputError(source, None, f"mappings or lists nested more than {MAX_VEHICLE_NESTING} deep") from None


def _toml(text: str, source: str):
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(source, None, f"TOML syntax error: {err}") from None
    except RecursionError:
        raise InputError(source, None, f"tables or arrays nested more than {MAX_VEHICLE_NESTING} deep") from None


def _yaml(text: str, source: str):
    try:
        import yaml
    except ImportError:  # a core dependency; this only helps a broken install
        raise InputError(source, None, "reading FASTSim files needs PyYAML (pip install pyyaml)") from None

    fast = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml where PyYAML has it: 1 MB in well under a second

    class Loader(fast):
        pass

    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))
    try:
        _scan(yaml, fast, text, source)
        return yaml.load(text, Loader=Loader)  # noqa: S506 (a SafeLoader)
    except InputError:
        raise
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        problem = getattr(err, "problem", None) or str(err)
        raise InputError(where, None, f"YAML syntax error: {problem}") from None
    except (RecursionError, ValueError, OverflowError) as err:
        raise InputError(source, None, f"YAML value not readable: {type(err).__name__}") from None


def _scan(yaml, loader, text: str, source: str) -> None:
    """Refuse aliases, anchors and deep nesting from the event stream (nothing is built)."""
    level = 0
    for event in yaml.parse(text, Loader=loader):
        line = f"{source}:{event.start_mark.line + 1}"
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            raise InputError(line, None, "YAML anchors and aliases are not read (FASTSim never writes them)")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            level += 1
            if level > MAX_VEHICLE_NESTING:
                raise InputError(line, None, f"mappings or lists nested more than {MAX_VEHICLE_NESTING} deep")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            level -= 1
