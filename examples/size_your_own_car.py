# %% [markdown]
# # Size your own car
#
# A worked example of evopt's Python API, in percent format: run it as a script
# (`python examples/size_your_own_car.py`) or open it as a notebook
# (`pip install -e ".[notebook]"`, then `jupytext --to notebook examples/size_your_own_car.py`).
#
# We start from the shipped Renault Zoe problem, change the vehicle into a lighter, sleeker
# compact car, solve it in both formulations, sweep the required range and read what one more
# kilometre of range costs.

# %%
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg") if __name__ == "__main__" else None  # a script draws to a file; a notebook inline
import matplotlib.pyplot as plt
import pandas as pd

import evopt
from evopt.inputs.shipped import PROBLEM_DIR

# %% [markdown]
# ## 1. Copy a shipped problem and make it your car
#
# `evopt problems` lists the shipped files; `evopt keys renault_zoe` lists every key with its
# unit. Here we copy the Zoe's file and change the vehicle with dotted keys.

# %%
mine = Path("my_car.toml")
shutil.copy(PROBLEM_DIR / "renault_zoe.toml", mine)
car = {
    "name": "My compact car",
    "vehicle.curb_mass_kg": 1450.0,
    "vehicle.frontal_area_m2": 2.3,
    "vehicle.drag_coefficient": 0.27,
    "vehicle.rolling_resistance": 0.009,
}
problem = evopt.load_problem(mine, car)
problem

# %% [markdown]
# ## 2. Solve it: every requirement met (constrained) and the paper's penalty formulation

# %%
constrained = evopt.solve(problem, formulation="constrained")
penalty = evopt.solve(problem, formulation="penalty")
print(constrained)
print(penalty)

# %% [markdown]
# The constrained optimum meets the 300 km range exactly; the penalty optimum trades some range
# for cost. The constrained multiplier of the range requirement is its shadow price: what one
# more kilometre of required range costs at the optimum.

# %%
range_price = constrained.constraints["range"].multiplier
print(f"one more km of range costs {range_price:.2f} EUR")
both = pd.concat([constrained.to_frame(), penalty.to_frame()], ignore_index=True)
both[["formulation", "x.battery_capacity_kwh", "x.peak_power_kw", "cost_eur", "metrics.range_km"]]

# %% [markdown]
# ## 3. Sweep the required range
#
# `evopt.sweep` re-solves the built NLP at every value (warm-started) and returns a DataFrame:
# the same rows as `evopt sweep --out`.

# %%
frame = evopt.sweep(problem, vary={"requirements.range_min_km": [250, 300, 350, 400, 450]},
                    formulation="constrained", progress=False)
frame[["requirements.range_min_km", "x.battery_capacity_kwh", "x.peak_power_kw", "cost_eur",
       "constraints.range.multiplier"]]

# %% [markdown]
# ## 4. Plot cost and design against the required range

# %%
fig, (ax_cost, ax_design) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
r = frame["requirements.range_min_km"]
ax_cost.plot(r, frame["cost_eur"] / 1000, marker="o")
ax_cost.set_xlabel("required range [km]")
ax_cost.set_ylabel("CAPEX + OPEX [kEUR]")
ax_design.plot(r, frame["x.battery_capacity_kwh"], marker="o", label="battery capacity [kWh]")
ax_design.plot(r, frame["x.peak_power_kw"], marker="s", label="peak motor power [kW]")
ax_design.set_xlabel("required range [km]")
ax_design.set_ylabel("optimal design [kWh, kW]")
ax_design.legend()
fig.savefig("size_your_own_car.png", dpi=120)

# %% [markdown]
# The slope of the cost curve is the range's shadow price: the finite difference between two
# sweep points against the multiplier at their midpoint.

# %%
slope = (frame["cost_eur"].iloc[2] - frame["cost_eur"].iloc[1]) / 50.0
print(f"cost slope 300 -> 350 km: {slope:.2f} EUR/km; multipliers {frame['constraints.range.multiplier'].iloc[1]:.2f}"
      f" and {frame['constraints.range.multiplier'].iloc[2]:.2f} EUR/km")
