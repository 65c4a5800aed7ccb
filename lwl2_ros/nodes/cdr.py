"""Reading a serialized geometry_msgs/PoseArray (CDR, as a raw rclpy subscription delivers it) straight into
numpy: rclpy's own deserialisation builds a Python Pose, Point and Quaternion per joint (~0.2 ms a frame on
a small CPU), the skeleton stream needs only the stamp, the frame id and the positions.

Layout (XCDR1, the encapsulation Fast DDS uses for ROS 2): a 4-byte encapsulation header (0x00 0x01 little
endian, 0x00 0x00 big endian), then, aligned relative to the end of that header, header.stamp.sec (int32),
header.stamp.nanosec (uint32), header.frame_id (uint32 length with the NUL, the bytes), the pose count
(uint32, 4-aligned) and the poses as 7 float64 each (8-aligned): position x, y, z, orientation x, y, z, w.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from .common import NodeInputError

_ENDIAN = {b"\x00\x01": "<", b"\x00\x00": ">"}


@dataclass(frozen=True)
class PoseArrayFrame:
    """The parts of a PoseArray the retargeter uses."""

    sec: int
    nanosec: int
    frame_id: str
    positions: np.ndarray  # (J, 3) float64


def _align(offset: int, size: int) -> int:
    return (offset + size - 1) // size * size


def read_pose_array(data: bytes) -> PoseArrayFrame:
    """Parse a serialized PoseArray; NodeInputError when the bytes are not one."""
    if len(data) < 4 + 12 or data[:2] not in _ENDIAN:
        raise NodeInputError(f"not a CDR PoseArray ({len(data)} bytes, encapsulation {data[:4].hex()})")
    e = _ENDIAN[data[:2]]
    body = memoryview(data)[4:]
    sec, nanosec, n_chars = struct.unpack_from(e + "iII", body, 0)
    end = 12 + n_chars
    if n_chars == 0 or end > len(body):
        raise NodeInputError(f"PoseArray frame_id of {n_chars} bytes does not fit in {len(body)} bytes")
    frame_id = bytes(body[12:end - 1]).decode("utf-8", errors="replace")
    at = _align(end, 4)
    if at + 4 > len(body):
        raise NodeInputError("PoseArray ends before its pose count")
    (count,) = struct.unpack_from(e + "I", body, at)
    at = _align(at + 4, 8) if count else at + 4  # the doubles are 8-aligned; no padding without any
    if not 0 <= len(body) - (at + count * 56) <= 7:  # the poses, then at most the final padding
        raise NodeInputError(f"PoseArray of {count} poses needs {at + count * 56} bytes, got {len(body)}")
    poses = np.frombuffer(body, dtype=e + "f8", count=count * 7, offset=at).reshape(count, 7)  # (J, 7)
    return PoseArrayFrame(sec, nanosec, frame_id, poses[:, :3].astype(float))
