"""relay: subscribes `input`, publishes each message unchanged on `output` (the baseline of `lwl2 bench pipeline`).

No processing: with `raw` (default false) the CDR bytes are forwarded without deserialisation; otherwise the
message is deserialised and published again, as every real node does with its input. `type` is the ROS 2
message type (`pkg/msg/Type`). QoS: reliable, keep the `input_depth` / `output_depth` latest (the bench gives each hop
the depth the real nodes use on it).
"""

from __future__ import annotations

import importlib

from rclpy.node import Node

from .errors import NodeConfigError
from .params import Param, Params
from .qos_depths import STREAM_DEPTH
from .spin import spin_nodes
from .topics import reliable_qos


def message_class(msgtype: str) -> type:
    """`pkg/msg/Type` (or `pkg/Type`) → the rclpy message class."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise NodeConfigError(f"message type must be pkg/msg/Type (e.g. sensor_msgs/msg/JointState), got {msgtype!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise NodeConfigError(f"unknown message type {msgtype!r}") from None


def message_class_error(value: str) -> str | None:
    """Why `value` is not a known message type (None when it is): a `Param` check."""
    try:
        message_class(value)
    except NodeConfigError as err:
        return str(err)
    return None


class Relay(Node):
    """`input` → `output`, message by message."""

    def __init__(self, **kwargs):
        super().__init__("relay", **kwargs)
        self.params = Params(self, [
            Param("input", "/relay/in", "topic to subscribe", read_only=True),
            Param("output", "/relay/out", "topic to publish", read_only=True),
            Param("type", "sensor_msgs/msg/JointState", "message type (pkg/msg/Type)", check=message_class_error,
                  read_only=True),
            Param("raw", False, "forward the CDR bytes without deserialising them", read_only=True),
            Param("input_depth", STREAM_DEPTH, "messages kept on the input (reliable, keep last)", low=1, high=1000,
                  read_only=True),
            Param("output_depth", STREAM_DEPTH, "messages kept on the output (reliable, keep last)", low=1, high=1000,
                  read_only=True),
        ])
        p = self.params
        cls = message_class(p["type"])
        self.count = 0
        self.pub = self.create_publisher(cls, p["output"], reliable_qos(p["output_depth"]))
        self.create_subscription(cls, p["input"], self._forward, reliable_qos(p["input_depth"]), raw=p["raw"])
        self.get_logger().info(f"relaying {p['input']} -> {p['output']} ({p['type']}{', raw' if p['raw'] else ''})")

    def _forward(self, msg) -> None:
        self.pub.publish(msg)
        self.count += 1


def main(args=None):
    spin_nodes([Relay], "relay", args)


if __name__ == "__main__":
    main()
