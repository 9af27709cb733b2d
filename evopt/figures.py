"""Figures (matplotlib, Agg backend): each function takes data and a path, writes one PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .atomic import atomic_path  # noqa: E402
from .model import Simulation  # noqa: E402


def save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def cycle_profile(sim: Simulation, title: str, path: str | Path) -> Path:
    """Speed, output power and SoC over time (the paper's Figs. 5 and 8)."""
    t = sim.traces["time_s"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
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
