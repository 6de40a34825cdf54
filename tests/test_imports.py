"""The Python package's import graph, read from the source (every import statement, also those
inside functions): no circles, and no module importing from a layer above its own."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "python" / "planecam"


def module_names() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (``from . import x`` counts as ``x`` when ``x``
    is a module, else as the package)."""
    modules = module_names()
    known = set(modules) | {"planecam._planecam"}

    def owner(name: str) -> str:
        while name not in known:
            name = name.rpartition(".")[0]
        return name

    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                deps |= {owner(a.name) for a in node.names if a.name.startswith("planecam")}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if not target.startswith("planecam"):
                    continue
                for a in node.names:
                    full = f"{target}.{a.name}"
                    deps.add(full if full in known else owner(target))
        deps.discard(name)
        graph[name] = deps
    return graph


def layer(module: str) -> int:
    """0: the extension and the errors; 1: the library (files, plots, calibration, ...);
    2: the page (``planecam.ui``); 3: the command line (``planecam.cli``); 4: the package's
    re-exports and ``__main__``."""
    if module in ("planecam._planecam", "planecam._errors"):
        return 0
    if module == "planecam" or module.endswith(".__main__"):
        return 4
    if module == "planecam.cli" or module.startswith("planecam.cli."):
        return 3
    if module == "planecam.ui" or module.startswith("planecam.ui."):
        return 2
    return 1


def test_the_graph_is_read():
    graph = import_graph()
    assert "planecam._serialize" in graph["planecam.ui.api"]
    assert "planecam._serialize" in graph["planecam.cli.solve"]
    assert "planecam.ui" in graph["planecam.cli.ui"]


def test_the_package_has_no_import_circles():
    graph = import_graph()
    done: set[str] = set()
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        if node in path:
            cycles.append(path[path.index(node) :] + [node])
            return
        if node in done:
            return
        for dep in sorted(graph.get(node, ())):
            visit(dep, path + [node])
        done.add(node)

    for node in sorted(graph):
        visit(node, [])
    assert not cycles, cycles


def test_no_module_imports_from_a_layer_above_it():
    upward = [(m, d) for m, deps in import_graph().items() for d in deps if layer(d) > layer(m)]
    assert not upward, upward


def test_the_command_line_reaches_the_page_only_from_its_ui_command():
    graph = import_graph()
    users = {
        m
        for m, deps in graph.items()
        if m.startswith("planecam.cli")
        and any(d == "planecam.ui" or d.startswith("planecam.ui.") for d in deps)
    }
    assert users == {"planecam.cli.ui"}
