"""robot_driver in rclpy: relays to the configured topic and type, the watchdog holds then eases to the safe
pose within the velocity limits, far commands are ramped to, malformed/unsafe commands and e-stop hold."""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, diagnostics_text
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from lwl2_ros.nodes.common import DIAG_QOS, LATCHED_QOS
from lwl2_ros.nodes.robot_driver import RobotDriver


def test_watchdog_holds_then_eases_to_the_safe_pose(ros):
    driver = ros.make(RobotDriver, robot="theo", output_type="float64_multi_array", output_topic="/test/command",
                      watchdog_s=0.1, ease_after_s=0.3, ease_velocity_scale=0.5, diagnostics_period_s=0.2)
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
    driver = ros.make(RobotDriver, robot="theo", output_type="joint_trajectory", output_topic="/test/trajectory",
                      output_joints=names, catch_up_velocity_scale=0.5, watchdog_s=1.0)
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
    driver = ros.make(RobotDriver, robot="theo", output_topic="/test/joints", watchdog_s=5.0,
                      diagnostics_period_s=0.2)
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


def test_start_pose_open_loop_and_hardware_states(ros):
    start = [0.0] * 13
    start[1] = 0.3
    driver = ros.make(RobotDriver, robot="theo", output_topic="/test/open", start_pose=start)
    kin = driver.models.kin
    states = ros.collect(JointState, "/joint_states")
    out = ros.collect(JointState, "/test/open")
    assert ros.spin_until(lambda: len(states) >= 3)
    np.testing.assert_allclose(states[-1].position, start)  # the assumed pose, before any command
    assert not out
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    cmd.publish(driver.joints.msg(kin.neutral()))  # 0.3 rad away from the assumed pose: ramped, not jumped
    assert ros.spin_until(lambda: out and np.allclose(out[-1].position, kin.neutral(), atol=1e-9), timeout=4.0)
    q = np.array([start] + [m.position for m in out])
    assert len(q) > 3 and np.all(np.abs(np.diff(q, axis=0)) <= kin.velocity_limit * driver.period + 1e-9)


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
    np.testing.assert_allclose(driver.gate.q, q)  # the first command must start there
