"""Nothing outside the output folder: with HOME and TMPDIR pointed at empty folders, `lwl2 puppeteer` (a normal
run, a node that fails at start, a SIGTERM) and a process that runs the ONNX models leave both empty: onnxruntime's
telemetry is off, rcl's logs and the process logs are under `<--out>/logs`."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from e2e_harness import wait_until

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def clean_env(tmp_path) -> tuple[dict[str, str], Path, Path]:
    home, tmp = tmp_path / "home", tmp_path / "tmp"
    home.mkdir()
    tmp.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_LOG_DIR", "ORT_DISABLE_TELEMETRY")}
    env.update(HOME=str(home), TMPDIR=str(tmp), PYTHONPATH=str(REPO))
    return env, home, tmp


def _left(*folders: Path) -> list[str]:
    return [str(p) for f in folders for p in sorted(f.rglob("*"))]


def _puppeteer(env: dict[str, str], cwd: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "lwl2_ros.cli.main", "puppeteer", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_onnx_models_write_nothing_under_home_or_tmp(clean_env, tmp_path):
    env, home, tmp = clean_env
    code = ("import numpy as np\n"
            "from lwl2_ros.io.model_artifacts import load_model_folder\n"
            "art = load_model_folder('models/theo/lwl2', 'theo')\n"
            "print(art.encode_human(np.zeros((1, 15)) + 0.1).shape)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert _left(home, tmp) == []


def test_puppeteer_leaves_nothing_behind_on_every_exit_path(clean_env, tmp_path):
    env, home, tmp = clean_env
    out = tmp_path / "out"
    # a normal run (the shipped LWL² model: onnxruntime runs in the retargeter)
    proc = _puppeteer(env, tmp_path, "--seconds", "2", "--out", str(out))
    text, _ = proc.communicate(timeout=240)
    assert proc.returncode == 0, text
    assert (out / "logs" / "retargeter.log").is_file() and list((out / "logs" / "ros").glob("*.log"))
    assert _left(home, tmp) == [], text
    # a node that fails at start (a model folder that does not exist): exit status 1, nothing left either
    proc = _puppeteer(env, tmp_path, "--nodes", "retargeter", "--param", "retargeter.model_dir=/nonexistent/model",
                      "--out", str(tmp_path / "out_error"), "--startup-timeout", "60")
    text, _ = proc.communicate(timeout=180)
    assert proc.returncode == 1 and "no lwl2 model" in text, text
    assert _left(home, tmp) == [], text
    # SIGTERM while it runs
    logs = tmp_path / "out_signal" / "logs"
    proc = _puppeteer(env, tmp_path, "--seconds", "120", "--method", "ik", "--out", str(tmp_path / "out_signal"))
    try:
        assert wait_until(lambda: (logs / "mocap_player.log").is_file()
                          and "[mocap_player]" in (logs / "mocap_player.log").read_text(errors="replace"), 120.0, 0.1)
        proc.send_signal(signal.SIGTERM)
        text, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    assert "interrupted (SIGTERM)" in text, text
    assert _left(home, tmp) == [], text
    assert not list(tmp_path.glob("lwl2_logs_*")) and not (tmp_path / "lwl2_out").exists()  # only under --out
