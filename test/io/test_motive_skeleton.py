"""io/motive_skeleton.py: bone trees, parent-relative → world poses, y up → z up, the bone map, the capture clock;
and the simulator's Motive rig reproducing a clip's keypoints through them."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.io.motive_skeleton import (
    Bone,
    BoneMap,
    BoneTree,
    ClockMap,
    MotiveSkeletonError,
    keypoint_positions,
    matrix_to_quat,
    quat_to_matrix,
    y_up_to_z_up,
    z_up_to_y_up,
)
from lwl2_ros.nodes.natnet_bridge import default_bone_map


def rot_z(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


def test_a_chain_of_local_poses_becomes_world_poses():
    # described children first: the order of the chain comes from the parents, not the listing
    tree = BoneTree([Bone(3, "Hand", 2), Bone(2, "FArm", 1), Bone(1, "UArm", 0)], "arm")
    assert [tree.names[i] for i in tree.order] == ["UArm", "FArm", "Hand"]
    q90 = matrix_to_quat(rot_z(np.pi / 2))  # (4,)
    pos = np.array([[0.3, 0.0, 0.0], [0.3, 0.0, 0.0], [1.0, 2.0, 3.0]])  # Hand, FArm, UArm
    quat = np.array([[0, 0, 0, 1.0], q90, q90])
    g_pos, g_rot = tree.to_global(pos, quat)
    # UArm at (1, 2, 3) turned 90° about z: FArm's (0.3, 0, 0) goes to +y; FArm turned 90° more: Hand's (0.3, 0, 0)
    # goes to -x
    np.testing.assert_allclose(g_pos[2], [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(g_pos[1], [1, 2.3, 3], atol=1e-12)
    np.testing.assert_allclose(g_pos[0], [0.7, 2.3, 3], atol=1e-12)
    np.testing.assert_allclose(g_rot[0], rot_z(np.pi), atol=1e-12)


def test_random_rotations_round_trip_through_quaternions():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, 3:])
    r = quat_to_matrix(q)  # (50, 3, 3)
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    np.testing.assert_allclose(matrix_to_quat(r), q, atol=1e-12)


def test_y_up_becomes_z_up_by_a_proper_rotation():
    p = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(y_up_to_z_up(p), [[3.0, 1.0, 2.0]])  # Motive's up (y) is our z
    np.testing.assert_array_equal(z_up_to_y_up(y_up_to_z_up(p)), p)
    perm = y_up_to_z_up(np.eye(3))
    assert np.isclose(np.linalg.det(perm), 1.0)


def test_bad_trees_are_refused_with_the_bones_named():
    with pytest.raises(MotiveSkeletonError, match="cycle"):
        BoneTree([Bone(1, "A", 2), Bone(2, "B", 1)], "loop")
    with pytest.raises(MotiveSkeletonError, match="parents that are not bones"):
        BoneTree([Bone(1, "A", 0), Bone(2, "B", 7)], "orphan")
    tree = BoneTree([Bone(1, "A", 0)], "one")
    with pytest.raises(MotiveSkeletonError, match="bone id 9"):
        tree.rows([9])
    assert list(tree.rows([(4 << 16) | 1])) == [0]  # Motive's encoded id: skeleton 4, bone 1


@pytest.mark.parametrize("names", [
    ["Hip", "LUArm", "LFArm", "LHand", "RUArm", "RFArm", "RHand", "LThigh", "RThigh", "LShoulder", "RShoulder"],
    ["Hips", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm",
     "RightHand", "LeftUpLeg", "RightUpLeg"],  # FBX: LeftShoulder is the clavicle
    ["Hips", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", "RightCollar", "RightShoulder", "RightElbow",
     "RightWrist", "LeftHip", "RightHip"],  # BVH: LeftShoulder is the upper arm
])
def test_the_shipped_bone_map_finds_the_arm_in_every_naming(names):
    bmap = BoneMap.load(default_bone_map())
    tree = BoneTree([Bone(i + 1, f"Actor_{n}", 0) for i, n in enumerate(names)], "Actor")
    rows = bmap.resolve(tree, ["l_shoulder", "l_elbow", "r_hand", "hips", "l_hip"])
    got = [tree.names[r].removeprefix("Actor_") for r in rows]
    upper = {"Hip": "LUArm", "Hips": "LeftArm"}[names[0]] if "LeftCollar" not in names else "LeftShoulder"
    assert got[0] == upper and got[3] == names[0]


def test_a_skeleton_without_the_mapped_bones_is_named_in_the_error(tmp_path):
    bmap = BoneMap({"hips": ["Hip"], "l_hand": ["LHand", "LeftHand"]}, source="test map")
    tree = BoneTree([Bone(1, "Hip", 0), Bone(2, "Head", 1)], "Actor")
    with pytest.raises(MotiveSkeletonError, match=r"l_hand \(LHand/LeftHand\).*'Head'"):
        bmap.resolve(tree, ["hips", "l_hand"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("bones: {hips: Hip}\n")
    with pytest.raises(MotiveSkeletonError, match="schema"):
        BoneMap.load(bad)


def test_the_capture_clock_keeps_the_server_spacing_and_the_least_delay():
    clock = ClockMap(window_s=1.0)
    offset = 5_000_000_000  # local clock − server clock [ns]
    delays = [3e-3, 1e-3, 2e-3, 4e-3, 1.5e-3]
    stamps = []
    for i, d in enumerate(delays):
        capture = 10.0 + i / 100
        transmit = capture + 0.004
        stamps.append(clock.stamp_ns(capture, transmit, int(round((transmit + d) * 1e9)) + offset))
    # from the second frame on the least delay (1 ms) is the estimate: stamps = capture + offset + 1 ms
    np.testing.assert_allclose(np.array(stamps[1:]) - offset - np.arange(1, 5) * 1e7 - 10e9, 1e6, atol=2)
    assert clock.stamp_ns(0.5, 0.504, offset + 505_000_000) == 500_000_000 + offset + 1_000_000  # restart
    assert clock.resets == 1


def test_the_simulated_rig_gives_back_the_clip_keypoints():
    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.sim.natnet_server import MotiveRig, clip_points

    skel = load_clip("humanoid3d_punch")
    rig = MotiveRig.from_clip(skel)
    tree = BoneTree(rig.bones, "Skeleton1")
    names, expected = clip_points(skel)  # (T, 9, 3)
    rows = BoneMap.load(default_bone_map()).resolve(tree, names)
    for i in range(0, skel.n_frames, 7):
        pos, quat = rig.local_poses(rig.world[i])
        got = keypoint_positions(tree, rows, pos.astype(np.float32), quat.astype(np.float32))
        np.testing.assert_allclose(got, expected[i], atol=1e-5)
        # the clip's rigid bones (upper arms, forearms) keep their described offsets: the rotations carry the motion
        arm = [j for j, b in enumerate(rig.bones) if b.name in ("LFArm", "LHand", "RFArm", "RHand")]
        np.testing.assert_allclose(pos[arm], [rig.bones[j].offset for j in arm], atol=1e-6)
