"""Evaluation metrics on hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.data.metrics import bone_direction_error, collision_flags, tracking_error


def test_tracking_and_bone_errors_by_hand():
    targets = np.zeros((1, 6, 3))
    targets[0, :, 0] = [0, 1, 2, 0, 1, 2]  # straight arms along +x
    joi = targets.copy()
    assert tracking_error(joi, targets)[0] == 0.0
    assert bone_direction_error(joi, targets)[0] == pytest.approx(0.0, abs=1e-9)
    joi[0, 2] = [1, 1, 0]  # right hand bent 90° at the elbow, 1.414 m from its target
    assert tracking_error(joi, targets)[0] == pytest.approx(np.sqrt(2) / 6)
    assert bone_direction_error(joi, targets)[0] == pytest.approx(90.0 / 4)


def test_collision_flags(models):
    from known_poses import ARMS_CROSSED

    kin, caps, exact = models("theo")
    flags = collision_flags(np.array([kin.neutral(), ARMS_CROSSED["theo"]]), caps, exact)
    assert flags["capsules"].tolist() == [False, True] and flags["exact"].tolist() == [False, True]
