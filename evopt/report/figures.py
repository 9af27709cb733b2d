"""Figures: each function takes data (rows, arrays) and a path and writes one PNG.

Drawn on :class:`matplotlib.figure.Figure` with the Agg canvas, never through pyplot, so that
drawing (or importing evopt) never changes the backend of a notebook or another program. The
PNG, SVG and PDF files carry no date or version metadata and SVG ids come from a fixed salt, so
the same data give the same bytes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..atomic import atomic_path
from ..errors import InputError
from ..names import CONSTRAINED, PENALTY, VARIABLE_LABELS as LABELS
from ..objective import total_eur


def figure(nrows: int = 1, ncols: int = 1, figsize=(8, 6), **kwargs):
    """A new Figure on an Agg canvas and its axes (as ``pyplot.subplots`` gives them)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


PRICE_NAMES = {"battery_eur_per_kwh": "battery price", "motor_eur_per_kw": "motor price",
               "electricity_eur_per_kwh": "electricity price", "distance_km": "lifetime distance"}


FORMATS = ("png", "svg", "pdf")


MAX_PIXELS = 40_000_000  # one figure's raster (about 160 MB as RGBA; matplotlib needs a few times that)
REPORT_FIGURE_IN2 = 15 * 8  # the largest figure the reports draw [square inches]
CYCLE_PROFILE_IN = (9, 7.5)  # the figure of evopt simulate --plot [inches]


def max_dpi(area_in2: float) -> int:
    """The highest resolution that keeps a figure of ``area_in2`` square inches within MAX_PIXELS."""
    return int((MAX_PIXELS / area_in2) ** 0.5)


@dataclass(frozen=True)
class FigureFormat:
    """How figures are written: ``ext`` one of FORMATS, ``dpi`` for PNG, checked against the
    pixels of the largest figure to be drawn (``area_in2``)."""

    ext: str = "png"
    dpi: int = 120
    area_in2: float = REPORT_FIGURE_IN2

    def __post_init__(self):
        if self.ext not in FORMATS:
            raise InputError("--format", None, f"must be one of {', '.join(FORMATS)}, got {self.ext!r}")
        top = max_dpi(self.area_in2)
        if not 10 <= self.dpi <= top:
            raise InputError("--dpi", None, f"must be within 10 and {top} (a figure has at most {MAX_PIXELS:,} pixels;"
                             f" --format svg or pdf for any size), got {self.dpi}")

    def target(self, path: str | Path) -> "Target":
        """``path`` (named with .png in the reports) in this format; a path already named so
        (in any case: ``F.PNG``) is kept as it is."""
        path = Path(path)
        if path.suffix.lower() == f".{self.ext}":
            return Target(path, self.dpi)
        return Target(path.with_suffix(f".{self.ext}"), self.dpi)

    def links(self, markdown: str) -> str:
        """A report's figure links in this format."""
        return markdown if self.ext == "png" else re.sub(r"(\(figures/[^)\s]+)\.png\)", rf"\1.{self.ext})", markdown)


class Target(NamedTuple):
    path: Path
    dpi: int


# what the formats embed: no dates or versions, so that the same figure is the same file
_METADATA = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}, "pdf": {"CreationDate": None, "Creator": None,
                                                                                      "Producer": None}}


def save(fig: Figure, target: "str | Path | Target") -> Path:
    """Write ``fig`` to ``target``: a path (PNG, SVG or PDF by its suffix, 120 dpi) or a Target."""
    path, dpi = (target.path, target.dpi) if isinstance(target, Target) else (Path(target), 120)
    ext = path.suffix.lstrip(".").lower()
    if ext not in FORMATS:
        raise InputError(str(path), None, f"a figure is written as {', '.join('.' + f for f in FORMATS)}; got '{path.suffix}'")
    width, height = fig.get_size_inches() * dpi
    if ext == "png" and width * height > MAX_PIXELS:
        raise InputError("--dpi", None, f"{dpi} dpi makes this figure {width:,.0f} x {height:,.0f} pixels: at most"
                         f" {MAX_PIXELS:,} (use at most {max_dpi(width * height / dpi ** 2)} dpi, or svg or pdf)")
    with atomic_path(path) as tmp, rc_context({"svg.hashsalt": "evopt"}):  # a fixed salt: the same SVG ids every run
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=ext, metadata=_METADATA[ext])
    return path


def cycle_profile(sim, title: str, path: str | Path) -> Path:
    """Speed, output power and SoC over time (the paper's Figs. 5 and 8); ``sim`` has ``traces``,
    ``design`` and ``metrics`` (a Simulation, or the same read back from CSV)."""
    t = sim.traces["time_s"]
    fig, axes = figure(3, 1, figsize=CYCLE_PROFILE_IN, sharex=True)
    axes[0].plot(t, sim.traces["speed_ms"] * 3.6, color="tab:blue", lw=1)
    axes[0].set_ylabel("speed [km/h]")
    axes[1].plot(t, sim.traces["p_out_w"] / 1000, color="tab:red", lw=0.8, label="P_out")
    axes[1].axhline(sim.design["peak_power_kw"], color="k", ls="--", lw=0.8, label=f"P_max = {sim.design['peak_power_kw']:.0f} kW")
    axes[1].set_ylabel("output power [kW]")
    axes[1].legend(loc="upper left", fontsize=8)
    axes[2].plot(t, sim.traces["soc"], color="tab:green")
    axes[2].set_ylabel("SoC [-]")
    axes[2].set_xlabel("time [s]")
    m = sim.metrics
    axes[0].set_title(
        f"{title}\nE_bat {sim.design['battery_capacity_kwh']:.1f} kWh, payload {sim.design['payload_kg']:.0f} kg: "
        f"{m['spec_wh_per_km']:.1f} Wh/km, range {m['range_km']:.0f} km, end SoC {m['soc_end']:.3f}",
        fontsize=10,
    )
    for ax in axes:
        ax.grid(alpha=0.3)
    return save(fig, path)


# -- the paper's figures and the studies: data in, one PNG out --------------------------
UNITS = {"battery_capacity_kwh": "kWh", "peak_power_kw": "kW", "payload_kg": "kg"}
VAR_COLORS = {"battery_capacity_kwh": "tab:blue", "peak_power_kw": "tab:red", "payload_kg": "tab:green"}


def speed_profile(time_s, speed_kmh, title: str, path: str | Path, phases: dict[str, tuple[float, float]] | None = None) -> Path:
    """A drive cycle's speed over time (the paper's Fig. 2), its phases shaded."""
    import numpy as np

    fig, ax = figure(figsize=(9, 3.6))
    ax.plot(time_s, speed_kmh, color="tab:blue", lw=1, label="speed")
    for i, (name, (t0, t1)) in enumerate((phases or {}).items()):
        ax.axvspan(t0, t1, color="0.5", alpha=0.08 if i % 2 else 0.0)
        ax.text((t0 + t1) / 2, np.max(speed_kmh) * 1.04, name, ha="center", va="bottom", fontsize=8)
    ax.set_ylim(0, np.max(speed_kmh) * 1.15)
    ax.set_xlim(time_s[0], time_s[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [km/h]")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, path)


def local_sensitivity(rows: list[dict], title: str, path: str | Path) -> Path:
    """Relative change of J as each variable moves around a point, the others fixed (Figs. 3, 6):
    the curves (left, symmetric-log scale) and the changes at the span's ends (right)."""
    import numpy as np

    fig, (ax, bx) = figure(1, 2, figsize=(12, 4.4), gridspec_kw={"width_ratios": [1.5, 1]})
    names = list(dict.fromkeys(r["variable"] for r in rows))
    ends = {}
    for name in names:
        sub = [r for r in rows if r["variable"] == name]
        rel = np.array([r["rel_change"] for r in sub]) * 100
        dj = np.array([r["rel_objective_change"] for r in sub]) * 100
        base = sub[len(sub) // 2]["value"]
        ax.plot(rel, dj, color=VAR_COLORS.get(name), lw=1.6, label=f"{LABELS.get(name, name)} (at {base:.1f} {UNITS.get(name, '')})")
        outside = np.array([not r["in_bounds"] for r in sub])
        if outside.any():
            ax.plot(rel[outside], dj[outside], ls="none", marker="o", ms=3, mfc="none", color=VAR_COLORS.get(name))
        ends[name] = (dj[0], dj[-1])
    ax.plot([], [], ls="none", marker="o", ms=3, mfc="none", color="k", label="outside the variable's bounds")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("change of the variable [%] (the others fixed)")
    ax.set_ylabel("change of J [%] (symmetric log)")
    ax.legend(fontsize=8, loc="upper center")
    ax.grid(alpha=0.3, which="both")
    y = np.arange(len(names))
    lo = [ends[n][0] for n in names]
    hi = [ends[n][1] for n in names]
    span = rows[-1]["rel_change"] * 100
    bx.barh(y - 0.18, lo, height=0.36, color="0.6", label=f"variable {-span:+.0f} %")
    bx.barh(y + 0.18, hi, height=0.36, color="0.2", label=f"variable {span:+.0f} %")
    for yi, a, b in zip(y, lo, hi):
        for off, v in ((-0.18, a), (0.18, b)):
            bx.text(v, yi + off, f" {v:+.1f} % " if v >= 0 else f" {v:+.1f} % ", va="center", ha="left" if v >= 0 else "right", fontsize=8)
    bx.set_yticks(y, [LABELS.get(n, n) for n in names])
    bx.set_xscale("symlog", linthresh=1.0)
    bx.axvline(0, color="k", lw=0.6)
    bx.set_xlabel("change of J [%] (symmetric log)")
    bx.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False)
    bx.grid(alpha=0.3, axis="x")
    vmax, vmin = max(lo + hi + [1.0]), min(lo + hi + [0.0])
    bx.set_xlim(vmin * 8 if vmin < -0.5 else -2.0, vmax * 8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def objective_contours(grids: list[dict], title: str, path: str | Path, range_min_km: float, points: dict[str, tuple] | None = None,
                       c_rate_kw_per_kwh: float | None = None) -> Path:
    """Contours of J over (E_bat, P_max) at one payload (Figs. 4, 7), one panel per grid (e.g. the
    whole bounds and a zoom): the range-limit line (range = R_min), the performance requirement
    (P_max = P_perf), the C-rate limit and the marked points (label -> (E, P, marker style))."""
    import numpy as np
    from matplotlib.colors import LogNorm

    fig, axes = figure(1, len(grids), figsize=(7.2 * len(grids), 6), squeeze=False)
    handles = []
    for k, (ax, grid) in enumerate(zip(axes[0], grids)):
        E, P, J = grid["e_kwh"], grid["p_kw"], grid["objective_eur"]
        jmin, jmax = float(np.nanmin(J)), float(np.nanmax(J))
        cf = ax.contourf(E, P, J, levels=np.geomspace(jmin, jmax, 40), norm=LogNorm(jmin, jmax), cmap="viridis_r")
        cbar = fig.colorbar(cf, ax=ax)
        cbar.set_label("J [EUR] (log colour scale)")
        ticks = [t for t in np.geomspace(jmin, jmax, 7)]
        cbar.set_ticks(ticks, labels=[f"{t / 1000:,.0f}k" for t in ticks])
        lines = [jmin * f for f in (1.01, 1.03, 1.1, 1.3, 2.0, 4.0) if jmin * f < jmax]
        cs = ax.contour(E, P, J, levels=lines, colors="white", linewidths=0.7)
        ax.clabel(cs, fmt=lambda v: f"J={v / 1000:,.1f}k", fontsize=7)
        ax.contour(E, P, grid["range_km"], levels=[range_min_km], colors="red", linewidths=2)
        ax.plot(E, grid["perf_power_kw"][0, :], color="orange", ls="--", lw=1.6)
        if c_rate_kw_per_kwh:
            ax.plot(E, c_rate_kw_per_kwh * E, color="magenta", ls=":", lw=1.8)
        for label, (e, p, style) in (points or {}).items():
            h = ax.plot([e], [p], ls="none", label=label, **style)[0]
            if k == 0:
                handles.append(h)
        ax.set_xlim(E[0], E[-1])
        ax.set_ylim(P[0], P[-1])
        ax.set_xlabel("battery capacity E_bat [kWh]")
        ax.set_ylabel("peak motor power P_max [kW]")
        ax.set_title(grid.get("label", ""), fontsize=9)
    handles = [Line2D([], [], color="red", lw=2, label=f"range = R_min = {range_min_km:.0f} km (met to the right)"),
               Line2D([], [], color="orange", ls="--", lw=1.6, label="P_max = P_perf, the performance point (met above)")] + (
        [Line2D([], [], color="magenta", ls=":", lw=1.8, label="C-rate limit P_max = C_max eta E_bat (met below)")]
        if c_rate_kw_per_kwh else []) + handles
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(f"{title}, payload fixed at {grids[0]['payload_kg']:.0f} kg", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return save(fig, path)


def objective_profile(curves: dict[str, list[dict]], title: str, path: str | Path, variable: str = "battery_capacity_kwh",
                      marks: dict[str, float] | None = None, points: dict[str, tuple[list, list]] | None = None,
                      parts: str | None = None, zoom: tuple[float, float] | None = None) -> Path:
    """J along one variable (Figs. 9, 11): one line per curve; ``parts`` names the curve whose
    CAPEX + OPEX and penalties are drawn too; ``marks`` are vertical lines; ``points`` extra
    (x, y) series drawn as markers; ``zoom`` = (lo, hi) adds a right panel over that range."""
    import numpy as np

    fig, axes = figure(1, 2 if zoom else 1, figsize=(13 if zoom else 8.5, 6.2), squeeze=False)
    styles = ["-", "--", "-.", ":"]
    unit = UNITS.get(variable, "")
    for ai, ax in enumerate(axes[0]):
        inside = []
        for i, (label, rows) in enumerate(curves.items()):
            x = np.array([r[variable] for r in rows])
            j = np.array([r["objective_eur"] for r in rows]) / 1000
            ax.plot(x, j, ls=styles[i % 4], color="k" if i == 0 else f"C{i}", lw=1.8, label=f"J: {label}")
            if zoom:
                inside.append(j[(x >= zoom[0]) & (x <= zoom[1])])
            if label == parts:
                ax.plot(x, [total_eur(r["capex_eur"], r["opex_eur"]) / 1000 for r in rows], color="tab:blue", lw=1, label=f"CAPEX + OPEX: {label}")
                ax.plot(x, [r["penalty_eur"] / 1000 for r in rows], color="tab:red", lw=1, label=f"penalties: {label}")
        for label, (xs, ys) in (points or {}).items():
            ax.plot(xs, [y / 1000 for y in ys], ls="none", marker="o", ms=5, mfc="none", color="tab:purple", label=label)
        for i, (label, value) in enumerate((marks or {}).items()):
            ax.axvline(value, color=["tab:olive", "tab:brown", "tab:cyan"][i % 3], ls=":", lw=1.4, label=label)
        ax.set_xlabel(f"{LABELS.get(variable, variable)} [{unit}]")
        ax.set_ylabel("J and its parts [kEUR]")
        ax.grid(alpha=0.3)
        if ai == 1:
            lo = min(float(np.min(v)) for v in inside if v.size)
            ax.set_xlim(*zoom)
            ax.set_ylim(lo * 0.97, lo * 1.25)
            ax.set_title(f"zoom: {zoom[0]:.0f}-{zoom[1]:.0f} {unit}", fontsize=9)
        else:
            ax.set_title("whole bounds", fontsize=9)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03 + 0.032 * ((len(labels) + 1) // 2), 1, 1))
    return save(fig, path)


def soc_distance(sims: dict, title: str, path: str | Path, soc_min: float | None = None) -> Path:
    """State of charge against driven distance over the cycle (Figs. 10, 12)."""
    fig, ax = figure(figsize=(8.5, 4.5))
    for i, (label, sim) in enumerate(sims.items()):
        d = sim.design
        ax.plot(sim.traces["distance_km"], sim.traces["soc"], lw=1.6, ls=["-", "--", "-.", ":"][i % 4],
                label=f"{label}: E_bat {d['battery_capacity_kwh']:.1f} kWh, end SoC {sim.metrics['soc_end']:.3f}")
    ax.set_xlabel("driven distance [km]")
    ax.set_ylabel("SoC [-]")
    ax.set_title(title + (f"\n(SoC_min = {soc_min:g} lies below this axis)" if soc_min is not None else ""), fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    return save(fig, path)


def _sweep_style(problem_index: int, formulation: str) -> dict:
    return {"color": f"C{problem_index}", "ls": "-" if formulation == PENALTY else "--",
            "marker": "o" if formulation == PENALTY else "s", "ms": 3}


def payload_sweep(rows: list[dict], path: str | Path, infeasible_from: dict[str, float] | None = None,
                  title: str = "Optimum against payload (payload fixed, battery and motor re-optimised)") -> Path:
    """Optimal E_bat, P_max, J, range and Wh/km against payload, per problem and formulation.
    Points where no design meets the hard requirements are left out; ``infeasible_from`` maps a
    problem to the payload from which that holds (shaded)."""
    import numpy as np

    panels = [("x.battery_capacity_kwh", "optimal E_bat [kWh]"), ("x.peak_power_kw", "optimal P_max [kW]"),
              ("goal_eur", "J (penalty) or CAPEX+OPEX (constrained) [kEUR]"), ("metrics.range_km", "range [km]"),
              ("metrics.spec_wh_per_km", "specific consumption [Wh/km]")]
    fig, axes = figure(2, 3, figsize=(14, 8))
    axes = axes.ravel()
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    m_max = max(r["fixed.payload_kg"] for r in rows)
    for pi, prob in enumerate(problems):
        for form in dict.fromkeys(r["formulation"] for r in rows):
            sub = [r for r in rows if r["problem"] == prob and r["formulation"] == form and r["success"]]
            m = np.array([r["fixed.payload_kg"] for r in sub])
            for ax, (key, label) in zip(axes, panels):
                y = np.array([r[key] for r in sub], dtype=float) / (1000 if key == "goal_eur" else 1)
                ax.plot(m, y, label=f"{prob.split(',')[0]}, {form}", **_sweep_style(pi, form))
                ax.set_ylabel(label, fontsize=9)
        start = (infeasible_from or {}).get(prob)
        if start is not None and start < m_max:
            for ax in axes[:5]:
                ax.axvspan(start, m_max, color=f"C{pi}", alpha=0.1, lw=0)
            axes[0].plot([], [], color=f"C{pi}", alpha=0.25, lw=8,
                         label=f"{prob.split(',')[0]}, constrained: no feasible design above {start:.0f} kg")
    for ax in axes[:5]:
        ax.set_xlabel("payload [kg]")
        ax.grid(alpha=0.3)
    axes[5].axis("off")
    handles, labels = axes[0].get_legend_handles_labels()
    axes[5].legend(handles, labels, loc="center", fontsize=9)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def capacity_sweep(rows: list[dict], path: str | Path, range_min_km: dict[str, float],
                   title: str = "Battery capacity fixed: the optimum and the cheapest feasible motor") -> Path:
    """J, range and the cheapest feasible motor against battery capacity, per problem."""
    import numpy as np

    fig, axes = figure(1, 3, figsize=(15, 4.8))
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    for pi, prob in enumerate(problems):
        sub = [r for r in rows if r["problem"] == prob]
        e = np.array([r["battery_capacity_kwh"] for r in sub])
        short = prob.split(",")[0]
        c = f"C{pi}"
        axes[0].plot(e, [r["penalty.objective_eur"] / 1000 for r in sub], color=c, marker="o", ms=3, label=f"{short}: J, P_max and payload optimised")
        axes[0].plot(e, [r["motor.cost_eur"] / 1000 for r in sub], color=c, ls="--", lw=1, label=f"{short}: CAPEX+OPEX, cheapest feasible motor")
        axes[1].plot(e, [r["penalty.range_km"] for r in sub], color=c, marker="o", ms=3, label=f"{short}: range")
        axes[1].axhline(range_min_km[prob], color=c, ls=":", lw=1.2, label=f"{short}: R_min = {range_min_km[prob]:.0f} km")
        axes[2].plot(e, [r["motor.peak_power_kw"] for r in sub], color=c, marker="o", ms=3, label=f"{short}: least feasible P_max")
        axes[2].plot(e, [r["motor.c_rate_cap_kw"] for r in sub], color=c, ls=":", lw=1.2, label=f"{short}: C-rate cap C_max eta E_bat")
    axes[0].set_ylabel("J or CAPEX + OPEX [kEUR]")
    axes[1].set_ylabel("range [km]")
    axes[2].set_ylabel("P_max [kW]")
    finite = [r["motor.peak_power_kw"] for r in rows if np.isfinite(r["motor.peak_power_kw"])]
    axes[2].set_ylim(min(finite + [100.0]) * 0.95, max(finite + [150.0]) * 1.5)
    for ax, t in zip(axes, ("objective", "range (payload at its optimum)", "cheapest motor meeting perf, power and C-rate")):
        ax.set_xlabel("battery capacity E_bat [kWh]")
        ax.set_title(t, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def cost_sensitivity(rows: list[dict], path: str | Path,
                     title: str = "Optimum's shift when one price moves (others at the problem's values)") -> Path:
    """Relative shift of optimal E_bat, P_max and the minimised cost against each price change,
    one row of panels per problem; solid: penalty, dashed: constrained."""
    import numpy as np

    problems = list(dict.fromkeys(r["problem"] for r in rows))
    prices = list(dict.fromkeys(r["price"] for r in rows))
    keys = [("rel_shift.battery_capacity_kwh", "shift of optimal E_bat [%]"), ("rel_shift.peak_power_kw", "shift of optimal P_max [%]"),
            ("rel_shift_goal", "shift of the minimised cost [%]")]
    widths = [1.6, 1.6, 4.0, 1.4]  # electricity price and distance scale OPEX alike: a wide line under a thin one
    alphas = [1.0, 1.0, 0.35, 1.0]
    markers = ["o", "s", "D", "x"]
    fig, axes = figure(len(problems), 3, figsize=(14, 3.8 * len(problems)), squeeze=False)
    for pi, prob in enumerate(problems):
        for ci, price in enumerate(prices):
            for form, ls in ((PENALTY, "-"), (CONSTRAINED, "--")):
                sub = sorted((r for r in rows if r["problem"] == prob and r["price"] == price and r["formulation"] == form),
                             key=lambda r: r["factor"])
                if not sub:
                    continue
                f = np.array([0.0] + [r["factor"] for r in sub]) * 100
                order = np.argsort(f)
                for ax, (key, label) in zip(axes[pi], keys):
                    y = np.array([0.0] + [r[key] for r in sub]) * 100
                    ax.plot(f[order], y[order], color=f"C{ci}", ls=ls, lw=widths[ci % 4], alpha=alphas[ci % 4],
                            marker=markers[ci % 4], ms=4, label=f"{PRICE_NAMES.get(price, price)}, {form}")
        for ax, (key, label) in zip(axes[pi], keys):
            ax.set_title(f"{prob.split(',')[0]}: {label.split(' [')[0]}", fontsize=9)
            ax.set_xlabel("price change [%]")
            ax.set_ylabel(label, fontsize=9)
            ax.axhline(0, color="k", lw=0.5)
            ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, bbox_to_anchor=(0.5, -0.01))
    fig.suptitle(title + "\n(electricity price and distance N enter only OPEX = c_el spec N: their curves coincide)", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return save(fig, path)
