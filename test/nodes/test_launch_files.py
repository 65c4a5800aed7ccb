"""launch/*.launch.py: valid Python that imports launch lazily; with stand-ins for launch and launch_ros,
generate_launch_description names only installed executables and declared arguments, and every node runs in the
`namespace` argument's namespace with the params file keyed for it."""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "launch").glob("*.launch.py"))


class Recorded:
    """Any launch class: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def stand_ins() -> dict[str, types.ModuleType]:
    names = {
        "launch": ["LaunchDescription", "Substitution"],
        "launch.actions": ["DeclareLaunchArgument"],
        "launch.conditions": ["IfCondition", "UnlessCondition"],
        "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution", "PythonExpression"],
        "launch_ros.actions": ["Node"],
        "launch_ros.substitutions": ["FindPackageShare"],
        "launch_ros": [],
    }
    modules = {}
    for mod, classes in names.items():
        m = types.ModuleType(mod)
        for c in classes:
            setattr(m, c, type(c, (Recorded,), {}))
        modules[mod] = m
    return modules


def console_scripts() -> set[str]:
    text = (ROOT / "setup.py").read_text()
    modules = re.search(r"NODE_MODULES = \(([^)]*)\)", text, re.S).group(1)
    return set(re.findall(r'"(\w+)"', modules))


def test_there_are_launch_files():
    assert {f.name for f in FILES} == {"sim.launch.py", "real_robot.launch.py"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_compiles_and_imports_launch_lazily(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    compile(tree, str(path), "exec")
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    assert not top, "launch must be imported inside generate_launch_description"
    assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description" for n in tree.body)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_description_with_stand_ins(path, monkeypatch):
    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location(path.stem.replace(".", "_"), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    entities = description.args[0]
    declared = {e.args[0] for e in entities if type(e).__name__ == "DeclareLaunchArgument"}
    nodes = [e for e in entities if type(e).__name__ == "Node"]
    assert {"robot", "params_file", "suite", "namespace"} <= declared
    scripts = console_scripts()
    for node in nodes:
        assert node.kwargs["package"] == "lwl2_ros" and node.kwargs["executable"] in scripts
        params = node.kwargs["parameters"][0]  # config/<robot>.yaml by default, keyed for the namespace
        assert type(params).__name__ == "NamespacedParams" and params.params_file.args[0] == "params_file"
        assert params.namespace.args[0] == "namespace" and node.kwargs["namespace"].args[0] == "namespace"
    used = {n.kwargs["executable"] for n in nodes}
    assert "suite" in used and {"retargeter", "transition_planner", "collision_guard"} <= used
    assert ("pybullet_sim" in used) != ("robot_driver" in used)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_the_params_file_follows_the_namespace(path, monkeypatch, tmp_path):
    """NamespacedParams.perform: the file itself in the root namespace; in `/theo_a` (given, or relative under a
    pushed namespace) a copy whose node keys are `/theo_a/<node>`."""
    import yaml

    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    utilities = types.ModuleType("launch.utilities")
    utilities.perform_substitutions = lambda context, subs: "".join(context["values"][s.args[0]] for s in subs)
    monkeypatch.setitem(sys.modules, "launch.utilities", utilities)
    spec = importlib.util.spec_from_file_location(path.stem.replace(".", "_"), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    nodes = [e for e in module.generate_launch_description().args[0] if type(e).__name__ == "Node"]
    params = nodes[0].kwargs["parameters"][0]
    source = ROOT / "config" / "theo.yaml"

    class Context(dict):
        launch_configurations: dict[str, str] = {}

    root = Context(values={"params_file": str(source), "namespace": ""})
    assert params.perform(root) == str(source)
    for namespace, pushed in (("/theo_a", ""), ("theo_a", ""), ("b", "/theo_a")):
        context = Context(values={"params_file": str(source), "namespace": namespace})
        context.launch_configurations = {"ros_namespace": pushed} if pushed else {}
        where = "/theo_a" if pushed == "" else "/theo_a/b"
        copy = yaml.safe_load(Path(params.perform(context)).read_text())
        assert set(copy) == {f"{where}/{k}" for k in yaml.safe_load(source.read_text())}
