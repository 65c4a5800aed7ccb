"""The PoseArray reader and the JointState codec (CDR) against rclpy's own serialisation."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from lwl2_ros.nodes.cdr import (
    JointStateCodec,
    little_endian,
    read_pose_array,
    read_stamp,
    read_stamp_ns,
    restamped,
    write_stamp_ns,
)
from lwl2_ros.nodes.errors import NodeInputError
from lwl2_ros.nodes.messages import JointMap, pose_array


@pytest.mark.parametrize("frame_id", ["", "w", "world", "mocap_frame_01", "ünïcode"])
@pytest.mark.parametrize("joints", [0, 1, 9])
def test_reads_what_rclpy_serialises(frame_id, joints):
    rng = np.random.default_rng(joints)
    points = rng.normal(size=(joints, 3))
    msg = pose_array(points, Time(sec=12345, nanosec=678_901_234), frame_id)
    frame = read_pose_array(serialize_message(msg))
    assert (frame.sec, frame.nanosec, frame.frame_id) == (12345, 678_901_234, frame_id)
    np.testing.assert_array_equal(frame.positions, points.reshape(-1, 3))


def test_refuses_bytes_that_are_not_a_pose_array():
    good = serialize_message(pose_array(np.zeros((9, 3)), Time(sec=1), "world"))
    for bad in (b"", b"\x00\x01\x00\x00", good[:-8], good + b"\x00" * 16, b"\x07\x07" + good[2:]):
        with pytest.raises(NodeInputError):
            read_pose_array(bad)


NAMES = ("torso_y", "r_arm_sh_p1", "l_arm_el_y", "ü")


@pytest.mark.parametrize("frame_id", ["", "w", "base", "odd_frame"])
@pytest.mark.parametrize("with_velocity", [False, True])
def test_joint_state_codec_round_trips_with_rclpy(frame_id, with_velocity):
    rng = np.random.default_rng(len(frame_id))
    q, v = rng.normal(size=4), (rng.normal(size=4) if with_velocity else None)
    codec = JointStateCodec(NAMES)
    msg = deserialize_message(codec.encode(q, v, 7, 123_456_789, frame_id), JointState)  # ours → rclpy
    assert tuple(msg.name) == NAMES and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 123_456_789)
    assert msg.header.frame_id == frame_id and len(msg.effort) == 0
    np.testing.assert_array_equal(msg.position, q)
    np.testing.assert_array_equal(msg.velocity, [] if v is None else v)
    for reader in (codec, JointStateCodec(("other",))):  # rclpy → ours: the fast path and the decoded names
        frame = reader.decode(serialize_message(msg))
        assert frame.names == NAMES and (frame.sec, frame.nanosec, frame.frame_id) == (7, 123_456_789, frame_id)
        np.testing.assert_array_equal(frame.position, q)
        np.testing.assert_array_equal(frame.velocity, np.empty(0) if v is None else v)
    assert read_stamp(codec.encode(q, v, 7, 5)) == (7, 5)
    buf = bytearray(codec.encode(q, v, 7, 5))
    write_stamp_ns(buf, 12 * 10**9 + 345)  # in place, the rest untouched
    assert read_stamp_ns(bytes(buf)) == 12 * 10**9 + 345 and buf[12:] == codec.encode(q, v, 7, 5)[12:]


def test_joint_state_codec_refuses_bytes_that_are_not_one():
    msg = JointState(name=list(NAMES), position=[0.0] * 4)
    good = serialize_message(msg)
    codec = JointStateCodec(NAMES)
    for bad in (b"", b"\x00\x01\x00\x00" + bytes(range(40)), good[:40], b"\x07\x07" + good[2:]):
        with pytest.raises(NodeInputError):
            codec.decode(bad)
    with pytest.raises(NodeInputError):
        read_stamp(b"\x00\x01")
    with pytest.raises(NodeInputError):
        write_stamp_ns(bytearray(b"\x00\x00" + good[2:]), 1)  # big endian: not patched


def test_joint_map_reads_serialized_states_like_messages():
    """JointMap.read_cdr applies the same checks as read: reordered names, unknown, missing, NaN."""
    jm = JointMap(NAMES)
    q = np.arange(4.0)
    back, v, _ = jm.read_cdr(jm.cdr(q, q + 1))
    np.testing.assert_array_equal(back, q)
    np.testing.assert_array_equal(v, q + 1)
    shuffled = JointState(name=list(reversed(NAMES)), position=list(reversed(q.tolist())))
    np.testing.assert_array_equal(jm.read_cdr(serialize_message(shuffled))[0], q)
    for bad, words in ((JointState(name=list(NAMES[:3]), position=[0.0] * 3), "missing joints"),
                       (JointState(name=[*NAMES[:3], "waist"], position=[0.0] * 4), "unknown joint names"),
                       (JointState(name=list(NAMES), position=[0.0, float("nan"), 0.0, 0.0]), "NaN"),
                       (JointState(name=list(NAMES), position=[0.0] * 3), "wrong array length")):
        with pytest.raises(NodeInputError, match=words):
            jm.read_cdr(serialize_message(bad))


def test_restamped_copies_either_endianness():
    """`restamped` (the player's restamp of recorded bytes) writes the stamp in the message's own byte order,
    leaves the rest and the input alone, and refuses bytes without a header."""
    import struct

    good = serialize_message(JointState(name=list(NAMES), position=[0.5] * 4))
    big = bytearray(good)
    big[:2] = b"\x00\x00"
    for data, fmt in ((good, "<iI"), (bytes(big), ">iI"), (bytearray(good), "<iI")):
        out = restamped(data, 3 * 10**9 + 7)
        assert struct.unpack_from(fmt, out, 4) == (3, 7) and out[12:] == bytes(data[12:]) and out[:4] == data[:4]
        assert read_stamp(data) == struct.unpack_from(fmt, data, 4)  # the input unchanged (bytearray too)
    assert read_stamp_ns(restamped(good, 42)) == 42
    for bad in (b"", b"\x00\x01\x00\x00", b"\x07\x07" + good[2:]):
        with pytest.raises(NodeInputError):
            restamped(bad, 1)
    assert little_endian(good) and not little_endian(big)
