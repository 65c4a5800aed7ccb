"""`lwl2 demo` end to end on its defaults (short): report, pictures, bag, and 0 collision frames."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main
from lwl2_ros.io.bags import read_joint_state_bag


def test_demo_runs_and_reports(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--loops", "1", "--gif-fps", "4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("frames", "collision_frames", "tracking_mm", "report"):
        assert key in data
    assert data["frames"] > 100 and data["collision_frames"] == 0 and data["limit_violations"] == 0
    assert 0 < data["tracking_mm"] < 200
    report = (out / "report.md").read_text()
    assert "flagged by any check: **0**" in report
    for name in ("tracking_and_clearance.png", "robot_and_human.png", "robot_and_human.gif"):
        assert (out / name).stat().st_size > 1000
    names, times, positions, _ = read_joint_state_bag(out / "joint_commands")
    assert len(times) == data["frames"] and len(names) == 13
