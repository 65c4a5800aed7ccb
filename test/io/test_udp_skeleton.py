"""The JSON-over-UDP skeleton format: packets round-trip exactly, every malformed packet is refused with its kind,
the joint order is fixed by the parameters or the first packet, and the example sender streams a clip as such packets
on a real loopback socket."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.io.mocap import load_clip
from lwl2_ros.io.udp_skeleton import (
    FORMAT_VERSION,
    MAX_JOINTS,
    PACKET_KINDS,
    STANDARD_JOINTS,
    JointLayout,
    PacketError,
    decode_packet,
    encode_packet,
    standard_frames,
)

ROOT = Path(__file__).resolve().parents[2]
RNG = np.random.default_rng(7)
POINTS = RNG.normal(size=(9, 3))  # (J, 3), STANDARD_JOINTS order


def packet(**fields) -> bytes:
    obj = {"v": 1, "frame": 5, "time": 1734512345.25, "frame_id": "world",
           "joints": {n: p for n, p in zip(STANDARD_JOINTS, POINTS.tolist())}}
    obj.update(fields)
    return json.dumps(obj).encode()


def kind(data: bytes, layout: JointLayout | None = None) -> str:
    with pytest.raises(PacketError) as err:
        p = decode_packet(data)
        (layout or JointLayout.from_packet(p)).arrange(p)
    assert err.value.kind in PACKET_KINDS
    return err.value.kind


def test_a_packet_round_trips_exactly():
    data = encode_packet(STANDARD_JOINTS, POINTS, frame=12, time_s=1734512345.123456, frame_id="mocap")
    p = decode_packet(data)
    assert p.names == STANDARD_JOINTS and p.frame == 12 and p.frame_id == "mocap" and p.keypoints is None
    np.testing.assert_array_equal(p.positions, POINTS)  # repr of a float is exact
    assert abs(p.time_ns - 1734512345_123456000) <= 1  # (the nearest double to the decimal)
    assert decode_packet(packet(time=1734512345)).time_ns == 1734512345 * 10**9
    bare = decode_packet(json.dumps({"v": 1, "joints": {"hips": [1, 2, 3]}, "extra": "ignored"}).encode())
    assert bare.frame is None and bare.time_ns is None and bare.frame_id is None
    assert json.loads(data)["v"] == FORMAT_VERSION


def test_the_first_packet_fixes_the_standard_order_whatever_the_key_order():
    shuffled = list(zip(STANDARD_JOINTS, POINTS.tolist()))[::-1]
    p = decode_packet(packet(joints=dict(shuffled)))
    layout = JointLayout.from_packet(p)
    assert layout.names == STANDARD_JOINTS and layout.fixed_by == "first packet"
    assert layout.hips == {"r_hip": "r_hip", "l_hip": "l_hip"}
    np.testing.assert_array_equal(layout.arrange(p), POINTS)
    info = layout.info("/mocap/skeleton", "world", 60.0, "udp://127.0.0.1:9870")
    assert info["schema"] == "lwl2_ros.skeleton_info" and info["joints"] == list(STANDARD_JOINTS)
    assert info["keypoints"] == {k: k for k in KEYPOINTS} and info["meta"]["hip_keypoints"]["l_hip"] == "l_hip"
    seven = JointLayout.from_packet(decode_packet(packet(joints=dict(zip(KEYPOINTS, POINTS.tolist())))))
    assert seven.names == KEYPOINTS and seven.hips == {}


def test_own_names_with_a_keypoints_map():
    own = ["Pelvis", "RArm", "RFore", "RHand", "LArm", "LFore", "LHand", "RThigh", "LThigh", "Head"]
    kp = dict(zip(STANDARD_JOINTS, own))
    pts = RNG.normal(size=(10, 3))
    joints = dict(zip(own, pts.tolist()))
    with pytest.raises(PacketError) as err:
        JointLayout.from_packet(decode_packet(packet(joints=joints)))  # no map: unknown names
    assert err.value.kind == "unknown_joint" and "Pelvis" in str(err.value)
    layout = JointLayout.from_packet(decode_packet(packet(joints=joints, keypoints=kp)))
    assert layout.names == tuple(own)  # keypoints, hips, then the rest by name
    assert layout.keypoints == dict(zip(KEYPOINTS, own)) and layout.hips == {"r_hip": "RThigh", "l_hip": "LThigh"}
    later = decode_packet(packet(joints=dict(reversed(list(joints.items())))))  # the map need not come again
    np.testing.assert_array_equal(layout.arrange(later), pts)
    assert kind(packet(joints=joints, keypoints={**kp, "hips": "Head"}), layout) == "changed_joints"


@pytest.mark.parametrize("data, expected", [
    (b"\xff\xfe not utf-8", "not_json"),
    (b"{not json", "not_json"),
    (b"[1, 2, 3]", "not_json"),
    (b"[" * 100_000, "not_json"),
    (json.dumps({"joints": {}}).encode(), "version"),
    (packet(v=2), "version"),
    (packet(v="1"), "version"),
    (packet(v=True), "version"),
    (packet(joints=[[0, 0, 0]]), "wrong_type"),
    (packet(joints={}), "wrong_type"),
    (packet(joints={f"j{i}": [0, 0, 0] for i in range(MAX_JOINTS + 1)}), "wrong_type"),
    (packet(joints={"hips": [0, 0]}), "wrong_type"),
    (packet(joints={"hips": ["0", 0, 0]}), "wrong_type"),
    (packet(joints={"hips": [True, 0, 0]}), "wrong_type"),
    (packet(joints={"x" * 65: [0, 0, 0]}), "wrong_type"),
    (packet(frame=-1), "wrong_type"),
    (packet(frame=1.5), "wrong_type"),
    (packet(time="now"), "wrong_type"),
    (packet(time=-3.0), "wrong_type"),
    (packet(time=1e12), "wrong_type"),
    (packet(frame_id=7), "wrong_type"),
    (packet(keypoints=["hips"]), "wrong_type"),
    (packet(keypoints={"hips": 3}), "wrong_type"),
    (packet(joints={"hips": [float("nan"), 0, 0]}), "nan"),
    (packet(joints={"hips": [0, float("inf"), 0]}), "nan"),
    (b'{"v": 1, "joints": {"hips": [1e999, 0, 0]}}', "nan"),
    (packet(joints={"hips": None}), "nan"),
    (packet(joints={"hips": [0, None, 0]}), "nan"),
    (packet(joints=dict(zip(KEYPOINTS[:-1], POINTS.tolist()))), "missing_joint"),
    (packet(joints={**dict(zip(KEYPOINTS, POINTS.tolist())), "head": [0, 0, 0]}), "unknown_joint"),
    (packet(keypoints={"nose": "hips"}), "unknown_joint"),
    (packet(keypoints={"hips": "pelvis"}), "missing_joint"),
], ids=lambda v: v if isinstance(v, str) else None)
def test_each_bad_packet_is_refused_with_its_kind(data, expected):
    assert kind(data) == expected


def test_a_fixed_set_refuses_another_set():
    first = JointLayout.from_packet(decode_packet(packet()))
    seven = packet(joints=dict(zip(KEYPOINTS, POINTS.tolist())))
    assert kind(seven, first) == "changed_joints"
    assert kind(packet(joints={**dict(zip(STANDARD_JOINTS, POINTS.tolist())), "head": [0, 0, 0]}),
                first) == "changed_joints"
    by_parameter = JointLayout.from_names([*STANDARD_JOINTS])
    assert by_parameter.fixed_by == "parameter"
    assert kind(seven, by_parameter) == "missing_joint"
    assert kind(packet(joints={**dict(zip(STANDARD_JOINTS, POINTS.tolist())), "head": [0, 0, 0]}),
                by_parameter) == "unknown_joint"
    assert kind(packet(keypoints={"hips": "r_hip"}), by_parameter) == "changed_joints"


def test_parameter_layouts():
    own = ["Pelvis", "RArm", "RFore", "RHand", "LArm", "LFore", "LHand", "RThigh", "LThigh"]
    layout = JointLayout.from_names(own[::-1], own)
    assert layout.names == tuple(own[::-1]) and layout.hips == {"r_hip": "RThigh", "l_hip": "LThigh"}
    assert JointLayout.from_names(own[::-1], own[:7]).hips == {}
    for names, keypoints, text in (([], [], "distinct"), (["hips", "hips"], [], "distinct"),
                                   (list(KEYPOINTS[:6]), [], "l_hand"), (own, own[:3], "takes 0, 7")):
        with pytest.raises(ConfigError, match=text):
            JointLayout.from_names(names, keypoints)


def test_encode_refuses_nan_and_wrong_shapes():
    bad = POINTS.copy()
    bad[2, 1] = np.nan
    with pytest.raises(PacketError, match="r_elbow"):
        encode_packet(STANDARD_JOINTS, bad)
    with pytest.raises(PacketError, match="shape"):
        encode_packet(KEYPOINTS, POINTS)


def test_standard_frames_of_a_clip():
    clip = load_clip("walk")
    names, frames = standard_frames(clip)
    assert names == STANDARD_JOINTS and frames.shape == (clip.n_frames, 9, 3)
    np.testing.assert_array_equal(frames[:, :7], clip.keypoint_positions())
    assert standard_frames(clip, include_hips=False)[0] == KEYPOINTS


def test_the_example_sender_streams_a_clip_on_loopback():
    clip = load_clip("walk")
    names, frames = standard_frames(clip)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(20.0)
        port = sock.getsockname()[1]
        proc = subprocess.run([sys.executable, str(ROOT / "tools" / "send_udp_skeleton.py"), "walk", "--port",
                               str(port), "--rate", "200", "--count", "5"], capture_output=True, text=True, check=False,
                              timeout=60)
        assert proc.returncode == 0, proc.stderr
        got = [decode_packet(sock.recv(65536)) for _ in range(5)]
    assert "sent 5 packets" in proc.stdout
    assert [p.frame for p in got] == [0, 1, 2, 3, 4]
    for i, p in enumerate(got):
        assert p.names == names and p.frame_id == "world"
        np.testing.assert_array_equal(p.positions, frames[i])
    stamps = np.array([p.time_ns for p in got]) / 1e9
    assert np.all(np.diff(stamps) > 0) and np.median(np.diff(stamps)) < 0.05  # 200 Hz, time.time() stamps
