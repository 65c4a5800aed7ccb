"""pybullet_sim: the robot in PyBullet (DIRECT, or GUI with `gui`) following `/joint_commands`.

Mode `position` drives the controlled joints with PyBullet's position motors (gains, force and the URDF
velocity limits), stepping the physics in real time (or a fixed number of steps per publish period with
`real_time` false); mode `kinematic` sets the joints to each command exactly. Joints that are not
controlled are held at their `locked_joint_values`. Publishes `/joint_states` (every movable joint,
controlled ones first) every `publish_period_s`, the URDF on `/robot_description` (latched), and counts
self-contacts between the pairs the exact check filters in, reported on `/diagnostics`.

Refused commands (malformed, outside the joint limits) are reported and the last target kept; under e-stop
(`nodes/estop.py`) the joints hold where they are and commands are ignored until a re-arm.
"""

from __future__ import annotations

import time

import numpy as np
import pybullet as pb
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.sim.pybullet_robot import PyBulletRobot

from .diagnostics import OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .estop import EstopLatch
from .messages import JointMap, steady_clock
from .params import Param, Params, diagnostics_period_param, robot_param
from .robot_models import RobotModels
from .spin import spin_nodes
from .topics import COMMANDS, DESCRIPTION, LATCHED_QOS, STATES, STREAM_QOS

PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    Param("gui", False, "open the PyBullet GUI (DIRECT otherwise)", read_only=True),
    Param("mode", "position", "position: PyBullet position motors; kinematic: joints set to each command",
          choices=("position", "kinematic"), read_only=True),
    Param("time_step_s", 1.0 / 240.0, "physics time step [s]", low=1e-4, high=0.05, read_only=True),
    Param("publish_period_s", 0.008, "period of /joint_states [s] (the physics is stepped then)",
          low=0.001, high=1.0, read_only=True),
    Param("real_time", True, "step the physics to keep up with the wall clock (else a fixed number of "
          "steps per publish period)", read_only=True),
    Param("max_steps_per_tick", 4, "real_time: at most this many physics steps per publish period (a "
          "sim that falls behind drops the rest of its backlog instead of starving the executor; counted "
          "as dropped_physics_steps on /diagnostics)", low=1, high=1000),
    Param("position_gain", 0.5, "PyBullet position motor gain (kp)", low=0.001, high=10.0),
    Param("velocity_gain", 1.0, "PyBullet position motor velocity gain (kd)", low=0.0, high=10.0),
    Param("max_force", 500.0, "largest motor force/torque [N m]", low=0.1, high=1e5),
    Param("gravity", True, "simulate gravity", read_only=True),
    Param("initial_pose", [], "start pose of the controlled joints ([] = zero pose)", kind="double_array",
          read_only=True),
    Param("contact_check_period_s", 0.05, "count self-contacts this often (0 = never)", low=0.0, high=60.0),
    Param("publish_description", True, "publish the URDF on /robot_description (latched)", read_only=True),
    diagnostics_period_param(),
)
"""The pybullet_sim node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


class PyBulletSim(Node):
    """A simulated robot: commands in, joint states out."""

    def __init__(self, **kwargs):
        super().__init__("pybullet_sim", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        self.models = RobotModels.load(p["robot"])
        kin = self.models.kin
        reason = self.models.pose_check("initial_pose")(p["initial_pose"])
        if reason:
            raise NodeConfigError(f"pybullet_sim: {reason}")
        self.joints = JointMap(kin.joint_names)
        self.report = Reporter(self, hardware_id=kin.spec.name)
        self.sim = PyBulletRobot(kin.spec, gui=p["gui"], self_collision=True)
        client, body = self.sim.client, self.sim.body
        pb.setTimeStep(p["time_step_s"], physicsClientId=client)
        pb.setGravity(0, 0, -9.81 if p["gravity"] else 0.0, physicsClientId=client)
        movable = [(name, i) for name, i in self.sim.joint_index.items()
                   if pb.getJointInfo(body, i, physicsClientId=client)[2] != pb.JOINT_FIXED]
        extra = [(n, i) for n, i in movable if n not in self.joints.index]
        self.state_names = list(kin.joint_names) + [n for n, _ in extra]
        self.state_ids = list(self.sim.controlled) + [i for _, i in extra]
        self.locked = [(i, kin.spec.locked_joint_values.get(n, 0.0)) for n, i in extra]
        q0 = np.asarray(p["initial_pose"], dtype=float) if p["initial_pose"] else kin.neutral()
        self.sim.set_pose(q0)
        for i, value in self.locked:
            pb.resetJointState(body, i, value, physicsClientId=client)
            pb.setJointMotorControl2(body, i, pb.POSITION_CONTROL, targetPosition=value, force=p["max_force"],
                                     physicsClientId=client)
        self.target = q0.copy()
        self._drive(self.target)
        self.link_pairs = self.models.exact.link_pairs
        self.estop = False
        self.commands = self.steps = self.contact_checks = self.contact_hits = 0
        self.dropped_steps = 0  # physics steps skipped to catch up with real time (the robot stood still)
        self.contacts: list[tuple[str, str]] = []
        self._t0, self._last_contact = time.monotonic(), 0.0
        self.pub = self.create_publisher(JointState, STATES, STREAM_QOS)
        if p["publish_description"]:
            self.description_pub = self.create_publisher(String, DESCRIPTION, LATCHED_QOS)
            self.description_pub.publish(String(data=kin.spec.urdf_path.read_text()))
        self.create_subscription(JointState, COMMANDS, self._on_command, STREAM_QOS)
        self.latch = EstopLatch(self, self.report, self._on_estop)
        self.create_timer(p["publish_period_s"], self._tick, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.get_logger().info(f"{kin.spec.name} in PyBullet ({'GUI' if p['gui'] else 'DIRECT'}, {p['mode']} mode)")

    # ------------------------------------------------------------------ commands
    def _drive(self, q: np.ndarray) -> None:
        p, kin = self.params, self.models.kin
        if p["mode"] == "kinematic":
            self.sim.set_pose(q)
            return
        for k, idx in enumerate(self.sim.controlled):
            pb.setJointMotorControl2(self.sim.body, idx, pb.POSITION_CONTROL, targetPosition=float(q[k]),
                                     force=p["max_force"], maxVelocity=float(kin.velocity_limit[k]),
                                     positionGain=p["position_gain"], velocityGain=p["velocity_gain"],
                                     physicsClientId=self.sim.client)

    def _on_command(self, msg: JointState) -> None:
        try:
            q, _ = self.joints.read(msg)
        except NodeInputError as err:
            self.report.problem("malformed", f"{err}: ignored (keeping the last target)")
            return
        if not self.models.kin.within_limits(q):
            self.report.problem("joint_limit", "command outside the joint limits: ignored")
            return
        if self.estop:
            return
        self.target = q
        self.commands += 1
        self._drive(q)

    def _on_estop(self, latched: bool) -> None:
        """The e-stop latch closed (the joints hold where they are now) or was re-armed (commands again)."""
        self.estop = latched
        if latched:
            self.target = self.positions()[: self.joints.n].copy()
            self._drive(self.target)

    # ------------------------------------------------------------------ simulation
    def positions(self) -> np.ndarray:
        """(len(state_names),) joint positions, controlled joints first."""
        states = pb.getJointStates(self.sim.body, self.state_ids, physicsClientId=self.sim.client)
        return np.array([s[0] for s in states])

    def _tick(self) -> None:
        p = self.params
        now = time.monotonic()
        if p["mode"] == "position":
            if p["real_time"]:
                due = int((now - self._t0) / p["time_step_s"]) - self.steps
                n = min(max(due, 0), p["max_steps_per_tick"])
                if due > n:  # too far behind (a busy CPU, a debugger): drop the backlog, and count it
                    self.steps += due - n
                    self.dropped_steps += due - n
            else:
                n = max(1, int(round(p["publish_period_s"] / p["time_step_s"])))
            for _ in range(n):
                pb.stepSimulation(physicsClientId=self.sim.client)
            self.steps += n
        states = pb.getJointStates(self.sim.body, self.state_ids, physicsClientId=self.sim.client)
        msg = JointState(name=self.state_names, position=[float(s[0]) for s in states],
                         velocity=[float(s[1]) for s in states], effort=[float(s[3]) for s in states])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)
        period = p["contact_check_period_s"]
        if period > 0 and now - self._last_contact >= period:
            self._last_contact = now
            self.contact_checks += 1
            self.contacts = self.sim.self_contacts(self.link_pairs)
            if self.contacts:
                self.contact_hits += 1
                self.report.problem("self_contact", f"self-contact between {self.contacts}",
                                    pairs=len(self.contacts))

    def _diagnose(self) -> None:
        q = self.positions()[: self.joints.n]
        values = {"commands": self.commands, "physics_steps": self.steps, "dropped_physics_steps": self.dropped_steps,
                  "contact_checks": self.contact_checks,
                  "contact_checks_with_contact": self.contact_hits, "contacts_now": len(self.contacts),
                  "tracking_error_rad": float(np.max(np.abs(q - self.target))), "estop": self.estop}
        values.update({f"rejected_{k}": n for k, n in self.report.counts.items() if k != "self_contact"})
        level = WARN if self.contacts or self.estop else OK
        self.report.status(level, "self-contact" if self.contacts else "simulating", values)

    def destroy_node(self):
        self.sim.close()
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_nodes([PyBulletSim], "pybullet_sim", args)


if __name__ == "__main__":
    main()
