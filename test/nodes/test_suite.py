"""The suite (all nodes on one executor) in rclpy, with config/<robot>.yaml: mocap → /joint_commands with the
skeleton's stamps, every command safe; every parameter in the config files is declared by its node."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import Harness, diagnostics_text
from rclpy.context import Context
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.robot_models import RobotModels
from lwl2_ros.nodes.suite import NODE_CLASSES, build_suite, node_factory, parse_nodes
from lwl2_ros.nodes.topics import DIAG_QOS

ROOT = Path(__file__).resolve().parents[2]


def harness(args: list[str]) -> Harness:
    context = Context()
    rclpy.init(context=context, args=["--ros-args", *args])
    return Harness(context)


def close(h: Harness) -> None:
    h.close()
    rclpy.try_shutdown(context=h.context)


def test_pipeline_in_one_process(tmp_path):
    override = tmp_path / "override.yaml"
    override.write_text(yaml.safe_dump({
        "mocap_player": {"ros__parameters": {"source": "walk"}},
        "retargeter": {"ros__parameters": {"method": "ik"}},
    }))
    h = harness(["--params-file", str(ROOT / "config" / "theo.yaml"), "--params-file", str(override)])
    try:
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)  # the probe keeps every message
        sent: set[tuple[int, int]] = set()
        stamps: Counter[tuple[int, int]] = Counter()  # command stamps, counted
        commands: list[JointState] = []
        carried = [0]  # commands whose stamp is a skeleton's (either may be taken from its queue first)

        def on_command(msg: JointState) -> None:
            key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            commands.append(msg)
            stamps[key] += 1
            carried[0] += key in sent

        def on_skeleton(msg: PoseArray) -> None:
            key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            sent.add(key)
            carried[0] += stamps[key]

        h.probe.create_subscription(PoseArray, "/mocap/skeleton", on_skeleton, deep)
        h.probe.create_subscription(JointState, "/joint_commands", on_command, deep)
        diags = h.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
        for node in build_suite(["retargeter", "transition_planner", "collision_guard", "pybullet_sim",
                                 "mocap_player"], context=h.context):
            h.add(node)
        ok = h.spin_until(lambda: carried[0] > 30, timeout=30.0)  # the skeleton's stamps reach the robot
        assert ok, diagnostics_text(diags)[-3000:]
        judge = RobotModels.load("theo", second_opinion=True)
        q = np.array([m.position for m in commands])
        assert np.all(np.abs(np.diff(q, axis=0)) <= judge.kin.velocity_limit * 0.008 * 2 + 1e-9)
        assert all(judge.checker.is_feasible(x) for x in q)
        assert np.max(np.abs(q[-1] - q[0])) > 0.05  # it moved
    finally:
        close(h)


@pytest.mark.parametrize("robot", ["theo", "coman"])
def test_config_files_name_only_declared_parameters(robot):
    path = ROOT / "config" / f"{robot}.yaml"
    config = yaml.safe_load(path.read_text())
    assert set(config) == set(NODE_CLASSES) - {"suite"}
    h = harness(["--params-file", str(path)])
    try:
        for name, section in config.items():
            node = h.add(node_factory(name)(context=h.context))
            assert node.get_name() == name
            for key, value in section["ros__parameters"].items():
                assert node.has_parameter(key), f"{path}: {name}.{key} is not a parameter of the node"
                got = node.get_parameter(key).value
                assert (list(got) if isinstance(value, list) else got) == value, (name, key)
            if "robot" in section["ros__parameters"]:
                assert node.models.kin.spec.name == robot
    finally:
        close(h)


def test_node_lists():
    assert parse_nodes("retargeter, collision_guard") == ["retargeter", "collision_guard"]
    with pytest.raises(NodeConfigError, match="unknown"):
        parse_nodes("retargeter,planner")
    with pytest.raises(NodeConfigError, match="twice"):
        parse_nodes(["retargeter", "retargeter"])
    with pytest.raises(NodeConfigError, match="choose one"):
        parse_nodes("pybullet_sim,robot_driver")


@pytest.mark.parametrize("node, arg, words", [
    ("transition_planner", "control_period_s:=0.5", "control_period_s"),
    ("robot_driver", "output_type:=can_bus", "can_bus"),
    ("collision_guard", "robot:=no_such_robot", "no_such_robot"),
])
def test_bad_parameters_are_refused_with_the_reason(node, arg, words):
    h = harness(["-p", arg])
    try:
        with pytest.raises(NodeConfigError, match=words):
            node_factory(node)(context=h.context)
    finally:
        close(h)
