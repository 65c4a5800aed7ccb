"""collision_guard: the last gate, `/lwl2/planned` → `/joint_commands` (sensor_msgs/JointState, same stamp).

Every command is checked again, with the guard's own models (nothing shared with the planner): joint
limits, the capsules (coal), the exact URDF collision geometry with coal and with python-fcl as an
independent second opinion (`FclExactChecker`), the velocity limits against the last forwarded command
over the elapsed time (`StepGate`: at least one period, at most `max_step_periods`; and summed over the
last control period, with `jitter_s` of arrival jitter allowed), and finite velocities
within the limits. The first command must start within one step (+ `start_tolerance_rad`) of `/joint_states`
(listened to until then; with `keep_states` always).

A command that is safe but comes too soon after the ones before it — the commands since the one in force a
control period ago together move too fast: a burst of commands held up on the way, e.g. by a stalled
process — waits for its turn (at most `pace_max_s`), and the commands after it queue behind it, in order:
each goes out as soon as the velocity gate passes it without its jitter allowance, so what goes out keeps
the velocity limits in real time, and a delay on the way no longer stops the robot. One that has waited
longer is refused.
Any other command that fails, or one that is malformed (NaN or missing joints, wrong array lengths, unknown
joint names), has a stamp older than the last forwarded one, or arrives under e-stop, is not forwarded:
the guard republishes the last safe command (`republish_on_reject`), says why on `/diagnostics`, and
sends a hold notice on `/lwl2/guard_hold` (JointState: the held command with the refused command's stamp;
no positions when it has forwarded nothing yet) so the planner can re-plan from where the robot stands.
Commands are read and forwarded as CDR bytes (a raw subscription; `cdr.py`): what goes out is the
planner's message byte for byte.
`/lwl2/capsules` (visualization_msgs/MarkerArray) shows the capsules of the last checked command, red
where a pair is closer than the margin, at most every `markers_period_s`.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from lwl2_ros.core.capsules import _z_to
from lwl2_ros.core.stream_feasibility import StreamFeasibility

from .common import (
    CAPSULES,
    COMMANDS,
    ERROR,
    GUARD_HOLD,
    OK,
    PLANNED,
    PLANNED_QOS,
    STATES,
    STREAM_QOS,
    WARN,
    JointMap,
    NodeInputError,
    Param,
    Params,
    Reporter,
    RobotModels,
    StepGate,
    frame_stamp,
    period_param,
    robot_param,
    spin_nodes,
    steady_clock,
    velocity_scale_param,
)
from .estop import EstopLatch

MARKER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
_RED = ColorRGBA(r=1.0, g=0.1, b=0.1, a=0.8)
_FREE = ColorRGBA(r=0.2, g=0.6, b=1.0, a=0.35)


def reason_kind(reasons: list[str]) -> str:
    """The kind of a refusal, for counting: collision, joint_limit or velocity."""
    text = " ".join(reasons)
    if "capsules" in text or "exact" in text:
        return "collision"
    if "joint limit" in text:
        return "joint_limit"
    return "velocity"


class CollisionGuard(Node):
    """Checks every planned command independently; forwards it or holds the last safe one."""

    def __init__(self, **kwargs):
        super().__init__("collision_guard", **kwargs)
        self.params = Params(self, [
            robot_param(),
            period_param(),
            velocity_scale_param(),
            Param("jitter_s", 0.004, "arrival jitter allowed when the commands of the last control period are added "
                  "up (a stream faster than the velocity limits is refused however the commands are spaced) [s]",
                  low=0.0, high=0.1, read_only=True),
            Param("max_step_periods", 1.0, "after a pause a step may cover at most this many periods at the "
                  "velocity limit", low=1.0, high=100.0, read_only=True),
            Param("pace_max_s", 0.05, "a safe command that only comes too soon after the last ones (a burst held "
                  "up on the way) waits for its turn, in order with the ones after it, at most this long [s] "
                  "(0 = refuse it and hold)", low=0.0, high=1.0, read_only=True),
            Param("require_joint_states", True, "forward nothing before /joint_states arrived (the first "
                  "command is checked against them)"),
            Param("start_tolerance_rad", 0.05, "the first command may differ from /joint_states by one step plus "
                  "this", low=0.0, high=1.0),
            Param("republish_on_reject", True, "republish the last safe command in place of a refused one"),
            Param("markers_period_s", 0.1, "publish /lwl2/capsules at most this often (0 = never)", low=0.0,
                  high=60.0),
            Param("markers_frame", "", "frame_id of the capsule markers ('' = the robot's base link)"),
            Param("stamp_reset_s", 1.0, "a stamp this much older than the last forwarded starts a new stream "
                  "(0 = never)", low=0.0, high=3600.0),
            Param("keep_states", False, "keep listening to /joint_states after the first forwarded command (they "
                  "are only needed to check it; each state message costs a callback)", read_only=True),
            Param("diagnostics_period_s", 1.0, "period of the status on /diagnostics [s]", low=0.1, high=60.0),
        ])
        p = self.params
        self.models = RobotModels.load(p["robot"], second_opinion=True)  # coal + python-fcl
        self.verdict = StreamFeasibility(self.models.checker)  # its verdicts, certified shortcuts on a stream
        kin = self.models.kin
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.vmax = kin.velocity_limit * p["velocity_scale"]  # (n,)
        self._vfield_limit = (self.vmax * (1 + 1e-6) + 1e-9).tolist()  # the velocity field's bound, as floats
        self.gate = StepGate(kin.joint_names, self.vmax, self.period, p["max_step_periods"], jitter_s=p["jitter_s"])
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.measured: np.ndarray | None = None
        self.estop = False
        self.last_msg: bytes | None = None  # the last forwarded command, serialized
        self.last_ns: int | None = None
        self.checked: np.ndarray | None = None  # (n,) the last parsed command (for the markers)
        self._markers_dirty = False
        self.received = self.forwarded = self.rejected = 0
        self.paced = 0  # commands that waited for their turn
        self._waited: list[float] = []  # how long they waited [s], since the last status
        self._queue: deque[tuple[bytes, np.ndarray, int, Time, float]] = deque()  # (raw, q, stamp ns, stamp,
        # arrival time) of the commands waiting for their turn, oldest first
        self.unsafe = 0  # collision / limit / velocity refusals since the last status
        self._times: list[float] = []
        self.pub = self.create_publisher(JointState, COMMANDS, STREAM_QOS)
        self.hold_pub = self.create_publisher(JointState, GUARD_HOLD, STREAM_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, CAPSULES, MARKER_QOS)
        self.create_subscription(JointState, PLANNED, self._on_planned, PLANNED_QOS, raw=True)
        self._states_sub = self.create_subscription(JointState, STATES, self._on_state, STREAM_QOS)
        if p["markers_period_s"] > 0:
            self.create_timer(p["markers_period_s"], self._publish_markers, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self._pace_timer = self.create_timer(0.001, self._on_pace, clock=steady_clock())  # runs while one waits
        self._pace_timer.cancel()
        self.latch = EstopLatch(self, self.report, self._on_estop)  # nodes/estop.py: any QoS, services, re-arm
        self.get_logger().info(f"guarding {kin.spec.name}: {len(self.models.caps.pairs)} capsule pairs, "
                               f"{len(self.models.exact.pairs)} exact pairs (coal + python-fcl)")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            self.measured, _ = self.joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{STATES}: {err}: ignored")

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (nothing that waits goes out; hold; listen to /joint_states) or was re-armed:
        the robot may stand elsewhere than the last forwarded command (commands the driver dropped under the
        e-stop, a robot moved by hand), so the next command is checked against /joint_states, as a first one."""
        self.estop = latched
        if latched:
            self._flush()
            if self.last_msg is not None:
                self.pub.publish(self.last_msg)
            self.measured = None  # only states that come during the e-stop
            if self._states_sub is None:
                self._states_sub = self.create_subscription(JointState, STATES, self._on_state, STREAM_QOS)
        else:
            self.gate.reset()

    def _on_planned(self, raw: bytes) -> None:
        t0 = time.perf_counter()
        now = time.monotonic()
        self.received += 1
        try:
            q, v, frame = self.joints.read_cdr(raw)
        except NodeInputError as err:
            self._reject("malformed", str(err))
            return
        stamp, ns = frame_stamp(frame)
        self.checked, self._markers_dirty = q, True
        if self.estop:
            self._reject("estop", "e-stop is active", level=OK, stamp=stamp)
            return
        last_ns = self._queue[-1][2] if self._queue else self.last_ns  # the newest one going out
        if last_ns is not None and ns < last_ns:
            reset = self.params["stamp_reset_s"]
            if not (reset > 0 and last_ns - ns > reset * 1e9):
                self._reject("out_of_order", f"stamp {ns / 1e9:.6f} s is older than the last forwarded "
                             f"{last_ns / 1e9:.6f} s", stamp=stamp)
                return
        # (while others wait, this one's steps are judged when its turn comes, not now)
        checked = self._check(q, v, now, stamp, gate=not self._queue)
        if checked is None:
            return
        reasons, steps, bursts = checked
        if self._queue:  # others wait for their turn: this one goes after them (the gate judges it then)
            if reasons:
                self._refuse(reasons, stamp)
            else:
                self._wait(raw, q, ns, stamp, now)
            return
        if reasons or steps or (bursts and not self.params["pace_max_s"] > 0):
            self._refuse(reasons + steps + bursts, stamp)
            return
        if bursts:  # safe, only too soon after the commands before it: it waits for its turn
            self._wait(raw, q, ns, stamp, now)
            return
        self._forward(raw, q, ns, now)
        self._times.append(time.perf_counter() - t0)

    def _wait(self, raw: bytes, q: np.ndarray, ns: int, stamp: Time, now: float) -> None:
        self._queue.append((raw, q, ns, stamp, now))
        self.paced += 1
        if len(self._queue) == 1:
            self._pace_timer.reset()

    def _forward(self, raw: bytes, q: np.ndarray, ns: int, now: float) -> None:
        self.pub.publish(raw)  # the planner's message as it is: same names, stamp, position, velocity
        self.gate.accept(q, now)
        self.last_msg, self.last_ns = raw, ns
        self.forwarded += 1
        if self._states_sub is not None and not self.params["keep_states"]:
            self.destroy_subscription(self._states_sub)  # from now on every command is checked against the last
            self._states_sub = None

    def _refuse(self, reasons: list[str], stamp: Time) -> None:
        self.unsafe += 1
        self._reject(reason_kind(reasons), "; ".join(reasons[:3]) + (" ..." if len(reasons) > 3 else ""), stamp=stamp)

    def _on_pace(self) -> None:
        """Every millisecond while commands wait: forward them in order as the velocity gate passes them without
        its jitter allowance (late commands must not use it to catch up: each then goes out at most as fast as
        the velocity limits allow; their poses were checked when they came); refuse the first one that waited
        longer than `pace_max_s`."""
        now = time.monotonic()
        while self._queue:
            raw, q, ns, stamp, came = self._queue[0]
            why = self.gate.violations(q, now, strict=True)
            if why:
                if now - came > self.params["pace_max_s"]:
                    self._refuse([f"waited {(now - came) * 1e3:.0f} ms for its turn", *why], stamp)
                return
            self._queue.popleft()
            self._forward(raw, q, ns, now)
            self._waited.append(now - came)
        self._pace_timer.cancel()

    def _flush(self) -> None:
        """Nothing that waits goes out."""
        self._queue.clear()
        self._pace_timer.cancel()

    def _check(self, q: np.ndarray, v: np.ndarray | None, now: float, stamp: Time,
               gate: bool = True) -> tuple[list[str], list[str], list[str]] | None:
        """Why q is not safe to forward now: (its pose, start or velocity field; its step from the last forwarded
        command; the commands of the last period together), all empty when it is; None when already refused (no
        reference pose yet). `gate=False`: the velocity gate's two are left empty (not asked)."""
        checker = self.models.checker
        reasons = [] if self.verdict.feasible_clearance(q) is not None else checker.check(q).reasons
        if self.gate.q is None:  # the first command: against the robot's own pose
            if self.measured is None:
                if self.params["require_joint_states"]:
                    self._reject("no_state", f"no {STATES} yet: cannot check the first command", stamp=stamp)
                    return None
            else:
                tol = self.vmax * self.period + self.params["start_tolerance_rad"]
                far = np.flatnonzero(np.abs(q - self.measured) > tol)
                reasons += [f"start jump: {self.joints.names[i]} is {abs(q[i] - self.measured[i]):.3f} rad from "
                            f"{STATES} (max {tol[i]:.3f})" for i in far]
        steps, bursts = self.gate.split_violations(q, now) if gate else ([], [])
        if v is not None:  # (floats: cheaper than a few numpy calls per command; NaN is refused)
            reasons += [f"velocity limit: {self.joints.names[i]} velocity {x:.3f} rad/s (max {self.vmax[i]:.3f})"
                        for i, (x, lim) in enumerate(zip(v.tolist(), self._vfield_limit)) if not abs(x) <= lim]
        return reasons, steps, bursts

    def _reject(self, kind: str, message: str, level: bytes = WARN, stamp: Time | None = None) -> None:
        self.rejected += 1
        self._flush()  # the robot holds the last forwarded command: nothing newer goes out after the notice
        held = self.params["republish_on_reject"] and self.last_msg is not None
        self.report.problem(kind, f"{message}: " + ("holding the last safe command" if held else "not forwarded"),
                            level=level)
        if held:
            self.pub.publish(self.last_msg)
        # the hold notice: where the robot was told to stay (nothing when nothing was forwarded yet)
        notice = (self.joints.cdr(self.gate.q, stamp=stamp) if self.gate.q is not None else
                  JointState(header=Header(stamp=stamp) if stamp is not None else Header()))
        self.hold_pub.publish(notice)

    # ------------------------------------------------------------------ markers and status
    def markers(self, q: np.ndarray) -> MarkerArray:
        """Capsules at pose q: a cylinder and two end spheres each, red where a pair is below the margin."""
        caps = self.models.caps
        seg = caps.segments(q)  # (n_caps, 2, 3)
        d = caps.distances(q)  # (n_pairs,)
        red = set(caps.pairs[d < caps.margin].reshape(-1).tolist())
        frame = self.params["markers_frame"] or self.models.kin.spec.base_link
        stamp = self.get_clock().now().to_msg()
        out = MarkerArray()
        for k, (a, b) in enumerate(seg):
            r, axis = float(caps.radii[k]), b - a
            length = float(np.linalg.norm(axis))
            color = _RED if k in red else _FREE
            rot = _z_to(axis / length) if length > 1e-12 else np.eye(3)
            qx, qy, qz, qw = Rotation.from_matrix(rot).as_quat()
            body = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns="lwl2_capsules", id=2 * k, color=color,
                          lifetime=Duration(sec=1))
            body.header.frame_id, body.header.stamp = frame, stamp
            body.pose.position.x, body.pose.position.y, body.pose.position.z = ((a + b) / 2).tolist()
            body.pose.orientation.x, body.pose.orientation.y = float(qx), float(qy)
            body.pose.orientation.z, body.pose.orientation.w = float(qz), float(qw)
            body.scale.x = body.scale.y = 2 * r
            body.scale.z = max(length, 1e-4)
            ends = Marker(type=Marker.SPHERE_LIST, action=Marker.ADD, ns="lwl2_capsules", id=2 * k + 1,
                          color=color, lifetime=Duration(sec=1))
            ends.header.frame_id, ends.header.stamp = frame, stamp
            ends.pose.orientation.w = 1.0
            ends.scale.x = ends.scale.y = ends.scale.z = 2 * r
            ends.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in (a, b)]
            out.markers += [body, ends]
        return out

    def _publish_markers(self) -> None:
        if self.checked is None or not self._markers_dirty or self.marker_pub.get_subscription_count() == 0:
            return
        self._markers_dirty = False
        self.marker_pub.publish(self.markers(self.checked))

    def _diagnose(self) -> None:
        times, self._times = self._times, []
        unsafe, self.unsafe = self.unsafe, 0
        values: dict = {"received": self.received, "forwarded": self.forwarded, "rejected": self.rejected,
                        "unsafe_refused": unsafe, "estop": self.estop, "paced": self.paced}
        waited, self._waited = self._waited, []
        if waited:
            values["paced_wait_max_ms"] = float(max(waited) * 1e3)
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items()})
        if times:
            ms = np.array(times) * 1e3
            values.update({"check_p50_ms": float(np.median(ms)), "check_max_ms": float(ms.max())})
        if self.gate.q is not None:
            values["clearance_mm"] = float(self.models.caps.min_distance(self.gate.q)[0] * 1e3)
        if self.estop:
            level, message = WARN, "e-stop: holding"
        elif unsafe:
            level, message = ERROR, f"refused {unsafe} unsafe command(s) (the planner should never send them)"
        else:
            level, message = OK, "forwarding" if self.forwarded else "waiting for commands"
        self.report.status(level, message, values)


def main(args: list[str] | None = None) -> None:
    spin_nodes([CollisionGuard], "collision_guard", args)


if __name__ == "__main__":
    main()
