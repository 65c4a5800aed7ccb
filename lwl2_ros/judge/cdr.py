"""The judge's own reader of serialized sensor_msgs/JointState (CDR as the recorder stored it).

XCDR1: a 4-byte encapsulation header (0x00 0x01 little endian, 0x00 0x00 big endian), then, aligned from
the end of that header: stamp sec (int32), nanosec (uint32), frame_id (uint32 length with the NUL, bytes),
`name` (uint32 count, then per name a uint32 length with the NUL and the bytes, each length 4-aligned),
`position`, `velocity`, `effort` (each a 4-aligned uint32 count, then 8-aligned float64 values).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from .errors import JudgeError


@dataclass(frozen=True)
class JointStateMsg:
    stamp_ns: int
    frame_id: str
    names: tuple[str, ...]
    position: np.ndarray  # (m,)
    velocity: np.ndarray  # (m,) or (0,)


def _align(at: int, size: int) -> int:
    return (at + size - 1) // size * size


def _string(e: str, body: bytes, at: int) -> tuple[str, int]:
    at = _align(at, 4)
    if at + 4 > len(body):
        raise JudgeError("JointState ends inside a string length")
    (n,) = struct.unpack_from(e + "I", body, at)
    if n == 0 or at + 4 + n > len(body):
        raise JudgeError(f"JointState string of {n} bytes does not fit")
    return body[at + 4:at + 4 + n - 1].decode("utf-8", errors="replace"), at + 4 + n


def _doubles(e: str, body: bytes, at: int, what: str) -> tuple[np.ndarray, int]:
    at = _align(at, 4)
    if at + 4 > len(body):
        raise JudgeError(f"JointState ends before its {what} count")
    (n,) = struct.unpack_from(e + "I", body, at)
    at += 4
    if not n:
        return np.empty(0), at
    at = _align(at, 8)
    if at + 8 * n > len(body):
        raise JudgeError(f"JointState {what} of {n} values does not fit in {len(body)} bytes")
    return np.frombuffer(body, dtype=e + "f8", count=n, offset=at).astype(float), at + 8 * n


def read_joint_state(data: bytes) -> JointStateMsg:
    """Parse one serialized JointState; JudgeError when the bytes are not one."""
    if len(data) < 16 or data[:2] not in (b"\x00\x01", b"\x00\x00"):
        raise JudgeError(f"not CDR ({len(data)} bytes, encapsulation {data[:4].hex()})")
    e = "<" if data[:2] == b"\x00\x01" else ">"
    body = bytes(data[4:])
    sec, nanosec = struct.unpack_from(e + "iI", body, 0)
    frame_id, at = _string(e, body, 8)
    at = _align(at, 4)
    if at + 4 > len(body):
        raise JudgeError("JointState ends before its names")
    (count,) = struct.unpack_from(e + "I", body, at)
    if count > len(body) // 5:
        raise JudgeError(f"JointState claims {count} names in {len(body)} bytes")
    at += 4
    names = []
    for _ in range(count):
        name, at = _string(e, body, at)
        names.append(name)
    position, at = _doubles(e, body, at, "position")
    velocity, at = _doubles(e, body, at, "velocity")
    return JointStateMsg(sec * 1_000_000_000 + nanosec, frame_id, tuple(names), position, velocity)


def read_stamp_ns(data: bytes) -> int:
    """The header stamp [ns] of any serialized message that starts with a std_msgs/Header."""
    if len(data) < 12 or data[:2] not in (b"\x00\x01", b"\x00\x00"):
        raise JudgeError(f"not CDR ({len(data)} bytes)")
    e = "<" if data[:2] == b"\x00\x01" else ">"
    sec, nanosec = struct.unpack_from(e + "iI", data, 4)
    return sec * 1_000_000_000 + nanosec
