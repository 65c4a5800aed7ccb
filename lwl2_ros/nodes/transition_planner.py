"""transition_planner: `/lwl2/target` (JointState) → `/lwl2/planned` (JointState: position, velocity).

It starts from `/joint_states` (until the first target it keeps following them, so the first command is
one step from where the robot is then: a ramp, never a jump); once its commands have gone out for
`states_window_s` it stops listening to them (a callback per state message saved) until the guard says it
has nothing to hold. For each new target it plans the transition
with `StreamingRetargeter.set_target`: the straight line when its capsules stay clear, else a path through
the pose graph (`pose_graph`, default `<model_dir>/pose_graph.npz` when present), else it holds. Commands
come from the velocity/acceleration limiter (`CommandLimiter`), which checks every one of them (joint
limits, velocity over one period, capsules, exact URDF geometry) and holds the last safe command when a
step is not safe. From the first target on, a command goes out immediately on each new target and then
every control period (the timer is restarted); a command sent before a period is up moves only as far as
the velocity limits allow in the time since the last one, so the robot keeps within them however fast
targets come. A periodic command is left out when the next target of a regular stream is due within
`merge_window_s` (120 Hz targets at a 125 Hz control rate: one command per target, not a second one 0.3 ms
before it). Every command carries the header stamp of the latest target.

Refused input (NaN or missing joints, wrong array lengths, unknown joint names, infeasible targets) is logged
and reported on `/diagnostics`; the planner keeps going towards the last accepted target. Targets are taken in
the order they arrive: a header stamp only travels on with the commands (for latency), it never decides
whether a target is planned; a stamp not after the last one, or more than `future_stamp_s` ahead of the
node's clock, is counted (`stamp` on /diagnostics).

Dropout: when no target was accepted for `dropout_s`, the planner holds: it brakes along its motion within the
acceleration limit, then sends zero-velocity commands. After `ease_after_s` more it eases to `safe_pose`
(default the robot's neutral pose, checked at start) at `ease_velocity_scale` of the velocity limits, by the
straight line or the pose graph, every step checked by the limiter. When targets come again it goes on from
where it stands, at the velocity it has (ramped, never a jump). Reported as `dropout` on /diagnostics.

E-stop (`nodes/estop.py`: `/lwl2/estop` of any QoS, `~/estop`, `/lwl2/estop_state`): the next command, sent
at once, repeats the last one with zero velocity, and so do all commands after it, at the robot's pose as soon
as `/joint_states` (listened to during the e-stop) give it; targets are ignored. Only a re-arm (`/lwl2/rearm`,
`~/rearm`) ends it, never the release: the planner then stands where the robot is — the latest
`/joint_states` of the e-stop (the collision guard checks the first command after a re-arm against them too),
else the command the collision guard held during the e-stop (its `/lwl2/guard_hold` notices), else its own
last command — and moves again only with the next target, ramping from there.

With `follow_guard`, when the collision guard holds (its notice on `/lwl2/guard_hold` carries the command it
holds), the planner re-plans from that command, so the stream can go on; a notice without positions (the
guard has forwarded nothing yet, e.g. it had no `/joint_states` for the first command) makes the planner
start again from the next `/joint_states`. Every limit, tolerance, check switch and watchdog time is
read-only (a change means a restart). Targets are read and commands written as CDR bytes (`cdr.py`): no
Python message is built on the 240 Hz path.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.clock import ROSClock
from rclpy.node import Node
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.retarget.streaming import DEFAULT_LOOKAHEAD_STEPS, StreamingRetargeter
from lwl2_ros.core.safety.command_stream import DEFAULT_ACCELERATION, Command
from lwl2_ros.core.safety.limits import LIMIT_TOLERANCE, STEP_TOLERANCE

from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .estop import EstopLatch
from .messages import JointMap, frame_stamp, steady_clock
from .params import Param, Params, diagnostics_period_param, period_param, robot_param, velocity_scale_param
from .robot_models import RobotModels
from .spin import spin_nodes
from .topics import GUARD_HOLD, PIPELINE_QOS, PLANNED, PLANNED_QOS, STATES, STREAM_QOS, TARGET

NOTICES = ("stamp", "dropout")
"""Kinds on /diagnostics that count events, not refused input."""


def _ros_time_is_active(node: Node) -> bool:
    """Does the node's clock run on /clock (use_sim_time)?"""
    clock = node.get_clock()
    assert isinstance(clock, ROSClock)  # rclpy's Node makes its clock a ROSClock
    return clock.ros_time_is_active


def load_graph(value: str, model_dir: str, models: RobotModels) -> PoseGraph | None:
    """Parameter `pose_graph`: "none" = no graph; "" = `<model folder>/pose_graph.npz` when it exists;
    else a file that must load and fit the robot."""
    from .retargeter import model_folder

    if value.lower() == "none":
        return None
    path = Path(value) if value else model_folder(model_dir, models.kin.spec.folder) / "pose_graph.npz"
    if not value and not path.is_file():
        return None
    try:
        graph = PoseGraph.load(path, models.checker)  # checksum, robot and safety model checked
    except Lwl2Error as err:
        raise NodeConfigError(f"transition_planner: pose_graph {str(path)!r}: {err}") from None
    if graph.nodes.ndim != 2 or graph.nodes.shape[1] != models.kin.n:
        raise NodeConfigError(f"transition_planner: pose graph {path} has poses of {graph.nodes.shape[1:]} joints, "
                              f"robot {models.kin.spec.name!r} has {models.kin.n}")
    return graph


PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    replace(period_param(), read_only=True),
    velocity_scale_param("the commands"),
    Param("acceleration", DEFAULT_ACCELERATION, "acceleration limit of every joint [rad/s²]", low=0.1,
          high=10000.0, read_only=True),
    Param("lookahead_steps", DEFAULT_LOOKAHEAD_STEPS, "control steps of the straight line checked ahead of "
          "the robot, checked again before it gets there (0 = the whole line at once)", low=0, high=100000,
          read_only=True),
    Param("model_dir", "", "trained model folder ('' = models/<robot>/lwl2), where the pose graph is looked "
          "for", read_only=True),
    Param("pose_graph", "", "pose graph file ('' = <model_dir>/pose_graph.npz when present, 'none' = "
          "straight lines only)", read_only=True),
    Param("start_tolerance_rad", 0.02, "/joint_states this far outside the joint limits are clipped into "
          "them for the start (further out: refused)", low=0.0, high=0.5, read_only=True),
    Param("future_stamp_s", 0.5, "a target stamp this far ahead of the node's clock is counted as odd "
          "(`stamp` on /diagnostics; targets are planned by arrival whatever their stamps) [s] (0 = never)",
          low=0.0, high=3600.0, read_only=True),
    Param("follow_guard", True, "re-plan from the collision guard's command when it holds one (listens "
          "to /lwl2/guard_hold)", read_only=True),
    Param("resync_window_s", 0.05, "after re-planning from a held command, repeats of it within this time "
          "are taken for refusals of commands still in flight [s]", low=0.0, high=10.0, read_only=True),
    Param("states_window_s", 1.0, "listen to /joint_states until the commands have gone out this long "
          "without the guard refusing them for want of a pose (again after such a refusal); 0 = always "
          "(each state message costs a callback; the tracking error on /diagnostics needs them)", low=0.0,
          high=3600.0, read_only=True),
    Param("merge_window_s", 0.0015, "leave a periodic command out when the next target is due within this "
          "long (its command follows at once): targets at 105–125 Hz then give one command each, not two "
          "0.3 ms apart at 120 Hz; 0 = never [s]", low=0.0, high=0.01, read_only=True),
    Param("dropout_s", 0.1, "no target for this long: hold (brake within the acceleration limit, then "
          "zero-velocity commands) [s]", low=0.01, high=60.0, read_only=True),
    Param("ease_after_s", 2.0, "held for a dropout this long: ease to safe_pose [s]", low=0.0, high=3600.0,
          read_only=True),
    Param("ease_velocity_scale", 0.2, "fraction of the velocity limits for easing to safe_pose", low=0.01,
          high=1.0, read_only=True),
    Param("safe_pose", [], "pose eased to after a dropout ([] = the robot's neutral pose); must be safe",
          kind="double_array", read_only=True),
    diagnostics_period_param(),
)
"""The transition_planner node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


class TransitionPlanner(Node):
    """Targets in, limited and checked commands out at the control rate."""

    def __init__(self, **kwargs):
        super().__init__("transition_planner", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        self.models = RobotModels.load(p["robot"])
        kin = self.models.kin
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.graph = load_graph(p["pose_graph"], p["model_dir"], self.models)
        reason = self.models.pose_check("safe_pose")(p["safe_pose"])
        self.safe_pose = np.asarray(p["safe_pose"], dtype=float) if p["safe_pose"] else kin.neutral()  # (n,)
        safe_clearance = self.models.checker.feasible_clearance(self.safe_pose)
        if reason or safe_clearance is None:
            raise NodeConfigError(f"transition_planner: {reason or 'the neutral pose (safe_pose []) is not safe'}")
        self._safe_clearance = safe_clearance
        self.step_limit = kin.velocity_limit * p["velocity_scale"] * self.period  # (n,)
        # the last-line check of each command, as floats: (lower, upper, step limit) per joint
        self._sanity = list(zip((kin.lower - LIMIT_TOLERANCE).tolist(), (kin.upper + LIMIT_TOLERANCE).tolist(),
                                self.step_limit.tolist()))
        self.stream: StreamingRetargeter | None = None
        self.ease: StreamingRetargeter | None = None  # the stream at ease_velocity_scale, to the safe pose
        self.dropout = ""  # "", "hold" (braking, then standing), "ease" (to the safe pose), "safe" (there), "stuck"
        self.dropouts = 0
        self.measured: np.ndarray | None = None  # (n,) latest /joint_states
        self.last_sent: np.ndarray | None = None  # (n,) the last command published
        self.estop = False
        self._estop_hold: np.ndarray | None = None  # (n,) the command the guard held during the e-stop
        self._estop_state: np.ndarray | None = None  # (n,) the latest /joint_states during the e-stop
        self._stale_hold: np.ndarray | None = None  # (n,) the guard's hold of the last e-stop: its notices of
        # it after the re-arm are refusals from the e-stop still on their way (until it holds elsewhere)
        self._restart = False  # the guard has nothing to hold: start again from the next /joint_states
        self.last_target_ns: int | None = None  # the last stamp that was not far ahead of the clock
        self.stamp: Time | None = None  # header stamp of the commands: the last target's
        self.targets = self.commands = self.held = self.resyncs = self.restarts = 0
        self._resync_key: bytes | None = None  # the held command the planner last re-planned from
        self._resync_t = 0.0  # when the planner last re-planned from a held command (command clock)
        self._times: list[float] = []  # planning + tick seconds since the last status
        self._emitted_at: float | None = None  # when the last command went out (monotonic clock)
        self._target_at: float | None = None  # when the last target was accepted (the same clock; None: waiting
        # for the first target, or for a new one after a re-arm)
        self._target_gap: float | None = None  # the time between the last two accepted targets [s]
        self.merged = 0  # periodic commands left out because a target was due
        self._now = time.monotonic  # the clock of the command timing (a test can step it)
        self._wall_clock = not _ros_time_is_active(self)  # the node clock is the system clock (no
        # use_sim_time): the stamp check reads time.time_ns(), ~30 times cheaper than a ROS clock call
        self.states_topic = self.resolve_topic_name(STATES)  # (for messages)
        self.pub = self.create_publisher(JointState, PLANNED, PLANNED_QOS)
        self.create_subscription(JointState, TARGET, self._on_target, PIPELINE_QOS, raw=True)
        self._states_sub: Subscription | None = self.create_subscription(JointState, STATES, self._on_state,
                                                                          STREAM_QOS)
        self._running_since: float | None = None  # first command after the last (re)start (monotonic clock)
        if p["follow_guard"]:
            self.create_subscription(JointState, GUARD_HOLD, self._on_guard_hold, STREAM_QOS)
        self.timer = self.create_timer(self.period, self._tick, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.latch = EstopLatch(self, self.report, self._on_estop)
        self.get_logger().info(f"robot {kin.spec.name}, period {self.period * 1e3:.1f} ms, "
                               + (f"pose graph of {self.graph.n_nodes} nodes" if self.graph else "no pose graph")
                               + "; waiting for /joint_states")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            q, _ = self.joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{self.states_topic}: {err}: ignored")
            return
        self.measured = q
        if self.estop:
            if self.stream is None:
                self._start(q)  # started (a node restarted during an e-stop), held where the robot stands
            self._hold_at_robot(q)
            return
        # before the first command, and when the guard had nothing to hold: start from the robot's pose, so
        # commands the guard refused (e.g. sent before it had /joint_states) never pile up
        if self.stream is None or self.commands == 0 or self._restart:
            if self._restart:
                self._restart = False
                self.restarts += 1
            self._start(q)

    def _start(self, q: np.ndarray) -> None:
        kin, tol = self.models.kin, self.params["start_tolerance_rad"]
        out = np.flatnonzero((q < kin.lower - tol) | (q > kin.upper + tol))
        if out.size:
            self.report.problem("start_pose", "the robot is outside its joint limits ("
                                + ", ".join(f"{kin.joint_names[i]}={q[i]:.3f}" for i in out)
                                + "): not starting", level=ERROR)
            return
        q = kin.clip(q)
        report = self.models.checker.check(q)
        if not report.ok:
            self.report.problem("start_pose", f"the robot's pose is not safe ({'; '.join(report.reasons[:3])}): "
                                "not starting; move it to a collision-free pose", level=ERROR)
            return
        if self.stream is not None:  # not moved yet: start from the robot's latest pose
            if np.any(self._active().q != q):
                self._active().restart_from(q)
                self.last_sent = q.copy()
            return
        self.stream = self._new_stream(q, self.params["velocity_scale"])
        self.ease = self._new_stream(q, self.params["ease_velocity_scale"])
        self.last_sent = q.copy()
        self.get_logger().info("started from /joint_states: " + ", ".join(f"{x:.3f}" for x in q))

    def _new_stream(self, q: np.ndarray, velocity_scale: float) -> StreamingRetargeter:
        p = self.params
        # the planner uses only set_target/tick: no look-up and no encoder
        return StreamingRetargeter(self.models.checker, None, None, graph=self.graph, q0=q,
                                   period_s=self.period, velocity_scale=velocity_scale,
                                   acceleration=p["acceleration"], lookahead_steps=p["lookahead_steps"] or None)

    def _streams(self) -> tuple[StreamingRetargeter, StreamingRetargeter]:
        """(The stream, the easing one): `_start` makes both, and nothing that plans or commands runs before it."""
        assert self.stream is not None and self.ease is not None, "the planner has not started"
        return self.stream, self.ease

    def _active(self) -> StreamingRetargeter:
        """The stream the commands come from: the easing one while it eases to (or stands at) the safe pose."""
        stream, ease = self._streams()
        return ease if self.dropout in ("ease", "safe") else stream

    def _on_target(self, raw: bytes) -> None:
        """One target, as the serialized JointState of the raw subscription."""
        t0 = time.perf_counter()
        if self.stream is None:
            self.report.problem("not_started", f"no usable {self.states_topic} yet: target ignored")
            return
        if self.estop:
            self.report.problem("estop", "e-stop is active: target ignored", level=OK)
            return
        try:
            q, _, frame = self.joints.read_cdr(raw)
        except NodeInputError as err:
            self.report.problem("bad_target", f"{err}: ignored (going on to the last target)")
            return
        stamp, ns = frame_stamp(frame)
        checker = self.models.checker
        clearance = checker.feasible_clearance(q)
        if clearance is None:
            reasons = checker.check(q).reasons
            self.report.problem("infeasible_target", f"{'; '.join(reasons[:3])}: ignored")
            return
        self._note_stamp(ns)
        if self.dropout:
            self._end_dropout()
        # the target's capsule clearance serves the line check too, which runs after the next command went out,
        # at most once per control period
        reason = self.stream.set_target(q, clearance - checker.capsules.margin, defer=True)
        if reason:
            self.report.problem("no_transition", reason)
        self.stamp = stamp  # carried for latency only: the latest target's
        self.targets += 1
        now = self._now()
        self._target_gap = None if self._target_at is None else now - self._target_at
        self._target_at = now
        self._emit(t0)
        self.timer.reset()  # the next periodic command one full period from now

    def _note_stamp(self, ns: int) -> None:
        """Count an odd stamp (never refused: targets are planned in the order they arrive): one not after the
        last, or one far ahead of this node's clock (not taken as the reference for the next ones)."""
        ahead = self.params["future_stamp_s"]
        if ahead > 0:
            now_ns = time.time_ns() if self._wall_clock else self.get_clock().now().nanoseconds
            if now_ns > 0 and ns - now_ns > ahead * 1e9:
                self.report.problem("stamp", f"target stamp {ns / 1e9:.6f} s is {(ns - now_ns) / 1e9:.3f} s ahead "
                                    "of this node's clock: planned by arrival (stamps only carry latency)")
                return
        if self.last_target_ns is not None and ns <= self.last_target_ns:
            self.report.problem("stamp", f"target stamp {ns / 1e9:.6f} s is not after the last "
                                f"{self.last_target_ns / 1e9:.6f} s: planned by arrival (stamps only carry latency)")
        self.last_target_ns = ns

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (hold at once, zero velocity) or was re-armed (stand where the robot is,
        wait for a new target)."""
        self.estop = latched
        if latched:
            self._estop_hold = self._estop_state = self._stale_hold = None
            if self.stream is not None:
                stream, ease = self._streams()
                if self.dropout in ("ease", "safe"):
                    stream.continue_from(ease.q, np.zeros(self.joints.n))
                self.dropout = ""
                stream.hold()
                if self.stamp is not None:
                    self._emit(time.perf_counter())
                    self.timer.reset()
            if self._states_sub is None:  # where the robot stands, for the re-arm
                self._states_sub = self.create_subscription(JointState, STATES, self._on_state, STREAM_QOS)
            return
        self._target_at = self._target_gap = None  # no dropout before a new target
        if self.stream is None:
            return
        q, where = self._rearm_pose()
        self._stale_hold = self._estop_hold
        self.stream.restart_from(q)  # (no target since the e-stop: nothing to plan)
        self.last_sent, self._resync_key, self._running_since = q.copy(), None, None
        self.get_logger().info(f"re-armed: standing at {where}, waiting for the next target")

    def _hold_at_robot(self, q: np.ndarray) -> None:
        """Under e-stop, /joint_states: hold where the robot stands (a safe pose within the start tolerance of the
        limits), so the commands still on their way when the e-stop is re-armed are the robot's pose too."""
        kin = self.models.kin
        clipped = kin.clip(q)
        if not (np.all(np.abs(clipped - q) <= self.params["start_tolerance_rad"])
                and self.models.checker.is_feasible(clipped)):
            self.report.problem("start_pose",
                                f"{self.states_topic} during the e-stop are not a safe pose: not holding there",
                                level=ERROR)
            return
        self._estop_state = clipped
        if self.stream is not None and not np.array_equal(clipped, self.stream.q):
            self.stream.restart_from(clipped)  # (held: no target, nothing to plan)
            self.last_sent = clipped.copy()

    def _rearm_pose(self) -> tuple[np.ndarray, str]:
        """Where the stream goes on from after an e-stop: (pose, what it is). The collision guard's held command
        first (the guard's output continues from it, never jumping), else the /joint_states of the e-stop, else
        the last command."""
        if self._estop_hold is not None:
            return self._estop_hold.copy(), "the command the collision guard held"
        if self._estop_state is not None:
            return self._estop_state.copy(), self.states_topic
        stream, _ = self._streams()
        return stream.q.copy(), "the last command"

    def _on_guard_hold(self, msg: JointState) -> None:
        """The guard refused a command and holds the one in the notice: re-plan from there."""
        if len(msg.position) == 0:  # it has forwarded nothing yet: start again from the robot's pose
            self._restart, self._running_since = True, None
            if self._states_sub is None:
                self._states_sub = self.create_subscription(JointState, STATES, self._on_state, STREAM_QOS)
            return
        try:
            q, _ = self.joints.read(msg)
        except NodeInputError as err:
            self.report.problem("bad_guard_hold", f"{self.resolve_topic_name(GUARD_HOLD)}: {err}: ignored")
            return
        if self.estop:
            self._estop_hold = q
            return
        if self._stale_hold is not None:
            if np.array_equal(q, self._stale_hold):
                return
            self._stale_hold = None
        if self.stream is None or (self.last_sent is not None and np.array_equal(q, self.last_sent)):
            return
        # notices of the hold we already re-planned from are the guard refusing commands still in flight, for a
        # short while; after that, the guard still holds (e.g. a command of ours was lost): re-plan again
        key, now = q.tobytes(), self._now()
        if key == self._resync_key and now - self._resync_t < self.params["resync_window_s"]:
            return
        self.resyncs += 1
        self._resync_key, self._resync_t = key, now
        reason = self._active().restart_from(q)
        self.last_sent = q.copy()
        self.report.problem("guard_hold", "the collision guard held an earlier command: re-planning from it"
                            + (f" ({reason})" if reason else ""))

    # ------------------------------------------------------------------ dropout
    def _check_dropout(self) -> None:
        """No target for `dropout_s`: hold (brake); `ease_after_s` later: ease to the safe pose."""
        if self.estop or self._target_at is None or self.dropout in ("ease", "safe", "stuck"):
            return
        p = self.params
        stream, ease = self._streams()
        silence = self._now() - self._target_at
        if not self.dropout and silence > p["dropout_s"]:
            self.dropout = "hold"
            self.dropouts += 1
            stream.brake()
            self.report.problem("dropout", f"no target for {silence:.3f} s: holding (braking within the "
                                "acceleration limit)")
        elif self.dropout == "hold" and silence > p["dropout_s"] + p["ease_after_s"]:
            ease.continue_from(stream.q, stream.limiter.v)  # (at rest: it braked long ago)
            reason = ease.set_target(self.safe_pose, self._safe_clearance - self.models.checker.capsules.margin)
            if reason:
                self.dropout = "stuck"
                self.report.problem("dropout", f"no target for {silence:.2f} s and no safe way to the safe pose "
                                    f"({reason}): holding", level=ERROR)
                return
            self.dropout = "ease"
            self.report.problem("dropout", f"no target for {silence:.2f} s: easing to the safe pose at "
                                f"{p['ease_velocity_scale']:g} of the velocity limits")

    def _end_dropout(self) -> None:
        """A target again: go on from where the active stream stands, at its velocity."""
        if self.dropout in ("ease", "safe"):
            stream, ease = self._streams()
            stream.continue_from(ease.q, ease.limiter.v)
        self.get_logger().info(f"targets again after a dropout ({self.dropout}): resuming")
        self.dropout = ""

    # ------------------------------------------------------------------ output
    def _tick(self) -> None:
        if self.stream is not None and self.stamp is not None:  # from the first target on
            if self._target_due():
                self.merged += 1  # the target's own command goes out when it comes, one period after the last
                return
            self._check_dropout()
            self._emit(time.perf_counter())

    def _target_due(self) -> bool:
        """Is the next target of a regular stream due within `merge_window_s` (at the last target's time plus
        the last gap between targets, when that gap is at most two periods)? A late target does not wait:
        the periodic command after this one goes out."""
        window, gap, at = self.params["merge_window_s"], self._target_gap, self._target_at
        if window <= 0 or gap is None or at is None or gap > 2 * self.period or self.estop:
            return False
        return 0.0 <= at + gap - self._now() <= window

    def _sane(self, q: np.ndarray, dt: float) -> bool:
        """The last line before a command goes out: n finite values within the limits and
        within the velocity limits' step for dt from the last command sent, with the tolerances of every
        verdict (`core/safety/limits.py`; plain floats: a dozen numpy calls per command would cost more)."""
        if q.shape != (self.joints.n,):
            return False
        assert self.last_sent is not None  # set with the streams (`_start`), before any command
        scale = dt / self.period
        for x, last, (lo, hi, step) in zip(q.tolist(), self.last_sent.tolist(), self._sanity):
            if not (lo <= x <= hi and abs(x - last) <= step * scale + STEP_TOLERANCE):  # (NaN fails every comparison)
                return False
        return True

    def _emit(self, t0: float) -> None:
        stream, last_sent = self._active(), self.last_sent
        assert last_sent is not None  # set with the streams (`_start`)
        now = self._now()
        # a command sent before a full period is up (on a new target) moves only as far as the time allows,
        # so the robot never goes faster than the limits however often targets come
        dt = self.period if self._emitted_at is None else min(self.period, max(1e-6, now - self._emitted_at))
        guard_hold = self._estop_hold if self.estop else None
        at_guard_hold = guard_hold is not None
        if self.estop:  # stand where the guard holds, once known: a guard re-armed before this planner sees no motion
            cmd = Command((stream.q if guard_hold is None else guard_hold).copy(), np.zeros(self.joints.n), True, "")
        else:
            cmd = stream.tick(dt)  # a deferred line check waits until this command is out
        if cmd.held:
            self.held += 1
            if cmd.reason:
                self.report.problem("held", f"unsafe step refused, holding: {cmd.reason}")
        q, v = cmd.q, cmd.v
        if not self._sane(q, math.inf if at_guard_hold else dt):  # never (the guard's hold: a pose it forwarded)
            self.report.problem("unsafe_command", "the limiter produced an unsafe command: holding", level=ERROR)
            q, v = last_sent, np.zeros(self.joints.n)
        self.pub.publish(self.joints.cdr(q, v, stamp=self.stamp))
        self.last_sent, self._emitted_at = q.copy(), now
        self.commands += 1
        if self.dropout == "ease" and np.all(np.abs(q - self.safe_pose) < 1e-9):
            self.dropout = "safe"
            self.get_logger().info("dropout: at the safe pose")
        if not self.estop:
            reason = stream.check_pending()  # the line to a new target, off the critical path
            if reason:
                self.report.problem("no_transition", reason)
        window = self.params["states_window_s"]
        if self._running_since is None:
            self._running_since = now
        elif window > 0 and self._states_sub is not None and now - self._running_since > window and not self.estop:
            self.destroy_subscription(self._states_sub)  # running: /joint_states only after a refusal
            self._states_sub, self.measured = None, None
        self._times.append(time.perf_counter() - t0)

    def _diagnose(self) -> None:
        self._wall_clock = not _ros_time_is_active(self)  # (use_sim_time may change)
        times, self._times = self._times, []
        counts = self.report.counts
        values: dict = {"period_ms": self.period * 1e3, "commands": self.commands, "targets": self.targets,
                        "merged": self.merged,
                        "held": self.held, "guard_holds": self.resyncs,
                        "restarts": self.restarts, "rejected": sum(n for k, n in counts.items() if k not in NOTICES),
                        "odd_stamps": counts.get("stamp", 0), "dropouts": self.dropouts,
                        "dropout": self.dropout or "none", "estop": self.estop,
                        "pose_graph_nodes": self.graph.n_nodes if self.graph else 0}
        values.update({f"rejected_{k}": n for k, n in counts.items() if k not in NOTICES})
        if times:
            ms = np.array(times) * 1e3
            values.update({"step_p50_ms": float(np.median(ms)), "step_max_ms": float(ms.max())})
        if self.stream is None:
            self.report.status(WARN, f"waiting for a safe pose on {self.states_topic}", values)
            return
        stream, last_sent = self._active(), self.last_sent
        assert last_sent is not None  # set with the streams (`_start`)
        values["mode"] = stream.mode
        values["clearance_mm"] = float(self.models.caps.min_distance(last_sent)[0] * 1e3)
        if stream.target is not None:
            values["to_target_rad"] = float(np.max(np.abs(stream.target - last_sent)))
        if self.measured is not None:
            values["tracking_error_rad"] = float(np.max(np.abs(self.measured - last_sent)))
        dropout = {"hold": "dropout: holding", "ease": "dropout: easing to the safe pose",
                   "safe": "dropout: at the safe pose", "stuck": "dropout: holding (no safe way to the safe pose)"}
        if self.estop:
            message = "e-stop: holding until a re-arm"
        elif self.dropout:
            message = dropout[self.dropout]
        elif self.stamp is None:
            message = "waiting for the first target"
        elif self._target_at is None:
            message = "re-armed: waiting for a new target"
        else:
            message = f"planning ({stream.mode})"
        self.report.status(WARN if self.estop or self.dropout else OK, message, values)


def main(args: list[str] | None = None) -> None:
    spin_nodes([TransitionPlanner], "transition_planner", args)


if __name__ == "__main__":
    main()
