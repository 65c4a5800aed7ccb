"""`lwl2 demo` end to end (short): the node suite as processes with a tiny trained model, and the offline path.
Report, pictures, the recorded bag, and 0 collision frames."""

from __future__ import annotations

import json

import numpy as np

from lwl2_ros.cli.demo import command_accelerations
from lwl2_ros.cli.main import main
from lwl2_ros.io.bags import bag_info, read_joint_state_bag


def _last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_demo_through_the_nodes(tmp_path, capsys, tiny_model):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--loops", "1", "--gif-fps", "4", "--model", str(tiny_model("theo")),
                 "--json"]) == 0
    data = _last_json(capsys)
    for key in ("frames", "collision_frames", "tracking_mm", "report"):
        assert key in data
    assert data["method"] == "lwl2" and not data["offline"]
    assert data["frames"] > 100 and data["collision_frames"] == 0 and data["joint_limit_violations"] == 0
    # each forwarded command within one period's step of the one before (the guard's max_step_periods = 1)
    assert data["velocity_violations"] == 0 and data["max_speed_ratio"] <= 1.0 + 1e-6
    assert 0 < data["tracking_mm"] < 400  # a tiny model (20 training steps): far from the shipped one
    report = (out / "report.md").read_text()
    assert "flagged by any check: **0**" in report and "node processes" in report
    # (a hold stops at once, so the count above the acceleration limit is reported, not required to be 0)
    assert data["max_acceleration"] > 0 and data["acceleration_over_limit"] >= 0 and "- acceleration" in report
    for name in ("tracking_and_clearance.png", "robot_and_human.png", "robot_and_human.gif"):
        assert (out / name).stat().st_size > 1000
    counts = {t.topic: t.count for t in bag_info(out / "recording").topics}
    # the player waited until the recorder's own subscriptions had matched: every frame played is recorded
    assert counts["/mocap/skeleton"] == 65 and counts["/joint_states"] > 50 and counts["/lwl2/target"] > 0
    names, times, positions, _ = read_joint_state_bag(out / "recording", "/joint_commands")
    assert len(names) == 13 and len(times) == data["frames"] + data["pre_roll_commands"]
    assert (out / "logs" / "retargeter.log").is_file()


def test_demo_offline(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--offline", "--out", str(out), "--loops", "1", "--no-gif", "--json"]) == 0
    data = _last_json(capsys)
    assert data["frames"] > 100 and data["collision_frames"] == 0 and data["limit_violations"] == 0
    assert data["method"] == "ik" and data["offline"]
    assert 0 < data["tracking_mm"] < 200
    assert "flagged by any check: **0**" in (out / "report.md").read_text()
    # the IK stream through the transition planning and the limiter: no command changes velocity faster than the
    # limit, except where the stream stops at once by design (a hold, a joint reaching its limit)
    assert data["acceleration_over_limit_moving"] == 0 and data["max_acceleration"] > 0
    assert data["acceleration_over_limit"] <= max(1, data["frames"] // 50)
    names, times, positions, _ = read_joint_state_bag(out / "joint_commands")
    assert len(times) == data["frames"] and len(names) == 13


def test_command_accelerations_use_each_commands_own_period():
    """The velocity change over the time the limiter planned the command for: a full period, a short one (an
    early command on a new target moves less), and a stop from rest counted over one period."""
    period = 0.01
    v = np.array([[0.0, 0.0], [0.2, -0.1], [0.4, -0.2], [0.5, -0.25], [0.0, 0.0]])  # (5, 2) rad/s
    dts = [period, period, period, 0.002, period]
    q = np.cumsum(v * np.array(dts)[:, None], axis=0)  # (5, 2)
    acc = command_accelerations(q, v, period)
    np.testing.assert_allclose(acc, [0.0, 20.0, 20.0, 0.1 / 0.002, 0.5 / period])
    assert command_accelerations(q[:1], v[:1], period).tolist() == [0.0]
