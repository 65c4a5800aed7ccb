"""What every lwl2_ros node shares: topic names, QoS profiles, typed and validated parameters, the
`/diagnostics` reporter, JointState/PoseArray ↔ numpy with name mapping, stamps and the robot models. (The
real-time velocity gate of the guard and the driver is `core/safety/velocity_gate.py`.)

Only `lwl2_ros/nodes/` imports rclpy and message packages (DESIGN §2); this module keeps the nodes thin.
"""

from __future__ import annotations

import array
import math
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import JointStateCodec, JointStateFrame
from .errors import NodeConfigError, NodeInputError
from .qos_depths import PIPELINE_DEPTH, PLANNED_DEPTH, STREAM_DEPTH

# ------------------------------------------------------------------------------------------ topics and QoS
SKELETON = "/mocap/skeleton"
SKELETON_INFO = "/mocap/skeleton_info"
TARGET = "/lwl2/target"
PLANNED = "/lwl2/planned"
COMMANDS = "/joint_commands"
GUARD_HOLD = "/lwl2/guard_hold"
STATES = "/joint_states"
DESCRIPTION = "/robot_description"
ESTOP = "/lwl2/estop"
REARM = "/lwl2/rearm"
ESTOP_STATE = "/lwl2/estop_state"
CAPSULES = "/lwl2/capsules"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
RECORDER_STATUS = "/lwl2/recorder/status"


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
(`/lwl2/estop` itself is subscribed volatile, reliable and best effort: `nodes/estop.py`.)"""
DIAG_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


# ------------------------------------------------------------------------------------------ parameters
_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
          "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
          "string_array": ParameterType.PARAMETER_STRING_ARRAY,
          "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY}
_UNSET = {"string_array": Parameter.Type.STRING_ARRAY, "double_array": Parameter.Type.DOUBLE_ARRAY}


@dataclass(frozen=True)
class Param:
    """One declared parameter: type (inferred from the default unless given), bounds, choices, a check."""

    name: str
    default: Any
    description: str
    kind: str = ""  # bool, int, double, string, string_array, double_array ("" = from the default)
    low: float | None = None  # inclusive bounds of int/double parameters (and of double_array items)
    high: float | None = None
    choices: tuple[str, ...] = ()
    check: Callable[[Any], str | None] | None = None  # returns why a value is bad, or None
    read_only: bool = False

    @property
    def type(self) -> str:
        if self.kind:
            return self.kind
        d = self.default
        if isinstance(d, bool):
            return "bool"
        if isinstance(d, int):
            return "int"
        if isinstance(d, float):
            return "double"
        if isinstance(d, str):
            return "string"
        if isinstance(d, list | tuple) and d and all(isinstance(x, str) for x in d):
            return "string_array"
        if isinstance(d, list | tuple) and d:
            return "double_array"
        raise NodeConfigError(f"parameter {self.name}: give kind= for the empty default {d!r}")

    def descriptor(self) -> ParameterDescriptor:
        desc = ParameterDescriptor(name=self.name, type=_TYPES[self.type], description=self.description,
                                   read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = f"one of: {', '.join(self.choices)}"
        if self.type == "int" and (self.low is not None or self.high is not None):
            desc.integer_range = [IntegerRange(from_value=int(self.low if self.low is not None else -2**62),
                                               to_value=int(self.high if self.high is not None else 2**62), step=1)]
        elif self.type == "double" and (self.low is not None or self.high is not None):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(self.low if self.low is not None else -1e300),
                to_value=float(self.high if self.high is not None else 1e300), step=0.0)]
        return desc

    def validate(self, value: Any) -> str | None:
        """Why `value` is not acceptable for this parameter, or None."""
        kind = self.type
        if kind in ("int", "double"):
            if not np.isfinite(value):
                return f"{self.name} must be finite, got {value}"
            if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
                return f"{self.name}={value} is outside [{self.low}, {self.high}]"
        if kind == "double_array":
            arr = np.asarray(list(value), dtype=float)
            if not np.all(np.isfinite(arr)):
                return f"{self.name} has non-finite values: {list(value)}"
            if (self.low is not None and np.any(arr < self.low)) or (self.high is not None and np.any(arr > self.high)):
                return f"{self.name} values must be in [{self.low}, {self.high}], got {list(value)}"
        if self.choices:
            items = list(value) if kind == "string_array" else [value]
            bad = [v for v in items if v not in self.choices]
            if bad:
                return f"{self.name}: {bad[0]!r} is not one of {list(self.choices)}"
        return self.check(value) if self.check is not None else None


class Params:
    """The validated values of a node's parameters, kept current by a post-set callback.

    Every parameter is declared with its type, range and description; an on-set callback rejects bad
    values (start-up overrides from `--params-file`/`-p` included) with a reason naming the value.
    `cross_check(values) -> reason | None` sees all values at once (e.g. names that must agree).
    """

    def __init__(self, node: Node, specs: Sequence[Param],
                 cross_check: Callable[[dict[str, Any]], str | None] | None = None,
                 on_change: Callable[[set[str]], None] | None = None):
        self.node, self.cross_check, self.on_change = node, cross_check, None
        self.specs = {s.name: s for s in specs}
        self.values: dict[str, Any] = {s.name: _plain(s.default) for s in specs}
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)
        self._declaring = True  # the cross-check waits for every value (overrides of later ones included)
        for spec in specs:
            self._declare(spec)
        self._declaring = False
        reason = cross_check(dict(self.values)) if cross_check else None
        if reason:
            raise NodeConfigError(f"node {node.get_name()}: {reason}")
        self.on_change = on_change  # from now on (declaration itself is not a change)

    def _declare(self, spec: Param) -> None:
        empty = isinstance(spec.default, list | tuple) and not spec.default
        value = _UNSET[spec.type] if empty else spec.default
        try:
            param = self.node.declare_parameter(spec.name, value, spec.descriptor())
        except (InvalidParameterValueException, ParameterException) as err:
            raise NodeConfigError(f"node {self.node.get_name()}: parameter {spec.name}: {err}") from None
        if param.type_ != Parameter.Type.NOT_SET:
            self.values[spec.name] = _plain(param.value)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        proposed = dict(self.values)
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None or p.type_ == Parameter.Type.NOT_SET:
                continue
            reason = spec.validate(_plain(p.value))
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            proposed[p.name] = _plain(p.value)
        if self.cross_check is not None and not self._declaring and all(p.name in self.values for p in params):
            reason = self.cross_check(proposed)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        changed = set()
        for p in params:
            if p.name in self.specs and p.type_ != Parameter.Type.NOT_SET:
                self.values[p.name] = _plain(p.value)
                changed.add(p.name)
        if changed and self.on_change is not None:
            self.on_change(changed)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]


def _plain(value: Any) -> Any:
    """Parameter values as plain Python (arrays become lists)."""
    if isinstance(value, list | tuple) or hasattr(value, "tolist"):
        return list(value.tolist() if hasattr(value, "tolist") else value)
    return value


def robot_param(default: str = "theo") -> Param:
    from lwl2_ros.core.robot.robot_spec import load_robot

    def known(name: str) -> str | None:
        try:
            load_robot(name)
        except Lwl2Error as err:
            return str(err)
        return None

    return Param("robot", default, "robot name (a folder in models/) or path to a robot folder", check=known,
                 read_only=True)


def period_param(what: str = "control") -> Param:
    return Param("control_period_s", 0.0, f"{what} period [s]; 0 = the robot's control period (robot.yaml)",
                 low=0.0, high=0.1, read_only=True)


def velocity_scale_param(what: str = "a command") -> Param:
    return Param("velocity_scale", 1.0, f"fraction of the URDF velocity limits {what} may use", low=0.01, high=1.0,
                 read_only=True)


# ------------------------------------------------------------------------------------------ diagnostics
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Reporter:
    """Logs and `/diagnostics` for one node: `status` for periodic summaries, `problem` for refused input
    (counted per kind, each kind logged and published at most every `throttle_s`), `note` for odd input that is
    counted but not refused (`noted`, e.g. `stamp`).

    Every status carries `verdict_path` (`native` or `python`, `native.verdict_path()`), logged once at start; a
    missing native extension without LWL2_NATIVE=0 stops the node here with the error that names the fix."""

    def __init__(self, node: Node, hardware_id: str = "", throttle_s: float = 0.2):
        from lwl2_ros.core import native

        self.node, self.hardware_id, self.throttle_s = node, hardware_id, throttle_s
        self.name = f"lwl2_ros/{node.get_name()}"
        self.verdict_path = native.verdict_path()  # raises NativeError (an Lwl2Error) naming the fix
        node.get_logger().info(native.verdict_path_note())
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, DIAG_QOS)
        self.counts: Counter[str] = Counter()
        self.noted: Counter[str] = Counter()
        self._last: dict[str, float] = {}

    def status(self, level: bytes, message: str, values: dict[str, Any] | None = None) -> None:
        st = DiagnosticStatus(level=level, name=self.name, message=message, hardware_id=self.hardware_id)
        values = {**(values or {}), "verdict_path": self.verdict_path}
        st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(arr)

    def problem(self, kind: str, message: str, level: bytes = WARN, **values: Any) -> None:
        """A refused input or a held command: count it, log and publish it (throttled per kind)."""
        self.counts[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e9) < self.throttle_s:
            return
        self._last[kind] = now
        log = self.node.get_logger()
        if level == ERROR:  # separate call sites: rclpy refuses one call site logging at two severities
            log.error(f"{kind}: {message}")
        elif level == WARN:
            log.warning(f"{kind}: {message}")
        else:
            log.info(f"{kind}: {message}")
        self.status(level, f"{kind}: {message}", {"kind": kind, "count": self.counts[kind], **values})

    def note(self, kind: str, message: str, **values: Any) -> None:
        """Odd input that is used anyway (not a refusal): count it in `noted`, log and publish it as a WARN (throttled
        per kind, like `problem`)."""
        self.noted[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e9) < self.throttle_s:
            return
        self._last[kind] = now
        self.node.get_logger().warning(f"{kind}: {message}")
        self.status(WARN, f"{kind}: {message}", {"kind": kind, "count": self.noted[kind], **values})


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


# ------------------------------------------------------------------------------------------ stamps and time
def stamp_ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_stamp(frame) -> tuple[Time, int]:
    """(header stamp, the same in ns) of a parsed CDR message (`cdr.PoseArrayFrame`, `cdr.JointStateFrame`)."""
    stamp = Time(sec=frame.sec, nanosec=frame.nanosec)
    return stamp, stamp_ns(stamp)


def to_stamp(ns: int) -> Time:
    return Time(sec=int(ns) // 1_000_000_000, nanosec=int(ns) % 1_000_000_000)


def steady_clock() -> Clock:
    """Control loops run on the steady clock, also under `use_sim_time` (stamps use the node clock)."""
    return Clock(clock_type=ClockType.STEADY_TIME)


# ------------------------------------------------------------------------------------------ conversions
class JointMap:
    """sensor_msgs/JointState ↔ (n,) arrays in a robot's controlled-joint order, matched by name."""

    def __init__(self, names: Iterable[str]):
        self.names = tuple(names)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.codec = JointStateCodec(self.names)

    @property
    def n(self) -> int:
        return len(self.names)

    def read(self, msg: JointState, allow_extra: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """(q (n,), v (n,) or None). Raises NodeInputError on mismatched lengths, unknown (unless
        `allow_extra`), missing or duplicate names, and NaN/inf values."""
        return self._arrange(tuple(msg.name), np.asarray(msg.position, dtype=float),
                             np.asarray(msg.velocity, dtype=float), allow_extra)

    def read_cdr(self, data: bytes, allow_extra: bool = False) -> tuple[np.ndarray, np.ndarray | None, JointStateFrame]:
        """`read` of a serialized JointState (a raw subscription's bytes); also returns the parsed frame."""
        frame = self.codec.decode(data)
        q, v = self._arrange(frame.names, frame.position, frame.velocity, allow_extra)
        return q, v, frame

    def _arrange(self, names: tuple[str, ...], pos: np.ndarray, vel: np.ndarray,
                 allow_extra: bool) -> tuple[np.ndarray, np.ndarray | None]:
        if pos.shape != (len(names),):
            raise NodeInputError(f"wrong array length: {len(names)} joint names but {pos.size} positions")
        if vel.size not in (0, len(names)):
            raise NodeInputError(f"wrong array length: {len(names)} joint names but {vel.size} velocities")
        if names == self.names:
            q, v = pos.copy(), (vel.copy() if vel.size else None)
        else:
            if len(set(names)) != len(names):
                raise NodeInputError(f"duplicate joint names in {list(names)}")
            unknown = [n for n in names if n not in self.index]
            if unknown and not allow_extra:
                raise NodeInputError(f"unknown joint names {unknown}; this robot's joints: {list(self.names)}")
            missing = [n for n in self.names if n not in names]
            if missing:
                raise NodeInputError(f"missing joints {missing} (got {list(names)})")
            where = {n: i for i, n in enumerate(names)}
            order = np.array([where[n] for n in self.names], dtype=int)
            q, v = pos[order], (vel[order] if vel.size else None)
        if not np.isfinite(q).all() or (v is not None and not np.isfinite(v).all()):
            bad = [self.names[i] for i in np.flatnonzero(~np.isfinite(q))]
            raise NodeInputError(f"NaN/inf joint values{' in ' + str(bad) if bad else ' (velocities)'}")
        return q, v

    def msg(self, q: np.ndarray, v: np.ndarray | None = None, stamp: Time | None = None,
            frame_id: str = "") -> JointState:
        out = JointState(name=list(self.names))
        out.position = _doubles(q)  # array('d'): taken as is, where a list is checked value by value
        if v is not None:
            out.velocity = _doubles(v)
        if stamp is not None:
            out.header.stamp = stamp
        out.header.frame_id = frame_id
        return out

    def cdr(self, q: np.ndarray, v: np.ndarray | None = None, stamp: Time | None = None,
            frame_id: str = "") -> bytes:
        """`msg`, serialized (for `Publisher.publish(bytes)`: no Python message is built)."""
        sec, nanosec = (stamp.sec, stamp.nanosec) if stamp is not None else (0, 0)
        return self.codec.encode(q, v, sec, nanosec, frame_id)


def _doubles(values: np.ndarray) -> array.array:
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


class SkeletonMap:
    """geometry_msgs/PoseArray (positions in the order of `joints`) → (7, 3) KEYPOINTS and the (2, 3) hips."""

    def __init__(self, joints: Sequence[str], keypoints: dict[str, str] | Sequence[str] | None = None,
                 hips: Sequence[str] = ("r_hip", "l_hip")):
        self.joints = tuple(joints)
        if not self.joints:
            raise NodeInputError("no skeleton joint names: set parameter skeleton.joints or publish "
                                 f"{SKELETON_INFO}")
        if keypoints is None or len(keypoints) == 0:
            kp = {k: k for k in KEYPOINTS}
        elif isinstance(keypoints, dict):
            kp = dict(keypoints)
        else:
            if len(keypoints) != len(KEYPOINTS):
                raise NodeInputError(f"skeleton.keypoints needs {len(KEYPOINTS)} joint names (for {list(KEYPOINTS)}), "
                                     f"got {len(keypoints)}")
            kp = dict(zip(KEYPOINTS, keypoints))
        missing = [k for k in KEYPOINTS if k not in kp]
        if missing:
            raise NodeInputError(f"keypoints {missing} are not mapped to skeleton joints")
        unknown = sorted({kp[k] for k in KEYPOINTS} - set(self.joints))
        if unknown:
            raise NodeInputError(f"unknown joint names {unknown} in the keypoint map; skeleton joints: "
                                 f"{list(self.joints)}")
        self.keypoints = {k: kp[k] for k in KEYPOINTS}
        self.kp_index = [self.joints.index(kp[k]) for k in KEYPOINTS]  # 7 rows of the PoseArray
        hips = tuple(hips)
        self.hip_index = ([self.joints.index(h) for h in hips]
                          if len(hips) == 2 and all(h in self.joints for h in hips) else None)  # 2 rows or None

    def read(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(J, 3) joint positions of a PoseArray → ((7, 3) keypoints, (2, 3) hip line or None);
        NodeInputError on a wrong pose count or NaN. (The rows as floats, then plain indexing: on 7 + 2 rows
        that is cheaper than numpy's fancy indexing and finiteness tests, per frame of a live stream.)"""
        if len(pts) != len(self.joints):
            raise NodeInputError(f"wrong array length: PoseArray has {len(pts)} poses, the skeleton names "
                                 f"{len(self.joints)} joints")
        rows = pts.tolist()
        kp = [rows[i] for i in self.kp_index]
        bad = [KEYPOINTS[i] for i, p in enumerate(kp) if not all(map(math.isfinite, p))]
        if bad:
            raise NodeInputError(f"NaN/missing joints {bad} in the frame")
        hips = None
        if self.hip_index is not None:
            hips = [rows[i] for i in self.hip_index]
            if not all(math.isfinite(c) for p in hips for c in p):
                hips = None  # the hips only set the heading: fall back to the shoulder line
        return np.array(kp), None if hips is None else np.array(hips)


def pose_array(points: np.ndarray, stamp: Time, frame_id: str = "world") -> PoseArray:
    """(J, 3) positions → PoseArray with identity orientations."""
    from geometry_msgs.msg import Pose

    msg = PoseArray()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    poses = []
    for x, y, z in np.asarray(points, dtype=float).tolist():
        p = Pose()
        p.position.x, p.position.y, p.position.z = x, y, z
        p.orientation.w = 1.0
        poses.append(p)
    msg.poses = poses
    return msg


# ------------------------------------------------------------------------------------------ robot models
@dataclass
class RobotModels:
    """One node's own kinematics, capsules, exact checkers and feasibility check (never shared between nodes,
    so each gate is independent and Pinocchio data is not shared across callbacks)."""

    kin: Any
    caps: Any
    exact: Any
    checker: Any

    @classmethod
    def load(cls, robot: str, second_opinion: bool = False) -> RobotModels:
        from lwl2_ros.core.collision.capsules import CapsuleModel
        from lwl2_ros.core.collision.exact_collision import CoalExactChecker
        from lwl2_ros.core.robot.kinematics import RobotKinematics
        from lwl2_ros.core.safety.feasibility import FeasibilityChecker

        kin = RobotKinematics(robot)
        caps = CapsuleModel(kin)
        exact = CoalExactChecker(kin, caps.urdf)
        return cls(kin, caps, exact, FeasibilityChecker(kin, caps, exact, second_opinion=second_opinion))

    def period(self, value: float) -> float:
        """A `control_period_s` parameter: 0 means the robot's own."""
        return float(value) if value > 0 else float(self.kin.spec.control_period_s)

    def pose_check(self, what: str) -> Callable[[Any], str | None]:
        """Validator of a double_array pose parameter: empty (default) or n values within the limits, feasible."""
        def check(value: Any) -> str | None:
            q = np.asarray(list(value), dtype=float)
            if q.size == 0:
                return None
            if q.shape != (self.kin.n,):
                return f"{what} needs {self.kin.n} values ({', '.join(self.kin.joint_names)}), got {q.size}"
            report = self.checker.check(q)
            return None if report.ok else f"{what} is not safe: {'; '.join(report.reasons[:3])}"
        return check


# ------------------------------------------------------------------------------------------ running nodes
EXECUTORS = ("events", "single", "multi")


def make_executor(threads: int = 1):
    """The executor of a node process: $LWL2_EXECUTOR = events (default: rclpy's C++ EventsExecutor, driven
    by spin_once; it dispatches a message for about half the CPU of the Python SingleThreadedExecutor: at
    240 Hz on two cores the separate node processes lose nothing under it in a quiet minute, ~40% under the
    SingleThreadedExecutor), single (SingleThreadedExecutor) or multi (MultiThreadedExecutor); `threads` > 1
    means multi."""
    import os

    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

    kind = os.environ.get("LWL2_EXECUTOR", "events").strip().lower()
    if kind not in EXECUTORS:
        raise NodeConfigError(f"LWL2_EXECUTOR must be one of {list(EXECUTORS)}, got {kind!r}")
    if threads > 1 or kind == "multi":
        return MultiThreadedExecutor(num_threads=max(2, threads))
    if kind == "single":
        return SingleThreadedExecutor()
    from rclpy.experimental.events_executor import EventsExecutor

    return EventsExecutor()


def spin_executor(executor, until: Callable[[], bool] | None = None) -> None:
    """Spin until the context shuts down (or `until()` is true). spin_once in a loop: the EventsExecutor's
    own spin() of these wheels does not dispatch, its spin_once does."""
    import rclpy

    while rclpy.ok() and not (until is not None and until()):
        executor.spin_once(timeout_sec=0.1)


def freeze_startup_objects() -> int:
    """Collect once, then move every object alive (models, message modules, parameters: ~60,000 in a
    retargeter process) out of the cyclic garbage collector's reach (`gc.freeze`): a full collection then
    scans only what the stream allocated since, instead of pausing the process ~40 ms (measured on this
    machine) every minute or so in the middle of a stream. Returns the number of frozen objects."""
    import gc

    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


def spin_nodes(makers: Sequence[Callable[[], Node]], name: str, args: list[str] | None = None,
               threads: int = 1) -> None:
    """rclpy.init, build the nodes, spin them on one executor (SingleThreaded, or MultiThreaded with
    `threads` > 1) until SIGINT/SIGTERM, then clean up. A configuration error exits with status 2."""
    import signal
    import threading

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    # SIGINT and SIGTERM only ask the spin loop to stop: it ends after the callback that runs, and ROS shuts
    # down after that. (rclpy's own handlers shut the context down at once, under a running callback, whose
    # next publish then fails; they would also let KeyboardInterrupt land at a random place.)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    executor = make_executor(threads)
    code = 0
    try:
        for make in makers:
            nodes.append(make())
            executor.add_node(nodes[-1])
        freeze_startup_objects()
        spin_executor(executor, until=stop.is_set)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Lwl2Error as err:  # a bad configuration: say why and exit (bad input never gets here)
        rclpy.logging.get_logger(name).fatal(str(err))
        code = 2
    except Exception:  # a callback that ran into the shutdown a signal started (publish on a dead context)
        if rclpy.ok():
            raise
    finally:
        # take the nodes off the executor first: the C++ EventsExecutor aborted the process once in CI
        # ("Destroying callback manager with callbacks remaining") when shut down with them still added
        for node in nodes:
            try:
                executor.remove_node(node)
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"removing {node.get_name()}: {err}")
        executor.shutdown(timeout_sec=1.0)
        for node in reversed(nodes):
            try:
                node.destroy_node()
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"destroying {node.get_name()}: {err}")
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)
