"""transition_planner in rclpy: ramps from /joint_states, limited and collision-free commands, the target's
stamp carried at once (targets planned by arrival, whatever their stamps), e-stop within one period and
restart only by a re-arm (from where the robot stands), dropout (hold, then ease to the safe pose, resume
smoothly), read-only safety parameters, malformed input reported and never followed."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, PublishLog, diagnostics_text, last_values
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty

from lwl2_ros.core.safety.limits import STEP_TOLERANCE
from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.messages import to_stamp
from lwl2_ros.nodes.robot_models import RobotModels
from lwl2_ros.nodes.topics import DIAG_QOS
from lwl2_ros.nodes.transition_planner import TransitionPlanner

NAME = "lwl2_ros/transition_planner"
VOLATILE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
"""A default publisher's QoS (`ros2 topic pub`, most code)."""


@pytest.fixture(scope="module")
def judge():
    """An independent full check (limits, capsules, coal, python-fcl) to score the planner's output."""
    return RobotModels.load("theo", second_opinion=True)


def pose(kin, **joints) -> np.ndarray:
    q = kin.neutral().copy()
    for name, value in joints.items():
        q[kin.joint_names.index(name)] = value
    return q


def start(ros, q0: np.ndarray, **params) -> TransitionPlanner:
    """A planner started at q0; tests that send a few targets and wait leave the dropout hold out of it
    (`dropout_s` 30 s unless given)."""
    params.setdefault("dropout_s", 30.0)
    planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none", diagnostics_period_s=0.2, **params)
    states = ros.publisher(JointState, "/joint_states")
    assert ros.wait_matched(states)
    msg = planner.joints.msg(q0)
    msg.name.append("head_y")  # a real robot reports more joints than the controlled ones
    msg.position.append(0.0)
    states.publish(msg)
    assert ros.spin_until(lambda: planner.stream is not None)
    return planner


def start_on_a_test_clock(ros, q0: np.ndarray, **params) -> tuple[TransitionPlanner, PublishLog, list[float]]:
    """`start`, its commands logged, and its command clock stepped by the test (clock[0], seconds)."""
    planner = start(ros, q0, **params)
    log = PublishLog(planner.pub)
    planner.pub = log
    clock = [100.0]
    planner._now = lambda: clock[0]
    return planner, log, clock


def target_msg(planner: TransitionPlanner, q: np.ndarray, sec: int) -> JointState:
    msg = planner.joints.msg(q, stamp=to_stamp(sec * 10**9 + 123))
    return msg


def assert_safe_stream(positions: np.ndarray, velocities: np.ndarray, judge, period: float) -> None:
    kin = judge.kin
    steps = np.abs(np.diff(positions, axis=0))
    assert np.all(steps <= kin.velocity_limit * period + 1e-9), steps.max(axis=0)
    assert np.all(np.abs(velocities) <= kin.velocity_limit + 1e-9)
    for q in positions:
        assert judge.checker.is_feasible(q), judge.checker.check(q).reasons


def test_ramps_from_joint_states_to_the_target(ros, judge):
    kin = judge.kin
    q0 = pose(kin, r_arm_sh_p1=0.3, l_arm_sh_p1=-0.3)
    target = pose(kin, r_arm_sh_p1=-0.4, r_arm_sh_p2=0.5, l_arm_sh_p1=0.4, torso_y=0.3)
    assert judge.checker.is_feasible(q0) and judge.checker.is_feasible(target)
    planner = start(ros, q0)
    log = PublishLog(planner.pub)
    planner.pub = log
    planned = ros.collect(JointState, "/lwl2/planned")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    assert ros.spin_until(lambda: "waiting for the first target" in diagnostics_text(diags))
    assert not planned  # nothing before the first target
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)
    pub.publish(target_msg(planner, target, 100))
    assert ros.spin_until(lambda: planned and np.allclose(planned[-1].position, target, atol=1e-9), timeout=5.0)
    ros.spin_until(lambda: "mode=direct" in diagnostics_text(diags), timeout=1.0)

    q = np.array([m.position for m in planned])  # (T, n)
    v = np.array([m.velocity for m in planned])
    assert np.max(np.abs(q[0] - q0)) > 0  # a ramp from /joint_states: one (limited) step from the robot's pose
    assert_safe_stream(np.vstack([q0, q]), np.vstack([np.zeros(13), v]), judge, planner.period)
    assert all(m.header.stamp.sec == 100 and m.header.stamp.nanosec == 123 for m in planned)  # carried
    # the first command with the target's stamp was published inside the target callback, not by the timer
    first = next(entry for entry in log.log if entry[1].header.stamp.sec == 100)
    assert "_on_target" in first[2]
    assert np.any(np.abs(np.array(first[1].position) - q0) > 1e-6)
    assert "mode=direct" in diagnostics_text(diags)


def test_estop_holds_within_one_period_and_only_a_rearm_restarts(ros, judge):
    """An e-stop from a default (reliable, volatile: `ros2 topic pub`) publisher: the command sent at once
    repeats the last one with zero velocity, and so do all after it; targets are ignored; the release alone
    restarts nothing; after the re-arm nothing moves until a new target, then the motion ramps from the hold."""
    kin = judge.kin
    planner = start(ros, kin.neutral())
    log = PublishLog(planner.pub)
    planner.pub = log
    target = pose(kin, r_arm_sh_p1=-1.2, l_arm_sh_p1=1.2)
    pub = ros.publisher(JointState, "/lwl2/target")
    estop = ros.publisher(Bool, "/lwl2/estop", VOLATILE)
    rearm = ros.publisher(Empty, "/lwl2/rearm", VOLATILE)
    assert ros.wait_matched(pub) and ros.wait_matched(estop, 2) and ros.wait_matched(rearm, 2)
    pub.publish(target_msg(planner, target, 10))
    assert ros.spin_until(lambda: len([e for e in log.log if np.any(np.abs(e[1].velocity) > 0.5)]) >= 5)
    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: planner.estop)
    ros.spin_for(0.15)
    stopped = next(i for i, e in enumerate(log.log) if "_on_estop" in e[2])
    hold = np.array(log.log[stopped][1].position)
    assert np.allclose(hold, log.log[stopped - 1][1].position)  # the command at the e-stop repeats the last
    after = log.log[stopped:]
    assert len(after) >= 10
    assert all(np.array_equal(e[1].position, hold) and not np.any(e[1].velocity) for e in after)
    assert np.max(np.abs(hold - target)) > 0.3  # it really stopped on the way
    pub.publish(target_msg(planner, kin.neutral(), 11))  # ignored under e-stop
    ros.spin_for(0.1)
    assert np.array_equal(log.log[-1][1].position, hold)
    estop.publish(Bool(data=False))  # released, not re-armed: still holding, targets still ignored
    assert ros.spin_until(lambda: not planner.latch.asserted)
    pub.publish(target_msg(planner, kin.neutral(), 12))
    ros.spin_for(0.5)
    assert planner.estop and all(np.array_equal(e[1].position, hold) for e in log.log[stopped:])
    rearm.publish(Empty())
    assert ros.spin_until(lambda: not planner.estop)
    n = len(log.log)
    ros.spin_for(0.3)  # re-armed: nothing moves until a new target
    assert len(log.log) > n + 10 and all(np.array_equal(e[1].position, hold) for e in log.log[stopped:])
    pub.publish(target_msg(planner, kin.neutral(), 13))
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, kin.neutral(), atol=1e-9), timeout=5.0)
    q = np.array([e[1].position for e in log.log])
    assert_safe_stream(q, np.array([e[1].velocity for e in log.log]), judge, planner.period)


@pytest.mark.parametrize("where", ["guard_hold", "joint_states"])
def test_after_a_rearm_it_stands_where_the_robot_is(ros, judge, where):
    """After the re-arm the planner stands at the command the collision guard held during the e-stop (its
    notices), else at the /joint_states that came during the e-stop; it moves again only with a new target,
    ramping from there."""
    kin = judge.kin
    planner = start(ros, kin.neutral(), states_window_s=0.2)
    log = PublishLog(planner.pub)
    planner.pub = log
    pub = ros.publisher(JointState, "/lwl2/target")
    notice = ros.publisher(JointState, "/lwl2/guard_hold")
    states = ros.publisher(JointState, "/joint_states")
    assert ros.wait_matched(pub) and ros.wait_matched(notice)
    pub.publish(target_msg(planner, pose(kin, r_arm_sh_p1=-1.2, l_arm_sh_p1=1.2), 10))
    assert ros.spin_until(lambda: len(log.log) >= 30)
    assert ros.spin_until(lambda: planner._states_sub is None)  # running: no longer listening to /joint_states
    robot = np.array(log.log[20][1].position)  # where the robot is: some commands behind the planner
    assert planner.latch.latch("test: a fault injected by hand")
    hold = np.array(log.log[-1][1].position)
    assert np.max(np.abs(hold - robot)) > 0.05
    assert ros.wait_matched(states)  # listening again during the e-stop
    if where == "guard_hold":
        notice.publish(planner.joints.msg(robot))
        assert ros.spin_until(lambda: planner._estop_hold is not None)
    else:
        states.publish(planner.joints.msg(robot))  # the holds go on at the robot's pose at once
        assert ros.spin_until(lambda: np.array_equal(log.log[-1][1].position, robot))
    done, message = planner.latch.rearm("test")
    assert done and "re-armed" in message and not planner.estop
    n = len(log.log)
    ros.spin_for(0.3)
    assert len(log.log) > n + 10  # holds at the robot's pose, never moving by itself
    assert all(np.array_equal(e[1].position, robot) and not np.any(e[1].velocity) for e in log.log[n:])
    target = pose(kin, r_arm_sh_p1=-0.2)
    pub.publish(target_msg(planner, target, 11))
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, target, atol=1e-9), timeout=5.0)
    q = np.array([e[1].position for e in log.log[n:]])
    assert_safe_stream(np.vstack([robot, q]), np.array([e[1].velocity for e in log.log[n:]]), judge, planner.period)


def test_malformed_input_is_reported_and_never_followed(ros, judge):
    kin = judge.kin
    planner = start(ros, kin.neutral(), states_window_s=0.0)  # listens to /joint_states all the time
    planned = ros.collect(JointState, "/lwl2/planned")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(JointState, "/lwl2/target")
    states = ros.publisher(JointState, "/joint_states")
    assert ros.wait_matched(pub) and ros.wait_matched(states)
    good = pose(kin, r_arm_sh_p1=0.4)
    pub.publish(target_msg(planner, good, 50))
    nan = target_msg(planner, pose(kin, r_arm_sh_p1=-0.5), 51)
    nan.position[3] = float("nan")
    short = target_msg(planner, pose(kin, r_arm_sh_p1=-0.5), 52)
    short.position = short.position[:5]
    unknown = target_msg(planner, pose(kin, r_arm_sh_p1=-0.5), 53)
    unknown.name[2] = "no_such_joint"
    missing = target_msg(planner, pose(kin, r_arm_sh_p1=-0.5), 54)
    missing.name, missing.position = missing.name[:-1], missing.position[:-1]
    crossed = target_msg(planner, np.array(ARMS_CROSSED["theo"]), 55)  # collides
    out = target_msg(planner, pose(kin, r_arm_sh_p1=3.0), 56)  # beyond the joint limit
    garbage = b"\x00\x01\x00\x00" + bytes(range(60))  # bytes that are no JointState, sent as one
    for msg in (nan, short, unknown, missing, crossed, out, garbage):
        ros.publish_refused(pub, msg, planner)
    bad_state = planner.joints.msg(kin.neutral())
    bad_state.position[0] = float("nan")
    states.publish(bad_state)
    assert ros.spin_until(lambda: last_values(diags, NAME).get("rejected_bad_target") == "5"
                          and "rejected_infeasible_target" in last_values(diags, NAME)
                          and "rejected_bad_state" in last_values(diags, NAME), timeout=4.0)
    assert ros.spin_until(lambda: planned and np.allclose(planned[-1].position, good, atol=1e-9), timeout=3.0)
    values = last_values(diags, NAME)
    assert values["rejected_infeasible_target"] == "2" and "rejected_out_of_order" not in values
    text = diagnostics_text(diags)
    for words in ("NaN", "wrong array length", "unknown joint names", "missing joints", "capsules",
                  "joint limit", "JointState frame_id of"):
        assert words in text, words
    q = np.array([m.position for m in planned])
    assert_safe_stream(q, np.array([m.velocity for m in planned]), judge, planner.period)
    assert {m.header.stamp.sec for m in planned} == {50}  # the refused targets are never followed


def test_refuses_to_start_from_an_unsafe_pose(ros):
    planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none", diagnostics_period_s=0.2)
    planned = ros.collect(JointState, "/lwl2/planned")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    states = ros.publisher(JointState, "/joint_states")
    assert ros.wait_matched(states)
    states.publish(planner.joints.msg(np.array(ARMS_CROSSED["theo"])))
    assert ros.spin_until(lambda: "start_pose" in diagnostics_text(diags))
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)
    pub.publish(target_msg(planner, planner.models.kin.neutral(), 3))
    assert ros.spin_until(lambda: "not_started" in diagnostics_text(diags))
    ros.spin_for(0.3)
    assert planner.stream is None and not planned
    assert "waiting for a safe pose" in diagnostics_text(diags)


def blocked_pair(judge) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Feasible poses a, b whose straight line collides, and a pose m with free lines a → m → b (seeded)."""
    from lwl2_ros.core.safety.segment_check import LineChecker, line_is_free

    kin, checker = judge.kin, judge.checker
    step = kin.velocity_limit * kin.spec.control_period_s
    lines = LineChecker(checker, step)
    rng = np.random.default_rng(7)

    def feasible() -> np.ndarray:
        while True:
            q = rng.uniform(kin.lower, kin.upper)
            if checker.is_feasible(q):
                return q

    for _ in range(500):
        a, b = feasible(), feasible()
        if lines.is_free(a, b):
            continue
        for _ in range(200):
            m = feasible()
            if line_is_free(checker, a, m, step) and line_is_free(checker, m, b, step):
                return a, b, m
    raise AssertionError("no blocked pair found")


def test_blocked_line_holds_without_a_graph_and_goes_around_with_one(ros, judge, tmp_path):
    from lwl2_ros.core.retarget.pose_graph import PoseGraph
    from lwl2_ros.core.safety.segment_check import steps_needed

    a, b, m = blocked_pair(judge)
    kin = judge.kin
    step = kin.velocity_limit * kin.spec.control_period_s
    graph = PoseGraph(np.array([a, m, b]), np.array([[0, 1], [1, 2]]),
                      np.array([steps_needed(a, m, step), steps_needed(m, b, step)], float), step)
    from lwl2_ros.io.model_verify import sign_graph

    path = sign_graph(graph.save(tmp_path / "pose_graph.npz"), judge.checker, "test")  # the planner loads signed graphs

    straight = start(ros, a, lookahead_steps=0)  # the whole line at once: held before moving at all
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    planned = ros.collect(JointState, "/lwl2/planned")
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)
    pub.publish(target_msg(straight, b, 7))
    assert ros.spin_until(lambda: "no_transition" in diagnostics_text(diags))
    ros.spin_for(0.2)
    assert planned and all(np.allclose(msg.position, a) for msg in planned)  # held where it was
    ros.executor.remove_node(straight)

    around = ros.make(TransitionPlanner, robot="theo", pose_graph=str(path), diagnostics_period_s=0.2, dropout_s=30.0,
                      lookahead_steps=0)
    log = PublishLog(around.pub)
    around.pub = log
    states = ros.publisher(JointState, "/joint_states")
    assert ros.wait_matched(states)
    states.publish(around.joints.msg(a))
    assert ros.spin_until(lambda: around.stream is not None)
    pub.publish(target_msg(around, b, 8))
    assert ros.spin_until(lambda: log.log and np.allclose(log.log[-1][1].position, b, atol=1e-9), timeout=8.0)
    assert ros.spin_until(lambda: "planning (graph)" in diagnostics_text(diags) or around.stream.mode == "graph")
    q = np.array([e[1].position for e in log.log])
    assert np.min(np.max(np.abs(q - m), axis=1)) < 1e-9  # through the graph node
    assert_safe_stream(q, np.array([e[1].velocity for e in log.log]), judge, around.period)


def test_replans_from_the_command_the_guard_held(ros, judge):
    import time

    kin = judge.kin
    planner = start(ros, kin.neutral(), resync_window_s=1.0)
    log = PublishLog(planner.pub)
    planner.pub = log
    ahead = [0.0]  # the planner's command clock: real time, stepped on by the test
    planner._now = lambda: time.monotonic() + ahead[0]
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(JointState, "/lwl2/target")
    notice = ros.publisher(JointState, "/lwl2/guard_hold")
    assert ros.wait_matched(pub) and ros.wait_matched(notice)
    target = pose(kin, r_arm_sh_p1=-1.2)
    pub.publish(target_msg(planner, target, 5))
    assert ros.spin_until(lambda: len(log.log) >= 12)
    held = log.log[5][1]
    notice.publish(held)  # the guard refused a later command and holds command 5
    assert ros.spin_until(lambda: planner.resyncs == 1)
    n = len(log.log)
    ros.spin_for(0.05)
    after = np.array([e[1].position for e in log.log[n:]])
    step = np.abs(after[0] - np.array(held.position))
    assert np.all(step <= kin.velocity_limit * planner.period + 1e-9)  # continues from the held command
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, target, atol=1e-9), timeout=4.0)
    assert ros.spin_until(lambda: "guard_hold" in diagnostics_text(diags))
    notice.publish(held)  # a repeat of the same hold within the window: refusals in flight, nothing changes
    ros.spin_for(0.05)
    assert planner.resyncs == 1 and planner._now() - planner._resync_t < 1.0
    ahead[0] += 1.0
    notice.publish(held)  # after it: the guard still holds, re-plan again
    assert ros.spin_until(lambda: planner.resyncs == 2)


def test_starts_again_from_joint_states_when_the_guard_has_nothing_to_hold(ros, judge):
    """Commands nobody forwarded (e.g. sent before the guard had /joint_states) do not pile up: the guard's
    empty hold notice puts the planner back at the robot's pose with the next /joint_states."""
    kin = judge.kin
    q0 = kin.neutral()
    planner = start(ros, q0, states_window_s=0.3)
    log = PublishLog(planner.pub)
    planner.pub = log
    states = ros.publisher(JointState, "/joint_states")
    target = ros.publisher(JointState, "/lwl2/target")
    notice = ros.publisher(JointState, "/lwl2/guard_hold")
    assert ros.wait_matched(states) and ros.wait_matched(target) and ros.wait_matched(notice)
    target.publish(target_msg(planner, pose(kin, r_arm_sh_p1=-1.2), 5))
    assert ros.spin_until(lambda: len(log.log) >= 10)
    assert np.max(np.abs(np.array(log.log[-1][1].position) - q0)) > 2 * kin.velocity_limit.min() * planner.period
    states.publish(planner.joints.msg(q0))  # the robot has not moved, but nobody said so: the planner goes on
    ros.spin_for(0.4)  # past states_window_s: it no longer listens to /joint_states
    assert ros.spin_until(lambda: states.get_subscription_count() == 0)
    assert planner.restarts == 0 and not np.allclose(planner.stream.q, q0) and planner.measured is None
    notice.publish(JointState())  # the guard: nothing forwarded, nothing to hold
    ros.spin_for(0.1)
    states.publish(planner.joints.msg(q0))
    assert ros.spin_until(lambda: planner.restarts == 1)
    n = len(log.log)
    assert ros.spin_until(lambda: len(log.log) > n)
    step = np.abs(np.array(log.log[n][1].position) - q0)
    assert np.all(step <= kin.velocity_limit * planner.period + 1e-9)  # one step from the robot's pose again


def test_targets_faster_than_the_control_rate_keep_the_velocity_limits(ros, judge):
    """A command goes out on every target (here every 3 ms, more than twice the control rate), but the
    robot must not move faster: each command moves at most what the limits allow since the one before.
    The planner's command clock is stepped by the test, so the check is exact."""
    from rclpy.serialization import serialize_message

    kin = judge.kin
    planner, log, clock = start_on_a_test_clock(ros, kin.neutral())
    target = pose(kin, r_arm_sh_p1=-1.0, l_arm_sh_p1=1.0)
    raw = [serialize_message(target_msg(planner, target, sec)) for sec in range(10, 110)]
    times = []
    for data in raw:  # the subscription's callback, called directly every 3 ms of the planner's clock
        clock[0] += 0.003
        times.append(clock[0])
        planner._on_target(data)
    assert planner.targets == len(raw) and len(log.log) == len(raw)  # one command per target
    q = np.array([e[1].position for e in log.log])
    steps = np.abs(np.diff(q, axis=0))  # (99, n)
    assert np.all(steps <= kin.velocity_limit * 0.003 + 1e-9), (steps / kin.velocity_limit).max()
    assert steps.max() > 0.9 * kin.velocity_limit.min() * 0.003  # at full speed on the way
    assert planner.report.counts.get("unsafe_command", 0) == 0  # by the limiter, not by the last-resort check


@pytest.mark.parametrize("window", [None, 0.0])
def test_targets_near_the_control_rate_give_one_command_each(ros, judge, window):
    """120 Hz targets, 125 Hz control: the periodic command falls 0.33 ms before each target. It is left out
    (`merge_window_s`, default 1.5 ms), so each target gives one command; with the window at 0, two. Every
    command moves at most what the limits allow in the time since the one before; when the targets stop,
    the periodic commands go on after at most one left out. The command clock is stepped by the test."""
    from rclpy.serialization import serialize_message

    kin = judge.kin
    params = {} if window is None else {"merge_window_s": window}
    planner, log, clock = start_on_a_test_clock(ros, kin.neutral(), **params)
    period, gap = planner.period, 1 / 120
    target = pose(kin, r_arm_sh_p1=-1.0, l_arm_sh_p1=1.0)
    raw = [serialize_message(target_msg(planner, target, sec)) for sec in range(10, 40)]
    sent_at: list[float] = []

    def call(fn, *args) -> None:
        before = len(log.log)
        fn(*args)
        sent_at.extend([clock[0]] * (len(log.log) - before))

    call(planner._on_target, raw[0])
    for data in raw[1:]:
        clock[0] += period  # the timer fires one period after the last command ...
        call(planner._tick)
        clock[0] += gap - period  # ... 0.33 ms before the next target
        call(planner._on_target, data)
    # merged: each target one command, but the first tick goes out (no gap between targets known yet)
    expected = len(raw) + 1 if window is None else 2 * len(raw) - 1
    assert len(log.log) == expected
    assert planner.merged == (len(raw) - 2 if window is None else 0)
    for _ in range(3):  # the targets stop: periodic commands again
        clock[0] += period
        call(planner._tick)
    assert len(log.log) == expected + (2 if window is None else 3)
    q = np.array([e[1].position for e in log.log])
    dt = np.minimum(np.diff(sent_at), period)  # (m - 1,) the limiter takes at most one period per command
    steps = np.abs(np.diff(q, axis=0))
    assert np.all(steps <= kin.velocity_limit * dt[:, None] + 1e-9)
    assert steps.max() > 0.9 * kin.velocity_limit.min() * period * 0.9  # at speed on the way
    assert planner.report.counts.get("unsafe_command", 0) == 0


def test_estop_with_a_deferred_line_check_pending(ros, judge):
    """An e-stop while the line to a new target is still to be checked drops that check with the target:
    after the re-arm the planner holds and goes on with the next target."""
    from rclpy.serialization import serialize_message

    kin = judge.kin
    planner, log, clock = start_on_a_test_clock(ros, kin.neutral())
    for sec in (10, 11, 12):  # the last one's line check is deferred: less than a period since the one before
        clock[0] += 0.003
        planner._on_target(serialize_message(target_msg(planner, pose(kin, r_arm_sh_p1=-0.1 * (sec - 9)), sec)))
    assert planner.latch.latch("test: a fault injected by hand")
    assert planner.latch.rearm("test")[0]
    for _ in range(2):
        clock[0] += 0.01
        planner._tick()  # periodic commands after the re-arm: hold, nothing left to check
    assert planner.stream.mode == "hold" and planner.stream.target is None
    np.testing.assert_array_equal(log.log[-1][1].position, log.log[-2][1].position)
    clock[0] += 0.003
    target = pose(kin, r_arm_sh_p1=-0.7)
    planner._on_target(serialize_message(target_msg(planner, target, 13)))
    assert planner.stream.mode == "direct"
    np.testing.assert_array_equal(planner.stream.target, target)


def test_the_last_line_check_agrees_with_the_array_rule(ros, rng):
    planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none")
    kin, period = planner.models.kin, planner.period
    verdicts = []
    for _ in range(2000):
        last = kin.lower + rng.uniform(0.1, 0.9, kin.n) * (kin.upper - kin.lower)
        dt = float(rng.choice([period, period / 2, 0.001]))
        q = last + rng.uniform(-1.0, 1.0, kin.n) * planner.step_limit * (dt / period) * 1.02  # some too far
        if rng.uniform() < 0.2:
            i = rng.integers(kin.n)
            q[i] = kin.upper[i] + 1e-6 if rng.uniform() < 0.5 else np.nan
        planner.last_sent = last
        expected = bool(np.isfinite(q).all() and kin.within_limits(q)
                        and not (np.abs(q - last) > planner.step_limit * (dt / period) + STEP_TOLERANCE).any())
        assert planner._sane(q, dt) == expected
        verdicts.append(expected)
    assert 100 < sum(verdicts) < 1900
    assert not planner._sane(np.zeros(kin.n - 1), period)


def test_a_future_stamp_cannot_suppress_genuine_targets(ros, judge):
    """One target stamped 0.9 s ahead, then genuine ones (and one stamped before the last): every one is
    planned in the order it came, each carries its stamp on at once, the odd stamps are counted."""
    kin = judge.kin
    planner = start(ros, kin.neutral())
    log = PublishLog(planner.pub)
    planner.pub = log
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)

    def now_ns() -> int:
        return planner.get_clock().now().nanoseconds

    spoofed = now_ns() + 900_000_000
    pub.publish(planner.joints.msg(pose(kin, r_arm_sh_p1=-0.3), stamp=to_stamp(spoofed)))
    assert ros.spin_until(lambda: planner.targets == 1)
    genuine = []
    for k in range(20):
        ns = now_ns() if k != 10 else genuine[-1] - 1  # one stamped before the last: counted, planned
        genuine.append(ns)
        pub.publish(planner.joints.msg(pose(kin, r_arm_sh_p1=-0.3 - 0.03 * k), stamp=to_stamp(ns)))
        assert ros.spin_until(lambda k=k: planner.targets == k + 2)
        ros.spin_for(0.01)
    last = pose(kin, r_arm_sh_p1=-0.3 - 0.03 * 19)
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, last, atol=1e-9), timeout=5.0)
    sent = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m, _ in log.log}
    assert set(genuine) <= sent and spoofed in sent  # every target's stamp went out on its command
    assert planner.report.counts["stamp"] == 2  # the spoofed one and the one before the last
    assert ros.spin_until(lambda: last_values(diags, NAME).get("targets") == "21")
    values = last_values(diags, NAME)
    assert values["odd_stamps"] == "2" and values["rejected"] == "0"
    assert "ahead of this node's clock" in diagnostics_text(diags)


def path_pose(kin, t: float) -> np.ndarray:
    """A slow swing of both arms (at most 0.8 rad/s) at time t [s]."""
    s = 0.25 * np.sin(np.pi * t)
    return pose(kin, r_arm_sh_p1=-0.3 + s, l_arm_sh_p1=0.3 - s, torso_y=0.5 * s)


def stream_targets(ros, planner, pub, t_from: float, t_to: float, rate: float = 50.0) -> float:
    """Targets along `path_pose` for path times [t_from, t_to), in real time, stamped now; the publish time
    (time.monotonic()) of the last."""
    import time

    last = time.monotonic()
    for t in np.arange(t_from, t_to, 1.0 / rate):
        pub.publish(planner.joints.msg(path_pose(planner.models.kin, t), stamp=planner.get_clock().now().to_msg()))
        last = time.monotonic()
        ros.spin_for(1.0 / rate)
    return last


def assert_smooth(entries, kin, period: float, acceleration: float) -> None:
    """Every command within one period's step of the one before, and no velocity change above the
    acceleration limit (nothing braked harder or jumped)."""
    q = np.array([e[1].position for e in entries])
    v = np.array([e[1].velocity for e in entries])
    assert np.all(np.abs(np.diff(q, axis=0)) <= kin.velocity_limit * period + 1e-9)
    assert np.all(np.abs(np.diff(v, axis=0)) <= acceleration * period + 1e-6), np.abs(np.diff(v, axis=0)).max()


def test_a_short_dropout_holds_and_resumes_smoothly(ros, judge):
    """Targets stop for 0.3 s: after `dropout_s` (0.1 s) the planner brakes within the acceleration limit and
    sends zero-velocity commands; when the targets come again it goes on from there without a jump."""
    import time

    kin = judge.kin
    planner = start(ros, path_pose(kin, 0.0), dropout_s=0.1, ease_after_s=2.0)
    log = PublishLog(planner.pub)
    planner.pub = log
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)
    t_last = stream_targets(ros, planner, pub, 0.0, 0.7)
    ros.spin_for(0.3)
    t_resume = time.monotonic()
    stream_targets(ros, planner, pub, 1.0, 1.6)
    end = path_pose(kin, np.arange(1.0, 1.6, 1 / 50.0)[-1])
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, end, atol=1e-9), timeout=3.0)
    assert planner.dropouts == 1 and planner.dropout == ""
    quiet = [e for e in log.log if t_last + 0.22 < e[0] < t_resume]  # braked by then
    assert len(quiet) >= 5
    held = np.array(quiet[0][1].position)
    assert all(np.array_equal(e[1].position, held) and not np.any(e[1].velocity) for e in quiet)
    assert np.max(np.abs(held - kin.neutral())) > 0.1  # held where it stopped, not eased anywhere
    assert any(np.any(np.abs(e[1].velocity) > 0.01) for e in log.log if t_last - 0.1 < e[0] <= t_last)  # moving
    assert_smooth(log.log, kin, planner.period, planner.params["acceleration"])
    assert_safe_stream(np.array([e[1].position for e in log.log]), np.array([e[1].velocity for e in log.log]),
                       judge, planner.period)
    assert ros.spin_until(lambda: "dropout: no target for" in diagnostics_text(diags))


def test_a_long_dropout_eases_to_the_safe_pose_and_resumes_from_there(ros, judge):
    """Targets stop for 3 s: the planner holds, after `ease_after_s` (2 s) eases to the safe pose (the neutral
    pose) at `ease_velocity_scale` of the velocity limits, stands there, and resumes from there smoothly."""
    import time

    kin = judge.kin
    planner = start(ros, path_pose(kin, 1.0), dropout_s=0.1)  # ease_after_s 2 s, ease_velocity_scale 0.2
    log = PublishLog(planner.pub)
    planner.pub = log
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(JointState, "/lwl2/target")
    assert ros.wait_matched(pub)
    t_last = stream_targets(ros, planner, pub, 1.0, 1.5)  # to the far end of the swing
    assert ros.spin_until(lambda: planner.dropout == "safe", timeout=4.0)
    assert time.monotonic() - t_last > 2.1  # not before dropout_s + ease_after_s
    ros.spin_until(lambda: time.monotonic() > t_last + 3.0, timeout=4.0)
    t_resume = time.monotonic()
    stream_targets(ros, planner, pub, 4.5, 5.1)
    end = path_pose(kin, np.arange(4.5, 5.1, 1 / 50.0)[-1])
    assert ros.spin_until(lambda: np.allclose(log.log[-1][1].position, end, atol=1e-9), timeout=3.0)
    entries = log.log
    before = [e for e in entries if e[0] < t_resume]
    assert np.allclose(before[-1][1].position, planner.safe_pose, atol=1e-9) and not np.any(before[-1][1].velocity)
    easing = [e for e in entries if t_last + 2.0 < e[0] < t_resume]
    q = np.array([e[1].position for e in easing])
    assert np.max(np.abs(q[0] - planner.safe_pose)) > 0.2  # it did move there
    assert np.all(np.abs(np.diff(q, axis=0)) <= 0.2 * kin.velocity_limit * planner.period + 1e-9)  # at 0.2
    held = [e for e in entries if t_last + 0.3 < e[0] < t_last + 2.0]
    assert len(held) > 100 and all(np.array_equal(e[1].position, held[0][1].position) for e in held)
    assert_smooth(entries, kin, planner.period, planner.params["acceleration"])
    assert_safe_stream(np.array([e[1].position for e in entries]), np.array([e[1].velocity for e in entries]),
                       judge, planner.period)
    text = diagnostics_text(diags)
    assert "easing to the safe pose" in text and "dropout: at the safe pose" in text


def test_safety_parameters_are_read_only(ros):
    """Every limit, tolerance, check switch and watchdog time is read-only: `set_parameters` from a parameter
    client is refused and the node keeps its value; only the diagnostics period may change."""
    from rclpy.parameter_client import AsyncParameterClient

    planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none")
    client = AsyncParameterClient(ros.probe, "transition_planner")
    assert ros.spin_until(client.services_are_ready, timeout=5.0)
    writable = {"diagnostics_period_s"}
    safety = {"robot", "control_period_s", "velocity_scale", "acceleration", "lookahead_steps", "model_dir",
              "pose_graph", "start_tolerance_rad", "future_stamp_s", "follow_guard", "resync_window_s",
              "states_window_s", "merge_window_s", "dropout_s", "ease_after_s", "ease_velocity_scale", "safe_pose"}
    for name, spec in sorted(planner.params.specs.items(), key=lambda item: item[0] not in safety | writable):
        before = planner.params[name]
        if spec.type == "bool":
            value = not before
        elif spec.type == "int":
            value = before + 1
        elif spec.type == "double":
            value = spec.low if spec.low is not None and spec.low != before else spec.high
        elif spec.type == "string":
            value = "coman" if name == "robot" else "none"
        else:
            value = [0.0] * planner.joints.n
        future = client.set_parameters([Parameter(name, value=value)])
        assert ros.spin_until(future.done, timeout=5.0), name
        result = future.result().results[0]
        if name in writable:
            assert result.successful and planner.params[name] == value
        else:
            assert not result.successful and "read-only" in result.reason, (name, result.reason)
            assert planner.params[name] == before, name
            if before != []:  # (an empty array parameter stays unset)
                got = planner.get_parameter(name).value
                assert (list(got) if isinstance(before, list) else got) == before, name
    assert set(planner.params.specs) == safety | writable  # every parameter is one or the other


def test_an_unsafe_safe_pose_is_refused_at_start(ros):
    with pytest.raises(NodeConfigError, match="safe_pose is not safe"):
        ros.make(TransitionPlanner, robot="theo", pose_graph="none", safe_pose=list(ARMS_CROSSED["theo"]))
    with pytest.raises(NodeConfigError, match="safe_pose needs 13 values"):
        ros.make(TransitionPlanner, robot="theo", pose_graph="none", safe_pose=[0.0, 0.0])
