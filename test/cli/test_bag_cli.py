"""`lwl2 bag info` and `lwl2 bag from-mocap` on bags and a BVH clip written in tmp_path."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lwl2_ros.cli.main import main
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton
from lwl2_ros.io.bags import read_skeleton_bag, write_joint_state_bag, write_skeleton_bag

# A tiny MotionBuilder-named BVH (cm): hips, spine, both arms and legs; 3 rotation channels per joint.
BVH_JOINTS = [  # (name, parent, offset)
    ("Hips", None, (0, 95, 0)), ("Spine", "Hips", (0, 20, 0)), ("RightArm", "Spine", (-18, 25, 0)),
    ("RightForeArm", "RightArm", (-28, 0, 0)), ("RightHand", "RightForeArm", (-25, 0, 0)),
    ("LeftArm", "Spine", (18, 25, 0)), ("LeftForeArm", "LeftArm", (28, 0, 0)),
    ("LeftHand", "LeftForeArm", (25, 0, 0)), ("RightUpLeg", "Hips", (-9, -5, 0)), ("LeftUpLeg", "Hips", (9, -5, 0)),
]


def write_bvh(path, frames: int = 12) -> None:
    children: dict[str | None, list[int]] = {}
    for i, (_, parent, _) in enumerate(BVH_JOINTS):
        children.setdefault(parent, []).append(i)
    lines = ["HIERARCHY"]

    def emit(i: int, depth: int) -> None:
        name, parent, off = BVH_JOINTS[i]
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if parent is None else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {off[0]} {off[1]} {off[2]}")
        chans = "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" if parent is None else \
            "3 Zrotation Xrotation Yrotation"
        lines.append(f"{pad}  CHANNELS {chans}")
        kids = children.get(name, [])
        for k in kids:
            emit(k, depth + 1)
        if not kids:
            lines.extend([f"{pad}  End Site", pad + "  {", f"{pad}    OFFSET 0 -5 0", pad + "  }"])
        lines.append(pad + "}")

    emit(children[None][0], 0)
    rng = np.random.default_rng(3)
    n_channels = 6 + 3 * (len(BVH_JOINTS) - 1)
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.04"]
    for f in range(frames):
        values = rng.uniform(-20, 20, n_channels)
        values[:3] = (f * 0.5, 95.0, 0.0)
        lines.append(" ".join(f"{v:.4f}" for v in values))
    path.write_text("\n".join(lines) + "\n")


def last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def skeleton(frames: int = 20) -> Skeleton:
    pos = np.random.default_rng(0).normal(size=(frames, 7, 3))  # (T, J, 3)
    return Skeleton(KEYPOINTS, pos, 25.0, {k: k for k in KEYPOINTS}, source="gen", license="CC0-1.0")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_info_json(tmp_path, capsys, storage):
    bag = write_skeleton_bag(skeleton(), tmp_path / "sk", storage=storage, start_ns=2 * 10**9)
    assert main(["bag", "info", str(bag), "--json"]) == 0
    data = last_json(capsys)
    assert data["storage"] == storage and data["messages"] == 21
    assert {t["topic"]: (t["type"], t["count"]) for t in data["topics"]} == {
        "/mocap/skeleton": ("geometry_msgs/msg/PoseArray", 20), "/mocap/skeleton_info": ("std_msgs/msg/String", 1)}
    assert data["duration_s"] == pytest.approx(19 / 25.0, abs=1e-9)
    assert data["start_ns"] == 2 * 10**9
    assert data["size_bytes"] > 0
    assert data["skeletons"]["/mocap/skeleton"] == {"joints": 7, "fps": 25.0, "source": "gen", "license": "CC0-1.0"}


def test_bag_info_joint_states_and_errors(tmp_path, capsys):
    bag = write_joint_state_bag(tmp_path / "js", ["a", "b"], np.arange(5) * 0.01, np.zeros((5, 2)))
    assert main(["bag", "info", str(bag), "--json"]) == 0
    data = last_json(capsys)
    assert data["topics"] == [{"topic": "/joint_commands", "type": "sensor_msgs/msg/JointState", "count": 5,
                               "latched": False}]
    assert data["skeletons"] == {}
    assert main(["bag", "info", str(tmp_path / "missing")]) == 1
    assert "missing: no such bag" in capsys.readouterr().err


def test_from_mocap_bag_to_bag(tmp_path, capsys):
    src = write_skeleton_bag(skeleton(), tmp_path / "src")
    out = tmp_path / "out"
    argv = ["bag", "from-mocap", str(src), "-o", str(out), "--storage", "sqlite3", "--topic", "/actor/skeleton",
            "--json"]
    assert main(argv) == 0
    data = last_json(capsys)
    assert data["frames"] == 20 and data["joints"] == 7 and data["fps"] == 25.0
    assert data["duration_s"] == pytest.approx(19 / 25.0) and data["size_bytes"] > 0
    assert data["storage"] == "sqlite3" and data["topic"] == "/actor/skeleton" and data["license"] == "CC0-1.0"
    back = read_skeleton_bag(out)
    np.testing.assert_allclose(back.positions, skeleton().positions, rtol=0, atol=1e-12)
    assert back.meta["topic"] == "/actor/skeleton"
    assert main(argv) == 1
    assert "exists already; pass --force" in capsys.readouterr().err
    assert main([*argv, "--force"]) == 0
    (tmp_path / "notabag").mkdir()
    assert main(["bag", "from-mocap", str(src), "-o", str(tmp_path / "notabag"), "--force"]) == 1
    assert "not a rosbag2 folder" in capsys.readouterr().err


def test_from_mocap_bvh(tmp_path, capsys):
    from lwl2_ros.io.mocap import load_clip

    clip = tmp_path / "tiny.bvh"
    write_bvh(clip)
    out = tmp_path / "tiny_bag"
    assert main(["bag", "from-mocap", str(clip), "-o", str(out), "--json"]) == 0
    data = last_json(capsys)
    ref = load_clip(clip)
    assert data["frames"] == ref.n_frames == 12
    assert data["joints"] == len(ref.names) and data["fps"] == pytest.approx(25.0)
    back = read_skeleton_bag(out)
    assert back.names == ref.names and back.keypoints == ref.keypoints and back.fps == ref.fps
    np.testing.assert_allclose(back.positions, ref.positions, rtol=0, atol=1e-12)
    assert back.source == ref.source and back.meta["family"] == "cmu_motionbuilder"
