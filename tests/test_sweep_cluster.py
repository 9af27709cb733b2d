"""Sweeps against a real Dask scheduler and worker processes on 127.0.0.1, and Ctrl-C while a
process pool starts (slow: each starts processes).

Expected values: the serial run of the same sweep, bit for bit (the file text), and every
point exactly once after a kill and ``--resume``.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from evopt import load_problem
from evopt.studies.sweep import read_rows, run_sweep

from .conftest import ROOT, ZOE

pytestmark = pytest.mark.slow
SPECS = ["--vary", "requirements.range_min_km=240:400:6", "--vary", "costs.battery_eur_per_kwh=80:180:8"]
VARY = {"requirements.range_min_km": np.linspace(240, 400, 6), "costs.battery_eur_per_kwh": np.linspace(80, 180, 8)}


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def serial_text(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "serial.csv"
    assert subprocess.run(_sweep("--out", str(out), "--chain", "4"), cwd=ROOT).returncode == 0
    return out.read_text()


def _sweep(*args):
    return [sys.executable, "-m", "evopt", "sweep", str(ZOE), *SPECS, "--formulation", "constrained", *args]


class Cluster:
    """``dask scheduler`` and ``dask worker --nworkers 2 --nthreads 1`` processes."""

    def __init__(self, tmp_path):
        self.address = f"tcp://127.0.0.1:{_port()}"
        log = open(tmp_path / "dask.log", "ab")
        py = [sys.executable, "-m", "dask"]
        self.scheduler = subprocess.Popen([*py, "scheduler", "--host", "127.0.0.1", "--port", self.address.rsplit(":", 1)[1],
                                           "--no-dashboard"], stdout=log, stderr=log, start_new_session=True)
        self.workers = subprocess.Popen([*py, "worker", self.address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                                        stdout=log, stderr=log, start_new_session=True, cwd=ROOT)
        import distributed

        self.client = distributed.Client(self.address, timeout="60s")
        self.client.wait_for_workers(2, timeout=120)

    def worker_pids(self) -> list[int]:
        return sorted(self.client.run(os.getpid).values())

    def close(self):
        self.client.close()
        for p in (self.workers, self.scheduler):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                try:
                    p.wait(30)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()


@pytest.fixture
def cluster(tmp_path):
    pytest.importorskip("distributed")
    c = Cluster(tmp_path)
    yield c
    c.close()


def _wait_rows(path, n, proc, timeout=180):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if path.read_bytes().count(b"\n") > n:
                return
        except FileNotFoundError:
            pass
        time.sleep(0.01)
    raise AssertionError(f"no {n} rows in {path} (exit {proc.poll()})")


def test_real_scheduler_survives_a_killed_worker_and_gives_the_serial_rows(cluster, serial_text, tmp_path):
    out = tmp_path / "dask.csv"
    proc = subprocess.Popen(_sweep("--out", str(out), "--chain", "4", "--chunk", "4", "--scheduler", cluster.address),
                            cwd=ROOT, stderr=subprocess.PIPE)
    _wait_rows(tmp_path / ".dask.csv.partial", 8, proc)
    os.kill(cluster.worker_pids()[0], signal.SIGKILL)  # its chunk is run again elsewhere
    assert proc.wait(300) == 0, proc.stderr.read().decode()
    assert out.read_text() == serial_text


def test_sigterm_of_the_client_then_resume_gives_every_point_once(cluster, serial_text, tmp_path):
    out = tmp_path / "dask.csv"
    argv = _sweep("--out", str(out), "--chain", "4", "--chunk", "4", "--scheduler", cluster.address)
    proc = subprocess.Popen(argv, cwd=ROOT, stderr=subprocess.PIPE)
    _wait_rows(tmp_path / ".dask.csv.partial", 8, proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(120) == 143
    assert not out.exists()
    done = read_rows(tmp_path / ".dask.csv.partial")[1]
    assert 8 <= len(done) < 48
    assert subprocess.run([*argv, "--resume"], cwd=ROOT).returncode == 0
    rows = read_rows(out)[1]
    assert sorted(r["point"] for r in rows) == list(range(48))
    assert out.read_text() == serial_text


def test_a_scheduler_that_goes_away_keeps_the_rows_and_exits_4(cluster, serial_text, tmp_path):
    out = tmp_path / "lost.csv"
    proc = subprocess.Popen(_sweep("--out", str(out), "--chain", "4", "--chunk", "4", "--scheduler", cluster.address),
                            cwd=ROOT, stderr=subprocess.PIPE)
    _wait_rows(tmp_path / ".lost.csv.partial", 8, proc)
    os.killpg(cluster.scheduler.pid, signal.SIGKILL)
    assert proc.wait(120) == 4
    err = proc.stderr.read().decode().strip().splitlines()
    assert len(err) == 1 and "went away" in err[0] and "--resume" in err[0], err
    kept = read_rows(tmp_path / ".lost.csv.partial")[1]
    assert len(kept) >= 8
    assert subprocess.run(_sweep("--out", str(out), "--chain", "4", "--resume"), cwd=ROOT).returncode == 0
    assert out.read_text() == serial_text


def _children(pid: int) -> list[int]:
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        kids.append(int(entry))
            except (OSError, ValueError, IndexError):
                continue
    return kids


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="finds the pool's processes in /proc")
@pytest.mark.parametrize("delay_s", [0.0, 0.2, 0.5])
def test_ctrl_c_while_the_pool_starts_is_exit_130_without_a_traceback(tmp_path, delay_s):
    proc = subprocess.Popen(_sweep("--out", str(tmp_path / "c.csv"), "--workers", "2"), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while not _children(proc.pid) and time.monotonic() < deadline:  # the pool's first process
        time.sleep(0.001)
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
    assert proc.wait(60) == 130
    time.sleep(2)  # a worker dying late would still write to the inherited stderr
    err = proc.stderr.read().decode()
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "evopt: interrupted", err


def test_serial_api_equals_the_command_line(serial_text, tmp_path):
    out = tmp_path / "api.csv"
    run_sweep(load_problem(ZOE), VARY, ["constrained"], chain=4, out=out)
    assert out.read_text() == serial_text
