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

Refused input (NaN or missing joints, wrong array lengths, unknown joint names, infeasible targets, stamps
not after the last target's) is logged and reported on `/diagnostics`; the planner keeps going towards the
last accepted target. `/lwl2/estop` (std_msgs/Bool, latched) true: the next command, sent at once, repeats
the last one with zero velocity, targets are ignored until it is released, then motion resumes with the
next target. With `follow_guard`, when the collision guard holds (its notice on `/lwl2/guard_hold` carries
the command it holds), the planner re-plans from that command, so the stream can go on; a notice without
positions (the guard has forwarded nothing yet, e.g. it had no `/joint_states` for the first command) makes
the planner start again from the next `/joint_states`. Targets are read and commands written as CDR bytes
(`cdr.py`): no Python message is built on the 240 Hz path.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from lwl2_ros.core.command_stream import DEFAULT_ACCELERATION, Command
from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.pose_graph import PoseGraph
from lwl2_ros.core.streaming import DEFAULT_LOOKAHEAD_STEPS, StreamingRetargeter

from .common import (
    ERROR,
    ESTOP,
    GUARD_HOLD,
    LATCHED_QOS,
    OK,
    PIPELINE_QOS,
    PLANNED,
    PLANNED_QOS,
    STATES,
    STREAM_QOS,
    TARGET,
    WARN,
    JointMap,
    NodeConfigError,
    NodeInputError,
    Param,
    Params,
    Reporter,
    RobotModels,
    frame_stamp,
    period_param,
    robot_param,
    spin_nodes,
    steady_clock,
    velocity_scale_param,
)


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


class TransitionPlanner(Node):
    """Targets in, limited and checked commands out at the control rate."""

    def __init__(self, **kwargs):
        super().__init__("transition_planner", **kwargs)
        self.params = Params(self, [
            robot_param(),
            period_param(),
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
                  "them for the start (further out: refused)", low=0.0, high=0.5),
            Param("stamp_reset_s", 1.0, "a target stamp this much older than the last starts a new stream "
                  "(0 = never)", low=0.0, high=3600.0),
            Param("follow_guard", True, "re-plan from the collision guard's command when it holds one (listens "
                  "to /lwl2/guard_hold)", read_only=True),
            Param("resync_window_s", 0.05, "after re-planning from a held command, repeats of it within this time "
                  "are taken for refusals of commands still in flight [s]", low=0.0, high=10.0),
            Param("states_window_s", 1.0, "listen to /joint_states until the commands have gone out this long "
                  "without the guard refusing them for want of a pose (again after such a refusal); 0 = always "
                  "(each state message costs a callback; the tracking error on /diagnostics needs them)", low=0.0,
                  high=3600.0, read_only=True),
            Param("merge_window_s", 0.0015, "leave a periodic command out when the next target is due within this "
                  "long (its command follows at once): targets at 105–125 Hz then give one command each, not two "
                  "0.3 ms apart at 120 Hz; 0 = never [s]", low=0.0, high=0.01, read_only=True),
            Param("diagnostics_period_s", 1.0, "period of the status on /diagnostics [s]", low=0.1, high=60.0),
        ])
        p = self.params
        self.models = RobotModels.load(p["robot"])
        kin = self.models.kin
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.graph = load_graph(p["pose_graph"], p["model_dir"], self.models)
        self.step_limit = kin.velocity_limit * p["velocity_scale"] * self.period + 1e-12  # (n,)
        # the last-line check of each command, as floats: (lower, upper, step limit) per joint
        self._sanity = list(zip((kin.lower - 1e-9).tolist(), (kin.upper + 1e-9).tolist(), self.step_limit.tolist()))
        self.stream: StreamingRetargeter | None = None
        self.measured: np.ndarray | None = None  # (n,) latest /joint_states
        self.last_sent: np.ndarray | None = None  # (n,) the last command published
        self.estop = False
        self._estop_hold: np.ndarray | None = None  # (n,) the command the guard held during the e-stop
        self._restart = False  # the guard has nothing to hold: start again from the next /joint_states
        self.last_target_ns: int | None = None
        self.stamp = None  # header stamp of the commands: the last target's
        self.targets = self.commands = self.held = self.resyncs = self.restarts = 0
        self._resync_key: bytes | None = None  # the held command the planner last re-planned from
        self._resync_t = 0.0  # when the planner last re-planned from a held command (steady clock)
        self._times: list[float] = []  # planning + tick seconds since the last status
        self._emitted_at: float | None = None  # when the last command went out (monotonic clock)
        self._target_at: float | None = None  # when the last target was accepted (the same clock)
        self._target_gap: float | None = None  # the time between the last two accepted targets [s]
        self.merged = 0  # periodic commands left out because a target was due
        self._now = time.monotonic  # the clock of the command timing (a test can step it)
        self.pub = self.create_publisher(JointState, PLANNED, PLANNED_QOS)
        self.create_subscription(JointState, TARGET, self._on_target, PIPELINE_QOS, raw=True)
        self._states_sub = self.create_subscription(JointState, STATES, self._on_state, STREAM_QOS)
        self._running_since: float | None = None  # first command after the last (re)start (monotonic clock)
        self.create_subscription(Bool, ESTOP, self._on_estop, LATCHED_QOS)
        if p["follow_guard"]:
            self.create_subscription(JointState, GUARD_HOLD, self._on_guard_hold, STREAM_QOS)
        self.timer = self.create_timer(self.period, self._tick, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.get_logger().info(f"robot {kin.spec.name}, period {self.period * 1e3:.1f} ms, "
                               + (f"pose graph of {self.graph.n_nodes} nodes" if self.graph else "no pose graph")
                               + "; waiting for /joint_states")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            q, _ = self.joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{STATES}: {err}: ignored")
            return
        self.measured = q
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
            if np.any(self.stream.q != q):
                self.stream.restart_from(q)
                self.last_sent = q.copy()
            return
        p = self.params
        # the planner uses only set_target/tick: no look-up and no encoder
        self.stream = StreamingRetargeter(self.models.checker, None, None, graph=self.graph, q0=q,  # type: ignore[arg-type]
                                          period_s=self.period, velocity_scale=p["velocity_scale"],
                                          acceleration=p["acceleration"],
                                          lookahead_steps=p["lookahead_steps"] or None)
        self.last_sent = q.copy()
        self.get_logger().info("started from /joint_states: " + ", ".join(f"{x:.3f}" for x in q))

    def _on_target(self, raw: bytes) -> None:
        """One target, as the serialized JointState of the raw subscription."""
        t0 = time.perf_counter()
        if self.stream is None:
            self.report.problem("not_started", f"no usable {STATES} yet: target ignored")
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
        if self.last_target_ns is not None and ns <= self.last_target_ns:
            reset = self.params["stamp_reset_s"]
            if not (reset > 0 and self.last_target_ns - ns > reset * 1e9):
                self.report.problem("out_of_order", f"target stamp {ns / 1e9:.6f} s is not after the last "
                                    f"{self.last_target_ns / 1e9:.6f} s: ignored")
                return
            self.get_logger().info("target stamps jumped back: a new stream")
        checker = self.models.checker
        clearance = checker.feasible_clearance(q)
        if clearance is None:
            reasons = checker.check(q).reasons
            self.report.problem("infeasible_target", f"{'; '.join(reasons[:3])}: ignored")
            return
        # the target's capsule clearance serves the line check too, which runs after the next command went out,
        # at most once per control period
        reason = self.stream.set_target(q, clearance - checker.capsules.margin, defer=True)
        if reason:
            self.report.problem("no_transition", reason)
        self.last_target_ns, self.stamp = ns, stamp
        self.targets += 1
        now = self._now()
        self._target_gap = None if self._target_at is None else now - self._target_at
        self._target_at = now
        self._emit(t0)
        self.timer.reset()  # the next periodic command one full period from now

    def _on_estop(self, msg: Bool) -> None:
        active = bool(msg.data)
        if active == self.estop:
            return
        self.estop = active
        if active:
            self.get_logger().warning("e-stop: holding")
            self._estop_hold = None
            if self.stream is not None:
                self.stream.hold()
                if self.stamp is not None:
                    self._emit(time.perf_counter())
                    self.timer.reset()
        else:
            self.get_logger().info("e-stop released: waiting for the next target")
            if self.stream is not None and self._estop_hold is not None:  # go on from where the guard stands
                self.stream.restart_from(self._estop_hold)  # (no target after the e-stop: nothing to plan)
                self.last_sent = self._estop_hold.copy()
                self._resync_key = None
        self.report.status(WARN if active else OK, "e-stop active" if active else "e-stop released")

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
            self.report.problem("bad_guard_hold", f"{GUARD_HOLD}: {err}: ignored")
            return
        if self.estop:
            self._estop_hold = q
            return
        if self.stream is None or np.array_equal(q, self.last_sent):
            return
        # notices of the hold we already re-planned from are the guard refusing commands still in flight, for a
        # short while; after that, the guard still holds (e.g. a command of ours was lost): re-plan again
        key, now = q.tobytes(), time.monotonic()
        if key == self._resync_key and now - self._resync_t < self.params["resync_window_s"]:
            return
        self.resyncs += 1
        self._resync_key, self._resync_t = key, now
        reason = self.stream.restart_from(q)
        self.last_sent = q.copy()
        self.report.problem("guard_hold", "the collision guard held an earlier command: re-planning from it"
                            + (f" ({reason})" if reason else ""))

    # ------------------------------------------------------------------ output
    def _tick(self) -> None:
        if self.stream is not None and self.stamp is not None:  # from the first target on
            if self._target_due():
                self.merged += 1  # the target's own command goes out when it comes, one period after the last
                return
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
        """The last line before a command goes out: n finite values within the limits (1e-9 tolerance) and
        within the velocity limits' step for dt from the last command sent (plain floats: a dozen numpy calls
        per command would cost more)."""
        if q.shape != (self.joints.n,):
            return False
        scale = dt / self.period
        for x, last, (lo, hi, step) in zip(q.tolist(), self.last_sent.tolist(), self._sanity):
            if not (lo <= x <= hi and abs(x - last) <= step * scale + 1e-12):  # (NaN fails every comparison)
                return False
        return True

    def _emit(self, t0: float) -> None:
        stream = self.stream
        now = self._now()
        # a command sent before a full period is up (on a new target) moves only as far as the time allows,
        # so the robot never goes faster than the limits however often targets come
        dt = self.period if self._emitted_at is None else min(self.period, max(1e-6, now - self._emitted_at))
        if self.estop:
            cmd = Command(stream.q.copy(), np.zeros(self.joints.n), True, "")
        else:
            cmd = stream.tick(dt)  # a deferred line check waits until this command is out
        if cmd.held:
            self.held += 1
            if cmd.reason:
                self.report.problem("held", f"unsafe step refused, holding: {cmd.reason}")
        q, v = cmd.q, cmd.v
        if not self._sane(q, dt):  # never
            self.report.problem("unsafe_command", "the limiter produced an unsafe command: holding", level=ERROR)
            q, v = self.last_sent, np.zeros(self.joints.n)
        self.pub.publish(self.joints.cdr(q, v, stamp=self.stamp))
        self.last_sent, self._emitted_at = q.copy(), now
        self.commands += 1
        if not self.estop:
            reason = stream.check_pending()  # the line to a new target, off the critical path
            if reason:
                self.report.problem("no_transition", reason)
        window = self.params["states_window_s"]
        if self._running_since is None:
            self._running_since = now
        elif window > 0 and self._states_sub is not None and now - self._running_since > window:
            self.destroy_subscription(self._states_sub)  # running: /joint_states only after a refusal
            self._states_sub, self.measured = None, None
        self._times.append(time.perf_counter() - t0)

    def _diagnose(self) -> None:
        times, self._times = self._times, []
        values: dict = {"period_ms": self.period * 1e3, "commands": self.commands, "targets": self.targets,
                        "merged": self.merged,
                        "held": self.held, "guard_holds": self.resyncs,
                        "restarts": self.restarts, "rejected": sum(self.report.counts.values()),
                        "pose_graph_nodes": self.graph.n_nodes if self.graph else 0}
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items()})
        if times:
            ms = np.array(times) * 1e3
            values.update({"step_p50_ms": float(np.median(ms)), "step_max_ms": float(ms.max())})
        if self.stream is None:
            self.report.status(WARN, f"waiting for a safe pose on {STATES}", values)
            return
        values["mode"] = self.stream.mode
        values["clearance_mm"] = float(self.models.caps.min_distance(self.last_sent)[0] * 1e3)
        if self.stream.target is not None:
            values["to_target_rad"] = float(np.max(np.abs(self.stream.target - self.last_sent)))
        if self.measured is not None:
            values["tracking_error_rad"] = float(np.max(np.abs(self.measured - self.last_sent)))
        message = ("e-stop: holding" if self.estop else f"planning ({self.stream.mode})" if self.stamp is not None
                   else "waiting for the first target")
        self.report.status(WARN if self.estop else OK, message, values)


def main(args: list[str] | None = None) -> None:
    spin_nodes([TransitionPlanner], "transition_planner", args)


if __name__ == "__main__":
    main()
