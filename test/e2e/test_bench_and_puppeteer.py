"""`lwl2 bench pipeline` (the JSON contract, not the timings) and `lwl2 puppeteer` stopped like Ctrl-C."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
from e2e_harness import wait_until

from lwl2_ros.cli.main import main
from lwl2_ros.io.bags import bag_info, read_joint_state_bag


def test_bench_pipeline_fields(tmp_path, capsys, tiny_model):
    rc = main(["bench", "pipeline", "--robot", "theo", "--rate", "50", "--seconds", "2", "--json",
               "--model", str(tiny_model("theo")), "--log-dir", str(tmp_path / "logs"), "--warmup-timeout", "60"])
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 0, data.get("errors")
    for key in ("sent", "received", "p50_ms", "p99_ms", "relay_p50_ms", "relay_p99_ms", "inprocess_p50_ms",
                "inprocess_p99_ms", "lost", "p50_ratio", "p99_ratio"):
        assert key in data, key
    assert data["sent"] == 100 and 0 < data["received"] <= data["sent"]
    assert data["lost"] == data["sent"] - data["received"]
    assert data["relay_sent"] == 100 and data["inprocess_sent"] == 100
    for key in ("p50_ms", "p99_ms", "relay_p50_ms", "relay_p99_ms", "inprocess_p50_ms", "inprocess_p99_ms"):
        assert data[key] is not None and data[key] > 0, key
    assert data["p50_ms"] <= data["p99_ms"] and data["relay_p50_ms"] <= data["relay_p99_ms"]


def _children_of(pid: int) -> list[int]:
    """Processes whose parent is `pid` (from /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


# exec the puppeteer with SIGINT ignored, as a shell does for a background job (`lwl2 puppeteer &`)
IGNORING_SIGINT = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
                   "os.execv(sys.executable, [sys.executable, *sys.argv[1:]])")


@pytest.mark.parametrize("parent", ["plain", "sigint_ignored"])
def test_puppeteer_in_process_records_and_stops_on_ctrl_c(tmp_path, tiny_model, parent):
    logs, bag = tmp_path / "logs", tmp_path / "bag"
    argv = ["-m", "lwl2_ros.cli.main", "puppeteer", "--in-process", "--model", str(tiny_model("theo")),
            "--log-dir", str(logs), "--record", str(bag), "--json", "--seconds", "120"]
    prefix = [sys.executable] + (["-c", IGNORING_SIGINT] if parent == "sigint_ignored" else [])
    proc = subprocess.Popen(prefix + argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        started = wait_until(lambda: (logs / "suite.log").is_file()
                             and "[collision_guard]" in (logs / "suite.log").read_text(errors="replace")
                             and "started from" in (logs / "suite.log").read_text(errors="replace"), 60.0, 0.1)
        assert started, (logs / "suite.log").read_text() if (logs / "suite.log").exists() else "no suite log"
        time.sleep(4.0)  # the player starts (after 1 s and its subscribers) and commands flow
        children = _children_of(proc.pid)
        assert len(children) == 2 and proc.poll() is None, "the puppeteer should run its suite and recorder"
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        try:
            out, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            signals = "".join(line for line in open(f"/proc/{proc.pid}/status") if line.startswith("Sig"))
            spy = shutil.which("py-spy")  # where installed: where the main thread is stuck
            stack = subprocess.run([spy, "dump", "--pid", str(proc.pid)], check=False, capture_output=True, text=True,
                                   timeout=30).stdout if spy else "(no py-spy for a stack)"
            proc.kill()
            out, _ = proc.communicate(timeout=10)
            logs_text = {f.name: f.read_text(errors="replace")[-3000:] for f in sorted(logs.glob("*.log"))}
            pytest.fail(f"the puppeteer did not stop within 30 s of Ctrl-C; its output:\n{out}\n{signals}\n{stack}\n"
                        f"logs: {logs_text}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    assert proc.returncode == 0, out
    data = json.loads(out.strip().splitlines()[-1])
    assert data["in_process"] and set(data["exit_codes"]) == {"recorder", "suite"} and data["reason"] == "interrupted"
    assert all(code is not None for code in data["exit_codes"].values())
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in children), "children outlived the puppeteer"
    assert (bag / "metadata.yaml").is_file()  # closed cleanly
    counts = {t.topic: t.count for t in bag_info(bag).topics}
    assert counts["/joint_commands"] > 0 and counts["/mocap/skeleton"] > 0
    names, times, positions, _ = read_joint_state_bag(bag, "/joint_commands")
    assert len(names) == 13 and positions.shape == (len(times), 13)


def test_demo_stops_its_node_processes_on_sigterm_with_sigint_ignored(tmp_path, tiny_model):
    """`lwl2 demo` started as a background job (SIGINT ignored) and stopped by SIGTERM while its nodes run:
    it stops every node process, says so and exits with 130 (no report of a cut-off run)."""
    out_dir = tmp_path / "demo"
    argv = ["-m", "lwl2_ros.cli.main", "demo", "--out", str(out_dir), "--loops", "5", "--no-gif",
            "--model", str(tiny_model("theo"))]
    proc = subprocess.Popen([sys.executable, "-c", IGNORING_SIGINT, *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    log = out_dir / "logs" / "collision_guard.log"
    try:
        started = wait_until(lambda: log.is_file() and "guarding" in log.read_text(errors="replace"), 90.0, 0.1)
        assert started, "the demo's collision guard did not start"
        time.sleep(1.0)
        children = _children_of(proc.pid)
        assert len(children) >= 5 and proc.poll() is None, "the demo should run its node processes"
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    assert proc.returncode == 130, out
    assert "interrupted (SIGTERM)" in out and not (out_dir / "report.md").exists()
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in children), "node processes outlived the demo"


def test_bench_verdict_needs_an_undisturbed_baseline():
    """A relay chain that lost frames, or a probe that fell behind its schedule while the baseline ran, gives
    no verdict (the ratios then compare against a stalled machine); otherwise the three conditions decide."""
    from lwl2_ros.cli.bench_pipeline import verdict

    good = {"rate_hz": 240.0, "lost": 0, "relay_lost": 0, "p50_ratio": 1.3, "p99_ratio": 1.8,
            "send_late_p99_ms": {"nodes": 1.5, "relay": 0.4}}
    assert verdict(good) == (True, True, "target met")
    assert verdict({**good, "p50_ratio": 1.6})[:2] == (True, False)
    assert verdict({**good, "p99_ratio": 2.1})[:2] == (True, False)
    assert verdict({**good, "lost": 1})[:2] == (True, False)
    ok, met, why = verdict({**good, "relay_lost": 47, "p50_ratio": 0.5, "p99_ratio": 0.2})
    assert (ok, met) == (False, False) and "lost 47" in why
    ok, met, why = verdict({**good, "send_late_p99_ms": {"nodes": 1.0, "relay": 10.6}})
    assert (ok, met) == (False, False) and "10.6 ms late" in why
    assert verdict({**good, "relay_lost": None, "p50_ratio": None})[:2] == (False, False)
