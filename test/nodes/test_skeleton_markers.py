"""skeleton_markers in rclpy: spheres and bones of skeleton frames on mocap/markers (names from skeleton_info or the
parameters), offset, in the skeleton's frame; at most max_rate_hz; bad frames counted on /diagnostics, never fatal."""

from __future__ import annotations

import json

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import diagnostics_text, last_values
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.nodes.messages import pose_array, to_stamp
from lwl2_ros.nodes.skeleton_markers import BONES, BONES_ID, JOINTS_ID, MARKERS, SkeletonMarkers
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS, PIPELINE_QOS

NAME = "lwl2_ros/skeleton_markers"
JOINTS = ["pelvis", "rsh", "rel", "rwr", "lsh", "lel", "lwr", "r_hip", "l_hip", "head"]
KEYPOINT_NAMES = ["pelvis", "rsh", "rel", "rwr", "lsh", "lel", "lwr"]


def positions(shift: float = 0.0) -> np.ndarray:
    """(10, 3) joint positions of JOINTS, every joint at a distinct place."""
    return np.array([[0.0, 0.0, 1.0], [0.0, -0.2, 1.4], [0.0, -0.45, 1.4], [0.0, -0.7, 1.4], [0.0, 0.2, 1.4],
                     [0.0, 0.45, 1.4], [0.0, 0.7, 1.4], [0.0, -0.08, 0.95], [0.0, 0.08, 0.95],
                     [0.0, 0.0, 1.7]]) + [shift, 0.0, 0.0]


def xyz(marker: Marker) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in marker.points]).reshape(-1, 3)


def publish_info(ros) -> None:
    info = ros.probe.create_publisher(String, "/mocap/skeleton_info", LATCHED_QOS)
    info.publish(String(data=json.dumps({"joints": JOINTS, "keypoints": dict(zip(KEYPOINTS, KEYPOINT_NAMES))})))
    return info


def test_spheres_and_bones_offset_in_the_skeleton_frame(ros):
    node = ros.make(SkeletonMarkers, offset_xyz=[0.5, -1.0, 0.25], max_rate_hz=1000.0)
    info = publish_info(ros)
    assert ros.spin_until(lambda: node.map is not None)
    got = ros.collect(MarkerArray, "/" + MARKERS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub) and ros.spin_until(lambda: node.pub.get_subscription_count() > 0)
    pub.publish(pose_array(positions(), to_stamp(5 * 10**9), "mocap"))
    assert ros.spin_until(lambda: len(got) == 1)
    joints, bones = sorted(got[0].markers, key=lambda m: m.id)
    assert (joints.id, joints.type, bones.id, bones.type) == (JOINTS_ID, Marker.SPHERE_LIST, BONES_ID, Marker.LINE_LIST)
    assert joints.header.frame_id == bones.header.frame_id == "mocap"
    offset = np.array([0.5, -1.0, 0.25])
    np.testing.assert_allclose(xyz(joints), positions() + offset)  # a sphere per joint
    where = {name: positions()[i] + offset for i, name in enumerate(JOINTS)}
    names = dict(zip(KEYPOINTS, KEYPOINT_NAMES))
    expected = [where[names[a]] for bone in BONES for a in bone] + [where["r_hip"], where["l_hip"]]
    np.testing.assert_allclose(xyz(bones), np.array(expected))  # hips → shoulders → elbows → hands, hip line
    assert ("hips", "r_shoulder") in BONES and ("r_elbow", "r_hand") in BONES and ("l_shoulder", "l_elbow") in BONES
    info.destroy()


def test_joint_names_from_parameters_and_frame_override(ros):
    node = ros.make(SkeletonMarkers, skeleton__joints=JOINTS, skeleton__keypoints=KEYPOINT_NAMES,
                    skeleton__hip_joints=["rh", "lh"], frame_id="pelvis_link", max_rate_hz=1000.0)
    got = ros.collect(MarkerArray, "/" + MARKERS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub) and ros.spin_until(lambda: node.pub.get_subscription_count() > 0)
    pub.publish(pose_array(positions(), to_stamp(1), "world"))
    assert ros.spin_until(lambda: len(got) == 1)
    joints, bones = sorted(got[0].markers, key=lambda m: m.id)
    assert joints.header.frame_id == "pelvis_link"
    assert len(bones.points) == 2 * len(BONES)  # no hip line: the skeleton lacks those hip joints
    np.testing.assert_allclose(xyz(joints), positions() + [0.0, -1.0, 0.0])  # the default offset


def test_rate_limit(ros):
    node = ros.make(SkeletonMarkers, skeleton__joints=JOINTS, skeleton__keypoints=KEYPOINT_NAMES, max_rate_hz=5.0)
    got = ros.collect(MarkerArray, "/" + MARKERS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub) and ros.spin_until(lambda: node.pub.get_subscription_count() > 0)
    for i in range(40):  # 40 frames over ~0.8 s at 50 Hz: at most 5 Hz of them are drawn
        pub.publish(pose_array(positions(0.01 * i), to_stamp(i), "world"))
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: node.frames == 40)
    ros.spin_for(0.1)
    assert 2 <= len(got) <= 5 and node.published == len(got) and node.skipped == 40 - len(got)
    first = xyz(sorted(got[0].markers, key=lambda m: m.id)[0])
    np.testing.assert_allclose(first, positions() + [0.0, -1.0, 0.0])  # the first frame goes out at once


@pytest.mark.parametrize("bad", ["nan_keypoint", "short", "garbage"])
def test_bad_frames_are_counted_and_reported(ros, bad):
    node = ros.make(SkeletonMarkers, skeleton__joints=JOINTS, skeleton__keypoints=KEYPOINT_NAMES, max_rate_hz=1000.0,
                    diagnostics_period_s=0.2)
    got = ros.collect(MarkerArray, "/" + MARKERS)
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub) and ros.spin_until(lambda: node.pub.get_subscription_count() > 0)
    msg: PoseArray | bytes = pose_array(positions(), to_stamp(1), "world")
    if bad == "nan_keypoint":
        msg.poses[2].position.y = float("nan")
    elif bad == "short":
        msg.poses = msg.poses[:4]
    else:
        msg = b"\x00\x01\x00\x00" + bytes(range(60))
    ros.publish_refused(pub, msg, node)
    assert node.report.counts["bad_frame"] == 1 and not got
    nan_elsewhere = pose_array(positions(), to_stamp(2), "world")
    nan_elsewhere.poses[9].position.z = float("nan")  # the head: no keypoint, only its sphere is left out
    pub.publish(nan_elsewhere)
    assert ros.spin_until(lambda: len(got) == 1)
    joints = sorted(got[0].markers, key=lambda m: m.id)[0]
    assert len(joints.points) == len(JOINTS) - 1
    assert ros.spin_until(lambda: last_values(diags, NAME).get("published") == "1", timeout=2.0)
    assert last_values(diags, NAME)["refused_bad_frame"] == "1"
    assert "bad_frame" in diagnostics_text(diags)


def test_no_joint_names_draws_spheres_only(ros):
    node = ros.make(SkeletonMarkers, max_rate_hz=1000.0)
    got = ros.collect(MarkerArray, "/" + MARKERS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub) and ros.spin_until(lambda: node.pub.get_subscription_count() > 0)
    pub.publish(pose_array(positions()[:4], to_stamp(1), "world"))
    assert ros.spin_until(lambda: len(got) == 1)
    joints, bones = sorted(got[0].markers, key=lambda m: m.id)
    assert len(joints.points) == 4 and not bones.points


def test_bad_parameters_are_refused(ros):
    from lwl2_ros.nodes.errors import NodeConfigError

    for bad in ({"offset_xyz": [0.0, 1.0]}, {"max_rate_hz": 0.0}):
        with pytest.raises(NodeConfigError):
            ros.make(SkeletonMarkers, **bad)
