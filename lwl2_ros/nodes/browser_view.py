"""browser_view: a live 3D view in a web browser (viser), for users without ROS tools.

Serves a viser scene on `host`:`port` (default http://127.0.0.1:8080; `host: 0.0.0.0` serves every interface, e.g.
a laptop on the LAN): the robot's capsules at the pose last commanded on `joint_commands` (the robot's own
kinematics and capsule model; blue, red where a pair is closer than the margin), the human skeleton of
`mocap/skeleton` beside it (joints and bones, moved by `offset_xyz` like skeleton_markers), and a text panel with
the guard's state from `/diagnostics` (clearance, forwarded and held commands, its message), whether the guard is
holding (`lwl2/guard_hold` notices), and the e-stop state (`lwl2/estop_state`).

The ROS callbacks only keep the latest input; a timer (`max_rate_hz`) pushes what changed to the browser, on the
executor's thread. Joint names of the skeleton come as in skeleton_markers (parameters, else the latched
`mocap/skeleton_info`). Bad input (wrong joints, NaN, a frame that is no PoseArray) is counted per kind on
`/diagnostics` and never stops the node. The server stops with the node.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from lwl2_ros.core.collision.capsules import CapsuleModel, rotation_onto
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import read_pose_array
from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .estop import STATE_READER_QOS
from .messages import JointMap, steady_clock
from .params import Param, Params, diagnostics_period_param, robot_param
from .skeleton_input import SkeletonInputNode, skeleton_name_params
from .skeleton_markers import BONES
from .spin import spin_nodes
from .topics import (
    COMMANDS,
    DIAG_QOS,
    DIAGNOSTICS,
    ESTOP_STATE,
    GUARD_HOLD,
    LATCHED_QOS,
    PIPELINE_QOS,
    SKELETON,
    SKELETON_INFO,
    STREAM_QOS,
)

ROBOT_RGB = (20, 60, 255)
"""The capsules' colour: a distinctive blue (the screenshot test counts it)."""
NEAR_RGB = (255, 30, 30)
"""A capsule of a pair closer than the margin."""
JOINT_RGB = (255, 140, 0)
BONE_RGB = (90, 90, 90)
HOLD_FRESH_S = 1.0
"""A hold notice younger than this: the guard is holding."""


def _xyz(value: list[float]) -> str | None:
    return None if len(value) == 3 else f"offset_xyz needs 3 values [x, y, z], got {list(value)}"


PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    Param("host", "127.0.0.1", "address the web server binds (0.0.0.0 = every interface)", read_only=True),
    Param("port", 8080, "port of the web server (http://host:port)", low=1, high=65535, read_only=True),
    Param("max_rate_hz", 20.0, "push scene updates to the browser at most this often [Hz]", low=0.1, high=120.0,
          read_only=True),
    Param("offset_xyz", [0.0, -1.0, 0.0], "added to every skeleton point [m], so the human stands beside the robot",
          low=-100.0, high=100.0, check=_xyz),
    Param("joint_radius", 0.04, "sphere radius of a skeleton joint [m]", low=0.001, high=1.0),
    *skeleton_name_params("the hip line, drawn when present"),
    diagnostics_period_param(),
)
"""The browser_view node's parameters, the one place their defaults are written."""


class BrowserView(SkeletonInputNode):
    """Commands, skeleton, guard and e-stop state in; a viser scene out."""

    MAP_FALLBACK = ": joints only"

    def __init__(self, **kwargs: Any):
        super().__init__("browser_view", **kwargs)
        self.params = Params(self, PARAMETERS, on_change=self._on_params)
        p = self.params
        self.kin = RobotKinematics(p["robot"])
        self.caps = CapsuleModel(self.kin)
        self.joints = JointMap(self.kin.joint_names)
        self.report = Reporter(self, hardware_id=self.kin.spec.name)
        self._init_skeleton_names()
        ns = self.get_namespace().rstrip("/")
        self.guard_name = f"lwl2_ros{ns}/collision_guard"
        # the latest input, written by the callbacks, read by the timer (one executor thread)
        self.q: np.ndarray | None = None
        self.skeleton: tuple[np.ndarray, np.ndarray] | None = None  # (joints (J, 3), bones (B, 2, 3))
        self.guard: dict[str, str] = {}
        self.guard_message = ""
        self.estop: bool | None = None
        self._hold_at = -math.inf
        self._robot_dirty = self._skeleton_dirty = self._text_dirty = True
        self.commands = self.frames = self.updates = 0
        self.server = self._serve(p["host"], p["port"])
        self._build_scene()
        self.create_subscription(JointState, COMMANDS, self._on_command, STREAM_QOS)
        self.create_subscription(JointState, GUARD_HOLD, self._on_hold, STREAM_QOS)
        self.create_subscription(String, SKELETON_INFO, self._on_info, LATCHED_QOS)
        self.create_subscription(PoseArray, SKELETON, self._on_frame, PIPELINE_QOS, raw=True)
        self.create_subscription(Bool, ESTOP_STATE, self._on_estop, STATE_READER_QOS)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diagnostics, DIAG_QOS)
        self.create_timer(1.0 / p["max_rate_hz"], self._update, clock=steady_clock())
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.get_logger().info(f"view of {self.kin.spec.name} on {self.url}")

    # ------------------------------------------------------------------ server and scene
    def _serve(self, host: str, port: int) -> Any:
        import viser

        try:
            server = viser.ViserServer(host=host, port=port, label="lwl2", verbose=False)
        except OSError as err:
            raise NodeConfigError(f"browser_view cannot serve on {host}:{port}: {err}") from None
        self.url = f"http://{host}:{server.get_port()}"
        return server

    def _build_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        scene.add_grid("/ground", width=4.0, height=4.0, cell_size=0.25, position=(0.0, 0.0, self._floor()))
        self.cylinders, self.ends = [], []
        for k, r in enumerate(self.caps.radii.tolist()):
            name = f"/robot/{self.caps.names[k]}"
            self.cylinders.append(scene.add_cylinder(f"{name}/body", radius=r, height=1e-3, color=ROBOT_RGB))
            self.ends.append((scene.add_icosphere(f"{name}/a", radius=r, color=ROBOT_RGB),
                              scene.add_icosphere(f"{name}/b", radius=r, color=ROBOT_RGB)))
        self.joint_spheres: list[Any] = []
        self.bone_lines: Any = None
        self.text = self.server.gui.add_markdown(self._text())
        q0 = self.kin.neutral()
        self._place_robot(q0)
        seg = self.caps.segments(q0)
        centre = seg.reshape(-1, 3).mean(axis=0) + np.asarray(self.params["offset_xyz"]) / 2
        self.server.initial_camera.look_at = tuple(centre.tolist())
        self.server.initial_camera.position = tuple((centre + [1.9, -0.3, 0.45]).tolist())

    def _floor(self) -> float:
        seg = self.caps.segments(self.kin.neutral())
        return float(seg[:, :, 2].min() - self.caps.radii.max())

    def _place_robot(self, q: np.ndarray) -> None:
        seg = self.caps.segments(q)
        near = set(self.caps.pairs[self.caps.distances(q) < self.caps.margin].reshape(-1).tolist())
        for k, (a, b) in enumerate(seg):
            axis = b - a
            length = float(np.linalg.norm(axis))
            rot = rotation_onto(axis / length) if length > 1e-12 else np.eye(3)
            x, y, z, w = Rotation.from_matrix(rot).as_quat()
            color = NEAR_RGB if k in near else ROBOT_RGB
            body = self.cylinders[k]
            body.height, body.color = max(length, 1e-3), color
            body.wxyz, body.position = (float(w), float(x), float(y), float(z)), tuple(((a + b) / 2).tolist())
            for end, at in zip(self.ends[k], (a, b)):
                end.position, end.color = tuple(at.tolist()), color

    def _place_skeleton(self, pts: np.ndarray, bones: np.ndarray) -> None:
        scene = self.server.scene
        offset = np.asarray(self.params["offset_xyz"], dtype=float)
        r = self.params["joint_radius"]
        while len(self.joint_spheres) < len(pts):
            self.joint_spheres.append(scene.add_icosphere(f"/human/joint_{len(self.joint_spheres)}", radius=r,
                                                          color=JOINT_RGB))
        for k, sphere in enumerate(self.joint_spheres):
            ok = k < len(pts) and bool(np.isfinite(pts[k]).all())
            sphere.visible = ok
            if ok:
                sphere.position = tuple((pts[k] + offset).tolist())
        if len(bones):
            points = (bones + offset).astype(np.float32)
            if self.bone_lines is None:
                self.bone_lines = scene.add_line_segments("/human/bones", points, BONE_RGB, thickness=0.02)
            else:
                self.bone_lines.points = points
        elif self.bone_lines is not None:
            self.bone_lines.remove()
            self.bone_lines = None

    def _text(self) -> str:
        g = self.guard
        clearance = f"{float(g['clearance_mm']):.1f} mm" if "clearance_mm" in g else "–"
        if time.monotonic() - self._hold_at < HOLD_FRESH_S:
            state = "**holding** (the guard refused a command)"
        elif self.q is not None:
            state = "forwarding"
        else:
            state = "no commands yet"
        estop = {None: "unknown", True: "**E-STOP latched**", False: "armed"}[self.estop]
        lines = [f"**{self.kin.spec.name}**", f"- commands: {state}", f"- clearance: {clearance}",
                 f"- forwarded: {g.get('forwarded', '–')}, holds: {g.get('holds', '–')}",
                 f"- e-stop: {estop}"]
        if self.guard_message:
            lines.append(f"- guard: {self.guard_message}")
        return "\n".join(lines)

    def _update(self) -> None:
        """Push what changed since the last update to the browser (the rate-limiting timer)."""
        try:
            if self._robot_dirty and self.q is not None:
                self._place_robot(self.q)
                self._robot_dirty = False
            if self._skeleton_dirty and self.skeleton is not None:
                self._place_skeleton(*self.skeleton)
                self._skeleton_dirty = False
            text = self._text()
            if text != self.text.content:
                self.text.content = text
            self.updates += 1
        except Exception as err:  # never die on input: report it
            self.report.problem("internal", f"{type(err).__name__}: {err}", level=ERROR)

    # ------------------------------------------------------------------ inputs
    def _on_command(self, msg: JointState) -> None:
        self.commands += 1
        try:
            q, _ = self.joints.read(msg, allow_extra=True)
        except NodeInputError as err:
            self.report.problem("bad_command", f"{err}: not drawn")
            return
        self.q, self._robot_dirty = q, True

    def _on_hold(self, msg: JointState) -> None:
        self._hold_at = time.monotonic()

    def _on_estop(self, msg: Bool) -> None:
        self.estop = bool(msg.data)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != self.guard_name:
                continue
            values = {kv.key: kv.value for kv in st.values}
            if "kind" not in values:  # the periodic summary (a refusal's status names its kind)
                self.guard = values
            self.guard_message = st.message[:160]

    def _on_params(self, changed: set[str]) -> None:
        self._names_changed(changed)
        if "offset_xyz" in changed:
            self._skeleton_dirty = True

    def _on_frame(self, raw: bytes) -> None:
        self.frames += 1
        try:
            pts = read_pose_array(raw).positions
            bones = np.zeros((0, 2, 3))
            if self.map is not None:
                kp, hips = self.map.read(pts)
                at = {k: kp[i] for i, k in enumerate(KEYPOINTS)}
                segments = [(at[a], at[b]) for a, b in BONES] + ([(hips[0], hips[1])] if hips is not None else [])
                bones = np.array(segments, dtype=float)
        except Exception as err:  # never die on input
            self._frame_failed(err)
            return
        self.skeleton, self._skeleton_dirty = (np.asarray(pts, dtype=float), bones), True

    # ------------------------------------------------------------------ status and shutdown
    def _diagnose(self) -> None:
        values: dict[str, Any] = {"url": self.url, "clients": len(self.server.get_clients()),
                                  "commands": self.commands, "frames": self.frames, "updates": self.updates,
                                  "refused": sum(self.report.counts.values())}
        values.update({f"refused_{k}": n for k, n in self.report.counts.items()})
        if self.q is None:
            level, message = OK, f"serving {self.url}, waiting for {self.resolve_topic_name(COMMANDS)}"
        elif self.map is None and self.skeleton is not None:
            level, message = WARN, f"serving {self.url}; skeleton joints only (no joint names)"
        else:
            level, message = OK, f"serving {self.url}"
        self.report.status(level, message, values)

    def destroy_node(self) -> None:
        """Stop the web server, then the node."""
        try:
            self.server.stop()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_nodes([BrowserView], "browser_view", args)


if __name__ == "__main__":
    main()
