"""Adversarial outputs, third pass: locks, protected inputs, resume records, a damaged results
folder for ``--report-only``, figures and long paths.

Each case asserts the exit code and the one line, and that nothing outside the run's output
changed: every file of the folder is hashed before and after, and no lock, temporary or backup
file is left behind.
"""

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import evopt
from evopt import InputError
from evopt.atomic import NAME_MAX, all_or_nothing, hidden_sibling, lock_path, output_lock, write_text
from evopt.cli import main
from evopt.report.figures import MAX_PIXELS, FigureFormat, figure, save

from .conftest import ROOT, ZOE

FIXTURE = ROOT / "tests" / "fixtures" / "results"
SWEEP = ["sweep", str(ZOE), "--vary", "costs.motor_eur_per_kw=500:600:2", "--formulation", "penalty", "--solver", "ipopt"]


def _one_line_error(capsys, *fragments):
    err = capsys.readouterr().err.strip()
    lines = [ln for ln in err.splitlines() if not ln.startswith(("evopt: warning:", "evopt reproduce:"))]  # progress
    assert len(lines) == 1 and lines[0].startswith("evopt: error:") and "Traceback" not in err, err
    for f in fragments:
        assert f in lines[0], err
    return lines[0]


def _tree(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (symbolic links as their targets' names) -> its hash."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[str(p.relative_to(folder))] = "-> " + os.readlink(p)
        elif p.is_file():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob(".*") if p.name.endswith((".lock", ".tmp", ".backup"))]


def _hold_lock(path: Path) -> subprocess.Popen:
    """Another process that holds the output lock of ``path`` until its stdin closes."""
    code = f"import sys; from evopt.atomic import output_lock\nwith output_lock({str(path)!r}):\n print('held', flush=True); sys.stdin.read()"
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


# -- locks -----------------------------------------------------------------------------------
def test_a_lock_is_never_followed_through_a_symlink(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    lock_path(tmp_path / "out.csv").symlink_to(victim)
    assert main(SWEEP + ["--out", str(tmp_path / "out.csv")]) == 2
    _one_line_error(capsys, "lock file", "symbolic link")
    assert victim.read_text() == "precious\n" and not (tmp_path / "out.csv").exists()


def test_a_dangling_symlink_lock_creates_nothing(tmp_path, capsys):
    lock_path(tmp_path / "out.csv").symlink_to(tmp_path / "created_through_the_link")
    assert main(SWEEP + ["--out", str(tmp_path / "out.csv")]) == 2
    _one_line_error(capsys, "symbolic link")
    assert not (tmp_path / "created_through_the_link").exists()


def test_writes_leave_no_lock_files(tmp_path, capsys):
    assert main(SWEEP + ["--out", str(tmp_path / "s.csv")]) == 0
    assert main(["simulate", str(ZOE), "--p-max-kw", "110", "--plot", str(tmp_path / "p.png")]) == 0
    assert _leftovers(tmp_path) == [] and sorted(p.name for p in tmp_path.iterdir()) == [".s.csv.run.json", "p.png", "s.csv"]


def test_a_plot_respects_the_lock_of_its_file(tmp_path, capsys):
    plot = tmp_path / "p.png"
    holder = _hold_lock(plot)
    try:
        assert main(["simulate", str(ZOE), "--p-max-kw", "110", "--plot", str(plot)]) == 2
    finally:
        holder.communicate(timeout=30)
    _one_line_error(capsys, "is being written by evopt (pid")
    assert not plot.exists()


def test_a_lock_is_reentrant_in_one_thread_only(tmp_path):
    out = tmp_path / "x.txt"
    with output_lock(out):
        write_text(out, "inside\n")  # the run's own write inside its lock
        assert lock_path(out).exists()
    assert out.read_text() == "inside\n" and not lock_path(out).exists()


def test_hidden_siblings_of_the_longest_name_are_legal(tmp_path):
    name = "n" * NAME_MAX
    for suffix in (".lock", ".partial", ".run.json", ".backup"):
        sibling = hidden_sibling(tmp_path / name, suffix)
        assert len(os.fsencode(sibling.name)) <= NAME_MAX and sibling.name.endswith(suffix) and sibling.parent == tmp_path
    assert hidden_sibling(tmp_path / "a", ".lock").name == ".a.lock"  # short names keep the readable form
    assert hidden_sibling(tmp_path / name, ".lock") != hidden_sibling(tmp_path / (name[:-1] + "m"), ".lock")


# -- inputs are protected --------------------------------------------------------------------
def test_out_onto_the_solver_file_is_refused(tmp_path, capsys):
    solver = tmp_path / "mine.toml"
    solver.write_text('strategy = "direct"\n[direct]\nmax_evaluations = 50\n')
    before = _tree(tmp_path)
    assert main(SWEEP[:-2] + ["--solver", str(solver), "--out", str(solver)]) == 2
    _one_line_error(capsys, "is an input of this run")
    assert _tree(tmp_path) == before


def test_outputs_onto_a_cycle_file_are_refused(tmp_path, capsys):
    cycle = tmp_path / "c.csv"
    cycle.write_text("time_s,speed_kmh\n0,0\n1,20\n2,30\n3,0\n")
    before = _tree(tmp_path)
    given = ["--set", f"cycle.file={cycle}"]
    assert main(SWEEP + given + ["--out", str(cycle)]) == 2
    _one_line_error(capsys, "is an input of this run")
    assert main(["simulate", str(ZOE), "--p-max-kw", "110", *given, "--plot", str(tmp_path / "C.csv")]) == 2
    _one_line_error(capsys)  # not a figure suffix
    assert _tree(tmp_path) == before


def test_a_plot_onto_the_problem_file_is_refused(tmp_path, capsys):
    problem = tmp_path / "zoe.pdf"  # a problem file may have any name
    problem.write_text(ZOE.read_text())
    before = _tree(tmp_path)
    assert main(["simulate", str(problem), "--p-max-kw", "110", "--plot", str(problem)]) == 2
    _one_line_error(capsys, "is an input of this run")
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("record", ids=range(8), argvalues=["NaN", "[]", '{"problem": NaN}', '{"problem": 1, "solver": {}}', "\x00\xff", "",
                                    '{"problem": {}, "solver": {}, "cycles_sha256": "", "formulations": [],'
                                    ' "grid": {}, "chain": Infinity}', "[" * 100000])
def test_a_damaged_resume_record_is_one_line(tmp_path, capsys, record):
    out = tmp_path / "s.csv"
    assert main(SWEEP + ["--out", str(out)]) == 0
    capsys.readouterr()
    (tmp_path / ".s.csv.run.json").write_text(record, encoding="utf-8", errors="surrogateescape")
    before = _tree(tmp_path)
    assert main(SWEEP + ["--out", str(out), "--resume"]) == 2
    _one_line_error(capsys, "unreadable record of the run")
    assert _tree(tmp_path) == before and _leftovers(tmp_path) == []


def test_a_resume_row_with_nan_is_one_line(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(SWEEP + ["--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text().splitlines()
    cells = lines[1].split(",")
    cells[1] = "nan"  # the varied value of point 0
    out.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    assert main(SWEEP + ["--out", str(out), "--resume"]) == 2
    _one_line_error(capsys, "costs.motor_eur_per_kw", "point 0 has nan")


# -- report-only on a damaged results folder --------------------------------------------------
def _damage_truncated(d):
    p = d / "payload_sweep.csv"
    p.write_bytes(p.read_bytes()[:-40])


def _damage_binary(d):
    p = d / "capacity_sweep.csv"
    data = p.read_bytes()
    p.write_bytes(data[:300] + bytes(range(128, 256)) + data[300:])


def _damage_nul(d):
    p = d / "shadow_prices.csv"
    data = p.read_bytes()
    p.write_bytes(data[:200] + b"\x00" + data[200:])


def _damage_column(d):
    p = d / "paper_facts.csv"
    p.write_text(p.read_text().replace("problem", "vehicle_name", 1))


def _damage_fields(d):
    p = d / "run.csv"
    lines = p.read_text().splitlines()
    p.write_text("\n".join([lines[0], lines[1] + ",extra", *lines[2:]]) + "\n")


def _damage_empty(d):
    (d / "ext_checks.csv").write_text("")


@pytest.mark.parametrize("damage,fragment", [
    (_damage_truncated, "payload_sweep.csv:"), (_damage_binary, "capacity_sweep.csv:"),
    (_damage_nul, "shadow_prices.csv:"), (_damage_column, "paper_facts.csv:2: problem: no such column"),
    (_damage_fields, "run.csv:2:"), (_damage_empty, "ext_checks.csv: is empty"),
])
def test_report_only_on_a_damaged_csv_is_one_line_and_rewrites_nothing(tmp_path, capsys, damage, fragment):
    results = tmp_path / "results"
    shutil.copytree(FIXTURE, results)
    damage(results)
    before = _tree(tmp_path)
    assert main(["reproduce", "--report-only", "--out", str(results)]) == 2
    _one_line_error(capsys, fragment)
    assert _tree(tmp_path) == before and _leftovers(tmp_path) == []


def test_report_only_on_a_missing_folder_creates_nothing(tmp_path, capsys):
    assert main(["reproduce", "--report-only", "--out", str(tmp_path / "none")]) == 2
    _one_line_error(capsys, "missing")
    assert list(tmp_path.iterdir()) == []  # no empty folder, no lock


def test_all_or_nothing_puts_every_file_back(tmp_path):
    kept, created = tmp_path / "kept.md", tmp_path / "new.md"
    kept.write_text("old\n")
    with pytest.raises(InputError):
        with all_or_nothing():
            write_text(kept, "new\n")
            write_text(created, "new\n")
            assert kept.read_text() == "new\n"  # the block reads its own writes
            raise InputError("x.csv:3", "col", "damaged")
    assert kept.read_text() == "old\n" and not created.exists() and _leftovers(tmp_path) == []
    with all_or_nothing():
        write_text(kept, "new\n")
    assert kept.read_text() == "new\n" and _leftovers(tmp_path) == []


# -- figures ---------------------------------------------------------------------------------
def test_an_upper_case_suffix_is_written_as_given(tmp_path, capsys):
    target = tmp_path / "target.txt"
    target.write_text("kept\n")
    (tmp_path / "x.png").symlink_to(target)
    assert main(["simulate", str(ZOE), "--p-max-kw", "110", "--plot", str(tmp_path / "x.PNG")]) == 0
    assert (tmp_path / "x.png").is_symlink() and target.read_text() == "kept\n"
    assert (tmp_path / "x.PNG").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("dpi", ["2400", "100000", "5", "0", "-3"])
def test_a_resolution_beyond_the_pixel_cap_is_refused_before_any_work(tmp_path, capsys, dpi):
    assert main(["simulate", str(ZOE), "--p-max-kw", "110", "--plot", str(tmp_path / "p.png"), "--dpi", dpi]) == 2
    _one_line_error(capsys, "--dpi")
    assert list(tmp_path.iterdir()) == []
    assert main(["reproduce", "--report-only", "--out", str(tmp_path / "r"), "--dpi", dpi]) == 2
    _one_line_error(capsys, "--dpi")


def test_every_figure_is_capped_by_its_own_pixels(tmp_path):
    # 40 million pixels: a 9 x 7.5 in figure reaches them at 769 dpi, the reports' 15 x 8 in at 577
    assert FigureFormat("png", 769, 9 * 7.5).dpi == 769
    with pytest.raises(InputError, match="must be within 10 and 577"):
        FigureFormat("png", 600)
    fig, _ = figure(figsize=(40, 40))
    with pytest.raises(InputError, match=f"at most {MAX_PIXELS:,}"):
        save(fig, FigureFormat("png", 200, 1).target(tmp_path / "big.png"))
    assert list(tmp_path.iterdir()) == []


# -- paths -----------------------------------------------------------------------------------
LONG = "d/" * 2100 + "x"  # 4,201 characters


@pytest.mark.parametrize("argv", [
    ["solve", LONG], ["simulate", "p" * 300, "--p-max-kw", "110"], ["solve", str(ZOE), "--solver", LONG],
    SWEEP + ["--out", LONG], SWEEP + ["--out", "o" * 256 + ".csv"],
    ["simulate", str(ZOE), "--p-max-kw", "110", "--plot", LONG + ".png"],
    ["compare", str(ZOE), "--out", LONG], ["reproduce", "--report-only", "--out", LONG],
    ["solve", str(ZOE), "--set", f"cycle.file={LONG}.csv"],
])
def test_paths_too_long_for_the_system_are_one_line(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    line = _one_line_error(capsys)
    assert len(line) < 600  # the path is shortened in the message
    assert list(tmp_path.iterdir()) == []


def test_the_longest_legal_output_name_works_and_resumes(tmp_path, capsys):
    out = tmp_path / ("r" * (NAME_MAX - 4) + ".csv")
    assert main(SWEEP + ["--out", str(out)]) == 0
    assert main(SWEEP + ["--out", str(out), "--resume"]) == 0
    assert out.is_file() and _leftovers(tmp_path) == []


@pytest.mark.parametrize("shadow", ["folder", "file"])
def test_a_shipped_name_wins_over_the_working_directory_and_says_so(tmp_path, capsys, monkeypatch, shadow):
    monkeypatch.chdir(tmp_path)
    local = tmp_path / "renault_zoe"
    local.mkdir() if shadow == "folder" else local.write_text(ZOE.read_text().replace("paper baseline", "local copy"))
    assert main(["simulate", "renault_zoe", "--p-max-kw", "110", "--json"]) == 0
    captured = capsys.readouterr()
    assert "paper baseline" in captured.out
    assert "evopt: warning: 'renault_zoe' is the shipped problem file" in captured.err and "./renault_zoe" in captured.err
    if shadow == "file":
        assert main(["simulate", "./renault_zoe", "--p-max-kw", "110", "--json"]) == 0
        assert "local copy" in capsys.readouterr().out  # ./NAME reads the local file
        assert evopt.load_problem("./renault_zoe").spec.name.endswith("local copy")


def test_no_output_replaces_a_file_the_run_read(tmp_path, capsys):
    # the comparison's own CSV name is the problem's cycle file: compare must not write over it
    (tmp_path / "comparison_zoe.csv").write_text("time_s,speed_kmh\n0,0\n1,20\n2,30\n3,20\n4,0\n")
    (tmp_path / "zoe.toml").write_text(ZOE.read_text().replace('name = "wltc_class3b"', 'file = "comparison_zoe.csv"'))
    before = _tree(tmp_path)
    assert main(["compare", str(tmp_path / "zoe.toml"), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "comparison_zoe.csv", "is an input of this run")
    assert _tree(tmp_path) == before and _leftovers(tmp_path) == []


def test_the_api_protects_what_it_read_until_a_new_run(tmp_path):
    from evopt.atomic import forget_inputs

    problem = tmp_path / "zoe.toml"
    problem.write_text(ZOE.read_text())
    evopt.load_problem(problem)
    with pytest.raises(InputError, match="is an input of this run"):
        write_text(problem, "overwritten\n")
    assert problem.read_text() == ZOE.read_text()
    forget_inputs()
    write_text(problem, "rewritten on purpose\n")  # a new run may write it
    assert problem.read_text() == "rewritten on purpose\n"
