"""Refinement towards joint-of-interest targets: it converges on reachable targets, stays within the
limits, the posture term keeps the starting pose; `for_frame` refines towards a skeleton frame's targets."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.joi_refine import JoiRefiner
from lwl2_ros.core.safety.feasibility import FeasibilityChecker


@pytest.fixture
def checker(models, robot_name):
    kin, caps, exact = models(robot_name)
    return FeasibilityChecker(kin, caps, exact)


def _error(kin, q, targets):
    return float(np.linalg.norm(kin.joi_positions(q) - targets, axis=1).mean())


def test_converges_on_reachable_targets(checker, rng):
    kin = checker.kin
    for _ in range(20):
        q_true = kin.clip(kin.neutral() + rng.uniform(-0.6, 0.6, kin.n))
        targets = kin.joi_positions(q_true)  # (6, 3) reachable by construction
        q0 = kin.clip(q_true + rng.normal(0.0, 0.1, kin.n))
        e0 = _error(kin, q0, targets)
        e = [_error(kin, JoiRefiner(checker, it, posture=0.0).refine(q0, targets), targets) for it in (1, 2, 4)]
        assert e[0] < e0 and e[2] <= e[1] + 1e-6 and e[2] < 0.1 * e0 + 1e-4


def test_stops_once_a_step_no_longer_helps(checker, rng):
    """A step that improved the mean JOI error by less than the tolerance is the last: more allowed steps
    then change nothing, and a pose already on its targets takes one (null) step."""
    kin = checker.kin
    for _ in range(10):
        q_true = kin.clip(kin.neutral() + rng.uniform(-0.6, 0.6, kin.n))
        targets = kin.joi_positions(q_true)
        q0 = kin.clip(q_true + rng.normal(0.0, 0.1, kin.n))
        converged = JoiRefiner(checker, 30, posture=0.0).refine(q0, targets)
        np.testing.assert_array_equal(JoiRefiner(checker, 200, posture=0.0).refine(q0, targets), converged)
        on_target = JoiRefiner(checker, 5, posture=0.0).refine(q_true, targets)
        np.testing.assert_array_equal(on_target, JoiRefiner(checker, 1, posture=0.0).refine(q_true, targets))
        assert np.abs(on_target - q_true).max() < 1e-6


def test_limits_and_zero_iterations(checker, rng):
    kin = checker.kin
    far = np.full((6, 3), 5.0)  # unreachable: the steps push joints against their limits
    for _ in range(10):
        q0 = kin.clip(kin.neutral() + rng.uniform(-1.0, 1.0, kin.n))
        q = JoiRefiner(checker, 5, posture=0.0).refine(q0, far)
        assert np.all(q >= kin.lower) and np.all(q <= kin.upper)
    outside = kin.upper + 0.5
    np.testing.assert_array_equal(JoiRefiner(checker, 0).refine(outside, far), kin.upper)


def test_posture_keeps_the_starting_pose(checker, rng):
    kin = checker.kin
    q0 = kin.neutral()
    targets = kin.joi_positions(kin.clip(q0 + rng.uniform(-0.5, 0.5, kin.n)))
    moves = [np.abs(JoiRefiner(checker, 2, posture=w).refine(q0, targets) - q0).sum() for w in (0.0, 0.1, 10.0)]
    assert moves[0] > moves[1] > moves[2] > 0


def test_for_frame_refines_towards_the_frames_targets(checker):
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.io.mocap import load_clip

    kin = checker.kin
    skel = load_clip("punch")
    kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)
    refiner = JoiRefiner(checker, 2, posture=0.01)
    q0 = kin.neutral()
    for t in range(0, len(kp), 8):
        goal = refiner.targets.targets(kp[t:t + 1], hips[t:t + 1])[0]
        step = refiner.for_frame(kp[t], hips[t])
        np.testing.assert_allclose(step(q0), refiner.refine(q0, goal), atol=1e-9)
        assert _error(kin, step(q0), goal) < _error(kin, q0, goal)
    assert JoiRefiner(checker, 0).for_frame(kp[0], hips[0]) is None
    bad = kp[0].copy()
    bad[2] = bad[1]  # a zero-length upper arm: no finite targets
    assert refiner.for_frame(bad) is None


def test_for_frame_stays_within_reach_of_the_last_target(checker, rng):
    """With the previous target and the frame interval, every refinement stays within box × velocity limits ×
    dt of it (and within the limits); without them, or with box 0, it is the unbounded refinement."""
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.io.mocap import load_clip

    kin = checker.kin
    skel = load_clip("dance_a")
    kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)
    for box in (0.5, 1.0):
        refiner = JoiRefiner(checker, 2, posture=0.01, box=box)
        near = kin.neutral()
        for t in range(0, len(kp), 5):
            q = kin.clip(near + rng.normal(0.0, 0.5, kin.n))  # a look-up answer, maybe far from near
            step = refiner.for_frame(kp[t], hips[t], near, 1.0 / 30)
            out = step(q)
            assert np.all(np.abs(out - near) <= box * kin.velocity_limit / 30 + 1e-12)
            assert np.all(out >= kin.lower) and np.all(out <= kin.upper)
            free = refiner.for_frame(kp[t], hips[t])(q)
            np.testing.assert_array_equal(refiner.for_frame(kp[t], hips[t], near, None)(q), free)
            np.testing.assert_array_equal(JoiRefiner(checker, 2, 0.01, box=0.0).for_frame(kp[t], hips[t], near,
                                                                                          1.0 / 30)(q), free)
            near = out


def test_bad_settings(checker):
    with pytest.raises(ConfigError, match="iterations"):
        JoiRefiner(checker, -1)
    with pytest.raises(ConfigError, match="iterations"):
        JoiRefiner(checker, 1.5)
    with pytest.raises(ConfigError, match="posture"):
        JoiRefiner(checker, 1, posture=float("nan"))
    with pytest.raises(ConfigError, match="box"):
        JoiRefiner(checker, 1, box=-1.0)
