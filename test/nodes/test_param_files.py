"""config/<robot>.yaml is generated from the nodes' parameter tables: the files agree with the tables, and every
chain node started with a file runs with exactly its values (rcl's own params-file parser, real nodes)."""

from __future__ import annotations

import importlib

import pytest
import yaml

from lwl2_ros.nodes import param_files
from lwl2_ros.nodes.params import Param


@pytest.mark.parametrize("robot", param_files.SHIPPED_ROBOTS)
def test_the_shipped_files_are_what_the_tables_give(robot):
    path = param_files.config_dir() / f"{robot}.yaml"
    assert path.read_text() == param_files.render(robot), "regenerate: python -m lwl2_ros.nodes.param_files"
    assert param_files.main(["--check"]) == 0


def test_a_changed_default_or_an_unknown_override_is_caught(tmp_path):
    tables = {"collision_guard": (Param("jitter_s", 0.001, "slack", low=0.0, high=0.01),
                                  Param("pace_max_s", 1, "wait", kind="double"))}
    text = param_files.render("theo", overrides={"collision_guard": {"jitter_s": 0.002}}, tables=tables)
    values = yaml.safe_load(text)["collision_guard"]["ros__parameters"]
    assert values == {"jitter_s": 0.002, "pace_max_s": 1.0} and isinstance(values["pace_max_s"], float)
    assert "the node's default: 0.001" in text
    with pytest.raises(KeyError, match="no parameter"):
        param_files.render("theo", overrides={"collision_guard": {"jiter_s": 0.002}}, tables=tables)
    out = tmp_path / "theo.yaml"
    out.write_text("collision_guard: {}\n")
    assert param_files.main(["--check", "--robot", "theo", "--output", str(out)]) == 1


CLASSES = {"mocap_player": "MocapPlayer", "retargeter": "Retargeter", "transition_planner": "TransitionPlanner",
           "collision_guard": "CollisionGuard", "pybullet_sim": "PyBulletSim", "robot_driver": "RobotDriver"}


@pytest.mark.parametrize("node_name", param_files.CHAIN_NODES)
def test_each_chain_node_runs_with_the_files_values(ros, node_name):
    path = param_files.config_dir() / "coman.yaml"
    wanted = yaml.safe_load(path.read_text())[node_name]["ros__parameters"]
    module = importlib.import_module(f"lwl2_ros.nodes.{node_name}")
    node = ros.add(getattr(module, CLASSES[node_name])(context=ros.context,
                                                        cli_args=["--ros-args", "--params-file", str(path)]))
    declared = {spec.name for spec in module.PARAMETERS}
    assert set(wanted) <= declared
    for name in declared:
        assert node.has_parameter(name), f"{node_name} does not declare its table's {name}"
    for name, value in wanted.items():
        got = node.get_parameter(name).value
        assert (list(got) if isinstance(got, list | tuple) or hasattr(got, "tolist") else got) == value, name
    assert node.params["robot" if "robot" in declared else "topic"] == wanted["robot" if "robot" in declared
                                                                              else "topic"]
