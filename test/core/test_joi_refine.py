"""Refinement towards joint-of-interest targets: it converges on reachable targets, stays within the
limits, the posture term keeps the starting pose, and only feasible refinements are kept."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.feasibility import FeasibilityChecker
from lwl2_ros.core.joi_refine import JoiRefiner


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


def test_limits_and_zero_iterations(checker, rng):
    kin = checker.kin
    far = np.full((6, 3), 5.0)  # unreachable: the steps push joints against their limits
    for _ in range(10):
        q0 = kin.clip(kin.neutral() + rng.uniform(-1.0, 1.0, kin.n))
        q = JoiRefiner(checker, 5, posture=0.0).refine(q0, far)
        assert np.all(q >= kin.lower) and np.all(q <= kin.upper)
    outside = kin.upper + 0.5
    np.testing.assert_array_equal(JoiRefiner(checker, 0).refine(outside, far), kin.upper)
    q0 = kin.neutral()
    assert JoiRefiner(checker, 0).refine_feasible(q0, 0.05, far) == (q0, 0.05, False)


def test_posture_keeps_the_starting_pose(checker, rng):
    kin = checker.kin
    q0 = kin.neutral()
    targets = kin.joi_positions(kin.clip(q0 + rng.uniform(-0.5, 0.5, kin.n)))
    moves = [np.abs(JoiRefiner(checker, 2, posture=w).refine(q0, targets) - q0).sum() for w in (0.0, 0.1, 10.0)]
    assert moves[0] > moves[1] > moves[2] > 0


def test_only_feasible_refinements_are_kept(checker, rng):
    kin = checker.kin
    refiner = JoiRefiner(checker, 3, posture=0.0)
    kept = refused = 0
    while not (kept and refused):
        q0 = kin.random_poses(1, rng)[0]
        c0 = checker.feasible_clearance(q0)
        if c0 is None:
            continue
        goal_pose = kin.random_poses(1, rng)[0]
        q, c, refined = refiner.refine_feasible(q0, c0, kin.joi_positions(goal_pose))
        candidate = refiner.refine(q0, kin.joi_positions(goal_pose))
        if refined:
            kept += 1
            np.testing.assert_array_equal(q, candidate)
            assert c == checker.feasible_clearance(candidate)
        else:
            refused += 1
            assert checker.feasible_clearance(candidate) is None
            assert q is q0 and c == c0
        assert checker.is_feasible(q)


def test_bad_settings(checker):
    with pytest.raises(ConfigError, match="iterations"):
        JoiRefiner(checker, -1)
    with pytest.raises(ConfigError, match="iterations"):
        JoiRefiner(checker, 1.5)
    with pytest.raises(ConfigError, match="posture"):
        JoiRefiner(checker, 1, posture=float("nan"))
