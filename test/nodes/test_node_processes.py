"""Nodes as processes (`python -m lwl2_ros.nodes.<name>`): they end cleanly on SIGTERM and SIGINT, and a
bad configuration exits with status 2 and the reason."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def launch(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, Path]:
    log = tmp_path / "out.log"
    with open(log, "wb") as fh:  # the child keeps its own descriptor
        proc = subprocess.Popen([sys.executable, "-m", *args], cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT,
                                env=dict(os.environ))
    return proc, log


def wait_for_text(proc: subprocess.Popen, log: Path, text: str, timeout: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in log.read_text(errors="replace"):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.1)
    return False


def stop(proc: subprocess.Popen, sig: int, timeout: float = 10.0) -> int | None:
    """Send `sig`; the exit status, or None if it had to be killed."""
    proc.send_signal(sig)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5.0)
        return None


@pytest.mark.parametrize("module, ready, sig", [
    ("lwl2_ros.nodes.collision_guard", "guarding theo", signal.SIGTERM),
    ("lwl2_ros.nodes.transition_planner", "waiting for /joint_states", signal.SIGINT),
])
def test_ends_cleanly_on_signals(tmp_path, module, ready, sig):
    proc, log = launch(tmp_path, module, "--ros-args", "-p", "robot:=theo")
    try:
        assert wait_for_text(proc, log, ready), log.read_text()
        assert stop(proc, sig) == 0, log.read_text()
        assert "Traceback" not in log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()


def test_bad_configuration_exits_with_the_reason(tmp_path):
    proc, log = launch(tmp_path, "lwl2_ros.nodes.robot_driver", "--ros-args", "-p", "watchdog_s:=-1.0")
    try:
        assert proc.wait(timeout=60.0) == 2
        assert "watchdog_s" in log.read_text() and "Traceback" not in log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()


def test_suite_refuses_unknown_nodes(tmp_path):
    proc, log = launch(tmp_path, "lwl2_ros.nodes.suite", "--nodes", "retargeter,planner")
    assert proc.wait(timeout=60.0) == 2
    assert "unknown nodes ['planner']" in log.read_text()


PUBLISHES_THROUGH_A_SIGNAL = '''
import os, signal, time
from rclpy.node import Node
from std_msgs.msg import String
from lwl2_ros.nodes.spin import spin_nodes
from lwl2_ros.nodes.topics import STREAM_QOS

class Talker(Node):
    """Signals its own process in the middle of a callback, then publishes again, as a node does when a
    Ctrl-C lands while it handles a message."""

    def __init__(self):
        super().__init__("talker")
        self.pub = self.create_publisher(String, "/talk", STREAM_QOS)
        self.create_timer(0.05, self._tick)

    def _tick(self):
        self.pub.publish(String(data="before"))
        os.kill(os.getpid(), signal.{sig})
        time.sleep(0.05)
        self.pub.publish(String(data="after"))
        print("published after the signal", flush=True)

spin_nodes([Talker], "talker")
'''


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_ends_the_process_after_the_callback_it_interrupted(tmp_path, sig):
    """A signal that lands while a callback runs stops the process once the callback has finished, instead of
    shutting ROS down under it (its next publish would fail on a dead context: an exception in the log)."""
    script = tmp_path / "talker.py"
    script.write_text(PUBLISHES_THROUGH_A_SIGNAL.replace("{sig}", sig))
    log = tmp_path / "out.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, str(script)], cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT,
                                env=dict(os.environ))
    try:
        assert proc.wait(timeout=30.0) == 0, log.read_text()
        text = log.read_text()
        assert "published after the signal" in text and "Exception" not in text and "Traceback" not in text, text
    finally:
        if proc.poll() is None:
            proc.kill()
