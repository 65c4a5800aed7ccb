"""retargeter in rclpy: targets carry the skeleton's stamps, are feasible, NaN/short/implausible frames give no
target and a /diagnostics report; stamps cannot steer (a future or spoofed stamp suppresses no genuine frame, odd
stamps are counted); joint names from /mocap/skeleton_info; the lwl2 method on a tiny model reports k, clearance and
latency; a damaged model stops the node even with fallback_to_ik; the verdict path is on /diagnostics."""

from __future__ import annotations

import json

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import diagnostics_text, last_values
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.core import native
from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.io.bags import skeleton_info
from lwl2_ros.nodes.messages import pose_array, to_stamp
from lwl2_ros.nodes.mocap_player import clip_skeleton
from lwl2_ros.nodes.qos_depths import PIPELINE_DEPTH, STREAM_DEPTH
from lwl2_ros.nodes.retargeter import Retargeter
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS, PIPELINE_QOS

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
    garbage = b"\x00\x01\x00\x00" + bytes(range(60))  # bytes that are no PoseArray, sent as one
    for msg in (nan, short, garbage):
        ros.publish_refused(pub, msg, node)
    assert len(targets) == 5
    pub.publish(frame(walk, 7, 14))  # not after the last one: used all the same, in arrival order, and counted
    assert ros.spin_until(lambda: len(targets) == 6) and targets[-1].header.stamp.sec == 14
    pub.publish(frame(walk, 8, 22))
    assert ros.spin_until(lambda: len(targets) == 7) and targets[-1].header.stamp.sec == 22
    # two odd stamps: 14 s is not after the last target's, 22 s jumps 8 s (> stamp_reset_s) ahead of it
    assert ros.spin_until(lambda: (last_values(diags, NAME).get("rejected"),
                                   last_values(diags, NAME).get("odd_stamps")) == ("3", "2"))
    values = last_values(diags, NAME)
    assert values["rejected_bad_frame"] == "3"
    assert values["verdict_path"] == native.verdict_path()
    text = diagnostics_text(diags)
    assert "NaN/missing joints" in text and "wrong array length" in text and "used in arrival order" in text
    assert "PoseArray frame_id of" in text and "kind=stamp" in text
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
    from lwl2_ros.core.retarget.features import pose_features
    from lwl2_ros.core.robot.targets import TargetBuilder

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


def _stream(ros, node, walk, pub, targets, frames: int, spoof_every: int | None) -> tuple[list[int], int]:
    """Genuine frames at 30 Hz, stamped from the node's clock when published; before every `spoof_every`-th genuine
    frame (from the 13th) one more frame stamped 0.9 s ahead of the stream. (the stamps in publish order [ns], the
    number of spoofed frames)."""
    clock = node.get_clock()
    start = clock.now().nanoseconds
    sent, spoofs = [], 0
    for i in range(frames):
        ns = start + i * 10**9 // 30
        ros.spin_until(lambda due=ns: clock.now().nanoseconds >= due)
        if spoof_every is not None and i >= 13 and (i - 13) % spoof_every == 0:
            spoofs += 1
            sent.append(ns + 900_000_000)
            pub.publish(pose_array(walk.positions[(i + 7) % walk.n_frames], to_stamp(sent[-1])))
            assert ros.spin_until(lambda: len(targets) == len(sent))
        sent.append(ns)
        pub.publish(pose_array(walk.positions[i % walk.n_frames], to_stamp(ns)))
        assert ros.spin_until(lambda: len(targets) == len(sent))
    return sent, spoofs


@pytest.mark.parametrize("spoof_every", [None, 10**6, 27], ids=["no_spoof", "one_spoof", "spoof_every_0.9s"])
def test_a_future_or_spoofed_stamp_suppresses_no_genuine_frame(ros, walk, spoof_every):
    """One frame stamped 0.9 s ahead, or one such frame every 0.9 s (27 frames at 30 Hz): every genuine frame still
    gives its target, in arrival order with its own stamp; each odd stamp is counted."""
    node = ros.make(Retargeter, robot="theo", method="ik", skeleton__joints=list(walk.names),
                    diagnostics_period_s=0.2)
    targets = ros.collect(JointState, "/lwl2/target", PIPELINE_QOS)
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.wait_matched(pub)
    sent, spoofs = _stream(ros, node, walk, pub, targets, 90, spoof_every)
    assert spoofs == {None: 0, 10**6: 1, 27: 3}[spoof_every] and len(sent) == 90 + spoofs
    stamps = [t.header.stamp.sec * 10**9 + t.header.stamp.nanosec for t in targets]
    assert stamps == sent  # every frame, the 90 genuine ones included, gave its target, in arrival order
    assert sum(node.report.counts.values()) == 0  # nothing refused
    # each spoof: its own stamp is 0.9 s ahead of the clock, and the genuine frame after it is not after it
    assert node.report.noted["stamp"] == 2 * spoofs
    assert ros.spin_until(lambda: last_values(diags, NAME).get("odd_stamps") == str(2 * spoofs))


def test_implausible_skeletons_and_frames_are_refused_with_reasons(ros, walk):
    node = ros.make(Retargeter, robot="theo", method="ik", skeleton__joints=list(walk.names),
                    diagnostics_period_s=0.2)
    targets = ros.collect(JointState, "/lwl2/target")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    pub = ros.publisher(PoseArray, "/mocap/skeleton")
    assert ros.wait_matched(pub)
    pts = walk.positions[3]  # (J, 3), keypoints then hips
    hips = pts[0]
    rng = np.random.default_rng(3)
    bad = {"offset 1e6 m": pose_array(pts + [1e6, 0.0, 0.0], to_stamp(10**9)),
           "x1e6": pose_array(pts * 1e6, to_stamp(2 * 10**9)),
           "x0.01 about the hips": pose_array((pts - hips) * 0.01 + hips, to_stamp(3 * 10**9)),
           "random points": pose_array(rng.uniform(-1, 1, pts.shape), to_stamp(4 * 10**9)),
           "camera frame": pose_array(pts, to_stamp(5 * 10**9), "camera_optical_frame")}
    for msg in bad.values():
        ros.publish_refused(pub, msg, node)
    assert targets == [] and node.report.counts["implausible"] == len(bad)
    text = diagnostics_text(diags)
    assert "kind=implausible" in text and "from the frame origin" in text and "body scale" in text
    assert "frame_id 'camera_optical_frame' is not one of the allowed skeleton frames" in text
    pub.publish(pose_array(pts, to_stamp(6 * 10**9)))  # a genuine frame after them: retargeted as usual
    assert ros.spin_until(lambda: len(targets) == 1)
    from rclpy.parameter import Parameter

    for name, value in (("plausibility.max_distance_m", 1e7), ("allowed_frame_ids", ["camera_optical_frame"]),
                        ("plausibility.upper_arm_m", [0.0, 10.0]), ("future_stamp_s", 100.0)):
        assert not node.set_parameters([Parameter(name, value=value)])[0].successful  # read-only


def test_a_damaged_model_stops_the_node_even_with_fallback_to_ik(ros, walk, tiny_model, tmp_path):
    """fallback_to_ik covers only a model folder that does not exist; a checksum mismatch or a corrupt file stops
    the node with the error; the default is no fallback at all."""
    import shutil

    from lwl2_ros.nodes.errors import NodeConfigError

    bad = tmp_path / "model"
    shutil.copytree(tiny_model("theo"), bad)
    with open(bad / "encoder_human.onnx", "ab") as fh:
        fh.write(b"\0")
    with pytest.raises(NodeConfigError, match="encoder_human.onnx: sha256 .* does not match"):
        Retargeter(context=ros.context, parameter_overrides=_params(model_dir=str(bad), fallback_to_ik=True))
    with pytest.raises(NodeConfigError, match="no lwl2 model: model folder not found"):
        Retargeter(context=ros.context, parameter_overrides=_params(model_dir=str(tmp_path / "none")))
    node = ros.make(Retargeter, robot="theo", model_dir=str(tmp_path / "none"), fallback_to_ik=True)
    assert node.method.name == "ik" and node.report.counts["model"] == 1


def _params(**values):
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in {"robot": "theo", "method": "lwl2", **values}.items()]
