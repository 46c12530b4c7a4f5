"""The house (STYLE.md): no import circle among the modules of ``src/touchdown``.

Every ``import`` and ``from … import`` is read with :mod:`ast`, at the top of a module and
inside its functions and classes alike (an import deferred into a function to dodge a cycle
is still a cycle); only imports under ``if TYPE_CHECKING:`` are left out, since they never
run. ``from pkg import name`` is an arrow to ``pkg.name`` when that is a module, else to
``pkg``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import touchdown

SRC = Path(touchdown.__file__).resolve().parent.parent


def _modules() -> dict[str, tuple[Path, bool]]:
    """Module name → (file, is a package) for every module of the package."""
    out = {}
    for path in (SRC / "touchdown").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        package = parts[-1] == "__init__"
        if package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, package)
    return out


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imported(tree: ast.AST, module: str, package: bool) -> list[str]:
    """Every name imported in ``tree`` (absolute), ``if TYPE_CHECKING:`` bodies left out."""
    here = module if package else module.rpartition(".")[0]
    names: list[str] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking(child.test):
                for stmt in child.orelse:
                    visit_one(stmt)
                continue
            visit_one(child)

    def visit_one(node: ast.AST) -> None:
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                origin = ".".join([*base, *([node.module] if node.module else [])])
            else:
                origin = node.module or ""
            names.extend(f"{origin}\0{alias.name}" for alias in node.names)
        visit(node)

    visit(tree)
    return names


def import_graph() -> dict[str, set[str]]:
    """Module → the modules of the package it imports (anywhere in its code)."""
    modules = _modules()

    def owner(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for module, (path, package) in modules.items():
        edges = set()
        for name in _imported(ast.parse(path.read_text()), module, package):
            origin, _, attr = name.partition("\0")
            target = f"{origin}.{attr}" if attr and f"{origin}.{attr}" in modules else origin
            found = owner(target)
            if found is not None and found != module:
                edges.add(found)
        graph[module] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0

    def connect(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return found


def test_the_graph_sees_deferred_imports_and_skips_type_checking():
    tree = ast.parse(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from touchdown.a import X\n"
        "def f():\n    from touchdown.b import Y\n    import touchdown.c\n"
        "from . import d\n"
    )
    names = _imported(tree, "touchdown.pkg.mod", package=False)
    assert "touchdown.a\0X" not in names
    assert {"touchdown.b\0Y", "touchdown.c", "touchdown.pkg\0d"} <= set(names)
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_in_src():
    graph = import_graph()
    assert "touchdown.sensing" in graph and "touchdown.cli" in graph  # the scan found the code
    found = cycles(graph)
    lines = [
        " ↔ ".join(component)
        + ": "
        + "; ".join(f"{v} → {', '.join(sorted(graph[v] & set(component)))}" for v in component)
        for component in found
    ]
    assert not found, "import circles in src/touchdown:\n" + "\n".join(lines)


def test_the_model_imports_no_planner_and_params_no_sensor_code():
    graph = import_graph()
    assert not graph["touchdown.params"] - {"touchdown.errors", "touchdown.sensor_names"}
    assert "touchdown.sensors" not in graph["touchdown.belief"]
    for lower in ("touchdown.params", "touchdown.terrain", "touchdown.belief", "touchdown.grid"):
        assert not {
            m for m in graph[lower] if m.startswith(("touchdown.planners", "touchdown.policies"))
        }
