"""A node's logs and `/diagnostics` (`Reporter`): periodic status, refused input counted per kind and throttled,
odd input noted."""

from __future__ import annotations

import time
from collections import Counter
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from .topics import DIAG_QOS, DIAGNOSTICS

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Reporter:
    """Logs and `/diagnostics` for one node: `status` for periodic summaries, `problem` for refused input
    (counted per kind, each kind logged and published at most every `throttle_s`), `note` for odd input that is
    counted but not refused (`noted`, e.g. `stamp`).

    Every status carries `verdict_path` (`native` or `python`, `native.verdict_path()`), logged once at start; a
    missing native extension without LWL2_NATIVE=0 stops the node here with the error that names the fix."""

    def __init__(self, node: Node, hardware_id: str = "", throttle_s: float = 0.2):
        from lwl2_ros.core import native

        self.node, self.hardware_id, self.throttle_s = node, hardware_id, throttle_s
        self.name = f"lwl2_ros{node.get_fully_qualified_name()}"  # lwl2_ros/<node> in the root namespace
        self.verdict_path = native.verdict_path()  # raises NativeError (an Lwl2Error) naming the fix
        node.get_logger().info(native.verdict_path_note())
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, DIAG_QOS)
        self.counts: Counter[str] = Counter()
        self.noted: Counter[str] = Counter()
        self._last: dict[str, float] = {}

    def status(self, level: bytes, message: str, values: dict[str, Any] | None = None) -> None:
        st = DiagnosticStatus(level=level, name=self.name, message=message, hardware_id=self.hardware_id)
        values = {**(values or {}), "verdict_path": self.verdict_path}
        st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(arr)

    def problem(self, kind: str, message: str, level: bytes = WARN, **values: Any) -> None:
        """A refused input or a held command: count it, log and publish it (throttled per kind)."""
        self.counts[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e9) < self.throttle_s:
            return
        self._last[kind] = now
        log = self.node.get_logger()
        if level == ERROR:  # separate call sites: rclpy refuses one call site logging at two severities
            log.error(f"{kind}: {message}")
        elif level == WARN:
            log.warning(f"{kind}: {message}")
        else:
            log.info(f"{kind}: {message}")
        self.status(level, f"{kind}: {message}", {"kind": kind, "count": self.counts[kind], **values})

    def note(self, kind: str, message: str, **values: Any) -> None:
        """Odd input that is used anyway (not a refusal): count it in `noted`, log and publish it as a WARN (throttled
        per kind, like `problem`)."""
        self.noted[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e9) < self.throttle_s:
            return
        self._last[kind] = now
        self.node.get_logger().warning(f"{kind}: {message}")
        self.status(WARN, f"{kind}: {message}", {"kind": kind, "count": self.noted[kind], **values})


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
