"""The command limiter: never exceeds velocity limits, never emits an unsafe pose, reaches its target."""

from __future__ import annotations

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core.command_stream import CommandLimiter
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.feasibility import FeasibilityChecker


@pytest.fixture
def checker(models):
    kin, caps, exact = models("theo")
    return FeasibilityChecker(kin, caps, exact)


def test_reaches_target_within_limits(checker):
    kin = checker.kin
    target = kin.neutral().copy()
    target[[1, 8]] = [0.6, -0.6]
    limiter = CommandLimiter(checker, kin.neutral(), 0.008)
    prev = kin.neutral()
    for _ in range(200):
        cmd = limiter.step(target)
        assert not cmd.held
        assert np.all(np.abs(cmd.q - prev) <= kin.velocity_limit * 0.008 + 1e-12)
        prev = cmd.q
    np.testing.assert_allclose(prev, target, atol=1e-9)


def test_holds_instead_of_emitting_a_colliding_command(checker):
    kin = checker.kin
    limiter = CommandLimiter(checker, kin.neutral(), 0.008)
    crossed = np.array(ARMS_CROSSED["theo"])
    held = 0
    for _ in range(400):
        cmd = limiter.step(crossed)
        assert checker.is_feasible(cmd.q)
        held += cmd.held
    assert held > 0 and "capsules" in cmd.reason


def test_bad_targets_and_settings(checker):
    kin = checker.kin
    limiter = CommandLimiter(checker, kin.neutral())
    cmd = limiter.step(np.full(kin.n, np.nan))
    assert cmd.held and np.array_equal(cmd.q, kin.neutral())
    assert limiter.step(np.zeros(3)).held
    with pytest.raises(ConfigError, match="velocity_scale"):
        CommandLimiter(checker, kin.neutral(), velocity_scale=2.0)
