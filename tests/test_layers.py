"""The Python package's dependencies point one way: ``cli → bench → agents, integrations → env → sim → _core``.

Every ``import`` in ``envs/compush`` (at module level or inside a function) is read from the
source; an import of a layer above the importer's, of ``compush.cli`` from outside it, or of the
package's ``__init__`` (``import compush``, ``from compush import X`` for a non-module ``X``)
fails the test and names the file and line.
"""

from __future__ import annotations

import ast
from pathlib import Path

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


def imports(tree: ast.Module) -> list[tuple[int, str, bool]]:
    """(line, imported module, at module level) of every import of a ``compush`` module."""
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "compush":
                # `from compush import _core` imports a module; `from compush import X` else
                # reads the package's __init__.
                for alias in node.names:
                    sub = f"compush.{alias.name}"
                    is_module = (PACKAGE / alias.name).is_dir() or any(
                        (PACKAGE / f"{alias.name}{ext}").exists() for ext in (".py", ".pyi")
                    )
                    found.append((node.lineno, sub if is_module else "compush", id(node) in top))
            else:
                found.append((node.lineno, node.module, id(node) in top))
    return [f for f in found if f[1].split(".")[0] == "compush"]


SOURCES = sorted(PACKAGE.rglob("*.py"))


def test_the_package_has_its_layers() -> None:
    layers = {layer_of_file(p) for p in SOURCES}
    assert {"sim", "env", "agents", "integrations", "bench", "cli"} <= layers, layers


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path: Path) -> None:
    here = layer_of_file(path)
    tree = ast.parse(path.read_text(), str(path))
    for line, module, _at_top in imports(tree):
        target = layer_of_module(module)
        where = f"{path.relative_to(PACKAGE)}:{line} imports {module}"
        if path.name == "__init__.py" and len(path.relative_to(PACKAGE).parts) == 1:
            assert target != "cli", f"{where}: nothing imports the command line"
            continue
        assert target != "__init__", f"{where}: nothing imports up into the package's __init__"
        if target == here:
            continue
        assert target in ALLOWED[here], f"{where}: layer {here!r} may import only {sorted(ALLOWED[here])}"
