"""The evaluation's method runner on the shipped LWL² model."""

from __future__ import annotations

import numpy as np
import pytest

from lwl2_ros.cli.methods import MethodRunner, Robot
from lwl2_ros.core.retarget.features import skeleton_hip_line
from lwl2_ros.core.retarget.streaming import StreamingRetargeter
from lwl2_ros.core.robot.targets import TargetBuilder
from lwl2_ros.io.mocap import load_clip


def test_a_refused_frame_keeps_the_time_since_the_targets_frame_running(monkeypatch):
    """After a refused frame (NaN joint) the next frame's dt, which bounds how far its refined target may
    move, counts from the frame of the target still in force, not from the refused one."""
    robot = Robot.load("theo")
    runner = MethodRunner(robot, "lwl2")
    skel = load_clip("walk")
    kp, hips = skel.keypoint_positions()[:6].copy(), skeleton_hip_line(skel)[:6]
    targets = TargetBuilder(robot.kin).targets(kp, hips)  # (used by the ik method only)
    kp[2, 3, 0] = np.nan
    seen: list[tuple[float | None, bool]] = []
    on_frame = StreamingRetargeter.on_frame

    def recording(self, keypoints, hip_line=None, dt=None):
        frame = on_frame(self, keypoints, hip_line, dt)
        seen.append((dt, frame.accepted))
        return frame

    monkeypatch.setattr(StreamingRetargeter, "on_frame", recording)
    stream = runner.run(kp, hips, targets, skel.fps)
    assert [accepted for _, accepted in seen] == [True, True, False, True, True, True]
    step = 1.0 / skel.fps
    assert seen[0][0] is None
    assert [dt for dt, _ in seen[1:]] == pytest.approx([step, step, 2 * step, step, step])
    assert all(robot.checker.is_feasible(q) for q in stream.commands)
