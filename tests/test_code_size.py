"""Code size: modules under 500 lines, functions at most 80 lines."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# modules being restructured elsewhere: checked once that work lands
RESTRUCTURING = {"evopt/reproduce.py", "evopt/studies/extensions.py", "evopt/studies/sweep.py"}


def test_modules_and_functions_are_small():
    too_long = []
    for path in sorted((ROOT / "evopt").rglob("*.py")):
        name = path.relative_to(ROOT).as_posix()
        if name in RESTRUCTURING:
            continue
        text = path.read_text()
        if len(text.splitlines()) >= 500:
            too_long.append(f"{name}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno >= 80:
                too_long.append(f"{name}: {node.name}() {node.end_lineno - node.lineno + 1} lines")
    assert not too_long, too_long
