"""DESIGN §2 layers: core imports no rclpy/torch/messages; only nodes import rclpy; no torch at run time."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "lwl2_ros"
ROS = ("rclpy", "rosidl", "rcl_interfaces", "launch", "ament")


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def modules(sub: str) -> list[Path]:
    return sorted((PACKAGE / sub).rglob("*.py"))


def is_ros(name: str) -> bool:
    return name.startswith(ROS) or name.endswith("_msgs")


def test_core_is_pure():
    assert modules("core")
    for path in modules("core"):
        bad = {n for n in imports(path) if is_ros(n) or n == "torch"}
        assert not bad, f"{path} imports {bad}"


def test_only_nodes_import_ros():
    for sub in ("core", "io", "sim", "learning", "cli", "judge"):
        for path in modules(sub):
            bad = {n for n in imports(path) if is_ros(n)}
            assert not bad, f"{path} imports {bad} (only lwl2_ros/nodes may)"


def test_no_torch_outside_learning_and_training_commands():
    for sub in ("core", "io", "sim", "nodes"):
        for path in modules(sub):
            assert "torch" not in imports(path), f"{path} imports torch"


def lwl2_imports(path: Path) -> set[str]:
    """The lwl2_ros modules a file imports, relative imports resolved (`lwl2_ros.core.robot.robot_spec`, ...)."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name.startswith("lwl2_ros")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.startswith("lwl2_ros"):
                names |= {module} if node.module or not node.level else {f"{module}.{a.name}" for a in node.names}
    return names


JUDGE_MAY_IMPORT = ("lwl2_ros.judge", "lwl2_ros.core.robot.robot_spec", "lwl2_ros.core.errors")


def test_judge_is_independent():
    """The judge of `lwl2 bench faults` builds its own models: from lwl2_ros it imports only core.robot_spec
    (which URDF, which joints) and core.errors, nothing of the checkers it judges; and no ROS."""
    assert modules("judge")
    for path in modules("judge"):
        bad = {n for n in lwl2_imports(path) if not n.startswith(JUDGE_MAY_IMPORT)}
        assert not bad, f"{path} imports {bad}: the judge must not use the project's own checkers"
        ros = {n for n in imports(path) if is_ros(n) or n == "torch"}
        assert not ros, f"{path} imports {ros}"


def test_no_module_imports_another_modules_private_names():
    """`from m import _name`, or `m._name` on an imported module, reaches into another module's internals (the
    compiled `_native` module aside)."""
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text())
        modules = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
                   and n.module.startswith(("lwl2_ros", ".")) | (n.level > 0) for a in n.names}
        modules |= {(a.asname or a.name).split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                    for a in n.names if a.name.startswith("lwl2_ros")}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                private = [a.name for a in node.names if a.name.startswith("_") and a.name != "_native"]
                assert not private, f"{path}:{node.lineno} imports the private {private} of {node.module}"
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules
                    and node.attr.startswith("_") and not node.attr.startswith("__") and node.attr != "_native"):
                assert False, f"{path}:{node.lineno} uses the private {node.value.id}.{node.attr}"
