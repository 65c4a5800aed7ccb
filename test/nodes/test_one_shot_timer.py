"""The one-shot wake-up of the guard and the driver: once per arm, at its delay, moved by a later arm, dropped by
cancel, and always on one rclpy timer (a timer made and destroyed per wake-up kept memory: see the module)."""

from __future__ import annotations

import time

from rclpy.node import Node

from lwl2_ros.nodes.messages import steady_clock
from lwl2_ros.nodes.one_shot_timer import OneShotTimer


def timers(node: Node) -> int:
    return len(list(node.timers))


def test_it_fires_once_per_arm_at_its_delay(ros):
    node = ros.add(Node("one_shot_test", context=ros.context))
    fired: list[float] = []
    wake = OneShotTimer(node, lambda: fired.append(time.monotonic()), steady_clock())
    made = timers(node)
    for delay in (0.002, 0.02, 0.0):
        t0, n0 = time.monotonic(), len(fired)
        wake.arm(delay)
        assert ros.spin_until(lambda n0=n0: len(fired) > n0, timeout=2.0)
        assert fired[-1] - t0 >= delay - 1e-4
        n = len(fired)
        ros.spin_for(0.06)  # no repeat at the period
        assert len(fired) == n and not wake.armed
    assert len(fired) == 3
    for _ in range(200):  # re-armed, not made again
        wake.arm(0.0)
        assert ros.spin_until(lambda: not wake.armed, timeout=2.0)
    assert len(fired) == 203 and timers(node) == made


def test_a_later_arm_moves_it_and_cancel_drops_it(ros):
    node = ros.add(Node("one_shot_test2", context=ros.context))
    fired: list[float] = []
    wake = OneShotTimer(node, lambda: fired.append(time.monotonic()), steady_clock())
    t0 = time.monotonic()
    wake.arm(0.01)
    wake.arm(0.1)  # moved later: nothing at 10 ms
    ros.spin_for(0.05)
    assert not fired and wake.armed
    assert ros.spin_until(lambda: bool(fired), timeout=2.0)
    assert fired[0] - t0 >= 0.1 - 1e-4
    wake.arm(0.02)
    wake.cancel()
    ros.spin_for(0.1)
    assert len(fired) == 1 and not wake.armed
