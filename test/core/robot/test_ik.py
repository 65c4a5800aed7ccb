"""The IK retargeter: accurate on reachable targets, within limits, collision-free, velocity-bounded."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.robot.ik import IkConfig, IkRetargeter


def smooth_trajectory(kin, rng, n=200) -> np.ndarray:
    return kin.clip(kin.neutral() + np.cumsum(rng.normal(0, 0.02, (n, kin.n)), axis=0))


def test_reachable_targets_are_tracked(robot_name, models, rng):
    kin, caps, exact = models(robot_name)
    qs = smooth_trajectory(kin, rng)
    targets = kin.joi_positions_many(qs)
    res = IkRetargeter(kin, caps, exact).retarget(targets)
    ok = ~res.resolved  # frames that needed no collision resolution
    assert np.median(res.error_m[ok]) < 2e-3
    assert np.all(res.q >= kin.lower - 1e-12) and np.all(res.q <= kin.upper + 1e-12)
    assert all(caps.min_distance(q)[0] >= 0 and not exact.in_collision(q) for q in res.q)


def test_velocity_bound_per_frame(models, rng):
    kin, caps, exact = models("theo")
    qs = kin.random_poses(30, rng)  # jumpy targets
    res = IkRetargeter(kin, caps, exact).retarget(kin.joi_positions_many(qs), fps=30.0)
    speed = np.abs(np.diff(res.q, axis=0)) * 30.0
    assert np.all(speed <= kin.velocity_limit + 1e-9)
    assert all(caps.min_distance(q)[0] >= 0 and not exact.in_collision(q) for q in res.q)


def test_nan_frames_hold_the_last_safe_pose(models, rng):
    kin, caps, exact = models("coman")
    targets = kin.joi_positions_many(smooth_trajectory(kin, rng, 10))
    targets[5, 2, 1] = np.nan
    res = IkRetargeter(kin, caps, exact).retarget(targets)
    np.testing.assert_array_equal(res.q[5], res.q[4])
    assert np.isnan(res.error_m[5]) and np.isfinite(res.error_m[6])


def test_bad_config_and_shapes(models):
    with pytest.raises(ConfigError, match="iterations"):
        IkConfig(iterations=0)
    with pytest.raises(ConfigError, match="weights"):
        IkConfig(weights=(1.0, 1.0))
    kin, caps, exact = models("theo")
    with pytest.raises(ConfigError, match=r"expected \(T, 6, 3\)"):
        IkRetargeter(kin, caps, exact).retarget(np.zeros((3, 7, 3)))
