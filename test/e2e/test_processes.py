"""ProcessGroup: logs, environment, restart, and the SIGINT → SIGTERM → SIGKILL escalation without orphans."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

import pytest

from lwl2_ros.cli.processes import ProcessError, ProcessGroup, fastdds_profile, node_argv, param_value

STUBBORN = textwrap.dedent("""
    import signal, subprocess, sys, time
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    grandchild = subprocess.Popen([sys.executable, "-c", "import signal, time; "
                                   "signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(60)"])
    print("grandchild", grandchild.pid, flush=True)
    time.sleep(60)
""")


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # a zombie (exited, not yet reaped by its parent) counts as gone
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


def _wait_gone(pid: int, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if _gone(pid):
            return True
        time.sleep(0.02)
    return _gone(pid)


def test_environment_and_logs(tmp_path):
    with ProcessGroup(tmp_path / "logs", domain_id=42) as group:
        group.start("env", [sys.executable, "-c", "import os; print(os.environ['ROS_DOMAIN_ID'], "
                            "os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'])"])
        assert group.wait("env", 10) == 0
        assert group.get("env").log().split() == ["42", str(fastdds_profile())]
        with pytest.raises(ProcessError, match="exited with code 0"):
            group.check_alive()
    assert fastdds_profile().is_file()


def test_sigint_is_enough_for_a_polite_child(tmp_path):
    with ProcessGroup(tmp_path) as group:
        group.start("polite", [sys.executable, "-c", "import time\nprint('up', flush=True)\ntime.sleep(60)"])
        assert group.wait_for_log("polite", "up", 10)
        group.stop("polite")
        assert group.get("polite").stopped_by == "SIGINT" and group.get("polite").returncode != 0


def test_stubborn_child_and_grandchild_are_killed(tmp_path):
    group = ProcessGroup(tmp_path, stop_waits_s=(0.3, 0.3, 3.0))
    child = group.start("stubborn", [sys.executable, "-c", STUBBORN])
    found = group.wait_for_log("stubborn", r"grandchild (\d+)", 10)
    assert found, group.get("stubborn").log()
    grandchild = int(found.group(1))
    time.sleep(0.2)  # let the child install its handlers (it printed after doing so)
    t0 = time.monotonic()
    codes = group.stop_all()
    assert time.monotonic() - t0 < 3.0
    assert child.stopped_by == "SIGKILL" and codes["stubborn"] == -9
    assert _wait_gone(grandchild), "the grandchild survived its group"


def test_children_die_with_a_killed_parent(tmp_path):
    script = textwrap.dedent(f"""
        import sys, time
        from lwl2_ros.cli.processes import ProcessGroup
        g = ProcessGroup({str(tmp_path)!r})
        c = g.start("sleeper", [sys.executable, "-c", "import time; time.sleep(60)"])
        print(c.pid, flush=True)
        time.sleep(60)
    """)
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(parent.stdout.readline())
        parent.kill()
        parent.wait(5)
        assert _wait_gone(pid), "the child outlived its SIGKILLed parent"
    finally:
        parent.kill()


def test_restart_appends_to_the_log_and_names_are_checked(tmp_path):
    with ProcessGroup(tmp_path) as group:
        group.start("once", [sys.executable, "-c", "print('hello', flush=True)"])
        assert group.wait("once", 10) == 0
        group.restart("once")
        assert group.wait("once", 10) == 0
        assert group.get("once").log().count("hello") == 2
        group.start("long", [sys.executable, "-c", "import time; time.sleep(30)"])
        with pytest.raises(ProcessError, match="running already"):
            group.start("long", [sys.executable, "-c", "pass"])
        with pytest.raises(ProcessError, match="process name"):
            group.start("bad name", [sys.executable])
    assert not group.alive("long")


def test_node_argv_quotes_parameters():
    argv = node_argv("retargeter", {"robot": "theo", "k": 3, "x": 1.0, "on": True, "empty": "", "num": "10",
                                    "names": ["a", "b"], "path": "/a:b"}, params_file="/p.yaml")
    assert argv[1:4] == ["-m", "lwl2_ros.nodes.retargeter", "--ros-args"]
    assert argv[4:6] == ["--params-file", "/p.yaml"]
    assert "robot:=theo" in argv and "k:=3" in argv and "x:=1.0" in argv and "on:=true" in argv
    assert "empty:=''" in argv and "num:='10'" in argv and "names:=[a, b]" in argv and "path:='/a:b'" in argv
    assert param_value(["x y", "1"]) == "[x y, '1']"
    with pytest.raises(ProcessError):
        node_argv("../evil")
