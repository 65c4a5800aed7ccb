"""A real `colcon build` (no --symlink-install) of this package into a temporary workspace: every console script
of the install space, started after sourcing `install/setup.bash` with `--ros-args` and no environment variables
of ours, finds its robot, its config and its models there (not in the source tree)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lwl2_ros.cli.processes import package_root

CHAIN = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim", "robot_driver")


@pytest.fixture(scope="module")
def install(tmp_path_factory) -> Path:
    """`colcon build --packages-select lwl2_ros` of a copy of the committed tree; the workspace's install/."""
    colcon = Path(sys.executable).parent / "colcon"
    assert colcon.is_file(), "colcon is a dev requirement (requirements-dev.txt)"
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "lwl2_ros"
    subprocess.run(["git", "clone", "-q", "--no-hardlinks", str(package_root()), str(src)], check=True, timeout=120)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LWL2_", "AMENT_", "COLCON_"))}
    env["PATH"] = f"{colcon.parent}{os.pathsep}{env.get('PATH', '')}"
    done = subprocess.run([str(colcon), "build", "--packages-select", "lwl2_ros"], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=840, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return ws / "install"


def sourced(install: Path, command: str) -> list[str]:
    """`command` in bash after sourcing the workspace, from a folder outside the source tree, with none of our
    variables and not the source tree on the path (the ROS domain and DDS profile of the caller stay)."""
    ours = [name for name in os.environ if name.startswith(("LWL2_", "AMENT_", "PYTHONPATH"))] or ["LWL2_MODELS"]
    return ["bash", "-c", f"unset {' '.join(ours)}; source {install / 'setup.bash'} && cd {install.parent} && "
                          f"exec {command}"]


def test_the_install_space_has_the_data_and_the_cli_finds_the_robots_there(install):
    share = install / "lwl2_ros" / "share" / "lwl2_ros"
    for path in ("models/theo/robot.yaml", "models/theo/lwl2/manifest.json", "config/theo.yaml",
                 "config/fastdds_loopback.xml", "launch/sim.launch.py"):
        assert (share / path).is_file(), path
    lwl2 = install / "lwl2_ros" / "lib" / "lwl2_ros" / "lwl2"
    for command in (f"{lwl2} robots theo coman", f"{lwl2} check --robot theo",
                    "python -c 'import lwl2_ros, lwl2_ros.core.robot.robot_spec as r; "
                    "print(lwl2_ros.__file__); print(r.available_robots())'"):
        done = subprocess.run(sourced(install, command), capture_output=True, text=True,
                              timeout=180, check=False)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert str(install) in done.stdout.splitlines()[0], "imported the source tree, not the install space"
    assert "'coman'" in done.stdout and "'theo'" in done.stdout


def wait_until_up(process_group, observer, wanted: set[str], graph_names: set[str], since: float) -> None:
    """Until every node of `wanted` reported on /diagnostics (since `since`) and `graph_names` are in the graph;
    fails at once when a process exits."""
    deadline = time.monotonic() + 240
    reported: set[str] = set()
    while time.monotonic() < deadline:
        reported = {name for _, name, *_ in observer.diagnostics(since)}
        dead = [c.name for c in process_group.children.values() if not c.alive()]
        assert not dead, f"exited: {dead}\n" + "\n".join(process_group.get(n).tail(30) for n in dead)
        if wanted <= reported and graph_names <= set(observer.node.get_node_names()):
            return
        time.sleep(0.5)
    pytest.fail(f"not all nodes came up: reported {sorted(reported)}, graph {observer.node.get_node_names()}")


def stopped_cleanly(process_group) -> None:
    """SIGINT every child: each exits 0, and no log says a robot was not found."""
    process_group.stop_all()
    for name, child in process_group.children.items():
        log = child.tail(200)
        assert "unknown robot" not in log and "RobotNotFoundError" not in log, log
        assert child.returncode == 0, f"{name} exited {child.returncode}:\n{log}"


def test_every_console_script_starts_from_the_install_space_with_ros_args(install, process_group, domain_id,
                                                                         tmp_path):
    from e2e_harness import Observer

    scripts = install / "lwl2_ros" / "lib" / "lwl2_ros"
    config = install / "lwl2_ros" / "share" / "lwl2_ros" / "config" / "theo.yaml"
    extra = {"recorder": f"-p output:={tmp_path / 'bag'}"}
    observer = Observer(domain_id, topics=())
    try:
        since = time.time()
        for node in (*CHAIN, "relay", "recorder"):
            process_group.start(node, sourced(install, f"{scripts / node} --ros-args --params-file {config} "
                                                       f"{extra.get(node, '')}"))
        wait_until_up(process_group, observer, {f"lwl2_ros/{n}" for n in CHAIN}, {"relay", "recorder"}, since)
        stopped_cleanly(process_group)
        process_group.children.clear()
        since = time.time()
        suite = CHAIN[:-1]
        process_group.start("suite", sourced(install, f"{scripts / 'suite'} --nodes {','.join(suite)} --ros-args "
                                                      f"--params-file {config}"))
        wait_until_up(process_group, observer, {f"lwl2_ros/{n}" for n in suite}, set(suite), since)
        stopped_cleanly(process_group)
    finally:
        observer.close()
