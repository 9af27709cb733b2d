"""Results that do not depend on the machine: every float of a results CSV at a fixed number of
significant digits, rounding noise of relative quantities as ``below 1e-12``, figures without
dates or random ids. The CSVs are the shrunk ``evopt reproduce --fast`` output of
tests/fixtures/results; the perturbations stand for another machine's last digits (BLAS, CPU)."""

from __future__ import annotations

import hashlib
import math
import shutil
from pathlib import Path

import pytest

from evopt.report.figures import FigureFormat, figure, save
from evopt.report.format import small
from evopt.report.reading import read_csv
from evopt.report.tables import markdown_table, write_rows
from evopt.rows import BELOW_NOISE, SIGNIFICANT, fixed, is_relative

FIXTURE = Path(__file__).parent / "fixtures" / "results"
RELATIVE = 1e-15  # another machine's last digits, relative
NOISE = 4e-16  # and the difference of two solves meant to agree (J warm against cold: about 1e-16 to 9e-16)


def _perturbed(rows: list[dict], sign: int) -> list[dict]:
    def move(key, v):
        if not isinstance(v, float) or isinstance(v, bool):
            return v
        if key.endswith(".margin") and abs(v) < 1e-7:  # an active requirement: value - limit, both moved
            return v + sign * 3e-14
        return v * (1 + sign * RELATIVE) + (sign * NOISE if is_relative(key) and abs(v) < 1e-12 else 0.0)
    return [{k: move(k, v) for k, v in row.items()} for row in rows]


def _tables() -> dict[str, list[dict]]:
    return {p.name: read_csv(p) for p in sorted(FIXTURE.glob("*.csv"))}


def _write(tables: dict[str, list[dict]], out: Path) -> dict[str, bytes]:
    return {name: write_rows(rows, out / name).read_bytes() for name, rows in tables.items()}


def test_perturbed_numbers_write_the_same_csv_files(tmp_path):
    tables = _tables()
    exact = _write(tables, tmp_path / "exact")
    for sign in (1, -1):
        moved = {name: _perturbed(rows, sign) for name, rows in tables.items()}
        assert _write(moved, tmp_path / f"moved{sign}") == exact
    # and the files still hold every number to SIGNIFICANT digits (5e-10 relative: half a unit of the 10th)
    # (a value written as 0 or "below 1e-12" is noise by the rules: not compared)
    for name, rows in tables.items():
        for row, back in zip(rows, read_csv(tmp_path / "exact" / name), strict=True):
            for key, v in row.items():
                if isinstance(v, float) and math.isfinite(v) and back[key] != 0.0:
                    limit = row.get(key.removesuffix(".margin") + ".limit") if key.endswith(".margin") else None
                    scale = max(abs(v), abs(limit)) if isinstance(limit, float) else abs(v)  # a margin: digits of its limit
                    assert abs(back[key] - v) <= 5e-10 * scale, (name, key)


def test_fixed_digits_and_the_noise_marker():
    assert SIGNIFICANT == 10
    assert fixed("objective_eur", 80256.30784512345) == "80256.30785"  # 10 significant digits
    assert fixed("objective_eur", 1e-16) == "1e-16"  # an absolute quantity keeps its value
    assert fixed("payload_kg", 100.0) == "100.0" and fixed("distance_km", 1e16) == "1e+16"  # read back as floats
    assert fixed("rel_diff", 3.6e-16) == fixed("rel_to_cold", -5.8e-16) == BELOW_NOISE
    assert fixed("rel_shift.payload_kg", 3.688e-12) == "3.688e-12"  # above the floor: a number
    # an active requirement's margin (value - limit) at 10 digits of its limit: 1.15e-8 km of 300 km is 0
    row = {"constraints.range.limit": 300.0, "constraints.range.margin": 1.1478846317913849e-08}
    assert fixed("constraints.range.margin", 1.1478846317913849e-08, row) == "0.0"
    assert fixed("constraints.range.margin", 12.345678901234, row) == "12.3456789"
    assert fixed("status", "optimal") == "optimal" and fixed("n", 3) == 3 and fixed("elasticity", -0.0) == "0.0"
    assert small(5.8e-16) == small(0.0) == "below 1e-12" and small(8.9e-06) == "8.9e-06"
    table = markdown_table([{"p": "a", "rel_to_cold": 1.9e-16}, {"p": "b", "rel_to_cold": 3.4e-6}], {"p": "p", "rel_to_cold": "vs cold"})
    assert "below 1e-12" in table and "3.4e-06" in table


@pytest.mark.parametrize("ext", ["png", "svg", "pdf"])
def test_a_figure_is_the_same_file_every_time(tmp_path, ext):
    digests = []
    for i in range(2):
        fig, ax = figure(figsize=(3, 2))
        ax.plot([0.0, 1.0, 2.0], [1.0, 3.0, 2.0], label="line")
        ax.legend()
        digests.append(hashlib.sha256(save(fig, tmp_path / f"f{i}.{ext}").read_bytes()).hexdigest())
    assert digests[0] == digests[1]


@pytest.mark.slow
def test_reports_from_perturbed_numbers_are_unchanged(tmp_path, monkeypatch):
    # the whole report (Markdown, CSV and SVG figures) from exact and from perturbed results, each
    # in a folder named results (the index names the folder it was written to)
    from evopt.reproduce import report_only
    from evopt.studies.progress import QUIET

    outputs = []
    for sign in (0, 1):
        monkeypatch.chdir((tmp_path / f"r{sign}").mkdir() or tmp_path / f"r{sign}")
        out = Path("results")
        shutil.copytree(FIXTURE, out)
        tables = _tables()
        _write({name: _perturbed(rows, sign) if sign else rows for name, rows in tables.items()}, out)
        report_only(out, QUIET, FigureFormat("svg"))
        outputs.append({p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()})
    assert outputs[0].keys() == outputs[1].keys()
    assert [k for k in outputs[0] if outputs[0][k] != outputs[1][k]] == []
