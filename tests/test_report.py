"""The report layer on small fixture CSVs (tests/fixtures/results: a shrunk ``evopt reproduce
--fast`` output, CSV inputs only): every report and figure is built from the files alone,
``--report-only`` rebuilds them identically, and a missing file is one line with exit 2."""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from evopt.cli import main
from evopt.report import extensions as ext_report
from evopt.report.comparison import comparison_markdown
from evopt.report.paper import write_reports
from evopt.report.reading import read_csv, result_view

FIXTURE = Path(__file__).parent / "fixtures" / "results"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture()
def results(tmp_path):
    out = tmp_path / "results"
    shutil.copytree(FIXTURE, out)
    return out


def test_reports_and_figures_from_the_csvs_alone(results):
    written = write_reports(results)
    names = {p.relative_to(results).as_posix() for p in written}
    for name in ("README.md", "paper_reproduction.md", "paper_reproduction.csv", "paper_claims.csv", "comparison.md",
                 "comparison_renault_zoe.md", "comparison_tesla_model3.md", "extensions.md"):
        assert name in names, name
    pngs = [p for p in written if p.suffix == ".png"]
    assert len(pngs) == 12 + 3 + 5  # the paper's Figs. 2-12 (Fig. 2 for both), the study figures, the extensions'
    assert all(p.read_bytes()[:8] == PNG for p in pngs)
    md = (results / "paper_reproduction.md").read_text()
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (results / link).is_file(), link
    index = (results / "README.md").read_text()
    for path in results.rglob("*"):
        if path.is_file() and path.name != "README.md":
            assert f"({path.relative_to(results).as_posix()})" in index, path
    assert "68,940 EUR > 17,246 EUR" in md  # computed from the facts: 120 x 52 + 570 x 110
    assert re.search(r"Verdict on the paper's Section 5 claim.*\*\*(supported|not supported)\*\*", md)
    assert "--fast (reduced grids and sweeps)" in md  # run.csv says fast


def test_reports_are_deterministic(results, tmp_path):
    write_reports(results)
    first = {p: p.read_bytes() for p in results.rglob("*") if p.suffix in (".md", ".png")}
    write_reports(results)
    assert {p: p.read_bytes() for p in first} == first


def test_report_only_command(results, capsys):
    assert main(["reproduce", "--report-only", "--out", str(results)]) == 0
    assert (results / "paper_reproduction.md").is_file()
    assert "figures and reports from the CSVs" in capsys.readouterr().err
    assert not (results / "timings.csv").exists()  # nothing was timed: nothing was solved


@pytest.mark.parametrize("name", ["paper_facts.csv", "data/traces_tesla_model3.csv", "ext_checks.csv"])
def test_report_only_with_a_missing_file_exits_2_in_one_line(results, name):
    (results / name).unlink()
    r = subprocess.run([sys.executable, "-m", "evopt.cli", "reproduce", "--report-only", "--out", str(results)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and name in r.stderr and "Traceback" not in r.stderr
    assert not (results / "paper_reproduction.md").exists()  # checked before anything is written


def test_report_only_takes_no_solver_options(results):
    assert main(["reproduce", "--report-only", "--fast", "--out", str(results)]) == 2


def test_comparison_from_its_rows():
    rows = read_csv(FIXTURE / "comparison_renault_zoe.csv", ("message", "status", "solver_status"))
    text = comparison_markdown(rows)
    assert text.startswith("# Formulation comparison\n\n## Renault Zoe, paper baseline: formulations and solver strategies")
    constrained = result_view(next(r for r in rows if r["solver"] == "direct_ipopt" and r["formulation"] == "constrained"))
    assert f"Its range multiplier is {constrained.constraints['range'].multiplier:,.2f} EUR per km" in text
    assert re.search(r"^\| direct +\| penalty +\|", text, re.M)


def test_extensions_report_for_one_car(results):
    """The extensions' report takes its cars from the tables: a table of the Zoe (and the van) only."""
    for name in ext_report.TABLES:
        path = results / name
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        keep = [r for r in rows if r.get("car", "zoe") in ("zoe", "van") and "tesla" not in r.get("key", "")]
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(keep)
    ext_report.write_report(results, fast=True)
    text = (results / "extensions.md").read_text()
    assert "Tesla" not in text and "### Pareto fronts" in text and "### Checks" in text
    assert (results / "figures" / "ext_pareto_zoe.png").read_bytes()[:8] == PNG
    assert not (results / "figures" / "ext_pareto_tesla.png").exists()
    assert [p.name for p in ext_report.figure_paths(results)] == sorted(
        ["ext_multicycle.png", "ext_pareto_zoe.png", "ext_regen.png", "ext_van_payload.png"])


def test_typed_values_round_trip():
    from evopt.report.reading import nested, value

    assert [value(t) for t in ("", "True", "3", "0.1")] == [None, True, 3, 0.1] and value("nan") != value("nan")
    assert value("inf") == float("inf") and value("E_bat>P_max") == "E_bat>P_max"
    assert repr(value(repr(0.1 + 0.2))) == repr(0.1 + 0.2)  # floats come back exactly
    assert nested({"a.b": 1, "a.c.d": 2, "e": 3}) == {"a": {"b": 1, "c": {"d": 2}}, "e": 3}


def test_a_result_reads_back_from_its_flat_row(zoe):
    from evopt.optimize.result import SizingResult
    from evopt.optimize.sizer import Sizer

    r = Sizer(zoe, "ipopt").solve("constrained", sensitivities=True)
    back = SizingResult.from_flat(r.to_dict(flat=True))  # the inverse of to_dict(flat=True): every field of the row
    assert back.to_dict(flat=True) == r.to_dict(flat=True)
    assert back.constraints == r.constraints and back.x == r.x and back.cost_eur == r.cost_eur
