"""The native extension against the Python reference: the same feasibility verdicts and clearances, the same
look-up answers (fit, averages, refinement), the same straight-line verdicts, a bank that grows, the switch and
bad input."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core import native
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.joi_refine import FrameRefinement, JoiRefiner
from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup, PoseBank, PoseBankError
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.segment_check import LineChecker


@pytest.fixture(scope="module")
def checkers(models, robot_name):
    kin, caps, exact = models(robot_name)
    return kin, FeasibilityChecker(kin, caps, exact, native=True), FeasibilityChecker(kin, caps, exact, native=False)


def test_feasibility_verdicts_and_clearances_match_python(checkers, rng):
    kin, fast, slow = checkers
    poses = kin.random_poses(600, rng)
    poses[:20] = poses[:20] * 1.5  # some outside the limits
    free = 0
    for q in poses:
        a, b = fast.feasible_clearance(q), slow.feasible_clearance(q)
        assert (a is None) == (b is None)
        if a is not None:
            free += 1
            assert a == pytest.approx(b, abs=1e-12)
        assert fast.capsule_distance(q) == pytest.approx(slow.capsules.min_distance(q)[0], abs=1e-12)
        assert fast.native.exact_in_collision(q) == slow.exact.in_collision(q)
    assert 0 < free < len(poses)  # both verdicts occur


def test_feasibility_of_malformed_poses_is_refused(checkers):
    kin, fast, _ = checkers
    q = kin.neutral()
    assert fast.feasible_clearance(q) is not None
    for bad in (np.r_[q, 0.0], q[:-1], np.full(kin.n, np.nan), np.zeros((2, kin.n)), "pose"):
        assert fast.feasible_clearance(bad) is None


def test_margin_follows_the_capsule_model(checkers):
    kin, fast, slow = checkers
    q = kin.neutral()
    d = fast.feasible_clearance(q)
    caps = fast.capsules
    old = caps.margin
    try:
        caps.margin = d + 1e-3  # the neutral pose is now too close
        assert fast.feasible_clearance(q) is None and slow.feasible_clearance(q) is None
    finally:
        caps.margin = old


@pytest.fixture(scope="module")
def banks(oracle_bank):
    kin, checker, bank = oracle_bank
    return kin, checker, bank, FeasibilityChecker(kin, checker.capsules, checker.exact, native=False)


@pytest.mark.parametrize("fit,kernel", [("linear", "inverse_distance"), ("average", "inverse_distance"),
                                        ("average", "gaussian"), ("average", "uniform")])
def test_lookup_matches_python(banks, rng, fit, kernel):
    kin, checker, bank, slow = banks
    fast_lookup = Lwl2Lookup(bank, checker, fit=fit, kernel=kernel)
    slow_lookup = Lwl2Lookup(bank, slow, fit=fit, kernel=kernel)
    assert fast_lookup.native and not slow_lookup.native
    refiner_fast, refiner_slow = JoiRefiner(checker), JoiRefiner(slow)
    picks = rng.choice(bank.size, 40, replace=False)
    ks, refined = set(), 0
    for i in picks:
        z = bank.codes[i] + rng.normal(scale=0.05, size=bank.latent_dim)
        for_frame = [None, None]
        if i % 2:  # refined towards the JOI targets of another bank pose, within reach of a third
            goal = kin.joi_positions(bank.poses[(i + 1) % bank.size])
            near = bank.poses[(i + 2) % bank.size]
            reach = kin.velocity_limit * 0.05
            lower, upper = np.maximum(kin.lower, near - reach), np.minimum(kin.upper, near + reach)
            lower = np.minimum(lower, upper)
            for_frame = [FrameRefinement(refiner_fast, goal, lower, upper),
                         FrameRefinement(refiner_slow, goal, lower, upper)]
        a, b = fast_lookup.query(z, for_frame[0]), slow_lookup.query(z, for_frame[1])
        assert (a.k, a.refined) == (b.k, b.refined)
        np.testing.assert_allclose(a.q, b.q, atol=1e-9)
        assert a.min_distance == pytest.approx(b.min_distance, abs=1e-9)
        np.testing.assert_array_equal(a.neighbours, b.neighbours)
        assert checker.is_feasible(a.q) and slow.is_feasible(a.q)
        ks.add(a.k)
        refined += a.refined
    assert len(ks) >= 1 and (fit == "average" or refined > 0)


def test_native_refinement_matches_python(banks, rng):
    kin, checker, bank, slow = banks
    fast_lookup = Lwl2Lookup(bank, checker)
    refiner = JoiRefiner(checker, iterations=4)
    for q in bank.poses[rng.choice(bank.size, 10, replace=False)]:
        goal = kin.joi_positions(kin.clip(q + rng.normal(scale=0.2, size=kin.n)))
        lower, upper = kin.lower, kin.upper
        got = fast_lookup._native_lookup().refine(refiner.native_config, q, goal.reshape(18), lower, upper)
        np.testing.assert_allclose(got, refiner.refine(q, goal), atol=1e-10)


def test_line_checks_match_python(checkers, rng):
    kin, fast, slow = checkers
    max_step = kin.velocity_limit * kin.spec.control_period_s
    lines_fast, lines_slow = LineChecker(fast, max_step), LineChecker(slow, max_step)
    assert lines_fast.swept.native and not lines_slow.swept.native
    poses = [q for q in kin.random_poses(300, rng) if slow.is_feasible(q)]
    verdicts = []
    for q0, q1 in zip(poses[::2], poses[1::2]):
        for end in (q1, q0 + 0.1 * (q1 - q0)):  # long lines (often blocked) and short ones (often free)
            a = lines_fast.is_free(q0, end)
            assert a == lines_slow.is_free(q0, end)
            d0 = slow.capsules.min_distance(q0)[0] - slow.capsules.margin
            assert lines_fast.is_free(q0, end, d0=d0) == a
            verdicts.append(a)
    assert any(verdicts) and not all(verdicts)
    # a known clearance below the margin is only a lower bound: the ends are computed, the same verdict results
    assert lines_fast.is_free(q0, q1, d0=-1e-3) == lines_slow.is_free(q0, q1)


def test_added_poses_reach_the_native_lookup(banks):
    kin, checker, bank, _ = banks
    small = PoseBank(bank.poses[:50], bank.codes[:50], checker)
    lookup = Lwl2Lookup(small, checker, k_max=1, fit="average")
    far = bank.codes[50:51] + 10.0  # a code far from every other
    assert lookup.query(far[0]).neighbours[0] != 50
    assert small.add_poses(bank.poses[50:51], far, checker) == 1
    res = lookup.query(far[0])
    assert res.neighbours[0] == 50 and res.k == 1
    np.testing.assert_array_equal(res.q, bank.poses[50])


def test_bad_latent_codes_and_switches(banks, monkeypatch):
    kin, checker, bank, slow = banks
    lookup = Lwl2Lookup(bank, checker)
    for z in (np.zeros(bank.latent_dim + 1), np.full(bank.latent_dim, np.nan)):
        with pytest.raises(PoseBankError, match="latent code"):
            lookup.query(z)
    with pytest.raises(ConfigError, match="native"):
        Lwl2Lookup(bank, slow, native=True)
    assert not Lwl2Lookup(bank, checker, native=False).native
    monkeypatch.setenv("LWL2_NATIVE", "0")
    assert not native.available()
    assert FeasibilityChecker(kin, checker.capsules, checker.exact).native is None
    with pytest.raises(native.NativeError, match="LWL2_NATIVE"):
        native.require()


def test_limiter_steps_match_python(checkers, rng):
    from lwl2_ros.core.safety.command_stream import CommandLimiter

    kin, fast, slow = checkers
    q0 = kin.neutral()
    for check in (True, False):
        a, b = CommandLimiter(fast, q0, check=check), CommandLimiter(slow, q0, check=check)
        assert a._native is not None and b._native is None
        held = 0
        poses = kin.random_poses(400, rng)
        colliding = [q for q in poses if slow.feasible_clearance(q) is None][:6]
        targets = np.array([q for q in poses if slow.feasible_clearance(q) is not None][:6] + colliding)
        targets = targets[rng.permutation(len(targets))]  # the colliding targets make the steps near them refused
        for t in range(1200):
            target = targets[t // 100]  # a new target every 100 commands: moves, brakes, lands, refusals
            dt = None if t % 7 else a.period * rng.uniform(0.2, 1.0)  # some early commands
            ca, cb = a.step(target, dt), b.step(target, dt)
            assert ca.held == cb.held and ca.reason.split(":")[0] == cb.reason.split(":")[0]
            np.testing.assert_allclose(ca.q, cb.q, atol=1e-12)
            np.testing.assert_allclose(ca.v, cb.v, atol=1e-9)
            assert (a.clearance is None) == (b.clearance is None)
            held += ca.held
        assert check or not held
        if check:
            assert held > 0  # random targets: some steps run into a collision and are refused


def test_native_calls_refuse_wrong_sizes(banks):
    kin, checker, bank, _ = banks
    robot = checker.native
    refiner = JoiRefiner(checker)
    native_lookup = Lwl2Lookup(bank, checker)._native_lookup()
    for bad in (np.zeros(kin.n + 1), np.zeros(kin.n - 1)):
        with pytest.raises(ValueError, match="expected"):
            robot.min_distance(bad)
        with pytest.raises(ValueError, match="expected"):
            robot.exact_in_collision(bad)
        with pytest.raises(ValueError, match="expected"):
            native_lookup.refine(refiner.native_config, bad, np.zeros(18), kin.lower, kin.upper)
    with pytest.raises(ValueError, match="goal"):
        native_lookup.refine(refiner.native_config, kin.neutral(), np.zeros(17), kin.lower, kin.upper)


def test_frame_features_and_targets_match_python(robot_name):
    from lwl2_ros.core.retarget.features import frame_features, skeleton_hip_line
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.mocap import load_clip

    builder = TargetBuilder(RobotKinematics(robot_name))
    frames = native.native_frames(builder)
    checked = 0
    for clip in ("walk", "dance_b", "spinkick"):
        skel = load_clip(clip)
        kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)
        for t in range(len(kp)):
            for h in (None, None if hips is None else hips[t]):
                feats, goal = frames.prepare(kp[t], h)
                np.testing.assert_array_equal(feats, frame_features(kp[t], h))
                np.testing.assert_array_equal(goal.reshape(6, 3), builder.frame_targets(kp[t], h))
                checked += 1
    assert checked > 500
    # the frames the Python fast path gives up on, given up on alike
    good = load_clip("walk").keypoint_positions()[0]
    vertical = good.copy()
    vertical[4] = vertical[1] + [0.0, 0.0, 0.3]  # shoulder line vertical: no heading
    bone = good.copy()
    bone[3] = bone[2]  # a zero-length forearm
    holes = good.copy()
    holes[6, 1] = np.nan
    for bad in (vertical, bone, holes):
        feats, goal = frames.prepare(bad)
        assert (feats is None) == (frame_features(bad) is None)
        assert (goal is None) == (builder.frame_targets(bad) is None)
        assert feats is None or goal is None
    with pytest.raises(ValueError, match="keypoints"):
        frames.prepare(np.zeros((6, 3)))
