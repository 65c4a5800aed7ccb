"""collision_guard in rclpy: forwards a good command with its stamp; refuses colliding, out-of-limit,
too-fast and malformed commands (holding the last safe one with a fresh, rate-bounded hold, saying why);
keeps the velocity limits over every window; fails closed on a disagreement; judges order by arrival, not by
stamps; read-only safety parameters; e-stop; capsule markers."""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, count_timers_made, crossing, diagnostics_text, last_values, window_ratios
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty
from visualization_msgs.msg import MarkerArray

from lwl2_ros.core.collision.exact_collision import FclExactChecker
from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility
from lwl2_ros.nodes.collision_guard import CollisionGuard
from lwl2_ros.nodes.diagnostics import ERROR
from lwl2_ros.nodes.messages import to_stamp
from lwl2_ros.nodes.qos_depths import PIPELINE_DEPTH, PLANNED_DEPTH
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS, PLANNED_QOS

NAME = "lwl2_ros/collision_guard"


class Rig:
    """A guard, a probe publishing /joint_states and /lwl2/planned, and the collected outputs."""

    def __init__(self, ros, q_state: np.ndarray, apart: bool = False, **params):
        self.ros = ros
        make = ros.make_apart if apart else ros.make  # apart: spun in a thread of its own (real-time tests)
        self.guard = make(CollisionGuard, robot="theo", diagnostics_period_s=0.2, **params)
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
    bad = rig.send(colliding)  # collides: a fresh hold of the last good command (zero velocity, stamped now)
    assert len(rig.out) == 2 and rig.out[-1].header.stamp != good.header.stamp
    np.testing.assert_array_equal(rig.out[-1].position, free)
    np.testing.assert_array_equal(rig.out[-1].velocity, np.zeros(13))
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

    def recording(raw, q, now, *rest):
        times.append(now)
        return forward(raw, q, now, *rest)

    guard._forward = recording
    return times


@pytest.mark.parametrize("pace", [True, False])
def test_a_burst_waits_for_its_turn_or_is_refused(ros, pace):
    """Six full steps arriving at once after a pause (commands held up on the way): the first two together are
    within what the velocity gate allows after a pause, the others come too soon. With `pace_max_s` they wait
    and go out in order, without a hold, no faster than the velocity limits (the gate's allowance counts once
    over the stream: the last at least as many periods less one allowance after the first as it is steps
    further; when a turn came late and a newer one passed too, the one before it was left out); with 0 the
    second is refused."""
    rig = Rig(ros, np.zeros(13), pace_max_s=0.05 if pace else 0.0)
    q0 = rig.kin.neutral()
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    n0 = len(rig.out)
    times = _record_forwards(rig.guard)
    made = count_timers_made(rig.guard)
    step = np.zeros(13)
    step[4] = rig.step[4]  # one period at full speed, one joint
    burst = [q0 + (k + 1) * step for k in range(6)]
    for k, q in enumerate(burst):
        rig.planned.publish(rig.guard.joints.msg(q, np.zeros(13), stamp=to_stamp((200 + k) * 10**9)))
    ros.spin_until(lambda: len(rig.out) >= n0 + 6, timeout=2.0)
    ros.spin_for(0.3)
    got = [np.array(m.position) for m in rig.out[n0:]]
    if pace:
        assert not rig.holds and rig.guard.paced >= 1 and rig.guard.rejected == 0
        assert len(got) + rig.guard.pacer.skipped == 6 and len(times) == len(got)
        index = [next(k for k, sent in enumerate(burst) if np.array_equal(q, sent)) for q in got]
        assert index == sorted(index) and index[0] == 0 and index[-1] == 5  # in order, the last one out
        for (t1, k1), (t2, k2) in zip(zip(times, index), zip(times[1:], index[1:])):
            assert t2 - t1 >= (k2 - k1) * rig.guard.period - rig.guard.gate.allowance - 1e-9
        assert ros.spin_until(lambda: "paced_wait_max_ms=" in diagnostics_text(rig.diags))
        assert not made  # its wake-ups re-arm one timer (nodes/one_shot_timer.py), none made per wake-up
    else:
        assert rig.guard.paced == 0 and rig.guard.rejected >= 1 and rig.holds
        assert "from the command of" in diagnostics_text(rig.diags) and "would wait" in diagnostics_text(rig.diags)
    for msg in rig.out:
        assert rig.guard.models.checker.is_feasible(np.array(msg.position))


def test_the_planners_burst_after_a_stall_reaches_the_guard_whole(ros):
    """The planner's burst of small commands after a stall (a backlog of targets came at once; each command moves
    as far as the time since the last allows), more than the targets' queue holds, published while the guard
    does not spin: every one arrives and goes out in order (paced; one whose turn came with a newer one's is left
    out), none refused. (With the targets' depth on this hop the guard would see only the last ones, a step it
    refuses.)"""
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
    assert ros.spin_until(lambda: rig.guard.forwarded + rig.guard.pacer.skipped == forwarded + n, timeout=5.0)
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
    assert ros.spin_until(lambda: len(rig.guard.pacer) >= 2, timeout=1.0)  # the last ones wait (~2 periods more)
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
    assert rig.guard.report.counts["malformed"] == 4
    text = diagnostics_text(rig.diags)
    for words in ("NaN", "wrong array length", "unknown joint names", "JointState frame_id of"):
        assert words in text, words
    assert len(rig.out) == n + 4  # a hold for each (0.2 s apart): fresh, the held pose at zero velocity
    for m in rig.out[n:]:
        assert m.header.stamp != good.header.stamp and not any(m.velocity)
        np.testing.assert_array_equal(m.position, kin.neutral())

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


def test_under_estop_the_guard_holds_every_period_without_input(ros):
    """While the e-stop lasts the guard holds every control period, commands or not: fresh holds of the last
    forwarded pose, zero velocity, one per period."""
    rig = Rig(ros, np.zeros(13))
    q0 = rig.kin.neutral()
    rig.send(q0)
    out = ros.collect_stamped(JointState, "/joint_commands")
    estop = ros.publisher(Bool, "/lwl2/estop", LATCHED_QOS)
    assert ros.wait_matched(estop)
    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: rig.guard.estop)
    t0 = time.time()
    ros.spin_for(0.5)
    got = [(s, m) for s, _, m in out if s >= t0]
    period = rig.guard.period
    assert 0.5 * 0.5 / period <= len(got) <= 0.5 / period + 2, len(got)
    assert all(not any(m.velocity) and np.array_equal(m.position, q0) for _, m in got)
    assert np.all(np.diff([s for s, _ in got]) >= period - 1e-3)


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
    caps = [m for m in arr.markers if m.ns == "lwl2_capsules"]
    assert len(caps) == 2 * n_caps
    red = [m for m in caps if m.color.r > 0.9 and m.color.g < 0.5]
    assert bool(red) == colliding
    assert arr.markers[0].header.frame_id == kin.spec.base_link
    (text,) = [m for m in arr.markers if m.ns == "lwl2_clearance"]  # the clearance, as RViz shows it
    clearance_mm = float(rig.guard.models.caps.distances(q).min()) * 1e3
    assert text.text.startswith(f"clearance {clearance_mm:.1f} mm") and (text.color.g < 0.5) == colliding


# ---------------------------------------------------------------------------------------------- real time
def _play(ros, pub, msgs: list, rate: float) -> np.ndarray:
    """Publish `msgs` at `rate` Hz on their own schedule (a late one does not delay the ones after it), spinning
    the probe in between; the schedule (monotonic times)."""
    t0 = time.monotonic()
    schedule = t0 + np.arange(len(msgs)) / rate
    for due, msg in zip(schedule, msgs):
        while time.monotonic() < due:
            ros.executor.spin_once(timeout_sec=min(0.0005, max(0.0, due - time.monotonic())))
        pub.publish(msg)
    return schedule


def record_arrivals(node, topic: str) -> list[float]:
    """The times (monotonic) at which `node`'s callback of `topic` starts, in order: when the node got each
    message, late when its thread waited for the CPU."""
    times: list[float] = []
    for sub in node.subscriptions:
        if sub.topic_name == topic:
            callback = sub.callback

            def timed(msg, callback=callback) -> None:
                times.append(time.monotonic())
                callback(msg)

            sub.callback = timed
    return times


def late_by(arrivals: list[float], since: int, schedule: np.ndarray) -> float:
    """How late [s] the node got a stream's messages (its arrivals from index `since` on) against the schedule
    they were published on; inf when some never came (dropped from the reader's queue while it waited)."""
    got = np.array(arrivals[since:])
    return float(np.max(got - schedule)) if len(got) == len(schedule) else float("inf")


def _ramp(rig, q0: np.ndarray, joint: int, speed: float, rate: float, seconds: float, sign: float) -> list:
    """Planned commands moving `joint` from q0 at `speed` [rad/s] for `seconds`, `rate` Hz (velocity field 0)."""
    n = int(round(seconds * rate))
    out = []
    for k in range(1, n + 1):
        q = q0.copy()
        q[joint] += sign * speed * k / rate
        out.append(rig.guard.joints.msg(q, np.zeros(len(q)), stamp=to_stamp(time.time_ns() + k)))
    return out


def test_the_forwarded_stream_keeps_the_velocity_limits_over_every_window(ros):
    """Streams of 1.1–2× the velocity limit at 125 Hz – 1 kHz, and bursts of full steps published at once: over
    every window of 10, 25, 50 and 100 ms of what leaves the guard (receipt times of this process's middleware)
    no joint moves faster than 1.25× the limit (10 ms, 25 ms) or 1.05× (50 ms, 100 ms); by the guard's own send
    times never faster than the limit × (1 + jitter_s / window). Streams within the limit (0.95×) at 125 and 240 Hz
    pass without one refusal when the guard kept time: it got each less than `pace_max_s` less 10 ms after it
    was due, its wake-ups late by less than that too (on a machine so busy that the guard's thread waited
    longer for the CPU, it may only hold rather than go faster than the limits to catch up)."""
    rig = Rig(ros, np.zeros(13), apart=True)
    guard, kin = rig.guard, rig.kin
    out = ros.collect_stamped(JointState, "/joint_commands")
    rig.planned = ros.publisher(JointState, "/lwl2/planned", PLANNED_QOS)  # (the planner's depth: none lost)
    assert ros.wait_matched(rig.planned)
    arrivals = record_arrivals(guard, "/lwl2/planned")
    q0 = kin.neutral()
    rig.states.publish(guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(guard.measured, q0))
    rig.send(q0)
    vmax, joint = guard.vmax, 5  # r_arm_wr_r: ±2.83 rad of range, free of the body all the way
    checker = guard.models.checker
    plays = []
    for factor, rate in ((0.95, 125), (0.95, 240), (1.1, 125), (1.5, 240), (2.0, 1000), (1.2, 500), (1.9, 125),
                         ("burst", 0)):
        start = guard.gate.q.copy()
        sign = 1.0 if start[joint] < 0 else -1.0  # towards the far side of the range
        before = (guard.rejected, len(out))
        guard.wake_late_max, since = 0.0, len(arrivals)
        if factor == "burst":  # 20 full steps at once
            step = kin.velocity_limit[joint] * guard.period
            msgs = []
            for k in range(1, 21):
                q = start.copy()
                q[joint] += sign * step * k
                msgs.append(guard.joints.msg(q, np.zeros(13), stamp=to_stamp(time.time_ns() + k)))
            for msg in msgs:
                rig.planned.publish(msg)
        else:
            room = (kin.upper[joint] if sign > 0 else -kin.lower[joint]) - sign * start[joint] - 0.05
            msgs = _ramp(rig, start, joint, factor * vmax[joint], rate, min(0.25, room / (factor * vmax[joint])),
                         sign)
            schedule = _play(ros, rig.planned, msgs, rate)
        assert all(checker.is_feasible(np.array(m.position)) for m in msgs)
        ros.spin_for(0.3)
        late = (late_by(arrivals, since, schedule) + guard.wake_late_max) if factor != "burst" else 0.0
        plays.append((factor, rate, len(msgs), guard.rejected - before[0], len(out) - before[1], round(late, 4)))
    for factor, _, n_in, refused, n_out, late in plays:
        if factor == 0.95 and late < guard.params["pace_max_s"] - 0.01:  # within the limit, in time: all pass
            assert refused == 0 and 0 < n_out <= n_in, plays  # (some left out when a late turn let a newer pass)
    sent = np.array([s for s, _, _ in out])
    came = np.array([r for _, r, _ in out])
    q = np.array([m.position for _, _, m in out])
    for m in out:  # everything that left is safe: the planned poses or holds of them
        assert checker.is_feasible(np.array(m[2].position))
    by_receipt = window_ratios(came, q, vmax)
    by_send = window_ratios(sent, q, vmax)
    print("speed / limit over windows [ms]: by receipt",
          {round(w * 1e3): round(r, 3) for w, r in by_receipt.items()},
          "by send", {round(w * 1e3): round(r, 3) for w, r in by_send.items()}, "plays", plays)
    for w, ratio in by_receipt.items():
        assert ratio <= (1.25 if w < 0.05 else 1.05), (w, ratio)
    for w, ratio in by_send.items():  # the guard's guarantee on its own clock (+ the source stamp's rounding)
        assert ratio <= 1 + (guard.gate.allowance + 2e-4) / w + 1e-6, (w, ratio)


def test_a_flood_of_refused_commands_gets_at_most_one_fresh_hold_per_period(ros):
    """2 kHz of malformed commands, of steps too big and of colliding ones: /joint_commands carries at most one
    hold per control period (and so does the notice topic), each a fresh JointState of the held pose with zero
    velocity. (A colliding command costs the guard its full report: it refuses fewer of them in the time.)"""
    rig = Rig(ros, np.zeros(13), apart=True)
    guard, kin = rig.guard, rig.kin
    out = ros.collect_stamped(JointState, "/joint_commands")
    q0 = kin.neutral()
    rig.states.publish(guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(guard.measured, q0))
    good = rig.send(q0)
    n0, notices0 = len(out), len(rig.holds)
    malformed = guard.joints.msg(q0, stamp=to_stamp(300 * 10**9))
    malformed.position[3] = float("nan")
    crossed = np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper)
    assert not guard.models.checker.is_feasible(crossed)
    colliding = guard.joints.msg(crossed, np.zeros(13), stamp=to_stamp(301 * 10**9))
    jump = q0.copy()
    jump[0] += 0.3  # feasible, but six periods' worth in one step
    too_big = guard.joints.msg(jump, np.zeros(13), stamp=to_stamp(302 * 10**9))
    seconds = 0.5
    n_notices = 0
    for flood in (malformed, too_big, colliding):
        t_start = time.time()
        received = guard.received
        _play(ros, rig.planned, [flood] * int(2000 * seconds), 2000.0)
        ros.spin_for(0.1)
        t_end = time.time()
        got = [(s, m) for s, _, m in out[n0:] if t_start <= s <= t_end]
        allowed = (t_end - t_start) / guard.period + 2
        refused = guard.received - received
        print(f"flood: {refused} refused, {len(got)} holds out in {t_end - t_start:.2f} s")
        assert 0 < len(got) <= allowed and (flood is colliding or refused > 2 * len(got))
        for sent, m in got:
            assert not any(m.velocity) and m.header.stamp != good.header.stamp
            assert abs(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - sent) < 0.5  # stamped when sent
            np.testing.assert_array_equal(m.position, q0)
        gaps = np.diff([s for s, _ in got])
        assert np.all(gaps >= guard.period - 1e-3), gaps.min()
        n0 = len(out)
        n_notices += 1
    assert len(rig.holds) - notices0 <= n_notices * ((seconds + 0.2) / guard.period + 2)


class LyingVerdict(StreamFeasibility):
    """A fault injected on purpose: the fast verdict refuses every pose, while the full report is the real one,
    so the two disagree on every safe command."""

    def feasible_clearance(self, q: np.ndarray) -> float | None:
        return None


def test_a_disagreement_between_the_verdicts_refuses_and_reports_an_error(ros):
    rig = Rig(ros, np.zeros(13))
    guard = rig.guard
    q0 = rig.kin.neutral()
    guard.verdict = LyingVerdict(guard.models.checker)
    assert guard.models.checker.check(q0).ok  # the full report finds nothing
    rig.send(q0, wait_out=False)
    ros.spin_for(0.2)
    assert not rig.out and guard.rejected == 1
    assert ros.spin_until(lambda: any(st.level == ERROR and "disagreement" in st.message
                                      and {kv.key: kv.value for kv in st.values}.get("kind") == "disagreement"
                                      for arr in rig.diags for st in arr.status))


def test_order_is_judged_by_arrival_not_by_stamps(ros):
    """A command stamped 0.9 s in the future, then genuine ones: every genuine one goes out; the odd stamp is
    counted (`stamp`), nothing refused."""
    rig = Rig(ros, np.zeros(13))
    guard = rig.guard
    q0 = rig.kin.neutral()
    rig.send(q0)
    base = 500 * 10**9
    step = np.zeros(13)
    step[0] = 0.3 * rig.step[0]
    spoof = guard.joints.msg(q0 + step, np.zeros(13), stamp=to_stamp(base + 900_000_000))
    rig.send(None, msg=spoof)
    genuine = [guard.joints.msg(q0 + (k + 2) * step, np.zeros(13), stamp=to_stamp(base + k * 8_000_000))
               for k in range(10)]
    n = len(rig.out)
    _play(ros, rig.planned, genuine, 125.0)
    assert ros.spin_until(lambda: len(rig.out) >= n + 10)
    got = rig.out[n:]
    assert [m.header.stamp for m in got] == [m.header.stamp for m in genuine]
    assert guard.rejected == 0 and guard.report.counts["stamp"] == 1
    assert ros.spin_until(lambda: last_values(rig.diags, NAME).get("stamp") == "1")


# ---------------------------------------------------------------------------------------------- parameters
WRITABLE = {"markers_period_s", "markers_frame", "diagnostics_period_s"}  # not safety parameters


def other_value(node, name: str):
    """A valid value of parameter `name` different from its current one."""
    spec = node.params.specs[name]
    value = node.params[name]
    kind = spec.type
    if kind == "bool":
        return not value
    if kind in ("double", "int"):
        high = spec.high if spec.high is not None else value + 1
        new = (value + high) / 2 if high > value else (value + (spec.low or 0.0)) / 2
        return int(new) if kind == "int" else float(new)
    if kind == "string":
        if name == "robot":
            return "coman" if value != "coman" else "theo"
        others = [c for c in spec.choices if c != value]
        return others[0] if others else value + "_x"
    if kind == "double_array":
        return node.models.kin.neutral().tolist()
    return [f"j{i}" for i in range(node.models.kin.n)]


def assert_safety_parameters_read_only(ros, node, writable: set[str]) -> list[str]:
    """set_parameters from another node (a real parameter client) on every parameter of `node` but `writable`:
    each refused and unchanged; a writable one goes through (the client works). The refused names."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(ros.probe, node.get_name())
    assert client.wait_for_services(timeout_sec=5.0)
    refused = []
    for name in node.params.specs:
        if name in writable:
            continue
        before = node.params[name]
        future = client.set_parameters([Parameter(name, value=other_value(node, name))])
        assert ros.spin_until(future.done, timeout=5.0), name
        result = future.result().results[0]
        assert not result.successful and "read-only" in result.reason, (name, result.reason)
        assert node.params[name] == before
        refused.append(name)
    name = sorted(writable)[0]
    future = client.set_parameters([Parameter(name, value=other_value(node, name))])
    assert ros.spin_until(future.done, timeout=5.0) and future.result().results[0].successful
    return refused


def test_safety_parameters_are_read_only(ros):
    guard = ros.make(CollisionGuard, robot="theo")
    refused = assert_safety_parameters_read_only(ros, guard, WRITABLE)
    assert {"robot", "control_period_s", "velocity_scale", "jitter_s", "max_step_periods", "pace_max_s",
            "require_joint_states", "start_tolerance_rad", "republish_on_reject", "keep_states"} <= set(refused)


def _crossing_step(guard, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Feasible q0, q1 at most `limit` rad apart per joint whose straight motion passes through a capsule collision
    (the numpy segment reference at t = 1/4, 1/2, 3/4), seeded."""
    kin, caps, checker = guard.models.kin, guard.models.caps, guard.models.checker
    rng = np.random.default_rng(11)
    for q0 in kin.random_poses(20000, rng):
        if not checker.is_feasible(q0):
            continue
        q1 = kin.clip(q0 + rng.uniform(-limit, limit, kin.n))
        if checker.is_feasible(q1) and any(caps.reference_distances(q0 + t * (q1 - q0)).min() < 0.0
                                           for t in (0.25, 0.5, 0.75)):
            return q0, q1
    raise AssertionError("no crossing step found")


def test_a_command_whose_motion_passes_through_a_collision_is_refused(ros):
    """Two feasible commands one (long, 0.1 s) control period apart, within the velocity limits, whose straight
    motion between them crosses a collision: the second is refused (`swept`) and the guard holds the first."""
    rig = Rig(ros, np.zeros(13), control_period_s=0.1, start_tolerance_rad=1.0)
    q0, q1 = _crossing_step(rig.guard, float(rig.step.min()))
    rig.states.publish(rig.guard.joints.msg(q0))
    assert ros.spin_until(lambda: np.allclose(rig.guard.measured, q0))
    rig.send(q0)
    assert len(rig.out) == 1 and np.allclose(rig.out[0].position, q0)
    ros.spin_for(0.15)
    rig.send(q1, wait_out=False)
    assert all(not np.allclose(m.position, q1) for m in rig.out)
    assert rig.guard.report.counts["swept"] >= 1 and "swept: capsules" in diagnostics_text(rig.diags)
    assert all(np.allclose(m.position, q0) for m in rig.out)  # (holds of the first)
