"""The package's folders are layers that import only downward, with no circle between modules:
world < learners < runs < analysis < report < figures < notebook < cli. Imports inside functions
count (they hide a circle from Python, not from a reader)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "aql"
LAYERS = ("world", "learners", "runs", "analysis", "report", "figures", "notebook", "cli")


def module_name(path: Path) -> str:
    parts = ("aql",) + path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts}


def imports_of(name: str) -> dict[str, int]:
    """The package's modules ``name`` imports anywhere in its file: target -> first line."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
            prefix = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module
            targets = [prefix] + [f"{prefix}.{a.name}" for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target not in (name, "aql") and not name.startswith(target + "."):
                found.setdefault(target, node.lineno)
    return found


GRAPH = {name: imports_of(name) for name in MODULES}


def layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else None


def test_the_graph_is_found():
    assert len(MODULES) > 60
    assert "aql.runs.records" in GRAPH["aql.runs.engine"]  # an import inside a function
    assert "aql.learners.record" in GRAPH["aql.runs.records"]


@pytest.mark.parametrize("name", sorted(n for n in MODULES if layer(n) in LAYERS))
def test_no_import_runs_up_the_layers(name):
    up = [f"{target} (line {line})" for target, line in GRAPH[name].items()
          if layer(target) in LAYERS and LAYERS.index(layer(target)) > LAYERS.index(layer(name))]
    assert up == [], f"{name} imports a layer above its own: {', '.join(up)}"


def test_no_circle():
    """Depth-first search for a back edge; the first circle found is named."""
    state: dict[str, int] = {}  # 1 on the path, 2 done
    path: list[str] = []

    def visit(name):
        state[name] = 1
        path.append(name)
        for target in GRAPH[name]:
            if state.get(target) == 1:
                circle = path[path.index(target):] + [target]
                pytest.fail("a circle of imports: " + " -> ".join(circle))
            if target not in state:
                visit(target)
        path.pop()
        state[name] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name)
