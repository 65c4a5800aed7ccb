"""collision_guard: the last gate, `/lwl2/planned` → `/joint_commands` (sensor_msgs/JointState, same stamp).

Every command is checked again, with the guard's own models (nothing shared with the planner): joint
limits, the capsules (coal), the exact URDF collision geometry with coal and with python-fcl as an
independent second opinion (`FclExactChecker`), finite velocities within the limits, and the velocity
limits in real time (`core.velocity_gate`): any two forwarded commands D seconds apart (on the guard's
steady clock) differ by at most the velocity limits × (D + `jitter_s`), and a step from the last one covers
at most `max_step_periods` periods at the limits. The first command must start within one step
(+ `start_tolerance_rad`) of `/joint_states` (listened to until then; with `keep_states` always). Every
limit test uses the tolerances of `core/safety/limits.py`. When the fast verdict refuses a command and the full
report finds no reason, the command is refused all the same and an ERROR `disagreement` goes on
`/diagnostics` (fail closed).

A safe command that only comes early — it would pass the velocity gate a little later: arrival jitter, or a
burst of commands held up on the way by a stalled process — waits for its turn (at most `pace_max_s`), and
the commands after it queue behind it, in order; each goes out as soon as the gate passes it (when a turn
comes late and newer ones pass too, the newest goes out and the ones before it are left out: `skipped`), so
what goes out keeps the velocity limits over any window and a delay on the way does not stop the robot. One
that would wait longer is refused.

Any other command that fails, or one that is malformed (NaN or missing joints, wrong array lengths, unknown
joint names), or arrives under e-stop, is not forwarded: the guard says why on `/diagnostics` and holds. A
hold is a fresh JointState (the held pose, zero velocity, stamped now), at most one per control period
however fast refusals come (`republish_on_reject`; one due within a period goes out when the period is up,
unless a command was forwarded meanwhile), and every period while the e-stop lasts; with each hold goes a
notice on `/lwl2/guard_hold` (JointState: the held pose with the refused command's stamp; no positions when
nothing was forwarded yet) so the planner can re-plan from where the robot stands.

Order is judged by arrival: header stamps are carried for latency only, and a command whose stamp is older
than the previous one's (a spoofed or future stamp before it) is forwarded like any other and counted
(`stamp` on `/diagnostics`). Forwarded commands are read and sent as CDR bytes (a raw subscription;
`cdr.py`): what goes out is the planner's message byte for byte. Every safety parameter is read-only.
`/lwl2/capsules` (visualization_msgs/MarkerArray) shows the capsules of the last checked command, red
where a pair is closer than the margin, at most every `markers_period_s`.
"""

from __future__ import annotations

import math
import time

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from lwl2_ros.core.collision.capsules import rotation_onto
from lwl2_ros.core.safety.limits import STEP_TOLERANCE
from lwl2_ros.core.safety.refusal import DISAGREEMENT, Reason, Refusal, refusal_kind
from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility
from lwl2_ros.core.safety.swept import SweptChecker
from lwl2_ros.core.safety.velocity_gate import GO, WAIT, Pacer, VelocityGate

from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeInputError
from .estop import EstopLatch
from .messages import JointMap, frame_stamp, steady_clock
from .one_shot_timer import OneShotTimer
from .params import Param, Params, diagnostics_period_param, period_param, robot_param, velocity_scale_param
from .robot_models import RobotModels
from .spin import spin_nodes
from .topics import CAPSULES, COMMANDS, GUARD_HOLD, PLANNED, PLANNED_QOS, STATES, STREAM_QOS

MARKER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
_RED = ColorRGBA(r=1.0, g=0.1, b=0.1, a=0.8)
_FREE = ColorRGBA(r=0.2, g=0.6, b=1.0, a=0.35)
_TEXT = ColorRGBA(r=1.0, g=1.0, b=1.0, a=0.9)
VELOCITY_FIELD_TOLERANCE = 1e-6
"""Relative slack of the velocity-field test (|v| <= vmax (1 + this) + STEP_TOLERANCE): the planner's velocities
are its steps divided by their time, rounded."""


PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    period_param(),
    velocity_scale_param(),
    Param("jitter_s", 0.001, "the velocity gate's one timing slack: any two forwarded commands D s apart "
          "differ by at most the velocity limits × (D + jitter_s); a command that comes earlier waits for "
          "its turn [s]", low=0.0, high=0.01, read_only=True),
    Param("max_step_periods", 1.0, "a step from the last forwarded command covers at most this many "
          "periods at the velocity limits (also after a pause)", low=1.0, high=100.0, read_only=True),
    Param("pace_max_s", 0.05, "a safe command that only comes early (arrival jitter, a burst held up on the "
          "way) waits for its turn, in order with the ones after it, at most this long [s] (0 = refuse it "
          "and hold)", low=0.0, high=1.0, read_only=True),
    Param("require_joint_states", True, "forward nothing before /joint_states arrived (the first "
          "command is checked against them)", read_only=True),
    Param("start_tolerance_rad", 0.05, "the first command may differ from /joint_states by one step plus "
          "this", low=0.0, high=1.0, read_only=True),
    Param("republish_on_reject", True, "hold on a refusal: a fresh JointState of the held pose, zero "
          "velocity (at most one per control period)", read_only=True),
    Param("markers_period_s", 0.1, "publish /lwl2/capsules at most this often (0 = never)", low=0.0,
          high=60.0),
    Param("markers_frame", "", "frame_id of the capsule markers ('' = the robot's base link)"),
    Param("keep_states", False, "keep listening to /joint_states after the first forwarded command (they "
          "are only needed to check it; each state message costs a callback)", read_only=True),
    diagnostics_period_param(),
)
"""The collision_guard node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


class CollisionGuard(Node):
    """Checks every planned command independently; forwards it or holds the last safe one."""

    def __init__(self, **kwargs):
        super().__init__("collision_guard", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        self.models = RobotModels.load(p["robot"], second_opinion=True)  # coal + python-fcl
        self.verdict = StreamFeasibility(self.models.checker)  # its verdicts, certified shortcuts on a stream
        self.swept = SweptChecker(self.models.checker)  # the motion from the last forwarded command, certified
        self._clearance: float | None = None  # a lower bound of the last forwarded command's capsule clearance
        kin = self.models.kin
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.vmax = kin.velocity_limit * p["velocity_scale"]  # (n,)
        self._vfield_limit = (self.vmax * (1 + VELOCITY_FIELD_TOLERANCE) + STEP_TOLERANCE).tolist()  # as floats
        self._zeros = np.zeros(kin.n)
        self.gate = VelocityGate(kin.joint_names, self.vmax, self.period, p["max_step_periods"],
                                 allowance_s=p["jitter_s"])
        self.pacer = Pacer(self.gate, p["pace_max_s"])  # waiting items: (raw, q, stamp)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.measured: np.ndarray | None = None
        self.estop = False
        self.checked: np.ndarray | None = None  # (n,) the last parsed command (for the markers)
        self._markers_dirty = False
        self.received = self.forwarded = self.rejected = self.holds = 0
        self.paced = 0  # commands that waited for their turn
        self._waited: list[float] = []  # how long they waited [s], since the last status
        self._last_out = -math.inf  # steady time of the last message out, forwarded command or hold
        self._hold_due = False  # a hold waits for the control period to pass since the last one
        self._hold_always = False  # ... and goes out whatever `republish_on_reject` says (e-stop)
        self._hold_stamp: Time | None = None  # the refused command's stamp, for the notice
        self._last_stamp_ns: int | None = None  # the previous command's stamp (odd stamps are counted)
        self.unsafe = 0  # collision / limit / velocity / disagreement refusals since the last status
        self._times: list[float] = []
        self.verdict_path = "python" if self.verdict.spheres is not None else (
            "native" if self.models.checker.native is not None else "python")
        self.states_topic = self.resolve_topic_name(STATES)  # (for messages)
        self.pub = self.create_publisher(JointState, COMMANDS, STREAM_QOS)
        self.hold_pub = self.create_publisher(JointState, GUARD_HOLD, STREAM_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, CAPSULES, MARKER_QOS)
        self.create_subscription(JointState, PLANNED, self._on_planned, PLANNED_QOS, raw=True)
        self._states_sub: Subscription | None = self.create_subscription(JointState, STATES, self._on_state,
                                                                          STREAM_QOS)
        if p["markers_period_s"] > 0:
            self.create_timer(p["markers_period_s"], self._publish_markers, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self._steady = steady_clock()
        self._wake = OneShotTimer(self, self._on_pace, self._steady)  # next: a command's turn, a hold
        self._wake_at = 0.0  # when it is due (steady clock)
        self.wake_late_max = 0.0  # how late it fired at most [s] (a CPU too busy to keep the pace)
        self.latch = EstopLatch(self, self.report, self._on_estop)  # nodes/estop.py: any QoS, services, re-arm
        self.get_logger().info(f"guarding {kin.spec.name}: {len(self.models.caps.pairs)} capsule pairs, "
                               f"{len(self.models.exact.pairs)} exact pairs (coal + python-fcl), verdict path "
                               f"{self.verdict_path}")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            self.measured, _ = self.joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{self.states_topic}: {err}: ignored")

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (nothing that waits goes out; a fresh hold every period) or was re-armed. The
        velocity gate keeps its last output: after the re-arm the stream goes on from the pose the guard held, so
        what it forwards never jumps (the planner re-plans from the guard's held command, its hold notices)."""
        self.estop = latched
        if latched:
            self._flush()
            self._request_hold(time.monotonic(), None, always=True)
        else:
            self._hold_due = self._hold_always = False

    def _on_planned(self, raw: bytes) -> None:
        t0 = time.perf_counter()
        self.received += 1
        try:
            q, v, frame = self.joints.read_cdr(raw)
        except NodeInputError as err:
            self._reject("malformed", str(err))
            return
        stamp, ns = frame_stamp(frame)
        self._count_stamp(ns)
        self.checked, self._markers_dirty = q, True
        if self.estop:
            self._reject("estop", "e-stop is active", level=OK, stamp=stamp)
            return
        checked = self._check(q, v, stamp)
        if checked is None:
            return
        reasons, clearance = checked
        if reasons:
            self._refuse(reasons, stamp)
            return
        now = time.monotonic()  # the gate judges the time it goes out (the checks above took some)
        verdict, why = self.pacer.offer(q, (raw, q, stamp, clearance), now)
        if verdict == GO:
            self._forward(raw, q, now, stamp, clearance)
            self._times.append(time.perf_counter() - t0)
        elif verdict == WAIT:  # safe, only early: it waits for its turn (behind the ones that wait already)
            self.paced += 1
            if len(self.pacer) == 1:
                self._wake_up()
        else:
            self._refuse(why, stamp)

    def _count_stamp(self, ns: int) -> None:
        """Order is judged by arrival: a stamp older than the previous command's is only counted."""
        last, self._last_stamp_ns = self._last_stamp_ns, ns
        if last is not None and ns < last:
            self.report.problem("stamp", f"stamp {ns / 1e9:.6f} s is older than the previous command's "
                                f"{last / 1e9:.6f} s: judged by arrival like any other (stamps only carry latency)")

    def _forward(self, raw: bytes, q: np.ndarray, now: float, stamp: Time, clearance: float) -> bool:
        """Send it (judged by the gate at `now`, before it goes out) and take it into the gate at the time it has
        gone out: so the gate's bound holds between the times the commands really went out, however long the
        process was held up in between (each judged no later than it goes out, each taken in no earlier). Its
        motion from the command before it (or from the robot's measured pose, for a first one) must be certified
        collision free (`SweptChecker`), else it is refused and the guard holds. False when refused."""
        start, d0 = (self.gate.q, self._clearance) if self.gate.q is not None else (
            (self.models.kin.clip(self.measured), None) if self.measured is not None else (None, None))
        if start is not None:
            if not self.swept.is_free(start, q, d0, clearance):
                why = self.swept.why(start, q, d0, clearance)  # (None: the full check finds the motion free)
                self._refuse([DISAGREEMENT if why is None else why], stamp)
                return False
        self.pub.publish(raw)  # the planner's message as it is: same names, stamp, position, velocity
        self._last_out = time.monotonic()
        self.gate.accept(q, max(now, self._last_out))
        self._hold_due = False  # a newer command supersedes a hold still due
        self._clearance = clearance
        self.forwarded += 1
        if self._states_sub is not None and not self.params["keep_states"]:
            self.destroy_subscription(self._states_sub)  # from now on every command is checked against the last
            self._states_sub = None
        return True

    def _refuse(self, reasons: list[Reason], stamp: Time | None) -> None:
        self.unsafe += 1
        kind = refusal_kind(reasons)
        self._reject(kind, "; ".join(reasons[:3]) + (" ..." if len(reasons) > 3 else ""), stamp=stamp,
                     level=ERROR if kind is Refusal.DISAGREEMENT else WARN)

    def _on_pace(self) -> None:
        """When a waiting command's turn or a hold is due: forward the waiting commands in order as the velocity
        gate passes them (their poses were checked when they came), refuse the first one that would wait longer
        than `pace_max_s`; send a hold that is due; wake up again for the next."""
        self.wake_late_max = max(self.wake_late_max, time.monotonic() - self._wake_at)
        now = time.monotonic()
        while len(self.pacer):
            now = time.monotonic()
            verdict, item, reasons, waited = self.pacer.next(now)
            if verdict == WAIT:
                break
            raw, q, stamp, clearance = item
            if verdict == GO:
                if not self._forward(raw, q, now, stamp, clearance):
                    break  # refused: the guard holds, nothing that waited goes out
                self._waited.append(waited)
                continue
            self._refuse([Reason(Refusal.VELOCITY, f"waited {waited * 1e3:.0f} ms for its turn"), *reasons], stamp)
            break
        if self._hold_due and now - self._last_out >= self.period:
            self._send_hold(now)
        self._wake_up()

    def _wake_up(self) -> None:
        """(Re)arm the one-shot wake-up at the next thing due, if any."""
        now = time.monotonic()
        due = [t for t in (self.pacer.due(now), self._last_out + self.period if self._hold_due else None)
               if t is not None]
        if due:
            self._wake_at = max(min(due), now)
            self._wake.arm(self._wake_at - now)
        else:
            self._wake.cancel()

    def _flush(self) -> None:
        """Nothing that waits goes out."""
        self.pacer.clear()

    def _check(self, q: np.ndarray, v: np.ndarray | None, stamp: Time) -> tuple[list[Reason], float] | None:
        """(Why q is not safe to forward: its pose, the start, its velocity field — the velocity gate and the
        motion from the last command are asked when it goes out —, empty when it is; a lower bound of its capsule
        clearance [m], NaN when refused); None when already refused (no reference pose yet)."""
        reasons: list[Reason] = []
        clearance = self.verdict.feasible_clearance(q)
        if clearance is None:
            reasons, clearance = list(self.models.checker.check(q).reasons) or [DISAGREEMENT], math.nan
        if self.gate.q is None:  # the first command: against the robot's own pose
            if self.measured is None:
                if self.params["require_joint_states"]:
                    self._reject("no_state", f"no {self.states_topic} yet: cannot check the first command", stamp=stamp)
                    return None
            else:
                tol = self.vmax * self.period + self.params["start_tolerance_rad"] + STEP_TOLERANCE
                far = np.flatnonzero(~(np.abs(q - self.measured) <= tol))
                reasons += [Reason(Refusal.START_JUMP, f"start jump: {self.joints.names[i]} is "
                                   f"{abs(q[i] - self.measured[i]):.3f} rad from {self.states_topic} "
                                   f"(max {tol[i]:.3f})")
                            for i in far]
        if v is not None:  # (floats: cheaper than a few numpy calls per command; NaN is refused)
            reasons += [Reason(Refusal.VELOCITY, f"velocity limit: {self.joints.names[i]} velocity {x:.3f} rad/s "
                               f"(max {self.vmax[i]:.3f})")
                        for i, (x, lim) in enumerate(zip(v.tolist(), self._vfield_limit)) if not abs(x) <= lim]
        return reasons, clearance

    def _reject(self, kind: str, message: str, level: bytes = WARN, stamp: Time | None = None) -> None:
        self.rejected += 1
        self._flush()  # the robot holds the last forwarded command: nothing newer goes out after the notice
        held = self.params["republish_on_reject"] and self.gate.q is not None
        self.report.problem(kind, f"{message}: " + ("holding the last safe command" if held else "not forwarded"),
                            level=level)
        self._request_hold(time.monotonic(), stamp)

    # ------------------------------------------------------------------ holds
    def _request_hold(self, now: float, stamp: Time | None, always: bool = False) -> None:
        """A hold now, or when one control period has passed since the last message out (a forwarded command or a
        hold; one forwarded meanwhile supersedes it), so refusals never add to the control rate (`always`: whatever
        `republish_on_reject` says)."""
        self._hold_stamp = stamp
        self._hold_always = self._hold_always or always
        if now - self._last_out >= self.period:
            self._send_hold(now)
        elif not self._hold_due:
            self._hold_due = True
            self._wake_up()

    def _send_hold(self, now: float) -> None:
        """The hold: a fresh JointState of the held pose (zero velocity, stamped now) on /joint_commands, part of
        the stream the velocity gate judges; and the notice for the planner."""
        self._hold_due, self._last_out = False, now
        always, self._hold_always = self._hold_always, False
        q = self.gate.q
        if q is not None and (always or self.params["republish_on_reject"]):
            hold = self.joints.cdr(q, self._zeros, stamp=self.get_clock().now().to_msg())
            self.pub.publish(hold)
            self._last_out = time.monotonic()  # (once it went out: the next one a full period after it)
            self.gate.accept(q, self._last_out)
            self.holds += 1
        # the hold notice: where the robot was told to stay (nothing when nothing was forwarded yet)
        stamp = self._hold_stamp
        notice = (self.joints.cdr(q, stamp=stamp) if q is not None else
                  JointState(header=Header(stamp=stamp) if stamp is not None else Header()))
        self.hold_pub.publish(notice)
        if self.estop:  # under e-stop the guard holds every control period, commands or not
            self._hold_due = self._hold_always = True
            self._wake_up()

    # ------------------------------------------------------------------ markers and status
    def markers(self, q: np.ndarray) -> MarkerArray:
        """Capsules at pose q: a cylinder and two end spheres each, red where a pair is below the margin; and the
        smallest capsule clearance as a text above the robot (red below the margin)."""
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
            rot = rotation_onto(axis / length) if length > 1e-12 else np.eye(3)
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
        text = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns="lwl2_clearance", id=0,
                      color=_RED if red else _TEXT, lifetime=Duration(sec=1),
                      text=f"clearance {float(d.min()) * 1e3:.1f} mm (margin {caps.margin * 1e3:.0f} mm)")
        text.header.frame_id, text.header.stamp = frame, stamp
        text.pose.position.z = float(seg[:, :, 2].max()) + 0.15  # above the robot's highest capsule
        text.pose.orientation.w = 1.0
        text.scale.z = 0.05  # text height [m]
        out.markers.append(text)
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
                        "unsafe_refused": unsafe, "estop": self.estop, "paced": self.paced, "holds": self.holds,
                        "skipped": self.pacer.skipped, "wake_late_max_ms": self.wake_late_max * 1e3,
                        "stamp": self.report.counts["stamp"], "verdict_path": self.verdict_path}
        waited, self._waited = self._waited, []
        if waited:
            values["paced_wait_max_ms"] = float(max(waited) * 1e3)
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items() if k != "stamp"})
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
