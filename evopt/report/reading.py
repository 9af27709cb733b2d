"""Reading the result CSVs back: typed values, one-line errors for a missing file.

Floats are read back as written (at a fixed number of significant digits, evopt.rows), the
noise marker ``below 1e-12`` as 0.0; ``True``/``False`` become bools, an empty field None, an
integer text an int, anything else stays text.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

from ..errors import InputError
from ..optimize.result import SizingResult
from ..rows import BELOW_NOISE

_INT = re.compile(r"[+-]?\d+")


def value(text: str):
    if text == "":
        return None
    if text == BELOW_NOISE:
        return 0.0
    if text in ("True", "False"):
        return text == "True"
    if _INT.fullmatch(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def read_csv(path: str | Path, text_columns: tuple[str, ...] = ()) -> list[dict]:
    """A CSV written by ``evopt reproduce`` -> typed rows (``text_columns`` are kept as text)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "needed to write the reports but missing (run evopt reproduce without --report-only)")
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: (v if k in text_columns else value(v)) for k, v in row.items()} for row in csv.DictReader(f)]


def nested(flat: dict) -> dict:
    """``{'a.b': 1}`` -> ``{'a': {'b': 1}}``."""
    out: dict = {}
    for key, v in flat.items():
        *parents, last = key.split(".")
        node = out
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = v
    return out


def result_view(row: dict) -> SizingResult:
    """A flat result row (``SizingResult.to_dict(flat=True)``) read back as the result type."""
    return SizingResult.from_flat(row)
