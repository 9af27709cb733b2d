"""evopt against NREL FASTSim 3.1.0: the imported presets on WLTC 3b, UDDS and HWFET.

    python benchmarks/validate_fastsim.py [--fastsim-python /path/to/venv/bin/python]

Prints, per vehicle, cycle and mode (``regen``: regeneration on, as FASTSim models it; ``off``:
regeneration off), evopt's battery-terminal Wh/km (auxiliaries included) beside FASTSim's stored
reference (tests/data/fastsim/reference.csv) and, with ``--fastsim-python``, a live FASTSim run in
that interpreter; the difference in %; and the correlation of the per-step terminal powers on
FASTSim's intervals. How each number is defined: :mod:`evopt.studies.fastsim_validation`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tabulate import tabulate

from evopt.atomic import write_text
from evopt.report.tables import write_rows
from evopt.studies.fastsim_validation import compare, run_live


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fastsim-python", help="a Python with fastsim 3.1.0 installed: also run FASTSim live")
    parser.add_argument("--out", help="also write fastsim_validation.csv and .md into this folder (e.g. results)")
    args = parser.parse_args()
    live = run_live(args.fastsim_python) if args.fastsim_python else None
    rows = compare(live)
    cols = {"vehicle": "vehicle", "cycle": "cycle", "mode": "regen", "evopt_wh_per_km": "evopt Wh/km",
            "fastsim_wh_per_km": "FASTSim Wh/km (stored)", "diff_pct": "diff [%]", "corr": "corr P_term"}
    if live:
        cols["fastsim_live_wh_per_km"] = "FASTSim Wh/km (live)"
    cols.update({"evopt_chem_wh_per_km": "evopt chem Wh/km", "fastsim_chem_wh_per_km": "FASTSim chem Wh/km (off: pos(chem))",
                 "fastsim_pos_terminal_wh_per_km": "FASTSim pos(terminal) Wh/km"})
    body = [[r.get(k) for k in cols] for r in rows]
    table = tabulate(body, headers=list(cols.values()), floatfmt=".4f", tablefmt="github")
    worst = max(abs(r["diff_pct"]) for r in rows)
    summary = f"largest |difference| {worst:.2e} %; smallest correlation {min(r['corr'] for r in rows):.9f}"
    source = ("FASTSim live: run in this interpreter beside the stored reference" if live else
              "FASTSim live: not run (give --fastsim-python); the stored reference is FASTSim 3.1.0's own output")
    print(table + "\n\n" + summary + "\n" + source)
    if args.out:
        out = Path(args.out)
        write_rows(rows, out / "fastsim_validation.csv")
        md = ["# evopt against NREL FASTSim 3.1.0", "", "Written by `python benchmarks/validate_fastsim.py --out "
              f"{args.out}`: the imported presets (problems/renault_zoe_ze50.toml, problems/tesla_model3_rwd.toml) on WLTC 3b,"
              " UDDS and HWFET. `regen`: FASTSim's regeneration; `off`: regeneration off. Wh/km at the battery terminals,"
              " auxiliaries included; the correlation is of the per-step terminal power on FASTSim's intervals.", "",
              table, "", summary + ".", source + "."]
        write_text(out / "fastsim_validation.md", "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
