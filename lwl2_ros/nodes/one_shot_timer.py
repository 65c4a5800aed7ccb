"""A one-shot wake-up that is armed again and again on one rclpy timer.

rclpy's `create_timer` + `destroy_timer` keeps ~180 bytes per timer in these wheels (20,000 of them: +3.5 MB
RSS, with either executor); a node that wakes up per paced command (the collision guard and the robot
driver wait for a command's turn under the velocity gate) grew by megabytes in a soak. This wrapper makes
its timer once and re-arms it: the period is set to the delay, the timer reset, and it is cancelled before
its callback runs, so it fires once per `arm` (20,000 re-arms: no growth, fired 0.1–0.3 ms late).
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.clock import Clock
from rclpy.node import Node

MIN_DELAY_S = 1e-5
"""The shortest delay a wake-up is armed with [s] (a timer of period 0 is not allowed)."""


class OneShotTimer:
    """`arm(delay_s)` calls `callback()` once, `delay_s` from now (a later `arm` moves it; `cancel` drops it)."""

    def __init__(self, node: Node, callback: Callable[[], None], clock: Clock):
        self._callback = callback
        self._timer = node.create_timer(3600.0, self._fire, clock=clock)
        self._timer.cancel()
        self.armed = False

    def arm(self, delay_s: float) -> None:
        """Fire once, `delay_s` [s] from now (at least `MIN_DELAY_S`), instead of any earlier arming."""
        self._timer.timer_period_ns = int(max(float(delay_s), MIN_DELAY_S) * 1e9)
        self._timer.reset()
        self.armed = True

    def cancel(self) -> None:
        """Nothing fires until the next `arm`."""
        self._timer.cancel()
        self.armed = False

    def _fire(self) -> None:
        self._timer.cancel()  # once per arm: a timer's period repeats
        if self.armed:
            self.armed = False
            self._callback()
