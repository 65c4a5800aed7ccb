"""The streaming retargeter: skeleton frames in, joint commands out at the control rate.

Per frame: 15-D features → encoder → latent code → LWL² lookup (largest feasible k) → optionally a
few refinement steps towards the frame's joint-of-interest targets (kept only when feasible) → target. Per
new target: if the straight line from the current command is free, go there; else map both ends to
their nearest pose-graph nodes, follow the shortest path, then the last straight line. Per control
tick: the velocity/acceleration limiter steps towards the next waypoint and checks the command. A bad
frame (NaN, wrong size) never moves the robot: the last safe target is kept and the reason reported.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.frame_retarget import Encoder, FrameError, FrameRetargeter
from lwl2_ros.core.retarget.joi_refine import JoiRefiner
from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.safety.command_stream import DEFAULT_ACCELERATION, Command, CommandLimiter
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.segment_check import LineChecker, steps_needed

from .lwl2_lookup import Lwl2Lookup

DEFAULT_LOOKAHEAD_STEPS = 4  # control steps of the straight line checked ahead (measured choice, README)


@dataclass(frozen=True)
class FrameResult:
    """What one skeleton frame did."""

    accepted: bool
    target: np.ndarray | None  # (n,) the new target, None when the frame was rejected
    k: int
    min_distance: float
    mode: str  # "direct", "graph", "hold"
    reason: str
    seconds: float  # encode + lookup + refinement + transition planning
    refined: bool = False  # the target is the refined LWL² pose (else the look-up's own)


class StreamingRetargeter:
    """LWL² targets (refined by `refiner` when given) + transition logic + limited, checked commands. Without a
    look-up and an encoder it streams given targets only (`set_target`)."""

    def __init__(self, checker: FeasibilityChecker, lookup: Lwl2Lookup | None, encode: Encoder | None,
                 graph: PoseGraph | None = None, q0: np.ndarray | None = None, period_s: float | None = None,
                 velocity_scale: float = 1.0, acceleration: float = DEFAULT_ACCELERATION,
                 lookahead_steps: int | None = DEFAULT_LOOKAHEAD_STEPS, refiner: JoiRefiner | None = None):
        if lookahead_steps is not None and lookahead_steps < 1:
            raise ConfigError(f"lookahead_steps must be >= 1 or None (the whole line), got {lookahead_steps}")
        self.checker, self.lookup, self.graph = checker, lookup, graph
        self.frames = FrameRetargeter(lookup, encode, refiner)  # one frame → its target
        self.lookahead = lookahead_steps
        self._since_check = 0.0  # control periods of motion since the straight line ahead was last checked
        self._target_clearance: float | None = None
        self._pending = False  # a deferred target whose line is still to be checked
        kin = checker.kin
        self.limiter = CommandLimiter(checker, kin.neutral() if q0 is None else q0, period_s, velocity_scale,
                                      acceleration)
        self.max_step = kin.velocity_limit * self.limiter.period * velocity_scale  # (n,)
        self.lines = LineChecker(checker, self.max_step)
        self.target: np.ndarray | None = None
        self.waypoints: list[np.ndarray] = []
        self.mode = "hold"

    @property
    def q(self) -> np.ndarray:
        return self.limiter.q

    def on_frame(self, keypoints: np.ndarray, hip_line: np.ndarray | None = None,
                 dt: float | None = None) -> FrameResult:
        """Retarget one skeleton frame ((7, 3) keypoints, optional (2, 3) hips) to a new target; `dt`, the
        seconds since the current target's frame, keeps the refined target within reach of it (`JoiRefiner`)."""
        t0 = time.perf_counter()
        try:
            found = self.frames(keypoints, hip_line, self.target, dt)
        except FrameError as err:
            return FrameResult(False, None, 0, float("nan"), self.mode, f"{err}: holding the last target",
                               time.perf_counter() - t0)
        reason = self.set_target(found.q, found.min_distance - self.checker.capsules.margin)
        return FrameResult(True, found.q, found.k, found.min_distance, self.mode, reason, time.perf_counter() - t0,
                           found.refined)

    def set_target(self, target: np.ndarray, clearance: float | None = None, defer: bool = False) -> str:
        """Plan the transition from the current command to a feasible target (its capsule clearance
        above the margin when known); returns why if held.

        With `defer`, while on a straight line, the new target is taken at once and its line is checked by
        `check_pending`, which the caller runs after each `tick` (once the command is out): it checks once a
        control period of motion has passed since the last check, so at most one line check per period
        however fast targets come (every command is checked anyway)."""
        q = self.limiter.q
        self.target = np.asarray(target, dtype=float)
        self._target_clearance = clearance
        if defer and self.mode == "direct":
            self.waypoints, self._pending = [self.target], True
            return ""
        self._pending = False
        if self._line_ahead_is_free(self.target):
            self.waypoints, self.mode = [self.target], "direct"
            return ""
        if self.graph is None:
            self.waypoints, self.mode = [], "hold"
            return "straight line to the target collides and there is no pose graph: holding"
        start = self.graph.connect(self.checker, q)
        goal = self.graph.connect(self.checker, self.target)
        path = None if start is None or goal is None else self.graph.shortest_path(start, goal, weighted=True)
        if path is None:
            self.waypoints, self.mode = [], "hold"
            where = "current pose" if start is None else "target" if goal is None else "graph"
            return f"no collision-free transition ({where} not connected): holding"
        self.waypoints = [self.graph.nodes[i] for i in path] + [self.target]
        self.mode = "graph"
        return ""

    def _line_ahead_is_free(self, target: np.ndarray) -> bool:
        """Is the straight line from the current command to `target` (n,) free for the next `lookahead` control
        steps (the whole line when it is shorter)? `tick` checks again before the robot passes the checked part."""
        self._since_check = 0.0
        q = self.limiter.q
        n = steps_needed(q, target, self.max_step)
        known = self.limiter.clearance  # of the current command, from its own check
        d0 = None if known is None else known - self.checker.capsules.margin
        if self.lookahead is None or n <= self.lookahead:
            return self.lines.is_free(q, target, d0=d0, d1=self._target_clearance)
        return self.lines.is_free(q, q + self.lookahead / n * (target - q), d0=d0)

    def hold(self) -> None:
        """Stop where the stream stands: no target, no waypoints, no line check left to do, zero velocity."""
        self.target, self.waypoints, self.mode, self._pending = None, [], "hold", False
        self.limiter.v = np.zeros_like(self.limiter.v)

    def brake(self) -> None:
        """Come to rest along the current motion within the acceleration limit (`CommandLimiter.stopping_pose`),
        then stand there: no target after it, no line check left to do. Every command is still checked."""
        self.target, self.mode, self._pending = None, "hold", False
        self.waypoints = [self.limiter.stopping_pose()]

    def continue_from(self, q: np.ndarray, v: np.ndarray) -> None:
        """Stand at q moving at v (another stream's last command, within this one's limits), no target."""
        self.target, self.waypoints, self.mode, self._pending = None, [], "hold", False
        self.limiter.q = np.array(q, dtype=float)
        self.limiter.v = np.minimum(np.maximum(np.asarray(v, dtype=float), -self.limiter.vmax), self.limiter.vmax)

    def restart_from(self, q: np.ndarray) -> str:
        """Stand at q at rest (e.g. where the robot or the safety gate stands) and plan again to the current
        target, if any; returns why if held."""
        self.limiter.q, self.limiter.v = np.array(q, dtype=float), np.zeros_like(self.limiter.v)
        return self.set_target(self.target, self._target_clearance) if self.target is not None else ""

    def check_pending(self) -> str:
        """Check the line to a deferred target when a control period of motion has passed since the last
        check; returns why the stream now holds ("" = it does not, or nothing was due)."""
        if self._pending and self.target is not None and self._since_check >= 1.0:
            return self.set_target(self.target, self._target_clearance)
        return ""

    def tick(self, dt: float | None = None) -> Command:
        """One command, `dt` seconds after the last (default and at most one control period): step towards
        the next waypoint (or hold). A deferred line check is left to `check_pending`."""
        period = self.limiter.period
        self._since_check += 1.0 if dt is None else min(max(dt, 0.0), period) / period
        if not self._pending and self.mode == "direct" and self.lookahead is not None and self.target is not None:
            if self._since_check >= max(1, self.lookahead // 2) and not self._line_ahead_is_free(self.target):
                self.set_target(self.target, self._target_clearance)  # blocked further on: re-plan from here
        while len(self.waypoints) > 1 and (np.abs(self.waypoints[0] - self.limiter.q) < 1e-9).all():
            self.waypoints.pop(0)  # reached: continue with the next one
        if not self.waypoints:
            return self.limiter.step(self.limiter.q, dt)
        return self.limiter.step(self.waypoints[0], dt)
