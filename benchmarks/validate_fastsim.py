"""evopt against NREL FASTSim 3.1.0: every BEV FASTSim ships, and the presets' exported optima.

    python benchmarks/validate_fastsim.py [--fastsim-python /path/to/venv/bin/python] [--out DIR]

Part 1, per vehicle (each BEV of ``fastsim.Vehicle.list_resources()``, imported from the file
FASTSim's own ``to_file`` wrote), cycle and mode (``regen``: regeneration on, as FASTSim models
it; ``off``: regeneration off): evopt's battery-terminal Wh/km (auxiliaries included) beside
FASTSim's stored reference (tests/data/fastsim/reference.csv) and, with ``--fastsim-python``, a
live FASTSim run in that interpreter; the differences in % (Wh/km, and FASTSim's end SoC); the
correlation of the per-step terminal powers on FASTSim's intervals. Part 2: each FASTSim-derived
preset's optimum as ``evopt export-fastsim`` writes it, walked by FASTSim (stored, or solved,
exported and walked live), against evopt at the same design. How each number is defined:
:mod:`evopt.studies.fastsim_validation`.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from tabulate import tabulate

from evopt.atomic import write_text
from evopt.report.tables import write_rows
from evopt.studies.fastsim_validation import compare, exported_rows, live_exported, run_live


def _table(rows, cols) -> str:
    return tabulate([[r.get(k) for k in cols] for r in rows], headers=list(cols.values()), floatfmt=".6g", tablefmt="github")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fastsim-python", help="a Python with fastsim 3.1.0 installed: also run FASTSim live")
    parser.add_argument("--out", help="also write fastsim_validation.csv, fastsim_exported.csv and fastsim_validation.md here")
    args = parser.parse_args()
    live = run_live(args.fastsim_python) if args.fastsim_python else None
    rows = compare(live)
    with tempfile.TemporaryDirectory() as tmp:
        exported = exported_rows(live_exported(args.fastsim_python, Path(tmp)) if args.fastsim_python else None)
    cols = {"vehicle": "vehicle", "cycle": "cycle", "mode": "regen", "evopt_wh_per_km": "evopt Wh/km",
            "fastsim_wh_per_km": "FASTSim Wh/km (stored)", "diff_pct": "diff [%]", "soc_diff_pct": "end SoC diff [%]",
            "corr": "corr P_term"}
    if live:
        cols.update({"fastsim_live_wh_per_km": "FASTSim Wh/km (live)", "live_diff_pct": "live diff [%]"})
    cols.update({"evopt_chem_wh_per_km": "evopt chem Wh/km", "fastsim_chem_wh_per_km": "FASTSim chem Wh/km (off: pos(chem))"})
    ecols = {"problem": "preset", "cycle": "cycle", "x.battery_capacity_kwh": "E [kWh]", "x.peak_power_kw": "P [kW]",
             "x.payload_kg": "payload [kg]", "evopt_wh_per_km": "evopt Wh/km", "fastsim_wh_per_km": "FASTSim Wh/km",
             "diff_pct": "diff [%]", "evopt_soc_end": "evopt end SoC (FASTSim's)", "fastsim_soc_end": "FASTSim end SoC",
             "soc_diff_pct": "SoC diff [%]", "source": "FASTSim run"}
    diffs = [abs(r[k]) for r in rows + exported for k in ("diff_pct", "soc_diff_pct", "live_diff_pct") if r.get(k) is not None]
    summary = (f"largest |difference| {max(diffs):.2e} % over {len(rows)} vehicle runs and {len(exported)} exported-optimum"
               f" runs; smallest correlation {min(r['corr'] for r in rows):.9f}")
    source = ("FASTSim live: run in this interpreter beside the stored reference; the optima solved, exported and walked now"
              if live else "FASTSim live: not run (give --fastsim-python); the stored reference is FASTSim 3.1.0's own output")
    text = "\n\n".join([_table(rows, cols), _table(exported, ecols), summary + "\n" + source])
    print(text)
    if args.out:
        out = Path(args.out)
        write_rows(rows, out / "fastsim_validation.csv")
        write_rows(exported, out / "fastsim_exported.csv")
        md = ["# evopt against NREL FASTSim 3.1.0", "", f"Written by `python benchmarks/validate_fastsim.py --out {args.out}"
              + (" --fastsim-python PY`" if live else "`") + ".", "",
              "## Every BEV FASTSim 3.1.0 ships", "",
              "Each battery-electric vehicle of `fastsim.Vehicle.list_resources()` (2022 Renault Zoe ZE50 R135, 2022 Tesla"
              " Model 3 RWD, 2016 Nissan Leaf 30 kWh, 2020 Chevrolet Bolt EV), imported from the file FASTSim's own"
              " `Vehicle.to_file` wrote, on WLTC 3b, UDDS and HWFET. `regen`: FASTSim's regeneration; `off`: regeneration off."
              " Wh/km at the battery terminals, auxiliaries included; end SoC as FASTSim counts it (chemical energy over the"
              " full capacity); the correlation is of the per-step terminal power on FASTSim's intervals. FASTSim's runs"
              " hold the pack's thermal model at its 22 °C start (thermal models off); the thermal, cabin and HVAC"
              " sections are listed as not modelled by the importer.", "", _table(rows, cols), "",
              "## The presets' optima, exported", "",
              "`evopt export-fastsim PRESET -o VEHICLE.yaml` writes the optimum of each FASTSim-derived preset as a"
              " FASTSim 3.1.0 vehicle file; FASTSim walks it, evopt simulates the same design.", "",
              _table(exported, ecols), "", summary + ".", source + "."]
        write_text(out / "fastsim_validation.md", "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
