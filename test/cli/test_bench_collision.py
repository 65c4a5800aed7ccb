"""`lwl2 bench collision --json` prints the contract fields (DESIGN §5) with sane values."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main

FIELDS = ("pairs", "poses", "ours_single_us", "ours_us_per_pose", "feasible_us", "numpy_us_per_pose",
          "fcl_us_per_pose", "pybullet_us_per_pose", "max_abs_diff_m")


def test_bench_collision_json(capsys):
    assert main(["bench", "collision", "--robot", "coman", "--poses", "60", "--peer-poses", "5", "--json"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    data = json.loads(last)
    for key in FIELDS:
        assert isinstance(data[key], int | float) and not isinstance(data[key], bool), key
    assert data["pairs"] == 35 and data["poses"] == 60
    assert data["max_abs_diff_m"] < 1e-9
    assert data["pybullet_max_abs_diff_m"] < 1e-6


def test_cli_errors_are_clean(capsys):
    assert main(["check", "--robot", "nobody"]) == 1
    assert "unknown robot 'nobody'" in capsys.readouterr().err
    assert main(["check", "--robot", "theo", "0", "0"]) == 1
    assert "expected (13,)" in capsys.readouterr().err


def test_check_command(capsys):
    assert main(["check", "--robot", "theo", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["ok"] is True


def test_ik_command_reports_error_and_speed(capsys):
    assert main(["ik", "--robot", "coman", "walk", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert data["frames"] == 39 and data["limit_violations"] == 0 and data["collisions"] == 0
    assert 0 < data["hands_mm"] < 50 and data["us_per_frame"] > 0
