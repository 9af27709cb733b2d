# %% [markdown]
# # A design atlas
#
# The least-cost battery and motor for every vehicle, drive cycle, battery price, electricity
# price and range requirement: 4 vehicles (the paper's Renault Zoe and Tesla Model 3, and the
# two cars imported from FASTSim) x 3 cycles (WLTC class 3b, UDDS, HWFET) x 10 battery prices x
# 10 electricity prices x 10 range requirements = 12,000 constrained solves, in percent format
# (a script or a notebook). The full atlas, on a local Dask cluster of two worker processes,
# into one parquet store per vehicle and cycle (`pip install -e ".[dask,parquet,pandas]"`):
#
#     python examples/design_atlas.py --scheduler local --workers 2
#
# Without `--scheduler` the sweeps run here, or with `--workers N` in one process pool shared
# by every sweep; give a scheduler's address to run on a cluster. `EVOPT_ATLAS_SMALL=1` solves a 2 x 1 x 2 grid per
# vehicle on one cycle (the test run). The stores are resumable: run the same command again
# after an interruption and only the missing points are solved.

# %%
import argparse
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg") if __name__ == "__main__" else None  # a script draws to a file; a notebook inline
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import evopt
from evopt.studies.sweep import run_sweep, shared_pool

ap = argparse.ArgumentParser(description="the design atlas")
ap.add_argument("--scheduler", default=None, help="local, or a Dask scheduler's address (default: a process pool)")
ap.add_argument("--workers", type=int, default=1, help="worker processes (of the pool, or of the local cluster)")
ap.add_argument("--out", default="atlas", help="folder of the parquet stores and the figure")
args = ap.parse_args(sys.argv[1:] if __name__ == "__main__" else [])

SMALL = os.environ.get("EVOPT_ATLAS_SMALL") == "1"
VEHICLES = ["renault_zoe", "tesla_model3", "renault_zoe_ze50", "tesla_model3_rwd"]
CYCLES = ["wltc_class3b"] if SMALL else ["wltc_class3b", "udds", "hwfet"]
n = 1 if SMALL else 10
VARY = {  # the last key varies fastest: warm-start chains run along the range requirement
    "costs.battery_eur_per_kwh": np.linspace(60.0, 200.0, 2 if SMALL else n),
    "costs.electricity_eur_per_kwh": np.linspace(0.10, 0.40, n),
    "requirements.range_min_km": np.linspace(200.0, 400.0, 2 if SMALL else n),
}

# %% [markdown]
# ## 1. One sweep per vehicle and cycle, on one cluster
#
# A `distributed.Client` made once serves every sweep (`scheduler=client`); each sweep
# scatters its problem to the workers once and streams its chunks' rows into its store.

# %%
def solve_atlas(out: Path, scheduler, workers: int) -> pd.DataFrame:
    """Every vehicle and cycle: its sweep into its own parquet store, read back as one frame."""
    out.mkdir(exist_ok=True)
    client = cluster = None
    if scheduler is not None:
        import distributed

        if scheduler == "local":
            cluster = distributed.LocalCluster(n_workers=max(workers, 2), threads_per_worker=1, dashboard_address=None)
            client = distributed.Client(cluster)
        else:
            client = distributed.Client(scheduler)
    frames = []
    try:
        for vehicle in VEHICLES:
            for cycle in CYCLES:
                problem = evopt.load_problem(vehicle, {"cycle.name": cycle})
                store = out / f"{vehicle}_{cycle}.parquet"
                run_sweep(problem, VARY, ["constrained"], scheduler=client, workers=workers, out=store,
                          resume=store.exists(), keep_rows=False)
                frame = pd.read_parquet(store)
                frames.append(frame.assign(vehicle=problem.spec.name, cycle=cycle))
                print(f"{problem.spec.name}, {cycle}: {len(frame)} points, {int(frame['success'].sum())} solved")
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return pd.concat(frames, ignore_index=True)


# %% [markdown]
# ## 2. The optimal pack against the battery price and the range requirement
#
# One panel per vehicle, on WLTC class 3b at the middle electricity price: the colour is the
# least-cost battery capacity at each battery price and range requirement (a blank cell: no
# solution met every requirement).

# %%
def draw(atlas: pd.DataFrame, path: Path) -> None:
    """The optimal battery capacity over (battery price, range required), a panel per vehicle."""
    prices = sorted(atlas["costs.electricity_eur_per_kwh"].unique())
    mid = prices[len(prices) // 2]
    wltc = atlas[(atlas["cycle"] == "wltc_class3b") & (atlas["costs.electricity_eur_per_kwh"] == mid)]
    fig, axes = plt.subplots(1, len(VEHICLES), figsize=(4.0 * len(VEHICLES), 3.6), sharey=True, squeeze=False,
                             layout="constrained")
    e_max = wltc["x.battery_capacity_kwh"].max()
    for ax, (name, rows) in zip(axes[0], wltc.groupby("vehicle", sort=False)):
        grid = rows.pivot_table(index="requirements.range_min_km", columns="costs.battery_eur_per_kwh",
                                values="x.battery_capacity_kwh")
        grid = grid.where(rows.pivot_table(index="requirements.range_min_km", columns="costs.battery_eur_per_kwh",
                                           values="success", aggfunc="all").astype(bool))  # blank: not solved
        mesh = ax.pcolormesh(grid.columns, grid.index, grid.to_numpy(), shading="nearest", vmin=0.0, vmax=e_max)
        ax.set(title=name, xlabel="battery price [EUR/kWh]")
    axes[0][0].set_ylabel("range required [km]")
    fig.colorbar(mesh, ax=axes[0].tolist(), label="optimal battery capacity [kWh]")
    fig.suptitle(f"Least-cost pack on WLTC class 3b, electricity {mid:.2f} EUR/kWh")
    fig.savefig(path, dpi=110)
    plt.close(fig)


# %% [markdown]
# ## 3. Run it
#
# (Worker processes import this file again: the work runs only in the main program.)

# %%
if __name__ == "__main__":
    with shared_pool(args.workers if args.scheduler is None else 1):  # one pool for every sweep
        atlas = solve_atlas(Path(args.out), args.scheduler, args.workers)
    print(f"atlas: {len(atlas):,} points, {atlas.shape[1]} columns")
    draw(atlas, Path(args.out) / "design_atlas.png")
    print(f"figure: {Path(args.out) / 'design_atlas.png'}")
