"""`lwl2 evaluate` with the model-free `ik` method: contract fields, tables, plots, bad methods."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main


def test_evaluate_ik(tmp_path, capsys):
    assert main(["evaluate", "--robot", "coman", "--methods", "ik", "--clips", "walk", "--out", str(tmp_path),
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    row = data["methods"]["ik"]
    for key in ("tracking_mm", "bone_deg", "collision_rate", "frames"):
        assert isinstance(row[key], int | float)
    for key in ("capsules_rate", "exact_rate", "pybullet_rate", "judge_rate", "judge_swept_rate"):
        assert 0.0 <= row[key] <= row["collision_rate"] <= 1.0, key  # the independent judge counts in the rate
    assert row["frames"] > 100 and 0 < row["tracking_mm"] < 300
    assert data["clips"] == ["humanoid3d_walk.txt"]
    assert "| ik |" in (tmp_path / "table.md").read_text() and "judge_swept" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "table.csv").read_text().count("\n") == 3
    assert (tmp_path / "humanoid3d_walk.png").stat().st_size > 1000


def test_evaluate_rejects_unknown_method(capsys):
    assert main(["evaluate", "--robot", "theo", "--methods", "magic"]) == 1
    assert "unknown methods ['magic']" in capsys.readouterr().err


def test_evaluate_speed_stretches_the_clips_time(tmp_path, capsys):
    """--speed 0.5 plays the clip twice as slowly: twice the control ticks, and slower motion is no harder
    to follow; a non-positive speed is refused."""
    frames, errors = {}, {}
    for speed in ("1", "0.5"):
        assert main(["evaluate", "--robot", "coman", "--methods", "ik", "--clips", "walk", "--speed", speed,
                     "--no-sim", "--no-plots", "--out", str(tmp_path / speed), "--json"]) == 0
        row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["methods"]["ik"]
        frames[speed], errors[speed] = row["frames"], row["tracking_mm"]
    assert abs(frames["0.5"] - 2 * frames["1"]) <= 2
    assert errors["0.5"] <= errors["1"] + 1.0
    assert main(["evaluate", "--robot", "coman", "--methods", "ik", "--speed", "0"]) == 1
    assert "--speed must be a finite value > 0" in capsys.readouterr().err
