"""Topic names and QoS profiles of the lwl2_ros chain (DESIGN §4).

The chain's names are relative, so `--ros-args -r __ns:=/theo_a` moves a whole chain (`/theo_a/joint_commands`,
...); in the root namespace they are the absolute names of DESIGN §4 (`joint_commands` is `/joint_commands`).
Global by ROS convention: `/diagnostics` and `/clock`; global on purpose: `/lwl2/estop_all`, the e-stop of every
chain (`nodes/estop.py`). Private services are `~/estop` and `~/rearm`."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .qos_depths import PIPELINE_DEPTH, PLANNED_DEPTH, STREAM_DEPTH

SKELETON = "mocap/skeleton"
SKELETON_INFO = "mocap/skeleton_info"
TARGET = "lwl2/target"
PLANNED = "lwl2/planned"
COMMANDS = "joint_commands"
GUARD_HOLD = "lwl2/guard_hold"
STATES = "joint_states"
DESCRIPTION = "robot_description"
ESTOP = "lwl2/estop"
ESTOP_ALL = "/lwl2/estop_all"
"""The global e-stop: every node of every namespace latches on it (re-armed per namespace, `nodes/estop.py`)."""
REARM = "lwl2/rearm"
ESTOP_STATE = "lwl2/estop_state"
CAPSULES = "lwl2/capsules"
MARKERS = "mocap/markers"  # the human skeleton as markers (skeleton_markers)
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
RECORDER_STATUS = "lwl2/recorder/status"
BAG_SKELETON = "/mocap/skeleton"
"""The skeleton topic inside a bag (`lwl2 bag from-mocap`): a bag's names are fully qualified."""


def reliable_qos(depth: int) -> QoSProfile:
    """Reliable, volatile, keep the `depth` latest: the profile of every stream (`qos_depths.py`)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


STREAM_QOS = reliable_qos(STREAM_DEPTH)
"""Forwarded commands, joint states: reliable, the 10 latest."""
PIPELINE_QOS = reliable_qos(PIPELINE_DEPTH)
"""Skeletons and targets: reliable, the 32 latest (133 ms at 240 Hz), so a process that stalls for a moment
loses nothing on the way."""
PLANNED_QOS = reliable_qos(PLANNED_DEPTH)
"""Planned commands: reliable, the 128 latest: the burst of small commands the planner emits when a backlog of
targets comes at once all reach the guard, which paces what comes late and judges every step, so a burst never
reaches the robot faster than the velocity limits."""
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The e-stop state, robot description, skeleton info: reliable, transient local (late joiners get the last one).
(`lwl2/estop` and `/lwl2/estop_all` are subscribed volatile, reliable and best effort: `nodes/estop.py`.)"""
DIAG_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
