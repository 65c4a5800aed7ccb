"""robot_driver in rclpy: closed loop (nothing sent before measured states, the first output from the measured
pose, a stall holds and reports), open loop only on request; relays to the configured topic and type; the
watchdog holds then eases to the safe pose; far commands are ramped to; malformed/unsafe commands, floods and
e-stop hold with fresh, rate-bounded holds; the velocity limits over every window; fail closed on a
disagreement; read-only safety parameters."""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, count_timers_made, diagnostics_text, window_ratios
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty, Float64MultiArray
from test_collision_guard import _play, assert_safety_parameters_read_only, late_by, record_arrivals
from trajectory_msgs.msg import JointTrajectory

from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.nodes.diagnostics import ERROR
from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.pybullet_sim import PyBulletSim
from lwl2_ros.nodes.robot_driver import RobotDriver
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS

NAME = "lwl2_ros/robot_driver"


def open_loop(ros, **params) -> RobotDriver:
    """A driver in open loop, assumed to start at the neutral pose (13 zeros for Theo)."""
    return ros.make(RobotDriver, robot="theo", open_loop=True, start_pose=[0.0] * 13, **params)


def errors(diags: list, kind: str | None = None) -> list[str]:
    """Messages of the driver's ERROR statuses (of `kind`)."""
    return [st.message for arr in diags for st in arr.status if st.name == NAME and st.level == ERROR
            and (kind is None or {kv.key: kv.value for kv in st.values}.get("kind") == kind)]


def test_watchdog_holds_then_eases_to_the_safe_pose(ros):
    driver = open_loop(ros, output_type="float64_multi_array", output_topic="/test/command", watchdog_s=0.1,
                       ease_after_s=0.3, ease_velocity_scale=0.5, diagnostics_period_s=0.2)
    kin = driver.models.kin
    step = kin.velocity_limit * driver.period
    out = ros.collect_timed(Float64MultiArray, "/test/command")
    states = ros.collect(JointState, "/joint_states")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    sent = []
    for k in range(12):
        q = kin.neutral()
        q[[1, 8]] = [-0.5 * k * step[1], 0.5 * k * step[8]]
        cmd.publish(driver.joints.msg(q))
        sent.append(q)
        ros.spin_for(driver.period)
    assert ros.spin_until(lambda: len(out) >= len(sent))
    relayed = np.array([m.data for _, m in out[: len(sent)]])
    np.testing.assert_allclose(relayed, np.array(sent))  # relayed as they came
    t_last = out[len(sent) - 1][0]
    p = sent[-1]
    assert ros.spin_until(lambda: out and np.allclose(out[-1][1].data, kin.neutral(), atol=1e-9), timeout=4.0)
    ros.spin_for(0.1)
    times = np.array([t for t, _ in out])
    q = np.array([m.data for _, m in out])
    holding = (times > t_last + 0.15) & (times < t_last + 0.35)
    assert holding.sum() >= 5 and np.allclose(q[holding], p)  # held during the watchdog period
    steps = np.abs(np.diff(q[len(sent) - 1:], axis=0))
    assert np.all(steps <= 0.5 * step + 1e-9)  # eased within the easing velocity limits
    assert np.all([driver.models.checker.is_feasible(x) for x in q])
    text = diagnostics_text(diags)
    assert "holding" in text and "easing to the safe pose" in text
    assert ros.spin_until(lambda: "at the safe pose" in diagnostics_text(diags))
    assert states and list(states[-1].name) == list(kin.joint_names)  # open loop: the output echoed


def test_trajectory_output_renamed_and_ramped_to_far_commands(ros):
    names = [f"hw_{i}" for i in range(13)]
    driver = open_loop(ros, output_type="joint_trajectory", output_topic="/test/trajectory", output_joints=names,
                       catch_up_velocity_scale=0.5, watchdog_s=1.0)
    kin = driver.models.kin
    step = kin.velocity_limit * driver.period
    out = ros.collect(JointTrajectory, "/test/trajectory")
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    cmd.publish(driver.joints.msg(kin.neutral()))
    assert ros.spin_until(lambda: len(out) == 1)
    assert list(out[0].joint_names) == names and len(out[0].points) == 1
    point = out[0].points[0]
    assert point.time_from_start.sec == 0 and point.time_from_start.nanosec == 8_000_000
    far = kin.neutral()
    far[[1, 8]] = [-0.6, 0.6]
    cmd.publish(driver.joints.msg(far))
    assert ros.spin_until(lambda: np.allclose(out[-1].points[0].positions, far, atol=1e-9), timeout=4.0)
    q = np.array([m.points[0].positions for m in out])
    assert len(q) > 10 and np.all(np.abs(np.diff(q, axis=0)) <= 0.5 * step + 1e-9)  # a ramp, not a jump
    n = len(out)
    near = far.copy()
    near[1] += 0.5 * step[1]
    cmd.publish(driver.joints.msg(near))  # within one step again: relayed as it is
    assert ros.spin_until(lambda: len(out) > n and np.allclose(out[-1].points[0].positions, near))
    assert driver.state == "relay"


def test_refuses_malformed_and_unsafe_commands_and_obeys_estop(ros):
    driver = open_loop(ros, output_topic="/test/joints", watchdog_s=5.0, diagnostics_period_s=0.2)
    kin = driver.models.kin
    out = ros.collect(JointState, "/test/joints")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    cmd = ros.publisher(JointState, "/joint_commands")
    estop = ros.publisher(Bool, "/lwl2/estop", LATCHED_QOS)
    assert ros.wait_matched(cmd) and ros.wait_matched(estop)
    good = kin.neutral()
    cmd.publish(driver.joints.msg(good))
    assert ros.spin_until(lambda: len(out) == 1)
    nan = driver.joints.msg(good)
    nan.position[0] = float("nan")
    unknown = driver.joints.msg(good)
    unknown.name[5] = "elbow"
    short = driver.joints.msg(good)
    short.position = short.position[:3]
    beyond = good.copy()
    beyond[1] = kin.upper[1] + 0.01
    crossed = np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper)
    for msg in (nan, unknown, short, driver.joints.msg(beyond), driver.joints.msg(crossed)):
        ros.publish_refused(cmd, msg, driver)
    assert driver.report.counts["malformed"] == 3 and driver.report.counts["unsafe"] == 2
    text = diagnostics_text(diags)
    assert "malformed" in text and "unsafe" in text and "joint limit" in text and "capsules" in text
    assert all(np.array_equal(m.position, good) for m in out)
    assert len(out) == 6 and not any(np.any(m.velocity) for m in out[1:])  # a fresh hold after each refusal

    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: driver.estop)
    moved = good.copy()
    moved[0] = 0.01
    cmd.publish(driver.joints.msg(moved))
    ros.spin_for(0.2)
    assert all(np.array_equal(m.position, good) for m in out) and driver.state == "estop"
    assert len(out) > 5  # the hold is repeated every period
    estop.publish(Bool(data=False))  # released: still holding until a re-arm
    ros.spin_for(0.2)
    cmd.publish(driver.joints.msg(moved))
    ros.spin_for(0.2)
    assert driver.estop and all(np.array_equal(m.position, good) for m in out)
    rearm = ros.publisher(Empty, "/lwl2/rearm")
    assert ros.wait_matched(rearm)
    rearm.publish(Empty())
    assert ros.spin_until(lambda: not driver.estop)
    cmd.publish(driver.joints.msg(moved))  # the command of the e-stop, late: not followed after the re-arm
    ros.spin_for(0.2)
    assert np.array_equal(out[-1].position, good) and driver.state == "hold"
    moved[1] = 0.01
    cmd.publish(driver.joints.msg(moved))  # a new one
    assert ros.spin_until(lambda: np.allclose(out[-1].position, moved))


def test_after_a_gap_it_relays_again_as_soon_as_the_commands_are_within_reach(ros):
    """A stream swinging one joint back and forth (up to 0.6× the velocity limit) loses 100 ms of commands on the
    way: the next one is too far to jump to, so the driver ramps (at half the limits); as soon as the swinging
    stream comes within the velocity gate of its output again it relays it as it comes, instead of ramping
    behind it."""
    driver = open_loop(ros, output_topic="/test/gap", watchdog_s=1.0)
    kin = driver.models.kin
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    joint, amplitude = 5, 0.3
    omega = 0.6 * kin.velocity_limit[joint] / amplitude
    msgs, lost = [], 0
    for k in range(190):  # 1.5 s at 125 Hz
        t = k * driver.period
        if 0.2 <= t < 0.3:
            lost += 1
            continue
        q = kin.neutral()
        q[joint] = amplitude * np.sin(omega * t)
        msgs.append((t, driver.joints.msg(q)))
    t0 = time.monotonic()
    caught_up = None
    for t, msg in msgs:
        while time.monotonic() < t0 + t:
            ros.executor.spin_once(timeout_sec=0.0005)
        cmd.publish(msg)
        if t > 0.3 and caught_up is None and driver.state == "relay" and driver.report.counts["catch_up"]:
            caught_up = t
    ros.spin_for(0.05)
    assert lost and driver.report.counts["catch_up"] >= 1  # the gap: a ramp (more on a CPU too busy to keep up)
    assert caught_up is not None and driver.state == "relay", driver.state  # and back to relaying
    print(f"relaying again {caught_up - 0.3:.3f} s after the gap")


def test_open_loop_only_on_request_and_loudly(ros):
    start = [0.0] * 13
    start[1] = 0.3
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    driver = ros.make(RobotDriver, robot="theo", output_topic="/test/open", open_loop=True, start_pose=start,
                      diagnostics_period_s=0.2)
    kin = driver.models.kin
    states = ros.collect(JointState, "/joint_states")
    out = ros.collect(JointState, "/test/open")
    assert ros.spin_until(lambda: len(states) >= 3)
    np.testing.assert_allclose(states[-1].position, start)  # the assumed pose, before any command
    assert not out
    assert ros.spin_until(lambda: any("OPEN LOOP" in m for m in errors(diags)))
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    cmd.publish(driver.joints.msg(kin.neutral()))  # 0.3 rad away from the assumed pose: ramped, not jumped
    assert ros.spin_until(lambda: out and np.allclose(out[-1].position, kin.neutral(), atol=1e-9), timeout=4.0)
    q = np.array([start] + [m.position for m in out])
    assert len(q) > 3 and np.all(np.abs(np.diff(q, axis=0)) <= kin.velocity_limit * driver.period + 1e-9)


@pytest.mark.parametrize("params, words", [
    ({}, "state_topic is required"),
    ({"open_loop": True}, "open_loop needs an explicit start_pose"),
    ({"open_loop": True, "start_pose": [0.0] * 13, "state_topic": "/hw/states"}, "no state_topic"),
    ({"state_topic": "/hw/states", "start_pose": [0.0] * 13}, "start_pose is for open_loop only"),
])
def test_measured_states_are_required_unless_open_loop_is_asked_for(ros, params, words):
    with pytest.raises(NodeConfigError, match=words):
        ros.make(RobotDriver, robot="theo", **params)


def test_relays_hardware_states_with_the_robot_names(ros):
    names = [f"hw_{i}" for i in range(13)]
    driver = ros.make(RobotDriver, robot="theo", output_topic="/test/closed", output_joints=names,
                      state_topic="/hw/states")
    states = ros.collect(JointState, "/joint_states")
    hw = ros.publisher(JointState, "/hw/states")
    assert ros.wait_matched(hw)
    q = driver.models.kin.neutral()
    q[2] = -0.2
    msg = JointState(name=[*names[::-1], "hw_gripper"], position=[*q[::-1].tolist(), 0.5])
    hw.publish(msg)
    assert ros.spin_until(lambda: bool(states))
    assert list(states[-1].name) == list(driver.joints.names)
    np.testing.assert_allclose(states[-1].position, q)
    np.testing.assert_allclose(driver.measured, q)  # the first output will start there


class Robot:
    """The robot's measured states, published by the test at 125 Hz: it stands at `q` (`follow`: it takes every
    driver output as its new pose, a robot that tracks perfectly; `alive` False: it falls silent)."""

    def __init__(self, ros, q: np.ndarray, topic: str = "/hw/states", output: str = "/hw/command"):
        self.ros, self.q, self.follow, self.alive = ros, np.array(q, dtype=float), False, True
        self.pub = ros.publisher(JointState, topic)
        ros.probe.create_subscription(JointState, output, self._on_output, 10)
        ros.probe.create_timer(0.008, self._tick)
        self.names: list[str] = []

    def _on_output(self, msg: JointState) -> None:
        if self.follow:
            self.q = np.array(msg.position)

    def _tick(self) -> None:
        if self.alive:
            self.pub.publish(JointState(name=self.names, position=self.q.tolist()))


def closed_loop(ros, q_robot: np.ndarray, **params) -> tuple[RobotDriver, Robot, list, list]:
    """A driver with a Robot standing at q_robot: (driver, robot, outputs (time, msg), diagnostics)."""
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    driver = ros.make(RobotDriver, robot="theo", output_topic="/hw/command", state_topic="/hw/states",
                      diagnostics_period_s=0.2, **params)
    robot = Robot(ros, q_robot)
    robot.names = list(driver.joints.names)
    out = ros.collect_timed(JointState, "/hw/command")
    assert ros.wait_matched(robot.pub)
    return driver, robot, out, diags


def test_nothing_is_sent_before_measured_states_then_the_first_output_starts_there(ros):
    """No states: commands are refused (`no_state`) and nothing goes out, not even /joint_states. A robot standing
    at a non-zero pose then reports: the ramp to the commands starts within a step of that pose, no jump."""
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    driver = ros.make(RobotDriver, robot="theo", output_topic="/hw/command", state_topic="/hw/states",
                      diagnostics_period_s=0.2)
    kin = driver.models.kin
    out = ros.collect_timed(JointState, "/hw/command")
    states = ros.collect(JointState, "/joint_states")
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    for _ in range(20):
        cmd.publish(driver.joints.msg(kin.neutral()))
        ros.spin_for(driver.period)
    ros.spin_for(0.3)
    assert not out and not states and driver.report.counts["no_state"] > 0
    assert "waiting for the measured joint states" in diagnostics_text(diags)

    standing = kin.neutral()
    standing[[1, 8, 4]] = [-0.5, 0.4, 0.3]  # the robot stands away from the commands
    robot = Robot(ros, standing)
    robot.names = list(driver.joints.names)
    robot.follow = True
    assert ros.spin_until(lambda: driver.measured is not None)
    assert not out
    target = kin.neutral()
    for _ in range(10):
        cmd.publish(driver.joints.msg(target))
        ros.spin_for(driver.period)
    assert ros.spin_until(lambda: out and np.allclose(out[-1][1].position, target, atol=1e-9), timeout=6.0)
    q = np.array([m.position for _, m in out])
    step = kin.velocity_limit * driver.period
    assert np.all(np.abs(q[0] - standing) <= step + 1e-9)  # the first output: within a step of the robot
    assert np.all(np.abs(np.diff(q, axis=0)) <= step + 1e-9)  # and a ramp from there
    assert not driver.estop  # (no stall)


def test_the_first_output_starts_at_a_simulated_robots_pose(ros):
    """PyBullet (DIRECT) as the hardware, standing at a non-zero pose: it takes the driver's output and publishes
    its joint states; the driver's first output is within a step of where the simulated robot stands and the
    robot follows the ramp without a jump."""
    standing = [0.0] * 13
    standing[1], standing[8] = -0.4, 0.4
    sim = ros.make(PyBulletSim, robot="theo", initial_pose=standing, gravity=False, publish_description=False,
                   remaps={"/joint_commands": "/hw/command", "/joint_states": "/hw/states"})
    driver = ros.make(RobotDriver, robot="theo", output_topic="/hw/command", state_topic="/hw/states")
    kin = driver.models.kin
    out = ros.collect(JointState, "/hw/command")
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd) and ros.spin_until(lambda: driver.measured is not None, timeout=5.0)
    measured = driver.measured.copy()
    np.testing.assert_allclose(measured, standing, atol=1e-3)
    target = kin.neutral()
    for _ in range(5):
        cmd.publish(driver.joints.msg(target))
        ros.spin_for(driver.period)
    assert ros.spin_until(lambda: out and np.allclose(out[-1].position, target, atol=1e-9), timeout=6.0)
    step = kin.velocity_limit * driver.period
    first = np.array(out[0].position)
    assert np.all(np.abs(first - measured) <= step + 1e-6)
    assert ros.spin_until(lambda: np.max(np.abs(sim.positions()[:13] - target)) < 0.02, timeout=5.0)
    assert not driver.estop  # (no stall)


def test_a_robot_that_stops_following_is_a_stall(ros):
    """The commands move on while the measured pose stays behind: after tracking_timeout_s the driver latches the
    e-stop, holds the last output, refuses commands and reports `stall` (ERROR); a robot back at the held pose
    changes nothing until a re-arm, then it takes commands again. A robot that falls silent is a stall too."""
    kin_q = np.zeros(13)
    driver, robot, out, diags = closed_loop(ros, kin_q, tracking_tolerance_rad=0.05, tracking_timeout_s=0.2,
                                            watchdog_s=2.0)
    kin = driver.models.kin
    step = kin.velocity_limit * driver.period
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd) and ros.spin_until(lambda: driver.measured is not None)
    q = kin.neutral()
    for _ in range(60):  # 0.5 step per period on one joint; the robot stays where it is
        q = q.copy()
        q[4] += 0.5 * step[4]
        cmd.publish(driver.joints.msg(q))
        ros.spin_for(driver.period)
        if driver.estop:
            break
    assert ros.spin_until(lambda: driver.estop and driver.latch.why.startswith("stall"), timeout=2.0)
    assert ros.spin_until(lambda: errors(diags, "stall"))
    held = driver.last_out.copy()
    ros.spin_for(0.05)
    n = len(out)
    for _ in range(10):
        q = q.copy()
        q[4] += 0.5 * step[4]
        cmd.publish(driver.joints.msg(q))
        ros.spin_for(driver.period)
    ros.spin_for(0.1)
    later = out[n:]
    assert len(later) >= 5 and all(np.array_equal(m.position, held) and not any(m.velocity) for _, m in later)
    assert max(t for t, _ in later) - min(t for t, _ in later) > 0.05  # holds every period, fresh
    robot.q = held.copy()  # the robot reaches the held pose: still latched, nothing moves before a re-arm
    ros.spin_for(0.3)
    cmd.publish(driver.joints.msg(held + 0.2 * step))
    ros.spin_for(0.1)
    assert driver.estop and np.array_equal(out[-1][1].position, held)
    assert driver.latch.rearm("test")[0] and not driver.estop
    cmd.publish(driver.joints.msg(held + 0.3 * step))  # (not the command of the e-stop: that one is not followed)
    assert ros.spin_until(lambda: np.allclose(out[-1][1].position, held + 0.3 * step))

    robot.follow, robot.alive = True, False  # falls silent
    assert ros.spin_until(lambda: driver.estop, timeout=2.0)
    assert ros.spin_until(lambda: any("no measured joint state" in m for m in errors(diags, "stall")))


def test_a_flood_of_refused_commands_gets_at_most_one_fresh_hold_per_period(ros):
    """2 kHz of malformed, then of colliding commands on /joint_commands: the driver's output carries at most one
    hold per control period, each a fresh JointState of the held pose with zero velocity."""
    driver = ros.make_apart(RobotDriver, robot="theo", output_topic="/test/flood", open_loop=True,
                            start_pose=[0.0] * 13, watchdog_s=5.0)
    kin = driver.models.kin
    out = ros.collect_stamped(JointState, "/test/flood")
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    good = kin.neutral()
    cmd.publish(driver.joints.msg(good))
    assert ros.spin_until(lambda: len(out) == 1)
    malformed = driver.joints.msg(good)
    malformed.position[2] = float("nan")
    colliding = driver.joints.msg(np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper))
    for flood in (malformed, colliding):
        n0 = len(out)
        t_start = time.time()
        _play(ros, cmd, [flood] * 1000, 2000.0)
        ros.spin_for(0.1)
        t_end = time.time()
        got = [(s, m) for s, _, m in out[n0:] if t_start <= s <= t_end]
        assert 0 < len(got) <= (t_end - t_start) / driver.period + 2  # one per control-period tick at most
        gaps = np.diff([s for s, _ in got])
        assert np.all(gaps >= 0.5 * driver.period - 1e-3), gaps.min()  # (ticks of a periodic timer)
        for sent, m in got:
            assert not any(m.velocity) and abs(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - sent) < 0.5
            np.testing.assert_array_equal(m.position, good)
    assert driver.report.counts["malformed"] > 100 and driver.report.counts["unsafe"] > 10


def test_the_output_keeps_the_velocity_limits_over_every_window(ros):
    """Streams of 1.1–2× the velocity limit at 125 Hz – 1 kHz and a burst, straight onto /joint_commands (no guard
    before the driver): over every window of 10 and 25 ms of the output no joint moves faster than 1.25× the limit,
    over 50 and 100 ms than 1.05×; streams within the limit (0.95×) at 125 and 240 Hz are relayed as they came when
    the driver got them in time (see the guard's test)."""
    driver = ros.make_apart(RobotDriver, robot="theo", output_topic="/test/windows", open_loop=True,
                            start_pose=[0.0] * 13, watchdog_s=1.0)
    kin = driver.models.kin
    out = ros.collect_stamped(JointState, "/test/windows")
    cmd = ros.publisher(JointState, "/joint_commands", DIAG_QOS)  # (deep: none lost on the way)
    assert ros.wait_matched(cmd)
    arrivals = record_arrivals(driver, "/joint_commands")
    joint, vmax = 5, kin.velocity_limit
    cmd.publish(driver.joints.msg(kin.neutral()))
    assert ros.spin_until(lambda: len(out) == 1)
    made = count_timers_made(driver)
    plays = []
    for factor, rate in ((0.95, 125), (0.95, 240), (1.1, 125), (1.5, 240), (2.0, 1000), (1.2, 500), ("burst", 0)):
        ros.spin_for(0.3)
        start = driver.last_out.copy()
        sign = 1.0 if start[joint] < 0 else -1.0
        n0, relayed, skipped = len(out), driver.relayed, driver.pacer.skipped
        driver.wake_late_max, since = 0.0, len(arrivals)
        if factor == "burst":
            msgs = []
            for k in range(1, 21):
                q = start.copy()
                q[joint] += sign * vmax[joint] * driver.period * k
                msgs.append(driver.joints.msg(q))
            for msg in msgs:
                cmd.publish(msg)
        else:
            room = (kin.upper[joint] if sign > 0 else -kin.lower[joint]) - sign * start[joint] - 0.05
            n = int(min(0.25, room / (factor * vmax[joint])) * rate)
            msgs = []
            for k in range(1, n + 1):
                q = start.copy()
                q[joint] += sign * factor * vmax[joint] * k / rate
                msgs.append(driver.joints.msg(q))
            schedule = _play(ros, cmd, msgs, rate)
        ros.spin_until(lambda msgs=msgs: np.allclose(driver.last_out, msgs[-1].position), timeout=3.0)
        late = (late_by(arrivals, since, schedule) + driver.wake_late_max) if factor != "burst" else 0.0
        plays.append((factor, rate, len(msgs), driver.relayed - relayed, len(out) - n0, round(late, 4),
                      driver.pacer.skipped - skipped))
    for factor, _, n_in, relayed, _, late, skipped in plays:
        if factor == 0.95 and late < driver.params["pace_max_s"] - 0.01:  # within the limit, in time: relayed
            assert 0 < relayed <= n_in and relayed + skipped == n_in, plays  # (a late turn leaves the older out)
    sent = np.array([s for s, _, _ in out])
    came = np.array([r for _, r, _ in out])
    q = np.array([m.position for _, _, m in out])
    by_receipt, by_send = window_ratios(came, q, vmax), window_ratios(sent, q, vmax)
    print("driver: speed / limit over windows [ms]: by receipt",
          {round(w * 1e3): round(r, 3) for w, r in by_receipt.items()},
          "by send", {round(w * 1e3): round(r, 3) for w, r in by_send.items()}, "plays", plays)
    for w, ratio in by_receipt.items():
        assert ratio <= (1.25 if w < 0.05 else 1.05), (w, ratio)
    for w, ratio in by_send.items():
        assert ratio <= 1 + (driver.gate.allowance + 2e-4) / w + 1e-6, (w, ratio)
    assert not made  # its wake-ups re-arm one timer (nodes/one_shot_timer.py), none made per wake-up


class LyingChecker(FeasibilityChecker):
    """A fault injected on purpose: the fast verdict refuses every pose, while the full report is the real one,
    so the two disagree on every safe command."""

    def feasible_clearance(self, q: np.ndarray) -> float | None:
        return None


def test_a_disagreement_between_the_verdicts_refuses_and_reports_an_error(ros):
    driver = open_loop(ros, output_topic="/test/lies", diagnostics_period_s=0.2)
    kin = driver.models.kin
    real = driver.models.checker
    driver.models.checker = LyingChecker(kin, real.capsules, real.exact, native=False)
    out = ros.collect(JointState, "/test/lies")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    assert real.check(kin.neutral()).ok  # the full report finds nothing
    ros.publish_refused(cmd, driver.joints.msg(kin.neutral()), driver)
    ros.spin_for(0.1)
    assert not out and driver.report.counts["disagreement"] == 1
    assert ros.spin_until(lambda: errors(diags, "disagreement"))


def test_safety_parameters_are_read_only(ros):
    driver = open_loop(ros)
    refused = assert_safety_parameters_read_only(ros, driver, {"diagnostics_period_s"})
    assert {"check_collisions", "watchdog_s", "ease_after_s", "open_loop", "state_topic", "start_pose",
            "tracking_tolerance_rad", "tracking_timeout_s", "velocity_scale", "catch_up_velocity_scale",
            "ease_velocity_scale", "acceleration", "jitter_s", "pace_max_s", "max_step_periods", "safe_pose",
            "control_period_s", "trajectory_time_s"} <= set(refused)


def test_an_output_whose_motion_passes_through_a_collision_is_refused(ros):
    """A robot at q0 and a command q1 one (long, 0.1 s) period of motion away, feasible, within the velocity
    limits, whose straight motion from q0 crosses a collision: never sent (`swept`), the driver holds q0."""
    from test_collision_guard import _crossing_step

    driver, robot, out, diags = closed_loop(ros, np.zeros(13), control_period_s=0.1, watchdog_s=5.0)
    kin = driver.models.kin
    q0, q1 = _crossing_step(driver, float((kin.velocity_limit * driver.period).min()))
    robot.q = q0.copy()
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd) and ros.spin_until(lambda: driver.measured is not None and
                                                    np.allclose(driver.measured, q0))
    cmd.publish(driver.joints.msg(q0))
    assert ros.spin_until(lambda: out and np.allclose(out[-1][1].position, q0))
    ros.spin_for(0.15)
    cmd.publish(driver.joints.msg(q1))
    assert ros.spin_until(lambda: driver.report.counts["swept"] >= 1)
    ros.spin_for(0.3)
    assert all(not np.allclose(m.position, q1) for _, m in out)
    assert np.allclose(out[-1][1].position, q0) and "swept: capsules" in diagnostics_text(diags)


def test_a_full_speed_stream_a_little_ahead_is_followed_not_ramped_behind(ros):
    """Commands at the velocity limit on one joint, starting a little more than one step from the robot (the
    chain planned from a measured pose a few mrad off the output): the driver follows at the limits, its lag stays
    that small, never a ramp that falls further behind with every command."""
    driver, robot, out, diags = closed_loop(ros, np.zeros(13), watchdog_s=5.0)
    kin = driver.models.kin
    step = kin.velocity_limit * driver.period
    cmd = ros.publisher(JointState, "/joint_commands")
    q = kin.neutral()
    assert ros.wait_matched(cmd) and ros.spin_until(lambda: driver.measured is not None)
    cmd.publish(driver.joints.msg(q))
    assert ros.spin_until(lambda: out and np.allclose(out[-1][1].position, q))
    q = q.copy()
    q[4] += 0.004  # a few mrad ahead of the output
    for _ in range(20):  # 0.16 s at the limit (to 1.04 rad, inside the joint's limits)
        q = q.copy()
        q[4] += step[4]
        cmd.publish(driver.joints.msg(q))
        ros.spin_for(driver.period)
    ros.spin_for(0.05)
    lag = abs(q[4] - out[-1][1].position[4])
    assert lag <= 2 * step[4], f"the output fell {lag:.3f} rad behind"
    assert driver.report.counts["catch_up"] == 0
    for (_t1, m1), (_t2, m2) in zip(out, out[1:]):  # within the limits all along
        assert abs(m2.position[4] - m1.position[4]) <= step[4] + 1e-9


def test_a_robot_stopped_elsewhere_under_the_estop_is_no_stall_at_the_rearm(ros):
    """Under an e-stop the robot stands away from the held output for longer than tracking_timeout_s (it braked
    where it was): no stall then, and none at the re-arm either; it gets tracking_timeout_s from the re-arm to
    follow again (it does: nothing latches), and one that does not follow is a stall again after that."""
    driver, robot, out, diags = closed_loop(ros, np.zeros(13), tracking_tolerance_rad=0.05, tracking_timeout_s=0.3,
                                            watchdog_s=5.0)
    kin = driver.models.kin
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd) and ros.spin_until(lambda: driver.measured is not None)
    robot.follow = True
    q = kin.neutral()
    cmd.publish(driver.joints.msg(q))
    assert ros.spin_until(lambda: out and np.allclose(out[-1][1].position, q))
    ros.spin_for(0.05)
    assert driver.latch.latch("test: a fault injected by hand")
    robot.follow = False
    robot.q = q.copy()
    robot.q[4] += 0.1  # 0.1 rad from the held output, beyond the tolerance, for 0.6 s
    ros.spin_for(0.6)
    assert driver.latch.why.startswith("test") and not errors(diags, "stall")
    done, _ = driver.latch.rearm("test")
    assert done
    ros.spin_for(0.1)  # still away for a while (a robot moving back), within tracking_timeout_s of the re-arm
    assert not driver.estop
    robot.follow = True
    robot.q = np.array(out[-1][1].position)
    ros.spin_for(0.3)
    assert not driver.estop and not errors(diags, "stall")
    robot.follow = False
    robot.q[4] += 0.1  # and one that stops following is a stall again
    assert ros.spin_until(lambda: driver.estop and driver.latch.why.startswith("stall"), timeout=2.0)


def test_without_the_collision_check_it_still_holds_the_joint_limits(ros):
    """`check_collisions: false` (limits only): a command within the limits is relayed, one beyond them refused as
    `unsafe` with a joint-limit reason, and the driver goes on."""
    driver = open_loop(ros, output_topic="/test/limits_only", check_collisions=False, watchdog_s=5.0)
    kin = driver.models.kin
    out = ros.collect(JointState, "/test/limits_only")
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    beyond = kin.neutral()
    beyond[1] = kin.upper[1] + 0.01
    ros.publish_refused(cmd, driver.joints.msg(beyond), driver)
    assert driver.report.counts["unsafe"] == 1
    good = kin.neutral()
    good[1] = 0.5 * kin.velocity_limit[1] * driver.period
    cmd.publish(driver.joints.msg(good))
    assert ros.spin_until(lambda: any(np.allclose(m.position, good) for m in out))
    assert all(kin.within_limits(np.array(m.position)) for m in out)
