"""Robot domain augmentation and the human arm model."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.data.augment import augment_poses
from lwl2_ros.core.data.human_arm_model import HumanArmModel
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.features import pose_features
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


def test_augmented_poses_are_feasible_and_varied(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    checker = FeasibilityChecker(kin, caps, exact)
    seeds = kin.neutral()[None]
    seen = []
    poses = augment_poses(checker, seeds, 500, rng, progress=seen.append)
    assert poses.shape == (500, kin.n) and sum(seen) == 500
    assert all(checker.is_feasible(q) for q in poses)
    assert np.all(poses.std(axis=0) > 0.05)  # every joint got perturbed somewhere
    changed = (np.abs(poses - seeds) > 1e-12).sum(axis=1)
    assert changed.mean() >= 1 and changed.max() <= kin.n // 2  # (a joint at a limit may clip back)


def test_augment_is_seeded_and_validates(models):
    kin, caps, exact = models("coman")
    checker = FeasibilityChecker(kin, caps, exact)
    a = augment_poses(checker, kin.neutral()[None], 50, np.random.default_rng(3))
    b = augment_poses(checker, kin.neutral()[None], 50, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ConfigError, match="seeds"):
        augment_poses(checker, np.zeros((1, 3)), 5, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="NaN"):
        augment_poses(checker, np.full((1, kin.n), np.nan), 5, np.random.default_rng(0))


def test_human_arm_model_geometry(rng):
    model = HumanArmModel()
    kp = model.sample(2000, rng)  # (n, 7, 3)
    np.testing.assert_allclose(np.linalg.norm(kp[:, 2] - kp[:, 1], axis=1), model.upper_arm)
    np.testing.assert_allclose(np.linalg.norm(kp[:, 6] - kp[:, 5], axis=1), model.forearm)
    np.testing.assert_allclose(np.linalg.norm(kp[:, 4] - kp[:, 1], axis=1), model.shoulder_width)
    feats = pose_features(kp, model.hip_line(len(kp)))
    assert feats.shape == (2000, 15) and np.all(np.isfinite(feats))
    # elbow flexion stays in [0, 145] deg: the angle between upper arm and forearm directions
    cos = np.sum(feats[:, 3:6] * feats[:, 6:9], axis=1)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() <= 145.0 + 1e-6


def test_human_arm_model_t_pose():
    fixed = HumanArmModel(shoulder_flexion=(0, 0), shoulder_abduction=(90, 90), shoulder_rotation=(0, 0),
                          elbow_flexion=(90, 90), torso_flexion=(0, 0), torso_lateral=(0, 0), torso_twist=(0, 0))
    kp = fixed.sample(1, np.random.default_rng(0))[0]
    np.testing.assert_allclose(kp[3] - kp[2], [fixed.forearm, 0, 0], atol=1e-12)  # right forearm forwards
    np.testing.assert_allclose(kp[2] - kp[1], [0, -fixed.upper_arm, 0], atol=1e-12)  # right arm out to the right
    np.testing.assert_allclose(kp[5] - kp[4], [0, fixed.upper_arm, 0], atol=1e-12)
