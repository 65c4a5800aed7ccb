"""The command limiter: never exceeds velocity limits, never emits an unsafe pose or an unsafe motion between
two commands, holds when its verdicts disagree, reaches its target."""

from __future__ import annotations

import numpy as np
import pytest
from known_poses import ARMS_CROSSED

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.safety.command_stream import CommandLimiter
from lwl2_ros.core.safety.feasibility import FeasibilityChecker, FeasibilityReport
from lwl2_ros.core.safety.swept import SweptChecker

PATHS = [False, True]  # the Python and the native step (the native extension is required: test_verdict_path)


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
    assert held > 0 and "capsules" in cmd.reason and cmd.kind == "collision"


def test_bad_targets_and_settings(checker):
    kin = checker.kin
    limiter = CommandLimiter(checker, kin.neutral())
    cmd = limiter.step(np.full(kin.n, np.nan))
    assert cmd.held and np.array_equal(cmd.q, kin.neutral()) and cmd.kind == "malformed"
    assert limiter.step(np.zeros(3)).held
    with pytest.raises(ConfigError, match="velocity_scale"):
        CommandLimiter(checker, kin.neutral(), velocity_scale=2.0)


def crossing_move(checker, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Feasible q0, q1 at most `limit` rad apart per joint whose straight segment passes through a capsule
    collision (the numpy reference at t = 1/4, 1/2, 3/4), seeded."""
    kin, caps = checker.kin, checker.capsules
    rng = np.random.default_rng(11)
    poses = [q for q in kin.random_poses(1500, rng) if checker.is_feasible(q)]
    for q0 in poses:
        for q1 in poses:
            if np.abs(q1 - q0).max() <= limit and any(
                    caps.reference_distances(q0 + t * (q1 - q0)).min() < 0.0 for t in (0.25, 0.5, 0.75)):
                return q0, q1
    raise AssertionError("no crossing move found")


@pytest.mark.parametrize("use_native", PATHS)
def test_a_step_whose_motion_passes_through_a_collision_is_held(models, use_native):
    """A long control period (0.5 s) and a high acceleration limit: the first step lands on a feasible target
    whose straight segment from the start crosses a collision. Both commands are feasible; the motion between
    them is not: held, kind `swept`, every time it is tried."""
    kin, caps, exact = models("theo")
    checker = FeasibilityChecker(kin, caps, exact, native=use_native)
    period = 0.5
    q0, q1 = crossing_move(checker, kin.velocity_limit.min() * period * 0.99)
    limiter = CommandLimiter(checker, q0, period, acceleration=1e4)
    assert (limiter._native is not None) == use_native
    for _ in range(3):
        cmd = limiter.step(q1)
        assert cmd.held and cmd.kind == "swept" and cmd.reason.startswith("swept: capsules ")
        np.testing.assert_array_equal(cmd.q, q0)
    assert checker.is_feasible(q1)  # (the command itself would pass)


class LyingReport(FeasibilityChecker):
    """Injected fault (on purpose): a full report that never finds a reason, to force a disagreement with the
    fast verdict."""

    def check(self, q, q_prev=None, dt=None, velocity_scale=1.0) -> FeasibilityReport:
        return FeasibilityReport(True, float(self.capsules.min_distance(np.asarray(q, dtype=float))[0]), [])


@pytest.mark.parametrize("use_native", PATHS)
def test_a_disagreement_between_the_verdicts_holds(models, use_native):
    """Towards a colliding pose, the fast verdict refuses the steps near the collision and the (lying) full
    report finds nothing: the limiter holds, kind `disagreement`, and never emits an infeasible command."""
    kin, caps, exact = models("theo")
    checker = LyingReport(kin, caps, exact, native=use_native)
    honest = FeasibilityChecker(kin, caps, exact, native=False)
    limiter = CommandLimiter(checker, kin.neutral(), 0.008)
    kinds = set()
    for _ in range(400):
        cmd = limiter.step(np.array(ARMS_CROSSED["theo"]))
        assert honest.is_feasible(cmd.q)
        if cmd.held:
            kinds.add(cmd.kind)
            assert cmd.reason.startswith("disagreement: ")
    assert kinds == {"disagreement"}


def test_a_shared_swept_check_must_be_the_limiters_own(models):
    kin, caps, exact = models("theo")
    a, b = FeasibilityChecker(kin, caps, exact), FeasibilityChecker(kin, caps, exact)
    with pytest.raises(ConfigError, match="swept"):
        CommandLimiter(a, kin.neutral(), swept=SweptChecker(b))
    shared = SweptChecker(a)
    assert CommandLimiter(a, kin.neutral(), swept=shared).swept is shared
