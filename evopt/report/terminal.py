"""Rows as a terminal table that fits the terminal's width."""

from __future__ import annotations

import shutil
import textwrap

OTHER_WIDTH = 20  # the widest a column other than the first and the wrapped one gets
LEAST_WRAPPED = 24  # narrower than this for the wrapped column: one block per row instead


def table(rows: list[dict], wrap: str | None = None, width: int | None = None) -> str:
    """``rows`` as a table; the column ``wrap`` (and any other but the first beyond OTHER_WIDTH)
    wrapped so that the table fits ``width`` (default: the terminal's). Where even that does not
    fit, each row is a block: its first value, then ``column: value`` pairs, indented."""
    from tabulate import tabulate  # not at import: the command line starts without it

    if not (wrap and rows):
        return tabulate(rows, headers="keys", disable_numparse=True)
    columns, total = list(rows[0]), width or shutil.get_terminal_size().columns
    widths = [None if i == 0 else OTHER_WIDTH for i in range(len(columns))]
    used = sum(min(w or total, max(len(c), *(len(str(r[c])) for r in rows))) + 2 for c, w in zip(columns, widths) if c != wrap)
    if total - used < LEAST_WRAPPED:
        return "\n".join(_block(row, total) for row in rows)
    widths[columns.index(wrap)] = total - used - 1
    return tabulate(rows, headers="keys", disable_numparse=True, maxcolwidths=widths)


def _block(row: dict, width: int) -> str:
    first, *rest = row.items()
    pairs = "; ".join(f"{k}: {v}" for k, v in rest if v not in (None, ""))
    return "\n".join([str(first[1])] + textwrap.wrap(pairs, max(20, width - 4), initial_indent="    ", subsequent_indent="    "))
