"""`lwl2 bench collision --json` prints the contract fields (DESIGN §5) with sane values."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main

FIELDS = ("pairs", "poses", "ours_single_us", "ours_us_per_pose", "feasible_us", "numpy_us_per_pose",
          "fcl_us_per_pose", "pybullet_us_per_pose", "max_abs_diff_m")


def test_bench_collision_json(capsys):
    assert main(["bench", "collision", "--robot", "coman", "--poses", "60", "--peer-poses", "5", "--repeat", "2",
                 "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    for key in (*FIELDS, "speed_ref_us"):
        assert isinstance(data[key], int | float) and not isinstance(data[key], bool), key
    assert data["pairs"] == 35 and data["poses"] == 60
    assert data["max_abs_diff_m"] < 1e-9
    assert data["pybullet_max_abs_diff_m"] < 1e-6
    assert "speed reference: sum(range(1000))" in out and len(data["speed_ref_us_both"]) == 2


def test_bench_collision_rows_name_their_code_and_share_one_best_of(capsys):
    assert main(["bench", "collision", "--robot", "coman", "--poses", "30", "--peer-poses", "4", "--repeat", "2",
                 "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    rows = {r["key"]: r for r in data["rows"]}
    impls = {key: r["impl"] for key, r in rows.items()}
    assert impls == {"native_single_us": "native", "ours_single_us": "python+coal", "ours_us_per_pose": "python+coal",
                     "feasible_us": "native", "python_feasible_us": "python+coal", "numpy_us_per_pose": "python+numpy",
                     "fcl_us_per_pose": "python-fcl", "pybullet_us_per_pose": "pybullet"}
    assert set(impls.values()) <= set(data["impls"]) and data["field_impl"] == impls
    assert data["best_of"] == 2 and {r["best_of"] for r in rows.values()} == {2}
    assert rows["fcl_us_per_pose"]["poses"] == rows["pybullet_us_per_pose"]["poses"] == 4
    assert rows["native_single_us"]["poses"] == rows["ours_us_per_pose"]["poses"] == 30
    for key, r in rows.items():
        assert data[key] == r["us_per_pose"] > 0, key
    assert data["native_max_abs_diff_m"] < 1e-9  # the extension's distances are coal's
    assert "best of 2 loops" in out and all(impl in out for impl in impls.values())


def test_bench_collision_python_path_has_no_native_rows(capsys, monkeypatch):
    monkeypatch.setenv("LWL2_NATIVE", "0")
    assert main(["bench", "collision", "--robot", "coman", "--poses", "10", "--peer-poses", "2", "--repeat", "1",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "native" not in {r["impl"] for r in data["rows"]}
    assert data["native_single_us"] is None and data["field_impl"]["feasible_us"] == "python+coal"
    assert data["feasible_us"] == data["python_feasible_us"]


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
