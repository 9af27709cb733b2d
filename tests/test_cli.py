import json
import subprocess
import sys

import pytest

from evopt.cli import main

from .conftest import ZOE


def test_simulate_json(capsys):
    assert main(["simulate", str(ZOE), "--e-bat-kwh", "52", "--p-max-kw", "110", "--m-load-kg", "114", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("distance_km", "energy_wh", "spec_wh_per_km", "range_km", "peak_power_kw", "peak_out_kw", "soc_end", "mass_kg"):
        assert key in out
    assert out["range_km"] == pytest.approx(238, rel=0.02)  # paper, Section 3.1


def test_simulate_plot(tmp_path):
    png = tmp_path / "fig5.png"
    assert main(["simulate", str(ZOE), "--e-bat-kwh", "52", "--p-max-kw", "110", "--m-load-kg", "114", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra", [["--cycle", "wltc3b"], ["--set", "vehicle.curb_mass_kg=-1"], ["--set", "nonsense"]])
def test_bad_input_exits_2_one_line(extra):
    cmd = [sys.executable, "-m", "evopt.cli", "simulate", str(ZOE), "--e-bat-kwh", "52", "--p-max-kw", "110", "--m-load-kg", "114", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_cycles_lists_all(capsys):
    assert main(["cycles", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["cycle"] for r in rows} >= {"wltc_class3b", "udds", "hwfet"}
