"""Serialized messages (CDR, as raw rclpy subscriptions deliver them and `Publisher.publish(bytes)` sends
them) straight to and from numpy, for the 240 Hz streams: rclpy's own conversion builds Python objects
field by field (a PoseArray: a Pose, Point and Quaternion per joint, ~0.4 ms to read on a small CPU; a
JointState ~60 µs to read, ~30 µs to write), the nodes need only the stamp, the names and the arrays.

geometry_msgs/PoseArray:

Layout (XCDR1, the encapsulation Fast DDS uses for ROS 2): a 4-byte encapsulation header (0x00 0x01 little
endian, 0x00 0x00 big endian), then, aligned relative to the end of that header, header.stamp.sec (int32),
header.stamp.nanosec (uint32), header.frame_id (uint32 length with the NUL, the bytes), the pose count
(uint32, 4-aligned) and the poses as 7 float64 each (8-aligned): position x, y, z, orientation x, y, z, w.

sensor_msgs/JointState: the same header, then `name` (uint32 count, then per name a uint32 length with
the NUL and the bytes, each 4-aligned), `position`, `velocity`, `effort` (each a uint32 count, 4-aligned,
then the float64 values, 8-aligned). Writers may pad the end; readers ignore what follows the last field.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from .errors import NodeInputError

_ENDIAN = {b"\x00\x01": "<", b"\x00\x00": ">"}
_LE = b"\x00\x01\x00\x00"  # the encapsulation header of little-endian CDR, as written here


@dataclass(frozen=True)
class PoseArrayFrame:
    """The parts of a PoseArray the retargeter uses."""

    sec: int
    nanosec: int
    frame_id: str
    positions: np.ndarray  # (J, 3) float64 (read-only: a view of the message bytes when they are native-endian)


def _align(offset: int, size: int) -> int:
    return (offset + size - 1) // size * size


def _header(data: bytes, what: str) -> tuple[str, memoryview, int, int, str, int]:
    """(endianness, body, sec, nanosec, frame_id, offset after the frame_id) of a message starting with a
    std_msgs/Header."""
    if len(data) < 4 + 12 or data[:2] not in _ENDIAN:
        raise NodeInputError(f"not a CDR {what} ({len(data)} bytes, encapsulation {data[:4].hex()})")
    e = _ENDIAN[data[:2]]
    body = memoryview(data)[4:]
    sec, nanosec, n_chars = struct.unpack_from(e + "iII", body, 0)
    end = 12 + n_chars
    if n_chars == 0 or end > len(body):
        raise NodeInputError(f"{what} frame_id of {n_chars} bytes does not fit in {len(body)} bytes")
    frame_id = bytes(body[12:end - 1]).decode("utf-8", errors="replace")
    return e, body, sec, nanosec, frame_id, end


def _stamp_format(data: bytes | bytearray) -> str:
    """The struct format of the header stamp of a serialized message that starts with a std_msgs/Header."""
    kind = bytes(data[:2])
    if len(data) < 12 or kind not in _ENDIAN:
        raise NodeInputError(f"not a CDR message with a header ({len(data)} bytes, encapsulation {kind.hex()})")
    return _ENDIAN[kind] + "iI"


def little_endian(data: bytes | bytearray) -> bool:
    """Is this serialized message little-endian CDR (the encapsulation this module writes)?"""
    return bytes(data[:2]) == _LE[:2]


def read_stamp(data: bytes | bytearray) -> tuple[int, int]:
    """(sec, nanosec) of the header of any serialized message that starts with a std_msgs/Header."""
    return struct.unpack_from(_stamp_format(data), data, 4)


def read_stamp_ns(data: bytes | bytearray) -> int:
    """`read_stamp` as nanoseconds."""
    sec, nanosec = read_stamp(data)
    return sec * 1_000_000_000 + nanosec


def write_stamp_ns(buf: bytearray, ns: int) -> None:
    """Set the header stamp of a serialized little-endian message in place (bytes 4..12)."""
    if not little_endian(buf):
        raise NodeInputError("write_stamp_ns needs little-endian CDR")
    struct.pack_into("<iI", buf, 4, ns // 1_000_000_000, ns % 1_000_000_000)


def restamped(data: bytes | bytearray, ns: int) -> bytes:
    """A copy of a serialized message (either endianness) whose header stamp is `ns`."""
    fmt = _stamp_format(data)
    buf = bytearray(data)
    struct.pack_into(fmt, buf, 4, int(ns) // 1_000_000_000, int(ns) % 1_000_000_000)
    return bytes(buf)


def read_pose_array(data: bytes) -> PoseArrayFrame:
    """Parse a serialized PoseArray; NodeInputError when the bytes are not one."""
    e, body, sec, nanosec, frame_id, end = _header(data, "PoseArray")
    at = _align(end, 4)
    if at + 4 > len(body):
        raise NodeInputError("PoseArray ends before its pose count")
    (count,) = struct.unpack_from(e + "I", body, at)
    at = _align(at + 4, 8) if count else at + 4  # the doubles are 8-aligned; no padding without any
    if not 0 <= len(body) - (at + count * 56) <= 7:  # the poses, then at most the final padding
        raise NodeInputError(f"PoseArray of {count} poses needs {at + count * 56} bytes, got {len(body)}")
    poses = np.frombuffer(body, dtype=e + "f8", count=count * 7, offset=at).reshape(count, 7)  # (J, 7)
    return PoseArrayFrame(sec, nanosec, frame_id, np.asarray(poses[:, :3], dtype=float))  # no copy when native


def _header_bytes(sec: int, nanosec: int, frame_id: str) -> bytes:
    """Encapsulation + header (little endian), padded to a multiple of 4 of the body."""
    fid = frame_id.encode("utf-8") + b"\0"
    head = struct.pack("<iII", sec, nanosec, len(fid)) + fid
    return _LE + head + b"\0" * (_align(len(head), 4) - len(head))


def _names_block(names: tuple[str, ...]) -> bytes:
    """The `name` field (count, then each string), padded to a multiple of 4 (it starts 4-aligned)."""
    out = bytearray(struct.pack("<I", len(names)))
    for name in names:
        raw = name.encode("utf-8") + b"\0"
        out += struct.pack("<I", len(raw)) + raw
        out += b"\0" * (_align(len(out), 4) - len(out))
    return bytes(out)


@dataclass(frozen=True)
class JointStateFrame:
    """A sensor_msgs/JointState as arrays."""

    sec: int
    nanosec: int
    frame_id: str
    names: tuple[str, ...]
    position: np.ndarray  # (m,) float64
    velocity: np.ndarray  # (m,) or (0,)
    effort: np.ndarray  # (m,) or (0,)


def _doubles_at(e: str, body: memoryview, at: int, what: str) -> tuple[np.ndarray, int]:
    at = _align(at, 4)
    if at + 4 > len(body):
        raise NodeInputError(f"JointState ends before its {what} count")
    (count,) = struct.unpack_from(e + "I", body, at)
    at += 4
    if count:
        at = _align(at, 8)
        if at + 8 * count > len(body):
            raise NodeInputError(f"JointState {what} of {count} values does not fit in {len(body)} bytes")
        return np.frombuffer(body, dtype=e + "f8", count=count, offset=at).astype(float), at + 8 * count
    return np.empty(0), at


class JointStateCodec:
    """Serialized sensor_msgs/JointState ↔ arrays for one list of joint names (the fast path: a message
    whose `name` field is byte for byte this list skips decoding the strings; any other is decoded)."""

    def __init__(self, names: tuple[str, ...] | list[str]):
        self.names = tuple(names)
        self._block = _names_block(self.names)  # (its start is 4-aligned after the header)

    def encode(self, position: np.ndarray, velocity: np.ndarray | None = None, sec: int = 0, nanosec: int = 0,
               frame_id: str = "") -> bytes:
        """The CDR bytes of a JointState of these names with `position` (n,), `velocity` (n,) or none, no
        effort."""
        head = _header_bytes(sec, nanosec, frame_id)
        parts = [head, self._block]
        at = len(head) - 4 + len(self._block)  # body offset: a multiple of 4
        for values in (position, velocity):
            a = np.empty(0) if values is None else np.ascontiguousarray(values, dtype="<f8").reshape(-1)
            parts.append(struct.pack("<I", a.size))
            at += 4
            if a.size:
                if at % 8:
                    parts.append(b"\0\0\0\0")
                    at += 4
                parts.append(a.tobytes())
                at += 8 * a.size
        parts.append(b"\0\0\0\0")  # effort: none
        return b"".join(parts)

    def decode(self, data: bytes) -> JointStateFrame:
        """Parse a serialized JointState; NodeInputError when the bytes are not one."""
        e, body, sec, nanosec, frame_id, end = _header(data, "JointState")
        at = _align(end, 4)
        block = self._block
        if e == "<" and data[4 + at:4 + at + len(block)] == block:  # bytes == bytes: one memcmp
            names, at = self.names, at + len(block)
        else:
            names, at = _read_names(e, body, at)
        position, at = _doubles_at(e, body, at, "position")
        velocity, at = _doubles_at(e, body, at, "velocity")
        effort, at = _doubles_at(e, body, at, "effort")
        return JointStateFrame(sec, nanosec, frame_id, names, position, velocity, effort)


def _read_names(e: str, body: memoryview, at: int) -> tuple[tuple[str, ...], int]:
    if at + 4 > len(body):
        raise NodeInputError("JointState ends before its name count")
    (count,) = struct.unpack_from(e + "I", body, at)
    at += 4
    if count > len(body) // 5:  # each name takes at least 5 bytes
        raise NodeInputError(f"JointState claims {count} names in {len(body)} bytes")
    names = []
    for _ in range(count):
        at = _align(at, 4)
        if at + 4 > len(body):
            raise NodeInputError("JointState ends inside its names")
        (n_chars,) = struct.unpack_from(e + "I", body, at)
        if n_chars == 0 or at + 4 + n_chars > len(body):
            raise NodeInputError(f"JointState name of {n_chars} bytes does not fit in {len(body)} bytes")
        names.append(bytes(body[at + 4:at + 3 + n_chars]).decode("utf-8", errors="replace"))
        at += 4 + n_chars
    return tuple(names), at
