"""Messages ↔ numpy: header stamps, sensor_msgs/JointState in a robot's joint order (`JointMap`), the mocap
skeleton's PoseArray → keypoints (`SkeletonMap`), and the steady clock of the control loops."""

from __future__ import annotations

import array
import math
from collections.abc import Iterable, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import JointStateCodec, JointStateFrame
from .errors import NodeInputError
from .topics import SKELETON_INFO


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
