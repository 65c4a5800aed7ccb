"""15-D pose features: unit vectors, heading-frame yaw invariance, hand-built poses, the robot, z-scoring."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from lwl2_ros.core.retarget.features import (
    FeatureError,
    FeatureStats,
    heading_frames,
    pose_features,
    robot_features,
    skeleton_features,
)
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton


def yaw(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_people(rng: np.random.Generator, T: int) -> tuple[np.ndarray, np.ndarray]:
    """(T, 7, 3) keypoints and (T, 2, 3) hips of upright-ish people facing random directions."""
    kp = np.zeros((T, 7, 3))
    hips = np.zeros((T, 2, 3))
    for t in range(T):
        R = yaw(rng.uniform(-np.pi, np.pi))
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.8, 1.0)])
        local = np.array([[0, 0, 0], [0, -0.2, 0.5], [0, -0.2, 0.5], [0, 0, 0], [0, 0.2, 0.5], [0, 0.2, 0.5],
                          [0, 0, 0]], dtype=float)
        local[:, :2] += rng.normal(0, 0.05, (7, 2))
        for s in (1, 4):  # random elbow and hand offsets
            local[s + 1] = local[s] + rng.normal(0, 1, 3) / 3.5
            local[s + 2] = local[s + 1] + rng.normal(0, 1, 3) / 4
        kp[t] = local @ R.T + base
        hips[t] = np.array([[0.02, -0.1, -0.05], [-0.02, 0.1, -0.05]]) @ R.T + base
    return kp, hips


def t_pose(lean: float = 0.0) -> np.ndarray:
    """A person facing +x, arms straight out sideways, torso leaning forward by `lean` [rad]."""
    neck = np.array([np.sin(lean), 0.0, np.cos(lean)]) * 0.5 + [0, 0, 1.0]
    kp = np.array([[0, 0, 1.0], neck + [0, -0.2, 0], neck + [0, -0.5, 0], neck + [0, -0.75, 0],
                   neck + [0, 0.2, 0], neck + [0, 0.5, 0], neck + [0, 0.75, 0]])
    return kp[None]


def test_unit_norms_and_shape():
    kp, hips = random_people(np.random.default_rng(0), 50)
    for f in (pose_features(kp), pose_features(kp, hips)):
        assert f.shape == (50, 15)
        np.testing.assert_allclose(np.linalg.norm(f.reshape(50, 5, 3), axis=-1), 1.0, atol=1e-12)
    H = heading_frames(kp, hips)
    np.testing.assert_allclose(H.transpose(0, 2, 1) @ H, np.broadcast_to(np.eye(3), H.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(H), 1.0, atol=1e-12)
    np.testing.assert_allclose(H[:, :, 2], np.broadcast_to([0, 0, 1.0], (50, 3)))


@pytest.mark.parametrize("theta", [0.3, -2.0, np.pi])
def test_yaw_invariance(theta):
    rng = np.random.default_rng(1)
    kp, hips = random_people(rng, 40)
    R, shift = yaw(theta), np.array([0.7, -3.0, 0.25])
    for h in (None, hips):
        before = pose_features(kp, h)
        after = pose_features(kp @ R.T + shift, None if h is None else h @ R.T + shift)
        np.testing.assert_allclose(after, before, atol=1e-12)


def test_t_pose_vectors_and_lean():
    expected = np.array([[0, 0, 1], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, 1, 0]], dtype=float).ravel()
    for theta in (0.0, 1.1, -2.5):
        np.testing.assert_allclose(pose_features(t_pose() @ yaw(theta).T)[0], expected, atol=1e-12)
    # a forward lean stays in hip→neck; the arms keep pointing sideways
    lean = np.radians(30)
    f = pose_features(t_pose(lean) @ yaw(0.8).T)[0].reshape(5, 3)
    np.testing.assert_allclose(f[0], [np.sin(lean), 0, np.cos(lean)], atol=1e-12)
    np.testing.assert_allclose(f[1], [0, -1, 0], atol=1e-12)


def test_hip_line_sees_torso_twist():
    """With the hip line the facing is the pelvis's: a 30° shoulder twist shows in the arm vectors."""
    kp = t_pose()
    twist = yaw(np.radians(30))
    kp_tw = kp.copy()
    kp_tw[0, 1:] = (kp[0, 1:] - kp[0, 0]) @ twist.T + kp[0, 0]
    hips = np.array([[[0, -0.1, 1.0], [0, 0.1, 1.0]]])
    by_hips = pose_features(kp_tw, hips)[0].reshape(5, 3)
    by_shoulders = pose_features(kp_tw)[0].reshape(5, 3)
    np.testing.assert_allclose(by_shoulders[1], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(by_hips[1], twist @ [0, -1, 0], atol=1e-12)


def test_degenerate_heading_falls_back():
    """Lying on the side: the shoulder line is vertical; the torso's forward gives the heading."""
    kp = t_pose()[0]
    lying = (kp - kp[0]) @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float).T + [0, 0, 0.3]
    frames = np.stack([t_pose()[0], lying, lying])
    f = pose_features(frames)
    assert np.isfinite(f).all()
    H = heading_frames(frames)
    np.testing.assert_allclose(H[1, :, 0], [1, 0, 0], atol=1e-12)  # still facing +x
    # both degenerate: a vertical shoulder line and the torso along it → the previous frame's heading
    flat = np.zeros((2, 7, 3))
    flat[:, 4, 2] = 0.4
    flat[:, 5:, :] = flat[:, 4:5] + [0.3, 0, 0]
    flat[:, 2:4] = [0.3, 0, 0]
    flat[:, 0] = [0, 0, 0.2]
    seq = np.concatenate([t_pose() @ yaw(0.5).T, flat])
    H = heading_frames(seq)
    np.testing.assert_allclose(H[1:, :, 0], np.broadcast_to(yaw(0.5)[:, 0], (2, 3)), atol=1e-12)


def test_nan_frames_are_named_or_kept():
    kp, _ = random_people(np.random.default_rng(2), 8)
    kp[3, 5, 1] = np.nan
    kp[6, 0, 0] = np.inf
    with pytest.raises(FeatureError, match=r"frame\(s\) \[3, 6\]"):
        pose_features(kp)
    f = pose_features(kp, allow_nan=True)
    assert np.isnan(f[[3, 6]]).all() and np.isfinite(np.delete(f, [3, 6], axis=0)).all()
    with pytest.raises(FeatureError, match=r"expected shape \(T, 7, 3\)"):
        pose_features(np.zeros((4, 6, 3)))
    coincident = t_pose().copy()
    coincident[0, 3] = coincident[0, 2]
    with pytest.raises(FeatureError, match=r"R elbow→hand has zero length in frame\(s\) \[0\]"):
        pose_features(coincident)


@pytest.fixture(scope="module")
def theo() -> RobotKinematics:
    return RobotKinematics("theo")


def test_robot_zero_pose(theo):
    joi = theo.joi_positions(np.zeros(theo.n))  # (6, 3)
    f = robot_features(joi)[0].reshape(5, 3)
    np.testing.assert_allclose(f[0], [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-12)
    assert f[1, 1] < -0.5 and f[3, 1] > 0.5  # upper arms out to the sides
    np.testing.assert_allclose(f[3], f[1] * [1, -1, 1], atol=1e-9)  # left mirrors right
    np.testing.assert_allclose(robot_features(joi, "shoulders"), robot_features(joi), atol=1e-12)
    with pytest.raises(FeatureError, match=r"choices: \['base', 'shoulders'\]"):
        robot_features(joi, "pelvis")


def test_human_in_the_robot_pose_has_the_robot_features(theo):
    """A bigger human, anywhere and facing anywhere, in Theo's zero pose (hips at the robot root)."""
    joi = theo.joi_positions(np.zeros(theo.n))
    R, shift, scale = yaw(2.2), np.array([1.0, 2.0, 0.9]), 1.3
    human = np.concatenate([np.zeros((1, 3)), joi]) * scale @ R.T + shift  # (7, 3)
    hips = np.array([[0, -0.09, 0], [0, 0.09, 0]]) * scale @ R.T + shift
    np.testing.assert_allclose(pose_features(human[None], hips[None]), robot_features(joi[None]), atol=1e-12)
    np.testing.assert_allclose(pose_features(human[None]), robot_features(joi[None], "shoulders"), atol=1e-12)


def test_robot_torso_yaw_shows_with_base_heading(theo):
    q = np.zeros(theo.n)
    q[theo.joint_names.index("torso_y")] = 0.4
    joi0, joi = theo.joi_positions(np.zeros(theo.n)), theo.joi_positions(q)
    base0, base = robot_features(joi0)[0], robot_features(joi)[0]
    assert np.abs(base - base0).max() > 0.1  # the waist yaw turns the arms relative to the pelvis
    np.testing.assert_allclose(robot_features(joi, "shoulders"), robot_features(joi0, "shoulders"), atol=1e-9)


def test_skeleton_features_use_the_hip_line():
    kp, hips = random_people(np.random.default_rng(3), 6)
    names = (*KEYPOINTS, "RHip", "LHip")
    sk = Skeleton(names=names, positions=np.concatenate([kp, hips], axis=1), fps=30.0,
                  keypoints={k: k for k in KEYPOINTS}, meta={"hip_keypoints": {"r_hip": "RHip", "l_hip": "LHip"}})
    np.testing.assert_allclose(skeleton_features(sk), pose_features(kp, hips), atol=1e-12)
    plain = Skeleton(names=KEYPOINTS, positions=kp, fps=30.0, keypoints={k: k for k in KEYPOINTS}, source="x.bvh")
    np.testing.assert_allclose(skeleton_features(plain), pose_features(kp), atol=1e-12)
    plain.positions[2, 0] = np.nan
    with pytest.raises(FeatureError, match=r"x.bvh: .*frame\(s\) \[2\]"):
        skeleton_features(plain)


def test_feature_stats_round_trip():
    kp, hips = random_people(np.random.default_rng(4), 200)
    X = pose_features(kp, hips)
    X[:, 2] = 1.0  # a constant column: its std is floored
    stats = FeatureStats.fit(X)
    Z = stats.apply(X)
    np.testing.assert_allclose(Z.mean(axis=0), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.delete(Z.std(axis=0), 2), 1.0, atol=1e-9)
    assert stats.std[2] == stats.min_std and np.isfinite(Z).all()
    np.testing.assert_allclose(stats.invert(Z), X, atol=1e-12)
    for text in (json.dumps(stats.to_dict()), yaml.safe_dump(stats.to_dict())):
        back = FeatureStats.from_dict(yaml.safe_load(text))
        np.testing.assert_array_equal(back.mean, stats.mean)
        np.testing.assert_array_equal(back.std, stats.std)
        np.testing.assert_allclose(back.apply(X[:3]), Z[:3])
    with pytest.raises(FeatureError, match="missing keys"):
        FeatureStats.from_dict({"mean": [0.0] * 15})
    with pytest.raises(FeatureError, match="last axis must be 15"):
        stats.apply(np.zeros((2, 14)))
    with_nan = X.copy()
    with_nan[5] = np.nan
    np.testing.assert_allclose(FeatureStats.fit(with_nan).mean, FeatureStats.fit(np.delete(X, 5, 0)).mean)


def test_frame_features_matches_pose_features():
    """The streaming fast path gives the same 15-D features as the batch function, with and without hips."""
    from lwl2_ros.core.data.human_arm_model import HumanArmModel
    from lwl2_ros.core.retarget.features import frame_features

    rng = np.random.default_rng(3)
    model = HumanArmModel()
    kp = model.sample(50, rng)  # (50, 7, 3)
    kp = kp + rng.normal(0.0, 0.01, kp.shape)
    hips = model.hip_line(50) + rng.normal(0.0, 0.01, (50, 2, 3))
    for with_hips in (True, False):
        batch = pose_features(kp, hips if with_hips else None)
        for t in range(len(kp)):
            one = frame_features(kp[t], hips[t] if with_hips else None)
            assert one is not None
            np.testing.assert_allclose(one, batch[t], atol=1e-12)
    assert frame_features(np.full((7, 3), np.nan)) is None
    degenerate = kp[0].copy()
    degenerate[2] = degenerate[1]  # zero-length upper arm
    assert frame_features(degenerate, hips[0]) is None
