"""Modules under 500 lines, functions at most 80 lines (evopt/ and benchmarks/)."""

import ast

import pytest

from .conftest import ROOT

MAX_MODULE_LINES, MAX_FUNCTION_LINES = 500, 80
# older code, over the limits before this test existed; to be split, not to be grown
KNOWN = {
    "evopt/reproduce.py": ("module", "vehicle_study", "explain", "claims", "_report"),
    "evopt/studies/sweep.py": ("module", "run_sweep"),
    "evopt/studies/extensions.py": ("_markdown",),
    "benchmarks/bench_evaluation.py": ("main",),
}
FILES = sorted(p for d in ("evopt", "benchmarks") for p in (ROOT / d).rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_sizes(path):
    rel = str(path.relative_to(ROOT))
    allowed = KNOWN.get(rel, ())
    text = path.read_text()
    if "module" not in allowed:
        assert text.count("\n") < MAX_MODULE_LINES, f"{rel}: {text.count(chr(10))} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name not in allowed:
            lines = node.end_lineno - node.lineno + 1
            assert lines <= MAX_FUNCTION_LINES, f"{rel}: {node.name} has {lines} lines"
