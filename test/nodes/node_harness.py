"""Helpers of the node tests: a Harness spinning nodes with a probe node, diagnostics text, test poses.

(Not in conftest.py, so that `from conftest import ...` elsewhere keeps meaning test/conftest.py.)
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter


class Harness:
    """Nodes under test plus a probe node on one SingleThreadedExecutor, with bounded waits."""

    def __init__(self, context: Context):
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.probe = Node("probe", context=context)
        self.executor.add_node(self.probe)
        self.nodes: list[Node] = [self.probe]

    def add(self, node: Node) -> Node:
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def make(self, cls: type, **params) -> Node:
        """A node of class `cls` in this context with parameters `params` (dotted names as `a__b`)."""
        overrides = [Parameter(k.replace("__", "."), value=v) for k, v in params.items()]
        return self.add(cls(context=self.context, parameter_overrides=overrides))

    def spin_until(self, done: Callable[[], bool], timeout: float = 3.0) -> bool:
        """Spin until `done()` or `timeout` seconds; returns done()."""
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.005)
        return True

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def publish_refused(self, pub, msg, node) -> None:
        """Publish a message `node` refuses, spin until it counted the problem, then past the 0.2 s
        throttle of its reports (so each refusal is published on /diagnostics)."""
        before = sum(node.report.counts.values())
        pub.publish(msg)
        assert self.spin_until(lambda: sum(node.report.counts.values()) > before)
        self.spin_for(0.21)

    def collect(self, msg_type: type, topic: str, qos=None) -> list:
        """A list that fills with the messages of `topic`."""
        from lwl2_ros.nodes.common import STREAM_QOS

        got: list = []
        self.probe.create_subscription(msg_type, topic, got.append, qos or STREAM_QOS)
        return got

    def collect_timed(self, msg_type: type, topic: str, qos=None) -> list:
        """A list that fills with (receive time [s, monotonic], message) of `topic`."""
        from lwl2_ros.nodes.common import STREAM_QOS

        got: list = []
        self.probe.create_subscription(msg_type, topic, lambda m: got.append((time.monotonic(), m)),
                                       qos or STREAM_QOS)
        return got

    def publisher(self, msg_type: type, topic: str, qos=None):
        from lwl2_ros.nodes.common import STREAM_QOS

        return self.probe.create_publisher(msg_type, topic, qos or STREAM_QOS)

    def wait_matched(self, pub, count: int = 1, timeout: float = 3.0) -> bool:
        return self.spin_until(lambda: pub.get_subscription_count() >= count, timeout)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        for node in reversed(self.nodes):
            node.destroy_node()


def diagnostics_text(arrays: list) -> str:
    """All messages and key/values of collected DiagnosticArray messages, as one string."""
    parts = []
    for arr in arrays:
        for st in arr.status:
            parts.append(f"{st.name}: {st.message} " + " ".join(f"{kv.key}={kv.value}" for kv in st.values))
    return "\n".join(parts)


def last_values(arrays: list, name: str) -> dict[str, str]:
    """Key/values of the last status of node `name` (e.g. "lwl2_ros/transition_planner") with a `commands`,
    `forwarded` ... summary, i.e. the latest periodic status."""
    for arr in reversed(arrays):
        for st in arr.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name == name and "kind" not in values:
                return values
    return {}


# Hand-built poses with both hands pulled across the chest (the values of test/conftest.py): they collide.
ARMS_CROSSED = {
    "theo": [0.0, -0.02, -1.57, -1.57, -0.56, 2.83, 0.66, 0.02, 1.57, 1.57, 0.56, -2.83, -0.66],
    "coman": [0.0, 0.0, 0.69, 0.2, 1.2, -1.85, 1.34, 0.69, -0.2, -1.2, -1.85, 0.0],
}


def crossing(checker, q_free: np.ndarray, q_bad: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(last feasible, first infeasible) poses less than one `step` apart on the line q_free → q_bad."""
    n = max(2, int(np.ceil(np.max(np.abs(q_bad - q_free) / step))) * 2)
    prev = q_free
    for t in np.linspace(0.0, 1.0, n + 1)[1:]:
        q = q_free + t * (q_bad - q_free)
        if not checker.is_feasible(q):
            return prev, q
        prev = q
    raise AssertionError("the line never became infeasible")


class PublishLog:
    """Stands in for a node's publisher: records (time [s], message, names of the calling functions) of
    every publish, then publishes. Serialized messages (bytes) are recorded deserialized."""

    def __init__(self, pub):
        self.pub, self.log = pub, []

    def publish(self, msg) -> None:
        import sys

        names, frame = set(), sys._getframe(1)
        while frame is not None:
            names.add(frame.f_code.co_name)
            frame = frame.f_back
        if isinstance(msg, bytes):
            from rclpy.serialization import deserialize_message

            self.log.append((time.monotonic(), deserialize_message(msg, self.pub.msg_type), names))
        else:
            self.log.append((time.monotonic(), msg, names))
        self.pub.publish(msg)

    def __getattr__(self, name: str):
        return getattr(self.pub, name)
