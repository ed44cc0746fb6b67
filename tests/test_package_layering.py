"""The package's layers: every import runs downward, and no module-level import cycle.

Layers, lowest first: base (errors, models, ``_base``) < kernels < value (``quadmesh``,
``quality``) < domains < schemes < cad < api < out (``formats``, ``plot``, ``cli``).
A module may import its own layer and the layers below, at module level or inside a
function; the only upward edges are the lazy ones of the mesh value's output methods
(``QuadMesh.write``, ``plot``, ``to_meshio``, ``to_trimesh``), listed in ``LAZY``.
The package's ``__init__`` is the flat public API over all of them: nothing imports it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "cadquad"

LAYERS = ("base", "kernels", "value", "domains", "schemes", "cad", "api", "out")

#: Module (or package) name prefixes and their layer; the longest prefix wins.
LAYER_OF = {
    "cadquad.errors": "base",
    "cadquad.models": "base",
    "cadquad._base": "base",
    "cadquad.kernels": "kernels",
    "cadquad.quadmesh": "value",
    "cadquad.quality": "value",
    "cadquad.domains": "domains",
    "cadquad.schemes": "schemes",
    "cadquad.cad": "cad",
    "cadquad.api": "api",
    "cadquad.formats": "out",
    "cadquad.plot": "out",
    "cadquad.cli": "out",
    "cadquad._batch": "out",
    "cadquad.__main__": "out",
}

#: The upward edges allowed: lazy imports inside the mesh value's output methods.
LAZY = {
    ("cadquad.quadmesh", "cadquad.formats"),
    ("cadquad.quadmesh", "cadquad.formats.meshio_formats"),
    ("cadquad.quadmesh", "cadquad.formats.trimesh_formats"),
    ("cadquad.quadmesh", "cadquad.plot"),
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer(name: str) -> str | None:
    """The layer of a cadquad module; None for the package itself (the public API)."""
    best = max((p for p in LAYER_OF if name == p or name.startswith(p + ".")), key=len, default=None)
    return None if best is None else LAYER_OF[best]


def imports(tree: ast.Module, *, top_level_only: bool) -> list[tuple[str, int]]:
    """The cadquad modules a module imports, with line numbers: every import statement
    (``top_level_only``: those that run when the module is imported, outside functions
    and ``if TYPE_CHECKING:`` blocks)."""
    out: list[tuple[str, int]] = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                if not top_level_only:
                    visit(child, False)
                continue
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                if not top_level_only:
                    visit(child, top)
                continue
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno) for a in child.names if a.name.split(".")[0] == "cadquad")
            elif (
                isinstance(child, ast.ImportFrom) and child.module and child.module.split(".")[0] == "cadquad"
            ):
                for a in child.names:  # `from cadquad.x import y`: y itself when it is a module
                    sub = f"{child.module}.{a.name}"
                    out.append((sub if sub in MODULES else child.module, child.lineno))
            visit(child, top)

    visit(tree, True)
    return out


TREES = {name: ast.parse(path.read_text(), filename=str(path)) for name, path in MODULES.items()}


def test_every_module_has_a_layer():
    missing = [name for name in MODULES if name != "cadquad" and layer(name) is None]
    assert not missing, f"modules without a layer (add them to LAYER_OF): {missing}"


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n != "cadquad"))
def test_imports_run_downward(name):
    mine = LAYERS.index(layer(name))
    bad = []
    for target, line in imports(TREES[name], top_level_only=False):
        theirs = layer(target)
        if theirs is None:
            bad.append(f"line {line}: imports the package {target} (the public API): import the module")
        elif LAYERS.index(theirs) > mine and (name, target) not in LAZY:
            bad.append(f"line {line}: {layer(name)} module imports {target} ({theirs})")
    assert not bad, f"{name}:\n  " + "\n  ".join(bad)


def test_the_lazy_edges_are_lazy():
    # The allowed upward edges are inside methods, never at module level.
    top = {target for target, _ in imports(TREES["cadquad.quadmesh"], top_level_only=True)}
    assert not top & {target for _, target in LAZY}


def test_no_module_level_import_cycle():
    graph = {
        name: sorted({t for t, _ in imports(tree, top_level_only=True) if t in MODULES and t != name})
        for name, tree in TREES.items()
    }
    state: dict[str, int] = {}  # 1: on the path, 2: done
    cycles = []

    def walk(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycles.append(path[path.index(nxt) :] + [nxt] if nxt in path else [node, nxt])
            elif nxt not in state:
                walk(nxt, [*path, nxt])
        state[node] = 2

    for name in graph:
        if name not in state:
            walk(name, [name])
    assert not cycles, "module-level import cycles:\n  " + "\n  ".join(" -> ".join(c) for c in cycles)


def test_no_module_is_over_600_lines():
    long = {name: n for name, path in MODULES.items() if (n := len(path.read_text().splitlines())) > 600}
    assert not long, f"split these modules (lines): {long}"


def test_the_check_sees_a_violation(tmp_path):
    # The checks themselves: an upward import inside a function, and a cycle, are found.
    tree = ast.parse("def f():\n    from cadquad.api import mesh\n")
    assert imports(tree, top_level_only=False) == [("cadquad.api", 2)]
    assert imports(tree, top_level_only=True) == []
    assert layer("cadquad.kernels.geometry") == "kernels" and layer("cadquad") is None
    assert LAYERS.index(layer("cadquad.api")) > LAYERS.index(layer("cadquad.kernels.smoothing"))
