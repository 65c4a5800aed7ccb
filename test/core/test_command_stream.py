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


def test_an_early_command_moves_only_as_far_as_its_time_allows(checker):
    """step(dt) after less than a period (a command sent on a new target) keeps the real-time velocity."""
    kin = checker.kin
    target = kin.neutral().copy()
    target[[1, 8]] = [0.6, -0.6]
    limiter = CommandLimiter(checker, kin.neutral(), 0.008)
    prev, moved = kin.neutral(), 0.0
    for k in range(400):
        dt = (0.001, 0.004, 0.0083)[k % 3]  # 0.0083 s: more than a period counts as one
        cmd = limiter.step(target, dt)
        assert np.all(np.abs(cmd.q - prev) <= kin.velocity_limit * min(dt, 0.008) + 1e-12)
        assert np.all(np.abs(cmd.v) <= kin.velocity_limit + 1e-9)
        moved = max(moved, float(np.max(np.abs(cmd.q - prev) / (kin.velocity_limit * min(dt, 0.008)))))
        prev = cmd.q
    np.testing.assert_allclose(prev, target, atol=1e-9)
    assert moved > 0.5  # near full speed on the way (the acceleration limit decides how near)


def test_respects_the_acceleration_limit_on_moving_targets(checker, rng):
    """Targets that move every few periods (as mocap frames do): the velocity changes by at most the
    acceleration limit per period, also where a joint would pass its target (it brakes and comes back
    instead of stopping dead there); only holds and joint limits stop at once. When the target stops,
    the stream lands on it."""
    kin = checker.kin
    period = 0.008
    limiter = CommandLimiter(checker, kin.neutral(), period)
    span = kin.upper - kin.lower
    lo, hi = kin.lower + 0.3 * span, kin.upper - 0.3 * span
    target = np.clip(kin.neutral(), lo, hi)
    prev_v, checked = np.zeros(kin.n), 0
    for k in range(1200):
        if k % 4 == 0 and k < 800:
            target = np.clip(target + rng.normal(0.0, 0.08, kin.n), lo, hi)
        cmd = limiter.step(target)
        at_limit = np.any(np.isclose(cmd.q, kin.lower) | np.isclose(cmd.q, kin.upper))
        if not cmd.held and not at_limit:
            assert np.abs(cmd.v - prev_v).max() <= limiter.amax * period + 1e-9
            checked += 1
        assert np.all(np.abs(cmd.v) <= kin.velocity_limit + 1e-9)
        prev_v = cmd.v
    assert checked > 1000
    np.testing.assert_allclose(cmd.q, target, atol=1e-9)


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


class LyingChecker(FeasibilityChecker):
    """A fault injected on purpose: its fast verdict refuses every pose, while its full report (`check`) is the
    real one, so the two disagree on every safe step."""

    def feasible_clearance(self, q: np.ndarray) -> float | None:
        return None


def test_a_disagreement_between_the_verdicts_holds(models):
    """The fast verdict refuses, the full report finds no reason: the step is refused (fail closed), not taken.
    (Python verdicts: the native limiter's fast verdict runs in C++, the refusal path after it is this one.)"""
    kin, caps, exact = models("theo")
    limiter = CommandLimiter(LyingChecker(kin, caps, exact, native=False), kin.neutral(), 0.008)
    for _ in range(5):
        cmd = limiter.step(kin.neutral() + 0.3)
        assert cmd.held and cmd.kind == "disagreement" and "verdicts disagree" in cmd.reason
        np.testing.assert_array_equal(cmd.q, kin.neutral())
        assert not np.any(cmd.v)


def test_bad_targets_and_settings(checker):
    kin = checker.kin
    limiter = CommandLimiter(checker, kin.neutral())
    cmd = limiter.step(np.full(kin.n, np.nan))
    assert cmd.held and np.array_equal(cmd.q, kin.neutral())
    assert limiter.step(np.zeros(3)).held
    with pytest.raises(ConfigError, match="velocity_scale"):
        CommandLimiter(checker, kin.neutral(), velocity_scale=2.0)
