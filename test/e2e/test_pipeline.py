"""The node suite end to end, one process per node, over loopback on a random domain.

One chain for the module (starting six processes costs seconds on two cores): a skeleton bag written here →
mocap_player → retargeter (a tiny trained model) → transition_planner → collision_guard → robot_driver →
pybullet_sim as the robot's hardware (`lwl2 puppeteer --sim-hardware`: it takes the driver's output and publishes
the measured joint states, which the driver relays to /joint_states: closed loop). The tests
run in file order on it and each first waits for the state it needs: safe commands from the bag, a
restarted retargeter picked up, e-stop (release, re-arm), a killed mocap source (hold, then ease to the safe
pose), a killed guard (driver watchdog).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from e2e_harness import Observer, wait_until

from lwl2_ros.cli.main import main as lwl2
from lwl2_ros.cli.processes import ProcessGroup, random_domain_id
from lwl2_ros.cli.puppeteer import SIM_HARDWARE_TOPICS, chain_parameters, start_chain

HW_TOPIC = SIM_HARDWARE_TOPICS["output_topic"]
NODES = ["mocap_player", "retargeter", "transition_planner", "collision_guard", "robot_driver"]


@pytest.fixture(scope="module")
def models_theo():
    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker

    kin = RobotKinematics("theo")
    caps = CapsuleModel(kin)
    return kin, FeasibilityChecker(kin, caps, CoalExactChecker(kin, caps.urdf), second_opinion=True)


@pytest.fixture(scope="module")
def chain(tmp_path_factory, tiny_model):
    """(ProcessGroup, Observer) of the running chain; everything is stopped after the module."""
    root = tmp_path_factory.mktemp("e2e_chain")
    bag = root / "punch_bag"
    assert lwl2(["bag", "from-mocap", "humanoid3d_punch", "-o", str(bag)]) == 0
    domain = random_domain_id()
    group = ProcessGroup(root / "logs", domain_id=domain, stop_waits_s=(3.0, 2.0, 2.0))
    observer = None
    try:
        observer = Observer(domain)
        per_node = chain_parameters(NODES, "theo", model=tiny_model("theo"), source=str(bag), loop=True,
                                    sim_hardware=True, extra={"robot_driver": {"watchdog_s": 0.15},
                                                              "mocap_player": {"wait_for_subscribers": 1}})
        # the "hardware" (started first by start_chain): PyBullet driven by the driver's output topic, publishing
        # the measured joint states on the driver's state_topic
        start_chain(group, NODES, per_node, "theo", ready_timeout_s=60.0)
        observer.watch(HW_TOPIC)
        yield group, observer
    except BaseException:
        for child in group.children.values():
            print(f"----- {child.name} (exit {child.returncode}) -----\n{child.tail(30)}")
        raise
    finally:
        if observer is not None:
            observer.close()
        group.stop_all()


def _moving(observer: Observer, topic: str, since: float) -> bool:
    _, q, _ = observer.positions(topic, since)
    return len(q) > 5 and float(np.max(np.ptp(q, axis=0))) > 1e-3


def _print_tails(group: ProcessGroup) -> None:
    for child in group.children.values():
        print(f"----- {child.name} (exit {child.returncode}) -----\n{child.tail(15)}")


def test_bag_in_safe_commands_out(chain, models_theo):
    group, obs = chain
    kin, checker = models_theo
    t0 = time.time()
    ok = wait_until(lambda: _moving(obs, "/joint_commands", t0) and len(obs.get("/joint_commands", t0)) > 150, 20.0)
    if not ok:
        _print_tails(group)
    assert ok, "no moving /joint_commands from the bag"
    msgs = obs.get("/joint_commands", t0)
    assert all(tuple(m.name) == kin.joint_names for _, m in msgs)
    times = np.array([t for t, _ in msgs])
    q = np.array([list(m.position) for _, m in msgs])
    for pose in q:  # every command: limits, capsules, exact geometry (coal and python-fcl)
        report = checker.check(pose)
        assert report.ok, report.reasons
    vel = np.array([list(m.velocity) for _, m in msgs])
    assert vel.shape == q.shape and np.all(np.abs(vel) <= kin.velocity_limit * (1 + 1e-6) + 1e-9)
    # steps over the real spacing of publication (at least one period: the planner emits at once on a new
    # target); the guard forwards at most one period's motion per command (max_step_periods = 1)
    period = kin.spec.control_period_s
    step = np.abs(np.diff(q, axis=0))
    allowed = kin.velocity_limit * np.maximum(np.diff(times), period)[:, None] + 1e-9
    assert np.all(step <= allowed)
    targets = obs.get("/lwl2/target", t0)
    assert len(targets) > 20  # the retargeter follows the bag (30 fps)


def test_restarted_retargeter_is_picked_up(chain):
    group, obs = chain
    assert wait_until(lambda: len(obs.get("/lwl2/target", time.time() - 0.5)) > 3, 10.0)
    group.stop("retargeter")
    t_stop = time.time()
    time.sleep(0.3)
    assert not obs.get("/lwl2/target", t_stop + 0.2), "targets while the retargeter was stopped"
    group.restart("retargeter")
    t_restart = time.time()
    ok = wait_until(lambda: len(obs.get("/lwl2/target", t_restart)) > 10, 30.0)
    if not ok:
        _print_tails(group)
    assert ok, "the restarted retargeter published no targets"
    last = obs.get("/lwl2/target", t_restart)[-1][0]
    assert wait_until(lambda: _moving(obs, "/joint_commands", last), 10.0), "the commands did not move again"


def test_estop_stops_motion_within_one_period(chain, models_theo):
    """An e-stop from a default (volatile) publisher stops the guard within one control period of reaching it
    and the driver's output; the release alone keeps it stopped; a re-arm is refused while it is asserted;
    after the release and the re-arm the motion comes back (the bag goes on)."""
    group, obs = chain
    kin, _ = models_theo
    period = kin.spec.control_period_s
    assert wait_until(lambda: _moving(obs, "/joint_commands", time.time() - 0.3), 15.0), "no motion to stop"
    log_from = len(group.get("collision_guard").log())
    t_e = obs.estop(True)
    released = False
    try:
        got = group.wait_for_log("collision_guard", r"\[(\d+\.\d+)\] \[collision_guard\]: e-stop latched", 5.0,
                                 since=log_from)
        assert got, "the guard did not log the e-stop"
        delivery = float(got.group(1)) - t_e  # publish → the guard's callback (DDS on loaded CPUs)
        time.sleep(1.0)
        times, q, _ = obs.positions("/joint_commands", t_e - 0.05)
        assert len(q) > 0 and times[-1] > t_e + 0.5, "no command after the e-stop (the guard repeats the held one)"
        moved = np.flatnonzero(np.any(np.abs(np.diff(q, axis=0)) > 1e-12, axis=1))
        stop_s = max(0.0, float(times[moved[-1] + 1] - t_e)) if moved.size else 0.0
        print(f"e-stop: reached the guard {delivery * 1e3:.1f} ms after it was published; the last changed "
              f"command was published {stop_s * 1e3:.1f} ms after it")
        if stop_s > delivery + period:
            print("changes [ms after the e-stop]:", [round((times[i + 1] - t_e) * 1e3, 1) for i in moved])
            _print_tails(group)
        # the guard forwards nothing once it has the e-stop: motion ends within one control period of it
        assert stop_s <= delivery + period, (f"a changed command was published {stop_s * 1e3:.0f} ms after the "
                                             f"e-stop, which reached the guard after {delivery * 1e3:.0f} ms")
        _, hw_q, _ = obs.positions(HW_TOPIC, t_e + delivery + period + 0.05)
        assert len(hw_q) > 10 and np.ptp(hw_q, axis=0).max() < 1e-12, "the driver's output moved under e-stop"
        answer = obs.trigger("/collision_guard/rearm")
        assert not answer.success and "still asserted" in answer.message, answer.message
        obs.estop(False)
        released = True
        t_rel = time.time()
        time.sleep(1.0)  # released, not re-armed: still stopped
        _, q, _ = obs.positions("/joint_commands", t_rel + 0.05)
        _, hw_q, _ = obs.positions(HW_TOPIC, t_rel + 0.05)
        assert len(q) > 10 and np.ptp(q, axis=0).max() < 1e-12, "the release alone restarted /joint_commands"
        assert len(hw_q) > 10 and np.ptp(hw_q, axis=0).max() < 1e-12, "the release alone restarted the driver"
    finally:
        if not released:
            obs.estop(False)
    answer = obs.trigger("/collision_guard/rearm")
    assert answer.success, answer.message
    t_r = time.time()
    assert wait_until(lambda: _moving(obs, "/joint_commands", t_r), 15.0), "no motion after the re-arm"
    _, q, _ = obs.positions(HW_TOPIC, t_r)
    assert np.all(np.abs(np.diff(q, axis=0)) <= kin.velocity_limit * period + 1e-9)  # ramped, no jump


def _still(obs: Observer, topic: str, since: float) -> bool:
    _, q, _ = obs.positions(topic, since)
    return len(q) > 10 and float(np.ptp(q, axis=0).max()) < 1e-9


def test_killed_mocap_source_holds_then_eases_to_the_safe_pose(chain, models_theo):
    """Mocap dropout: the planner holds (`dropout_s`), then after `ease_after_s` eases to the safe pose (the
    neutral pose) at `ease_velocity_scale` of the velocity limits and stays there."""
    group, obs = chain
    kin, checker = models_theo
    period = kin.spec.control_period_s
    group.signal("mocap_player", 9)
    assert group.wait("mocap_player", 5.0) is not None
    t_kill = time.time()
    # the planner brakes and holds: commands keep coming, unchanged
    held = wait_until(lambda: _still(obs, "/joint_commands", time.time() - 0.3), 8.0, 0.05)
    if not held:
        all_t, all_q, _ = obs.positions("/joint_commands", t_kill)
        steps = np.abs(np.diff(all_q, axis=0)).max(axis=1)
        print("since the kill [s] / largest joint step:", [(round(t - t_kill, 3), round(float(d), 4))
                                                            for t, d in zip(all_t[1:], steps) if d > 0][-40:])
        _print_tails(group)
    assert held, "the commands still move (or stopped coming) without a mocap source"
    t_held = time.time()
    safe = kin.neutral()

    def at_safe_pose() -> bool:
        _, q, _ = obs.positions("/joint_commands", time.time() - 0.3)
        return len(q) > 10 and bool(np.all(np.abs(q - safe) < 1e-9))

    assert wait_until(at_safe_pose, 10.0, 0.05), "the planner did not ease to the safe pose"
    times, q, _ = obs.positions("/joint_commands", t_held - 0.3)
    moved = np.flatnonzero(np.any(np.abs(np.diff(q, axis=0)) > 1e-12, axis=1))
    assert moved.size, "no easing motion"
    t_ease, t_safe = times[moved[0] + 1], times[moved[-1] + 1]
    print(f"killed mocap source: holding {t_held - t_kill:.2f} s after the kill, easing from "
          f"{t_ease - t_kill:.2f} s, at the safe pose {t_safe - t_kill:.2f} s")
    t_last = obs.get("/lwl2/target")[-1][0]  # the last target (its publication time)
    assert t_ease - t_last >= 0.1 + 2.0 - 0.005  # held for dropout_s + ease_after_s first
    assert np.all(np.abs(np.diff(q, axis=0)) <= 0.2 * kin.velocity_limit * period + 1e-9)  # at 0.2 of the limits
    assert all(checker.check(x).ok for x in q)
    assert not obs.get("/lwl2/target", t_kill + 0.2)


def test_killed_guard_trips_the_driver_watchdog(chain):
    group, obs = chain
    t0 = time.time()
    group.signal("collision_guard", 9)
    assert group.wait("collision_guard", 5.0) is not None

    def watchdog() -> bool:
        return any(name.endswith("robot_driver") and "watchdog" in message
                   for _, name, _, message, _ in obs.diagnostics(t0))

    ok = wait_until(watchdog, 5.0)
    if not ok:
        _print_tails(group)
    assert ok, "the driver did not report its watchdog"
    t_hold = time.time()
    time.sleep(0.5)
    _, q, _ = obs.positions(HW_TOPIC, t_hold)
    assert len(q) > 10 and np.ptp(q, axis=0).max() < 1e-9, "the driver does not hold its output"
