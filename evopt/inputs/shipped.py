"""Where the shipped problem files and solver configurations live."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PROBLEM_DIR = ROOT / "problems"
SOLVER_DIR = ROOT / "solvers"
