"""The problem-file reference, read off the schema: every key, its unit, default, range and meaning.

``docs/problem-files.md`` and ``evopt keys`` are both made from :func:`key_rows`, so the
reference cannot drift from what the validator accepts.
"""

from __future__ import annotations

from typing import Any, get_args

from pydantic import BaseModel

from .schema import MixEntry, ProblemSpec
from .validation import field_bounds, inner_model, is_section


def _range(info) -> str:
    b = field_bounds(getattr(info, "metadata", ()))
    parts = [] if b.lo is None else [f"{'>' if b.lo_open else '>='} {b.lo:g}"]
    return ", ".join(parts + ([] if b.hi is None else [f"{'<' if b.hi_open else '<='} {b.hi:g}"]))


def _type(annotation: Any) -> str:
    text = str(annotation)
    if "MixEntry" in text:
        return "array of tables"
    if "tuple[float, float]" in text:
        return "number or [lower, upper]"
    if annotation is bool:
        return "boolean"
    if "str" in text.replace("strict", ""):
        return "string"
    if "float" in text or any(a is float for a in get_args(annotation)):
        return "number"
    return text


def _rows(model: type[BaseModel], prefix: str) -> list[dict]:
    rows = []
    for name, info in model.model_fields.items():
        key = f"{prefix}{name}"
        inner = inner_model(info.annotation)
        if is_section(inner) and inner is not MixEntry:  # a section, optional ones too
            rows += _rows(inner, f"{key}.")
            continue
        default = "required" if info.is_required() else ("none" if info.default is None else repr(info.default).lower())
        rows.append({"key": key, "type": _type(info.annotation), "unit": (info.json_schema_extra or {}).get("unit", "-"),
                     "default": default, "range": _range(info), "meaning": info.description or ""})
        if inner_model(info.annotation) is MixEntry:
            rows += [{**r, "key": f"{key}[i].{r['key'].split('.', 1)[1]}"} for r in _rows(MixEntry, "entry.")]
    dotted = getattr(model, "DOTTED_KEY", None)  # a section that also takes quoted dotted keys
    if dotted:
        rows.append({"key": f'{prefix}"section.key"', "default": "none", "range": "", **dotted})
    return rows


def key_rows() -> list[dict]:
    """One row per key of a problem file: key, type, unit, default, range, meaning."""
    return _rows(ProblemSpec, "")


def value_of(spec: ProblemSpec, key: str):
    """A key's value in a validated spec (None where it is not set)."""
    node: Any = spec
    for part in key.split("."):
        if "[" in part or node is None:
            return None
        node = getattr(node, part, None)
    return node


def markdown() -> str:
    """docs/problem-files.md: the reference, one table per section (``evopt keys --markdown``)."""
    from .schema import ProblemSpec

    out = ["# Problem-file reference", "",
           "Generated from the schema by `evopt keys --markdown > docs/problem-files.md`; a test fails when this file",
           "is stale. A problem file is TOML: the top-level `name` and one table per section below. Every number is",
           "strict (an integer is accepted for a float; a string, boolean, NaN or infinity is not). `evopt keys PROBLEM`",
           "shows the same keys with their values in PROBLEM, and whether a re-solve with another value reuses the",
           "built NLP (an NLP parameter) or rebuilds it.", ""]
    rows = key_rows()
    sections = ["name"] + list(ProblemSpec.model_fields)[1:]
    for section in sections:
        mine = [r for r in rows if r["key"] == section or r["key"].startswith(section + ".")]
        if not mine:
            continue
        info = ProblemSpec.model_fields[section]
        title = "Top level" if section == "name" else f"[{section}]"
        inner = inner_model(info.annotation)
        doc = (inner.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ") if is_section(inner) else ""
        optional = " Optional section." if is_section(inner) and not info.is_required() else ""
        out += [f"## {title}", ""] + ([doc + optional, ""] if doc or optional else [])
        out += ["| key | type | unit | default | allowed | meaning |", "| --- | --- | --- | --- | --- | --- |"]
        out += [f"| `{r['key']}` | {r['type']} | {r['unit']} | {r['default']} | {r['range']} | {r['meaning']} |" for r in mine]
        out.append("")
    return "\n".join(out)
