"""pybullet_sim in rclpy: /joint_states follow /joint_commands, /robot_description latched, self-contacts
counted, malformed commands reported and ignored, e-stop holds until a re-arm."""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import ARMS_CROSSED, diagnostics_text, last_values
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from lwl2_ros.nodes.pybullet_sim import PyBulletSim
from lwl2_ros.nodes.topics import DIAG_QOS, LATCHED_QOS


def controlled(msg: JointState, names) -> np.ndarray:
    where = {n: i for i, n in enumerate(msg.name)}
    return np.array([msg.position[where[n]] for n in names])


def test_joint_states_follow_commands(ros):
    sim = ros.make(PyBulletSim, robot="theo", diagnostics_period_s=0.2)
    names = sim.joints.names
    states = ros.collect(JointState, "/joint_states")
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    description = ros.collect(String, "/robot_description", LATCHED_QOS)
    assert ros.spin_until(lambda: len(states) >= 3 and description)
    assert "<robot" in description[0].data and list(states[-1].name[: len(names)]) == list(names)
    assert len(states[-1].name) > len(names)  # the other movable joints too
    np.testing.assert_allclose(controlled(states[-1], names), sim.models.kin.neutral(), atol=0.02)

    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    target = sim.models.kin.neutral()
    target[[1, 3, 8]] = [-0.5, 0.4, 0.5]
    cmd.publish(sim.joints.msg(target))
    assert ros.spin_until(lambda: np.max(np.abs(controlled(states[-1], names) - target)) < 0.02, timeout=5.0)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in states]
    assert np.all(np.diff(stamps) > 0)

    bad = sim.joints.msg(np.zeros(len(names)))
    bad.position[2] = float("nan")
    cmd.publish(bad)
    out = sim.joints.msg(target)
    out.position[1] = 5.0  # beyond the limit
    cmd.publish(out)
    assert ros.spin_until(lambda: "malformed" in diagnostics_text(diags) and "joint_limit" in diagnostics_text(diags))
    ros.spin_for(0.3)
    assert np.max(np.abs(controlled(states[-1], names) - target)) < 0.02  # still at the last good command

    estop = ros.publisher(Bool, "/lwl2/estop")  # a default (volatile) publisher, as `ros2 topic pub`
    assert ros.wait_matched(estop, 2)
    estop.publish(Bool(data=True))
    assert ros.spin_until(lambda: sim.estop)
    cmd.publish(sim.joints.msg(sim.models.kin.neutral()))
    ros.spin_for(0.3)
    assert np.max(np.abs(controlled(states[-1], names) - target)) < 0.02  # held under e-stop
    estop.publish(Bool(data=False))  # released: still held until a re-arm
    assert ros.spin_until(lambda: not sim.latch.asserted)
    cmd.publish(sim.joints.msg(sim.models.kin.neutral()))
    ros.spin_for(0.3)
    assert sim.estop and np.max(np.abs(controlled(states[-1], names) - target)) < 0.02
    answer = call_trigger(ros, "/pybullet_sim/rearm")
    assert answer.success and not sim.estop
    cmd.publish(sim.joints.msg(sim.models.kin.neutral()))
    assert ros.spin_until(lambda: np.max(np.abs(controlled(states[-1], names) - sim.models.kin.neutral())) < 0.02,
                          timeout=5.0)


def call_trigger(ros, name: str):
    """Call a std_srvs/Trigger service from the probe, spinning until the answer."""
    from std_srvs.srv import Trigger

    client = ros.probe.create_client(Trigger, name)
    assert ros.spin_until(client.service_is_ready)
    future = client.call_async(Trigger.Request())
    assert ros.spin_until(future.done)
    return future.result()


def test_counts_self_contacts(ros):
    sim = ros.make(PyBulletSim, robot="theo", mode="kinematic", contact_check_period_s=0.02,
                   diagnostics_period_s=0.2)
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    cmd = ros.publisher(JointState, "/joint_commands")
    assert ros.wait_matched(cmd)
    kin = sim.models.kin
    cmd.publish(sim.joints.msg(np.clip(np.array(ARMS_CROSSED["theo"]), kin.lower, kin.upper)))
    assert ros.spin_until(lambda: "self_contact" in diagnostics_text(diags) and sim.contact_hits > 0)
    assert ros.spin_until(lambda: any(st.message == "self-contact" for arr in diags for st in arr.status))
    assert "contacts_now=" in diagnostics_text(diags)


def test_a_sim_behind_real_time_counts_the_physics_steps_it_drops(ros):
    # 20 ms between ticks at a 1 ms physics step, one step per tick: 19 of every 20 are dropped
    sim = ros.make(PyBulletSim, robot="theo", diagnostics_period_s=0.2, time_step_s=0.001,
                   publish_period_s=0.02, max_steps_per_tick=1)
    diags = ros.collect(DiagnosticArray, "/diagnostics", DIAG_QOS)
    assert ros.spin_until(lambda: int(last_values(diags, "lwl2_ros/pybullet_sim").get("dropped_physics_steps", 0))
                          > 50, timeout=5.0)
    assert 0.8 < sim.dropped_steps / sim.steps < 1.0  # steps counts simulated and dropped ones
