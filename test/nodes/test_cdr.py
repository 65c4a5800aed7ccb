"""The PoseArray CDR reader against rclpy's own serialisation."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message

from lwl2_ros.nodes.cdr import read_pose_array
from lwl2_ros.nodes.common import NodeInputError, pose_array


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
