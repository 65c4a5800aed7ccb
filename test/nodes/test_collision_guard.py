"""collision_guard in rclpy: forwards a good command with its stamp; refuses colliding, out-of-limit,
too-fast and malformed commands (holding the last safe one, saying why); e-stop; capsule markers."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, crossing, diagnostics_text, last_values
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty
from visualization_msgs.msg import MarkerArray

from lwl2_ros.core.exact_collision import FclExactChecker
from lwl2_ros.nodes.collision_guard import CollisionGuard
from lwl2_ros.nodes.common import DIAG_QOS, LATCHED_QOS, PLANNED_QOS, to_stamp
from lwl2_ros.nodes.qos_depths import PIPELINE_DEPTH, PLANNED_DEPTH

NAME = "lwl2_ros/collision_guard"


class Rig:
    """A guard, a probe publishing /joint_states and /lwl2/planned, and the collected outputs."""

    def __init__(self, ros, q_state: np.ndarray, **params):
        self.ros = ros
        self.guard = ros.make(CollisionGuard, robot="theo", diagnostics_period_s=0.2, **params)
        self.kin = self.guard.models.kin
        self.step = self.kin.velocity_limit * self.guard.period
        self.out = ros.collect(JointState, "/joint_commands")
        self.holds = ros.collect(JointState, "/lwl2/guard_hold")
        self.diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
        self.planned = ros.publisher(JointState, "/lwl2/planned")
        self.states = ros.publisher(JointState, "/joint_states")
        assert ros.wait_matched(self.planned) and ros.wait_matched(self.states)
        self.states.publish(self.guard.joints.msg(q_state))
        assert ros.spin_until(lambda: self.guard.measured is not None)
        self.sec = 100

    def send(self, q: np.ndarray | None, wait_out: bool = True, msg: JointState | bytes | None = None) -> JointState:
        """Publish one planned command (stamped sec, 7 ns; or `msg`, also serialized bytes) and spin until the
        guard handled it."""
        self.sec += 1
        if msg is None:
            msg = self.guard.joints.msg(q, np.zeros(len(q)), stamp=to_stamp(self.sec * 10**9 + 7))
        before, n_out = self.guard.received, len(self.out)
        self.planned.publish(msg)
        assert self.ros.spin_until(lambda: self.guard.received > before)
        if wait_out:
            self.ros.spin_until(lambda: len(self.out) > n_out, timeout=1.0)
        self.ros.spin_for(0.21)  # one published report per kind of problem every 0.2 s
        return msg


def test_forwards_a_good_command_with_its_stamp(ros):
    rig = Rig(ros, np.zeros(13))
    q = rig.kin.neutral() + 0.5 * rig.step * np.sign(np.arange(13) % 2 - 0.5)
    sent = rig.send(q)
    assert len(rig.out) == 1
    got = rig.out[0]
    assert got.header.stamp == sent.header.stamp and list(got.name) == list(rig.kin.joint_names)
    np.testing.assert_array_equal(got.position, q)
    assert isinstance(rig.guard.models.checker.fcl, FclExactChecker)  # python-fcl, the second opinion
    # the first command was checked against /joint_states; the guard no longer needs them
    assert ros.spin_until(lambda: rig.states.get_subscription_count() == 0)


def test_keep_states_keeps_listening(ros):
    rig = Rig(ros, np.zeros(13), keep_states=True)
    rig.send(rig.kin.neutral())
    assert len(rig.out) == 1
    ros.spin_for(0.2)
    assert rig.states.get_subscription_count() == 1


def test_refuses_colliding_and_too_fast_commands(ros):
    kin_q0 = np.zeros(13)
    rig = Rig(ros, kin_q0)
    kin, checker = rig.kin, rig.guard.models.checker
    crossed = np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper)
    free, colliding = crossing(checker, kin.neutral(), crossed, 0.5 * rig.step)
    assert np.all(np.abs(colliding - free) <= rig.step)  # a step the velocity check allows
    rig.states.publish(rig.guard.joints.msg(free))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, free))
    good = rig.send(free)
    assert len(rig.out) == 1 and rig.out[-1].header.stamp == good.header.stamp

    assert not rig.holds
    bad = rig.send(colliding)  # collides: the last good command is republished
    assert len(rig.out) == 2 and rig.out[-1].header.stamp == good.header.stamp
    np.testing.assert_array_equal(rig.out[-1].position, free)
    assert ros.spin_until(lambda: len(rig.holds) == 1)  # the hold notice: what it holds, for which command
    assert rig.holds[0].header.stamp == bad.header.stamp and list(rig.holds[0].name) == list(kin.joint_names)
    np.testing.assert_array_equal(rig.holds[0].position, free)
    assert "collision:" in diagnostics_text(rig.diags)

    fast = free.copy()
    fast[0] += 3.0 * rig.step[0]
    assert checker.is_feasible(fast)
    rig.send(fast)
    assert "velocity:" in diagnostics_text(rig.diags) and "velocity limit: torso_y" in diagnostics_text(rig.diags)
    np.testing.assert_array_equal(rig.out[-1].position, free)
    assert ros.spin_until(lambda: last_values(rig.diags, NAME).get("rejected") == "2")
    assert rig.guard.rejected == 2 and "unsafe_refused" in last_values(rig.diags, NAME)
    for msg in rig.out:  # nothing unsafe ever left
        assert checker.is_feasible(np.array(msg.position))


def test_refuses_a_command_whose_velocity_field_is_too_fast_or_nan(ros):
    rig = Rig(ros, np.zeros(13))
    q0 = rig.kin.neutral()
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    assert len(rig.out) == 1
    vmax = rig.kin.velocity_limit
    for bad, why in ((2.0 * vmax[4], f"velocity limit: {rig.kin.joint_names[4]} velocity 13.000 rad/s"),
                     (float("nan"), "rejected_malformed=1")):  # NaN: refused already when read
        v = np.zeros(13)
        v[4] = bad
        rig.sec += 1
        rig.send(None, msg=rig.guard.joints.msg(q0, v, stamp=to_stamp(rig.sec * 10**9)))
        assert ros.spin_until(lambda why=why: why in diagnostics_text(rig.diags)), why
        np.testing.assert_array_equal(rig.out[-1].velocity, np.zeros(13))  # the held command, not this one
    assert rig.guard.rejected == 2


def _record_forwards(guard) -> list[float]:
    """The guard's own times of the commands it forwards (its clock, not the collector's)."""
    times: list[float] = []
    forward = guard._forward

    def recording(raw, q, ns, now):
        times.append(now)
        forward(raw, q, ns, now)

    guard._forward = recording
    return times


@pytest.mark.parametrize("pace", [True, False])
def test_a_burst_waits_for_its_turn_or_is_refused(ros, pace):
    """Six full steps arriving at once after a pause (commands held up on the way): the first two together are
    within what the velocity gate allows after a pause, the others come too soon. With `pace_max_s` they wait
    and go out in order, without a hold, no faster than the velocity limits (without the gate's jitter
    allowance: every second one at least two periods after the one two before); with 0 the third is refused."""
    rig = Rig(ros, np.zeros(13), pace_max_s=0.05 if pace else 0.0)
    q0 = rig.kin.neutral()
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    n0 = len(rig.out)
    times = _record_forwards(rig.guard)
    step = np.zeros(13)
    step[4] = rig.step[4]  # one period at full speed, one joint
    burst = [q0 + (k + 1) * step for k in range(6)]
    for k, q in enumerate(burst):
        rig.planned.publish(rig.guard.joints.msg(q, np.zeros(13), stamp=to_stamp((200 + k) * 10**9)))
    ros.spin_until(lambda: len(rig.out) >= n0 + 6, timeout=2.0)
    ros.spin_for(0.3)
    got = [np.array(m.position) for m in rig.out[n0:]]
    if pace:
        assert len(got) == 6 and not rig.holds and rig.guard.paced >= 1 and rig.guard.rejected == 0
        for q, sent in zip(got, burst):
            np.testing.assert_array_equal(q, sent)
        assert len(times) == 6 and times[5] - times[1] >= 4 * rig.guard.period - 1e-3
        assert ros.spin_until(lambda: "paced_wait_max_ms=" in diagnostics_text(rig.diags))
    else:
        assert rig.guard.paced == 0 and rig.guard.rejected >= 1 and rig.holds
        assert "over several commands" in diagnostics_text(rig.diags)
    for msg in rig.out:
        assert rig.guard.models.checker.is_feasible(np.array(msg.position))


def test_the_planners_burst_after_a_stall_reaches_the_guard_whole(ros):
    """The planner's burst of small commands after a stall (a backlog of targets came at once; each command moves
    as far as the time since the last allows), more than the targets' queue holds, published while the guard
    does not spin: every one arrives and goes out in order (paced), none refused. (With the targets' depth on
    this hop the guard would see only the last ones, a step it refuses.)"""
    rig = Rig(ros, np.zeros(13))
    q0 = rig.kin.neutral()
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    planned = ros.publisher(JointState, "/lwl2/planned", PLANNED_QOS)
    assert ros.wait_matched(planned)
    received, forwarded = rig.guard.received, rig.guard.forwarded
    n = 2 * PIPELINE_DEPTH - 4
    assert n <= PLANNED_DEPTH
    step = np.zeros(13)
    step[4] = rig.step[4] / 20  # the burst moves 3 periods' worth in all
    burst = [q0 + (k + 1) * step for k in range(n)]
    for k, q in enumerate(burst):  # no spinning in between: they wait in the guard's queue
        planned.publish(rig.guard.joints.msg(q, np.zeros(13), stamp=to_stamp(200 * 10**9 + k)))
    assert ros.spin_until(lambda: rig.guard.received == received + n, timeout=5.0)
    assert ros.spin_until(lambda: rig.guard.forwarded == forwarded + n, timeout=5.0)
    assert rig.guard.rejected == 0 and not rig.holds
    np.testing.assert_array_equal(rig.guard.gate.q, burst[-1])


def test_a_waiting_command_that_never_passes_is_refused(ros):
    """A command queued behind a waiting one whose own step is too big (two periods from the one before it)
    never passes the gate: after `pace_max_s` it is refused and the guard holds the one before it."""
    rig = Rig(ros, np.zeros(13), pace_max_s=0.05)
    q0 = rig.kin.neutral()
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    step = np.zeros(13)
    step[4] = rig.step[4]
    burst = [q0 + (k + 1) * step for k in range(5)]
    for k, q in enumerate(burst):
        rig.planned.publish(rig.guard.joints.msg(q, np.zeros(13), stamp=to_stamp((200 + k) * 10**9)))
    assert ros.spin_until(lambda: len(rig.guard._queue) >= 2, timeout=1.0)  # the last ones wait (~2 periods more)
    too_far = q0 + 7 * step  # two periods in one step from the last
    rig.planned.publish(rig.guard.joints.msg(too_far, np.zeros(13), stamp=to_stamp(205 * 10**9)))
    assert ros.spin_until(lambda: len(rig.holds) == 1, timeout=2.0)
    np.testing.assert_array_equal(rig.holds[0].position, burst[-1])
    assert ros.spin_until(lambda: "waited" in diagnostics_text(rig.diags))
    assert not any(np.array_equal(m.position, too_far) for m in rig.out)


def test_refuses_an_out_of_limit_command(ros):
    i = 1
    near = np.zeros(13)
    rig = Rig(ros, near)
    kin = rig.kin
    near[i] = kin.upper[i] - 0.3 * rig.step[i]  # just within the limit ...
    beyond = near.copy()
    beyond[i] = kin.upper[i] + 0.3 * rig.step[i]  # ... and just beyond it, one small step on
    assert rig.guard.models.checker.is_feasible(near)
    rig.states.publish(rig.guard.joints.msg(near))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, near))
    rig.send(near)
    rig.send(beyond)
    assert "joint_limit:" in diagnostics_text(rig.diags) and "joint limit: r_arm_sh_p1" in diagnostics_text(rig.diags)
    assert len(rig.out) == 2 and all(np.array_equal(m.position, near) for m in rig.out)


def test_malformed_and_estop(ros):
    rig = Rig(ros, np.zeros(13))
    kin, checker = rig.kin, rig.guard.models.checker
    good = rig.send(kin.neutral())
    n = len(rig.out)
    nan = rig.guard.joints.msg(kin.neutral(), stamp=to_stamp(200 * 10**9))
    nan.position[4] = float("nan")
    short = rig.guard.joints.msg(kin.neutral(), stamp=to_stamp(201 * 10**9))
    short.position = short.position[:-2]
    unknown = rig.guard.joints.msg(kin.neutral(), stamp=to_stamp(202 * 10**9))
    unknown.name[0] = "waist"
    garbage = b"\x00\x01\x00\x00" + bytes(range(40))  # bytes that are no JointState, sent as one
    for msg in (nan, short, unknown, garbage):
        rig.send(None, msg=msg)
    older = rig.guard.joints.msg(kin.neutral(), stamp=to_stamp(100_600_000_000))  # 0.4 s before the good one
    rig.send(None, msg=older)
    assert rig.guard.report.counts["malformed"] == 4 and rig.guard.report.counts["out_of_order"] == 1
    text = diagnostics_text(rig.diags)
    for words in ("NaN", "wrong array length", "unknown joint names", "JointState frame_id of",
                  "older than the last forwarded"):
        assert words in text, words
    assert len(rig.out) == n + 5 and all(m.header.stamp == good.header.stamp for m in rig.out[n:])

    estop = ros.publisher(Bool, "/lwl2/estop", LATCHED_QOS)
    assert ros.wait_matched(estop)
    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: rig.guard.estop)
    q = kin.neutral() + 0.5 * rig.step
    rig.send(q)
    assert all(np.array_equal(m.position, kin.neutral()) for m in rig.out)  # held under e-stop
    estop.publish(Bool(data=False))  # released: still held until a re-arm
    ros.spin_for(0.2)
    rig.send(q)
    assert rig.guard.estop and all(np.array_equal(m.position, kin.neutral()) for m in rig.out)
    rearm = ros.publisher(Empty, "/lwl2/rearm")
    assert ros.wait_matched(rearm)
    rig.states.publish(rig.guard.joints.msg(kin.neutral()))  # where the robot stands (listened to under e-stop)
    assert ros.spin_until(lambda: rig.guard.measured is not None)
    rearm.publish(Empty())
    assert ros.spin_until(lambda: not rig.guard.estop)
    rig.send(q)  # checked against /joint_states, as a first command
    np.testing.assert_array_equal(rig.out[-1].position, q)
    for msg in rig.out:
        assert checker.is_feasible(np.array(msg.position))


def test_first_command_must_start_at_the_joint_states(ros):
    rig = Rig(ros, np.zeros(13))
    far = rig.kin.neutral()
    far[1] = 0.5
    rig.send(far, wait_out=False)
    assert not rig.out and "start jump" in diagnostics_text(rig.diags)
    assert ros.spin_until(lambda: len(rig.holds) == 1)
    assert len(rig.holds[0].position) == 0  # nothing forwarded yet: nothing to hold


@pytest.mark.parametrize("colliding", [False, True])
def test_capsule_markers(ros, colliding):
    rig = Rig(ros, np.zeros(13), markers_period_s=0.05)
    markers = ros.collect(MarkerArray, "/lwl2/capsules")
    kin = rig.kin
    q = np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper) if colliding else kin.neutral()
    rig.send(q, wait_out=False)
    assert ros.spin_until(lambda: len(markers) > 0)
    arr = markers[-1]
    n_caps = len(rig.guard.models.caps.capsules)
    assert len(arr.markers) == 2 * n_caps
    red = [m for m in arr.markers if m.color.r > 0.9 and m.color.g < 0.5]
    assert bool(red) == colliding
    assert arr.markers[0].header.frame_id == kin.spec.base_link
