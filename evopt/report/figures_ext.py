"""Figures of the extensions beyond the paper: each function takes result rows and a path and
writes one PNG through :func:`evopt.report.figures.save`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..names import CAR_NAMES, CONSTRAINED, PENALTY
from .figures import figure, save

REGEN_COLORS = {"off": "tab:gray", "on": "tab:green"}


def _bars(ax, groups: list[str], series: dict[str, list[float]], colors: dict[str, str], fmt: str = "{:.1f}"):
    width = 0.8 / len(series)
    x = np.arange(len(groups))
    for i, (name, values) in enumerate(series.items()):
        pos = x - 0.4 + width * (i + 0.5)
        bars = ax.bar(pos, values, width, label=name, color=colors.get(name))
        for b, v in zip(bars, values):
            ax.annotate(fmt.format(v), (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom",
                        fontsize=7, xytext=(0, 1), textcoords="offset points")
    ax.set_xticks(x)
    ax.set_xticklabels(groups, fontsize=8)
    ax.grid(axis="y", alpha=0.3)


def regen_comparison(at_paper: list[dict], optima: list[dict], path: str | Path) -> Path:
    """(a) WLTC consumption at the paper's designs, (b) the optimal battery, regeneration off and on."""
    fig, axes = figure(1, 2, figsize=(12, 4.6))
    cars = list(dict.fromkeys(r["car"] for r in at_paper))
    series = {lab: [next(r["spec_wh_per_km"] for r in at_paper if r["car"] == c and r["regen"] == lab) for c in cars]
              for lab in ("off", "on")}
    _bars(axes[0], [CAR_NAMES[c] for c in cars], {f"regen {k}": v for k, v in series.items()},
          {f"regen {k}": c for k, c in REGEN_COLORS.items()})
    axes[0].set_ylabel("WLTC 3b consumption [Wh/km]")
    axes[0].set_title("(a) at the paper's reported designs", fontsize=10)
    axes[0].legend(fontsize=8, loc="lower right")
    groups = [(c, f) for c in cars for f in (PENALTY, CONSTRAINED)]
    series = {lab: [next(r["x.battery_capacity_kwh"] for r in optima if r["car"] == c and r["formulation"] == f
                         and r["regen"] == lab) for c, f in groups] for lab in ("off", "on")}
    _bars(axes[1], [f"{CAR_NAMES[c]}\n{f}" for c, f in groups], {f"regen {k}": v for k, v in series.items()},
          {f"regen {k}": c for k, c in REGEN_COLORS.items()})
    axes[1].set_ylabel("optimal battery E_bat [kWh]")
    axes[1].set_title("(b) optimal battery (paper bounds, WLTC 3b)", fontsize=10)
    axes[1].legend(fontsize=8, loc="upper left")
    fig.suptitle("Regenerative braking (efficiency 0.7, charge limit 50 kW; assumptions)", fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def multicycle_comparison(rows: list[dict], path: str | Path, cycles=("wltc_class3b", "udds", "hwfet")) -> Path:
    """(a) each cycle's consumption at the WLTC-alone optimum, (b) the optimal battery per variant."""
    fig, axes = figure(1, 2, figsize=(12, 4.6))
    cars = list(dict.fromkeys(r["car"] for r in rows))
    base = {c: next(r for r in rows if r["car"] == c and r["variant"] == "WLTC 3b alone" and r["formulation"] == CONSTRAINED)
            for c in cars}
    labels = {"wltc_class3b": "WLTC 3b", "udds": "UDDS", "hwfet": "HWFET"}
    series = {labels.get(cy, cy): [base[c][f"spec_wh_per_km.{cy}"] for c in cars] for cy in cycles}
    series["mix (0.5/0.25/0.25)"] = [base[c]["mix_spec_wh_per_km"] for c in cars]
    colors = {"WLTC 3b": "tab:blue", "UDDS": "tab:orange", "HWFET": "tab:purple", "mix (0.5/0.25/0.25)": "tab:gray"}
    _bars(axes[0], [CAR_NAMES[c] for c in cars], series, colors)
    axes[0].set_ylabel("consumption [Wh/km]")
    axes[0].set_title("(a) each cycle at the WLTC-alone constrained optimum", fontsize=10)
    axes[0].legend(fontsize=8, loc="lower right")
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    vcolors = dict(zip(variants, ("tab:blue", "tab:gray", "tab:orange")))
    groups = [(c, f) for c in cars for f in (CONSTRAINED, PENALTY)]
    series = {v: [next(r["x.battery_capacity_kwh"] for r in rows if r["car"] == c and r["formulation"] == f
                       and r["variant"] == v) for c, f in groups] for v in variants}
    _bars(axes[1], [f"{CAR_NAMES[c]}\n{f}" for c, f in groups], series, vcolors)
    axes[1].set_ylabel("optimal battery E_bat [kWh]")
    axes[1].set_title("(b) optimal battery: WLTC alone against the mix", fontsize=10)
    axes[1].legend(fontsize=8, loc="upper left")
    fig.suptitle("Several drive cycles: WLTC 3b + UDDS + HWFET (weights 0.5/0.25/0.25)", fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def _design_axes(ax, xs, rows, xlabel, paper_bounds=None):
    """E_bat and P_max on one axis (their numbers are of one size; a twin axis can make them coincide)."""
    ax.plot(xs, [r["x.battery_capacity_kwh"] for r in rows], "o-", color="tab:blue", ms=3, label="E_bat [kWh]")
    ax.plot(xs, [r["x.peak_power_kw"] for r in rows], "s-", color="tab:red", ms=3, label="P_max [kW]")
    if paper_bounds:
        for b in paper_bounds:
            ax.axhline(b, color="tab:blue", ls=":", lw=0.8)
        ax.text(xs[0], paper_bounds[1], " paper's E_bat bounds (50-150 kWh)", color="tab:blue", fontsize=7, va="top")
    ax.set_ylabel("E_bat [kWh], P_max [kW]")
    ax.set_xlabel(xlabel)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)


def _checks(ax, checks, param, scale=1.0):
    first = {"cold": True, "grid": True}
    for c in checks:
        if not c["point"].startswith(param + "="):
            continue
        v = float(c["point"].split("=", 1)[1])
        ax.plot(v, c["cold_goal_eur"] / scale, "x", color="k", ms=8, label="cold DIRECT -> IPOPT" if first["cold"] else None)
        first["cold"] = False
        if c.get("grid_goal_eur") not in (None, ""):
            ax.plot(v, c["grid_goal_eur"] / scale, "+", color="tab:orange", ms=12, mew=1.5,
                    label="grid" if first["grid"] else None)
            first["grid"] = False


def pareto_fronts(range_rows: list[dict], payload_rows: list[dict], checks: list[dict], title: str, path: str | Path,
                  paper_bounds: tuple[float, float], range_min_km: float) -> Path:
    """Cost and the optimal battery and motor against the required range (left) and payload (right)."""
    fig, axes = figure(2, 2, figsize=(12, 8), sharex="col")
    ok = [r for r in range_rows if r["success"]]
    xs = [r["range_min_km"] for r in ok]
    ax = axes[0, 0]
    ax.plot(xs, [r["cost_eur"] / 1000 for r in ok], "o-", color="tab:green", ms=3, label="warm-started IPOPT")
    _checks(ax, checks, "range_min_km", 1000)
    ax.axvline(range_min_km, color="k", ls="--", lw=0.8)
    ax.text(range_min_km, ax.get_ylim()[0], f" problem file: {range_min_km:g} km", fontsize=7, va="bottom")
    slack = [r for r in ok if r["constraints.range.margin"] > 1e-3 * r["range_min_km"]]
    if slack:  # the range is not what sizes the battery there
        ax.annotate("range not binding\n(C-rate sets E_bat)" if all(r["constraints.c_rate.margin"] <= 1e-6 * max(1.0, r["x.peak_power_kw"])
                                                                   for r in slack) else "range not binding",
                    (slack[0]["range_min_km"], slack[0]["cost_eur"] / 1000), xytext=(10, 25), textcoords="offset points",
                    fontsize=7, arrowprops=dict(arrowstyle="->", lw=0.6))
    ax.set_ylabel("CAPEX + OPEX [kEUR]")
    ax.set_title("(a) cost against the required range", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    _design_axes(axes[1, 0], xs, ok, "required range R_min [km]", paper_bounds)
    axes[1, 0].set_title("(c) optimal design against the required range", fontsize=10)
    ok = [r for r in payload_rows if r["success"]]
    xs = [r["payload_kg"] for r in ok]
    ax = axes[0, 1]
    ax.plot(xs, [r["cost_eur"] / 1000 for r in ok], "o-", color="tab:green", ms=3, label="warm-started IPOPT")
    _checks(ax, checks, "payload_kg", 1000)
    ax.set_ylabel("CAPEX + OPEX [kEUR]")
    ax.set_title(f"(b) cost against the payload (R_min = {range_min_km:g} km)", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    _design_axes(axes[1, 1], xs, ok, "payload [kg]", paper_bounds)
    axes[1, 1].set_title("(d) optimal design against the payload", fontsize=10)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save(fig, path)


def van_payload(rows: list[dict], path: str | Path, range_min_km: float) -> Path:
    """The van's cost, design and range against its payload, constrained and penalty formulations."""
    fig, axes = figure(1, 3, figsize=(15, 4.6))
    style = {CONSTRAINED: dict(color="tab:green", marker="o"), PENALTY: dict(color="tab:purple", marker="s")}
    for f, st in style.items():
        rs = [r for r in rows if r["formulation"] == f and r["success"]]
        xs = [r["payload_kg"] for r in rs]
        axes[0].plot(xs, [r["cost_eur"] / 1000 for r in rs], ms=3, label=f"{f}: CAPEX + OPEX", **st)
        if f == PENALTY:
            axes[0].plot(xs, [r["objective_eur"] / 1000 for r in rs], ms=3, ls="--", label="penalty: J (with penalties)",
                         **st)
        axes[1].plot(xs, [r["x.battery_capacity_kwh"] for r in rs], ms=3, label=f"E_bat [kWh], {f}", **st)
        axes[1].plot(xs, [r["x.peak_power_kw"] for r in rs], ms=3, ls=":", label=f"P_max [kW], {f}", **st)
        axes[2].plot(xs, [r["metrics.range_km"] for r in rs], ms=3, label=f"range, {f}", **st)
    rs = [r for r in rows if r["formulation"] == CONSTRAINED and r["success"]]
    axes[1].plot([r["payload_kg"] for r in rs], [r["metrics.perf_power_kw"] for r in rs], color="k", lw=0.8, ls="--",
                 label="performance point [kW]")
    axes[1].plot([r["payload_kg"] for r in rs], [r["metrics.peak_power_kw"] for r in rs], color="tab:orange", lw=0.8,
                 ls="--", label="WLTC peak demand [kW]")
    axes[2].axhline(range_min_km, color="k", ls="--", lw=0.8, label=f"R_min = {range_min_km:g} km")
    tw = axes[2].twinx()
    tw.plot([r["payload_kg"] for r in rs], [r["metrics.spec_wh_per_km"] for r in rs], color="tab:gray", lw=1,
            label="Wh/km (constrained)")
    tw.set_ylabel("WLTC 3b consumption [Wh/km]", color="tab:gray")
    axes[0].set_ylabel("CAPEX + OPEX [kEUR]")
    axes[0].set_title("(a) cost against payload", fontsize=10)
    axes[1].set_ylabel("E_bat [kWh], P_max [kW]")
    axes[1].set_title("(b) optimal battery and motor", fontsize=10)
    axes[2].set_ylabel("range on WLTC 3b [km]")
    axes[2].set_title("(c) range and consumption", fontsize=10)
    for ax, where in zip(axes, ("upper left", "upper left", "center left")):
        ax.set_xlabel("payload [kg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc=where)
    fig.suptitle("Light electric van (3.5 t class, assumptions in problems/light_van.toml): payload fixed, "
                 "battery and motor re-optimised", fontsize=11)
    fig.tight_layout()
    return save(fig, path)
