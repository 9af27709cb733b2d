"""Result rows (dicts): as CSV text, and the local-sensitivity ranking that studies and reports share."""

from __future__ import annotations

import csv
import io


def to_csv(rows: list[dict]) -> str:
    """Rows -> CSV text (the union of their keys, in first-seen order; None as an empty field)."""
    keys = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: ("" if row.get(k) is None else row.get(k)) for k in keys} for row in rows)
    return buf.getvalue()


def sensitivity_ranking(rows: list[dict], side: int = 0) -> list[tuple[str, float]]:
    """Variables by their largest |dJ/J| over local-sensitivity rows, most influential first;
    ``side`` +1 or -1 looks only at increases or decreases of the variables."""
    spans: dict[str, float] = {}
    for row in rows:
        if side * row["rel_change"] < 0:
            continue
        spans[row["variable"]] = max(spans.get(row["variable"], 0.0), abs(row["rel_objective_change"]))
    return sorted(spans.items(), key=lambda kv: -kv[1])
