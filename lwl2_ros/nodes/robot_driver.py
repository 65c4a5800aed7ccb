"""robot_driver: `/joint_commands` → the robot's own command topic, as sensor_msgs/JointState,
std_msgs/Float64MultiArray or trajectory_msgs/JointTrajectory (`output_type`, `output_topic`), with the
joints renamed to `output_joints` when the hardware names them differently.

Closed loop (the default; the only way on a real robot): the driver needs the robot's measured joint states
on `state_topic` (sensor_msgs/JointState, named as `output_joints`; required) and sends nothing until they
arrive (commands before are refused: `no_state`). They are relayed to `/joint_states` with the robot's names
(unless `state_topic` is `/joint_states`: then the hardware publishes there itself). The first output starts
at the measured pose: a first command within the velocity limits of it is relayed (when early, after waiting
its turn), a farther one is ramped to from the measured pose. While running, a measured pose farther than
`tracking_tolerance_rad` from the last output (any joint) for longer than `tracking_timeout_s`, or no
measured state for that long, is a stall (the robot does not follow: blocked, a collision with the world, a
dead controller): the driver latches the e-stop (`nodes/estop.py`: the whole chain holds, the driver its last
output) and reports `stall` (ERROR); only an explicit re-arm takes commands again, from the held pose (a robot
still not following stalls again after `tracking_timeout_s`).

Open loop only with `open_loop: true` and an explicit `start_pose` (and no `state_topic`): the robot is
assumed to stand at `start_pose`; the driver publishes it, then its own output, as `/joint_states`. Logged as
an ERROR at start and in every status on `/diagnostics`: for simulation and bench tests, never a real robot.

Every output is checked before it goes out: finite values for the robot's joints, joint limits, the capsules
and exact geometry and the motion from the last output certified collision free (`core.swept`; all three with
`check_collisions`), and the velocity limits in real time (`core.velocity_gate`, as in
the collision guard: any two outputs D seconds apart differ by at most the velocity limits × (D +
`jitter_s`), a step covers at most `max_step_periods` periods; a command that comes early waits for its turn,
at most `pace_max_s`). When the fast verdict refuses a command and the full report finds no reason, it is
refused all the same and an ERROR `disagreement` is reported (fail closed). A command too far from the last
output is not jumped to: the driver ramps towards the newest command with the velocity/acceleration limiter
(every step checked) and relays again as soon as a command is within one ramp step of the last output.
Watchdog: when no valid command came for `watchdog_s`, the last output is held; after `ease_after_s` more, the
driver eases to `safe_pose` at `ease_velocity_scale` of the velocity limits (stopping short, holding, where a
step would not be safe). Under e-stop (`nodes/estop.py`: `/lwl2/estop` of any QoS, `~/estop`,
`/lwl2/estop_state`) it holds the last output and ignores commands until a re-arm (`/lwl2/rearm`, `~/rearm`).
A hold is a fresh output of the held pose (zero velocity, stamped now), at most one per control period: every
period while holding, easing is done or the e-stop or a stall lasts, and once in the next period after a refused
command. Every safety parameter is read-only. The URDF goes on `/robot_description`.
"""

from __future__ import annotations

import time

import numpy as np
from builtin_interfaces.msg import Duration
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lwl2_ros.core.safety.command_stream import CommandLimiter
from lwl2_ros.core.safety.refusal import DISAGREEMENT, Reason, Refusal, refusal_kind
from lwl2_ros.core.safety.swept import SweptChecker
from lwl2_ros.core.safety.velocity_gate import GO, REFUSE, WAIT, Pacer, VelocityGate

from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .estop import EstopLatch
from .messages import JointMap, steady_clock
from .one_shot_timer import OneShotTimer
from .params import Param, Params, diagnostics_period_param, period_param, robot_param, velocity_scale_param
from .robot_models import RobotModels
from .spin import spin_nodes
from .topics import COMMANDS, DESCRIPTION, LATCHED_QOS, STATES, STREAM_QOS

OUTPUT_TYPES = {"joint_state": JointState, "float64_multi_array": Float64MultiArray,
                "joint_trajectory": JointTrajectory}
HOLD_SPACING = 0.5
"""Holds come from the control-period timer, one per tick; an immediate one (e-stop, stall) is left out when one
went out less than this many periods before (the next tick sends it)."""
RELAY_SPACING = 0.9
"""A hold is left out when a relayed command went out less than this many periods before: refusals between the
commands of a stream add no output (the stream's own rate stays the output's)."""
STATUS = {"no_state": "waiting for the measured joint states", "waiting": "waiting for the first command",
          "relay": "relaying", "catch_up": "ramping to the commands", "hold": "holding",
          "ease": "watchdog: easing to the safe pose", "safe": "at the safe pose", "estop": "e-stop: holding"}


PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    period_param(),
    Param("output_topic", "/robot/joint_command", "the robot's command topic", read_only=True),
    Param("output_type", "joint_state", "message type of the output", choices=tuple(OUTPUT_TYPES),
          read_only=True),
    Param("output_joints", [], "joint names of the output, one per controlled joint in the robot's order "
          "([] = the robot's names)", kind="string_array", read_only=True),
    Param("state_topic", "", "the robot's measured joint states (sensor_msgs/JointState, named as the "
          "output); required unless open_loop ('/joint_states' = the hardware publishes there itself, "
          "any other topic is relayed to /joint_states with the robot's names)", read_only=True),
    Param("open_loop", False, "no measured states: the robot is assumed to stand at start_pose and the "
          "output is published as /joint_states (simulation and bench tests only; logged as an ERROR)",
          read_only=True),
    Param("start_pose", [], "open loop only (required there): the pose the robot is assumed to stand in "
          "at start-up", kind="double_array", read_only=True),
    Param("tracking_tolerance_rad", 0.3, "a measured pose farther than this from the last output (any "
          "joint) for longer than tracking_timeout_s is a stall: the e-stop latches", low=0.001, high=3.2,
          read_only=True),
    Param("tracking_timeout_s", 0.5, "how long the measured pose may stay beyond tracking_tolerance_rad "
          "(or the measured states stay away) before the driver latches the e-stop as a stall [s]", low=0.01,
          high=60.0, read_only=True),
    Param("watchdog_s", 0.1, "hold the last output when no valid command came for this long [s]",
          low=0.001, high=60.0, read_only=True),
    Param("ease_after_s", 2.0, "after holding this long, ease to safe_pose [s]", low=0.0, high=3600.0,
          read_only=True),
    Param("safe_pose", [], "pose eased to after silence ([] = zero pose)", kind="double_array",
          read_only=True),
    Param("ease_velocity_scale", 0.2, "fraction of the velocity limits for easing to the safe pose",
          low=0.01, high=1.0, read_only=True),
    Param("catch_up_velocity_scale", 0.5, "fraction of the velocity limits for ramping to a command too "
          "far from the last output", low=0.01, high=1.0, read_only=True),
    Param("acceleration", 10.0, "acceleration limit for easing and catching up [rad/s²]", low=0.1,
          high=10000.0, read_only=True),
    velocity_scale_param("a relayed command"),
    Param("max_step_periods", 1.0, "a step from the last output covers at most this many periods at the "
          "velocity limits (also after a pause)", low=1.0, high=100.0, read_only=True),
    Param("jitter_s", 0.001, "the velocity gate's one timing slack: any two outputs D s apart differ by at "
          "most the velocity limits × (D + jitter_s); a command that comes earlier waits for its turn [s]",
          low=0.0, high=0.01, read_only=True),
    Param("pace_max_s", 0.05, "a command that only comes early waits for its turn at most this long, else "
          "it is ramped to [s]", low=0.0, high=1.0, read_only=True),
    Param("trajectory_time_s", 0.0, "joint_trajectory: time_from_start of the point (0 = one period)",
          low=0.0, high=10.0, read_only=True),
    Param("check_collisions", True, "check capsules and exact geometry of every output (limits always)",
          read_only=True),
    Param("publish_description", True, "publish the URDF on /robot_description (latched)", read_only=True),
    diagnostics_period_param(),
)
"""The robot_driver node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


class RobotDriver(Node):
    """Relays checked commands to a robot, closed loop, with a watchdog, a safe pose, stall detection and
    e-stop."""

    def __init__(self, **kwargs):
        super().__init__("robot_driver", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        self.models = RobotModels.load(p["robot"])
        self.swept = SweptChecker(self.models.checker)  # every output's motion from the last one, certified
        kin = self.models.kin
        for name in ("safe_pose", "start_pose"):
            reason = self.models.pose_check(name)(p[name])
            if reason:
                raise NodeConfigError(f"robot_driver: {reason}")
        self.open_loop = bool(p["open_loop"])
        if self.open_loop and (p["state_topic"] or not p["start_pose"]):
            raise NodeConfigError("robot_driver: open_loop needs an explicit start_pose (where the robot is assumed "
                                  "to stand) and no state_topic (got state_topic="
                                  f"{p['state_topic']!r}, start_pose={p['start_pose']})")
        if not self.open_loop and not p["state_topic"]:
            raise NodeConfigError("robot_driver: state_topic is required: the robot's measured joint states "
                                  "(sensor_msgs/JointState); the driver sends nothing before they arrive. Open "
                                  "loop only with open_loop: true and a start_pose")
        if not self.open_loop and p["start_pose"]:
            raise NodeConfigError("robot_driver: start_pose is for open_loop only: closed loop starts from the "
                                  f"measured pose on {p['state_topic']}")
        out_names = p["output_joints"] or list(kin.joint_names)
        if len(out_names) != kin.n or len(set(out_names)) != kin.n:
            raise NodeConfigError(f"robot_driver: output_joints needs {kin.n} distinct names (one per joint of "
                                  f"{list(kin.joint_names)}), got {out_names}")
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.out_names = list(out_names)
        self.hw_joints = JointMap(out_names)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.gate = VelocityGate(kin.joint_names, kin.velocity_limit * p["velocity_scale"], self.period,
                                 p["max_step_periods"], allowance_s=p["jitter_s"])
        self.pacer = Pacer(self.gate, p["pace_max_s"])  # waiting items: the command (n,)
        self.state = "waiting" if self.open_loop else "no_state"  # see STATUS
        self.estop = False
        self.last_out: np.ndarray | None = None  # (n,)
        self.last_cmd_t = 0.0  # steady time of the last valid command
        self.goal: np.ndarray | None = None  # catching up to this command
        self.limiter: CommandLimiter | None = None
        self.relayed = self.generated = self.holds = 0
        self.measured: np.ndarray | None = None  # (n,) the last measured pose (closed loop)
        self.measured_t = 0.0  # when it came (steady clock)
        self._far_since: float | None = None  # since when the measured pose is beyond the tracking tolerance
        self._hold_due = False  # a refused command: hold in the next period
        self._last_hold = -1e9  # when the last hold went out (steady clock)
        self._last_relayed = -1e9  # when the last relayed command went out (steady clock)
        self.assumed: np.ndarray | None = None  # open loop: where the robot is assumed to stand
        if self.open_loop:
            self.assumed = np.asarray(p["start_pose"], dtype=float)
            self.gate.reset(self.assumed, time.monotonic())
        self.verdict_path = "native" if self.models.checker.native is not None else "python"
        self.pub = self.create_publisher(OUTPUT_TYPES[p["output_type"]], p["output_topic"], STREAM_QOS)
        self.state_pub = None
        if not p["state_topic"] or self.resolve_topic_name(p["state_topic"]) != self.resolve_topic_name(STATES):
            self.state_pub = self.create_publisher(JointState, STATES, STREAM_QOS)
        if p["state_topic"]:
            self.create_subscription(JointState, p["state_topic"], self._on_hw_state, STREAM_QOS)
        if p["publish_description"]:
            self.description_pub = self.create_publisher(String, DESCRIPTION, LATCHED_QOS)
            self.description_pub.publish(String(data=kin.spec.urdf_path.read_text()))
        self.create_subscription(JointState, COMMANDS, self._on_command, STREAM_QOS)
        self._stale: np.ndarray | None = None  # (n,) the last command under the e-stop, ignored after the re-arm
        self.latch = EstopLatch(self, self.report, self._on_estop)  # nodes/estop.py: any QoS, services, re-arm
        self._steady = steady_clock()
        self._wake = OneShotTimer(self, self._on_pace, self._steady)  # the next waiting command's turn
        self._wake_at = 0.0  # when it is due (steady clock)
        self.wake_late_max = 0.0  # how late it fired at most [s] (a CPU too busy to keep the pace)
        self.create_timer(self.period, self._tick, clock=self._steady)
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=self._steady)
        loop = ("OPEN LOOP (no measured states: the robot is assumed to stand at start_pose)" if self.open_loop
                else f"closed loop on {self.resolve_topic_name(p['state_topic'])}")
        self.get_logger().info(f"{kin.spec.name}: {self.resolve_topic_name(COMMANDS)} → {self.pub.topic_name} "
                               f"({p['output_type']}), {loop}, "
                               f"verdict path {self.verdict_path}")
        if self.open_loop:
            assert self.assumed is not None  # open loop: set above
            self.get_logger().error("open_loop: the driver does not know where the robot is; it assumes start_pose "
                                    f"{self.assumed.round(4).tolist()}. For simulation and bench tests only, never "
                                    "a real robot")
            self.report.status(ERROR, "OPEN LOOP: no measured joint states (simulation and bench tests only)",
                               {"open_loop": True})

    # ------------------------------------------------------------------ inputs
    def safe_pose(self) -> np.ndarray:
        pose = self.params["safe_pose"]
        return np.asarray(pose, dtype=float) if pose else self.models.kin.neutral()

    def _safe(self, q: np.ndarray) -> list[Reason]:
        """Why q may not be sent (empty: it may)."""
        kin, checker = self.models.kin, self.models.checker
        if not self.params["check_collisions"]:
            return [] if kin.within_limits(q) else [Reason(Refusal.JOINT_LIMIT, "outside the joint limits")]
        if checker.is_feasible(q):
            return []
        return list(checker.check(q).reasons) or [DISAGREEMENT]

    def _on_command(self, msg: JointState) -> None:
        try:
            q, _ = self.joints.read(msg)
        except NodeInputError as err:
            self._refused("malformed", f"{err}: ignored (holding the last output)")
            return
        if not self.open_loop and self.measured is None:
            self.report.problem("no_state", f"no measured joint states on {self.params['state_topic']} yet: "
                                "command ignored (nothing is sent before they arrive)")
            return
        reasons = self._safe(q)
        if reasons:
            kind = "disagreement" if refusal_kind(reasons) is Refusal.DISAGREEMENT else "unsafe"
            self._refused(kind, f"{'; '.join(reasons[:3])}: ignored (holding the last output)",
                          ERROR if kind == "disagreement" else WARN)
            return
        if self.estop:
            self._stale = q  # (the guard's hold of the e-stop)
            self.report.problem("estop", "e-stop is active: command ignored", level=OK)
            return
        now = time.monotonic()
        if self._stale is not None:  # after a re-arm: holds of the e-stop still on their way are not followed
            if np.array_equal(q, self._stale) and self.last_out is not None and not np.array_equal(q, self.last_out):
                self.last_cmd_t = now  # (the chain is alive: hold, no watchdog)
                return
            self._stale = None
        self.last_cmd_t = now
        if self.state == "catch_up":  # ramping towards the newest command, until one is within reach again
            if self._within_reach(q):
                self._relay(q)
            else:
                self.goal = q
            return
        if self.last_out is None and not len(self.pacer) and not self.open_loop:
            self.gate.reset(self.measured, now)  # the first output starts where the robot stands
        verdict, why = self.pacer.offer(q, q, now)
        if verdict == REFUSE and (near := self._toward(q)) is not None:
            q = near  # just beyond one step: followed at the limits, not ramped to
            verdict, why = self.pacer.offer(q, q, now)
        if verdict == GO:
            self._relay(q)
        elif verdict == WAIT:
            if len(self.pacer) == 1:
                self._wake_up()
        else:
            self._catch_up(q, why)

    def _toward(self, q: np.ndarray) -> np.ndarray | None:
        """(n,) the pose one step at the velocity limits from the last output on the way to q, when q lies beyond
        one step but within two (the commands run a little ahead of the output: the measured pose the chain
        started from, receipt jitter), if that pose is safe; None otherwise. Followed so, the output stays within
        the limits and keeps up with a stream at full speed, where the ramp (`catch_up_velocity_scale`) would fall
        further behind with every command."""
        if self.last_out is None or len(self.pacer):
            return None
        step = q - self.last_out  # (n,)
        ratio = float(np.max(np.abs(step) / (self.gate.vmax * self.period)))
        if not 1.0 < ratio <= 2.0:
            return None
        near = self.last_out + step / ratio
        return None if self._safe(near) else near

    def _refused(self, kind: str, message: str, level: bytes = WARN) -> None:
        """A refused command: say why; hold in the next period (fresh, zero velocity)."""
        self.report.problem(kind, message, level=level)
        self._hold_due = self.last_out is not None

    def _relay(self, q: np.ndarray) -> None:
        self.state, self.goal, self.limiter = "relay", None, None
        self._output(q, relayed=True)

    def _catch_up(self, q: np.ndarray, why: list[Reason]) -> None:
        """Ramp to q (and the commands after it) with the limiter, from the last output (or the measured pose)."""
        self.pacer.clear()
        if self.state != "catch_up":
            start = self.last_out if self.last_out is not None else self._start_pose()
            self._start_limiter(start, self.params["catch_up_velocity_scale"])
            self.report.problem("catch_up", f"command {np.max(np.abs(q - start)):.3f} rad from the last output "
                                f"({why[0] if why else 'too far'}): ramping there within the limits", level=OK)
        self.state, self.goal = "catch_up", q

    def _within_reach(self, q: np.ndarray) -> bool:
        """While ramping: q is within one ramp step of the last output (at `catch_up_velocity_scale` of the limits
        over the time since it, at most a period) and passes the velocity gate: relayed from there on."""
        if self.last_out is None:
            return False
        now = time.monotonic()
        dt = min(now - self.gate.t + self.gate.allowance, self.period)  # (as the ramp's own steps)
        reach = self.params["catch_up_velocity_scale"] * self.gate.vmax * dt + self.gate.tolerance
        return bool(np.all(np.abs(q - self.last_out) <= reach)) and not self.gate.violations(q, now)

    def _on_pace(self) -> None:
        """A waiting command's turn: relay the waiting commands in order as the velocity gate passes them; one
        that would wait longer than `pace_max_s` is ramped to (with the ones after it)."""
        self.wake_late_max = max(self.wake_late_max, time.monotonic() - self._wake_at)
        while len(self.pacer) and self.state != "estop":
            newest = self.pacer.newest
            verdict, q, reasons, _ = self.pacer.next(time.monotonic())
            if verdict == WAIT:
                break
            if verdict == GO:
                self._relay(q)
                continue
            self._catch_up(newest[0] if newest is not None else q, reasons)
            break
        self._wake_up()

    def _wake_up(self) -> None:
        now = time.monotonic()
        due = self.pacer.due(now)
        if due is not None:
            self._wake_at = max(due, now)
            self._wake.arm(self._wake_at - now)
        else:
            self._wake.cancel()

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (hold the last output at once, fresh) or was re-armed (hold until a command; the
        last command of the e-stop, the guard's hold, may still be on its way after the re-arm: it is not
        followed; the guard and the planner go on from the guard's held command)."""
        self.estop = latched
        if latched:
            self._stale = None
            self.state, self.goal, self.limiter = "estop", None, None
            self.pacer.clear()
            self._hold()
        else:
            self.state = ("hold" if self.last_out is not None else
                          "waiting" if self.open_loop or self.measured is not None else "no_state")
            self.last_cmd_t = time.monotonic()  # the watchdog counts from the re-arm
            self._far_since = None  # and the stall check: a robot stopped elsewhere under the e-stop follows again

    def _on_hw_state(self, msg: JointState) -> None:
        try:
            q, v = self.hw_joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{self.params['state_topic']}: {err}: not used")
            return
        now = time.monotonic()
        self.measured, self.measured_t = q, now
        if self.state == "no_state":
            self.state = "waiting"
            self.get_logger().info(f"measured joint states on {self.params['state_topic']}: ready")
        if self.state_pub is not None:
            self.state_pub.publish(self.joints.msg(q, v, stamp=msg.header.stamp, frame_id=msg.header.frame_id))
        self._track(q, now)

    def _track(self, q: np.ndarray, now: float) -> None:
        """The stall check: the measured pose against the last output."""
        if self.last_out is None:
            return
        error = float(np.max(np.abs(q - self.last_out)))
        if not error > self.params["tracking_tolerance_rad"]:
            self._far_since = None
            return
        if self._far_since is None:
            self._far_since = now
        elif now - self._far_since > self.params["tracking_timeout_s"] and not self.estop:
            self._stall(f"the measured pose is {error:.3f} rad from the commanded one (at most "
                        f"{self.params['tracking_tolerance_rad']:g}) for {now - self._far_since:.2f} s")

    def _stall(self, reason: str) -> None:
        """The robot does not follow: latch the e-stop (this node holds; `/lwl2/estop_state` stops the others)."""
        self._far_since = None
        self.report.problem("stall", f"{reason}: e-stop latched, holding the last output until a re-arm",
                            level=ERROR)
        self.latch.latch(f"stall: {reason}")

    # ------------------------------------------------------------------ output
    def _start_pose(self) -> np.ndarray:
        """Where the robot stands before the first output: the measured pose (clipped into the limits, for the
        limiter), or the assumed one (open loop)."""
        if self.open_loop:
            assert self.assumed is not None  # open loop: set at start
            return self.assumed
        assert self.measured is not None  # closed loop: nothing is started before the measured states
        return self.models.kin.clip(self.measured)

    def _start_limiter(self, q0: np.ndarray, velocity_scale: float) -> None:
        self.limiter = CommandLimiter(self.models.checker, q0, self.period, velocity_scale,
                                      self.params["acceleration"])

    def _limited(self, goal: np.ndarray, what: str) -> None:
        """One limiter step towards `goal`, taking the time since the last output (so it passes the gate)."""
        limiter = self.limiter
        assert limiter is not None  # catch_up and ease start one (`_start_limiter`) with their state
        dt = min(max(time.monotonic() - self.gate.t, 1e-6), self.period) if self.gate.q is not None else self.period
        cmd = limiter.step(goal, dt)
        if cmd.held and cmd.reason:
            self.report.problem(cmd.kind or "held", f"{what}: {cmd.reason}",
                                level=ERROR if cmd.kind == "disagreement" else WARN)
        if not self._output(cmd.q):
            self._start_limiter(self.last_out if self.last_out is not None else self._start_pose(),
                                limiter.velocity_scale)

    def _tick(self) -> None:
        now = time.monotonic()
        p = self.params
        if not self.open_loop:
            if self.measured is None:
                return  # nothing is sent before the measured states
            stale = now - self.measured_t
            if self.last_out is not None and stale > p["tracking_timeout_s"] and not self.estop:
                self._stall(f"no measured joint state on {p['state_topic']} for {stale:.2f} s")
        if self.last_out is None:
            if self.assumed is not None and self.state_pub is not None and self.state != "catch_up":
                self.state_pub.publish(self.joints.msg(self.assumed, np.zeros(self.joints.n),
                                                       stamp=self.get_clock().now().to_msg()))
            if self.state != "catch_up":
                return
        silence = now - self.last_cmd_t
        if self.state == "estop":
            self._hold()
            return
        ref = self.last_out if self.last_out is not None else self._start_pose()
        if self.state in ("relay", "catch_up", "hold") and silence > p["watchdog_s"] + p["ease_after_s"]:
            self.state = "ease"
            self.pacer.clear()
            self._start_limiter(ref, p["ease_velocity_scale"])
            self.report.problem("watchdog", f"no command for {silence:.2f} s: easing to the safe pose")
        elif self.state in ("relay", "catch_up") and silence > p["watchdog_s"]:
            self.state, self.goal, self.limiter = "hold", None, None
            self.pacer.clear()
            self.report.problem("watchdog", f"no command for {silence:.3f} s: holding")
        if self.state == "catch_up":
            goal = self.goal
            assert goal is not None  # set with the catch_up state (`_catch_up`)
            if self._within_reach(goal):
                self._relay(goal)  # the newest command is within reach again
            else:
                self._limited(goal, "catching up")
        elif self.state == "ease":
            self._limited(self.safe_pose(), "easing")
            if self.last_out is not None and np.all(np.abs(self.last_out - self.safe_pose()) < 1e-9):
                self.state = "safe"
                self.get_logger().info("at the safe pose")
        elif self.state in ("hold", "safe") or self._hold_due:
            self._hold()

    def _hold(self) -> None:
        """A fresh output of the held pose (zero velocity, stamped now), at most one per control period;
        nothing before the first output."""
        now = time.monotonic()
        if now - self._last_hold < HOLD_SPACING * self.period:
            return  # one went out just now: the robot holds already (the next tick sends the next)
        if now - self._last_relayed < RELAY_SPACING * self.period:
            return  # a relayed command went out within this period: the robot has its command (no extra output)
        self._hold_due = False
        if self.last_out is not None and self._output(self.last_out, hold=True):
            self._last_hold = time.monotonic()
            self.holds += 1

    def _output(self, q: np.ndarray, relayed: bool = False, hold: bool = False) -> bool:
        """Send q if it passes the velocity gate at the time it goes out (fail closed); False when it did not."""
        prev = self.last_out
        v = (np.zeros_like(q) if hold or prev is None else
             (q - prev) / max(time.monotonic() - self.gate.t, self.period))
        stamp = self.get_clock().now().to_msg()
        kind = self.params["output_type"]
        if kind == "joint_state":
            msg = JointState(name=self.out_names, position=[float(x) for x in q], velocity=[float(x) for x in v])
            msg.header.stamp = stamp
        elif kind == "float64_multi_array":
            msg = Float64MultiArray(data=[float(x) for x in q])
            msg.layout.dim = [MultiArrayDimension(label="joints", size=len(q), stride=len(q))]
        else:
            t = self.params["trajectory_time_s"] or self.period
            point = JointTrajectoryPoint(positions=[float(x) for x in q], velocities=[float(x) for x in v],
                                         time_from_start=Duration(sec=int(t), nanosec=int(round((t % 1) * 1e9))))
            msg = JointTrajectory(joint_names=self.out_names, points=[point])
            msg.header.stamp = stamp
        if not hold and self.params["check_collisions"]:  # the motion there from the last output, certified
            start = prev if prev is not None else self._start_pose()
            if not self.swept.is_free(start, q):
                swept = self.swept.why(start, q)  # None: the fast verdict refused, the full one found no reason
                if swept is None:
                    self.report.problem("disagreement", f"output refused: {DISAGREEMENT}", level=ERROR)
                else:
                    self.report.problem("swept", f"output refused: {swept}")
                self._hold_due = prev is not None
                return False
        now = time.monotonic()  # the gate judges the time it goes out
        why = self.gate.violations(q, now)
        if why:
            self.report.problem("velocity", f"output refused by the velocity gate: {why[0]}", level=ERROR)
            return False
        self.pub.publish(msg)
        self.gate.accept(q, max(now, time.monotonic()))  # judged before it went out, taken in after (as the guard)
        if self.open_loop and self.state_pub is not None:
            self.state_pub.publish(self.joints.msg(q, v, stamp=stamp))
        self.last_out = np.array(q, dtype=float)
        if relayed:
            self.relayed += 1
            self._last_relayed = time.monotonic()
            self._hold_due = False
        elif not hold:
            self.generated += 1
        return True

    def _diagnose(self) -> None:
        values = {"state": self.state, "relayed": self.relayed, "generated": self.generated, "holds": self.holds,
                  "skipped": self.pacer.skipped, "wake_late_max_ms": self.wake_late_max * 1e3,
                  "open_loop": self.open_loop, "verdict_path": self.verdict_path,
                  "since_command_s": time.monotonic() - self.last_cmd_t if self.last_cmd_t else -1.0}
        if self.measured is not None and self.last_out is not None:
            values["tracking_error_rad"] = float(np.max(np.abs(self.measured - self.last_out)))
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items()})
        if self.open_loop or (self.estop and self.latch.why.startswith("stall")):
            level = ERROR
        else:
            level = OK if self.state in ("relay", "catch_up", "waiting") else WARN
        message = STATUS[self.state]
        if self.state == "no_state":
            message += f" on {self.params['state_topic']} (nothing is sent before they arrive)"
        if self.open_loop:
            message = "OPEN LOOP (no measured joint states): " + message
        self.report.status(level, message, values)


def main(args: list[str] | None = None) -> None:
    spin_nodes([RobotDriver], "robot_driver", args)


if __name__ == "__main__":
    main()
