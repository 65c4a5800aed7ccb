"""The one-core CPU hog of the benches, and `lwl2 bench pipeline --cpu-hog` reporting it."""

from __future__ import annotations

import json
import os
import time

from lwl2_ros.cli.cpu_hog import CpuHog
from lwl2_ros.cli.main import main


def test_hog_burns_one_cpu_and_stops():
    with CpuHog() as hog:
        pid = hog.popen.pid
        time.sleep(0.6)
        if hasattr(os, "sched_getaffinity"):
            assert os.sched_getaffinity(pid) == {hog.cpu}
    info = hog.info()
    assert hog.popen.poll() is not None  # stopped
    assert info["pinned"] and info["cpu_s"] > 0.1 and 0.5 < info["wall_s"] < 5.0


def test_bench_pipeline_with_a_hog(tmp_path, capsys):
    rc = main(["bench", "pipeline", "--robot", "theo", "--rate", "50", "--seconds", "1", "--phases", "relay",
               "--cpu-hog", "--json", "--log-dir", str(tmp_path / "logs"), "--warmup-timeout", "60"])
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 0, data.get("errors")
    assert data["cpu_hog"]["pinned"] and data["cpu_hog"]["cpu_s"] > 0
    assert data["relay_sent"] == 50 and data["relay_received"] > 0
    assert data["speed_ref_us"] > 0
