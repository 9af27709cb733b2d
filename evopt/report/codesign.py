"""The co-design report: the sensitivity ranking table and the two figures, from the CSVs."""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_text
from .figures import FigureFormat
from .figures_codesign import accel_figure, gear_figure
from .reading import read_csv
from .tables import markdown_table

TABLES = ("codesign_sensitivity_top5.csv", "codesign_accel.csv", "codesign_gear_range.csv")
COLUMNS = {"car": "car", "rank": "rank", "key": "parameter", "value": "value p", "dj_dp_eur_per_unit": "dJ*/dp [EUR per unit]",
           "elasticity": "elasticity"}


def write_codesign_report(out: str | Path, fmt: FigureFormat = FigureFormat()) -> list[Path]:
    """``codesign_sensitivity_top5.md`` and the figures, read back from the co-design CSVs in ``out``."""
    out = Path(out)
    if not all((out / name).is_file() for name in TABLES):
        return []  # a results folder from before the co-design studies
    ranking = read_csv(out / TABLES[0], ("car", "key"))
    text = ("# The five parameters each optimum is most sensitive to\n\nConstrained optimum of each paper car; ranked by"
            " elasticity, the absolute value of dJ*/dp · p / J* (the relative change of the optimal cost per relative"
            " change of the parameter); dJ*/dp from IPOPT's parametric sensitivities (envelope theorem). A value the"
            " file leaves out is its default: the paper cars' transmission.efficiency = 1 is their direct drive.\n\n"
            + markdown_table(ranking, COLUMNS, ".4g") + "\n")
    figures = out / "figures"
    accel = read_csv(out / TABLES[1], ("formulation", "solver", "status", "solver_status", "message", "start", "nlp"))
    gear = read_csv(out / TABLES[2], ("formulation", "solver", "status", "solver_status", "message", "start", "nlp"))
    return [write_text(out / "codesign_sensitivity_top5.md", text),
            accel_figure(accel, fmt.target(figures / "codesign_accel_cost.png")),
            gear_figure(gear, fmt.target(figures / "codesign_gear_range.png"))]
