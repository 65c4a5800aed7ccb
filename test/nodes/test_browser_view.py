"""browser_view in rclpy: the viser scene follows joint_commands (capsules), the skeleton and the guard's state;
the page is served; headless chromium (software WebGL) renders the robot, and the picture follows the pose."""

from __future__ import annotations

import base64
import json
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from lwl2_ros.nodes.browser_view import ROBOT_RGB, BrowserView
from lwl2_ros.nodes.messages import pose_array, to_stamp
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS, PIPELINE_QOS

JOINTS = ["hips", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand", "r_hip", "l_hip"]
SKELETON = np.array([[0.0, 0.0, 0.0], [0.0, -0.2, 0.35], [0.0, -0.45, 0.35], [0.0, -0.7, 0.35], [0.0, 0.2, 0.35],
                     [0.0, 0.45, 0.35], [0.0, 0.7, 0.35], [0.0, -0.08, -0.05], [0.0, 0.08, -0.05]])
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=800,600")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def command(node: BrowserView, q: np.ndarray) -> JointState:
    return JointState(name=list(node.kin.joint_names), position=[float(x) for x in q])


def arms_up(node: BrowserView) -> np.ndarray:
    """A Theo pose far from the neutral one: both shoulders pitched up, the elbows bent."""
    q = dict.fromkeys(node.kin.joint_names, 0.0)
    q.update({"r_arm_sh_p1": -1.4, "l_arm_sh_p1": 1.4, "r_arm_el_y": 1.0, "l_arm_el_y": -1.0})
    return node.kin.clip(np.array([q[n] for n in node.kin.joint_names]))


def start(ros, **params) -> tuple[BrowserView, object, object]:
    """The node on a free port, with skeleton info, a skeleton frame and a neutral command drawn."""
    node = ros.make(BrowserView, port=free_port(), max_rate_hz=50.0, **params)
    info = ros.probe.create_publisher(String, "/mocap/skeleton_info", LATCHED_QOS)
    info.publish(String(data=json.dumps({"joints": JOINTS})))
    cmd = ros.publisher(JointState, "/joint_commands")
    skel = ros.publisher(PoseArray, "/mocap/skeleton", PIPELINE_QOS)
    assert ros.spin_until(lambda: node.map is not None) and ros.wait_matched(cmd) and ros.wait_matched(skel)
    skel.publish(pose_array(SKELETON, to_stamp(1), "world"))
    cmd.publish(command(node, node.kin.neutral()))
    assert ros.spin_until(lambda: node.q is not None and node.skeleton is not None)
    ros.spin_for(0.1)  # the update timer
    return node, cmd, skel


def test_scene_follows_commands_skeleton_and_guard_state(ros):
    node, cmd, skel = start(ros, offset_xyz=[0.0, -1.0, 0.0])
    with urllib.request.urlopen(node.url, timeout=5) as page:
        assert page.status == 200 and b"<html" in page.read().lower()
    q = arms_up(node)
    cmd.publish(command(node, q))
    assert ros.spin_until(lambda: node.q is not None and np.allclose(node.q, q))
    ros.spin_for(0.1)
    seg = node.caps.segments(q)
    for k, body in enumerate(node.cylinders):  # the server-side scene state: each capsule at the commanded pose
        np.testing.assert_allclose(body.position, (seg[k, 0] + seg[k, 1]) / 2, atol=1e-6)
        np.testing.assert_allclose(node.ends[k][1].position, seg[k, 1], atol=1e-6)
        assert tuple(body.color) == ROBOT_RGB
    np.testing.assert_allclose([s.position for s in node.joint_spheres], SKELETON + [0.0, -1.0, 0.0], atol=1e-6)
    assert node.bone_lines is not None and node.bone_lines.points.shape == (8, 2, 3)  # 7 bones and the hip line
    # the guard's status, the e-stop and a hold notice reach the text panel
    diag = ros.publisher(DiagnosticArray, "/diagnostics", DIAG_QOS)
    estop = ros.probe.create_publisher(Bool, "/lwl2/estop_state", LATCHED_QOS)
    hold = ros.publisher(JointState, "/lwl2/guard_hold")
    assert ros.wait_matched(diag) and ros.wait_matched(hold)
    st = DiagnosticStatus(name="lwl2_ros/collision_guard", message="forwarding",
                          values=[KeyValue(key="clearance_mm", value="42.5"), KeyValue(key="forwarded", value="7"),
                                  KeyValue(key="holds", value="1")])
    diag.publish(DiagnosticArray(status=[st]))
    estop.publish(Bool(data=True))
    hold.publish(command(node, q))
    assert ros.spin_until(lambda: "E-STOP" in node.text.content and "42.5 mm" in node.text.content
                          and "holding" in node.text.content)
    assert "forwarded: 7, holds: 1" in node.text.content
    # bad input never stops it: counted, and the scene keeps the last good pose
    cmd.publish(JointState(name=["nope"], position=[0.0]))
    cmd.publish(JointState(name=list(node.kin.joint_names), position=[float("nan")] * node.kin.n))
    skel.publish(pose_array(SKELETON[:3], to_stamp(2), "world"))
    assert ros.spin_until(lambda: node.report.counts["bad_command"] == 2 and node.report.counts["bad_frame"] == 1)
    ros.spin_for(0.1)
    np.testing.assert_allclose(node.cylinders[0].position, (seg[0, 0] + seg[0, 1]) / 2, atol=1e-6)
    estop.destroy()


def screenshot(url: str, out: Path, profile: Path, wait_s: float = 6.0, timeout_s: float = 45.0) -> np.ndarray:
    """An (H, W, 3) screenshot of `url` by headless chromium over the DevTools protocol, saved to `out`; the browser
    is ended whatever happens."""
    from PIL import Image
    from websockets.sync.client import connect

    profile.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(["chromium", *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             url], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + timeout_s
    try:
        active = profile / "DevToolsActivePort"
        while not (active.exists() and active.read_text().strip()):
            assert time.monotonic() < deadline and proc.poll() is None, "chromium did not start"
            time.sleep(0.1)
        port = active.read_text().split()[0]
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
            page = next(t for t in json.load(r) if t["type"] == "page")
        with connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=10) as ws:
            time.sleep(wait_s)  # the page loads, connects to the scene and renders it (software WebGL)
            ws.send(json.dumps({"id": 1, "method": "Page.captureScreenshot", "params": {"format": "png"}}))
            while True:
                reply = json.loads(ws.recv(timeout=max(1.0, deadline - time.monotonic())))
                if reply.get("id") == 1:
                    break
        out.write_bytes(base64.b64decode(reply["result"]["data"]))
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def robot_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of the capsules' blue (lit and shaded: blue well above red and green)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b > 120) & (b - r > 60) & (b - g > 60)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Debian's chromium (.ci/run installs it)")
def test_headless_chromium_shows_the_robot_and_its_pose(ros, tmp_path):
    node, cmd, _ = start(ros)

    def shoot(name: str) -> np.ndarray:
        return screenshot(node.url, tmp_path / f"{name}.png", tmp_path / f"profile_{name}")

    neutral = shoot("neutral")
    blue = robot_pixels(neutral)
    assert blue.sum() > 2000, f"{blue.sum()} robot pixels in {tmp_path / 'neutral.png'}"
    background = neutral[5:40, 300:440].reshape(-1, 3)  # a corner free of panels and robot
    assert not robot_pixels(background[None]).any()
    cmd.publish(command(node, arms_up(node)))
    assert ros.spin_until(lambda: node.q is not None and np.abs(node.q).max() > 1.0)
    ros.spin_for(0.1)
    up = shoot("arms_up")
    changed = (robot_pixels(up) != blue).sum()
    assert changed > 1000, f"the picture barely changed with the pose ({changed} pixels)"
