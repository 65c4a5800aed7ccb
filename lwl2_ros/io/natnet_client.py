"""A NatNet connection through the `natnet` client library (PyPI, MIT): skeleton descriptions and frames as plain
arrays (no rclpy).

What the library leaves to us, done here:
- its receive threads die on a socket error (on loopback a stopped server answers with ICMP "port unreachable",
  which the next `recvfrom` raises as ConnectionRefusedError): `_Client` overrides its one socket-polling method to
  count the error and go on, so `connect` waits out its timeout and a stream that stops is noticed by its silence;
- it keeps no description: `SkeletonDescription` → `BoneTree`;
- frames come as nested tuples: `SkeletonFrame` holds the arrays, the capture time and Motive's own latency (the
  host clock ticks from mid-exposure to transmit over `host_clock_hz`; the library does not read the server's
  clock frequency).
"""

from __future__ import annotations

import importlib
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from lwl2_ros.core.errors import Lwl2Error

from .motive_skeleton import Bone, BoneTree

LIBRARY = "natnet"
LIBRARY_VERSION = "0.3.0"


class NatNetLinkError(Lwl2Error):
    """No NatNet server answered, or the client library is missing."""


@dataclass
class SkeletonFrame:
    """One skeleton of one NatNet frame."""

    number: int  # Motive's frame number
    skeleton_id: int
    bone_ids: tuple[int, ...]  # (B,) as streamed (the skeleton id may be in the upper 16 bits)
    pos: np.ndarray  # (B, 3) [m], Motive's frame
    quat: np.ndarray  # (B, 4) xyzw
    valid: np.ndarray  # (B,) tracking valid
    timestamp_s: float  # capture time, server clock [s]
    latency_s: float  # mid-exposure → transmit on the server [s] (0 when the server does not say)
    receive_ns: int  # local wall clock when the frame came in [ns]


def _library() -> Any:
    try:
        return importlib.import_module(LIBRARY)
    except ImportError:
        raise NatNetLinkError(f"the NatNet client library is missing: pip install {LIBRARY}=={LIBRARY_VERSION}") \
            from None


def _client_class() -> type:
    natnet = _library()
    base = natnet.NatNetClient
    errors = (OSError, struct.error, ValueError, TypeError, UnicodeDecodeError, natnet.NatNetError)

    class _Client(base):  # type: ignore[misc,valid-type]
        """The library's client, whose socket polling survives socket and parse errors (counted)."""

        socket_errors = 0
        last_error = ""

        def _NatNetClient__process_socket(self, in_socket: Any, recv_buffer_size: int = 64 * 1024,
                                          send_keep_alive: bool = False) -> bool:
            try:
                return bool(base._NatNetClient__process_socket(self, in_socket, recv_buffer_size, send_keep_alive))
            except errors as err:
                self.socket_errors += 1
                self.last_error = f"{type(err).__name__}: {err}"
                time.sleep(0.05)  # a refused port fails at once: do not spin
                return False

    return _Client


def skeleton_trees(descriptions: Any) -> list[tuple[int, BoneTree]]:
    """(skeleton id, BoneTree) of every skeleton in a `natnet.DataDescriptions`."""
    out = []
    for sd in descriptions.skeletons:
        bones = [Bone(int(b.id_num), str(b.name), int(b.parent_id), (float(b.pos[0]), float(b.pos[1]),
                                                                        float(b.pos[2])))
                 for b in sd.rigid_body_descriptions]
        out.append((int(sd.id_num), BoneTree(bones, str(sd.name))))
    return out


def skeleton_frames(frame: Any, receive_ns: int, host_clock_hz: float) -> list[SkeletonFrame]:
    """The skeletons of a `natnet.DataFrame`."""
    sfx = frame.suffix
    latency = 0.0
    mid, sent = sfx.stamp_camera_mid_exposure, sfx.stamp_transmit
    if mid and sent and sent >= mid and host_clock_hz > 0:
        latency = (sent - mid) / host_clock_hz
    out = []
    for sk in frame.skeletons or ():
        rbs = sk.rigid_bodies
        out.append(SkeletonFrame(
            number=int(frame.prefix.frame_number), skeleton_id=int(sk.id_num),
            bone_ids=tuple(int(rb.id_num) for rb in rbs),
            pos=np.array([rb.pos for rb in rbs], dtype=float).reshape(-1, 3),
            quat=np.array([rb.rot for rb in rbs], dtype=float).reshape(-1, 4),
            valid=np.array([rb.tracking_valid is not False for rb in rbs], dtype=bool),
            timestamp_s=float(sfx.timestamp), latency_s=latency, receive_ns=receive_ns))
    return out


class NatNetLink:
    """One connection to a NatNet server (Motive): `connect`, then descriptions and frames arrive on the library's
    threads through `on_descriptions(list of (id, BoneTree))` and `on_frame(natnet.DataFrame, receive_ns)`."""

    def __init__(self, server: str, local: str, command_port: int, data_port: int, multicast: str | None,
                 on_descriptions: Callable[[list[tuple[int, BoneTree]]], None],
                 on_frame: Callable[[Any, int], None]):
        self.server, self.local, self.command_port, self.data_port = server, local, command_port, data_port
        self.multicast = multicast
        self._on_descriptions, self._on_frame = on_descriptions, on_frame
        self.client: Any = None
        self.server_info: Any = None
        self._lock = threading.Lock()

    def where(self) -> str:
        how = f"multicast {self.multicast}:{self.data_port}" if self.multicast else "unicast"
        return f"{self.server}:{self.command_port} ({how}, local {self.local})"

    def connect(self, timeout_s: float) -> Any:
        """Ask the server for its info; returns it (`natnet.ServerInfo`). Raises NatNetLinkError naming the server
        and the last socket error when nothing answered within `timeout_s`."""
        cls = _client_class()
        client = cls(server_ip_address=self.server, local_ip_address=self.local,
                     multicast_address=self.multicast or "239.255.42.99", command_port=self.command_port,
                     data_port=self.data_port, use_multicast=bool(self.multicast))
        client.on_data_description_received_event.handlers.append(self._descriptions)
        client.on_data_frame_received_event.handlers.append(self._frame)
        try:
            client.connect(timeout=timeout_s)
        except TimeoutError:
            why = f"; last socket error: {client.last_error}" if client.last_error else ""
            client.shutdown()
            raise NatNetLinkError(f"no NatNet server answered at {self.where()} within {timeout_s:g} s{why}") \
                from None
        except Exception as err:  # noqa: BLE001 - the library's socket errors (NatNetNetworkError, OSError)
            client.shutdown()
            raise NatNetLinkError(f"cannot open the NatNet sockets for {self.where()}: {err}") from None
        with self._lock:
            self.client, self.server_info = client, client.server_info
        client.run_async()
        return self.server_info

    def request_descriptions(self) -> None:
        with self._lock:
            if self.client is not None:
                try:
                    self.client.request_modeldef()
                except OSError:
                    pass  # counted by the silence that follows

    @property
    def socket_errors(self) -> int:
        return int(self.client.socket_errors) if self.client is not None else 0

    @property
    def last_error(self) -> str:
        return str(self.client.last_error) if self.client is not None else ""

    def close(self) -> None:
        with self._lock:
            client, self.client = self.client, None
        if client is not None:
            client.shutdown()

    def _descriptions(self, descriptions: Any) -> None:
        self._on_descriptions(skeleton_trees(descriptions))

    def _frame(self, frame: Any) -> None:
        self._on_frame(frame, time.time_ns())
