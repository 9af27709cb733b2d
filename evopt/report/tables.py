"""Result rows -> Markdown and CSV files (written atomically). Report code never runs solvers."""

from __future__ import annotations

import json
import math
from pathlib import Path

from tabulate import tabulate

from ..atomic import write_text
from ..rows import is_relative, to_csv
from .format import small


def markdown_table(rows: list[dict], columns: dict[str, str], floatfmt: str = ",.2f") -> str:
    """``columns`` maps row keys to headers, in order; relative quantities (``rel_*``) as
    :func:`~evopt.report.format.small` shows them."""
    body = [[small(row.get(k)) if is_relative(k) and row.get(k) is not None else _fmt(row.get(k), floatfmt) for k in columns]
            for row in rows]
    return tabulate(body, headers=list(columns.values()), tablefmt="github", disable_numparse=True)


def _fmt(value, floatfmt: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return format(value, floatfmt)
    return str(value)


def write_rows(rows: list[dict], csv_path: str | Path) -> Path:
    """Rows as a results CSV: floats at a fixed number of significant digits (evopt.rows)."""
    return write_text(csv_path, to_csv(rows, fixed_digits=True))


def dumps(obj) -> str:
    return json.dumps(obj, indent=2, default=float)
