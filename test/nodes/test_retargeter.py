"""retargeter in rclpy: targets carry the skeleton's stamps, are feasible, NaN/short/out-of-order frames give
no target and a /diagnostics report; joint names from /mocap/skeleton_info; the lwl2 method on a tiny model
reports k, clearance and latency."""

from __future__ import annotations

import json

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import diagnostics_text, last_values
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.core.skeleton import KEYPOINTS
from lwl2_ros.io.bags import skeleton_info
from lwl2_ros.nodes.common import DIAG_QOS, LATCHED_QOS, PIPELINE_QOS, pose_array, to_stamp
from lwl2_ros.nodes.mocap_player import clip_skeleton
from lwl2_ros.nodes.qos_depths import PIPELINE_DEPTH, STREAM_DEPTH
from lwl2_ros.nodes.retargeter import Retargeter

NAME = "lwl2_ros/retargeter"


@pytest.fixture(scope="module")
def walk():
    return clip_skeleton("walk", list(KEYPOINTS), True)


def frame(walk, i: int, sec: int) -> PoseArray:
    return pose_array(walk.positions[i], to_stamp(sec * 10**9 + 5))


def test_ik_targets_carry_stamps_and_bad_frames_are_reported(ros, walk):
    node = ros.make(Retargeter, robot="theo", method="ik", skeleton__joints=list(walk.names),
                    diagnostics_period_s=0.2)
    targets = ros.collect(JointState, "/lwl2/target")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton")
    assert ros.wait_matched(pub)
    for i in range(5):
        pub.publish(frame(walk, i, 10 + i))
        assert ros.spin_until(lambda n=i + 1: len(targets) == n)
    assert [t.header.stamp.sec for t in targets] == [10, 11, 12, 13, 14]
    assert all(t.header.stamp.nanosec == 5 and list(t.name) == list(node.joints.names) for t in targets)
    for t in targets:
        assert node.models.checker.is_feasible(np.array(t.position))

    nan = frame(walk, 5, 20)
    nan.poses[3].position.x = float("nan")  # a keypoint lost by the tracker
    short = frame(walk, 6, 21)
    short.poses = short.poses[:4]
    older = frame(walk, 7, 14)  # not after the last one
    garbage = b"\x00\x01\x00\x00" + bytes(range(60))  # bytes that are no PoseArray, sent as one
    for msg in (nan, short, older, garbage):
        ros.publish_refused(pub, msg, node)
    assert len(targets) == 5
    pub.publish(frame(walk, 8, 22))
    assert ros.spin_until(lambda: len(targets) == 6) and targets[-1].header.stamp.sec == 22
    assert ros.spin_until(lambda: last_values(diags, NAME).get("rejected") == "4")
    values = last_values(diags, NAME)
    assert values["rejected_bad_frame"] == "3" and values["rejected_out_of_order"] == "1"
    text = diagnostics_text(diags)
    assert "NaN/missing joints" in text and "wrong array length" in text and "is not after" in text
    assert "PoseArray frame_id of" in text
    assert ros.spin_until(lambda: "latency_p50_ms" in diagnostics_text(diags))
    assert "clearance_mm" in diagnostics_text(diags) and " k=0" in diagnostics_text(diags)


def test_frames_that_come_while_the_retargeter_stalls_are_not_lost(ros, walk):
    """A burst of more frames than the commands' queue holds, published while the retargeter does not spin (a
    process that stalls for a moment): every one gives its target, in order."""
    ros.make(Retargeter, robot="theo", method="ik", skeleton__joints=list(walk.names))
    targets = ros.collect(JointState, "/lwl2/target", PIPELINE_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub)
    burst = STREAM_DEPTH + 15
    assert burst <= PIPELINE_DEPTH
    for i in range(burst):  # no spinning in between: they wait in the retargeter's queue
        pub.publish(frame(walk, i, 10 + i))
    assert ros.spin_until(lambda: len(targets) == burst, timeout=10.0)
    assert [t.header.stamp.sec for t in targets] == list(range(10, 10 + burst))


def test_joint_names_from_skeleton_info(ros, walk):
    node = ros.make(Retargeter, robot="theo", method="ik")
    targets = ros.collect(JointState, "/lwl2/target")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    info = ros.publisher(String, "/mocap/skeleton_info", LATCHED_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton")
    assert ros.wait_matched(pub) and ros.wait_matched(info)
    pub.publish(frame(walk, 0, 1))  # no joint names yet
    assert ros.spin_until(lambda: "joint_names" in diagnostics_text(diags))
    info.publish(String(data="{not json"))
    assert ros.spin_until(lambda: "skeleton_info" in diagnostics_text(diags))
    assert node.map is None
    info.publish(String(data=json.dumps(skeleton_info(walk))))
    assert ros.spin_until(lambda: node.map is not None)
    pub.publish(frame(walk, 1, 2))
    assert ros.spin_until(lambda: len(targets) == 1) and targets[0].header.stamp.sec == 2


def test_lwl2_method_reports_k(ros, walk, tiny_model):
    node = ros.make(Retargeter, robot="theo", method="lwl2", model_dir=str(tiny_model("theo")),
                    fallback_to_ik=False, skeleton__joints=list(walk.names), diagnostics_period_s=0.2)
    assert node.method.name == "lwl2"
    targets = ros.collect(JointState, "/lwl2/target")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton")
    assert ros.wait_matched(pub)
    for i in range(10):
        pub.publish(frame(walk, i, 30 + i))
    assert ros.spin_until(lambda: len(targets) == 10)
    assert [t.header.stamp.sec for t in targets] == list(range(30, 40))
    for t in targets:
        assert node.models.checker.is_feasible(np.array(t.position))
    assert ros.spin_until(lambda: "k" in last_values(diags, NAME))
    values = last_values(diags, NAME)
    assert values["method"] == "lwl2" and int(values["k"]) in node.method.lookup.possible_k
    assert float(values["min_clearance_mm"]) >= 0 and float(values["latency_p50_ms"]) > 0


def test_lwl2_refinement_moves_targets_onto_the_joints_of_interest(ros, walk, tiny_model):
    """refine_iterations / refine_posture reach the method; the published targets are feasible, each within
    reach of the last, and closer to the frames' joint-of-interest targets than the look-up's own poses."""
    from lwl2_ros.core.features import pose_features
    from lwl2_ros.core.targets import TargetBuilder

    node = ros.make(Retargeter, robot="theo", method="lwl2", model_dir=str(tiny_model("theo")),
                    fallback_to_ik=False, skeleton__joints=list(walk.names), refine_iterations=3,
                    refine_posture=0.01, diagnostics_period_s=0.2)
    method = node.method
    assert (method.refiner.iterations, method.refiner.posture) == (3, 0.01)
    targets = ros.collect(JointState, "/lwl2/target")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton")
    assert ros.wait_matched(pub)
    for i in range(10):  # 30 Hz stamps: each target within reach of the last one (refine_box 0.8 < 1)
        pub.publish(pose_array(walk.positions[i], to_stamp(50 * 10**9 + i * 10**9 // 30)))
    assert ros.spin_until(lambda: len(targets) == 10)
    kin, builder = node.models.kin, TargetBuilder(node.models.kin)
    reach = kin.velocity_limit * (10**9 // 30 + 1) / 1e9  # (n,)
    refined, looked_up = [], []
    for i, t in enumerate(targets):
        q = np.array(t.position)
        assert node.models.checker.is_feasible(q)
        kp, hips = node.map.read(walk.positions[i])
        goal = builder.targets(kp[None], None if hips is None else hips[None])[0]
        own = method.lookup.query(method.art.encode_human(pose_features(kp[None], hips[None]))[0]).q
        if i and not np.allclose(q, own, atol=1e-9):  # a refined target: within reach of the last one
            assert np.all(np.abs(q - np.array(targets[i - 1].position)) <= reach + 1e-9)
        refined.append(np.linalg.norm(kin.joi_positions(q) - goal, axis=1).mean())
        looked_up.append(np.linalg.norm(kin.joi_positions(own) - goal, axis=1).mean())
    assert np.mean(refined) < 0.9 * np.mean(looked_up)
    def shares() -> list[float]:  # refined_share of every status window with targets so far
        return [float(kv.value) for arr in diags for st in arr.status if st.name == NAME
                for kv in st.values if kv.key == "refined_share"]

    assert ros.spin_until(lambda: len(shares()) > 0)
    assert max(shares()) > 0.0 and all(0.0 <= x <= 1.0 for x in shares())  # the status counts refined targets
