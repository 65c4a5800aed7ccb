"""The base of the nodes that read the mocap skeleton (retargeter, skeleton_markers, browser_view): its joint names,
keypoint map and hip joints come from the `skeleton.*` parameters, else from the latest skeleton info message."""

from __future__ import annotations

import json
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .diagnostics import ERROR, Reporter
from .errors import NodeInputError
from .messages import SkeletonMap
from .params import Param, Params
from .topics import SKELETON_INFO

SKELETON_NAME_PARAMS = frozenset({"skeleton.joints", "skeleton.keypoints", "skeleton.hip_joints"})


def _unique(value: list[str]) -> str | None:
    return f"skeleton.joints has duplicates: {value}" if len(set(value)) != len(value) else None


def _seven(value: list[str]) -> str | None:
    if value and len(value) != len(KEYPOINTS):
        return f"skeleton.keypoints needs {len(KEYPOINTS)} names ({', '.join(KEYPOINTS)}), got {len(value)}"
    return None


def _two(value: list[str]) -> str | None:
    return None if len(value) in (0, 2) else f"skeleton.hip_joints needs 2 names (right, left), got {value}"


def skeleton_name_params(hips_use: str) -> tuple[Param, Param, Param]:
    """The `skeleton.joints`, `skeleton.keypoints` and `skeleton.hip_joints` parameters (`hips_use`: what the node
    does with the hips)."""
    return (Param("skeleton.joints", [], "joint names of the PoseArray, in order ([] = from mocap/skeleton_info)",
                  kind="string_array", check=_unique),
            Param("skeleton.keypoints", [], f"joint names of the keypoints {list(KEYPOINTS)} ([] = from the info, or "
                  "the keypoint names themselves)", kind="string_array", check=_seven),
            Param("skeleton.hip_joints", ["r_hip", "l_hip"], f"right and left hip joints ({hips_use})", check=_two))


def parse_skeleton_info(text: str) -> dict[str, Any]:
    """The JSON object of a skeleton info message (`{"joints": [...], "keypoints": {...}, "meta": {...}}`);
    ValueError saying why when it is not one."""
    try:
        info = json.loads(text)
    except TypeError as err:
        raise ValueError(str(err)) from None
    if not isinstance(info, dict) or not isinstance(info.get("joints"), list):
        raise ValueError("no 'joints' list")
    return info


class SkeletonInputNode(Node):
    """A node that maps skeleton frames by joint name: `map` (None while the names are unknown or do not fit, with
    `map_error` saying why). Subclasses set `params` and `report` before calling `_remap`, subscribe `_on_info` to
    the skeleton info topic, and call `_names_changed` from their parameter callback."""

    params: Params
    report: Reporter
    MAP_FALLBACK = ""  # what the node does without a map, appended to the problem it reports

    def _init_skeleton_names(self) -> None:
        self.info: dict[str, Any] | None = None
        self.map: SkeletonMap | None = None
        self.map_error = ""
        self._remap()

    def _frame_failed(self, err: Exception) -> None:
        """Report a skeleton frame that could not be used: `bad_frame` for bad input, `internal` (ERROR) else."""
        if isinstance(err, NodeInputError):
            self.report.problem("bad_frame", f"{err}: not drawn")
        else:
            self.report.problem("internal", f"{type(err).__name__}: {err}", level=ERROR)

    def _names_changed(self, changed: set[str]) -> None:
        """Remap when a `skeleton.*` parameter changed."""
        if changed & SKELETON_NAME_PARAMS:
            self._remap()

    def _on_info(self, msg: String) -> None:
        try:
            info = parse_skeleton_info(msg.data)
        except ValueError as err:
            self.report.problem("skeleton_info", f"ignored a {self.resolve_topic_name(SKELETON_INFO)} message that is "
                                f"not skeleton info JSON: {err}")
            return
        self.info = info
        self._remap()

    def _remap(self) -> None:
        p = self.params
        joints, keypoints, hips = p["skeleton.joints"], p["skeleton.keypoints"] or None, p["skeleton.hip_joints"]
        if not joints and self.info is not None:
            joints = [str(j) for j in self.info["joints"]]
            keypoints = keypoints or self.info.get("keypoints") or None
            meta_hips = (self.info.get("meta") or {}).get("hip_keypoints") or {}
            if isinstance(meta_hips, dict) and "r_hip" in meta_hips and "l_hip" in meta_hips:
                hips = [meta_hips["r_hip"], meta_hips["l_hip"]]
        try:
            self.map, self.map_error = SkeletonMap(joints, keypoints, hips), ""
            self.get_logger().info(f"skeleton joints: {list(self.map.joints)}")
        except (NodeInputError, TypeError, ValueError) as err:
            self.map, self.map_error = None, str(err)
            if joints:
                self.report.problem("joint_names", f"{err}{self.MAP_FALLBACK}")
