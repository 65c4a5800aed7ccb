"""mocap_player: replays a mocap source onto `/mocap/skeleton` (geometry_msgs/PoseArray).

Parameter `source` is one of:
- a rosbag2 skeleton bag (folder, .mcap or .db3): the recorded CDR bytes of `bag_topic` are published as
  they are (no deserialisation), with the recorded timing divided by `rate`. `restamp` (default) writes the
  publish time into the header stamp, so stamps keep increasing across loops; without it the recorded
  stamps are kept, and `publish_clock` publishes them on `/clock` for nodes run with `use_sim_time`. The
  bag's `<bag_topic>_info` message is republished latched on `/mocap/skeleton_info`.
- a BVH file, a DeepMimic clip file or a DeepMimic clip name (`punch`, `humanoid3d_dance_a`): the positions
  of `skeleton.joints` (KEYPOINTS names by default), plus the clip's hip joints `r_hip`, `l_hip` with
  `include_hips`, at the clip's frame rate × `rate`, stamped with the publish time; a latched
  `/mocap/skeleton_info` JSON (schema `lwl2_ros.skeleton_info`, as in io/bags.py) names them.

Frames are published from a worker thread that sleeps until each frame is due; the executor keeps the
parameter services alive. `rate` can be changed while playing. Before the first frame it can wait for
`wait_for_subscribers` matched subscribers and for a recorder that says (on `/lwl2/recorder/status`) it
receives the topics in `wait_for_recorder`, then `match_settle_s`.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseArray
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton

from .cdr import read_stamp_ns, restamped
from .diagnostics import OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .messages import pose_array, steady_clock, to_stamp
from .params import Param, Params, diagnostics_period_param
from .spin import spin_nodes
from .topics import BAG_SKELETON, CLOCK, LATCHED_QOS, PIPELINE_QOS, RECORDER_STATUS, SKELETON, STREAM_QOS

DEFAULT_SOURCE = "humanoid3d_punch"
def is_bag(path: str) -> bool:
    p = Path(path)
    return p.suffix.lower() in (".mcap", ".db3") or (p.is_dir() and (p / "metadata.yaml").is_file())


def clip_skeleton(source: str, joints: list[str], include_hips: bool) -> Skeleton:
    """A clip's positions of `joints` (keypoint names map through the clip's keypoints) and its hips."""
    from lwl2_ros.io.mocap import load_clip

    clip = load_clip(source)
    hips = clip.meta.get("hip_keypoints") or {}
    names, index = [], []
    for j in joints:
        name = clip.keypoints.get(j, j)
        if name not in clip.names:
            raise NodeConfigError(f"skeleton.joints names {j!r}, which clip {clip.source} lacks; its joints: "
                                  f"{list(clip.names)}; keypoints: {list(KEYPOINTS)}")
        names.append(j)
        index.append(clip.names.index(name))
    meta = {}
    if include_hips and all(k in hips and hips[k] in clip.names for k in ("r_hip", "l_hip")):
        for k in ("r_hip", "l_hip"):
            if k not in names:
                names.append(k)
                index.append(clip.names.index(hips[k]))
        meta["hip_keypoints"] = {"r_hip": "r_hip", "l_hip": "l_hip"}
    keypoints = {k: k for k in KEYPOINTS}
    return Skeleton(tuple(names), clip.positions[:, index], clip.fps, keypoints, source=clip.source,
                    license=clip.license, meta=meta)


class MocapPlayer(Node):
    """Replays a skeleton bag or clip with its recorded timing."""

    def __init__(self, **kwargs):
        super().__init__("mocap_player", **kwargs)
        self.params = Params(self, PARAMETERS)
        p = self.params
        self.report = Reporter(self, hardware_id=p["source"])
        self.pub = self.create_publisher(PoseArray, p["topic"], PIPELINE_QOS)
        self.info_pub = self.create_publisher(String, p["topic"] + "_info", LATCHED_QOS)
        self.clock_pub = self.create_publisher(Clock, CLOCK, STREAM_QOS)
        self.recorded: set[str] = set()  # topics a recorder receives (its /lwl2/recorder/status)
        if p["wait_for_recorder"]:
            self.create_subscription(String, RECORDER_STATUS, self._on_recorder_status, LATCHED_QOS)
        self.sent = 0
        self.loops = 0
        self.state = "starting"
        self._stop = threading.Event()
        try:
            self._open_source()
        except Lwl2Error as err:
            raise NodeConfigError(f"mocap_player: source {p['source']!r}: {err}") from None
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self._thread = threading.Thread(target=self._run, name="mocap_player", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ sources
    def _open_source(self) -> None:
        p = self.params
        src = p["source"]
        if is_bag(src):
            from lwl2_ros.io.bags import bag_info

            summary = bag_info(src)
            topics = {t.topic: t for t in summary.topics}
            if p["bag_topic"] not in topics:
                raise NodeConfigError(f"bag has no topic {p['bag_topic']}; topics: {sorted(topics)}")
            self.kind, self.n_frames = "bag", topics[p["bag_topic"]].count
            self.info_topic = p["bag_topic"] + "_info" if p["bag_topic"] + "_info" in topics else None
            self.fps = float(summary.skeletons.get(p["bag_topic"], {}).get("fps", 0.0))
        else:
            skel = clip_skeleton(src, p["skeleton.joints"], p["include_hips"])
            self.kind, self.n_frames, self.fps = "clip", skel.n_frames, skel.fps
            self.clip = skel
            from lwl2_ros.io.bags import skeleton_info

            self.info_pub.publish(String(data=json.dumps(skeleton_info(skel, self.pub.topic_name, p["frame_id"]))))
        self.get_logger().info(f"{self.kind} {src}: {self.n_frames} frames"
                               + (f" at {self.fps:.1f} fps" if self.fps else ""))

    def _frames(self) -> Iterator[tuple[int, object]]:
        """(time since the first frame [ns], raw CDR bytes or (J, 3) positions) of one pass."""
        if self.kind == "clip":
            step = 1e9 / self.clip.fps
            for i, pts in enumerate(self.clip.positions):
                yield int(round(i * step)), pts
            return
        from lwl2_ros.io.bags import iter_raw

        topic = self.params["bag_topic"]
        topics = [topic] + ([self.info_topic] if self.info_topic else [])
        first = None
        for name, t_ns, _, raw in iter_raw(self.params["source"], topics):
            if name != topic:
                if self.loops == 0:
                    self.info_pub.publish(raw)  # the bag's own skeleton info, latched
                continue
            first = t_ns if first is None else first
            yield t_ns - first, raw

    def _on_recorder_status(self, msg: String) -> None:
        try:
            matched = json.loads(msg.data).get("matched", [])
            self.recorded = {str(t) for t in matched}
        except (ValueError, AttributeError, TypeError) as err:
            self.report.problem("recorder", f"unreadable recorder status ({err}): {msg.data[:80]!r}")

    # ------------------------------------------------------------------ playback
    def _run(self) -> None:
        try:
            self._play()
        except Exception as err:  # a live node never dies: report and stop playing
            self.state = f"failed: {err}"
            self.report.problem("playback", f"playback stopped: {type(err).__name__}: {err}")

    def _wait_until(self, done, describe, deadline: float) -> bool:
        """Poll `done()` every 50 ms until it holds or `deadline` (monotonic) passes, `describe()` as the state
        meanwhile; whether it holds (False as well when the node stops)."""
        while not done() and time.monotonic() < deadline:
            self.state = describe()
            if self._stop.wait(0.05):
                return False
        return done()

    def _wait_to_start(self) -> None:
        p = self.params
        if self._stop.wait(p["start_delay_s"]):
            return
        want, deadline = p["wait_for_subscribers"], time.monotonic() + p["wait_timeout_s"]
        if want and not self._wait_until(lambda: self.pub.get_subscription_count() >= want,
                                         lambda: f"waiting for {want} subscriber(s)", deadline):
            if self._stop.is_set():
                return
            self.report.problem("subscribers", f"only {self.pub.get_subscription_count()} of {want} subscribers "
                                f"after {p['wait_timeout_s']} s: playing anyway")
        recorded = {self.resolve_topic_name(t) for t in p["wait_for_recorder"]}  # (the recorder says resolved names)
        if recorded and not self._wait_until(
                lambda: not recorded - self.recorded,
                lambda: f"waiting for the recorder to match {sorted(recorded - self.recorded)}", deadline):
            if self._stop.is_set():
                return
            self.report.problem("recorder", f"the recorder has not matched {sorted(recorded - self.recorded)} "
                                f"after {p['wait_timeout_s']} s: playing anyway")
        if want or recorded:
            self._stop.wait(p["match_settle_s"])

    def _play(self) -> None:
        self._wait_to_start()
        p = self.params
        if not self._stop.is_set():
            self.get_logger().info("playing: the first frame goes out now")
        while not self._stop.is_set():
            self.state = "playing"
            due, last_t = time.monotonic(), 0
            for t_rel, frame in self._frames():
                due += max(0, t_rel - last_t) / 1e9 / p["rate"]
                last_t = t_rel
                if self._stop.wait(max(0.0, due - time.monotonic())):
                    return
                self._publish(frame)
            self.loops += 1
            if not p["loop"] or (p["max_loops"] and self.loops >= p["max_loops"]):
                break
            period = 1.0 / self.fps if self.fps else 0.0
            if self._stop.wait(period / p["rate"]):
                return
        self.state = "finished"
        self.get_logger().info(f"finished: {self.sent} frames in {self.loops} pass(es)")

    def _publish(self, frame: object) -> None:
        p = self.params
        now_ns = time.time_ns()
        if isinstance(frame, bytes | bytearray):
            stamp = now_ns
            if p["restamp"]:
                try:
                    frame = restamped(frame, now_ns)
                except NodeInputError as err:
                    self.report.problem("restamp", f"cannot restamp: {err}")
            else:
                try:
                    stamp = read_stamp_ns(frame)
                except NodeInputError as err:
                    self.report.problem("stamp", f"{err}: /clock takes the wall time")
            self.pub.publish(frame)
        else:
            stamp = now_ns
            self.pub.publish(pose_array(np.asarray(frame), to_stamp(stamp), p["frame_id"]))
        if p["publish_clock"]:
            self.clock_pub.publish(Clock(clock=to_stamp(stamp)))
        self.sent += 1

    def _diagnose(self) -> None:
        level = WARN if self.state.startswith("failed") else OK
        self.report.status(level, self.state, {"frames_sent": self.sent, "passes": self.loops,
                                               "frames_per_pass": self.n_frames, "rate": self.params["rate"],
                                               "source": self.params["source"], "kind": self.kind})

    def destroy_node(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        return super().destroy_node()


def _source_check(value: str) -> str | None:
    if not value:
        return "source must name a bag, a clip file or a DeepMimic clip"
    if is_bag(value) or Path(value).is_file():
        return None
    if Path(value).exists():
        return f"source {value!r} is a folder without metadata.yaml, not a rosbag2 bag"
    if len(Path(value).parts) == 1:
        from lwl2_ros.io.mocap import MocapError, deepmimic_clip_path

        try:
            deepmimic_clip_path(value)
        except MocapError as err:
            return str(err)
        return None
    return f"source {value!r}: no such file"


def _names_check(value: list[str]) -> str | None:
    if not value:
        return "skeleton.joints must name at least the 7 keypoints"
    if len(set(value)) != len(value):
        return f"skeleton.joints has duplicates: {value}"
    return None


PARAMETERS: tuple[Param, ...] = (
    Param("source", DEFAULT_SOURCE, "skeleton bag (folder/.mcap/.db3), BVH or DeepMimic file, or DeepMimic "
          "clip name", check=_source_check, read_only=True),
    Param("bag_topic", BAG_SKELETON, "PoseArray topic to replay from a bag", read_only=True),
    Param("topic", SKELETON, "output topic (geometry_msgs/PoseArray)", read_only=True),
    Param("rate", 1.0, "playback speed factor (2.0 = twice as fast)", low=0.01, high=100.0),
    Param("loop", True, "start again at the end"),
    Param("max_loops", 0, "stop after this many passes (0 = no limit)", low=0, high=1_000_000),
    Param("restamp", True, "bags: write the publish time into the header stamps (clips are always "
          "stamped with the publish time)"),
    Param("publish_clock", False, "publish the frame stamps on /clock (for use_sim_time)"),
    Param("skeleton.joints", list(KEYPOINTS), "clips: joints to publish, in this order (keypoint names "
          "map through the clip's keypoints)", check=_names_check, read_only=True),
    Param("include_hips", True, "clips: append the hip joints r_hip, l_hip when the clip has them",
          read_only=True),
    Param("frame_id", "world", "header frame_id of clip frames"),
    Param("start_delay_s", 0.0, "wait this long before the first frame [s]", low=0.0, high=3600.0),
    Param("wait_for_subscribers", 0, "wait until this many subscribers are matched (0 = do not wait)",
          low=0, high=64),
    Param("wait_for_recorder", [], "wait until a recorder reports on /lwl2/recorder/status that its own "
          "subscriptions matched these topics ([] = do not wait)", kind="string_array", read_only=True),
    Param("wait_timeout_s", 10.0, "give up waiting for subscribers (and the recorder) after this long [s]",
          low=0.0, high=3600.0),
    Param("match_settle_s", 1.0, "after the subscribers matched, wait this long before the first frame: "
          "discovery is two-sided, and a subscriber that has not yet matched the player on its side misses "
          "the first frames [s]", low=0.0, high=60.0),
    diagnostics_period_param(),
)
"""The mocap_player node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


def main(args: list[str] | None = None) -> None:
    spin_nodes([MocapPlayer], "mocap_player", args)


if __name__ == "__main__":
    main()
