"""robot_driver: `/joint_commands` → the robot's own command topic, as sensor_msgs/JointState,
std_msgs/Float64MultiArray or trajectory_msgs/JointTrajectory (`output_type`, `output_topic`), with the
joints renamed to `output_joints` when the hardware names them differently.

Every command is checked before it goes out: finite values for the robot's joints, joint limits, the
capsules and exact geometry (`check_collisions`), and the velocity limits against the last output
(`StepGate`). A command too far from the last output is not jumped to: the driver ramps there with the
velocity/acceleration limiter (every step checked) and then relays again. Watchdog: when no valid command
came for `watchdog_s`, the last output is held; after `ease_after_s` more, the driver eases to `safe_pose`
at `ease_velocity_scale` of the velocity limits (stopping short, holding, where a step would not be safe).
Under e-stop (`nodes/estop.py`: `/lwl2/estop` of any QoS, `~/estop`, `/lwl2/estop_state`) it holds the last
output and ignores commands until a re-arm (`/lwl2/rearm`, `~/rearm`). While holding or easing the output is
repeated every control period.

`/joint_states`: with `state_topic` empty the driver publishes its own output (open loop), and before
the first command the pose the robot is assumed to start in (`start_pose`, default `safe_pose`); with
`/joint_states` the hardware publishes there itself; any other topic (sensor_msgs/JointState, hardware
names) is relayed to `/joint_states` with the robot's names. The first command must start within a step
of that pose (assumed or measured), else it is ramped to. The URDF goes on `/robot_description`.
"""

from __future__ import annotations

import time

import numpy as np
from builtin_interfaces.msg import Duration
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lwl2_ros.core.command_stream import CommandLimiter

from .common import (
    COMMANDS,
    DESCRIPTION,
    LATCHED_QOS,
    OK,
    STATES,
    STREAM_QOS,
    WARN,
    JointMap,
    NodeConfigError,
    NodeInputError,
    Param,
    Params,
    Reporter,
    RobotModels,
    StepGate,
    period_param,
    robot_param,
    spin_nodes,
    steady_clock,
    velocity_scale_param,
)
from .estop import EstopLatch

OUTPUT_TYPES = {"joint_state": JointState, "float64_multi_array": Float64MultiArray,
                "joint_trajectory": JointTrajectory}


class RobotDriver(Node):
    """Relays checked commands to a robot, with a watchdog, a safe pose and e-stop."""

    def __init__(self, **kwargs):
        super().__init__("robot_driver", **kwargs)
        self.params = Params(self, [
            robot_param(),
            period_param(),
            Param("output_topic", "/robot/joint_command", "the robot's command topic", read_only=True),
            Param("output_type", "joint_state", "message type of the output", choices=tuple(OUTPUT_TYPES),
                  read_only=True),
            Param("output_joints", [], "joint names of the output, one per controlled joint in the robot's order "
                  "([] = the robot's names)", kind="string_array", read_only=True),
            Param("state_topic", "", "the hardware's JointState topic ('' = publish the output as /joint_states, "
                  "'/joint_states' = the hardware publishes there itself)", read_only=True),
            Param("watchdog_s", 0.1, "hold the last output when no valid command came for this long [s]",
                  low=0.001, high=60.0),
            Param("ease_after_s", 2.0, "after holding this long, ease to safe_pose [s]", low=0.0, high=3600.0),
            Param("safe_pose", [], "pose eased to after silence ([] = zero pose)", kind="double_array",
                  read_only=True),
            Param("start_pose", [], "open loop (state_topic ''): the pose the robot is assumed to be in at start-up "
                  "([] = safe_pose)", kind="double_array", read_only=True),
            Param("ease_velocity_scale", 0.2, "fraction of the velocity limits for easing to the safe pose",
                  low=0.01, high=1.0),
            Param("catch_up_velocity_scale", 0.5, "fraction of the velocity limits for ramping to a command too "
                  "far from the last output", low=0.01, high=1.0),
            Param("acceleration", 10.0, "acceleration limit for easing and catching up [rad/s²]", low=0.1,
                  high=10000.0),
            velocity_scale_param("a relayed command"),
            Param("max_step_periods", 1.0, "after a pause a relayed step may cover at most this many periods at "
                  "the velocity limit", low=1.0, high=100.0, read_only=True),
            Param("trajectory_time_s", 0.0, "joint_trajectory: time_from_start of the point (0 = one period)",
                  low=0.0, high=10.0),
            Param("check_collisions", True, "check capsules and exact geometry of every output (limits always)"),
            Param("publish_description", True, "publish the URDF on /robot_description (latched)", read_only=True),
            Param("diagnostics_period_s", 1.0, "period of the status on /diagnostics [s]", low=0.1, high=60.0),
        ])
        p = self.params
        self.models = RobotModels.load(p["robot"])
        kin = self.models.kin
        for name in ("safe_pose", "start_pose"):
            reason = self.models.pose_check(name)(p[name])
            if reason:
                raise NodeConfigError(f"robot_driver: {reason}")
        out_names = p["output_joints"] or list(kin.joint_names)
        if len(out_names) != kin.n or len(set(out_names)) != kin.n:
            raise NodeConfigError(f"robot_driver: output_joints needs {kin.n} distinct names (one per joint of "
                                  f"{list(kin.joint_names)}), got {out_names}")
        self.period = self.models.period(p["control_period_s"])
        self.joints = JointMap(kin.joint_names)
        self.out_names = list(out_names)
        self.hw_joints = JointMap(out_names)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.gate = StepGate(kin.joint_names, kin.velocity_limit * p["velocity_scale"], self.period,
                             p["max_step_periods"])
        self.state = "waiting"  # waiting, relay, catch_up, hold, ease, safe, estop
        self.estop = False
        self.last_out: np.ndarray | None = None  # (n,)
        self.last_cmd_t = 0.0  # steady time of the last valid command
        self.goal: np.ndarray | None = None  # catching up to this command
        self.limiter: CommandLimiter | None = None
        self.relayed = self.generated = 0
        self.assumed: np.ndarray | None = None  # open loop: where the robot is assumed to start
        if not p["state_topic"]:
            self.assumed = np.asarray(p["start_pose"], dtype=float) if p["start_pose"] else self.safe_pose()
            self.gate.accept(self.assumed, time.monotonic())
        self.pub = self.create_publisher(OUTPUT_TYPES[p["output_type"]], p["output_topic"], STREAM_QOS)
        self.state_pub = None
        if p["state_topic"] != STATES:
            self.state_pub = self.create_publisher(JointState, STATES, STREAM_QOS)
        if p["state_topic"]:
            self.create_subscription(JointState, p["state_topic"], self._on_hw_state, STREAM_QOS)
        if p["publish_description"]:
            self.description_pub = self.create_publisher(String, DESCRIPTION, LATCHED_QOS)
            self.description_pub.publish(String(data=kin.spec.urdf_path.read_text()))
        self.create_subscription(JointState, COMMANDS, self._on_command, STREAM_QOS)
        self._stale: np.ndarray | None = None  # (n,) the last command under the e-stop, ignored after the re-arm
        self.latch = EstopLatch(self, self.report, self._on_estop)  # nodes/estop.py: any QoS, services, re-arm
        self.create_timer(self.period, self._tick, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.get_logger().info(f"{kin.spec.name}: {COMMANDS} → {p['output_topic']} ({p['output_type']})")

    # ------------------------------------------------------------------ inputs
    def safe_pose(self) -> np.ndarray:
        pose = self.params["safe_pose"]
        return np.asarray(pose, dtype=float) if pose else self.models.kin.neutral()

    def _safe(self, q: np.ndarray) -> list[str]:
        """Why q may not be sent (empty: it may)."""
        kin, checker = self.models.kin, self.models.checker
        if not self.params["check_collisions"]:
            return [] if kin.within_limits(q) else ["outside the joint limits"]
        return [] if checker.is_feasible(q) else checker.check(q).reasons

    def _on_command(self, msg: JointState) -> None:
        now = time.monotonic()
        try:
            q, _ = self.joints.read(msg)
        except NodeInputError as err:
            self.report.problem("malformed", f"{err}: ignored (keeping the last output)")
            return
        reasons = self._safe(q)
        if reasons:
            self.report.problem("unsafe", f"{'; '.join(reasons[:3])}: ignored (keeping the last output)")
            return
        if self.estop:
            self._stale = q  # (the guard's hold of the e-stop)
            self.report.problem("estop", "e-stop is active: command ignored", level=OK)
            return
        if self._stale is not None:  # after a re-arm: holds of the e-stop still on their way are not followed
            if np.array_equal(q, self._stale) and self.last_out is not None and not np.array_equal(q, self.last_out):
                self.last_cmd_t = now  # (the chain is alive: hold, no watchdog)
                return
            self._stale = None
        self.last_cmd_t = now
        if self.gate.q is None or not self.gate.violations(q, now):
            self.state, self.goal, self.limiter = "relay", None, None
            self._output(q, now, relayed=True)
            return
        if self.state != "catch_up":
            self._start_limiter(self.gate.q, self.params["catch_up_velocity_scale"])
            self.report.problem("catch_up", f"command {np.max(np.abs(q - self.gate.q)):.3f} rad from the last "
                                "output: ramping there within the limits", level=OK)
        self.state, self.goal = "catch_up", q

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (hold the last output at once) or was re-armed (hold until a command; the
        last command of the e-stop, the guard's hold, may still be on its way after the re-arm: it is not
        followed, the guard starts again from where the robot is)."""
        self.estop = latched
        if latched:
            self._stale = None
            self.state, self.goal, self.limiter = "estop", None, None
            if self.last_out is not None:
                self._output(self.last_out, time.monotonic())
        else:
            self.state = "hold" if self.last_out is not None else "waiting"
            self.last_cmd_t = time.monotonic()  # the watchdog counts from the re-arm

    def _on_hw_state(self, msg: JointState) -> None:
        try:
            q, v = self.hw_joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_state", f"{self.params['state_topic']}: {err}: not relayed")
            return
        if self.last_out is None and self.models.kin.within_limits(q):  # the first command must start here
            self.gate.accept(q, time.monotonic())
        if self.state_pub is not None:
            self.state_pub.publish(self.joints.msg(q, v, stamp=msg.header.stamp, frame_id=msg.header.frame_id))

    # ------------------------------------------------------------------ output
    def _start_limiter(self, q0: np.ndarray, velocity_scale: float) -> None:
        self.limiter = CommandLimiter(self.models.checker, q0, self.period, velocity_scale,
                                      self.params["acceleration"])

    def _tick(self) -> None:
        if self.last_out is None:
            if self.assumed is not None and self.state_pub is not None and self.state != "catch_up":
                self.state_pub.publish(self.joints.msg(self.assumed, np.zeros(self.joints.n),
                                                       stamp=self.get_clock().now().to_msg()))
            if self.state != "catch_up":
                return
        now = time.monotonic()
        p = self.params
        silence = now - self.last_cmd_t
        if self.state == "estop":
            self._output(self.last_out, now)
            return
        ref = self.last_out if self.last_out is not None else self.gate.q
        if self.state in ("relay", "catch_up", "hold") and silence > p["watchdog_s"] + p["ease_after_s"]:
            self.state = "ease"
            self._start_limiter(ref, p["ease_velocity_scale"])
            self.report.problem("watchdog", f"no command for {silence:.2f} s: easing to the safe pose")
        elif self.state in ("relay", "catch_up") and silence > p["watchdog_s"]:
            self.state, self.goal, self.limiter = "hold", None, None
            self.report.problem("watchdog", f"no command for {silence:.3f} s: holding")
        if self.state == "catch_up":
            cmd = self.limiter.step(self.goal)
            if cmd.held and cmd.reason:
                self.report.problem("held", f"catching up: {cmd.reason}")
            self._output(cmd.q, now)
            if np.all(np.abs(cmd.q - self.goal) < 1e-9):
                self.state, self.goal, self.limiter = "relay", None, None
        elif self.state == "ease":
            cmd = self.limiter.step(self.safe_pose())
            if cmd.held and cmd.reason:
                self.report.problem("held", f"easing: {cmd.reason}")
            self._output(cmd.q, now)
            if np.all(np.abs(cmd.q - self.safe_pose()) < 1e-9):
                self.state = "safe"
                self.get_logger().info("at the safe pose")
        elif self.state in ("hold", "safe"):
            self._output(ref, now)

    def _output(self, q: np.ndarray, now: float, relayed: bool = False) -> None:
        prev = self.last_out
        v = np.zeros_like(q) if prev is None else (q - prev) / max(now - self.gate.t, self.period)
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
        self.pub.publish(msg)
        if self.state_pub is not None and not self.params["state_topic"]:
            self.state_pub.publish(self.joints.msg(q, v, stamp=stamp))
        self.gate.accept(q, now)
        self.last_out = np.array(q, dtype=float)
        if relayed:
            self.relayed += 1
        else:
            self.generated += 1

    def _diagnose(self) -> None:
        values = {"state": self.state, "relayed": self.relayed, "generated": self.generated,
                  "since_command_s": time.monotonic() - self.last_cmd_t if self.last_cmd_t else -1.0}
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items()})
        level = OK if self.state in ("relay", "catch_up", "waiting") else WARN
        self.report.status(level, {"waiting": "waiting for the first command", "relay": "relaying",
                                   "catch_up": "ramping to the commands", "hold": "watchdog: holding",
                                   "ease": "watchdog: easing to the safe pose", "safe": "at the safe pose",
                                   "estop": "e-stop: holding"}[self.state], values)


def main(args: list[str] | None = None) -> None:
    spin_nodes([RobotDriver], "robot_driver", args)


if __name__ == "__main__":
    main()
