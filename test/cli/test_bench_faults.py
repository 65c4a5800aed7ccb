"""`lwl2 bench faults` end to end on a few rows: the driver chain's node processes, the injector, the recorder and
the judge, through the command line; the JSON of DESIGN §5 and what the recording holds."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

NUM = (int, float)


def test_bench_faults_subset(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "lwl2_ros.cli.main", "bench", "faults", "--robot", "theo", "--faults",
           "estop_volatile,flood_malformed,param_change", "--log-dir", str(tmp_path / "logs"), "--json"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=540, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "speed reference: sum(range(1000))" in proc.stdout  # printed beside the table, as every bench does
    for key in ("unsafe_total", "crashes_total", "judged", "estop_max_s", "control_period_s",
                "max_velocity_ratio_10ms", "max_velocity_ratio_50ms", "speed_ref_us"):
        assert isinstance(data[key], NUM) and not isinstance(data[key], bool), key
    rows = {r["fault"]: r for r in data["rows"]}
    assert list(rows) == ["baseline_driver", "flood_malformed", "estop_volatile", "param_change_planner",
                          "param_change_guard", "param_change_driver"]
    for r in rows.values():
        assert isinstance(r["crashes"], int) and isinstance(r["unsafe"], int) and isinstance(r["ok"], bool)
        assert r["stop_s"] is None or isinstance(r["stop_s"], NUM)
        assert r["recover_s"] is None or isinstance(r["recover_s"], NUM)
        assert isinstance(r["note"], str)
        assert r["ok"] == (not r["failures"])
    assert isinstance(rows["estop_volatile"]["stop_s"], NUM) and data["estop_max_s"] >= rows["estop_volatile"]["stop_s"]
    assert data["control_period_s"] == pytest.approx(0.008)
    assert data["unsafe_total"] == sum(r["unsafe"] for r in rows.values())
    for node in ("param_change_planner", "param_change_guard", "param_change_driver"):
        tried = rows[node]["details"]["params"]
        assert len(tried) >= 8 and all("accepted" in v for v in tried.values())
    # the judge scored every message the recorder kept on /joint_commands and the driver's output
    rec = np.load(tmp_path / "logs" / "driver" / "recording.npz")
    kept = rec["joint_commands__t"].size + rec["theo_joint_command__t"].size
    assert data["judged"] == kept > 100
    flood = rows["flood_malformed"]
    assert "messages in" in flood["note"]
    # judging the same recordings again (--rejudge) gives the same rows
    again = subprocess.run([sys.executable, "-m", "lwl2_ros.cli.main", "bench", "faults", "--rejudge",
                            str(tmp_path / "logs"), "--json"], check=False, capture_output=True, text=True,
                           timeout=300, env=env)
    assert again.returncode == 0, again.stderr[-3000:]
    redo = json.loads(again.stdout.strip().splitlines()[-1])
    assert [(r["fault"], r["unsafe"], r["stop_s"]) for r in redo["rows"]] == \
        [(r["fault"], r["unsafe"], r["stop_s"]) for r in data["rows"]]
    assert redo["judged"] == data["judged"]


def test_bench_faults_soak(tmp_path):
    """A short soak: a row per node process with its RSS, what was sent and lost, every command judged."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "lwl2_ros.cli.main", "bench", "faults", "--robot", "theo", "--soak", "0.2",
           "--log-dir", str(tmp_path / "logs"), "--json"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=400, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "speed reference: sum(range(1000))" in proc.stdout
    soak = data["soak"]
    nodes = {n["node"]: n for n in soak["nodes"]}
    assert set(nodes) == {"retargeter", "transition_planner", "collision_guard", "pybullet_sim", "robot_driver"}
    for n in nodes.values():
        assert n["rss_end_mb"] > 10 and n["samples"] >= 2
        assert n["growth_mb"] == pytest.approx(n["rss_end_mb"] - n["rss_first_min_mb"])
    assert soak["rate_hz"] == 240.0 and soak["sent"] > 1000
    assert soak["lost_commands"] >= 0 and soak["lost_targets"] >= 0
    assert [r["fault"] for r in data["rows"]] == ["soak"] and data["judged"] > 1000


def test_every_row_names_the_code_that_ran(tmp_path):
    """The JSON's rows (no campaign: hand-built rows and a stand-in judge) each say which chain's processes ran, on
    which verdict path, and what scored them; the speed reference is the faster of the two."""
    import argparse
    import time
    from types import SimpleNamespace

    from lwl2_ros.cli.bench_faults import _payload, row_impl

    rows = [{"fault": name, "chain": chain, "ok": True, "crashes": 0, "unsafe": 0, "stop_s": None, "recover_s": None}
            for name, chain in (("baseline_sim", "sim"), ("baseline_driver", "driver"))]
    judge = SimpleNamespace(model=SimpleNamespace(control_period_s=0.008),
                            scene=SimpleNamespace(filter=SimpleNamespace(counts=dict), pairs=[]))
    payload = _payload(argparse.Namespace(robot="theo"), rows, {}, judge, 120.0, tmp_path, 1.0, 0.5,
                       time.monotonic(), [13.0, 12.5])
    sim, driver = payload["rows"]
    assert sim["impl"] == row_impl("sim", "theo", "native") == (
        "sim chain: retargeter, transition_planner, collision_guard, pybullet_sim (rclpy processes, native verdicts); "
        "scored by lwl2_ros.judge")
    assert "robot_driver" in driver["impl"] and "robot_driver" not in sim["impl"]
    assert "impl" not in rows[0]  # the rows given are left as they were
    assert payload["speed_ref_us"] == 12.5 and payload["speed_ref_us_both"] == [13.0, 12.5]
