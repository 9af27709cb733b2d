"""One design's ageing results as text and as a figure of its SoH against the years (``evopt
simulate``); both read the plain dict of ``AgeingModel.summary``."""

from __future__ import annotations

from pathlib import Path

from tabulate import tabulate

from ..atomic import check_output
from .figures import FigureFormat, figure, save

SHOWN_YEARS = (1, 2, 3, 5, 8, 10, 12, 15, 20, 25, 30, 40)


def ageing_text(ageing: dict) -> str:
    """The cell, the years to end of life, the SoH at the car's life, the stressors and the
    SoH at some whole years."""
    eol = ageing["years_to_eol"]
    head = (f"\nbattery ageing ({ageing['cell_model']}, {ageing['chemistry']}): years to {100 * ageing['eol_soh']:.0f} % SoH"
            f" {'more than 40' if eol is None else f'{eol:.2f}'}, SoH at the car's life ({ageing['life_years']:.1f} years)"
            f" {100 * ageing['soh_at_life']:.2f} % (range {ageing['range_at_life_km']:.1f} km), battery replacements"
            f" {ageing['replacements']:+.3f} (fractional; below 0: the first pack's residual life)")
    stressors = tabulate(list(ageing["stressors"].items()), headers=("stressor", "value"), floatfmt=".4g")
    rows = [(y, 100 * q) for y, q in zip(ageing["years"], ageing["soh"]) if y in SHOWN_YEARS]
    return "\n".join([head, stressors, tabulate(rows, headers=("years", "SoH [%]"), floatfmt=(".0f", ".2f"))])


def soh_over_years(curves: dict[str, tuple[list, list]], eol_soh: float, life_years: float, title: str,
                   path) -> Path:
    """SoH [%] against years for each labelled (years, soh) curve, with the end-of-life SoH and
    the car's life marked."""
    fig, ax = figure(figsize=(7.5, 4.5))
    for label, (years, soh) in curves.items():
        ax.plot(years, [100 * q for q in soh], lw=1.6, label=label)
    ax.axhline(100 * eol_soh, color="k", ls="--", lw=0.8, label=f"end of life ({100 * eol_soh:.0f} %)")
    ax.axvline(life_years, color="0.4", ls=":", lw=0.8, label=f"car's life ({life_years:.1f} years)")
    ax.set_xlabel("years")
    ax.set_ylabel("state of health [% of new capacity]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    return save(fig, path)


def soh_figure(ageing: dict, name: str, sim, plot: Path, dpi: int, inputs: list) -> Path:
    """One design's SoH over the years beside its cycle figure ``plot``: ``<stem>_soh<suffix>``
    (``evopt simulate --plot``); ``sim`` has ``design`` and ``metrics``."""
    path = check_output(str(plot.with_name(plot.stem + "_soh" + plot.suffix)), inputs=inputs, what="--plot")
    label = f"E_bat {sim.design['battery_capacity_kwh']:.1f} kWh, range {sim.metrics['range_km']:.0f} km"
    title = f"{name}: {ageing['cell_model']}, {ageing['stressors']['dod']:.3f} DoD a day"
    target = FigureFormat(path.suffix[1:].lower(), dpi).target(path)
    return soh_over_years({label: (ageing["years"], ageing["soh"])}, ageing["eol_soh"], ageing["life_years"], title, target)
