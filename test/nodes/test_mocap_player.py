"""mocap_player in rclpy: clips and skeleton bags onto /mocap/skeleton with increasing stamps and a latched
/mocap/skeleton_info; a bad source is refused at start-up with the reason."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseArray
from std_msgs.msg import String

from lwl2_ros.core.robot.skeleton import KEYPOINTS
from lwl2_ros.nodes.errors import NodeConfigError
from lwl2_ros.nodes.messages import stamp_ns
from lwl2_ros.nodes.mocap_player import MocapPlayer, clip_skeleton
from lwl2_ros.nodes.recorder import Recorder
from lwl2_ros.nodes.topics import LATCHED_QOS, RECORDER_STATUS


def points(msg: PoseArray) -> np.ndarray:
    return np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses])


def test_plays_a_clip_with_its_info(ros):
    ros.make(MocapPlayer, source="walk", rate=2.0, diagnostics_period_s=0.2)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    info = ros.collect(String, "/mocap/skeleton_info", LATCHED_QOS)
    assert ros.spin_until(lambda: len(frames) >= 8 and info, timeout=5.0)
    meta = json.loads(info[0].data)
    assert meta["joints"] == [*KEYPOINTS, "r_hip", "l_hip"]
    skel = clip_skeleton("walk", list(KEYPOINTS), True)
    assert all(len(f.poses) == len(meta["joints"]) for f in frames)
    stamps = [stamp_ns(f.header.stamp) for f in frames]
    assert np.all(np.diff(stamps) > 0) and abs(stamps[-1] - time.time_ns()) < 5e9
    # consecutive frames of the clip (the first ones may be missed while discovery completes)
    first = int(np.argmin(np.linalg.norm(skel.positions - points(frames[0]), axis=(1, 2))))
    np.testing.assert_allclose(points(frames[1]), skel.positions[first + 1], atol=1e-9)
    gap = np.median(np.diff(stamps)) / 1e9
    assert 0.5 / skel.fps / 2 < gap < 2.0 / skel.fps / 2  # rate 2: twice as fast


def test_replays_a_bag_restamped(ros, tmp_path):
    from lwl2_ros.io.bags import write_skeleton_bag

    skel = clip_skeleton("walk", list(KEYPOINTS), True)
    n = skel.n_frames  # 39 frames at 30 fps
    bag = write_skeleton_bag(skel, tmp_path / "walk_bag")
    player = ros.make(MocapPlayer, source=str(bag), loop=False, wait_for_subscribers=1, wait_timeout_s=3.0)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    info = ros.collect(String, "/mocap/skeleton_info", LATCHED_QOS)
    assert ros.spin_until(lambda: player.state == "finished" and len(frames) == n, timeout=6.0)
    assert ros.spin_until(lambda: bool(info))
    np.testing.assert_allclose(np.array([points(f) for f in frames]), skel.positions, atol=1e-12)
    stamps = np.array([stamp_ns(f.header.stamp) for f in frames])
    assert np.all(np.diff(stamps) > 0) and abs(stamps[-1] - time.time_ns()) < 5e9  # publish time, not 0
    assert json.loads(info[0].data)["joints"] == list(skel.names)


def test_waits_for_the_recorder_to_match_and_every_frame_is_recorded(ros, tmp_path):
    from lwl2_ros.io.bags import bag_info

    skel = clip_skeleton("walk", list(KEYPOINTS), True)
    player = ros.make(MocapPlayer, source="walk", loop=False, rate=2.0, wait_for_recorder=["/mocap/skeleton"],
                      wait_timeout_s=20.0, match_settle_s=0.2)
    frames = ros.collect(PoseArray, "/mocap/skeleton")
    ros.spin_until(lambda: False, timeout=1.0)  # no recorder yet: the player waits
    assert player.state.startswith("waiting for the recorder") and player.sent == 0 and not frames
    recorder = ros.make(Recorder, output=str(tmp_path / "rec"), topics=["/mocap/skeleton"],
                        types=["geometry_msgs/msg/PoseArray"])
    status = ros.collect(String, RECORDER_STATUS, LATCHED_QOS)
    assert ros.spin_until(lambda: player.state == "finished", timeout=15.0)
    assert ros.spin_until(lambda: recorder.counts["/mocap/skeleton"] == skel.n_frames, timeout=2.0)
    assert json.loads(status[-1].data)["matched"] == ["/mocap/skeleton"]
    recorder.close()
    assert {t.topic: t.count for t in bag_info(tmp_path / "rec").topics}["/mocap/skeleton"] == skel.n_frames


def test_a_bad_source_is_refused(ros):
    with pytest.raises(NodeConfigError, match="no_such_clip"):
        ros.make(MocapPlayer, source="no_such_clip")
