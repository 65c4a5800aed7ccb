"""The public API of lwl2_ros.core (each package's `__all__`, exported lazily) and an import graph without cycles."""

from __future__ import annotations

import ast
import importlib
import json
import pkgutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lwl2_ros"
API_PACKAGES = ("lwl2_ros.core", "lwl2_ros.core.robot", "lwl2_ros.core.collision", "lwl2_ros.core.safety",
                "lwl2_ros.core.retarget", "lwl2_ros.core.data")


def package_init(name: str) -> Path:
    return ROOT.joinpath(*name.split("."), "__init__.py")


def is_type_checking(test: ast.expr) -> bool:
    """`if TYPE_CHECKING:` or `if typing.TYPE_CHECKING:`."""
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def type_checking_imports(path: Path) -> dict[str, str]:
    """{name: absolute module} of the `from ... import name` statements under a top-level `if TYPE_CHECKING:`."""
    out = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.If) and is_type_checking(node.test):
            for stmt in node.body:
                if isinstance(stmt, ast.ImportFrom) and stmt.level == 0 and stmt.module:
                    out.update({alias.asname or alias.name: stmt.module for alias in stmt.names})
    return out


# ---------------------------------------------------------------------------------------------------- the API
@pytest.mark.parametrize("name", API_PACKAGES)
def test_every_name_in_all_resolves_once(name: str) -> None:
    package = importlib.import_module(name)
    names = package.__all__
    assert names, f"{name} exports nothing"
    duplicates = sorted({n for n in names if names.count(n) > 1})
    assert not duplicates, f"{name}.__all__ lists {duplicates} more than once"
    for attr in names:
        assert getattr(package, attr) is not None, f"{name}.{attr}"
    namespace: dict[str, object] = {}
    exec(f"from {name} import *", namespace)  # the star import a user may write
    assert set(names) <= set(namespace)


@pytest.mark.parametrize("name", API_PACKAGES)
def test_type_checkers_see_the_names_the_loader_gives(name: str) -> None:
    """The `TYPE_CHECKING` imports of each `__init__` are exactly `__all__`, and name the module whose object
    the lazy loader returns."""
    package = importlib.import_module(name)
    declared = type_checking_imports(package_init(name))
    assert sorted(declared) == sorted(package.__all__), f"{name}: TYPE_CHECKING imports and __all__ differ"
    for attr, module in declared.items():
        assert getattr(package, attr) is getattr(importlib.import_module(module), attr), f"{name}.{attr}"


@pytest.mark.parametrize("name", API_PACKAGES)
def test_no_export_is_named_like_a_submodule(name: str) -> None:
    """Importing a submodule sets the package attribute of its name, so such an export would turn into a module."""
    package = importlib.import_module(name)
    submodules = {info.name for info in pkgutil.iter_modules(package.__path__)}
    assert not submodules & set(package.__all__), f"{name} exports names of its submodules"


def test_a_name_exported_twice_is_the_same_object() -> None:
    core = importlib.import_module("lwl2_ros.core")
    for name in API_PACKAGES[1:]:
        package = importlib.import_module(name)
        for attr in set(core.__all__) & set(package.__all__):
            assert getattr(core, attr) is getattr(package, attr), f"lwl2_ros.core.{attr} is not {name}.{attr}"


@pytest.mark.parametrize("name", API_PACKAGES)
def test_the_lazy_loader_refuses_unknown_names(name: str) -> None:
    package = importlib.import_module(name)
    with pytest.raises(AttributeError, match="no_such_name"):
        package.no_such_name  # noqa: B018 - the attribute access is the test
    assert not hasattr(package, "no_such_name")
    with pytest.raises(ImportError):
        exec(f"from {name} import no_such_name", {})
    assert set(package.__all__) <= set(dir(package))


def test_importing_one_module_imports_no_other_part_of_the_package() -> None:
    """The judge imports `robot_spec`: its packages' `__init__`s load none of their modules (robot_spec itself needs
    only the errors and `share_dirs`, where robot folders are found)."""
    code = ("import sys, json; import lwl2_ros.core.robot.robot_spec; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('lwl2_ros'))))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          check=True)
    loaded = set(json.loads(proc.stdout.strip().splitlines()[-1]))
    assert loaded == {"lwl2_ros", "lwl2_ros.core", "lwl2_ros.core._lazy", "lwl2_ros.core.errors",
                      "lwl2_ros.core.share_dirs", "lwl2_ros.core.robot", "lwl2_ros.core.robot.robot_spec"}


# ---------------------------------------------------------------------------------------------------- import cycles
def module_names(root: Path) -> dict[str, Path]:
    """{dotted name: file} of every module of the package at `root` (its extension and stub-only modules too)."""
    out = {}
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".py", ".pyi", ".so") or "__pycache__" in path.parts:
            continue
        parts = path.relative_to(root.parent).parts
        stem = parts[-1].split(".")[0]
        dotted = ".".join(parts[:-1] if stem == "__init__" else (*parts[:-1], stem))
        if path.suffix == ".py" or dotted not in out:
            out[dotted] = path
    return out


def run_time_imports(body: list[ast.stmt]) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements a module runs when it is imported: not those in functions, nor under
    `if TYPE_CHECKING:` (its `else:` runs)."""
    for node in body:
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        elif isinstance(node, ast.If) and is_type_checking(node.test):
            yield from run_time_imports(node.orelse)
        else:
            for field in ("body", "orelse", "finalbody", "handlers", "cases"):
                for child in getattr(node, field, []):
                    yield from run_time_imports(child.body if isinstance(child, ast.excepthandler | ast.match_case)
                                                else [child])


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module → the package's modules its import runs first: a module imported, its parent packages (not the
    importer's own, which are loaded before it), and for `from P import N` where N is no module, P itself and,
    when P exports N lazily (its `TYPE_CHECKING` imports), N's module."""
    modules = module_names(root)
    lazy = {name: type_checking_imports(path) for name, path in modules.items() if path.name == "__init__.py"}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        if path.suffix != ".py":
            graph[name] = set()
            continue
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        own = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 2)}
        edges: set[str] = set()

        def load(module: str, _own: set[str] = own, _edges: set[str] = edges) -> None:
            parts = module.split(".")
            _edges.update(m for m in (".".join(parts[:i]) for i in range(1, len(parts) + 1))
                          if m in modules and m not in _own)

        for node in run_time_imports(ast.parse(path.read_text()).body):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    load(alias.name)
                continue
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            load(source)
            for alias in node.names:
                if f"{source}.{alias.name}" in modules:
                    load(f"{source}.{alias.name}")
                elif source in modules and source != name:
                    edges.add(source)
                    if alias.name in lazy.get(source, {}):
                        load(lazy[source][alias.name])
        graph[name] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (a, b, ..., a) in each strongly connected component of more than one module (or with a
    self-import), found by Tarjan's algorithm and a search inside the component."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                components.append(component)

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph) + 100))
    try:
        for v in sorted(graph):
            if v not in index:
                connect(v)
    finally:
        sys.setrecursionlimit(limit)
    out = []
    for component in components:
        start = min(component)
        came_from: dict[str, str] = {}
        frontier = [start]
        while frontier and start not in came_from:  # breadth first back to start: a shortest cycle through it
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & component):
                    if w not in came_from:
                        came_from[w] = v
                        nxt.append(w)
            frontier = nxt
        path = [start]
        while len(path) == 1 or path[-1] != start:
            path.append(came_from[path[-1]])
        out.append(path[::-1])
    return out


def test_the_import_graph_of_lwl2_ros_has_no_cycle() -> None:
    found = cycles(import_graph(PACKAGE))
    for cycle in found:
        print("import cycle:", " -> ".join(cycle))
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


def write_package(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "pkg"


def test_the_cycle_check_finds_a_cycle_and_ignores_deferred_imports(tmp_path: Path) -> None:
    """Fault injected on purpose: a → b → c → a through module-level imports (relative, absolute and a package's
    lazy export) is found; imports in functions and under TYPE_CHECKING are not edges."""
    pkg = write_package(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a.py": "from . import b\n",
        "pkg/b.py": "from pkg.sub import C\n",
        "pkg/sub/__init__.py": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.sub.c import C\n"
                                "else:\n    pass\n"),
        "pkg/sub/c.py": "try:\n    import pkg.a\nexcept ImportError:\n    pass\nC = 1\n",
        "pkg/d.py": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import e\n"
                     "def f():\n    from pkg import e\n"),
        "pkg/e.py": "from pkg import d\n",
    })
    graph = import_graph(pkg)
    assert graph["pkg.d"] == set() and graph["pkg.e"] == {"pkg.d"}
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"]]


def test_modules_of_core_import_from_the_defining_module_not_a_package() -> None:
    """Inside lwl2_ros.core a module never takes a name from a package's lazy exports at import time (that would
    make the package's loader part of the import order)."""
    modules = module_names(PACKAGE)
    for name, path in modules.items():
        if not name.startswith("lwl2_ros.core") or path.suffix != ".py":
            continue
        for node in run_time_imports(ast.parse(path.read_text()).body):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in API_PACKAGES:
                names = [a.name for a in node.names if f"{node.module}.{a.name}" not in modules]
                assert not names, f"{path}: from {node.module} import {names}: import from their modules instead"
