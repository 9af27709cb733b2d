"""evopt sweep / evopt.studies.sweep.run_sweep: grid, rows, re-solves, parallel, Dask, resume.

Expected values come from independent solves: a fresh problem with the point's values set by
``--set`` (``Sizer(load_problem(ZOE, overrides)).solve``), and the serial run for the parallel,
Dask and resumed runs. The sweeps are tiny (the Zoe, a few points; one solve takes 0.05-0.3 s).
"""

from __future__ import annotations

import csv
import io
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from evopt import load_problem
from evopt.cli import main
from evopt.errors import InputError
from evopt.optimize.sizer import Sizer
from evopt.studies.sweep import parse_vary, read_rows, run_sweep

from .conftest import ROOT, ZOE

SERIAL_RECORD: list = []  # the serial fixture's record of the run
FORMS = ("penalty", "constrained")
PAYLOAD_SPEC = "variables.payload_kg=0:600:8"
PAYLOADS = np.linspace(0, 600, 8)
CHAIN = 3  # chains [0 1 2] [3 4 5] [6 7]: cold and warm points, several chains
REL = 1e-9  # parallel, Dask and resumed rows against the serial run


def _close(a, b, rel=REL) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=rel, abs_tol=rel)
    return a == b


def assert_same_rows(rows, expected, rel=REL):
    assert len(rows) == len(expected)
    for r, e in zip(rows, expected):
        assert list(r) == list(e)
        bad = {k: (r[k], e[k]) for k in e if not _close(r[k], e[k], rel)}
        assert not bad, f"point {e['point']} {e['formulation']}: {bad}"


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference: the payload sweep, serial, written to a CSV."""
    out = tmp_path_factory.mktemp("serial") / "serial.csv"
    SERIAL_RECORD[:] = [out.parent / ".serial.csv.run.json"]
    rows = run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, FORMS, chain=CHAIN, out=out)
    return rows, out.read_text()


def _copy_run(text: str, out):
    """A finished sweep's file and its record of the run (the fingerprint --resume checks)."""
    out.write_text(text)
    run = Path(str(SERIAL_RECORD[0]))
    (out.parent / f".{out.name}.run.json").write_text(run.read_text())


def test_grid_of_two_specs_gives_one_row_per_point_and_formulation(tmp_path, capsys):
    out = tmp_path / "grid.csv"
    argv = ["sweep", str(ZOE), "--vary", "variables.payload_kg=100:500:2", "--vary", "costs.battery_eur_per_kwh=100:160:3",
            "--formulation", "penalty", "--formulation", "constrained", "--out", str(out)]
    assert main(argv) == 0
    assert "12 rows written" in capsys.readouterr().out
    columns, rows, partial = read_rows(out)
    assert not partial and len(rows) == 2 * 3 * 2
    for col in ("point", "variables.payload_kg", "costs.battery_eur_per_kwh", "formulation", "start",
                "x.battery_capacity_kwh", "x.peak_power_kw", "x.payload_kg", "objective_eur", "capex_eur", "opex_eur",
                "penalty_eur", "penalties.range", "penalties.power", "penalties.perf", "penalties.c_rate", "penalties.soc",
                "metrics.spec_wh_per_km", "metrics.range_km", "metrics.peak_power_kw", "metrics.perf_power_kw",
                "metrics.soc_end", "constraints.range.margin", "constraints.range.multiplier", "constraints.soc.margin", "constraints.soc.multiplier",
                "solver", "success", "status"):
        assert col in columns, col
    assert "wall_s" not in columns  # the file does not depend on timing
    # sorted by (point, formulation); the last key varies fastest
    assert [(r["point"], r["formulation"]) for r in rows] == [(i, f) for i in range(6) for f in FORMS]
    grid = [(m, c) for m in (100.0, 500.0) for c in (100.0, 130.0, 160.0)]
    assert [(r["variables.payload_kg"], r["costs.battery_eur_per_kwh"]) for r in rows[::2]] == grid
    for r in rows:
        assert r["x.payload_kg"] == r["variables.payload_kg"]  # the varied variable is fixed at the point's value
        assert r["success"] is True
        assert r["objective_eur"] == pytest.approx(r["capex_eur"] + r["opex_eur"] + r["penalty_eur"], rel=1e-12)
        pens = sum(r[f"penalties.{n}"] for n in ("range", "power", "perf", "c_rate", "soc"))
        assert r["penalty_eur"] == pytest.approx(pens, rel=1e-12, abs=1e-9)
        assert (r["constraints.range.multiplier"] is None) == (r["formulation"] == "penalty")


def test_parameter_resolves_equal_fresh_problems():
    """Re-solves through NLP parameters (fixed payload, price, range limit), warm and cold, and
    a rebuilt point (vehicle mass) against a fresh problem with the values set by --set."""
    vary = {"requirements.range_min_km": [280.0], "variables.payload_kg": [150.0, 450.0],
            "costs.battery_eur_per_kwh": [100.0, 140.0]}  # chains along the last key: cold, warm
    rows = run_sweep(load_problem(ZOE), vary, FORMS)
    assert {r["start"] for r in rows} == {"cold", "warm"}
    rows += run_sweep(load_problem(ZOE), {"vehicle.curb_mass_kg": [1500.0, 1650.0]}, ["penalty"])
    for r in rows:
        overrides = {k: r[k] for k in ("variables.payload_kg", "costs.battery_eur_per_kwh", "requirements.range_min_km",
                                       "vehicle.curb_mass_kg") if k in r}
        fresh = Sizer(load_problem(ZOE, [f"{k}={v}" for k, v in overrides.items()])).solve(r["formulation"])
        assert fresh.success and r["success"]
        assert r["objective_eur"] == pytest.approx(fresh.objective_eur, rel=1e-6), (overrides, r["start"])
        for n, v in fresh.x.items():
            assert r[f"x.{n}"] == pytest.approx(v, rel=1e-4), (overrides, n)


def test_warm_starts_agree_with_cold_solves(serial):
    """Warm (IPOPT from the previous optimum) against cold (DIRECT -> IPOPT) at every point of
    the payload sweep, both formulations: the same optima (J within 1e-6 relative)."""
    rows, _ = serial
    cold = run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, FORMS, chain=1)
    assert {r["start"] for r in cold} == {"cold"}
    assert [r["start"] for r in rows if r["formulation"] == "penalty"] == ["cold", "warm", "warm"] * 2 + ["cold", "warm"]
    for w, c in zip(rows, cold):
        assert (w["point"], w["formulation"]) == (c["point"], c["formulation"])
        assert w["success"] and c["success"]
        assert w["objective_eur"] == pytest.approx(c["objective_eur"], rel=1e-6)
        assert w["x.battery_capacity_kwh"] == pytest.approx(c["x.battery_capacity_kwh"], rel=1e-5)
        assert w["x.peak_power_kw"] == pytest.approx(c["x.peak_power_kw"], rel=1e-5)


def test_two_workers_give_the_serial_rows_and_file(serial, tmp_path):
    rows, text = serial
    out = tmp_path / "w2.csv"
    parallel = run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, FORMS, chain=CHAIN, workers=2, out=out)
    assert_same_rows(parallel, rows)
    assert out.read_text() == text  # sorted at the end: identical whatever the order of completion


def test_dask_cluster_gives_the_serial_rows(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    rows, text = serial
    out = tmp_path / "dask.csv"
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        got = run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, FORMS, chain=CHAIN, scheduler=client, out=out)
    assert_same_rows(got, rows)
    assert out.read_text() == text


@pytest.mark.slow
def test_dask_local_cluster_from_the_command_line(serial, tmp_path):
    """--scheduler local: a distributed.LocalCluster of 2 worker processes (slow: its start-up)."""
    pytest.importorskip("distributed")
    rows, text = serial
    out = tmp_path / "local.csv"
    argv = ["sweep", str(ZOE), "--vary", PAYLOAD_SPEC, "--formulation", "penalty", "--formulation", "constrained",
            "--chain", str(CHAIN), "--scheduler", "local", "--out", str(out)]
    assert main(argv) == 0
    assert out.read_text() == text


def _cli(*args):
    return [sys.executable, "-m", "evopt.cli", "sweep", str(ZOE), "--vary", PAYLOAD_SPEC, "--formulation", "penalty",
            "--formulation", "constrained", "--chain", str(CHAIN), "--chunk", "1", *args]  # a row at a time


def _lines(path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _live_in_group(pgid: int) -> list[int]:
    """Processes of a process group that are running (not zombies), from /proc."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z" and int(fields[2]) == pgid:
                pids.append(int(entry))
    return pids


@pytest.mark.parametrize("sig, workers", [
    pytest.param(signal.SIGKILL, 1, id="SIGKILL"),
    pytest.param(signal.SIGINT, 1, id="SIGINT"),  # CasADi catches Ctrl-C inside IPOPT: the sweep must still stop
    pytest.param(signal.SIGKILL, 2, id="SIGKILL-2-workers", marks=pytest.mark.slow),  # ~6 s: pool start-up
])
def test_kill_and_resume(serial, tmp_path, sig, workers):
    """Kill the sweep after a random number of finished rows (SIGKILL; or Ctrl-C), leave a
    half-written line behind, then --resume: every point exactly once, with the uninterrupted
    run's values, and the same file."""
    rows, text = serial
    seed = random.randrange(10**6)
    kill_after = random.Random(seed).randint(1, 10)  # of 16 rows
    out = tmp_path / "killed.csv"
    partial_file = tmp_path / ".killed.csv.partial"  # finished points go here; out appears complete, at the end
    proc = subprocess.Popen(_cli("--out", str(out), "--workers", str(workers)), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while _lines(partial_file) < kill_after + 1 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
        assert proc.poll() is None, f"finished before the kill (seed {seed}): {proc.stderr.read().decode()}"
        os.killpg(proc.pid, sig) if sig == signal.SIGINT else os.kill(proc.pid, sig)  # Ctrl-C reaches the group
        rc = proc.wait(timeout=60)
        err = proc.stderr.read().decode()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
    if sig == signal.SIGINT:
        # (CasADi may add a warning line of its own when the Ctrl-C lands inside IPOPT)
        assert rc == 130 and err.strip().splitlines()[-1] == "evopt: interrupted" and "Traceback" not in err, err
    if os.path.isdir("/proc"):  # no worker outlives a killed sweep
        deadline = time.monotonic() + 10
        while _live_in_group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _live_in_group(proc.pid)
    assert not out.exists()  # an interrupted sweep writes no output file
    done = read_rows(partial_file)[1]
    assert kill_after <= len(done) < len(rows), f"seed {seed}"
    by_key = {(r["point"], r["formulation"]): r for r in rows}
    assert_same_rows(done, [by_key[(r["point"], r["formulation"])] for r in done])  # nothing cut short was kept
    with open(partial_file, "a") as f:  # a process killed mid-write leaves a line without its newline
        f.write("7,600.0,penalty,warm,65.5")
    r = subprocess.run(_cli("--out", str(out), "--resume"), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # no progress bar when stderr is not a terminal
    columns, resumed, partial = read_rows(out)
    assert not partial
    assert sorted((x["point"], x["formulation"]) for x in resumed) == sorted((i, f) for i in range(8) for f in FORMS)
    assert_same_rows(resumed, rows)
    assert out.read_text() == text, f"seed {seed}"
    assert not partial_file.exists()


def test_resume_of_a_finished_sweep_solves_nothing(serial, tmp_path, monkeypatch):
    rows, text = serial
    out = tmp_path / "done.csv"
    _copy_run(text, out)

    def no_solve(self, task):
        raise AssertionError(f"point {task.point} solved again")

    monkeypatch.setattr("evopt.studies.sweep.executors.Worker.solve", no_solve)
    again = run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, FORMS, chain=CHAIN, out=out, resume=True)
    assert_same_rows(again, rows, rel=0)
    assert out.read_text() == text


def test_resume_rejects_another_sweeps_file(serial, tmp_path):
    _, text = serial
    out = tmp_path / "other.csv"
    _copy_run(text, out)
    with pytest.raises(InputError, match=r"grid \(--vary\)"):
        run_sweep(load_problem(ZOE), {"variables.payload_kg": np.linspace(0, 500, 8)}, FORMS, chain=CHAIN, out=out, resume=True)
    with pytest.raises(InputError, match="problem costs.battery_eur_per_kwh: is 120.0 in the run that wrote the file, 200.0"):
        run_sweep(load_problem(ZOE, ["costs.battery_eur_per_kwh=200"]), {"variables.payload_kg": PAYLOADS}, FORMS,
                  chain=CHAIN, out=out, resume=True)
    with pytest.raises(InputError, match="formulations"):
        run_sweep(load_problem(ZOE), {"variables.payload_kg": PAYLOADS}, ["penalty"], out=out, resume=True)


def test_without_resume_the_file_is_replaced(tmp_path):
    out = tmp_path / "old.csv"
    out.write_text("something else\n")
    rows = run_sweep(load_problem(ZOE), {"costs.motor_eur_per_kw": [500.0]}, ["penalty"], out=out)
    assert len(rows) == 1
    assert list(csv.DictReader(io.StringIO(out.read_text())))[0]["costs.motor_eur_per_kw"] == "500.0"


@pytest.mark.parametrize("spec, message", [
    ("variables.payload_kg", "expected KEY=START:STOP:COUNT"),
    ("variables.payload_kg=0:600", "expected START:STOP:COUNT"),
    ("variables.payload_kg=0:600:3:1", "expected START:STOP:COUNT"),
    ("variables.payload_kg=low:600:3", "START must be a number"),
    ("variables.payload_kg=0:nan:3", "STOP must be finite"),
    ("variables.payload_kg=0:600:0", "COUNT must be a positive integer"),
    ("variables.payload_kg=0:600:2.5", "COUNT must be a positive integer"),
    ("=0:600:3", "empty key"),
    ("variables.payload_kgs=0:600:3", "did you mean 'payload_kg'"),
    ("vehicles.curb_mass_kg=1500:1600:2", "did you mean 'vehicle'"),
    ("vehicle=1:2:2", "is a section"),
    ("cycle.name=1:2:2", "is not a numeric key"),
    ("regen.enabled=0:1:2", "is not a numeric key"),
    ("requirements.soc_min=0.1:1.5:3", "requirements.soc_min: must be"),
    ("variables.battery_capacity_kwh=0:100:3", "must be positive"),
])
def test_malformed_vary_exits_2_with_one_line(spec, message, capsys):
    assert main(["sweep", str(ZOE), "--vary", spec]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("evopt: error: --vary") and message in err, err


def test_other_bad_sweep_inputs_exit_2(capsys, tmp_path):
    cases = [
        ["--vary", "costs.motor_eur_per_kw=500:600:2", "--vary", "costs.motor_eur_per_kw=1:2:2"],
        ["--vary", "variables.payload_kg=0:600:2", "--set", "variables.payload_kg=300"],
        ["--vary", "variables.payload_kg=0:600:2", "--vary", "variables.battery_capacity_kwh=60:70:2",
         "--vary", "variables.peak_power_kw=100:120:2"],
        ["--vary", "costs.motor_eur_per_kw=500:600:2", "--resume"],
        ["--vary", "costs.motor_eur_per_kw=500:600:2", "--workers", "0"],
    ]
    for extra in cases:
        assert main(["sweep", str(ZOE), *extra]) == 2, extra
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and err.startswith("evopt: error:"), err


def test_missing_dask_is_a_clear_input_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(InputError, match=r"pip install 'evopt-sizing\[dask\]'"):
        run_sweep(load_problem(ZOE), {"costs.motor_eur_per_kw": [500.0]}, ["penalty"], scheduler="local")


def test_progress_bar_when_asked_and_only_on_a_terminal(monkeypatch, capsys):
    # tqdm's convention (disable=None): a bar on a terminal or in a notebook, never in a log file
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for progress, stream, shown in ((False, Terminal(), False), (True, io.StringIO(), False), (True, Terminal(), True)):
        monkeypatch.setattr(sys, "stderr", stream)
        run_sweep(load_problem(ZOE), {"costs.motor_eur_per_kw": [500.0, 600.0]}, ["penalty"], progress=progress)
        assert ("2/2" in stream.getvalue()) is shown
    for stream, shown in ((io.StringIO(), False), (Terminal(), True)):  # the CLI: a bar on a terminal only
        monkeypatch.setattr(sys, "stderr", stream)
        assert main(["sweep", str(ZOE), "--vary", "costs.motor_eur_per_kw=500:600:2", "--formulation", "penalty"]) == 0
        assert ("2/2" in stream.getvalue()) is shown


def test_parse_vary_is_linspace():
    key, values = parse_vary(" costs.battery_eur_per_kwh = 100 : 150 : 6 ")
    assert key == "costs.battery_eur_per_kwh"
    np.testing.assert_array_equal(values, np.linspace(100, 150, 6))
    assert list(parse_vary("variables.payload_kg=300:300:1")[1]) == [300.0]
