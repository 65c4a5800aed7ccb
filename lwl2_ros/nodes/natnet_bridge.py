"""natnet_bridge: OptiTrack Motive skeletons (NatNet 3.x/4.x, unicast or multicast) → `/mocap/skeleton`.

Connects to a NatNet server (Motive, or `lwl2 mocap serve-natnet`) with the `natnet` client library, asks for the
model definition, and publishes each frame of one skeleton as a geometry_msgs/PoseArray of the keypoints named by
`skeleton.joints` (positions in metres, z up), plus the latched `/mocap/skeleton_info` JSON that mocap_player
publishes (schema `lwl2_ros.skeleton_info`). The keypoints map to Motive bones through a bone map
(`config/natnet_bones.yaml`, or the file `bone_map` names); parent-relative bone poses are chained to world poses
and Motive's y-up frame turned z up (`io/motive_skeleton.py`).

The header stamp is the frame's capture time (`stamp: capture`): Motive's capture timestamp mapped onto this
computer's clock by the smallest transmit → receive delay of the last `clock_window_s` (`ClockMap`), Motive's own
mid-exposure → transmit latency included; `stamp: receive` stamps the arrival time instead.

The node never dies on the network: an unreachable server, a server that streams no skeleton (or none with the
bones the map needs) and a stream that stops are errors on the log and `/diagnostics`; it retries every `retry_s`,
and reconnects after `reconnect_after_s` of silence (a restarted Motive), asking for the model definition again.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseArray
from rclpy.node import Node
from std_msgs.msg import String

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton
from lwl2_ros.io.motive_skeleton import BONE_MAP_FILE, BoneMap, BoneTree, ClockMap, keypoint_positions
from lwl2_ros.io.natnet_client import NatNetLink, NatNetLinkError, skeleton_frames

from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeConfigError
from .messages import pose_array, steady_clock, to_stamp
from .params import Param, Params, diagnostics_period_param
from .spin import spin_nodes
from .topics import LATCHED_QOS, PIPELINE_QOS, SKELETON

DEFAULT_JOINTS = [*KEYPOINTS, "r_hip", "l_hip"]


def default_bone_map() -> Path:
    """The shipped `config/natnet_bones.yaml` (source tree or install prefix)."""
    from lwl2_ros.core.share_dirs import share_dirs

    for d in share_dirs("config"):
        if (d / BONE_MAP_FILE).is_file():
            return d / BONE_MAP_FILE
    raise NodeConfigError(f"natnet_bridge: the shipped bone map {BONE_MAP_FILE} is in none of "
                          f"{[str(d) for d in share_dirs('config')]}; pass bone_map:=FILE")


class Selected:
    """The skeleton the bridge follows: its id, bone tree and the bone rows of the output joints."""

    def __init__(self, skeleton_id: int, tree: BoneTree, rows: np.ndarray):
        self.skeleton_id, self.tree, self.rows = skeleton_id, tree, rows
        self._streamed: dict[tuple[int, ...], np.ndarray] = {}  # streamed bone ids → their rows in `tree`

    def order(self, bone_ids: tuple[int, ...]) -> np.ndarray:
        rows = self._streamed.get(bone_ids)
        if rows is None:
            rows = self._streamed[bone_ids] = self.tree.rows(bone_ids)
        return rows


class NatNetBridge(Node):
    """A NatNet client that publishes one Motive skeleton's keypoints."""

    def __init__(self, **kwargs: Any):
        super().__init__("natnet_bridge", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        multicast = p["multicast_address"] if p["connection_type"] == "multicast" else None
        self.link = NatNetLink(p["server_address"], p["local_address"], p["command_port"], p["data_port"], multicast,
                               self._on_descriptions, self._on_frame)
        self.report = Reporter(self, hardware_id=self.link.where())
        try:
            self.bone_map = BoneMap.load(p["bone_map"] or default_bone_map())
        except Lwl2Error as err:
            raise NodeConfigError(f"natnet_bridge: {err}") from None
        missing = [j for j in p["skeleton.joints"] if j not in self.bone_map.candidates]
        if missing:
            raise NodeConfigError(f"natnet_bridge: skeleton.joints {missing} are not in the bone map "
                                  f"{self.bone_map.source}; it maps {sorted(self.bone_map.candidates)}")
        self.pub = self.create_publisher(PoseArray, p["topic"], PIPELINE_QOS)
        self.info_pub = self.create_publisher(String, p["topic"] + "_info", LATCHED_QOS)
        self.clock = ClockMap(p["clock_window_s"])
        self.selected: Selected | None = None
        self._lock = threading.Lock()
        self.state = "starting"
        self.state_level = WARN
        self.connects = 0
        self.frames = 0  # NatNet frames received
        self.published = 0
        self.no_skeleton_frames = 0  # frames without the followed skeleton
        self.untracked = 0  # published frames with an untracked bone among the output's chains
        self.last_frame_at = 0.0  # monotonic
        self.last_latency_s = 0.0
        self.server = ""
        self._info_sent = ""
        self._stop = threading.Event()
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self._thread = threading.Thread(target=self._run, name="natnet_bridge", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ connection
    def _set_state(self, level: bytes, state: str) -> None:
        self.state_level, self.state = level, state

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self._session()
            except Exception as err:  # noqa: BLE001 - a live node never dies: report, retry
                self._set_state(ERROR, f"failed: {type(err).__name__}: {err}")
                self.report.problem("bridge", self.state, level=ERROR)
            finally:
                self.link.close()
            self._stop.wait(self.params["retry_s"])

    def _session(self) -> None:
        """Connect, follow the stream until it falls silent for `reconnect_after_s` (or the node stops)."""
        p = self.params
        self._set_state(WARN, f"connecting to {self.link.where()}")
        try:
            info = self.link.connect(p["connect_timeout_s"])
        except NatNetLinkError as err:
            self._set_state(ERROR, f"server unreachable: {err}; retrying every {p['retry_s']:g} s")
            self.report.problem("connection", self.state, level=ERROR)
            return
        self.connects += 1
        self.server = f"{info.application_name} {info.server_version}, NatNet {info.nat_net_protocol_version}"
        self.get_logger().info(f"connected to {self.link.where()}: {self.server}")
        with self._lock:
            self.selected = None
        self.clock.reset()
        started = asked = time.monotonic()
        self.last_frame_at = 0.0
        self.link.request_descriptions()
        while not self._stop.wait(0.05):
            now = time.monotonic()
            last = self.last_frame_at or started
            with self._lock:
                selected = self.selected
            if selected is None and now - asked >= p["retry_s"]:
                asked = now
                self.link.request_descriptions()
            if now - last > p["reconnect_after_s"]:
                self._set_state(ERROR, f"no frames from {self.link.where()} for {now - last:.1f} s: reconnecting"
                                + (f" (last socket error: {self.link.last_error})" if self.link.last_error else ""))
                self.report.problem("stream", self.state, level=ERROR)
                return
            if now - last > p["frame_timeout_s"]:
                self._set_state(ERROR, f"connected to {self.link.where()} but no frames for {now - last:.1f} s")
                self.report.problem("stream", self.state, level=ERROR)
            elif selected is None and now - started > p["frame_timeout_s"]:
                why = self.state if self.state.startswith("no skeleton") else \
                    f"no skeleton in the model definition of {self.link.where()}"
                self._set_state(ERROR, why)
                self.report.problem("skeleton", why, level=ERROR)
            elif selected is not None and self.last_frame_at and self.state_level != OK:
                self._set_state(OK, f"streaming skeleton {selected.tree.name!r} from {self.link.where()}")

    # ------------------------------------------------------------------ stream
    def _on_descriptions(self, trees: list[tuple[int, BoneTree]]) -> None:
        p = self.params
        want = p["skeleton_name"]
        pick = [(i, t) for i, t in trees if not want or t.name == want]
        if not pick:
            names = [t.name for _, t in trees]
            self._set_state(ERROR, f"no skeleton{' ' + repr(want) if want else ''} in the model definition of "
                            f"{self.link.where()}; skeletons: {names}")
            self.report.problem("skeleton", self.state, level=ERROR)
            return
        sid, tree = pick[0]
        try:
            rows = self.bone_map.resolve(tree, p["skeleton.joints"])
        except Lwl2Error as err:
            self._set_state(ERROR, f"no skeleton usable: {err}")
            self.report.problem("skeleton", self.state, level=ERROR)
            return
        with self._lock:
            self.selected = Selected(sid, tree, rows)
        self._publish_info(tree)

    def _publish_info(self, tree: BoneTree) -> None:
        from lwl2_ros.io.bags import skeleton_info

        p = self.params
        joints = list(p["skeleton.joints"])
        meta: dict[str, Any] = {"natnet_skeleton": tree.name, "natnet_server": self.link.where(),
                                "natnet_bones": [tree.names[int(r)] for r in self.selected.rows] if self.selected
                                else []}
        if "r_hip" in joints and "l_hip" in joints:
            meta["hip_keypoints"] = {"r_hip": "r_hip", "l_hip": "l_hip"}
        skel = Skeleton(tuple(joints), np.zeros((1, len(joints), 3)), p["nominal_rate"],
                        {k: k for k in KEYPOINTS if k in joints}, source=f"natnet:{tree.name}", meta=meta)
        text = json.dumps(skeleton_info(skel, p["topic"], p["frame_id"]))
        if text != self._info_sent:
            self.info_pub.publish(String(data=text))
            self._info_sent = text
            self.get_logger().info(f"following skeleton {tree.name!r}: {dict(zip(joints, meta['natnet_bones']))}")

    def _on_frame(self, frame: Any, receive_ns: int) -> None:
        p = self.params
        self.frames += 1
        with self._lock:
            sel = self.selected
        if sel is None:
            return
        try:
            mine = [f for f in skeleton_frames(frame, receive_ns, p["host_clock_hz"])
                    if f.skeleton_id == sel.skeleton_id]
            if not mine:
                self.no_skeleton_frames += 1
                self.report.problem("skeleton", f"frames of {self.link.where()} carry no skeleton "
                                    f"{sel.tree.name!r} (id {sel.skeleton_id}): asking for the model definition",
                                    level=ERROR)
                self.link.request_descriptions()
                return
            f = mine[0]
            n = len(sel.tree.bones)
            pos, quat = np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))  # (B, 3), (B, 4)
            rows = sel.order(f.bone_ids)
            pos[rows], quat[rows] = f.pos, f.quat
            points = keypoint_positions(sel.tree, sel.rows, pos, quat, local=p["bone_coordinates"] == "local",
                                        up=p["up_axis"])  # (J, 3)
        except Lwl2Error as err:
            self.report.problem("frame", f"frame refused: {err}; asking for the model definition")
            with self._lock:
                self.selected = None
            self.link.request_descriptions()
            return
        if not np.all(f.valid):
            self.untracked += 1
        if p["stamp"] == "capture":
            stamp = self.clock.stamp_ns(f.timestamp_s, f.timestamp_s + f.latency_s, receive_ns)
        else:
            stamp = receive_ns
        self.last_latency_s = f.latency_s
        self.pub.publish(pose_array(points, to_stamp(stamp), p["frame_id"]))
        self.published += 1
        self.last_frame_at = time.monotonic()

    def _diagnose(self) -> None:
        offset = self.clock.offset_ns
        self.report.status(self.state_level, self.state, {
            "server": self.server, "connects": self.connects, "frames": self.frames, "published": self.published,
            "frames_without_skeleton": self.no_skeleton_frames, "untracked_frames": self.untracked,
            "socket_errors": self.link.socket_errors, "clock_offset_s": offset / 1e9 if offset is not None else "n/a",
            "motive_latency_ms": self.last_latency_s * 1e3, "clock_resets": self.clock.resets,
            "skeleton": self.selected.tree.name if self.selected else ""})

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=3.0)
        self.link.close()
        super().destroy_node()


def _bone_map_check(value: str) -> str | None:
    if value and not Path(value).is_file():
        return f"bone_map {value!r}: no such file"
    return None


def _joints_check(value: list[str]) -> str | None:
    if not value:
        return "skeleton.joints must name at least the 7 keypoints"
    if len(set(value)) != len(value):
        return f"skeleton.joints has duplicates: {value}"
    missing = [k for k in KEYPOINTS if k not in value]
    return f"skeleton.joints lacks the keypoints {missing}" if missing else None


PARAMETERS: tuple[Param, ...] = (
    Param("server_address", "127.0.0.1", "IP address of the Motive computer (NatNet server)", read_only=True),
    Param("local_address", "127.0.0.1", "IP address of this computer's interface on the Motive network",
          read_only=True),
    Param("connection_type", "multicast", "NatNet transport, as set in Motive's Data Streaming pane",
          choices=("multicast", "unicast"), read_only=True),
    Param("multicast_address", "239.255.42.99", "Motive's multicast group (multicast only)", read_only=True),
    Param("command_port", 1510, "Motive's command port", low=1, high=65535, read_only=True),
    Param("data_port", 1511, "Motive's data port (multicast only; unicast frames come to the command socket)",
          low=1, high=65535, read_only=True),
    Param("skeleton_name", "", "the Motive skeleton asset to follow ('' = the first one described)", read_only=True),
    Param("bone_map", "", "bone map file (keypoint → Motive bone names; '' = the shipped config/natnet_bones.yaml)",
          check=_bone_map_check, read_only=True),
    Param("skeleton.joints", DEFAULT_JOINTS, "keypoints to publish, in this order (names of the bone map)",
          check=_joints_check, read_only=True),
    Param("bone_coordinates", "local", "Motive's skeleton coordinates setting: bone poses relative to the parent "
          "(local, Motive's default) or to the world (global)", choices=("local", "global"), read_only=True),
    Param("up_axis", "y", "Motive's up axis setting (y, Motive's default, is turned z up)", choices=("y", "z"),
          read_only=True),
    Param("stamp", "capture", "header stamp: the capture time mapped onto this clock, or the receive time",
          choices=("capture", "receive"), read_only=True),
    Param("host_clock_hz", 10_000_000.0, "frequency of Motive's high-resolution stamps (Windows: 10 MHz), for its "
          "mid-exposure → transmit latency", low=1.0, high=1e12, read_only=True),
    Param("clock_window_s", 10.0, "the capture clock's offset is the least delay over this window [s]", low=0.1,
          high=3600.0, read_only=True),
    Param("topic", SKELETON, "output topic (geometry_msgs/PoseArray; `<topic>_info` latched)", read_only=True),
    Param("frame_id", "world", "header frame_id"),
    Param("nominal_rate", 120.0, "Motive's frame rate, written in the skeleton info [Hz]", low=1.0, high=10000.0),
    Param("connect_timeout_s", 2.0, "wait this long for the server's answer to a connect [s]", low=0.1, high=60.0,
          read_only=True),
    Param("retry_s", 1.0, "wait between connection attempts and model definition requests [s]", low=0.05,
          high=60.0, read_only=True),
    Param("frame_timeout_s", 0.5, "report an error after this long without a frame [s]", low=0.05, high=60.0,
          read_only=True),
    Param("reconnect_after_s", 2.0, "reconnect after this long without a frame [s]", low=0.1, high=600.0,
          read_only=True),
    diagnostics_period_param(),
)
"""The natnet_bridge node's parameters, the one place their defaults are written."""


def main(args: list[str] | None = None) -> None:
    spin_nodes([NatNetBridge], "natnet_bridge", args)


if __name__ == "__main__":
    main()
