"""The package's shape: layers that import only downward, no import cycles, small modules.

Every ``import`` statement of every module under evopt/ is read with ``ast`` (those inside
functions included), so a cycle hidden behind an import inside a function fails here too.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "evopt"
# lowest first; a module may import its own layer and the ones below it
LAYERS = (
    ("errors", "atomic", "frames", "rows", "data"),
    ("inputs",),
    ("model",),
    ("problem",),
    ("optimize",),
    ("studies",),
    ("report",),
    ("reproduce",),
    ("cli", "cli_output", "cli_signals", "__main__", "__init__"),
)
# a report reads rows and files: it never reaches the model or a solver
REPORT_MAY_IMPORT = {"errors", "atomic", "rows", "inputs", "report"}
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(("evopt",) + parts)
        out[name.removesuffix(".__init__") if parts[-1] == "__init__" and len(parts) > 1 else name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The evopt modules that ``name`` imports anywhere in its body."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [module] + [f"{module}.{a.name}" for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in MODULES and t != name}
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(name: str) -> tuple[int, str]:
    top = name.split(".")[1] if name != "evopt" else "__init__"
    for i, group in enumerate(LAYERS):
        if top in group:
            return i, top
    raise AssertionError(f"{name} belongs to no layer: add its folder to LAYERS")


def test_every_module_has_a_layer():
    for name in MODULES:
        _layer(name)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_only_downward(name):
    level, top = _layer(name)
    for target in GRAPH[name]:
        t_level, t_top = _layer(target)
        assert t_level <= level, f"{name} imports {target}, a higher layer"
        if top == "report":
            assert t_top in REPORT_MAY_IMPORT, f"{name} imports {target}: a report reads rows, it never solves"


def test_no_import_cycle():
    state: dict[str, int] = {}  # 1: on the stack, 2: done

    def visit(node, stack):
        state[node] = 1
        for nxt in sorted(GRAPH[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])


def test_the_check_sees_imports_inside_functions(tmp_path):
    # the cycle detector's own input: an import inside a function counts
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from evopt.model import cycle\n")
    tree = ast.parse(module.read_text())
    names = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert names == ["evopt.model"]
    assert "evopt.model.cycle" in _imports("evopt.x", module)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_small_modules_and_functions(name):
    path = MODULES[name]
    lines = path.read_text().count("\n")
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(PACKAGE)} has {lines} lines"
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            assert length <= MAX_FUNCTION_LINES, f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}() has {length} lines"
