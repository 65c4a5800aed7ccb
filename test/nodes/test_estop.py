"""The e-stop latch (`nodes/estop.py`) in rclpy: a running chain (transition_planner → collision_guard →
robot_driver, fed by a target stream, the driver's output echoed back as the hardware's joint states) stops at
the guard and at the driver at once however the e-stop is sent (a volatile publisher as `ros2 topic pub`, a
transient-local one, a best-effort one, the service); the release alone restarts nothing; a re-arm is refused
while the e-stop is asserted; after the re-arm nothing moves until a new target, then the motion ramps from
the held pose. A node started after an e-stop latches from `/lwl2/estop_state`; a node process (the C++
EventsExecutor) serves the same topics and services."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import PublishLog, diagnostics_text
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger

from lwl2_ros.nodes.collision_guard import CollisionGuard
from lwl2_ros.nodes.robot_driver import RobotDriver
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS
from lwl2_ros.nodes.transition_planner import TransitionPlanner

ROOT = Path(__file__).resolve().parents[2]
HW_COMMAND, HW_STATES = "/test/hw_command", "/test/hw_states"
STATE_READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=16, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""A late subscriber of /lwl2/estop_state."""


def qos(reliability: ReliabilityPolicy, durability: DurabilityPolicy) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=reliability, durability=durability)


PUBLISHERS = {  # the e-stop publishers a user may have
    "volatile": qos(ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),  # ros2 topic pub, most code
    "transient_local": LATCHED_QOS,
    "best_effort": qos(ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
}


def call(ros, node_name: str, service: str, timeout: float = 5.0) -> Trigger.Response:
    """Call `/<node_name>/<service>` (std_srvs/Trigger) from the probe, spinning until the answer."""
    client = ros.probe.create_client(Trigger, f"/{node_name}/{service}")
    assert ros.spin_until(client.service_is_ready, timeout), f"/{node_name}/{service} is not there"
    future = client.call_async(Trigger.Request())
    assert ros.spin_until(future.done, timeout)
    ros.probe.destroy_client(client)
    return future.result()


def moving(entries) -> list[float]:
    """Publish times of the commands that differ from the one before (positions of a logged JointState stream)."""
    out = []
    for (_, a, _), (t, b, _) in zip(entries, entries[1:]):
        if np.any(np.abs(np.array(b.position) - np.array(a.position)) > 1e-12):
            out.append(t)
    return out


class Chain:
    """planner → guard → driver in one executor; the probe plays the robot (echoes the driver's output as its
    joint states) and the mocap side (a slow swing of both arms as targets at 50 Hz while `streaming`)."""

    def __init__(self, ros):
        self.ros = ros
        self.planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none", diagnostics_period_s=0.2)
        self.guard = ros.make(CollisionGuard, robot="theo", diagnostics_period_s=0.2)
        self.driver = ros.make(RobotDriver, robot="theo", output_topic=HW_COMMAND, state_topic=HW_STATES,
                               watchdog_s=0.5, diagnostics_period_s=0.2)
        self.nodes = (self.planner, self.guard, self.driver)
        self.kin = self.planner.models.kin
        self.period = self.planner.period
        self.guard_log = PublishLog(self.guard.pub)
        self.guard.pub = self.guard_log
        self.driver_log = PublishLog(self.driver.pub)
        self.driver.pub = self.driver_log
        self.latched_at: dict[str, float] = {}  # node name → when its latch closed (monotonic)
        for node in self.nodes:
            if hasattr(node, "latch"):
                node.latch.on_change = self._timed(node.get_name(), node.latch.on_change)
        self.diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
        self.hw_pose = self.swing(0.0)
        self.hw_pub = ros.publisher(JointState, HW_STATES)
        ros.probe.create_subscription(JointState, HW_COMMAND, self._on_hw_command, 10)
        ros.probe.create_timer(0.01, lambda: self.hw_pub.publish(self.planner.joints.msg(self.hw_pose)))
        self.target_pub = ros.publisher(JointState, "/lwl2/target")
        self.streaming, self.t0 = False, time.monotonic()
        ros.probe.create_timer(0.02, self._on_target_timer)

    def _timed(self, name: str, hook):
        """The latch hook of node `name`, noting when the latch closes."""
        def timed(on: bool) -> None:
            if on:
                self.latched_at[name] = time.monotonic()
            hook(on)
        return timed

    def swing(self, t: float) -> np.ndarray:
        q = self.kin.neutral().copy()
        s = 0.4 * np.sin(np.pi * t)  # at most 1.3 rad/s
        q[[0, 1, 7]] = [0.5 * s, -0.4 + s, 0.4 - s]
        return q

    def _on_hw_command(self, msg: JointState) -> None:
        self.hw_pose = np.array(msg.position)

    def _on_target_timer(self) -> None:
        if self.streaming:
            q = self.swing(time.monotonic() - self.t0)
            self.target_pub.publish(self.planner.joints.msg(q, stamp=self.planner.get_clock().now().to_msg()))

    def latched(self) -> bool:
        return all(node.estop for node in self.nodes)

    def released(self) -> bool:
        return not any(node.estop for node in self.nodes)

    def run_until_moving(self) -> None:
        self.streaming = True
        n_guard, n_driver = len(self.guard_log.log), len(self.driver_log.log)
        assert self.ros.spin_until(lambda: len(moving(self.guard_log.log[n_guard:])) > 20
                                   and len(moving(self.driver_log.log[n_driver:])) > 20, timeout=15.0), \
            diagnostics_text(self.diags)[-2000:]


def assert_ramped(entries, kin, period: float, start: np.ndarray) -> None:
    """The stream starts at `start` and no step exceeds the velocity limit over one control period."""
    q = np.vstack([start, np.array([e[1].position for e in entries])])
    steps = np.abs(np.diff(q, axis=0))
    assert np.all(steps <= kin.velocity_limit * period + 1e-9), steps.max()


@pytest.mark.parametrize("way", ["volatile", "transient_local", "best_effort", "service"])
def test_estop_by_every_way_stops_the_chain_until_a_rearm(ros, way):
    chain = Chain(ros)
    kin, period = chain.kin, chain.period
    estop = ros.publisher(Bool, "/lwl2/estop", PUBLISHERS.get(way, PUBLISHERS["volatile"]))
    rearm = ros.publisher(Empty, "/lwl2/rearm", PUBLISHERS.get(way, PUBLISHERS["volatile"]))
    if way != "service":
        assert ros.wait_matched(estop, 3)  # every node
    chain.run_until_moving()

    t_estop = time.monotonic()
    if way == "service":
        answer = call(ros, "collision_guard", "estop")  # the guard's; the others latch from /lwl2/estop_state
        assert answer.success and answer.message == "e-stop latched"
    else:
        estop.publish(Bool(data=True))
    assert ros.spin_until(chain.latched, timeout=3.0)
    for node in chain.nodes:
        chain.latched_at.setdefault(node.get_name(), time.monotonic())  # (an upper bound, without the hook)
    ros.spin_for(1.0)  # the targets keep coming
    for name, log in (("collision_guard", chain.guard_log.log), ("robot_driver", chain.driver_log.log)):
        t_latch = chain.latched_at[name]
        last = max(moving([e for e in log if e[0] <= t_latch + 1.0]), default=t_estop)
        print(f"{way}: {name} latched {(t_latch - t_estop) * 1e3:.1f} ms after the e-stop was sent, its last "
              f"moving command {(last - t_estop) * 1e3:.1f} ms after it")
        assert last <= t_latch  # nothing moved once the node had the e-stop: within one period of it (at once)
        assert len([e for e in log if e[0] > t_latch]) > 50  # it holds, every control period
    held_guard = np.array(chain.guard_log.log[-1][1].position)
    held_driver = np.array(chain.driver_log.log[-1][1].position)

    if way != "service":  # asserted: a re-arm is refused, by the service and by the topic
        assert ros.wait_matched(rearm, 3)
        answer = call(ros, "collision_guard", "rearm")
        assert not answer.success and "still asserted" in answer.message
        rearm.publish(Empty())
        ros.spin_for(0.3)
        assert chain.latched() and all(node.latch.refused >= 1 for node in chain.nodes)
        assert "re-arm" in diagnostics_text(chain.diags) and "refused" in diagnostics_text(chain.diags)
    (estop if way != "service" else ros.publisher(Bool, "/lwl2/estop", PUBLISHERS["volatile"])).publish(
        Bool(data=False))  # released: still latched
    ros.spin_for(1.0)
    assert chain.latched()
    for name, log in (("collision_guard", chain.guard_log.log), ("robot_driver", chain.driver_log.log)):
        assert not [t for t in moving(log) if t > chain.latched_at[name]]  # nothing moved since its latch

    chain.streaming = False  # the mocap is gone: after the re-arm nothing may move
    ros.spin_for(0.2)
    if way in ("transient_local", "service"):
        answer = call(ros, "robot_driver", "rearm")  # re-arms the driver, which re-arms the others
        assert answer.success and "/lwl2/rearm sent" in answer.message
    else:
        rearm.publish(Empty())
    assert ros.spin_until(chain.released, timeout=3.0)
    n_guard, n_driver = len(chain.guard_log.log), len(chain.driver_log.log)
    ros.spin_for(0.5)
    # nothing moves: the driver keeps its output; the guard's commands are its own held one (where the planner
    # and the guard go on from) or the robot's pose (the driver's held output: they differ by the commands the
    # driver dropped under the e-stop, at most a step)
    assert len(chain.guard_log.log) > n_guard + 20 and len(chain.driver_log.log) > n_driver + 20  # holds go on
    assert not moving(chain.driver_log.log[n_driver - 1:])
    after = [np.array(e[1].position) for e in chain.guard_log.log[n_guard:]]
    assert all(np.array_equal(q, held_driver) or np.array_equal(q, held_guard) for q in after)
    assert np.array_equal(after[-1], held_guard) and np.max(np.abs(held_guard - held_driver)) <= \
        np.max(kin.velocity_limit * period) + 1e-9

    chain.t0 -= 0.5  # the swing goes on from elsewhere: a new target away from the held pose
    n_guard, n_driver = len(chain.guard_log.log), len(chain.driver_log.log)
    chain.run_until_moving()
    assert_ramped(chain.guard_log.log[n_guard:], kin, period, held_guard)
    assert_ramped(chain.driver_log.log[n_driver:], kin, period, held_driver)
    checker = chain.guard.models.checker
    assert all(checker.is_feasible(np.array(e[1].position)) for e in chain.guard_log.log)


def test_a_node_started_after_an_estop_latches_from_the_estop_state(ros):
    """The planner is e-stopped through its service; a guard started afterwards latches from the planner's
    state on `/lwl2/estop_state`, and also from a latched `/lwl2/estop` publisher's last `true`, which its
    volatile subscriptions cannot receive. After the re-arm, a node started later is not latched."""
    planner = ros.make(TransitionPlanner, robot="theo", pose_graph="none")
    states = ros.collect(Bool, "/lwl2/estop_state", STATE_READER_QOS)
    assert ros.spin_until(lambda: states and not states[-1].data)  # published at start
    answer = call(ros, "transition_planner", "estop")
    assert answer.success and planner.estop
    assert ros.spin_until(lambda: states[-1].data)
    again = call(ros, "transition_planner", "estop")
    assert again.success and "already latched" in again.message
    guard = ros.make(CollisionGuard, robot="theo")
    assert ros.spin_until(lambda: guard.estop, timeout=5.0)
    assert "estop_state" in guard.latch.why and not guard.latch.asserted
    answer = call(ros, "collision_guard", "rearm")
    assert answer.success
    assert ros.spin_until(lambda: not planner.estop and not guard.estop)
    ros.spin_for(0.3)
    driver = ros.make(RobotDriver, robot="theo", output_topic=HW_COMMAND, state_topic=HW_STATES)
    ros.spin_for(1.0)
    assert not driver.estop and not planner.estop and not guard.estop


def test_a_node_process_obeys_every_way(tmp_path):
    """A collision_guard process (the C++ EventsExecutor): a best-effort e-stop latches it; `/lwl2/estop_state`
    says so to a late subscriber; its `~/rearm` is refused while asserted and re-arms after the release; its
    `~/estop` latches again."""
    import rclpy
    from node_harness import Harness
    from rclpy.context import Context

    log = tmp_path / "guard.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "lwl2_ros.nodes.collision_guard", "--ros-args", "-p",
                                 "robot:=theo"], cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT, env=dict(os.environ))
    context = Context()
    rclpy.init(context=context)
    ros = Harness(context)
    try:
        estop = ros.publisher(Bool, "/lwl2/estop", PUBLISHERS["best_effort"])
        assert ros.spin_until(lambda: estop.get_subscription_count() >= 1, timeout=60.0), log.read_text()
        def latched() -> bool:  # (best effort: sent again until it arrives, as `ros2 topic pub` repeats it)
            estop.publish(Bool(data=True))
            ros.spin_for(0.1)
            return "e-stop latched (/lwl2/estop true)" in log.read_text()
        assert ros.spin_until(latched, 10.0), log.read_text()
        states = ros.collect(Bool, "/lwl2/estop_state", STATE_READER_QOS)  # a late joiner
        assert ros.spin_until(lambda: states and states[-1].data, timeout=10.0)
        answer = call(ros, "collision_guard", "rearm", timeout=10.0)
        assert not answer.success and "still asserted" in answer.message
        def released() -> bool:
            estop.publish(Bool(data=False))
            ros.spin_for(0.1)
            return "e-stop released" in log.read_text()
        assert ros.spin_until(released, 10.0), log.read_text()
        answer = call(ros, "collision_guard", "rearm", timeout=10.0)
        assert answer.success, answer.message
        assert ros.spin_until(lambda: not states[-1].data, timeout=10.0)
        answer = call(ros, "collision_guard", "estop", timeout=10.0)
        assert answer.success and answer.message == "e-stop latched"
        assert ros.spin_until(lambda: states[-1].data, timeout=10.0)
        assert proc.poll() is None and "Traceback" not in log.read_text()
    finally:
        ros.close()
        rclpy.try_shutdown(context=context)
        proc.terminate()
        try:
            proc.wait(timeout=15.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5.0)


@pytest.mark.parametrize("way", ["volatile", "transient_local", "best_effort"])
def test_the_global_estop_latches_every_namespace_and_each_is_rearmed_on_its_own(ros, way):
    """`/lwl2/estop_all` from a publisher of any QoS latches the nodes of the root namespace and of `/theo_a`; a
    re-arm is refused while it is asserted (naming it); after its release a re-arm reaches one namespace only."""
    root = ros.make(CollisionGuard, robot="theo")
    planner = ros.make(TransitionPlanner, remaps={"__ns": "/theo_a"}, robot="theo", pose_graph="none")
    guard = ros.make(CollisionGuard, remaps={"__ns": "/theo_a"}, robot="theo")
    theo_a = (planner, guard)
    estop_all = ros.publisher(Bool, "/lwl2/estop_all", PUBLISHERS[way])
    assert ros.wait_matched(estop_all, 3)
    assert guard.latch.estop_topic == "/theo_a/lwl2/estop" and root.latch.estop_topic == "/lwl2/estop"

    def sent_until(value: bool, done) -> bool:  # (best effort: sent again until it arrives)
        def check() -> bool:
            estop_all.publish(Bool(data=value))
            ros.spin_for(0.05)
            return done()
        return ros.spin_until(check, 5.0)

    assert sent_until(True, lambda: root.estop and all(n.estop for n in theo_a))
    assert all("/lwl2/estop_all true" in n.latch.why or "estop_state" in n.latch.why for n in (root, *theo_a))
    answer = call(ros, "theo_a/collision_guard", "rearm")
    assert not answer.success and "still asserted (the last /lwl2/estop_all was true)" in answer.message
    assert sent_until(False, lambda: not any(n.latch.asserted for n in (root, *theo_a)))
    assert root.estop and all(n.estop for n in theo_a)  # released: still latched
    rearm = ros.publisher(Empty, "/theo_a/lwl2/rearm", PUBLISHERS["volatile"])  # the robot in /theo_a only
    assert ros.wait_matched(rearm, 2)
    rearm.publish(Empty())
    assert ros.spin_until(lambda: not any(n.estop for n in theo_a), 3.0)
    ros.spin_for(0.3)
    assert root.estop
    answer = call(ros, "collision_guard", "rearm")
    assert answer.success and "/lwl2/rearm sent" in answer.message and not root.estop
    ros.spin_for(0.3)
    assert not any(n.estop for n in (root, *theo_a))


def test_a_namespaced_estop_stops_its_namespace_only(ros):
    """`/theo_a/lwl2/estop` latches the nodes of `/theo_a` (the planner by it, a late guard there by
    `/theo_a/lwl2/estop_state`), not those of the root or of `/coman_b`; the root's `/lwl2/estop` does not reach
    `/theo_a`; the services are `/theo_a/<node>/estop` and `/theo_a/<node>/rearm`, refused while asserted."""
    planner = ros.make(TransitionPlanner, remaps={"__ns": "/theo_a"}, robot="theo", pose_graph="none")
    other = ros.make(CollisionGuard, remaps={"__ns": "/coman_b"}, robot="coman")
    root = ros.make(CollisionGuard, robot="theo")
    estop = ros.publisher(Bool, "/theo_a/lwl2/estop", PUBLISHERS["volatile"])
    root_estop = ros.publisher(Bool, "/lwl2/estop", PUBLISHERS["volatile"])
    assert ros.wait_matched(estop, 1) and ros.wait_matched(root_estop, 1)
    root_estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: root.estop, 3.0)
    ros.spin_for(0.3)
    assert not planner.estop and not other.estop
    root_estop.publish(Bool(data=False))
    assert ros.spin_until(lambda: not root.latch.asserted, 3.0) and call(ros, "collision_guard", "rearm").success

    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: planner.estop, 3.0)
    assert planner.latch.why == "/theo_a/lwl2/estop true"
    guard = ros.make(CollisionGuard, remaps={"__ns": "/theo_a"}, robot="theo")  # a late joiner in /theo_a
    assert ros.spin_until(lambda: guard.estop, 5.0)
    assert guard.latch.why == "another node's e-stop on /theo_a/lwl2/estop_state"
    ros.spin_for(0.3)
    assert not root.estop and not other.estop
    answer = call(ros, "theo_a/transition_planner", "rearm")  # (the planner had the e-stop itself: asserted)
    assert not answer.success and "the last /theo_a/lwl2/estop was true" in answer.message
    estop.publish(Bool(data=False))
    assert ros.spin_until(lambda: not planner.latch.asserted and not guard.latch.asserted, 3.0)
    answer = call(ros, "theo_a/collision_guard", "rearm")
    assert answer.success and "/theo_a/lwl2/rearm sent" in answer.message
    assert ros.spin_until(lambda: not planner.estop and not guard.estop, 3.0)
    answer = call(ros, "coman_b/collision_guard", "estop")
    assert answer.success and other.estop
    ros.spin_for(0.3)
    assert not planner.estop and not guard.estop and not root.estop
