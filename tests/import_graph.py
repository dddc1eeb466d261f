"""The import graph of a subpackage, read from its source (no import runs), for tests that
keep its modules free of circles and of one another's underscore names."""

from __future__ import annotations

import ast
import graphlib
import importlib.util
from pathlib import Path


def package_imports(package: str) -> tuple[dict[str, set[str]], list[str]]:
    """``(graph, private)`` for ``package`` (e.g. ``"marschner_wgpu.hair"``): ``graph`` maps
    each module to the modules of the same package it imports, the package itself (its
    ``__init__``, which re-exports every module) included; ``private`` lists every
    ``from X import _name`` of a sibling module as ``"module: X._name"``."""
    spec = importlib.util.find_spec(package)
    assert spec is not None and spec.submodule_search_locations, package
    folder = Path(next(iter(spec.submodule_search_locations)))
    graph: dict[str, set[str]] = {}
    private: list[str] = []
    for path in sorted(folder.glob("*.py")):
        if path.name == "__init__.py":
            continue
        module = f"{package}.{path.stem}"
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [a.name for a in node.names]
                if node.module == package:  # the package's __init__, which imports us
                    deps.add(package)
                elif node.module.startswith(package + "."):
                    deps.add(node.module)
                    private += [f"{module}: {node.module}.{n}" for n in names if n[0] == "_"]
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith(package + "."))
        graph[module] = deps
    graph[package] = set(graph)
    return graph, private


def import_order(graph: dict[str, set[str]]) -> list[str]:
    """The modules in an order where each imports only earlier ones (``graphlib.CycleError``
    names the circle if there is none)."""
    return list(graphlib.TopologicalSorter(graph).static_order())
