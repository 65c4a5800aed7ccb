"""recorder: writes topics to a rosbag2 bag (the `rosbags` writer; the PyPI ROS wheels have no rosbag2).

Parameters `topics` and `types` (same length, `pkg/msg/Type`) name what to record; `output` is the bag
folder to create (it must not exist). Names are resolved in the node's namespace (the defaults are relative:
in `/theo_a` they record `/theo_a/joint_commands`, ...) and the bag holds the fully qualified names. Messages are
taken as CDR bytes (raw subscriptions, no deserialisation) and stamped with their receive time. Latched topics
(`robot_description`, `lwl2/estop_state`, `*_info`) are subscribed transient local, so their last message is
recorded too; `lwl2/estop` is an ordinary (volatile) stream, so the e-stops of volatile publishers are recorded
as well.
The bag is closed on shutdown (SIGINT), which writes its metadata.yaml.

Discovery is two-sided: a publisher can count the recorder as matched before the recorder's own
subscription has matched the publisher, and the messages in between are lost to the recording. The
recorder therefore says on `lwl2/recorder/status` (std_msgs/String, latched, JSON `{"output": ...,
"matched": [resolved topics with a publisher matched on its side]}`) which topics it really receives, and
`mocap_player` (parameter `wait_for_recorder`) waits for that before its first frame.
"""

from __future__ import annotations

import json
import sys
import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from .errors import NodeConfigError
from .messages import steady_clock
from .params import Param, Params
from .relay import message_class, message_class_error
from .spin import spin_nodes
from .topics import (
    COMMANDS,
    DESCRIPTION,
    ESTOP_STATE,
    LATCHED_QOS,
    RECORDER_STATUS,
    SKELETON,
    SKELETON_INFO,
    STATES,
    TARGET,
)

DEFAULT_TOPICS = [SKELETON, SKELETON_INFO, TARGET, COMMANDS, STATES]
DEFAULT_TYPES = ["geometry_msgs/msg/PoseArray", "std_msgs/msg/String", "sensor_msgs/msg/JointState",
                 "sensor_msgs/msg/JointState", "sensor_msgs/msg/JointState"]
LATCHED = (DESCRIPTION, ESTOP_STATE)
DEEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
"""Streams: reliable like the publishers, with a deep reader queue so a busy recorder loses nothing."""


def _latched(topic: str, latched: set[str]) -> bool:
    """`topic` (resolved) is one of the resolved `latched` names or an `*_info` topic."""
    return topic in latched or topic.endswith("_info")


class Recorder(Node):
    """Raw messages of `topics` → a new bag at `output`."""

    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        self.params = Params(self, [
            Param("output", "", "bag folder to create (required; must not exist)", read_only=True),
            Param("topics", DEFAULT_TOPICS, "topics to record", read_only=True),
            Param("types", DEFAULT_TYPES, "message type of each topic (pkg/msg/Type)", read_only=True),
            Param("storage", "mcap", "storage plugin", choices=("mcap", "sqlite3"), read_only=True),
        ], cross_check=_same_length)
        p = self.params
        if not p["output"]:
            raise NodeConfigError("recorder: parameter output (the bag folder) is required")
        from lwl2_ros.io.bags import BagError, BagRecorder

        latched = {self.resolve_topic_name(t) for t in LATCHED}
        topics = [self.resolve_topic_name(t) for t in p["topics"]]
        try:
            bag = BagRecorder(p["output"], p["storage"]).open()
            self.bag: BagRecorder | None = bag  # None once closed
            for topic, msgtype in zip(topics, p["types"]):
                bag.add_topic(topic, msgtype, latched=_latched(topic, latched))
        except BagError as err:
            raise NodeConfigError(f"recorder: {err}") from None
        self.counts = {t: 0 for t in topics}
        self.subscriptions_by_topic = {
            topic: self.create_subscription(message_class(msgtype), topic, self._writer(topic),
                                            LATCHED_QOS if _latched(topic, latched) else DEEP_QOS, raw=True)
            for topic, msgtype in zip(topics, p["types"])}
        self.status_pub = self.create_publisher(String, RECORDER_STATUS, LATCHED_QOS)
        self.matched: list[str] | None = None
        self._publish_status()
        self.create_timer(0.1, self._publish_status, clock=steady_clock())
        self.get_logger().info(f"recording {', '.join(topics)} to {p['output']}")

    def _publish_status(self) -> None:
        """The topics whose publishers this recorder's subscriptions have matched, when that changes."""
        matched = [t for t, sub in self.subscriptions_by_topic.items() if sub.get_publisher_count() > 0]
        if matched != self.matched:
            self.matched = matched
            self.status_pub.publish(String(data=json.dumps({"output": self.params["output"], "matched": matched})))

    def _writer(self, topic: str):
        def write(raw: bytes) -> None:
            if self.bag is not None:
                self.bag.write(topic, time.time_ns(), raw)
                self.counts[topic] += 1
        return write

    def close(self) -> None:
        if self.bag is not None:
            bag, self.bag = self.bag, None
            bag.close()
            print(f"[recorder] closed {self.params['output']}: {self.counts}", file=sys.stderr, flush=True)

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def _same_length(values: dict) -> str | None:
    topics, types = values.get("topics") or [], values.get("types") or []
    if len(topics) != len(types):
        return f"topics ({len(topics)}) and types ({len(types)}) must have the same length"
    bad = [t for t in types if message_class_error(t)]
    return f"unknown message types {bad}" if bad else None


def main(args=None):
    spin_nodes([Recorder], "recorder", args)


if __name__ == "__main__":
    main()
