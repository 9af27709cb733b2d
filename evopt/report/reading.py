"""Reading the result CSVs back: typed values, one-line errors for a missing file.

Floats are read back as written (at a fixed number of significant digits, evopt.rows), the
noise marker ``below 1e-12`` as 0.0; ``True``/``False`` become bools, an empty field None, an
integer text an int, anything else stays text.
"""

from __future__ import annotations

import csv
import io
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


class MissingColumn(InputError, KeyError):
    """A column a report needs is not in the CSV (renamed or cut off): an InputError, and a
    KeyError for code that looks a column up."""

    __str__ = InputError.__str__


class Row(dict):
    """A typed CSV row that names its file, line and the column when a needed column is missing."""

    def __init__(self, values: dict, where: str):
        super().__init__(values)
        self.where = where

    def __missing__(self, key):
        from difflib import get_close_matches

        near = get_close_matches(str(key), [str(k) for k in self], n=1)
        hint = f" (the nearest is {near[0]!r})" if near else ""
        raise MissingColumn(self.where, str(key), f"no such column{hint}: the file is damaged or from another version;"
                            " run evopt reproduce without --report-only to rebuild it")


def read_csv(path: str | Path, text_columns: tuple[str, ...] = ()) -> list[dict]:
    """A CSV written by ``evopt reproduce`` -> typed rows (``text_columns`` are kept as text).

    A damaged file (not UTF-8 text, a NUL byte, a row with more or fewer fields than the header,
    a cut-off last line) is one InputError naming the file, the line and the column."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "needed to write the reports but missing (run evopt reproduce without --report-only)")
    rebuild = "the file is damaged; run evopt reproduce without --report-only to rebuild it"
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        line = path.read_bytes()[: err.start].count(b"\n") + 1
        raise InputError(f"{path}:{line}", None, f"is not UTF-8 text (byte {err.start}); {rebuild}") from None
    if "\0" in text:
        raise InputError(f"{path}:{text[: text.index(chr(0))].count(chr(10)) + 1}", None, f"holds a NUL byte; {rebuild}")
    if text and not text.endswith("\n"):
        raise InputError(f"{path}:{text.count(chr(10)) + 1}", None, f"its last line is cut off (no newline); {rebuild}")
    try:
        records = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as err:
        raise InputError(str(path), None, f"is not a valid CSV ({err}); {rebuild}") from None
    if not records:
        raise InputError(str(path), None, f"is empty; {rebuild}")
    header, rows = records[0], []
    for line, rec in enumerate(records[1:], 2):
        if len(rec) != len(header):
            column = header[min(len(rec), len(header) - 1)]
            raise InputError(f"{path}:{line}", column, f"the row has {len(rec)} fields, the header {len(header)}; {rebuild}")
        rows.append(Row({k: (v if k in text_columns else value(v)) for k, v in zip(header, rec)}, f"{path}:{line}"))
    return rows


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
