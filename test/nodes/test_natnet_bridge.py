"""natnet_bridge in rclpy against the NatNet simulator on loopback (real UDP sockets, the real `natnet` client library):
the published keypoints are the clip's to 1 mm, the capture stamp is carried, the bridge reconnects to a restarted
server, and an unreachable server is an error on /diagnostics while the node keeps running."""

from __future__ import annotations

import json
import socket
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from node_harness import diagnostics_text
from std_msgs.msg import String

pytest.importorskip("natnet")

from lwl2_ros.io.mocap import load_clip  # noqa: E402
from lwl2_ros.nodes.messages import stamp_ns  # noqa: E402
from lwl2_ros.nodes.natnet_bridge import DEFAULT_JOINTS, NatNetBridge  # noqa: E402
from lwl2_ros.nodes.topics import LATCHED_QOS  # noqa: E402
from lwl2_ros.sim.natnet_server import MotiveRig, NatNetServer, ServerConfig, clip_points  # noqa: E402

CLIP = "walk"


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def points(msg: PoseArray) -> np.ndarray:
    return np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses])


@pytest.fixture(scope="module")
def clip():
    skel = load_clip(CLIP)
    return skel, MotiveRig.from_clip(skel)


def server(rig: MotiveRig, port: int, multicast: str | None = None, **kw) -> NatNetServer:
    cfg = ServerConfig(command_port=port, data_port=port + 1 if multicast else port, multicast=multicast, **kw)
    return NatNetServer(rig, cfg)  # started by `with`


def bridge(ros, port: int, multicast: bool = False, **params):
    return ros.make(NatNetBridge, connection_type="multicast" if multicast else "unicast", command_port=port,
                    data_port=port + 1 if multicast else port, connect_timeout_s=0.5, retry_s=0.2,
                    frame_timeout_s=0.3, reconnect_after_s=0.6, diagnostics_period_s=0.2, **params)


@pytest.mark.parametrize("version,multicast", [("4.1", False), ("3.1", True)])
def test_keypoints_match_the_clip_and_the_capture_stamp_is_carried(ros, clip, version, multicast):
    skel, rig = clip
    port = free_udp_port()
    group = "239.255.42.99" if multicast else None
    with server(rig, port, group, version=version, loop=True, latency_s=0.004) as srv:
        node = bridge(ros, port, multicast)
        frames = ros.collect(PoseArray, "/mocap/skeleton")
        info = ros.collect(String, "/mocap/skeleton_info", LATCHED_QOS)
        assert ros.spin_until(lambda: len(frames) >= 20 and info, timeout=8.0), node.state
        captures = dict(srv.captures)
    meta = json.loads(info[0].data)
    assert meta["joints"] == DEFAULT_JOINTS and meta["schema"] == "lwl2_ros.skeleton_info"
    assert meta["meta"]["natnet_bones"] == ["Hip", "RUArm", "RFArm", "RHand", "LUArm", "LFArm", "LHand", "RThigh",
                                            "LThigh"]
    names, expected = clip_points(skel)  # (T, 9, 3), the clip's own keypoints, z up
    assert names == DEFAULT_JOINTS
    by_capture = {ns: t for ns, t in captures.values()}
    sent = np.array(sorted(by_capture))
    behind = []
    for j, f in enumerate(frames):
        stamp = stamp_ns(f.header.stamp)
        k = int(np.argmin(np.abs(sent - stamp)))
        behind.append(stamp - int(sent[k]))
        if j >= 5:  # once the clock estimate settled, the stamp names the frame's capture
            t = by_capture[int(sent[k])]
            i = int(round(t * skel.fps)) % skel.n_frames
            np.testing.assert_allclose(points(f), expected[i], atol=1e-3)
    # the capture instant (4 ms before transmit) on this clock, later by the least loopback delay seen so far: the
    # estimate settles within a few frames
    behind_ms = np.array(behind) / 1e6
    assert -0.01 < behind_ms.min() and behind_ms.max() < 5.0, behind_ms
    assert behind_ms[5:].max() < 2.0 and np.ptp(behind_ms[5:]) < 1.0, behind_ms
    stamps = np.array([stamp_ns(f.header.stamp) for f in frames])
    assert np.all(np.diff(stamps) > 0)


def test_reconnects_after_the_server_restarts(ros, clip):
    _, rig = clip
    port = free_udp_port()
    diags = ros.collect(DiagnosticArray, "/diagnostics")
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    with server(rig, port, loop=True):
        node = bridge(ros, port)
        assert ros.spin_until(lambda: len(frames) >= 5, timeout=6.0), node.state
    n = len(frames)
    assert ros.spin_until(lambda: node.state.startswith(("no frames", "server unreachable")), timeout=5.0)
    assert ros.spin_until(lambda: "reconnecting" in diagnostics_text(diags), timeout=3.0)
    connects = node.connects
    with server(rig, port, loop=True):  # Motive restarted: its clock starts again at 0
        assert ros.spin_until(lambda: len(frames) >= n + 5, timeout=8.0), node.state
        assert ros.spin_until(lambda: node.state.startswith("streaming"), timeout=2.0), node.state
    assert node.connects > connects
    late = [stamp_ns(f.header.stamp) for f in frames[n:]]
    assert abs(late[-1] - time.time_ns()) < 2e9 and np.all(np.diff(late) > 0)


def test_an_unreachable_server_is_an_error_and_the_node_keeps_trying(ros):
    port = free_udp_port()
    diags = ros.collect(DiagnosticArray, "/diagnostics")
    node = bridge(ros, port)
    assert ros.spin_until(lambda: "server unreachable" in diagnostics_text(diags), timeout=5.0)
    text = diagnostics_text(diags)
    assert f"127.0.0.1:{port}" in text and "retrying" in text
    ros.spin_for(1.0)
    assert node._thread.is_alive() and node.report.counts["connection"] >= 2


def test_a_server_without_the_wanted_skeleton_is_an_error(ros, clip):
    _, rig = clip
    port = free_udp_port()
    diags = ros.collect(DiagnosticArray, "/diagnostics")
    with server(rig, port, loop=True):
        node = bridge(ros, port, skeleton_name="Actor2")
        assert ros.spin_until(lambda: "no skeleton 'Actor2'" in diagnostics_text(diags), timeout=5.0), node.state
        assert "Skeleton1" in diagnostics_text(diags) and node.published == 0
