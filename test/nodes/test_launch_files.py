"""launch/*.launch.py: valid Python that imports launch lazily; with stand-ins for launch and launch_ros,
generate_launch_description names only installed executables and declared arguments, and every node runs in the
`namespace` argument's namespace with the params file keyed for it; robot_state_publisher gets the robot's URDF (its
meshes as existing file:// URIs) and the chain then publishes none, RViz opens config/lwl2.rviz, whose displays
show the chain's topics."""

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
        "launch_ros.parameter_descriptions": ["ParameterValue"],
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
    nodes = [e for e in entities if type(e).__name__ == "Node" and e.kwargs["package"] == "lwl2_ros"]
    others = {e.kwargs["package"] for e in entities if type(e).__name__ == "Node"} - {"lwl2_ros"}
    assert others == {"robot_state_publisher", "tf2_ros", "rviz2"}
    assert {"robot", "params_file", "suite", "namespace", "rsp", "rviz", "markers", "mocap_frame"} <= declared
    scripts = console_scripts()
    for node in nodes:
        assert node.kwargs["package"] == "lwl2_ros" and node.kwargs["executable"] in scripts
        params = node.kwargs["parameters"][0]  # config/<robot>.yaml by default, keyed for the namespace
        assert type(params).__name__ == "NamespacedParams" and params.params_file.args[0] == "params_file"
        assert params.namespace.args[0] == "namespace" and node.kwargs["namespace"].args[0] == "namespace"
    used = {n.kwargs["executable"] for n in nodes}
    assert "suite" in used and {"retargeter", "transition_planner", "collision_guard"} <= used
    assert ("pybullet_sim" in used) != ("robot_driver" in used) and "skeleton_markers" in used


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


def described(path, monkeypatch):
    """(the entities of `path`'s launch description, a context stand-in giving `values`) under the stand-ins."""
    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    utilities = types.ModuleType("launch.utilities")
    utilities.perform_substitutions = lambda context, subs: "".join(
        s if isinstance(s, str) else context["values"][s.args[0]] for s in subs)
    monkeypatch.setitem(sys.modules, "launch.utilities", utilities)
    spec = importlib.util.spec_from_file_location(path.stem.replace(".", "_"), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description().args[0]


def python_expression(expr, values: dict[str, str]) -> object:
    """What a PythonExpression stand-in evaluates to, with LaunchConfiguration stand-ins read from `values`."""
    return eval("".join(p if isinstance(p, str) else values[p.args[0]] for p in expr.args[0]))


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
@pytest.mark.parametrize("robot", ["theo", "coman"])
def test_robot_state_publisher_markers_and_rviz(path, robot, monkeypatch):
    from lwl2_ros.core.robot.robot_spec import load_robot

    entities = described(path, monkeypatch)
    nodes = {e.kwargs["executable"]: e for e in entities if type(e).__name__ == "Node"}
    defaults = {e.args[0]: e.kwargs.get("default_value") for e in entities
                if type(e).__name__ == "DeclareLaunchArgument"}
    assert (defaults["rsp"], defaults["rviz"], defaults["markers"], defaults["mocap_frame"]) == (
        "true", "false", "true", "world")
    context = {"values": {"robot": robot}}
    spec = load_robot(robot)

    rsp = nodes["robot_state_publisher"]
    assert rsp.kwargs["package"] == "robot_state_publisher" and rsp.kwargs["condition"].args[0].args[0] == "rsp"
    assert rsp.kwargs["namespace"].args[0] == "namespace"
    value = rsp.kwargs["parameters"][0]["robot_description"]
    assert value.kwargs["value_type"] is str
    urdf = value.args[0].perform(context)
    names = re.findall(r'filename="([^"]*)"', urdf)
    assert all(n.startswith("file:///") and Path(n[len("file://"):]).is_file() for n in names)
    plain = re.sub(r'filename="[^"]*"', "", urdf)
    assert plain == re.sub(r'filename="[^"]*"', "", spec.urdf_path.read_text())  # only the mesh names differ
    if robot == "theo":
        assert names  # Theo has meshes

    own = [n for name, n in nodes.items() if name in ("pybullet_sim", "robot_driver")][0]
    expr = own.kwargs["parameters"][1]["publish_description"]
    assert python_expression(expr, {"rsp": "true"}) is False and python_expression(expr, {"rsp": "false"}) is True

    tf = nodes["static_transform_publisher"]
    assert tf.kwargs["package"] == "tf2_ros" and tf.kwargs["condition"].args[0].args[0] == "rsp"
    args = tf.kwargs["arguments"]
    assert args[0] == "--frame-id" and args[1].args[0] == "mocap_frame" and args[2] == "--child-frame-id"
    assert args[3].perform(context) == spec.base_link

    markers = nodes["skeleton_markers"]
    assert markers.kwargs["condition"].args[0].args[0] == "markers"

    rviz = nodes["rviz2"]
    assert rviz.kwargs["package"] == "rviz2" and rviz.kwargs["condition"].args[0].args[0] == "rviz"
    args = rviz.kwargs["arguments"]
    assert args[0] == "-d" and args[1].args[0][1:] == ["config", "lwl2.rviz"]
    assert (ROOT / "config" / "lwl2.rviz").is_file()
    assert args[2] == "-f" and args[3].perform(context) == spec.base_link


def test_rviz_config_shows_the_chain():
    """config/lwl2.rviz is RViz2 YAML: fixed frame Theo's base link; RobotModel on /robot_description (transient
    local, as it is published), TF, the capsules and the skeleton markers, on the topics of topics.py."""
    import yaml

    from lwl2_ros.core.robot.robot_spec import load_robot
    from lwl2_ros.nodes.topics import CAPSULES, DESCRIPTION, MARKERS

    config = yaml.safe_load((ROOT / "config" / "lwl2.rviz").read_text())
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == load_robot("theo").base_link
    displays = {d["Class"]: [] for d in manager["Displays"]}
    for d in manager["Displays"]:
        displays[d["Class"]].append(d)
        assert d["Enabled"] is True and d["Name"]
    assert {"rviz_default_plugins/RobotModel", "rviz_default_plugins/TF",
            "rviz_default_plugins/MarkerArray"} <= set(displays)
    (model,) = displays["rviz_default_plugins/RobotModel"]
    assert model["Description Source"] == "Topic"
    assert model["Description Topic"]["Value"] == "/" + DESCRIPTION
    assert model["Description Topic"]["Durability Policy"] == "Transient Local"
    topics = {d["Topic"]["Value"]: d for d in displays["rviz_default_plugins/MarkerArray"]}
    assert set(topics) == {"/" + CAPSULES, "/" + MARKERS}
    assert topics["/" + CAPSULES]["Namespaces"] == {"lwl2_capsules": True, "lwl2_clearance": True}
    assert topics["/" + MARKERS]["Namespaces"] == {"lwl2_skeleton": True}
    assert all(d["Topic"]["Reliability Policy"] == "Reliable" for d in topics.values())
