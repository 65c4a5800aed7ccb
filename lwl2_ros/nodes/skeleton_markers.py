"""skeleton_markers: `mocap/skeleton` (PoseArray) → `mocap/markers` (visualization_msgs/MarkerArray), for RViz.

Each published array holds a SPHERE_LIST with one sphere per finite joint and a LINE_LIST of the bones (`BONES`:
hips → shoulders → elbows → hands, the shoulder line, and the hip line when the hip joints are known), every point
moved by `offset_xyz` so the human stands beside the robot. The frame is `frame_id` ('' = the skeleton's own
frame_id), the stamp this node's clock (the latest transform). At most `max_rate_hz` arrays go out; every frame is
still read and checked.

Joint names and keypoints come as in the retargeter: parameters `skeleton.joints` / `skeleton.keypoints` /
`skeleton.hip_joints`, else the latched `mocap/skeleton_info` JSON. Without names only the spheres are drawn.
A frame that is no PoseArray, has the wrong pose count or a NaN keypoint is refused (counted per kind on
`/diagnostics`); a NaN joint that is not a keypoint is only left out of the spheres.
"""

from __future__ import annotations

import math
import time

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, PoseArray
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import read_pose_array
from .diagnostics import OK, WARN, Reporter
from .messages import steady_clock
from .params import Param, Params, diagnostics_period_param
from .skeleton_input import SkeletonInputNode, skeleton_name_params
from .spin import spin_nodes
from .topics import LATCHED_QOS, MARKERS, PIPELINE_QOS, SKELETON, SKELETON_INFO, STREAM_QOS

NAMESPACE = "lwl2_skeleton"
JOINTS_ID, BONES_ID = 0, 1
BONES: tuple[tuple[str, str], ...] = (
    ("hips", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_hand"),
    ("hips", "l_shoulder"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_hand"),
    ("r_shoulder", "l_shoulder"),
)
"""The bones between KEYPOINTS, drawn as one LINE_LIST (the hip line `r_hip`–`l_hip` is added when known)."""
_JOINT_COLOR = ColorRGBA(r=0.2, g=0.6, b=1.0, a=1.0)
_BONE_COLOR = ColorRGBA(r=0.9, g=0.9, b=0.9, a=1.0)


def _xyz(value: list[float]) -> str | None:
    return None if len(value) == 3 else f"offset_xyz needs 3 values [x, y, z], got {list(value)}"








PARAMETERS: tuple[Param, ...] = (
    Param("max_rate_hz", 30.0, "publish mocap/markers at most this often [Hz]", low=0.1, high=1000.0),
    Param("offset_xyz", [0.0, -1.0, 0.0], "added to every point [m], so the human stands beside the robot",
          low=-100.0, high=100.0, check=_xyz),
    Param("frame_id", "", "frame_id of the markers ('' = the skeleton's frame_id)"),
    Param("joint_radius", 0.04, "sphere radius of a joint [m]", low=0.001, high=1.0),
    Param("line_width", 0.02, "width of the bone lines [m]", low=0.001, high=1.0),
    Param("lifetime_s", 1.0, "markers vanish this long after the last frame [s] (0 = never)", low=0.0, high=60.0),
    *skeleton_name_params("the hip line, drawn when present"),
    diagnostics_period_param(),
)
"""The skeleton_markers node's parameters, the one place their defaults are written."""


class SkeletonMarkers(SkeletonInputNode):
    """Skeleton frames in, RViz markers out (rate-limited, offset)."""

    MAP_FALLBACK = ": spheres only"

    def __init__(self, **kwargs):
        super().__init__("skeleton_markers", **kwargs)
        self.params = Params(self, PARAMETERS, on_change=self._names_changed)
        self.report = Reporter(self)
        self._init_skeleton_names()
        self.frames = self.published = self.skipped = 0
        self._last_out = -math.inf  # [s, monotonic] of the last published array
        self.pub = self.create_publisher(MarkerArray, MARKERS, STREAM_QOS)
        self.create_subscription(String, SKELETON_INFO, self._on_info, LATCHED_QOS)
        self.create_subscription(PoseArray, SKELETON, self._on_frame, PIPELINE_QOS, raw=True)
        self.create_timer(self.params["diagnostics_period_s"], self._diagnose, clock=steady_clock())

    # ------------------------------------------------------------------ joint names
    # ------------------------------------------------------------------ frames
    def _on_frame(self, raw: bytes) -> None:
        """One skeleton frame (the serialized PoseArray): checked always, drawn at most `max_rate_hz`."""
        self.frames += 1
        try:
            frame = read_pose_array(raw)
            segments = self.bones(frame.positions)
        except Exception as err:  # never die on input
            self._frame_failed(err)
            return
        now = time.monotonic()
        if now - self._last_out < 1.0 / self.params["max_rate_hz"]:
            self.skipped += 1
            return
        self._last_out = now
        self.pub.publish(self.markers(frame.positions, segments, frame.frame_id))
        self.published += 1

    def bones(self, pts: np.ndarray) -> np.ndarray:
        """(B, 2, 3) bone end points of (J, 3) joint positions (none without joint names); NodeInputError on a
        wrong pose count or a NaN keypoint."""
        if self.map is None:
            return np.zeros((0, 2, 3))
        kp, hips = self.map.read(pts)
        at = {k: kp[i] for i, k in enumerate(KEYPOINTS)}
        segments = [(at[a], at[b]) for a, b in BONES]
        if hips is not None:
            segments.append((hips[0], hips[1]))
        return np.array(segments, dtype=float)

    def markers(self, pts: np.ndarray, segments: np.ndarray, frame_id: str) -> MarkerArray:
        """The joint spheres and the bone lines, offset, in `frame_id` param or the skeleton's frame."""
        p = self.params
        offset = np.asarray(p["offset_xyz"], dtype=float)
        stamp = self.get_clock().now().to_msg()
        life = p["lifetime_s"]
        lifetime = Duration(sec=int(life), nanosec=int(round((life - int(life)) * 1e9)) % 1_000_000_000)
        out = MarkerArray()
        joints = Marker(type=Marker.SPHERE_LIST, action=Marker.ADD, ns=NAMESPACE, id=JOINTS_ID, color=_JOINT_COLOR,
                        lifetime=lifetime)
        joints.scale.x = joints.scale.y = joints.scale.z = 2 * p["joint_radius"]
        joints.points = _points(pts[np.isfinite(pts).all(axis=1)] + offset)
        lines = Marker(type=Marker.LINE_LIST, action=Marker.ADD, ns=NAMESPACE, id=BONES_ID, color=_BONE_COLOR,
                       lifetime=lifetime)
        lines.scale.x = p["line_width"]
        lines.points = _points(segments.reshape(-1, 3) + offset)
        for m in (joints, lines):
            m.header.frame_id, m.header.stamp = p["frame_id"] or frame_id, stamp
            m.pose.orientation.w = 1.0
        out.markers = [joints, lines]
        return out

    def _diagnose(self) -> None:
        values = {"frames": self.frames, "published": self.published, "skipped_rate": self.skipped,
                  "refused": sum(self.report.counts.values())}
        values.update({f"refused_{k}": n for k, n in self.report.counts.items()})
        if self.map is None:
            level, message = WARN, f"spheres only: {self.map_error or 'no joint names'}"
        else:
            level, message = OK, "drawing" if self.published else "waiting for skeleton frames"
        self.report.status(level, message, values)


def _points(xyz: np.ndarray) -> list[Point]:
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(xyz, dtype=float).tolist()]


def main(args: list[str] | None = None) -> None:
    spin_nodes([SkeletonMarkers], "skeleton_markers", args)


if __name__ == "__main__":
    main()
