"""Eq. 14 robot pose features (hand positions + hand orientations) and feasible random poses."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lwl2_ros.core.errors import ConfigError, PoseError
from lwl2_ros.core.retarget.pose_features import (
    canonical_quaternions,
    feasible_random_poses,
    hand_pose_features,
    orientation_features,
)
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


def test_feature_shape_and_positions_are_the_hand_frames(models, robot_name, rng):
    kin = models(robot_name)[0]
    qs = kin.random_poses(20, rng)  # (20, n)
    assert hand_pose_features(kin, qs).shape == (20, 24)
    feats = hand_pose_features(kin, qs, orientation="quat")
    assert feats.shape == (20, 14)
    np.testing.assert_allclose(hand_pose_features(kin, qs)[:, :6], feats[:, :6])
    hands = [kin.spec.joints_of_interest["r_hand"], kin.spec.joints_of_interest["l_hand"]]
    for q, f in zip(qs, feats):
        np.testing.assert_allclose(f[:6], kin.frame_positions(q, hands).ravel(), atol=1e-12)
        rot_r = kin.frame_placement(q, hands[0])[:3, :3]
        quat = f[6:10]
        assert np.linalg.norm(quat) == pytest.approx(1.0)
        np.testing.assert_allclose(Rotation.from_quat(quat).as_matrix(), rot_r, atol=1e-9)
        assert quat[np.argmax(np.abs(quat))] > 0  # canonical sign


def test_quaternion_sign_invariance(rng):
    quats = Rotation.random(500, random_state=3).as_quat()  # (500, 4)
    np.testing.assert_array_equal(canonical_quaternions(quats), canonical_quaternions(-quats))
    # ties of the largest magnitude keep the same rule for q and −q
    tied = np.array([[0.5, -0.5, 0.5, -0.5], [-0.5, 0.5, 0.5, 0.5]])
    np.testing.assert_array_equal(canonical_quaternions(tied), canonical_quaternions(-tied))
    # the same rotation given through q or −q: same features in both embeddings
    for kind in ("quat", "matrix"):
        a = orientation_features(Rotation.from_quat(quats).as_matrix(), kind)
        b = orientation_features(Rotation.from_quat(-quats).as_matrix(), kind)
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_orientation_distances_realise_quaternion_distances():
    base = Rotation.random(300, random_state=4)
    small = Rotation.from_rotvec(np.random.default_rng(5).normal(scale=0.2, size=(300, 3)))
    other = small * base
    dot = np.abs(np.sum(base.as_quat() * other.as_quat(), axis=1))  # |⟨q, q'⟩|
    # the default (matrix) embedding: 1 − ⟨q, q'⟩² for every pair, sign ambiguity or not
    mat_d2 = np.sum((orientation_features(base.as_matrix()) - orientation_features(other.as_matrix())) ** 2, axis=1)
    np.testing.assert_allclose(mat_d2, 1 - dot**2, atol=1e-12)
    # the compact one: 2 − 2|⟨q, q'⟩| wherever the canonical signs agree, which is most close pairs
    qa, qb = orientation_features(base.as_matrix(), "quat"), orientation_features(other.as_matrix(), "quat")
    same_sign = np.sum(qa * qb, axis=1) > 0
    assert same_sign.mean() > 0.8
    np.testing.assert_allclose(np.sum((qa - qb) ** 2, axis=1)[same_sign], 2 - 2 * dot[same_sign], atol=1e-12)


def test_feasible_random_poses_are_feasible_and_seeded(models):
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact)
    poses = feasible_random_poses(kin, 200, seed=7, checker=checker)
    assert poses.shape == (200, kin.n)
    assert np.all(poses >= kin.lower) and np.all(poses <= kin.upper)
    assert all(checker.is_feasible(q) for q in poses)
    assert all(checker.check(q).ok for q in poses[:20])
    np.testing.assert_array_equal(poses, feasible_random_poses(kin, 200, seed=7, checker=checker))
    assert not np.array_equal(poses, feasible_random_poses(kin, 200, seed=8, checker=checker))
    np.testing.assert_array_equal(poses[:50], feasible_random_poses(kin, 50, seed=7, checker=checker))  # prefix
    assert feasible_random_poses(kin, 0, seed=7, checker=checker).shape == (0, kin.n)
    # the filter rejects something: plain random poses are not all feasible
    raw = kin.random_poses(400, np.random.default_rng(7))
    assert not all(checker.is_feasible(q) for q in raw)


def test_feasible_poses_with_progress_bar(models, capsys):
    kin, caps, exact = models("coman")
    poses = feasible_random_poses(kin, 30, seed=1, checker=FeasibilityChecker(kin, caps, exact), progress=True)
    assert poses.shape == (30, kin.n)


def test_bad_inputs(models, rng):
    kin = models("theo")[0]
    with pytest.raises(PoseError, match=r"shape \(N, 13\).*\(4, 12\)"):
        hand_pose_features(kin, np.zeros((4, 12)))
    bad = kin.random_poses(3, rng)
    bad[1, 4] = np.nan
    with pytest.raises(PoseError, match="NaN"):
        hand_pose_features(kin, bad)
    with pytest.raises(ConfigError, match="orientation"):
        hand_pose_features(kin, kin.random_poses(2, rng), orientation="euler")
    with pytest.raises(ConfigError, match="got -1"):
        feasible_random_poses(kin, -1)
