"""End-to-end helpers: an in-test rclpy observer of the pipeline's topics, and bounded waits.

The observer is an rclpy node in the test process, on its own rclpy Context with the same domain id and
Fast DDS profile as the node processes; it records what arrives (receive time, message), can publish the
e-stop and call the nodes' services (re-arm). In a `namespace` its relative names (the e-stop, topics to watch)
are that namespace's; what it records is keyed by the fully qualified topic name.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

import numpy as np

from lwl2_ros.cli.processes import fastdds_profile


class Observer:
    """Records what arrives on the pipeline's output topics and publishes the e-stop.

    Times are the publishers' source timestamps (wall clock, `time.time()` seconds), not when this
    process's executor got round to the message: a busy test process may take messages late, but the
    order and timing of what the nodes published stay exact.
    """

    def __init__(self, domain_id: int, topics: tuple[str, ...] = ("/joint_commands", "/lwl2/target"),
                 namespace: str = "/"):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
        os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool

        from lwl2_ros.nodes.topics import DIAG_QOS, DIAGNOSTICS, ESTOP

        self.node = rclpy.create_node("e2e_observer", namespace=namespace, context=self.context)
        self.lock = threading.Lock()
        self.msgs: dict[str, list[tuple[float, object]]] = {DIAGNOSTICS: []}  # topic → (source time, message)
        self.sequence: dict[str, list[int]] = {}  # topic → the publication sequence number of each message
        # reliable like the publishers, with a deep reader queue: a busy test process loses nothing
        self._qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE)
        self._joint_state, self._bool = JointState, Bool
        for topic in topics:
            self.watch(topic)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self._keep(DIAGNOSTICS), DIAG_QOS)
        # the e-stop as `ros2 topic pub` sends it: reliable, volatile
        self._estop_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.VOLATILE)
        self.estop_pub = self.node.create_publisher(Bool, ESTOP, self._estop_qos)
        self._estop_pubs = {self.estop_pub.topic_name: self.estop_pub}
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def watch(self, topic: str, msg_type: type | None = None) -> str:
        """Record a topic (JointState unless `msg_type`), keyed by its fully qualified name (returned)."""
        name = self.node.resolve_topic_name(topic)
        with self.lock:
            self.msgs.setdefault(name, [])
        self.node.create_subscription(msg_type or self._joint_state, topic, self._keep(name), self._qos)
        return name

    def _keep(self, topic: str) -> Callable:
        def keep(msg, info) -> None:
            sent = info.get("source_timestamp") if isinstance(info, dict) else None
            with self.lock:
                self.msgs[topic].append((sent / 1e9 if sent else time.time(), msg))
                self.sequence.setdefault(topic, []).append(int(info.get("publication_sequence_number") or -1))
        return keep

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # shutting down
                return

    def estop(self, on: bool, topic: str | None = None) -> float:
        """Publish the e-stop (this namespace's `lwl2/estop`, or `topic`, e.g. `/lwl2/estop_all`); when it was
        sent (time.time())."""
        pub = self.estop_pub if topic is None else self.estop_publisher(topic)
        wall = time.time()
        pub.publish(self._bool(data=bool(on)))
        return wall

    def estop_publisher(self, topic: str):
        """A publisher of std_msgs/Bool on `topic` as `ros2 topic pub` has it (one per resolved name)."""
        name = self.node.resolve_topic_name(topic)
        if name not in self._estop_pubs:
            self._estop_pubs[name] = self.node.create_publisher(self._bool, topic, self._estop_qos)
        return self._estop_pubs[name]

    def topics(self) -> dict[str, list[str]]:
        """Every topic in the ROS graph now, with its types."""
        return dict(self.node.get_topic_names_and_types())

    def trigger(self, service: str, timeout_s: float = 10.0):
        """Call a std_srvs/Trigger service (e.g. `/collision_guard/rearm`); its response."""
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, service)
        try:
            if not wait_until(client.service_is_ready, timeout_s):
                raise AssertionError(f"service {service} is not there")
            future = client.call_async(Trigger.Request())
            if not wait_until(future.done, timeout_s):
                raise AssertionError(f"service {service} did not answer")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def get(self, topic: str, since: float = 0.0) -> list[tuple[float, object]]:
        """(source time, message) of everything published on `topic` from `since` (time.time()) on."""
        with self.lock:
            return [(t, m) for t, m in self.msgs[self.node.resolve_topic_name(topic)] if t >= since]

    def positions(self, topic: str, since: float = 0.0) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """(source times (T,), positions (T, n), names) of a JointState topic."""
        got = self.get(topic, since)
        if not got:
            return np.zeros(0), np.zeros((0, 0)), ()
        names = tuple(got[-1][1].name)
        keep = [(t, m) for t, m in got if tuple(m.name) == names]
        return (np.array([t for t, _ in keep]), np.array([list(m.position) for _, m in keep], dtype=float), names)

    def diagnostics(self, since: float = 0.0) -> list[tuple[float, str, int, str, dict]]:
        """(time, status name, level, message, values) of every received status."""
        out = []
        for t, arr in self.get("/diagnostics", since):
            for st in arr.status:
                level = st.level if isinstance(st.level, int) else int.from_bytes(st.level, "little")
                out.append((t, st.name, level, st.message, {kv.key: kv.value for kv in st.values}))
        return out

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self.thread.join(timeout=2.0)
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.context)


def wait_until(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.02) -> bool:
    """Poll `predicate` until it is true or `timeout_s` passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
