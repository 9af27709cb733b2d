"""Adversarial use: outputs that must not be lost or mixed, extreme values, limits, interrupts.

Each case asserts the exit code, the one line (or the exception message), and that nothing
outside the run's output changed (the problem file, a previous result, a device).
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import evopt
from evopt import InputError
from evopt.cli import main

from .conftest import ZOE

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ["sweep", str(ZOE), "--vary", "costs.motor_eur_per_kw=500:600:2", "--formulation", "penalty"]


def _one_line_error(capsys, *fragments):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("evopt: error:") and "Traceback" not in err, err
    for f in fragments:
        assert f in err, err


def _copy_problem(tmp_path) -> Path:
    path = tmp_path / "zoe.toml"
    path.write_text(ZOE.read_text())
    return path


# -- outputs ---------------------------------------------------------------------------------
def test_out_onto_the_problem_file_is_refused(tmp_path, capsys):
    problem = _copy_problem(tmp_path)
    before = problem.read_text()
    assert main(["sweep", str(problem), "--vary", "costs.motor_eur_per_kw=500:600:2", "--out", str(problem)]) == 2
    _one_line_error(capsys, "is an input of this run")
    assert problem.read_text() == before


@pytest.mark.parametrize("make,fragment", [
    (lambda d: d, "is a directory"),
    (lambda d: Path("/dev/null"), "not a regular file"),
    (lambda d: (d / "file.txt").write_text("x") and d / "file.txt" / "out.csv", "is a file, not a folder"),
    (lambda d: d / "missing" / "out.csv", "does not exist"),
])
def test_bad_sweep_outputs_are_one_line(tmp_path, capsys, make, fragment):
    out = make(tmp_path)
    assert main(SWEEP + ["--out", str(out)]) == 2
    _one_line_error(capsys, fragment)
    assert Path("/dev/null").is_char_device()  # never replaced by a regular file


def test_a_symlink_output_is_refused(tmp_path, capsys):
    target = tmp_path / "target.csv"
    target.write_text("kept\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    assert main(SWEEP + ["--out", str(link)]) == 2
    _one_line_error(capsys, "symbolic link")
    assert target.read_text() == "kept\n" and link.is_symlink()


@pytest.mark.parametrize("argv", [
    ["compare", str(ZOE), "--out"], ["reproduce", "--report-only", "--out"],
    ["simulate", str(ZOE), "--e-bat-kwh", "52", "--p-max-kw", "110", "--m-load-kg", "114", "--plot"],
])
def test_every_writing_command_checks_its_output(tmp_path, capsys, argv):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    target = blocker / ("fig.png" if "--plot" in argv else "out")
    assert main(argv + [str(target)]) == 2
    _one_line_error(capsys)


def test_unreachable_scheduler_keeps_an_earlier_result(tmp_path, capsys):
    out = tmp_path / "results.csv"
    assert main(SWEEP + ["--out", str(out)]) == 0
    before = out.read_text()
    capsys.readouterr()
    assert main(SWEEP + ["--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    _one_line_error(capsys)
    assert out.read_text() == before


def _hold_lock(path: Path) -> subprocess.Popen:
    """Another process that holds the output lock of ``path`` until its stdin closes."""
    code = f"import sys; from evopt.atomic import output_lock\nwith output_lock({str(path)!r}):\n print('held', flush=True); sys.stdin.read()"
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_writer_is_stopped(tmp_path, capsys):
    out = tmp_path / "busy.csv"
    holder = _hold_lock(out)
    try:
        assert main(SWEEP + ["--out", str(out)]) == 2
    finally:
        holder.communicate(timeout=30)
    _one_line_error(capsys, "is being written by evopt (pid")
    assert not out.exists()
    assert main(SWEEP + ["--out", str(out)]) == 0 and out.exists()  # released: the next writer goes ahead
    assert sorted(p.name for p in tmp_path.iterdir()) == [".busy.csv.run.json", "busy.csv"]  # the resume record; no lock


# -- resume fingerprint ----------------------------------------------------------------------
def _interrupted_sweep(problem_path, out, after: int):
    seen = []

    def stop(row):
        seen.append(row)
        if len(seen) == after:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evopt.run_sweep(evopt.load_problem(problem_path), {"costs.motor_eur_per_kw": [500.0, 550.0, 600.0, 650.0]},
                        ["penalty"], out=out, callback=stop, chain=2)


def test_resume_refuses_a_changed_problem_and_resumes_the_same(tmp_path):
    problem = _copy_problem(tmp_path)
    out = tmp_path / "s.csv"
    _interrupted_sweep(problem, out, after=2)
    assert not out.exists() and (tmp_path / ".s.csv.partial").exists()
    problem.write_text(problem.read_text().replace("battery_eur_per_kwh = 120.0", "battery_eur_per_kwh = 200.0"))
    with pytest.raises(InputError, match=r"problem costs.battery_eur_per_kwh: is 120.0 in the run that wrote the file, 200.0"):
        evopt.run_sweep(evopt.load_problem(problem), {"costs.motor_eur_per_kw": [500.0, 550.0, 600.0, 650.0]},
                        ["penalty"], out=out, resume=True, chain=2)
    problem.write_text(ZOE.read_text())
    solved = []
    rows = evopt.run_sweep(evopt.load_problem(problem), {"costs.motor_eur_per_kw": [500.0, 550.0, 600.0, 650.0]},
                           ["penalty"], out=out, resume=True, chain=2, callback=solved.append)
    assert [r["point"] for r in rows] == [0, 1, 2, 3] and len(solved) == 2  # every point once, two solved now
    assert not (tmp_path / ".s.csv.partial").exists()


# -- numbers and limits ----------------------------------------------------------------------
@pytest.mark.parametrize("override,fragment", [
    ("vehicle.wheel_radius_m=1e-300", "vehicle.wheel_radius_m: must be >= 0.05"),
    ("requirements.perf_speed_kmh=1e308", "must be at most 1000"),
    ("vehicle.curb_mass_kg=1e308", "must be at most 100000"),
    ("variables.battery_capacity_kwh=[50, 1e308]", "must be at most 10000"),
    ("powertrain.aux_power_w=1e308", "must be at most 1e+06"),
    ('cycle.mix=[{name="udds", weight=1e308}, {name="hwfet", weight=1e308}]', "must be at most 1e+06"),
    ("cycle.mix=" + "[" * 60 + "]" * 60, "nested more than 10 deep"),
])
def test_extreme_values_are_input_errors(capsys, override, fragment):
    assert main(["solve", str(ZOE), "--json", "--set", override]) == 2
    _one_line_error(capsys, fragment)


@pytest.mark.parametrize("rows,fragment", [
    ("0,0\n1,1e-320\n2,0\n", "at least 1 m"),
    ("0,0\n1e-300,10\n2,0\n", "a time step of 1e-300 s"),
    ("0,0\n1,1e6\n2,0\n", "at most 1000 km/h"),
])
def test_cycles_whose_physics_vanishes_or_overflows(tmp_path, capsys, rows, fragment):
    (tmp_path / "c.csv").write_text("time_s,speed_kmh\n" + rows)
    assert main(["simulate", str(ZOE), "--set", f"cycle.file={tmp_path / 'c.csv'}", "--json"]) == 2
    _one_line_error(capsys, fragment)


@pytest.mark.parametrize("text,fragment", [
    ('strategy = "ipopt"\n[ipopt]\nwidths_w = []\n', "needs at least 1 value"),
    ('strategy = "grid"\n[grid]\npoints_per_axis = 100000\n', "must be at most 1000"),
    ('strategy = "ipopt"\n[ipopt]\nstarts = 1e9\n', "must be an integer"),
    ('strategy = "ipopt"\n[ipopt]\nmax_iter = 2147483648\n', "must be at most 100000"),
    ('strategy = "ipopt"\n[ipopt]\nmax_iter = 4294967296\n', "must be at most 100000"),
    ('strategy = "grid"\n[grid]\nmax_points = 100000000\n', "must be at most 1e+07"),
])
def test_solver_options_have_limits(tmp_path, capsys, text, fragment):
    (tmp_path / "s.toml").write_text(text)
    assert main(["solve", str(ZOE), "--solver", str(tmp_path / "s.toml")]) == 2
    _one_line_error(capsys, fragment)


def test_ipopt_printing_never_reaches_stdout(tmp_path):
    (tmp_path / "s.toml").write_text('strategy = "ipopt"\n[ipopt]\nprint_level = 5\n')
    done = subprocess.run([sys.executable, "-m", "evopt", "solve", str(ZOE), "--solver", str(tmp_path / "s.toml"), "--json"],
                          capture_output=True, text=True)
    assert done.returncode == 0 and json.loads(done.stdout)["status"] == "optimal"
    assert "Ipopt" in done.stderr  # its banner went to stderr


def test_huge_sweeps_are_refused(capsys):
    assert main(["sweep", str(ZOE), "--vary", "variables.payload_kg=0:1:1000000000"]) == 2
    _one_line_error(capsys, "at most 1,000,000 points")


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"non-strict JSON token {name}")

    return json.loads(text, parse_constant=refuse)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mass=st.floats(500, 1e5), aux=st.floats(0, 1e6), drag=st.floats(0.05, 5), e=st.floats(1, 1e4), p=st.floats(1, 1e5))
def test_json_is_always_strict(capsys, mass, aux, drag, e, p):
    code = main(["simulate", str(ZOE), "--json", "--set", f"vehicle.curb_mass_kg={mass!r}", "--set",
                 f"vehicle.battery_mass_kg={mass / 5!r}", "--set", f"powertrain.aux_power_w={aux!r}",
                 "--set", f"vehicle.drag_coefficient={drag!r}", "--e-bat-kwh", repr(e), "--p-max-kw", repr(p),
                 "--m-load-kg", "0"])
    out = _strict(capsys.readouterr().out)
    assert code in (0, 2)
    assert all(v is None or math.isfinite(v) for v in out.values() if isinstance(v, float))


# -- interrupts ------------------------------------------------------------------------------
@pytest.mark.parametrize("sig,code,word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_signals_end_reproduce_with_their_codes(tmp_path, sig, code, word):
    proc = subprocess.Popen([sys.executable, "-m", "evopt", "reproduce", "--fast", "--out", str(tmp_path / "r")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True, text=True)
    time.sleep(4)
    assert proc.poll() is None
    os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)
    rc = proc.wait(timeout=60)
    err = proc.stderr.read()
    assert rc == code and err.strip().splitlines()[-1] == f"evopt: {word}", err[-2000:]


def test_a_problem_error_in_a_worker_is_one_line(tmp_path):
    # every process (the workers too) loads this sitecustomize, which breaks the Zoe's problem file
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(
        "import evopt.studies.paper as paper\n"
        "from evopt.errors import InputError\n"
        "def broken(path, overrides=None):\n"
        "    raise InputError(f'{path}:9', 'vehicle.curb_mass_kg', 'must be positive (> 0), got -1')\n"
        "paper.load_problem = broken\n")
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([sys.executable, "-m", "evopt", "reproduce", "--fast", "--jobs", "2", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 2, done.stderr[-2000:]
    lines = [ln for ln in done.stderr.splitlines() if not ln.startswith("evopt reproduce:")]  # progress lines
    assert lines == [lines[0]] and lines[0].startswith("evopt: error:") and "vehicle.curb_mass_kg: must be positive" in lines[0]
