"""udp_bridge in rclpy, fed by real UDP sockets on loopback: frames are published in the fixed joint order with
their values, stamps and frame_id, with a latched skeleton info; every bad-packet kind is counted and reported and
the stream goes on; the rate limit drops and counts; oversize datagrams and unknown senders are refused; the
retargeter takes the output unchanged; the node stops in bounded time, in-process and on SIGINT."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import diagnostics_text, last_values
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.io.udp_skeleton import PACKET_KINDS, STANDARD_JOINTS, encode_packet, standard_frames
from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.messages import stamp_ns
from lwl2_ros.nodes.mocap_player import clip_skeleton
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS
from lwl2_ros.nodes.udp_bridge import UdpBridge

ROOT = Path(__file__).resolve().parents[2]
NAME = "lwl2_ros/udp_bridge"
T0 = 1734512345.0


@pytest.fixture(scope="module")
def walk() -> tuple[tuple[str, ...], np.ndarray]:
    """The walk clip under the standard names: names (9,), positions (T, 9, 3)."""
    from lwl2_ros.io.mocap import load_clip

    return standard_frames(load_clip("walk"))


@pytest.fixture
def sender():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        yield sock


def points(msg: PoseArray) -> np.ndarray:
    return np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses])  # (J, 3)


def send(sock: socket.socket, node: UdpBridge, data: bytes) -> None:
    sock.sendto(data, ("127.0.0.1", node.port))


def good(walk, i: int, order: list[int] | None = None, **fields) -> bytes:
    names, frames = walk
    order = order if order is not None else list(range(len(names)))
    obj = {"v": 1, "frame": i, "time": T0 + i / 30, "joints": {names[j]: frames[i, j].tolist() for j in order}}
    obj.update(fields)
    return json.dumps(obj).encode()


def test_frames_are_published_in_the_fixed_order_with_values_and_stamps(ros, sender, walk):
    node = ros.make(UdpBridge, port=0, diagnostics_period_s=0.2)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    info = ros.collect(String, "/mocap/skeleton_info", LATCHED_QOS)
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    rng = np.random.default_rng(3)
    orders = [rng.permutation(9).tolist() for _ in range(10)]  # the sender's key order changes every frame
    for i, order in enumerate(orders):
        send(sender, node, good(walk, i, order, frame_id="mocap" if i == 3 else None))
        ros.spin_for(0.002)
    assert ros.spin_until(lambda: len(frames) == 10 and info)
    meta = json.loads(info[0].data)
    assert meta["schema"] == "lwl2_ros.skeleton_info" and meta["joints"] == list(STANDARD_JOINTS)
    assert meta["keypoints"] == {k: k for k in KEYPOINTS} and meta["meta"]["hip_keypoints"] == {"r_hip": "r_hip",
                                                                                               "l_hip": "l_hip"}
    for i, msg in enumerate(frames):
        np.testing.assert_array_equal(points(msg), walk[1][i])
        assert abs(stamp_ns(msg.header.stamp) - (T0 + i / 30) * 1e9) < 1000  # (a double's µs, at epoch 1.7e9 s)
        assert msg.header.frame_id == ("mocap" if i == 3 else "world")
    assert ros.spin_until(lambda: last_values(diags, NAME).get("published") == "10", timeout=2.0)
    values = last_values(diags, NAME)
    assert values["refused"] == "0" and values["frames_lost"] == "0" and "receiving from 127.0.0.1" in \
        diagnostics_text(diags)


def test_the_receive_time_stamps_packets_without_time(ros, sender, walk):
    node = ros.make(UdpBridge, port=0, use_sender_time=False)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    before = time.time_ns()
    send(sender, node, good(walk, 0))  # its time (T0) is not used
    data = json.loads(good(walk, 1))
    del data["time"]
    send(sender, node, json.dumps(data).encode())
    assert ros.spin_until(lambda: len(frames) == 2)
    assert all(before <= stamp_ns(f.header.stamp) <= time.time_ns() for f in frames)


BAD = {
    "not_json": b"{nope",
    "version": json.dumps({"v": 2, "joints": {"hips": [0, 0, 0]}}).encode(),
    "wrong_type": json.dumps({"v": 1, "joints": {"hips": "up"}}).encode(),
    "nan": b'{"v": 1, "joints": {"hips": [NaN, 0, 0]}}',
}


def test_every_bad_packet_kind_is_counted_and_the_stream_goes_on(ros, sender, walk):
    node = ros.make(UdpBridge, port=0, diagnostics_period_s=0.2)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    names, pts = walk
    joints = {n: p.tolist() for n, p in zip(names, pts[0])}
    seven = {k: joints[k] for k in KEYPOINTS}
    before_layout = {"missing_joint": json.dumps({"v": 1, "joints": {k: joints[k] for k in KEYPOINTS[1:]}}).encode(),
                     "unknown_joint": json.dumps({"v": 1, "joints": {**joints, "head": [0, 0, 1.7]}}).encode()}
    after_layout = {"changed_joints": json.dumps({"v": 1, "joints": seven}).encode(), **BAD}
    for data in before_layout.values():  # refused: they fix no layout
        send(sender, node, data)
    i = 0
    for kind, data in after_layout.items():
        send(sender, node, good(walk, i))
        send(sender, node, data)
        send(sender, node, good(walk, i + 1))
        i += 2
        assert ros.spin_until(lambda k=kind: node.report.counts[k] == 1, timeout=2.0), (kind, dict(node.report.counts))
        ros.spin_for(0.21)  # past the report throttle
    assert ros.spin_until(lambda: len(frames) == i)
    np.testing.assert_array_equal(np.array([points(f) for f in frames]), pts[:i])
    assert dict(node.report.counts) == {k: 1 for k in PACKET_KINDS}
    assert node.layout is not None and node.layout.names == STANDARD_JOINTS
    text = diagnostics_text(diags)
    for kind in PACKET_KINDS:
        assert f"{kind}: " in text, kind
    assert ros.spin_until(lambda: last_values(diags, NAME).get("refused") == str(len(PACKET_KINDS)), timeout=2.0)
    values = last_values(diags, NAME)
    assert values["published"] == str(i) and values["refused_changed_joints"] == "1"


def test_the_rate_limit_drops_and_counts(ros, sender, walk):
    node = ros.make(UdpBridge, port=0, max_rate_hz=2.0)  # the bucket holds 1 frame, one more every 0.5 s
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    for i in range(30):  # a burst of 30 in a few ms
        send(sender, node, good(walk, i))
    assert ros.spin_until(lambda: node.datagrams == 30)
    assert ros.spin_until(lambda: len(frames) == node.published)
    assert 1 <= node.published <= 2 and node.report.counts["rate_limit"] == 30 - node.published
    np.testing.assert_array_equal(points(frames[0]), walk[1][0])
    ros.spin_for(0.55)  # a token later
    send(sender, node, good(walk, 30))
    assert ros.spin_until(lambda: len(frames) == node.published and node.datagrams == 31)
    assert node.report.counts["rate_limit"] == 31 - node.published
    np.testing.assert_array_equal(points(frames[-1]), walk[1][30])


def test_oversize_datagrams_are_refused_unread(ros, sender, walk):
    node = ros.make(UdpBridge, port=0, max_packet_bytes=400)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    big = good(walk, 0, padding="x" * 1000)
    send(sender, node, big)
    small = encode_packet(walk[0][:7], np.round(walk[1][1, :7], 3), frame=1)
    assert len(small) <= 400
    send(sender, node, small)
    assert ros.spin_until(lambda: len(frames) == 1)
    assert node.report.counts["oversize"] == 1 and node.layout.names == KEYPOINTS  # the small one fixed it


def test_own_joint_names_with_a_keypoints_map_reach_the_retargeter_unchanged(ros, sender, walk):
    from lwl2_ros.nodes.retargeter import Retargeter

    skel = clip_skeleton("walk", list(KEYPOINTS), True)
    own = ["Pelvis", "RArm", "RFore", "RHand", "LArm", "LFore", "LHand", "RThigh", "LThigh"]
    kp = dict(zip(STANDARD_JOINTS, own))
    retargeter = ros.make(Retargeter, robot="theo", method="ik")  # names from /mocap/skeleton_info
    bridge = ros.make(UdpBridge, port=0)
    targets = ros.collect(JointState, "/lwl2/target")
    assert ros.spin_until(lambda: bridge.pub.get_subscription_count() >= 1, timeout=5.0)
    for i in range(5):
        joints = {own[j]: skel.positions[i, j].tolist() for j in range(9)[::-1]}
        send(sender, bridge, json.dumps({"v": 1, "frame": i, "time": T0 + i / 30, "joints": joints,
                                         "keypoints": kp}).encode())
        ros.spin_for(0.05)
    assert ros.spin_until(lambda: len(targets) >= 4, timeout=10.0), dict(retargeter.report.counts)
    assert retargeter.map is not None and retargeter.map.joints == tuple(own)
    assert retargeter.map.hip_index == [7, 8]
    stamps = np.array([stamp_ns(t.header.stamp) for t in targets])  # the first frame may beat the info there
    np.testing.assert_allclose(stamps, [(T0 + i / 30) * 1e9 for i in range(5 - len(targets), 5)], rtol=0, atol=1e3)
    assert all(np.isfinite(t.position).all() and len(t.position) == 13 for t in targets)
    assert not bridge.report.counts


def test_parameter_joints_fix_the_order_at_start_and_senders_can_be_limited(ros, sender, walk):
    order = list(STANDARD_JOINTS[::-1])
    node = ros.make(UdpBridge, port=0, joints=order, allowed_senders=["127.0.0.1"])
    info = ros.collect(String, "/mocap/skeleton_info", LATCHED_QOS)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    assert ros.spin_until(lambda: bool(info))  # latched before any packet
    assert json.loads(info[0].data)["joints"] == order
    assert ros.spin_until(lambda: node.pub.get_subscription_count() >= 1)
    send(sender, node, good(walk, 0))
    assert ros.spin_until(lambda: len(frames) == 1)
    np.testing.assert_array_equal(points(frames[0]), walk[1][0][::-1])
    closed = ros.make(UdpBridge, port=0, allowed_senders=["10.1.2.3"], topic="/other/skeleton")
    send(sender, closed, good(walk, 1))
    assert ros.spin_until(lambda: closed.report.counts["sender"] == 1)


def test_bad_configurations_are_refused(ros):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        with pytest.raises(NodeConfigError, match="cannot listen"):
            UdpBridge(context=ros.context, parameter_overrides=_params(port=taken.getsockname()[1]))
    for params, text in (({"keypoints": list(KEYPOINTS)}, "keypoints needs joints"),
                         ({"joints": ["a", "b"]}, "no joint for keypoints"),
                         ({"allowed_senders": ["robot.local"]}, "not an IP address"),
                         ({"max_packet_bytes": 70000}, "max_packet_bytes")):
        with pytest.raises(NodeConfigError, match=text):
            UdpBridge(context=ros.context, parameter_overrides=_params(port=0, **params))


def _params(**values):
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in values.items()]


def test_shutdown_is_bounded_and_frees_the_port(ros):
    node = UdpBridge(context=ros.context, parameter_overrides=_params(port=0))
    port = node.port
    assert node._thread.is_alive()
    t0 = time.monotonic()
    node.destroy_node()
    assert time.monotonic() - t0 < 0.5 and not node._thread.is_alive()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:
        again.bind(("127.0.0.1", port))


def test_the_process_streams_and_ends_cleanly_on_sigint(tmp_path, sender, walk):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # a free port for the child
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    log = tmp_path / "out.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "lwl2_ros.nodes.udp_bridge", "--ros-args", "-p",
                                 f"port:={port}"], cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT, env=dict(os.environ))
    try:
        deadline = time.monotonic() + 30.0
        while "listening on" not in log.read_text(errors="replace"):
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)
        for i in range(3):
            sender.sendto(good(walk, i), ("127.0.0.1", port))
        deadline = time.monotonic() + 10.0
        while "joint order" not in log.read_text(errors="replace"):
            assert time.monotonic() < deadline, log.read_text()
            time.sleep(0.05)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10.0) == 0, log.read_text()
        assert time.monotonic() - t0 < 5.0 and "Traceback" not in log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5.0)
