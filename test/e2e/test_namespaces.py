"""Two robots side by side: Theo's chain in `/theo_a` and COMAN's in `/coman_b`, each `lwl2 puppeteer --namespace`
(mocap_player → retargeter → transition_planner → collision_guard → pybullet_sim, one process per node) on one
random ROS domain, one looping clip each for `--seconds`.

No crosstalk: each namespace's `joint_commands` carry only its own robot's joints and move; nothing is published
outside the two namespaces but the global topics (`/diagnostics`, `/clock`, `/lwl2/estop_all`, ROS's own); the
e-stop of `/theo_a` stops Theo only, and its re-arm restarts Theo only; `/lwl2/estop_all` stops both, a re-arm
is refused while it is asserted, and after its release each robot is re-armed on its own. Every process ends by
itself: each puppeteer stops its chain after `--seconds` and exits with 0, within a bounded time.

The tests run in file order on the one pair of chains (module fixture), each first waiting for what it needs.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from e2e_harness import Observer, wait_until

from lwl2_ros.cli.processes import random_domain_id

ROBOTS = {"/theo_a": "theo", "/coman_b": "coman"}
SECONDS = 35.0  # each chain's run once ready: the e-stop phases below take about 10 s on two cores
GLOBAL_TOPICS = {"/diagnostics", "/clock", "/lwl2/estop_all", "/rosout", "/parameter_events"}
ROOT_STREAMS = ("/joint_commands", "/joint_states", "/lwl2/target", "/lwl2/planned", "/lwl2/guard_hold")


class Chains:
    """The two puppeteer processes, their outputs and logs, and an observer (in `/theo_a`: its own e-stop
    publisher is Theo's) that records both namespaces' commands and the root namespace's streams."""

    def __init__(self, root: Path, domain: int, models: dict[str, Path]):
        self.root, self.domain = root, domain
        self.procs: dict[str, subprocess.Popen] = {}
        self.outputs: dict[str, Path] = {}
        self.ready_at: dict[str, float] = {}
        self.obs = Observer(domain, topics=ROOT_STREAMS, namespace="/theo_a")
        from geometry_msgs.msg import PoseArray

        self.obs.watch("/mocap/skeleton", PoseArray)
        for ns, robot in ROBOTS.items():
            self.obs.watch(f"{ns}/joint_commands")
            out = root / f"{robot}.out"
            argv = [sys.executable, "-m", "lwl2_ros.cli.main", "puppeteer", "--robot", robot, "--namespace", ns,
                    "--model", str(models[robot]), "--seconds", str(SECONDS), "--domain-id", str(domain),
                    "--log-dir", str(root / f"logs_{robot}"), "--startup-timeout", "150", "--json"]
            with open(out, "wb") as fh:
                self.procs[ns] = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=fh, stderr=subprocess.STDOUT)
            self.outputs[ns] = out

    def output(self, ns: str) -> str:
        return self.outputs[ns].read_text(errors="replace")

    def log(self, ns: str, node: str) -> str:
        path = self.root / f"logs_{ROBOTS[ns]}" / f"{node}.log"
        return path.read_text(errors="replace") if path.is_file() else ""

    def wait_ready(self, timeout_s: float) -> None:
        def ready() -> bool:
            for ns, proc in self.procs.items():
                if ns not in self.ready_at and "; started " in self.output(ns):
                    self.ready_at[ns] = time.monotonic()
                if proc.poll() is not None and ns not in self.ready_at:
                    raise AssertionError(f"the puppeteer of {ns} ended early:\n{self.output(ns)[-3000:]}")
            return len(self.ready_at) == len(self.procs)
        assert wait_until(ready, timeout_s, 0.2), "not ready: " + "; ".join(
            f"{ns}: {self.output(ns)[-800:]}" for ns in self.procs if ns not in self.ready_at)

    def moving(self, ns: str, since: float) -> bool:
        _, q, _ = self.obs.positions(f"{ns}/joint_commands", since)
        return len(q) > 5 and float(np.max(np.ptp(q, axis=0))) > 1e-3

    def still(self, ns: str, since: float) -> bool:
        """Commands keep coming from `since` on (the guard repeats the held one) and none of them moves."""
        n, ptp = self.motion(ns, since)
        return n > 10 and ptp < 1e-12

    def motion(self, ns: str, since: float) -> tuple[int, float]:
        """(commands, their largest range [rad]) on `ns`'s joint_commands from `since` on."""
        _, q, _ = self.obs.positions(f"{ns}/joint_commands", since)
        return len(q), float(np.max(np.ptp(q, axis=0))) if len(q) else 0.0

    def tails(self) -> str:
        out = []
        for ns, robot in ROBOTS.items():
            out.append(f"===== {ns} puppeteer =====\n{self.output(ns)[-1500:]}")
            for log in sorted((self.root / f"logs_{robot}").glob("*.log")):
                out.append(f"----- {ns} {log.name} -----\n" + "\n".join(log.read_text(errors='replace')
                                                                        .splitlines()[-12:]))
        return "\n".join(out)

    def close(self) -> None:
        self.obs.close()
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)


@pytest.fixture(scope="module")
def chains(tmp_path_factory, tiny_model):
    root = tmp_path_factory.mktemp("namespaces")
    models = {robot: tiny_model(robot) for robot in ROBOTS.values()}
    pair = Chains(root, random_domain_id(), models)
    try:
        pair.wait_ready(240.0)
        yield pair
    except BaseException:
        print(pair.tails())
        raise
    finally:
        pair.close()


NODES = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim")


def _log_sizes(chains: Chains) -> dict[tuple[str, str], int]:
    return {(ns, node): len(chains.log(ns, node)) for ns in ROBOTS for node in NODES}


def _latched_by(chains: Chains, ns: str, topic: str, since: dict[tuple[str, str], int]) -> bool:
    """Since `since` (`_log_sizes`): `topic` latched a node of `ns`, and its guard is latched (by it, or by that
    node's state on `lwl2/estop_state` when that came first)."""
    new = {node: chains.log(ns, node)[since[(ns, node)]:] for node in NODES}
    return "e-stop latched (" in new["collision_guard"] and any(f"e-stop latched ({topic} true)" in text
                                                                for text in new.values())


def _joint_names(robot: str) -> tuple[str, ...]:
    from lwl2_ros.core.robot.kinematics import RobotKinematics

    return tuple(RobotKinematics(robot).joint_names)


def test_each_namespace_carries_its_own_robot_and_nothing_leaks(chains):
    obs = chains.obs
    assert wait_until(lambda: all(chains.moving(ns, time.time() - 1.0) for ns in ROBOTS), 60.0), chains.tails()
    for ns, robot in ROBOTS.items():
        names = {tuple(m.name) for _, m in obs.get(f"{ns}/joint_commands")}
        assert names == {_joint_names(robot)}, f"{ns}: {names}"
    assert _joint_names("theo") != _joint_names("coman")  # (so the names tell the robots apart)
    for topic in (*ROOT_STREAMS, "/mocap/skeleton"):
        assert not obs.get(topic), f"{topic} got {len(obs.get(topic))} messages"
    graph = obs.topics()
    for ns in ROBOTS:  # the whole chain moved
        for topic in ("mocap/skeleton", "mocap/skeleton_info", "lwl2/target", "lwl2/planned", "joint_commands",
                      "joint_states", "robot_description", "lwl2/estop", "lwl2/rearm", "lwl2/estop_state",
                      "lwl2/capsules", "lwl2/guard_hold"):
            assert f"{ns}/{topic}" in graph, f"{ns}/{topic} not in the graph: {sorted(graph)}"
    outside = [t for t in graph if t not in GLOBAL_TOPICS and not t.startswith(tuple(f"{ns}/" for ns in ROBOTS))]
    published = {t: obs.node.count_publishers(t) for t in outside}
    assert not any(published.values()), f"published outside the namespaces: {published}"
    statuses = {name for _, name, *_ in obs.diagnostics()}
    for ns in ROBOTS:  # /diagnostics is shared: the status names say whose
        assert f"lwl2_ros{ns}/collision_guard" in statuses, sorted(statuses)


def test_an_estop_to_one_namespace_stops_only_that_chain(chains):
    obs = chains.obs
    assert wait_until(lambda: all(chains.moving(ns, time.time() - 1.0) for ns in ROBOTS), 20.0), chains.tails()
    since = _log_sizes(chains)
    t_e = obs.estop(True)  # the observer is in /theo_a: /theo_a/lwl2/estop, as `ros2 topic pub` sends it
    released = False
    try:
        assert wait_until(lambda: _latched_by(chains, "/theo_a", "/theo_a/lwl2/estop", since), 5.0)
        time.sleep(1.5)
        assert chains.still("/theo_a", t_e + 0.5), ("Theo moved", chains.motion("/theo_a", t_e + 0.5))
        assert chains.moving("/coman_b", t_e + 0.5), "COMAN stopped with Theo's e-stop"
        assert not any("e-stop latched" in chains.log("/coman_b", node) for node in NODES)
        answer = obs.trigger("/theo_a/collision_guard/rearm")
        assert not answer.success and "still asserted" in answer.message, answer.message
        obs.estop(False)
        released = True
    finally:
        if not released:
            obs.estop(False)
    time.sleep(0.3)
    answer = obs.trigger("/theo_a/collision_guard/rearm")
    assert answer.success and "/theo_a/lwl2/rearm sent" in answer.message, answer.message
    t_r = time.time()
    assert wait_until(lambda: chains.moving("/theo_a", t_r), 10.0), "Theo did not move again after its re-arm"


def test_the_global_estop_stops_both_and_each_is_rearmed_on_its_own(chains):
    obs = chains.obs
    assert wait_until(lambda: all(chains.moving(ns, time.time() - 1.0) for ns in ROBOTS), 20.0), chains.tails()
    since = _log_sizes(chains)
    t_e = obs.estop(True, "/lwl2/estop_all")
    released = False
    try:
        for ns in ROBOTS:
            assert wait_until(lambda ns=ns: _latched_by(chains, ns, "/lwl2/estop_all", since), 5.0), \
                chains.log(ns, "collision_guard")[-2000:]
        time.sleep(1.5)
        for ns in ROBOTS:
            assert chains.still(ns, t_e + 0.5), (ns, chains.motion(ns, t_e + 0.5))
        answer = obs.trigger("/coman_b/collision_guard/rearm")
        assert not answer.success and "/lwl2/estop_all" in answer.message, answer.message
        obs.estop(False, "/lwl2/estop_all")
        released = True
    finally:
        if not released:
            obs.estop(False, "/lwl2/estop_all")
    time.sleep(0.3)
    t_rel = time.time()
    answer = obs.trigger("/theo_a/collision_guard/rearm")  # Theo only
    assert answer.success, answer.message
    assert wait_until(lambda: chains.moving("/theo_a", t_rel), 10.0), "Theo did not move again after its re-arm"
    time.sleep(1.0)
    assert chains.still("/coman_b", t_rel), ("COMAN moved without its own re-arm", chains.motion("/coman_b", t_rel))
    answer = obs.trigger("/coman_b/collision_guard/rearm")
    assert answer.success, answer.message
    t_r = time.time()
    assert wait_until(lambda: chains.moving("/coman_b", t_r), 10.0), "COMAN did not move again after its re-arm"


def test_every_process_ends_by_itself(chains):
    for ns, proc in chains.procs.items():
        left = max(0.0, SECONDS - (time.monotonic() - chains.ready_at[ns]))
        try:
            proc.wait(timeout=left + 60.0)  # its run, then SIGINT → SIGTERM → SIGKILL of its nodes, bounded
        except subprocess.TimeoutExpired:
            pytest.fail(f"the puppeteer of {ns} did not end by itself:\n{chains.tails()}")
        out = chains.output(ns)
        assert proc.returncode == 0, out[-3000:]
        data = json.loads(out.strip().splitlines()[-1])
        assert data["namespace"] == ns and data["reason"].startswith(f"ran {SECONDS:g} s (from the first frame"), data
        assert set(data["exit_codes"]) == {"mocap_player", "retargeter", "transition_planner", "collision_guard",
                                           "pybullet_sim"}
        assert all(code is not None for code in data["exit_codes"].values()), data
    for topic in (*ROOT_STREAMS, "/mocap/skeleton"):
        assert not chains.obs.get(topic), f"{topic} got messages"
