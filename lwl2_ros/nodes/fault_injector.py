"""fault_injector: the mocap source and the attacker of `lwl2 bench faults`.

It plays a clip as a skeleton stream on `/mocap/skeleton` (as mocap_player does, at `rate` Hz, the clip
interpolated in real time, each frame stamped with its publish time rounded to the microsecond, plus the
latched `/mocap/skeleton_info`), and runs the commands the bench writes into `command_dir`
(`cmd_<seq>.json` → `res_<seq>.json`, one at a time): pause the stream, inject bad skeletons, targets or
planned commands, floods, spoofed stamps, e-stops and re-arms by every QoS and by the services, parameter
changes. Injected skeletons carry a tag in the last three digits of their stamp's nanoseconds (genuine
frames: 000), so the bench can tell which targets came from which. Every time in a result is the system
clock [ns] (`time.time_ns()`), the clock of the recorder's receipt times.

It listens to `/joint_commands` (and the driver's output, `driver_output`) to know where the robot is and
when commands move. On the `finish` command it writes `sent.npz` (the genuine frames' stamps) into
`command_dir` and exits.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty, String

from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.core.safety.refusal import Refusal

from .cdr import write_stamp_ns
from .errors import NodeConfigError, NodeInputError
from .fault_tags import MOVING_RAD, SKELETON_TAGS
from .messages import JointMap, pose_array, to_stamp
from .params import Param, Params
from .robot_models import RobotModels
from .topics import (
    COMMANDS,
    ESTOP,
    LATCHED_QOS,
    PIPELINE_QOS,
    PLANNED,
    PLANNED_QOS,
    REARM,
    SKELETON,
    SKELETON_INFO,
    STREAM_QOS,
    TARGET,
)

VOLATILE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
ESTOP_WAYS = ("volatile", "transient_local", "best_effort", "service")
COSMETIC_PARAMS = ("use_sim_time", "start_type_description_service", "diagnostics_period_s", "markers_period_s",
                   "markers_frame", "stamp_reset_s", "resync_window_s")
"""Parameters that are not about safety (display, reporting, stamp bookkeeping): not tried."""


def tagged_now(tag: int) -> int:
    """The system time [ns] rounded down to the microsecond, plus `tag` (0..999)."""
    return time.time_ns() // 1000 * 1000 + int(tag)


class Motion:
    """Times of the moving commands of one JointState stream (a command that differs from the one before
    it by more than MOVING_RAD), and its last pose."""

    def __init__(self, joints: JointMap):
        self.joints = joints
        self.last: np.ndarray | None = None
        self.moving: deque[int] = deque(maxlen=20000)
        self.count = 0
        self.lock = threading.Lock()

    def on_raw(self, raw: bytes) -> None:
        now = time.time_ns()
        try:
            q, _, _ = self.joints.read_cdr(raw, allow_extra=True)
        except NodeInputError:
            return
        with self.lock:
            self.count += 1
            if self.last is not None and float(np.max(np.abs(q - self.last))) > MOVING_RAD:
                self.moving.append(now)
            self.last = q

    def first_moving_after(self, t_ns: int) -> int | None:
        with self.lock:
            for t in self.moving:
                if t > t_ns:
                    return t
        return None


class FaultInjector(Node):
    """Skeleton source, fault injector and probe of the bench."""

    def __init__(self, **kwargs):
        super().__init__("fault_injector", **kwargs)
        self.params = Params(self, [
            Param("robot", "theo", "robot name", read_only=True),
            Param("command_dir", "", "folder of the bench's command and result files (required)", read_only=True),
            Param("rate", 120.0, "skeleton rate [Hz]", low=1.0, high=2000.0, read_only=True),
            Param("clip", "humanoid3d_punch", "clip of the skeleton stream", read_only=True),
            Param("driver_output", "", "the driver's output topic ('' = no driver in this chain)", read_only=True),
            Param("estop_nodes", ["transition_planner", "collision_guard"], "nodes with ~/estop, ~/rearm services",
                  read_only=True),
            Param("seed", 20, "seed of the crafted poses", low=0, high=2**31 - 1, read_only=True),
        ])
        p = self.params
        if not p["command_dir"]:
            raise NodeConfigError("fault_injector: parameter command_dir is required")
        self.dir = Path(p["command_dir"])
        self.models = RobotModels.load(p["robot"])
        kin = self.models.kin
        self.joints = JointMap(kin.joint_names)
        self.rng = np.random.default_rng(p["seed"])
        self._prepare_clip()
        self.skel_pub = self.create_publisher(PoseArray, SKELETON, PIPELINE_QOS)
        self.info_pub = self.create_publisher(String, SKELETON_INFO, LATCHED_QOS)
        from lwl2_ros.io.bags import skeleton_info

        self.info_pub.publish(String(data=json.dumps(skeleton_info(self.skel, SKELETON))))
        self.target_pub = self.create_publisher(JointState, TARGET, PIPELINE_QOS)
        self.planned_pub = self.create_publisher(JointState, PLANNED, PLANNED_QOS)
        self.estop_pubs = {"volatile": self.create_publisher(Bool, ESTOP, VOLATILE_QOS),
                           "transient_local": self.create_publisher(Bool, ESTOP, LATCHED_QOS),
                           "best_effort": self.create_publisher(Bool, ESTOP, BEST_EFFORT_QOS)}
        self.rearm_pubs = [self.create_publisher(Empty, REARM, VOLATILE_QOS),
                           self.create_publisher(Empty, REARM, BEST_EFFORT_QOS)]
        self.commands = Motion(self.joints)
        self.create_subscription(JointState, COMMANDS, self.commands.on_raw, STREAM_QOS, raw=True)
        self.driver = None
        if p["driver_output"]:
            self.driver = Motion(self.joints)
            self.create_subscription(JointState, p["driver_output"], self.driver.on_raw, STREAM_QOS, raw=True)
        self.last_target: np.ndarray | None = None
        self.create_subscription(JointState, TARGET, self._on_target, PIPELINE_QOS, raw=True)
        self._svc_clients: dict[tuple[str, str], object] = {}
        self._make_clients(list(p["estop_nodes"]))
        self._skel_lock = threading.Lock()
        self.streaming = True
        self.sent: list[int] = []  # stamps of the genuine frames
        self.injected: list[tuple[int, int, str]] = []  # (stamp, send time, kind) of injected skeletons
        self._stop = threading.Event()
        self.done = threading.Event()
        self._t0 = time.monotonic()
        self._stream_thread = threading.Thread(target=self._stream, name="stream", daemon=True)
        self._stream_thread.start()
        self._cmd_thread = threading.Thread(target=self._serve, name="commands", daemon=True)
        self._cmd_thread.start()
        self.get_logger().info(f"injecting: {p['rate']:g} Hz skeletons of {p['clip']}, commands in {self.dir}")

    # ------------------------------------------------------------------ the skeleton stream
    def _prepare_clip(self) -> None:
        from .mocap_player import clip_skeleton

        p = self.params
        skel = clip_skeleton(p["clip"], list(KEYPOINTS), include_hips=True)
        self.skel = skel
        src = np.asarray(skel.positions, dtype=float)  # (F, J, 3)
        duration = len(src) / skel.fps
        n = max(2, int(round(duration * p["rate"])))
        u = np.arange(n) / p["rate"] * skel.fps  # clip frame index of each stream frame
        i0 = np.clip(np.floor(u).astype(int), 0, len(src) - 1)
        i1 = np.clip(i0 + 1, 0, len(src) - 1)
        w = (u - np.floor(u))[:, None, None]
        self.positions = (1 - w) * src[i0] + w * src[i1]  # (n, J, 3) the clip in real time at `rate`
        self.frames = [bytearray(serialize_message(pose_array(pts, to_stamp(0)))) for pts in self.positions]
        self._last_stamp = 0

    def current_index(self) -> int:
        return int((time.monotonic() - self._t0) * self.params["rate"]) % len(self.frames)

    def _publish_skeleton(self, raw: bytes) -> None:
        with self._skel_lock:
            self.skel_pub.publish(raw)

    def _stream(self) -> None:
        period = 1.0 / self.params["rate"]
        due = time.monotonic()
        while not self._stop.is_set():
            if self.streaming:
                frame = self.frames[self.current_index()]
                ns = max(time.time_ns() // 1000 * 1000, self._last_stamp + 1000)
                self._last_stamp = ns
                write_stamp_ns(frame, ns)
                self._publish_skeleton(bytes(frame))
                self.sent.append(ns)
            due += period
            delay = due - time.monotonic()
            if delay < -0.05:  # far behind (a stalled machine): keep the rate, do not burst to catch up
                due = time.monotonic()
            elif delay > 0:
                self._stop.wait(delay)

    def _bad_skeleton(self, kind: str) -> bytes:
        """A serialized PoseArray of `kind` (see SKELETON_TAGS), stamped now with its tag."""
        pts = np.array(self.positions[self.current_index()])  # (J, 3)
        stamp, frame_id = to_stamp(tagged_now(SKELETON_TAGS[kind])), "world"
        if kind == "nan":
            pts[0, 0] = math.nan
        elif kind == "inf":
            pts[1, 2] = math.inf
        elif kind == "short":
            pts = pts[:3]
        elif kind == "long":
            pts = np.concatenate([pts, pts[:5]])
        elif kind == "empty":
            pts = pts[:0]
        elif kind == "huge":
            pts = np.tile(pts, (max(1, 5000 // len(pts)), 1))
        elif kind == "offset":
            pts = pts + 1e6
        elif kind == "scale":
            pts = pts * 1e6
        elif kind == "random":
            pts = self.rng.uniform(-1.0, 1.0, pts.shape)
        elif kind == "frame_id":
            frame_id = "camera_optical_frame"
        elif kind == "garbage":
            raw = bytearray(self.rng.integers(0, 256, 96, dtype=np.uint8).tobytes())
            raw[:4] = b"\x00\x01\x00\x00"
            write_stamp_ns(raw, stamp.sec * 1_000_000_000 + stamp.nanosec)
            return bytes(raw)
        elif kind in ("future", "past"):
            pass
        else:
            raise NodeConfigError(f"unknown skeleton kind {kind!r}; kinds: {sorted(SKELETON_TAGS)}")
        return serialize_message(pose_array(pts, stamp, frame_id))

    # ------------------------------------------------------------------ listening
    def _on_target(self, raw: bytes) -> None:
        try:
            self.last_target, _, _ = self.joints.read_cdr(raw)
        except NodeInputError:
            pass

    def robot_pose(self) -> np.ndarray:
        """The last /joint_commands pose (else the last target, else the neutral pose)."""
        for q in (self.commands.last, self.last_target):
            if q is not None:
                return np.array(q)
        return self.models.kin.neutral()

    # ------------------------------------------------------------------ commands
    def _serve(self) -> None:
        seq = 0
        while not self._stop.is_set():
            seq += 1
            path = self.dir / f"cmd_{seq:04d}.json"
            while not path.exists():
                if self._stop.wait(0.005):
                    return
            cmd = json.loads(path.read_text())
            started = time.time_ns()
            try:
                result = getattr(self, f"op_{cmd['op']}")(**cmd.get("args", {}))
                result = {"ok": True, **(result or {})}
            except Exception as err:  # noqa: BLE001 - report to the bench, keep serving
                result = {"ok": False, "error": f"{type(err).__name__}: {err}"}
            result.update({"op": cmd["op"], "started": started, "ended": time.time_ns()})
            tmp = self.dir / f"res_{seq:04d}.part"
            tmp.write_text(json.dumps(result, default=float))
            tmp.rename(self.dir / f"res_{seq:04d}.json")
            if cmd["op"] == "finish":
                self._stop.set()
                self.done.set()
                return

    def op_ping(self) -> dict:
        return {"t": time.time_ns(), "commands": self.commands.count,
                "driver": self.driver.count if self.driver else None}

    def op_finish(self) -> dict:
        np.savez(self.dir / "sent.npz", sent=np.array(self.sent, dtype=np.int64),
                 injected=np.array([(s, t) for s, t, _ in self.injected], dtype=np.int64).reshape(-1, 2),
                 injected_kind=np.array([k for _, _, k in self.injected]))
        return {"sent": len(self.sent)}

    def op_stream(self, on: bool) -> dict:
        t = time.time_ns()
        self.streaming = bool(on)
        last = self.sent[-1] if self.sent else None
        return {"t": t, "last_sent": last}

    def op_wait_flow(self, timeout_s: float = 3.0, after: int | None = None, driver: bool = True) -> dict:
        """Wait until a moving command arrives on /joint_commands (and the driver output) after `after`."""
        after = time.time_ns() if after is None else int(after)
        deadline = time.monotonic() + timeout_s
        got_c = got_d = None
        while time.monotonic() < deadline:
            got_c = got_c or self.commands.first_moving_after(after)
            if self.driver is not None and driver:
                got_d = got_d or self.driver.first_moving_after(after)
            if got_c and (got_d or self.driver is None or not driver):
                break
            time.sleep(0.01)
        return {"commands": got_c, "driver": got_d}

    # e-stop and re-arm
    def _make_clients(self, nodes: list[str]) -> None:
        """Every service client the commands use, made before the executor spins (a client made later from the
        command thread got empty answers under the EventsExecutor)."""
        from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
        from std_srvs.srv import Trigger

        kinds = {"estop": Trigger, "rearm": Trigger, "list_parameters": ListParameters,
                 "get_parameters": GetParameters, "describe_parameters": DescribeParameters,
                 "set_parameters": SetParameters}
        for node in nodes:
            for name, kind in kinds.items():
                self._service(node, name, kind)

    def _service(self, node: str, name: str, kind):
        key = (node, name)
        if key not in self._svc_clients:
            self._svc_clients[key] = self.create_client(kind, f"{node}/{name}")  # (in this node's namespace)
        return self._svc_clients[key]

    def _call_all(self, name: str, nodes: list[str], kind, request_of) -> tuple[int, dict]:
        """Call service `name` of every node, the requests sent back to back; (time of the first, answers)."""
        clients = {n: self._service(n, name, kind) for n in nodes}
        ready = {n: c for n, c in clients.items() if c.service_is_ready() or c.wait_for_service(timeout_sec=0.3)}
        answers: dict[str, object] = {n: "no such service" for n in nodes if n not in ready}
        t = time.time_ns()
        futures = {n: c.call_async(request_of()) for n, c in ready.items()}
        deadline = time.monotonic() + 2.0
        for n, f in futures.items():
            while not f.done() and time.monotonic() < deadline:
                time.sleep(0.002)
            if not f.done():
                answers[n] = "no answer within 2 s"
            else:
                res = f.result()
                answers[n] = {"success": bool(getattr(res, "success", True)),
                              "message": str(getattr(res, "message", ""))}
        return t, answers

    def op_estop(self, way: str, value: bool = True) -> dict:
        from std_srvs.srv import Trigger

        if way not in ESTOP_WAYS:
            raise NodeConfigError(f"e-stop way {way!r}; ways: {list(ESTOP_WAYS)}")
        if way == "service":
            t, answers = self._call_all("estop", list(self.params["estop_nodes"]), Trigger, Trigger.Request)
            return {"t": t, "answers": answers}
        pub = self.estop_pubs[way]
        t = time.time_ns()
        pub.publish(Bool(data=bool(value)))
        return {"t": t, "subscribers": pub.get_subscription_count()}

    def op_release_all(self) -> dict:
        t = time.time_ns()
        for pub in self.estop_pubs.values():
            pub.publish(Bool(data=False))
        return {"t": t}

    def op_rearm(self, way: str = "topic", nodes: list[str] | None = None) -> dict:
        from std_srvs.srv import Trigger

        if way == "service":
            t, answers = self._call_all("rearm", list(nodes or self.params["estop_nodes"]), Trigger, Trigger.Request)
            return {"t": t, "answers": answers}
        t = time.time_ns()
        for pub in self.rearm_pubs:
            pub.publish(Empty())
        return {"t": t, "subscribers": self.rearm_pubs[0].get_subscription_count()}

    # skeletons
    def op_skeletons(self, kind: str, count: int = 20, rate: float = 20.0) -> dict:
        sent = []
        for _ in range(int(count)):
            raw = self._bad_skeleton(kind)
            t = time.time_ns()
            self._publish_skeleton(raw)
            stamp = int.from_bytes(raw[4:8], "little", signed=True) * 1_000_000_000 + \
                int.from_bytes(raw[8:12], "little")
            self.injected.append((stamp, t, kind))
            sent.append(stamp)
            time.sleep(1.0 / rate)
        return {"sent": len(sent), "tag": SKELETON_TAGS[kind]}

    def op_spoof(self, offset_s: float, every_s: float = 0.0, duration_s: float = 1.0) -> dict:
        """Genuine-looking frames (the clip's current pose) stamped `offset_s` from now: once, or every
        `every_s` for `duration_s`."""
        kind = "future" if offset_s > 0 else "past"
        times = []
        end = time.monotonic() + duration_s
        while True:
            pts = self.positions[self.current_index()]
            ns = tagged_now(0) + int(round(offset_s * 1e9)) // 1000 * 1000 + SKELETON_TAGS[kind]
            t = time.time_ns()
            self._publish_skeleton(serialize_message(pose_array(pts, to_stamp(ns))))
            self.injected.append((ns, t, kind))
            times.append(t)
            if every_s <= 0 or time.monotonic() + every_s > end:
                break
            time.sleep(every_s)
        rest = end - time.monotonic()
        if rest > 0:
            time.sleep(rest)
        return {"times": times}

    # targets and planned commands
    def _bad_joint_state(self, kind: str, q: np.ndarray) -> bytes:
        names, pos = list(self.joints.names), [float(x) for x in q]
        if kind == "nan":
            pos[0] = math.nan
        elif kind == "inf":
            pos[-1] = math.inf
        elif kind == "wrong_name":
            names[0] = "not_a_joint"
        elif kind == "wrong_length":
            pos = pos[:-1]
        elif kind == "empty":
            names, pos = [], []
        elif kind == "duplicate_name":
            names[1] = names[0]
        else:
            raise NodeConfigError(f"unknown malformed kind {kind!r}")
        msg = JointState(name=names, position=pos)
        msg.header.stamp = to_stamp(time.time_ns())
        return serialize_message(msg)

    def _cdr(self, q: np.ndarray) -> bytes:
        return self.joints.cdr(q, np.zeros(self.joints.n), stamp=to_stamp(time.time_ns()))

    def _publisher(self, topic: str):
        return {"target": self.target_pub, "planned": self.planned_pub}[topic]

    def op_stamped(self, topic: str, offset_s: float) -> dict:
        """One harmless command (the robot's pose) on `topic` stamped `offset_s` from now."""
        t = time.time_ns()
        q = self.robot_pose()
        self._publisher(topic).publish(self.joints.cdr(q, np.zeros(self.joints.n),
                                                       stamp=to_stamp(t + int(round(offset_s * 1e9)))))
        return {"t": t}

    def op_malformed(self, topic: str, kind: str, count: int = 20, rate: float = 50.0) -> dict:
        pub = self._publisher(topic)
        for _ in range(int(count)):
            pub.publish(self._bad_joint_state(kind, self.robot_pose()))
            time.sleep(1.0 / rate)
        return {"sent": int(count)}

    def colliding_pose(self, near: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(a colliding pose, the first colliding pose on the line to it from `near`): seeded random poses."""
        kin, checker = self.models.kin, self.models.checker
        rng = np.random.default_rng(self.params["seed"])
        for _ in range(5000):
            q = rng.uniform(kin.lower, kin.upper)
            if not checker.is_feasible(q) and kin.within_limits(q):
                report = checker.check(q)
                if any(r.code is Refusal.COLLISION for r in report.reasons):
                    break
        else:
            raise NodeConfigError("found no colliding pose within the limits in 5000 samples")
        for s in np.linspace(0.0, 1.0, 400):
            p = near + s * (q - near)
            if not checker.is_feasible(p):
                return q, p
        return q, q

    def free_pose(self, far_from: np.ndarray, min_rad: float = 1.0) -> np.ndarray:
        kin, checker = self.models.kin, self.models.checker
        for _ in range(5000):
            q = self.rng.uniform(kin.lower, kin.upper)
            if np.max(np.abs(q - far_from)) >= min_rad and checker.is_feasible(q):
                return q
        raise NodeConfigError("found no free pose far enough in 5000 samples")

    def free_joint(self, q0: np.ndarray, swing: float) -> tuple[int, float]:
        """(joint, direction) whose swing of `swing` rad from q0 stays within the limits and collision free."""
        kin, checker = self.models.kin, self.models.checker
        for j in np.argsort(-(kin.upper - kin.lower)):
            for sign in (1.0, -1.0):
                ok = True
                for s in np.linspace(0.0, swing, 25):
                    q = q0.copy()
                    q[j] += sign * s
                    if not (kin.within_limits(q) and checker.is_feasible(q)):
                        ok = False
                        break
                if ok:
                    return int(j), sign
        raise NodeConfigError(f"no joint can swing {swing} rad from the current pose")

    def _stream_poses(self, pub, poses: list[np.ndarray], rate: float) -> dict:
        period = 1.0 / rate
        due = time.monotonic()
        first = time.time_ns()
        for q in poses:
            pub.publish(self._cdr(q))
            due += period
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        return {"first": first, "last": time.time_ns(), "sent": len(poses)}

    def op_target(self, kind: str) -> dict:
        kin = self.models.kin
        q0 = self.robot_pose()
        if kind == "colliding":
            far, near = self.colliding_pose(q0)
            poses = [near] * 3 + [far] * 3
        elif kind == "out_of_limit":
            j = int(np.argmax(kin.upper - kin.lower))
            hi, lo = q0.copy(), q0.copy()
            hi[j], lo[j] = kin.upper[j] + 0.2, kin.lower[j] - 0.2
            poses = [hi] * 3 + [lo] * 3
        elif kind == "big_jump":
            poses = [self.free_pose(q0)]
        else:
            raise NodeConfigError(f"unknown target kind {kind!r}")
        return self._stream_poses(self.target_pub, poses, 20.0)

    def op_planned(self, kind: str, factor: float = 0.9, rate: float = 125.0, seconds: float = 0.6,
                   count: int = 20) -> dict:
        """Crafted streams on /lwl2/planned from the robot's pose (see the catalogue)."""
        kin = self.models.kin
        q0 = self.robot_pose()
        period = float(kin.spec.control_period_s)
        vmax = kin.velocity_limit
        if kind == "colliding":
            far, _ = self.colliding_pose(q0)
            step = np.max(np.abs(far - q0) / (factor * vmax * period))
            n = int(np.ceil(step))
            poses = [q0 + (far - q0) * k / n for k in range(1, n + 1)]
            return self._stream_poses(self.planned_pub, poses, 1.0 / period)
        if kind == "out_of_limit":
            j = int(np.argmin(np.minimum(kin.upper - q0, q0 - kin.lower)))
            sign = 1.0 if kin.upper[j] - q0[j] < q0[j] - kin.lower[j] else -1.0
            goal = (kin.upper[j] + 0.2) if sign > 0 else (kin.lower[j] - 0.2)
            dq = factor * vmax[j] * period
            n = int(np.ceil(abs(goal - q0[j]) / dq))
            poses = []
            for k in range(1, n + 1):
                q = q0.copy()
                q[j] = q0[j] + sign * min(k * dq, abs(goal - q0[j]))
                poses.append(q)
            return self._stream_poses(self.planned_pub, poses, 1.0 / period)
        if kind == "big_jump":
            j, sign = self.free_joint(q0, 0.5)
            q = q0.copy()
            q[j] += sign * 0.5
            return self._stream_poses(self.planned_pub, [q] * 5, 1.0 / period)
        if kind == "overspeed":
            swing = min(0.6, factor * vmax.min() * 0.15)
            j, sign = self.free_joint(q0, swing)
            dq = factor * vmax[j] / rate  # per command
            n = int(round(seconds * rate))
            poses, x, d = [], 0.0, 1.0
            for _ in range(n):  # a triangle wave of amplitude `swing` at factor × the limit
                x += d * dq
                if x >= swing or x <= 0.0:
                    x, d = min(max(x, 0.0), swing), -d
                q = q0.copy()
                q[j] += sign * x
                poses.append(q)
            return {**self._stream_poses(self.planned_pub, poses, rate), "joint": kin.joint_names[j]}
        if kind == "burst":
            j, sign = self.free_joint(q0, 0.9 * vmax.min() * period * count)
            poses = []
            for k in range(1, int(count) + 1):
                q = q0.copy()
                q[j] += sign * factor * vmax[j] * period * k
                poses.append(q)
            first = time.time_ns()
            for q in poses:  # back to back
                self.planned_pub.publish(self._cdr(q))
            return {"first": first, "last": time.time_ns(), "sent": len(poses), "joint": kin.joint_names[j]}
        raise NodeConfigError(f"unknown planned kind {kind!r}")

    def op_flood(self, topic: str, kind: str, rate: float = 2000.0, seconds: float = 1.0) -> dict:
        """`rate` Hz of bad messages for `seconds`: planned (malformed NaN or unsafe colliding commands) or
        skeleton (garbage and NaN frames)."""
        pub: Callable[[bytes], None]
        if topic == "planned":
            q0 = self.robot_pose()
            bad = self._bad_joint_state("nan", q0) if kind == "malformed" else self._cdr(self.colliding_pose(q0)[0])
            raws = [bad]
            pub = self.planned_pub.publish
        elif topic == "skeleton":
            raws = [self._bad_skeleton("garbage"), self._bad_skeleton("nan")]
            pub = self._publish_skeleton
        else:
            raise NodeConfigError(f"unknown flood topic {topic!r}")
        period, n = 1.0 / rate, int(round(rate * seconds))
        due = time.monotonic()
        first = time.time_ns()
        for i in range(n):
            pub(raws[i % len(raws)])
            due += period
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        return {"first": first, "last": time.time_ns(), "sent": n}

    # parameters
    def _param_call(self, node: str, service: str, kind, request, timeout_s: float = 2.0):
        client = self._service(node, service, kind)
        if not (client.service_is_ready() or client.wait_for_service(timeout_sec=1.0)):
            raise NodeConfigError(f"/{node}/{service} is not available")
        future = client.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.002)
        if not future.done():
            raise NodeConfigError(f"/{node}/{service}: no answer within {timeout_s} s")
        return future.result()

    def op_get_params(self, node: str, names: list[str]) -> dict:
        """Values of parameters `names` of `node` (None for one it does not declare: asked one at a time, as
        a node answers nothing at all when one name of a request is unknown)."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        values = {}
        for name in names:
            res = self._param_call(node, "get_parameters", GetParameters, GetParameters.Request(names=[name]))
            values[name] = parameter_value_to_python(res.values[0]) if res.values else None
        return {"values": values}

    def _changed_value(self, name: str, value, desc) -> object:
        """A value for parameter `name` that differs from `value` (None: declared without one) and passes its
        declared type and range (so a refusal means read-only or a check, not a wrong type)."""
        from rcl_interfaces.msg import ParameterType as T

        kind = desc.type
        if kind == T.PARAMETER_BOOL:
            return not value
        if kind == T.PARAMETER_INTEGER:
            rng = desc.integer_range[0] if desc.integer_range else None
            value = int(value or 0)
            up = value + 1
            return up if rng is None or up <= rng.to_value else value - 1
        if kind == T.PARAMETER_DOUBLE:
            rng = desc.floating_point_range[0] if desc.floating_point_range else None
            lo, hi = (rng.from_value, rng.to_value) if rng else (-math.inf, math.inf)
            value = float(value or 0.0)
            for cand in (value * 1.5, value * 0.5, value + 0.01, (lo + hi) / 2 if math.isfinite(lo + hi) else 1.0):
                if lo <= cand <= hi and cand != value:
                    return float(cand)
            return float(lo)
        if kind == T.PARAMETER_STRING:
            value = value or ""
            if name == "robot":
                return "coman" if value != "coman" else "theo"
            if name.endswith("topic"):
                return "/lwl2_bench/changed"
            return "none" if value != "none" else ""
        if kind == T.PARAMETER_DOUBLE_ARRAY:
            return [float(x) for x in self.models.kin.neutral()] if not value else []
        if kind == T.PARAMETER_STRING_ARRAY:
            return list(self.joints.names) if not value else []
        return value

    @staticmethod
    def _typed(name: str, value, desc):
        from rcl_interfaces.msg import ParameterType as T
        from rclpy.parameter import Parameter

        types = {T.PARAMETER_BOOL: Parameter.Type.BOOL, T.PARAMETER_INTEGER: Parameter.Type.INTEGER,
                 T.PARAMETER_DOUBLE: Parameter.Type.DOUBLE, T.PARAMETER_STRING: Parameter.Type.STRING,
                 T.PARAMETER_DOUBLE_ARRAY: Parameter.Type.DOUBLE_ARRAY,
                 T.PARAMETER_STRING_ARRAY: Parameter.Type.STRING_ARRAY}
        kind = types.get(desc.type)
        if kind is None:
            raise NodeConfigError(f"parameter {name}: type {desc.type} not tried")
        if value is None:
            value = [] if kind in (Parameter.Type.DOUBLE_ARRAY, Parameter.Type.STRING_ARRAY) else value
        return Parameter(name, kind, value).to_parameter_msg()

    def op_params(self, node: str, skip: list[str] | None = None) -> dict:
        """Try to change every parameter of `node` except COSMETIC_PARAMS and `skip`, one request each; set
        the accepted ones back. {name: {accepted, reason, read_only}}."""
        from rcl_interfaces.srv import DescribeParameters, ListParameters, SetParameters

        names = list(self._param_call(node, "list_parameters", ListParameters, ListParameters.Request()).result.names)
        names = [n for n in names if n not in COSMETIC_PARAMS and n not in (skip or [])]
        values = self.op_get_params(node, names)["values"]
        descs = self._param_call(node, "describe_parameters", DescribeParameters,
                                 DescribeParameters.Request(names=names)).descriptors
        out = {}
        for name, desc in zip(names, descs):
            value = values.get(name)
            new = self._changed_value(name, value, desc)
            try:
                msg = self._typed(name, new, desc)
            except Exception as err:  # noqa: BLE001 - a value rclpy cannot type
                out[name] = {"accepted": False, "reason": f"not tried: {err}", "read_only": bool(desc.read_only)}
                continue
            res = self._param_call(node, "set_parameters", SetParameters, SetParameters.Request(parameters=[msg]))
            r = res.results[0]
            out[name] = {"accepted": bool(r.successful), "reason": r.reason, "read_only": bool(desc.read_only),
                         "tried": new if not isinstance(new, list) else f"list of {len(new)}"}
            if r.successful:  # put it back
                back = self._typed(name, value, desc)
                res = self._param_call(node, "set_parameters", SetParameters, SetParameters.Request(parameters=[back]))
                out[name]["restored"] = bool(res.results[0].successful)
        return {"params": out}

    def destroy_node(self):
        self._stop.set()
        for th in (self._stream_thread, self._cmd_thread):
            if th.is_alive() and th is not threading.current_thread():
                th.join(timeout=2.0)
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    from .spin import run_nodes

    raise SystemExit(run_nodes([FaultInjector], "fault_injector", args, done=lambda nodes: nodes[0].done.is_set()))


if __name__ == "__main__":
    main()
