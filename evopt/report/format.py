"""Number formatting shared by the Markdown reports."""

from __future__ import annotations

import math

from ..rows import BELOW_NOISE, NOISE


def num(value, decimals: int = 2) -> str:
    """A number with thousands separators; bools as yes/no; None and non-finite as empty."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:,.{decimals}f}"


def pct(value, decimals: int = 2) -> str:
    if value is None or not math.isfinite(value):
        return ""
    shown = round(100 * value, decimals) + 0.0  # no "-0.00"
    return f"{shown:+.{decimals}f} %"


def cell(text: str) -> str:
    """A Markdown table cell: a literal | would end it."""
    return str(text).replace("|", "\\|")


def small(value, floor: float = NOISE, fmt: str = ".1e") -> str:
    """A quantity that is noise below ``floor`` (a relative difference of two computations meant
    to agree, a derivative of a flat cost): ``below FLOOR`` there, else in ``fmt``."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if abs(value) < floor:
        return BELOW_NOISE if floor == NOISE else f"below {floor:g}"
    return format(value, fmt)
