"""The planner's pose graph load (`transition_planner.load_graph`): a truncated, bit-flipped, unlisted or foreign
graph is a clear configuration error naming the file (the node exits with it), never a traceback."""

from __future__ import annotations

import hashlib
import json
import shutil

import pytest

from lwl2_ros.core.robot.robot_spec import load_robot
from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.robot_models import RobotModels
from lwl2_ros.nodes.transition_planner import load_graph


@pytest.fixture(scope="module")
def theo() -> RobotModels:
    return RobotModels.load("theo")


@pytest.fixture
def folder(tmp_path):
    dst = tmp_path / "lwl2"
    shutil.copytree(load_robot("theo").folder / "lwl2", dst)
    return dst


def _forge(folder) -> None:
    """Fault injected on purpose: the manifest's checksum rewritten to match a damaged graph file."""
    doc = json.loads((folder / "manifest.json").read_text())
    doc["files"]["pose_graph"]["sha256"] = hashlib.sha256((folder / "pose_graph.npz").read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(doc))


@pytest.mark.parametrize("damage", ["truncated", "bit_flipped"])
def test_damaged_graph_is_a_clear_error(folder, theo, damage):
    assert load_graph("", str(folder), theo).n_nodes == 10_000  # the intact copy loads
    path = folder / "pose_graph.npz"
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    else:
        data[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(data))
    with pytest.raises(NodeConfigError, match=r"pose_graph.npz.*sha256 .* does not match"):
        load_graph("", str(folder), theo)
    _forge(folder)
    with pytest.raises(NodeConfigError, match=r"pose_graph.npz: not a readable pose graph"):
        load_graph(str(path), "", theo)


def test_unlisted_or_foreign_graph_is_refused(folder, theo):
    coman = RobotModels.load("coman")
    with pytest.raises(NodeConfigError, match="robot 'theo'.* not 'coman'"):
        load_graph("", str(folder), coman)
    doc = json.loads((folder / "manifest.json").read_text())
    del doc["files"]["pose_graph"]
    (folder / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(NodeConfigError, match="files.pose_graph .* is missing"):
        load_graph("", str(folder), theo)
