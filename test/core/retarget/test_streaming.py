"""Streaming retargeter: every command feasible and within velocity limits, bad frames held,
graph transitions around collisions."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup
from lwl2_ros.core.retarget.pose_graph import build_pose_graph
from lwl2_ros.core.retarget.streaming import StreamingRetargeter
from lwl2_ros.core.safety.segment_check import line_is_free
from lwl2_ros.io.mocap import load_clip


@pytest.fixture(scope="module")
def setup(oracle_bank):
    return oracle_bank


def test_stream_a_clip(setup):
    kin, checker, bank = setup
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f)
    skel = load_clip("walk")
    kp = skel.keypoint_positions()
    hips = skel.positions[:, [skel.names.index("r_hip"), skel.names.index("l_hip")]]
    prev = stream.q.copy()
    ticks_per_frame = int(round(1 / (skel.fps * stream.limiter.period)))
    for t in range(len(kp)):
        frame = stream.on_frame(kp[t], hips[t])
        assert frame.accepted and frame.k in stream.lookup.possible_k
        for _ in range(ticks_per_frame):
            cmd = stream.tick()
            assert checker.is_feasible(cmd.q)
            assert np.all(np.abs(cmd.q - prev) <= kin.velocity_limit * stream.limiter.period + 1e-12)
            prev = cmd.q


def test_a_stream_without_lookup_plans_from_given_targets(setup):
    """The transition planner's use: no look-up and no encoder, targets given (set_target), commands by tick."""
    kin, checker, bank = setup
    stream = StreamingRetargeter(checker, None, None)  # type: ignore[arg-type]
    target = bank.poses[3]
    assert stream.set_target(target) == "" and stream.mode == "direct"
    prev = stream.q.copy()
    for _ in range(400):
        cmd = stream.tick()
        assert checker.is_feasible(cmd.q) and not cmd.held
        assert np.all(np.abs(cmd.q - prev) <= kin.velocity_limit * stream.limiter.period + 1e-12)
        prev = cmd.q
    np.testing.assert_allclose(stream.q, target, atol=1e-9)


def test_bad_frames_hold(setup):
    kin, checker, bank = setup
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f)
    kp = load_clip("walk").keypoint_positions()
    assert stream.on_frame(kp[0]).accepted
    target = stream.target.copy()
    bad = kp[1].copy()
    bad[3, 0] = np.nan
    frame = stream.on_frame(bad)
    assert not frame.accepted and "NaN" in frame.reason
    np.testing.assert_array_equal(stream.target, target)
    assert not stream.on_frame(kp[1][:5]).accepted
    assert not StreamingRetargeter(checker, Lwl2Lookup(bank, checker),
                                   lambda f: f * np.nan).on_frame(kp[0]).accepted


@pytest.mark.parametrize("lookahead", [None, 4, 8])
def test_graph_transition_around_a_collision(setup, lookahead):
    """With the whole line checked the graph is chosen at once; with a look-ahead the robot starts on the
    straight line and switches to the graph before the blocked part. Either way every command is feasible
    and the target is reached."""
    kin, checker, bank = setup
    step = kin.velocity_limit * kin.spec.control_period_s
    graph = build_pose_graph(checker, bank.poses[:600], neighbours=8)
    _, labels = graph.components()
    main = np.flatnonzero(labels == np.bincount(labels).argmax())
    pair = None
    for i in main[:60]:
        for j in main[::-1][:60]:
            if not line_is_free(checker, graph.nodes[i], graph.nodes[j], step):
                pair = (i, j)
                break
        if pair:
            break
    assert pair is not None
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, graph=graph,
                                 q0=graph.nodes[pair[0]], lookahead_steps=lookahead)
    assert stream.set_target(graph.nodes[pair[1]]) == ""
    assert stream.mode == "graph" or lookahead is not None
    modes = set()
    prev = stream.q.copy()
    for _ in range(5000):
        cmd = stream.tick()
        modes.add(stream.mode)
        assert checker.is_feasible(cmd.q)
        assert np.all(np.abs(cmd.q - prev) <= step + 1e-12)
        prev = cmd.q
        if np.allclose(cmd.q, graph.nodes[pair[1]], atol=1e-9):
            break
    np.testing.assert_allclose(stream.q, graph.nodes[pair[1]], atol=1e-9)
    assert "graph" in modes


def test_without_graph_a_colliding_transition_holds(setup):
    kin, checker, bank = setup
    step = kin.velocity_limit * kin.spec.control_period_s
    a = bank.poses[0]
    b = next(q for q in bank.poses[1:] if not line_is_free(checker, a, q, step))
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, q0=a, lookahead_steps=None)
    assert "no pose graph" in stream.set_target(b)
    np.testing.assert_array_equal(stream.tick().q, a)
    # with a look-ahead the robot may start along the line, but stops (holds) before the blocked part
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, q0=a, lookahead_steps=8)
    stream.set_target(b)
    prev = stream.q.copy()
    for _ in range(3000):
        cmd = stream.tick()
        assert checker.is_feasible(cmd.q) and np.all(np.abs(cmd.q - prev) <= step + 1e-12)
        prev = cmd.q
    assert stream.mode == "hold" and not np.allclose(stream.q, b)


def test_a_deferred_target_gets_its_line_checked_after_the_next_command(setup):
    """set_target(defer=True) on a straight line: the next command goes out first (checked on its own), then
    check_pending, a period of motion on, finds the new line blocked and holds; every command stays feasible."""
    kin, checker, bank = setup
    period = kin.spec.control_period_s
    step = kin.velocity_limit * period
    a = bank.poses[0]
    free = next(q for q in bank.poses[1:] if line_is_free(checker, a, q, step))
    blocked = next(q for q in bank.poses[1:] if not line_is_free(checker, a, q, step))
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, q0=a, lookahead_steps=None)
    assert stream.set_target(free) == "" and stream.mode == "direct"
    assert stream.set_target(blocked, defer=True) == "" and stream.mode == "direct"  # not checked yet
    cmd = stream.tick(period / 2)
    assert checker.is_feasible(cmd.q) and np.all(np.abs(cmd.q - a) <= step / 2 + 1e-12)
    assert stream.check_pending() == ""  # half a period since the last check: not due yet
    stream.tick(period / 2)
    reason = stream.check_pending()  # now due: the line from here to `blocked` collides, no graph
    assert "no pose graph" in reason and stream.mode == "hold"
    prev = stream.q.copy()
    for _ in range(50):
        cmd = stream.tick()
        assert checker.is_feasible(cmd.q) and np.all(np.abs(cmd.q - prev) <= step + 1e-12)
        prev = cmd.q


def test_hold_drops_a_deferred_check_and_restart_from_plans_again(setup):
    kin, checker, bank = setup
    period = kin.spec.control_period_s
    step = kin.velocity_limit * period
    a = bank.poses[0]
    free = [q for q in bank.poses[1:] if line_is_free(checker, a, q, step)][:2]
    stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, q0=a, lookahead_steps=None)
    stream.set_target(free[0])
    stream.set_target(free[1], defer=True)
    stream.hold()  # e.g. an e-stop: the deferred target and its check are gone
    stream.tick(period)
    assert stream.check_pending() == "" and stream.target is None and stream.mode == "hold"
    np.testing.assert_array_equal(stream.tick().q, stream.q)
    assert stream.restart_from(a) == "" and stream.target is None  # nothing to plan to
    stream.set_target(free[0])
    b = stream.tick().q
    assert stream.restart_from(b) == "" and stream.mode == "direct"  # at rest at b, planned again to the target
    np.testing.assert_array_equal(stream.q, b)
    assert np.all(stream.limiter.v == 0)


def test_lookahead_must_be_positive(setup):
    kin, checker, bank = setup
    with pytest.raises(ConfigError, match="lookahead_steps"):
        StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f, lookahead_steps=0)



def test_refined_targets_track_better_and_stay_feasible(setup):
    """With a refiner the targets are the refined poses when feasible: closer to the frame's joint-of-interest
    targets than the look-up's own, and every target and command is still feasible."""
    from lwl2_ros.core.retarget.joi_refine import JoiRefiner
    from lwl2_ros.core.robot.targets import TargetBuilder

    kin, checker, bank = setup
    skel = load_clip("punch")
    kp = skel.keypoint_positions()[::4]
    hips = skel.positions[::4][:, [skel.names.index("r_hip"), skel.names.index("l_hip")]]
    goals = TargetBuilder(kin).targets(kp, hips)  # (T, 6, 3)
    errors = {}
    dt = 4 / skel.fps
    for iterations in (0, 2):
        stream = StreamingRetargeter(checker, Lwl2Lookup(bank, checker), lambda f: f,
                                     refiner=JoiRefiner(checker, iterations, posture=0.01))
        err, refined = [], []
        for t in range(len(kp)):
            last = stream.target
            frame = stream.on_frame(kp[t], hips[t], dt if t else None)
            if frame.refined and last is not None:  # within reach of the last target
                assert np.all(np.abs(frame.target - last) <= kin.velocity_limit * dt + 1e-12)
            assert frame.accepted and checker.is_feasible(frame.target)
            assert frame.min_distance == pytest.approx(checker.capsules.min_distance(frame.target)[0])
            refined.append(frame.refined)
            err.append(np.linalg.norm(kin.joi_positions(frame.target) - goals[t], axis=1).mean())
            for _ in range(3):
                assert checker.is_feasible(stream.tick().q)
        errors[iterations] = float(np.mean(err))
        assert any(refined) == (iterations > 0)
    assert errors[2] < 0.8 * errors[0]


@pytest.mark.parametrize("native", [True, False])
def test_brake_comes_to_rest_within_the_acceleration_limit(setup, native):
    """`brake` (the planner's dropout hold): from full speed along a line, the commands slow down at most at
    the acceleration limit, every one checked, and come to rest near the stopping pose; at rest it stays."""
    kin, checker, bank = setup
    stream = StreamingRetargeter(checker, None, None, acceleration=40.0)  # type: ignore[arg-type]
    if not native:
        stream.limiter._native = None  # the Python limiter (the same steps)
    target = kin.neutral().copy()
    target[[0, 1, 7]] = [0.5, -1.2, 1.0]
    assert checker.is_feasible(target) and stream.set_target(target) == ""
    period = stream.limiter.period
    commands = [stream.tick() for _ in range(12)]
    assert np.max(np.abs(commands[-1].v) / kin.velocity_limit) > 0.5  # at speed
    stream.brake()
    assert stream.target is None and stream.mode == "hold"
    stop = stream.waypoints[0]
    commands += [stream.tick() for _ in range(60)]
    q = np.array([c.q for c in commands])
    v = np.array([c.v for c in commands])
    assert not any(c.held for c in commands)
    assert np.all(np.abs(np.diff(v, axis=0)) <= 40.0 * period + 1e-9)  # no velocity jump, braking included
    assert np.all(np.abs(np.diff(q, axis=0)) <= kin.velocity_limit * period + 1e-12)
    assert np.all(v[-10:] == 0) and np.allclose(q[-1], stop, atol=1e-9)
    assert np.max(np.abs(target - q[-1])) > 0.1  # stopped on the way, not at the target
    stream.brake()  # at rest: it stands where it is
    np.testing.assert_array_equal(stream.waypoints[0], stream.q)


def test_continue_from_keeps_the_velocity(setup):
    """`continue_from` (the planner's switch between its full-speed and easing streams): the pose and the
    velocity carry over (clipped to this stream's limits), no target."""
    kin, checker, bank = setup
    stream = StreamingRetargeter(checker, None, None, velocity_scale=0.2)  # type: ignore[arg-type]
    q = kin.neutral().copy()
    q[1] = -0.3
    v = np.zeros(kin.n)
    v[1], v[7] = 0.5, -5.0
    stream.continue_from(q, v)
    np.testing.assert_array_equal(stream.q, q)
    np.testing.assert_allclose(stream.limiter.v, [0.5 if i == 1 else -0.2 * kin.velocity_limit[7] if i == 7 else 0
                                                  for i in range(kin.n)])
    assert stream.target is None and stream.waypoints == []
