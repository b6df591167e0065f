"""The package's layers import only downward, and no import closes a circle.

The layers of ``python/omrctl`` (docs/ARCHITECTURE.md, "Python layers"), lowest first, are
the compiled bindings ``omrctl._omrctl``, then the folders ``core``, ``world``, ``loop``,
``view``, ``studies`` and ``app``; the package's ``__init__``, ``__main__`` and
``_deprecated`` are the facade on top, which nothing inside a layer imports.  The check
reads every import statement of every module with :mod:`ast` (those inside functions and
under ``TYPE_CHECKING`` too: a lazy import is still an arrow), and fails on an arrow to a
higher layer, on a module outside every layer, and on any circle of imports.
"""

from __future__ import annotations

import ast
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "omrctl"

LAYERS: tuple[str, ...] = ("_omrctl", "core", "world", "loop", "view", "studies", "app")
"""The package's layers, lowest first (a layer is a top-level folder or module)."""

FACADE: tuple[str, ...] = ("__init__", "__main__", "_deprecated")
"""The top: the names users import from ``omrctl``, ``python -m omrctl``, old paths."""


@dataclass(frozen=True)
class Graph:
    """The package's modules and the import arrows between them."""

    modules: dict[str, bool]  # dotted name -> is a package (__init__)
    arrows: dict[str, set[str]]  # importer -> imported modules of the package


def _module_name(root: Path, path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    is_pkg = parts[-1] == "__init__"
    return ".".join(parts[:-1] if is_pkg else parts), is_pkg


def import_graph(root: Path) -> Graph:
    """Every module under ``root`` (a package directory) and the modules it imports."""
    pkg = root.name
    modules = dict(_module_name(root, p) for p in sorted(root.rglob("*.py")))
    modules.update({f"{pkg}.{p.name.split('.')[0]}": False for p in root.glob("_*.so")})
    modules.update({f"{pkg}.{p.stem}": False for p in root.glob("*.pyi")})
    arrows: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        name, is_pkg = _module_name(root, path)
        here = name.split(".") if is_pkg else name.split(".")[:-1]
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.split(".")[0] == pkg)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[: len(here) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.split(".")[0] != pkg:
                    continue
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in modules]
                found.update(subs or [target])
                if len(subs) < len(node.names) and subs:
                    found.add(target)
        arrows[name] = {m for m in found if m != name}
    return Graph(modules, arrows)


def layer_of(module: str, layers: Sequence[str], facade: Sequence[str]) -> int | None:
    """The rank of ``module``'s layer (the facade above every layer), or None."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in facade:
        return len(layers)
    return layers.index(parts[1]) if parts[1] in layers else None


def upward_imports(graph: Graph, layers: Sequence[str], facade: Sequence[str]) -> list[str]:
    """Every arrow that points up a layer, and every module outside the layers."""
    problems = []
    for module in sorted(graph.modules):
        if layer_of(module, layers, facade) is None:
            problems.append(f"{module} is in no layer (layers: {', '.join(layers)})")
    for src, targets in sorted(graph.arrows.items()):
        rank = layer_of(src, layers, facade)
        for dst in sorted(targets):
            to = layer_of(dst, layers, facade)
            if rank is not None and to is not None and to > rank:
                problems.append(f"{src} imports {dst}, a higher layer")
    return problems


def import_cycles(graph: Graph) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.arrows.get(v, ())):
            if w not in index:
                visit(w)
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
                cycles.append(sorted(component))

    for v in sorted(graph.arrows):
        if v not in index:
            visit(v)
    return cycles


def check(root: Path, layers: Sequence[str] = LAYERS, facade: Sequence[str] = FACADE) -> list[str]:
    """Everything wrong with ``root``'s layering, one line each (empty: all arrows down)."""
    graph = import_graph(root)
    return upward_imports(graph, layers, facade) + ["import cycle: " + " <-> ".join(c) for c in import_cycles(graph)]


def test_the_package_imports_only_downward_and_has_no_cycle() -> None:
    assert check(PACKAGE) == []


def test_every_layer_is_a_folder_and_the_root_holds_only_the_facade() -> None:
    roots = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert roots == sorted(f"{f}.py" for f in FACADE)
    assert all((PACKAGE / layer / "__init__.py").is_file() for layer in LAYERS[1:])


def test_the_checker_sees_every_import_of_the_package() -> None:
    graph = import_graph(PACKAGE)
    # a lazy import inside a function is an arrow too (the simulate command's MuJoCo plant)
    assert "omrctl.world.mujoco.plant" in graph.arrows["omrctl.app.one_run"]
    assert "omrctl.loop.engine" in graph.arrows["omrctl.loop"]
    assert {"omrctl._omrctl", "omrctl.core.params_io", "omrctl.app.cli"} <= set(graph.modules)


def _fake_package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "fake"
    for rel, text in {"__init__.py": "", "low/__init__.py": "", "high/__init__.py": "", **files}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


LOW_HIGH = ("low", "high")


def test_a_clean_fake_package_passes(tmp_path: Path) -> None:
    root = _fake_package(tmp_path, {"low/a.py": "X = 1\n", "high/b.py": "from ..low.a import X\n"})
    assert check(root, LOW_HIGH, FACADE) == []


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        # a low module imports a high one, at the top or lazily in a function
        ({"low/a.py": "from ..high import b\n", "high/b.py": ""}, "fake.low.a imports fake.high.b, a higher layer"),
        (
            {"low/a.py": "def f():\n    import fake.high.b\n", "high/b.py": ""},
            "fake.low.a imports fake.high.b, a higher layer",
        ),
        # a layer module imports the facade
        ({"low/a.py": "from .. import thing\n"}, "fake.low.a imports fake, a higher layer"),
        # a module outside every layer
        ({"stray.py": ""}, "fake.stray is in no layer (layers: low, high)"),
        # a circle inside one layer
        (
            {"low/a.py": "from . import b\n", "low/b.py": "from .a import X\n"},
            "import cycle: fake.low.a <-> fake.low.b",
        ),
    ],
)
def test_a_seeded_violation_fails_the_check(tmp_path: Path, files: dict[str, str], expected: str) -> None:
    problems = check(_fake_package(tmp_path, files), LOW_HIGH, FACADE)
    assert expected in problems, problems
