"""Targets of DESIGN §4: robot proportions, human directions, yaw invariance."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lwl2_ros.core.robot.skeleton import SkeletonError
from lwl2_ros.core.robot.targets import TargetBuilder


def robot_like_human(kin) -> np.ndarray:
    """(1, 7, 3) human keypoints that are the robot's zero pose, scaled ×1.3 and standing 1 m tall."""
    joi = kin.joi_positions(kin.neutral())
    return np.vstack([[0.0, 0.0, 0.0], joi])[None] * 1.3 + [0.4, -0.2, 1.0]


def test_robot_zero_pose_maps_onto_itself(robot_name, models):
    kin = models(robot_name)[0]
    targets = TargetBuilder(kin).targets(robot_like_human(kin))
    np.testing.assert_allclose(targets[0], kin.joi_positions(kin.neutral()), atol=1e-9)


def test_targets_keep_robot_bone_lengths_and_are_yaw_invariant(models, rng):
    kin = models("theo")[0]
    builder = TargetBuilder(kin)
    kp = robot_like_human(kin) + rng.normal(0, 0.05, (1, 7, 3))
    base = builder.targets(kp)[0]
    np.testing.assert_allclose(np.linalg.norm(base[1] - base[0]), builder.upper_arm[0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(base[5] - base[4]), builder.forearm[1], atol=1e-12)
    yaw = Rotation.from_euler("z", 1.1).as_matrix()
    turned = builder.targets(kp @ yaw.T + [1.0, 2.0, 0.0])[0]
    np.testing.assert_allclose(turned, base, atol=1e-9)


def test_bad_keypoints(models):
    builder = TargetBuilder(models("theo")[0])
    with pytest.raises(SkeletonError, match=r"expected \(T, 7, 3\)"):
        builder.targets(np.zeros((4, 6, 3)))
    kp = np.tile(robot_like_human(models("theo")[0]), (3, 1, 1))
    kp[2, 3, 0] = np.nan
    with pytest.raises(SkeletonError, match=r"frames \[2\]"):
        builder.targets(kp)


def test_frame_targets_match_targets(robot_name, models, rng):
    """The float fast path equals the batch version on noisy frames with and without hips, and on real clips;
    degenerate or NaN frames give None."""
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.io.mocap import load_clip

    builder = TargetBuilder(models(robot_name)[0])
    kp = robot_like_human(builder.kin)[0] + rng.normal(0.0, 0.15, (500, 7, 3))  # (500, 7, 3)
    hips = kp[:, :1] + [[0.0, -0.1, 0.0], [0.0, 0.1, 0.0]] + rng.normal(0.0, 0.05, (500, 2, 3))
    skel = load_clip("dance_a")
    cases = [(kp, None), (kp, hips), (skel.keypoint_positions(), skeleton_hip_line(skel))]
    for points, hip_line in cases:
        batch = builder.targets(points, hip_line)  # (T, 6, 3)
        for t in range(len(points)):
            fast = builder.frame_targets(points[t], None if hip_line is None else hip_line[t])
            assert fast is not None
            np.testing.assert_allclose(fast, batch[t], atol=1e-12)
    vertical = kp[0].copy()
    vertical[4] = vertical[1] + [0.0, 0.0, 0.3]  # the shoulder line straight up: a degenerate heading
    assert builder.frame_targets(vertical) is None
    bent = kp[0].copy()
    bent[2] = bent[1]  # a zero-length upper arm
    assert builder.frame_targets(bent) is None
    bad = kp[0].copy()
    bad[6, 1] = np.nan
    assert builder.frame_targets(bad) is None and builder.frame_targets(kp[0], np.full((2, 3), np.nan)) is None
