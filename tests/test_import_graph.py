"""The package's import graph has no circle.

``python tests/test_import_graph.py`` prints the circles (none) and the modules that
import omegaconf. Every import counts, also those inside functions: a deferred import
that closes a circle still ties the modules together.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "torchrl_saev"


def module_files(package: Path = PACKAGE) -> dict[str, Path]:
    """``{dotted module name: file}`` of every module in ``package``."""
    modules = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(package.parent).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def _imported(node: ast.AST, module: str, is_package: bool) -> list[str]:
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if not isinstance(node, ast.ImportFrom):
        return []
    base = node.module or ""
    if node.level:
        parent = module.split(".")
        parent = parent[: len(parent) - node.level + (1 if is_package else 0)]
        base = ".".join([*parent, *([node.module] if node.module else [])])
    return [base, *(f"{base}.{alias.name}" for alias in node.names)]


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Each module's imports of the package's own modules (the deepest module an import
    names: ``from a.b import c`` is ``a.b.c`` when that is a module, else ``a.b``)."""
    graph = {}
    for module, path in modules.items():
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            for name in _imported(node, module, path.name == "__init__.py"):
                while name and name not in modules:
                    name = name.rpartition(".")[0]
                if name and name != module:
                    edges.add(name)
        graph[module] = edges
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_package_has_no_import_circle():
    assert circles(import_graph(module_files())) == []


#: the Hydra commands and the layer that turns their config into the library's objects
OMEGACONF_USERS = {
    "torchrl_saev.train",
    "torchrl_saev.pretrain",
    "torchrl_saev.record",
    "torchrl_saev.settings.schema",
    "torchrl_saev.settings.typed",
    "torchrl_saev.settings.per_game",
}


def omegaconf_users(modules: dict[str, Path]) -> set[str]:
    return {
        m
        for m, path in modules.items()
        for node in ast.walk(ast.parse(path.read_text()))
        if any(n.split(".")[0] == "omegaconf" for n in _imported(node, m, False))
    }


def test_below_the_commands_nothing_imports_omegaconf():
    users = omegaconf_users(module_files())
    assert "torchrl_saev.train" in users  # the imports were read
    assert users <= OMEGACONF_USERS, sorted(users - OMEGACONF_USERS)


def test_a_circle_is_found():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert circles(graph) == [["a", "b", "c"]]
    # a relative import inside a package resolves to the sibling module
    tree = ast.parse("from .cache import run\nfrom . import config\nimport x.y")
    names = [n for node in tree.body for n in _imported(node, "p.loop", False)]
    assert names == ["p.cache", "p.cache.run", "p", "p.config", "x.y"]


if __name__ == "__main__":
    modules = module_files()
    print("circles:", circles(import_graph(modules)) or "none")
    print("import omegaconf:", ", ".join(sorted(omegaconf_users(modules))))
    sys.exit(0)
