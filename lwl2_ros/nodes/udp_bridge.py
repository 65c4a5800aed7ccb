"""udp_bridge: skeleton frames as JSON over UDP (`io/udp_skeleton.py`) → `/mocap/skeleton` (geometry_msgs/PoseArray).

Any pose estimator, game engine or mocap SDK drives the robot by sending one JSON object per datagram (the format,
its joint names and the joint order: `lwl2_ros/io/udp_skeleton.py`; `tools/send_udp_skeleton.py` streams a clip).
The bridge publishes exactly what mocap_player publishes, so the retargeter works unchanged: one PoseArray per frame
(positions in the fixed joint order, identity orientations, header stamp = the packet's `time`, frame_id = its
`frame_id` or parameter `frame_id`) and, once the order is fixed (at start by parameter `joints`, else by the first
valid packet), the latched `<topic>_info` JSON (schema `lwl2_ros.skeleton_info`) naming joints, keypoints and hips.

It listens on `bind_address`:`port` (UDP; default 127.0.0.1, this machine only: `0.0.0.0` (or `::`) opens it to
every interface, an interface's address to that network; `allowed_senders` then limits who may send). Every
datagram goes through, in this order: the sender check (`sender`), the size limit (`oversize`: larger than
`max_packet_bytes`, refused unread), the rate limit (`rate_limit`: a token bucket of `max_rate_hz` holding
`RATE_BURST_S` of frames, so a flood costs no parsing), then decoding and the joint layout (the kinds of
`PACKET_KINDS`). Each refusal is counted by kind (`Reporter.problem`, throttled on `/diagnostics`) and never stops
the stream (`socket`: a failed receive; `internal`: a bug, reported rather than fatal); frames are published in
arrival order (frame numbers are only counted: `frames_lost`, `out_of_order`).

Receiving: a background thread waits in a selector on the non-blocking UDP socket and on a wake-up socket pair,
and drains every datagram that is ready. A timer polling the socket from the executor would add up to one timer
period of latency to every frame and wake the process at least at the frame rate even when nothing comes; the
selector thread sleeps in the kernel until a datagram arrives (the GIL released) and publishes it at once (rclpy
publishers may be used from any thread; mocap_player's worker thread does the same). Shutdown is bounded: on
SIGINT/SIGTERM the spin loop ends and `destroy_node` wakes the thread through the socket pair, joins it (at most
`JOIN_TIMEOUT_S`) and closes the sockets.
"""

from __future__ import annotations

import ipaddress
import json
import selectors
import socket
import threading
import time
from collections import Counter
from typing import Any

from geometry_msgs.msg import PoseArray
from rclpy.node import Node
from std_msgs.msg import String

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.io.udp_skeleton import (
    HIP_JOINTS,
    MAX_FRAME_ID_CHARS,
    JointLayout,
    PacketError,
    decode_packet,
)

from .diagnostics import OK, WARN, Reporter
from .errors import NodeConfigError
from .messages import pose_array, steady_clock, to_stamp
from .params import Param, Params, diagnostics_period_param
from .spin import spin_nodes
from .topics import LATCHED_QOS, PIPELINE_QOS, SKELETON

DEFAULT_PORT = 9870
RATE_BURST_S = 0.1
"""The rate limit's bucket holds this many seconds of frames at `max_rate_hz` (network jitter bunches datagrams)."""
JOIN_TIMEOUT_S = 2.0
MAX_DRAIN = 256
"""Datagrams read per wake-up before the stop flag is looked at again."""


class TokenBucket:
    """`rate` tokens a second, at most `capacity` held; `take(now)` spends one when there is one."""

    def __init__(self, rate: float, capacity: float):
        self.rate, self.capacity = rate, capacity
        self.tokens = capacity  # full at the start
        self.last_s: float | None = None

    def take(self, now: float) -> bool:
        if self.last_s is not None:
            self.tokens = min(self.capacity, self.tokens + (now - self.last_s) * self.rate)
        self.last_s = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class UdpBridge(Node):
    """Receives JSON skeleton frames on a UDP port and publishes them as PoseArray (plus the latched info)."""

    def __init__(self, **kwargs):
        super().__init__("udp_bridge", **kwargs)
        self.params = Params(self, PARAMETERS, cross_check=_cross_check)
        p = self.params
        self.sock = self._open_socket()
        self.address = self.sock.getsockname()[:2]
        self.port = int(self.address[1])
        self.report = Reporter(self, hardware_id=f"udp://{self._where()}")
        self.pub = self.create_publisher(PoseArray, p["topic"], PIPELINE_QOS)
        self.info_pub = self.create_publisher(String, p["topic"] + "_info", LATCHED_QOS)
        self.allowed = {str(ipaddress.ip_address(a)) for a in p["allowed_senders"]}
        self.bucket = TokenBucket(p["max_rate_hz"], max(1.0, p["max_rate_hz"] * RATE_BURST_S))
        self.layout: JointLayout | None = None
        self.datagrams = self.published = 0
        self.frames_lost = self.out_of_order = 0
        self.last_frame: int | None = None
        self.last_sender = ""
        self.last_publish_s: float | None = None
        self._lock = threading.Lock()  # the Reporter's counters: the receiver thread counts, the timer reads
        self._since = (time.monotonic(), 0, 0)  # (time [s], published, refused) at the last status
        if p["joints"]:
            self._fix_layout(JointLayout.from_names(p["joints"], p["keypoints"]))
        self._stop = threading.Event()
        self._wake_r, self._wake_w = socket.socketpair()
        self._buf = bytearray(p["max_packet_bytes"] + 1)
        self._trunc = getattr(socket, "MSG_TRUNC", 0)  # Linux: recvfrom gives a datagram's real size, cut or not
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self._thread = threading.Thread(target=self._run, name="udp_bridge", daemon=True)
        self._thread.start()
        self.get_logger().info(f"listening on udp://{self._where()} for skeleton frames (JSON, v1) → {p['topic']}")

    def _where(self) -> str:
        host, port = self.address
        return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"

    def _open_socket(self) -> socket.socket:
        p = self.params
        try:
            family, kind, proto, _, address = socket.getaddrinfo(p["bind_address"], p["port"], type=socket.SOCK_DGRAM,
                                                                 flags=socket.AI_PASSIVE)[0]
            sock = socket.socket(family, kind, proto)
        except OSError as err:
            raise NodeConfigError(f"udp_bridge: bind_address {p['bind_address']!r}: {err}") from None
        try:
            sock.bind(address)
        except OSError as err:
            sock.close()
            raise NodeConfigError(f"udp_bridge: cannot listen on {p['bind_address']}:{p['port']} ({err}); choose "
                                  "another port, or stop what holds it") from None
        sock.setblocking(False)
        return sock

    # ------------------------------------------------------------------ receiving
    def _run(self) -> None:
        selector = selectors.DefaultSelector()
        selector.register(self.sock, selectors.EVENT_READ)
        selector.register(self._wake_r, selectors.EVENT_READ)
        try:
            while not self._stop.is_set():
                for key, _ in selector.select():
                    if key.fileobj is self.sock:
                        self._drain()
        finally:
            selector.close()

    def _drain(self) -> None:
        """Read and handle the datagrams that are ready (at most MAX_DRAIN)."""
        for _ in range(MAX_DRAIN):
            if self._stop.is_set():
                return
            try:
                size, sender = self.sock.recvfrom_into(self._buf, len(self._buf), self._trunc)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as err:  # e.g. an ICMP error a previous send left: say it, go on
                self._refuse("socket", f"receive failed: {err}")
                self._stop.wait(0.01)  # (an error that stays does not spin the thread)
                return
            try:
                self._handle(memoryview(self._buf)[:min(size, len(self._buf))], size, sender, time.time_ns())
            except Exception as err:  # noqa: BLE001 - a live node never dies on input: report, take the next
                self._refuse("internal", f"{type(err).__name__}: {err}")

    def _handle(self, data: memoryview, size: int, sender: tuple, received_ns: int) -> None:
        p = self.params
        self.datagrams += 1
        host = _host(str(sender[0]))
        if self.allowed and host not in self.allowed:
            self._refuse("sender", f"a datagram from {host}, not in allowed_senders {sorted(self.allowed)}")
            return
        self.last_sender = f"{host}:{sender[1]}"
        if size > p["max_packet_bytes"]:
            what = f"{size} bytes" if self._trunc else f"more than {p['max_packet_bytes']} bytes"
            self._refuse("oversize", f"a datagram of {what} (max_packet_bytes {p['max_packet_bytes']}) from "
                                     f"{self.last_sender}: refused unread")
            return
        if not self.bucket.take(time.monotonic()):
            self._refuse("rate_limit", f"more than max_rate_hz {p['max_rate_hz']:g} frames a second: dropped")
            return
        try:
            packet = decode_packet(data)
            layout = self.layout or self._fix_layout(JointLayout.from_packet(packet))
            points = layout.arrange(packet)  # (J, 3)
        except PacketError as err:
            self._refuse(err.kind, f"{err} (from {self.last_sender})")
            return
        if packet.frame is not None:
            self._count_frame(packet.frame)
        stamp = packet.time_ns if packet.time_ns is not None and p["use_sender_time"] else received_ns
        self.pub.publish(pose_array(points, to_stamp(stamp), packet.frame_id or p["frame_id"]))
        self.published += 1
        self.last_publish_s = time.monotonic()

    def _count_frame(self, frame: int) -> None:
        """Gaps in the sender's frame numbers (lost datagrams) and numbers not after the last one."""
        last, self.last_frame = self.last_frame, frame
        if last is None:
            return
        if frame > last:
            self.frames_lost += frame - last - 1
        else:
            self.out_of_order += 1
            with self._lock:
                self.report.note("frame_order", f"frame {frame} after frame {last} (a reordered datagram or a "
                                                "restarted sender): published in arrival order")

    def _fix_layout(self, layout: JointLayout) -> JointLayout:
        """Fix the joint order and publish the latched skeleton info."""
        p = self.params
        self.layout = layout
        info = layout.info(self.pub.topic_name, p["frame_id"], p["fps"], f"udp://{self._where()}")
        self.info_pub.publish(String(data=json.dumps(info)))
        self.get_logger().info(f"joint order (from the {layout.fixed_by}): {list(layout.names)}")
        return layout

    def _refuse(self, kind: str, message: str) -> None:
        with self._lock:
            self.report.problem(kind, message)

    # ------------------------------------------------------------------ status
    def _diagnose(self) -> None:
        with self._lock:
            counts: Counter[str] = Counter(self.report.counts)
        now, published, refused = time.monotonic(), self.published, sum(counts.values())
        (then, published_then, refused_then), self._since = self._since, (now, published, refused)
        if not self.published:
            state = f"listening on udp://{self._where()}: no frame yet"
        elif self.last_publish_s is not None and time.monotonic() - self.last_publish_s > 1.0:
            state = f"silent for {time.monotonic() - self.last_publish_s:.1f} s (last sender {self.last_sender})"
        else:
            state = f"receiving from {self.last_sender}"
        values: dict[str, Any] = {
            "datagrams": self.datagrams, "published": published, "refused": refused,
            **{f"refused_{k}": n for k, n in sorted(counts.items())}, "frames_lost": self.frames_lost,
            "out_of_order": self.out_of_order, "rate_hz": (published - published_then) / max(now - then, 1e-9),
            "address": self._where(), "joints": list(self.layout.names) if self.layout else "not fixed yet"}
        self.report.status(WARN if refused > refused_then else OK, state, values)

    def destroy_node(self):
        self._stop.set()
        try:
            self._wake_w.send(b"x")
        except OSError:
            pass
        if self._thread.is_alive():
            self._thread.join(timeout=JOIN_TIMEOUT_S)
        for s in (self.sock, self._wake_r, self._wake_w):
            s.close()
        return super().destroy_node()


def _host(address: str) -> str:
    """A sender's address as written in allowed_senders (an IPv4 sender on a dual-stack socket as IPv4)."""
    try:
        ip = ipaddress.ip_address(address.split("%")[0])
    except ValueError:
        return address
    mapped = getattr(ip, "ipv4_mapped", None)
    return str(mapped or ip)


def _addresses_check(value: list[str]) -> str | None:
    for a in value:
        try:
            ipaddress.ip_address(a)
        except ValueError:
            return f"allowed_senders: {a!r} is not an IP address (e.g. 192.168.1.20)"
    return None


def _joints_check(value: list[str]) -> str | None:
    return f"joints has duplicates: {value}" if len(set(value)) != len(value) else None


def _cross_check(values: dict[str, Any]) -> str | None:
    if values["keypoints"] and not values["joints"]:
        return "keypoints needs joints (without joints, the first packet names the joints and its own keypoints)"
    if values["joints"]:
        try:
            JointLayout.from_names(values["joints"], values["keypoints"])
        except Lwl2Error as err:
            return str(err)
    return None


PARAMETERS: tuple[Param, ...] = (
    Param("port", DEFAULT_PORT, "UDP port to listen on (0 = any free port, logged)", low=0, high=65535,
          read_only=True),
    Param("bind_address", "127.0.0.1", "address to listen on: 127.0.0.1 = this machine only; 0.0.0.0 (or ::) = "
          "every interface; an interface's address = that network", read_only=True),
    Param("allowed_senders", [], "IP addresses that may send frames ([] = any; set it when bind_address opens "
          "the port to a network)", kind="string_array", check=_addresses_check, read_only=True),
    Param("topic", SKELETON, "output topic (geometry_msgs/PoseArray; the info on <topic>_info)", read_only=True),
    Param("joints", [], "joint names in published order ([] = fixed by the first valid packet: keypoints, hips, "
          "then the rest by name)", kind="string_array", check=_joints_check, read_only=True),
    Param("keypoints", [], f"with joints: the joints of {list(KEYPOINTS)} (7 names), optionally then "
          f"{list(HIP_JOINTS)} (9); [] = the joints of those names", kind="string_array", read_only=True),
    Param("frame_id", "world", "header frame_id of packets without one",
          check=lambda v: None if len(v) <= MAX_FRAME_ID_CHARS else "frame_id is too long", read_only=True),
    Param("use_sender_time", True, "header stamp = the packet's capture time (`time`) when given; false = the "
          "receive time always (a sender whose clock is not synchronised)", read_only=True),
    Param("max_packet_bytes", 8192, "datagrams larger than this are refused unread [bytes]", low=64, high=65507,
          read_only=True),
    Param("max_rate_hz", 300.0, "frames a second published at most (a token bucket holding 0.1 s of frames); "
          "more are dropped and counted", low=1.0, high=10000.0, read_only=True),
    Param("fps", 60.0, "the sender's nominal frame rate, written in the skeleton info [Hz] (readers of a recorded "
          "bag measure the stamps)", low=1.0, high=10000.0, read_only=True),
    diagnostics_period_param(),
)
"""The udp_bridge node\'s parameters, the one place their defaults are written."""


def main(args: list[str] | None = None) -> None:
    spin_nodes([UdpBridge], "udp_bridge", args)


if __name__ == "__main__":
    main()
