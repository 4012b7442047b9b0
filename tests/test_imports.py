"""No first-party package imports itself in a circle, nor reaches above its layer.

A cycle makes import order matter and hides which module is the interface; lazy imports
inside functions count too, since they only postpone the cycle. Imports under
``if TYPE_CHECKING:`` do not run and are left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP = {".venv", "build", "node_modules", ".git"}


def packages() -> list[Path]:
    """Every top-level ``hyperpalm_*`` package directory of the workspace (regular or, like
    the tools, a namespace package: a directory of modules with no ``__init__.py``)."""
    found = set()
    for module in ROOT.rglob("hyperpalm_*/*.py"):
        rel = module.relative_to(ROOT)
        if SKIP.isdisjoint(rel.parts) and not module.parent.parent.name.startswith("hyperpalm_"):
            found.add(module.parent)
    return sorted(found)


def module_name(path: Path, package: Path) -> str:
    parts = path.relative_to(package.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, name: str, is_package: bool) -> list[tuple[str, list[str]]]:
    """(module, imported names) for every import that runs, relative ones resolved."""
    out: list[tuple[str, list[str]]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for branch in node.orelse:
                visit(branch)
            return
        if isinstance(node, ast.Import):
            out.extend((alias.name, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                here = name.split(".") if is_package else name.split(".")[:-1]
                up = here[: len(here) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            out.append((base, [alias.name for alias in node.names]))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return out


def import_graph(package: Path) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports."""
    files = {module_name(p, package): p for p in package.rglob("*.py") if "tests" not in p.parts}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        tree = ast.parse(path.read_text(), str(path))
        for target, names in _imports(tree, mod, path.name == "__init__.py"):
            # ``from pkg import submodule`` imports the submodule; other names come from pkg.
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in files]
            for dep in subs or ([target] if target in files else []):
                if dep != mod:
                    graph[mod].add(dep)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def strongconnect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                strongconnect(w)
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
            strongconnect(v)
    return found


def test_every_package_is_found() -> None:
    names = {p.name for p in packages()}
    assert {"hyperpalm_schemas", "hyperpalm_robot", "hyperpalm_pose", "hyperpalm_gait"} <= names
    assert "hyperpalm_tools" in names  # a namespace package (no __init__.py)


def test_the_walker_sees_a_cycle() -> None:
    graph = {"p.a": {"p.b"}, "p.b": {"p.c"}, "p.c": {"p.a"}, "p.d": {"p.a"}}
    assert cycles(graph) == [["p.a", "p.b", "p.c"]]


@pytest.mark.parametrize("package", packages(), ids=lambda p: p.name)
def test_no_import_cycle(package: Path) -> None:
    assert cycles(import_graph(package)) == []


LIBRARIES = {
    "hyperpalm_schemas",
    "hyperpalm_runtime",
    "hyperpalm_robot",
    "hyperpalm_camera_drivers",
    "hyperpalm_hand_model",
}
ALLOWED: dict[str, set[str]] = {
    "hyperpalm_schemas": set(),
    "hyperpalm_runtime": {"hyperpalm_schemas"},
    "hyperpalm_robot": {"hyperpalm_schemas"},
    "hyperpalm_camera_drivers": {"hyperpalm_schemas"},
    "hyperpalm_hand_model": {"hyperpalm_schemas"},
    "hyperpalm_tools": {"hyperpalm_schemas", "hyperpalm_runtime", "hyperpalm_robot"},
}
"""The layers: what each package may import. A service may import the libraries only: never
another service, nor the tools (which the robot image does not install). The tools run the
services through their entry points (``hyperpalm.services`` manifests and
``hyperpalm.commands``) and import one only inside a function (the doctor's checks)."""


def first_party_imports(package: Path, module_level_only: bool = False) -> set[str]:
    """Top-level ``hyperpalm_*`` packages that ``package`` imports at run time (not its tests);
    with ``module_level_only``, only the imports that run when a module is imported."""
    found: set[str] = set()
    for path in package.rglob("*.py"):
        if "tests" in path.parts:
            continue
        name = module_name(path, package)
        tree = ast.parse(path.read_text(), str(path))
        if module_level_only:
            tree = ast.Module(
                body=[n for n in tree.body if not isinstance(n, ast.FunctionDef | ast.ClassDef)],
                type_ignores=[],
            )
        for module, _names in _imports(tree, name, path.name == "__init__.py"):
            top = module.split(".")[0]
            if top.startswith("hyperpalm_") and top != package.name:
                found.add(top)
    return found


@pytest.mark.parametrize("package", packages(), ids=lambda p: p.name)
def test_each_package_imports_only_the_layers_below_it(package: Path) -> None:
    allowed = ALLOWED.get(package.name, LIBRARIES)
    # The tools may look into a service that is installed (``hyperpalm doctor`` reads its
    # settings), but only from inside a function: every tool module imports without it.
    imports = first_party_imports(package, module_level_only=package.name == "hyperpalm_tools")
    assert imports <= allowed, imports - allowed
