"""CI: the installed wheel works outside the checkout, with the shipped settings.

Run from a temporary folder with the Python of a fresh virtual environment in which only the
wheel was installed: ``python /path/to/.ci/check_install.py REPO``.
"""

import json
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

repo = Path(sys.argv[1])
evopt = [sys.executable, "-m", "evopt"]
assert "site-packages" in subprocess.run([sys.executable, "-c", "import evopt; print(evopt.__file__)"],
                                         capture_output=True, text=True, check=True).stdout, "evopt not from the wheel"

out = json.loads(subprocess.run(evopt + ["solve", "renault_zoe", "--json"], capture_output=True, text=True, check=True).stdout)
shipped = tomllib.loads((repo / "solvers" / "direct_ipopt.toml").read_text())
stages = {s["name"]: s for s in out["stages"]}
assert list(stages) == ["direct", "ipopt"], stages
assert stages["direct"]["evaluations"] == shipped["direct"]["max_evaluations"], stages["direct"]
assert stages["ipopt"]["evaluations"] == shipped["ipopt"]["starts"], stages["ipopt"]
assert out["success"] and out["status"] == "optimal", out["status"]
print(f"installed evopt {out['evopt_version']}: solve renault_zoe -> {out['status']}, J = {out['objective_eur']:.2f} EUR,"
      f" stages as solvers/direct_ipopt.toml ({stages['direct']['evaluations']} DIRECT evaluations)")

with tempfile.TemporaryDirectory() as tmp:
    subprocess.run(evopt + ["reproduce", "--fast", "--out", tmp], check=True, stderr=subprocess.DEVNULL)
    written = sorted(p.name for p in Path(tmp).rglob("*") if p.is_file())
    assert "paper_reproduction.md" in written and any(n.endswith(".png") for n in written), written
    print(f"installed evopt reproduce --fast: {len(written)} files")

with tempfile.TemporaryDirectory() as tmp:  # a file FASTSim's own Vehicle.to_file wrote, the template by its shipped name
    written = Path(tmp) / "zoe.toml"
    subprocess.run(evopt + ["import-fastsim", str(repo / "tests" / "data" / "fastsim" / "zoe.to_file.yaml"), "--template",
                            "renault_zoe", "-o", str(written)], check=True, stderr=subprocess.DEVNULL, cwd=tmp)
    sim = json.loads(subprocess.run(evopt + ["simulate", str(written), "--json"], capture_output=True, text=True,
                                    check=True, cwd=tmp).stdout)
    print(f"installed evopt import-fastsim: FASTSim-written Zoe -> {sim['spec_wh_per_km']:.2f} Wh/km on its template's cycle")
