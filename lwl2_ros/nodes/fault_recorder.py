"""fault_recorder: every message of the command streams, with its receipt time, for `lwl2 bench faults`.

A separate process that takes part in nothing: raw subscriptions (CDR bytes, no deserialisation) of
`topics` (types in `types`), reliable with a deep reader queue so nothing is dropped on its side, each
message stored with the middleware's receipt time (`received_timestamp` of the message info, system
clock [ns]), the publisher's `source_timestamp` and sequence number (a gap: messages the publisher's history
no longer held when this recorder caught up) and the callback's own monotonic and system times.
Topics in `stamp_only` keep only their first 16 bytes (encapsulation + header stamp: the skeletons, whose
stamps are all that is compared). `/diagnostics` is decoded and kept as JSON lines. Every
`graph_period_s` it notes which nodes are in the ROS graph (a line whenever that set changes).

On shutdown (SIGINT/SIGTERM) it writes everything to `output` (an .npz): per topic `<key>__t` (receipt
times), `<key>__mono`, `<key>__wall`, `<key>__source`, `<key>__seq`, `<key>__data` (uint8, the messages
back to back) and `<key>__offsets` (N + 1), plus `topics` (JSON: key → topic), `diagnostics` and `graph` (JSON lines).
It uses rclpy's SingleThreadedExecutor (the EventsExecutor of these wheels passes no message info).
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Sequence

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .errors import NodeConfigError
from .messages import steady_clock
from .params import Param, Params
from .relay import message_class, message_class_error
from .topics import COMMANDS, DIAG_QOS, DIAGNOSTICS, LATCHED_QOS

DEEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
STAMP_BYTES = 16


def topic_key(topic: str) -> str:
    """A file-safe key of a topic name (`/joint_commands` → `joint_commands`)."""
    return re.sub(r"[^A-Za-z0-9]+", "_", topic).strip("_") or "root"


class FaultRecorder(Node):
    """Raw messages of `topics` with receipt times → an .npz at shutdown."""

    def __init__(self, **kwargs):
        super().__init__("fault_recorder", **kwargs)
        self.params = Params(self, [
            Param("output", "", "the .npz file to write at shutdown (required)", read_only=True),
            Param("topics", [COMMANDS], "topics to record", read_only=True),
            Param("types", ["sensor_msgs/msg/JointState"], "message type of each topic", read_only=True),
            Param("stamp_only", [], "topics of which only the header stamp is kept", kind="string_array",
                  read_only=True),
            Param("latched", [], "topics subscribed transient local (their last message too)", kind="string_array",
                  read_only=True),
            Param("graph_period_s", 0.1, "how often the node names in the graph are read [s]", low=0.01, high=10.0,
                  read_only=True),
        ])
        p = self.params
        if not p["output"]:
            raise NodeConfigError("fault_recorder: parameter output is required")
        if len(p["topics"]) != len(p["types"]):
            raise NodeConfigError(f"fault_recorder: {len(p['topics'])} topics but {len(p['types'])} types")
        bad = [t for t in p["types"] if message_class_error(t)]
        if bad:
            raise NodeConfigError(f"fault_recorder: unknown message types {bad}")
        self.keys = {topic_key(t): t for t in p["topics"]}
        self.data: dict[str, list] = {k: [] for k in self.keys}  # key → [(t_recv, mono, wall, bytes)]
        for topic, kind in zip(p["topics"], p["types"]):
            qos = LATCHED_QOS if topic in p["latched"] else DEEP_QOS
            self.create_subscription(message_class(kind), topic,
                                     self._keep(topic_key(topic), topic in p["stamp_only"]), qos, raw=True)
        self.diagnostics: list[str] = []
        from diagnostic_msgs.msg import DiagnosticArray

        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diagnostics, DIAG_QOS)
        self.graph: list[str] = []
        self._graph_last: list[str] | None = None
        self.create_timer(p["graph_period_s"], self._on_graph, clock=steady_clock())
        self.written = False
        self.get_logger().info(f"recording {', '.join(p['topics'])} to {p['output']}")

    def _keep(self, key: str, stamp_only: bool):
        rows = self.data[key]

        def keep(raw: bytes, info) -> None:
            mono, wall = time.monotonic_ns(), time.time_ns()
            recv = int(info.get("received_timestamp") or 0) if isinstance(info, dict) else 0
            source = int(info.get("source_timestamp") or 0) if isinstance(info, dict) else 0
            seq = int(info.get("publication_sequence_number") or 0) if isinstance(info, dict) else 0
            rows.append((recv or wall, mono, wall, source, bytes(raw[:STAMP_BYTES]) if stamp_only else bytes(raw),
                         seq))
        return keep

    def _on_diagnostics(self, msg) -> None:
        wall = time.time_ns()
        for st in msg.status:
            self.diagnostics.append(json.dumps({"t": wall, "name": st.name, "level": int.from_bytes(st.level, "little")
                                                if isinstance(st.level, bytes) else int(st.level),
                                                "message": st.message,
                                                "values": {kv.key: kv.value for kv in st.values}}))

    def _on_graph(self) -> None:
        try:
            names = sorted(f"{ns.rstrip('/')}/{n}" for n, ns in self.get_node_names_and_namespaces())
        except Exception as err:  # noqa: BLE001 - a graph query during shutdown
            names = [f"error: {err}"]
        if names != self._graph_last:
            self._graph_last = names
            self.graph.append(json.dumps({"t": time.time_ns(), "mono": time.monotonic_ns(), "nodes": names}))

    def write(self) -> None:
        """Write the .npz (once)."""
        if self.written:
            return
        self.written = True
        counts = save_recording(self.params["output"], self.keys, self.data, self.diagnostics, self.graph)
        print(f"[fault_recorder] wrote {self.params['output']}: {counts}", flush=True)


def save_recording(path: str, keys: dict[str, str], data: dict[str, list], diagnostics: list[str],
                   graph: list[str]) -> dict[str, int]:
    """Write a recording: `keys` key → topic, `data` key → [(receipt, mono, wall, source [ns], bytes, the
    publisher's sequence number)], diagnostics and graph as JSON lines. Returns the count per key."""
    import os

    arrays: dict[str, np.ndarray] = {"topics": np.array(json.dumps(keys)),
                                     "diagnostics": np.array("\n".join(diagnostics)),
                                     "graph": np.array("\n".join(graph))}
    counts = {}
    for key, rows in data.items():
        rows = list(rows)
        counts[key] = len(rows)
        for i, name in ((0, "t"), (1, "mono"), (2, "wall"), (3, "source"), (5, "seq")):
            arrays[f"{key}__{name}"] = np.array([r[i] if len(r) > i else 0 for r in rows], dtype=np.int64)
        sizes = np.array([len(r[4]) for r in rows], dtype=np.int64)
        arrays[f"{key}__offsets"] = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        arrays[f"{key}__data"] = np.frombuffer(b"".join(r[4] for r in rows), dtype=np.uint8)
    tmp = path + ".part.npz"
    np.savez(tmp, **arrays)  # type: ignore[arg-type]  # numpy's stub: a ** mapping could name allow_pickle (bool)
    os.replace(tmp, path)
    return counts


RECORDER_NICE = -10
"""The recorder stands where the robot's controller would, which runs at a raised (usually real-time) priority:
at this niceness where permitted, its receipt times measure the stream more than how long a busy 2-core machine
kept the recorder waiting. (SCHED_FIFO was tried: the middleware then delivered bursts of messages microseconds
apart, worse receipt times.)"""


def raise_priority() -> str:
    """Raise this process's priority to `RECORDER_NICE` where permitted; what it runs at, in words."""
    import os

    try:
        os.nice(RECORDER_NICE - os.nice(0))
    except OSError:
        return f"nice {os.nice(0)} (no permission to raise it)"
    return f"nice {os.nice(0)}"


def main(args: list[str] | None = None) -> None:
    from .spin import run_nodes

    priority = raise_priority()  # before rclpy.init: the middleware's receive threads inherit it

    def make() -> FaultRecorder:
        node = FaultRecorder()
        node.get_logger().info(f"scheduling: {priority}")
        return node

    def write(nodes: Sequence[FaultRecorder]) -> None:
        for node in nodes:
            node.write()

    raise SystemExit(run_nodes([make], "fault_recorder", args, before_destroy=write, executor="single"))


if __name__ == "__main__":
    main()
