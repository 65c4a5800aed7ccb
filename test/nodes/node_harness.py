"""Helpers of the node tests: a Harness spinning nodes with a probe node, diagnostics text, test poses.

(Not in conftest.py, so that `from conftest import ...` elsewhere keeps meaning test/conftest.py.)
"""

from __future__ import annotations

import threading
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
        self._apart: list[tuple] = []  # (node, executor, stop event, thread) of the nodes spun apart
        self._unfreeze: Callable[[], None] | None = None

    def add(self, node: Node) -> Node:
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def make(self, cls: type, remaps: dict[str, str] | None = None, **params) -> Node:
        """A node of class `cls` in this context with parameters `params` (dotted names as `a__b`) and topic
        remappings {from: to}."""
        overrides = [Parameter(k.replace("__", "."), value=v) for k, v in params.items()]
        args = ["--ros-args", *[x for a, b in (remaps or {}).items() for x in ("-r", f"{a}:={b}")]] if remaps else None
        return self.add(cls(context=self.context, parameter_overrides=overrides, cli_args=args))

    def make_apart(self, cls: type, **params) -> Node:
        """`make`, but the node is spun by an executor of its own (the nodes' EventsExecutor) in a thread of its
        own, so the probe's work does not hold up its callbacks (tests of its behaviour in real time); the objects
        alive then are frozen out of the garbage collector's reach, as a node process does (a full collection
        over the models of the earlier tests would pause the thread for tens of ms)."""
        import gc

        from rclpy.experimental.events_executor import EventsExecutor

        from lwl2_ros.nodes.spin import freeze_startup_objects

        overrides = [Parameter(k.replace("__", "."), value=v) for k, v in params.items()]
        node = cls(context=self.context, parameter_overrides=overrides)
        if not self._apart:
            freeze_startup_objects()
            self._unfreeze = gc.unfreeze
        executor = EventsExecutor(context=self.context)
        executor.add_node(node)
        stop = threading.Event()

        def spin() -> None:
            while not stop.is_set() and self.context.ok():
                executor.spin_once(timeout_sec=0.05)

        thread = threading.Thread(target=spin, daemon=True)
        thread.start()
        self._apart.append((node, executor, stop, thread))
        return node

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
        from lwl2_ros.nodes.topics import STREAM_QOS

        got: list = []
        self.probe.create_subscription(msg_type, topic, got.append, qos or STREAM_QOS)
        return got

    def collect_timed(self, msg_type: type, topic: str, qos=None) -> list:
        """A list that fills with (receive time [s, monotonic], message) of `topic`."""
        from lwl2_ros.nodes.topics import STREAM_QOS

        got: list = []
        self.probe.create_subscription(msg_type, topic, lambda m: got.append((time.monotonic(), m)),
                                       qos or STREAM_QOS)
        return got

    def collect_stamped(self, msg_type: type, topic: str, qos=None) -> list:
        """A list that fills with (source time [s], receipt time [s], message) of `topic`: when the publisher
        sent it and when this process's middleware received it (both system clock), apart from when the
        executor got round to it."""
        from lwl2_ros.nodes.topics import STREAM_QOS

        got: list = []

        def keep(msg, info) -> None:
            sent, came = info.get("source_timestamp"), info.get("received_timestamp")
            got.append((sent / 1e9 if sent else time.time(), came / 1e9 if came else time.time(), msg))

        self.probe.create_subscription(msg_type, topic, keep, qos or STREAM_QOS)
        return got

    def publisher(self, msg_type: type, topic: str, qos=None):
        from lwl2_ros.nodes.topics import STREAM_QOS

        return self.probe.create_publisher(msg_type, topic, qos or STREAM_QOS)

    def wait_matched(self, pub, count: int = 1, timeout: float = 3.0) -> bool:
        return self.spin_until(lambda: pub.get_subscription_count() >= count, timeout)

    def close(self) -> None:
        for node, executor, stop, thread in self._apart:
            stop.set()
            thread.join(timeout=5.0)
            executor.remove_node(node)
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
        self.executor.shutdown(timeout_sec=1.0)
        for node in reversed(self.nodes):
            node.destroy_node()
        if self._unfreeze is not None:
            self._unfreeze()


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


def window_ratios(times: np.ndarray, q: np.ndarray, vmax: np.ndarray,
                  windows: tuple[float, ...] = (0.010, 0.025, 0.050, 0.100)) -> dict[float, float]:
    """{window W [s]: the largest speed over any two commands at least W apart, as a fraction of the limit}:
    max over pairs i < j with t_j - t_i >= W of max_joint |q_j - q_i| / (vmax (t_j - t_i)). `times` (T,) in
    order of the stream, `q` (T, n)."""
    order = np.argsort(times, kind="stable")
    t, q = np.asarray(times, dtype=float)[order], np.asarray(q, dtype=float)[order]
    out = {}
    for w in windows:
        worst = 0.0
        for i in range(len(t)):
            later = np.flatnonzero(t[i + 1:] - t[i] >= w) + i + 1
            if later.size:
                ratio = np.abs(q[later] - q[i]) / (vmax * (t[later] - t[i])[:, None])
                worst = max(worst, float(ratio.max()))
        out[w] = worst
    return out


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


def count_timers_made(node) -> list:
    """A list that gets an entry each time `node` makes a timer from now on (its own `create_timer`, wrapped)."""
    made: list = []
    create = node.create_timer

    def counted(*args, **kwargs):
        made.append(args[0] if args else kwargs.get("timer_period_sec"))
        return create(*args, **kwargs)

    node.create_timer = counted
    return made
