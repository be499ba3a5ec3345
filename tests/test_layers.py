"""The Python package's imports point one way, ``cli → bench → agents, integrations → env → sim → _core``, in no cycle.

Every ``import`` in ``envs/compush`` (at module level or inside a function) is read from the
source; an import of a layer above the importer's, of ``compush.cli`` from outside it, or of the
package's ``__init__`` (``import compush``, ``from compush import X`` for a non-module ``X``)
fails the test and names the file and line. Inside one layer the imports between its modules
form a graph; a cycle in it (``a`` imports ``b`` and ``b`` imports ``a``, at module level or in a
function) fails the test and names the modules and lines that close it.
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path
from typing import NamedTuple

import pytest

import compush

PACKAGE = Path(compush.__file__).parent

#: Each layer and the layers it may import (besides itself). The top-level modules are the
#: package's public face: ``__init__`` and the public names kept for users (``compush.sb3``,
#: ``compush.rllib``, ``compush.baselines``), which import the layers they re-export.
ALLOWED: dict[str, set[str]] = {
    "_core": set(),
    "sim": {"_core"},
    "env": {"_core", "sim"},
    "agents": {"_core", "sim"},
    "integrations": {"_core", "sim", "env"},
    "bench": {"_core", "sim", "env", "agents", "integrations"},
    "cli": {"_core", "sim", "env", "agents", "integrations", "bench"},
    "public": {"_core", "sim", "env", "agents", "integrations", "bench"},
    "main": {"cli"},
}


class Import(NamedTuple):
    """One import of a ``compush`` module: where it is and what it names."""

    line: int
    module: str


def layer_of_module(module: str) -> str | None:
    """The layer of a ``compush`` module path (``compush.env.vector`` → ``env``)."""
    parts = module.split(".")
    if parts[0] != "compush":
        return None
    if len(parts) == 1:
        return "__init__"
    if parts[1] in ALLOWED:
        return parts[1]
    return "public" if parts[1] in {"sb3", "rllib", "baselines"} else parts[1]


def layer_of_file(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    if len(rel.parts) > 1:
        return rel.parts[0]
    if rel.name == "__main__.py":
        return "main"
    return "public"


def module_of_file(path: Path) -> str:
    """The dotted name of a source file (``env/vector.py`` → ``compush.env.vector``, a package's
    ``__init__.py`` → the package)."""
    parts = ["compush", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(module: str) -> bool:
    """Whether a dotted ``compush`` name is a module or package of the source tree (else it is a
    name inside one)."""
    rel = Path(*module.split(".")[1:])
    return (PACKAGE / rel).is_dir() or any((PACKAGE / rel).with_suffix(ext).exists() for ext in (".py", ".pyi"))


def imports(path: Path) -> list[Import]:
    """Every import of a ``compush`` module in ``path``, at module level or in a function.
    ``from P import X`` imports the module ``P.X`` when there is one, else it reads ``P``
    (``from compush import X`` for a non-module ``X`` reads the package's ``__init__``); a
    relative import is resolved against the file's package."""
    tree = ast.parse(path.read_text(), str(path))
    package = module_of_file(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [Import(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            source = ".".join([*base, *([node.module] if node.module else [])])
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                found.append(Import(node.lineno, sub if source.startswith("compush") and is_module(sub) else source))
    return [f for f in found if f.module.split(".")[0] == "compush"]


SOURCES = sorted(PACKAGE.rglob("*.py"))


def test_the_package_has_its_layers() -> None:
    layers = {layer_of_file(p) for p in SOURCES}
    assert {"sim", "env", "agents", "integrations", "bench", "cli"} <= layers, layers


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path: Path) -> None:
    here = layer_of_file(path)
    for line, module in imports(path):
        target = layer_of_module(module)
        where = f"{path.relative_to(PACKAGE)}:{line} imports {module}"
        if path.name == "__init__.py" and len(path.relative_to(PACKAGE).parts) == 1:
            assert target != "cli", f"{where}: nothing imports the command line"
            continue
        assert target != "__init__", f"{where}: nothing imports up into the package's __init__"
        if target == here:
            continue
        assert target in ALLOWED[here], f"{where}: layer {here!r} may import only {sorted(ALLOWED[here])}"


def import_graph(layer: str) -> dict[str, dict[str, str]]:
    """The imports between the modules of ``layer``: importer → {imported: "file:line"}."""
    graph: dict[str, dict[str, str]] = {}
    for path in SOURCES:
        if layer_of_file(path) != layer:
            continue
        edges = graph.setdefault(module_of_file(path), {})
        for line, module in imports(path):
            if layer_of_module(module) == layer and module != module_of_file(path):
                edges.setdefault(module, f"{path.relative_to(PACKAGE)}:{line}")
    return graph


def find_cycle(graph: dict[str, dict[str, str]]) -> list[str] | None:
    """The modules of one cycle in ``graph``, the first repeated at the end; ``None`` if it has
    none (depth-first search: a cycle is an edge back to a module still on the path)."""
    done: set[str] = set()
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        path.append(module)
        for imported in graph.get(module, {}):
            if imported in path:
                return [*path[path.index(imported) :], imported]
            if imported not in done:
                cycle = visit(imported)
                if cycle is not None:
                    return cycle
        path.pop()
        done.add(module)
        return None

    for module in sorted(graph):
        if module not in done:
            cycle = visit(module)
            if cycle is not None:
                return cycle
    return None


def test_find_cycle_names_the_modules_that_close_one() -> None:
    assert find_cycle({"a": {"b": ""}, "b": {"c": ""}, "c": {}}) is None
    assert find_cycle({"a": {"b": ""}, "b": {"c": ""}, "c": {"b": ""}}) == ["b", "c", "b"]
    assert find_cycle({"a": {"a": ""}}) == ["a", "a"]


@pytest.mark.parametrize("layer", sorted(set(ALLOWED) - {"_core"}))
def test_no_cycle_inside_a_layer(layer: str) -> None:
    graph = import_graph(layer)
    cycle = find_cycle(graph)
    if cycle is not None:
        links = [f"{a} → {b} ({graph[a][b]})" for a, b in itertools.pairwise(cycle)]
        pytest.fail(f"layer {layer!r} has an import cycle: " + "; ".join(links))
