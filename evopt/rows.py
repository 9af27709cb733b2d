"""Result rows (dicts): as CSV text, and the local-sensitivity ranking that studies and reports share.

The files of ``evopt reproduce`` hold every float at :data:`SIGNIFICANT` significant digits, far
more than any finding needs and fewer than the last digits that change between machines (BLAS,
CPU, compiler), so that a rerun elsewhere writes the same bytes. A relative quantity (a key whose
last part starts with ``rel_``: the difference of two computations meant to agree, a relative
shift) below :data:`NOISE` is rounding noise by nature and is written as :data:`BELOW_NOISE`. A
requirement's margin (``constraints.NAME.margin``: its value minus its limit, about 1e-8 km
where the requirement is active) is written to SIGNIFICANT digits of the limit beside it, so the
noise of an active requirement's margin is written as 0.
"""

from __future__ import annotations

import csv
import io
import math

SIGNIFICANT = 10  # digits of every float in results/
NOISE = 1e-12  # relative quantities below it are rounding noise
BELOW_NOISE = "below 1e-12"


def flatten(tree, prefix: str = "", empty_leaf: bool = False) -> dict:
    """A nested dict as ``{"a.b": leaf}`` (keys joined by dots after ``prefix``); lists are leaves,
    and so is an empty dict where ``empty_leaf`` (else it gives no key)."""
    if not isinstance(tree, dict) or (empty_leaf and not tree):
        return {prefix: tree}
    out: dict = {}
    for k, v in tree.items():
        out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k), empty_leaf))
    return out


def is_relative(key: str) -> bool:
    """Whether column ``key`` is a relative quantity (``rel_diff``, ``rel_shift.payload_kg``, ...)."""
    return any(part.startswith("rel_") for part in key.split("."))


def fixed(key: str, value, row: dict | None = None):
    """``value`` of column ``key`` (in ``row``) as the results files write it (floats at
    SIGNIFICANT digits; the noise rules above)."""
    if not isinstance(value, float) or not math.isfinite(value):
        return value
    if is_relative(key) and abs(value) < NOISE:
        return BELOW_NOISE
    limit = (row or {}).get(key.removesuffix(".margin") + ".limit") if key.endswith(".margin") else None
    if isinstance(limit, float) and math.isfinite(limit) and abs(limit) > abs(value):
        quantum = 10.0 ** (math.floor(math.log10(abs(limit))) - SIGNIFICANT + 1)
        value = round(value / quantum) * quantum
    text = format(value + 0.0, f".{SIGNIFICANT}g")  # + 0.0: no "-0"
    return text if any(c in text for c in ".en") else text + ".0"  # 100.0 stays a float: "100.0", not "100"


def to_csv(rows: list[dict], fixed_digits: bool = False) -> str:
    """Rows -> CSV text (the union of their keys, in first-seen order; None as an empty field);
    with ``fixed_digits``, floats as :func:`fixed` writes them, else exactly (``repr``)."""
    keys = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    cast = fixed if fixed_digits else (lambda key, value, row: value)
    writer.writerows({k: ("" if row.get(k) is None else cast(k, row.get(k), row)) for k in keys} for row in rows)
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
