"""The layers of the upper half: imports only go downward, the report never reaches the solver,
and nothing but the report modules imports matplotlib (importing evopt leaves a notebook's
backend alone)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "evopt"
ORDER = ["errors", "atomic", "inputs", "model", "problem", "solve", "studies", "report", "reproduce", "cli"]
LAYER = {"errors": 0, "atomic": 0, "inputs": 1, "model": 2, "problem": 3, "solve": 4, "studies": 5, "report": 6,
         "reproduce": 7, "cli": 8}
REPORT_MAY_IMPORT = {"errors", "atomic", "inputs", "report"}


def _top(module: Path) -> str:
    return module.relative_to(PKG).parts[0].removesuffix(".py")


def _imports(module: Path) -> set[str]:
    """The evopt top-level parts that ``module`` imports (at module level or inside functions)."""
    package = module.relative_to(PKG).parent.parts
    found = set()
    for node in ast.walk(ast.parse(module.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            parts = [*package[: len(package) - (node.level - 1)], *(node.module.split(".") if node.module else [])]
            found.update([parts[0]] if parts else [a.name for a in node.names])
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "evopt":
            rest = node.module.split(".")[1:]
            found.update([rest[0]] if rest else [a.name for a in node.names])
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[1] for a in node.names if a.name.startswith("evopt."))
    return {n for n in found if n in LAYER}


UPPER = sorted([*(PKG / "studies").rglob("*.py"), *(PKG / "report").rglob("*.py"), PKG / "reproduce.py", PKG / "cli.py"])


@pytest.mark.parametrize("module", UPPER, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_only_go_down(module):
    top = _top(module)
    for name in _imports(module):
        assert LAYER[name] <= LAYER[top], f"{module.relative_to(PKG)} imports {name}"
        if top == "report":
            assert name in REPORT_MAY_IMPORT, f"{module.relative_to(PKG)} imports {name}: a report reads files, it never solves"


def test_only_report_modules_import_matplotlib():
    for module in PKG.rglob("*.py"):
        uses = any(isinstance(n, (ast.Import, ast.ImportFrom)) and "matplotlib" in ast.unparse(n)
                   for n in ast.walk(ast.parse(module.read_text())))
        if uses:
            assert _top(module) == "report", module
        assert "matplotlib.use(" not in module.read_text(), module
        assert "import matplotlib.pyplot" not in module.read_text() and "from matplotlib import pyplot" not in module.read_text()


def test_importing_evopt_leaves_matplotlib_alone():
    code = ("import sys, evopt, evopt.studies.paper, evopt.studies.sweep, evopt.studies.extensions; "
            "print('matplotlib' in sys.modules); "
            "import evopt.reproduce, evopt.cli, evopt.report.paper; print('matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False"]  # no matplotlib below the report, and no pyplot anywhere
